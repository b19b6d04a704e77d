"""JSBSim as an independent truth source: the f16 flown through the thesis's manoeuvres.

:func:`fly_jsbsim` trims JSBSim's f16 (default) at 300 kt true airspeed and 20,000 ft, straight
and level, flies one of the thesis's three manoeuvre types (or a long banked turn) with simple
inner loops of its own on JSBSim's control commands, optionally in JSBSim's MIL-F-8785C
("Milspec") turbulence, and returns the project's :class:`~dualarc.trajectory.Trajectory` on
the ``dt = 0.01 s`` grid.
``jsbsim`` (the optional extra ``dualarc[jsbsim]``) is imported inside the functions.

What was verified on JSBSim 1.3.3 (``tests/test_jsbsim_plant.py`` re-checks the starred items)
-----------------------------------------------------------------------------------------------
* JSBSim accepts ``set_dt(0.01)`` directly: it integrates at the project's 100 Hz, no
  resampling.  Within one ``run()`` the state is propagated first and every derived quantity
  (air data, forces, accelerations, FCS) is then evaluated at the new state, with one exception:
  ``accelerations/Nx|Ny|Nz`` read after step ``k`` are the forces of step ``k - 1`` divided by
  ``m g0`` (``g0 = 32.174049 ft/s^2``) (*: exact to 1e-8).  So the specific force is taken
  from ``forces/fbx|fby|fbz-total-lbs / inertia/mass-slugs`` (aerodynamic + propulsive, weight
  excluded, current); the load factors, shifted by one step, are kept as a cross-check.
* ``accelerations/pdot|qdot|rdot-rad_sec2`` read after step ``k`` are the derivative at ``t_k``
  (the one the integrator uses next).  ``aero/alpha-rad``, ``aero/alphadot-rad_sec`` and
  ``velocities/vt-fps`` are current too.
* Sign conventions: body rates ``velocities/p|q|r-rad_sec`` are relative to the Earth (the
  inertial ``pi|qi|ri`` differ by Earth rate, 7.29e-5 rad/s); ``Nz = -f_z / g0`` (+0.99 level);
  ``fbz-total`` is negative in level flight, so ``f = F / m`` is about ``(0.84, 0, -9.73)``
  m/s^2 at the trim pitch attitude of 4.9 deg (``|f|`` = 9.76 m/s^2: JSBSim's gravity at
  20,000 ft on the equator, 9.795 m/s^2, less the centrifugal acceleration of Earth rotation,
  0.034 m/s^2).
* Turbulence (``atmosphere/turb-type = 3``, Milspec): ``atmosphere/turb-north|east|down-fps``
  rotated into body axes equals ``velocities/u|v|w-fps - velocities/u|v|w-aero-fps`` (*), and
  ``atmosphere/p|q|r-turb-rad_sec`` equals ``velocities/p|q|r-rad_sec - p|q|r-aero-rad_sec``
  (*): body-minus-air, the project's gust convention.  ``atmosphere/randomseed`` set before the
  turbulence is switched on (after trim) makes a run repeatable (*).  Severity
  (``atmosphere/turbulence/milspec/severity``, the row of the MIL-F-8785C high-altitude table):
  light 3 (exceedance 1e-2), moderate 4 (1e-3), severe 6 (1e-5), matching
  :data:`dualarc.plant.turbulence.LEVELS`; the 20 ft wind of the low-altitude model is set to
  15 / 30 / 45 kt.  Severe gives gust peaks of 50-60 ft/s over 10 s, as the thesis's Tables
  3.4-3.6.
* The f16's ``fcs/fbw-override = 1`` (set before trimming) connects ``fcs/elevator-cmd-norm``
  (plus the trim ``fcs/pitch-trim-cmd-norm``, clipped to [-1, 0.44]) straight to the elevator
  actuator (rate-limited, 0.3 s full travel; ``fcs/elevator-pos-rad = 0.436 x`` its output):
  the pitch channel is open loop, and relaxed-stability: left alone it diverges slowly.  In the
  roll channel the override only reroutes the actuator that drives the differential tail and
  the flaperons: ``fcs/aileron-pos-rad``, which the roll-moment tables read, is still the FBW
  roll-rate loop's output, ``0.375 clip(4 c - 0.955 p_aero + I, -1, 1)`` with
  ``c = fcs/aileron-cmd-norm``: aileron commands act as roll-rate demands whatever the override.
  The yaw channel has no override, and its yaw-damper PID (``fcs/yaw-load-pid``, input
  ``rudder-cmd + 100 r_aero + 0.25 n_y``, gain 0.1055) writes ``fcs/rudder-pos-norm`` itself,
  so the rate-limited rudder actuator restarts from the damper's output every frame: the
  rudder command reaches the surface at a gain of about 0.1 plus one actuator step, and the
  damper opposes the steady yaw rate of any turn (the loops below cancel that part).
  ``fcs/throttle-cmd-norm`` is open loop.  Negative elevator command is nose up; positive
  rudder command yaws left.
* Integrators: rotational rate and attitude Adams-Bashforth 2
  (``simulation/integrator/rate|position/rotational = 3``; the defaults are rectangular Euler,
  which lags the attitude by half a step of rotation, 0.07 deg against a trapezoidal integration
  of the recorded rates in a 13 deg/s manoeuvre), translational rate AB2, position AB3.
* Earth: JSBSim models a rotating WGS84 Earth (J2 gravity, Coriolis and centrifugal terms);
  the run starts on the equator heading north.  See the record's fields below for how it is
  mapped onto the project's flat, non-rotating Earth.

The record (``docs/conventions.md``: SI, body x fwd / y right / z down, NED)
-----------------------------------------------------------------------------
=====================  =====================================================================
``position_ned``       ``position/from-start-neu-n|e-ft`` and the altitude change (down =
                       ``-(h - h0)``): flat Earth relative to the start
``velocity_ned``       ``velocities/v-north|east|down-fps`` (relative to the Earth)
``velocity_body``      ``velocities/u|v|w-fps``
``euler``              ``attitude/phi|theta|psi-rad`` relative to the local NED frame,
                       returned as :func:`~dualarc.attitude.quat_to_euler` of the quaternion
``quaternion``         :func:`~dualarc.attitude.euler_to_quat` of JSBSim's Euler angles
``omega``              ``velocities/p|q|r-rad_sec`` (Earth-relative body rates)
``omega_dot``          ``accelerations/pdot|qdot|rdot-rad_sec2``
``specific_force``     ``forces/fb?-total-lbs / inertia/mass-slugs`` in m/s^2 (at the CG)
``acceleration_body``  ``f + A(q) g_eff`` with ``g_eff`` the local plumb-bob gravity
                       (``accelerations/gravity-ft_sec2`` down plus the centrifugal acceleration
                       of Earth rotation at the current latitude): then ``a - f`` is exactly
                       the local vertical in body axes that attitude aiding needs.  It omits
                       the Coriolis term ``2 Omega x v`` (at most 0.023 m/s^2; zero for
                       horizontal flight north on the equator), so it is the derivative of the
                       Earth-relative velocity to within about 0.03 m/s^2
``airspeed``           ``velocities/vt-fps``
``alpha``, ``beta``    ``aero/alpha-rad``, ``aero/beta-rad`` (air-relative)
``alpha_dot``          ``aero/alphadot-rad_sec``
``gust_velocity``      ``A(q) atmosphere/turb-north|east|down-fps`` (body axes)
``gust_rates``         ``atmosphere/p|q|r-turb-rad_sec``
``controls``           elevator ``fcs/elevator-pos-rad`` (+ trailing edge down, nose down);
                       aileron ``-fcs/aileron-pos-rad`` (JSBSim's positive aileron rolls right,
                       the project's rolls left: ``C_l_da < 0``); rudder ``fcs/rudder-pos-rad``
                       (+ yaws left, as the project); flap ``fcs/flaperon-mix-rad`` (the
                       trailing-edge-flap deflection the f16's lift and drag tables read; the
                       scheduled flap ``fcs/tef-pos-rad`` cancels out of it); thrust
                       ``propulsion/engine/thrust-lbs`` in N
``commands``           the inner-loop commands: pitch rate, roll rate (rad/s), airspeed (m/s),
                       bank (rad; 0 without a bank command).  The time-function commands:
                       the bank-hold and altitude-hold terms (turns) are not included
=====================  =====================================================================

``metadata`` holds ``model``, ``jsbsim_version``, ``trim`` (alpha, theta, elevator, pitch
trim, throttle, thrust, Nz), ``seeds`` (one JSBSim ``atmosphere/randomseed`` per run, or
``None`` in calm air), the turbulence settings, the integrators, the loop gains,
``stick_commands`` (B, N, 4) with ``stick_command_names`` (what was written to
``fcs/elevator|aileron|rudder|throttle-cmd-norm`` at each sample, held over the next step), a
``load_factor_check_m_s2`` (largest ``|f - g0 N|`` with ``N`` shifted one step),
``gravity_m_s2`` (the mean plumb-bob gravity ``|a - f|``, 9.7615 m/s^2 here, not ``G0``: a
filter that assumes ``G0`` in its velocity model sees a 0.045 m/s^2 vertical error), and the
note that JSBSim models Earth rotation.

The manoeuvres (:data:`MANOEUVRES`)
-----------------------------------
Smooth command pulses (:func:`dualarc.plant.scenarios.pulse`) to the same stability
augmentation on every axis (:class:`JsbsimLoops`): a pitch-rate PI loop on the elevator, a
roll-rate PI loop with feed forward on the aileron command, turn coordination and sideslip PI on
the rudder command, airspeed PI on the throttle.  Phase I: pitch-rate pull (20 deg/s, 1.0-2.6 s)
and push (-8 deg/s, 4.5-6.1 s); Phase II: roll rate right (22 deg/s, 1.0-2.8 s) and back
(5.0-6.8 s); Phase III: both (19 deg/s pull; roll back at 5.5-7.3 s).  Shaped to the thesis's
envelope (docs/plant.md, "Manoeuvres").  Measured in calm air (``tests/test_jsbsim_plant.py``
prints them): Phase I peak pitch rate 21.3 deg/s, 3.51 g, 0.26 g in the push; Phase II peak
roll rate 23.0 deg/s, bank 34 deg, sideslip under 0.3 deg; Phase III 20.3 deg/s pitch, 22.5
deg/s roll, 3.26 g, sideslip up to 3.2 deg (the rudder command is weak, see above).  Severe
turbulence adds roll-rate peaks near 30 deg/s.

``turn60`` and ``turn30`` (100 s, their default ``duration``): the level coordinated turns of
:mod:`dualarc.plant.scenarios` with the same command profiles: 20 s straight and level, a
raised-cosine bank command to 60 (30) deg over 20-25 s, the hold to 85 s, the roll-out over
85-90 s, wings level to 100 s.  These manoeuvres set :attr:`JsbsimManoeuvre.bank` (the roll-rate
demand becomes the rate of the bank command plus ``k_phi (phi_cmd - phi)``) and
:attr:`JsbsimManoeuvre.altitude_hold` (``k_h (h_0 - h) - k_hdot h_dot`` added to the
pitch-rate command ``(g / V) sin(phi_cmd) tan(phi_cmd)`` plus the rate of the angle of attack,
:data:`F16_ALPHA_PER_G`); the turn coordination above keeps the sideslip small.  Calm air,
hold 30-85 s: bank 60.29 deg (30.09), ``n_z = -f_z / g0`` 1.94 g (1.14; the body-z part of
the 2 g, at 10.6 deg angle of attack and JSBSim's 9.76 m/s^2 gravity), altitude within
-3.3..+2.4 m over the run (-0.8..+1.0), sideslip under 0.15 deg in the hold (1.5 deg in the
roll-in of ``turn60``, where the rudder command saturates).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from ..trajectory import Trajectory
from ..units import DEG, FT, G0, KT, LBF, SLUG
from ..validation import choice, generator, positive
from .scenarios import TURN_DURATION, TURN_HOLD, TURN_RAMP, TURN_START, TurnProfile, pulse

__all__ = [
    "MANOEUVRES",
    "SEVERITY",
    "JsbsimLoops",
    "JsbsimManoeuvre",
    "fly_jsbsim",
    "fly_jsbsim_raw",
    "jsbsim_available",
    "quiet_jsbsim",
]

#: Thesis flight condition.
VT_KTS = 300.0
ALTITUDE_FT = 20_000.0
#: Knot in ft/s.
KTS_TO_FPS = KT / FT
#: JSBSim's standard gravity in ft/s^2 (the divisor of ``accelerations/N?``).
G0_FPS2 = G0 / FT
#: Earth rotation rate (WGS84), rad/s.
EARTH_RATE = 7.292115e-5

#: ``atmosphere/turbulence/milspec/severity`` by level (MIL-F-8785C exceedance row).
SEVERITY: dict[str, int] = {"light": 3, "moderate": 4, "severe": 6}
#: Wind at 20 ft (kt) by level, for the Milspec low-altitude model.
W20_KTS: dict[str, float] = {"light": 15.0, "moderate": 30.0, "severe": 45.0}
#: ``simulation/integrator/...`` settings (1 Euler, 2 trapezoidal, 3 AB2, 4 AB3).
INTEGRATORS: dict[str, int] = {
    "rate/rotational": 3,
    "rate/translational": 3,
    "position/rotational": 3,
    "position/translational": 4,
}
STICK_COMMANDS = ("fcs/elevator-cmd-norm", "fcs/aileron-cmd-norm", "fcs/rudder-cmd-norm",
                  "fcs/throttle-cmd-norm")

#: Properties read at every sample (name in the raw record -> JSBSim property).
_PROPS: dict[str, str] = {
    "t": "simulation/sim-time-sec",
    "n_ft": "position/from-start-neu-n-ft",
    "e_ft": "position/from-start-neu-e-ft",
    "h_ft": "position/h-sl-ft",
    "lat": "position/lat-geod-rad",
    "radius_ft": "position/radius-to-vehicle-ft",
    "vn": "velocities/v-north-fps",
    "ve": "velocities/v-east-fps",
    "vd": "velocities/v-down-fps",
    "u": "velocities/u-fps",
    "v": "velocities/v-fps",
    "w": "velocities/w-fps",
    "phi": "attitude/phi-rad",
    "theta": "attitude/theta-rad",
    "psi": "attitude/psi-rad",
    "p": "velocities/p-rad_sec",
    "q": "velocities/q-rad_sec",
    "r": "velocities/r-rad_sec",
    "pdot": "accelerations/pdot-rad_sec2",
    "qdot": "accelerations/qdot-rad_sec2",
    "rdot": "accelerations/rdot-rad_sec2",
    "fx_lbs": "forces/fbx-total-lbs",
    "fy_lbs": "forces/fby-total-lbs",
    "fz_lbs": "forces/fbz-total-lbs",
    "mass_slugs": "inertia/mass-slugs",
    "nx": "accelerations/Nx",
    "ny": "accelerations/Ny",
    "nz": "accelerations/Nz",
    "gravity_fps2": "accelerations/gravity-ft_sec2",
    "vt": "velocities/vt-fps",
    "alpha": "aero/alpha-rad",
    "beta": "aero/beta-rad",
    "alphadot": "aero/alphadot-rad_sec",
    "u_aero": "velocities/u-aero-fps",
    "v_aero": "velocities/v-aero-fps",
    "w_aero": "velocities/w-aero-fps",
    "turb_n": "atmosphere/turb-north-fps",
    "turb_e": "atmosphere/turb-east-fps",
    "turb_d": "atmosphere/turb-down-fps",
    "p_turb": "atmosphere/p-turb-rad_sec",
    "q_turb": "atmosphere/q-turb-rad_sec",
    "r_turb": "atmosphere/r-turb-rad_sec",
    "elevator": "fcs/elevator-pos-rad",
    "aileron": "fcs/aileron-pos-rad",
    "rudder": "fcs/rudder-pos-rad",
    "flap": "fcs/flaperon-mix-rad",
}
#: Fall-backs for models other than the f16 (first one present is used).
_ALTERNATIVES: dict[str, tuple[str, ...]] = {
    "aileron": ("fcs/aileron-pos-rad", "fcs/left-aileron-pos-rad"),
    "flap": ("fcs/flaperon-mix-rad", "fcs/flap-pos-rad"),
}


def _catalog(fdm) -> set[str]:
    return {line.split(" (")[0] for line in fdm.query_property_catalog("").split("\n") if line}


def _resolve_properties(fdm) -> dict[str, Any]:
    """The property of every record entry for the loaded model (JSBSim returns 0 silently for
    a property that does not exist, so each one is looked up in the catalog), and the thrust
    properties of all engines (``_engines``)."""
    cat = _catalog(fdm)
    out: dict[str, Any] = {}
    for key, prop in _PROPS.items():
        options = _ALTERNATIVES.get(key, (prop,))
        found = next((o for o in options if o in cat), None)
        if found is None:
            raise RuntimeError(f"JSBSim model has no property {' or '.join(options)}")
        out[key] = found
    engines = sorted(p for p in cat if p.startswith("propulsion/engine")
                     and p.endswith("/thrust-lbs"))
    out["_engines"] = engines
    return out


def jsbsim_available() -> bool:
    """True where the ``jsbsim`` package imports and its data directory holds the f16."""
    try:
        import jsbsim
    except ImportError:
        return False
    root = jsbsim.get_default_root_dir()
    return os.path.isfile(os.path.join(root, "aircraft", "f16", "f16.xml"))


def _import_jsbsim():
    try:
        import jsbsim
    except ImportError as exc:  # pragma: no cover - exercised only where jsbsim is absent
        raise ImportError(
            "the JSBSim plant needs the 'jsbsim' package: pip install 'dualarc[jsbsim]' "
            "(or pip install jsbsim)"
        ) from exc
    return jsbsim


@contextmanager
def quiet_jsbsim() -> Iterator[None]:
    """``JSBSIM_DEBUG=0`` while an ``FGFDMExec`` is constructed (silences its banner)."""
    old = os.environ.get("JSBSIM_DEBUG")
    os.environ["JSBSIM_DEBUG"] = "0"
    try:
        yield
    finally:
        if old is None:
            os.environ.pop("JSBSIM_DEBUG", None)
        else:
            os.environ["JSBSIM_DEBUG"] = old


# ----------------------------------------------------------------------------------------
# manoeuvres and loops
# ----------------------------------------------------------------------------------------
def _zero(t):
    return np.zeros_like(np.asarray(t, dtype=float))


@dataclass(frozen=True)
class JsbsimManoeuvre:
    """Commands to the inner loops as time functions (s -> rad/s; m/s for ``airspeed``, an
    increment on the trim airspeed).

    ``bank`` (optional, s -> rad): a bank-angle command; when given, the roll-rate demand
    becomes ``roll_rate(t) + k_phi (bank(t) - phi)`` (a bank-hold term, :class:`JsbsimLoops`),
    so ``roll_rate`` is then the feed forward (the rate of the bank command).
    ``altitude_hold``: add ``k_h (h_0 - h) - k_hdot h_dot`` to the pitch-rate command, holding
    the trim altitude ``h_0``.  Both default off (the thesis's manoeuvres).  ``duration``: the
    length flown when :func:`fly_jsbsim` is given none (s).
    """

    name: str
    description: str
    pitch_rate: Callable[[np.ndarray], np.ndarray] = _zero
    roll_rate: Callable[[np.ndarray], np.ndarray] = _zero
    airspeed: Callable[[np.ndarray], np.ndarray] = _zero
    bank: Callable[[np.ndarray], np.ndarray] | None = None
    altitude_hold: bool = False
    duration: float = 10.0


def _p1_q(t):
    return 20.0 * DEG * pulse(t, 1.0, 2.6) - 8.0 * DEG * pulse(t, 4.5, 6.1)


def _p2_p(t):
    return 22.0 * DEG * pulse(t, 1.0, 2.8) - 22.0 * DEG * pulse(t, 5.0, 6.8)


def _p3_q(t):
    return 19.0 * DEG * pulse(t, 1.0, 2.6) - 8.0 * DEG * pulse(t, 4.5, 6.1)


def _p3_p(t):
    return 22.0 * DEG * pulse(t, 1.0, 2.8) - 22.0 * DEG * pulse(t, 5.5, 7.3)


#: Angle of attack per g of the f16 at the trim condition (rad), for the alpha-rate term of the
#: turns' pitch-rate command (measured: 4.9 deg in trim at 1 g, 10.6 deg in the 2 g turn).
F16_ALPHA_PER_G = 5.6 * DEG


def _turn_manoeuvre(bank_deg: float) -> JsbsimManoeuvre:
    """The level coordinated turn of :data:`dualarc.plant.scenarios.SCENARIOS` ``turn60`` /
    ``turn30`` on the f16: the same bank, roll-rate and pitch-rate command profiles."""
    turn = TurnProfile(bank_deg * DEG, VT_KTS * KT, 0.0, F16_ALPHA_PER_G, 0.0, 0.0)
    return JsbsimManoeuvre(
        f"turn{bank_deg:g}",
        f"Level coordinated turn at {bank_deg:g} deg of bank on JSBSim's f16: {TURN_START:g} s "
        f"straight and level, roll right over {TURN_RAMP:g} s (bank hold on the roll-rate "
        f"loop), hold {TURN_HOLD:g} s (pitch-rate command of the level turn, altitude hold, "
        f"turn coordination), roll out over {TURN_RAMP:g} s, wings level to "
        f"{TURN_DURATION:g} s",
        pitch_rate=turn.q, roll_rate=turn.p, bank=turn.phi, altitude_hold=True,
        duration=TURN_DURATION)


MANOEUVRES: dict[str, JsbsimManoeuvre] = {
    "phase1": JsbsimManoeuvre(
        "phase1", "Phase I on JSBSim's f16: pitch-rate pull-up then push-over (elevator)",
        pitch_rate=_p1_q),
    "phase2": JsbsimManoeuvre(
        "phase2", "Phase II on JSBSim's f16: roll right and back (aileron, rudder on sideslip)",
        roll_rate=_p2_p),
    "phase3": JsbsimManoeuvre(
        "phase3", "Phase III on JSBSim's f16: pull-up with roll right, push-over with roll back",
        pitch_rate=_p3_q, roll_rate=_p3_p),
    "turn60": _turn_manoeuvre(60.0),
    "turn30": _turn_manoeuvre(30.0),
}


@dataclass(frozen=True)
class JsbsimLoops:
    """Gains of the inner loops on JSBSim's normalised commands (tuned for the f16 at 300 kt,
    20,000 ft).  Units: command per rad/s (``k_q``, ``k_p``, ``k_pff``), per rad (``k_qi``,
    ``k_pi``: integral of the rate error; ``k_beta``), per m/s (``k_v``) and per m (``k_vi``).

    ``elevator-cmd = -(k_q e_q + k_qi int e_q)``, ``e_q = q_cmd - q`` (negative is nose up);
    ``aileron-cmd = k_pff p_cmd + k_p e_p + k_pi int e_p``;
    ``rudder-cmd = -(k_rff r_c + k_beta beta + k_betai int beta)`` with the turn-coordination
    rate ``r_c = g sin(phi) cos(theta) / V + p tan(alpha)`` (``k_rff = 100`` cancels the f16
    yaw damper's ``fcs/yaw-rate-norm = 100 r`` for that part of the yaw rate; the f16's rudder
    command passes through that damper at a gain of about 0.1, hence the large gains), clipped
    to ``+-rudder_limit``; ``throttle-cmd = trim + k_v e_V + k_vi int e_V``; the others clipped
    to [-1, 1] ([0, 1] for the throttle).  With a bank command (:class:`JsbsimManoeuvre`) the
    roll-rate demand is ``p_cmd + k_phi (phi_cmd - phi)`` (``k_phi`` in 1/s); with altitude
    hold the pitch-rate demand is ``q_cmd + k_h (h_0 - h) - k_hdot h_dot`` (``k_h`` in rad/s
    per m, ``k_hdot`` in rad/s per m/s).
    """

    k_q: float = 4.0
    k_qi: float = 8.0
    k_p: float = 0.4
    k_pi: float = 0.8
    k_pff: float = 0.33
    k_beta: float = 20.0
    k_betai: float = 20.0
    k_rff: float = 100.0
    rudder_limit: float = 5.0
    k_v: float = 0.05
    k_vi: float = 0.01
    k_phi: float = 2.0
    k_h: float = 1.0e-3
    k_hdot: float = 5.0e-3


# ----------------------------------------------------------------------------------------
# one run
# ----------------------------------------------------------------------------------------
def _trimmed(jsbsim, model: str, dt: float):
    with quiet_jsbsim():
        fdm = jsbsim.FGFDMExec(jsbsim.get_default_root_dir())
    fdm.set_debug_level(0)
    if not fdm.load_model(model):
        raise RuntimeError(f"JSBSim could not load the model {model!r}")
    fdm.set_dt(dt)
    for name, value in INTEGRATORS.items():
        fdm[f"simulation/integrator/{name}"] = value
    catalog = fdm.query_property_catalog("fcs/fbw-override")
    has_fbw = "fcs/fbw-override" in catalog
    if has_fbw:
        fdm["fcs/fbw-override"] = 1  # open-loop elevator (see the module docstring)
    fdm["ic/h-sl-ft"] = ALTITUDE_FT
    fdm["ic/vt-kts"] = VT_KTS
    fdm["ic/gamma-deg"] = 0.0
    fdm["ic/phi-deg"] = 0.0
    fdm["ic/beta-deg"] = 0.0
    fdm["ic/psi-true-deg"] = 0.0
    fdm["ic/lat-geod-deg"] = 0.0
    fdm["ic/long-gc-deg"] = 0.0
    if not fdm.run_ic():
        raise RuntimeError("JSBSim run_ic() failed")
    fdm["propulsion/set-running"] = -1
    try:
        fdm["simulation/do_simple_trim"] = 1  # full longitudinal trim
    except jsbsim.TrimFailureError as exc:
        raise RuntimeError(
            f"JSBSim could not trim {model!r} at {VT_KTS:g} kt, {ALTITUDE_FT:,.0f} ft: {exc}"
        ) from exc
    if fdm["simulation/trim-completed"] != 1:
        raise RuntimeError(f"JSBSim trim of {model!r} did not report completion")
    return fdm, has_fbw


def _manoeuvre(scenario: str | JsbsimManoeuvre) -> JsbsimManoeuvre:
    if isinstance(scenario, JsbsimManoeuvre):
        return scenario
    return MANOEUVRES[choice("scenario", scenario, tuple(MANOEUVRES))]


def fly_jsbsim_raw(
    scenario: str | JsbsimManoeuvre = "phase3",
    *,
    turbulence: str | None = None,
    seed: int | None = None,
    duration: float | None = None,
    dt: float = 0.01,
    model: str = "f16",
    loops: JsbsimLoops | None = None,
) -> dict[str, Any]:
    """Fly one run and return JSBSim's own record: every property of ``_PROPS`` (JSBSim units)
    as a ``(N,)`` array keyed by its short name, ``nx_next|ny_next|nz_next`` (the load factors
    read one step later, i.e. belonging to each sample), ``stick`` (N, 4) and ``cmd`` (N, 4)
    (pitch rate, roll rate, airspeed, bank), ``trim`` and ``info``.  ``N = round(duration /
    dt) + 1`` samples from the trimmed state at ``t = 0``; ``duration`` defaults to the
    manoeuvre's (10 s for the thesis's, 100 s for the turns).
    """
    jsbsim = _import_jsbsim()
    man = _manoeuvre(scenario)
    duration = positive("duration", man.duration if duration is None else duration, unit="s")
    dt = positive("dt", dt, unit="s")
    loops = loops or JsbsimLoops()
    if turbulence is not None:
        choice("turbulence", turbulence, tuple(SEVERITY))
    n = round(duration / dt) + 1
    if n < 2:
        raise ValueError("argument 'duration' must span at least one step of 'dt'")

    fdm, has_fbw = _trimmed(jsbsim, model, dt)
    props = _resolve_properties(fdm)
    engines = props.pop("_engines")
    trim = _trim_values(fdm, engines, has_fbw)
    if turbulence is not None:
        if seed is None:
            raise ValueError("argument 'seed' is required with turbulence")
        _switch_turbulence_on(fdm, turbulence, int(seed))
    t = np.arange(n) * dt
    cmd = _commands(man, t, fdm["velocities/vt-fps"] * FT)
    keys = list(props)
    ctl = _InnerLoops(man, loops, keys, cmd, dt, fdm["fcs/throttle-cmd-norm"],
                      fdm["position/h-sl-ft"] * FT)
    rec, thrust, stick = _fly_steps(fdm, [props[k] for k in keys], engines, ctl, n)
    raw: dict[str, Any] = {key: rec[:n, j].copy() for j, key in enumerate(keys)}
    raw["thrust_lbs"] = thrust[:n].copy()
    for key in ("nx", "ny", "nz"):
        raw[f"{key}_next"] = rec[1:, keys.index(key)].copy()
    raw.update(
        time=t, stick=stick, cmd=cmd, trim=trim,
        info={
            "model": model,
            "jsbsim_version": getattr(jsbsim, "__version__", "unknown"),
            "fbw_override": 1 if has_fbw else None,
            "seed": None if turbulence is None else int(seed),
            "turbulence": turbulence,
            "sim_time_end_s": float(rec[n - 1, keys.index("t")]),
            "properties": {**props, "thrust_lbs": " + ".join(engines)},
        },
    )
    return raw


def _trim_values(fdm: Any, engines: list[str], has_fbw: bool) -> dict[str, Any]:
    """The trimmed state's angles, commands, thrust, load factor, airspeed and altitude."""
    return {
        "alpha_deg": fdm["aero/alpha-deg"],
        "theta_deg": fdm["attitude/theta-deg"],
        "elevator_deg": fdm["fcs/elevator-pos-deg"],
        "pitch_trim_cmd_norm": fdm["fcs/pitch-trim-cmd-norm"],
        "throttle_cmd_norm": fdm["fcs/throttle-cmd-norm"],
        "thrust_n": sum(fdm[e] for e in engines) * LBF,
        "nz": fdm["accelerations/Nz"],
        "airspeed_kt": fdm["velocities/vt-fps"] / KTS_TO_FPS,
        "altitude_ft": fdm["position/h-sl-ft"],
        "flap_scheduled_tef_deg": fdm["fcs/tef-pos-rad"] / DEG if has_fbw else None,
    }


def _switch_turbulence_on(fdm: Any, turbulence: str, seed: int) -> None:
    """JSBSim's Milspec (MIL-F-8785C) turbulence at the level ``turbulence``, seeded."""
    fdm["atmosphere/randomseed"] = seed
    fdm["atmosphere/turb-type"] = 3  # Milspec (MIL-F-8785C)
    fdm["atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps"] = (
        W20_KTS[turbulence] * KTS_TO_FPS)
    fdm["atmosphere/turbulence/milspec/severity"] = SEVERITY[turbulence]


def _commands(man: JsbsimManoeuvre, t: np.ndarray, v_trim: float) -> np.ndarray:
    """The inner loops' commands (N, 4) on the grid ``t``: pitch rate, roll rate, airspeed
    (the trim airspeed ``v_trim`` plus the manoeuvre's increment) and bank (0 without)."""
    n = t.size
    q_cmd = np.asarray(man.pitch_rate(t), dtype=float) * np.ones(n)
    p_cmd = np.asarray(man.roll_rate(t), dtype=float) * np.ones(n)
    v_cmd = v_trim + np.asarray(man.airspeed(t), dtype=float) * np.ones(n)
    phi_cmd = (np.zeros(n) if man.bank is None
               else np.asarray(man.bank(t), dtype=float) * np.ones(n))
    return np.stack([q_cmd, p_cmd, v_cmd, phi_cmd], axis=-1)


class _InnerLoops:
    """The inner loops of :class:`JsbsimLoops` on JSBSim's normalised commands, with their
    integrators; ``keys``: the record's columns (the short names of ``_PROPS``)."""

    def __init__(self, man: JsbsimManoeuvre, loops: JsbsimLoops, keys: list[str],
                 cmd: np.ndarray, dt: float, thr0: float, h0: float) -> None:
        self.man, self.loops, self.dt, self.thr0, self.h0 = man, loops, dt, thr0, h0
        self.q_cmd, self.p_cmd, self.v_cmd, self.phi_cmd = (cmd[:, j] for j in range(4))
        self.i_q = self.i_p = self.i_v = self.i_b = 0.0
        self.i_q_ix, self.i_p_ix, self.i_vt = keys.index("q"), keys.index("p"), keys.index("vt")
        self.i_beta, self.i_phi = keys.index("beta"), keys.index("phi")
        self.i_theta, self.i_alpha = keys.index("theta"), keys.index("alpha")
        self.i_h, self.i_vd = keys.index("h_ft"), keys.index("vd")

    def stick(self, k: int, row: np.ndarray) -> tuple[float, float, float, float]:
        """Elevator, aileron, rudder and throttle commands at ``t_k`` from the record's row
        ``row`` (held over the next step)."""
        loops, dt = self.loops, self.dt
        q_c = self.q_cmd[k]
        if self.man.altitude_hold:  # altitude hold: h_dot = -v_down
            q_c += loops.k_h * (self.h0 - row[self.i_h] * FT) + loops.k_hdot * row[self.i_vd] * FT
        p_c = self.p_cmd[k]
        if self.man.bank is not None:
            p_c += loops.k_phi * (self.phi_cmd[k] - row[self.i_phi])
        e_q = q_c - row[self.i_q_ix]
        e_p = p_c - row[self.i_p_ix]
        e_v = self.v_cmd[k] - row[self.i_vt] * FT
        self.i_q += e_q * dt
        self.i_p += e_p * dt
        self.i_v += e_v * dt
        elev = float(np.clip(-(loops.k_q * e_q + loops.k_qi * self.i_q), -1.0, 1.0))
        ail = float(np.clip(loops.k_pff * p_c + loops.k_p * e_p + loops.k_pi * self.i_p,
                            -1.0, 1.0))
        self.i_b += row[self.i_beta] * dt
        # turn coordination: cancel the f16 yaw damper's response to the yaw rate of a
        # coordinated turn and of a roll about the velocity vector,
        # r_c = g sin(phi) cos(theta) / V + p tan(alpha)
        r_c = (G0 * np.sin(row[self.i_phi]) * np.cos(row[self.i_theta])
               / max(row[self.i_vt] * FT, 1.0) + row[self.i_p_ix] * np.tan(row[self.i_alpha]))
        rud = float(np.clip(-(loops.k_rff * r_c + loops.k_beta * row[self.i_beta]
                              + loops.k_betai * self.i_b), -loops.rudder_limit,
                            loops.rudder_limit))
        thr = float(np.clip(self.thr0 + loops.k_v * e_v + loops.k_vi * self.i_v, 0.0, 1.0))
        return elev, ail, rud, thr


def _fly_steps(fdm: Any, names: list[str], engines: list[str], ctl: _InnerLoops,
               n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Step JSBSim ``n`` times from the trim, the inner loops ``ctl`` closed at every sample:
    the properties ``names`` (n + 1, len(names)) read at every sample (one more than ``n``:
    it supplies the lagged load factors of the last), the engines' thrust (n + 1,) and the
    stick commands (n, 4)."""
    rec = np.empty((n + 1, len(names)))
    thrust = np.empty(n + 1)
    stick = np.empty((n, 4))
    get = fdm.get_property_value
    for k in range(n + 1):
        if k > 0:
            fdm.run()
        row = rec[k]
        for j, name in enumerate(names):
            row[j] = get(name)
        thrust[k] = sum(get(e) for e in engines)
        if k == n:
            break  # the extra step only supplies the lagged load factors of the last sample
        stick[k] = ctl.stick(k, row)
        for prop, value in zip(STICK_COMMANDS, stick[k], strict=True):
            fdm[prop] = value
    return rec, thrust, stick


# ----------------------------------------------------------------------------------------
# the Trajectory
# ----------------------------------------------------------------------------------------
def _record(raw: dict[str, Any]) -> dict[str, np.ndarray]:
    """One run's Trajectory fields (SI) from a raw JSBSim record."""
    from ..attitude import euler_to_quat, quat_normalize, quat_to_dcm, quat_to_euler

    quat = quat_normalize(euler_to_quat(raw["phi"], raw["theta"], raw["psi"]))
    quat = np.where(quat[..., :1] < 0.0, -quat, quat)
    R = quat_to_dcm(quat)  # body to NED
    mass = raw["mass_slugs"] * SLUG
    f = np.stack([raw["fx_lbs"], raw["fy_lbs"], raw["fz_lbs"]], axis=-1) * LBF / mass[:, None]
    # plumb-bob gravity in NED: gravitation (down) plus the centrifugal term at the latitude
    lat = raw["lat"]
    rad = raw["radius_ft"] * FT
    cen = EARTH_RATE**2 * rad * np.cos(lat)
    g_ned = np.stack([-cen * np.sin(lat), np.zeros_like(lat),
                      raw["gravity_fps2"] * FT - cen * np.cos(lat)], axis=-1)
    g_body = np.einsum("nji,nj->ni", R, g_ned)
    turb_ned = np.stack([raw["turb_n"], raw["turb_e"], raw["turb_d"]], axis=-1) * FT
    gust_body = np.einsum("nji,nj->ni", R, turb_ned)
    pos = np.stack([raw["n_ft"] - raw["n_ft"][0], raw["e_ft"] - raw["e_ft"][0],
                    -(raw["h_ft"] - raw["h_ft"][0])], axis=-1) * FT
    return {
        "position_ned": pos,
        "velocity_ned": np.stack([raw["vn"], raw["ve"], raw["vd"]], axis=-1) * FT,
        "velocity_body": np.stack([raw["u"], raw["v"], raw["w"]], axis=-1) * FT,
        "quaternion": quat,
        "euler": quat_to_euler(quat),
        "omega": np.stack([raw["p"], raw["q"], raw["r"]], axis=-1),
        "omega_dot": np.stack([raw["pdot"], raw["qdot"], raw["rdot"]], axis=-1),
        "specific_force": f,
        "acceleration_body": f + g_body,
        "airspeed": raw["vt"] * FT,
        "alpha": raw["alpha"].copy(),
        "beta": raw["beta"].copy(),
        "alpha_dot": raw["alphadot"].copy(),
        "gust_velocity": gust_body,
        "gust_rates": np.stack([raw["p_turb"], raw["q_turb"], raw["r_turb"]], axis=-1),
        "controls": np.stack([raw["elevator"], -raw["aileron"], raw["rudder"], raw["flap"],
                              raw["thrust_lbs"] * LBF], axis=-1),
        "commands": raw["cmd"],
    }


def fly_jsbsim(
    scenario: str | JsbsimManoeuvre = "phase3",
    *,
    turbulence: str | None = None,
    rng: np.random.Generator | None = None,
    batch: int = 1,
    duration: float | None = None,
    dt: float = 0.01,
    model: str = "f16",
) -> Trajectory:
    """Fly JSBSim's ``model`` (default the f16) through a thesis manoeuvre; return its truth
    record as a :class:`~dualarc.trajectory.Trajectory` (see the module docstring).

    ``scenario``: ``"phase1"``, ``"phase2"``, ``"phase3"``, ``"turn60"``, ``"turn30"`` or a
    :class:`JsbsimManoeuvre`.  ``duration`` (s): by default the manoeuvre's own (10 s for the
    thesis's three, 100 s for the turns).
    ``turbulence``: ``None`` (calm), ``"light"``, ``"moderate"`` or ``"severe"`` (JSBSim's
    Milspec model, switched on after trim); then ``rng`` (a ``numpy.random.Generator``) is
    required and draws one JSBSim seed per run.  ``batch``: independent runs stacked (in calm
    air they are identical, so one is flown and repeated).  ``dt``: JSBSim's integration step
    and the record's sample interval (default 0.01 s).  The inner-loop gains are tuned for the
    f16; another model is loaded and trimmed the same way but may need its own
    :class:`JsbsimLoops` (:func:`fly_jsbsim_raw`).
    """
    man = _manoeuvre(scenario)
    if isinstance(batch, bool) or not isinstance(batch, (int, np.integer)) or batch < 1:
        raise ValueError(f"argument 'batch' must be an integer >= 1; got {batch!r}")
    batch = int(batch)
    turbulence, seeds = _run_seeds(turbulence, rng, batch)
    loops = JsbsimLoops()
    raws = [fly_jsbsim_raw(man, turbulence=turbulence, seed=s, duration=duration, dt=dt,
                           model=model, loops=loops) for s in seeds]
    recs = [_record(r) for r in raws]
    if turbulence is None and batch > 1:
        recs = recs * batch
    fields_ = {k: np.stack([r[k] for r in recs]) for k in recs[0]}
    meta = _metadata(man, model, dt, raws, turbulence, seeds, batch, loops)
    meta["gravity_m_s2"] = float(np.mean(np.linalg.norm(
        fields_["acceleration_body"] - fields_["specific_force"], axis=-1)))
    meta.update(_NOTES, diverged_runs=[])
    return Trajectory(time=raws[0]["time"], metadata=meta, **fields_)


def _run_seeds(turbulence: Any, rng: np.random.Generator | None,
               batch: int) -> tuple[str | None, list[int | None]]:
    """The turbulence level (``True``: severe, ``False``: calm) and one JSBSim seed per run
    drawn from ``rng`` (``[None]`` in calm air: one run flown)."""
    if turbulence is False:
        turbulence = None
    if turbulence is True:
        turbulence = "severe"
    if turbulence is None:
        return None, [None]
    choice("turbulence", turbulence, tuple(SEVERITY))
    if rng is None:
        raise ValueError(
            "argument 'rng' must be a numpy.random.Generator when turbulence is on "
            "(e.g. numpy.random.default_rng(seed))"
        )
    generator("rng", rng)
    return turbulence, [int(s) for s in rng.integers(1, 2**31 - 1, size=batch)]


def _metadata(man: JsbsimManoeuvre, model: str, dt: float, raws: list[dict[str, Any]],
              turbulence: str | None, seeds: list[int | None], batch: int,
              loops: JsbsimLoops) -> dict[str, Any]:
    """The trajectory's metadata (the notes and the gravity aside) from the runs' raw
    records."""
    stick = np.stack([r["stick"] for r in raws] * (batch if turbulence is None else 1))
    check = max(
        float(np.max(np.abs(_record(r)["specific_force"]
                            - G0 * np.stack([r["nx_next"], r["ny_next"], -r["nz_next"]], -1))))
        for r in raws)
    info = raws[0]["info"]
    return {
        "plant": "jsbsim",
        "scenario": man.name,
        "description": man.description,
        "model": model,
        "jsbsim_version": info["jsbsim_version"],
        "dt": dt,
        "duration": float(raws[0]["time"][-1]),
        "condition": {"airspeed_kt": VT_KTS, "altitude_ft": ALTITUDE_FT,
                      "latitude_deg": 0.0, "heading_deg": 0.0},
        "trim": raws[0]["trim"],
        "fbw_override": info["fbw_override"],
        "turbulence": None if turbulence is None else {
            "model": "jsbsim-milspec", "level": turbulence, "turb_type": 3,
            "severity": SEVERITY[turbulence], "windspeed_at_20ft_kt": W20_KTS[turbulence]},
        "seeds": seeds * batch if turbulence is None else seeds,
        "integrators": dict(INTEGRATORS),
        "control_law": asdict(loops),
        "stick_commands": stick,
        "stick_command_names": list(STICK_COMMANDS),
        "load_factor_check_m_s2": check,
    }


#: The notes of a JSBSim trajectory's metadata: how its record maps onto the project's.
_NOTES = {
    "earth": "JSBSim models a rotating WGS84 Earth (J2 gravity, Coriolis, centrifugal); "
             "the record maps it onto the project's flat Earth: positions from the start, "
             "Earth-relative rates and velocities, acceleration_body = f + local plumb-bob "
             "gravity (Coriolis, <= 0.023 m/s^2, omitted)",
    "controls_note": "elevator fcs/elevator-pos-rad, aileron -fcs/aileron-pos-rad (project "
                     "sign), rudder fcs/rudder-pos-rad, flap fcs/flaperon-mix-rad, thrust "
                     "propulsion/engine/thrust-lbs",
    "commands_note": "pitch-rate and roll-rate commands of the inner loops (rad/s), "
                     "airspeed command (m/s), bank command (rad; 0 without a bank "
                     "command); the bank-hold and altitude-hold terms are not included",
}
