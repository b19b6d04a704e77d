"""Trim and fly the thesis aircraft: the Python interface to the compiled plant.

* :func:`trim` finds the straight-and-level trim (angle of attack, elevator, thrust) at a
  :class:`FlightCondition` (default 300 kt true airspeed, 20,000 ft, ISA density).
* :func:`simulate` flies a batch of runs from trim with control inputs given as time functions
  (open-loop surface positions and/or commands to simple inner loops, :class:`ControlLaw`) and
  optional turbulence, and returns a :class:`~dualarc.trajectory.Trajectory`.

Integration: fixed-step classical RK4 (default ``dt = 0.01 s``, the thesis's sample time) with
the quaternion renormalised after each step; controls are zero-order held over a step; gusts are
sampled on the grid and linearly interpolated inside a step (their slope enters ``alpha_dot``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, fields
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from .._jit import kernel_input
from ..attitude import euler_to_quat, quat_rotate, quat_to_euler
from ..trajectory import Trajectory
from ..units import DEG, FT, G0, KT, to_deg, to_ft, to_kt
from ..validation import as_array, choice, positive
from . import kernel as K
from .aircraft import THESIS_AIRCRAFT, AircraftParameters
from .atmosphere import DENSITY_MODELS, air_density

__all__ = [
    "ControlLaw",
    "FlightCondition",
    "Inputs",
    "TrimResult",
    "derivative",
    "simulate",
    "specific_force_jumps",
    "trim",
]

Signal = Callable[[np.ndarray], np.ndarray] | float | np.ndarray | None


@dataclass(frozen=True)
class FlightCondition:
    """Where the aircraft is trimmed (SI).  Defaults: the thesis's 300 kt, 20,000 ft.

    ``density`` is ``"isa"`` (ISA at the current altitude) or ``"thesis"`` (the constant
    0.001496 slug/ft^3 of Table E.7).  ``gravity`` is the field strength (m/s^2); set 0 with
    ``aerodynamics=False`` for the torque-free rigid-body checks.
    """

    airspeed: float = 300.0 * KT
    altitude: float = 20000.0 * FT
    heading: float = 0.0
    density: str = "isa"
    gravity: float = G0
    aerodynamics: bool = True

    def __post_init__(self) -> None:
        positive("airspeed", self.airspeed, unit="m/s")
        positive("altitude", self.altitude, allow_zero=True, unit="m")
        if not np.isfinite(self.heading):
            raise ValueError(f"argument 'heading' must be finite; got {self.heading!r}")
        choice("density", self.density, DENSITY_MODELS)
        positive("gravity", self.gravity, allow_zero=True, unit="m/s^2")

    @property
    def rho(self) -> float:
        """Air density at the trim altitude (kg/m^3)."""
        return air_density(self.altitude, self.density)


@dataclass(frozen=True)
class ControlLaw:
    """Gains of the simple inner loops used to shape manoeuvres (docs/plant.md).

    ``elevator = ff + k_q (q - q_cmd) + k_qi int(q - q_cmd)``;
    ``aileron = ff + k_p (p - p_cmd') + k_pi int(...)`` with
    ``p_cmd' = p_cmd + k_phi (phi_cmd - phi)`` when the bank loop is on;
    ``rudder = ff - k_beta beta + k_r r``; ``thrust = ff - k_v (V - V_cmd) - k_vi int(...)``;
    with the altitude loop on (it needs the pitch loop) the pitch-rate command becomes
    ``q_cmd' = q_cmd + k_h (h_0 - h) - k_hdot h_dot``, holding the altitude ``h_0`` of the
    initial state (used by the banked turns, where a time-function pitch command alone lets the
    altitude drift by hundreds of metres).
    Signs follow the published derivatives (C_m_de < 0, C_l_da < 0, C_n_dr < 0).  Units: rad per
    rad/s (k_q, k_p, k_r), rad per rad/s s (integral gains), rad per rad (k_beta),
    N per m/s (k_v), N per m (k_vi), 1/s (k_phi), rad/s per m (k_h), rad/s per m/s (k_hdot).
    """

    k_q: float = 1.0
    k_qi: float = 2.0
    k_p: float = 0.5
    k_pi: float = 1.0
    k_beta: float = 2.0
    k_r: float = 1.0
    k_v: float = 2000.0
    k_vi: float = 200.0
    k_phi: float = 2.0
    k_h: float = 1.0e-3
    k_hdot: float = 5.0e-3

    def as_array(self) -> np.ndarray:
        return np.array([getattr(self, f.name) for f in fields(self)], dtype=float)


@dataclass(frozen=True)
class TrimResult:
    """Straight-and-level trim.  Angles in rad, thrust in N; ``state`` is the 13-vector."""

    condition: FlightCondition
    alpha: float
    theta: float
    elevator: float
    thrust: float
    state: np.ndarray
    controls: np.ndarray
    residual: np.ndarray  # (6,) u_dot, v_dot, w_dot (m/s^2), p_dot, q_dot, r_dot (rad/s^2)

    def summary(self) -> dict[str, float]:
        """Trim in engineering units for printing."""
        return {
            "airspeed_kt": float(to_kt(self.condition.airspeed)),
            "altitude_ft": float(to_ft(self.condition.altitude)),
            "density_kg_m3": float(self.condition.rho),
            "alpha_deg": float(to_deg(self.alpha)),
            "theta_deg": float(to_deg(self.theta)),
            "elevator_deg": float(to_deg(self.elevator)),
            "thrust_lbf": float(self.thrust / 4.4482216152605),
            "max_residual_accel_m_s2": float(np.max(np.abs(self.residual[:3]))),
            "max_residual_ang_accel_rad_s2": float(np.max(np.abs(self.residual[3:]))),
        }


def _pack(aircraft: AircraftParameters, cond: FlightCondition):
    phys = np.zeros(K.N_PHYS)
    phys[K.P_MASS] = aircraft.mass
    phys[K.P_S] = aircraft.wing_area
    phys[K.P_B] = aircraft.wingspan
    phys[K.P_C] = aircraft.chord
    phys[K.P_G] = cond.gravity
    phys[K.P_RHO] = cond.rho
    phys[K.P_DENSITY_ISA] = 1.0 if cond.density == "isa" else 0.0
    phys[K.P_AERO_ON] = 1.0 if cond.aerodynamics else 0.0
    aero = np.array([getattr(aircraft.aero, f.name) for f in fields(aircraft.aero)])
    inertia = aircraft.inertia
    lo, hi = aircraft.limits.as_arrays()
    return phys, aero, inertia, np.linalg.inv(inertia), lo, hi


def derivative(
    state,
    controls,
    *,
    aircraft: AircraftParameters = THESIS_AIRCRAFT,
    condition: FlightCondition | None = None,
    gust=None,
    gust_dot=None,
) -> tuple[np.ndarray, dict[str, Any]]:
    """State derivative and auxiliary outputs at one point (for analysis and tests).

    ``state`` (13,), ``controls`` (5,), ``gust`` (6,) body gust velocity and rates,
    ``gust_dot`` (3,) gust acceleration.  Returns ``(x_dot, aux)`` with ``aux`` holding
    ``specific_force``, ``omega_dot``, ``alpha``, ``beta``, ``airspeed``, ``alpha_dot``,
    ``qbar`` and ``acceleration_body``.
    """
    cond = condition or FlightCondition()
    x = as_array("state", state, trailing=(13,), ndim=1)
    c = as_array("controls", controls, trailing=(5,), ndim=1)
    g = np.zeros(6) if gust is None else as_array("gust", gust, trailing=(6,), ndim=1)
    gd = np.zeros(3) if gust_dot is None else as_array("gust_dot", gust_dot, trailing=(3,))
    phys, aero, inertia, inv, _, _ = _pack(aircraft, cond)
    xdot = np.empty(13)
    aux = np.empty(K.N_AUX)
    K.derivative(x, c, g, gd, phys, aero, inertia, inv, xdot, aux)
    out = {
        "specific_force": aux[K.A_FX : K.A_FZ + 1].copy(),
        "omega_dot": aux[K.A_PD : K.A_RD + 1].copy(),
        "alpha": float(aux[K.A_ALPHA]),
        "beta": float(aux[K.A_BETA]),
        "airspeed": float(aux[K.A_VT]),
        "alpha_dot": float(aux[K.A_ALPHADOT]),
        "qbar": float(aux[K.A_QBAR]),
        "acceleration_body": aux[K.A_AX : K.A_AZ + 1].copy(),
    }
    return xdot, out


def _level_state(cond: FlightCondition, alpha: float) -> np.ndarray:
    x = np.zeros(13)
    x[2] = -cond.altitude
    x[3] = cond.airspeed * np.cos(alpha)
    x[5] = cond.airspeed * np.sin(alpha)
    x[6:10] = euler_to_quat(0.0, alpha, cond.heading)
    return x


def trim(
    aircraft: AircraftParameters = THESIS_AIRCRAFT,
    condition: FlightCondition | None = None,
    *,
    tol: float = 1e-10,
) -> TrimResult:
    """Straight, wings-level, unaccelerated trim (flight-path angle zero, so ``theta = alpha``).

    Solves ``u_dot = w_dot = q_dot = 0`` for angle of attack, elevator and thrust with
    ``scipy.optimize.least_squares``.  Raises ``RuntimeError`` if the trim is outside the
    surface limits or the residual stays above ``tol``-scaled bounds.
    """
    cond = condition or FlightCondition()
    if not cond.aerodynamics:
        raise ValueError("argument 'condition' has aerodynamics off: there is nothing to trim")
    lo, hi = aircraft.limits.as_arrays()
    scale = np.array([1.0, 1.0, 1.0e-4])

    def controls_of(z):
        c = np.zeros(5)
        c[0] = z[1]
        c[4] = z[2] / scale[2]
        return c

    def resid(z):
        xdot, _ = derivative(_level_state(cond, z[0]), controls_of(z), aircraft=aircraft,
                             condition=cond)
        return np.array([xdot[3], xdot[5], xdot[11] * 100.0])

    z0 = np.array([2.0 * DEG, 0.0, 0.2 * cond.gravity * aircraft.mass * scale[2]])
    sol = least_squares(resid, z0, xtol=1e-15, ftol=1e-15, gtol=1e-15, method="lm")
    alpha, elevator, thrust = sol.x[0], sol.x[1], sol.x[2] / scale[2]
    x = _level_state(cond, alpha)
    c = controls_of(sol.x)
    xdot, _ = derivative(x, c, aircraft=aircraft, condition=cond)
    residual = np.concatenate([xdot[3:6], xdot[10:13]])
    if not (lo[0] <= elevator <= hi[0]) or not (lo[4] <= thrust <= hi[4]):
        raise RuntimeError(
            f"trim outside the control limits: elevator {to_deg(elevator):.2f} deg, "
            f"thrust {thrust:.0f} N at {to_kt(cond.airspeed):.1f} kt, "
            f"{to_ft(cond.altitude):.0f} ft"
        )
    if np.max(np.abs(residual)) > max(tol, 1e-9) * 1e3:
        raise RuntimeError(f"trim did not converge: residual {residual!r}")
    return TrimResult(cond, float(alpha), float(alpha), float(elevator), float(thrust), x, c,
                      residual)


def _sample(name: str, signal: Signal, t: np.ndarray, batch: int) -> np.ndarray:
    """Sample a time function / constant / array on the grid -> (batch, N)."""
    if signal is None:
        return np.zeros((batch, t.size))
    if callable(signal):
        try:
            vals = np.asarray(signal(t), dtype=float)
        except Exception as exc:  # pragma: no cover - user code
            raise ValueError(
                f"input '{name}' failed when evaluated on the time grid: {exc}"
            ) from exc
        if vals.ndim == 0:
            vals = np.full(t.size, float(vals))
    else:
        vals = np.asarray(signal, dtype=float)
        if vals.ndim == 0:
            vals = np.full(t.size, float(vals))
    if vals.shape == (t.size,):
        vals = np.broadcast_to(vals, (batch, t.size))
    if vals.shape != (batch, t.size):
        raise ValueError(
            f"input '{name}' must give shape ({t.size},) or ({batch}, {t.size}) on the time "
            f"grid; got {vals.shape}"
        )
    if not np.all(np.isfinite(vals)):
        raise ValueError(f"input '{name}' must be finite on the time grid; got NaN or inf")
    return np.array(vals, dtype=float)


@dataclass(frozen=True)
class Inputs:
    """Control inputs as time functions of ``t`` (s, array in, array out) or constants.

    Surface inputs (rad, thrust N) are *increments* on the trim values and are fed forward;
    commands drive the inner loops of :class:`ControlLaw` when the loop is enabled.
    """

    elevator: Signal = None
    aileron: Signal = None
    rudder: Signal = None
    flap: Signal = None
    thrust: Signal = None
    pitch_rate: Signal = None
    roll_rate: Signal = None
    bank: Signal = None
    airspeed: Signal = None  # increment on the trim airspeed, m/s
    loops: Sequence[str] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        for loop in self.loops:
            choice("loops", loop, ("pitch", "roll", "yaw", "speed", "bank", "altitude"))


_LOOP_INDEX = {"pitch": K.L_PITCH, "roll": K.L_ROLL, "yaw": K.L_YAW, "speed": K.L_SPEED,
               "bank": K.L_BANK, "altitude": K.L_ALT}


def simulate(
    duration: float,
    *,
    dt: float = 0.01,
    inputs: Inputs | None = None,
    aircraft: AircraftParameters = THESIS_AIRCRAFT,
    condition: FlightCondition | None = None,
    initial: TrimResult | np.ndarray | None = None,
    gusts=None,
    law: ControlLaw | None = None,
    base_controls=None,
    batch: int | None = None,
    metadata: dict[str, Any] | None = None,
) -> Trajectory:
    """Fly ``batch`` runs for ``duration`` s and return their truth record.

    Parameters
    ----------
    duration, dt:
        Length and step of the run (s).  ``duration`` must be a positive multiple of ``dt``
        (to 1e-9 relative).
    inputs:
        :class:`Inputs` (time functions).  ``None`` flies hands-off from trim.
    initial:
        A :class:`TrimResult` (default: :func:`trim` at ``condition``) or an explicit state:
        shape (13,) or (B, 13).
    gusts:
        ``None`` (calm air) or a :class:`~dualarc.plant.turbulence.GustRecord` whose grid
        matches ``dt`` and covers ``duration``; its batch size sets ``B`` when ``batch`` is None.
    base_controls:
        The control positions (5,) that the surface inputs are increments on: by default the
        trim's controls, or zeros when ``initial`` is an explicit state.
    """
    duration, dt, n_steps = _steps(duration, dt)
    cond = condition or FlightCondition()
    inputs = inputs or Inputs()
    law = law or ControlLaw()
    t = np.arange(n_steps + 1) * dt
    x0, trim_result = _initial_states(initial, aircraft, cond)
    gust_arr = _gust_samples(gusts, dt, n_steps)
    nb = _batch_size(x0, gust_arr, batch)
    x0, gust_arr = _batched(x0, gust_arr, nb, n_steps)
    trim_c = _base_controls(base_controls, trim_result)
    trim_v = trim_result.condition.airspeed if trim_result is not None else cond.airspeed
    schedules = _schedules(inputs, trim_c, trim_v, t, nb)
    gains = np.broadcast_to(law.as_array(), (nb, K.N_GAINS)).copy()
    states, controls, auxs, status = _fly(x0, gust_arr, schedules, gains, aircraft, cond, dt)
    meta = {
        "dt": dt,
        "duration": duration,
        "condition": asdict(cond),
        "trim": trim_result.summary() if trim_result is not None else None,
        "control_law": asdict(law),
        "loops": list(inputs.loops),
        "diverged_runs": [int(b) for b in np.flatnonzero(status >= 0)],
        "gravity_m_s2": cond.gravity,
        "integrator": "RK4 fixed step, controls zero-order held, gusts linearly interpolated",
        **(metadata or {}),
    }
    return _trajectory(t, states, controls, auxs, gust_arr, schedules[1], meta)


def _batched(x0: np.ndarray, gust_arr: np.ndarray | None, nb: int,
             n_steps: int) -> tuple[np.ndarray, np.ndarray]:
    """The initial states (B, 13) and the gusts (B, n_steps + 1, 6; zeros in calm air) of
    the ``nb`` runs, contiguous."""
    x0 = np.ascontiguousarray(np.broadcast_to(x0, (nb, 13)))
    gust_arr = (
        np.zeros((nb, n_steps + 1, 6))
        if gust_arr is None
        else np.ascontiguousarray(np.broadcast_to(gust_arr, (nb, n_steps + 1, 6)))
    )
    return x0, gust_arr


def _fly(x0: np.ndarray, gust_arr: np.ndarray,
         schedules: tuple[np.ndarray, np.ndarray, np.ndarray], gains: np.ndarray,
         aircraft: AircraftParameters, cond: FlightCondition,
         dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Run the compiled plant (:func:`~dualarc.plant.kernel.simulate_batch`) over the gusts'
    grid: the states (B, N, 13), controls (B, N, 5), auxiliary outputs (B, N, N_AUX) and each
    run's status (the first diverged step, or -1)."""
    ffs, cmds, loops = schedules
    nb, n = gust_arr.shape[:2]
    phys, aero, inertia, inv, lo, hi = _pack(aircraft, cond)
    states = np.empty((nb, n, 13))
    controls = np.empty((nb, n, 5))
    auxs = np.empty((nb, n, K.N_AUX))
    # the initial states and gusts may be read-only (a study's shared flight) or not; the
    # aircraft's arrays are always the writable ones _pack makes (as the trim passes them to
    # K.derivative: one specialisation of it)
    status = K.simulate_batch(kernel_input(x0), n - 1, dt, kernel_input(gust_arr), cmds, ffs,
                              gains, loops, phys, aero, inertia, inv, lo, hi, states, controls,
                              auxs)
    return states, controls, auxs, status


def _base_controls(base_controls: Any, trim_result: TrimResult | None) -> np.ndarray:
    """The control positions (5,) the surface inputs are increments on: ``base_controls``
    (checked), else the trim's, else zeros."""
    if base_controls is not None:
        return as_array("base_controls", base_controls, trailing=(5,), ndim=1)
    return trim_result.controls if trim_result is not None else np.zeros(5)


def _steps(duration: float, dt: float) -> tuple[float, float, int]:
    """``(duration, dt, steps)`` checked: ``duration`` a positive multiple of ``dt``."""
    duration = positive("duration", duration, unit="s")
    dt = positive("dt", dt, unit="s")
    n_steps = round(duration / dt)
    if n_steps < 1 or abs(n_steps * dt - duration) > 1e-9 * max(1.0, duration):
        raise ValueError(
            f"argument 'duration' ({duration} s) must be a positive multiple of 'dt' ({dt} s)"
        )
    return duration, dt, n_steps


def _initial_states(initial: TrimResult | np.ndarray | None, aircraft: AircraftParameters,
                    cond: FlightCondition) -> tuple[np.ndarray, TrimResult | None]:
    """The initial states (B or 1, 13) and the trim they come from (``None`` for an explicit
    state)."""
    if initial is None:
        trim_result = trim(aircraft, cond) if cond.aerodynamics else None
        if trim_result is None:
            raise ValueError("argument 'initial' is required when aerodynamics are off")
        return trim_result.state[None, :], trim_result
    if isinstance(initial, TrimResult):
        return initial.state[None, :], initial
    x0 = as_array("initial", initial, trailing=(13,), ndim=(1, 2))
    x0 = x0[None, :] if x0.ndim == 1 else x0
    if np.any(np.abs(np.linalg.norm(x0[:, 6:10], axis=1) - 1.0) > 1e-6):
        raise ValueError("argument 'initial' must hold a unit quaternion in elements 6:10")
    return x0, None


def _gust_samples(gusts: Any, dt: float, n_steps: int) -> np.ndarray | None:
    """The gust velocity and rates (B, n_steps + 1, 6) of a gust record on the grid, checked
    (``None`` in calm air)."""
    if gusts is None:
        return None
    gv = np.asarray(gusts.velocity, dtype=float)
    gr = np.asarray(gusts.rates, dtype=float)
    gt = np.asarray(gusts.time, dtype=float)
    if gt.size < n_steps + 1 or abs((gt[1] - gt[0]) - dt) > 1e-12:
        raise ValueError(
            f"argument 'gusts' must be sampled at dt={dt} s over at least {n_steps + 1} "
            f"samples; got dt={gt[1] - gt[0]:.6g} s and {gt.size} samples"
        )
    return np.concatenate([gv, gr], axis=-1)[:, : n_steps + 1, :]


def _batch_size(x0: np.ndarray, gust_arr: np.ndarray | None, batch: int | None) -> int:
    """The runs ``B``: the initial states', the gusts' or ``batch`` (those that are not 1
    must agree)."""
    sizes = {x0.shape[0], 1 if gust_arr is None else gust_arr.shape[0], batch or 1}
    sizes.discard(1)
    if len(sizes) > 1:
        raise ValueError(
            f"batch sizes disagree: initial {x0.shape[0]}, gusts "
            f"{None if gust_arr is None else gust_arr.shape[0]}, batch={batch}"
        )
    nb = sizes.pop() if sizes else 1
    if batch is not None and batch < 1:
        raise ValueError(f"argument 'batch' must be a positive integer; got {batch!r}")
    return nb


def _schedules(inputs: Inputs, trim_c: np.ndarray, trim_v: float, t: np.ndarray,
               nb: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The feed-forward controls (B, N, 5), the inner loops' commands (B, N, N_CMD) and the
    loops switched on (B, N_LOOPS), sampled on the grid ``t``."""
    ffs = np.empty((nb, t.size, 5))
    for j, name in enumerate(("elevator", "aileron", "rudder", "flap", "thrust")):
        ffs[:, :, j] = trim_c[j] + _sample(name, getattr(inputs, name), t, nb)
    cmds = np.empty((nb, t.size, K.N_CMD))
    cmds[:, :, K.C_Q] = _sample("pitch_rate", inputs.pitch_rate, t, nb)
    cmds[:, :, K.C_P] = _sample("roll_rate", inputs.roll_rate, t, nb)
    cmds[:, :, K.C_V] = trim_v + _sample("airspeed", inputs.airspeed, t, nb)
    cmds[:, :, K.C_PHI] = _sample("bank", inputs.bank, t, nb)
    loops = np.zeros((nb, K.N_LOOPS))
    for name in inputs.loops:
        loops[:, _LOOP_INDEX[name]] = 1.0
    return ffs, cmds, loops


def _trajectory(t: np.ndarray, states: np.ndarray, controls: np.ndarray, auxs: np.ndarray,
                gust_arr: np.ndarray, cmds: np.ndarray, meta: dict[str, Any]) -> Trajectory:
    """The truth record of the flown states and the kernel's auxiliary outputs."""
    quat = states[:, :, 6:10]
    return Trajectory(
        time=t,
        position_ned=states[:, :, 0:3],
        velocity_ned=quat_rotate(quat, states[:, :, 3:6]),
        velocity_body=states[:, :, 3:6],
        quaternion=quat,
        euler=np.where(np.isfinite(quat[..., :3]),
                       quat_to_euler(np.where(np.isfinite(quat), quat, 1.0)), np.nan),
        omega=states[:, :, 10:13],
        omega_dot=auxs[:, :, K.A_PD : K.A_RD + 1],
        specific_force=auxs[:, :, K.A_FX : K.A_FZ + 1],
        acceleration_body=auxs[:, :, K.A_AX : K.A_AZ + 1],
        airspeed=auxs[:, :, K.A_VT],
        alpha=auxs[:, :, K.A_ALPHA],
        beta=auxs[:, :, K.A_BETA],
        alpha_dot=auxs[:, :, K.A_ALPHADOT],
        gust_velocity=gust_arr[:, :, 0:3],
        gust_rates=gust_arr[:, :, 3:6],
        controls=controls,
        commands=cmds,
        metadata=meta,
    )


def specific_force_jumps(
    traj: Trajectory,
    *,
    aircraft: AircraftParameters = THESIS_AIRCRAFT,
    condition: FlightCondition | None = None,
) -> np.ndarray:
    """The jump of the specific force at each interior sample (m/s^2), ``(B, N, 3)``.

    Inside step ``k`` the gust is linear, so its slope ``(g_{k+1} - g_k) / dt`` is constant
    over the step and changes at every sample; the slope enters ``alpha_dot``
    (:func:`derivative`), hence the specific force.  The jump at sample ``k`` is the
    difference of the specific force at the recorded state, controls and gust of sample ``k``
    evaluated with the slope of the step after it (what the record holds) and with the slope
    of the step before it: ``f(x_k, g_k, s_k) - f(x_k, g_k, s_{k-1})``.  Zero at the first and
    last samples and in calm air.  ``condition``: the trajectory's own (its metadata) by
    default.
    """
    if not isinstance(traj, Trajectory):
        raise TypeError(f"argument 'traj' must be a Trajectory; got {type(traj).__name__}")
    if condition is None:
        meta = traj.metadata.get("condition")
        condition = FlightCondition(**meta) if isinstance(meta, dict) else FlightCondition()
    dt = float(traj.time[1] - traj.time[0])
    phys, aero, inertia, inv, _, _ = _pack(aircraft, condition)
    gv = np.asarray(traj.gust_velocity, dtype=float)
    gust = np.concatenate([gv, np.asarray(traj.gust_rates, dtype=float)], axis=-1)
    slope = np.diff(gv, axis=1) / dt  # (B, N-1, 3): step k -> k+1
    x = np.concatenate([traj.position_ned, traj.velocity_body, traj.quaternion, traj.omega],
                       axis=-1)
    out = np.zeros(gv.shape)
    xdot = np.empty(13)
    aux = np.empty(K.N_AUX)
    for b in range(gv.shape[0]):
        for k in range(1, gv.shape[1] - 1):
            if not np.any(slope[b, k] != slope[b, k - 1]):
                continue
            xk = np.ascontiguousarray(x[b, k])
            ck = np.ascontiguousarray(traj.controls[b, k])
            gk = np.ascontiguousarray(gust[b, k])
            K.derivative(xk, ck, gk, np.ascontiguousarray(slope[b, k]), phys, aero, inertia,
                         inv, xdot, aux)
            after = aux[K.A_FX : K.A_FZ + 1].copy()
            K.derivative(xk, ck, gk, np.ascontiguousarray(slope[b, k - 1]), phys, aero,
                         inertia, inv, xdot, aux)
            out[b, k] = after - aux[K.A_FX : K.A_FZ + 1]
    return out
