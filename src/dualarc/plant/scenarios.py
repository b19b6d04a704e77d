"""The thesis's manoeuvres as named, documented configurations (Sections 3.1, 4.1, 4.2).

The control histories of the thesis survive only as lost figures; the text fixes the envelope
(docs/plant.md): 10 s from trim at 300 kt and 20,000 ft, peak pitch rate about
20 deg/s (largest pitch change per 0.01 s step 0.1985 deg), peak roll rate about 22 deg/s
(0.2206 deg per step), loads up to about 3.5 g, turbulence peaks of 50-60 ft/s.  The
scenarios below reach that envelope with simple inner loops (:class:`ControlLaw`) driven by
smooth command pulses, so the peaks are repeatable across turbulence seeds.  Both the commands
and the resulting surface deflections are recorded in the trajectory.

=============  =========================================================================
name           manoeuvre
=============  =========================================================================
``phase1``     longitudinal: pitch-rate pull (21.6 deg/s command, 1.0-2.8 s) then a
               push (-10 deg/s, 4.5-6.3 s) on the elevator.
``phase2``     transverse: roll-rate pulse right (22 deg/s, 1.0-2.8 s) and back left
               (5.0-6.8 s) on the ailerons, the rudder suppressing sideslip.
``phase3``     combined: the Phase I pitch commands (21 deg/s pull) together with the
               roll-rate pulses of Phase II (right at 1.0-2.8 s, left at 5.5-7.3 s).
``turn60``     sustained level coordinated turn, 100 s: 20 s straight and level, roll
               right into 60 deg of bank (raised-cosine bank command over 20-25 s), hold
               the level turn (2 g) to 85 s, roll out over 85-90 s, 10 s wings level.
``turn30``     the same with 30 deg of bank (1.15 g).
=============  =========================================================================

Every scenario flies with the same stability augmentation on all axes: the pitch-rate loop
on the elevator, the roll-rate loop on the ailerons, sideslip suppression and a yaw damper on
the rudder, and airspeed hold on thrust.  The manoeuvre is commanded only on the axes the
thesis names (Phase I elevator, Phase II aileron and rudder, Phase III both); on the other axes
the loops hold zero rate, which keeps the lightly damped short period (damping ratio 0.13 for
the published set) from ringing at 40 deg/s in severe turbulence.

The banked turns (``turn60``, ``turn30``) are the case where the specific force stays on body
z while the aircraft is banked (an accelerometer-only attitude filter then loses roll).  They
fly on the bank loop (the roll-rate loop with ``k_phi (phi_cmd - phi)`` added, the rate of the
bank command fed forward as roll-rate command) and a pitch-rate command of the level turn,
``q_cmd = (g / V) sin(phi_cmd) tan(phi_cmd)`` (``cos(theta)`` taken as 1; theta stays within
4 deg) plus the rate of the angle of attack the growing load factor needs; the altitude loop of
:class:`ControlLaw` adds ``k_h (h_0 - h) - k_hdot h_dot`` to that command.  The steady elevator
and thrust (drag) increments of the load factor ``1 / cos(phi_cmd)`` of the linear
aerodynamic model are fed forward, and so is a rudder ``-k_r (g / V) sin(phi_cmd)`` that
cancels the yaw damper's opposition to the turn's steady yaw rate; the loops (sideslip
suppression, airspeed hold on thrust) trim the remainder.  The feed forwards are computed for
the thesis aircraft at the scenario's flight condition; with another aircraft the loops take up
the difference.

Turbulence (``turbulence=True`` or a :class:`TurbulenceConfig`): MIL-F-8785C von Karman forms
of thesis Table 3.2, severe (probability of exceedance 1e-5), scale length 2500 ft.

Users define their own with :class:`Scenario` (any inputs as time functions, any duration).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..trajectory import Trajectory
from ..units import DEG, FT, G0
from ..validation import choice, generator, positive
from .aircraft import THESIS_AIRCRAFT, AircraftParameters
from .simulate import ControlLaw, FlightCondition, Inputs, TrimResult, simulate, trim

__all__ = ["SCENARIOS", "Scenario", "TurnProfile", "get_scenario", "pulse", "run_scenario"]

#: Default turbulence scale length of the thesis (Table 3.3), m.
THESIS_SCALE_LENGTH = 2500.0 * FT


def pulse(t: np.ndarray, start: float, end: float, ramp: float = 0.3) -> np.ndarray:
    """Smooth unit pulse: raised-cosine ramps of ``ramp`` s up at ``start`` and down to 0 at
    ``end`` (flat top in between)."""
    t = np.asarray(t, dtype=float)
    up = np.clip((t - start) / ramp, 0.0, 1.0)
    down = np.clip((end - t) / ramp, 0.0, 1.0)
    return 0.5 - 0.5 * np.cos(np.pi * np.minimum(up, down))


@dataclass(frozen=True)
class Scenario:
    """A manoeuvre: inputs as time functions, control law, duration and flight condition."""

    name: str
    description: str
    inputs: Inputs
    duration: float = 10.0
    dt: float = 0.01
    law: ControlLaw = field(default_factory=ControlLaw)
    condition: FlightCondition = field(default_factory=FlightCondition)

    def __post_init__(self) -> None:
        positive("duration", self.duration, unit="s")
        positive("dt", self.dt, unit="s")

    def with_options(self, **changes: Any) -> Scenario:
        """A copy with fields replaced (e.g. ``duration=50.0``)."""
        return replace(self, **changes)


def _phase1_q(t):
    return 21.6 * DEG * pulse(t, 1.0, 2.8) - 10.0 * DEG * pulse(t, 4.5, 6.3)


def _phase2_p(t):
    return 22.0 * DEG * pulse(t, 1.0, 2.8) - 22.0 * DEG * pulse(t, 5.0, 6.8)


def _phase3_q(t):
    return 21.0 * DEG * pulse(t, 1.0, 2.8) - 10.0 * DEG * pulse(t, 4.5, 6.3)


def _phase3_p(t):
    return 22.0 * DEG * pulse(t, 1.0, 2.8) - 22.0 * DEG * pulse(t, 5.5, 7.3)


_GAINS = ControlLaw(k_q=3.0, k_qi=6.0, k_p=1.0, k_pi=2.0)
_ALL_LOOPS = ("pitch", "roll", "yaw", "speed")

#: Banked turns: lead-in, bank ramp, hold and level-out times (s).
TURN_START = 20.0
TURN_RAMP = 5.0
TURN_HOLD = 60.0
TURN_DURATION = 100.0


def _pulse_rate(t: np.ndarray, start: float, end: float, ramp: float = 0.3) -> np.ndarray:
    """Time derivative of :func:`pulse` (1/s)."""
    t = np.asarray(t, dtype=float)
    w = np.pi / (2.0 * ramp)
    up = (t > start) & (t < start + ramp)
    down = (t > end - ramp) & (t < end)
    return (np.where(up, w * np.sin(np.pi * (t - start) / ramp), 0.0)
            - np.where(down, w * np.sin(np.pi * (end - t) / ramp), 0.0))


@dataclass(frozen=True)
class TurnProfile:
    """Command and feed-forward profiles of a level coordinated turn at ``bank`` (rad).

    ``v``: airspeed (m/s); ``k_r``: the yaw-damper gain to cancel; ``alpha_per_g``,
    ``elevator_per_g`` (rad) and ``drag_per_g`` (N): the steady changes per g of load factor of
    the linear aerodynamic model (:func:`_per_g`), fed forward so that the loops only trim the
    remainder.
    """

    bank: float
    v: float
    k_r: float
    alpha_per_g: float
    elevator_per_g: float
    drag_per_g: float

    @property
    def _end(self) -> float:
        return TURN_START + 2.0 * TURN_RAMP + TURN_HOLD

    def phi(self, t: np.ndarray | float) -> np.ndarray:
        """Bank command: raised-cosine ramps over TURN_RAMP s."""
        return self.bank * pulse(t, TURN_START, self._end, ramp=TURN_RAMP)

    def p(self, t: np.ndarray | float) -> np.ndarray:
        """Roll-rate feed forward: the rate of the bank command."""
        return self.bank * _pulse_rate(t, TURN_START, self._end, ramp=TURN_RAMP)

    def extra_g(self, t: np.ndarray | float) -> np.ndarray:
        """Load factor of the level turn less 1: ``1 / cos(phi) - 1``."""
        return 1.0 / np.cos(self.phi(t)) - 1.0

    def q(self, t: np.ndarray | float) -> np.ndarray:
        """Pitch-rate command: ``q = (g / V) sin(phi) tan(phi)`` of the steady level turn
        (``psi_dot sin(phi) cos(theta)`` with ``psi_dot = g tan(phi) / V``, ``cos(theta)``
        taken as 1) plus the rate of the angle of attack the growing load factor needs."""
        phi = self.phi(t)
        n_dot = np.sin(phi) / np.cos(phi) ** 2 * self.p(t)
        return G0 / self.v * np.sin(phi) * np.tan(phi) + self.alpha_per_g * n_dot

    def elevator(self, t: np.ndarray | float) -> np.ndarray:
        """Elevator feed forward (rad): the steady elevator of the turn's extra load factor."""
        return self.elevator_per_g * self.extra_g(t)

    def thrust(self, t: np.ndarray | float) -> np.ndarray:
        """Thrust feed forward (N): the drag of the turn's extra load factor."""
        return self.drag_per_g * self.extra_g(t)

    def rudder(self, t: np.ndarray | float) -> np.ndarray:
        """Cancels the yaw damper's ``k_r r`` on the turn's yaw rate ``(g / V) sin(phi)``."""
        return -self.k_r * G0 / self.v * np.sin(self.phi(t))


def _per_g(aircraft: AircraftParameters, cond: FlightCondition) -> tuple[float, float, float]:
    """Steady angle-of-attack (rad), elevator (rad) and drag (N) increments per g of load
    factor of the linear aerodynamic model at ``cond`` (pitching moment balanced by the
    elevator; rate terms neglected)."""
    a = aircraft.aero
    qs = 0.5 * cond.rho * cond.airspeed**2 * aircraft.wing_area
    cl_per_g = aircraft.mass * cond.gravity / qs
    alpha = cl_per_g / (a.CLalpha - a.CLde * a.Cmalpha / a.Cmde)
    elevator = -a.Cmalpha * alpha / a.Cmde
    drag = qs * (a.CDalpha * alpha + a.CDde * elevator)
    return alpha, elevator, drag


def _turn_scenario(bank_deg: float) -> Scenario:
    cond = FlightCondition()
    turn = TurnProfile(bank_deg * DEG, cond.airspeed, _GAINS.k_r, *_per_g(THESIS_AIRCRAFT, cond))
    return Scenario(
        f"turn{bank_deg:g}",
        f"Level coordinated turn at {bank_deg:g} deg of bank: {TURN_START:g} s straight and "
        f"level, roll right over {TURN_RAMP:g} s (bank loop), hold {TURN_HOLD:g} s "
        f"(pitch-rate command of the level turn, altitude hold, sideslip suppression, airspeed "
        f"hold), roll out over {TURN_RAMP:g} s, wings level to {TURN_DURATION:g} s",
        Inputs(pitch_rate=turn.q, roll_rate=turn.p, bank=turn.phi, rudder=turn.rudder,
               elevator=turn.elevator, thrust=turn.thrust,
               loops=(*_ALL_LOOPS, "bank", "altitude")),
        duration=TURN_DURATION,
        law=_GAINS,
        condition=cond,
    )


SCENARIOS: dict[str, Scenario] = {
    "phase1": Scenario(
        "phase1",
        "Phase I, longitudinal manoeuvre: elevator pull-up and push-over (pitch-rate loop)",
        Inputs(pitch_rate=_phase1_q, loops=_ALL_LOOPS),
        law=_GAINS,
    ),
    "phase2": Scenario(
        "phase2",
        "Phase II, transverse manoeuvre: aileron roll right and back, rudder sideslip "
        "suppression and yaw damping",
        Inputs(roll_rate=_phase2_p, loops=_ALL_LOOPS),
        law=_GAINS,
    ),
    "phase3": Scenario(
        "phase3",
        "Phase III, combined longitudinal/transverse manoeuvre: pull-up with roll right, "
        "push-over with roll back",
        Inputs(pitch_rate=_phase3_q, roll_rate=_phase3_p, loops=_ALL_LOOPS),
        law=_GAINS,
    ),
    "turn60": _turn_scenario(60.0),
    "turn30": _turn_scenario(30.0),
}


def get_scenario(name: str | Scenario) -> Scenario:
    """Look up a named scenario (``phase1``, ``phase2``, ``phase3``, ``turn60``, ``turn30``)
    or pass one through."""
    if isinstance(name, Scenario):
        return name
    return SCENARIOS[choice("scenario", name, tuple(SCENARIOS))]


def _turbulence_config(turbulence: Any):
    from .turbulence import TurbulenceConfig

    if turbulence is None or turbulence is False:
        return None
    if turbulence is True:
        return TurbulenceConfig(model="von_karman", level="severe",
                                scale_length=THESIS_SCALE_LENGTH)
    if isinstance(turbulence, str):
        return TurbulenceConfig(model="von_karman", level=turbulence,
                                scale_length=THESIS_SCALE_LENGTH)
    if isinstance(turbulence, TurbulenceConfig):
        return turbulence
    raise TypeError(
        "argument 'turbulence' must be None/False, True, a level name ('light', 'moderate', "
        f"'severe') or a TurbulenceConfig; got {turbulence!r}"
    )


def _gusts(sc: Scenario, cfg: Any, rng: np.random.Generator | None, batch: int | None,
           aircraft: AircraftParameters) -> Any:
    """The gust records of the scenario's flight in the turbulence ``cfg`` (one per run)."""
    from .turbulence import generate_gusts

    if rng is None:
        raise ValueError(
            "argument 'rng' must be a numpy.random.Generator when turbulence is on "
            "(e.g. numpy.random.default_rng(seed))"
        )
    generator("rng", rng)
    return generate_gusts(cfg, airspeed=sc.condition.airspeed, altitude=sc.condition.altitude,
                          wingspan=aircraft.wingspan, duration=sc.duration, dt=sc.dt, rng=rng,
                          batch=batch)


def run_scenario(
    scenario: str | Scenario = "phase3",
    *,
    turbulence: Any = None,
    rng: np.random.Generator | None = None,
    batch: int | None = None,
    aircraft: AircraftParameters = THESIS_AIRCRAFT,
    trim_result: TrimResult | None = None,
    progress: Callable[[str], None] | None = None,
) -> Trajectory:
    """Fly a scenario (name or :class:`Scenario`) and return its truth record.

    ``turbulence``: ``None``/``False`` (calm), ``True`` (thesis: severe von Karman, 2500 ft),
    a level name, or a :class:`~dualarc.plant.turbulence.TurbulenceConfig`.  With turbulence a
    ``numpy.random.Generator`` is required; each run of the batch gets its own gust record.
    """
    sc = get_scenario(scenario)
    cfg = _turbulence_config(turbulence)
    gusts = None if cfg is None else _gusts(sc, cfg, rng, batch, aircraft)
    meta: dict[str, Any] = {"scenario": sc.name, "description": sc.description,
                            "turbulence": None if gusts is None else {
                                "model": cfg.model, "level": cfg.level,
                                "sigma_m_s": list(gusts.sigma),
                                "scale_length_m": list(gusts.scale_length)}}
    if progress is not None:
        progress(f"flying {sc.name} for {sc.duration:g} s")
    tr = trim_result or trim(aircraft, sc.condition)
    return simulate(
        sc.duration,
        dt=sc.dt,
        inputs=sc.inputs,
        aircraft=aircraft,
        condition=sc.condition,
        initial=tr,
        gusts=gusts,
        law=sc.law,
        batch=batch if gusts is None else None,
        metadata=meta,
    )
