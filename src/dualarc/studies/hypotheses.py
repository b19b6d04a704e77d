"""Named hypotheses of how the thesis may have run its Chapter 4 simulations, as switches.

The thesis publishes its tables but not every choice behind them.  :class:`ThesisHypotheses`
makes each plausible choice an explicit, documented field.  The default instance is the
corrected study (``dualarc study``): every field that would reproduce a *defect* (a
misprinted equation, a stale reference, a mismatched noise figure) is off, and a study run
with the default gives exactly the rows it gave before these switches existed
(``tests/test_as_published.py`` checks it bit for bit).

``dualarc study as-published-search`` sweeps these fields one table at a time
(:mod:`dualarc.studies.published_search`) and ``dualarc study --as-published`` runs, per
published table, the configuration found closest (:mod:`dualarc.studies.as_published`).

Everything these switches change is still computed with the truth fed in where the thesis
fed it (labels keep ``TRUTH-FED``); a switch never hard-codes an output.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace
from typing import Any

import numpy as np

from ..validation import choice, positive

__all__ = ["DEFAULT", "HYPOTHESIS_DOCS", "ThesisHypotheses", "delayed", "describe"]

EKF_NOISE = ("table-4.7", "matched")
EKF_MODELS = ("table-2.5", "euler-axes")
CF_TRIGGERS = ("g", "ft/s^2", "off")
DR_ATTITUDE = ("ekf", "truth")
DR_BIAS = ("ekf", "none", "truth")
DR_INPUTS = ("sensors", "truth")
DR_VELOCITY0 = ("truth", "airspeed")
DR_TRUTH = ("inertial", "air-relative")
INTEGRATORS = ("heun", "euler")
DENSITIES = ("isa", "thesis")


@dataclass(frozen=True)
class ThesisHypotheses:
    """How the thesis may have run (defaults: the corrected study).

    Array and reference
        ``reference_delay``: samples by which the true "previous attitude" reaches the array
        algorithms late (0: the current sample, which reproduces Tables 4.3/4.4 at round-off;
        1: a Simulink unit delay between the attitude and the array block, what Section 4.2.1
        says in words).  Feeds every truth-fed array output, hence the EKF, the
        complementary filter and dead reckoning.  Off (0) by default.

        ``rate_gyro_printed``: the rate-gyro imposed loading (Tables 4.1/4.2) with Eqs 4.5-4.10
        *as printed*: the minus sign in front of the rate bracket (Eqs 3.12/4.1), Eq 4.5's
        ``A_z,cg sin th_i`` where ``A_x,cg`` belongs, Eq 4.6's transverse bracket, and Eq 4.9's
        ``atan(-(A_x,cg - A_x,imp)/(A_z,cg - A_z,imp))`` = ``atan(tan th / cos ph)`` without the
        ``cos ph`` correction.  A defect: off by default (docs/thesis-deviations.md).

    Plant
        ``density``: ``"isa"`` (ISA at 20,000 ft, default) or ``"thesis"`` (Table E.7's
        0.001496 slug/ft^3, the ISA value at about 15,000 ft; a defect).

        ``sample_rate_hz``: the simulation and sensor sample rate (thesis: EKF sample time
        0.01 s, default 100 Hz).

    Sensors
        ``accel_noise_as_psd`` / ``gyro_noise_as_psd``: the published noise variances
        (0.000015 g^2, 0.15 (deg/s)^2) entered as the *noise power* of a Simulink
        Band-Limited White Noise block, whose samples then have variance power / dt: the
        per-sample standard deviation times ``1/sqrt(dt)`` (10 at 100 Hz) for the
        accelerometers (array and centre triad) / the rate gyro.  A defect: off by default.

    Thesis EKF (Table 2.5 with Table 4.7)
        ``ekf_noise``: ``"table-4.7"`` (default: the printed sigma_v = 1e-2 rad/s^0.5, 5.73 deg/s
        per sample against the simulated 0.387 deg/s, the mismatch kept as the thesis printed
        it) or ``"matched"`` (sigma_v from the simulated gyro noise).

        ``ekf_model``: ``"table-2.5"`` (default: the multiplicative EKF of Table 2.5, body-rate
        kinematics) or ``"euler-axes"`` (pitch and roll as two independent filters with
        ``theta_dot = q - b_q``, ``phi_dot = p - b_p``, dropping Eq 2.22's coupling:
        :mod:`dualarc.estimators.thesis_euler_filter`; a defect).

        ``ekf_r_scale``: factor on the measurement standard deviation of the attitude
        observation (default 1: one accelerometer's noise, 0.00387 g; the thesis gives none).

        ``ekf_bias_initial_deg_s``: where the bias estimate starts, deg/s on every axis
        (default 0; Tables 4.10-4.13 print a maximum bias error of exactly ``bias - 0.1`` at
        every bias of 1 to 10 deg/s, which a start at 0.1 deg/s gives).

    Complementary filter (Eq 4.41)
        ``cf_tau``: its time constant in s; ``None`` (default) keeps the study's ``cf_tau``
        (1 s; the thesis does not publish it).

        ``cf_trigger``: the dynamic-triggering thresholds (0.0003 g longitudinal, 0.0005 g
        transverse) read in ``"g"`` (default, as printed), in ``"ft/s^2"`` (the numbers
        applied to readings in ft/s^2: 32.17 times tighter, so the triggers almost never
        fire), or ``"off"`` (no re-initialisation).

    Dead reckoning (Eqs 4.42-4.44, 3.57)
        ``dr_attitude``: the attitude it integrates with, ``"ekf"`` (default, the thesis
        pipeline's estimate) or ``"truth"`` (TRUTH-FED).

        ``dr_bias``: the gyro correction, ``"ekf"`` (default: the EKF's bias estimate),
        ``"none"`` (the raw gyro) or ``"truth"`` (the true bias, TRUTH-FED).

        ``dr_inputs``: what it integrates, ``"sensors"`` (default: the centre accelerometers
        and the rate gyro) or ``"truth"`` (the simulator's noise-free specific force and body
        rates, TRUTH-FED; the bias correction is then not applied).

        ``dr_velocity0``: the initial body velocity, ``"truth"`` (default) or ``"airspeed"``
        (``(V, 0, 0)`` from the trim airspeed, as a Simulink integrator would be initialised).

        ``dr_truth``: what the position error is measured against, ``"inertial"`` (default:
        the aircraft's inertial position) or ``"air-relative"`` (the integral of the
        air-relative velocity, which in turbulence differs from the inertial one by the
        integrated gust: a defect of a comparison, off by default).

        ``dr_integrator``: ``"heun"`` (trapezoidal, default) or ``"euler"`` (forward Euler,
        a discrete integrator).
    """

    reference_delay: int = 0
    rate_gyro_printed: bool = False
    density: str = "isa"
    sample_rate_hz: float = 100.0
    accel_noise_as_psd: bool = False
    gyro_noise_as_psd: bool = False
    ekf_noise: str = "table-4.7"
    ekf_model: str = "table-2.5"
    ekf_r_scale: float = 1.0
    ekf_bias_initial_deg_s: float = 0.0
    cf_tau: float | None = None
    cf_trigger: str = "g"
    dr_attitude: str = "ekf"
    dr_bias: str = "ekf"
    dr_inputs: str = "sensors"
    dr_velocity0: str = "truth"
    dr_truth: str = "inertial"
    dr_integrator: str = "heun"

    def __post_init__(self) -> None:
        if not isinstance(self.reference_delay, int) or not 0 <= self.reference_delay <= 10:
            raise ValueError("argument 'reference_delay' must be an integer number of samples "
                             f"from 0 to 10; got {self.reference_delay!r}")
        choice("density", self.density, DENSITIES)
        positive("sample_rate_hz", self.sample_rate_hz, unit="Hz")
        choice("ekf_noise", self.ekf_noise, EKF_NOISE)
        choice("ekf_model", self.ekf_model, EKF_MODELS)
        positive("ekf_r_scale", self.ekf_r_scale)
        positive("ekf_bias_initial_deg_s", abs(self.ekf_bias_initial_deg_s), allow_zero=True,
                 unit="deg/s")
        if self.cf_tau is not None:
            positive("cf_tau", self.cf_tau, unit="s")
        choice("cf_trigger", self.cf_trigger, CF_TRIGGERS)
        choice("dr_attitude", self.dr_attitude, DR_ATTITUDE)
        choice("dr_bias", self.dr_bias, DR_BIAS)
        choice("dr_inputs", self.dr_inputs, DR_INPUTS)
        choice("dr_velocity0", self.dr_velocity0, DR_VELOCITY0)
        choice("dr_truth", self.dr_truth, DR_TRUTH)
        choice("dr_integrator", self.dr_integrator, INTEGRATORS)

    @property
    def dt(self) -> float:
        """Sample interval (s)."""
        return 1.0 / self.sample_rate_hz

    @property
    def is_default(self) -> bool:
        return self == DEFAULT

    def changes(self) -> dict[str, Any]:
        """The fields that differ from the corrected default."""
        return {f.name: getattr(self, f.name) for f in fields(self)
                if getattr(self, f.name) != getattr(DEFAULT, f.name)}

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any] | None) -> ThesisHypotheses:
        """From a mapping of field names (unknown keys raise ``ValueError``)."""
        data = dict(data or {})
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - names)
        if unknown:
            raise ValueError(f"unknown hypothesis field(s) {unknown}; accepted: {sorted(names)}")
        return replace(DEFAULT, **data)


DEFAULT = ThesisHypotheses()

#: One line per field (the report's configuration column and docs/study.md).
HYPOTHESIS_DOCS = {
    "reference_delay": "true reference attitude fed to the array this many samples late",
    "rate_gyro_printed": "rate-gyro imposed loading with Eqs 4.5-4.10 as printed",
    "density": "air density (isa, or thesis = Table E.7)",
    "sample_rate_hz": "simulation and sensor sample rate",
    "accel_noise_as_psd": "accelerometer variance entered as Simulink noise power (x 1/sqrt dt)",
    "gyro_noise_as_psd": "gyro variance entered as Simulink noise power (x 1/sqrt dt)",
    "ekf_noise": "EKF sigma_v as printed (table-4.7) or matched to the gyro",
    "ekf_model": "EKF kinematics: Table 2.5 MEKF, or independent Euler axes",
    "ekf_r_scale": "factor on the EKF measurement standard deviation",
    "ekf_bias_initial_deg_s": "initial bias estimate (deg/s, every axis)",
    "cf_tau": "complementary-filter time constant (s)",
    "cf_trigger": "trigger thresholds read in g, in ft/s^2, or no triggers",
    "dr_attitude": "attitude used by dead reckoning",
    "dr_bias": "gyro bias correction used by dead reckoning",
    "dr_inputs": "what dead reckoning integrates: the sensors, or the noise-free truth",
    "dr_velocity0": "initial velocity of dead reckoning",
    "dr_truth": "position dead reckoning is compared against",
    "dr_integrator": "dead-reckoning integrator",
}


def describe(h: ThesisHypotheses) -> str:
    """``field=value, ...`` of the changed fields, or ``corrected (defaults)``."""
    ch = h.changes()
    if not ch:
        return "corrected (defaults)"
    return ", ".join(f"{k}={v}" for k, v in ch.items())


def delayed(x: np.ndarray, samples: int) -> np.ndarray:
    """``x`` (B, N, ...) delayed by ``samples`` along axis 1, the first sample held."""
    if samples == 0:
        return x
    x = np.asarray(x)
    head = np.repeat(x[:, :1], samples, axis=1)
    return np.concatenate([head, x[:, :-samples]], axis=1)[:, : x.shape[1]]
