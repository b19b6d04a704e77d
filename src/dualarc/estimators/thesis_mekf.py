"""The thesis's multiplicative EKF (Table 2.5 with one reference vector), a preset of the one
filter (:mod:`dualarc.estimators.filter`).

The thesis fed its filter the array algorithm's pitch and roll, turned into the gravity
direction ``g [-sin th, sin ph cos th, cos ph cos th]`` and used as a vector observation.  The
array's reference attitude is ``truth`` (as the thesis ran it: the output is labelled
``TRUTH-FED``; the array attitude is then an identity map of that reference,
``docs/estimators.md``) or ``filter`` (the filter's own previous estimate, sample by sample:
closed loop, Section 4.2.1).

Nothing here is a second filter: :class:`ThesisMekf` runs the one filter's compiled loop
with the :class:`~.models.VectorObservation` model (three Gauss-Newton iterations, thesis Eqs
2.66-2.68) and the configuration of :func:`thesis_config`: the thesis's tuning
(:class:`MekfParameters`, Table 4.7 by default), started at the identity quaternion, no NIS
gate, no re-alignment, no bias clip, no gyro scale-factor noise, a covariance step at every
sample, the gyro samples instantaneous (trapezoidal mean over each step) and the heading not
decoupled.  What still differs from a literal Table 2.5 is listed in
``docs/thesis-deviations.md``.

:class:`MekfParameters` is also the tuning of the design tools (:mod:`dualarc.design.pcrb`):
``sigma_v``, ``sigma_u`` and the initial variances of an error-state filter.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..attitude import quat_to_euler
from ..provenance import TRUTH_FED
from ..units import DEG, G0
from ..validation import choice, positive
from .attitude_estimate import AttitudeEstimate
from .thesis_array import thesis_observation

__all__ = [
    "THESIS_REFERENCES",
    "MekfParameters",
    "ThesisMekf",
    "thesis_config",
    "thesis_observation",
    "without_bias_cap",
]

#: Where the array algorithm of the thesis pipeline takes its reference attitude.
THESIS_REFERENCES = ("truth", "filter")
#: The thesis's accelerometer noise (Section 4.1: variance 0.000015 g^2), in g.
THESIS_SIGMA_G = float(np.sqrt(0.000015))
#: Gauss-Newton iterations of the vector update (a tight observation, 29 sensors).
ITERATIONS = 3


@dataclass(frozen=True)
class MekfParameters:
    """Filter tuning (SI).

    ``sigma_v``: gyro angle random walk (rad/s^0.5); ``sigma_u``: bias rate random walk
    (rad/s^1.5); ``p0_attitude`` (rad^2, default (1 deg)^2: after a static alignment, heading
    known to about a degree) and ``p0_bias`` ((rad/s)^2) initial variances, one value for all
    three axes or three (body x, y, z);
    ``p0_velocity`` ((m/s)^2, GNSS mode); ``sigma_accel`` the accelerometer white noise that
    drives the velocity in GNSS mode (m/s^2 per sample; PSD ``sigma_accel^2 dt``).
    """

    sigma_v: float
    sigma_u: float
    p0_attitude: float | tuple[float, float, float] = (1.0 * DEG) ** 2
    p0_bias: float | tuple[float, float, float] = (1.0 * DEG) ** 2
    p0_velocity: float = 1.0
    sigma_accel: float = 0.05
    name: str = "custom"
    note: str = ""

    def __post_init__(self) -> None:
        positive("sigma_v", self.sigma_v, unit="rad/s^0.5")
        positive("sigma_u", self.sigma_u, allow_zero=True, unit="rad/s^1.5")
        for name in ("p0_attitude", "p0_bias"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape not in ((), (3,)):
                raise ValueError(f"argument '{name}' must be one variance or three (body x, y, "
                                 f"z); got shape {v.shape}")
            for i, e in enumerate(np.atleast_1d(v)):
                positive(f"{name}[{i}]" if v.shape else name, float(e),
                         unit="rad^2" if name == "p0_attitude" else "(rad/s)^2")
        positive("p0_velocity", self.p0_velocity, unit="(m/s)^2")
        positive("sigma_accel", self.sigma_accel, unit="m/s^2")

    @classmethod
    def table_4_7(cls, turbulent: bool = False) -> MekfParameters:
        """Thesis Table 4.7: P0 = diag(1e9 x3, 1e-4 x3), sigma_u 1e-6 (calm) / 1e-5
        (turbulent) rad/s^1.5, sigma_v 1e-2 rad/s^0.5.

        Note: sigma_v = 1e-2 rad/s^0.5 at dt = 0.01 s is 5.73 deg/s per sample, while the
        simulated gyro noise is 0.387 deg/s (sigma_v = 6.8e-4); see :meth:`from_spec`.
        """
        return cls(
            sigma_v=1e-2,
            sigma_u=1e-5 if turbulent else 1e-6,
            p0_attitude=1e9,
            p0_bias=1e-4,
            name="table-4.7" + ("-turbulent" if turbulent else ""),
            note="thesis Table 4.7; sigma_v does not match the simulated gyro noise",
        )

    @classmethod
    def from_spec(cls, spec: Any, dt: float, **changes: Any) -> MekfParameters:
        """Derived from a :class:`~dualarc.sensors.errors.SensorSpec`: ``sigma_v`` from the gyro
        noise per sample (``s sqrt(dt)``), ``sigma_u`` from its rate random walk (at least
        1e-6 rad/s^1.5 so the bias can follow slow drift), accelerometer noise for GNSS mode."""
        gyro = spec.gyro
        sv = float(gyro.noise_std) * np.sqrt(dt)
        su = max(float(getattr(gyro, "rate_random_walk", 0.0)), 1e-6)
        params = cls(sigma_v=sv, sigma_u=su, sigma_accel=float(spec.accelerometer.noise_std),
                     name=f"from-spec:{spec.name}")
        return replace(params, **changes) if changes else params


def thesis_config(params: MekfParameters, dt: float) -> Any:
    """The one filter's :class:`~.filter.FilterConfig` for the thesis MEKF with the tuning
    ``params`` at the sample interval ``dt`` (s): Table 2.5's filter and nothing more (see the
    module docstring)."""
    from .filter import FilterConfig

    positive("dt", dt, unit="s")
    att = np.sqrt(np.broadcast_to(np.asarray(params.p0_attitude, dtype=float), (3,)))
    bias = np.sqrt(np.broadcast_to(np.asarray(params.p0_bias, dtype=float), (3,)))
    return FilterConfig(
        gyro_noise=params.sigma_v / np.sqrt(dt), bias_walk=params.sigma_u,
        bias_sigma=tuple(float(b) for b in bias), bias_clip=0.0,
        attitude_sigma=tuple(float(a) for a in att), gate=None, max_rejection_time=0.0,
        scale_factor=0.0, update_rate_hz=None, decouple_heading=False, error_reset=False,
        gyro_sample="instantaneous")


@dataclass(frozen=True)
class ThesisMekf:
    """The thesis pipeline's MEKF as an estimator: ``ThesisMekf(...).run(log) ->
    AttitudeEstimate``.

    ``params``: the tuning (default :meth:`MekfParameters.table_4_7`, calm); ``reference``:
    ``"truth"`` (the thesis's run: ``TRUTH-FED``) or ``"filter"`` (closed loop); ``method``:
    the array algorithm (``"signal-differencing"``, ``"rate-gyro"``); ``sigma_g``: the
    observation noise, one accelerometer's in g (the thesis's by default); ``initial``
    (quaternion, default the identity: the thesis starts its filter at zero) and
    ``initial_bias`` (rad/s); ``covariance`` ``"full"`` or ``"diag"``."""

    params: MekfParameters | None = None
    reference: str = "truth"
    method: str = "signal-differencing"
    sigma_g: float = THESIS_SIGMA_G
    initial: Any = None
    initial_bias: Any = None
    covariance: str = "full"

    def __post_init__(self) -> None:
        choice("reference", self.reference, THESIS_REFERENCES)
        choice("covariance", self.covariance, ("full", "diag"))
        positive("sigma_g", self.sigma_g, unit="g")

    def run(self, log: Any) -> AttitudeEstimate:
        from . import filter as F

        params = self.params if self.params is not None else MekfParameters.table_4_7()
        dt = float(np.median(np.diff(np.asarray(log.time, dtype=float))))
        config = thesis_config(params, dt)
        initial = np.array([1.0, 0.0, 0.0, 0.0]) if self.initial is None else self.initial
        g = F.gravity_of(log, config)
        std = self.sigma_g * G0
        if self.reference == "truth":
            from .models import VectorObservation

            y, label = thesis_observation(log, self.method, g)
            model = VectorObservation(y, std, iterations=ITERATIONS,
                                      name=label.replace(f"{TRUTH_FED} ", ""), is_truth=True)
            plan = without_bias_cap(F.prepare(log, model, config=config, initial=initial,
                                        initial_bias=self.initial_bias))
            est = F.run(plan, covariance=self.covariance)
            label = f"MEKF: {TRUTH_FED} " + label.replace(f"{TRUTH_FED} ", "")
        else:
            est = self._closed_loop(log, config, initial, std, g)
            label = ("MEKF: thesis pipeline, closed loop (array reference = the filter's own "
                     f"estimate, {self.method})")
        meta = {**est.metadata, "estimator": "dualarc.estimators.thesis_mekf",
                "params": params.name, "thesis_reference": self.reference,
                "thesis_method": self.method}
        return replace(est, label=label, metadata=meta)

    def _closed_loop(self, log: Any, config: Any, initial: Any, std: float,
                     g: float) -> AttitudeEstimate:
        """The array's reference attitude is the filter's previous estimate (Section 4.2.1):
        per sample, the arcs of every run at once, then one call of the one filter's compiled
        loop over that sample of every run (it writes the state back)."""
        from . import filter as F
        from . import filter_kernel as K
        from .models import VectorObservation
        from .models.vector import COL_VEC_Y
        from .thesis_array import arc_readings_from_log

        readings = arc_readings_from_log(log)
        gyro = np.asarray(log.gyro, dtype=float)
        b, n_s = gyro.shape[:2]
        placeholder = VectorObservation(np.full((b, n_s, 3), np.nan), std,
                                        iterations=ITERATIONS, name="thesis pipeline, closed "
                                        "loop")
        plan = without_bias_cap(F.prepare(log, placeholder, config=config, initial=initial,
                                    initial_bias=self.initial_bias))
        n = plan.n_states
        x = np.array(plan.x0)
        P = np.array(plan.P0)
        inp = plan.inputs
        cols = plan.columns
        at = int(np.flatnonzero(cols.dense_at == COL_VEC_Y)[0])
        full = self.covariance == "full"
        # one sample of every run per call of the compiled loop (it writes the final state
        # back into x, P): contiguous buffers of one sample, the loop's usual argument types
        one = _one_sample_outputs(b, n, full)
        q_out = np.empty((b, n_s, 4))
        b_out = np.empty((b, n_s, 3))
        p_out = np.empty((b, n_s, n, n if full else 1))
        nis = np.empty((b, n_s, K.N_NIS))
        flags = np.zeros((b, n_s), dtype=np.int64)
        status = np.full(b, -1)
        dense = np.empty((b, 1, cols.dense.shape[-1]))
        for k in range(n_s):
            vec = _array_gravity(readings, x, gyro[:, k : k + 1], k, self.method, g)
            dense[:] = cols.dense[:, k : k + 1]
            dense[:, 0, at : at + 3] = vec
            st = K.run_batch(x, P, n, inp.cfg, plan.dt[k : k + 1], inp.gyro[:, k : k + 1],
                             inp.f[:, k : k + 1], dense, cols.dense_at, cols.held, not full,
                             *one.arrays(), K.workspace())
            status = np.where((status < 0) & (st >= 0), k, status)
            q_out[:, k], b_out[:, k] = one.quaternion[:, 0], one.bias[:, 0]
            p_out[:, k], nis[:, k], flags[:, k] = one.covariance[:, 0], one.nis[:, 0], \
                one.flags[:, 0]
        if full:
            cov, std = p_out, np.sqrt(np.maximum(np.einsum("bnii->bni", p_out), 0.0))
        else:
            cov, std = None, np.sqrt(np.maximum(p_out[..., 0], 0.0))
        return AttitudeEstimate(
            time=plan.time, quaternion=q_out, euler=quat_to_euler(q_out), bias=b_out,
            velocity=None, covariance=cov, std=std, innovations=None, nis=nis,
            flags=flags, status=status, label="", metadata={"models": ["VectorObservation"]},
            truth_fed=False)


def _one_sample_outputs(b: int, n: int, full: bool) -> Any:
    """The compiled loop's output buffers for one sample of ``b`` runs of ``n`` states."""
    from . import filter as F
    from . import filter_kernel as K

    return F.LoopOutputs(
        quaternion=np.empty((b, 1, 4)), bias=np.empty((b, 1, 3)),
        velocity=np.empty((b, 0, 3)), accel_bias=np.empty((b, 0, 3)),
        covariance=np.empty((b, 1, n, n if full else 1)),
        innovations=np.empty((b, 0, K.N_INNOV)), nis=np.empty((b, 1, K.N_NIS)),
        flags=np.zeros((b, 1), dtype=np.int64))


def _array_gravity(readings: Any, x: np.ndarray, rates: np.ndarray, k: int, method: str,
                   g: float) -> np.ndarray:
    """The gravity vector (B, 3) the array sees at sample ``k`` of every run, its reference
    attitude the filter's present estimate (the state ``x``): the imposed loading removed
    from the arcs' readings, the present pitch and roll (Section 4.2.1)."""
    from . import filter_core as L
    from .thesis_array import ArcReadings, imposed_loading, present_angles

    e = quat_to_euler(x[:, L.X_Q : L.X_Q + 4])[:, None]
    sel = (slice(None), slice(k, k + 1))
    sub = ArcReadings(readings.lon[sel], readings.lat[sel], readings.cg[sel],
                      readings.theta_i, readings.phi_i, readings.radius, readings.g)
    loads = imposed_loading(sub, e[..., 1], e[..., 0], method=method, rates=rates)
    p_arr, r_arr = present_angles(sub, loads, e[..., 0], "atan")
    pitch, roll = p_arr[:, 0], r_arr[:, 0]
    return g * np.stack(
        [-np.sin(pitch), np.sin(roll) * np.cos(pitch), np.cos(roll) * np.cos(pitch)], axis=-1)


def without_bias_cap(plan: Any) -> Any:
    """The plan without the one filter's cap on the gyro-bias variance (the bias never less
    certain than at turn-on): Table 2.5 grows it by ``sigma_u^2 dt`` per step, always."""
    from . import filter_core as L

    plan.inputs.cfg[L.C_P0_BIAS] = np.inf
    return plan
