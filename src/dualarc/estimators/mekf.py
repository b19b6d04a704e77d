"""Multiplicative EKF for attitude and gyro bias (thesis Table 2.5, done right).

State: unit quaternion (body to NED, scalar first) and gyro bias; error state
``[dalpha, dbeta]`` in body axes, plus ``dv`` (NED velocity) for GNSS aiding.  Closed-form
``Phi`` and ``Q_k`` (``shared/notes/mekf.md``), exact quaternion propagation (Eq 2.52),
Joseph-form update.  The compiled core is :mod:`.mekf_kernel`; this module builds the
measurements from a :class:`~dualarc.sensors.log.SensorLog` and packages the results.

Measurement sources (``source``):

``"thesis"``
    The thesis pipeline: the array algorithm's pitch and roll, turned into the gravity
    direction ``[-sin th, sin ph cos th, cos ph cos th]`` and used as a vector observation
    (Table 2.5 with one reference vector).  The array's reference attitude is ``truth`` (as the
    thesis ran it: outputs labelled ``TRUTH-FED``) or ``filter`` (the filter's own estimate,
    run sample by sample).
``"gravity"``
    Gravity from the specific force estimated by weighted least squares from all centre and
    arc accelerometers (centripetal terms removed with the gyro), after subtracting the vehicle
    acceleration of an ``acceleration`` model: ``none`` (a = 0), ``air-data`` (true airspeed,
    alpha, beta: ``a = dV_b/dt + w x V_b``, derivative by a causal least-squares slope over
    0.25 s; the two terms are each larger than ``a`` in a pull-up and nearly cancel, so the
    differentiated air-data noise limits this mode: 0.2 deg of alpha noise at 154 m/s is 0.5 m/s
    on ``w``, and the model error is a few m/s^2 even in calm air), or
    ``reference`` (a given acceleration, e.g. the simulation truth, for upper bounds; labelled
    ``TRUTH-FED`` when it comes from the truth).  The observation noise is the least-squares
    covariance plus a model term, inflated adaptively by the departure of ``|a - f|`` from g,
    and an NIS gate rejects outliers.
``"gnss"``
    GNSS velocity aiding through NED velocity error states (loosely coupled INS): the
    specific force drives the velocity, GNSS velocity updates it.  No gravity assumption.

Outputs: :class:`AttitudeEstimate` (quaternion, Euler angles, bias, velocity, covariance,
innovations, NIS, per-sample flags, health status).  :class:`Mekf` is the streaming form with
``step`` per sample; :func:`estimate` the batch form over a whole log and a batch of runs.  Both
call the same compiled functions, so they agree exactly.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from scipy.stats import chi2

from ..attitude import euler_to_quat, quat_to_euler
from ..provenance import TRUTH_FED
from ..units import DEG, G0
from ..validation import as_array, choice, positive
from . import mekf_kernel as K
from .attitude_estimate import AttitudeEstimate

__all__ = [
    "Mekf",
    "MekfParameters",
    "estimate",
    "gravity_observation",
    "specific_force_lsq",
]

SOURCES = ("thesis", "gravity", "gnss")
ACCELERATION_MODELS = ("none", "air-data", "reference")
THESIS_REFERENCES = ("truth", "filter")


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


def specific_force_lsq(log: Any, *, accel_noise: float | None = None,
                       array_noise: float | None = None, use_array: bool = True):
    """Weighted least-squares specific force at the CG from all accelerometers.

    Each arc sensor reads ``u_i . (f + w x (w x r_i))`` (the ``wdot x r`` term vanishes for
    radial sensors and is neglected otherwise); the centripetal term is removed with the gyro.
    Saturated sensors (``log.saturated``) and NaN readings are excluded.  Returns ``f``
    (B, N, 3) m/s^2 and its covariance (B, N, 3, 3).
    """
    acc = np.asarray(log.accel, dtype=float)
    meta = dict(getattr(log, "metadata", {}) or {})
    s_c = float(accel_noise if accel_noise is not None
                else meta.get("accel_noise_std", np.sqrt(0.000015) * G0))
    s_a = float(array_noise if array_noise is not None else s_c)
    geom = getattr(log, "geometry", None)
    arr = getattr(log, "array", None)
    with_array = use_array and geom is not None and arr is not None
    axes, ys, sig = [], [], []
    # the log's centre triad may be the array's own centre sensors: count them once
    if not (with_array and geom.centre_triad() is not None):
        axes.append(np.eye(3))
        ys.append(acc)
        sig.append(np.full(3, s_c))
    if with_array:
        pos = np.asarray(geom.positions, dtype=float)
        u = np.asarray(geom.axes, dtype=float)
        w = np.asarray(log.gyro, dtype=float)
        wr = np.cross(w[..., None, :], pos)
        cen = np.cross(w[..., None, :], wr)
        y = np.asarray(arr, dtype=float) - np.einsum("bnmi,mi->bnm", cen, u)
        sat = getattr(log, "saturated", None)
        if sat is not None:
            y = np.where(np.asarray(sat, dtype=bool), np.nan, y)
        axes.append(u)
        ys.append(y)
        sig.append(np.full(u.shape[0], s_a))
    U = np.concatenate(axes, axis=0)  # (M, 3)
    Y = np.concatenate(ys, axis=-1)  # (B, N, M)
    wgt = 1.0 / np.concatenate(sig) ** 2  # (M,)
    valid = np.isfinite(Y)
    Wv = np.where(valid, wgt, 0.0)  # (B, N, M)
    info = np.einsum("bnm,mi,mj->bnij", Wv, U, U)
    rhs = np.einsum("bnm,mi,bnm->bni", Wv, U, np.where(valid, Y, 0.0))
    # samples whose valid sensors do not span all three axes give NaN (the update is skipped)
    scale = np.maximum(np.trace(info, axis1=-2, axis2=-1) / 3.0, 1e-300)
    ok = np.linalg.det(info / scale[..., None, None]) > 1e-9
    cov = np.full(info.shape, np.nan)
    cov[ok] = np.linalg.inv(info[ok])
    f = np.einsum("bnij,bnj->bni", cov, rhs)
    return f, cov


def _causal_slope(x: np.ndarray, dt: float, window: int) -> np.ndarray:
    """Least-squares slope of the last ``window`` samples (causal), along axis 1."""
    out = np.zeros_like(x)
    k = np.arange(window, dtype=float)
    k -= k.mean()
    wts = k / np.sum(k * k) / dt
    pad = np.concatenate([np.repeat(x[:, :1], window - 1, axis=1), x], axis=1)
    for j in range(window):
        out += wts[j] * pad[:, j : j + x.shape[1]]
    return out


def gravity_observation(log: Any, *, acceleration: str = "none", reference_acceleration=None,
                        use_array: bool = True, model_std: float | None = None,
                        adaptive: float | None = None, slope_window: int = 25,
                        gravity: float = G0):
    """The gravity vector in body axes, ``y = a - f`` (m/s^2), with its noise.

    Returns ``(y (B, N, 3), R_base (B, 3, 3), R_add (B, N), label)``: ``R = R_base + R_add I``
    where ``R_base`` is the mean least-squares covariance of ``f`` and ``R_add`` the model term
    ``model_std^2 + adaptive * (|y| - g)^2``; ``adaptive`` default (``None``): 1 with the
    ``none`` and ``air-data`` models, 0 with ``reference`` (a given acceleration leaves no
    departure to discount); an explicit value is used as given.  ``slope_window``: samples of
    the causal least-squares slope that differentiates the air data.
    """
    acceleration = choice("acceleration", acceleration, ACCELERATION_MODELS)
    if adaptive is not None:
        positive("adaptive", adaptive, allow_zero=True)
    if not (isinstance(slope_window, (int, np.integer)) and slope_window >= 2):
        raise ValueError(f"argument 'slope_window' must be an integer >= 2 (samples); got "
                         f"{slope_window!r}")
    f, cov = specific_force_lsq(log, use_array=use_array)
    label = f"gravity from specific force, acceleration model '{acceleration}'"
    if acceleration == "none":
        a = np.zeros_like(f)
        sm = 0.05 if model_std is None else model_std
    elif acceleration == "air-data":
        for name in ("airspeed", "alpha", "beta"):
            if getattr(log, name, None) is None:
                raise ValueError(f"acceleration='air-data' needs log.{name}; it is missing")
        vt = np.asarray(log.airspeed, dtype=float)
        al = np.asarray(log.alpha, dtype=float)
        be = np.asarray(log.beta, dtype=float)
        vb = vt[..., None] * np.stack(
            [np.cos(al) * np.cos(be), np.sin(be), np.sin(al) * np.cos(be)], axis=-1)
        dt = float(np.median(np.diff(log.time)))
        vdot = _causal_slope(vb, dt, slope_window)
        a = vdot + np.cross(np.asarray(log.gyro, dtype=float), vb)
        sm = 2.0 if model_std is None else model_std
    else:
        if reference_acceleration is None:
            truth = getattr(log, "truth", {}) or {}
            if "acceleration_body" not in truth:
                raise ValueError(
                    "acceleration='reference' needs 'reference_acceleration' (B, N, 3) or "
                    "log.truth['acceleration_body']"
                )
            reference_acceleration = truth["acceleration_body"]
            label = f"{TRUTH_FED} {label} (true inertial acceleration)"
        a = as_array("reference_acceleration", reference_acceleration, trailing=(3,), ndim=3)
        sm = 0.0 if model_std is None else model_std
        adaptive = 0.0 if adaptive is None else adaptive
    adaptive = 1.0 if adaptive is None else adaptive
    y = a - f
    dev = np.linalg.norm(y, axis=-1) - gravity
    r_add = sm**2 + adaptive * np.where(np.isfinite(dev), dev, 0.0) ** 2
    r_base = np.nanmean(cov, axis=1)
    return y, r_base, r_add, label


def _diag3(v) -> np.ndarray:
    """A per-axis variance (one value or three) as a 3x3 diagonal matrix."""
    return np.diag(np.broadcast_to(np.asarray(v, dtype=float), (3,)))


def _initial_state(log: Any, initial, params: MekfParameters, n: int, f0=None):
    b = np.asarray(log.gyro).shape[0]
    state = np.zeros((b, K.N_STATE))
    if initial is None:
        # level the estimate from the first specific force (static alignment); zero yaw
        if f0 is None:
            f0 = np.asarray(log.accel, dtype=float)[:, 0]
        roll = np.arctan2(-f0[:, 1], -f0[:, 2])
        pitch = np.arctan2(f0[:, 0], np.hypot(f0[:, 1], f0[:, 2]))
        q0 = euler_to_quat(roll, pitch, np.zeros(b))
    else:
        q0 = np.broadcast_to(as_array("initial", initial, trailing=(4,)), (b, 4))
    state[:, K.S_Q : K.S_Q + 4] = q0
    P0 = np.zeros((b, n, n))
    P0[:, 0:3, 0:3] = _diag3(params.p0_attitude)
    P0[:, 3:6, 3:6] = _diag3(params.p0_bias)
    if n == 9:
        P0[:, 6:9, 6:9] = np.eye(3) * params.p0_velocity
    return state, P0


def estimate(
    log: Any,
    *,
    source: str = "gravity",
    acceleration: str = "none",
    params: MekfParameters | None = None,
    initial=None,
    initial_bias=None,
    reference_acceleration=None,
    thesis_reference: str = "truth",
    thesis_method: str = "signal-differencing",
    thesis_sigma: float = np.sqrt(0.000015),
    gnss_std: float | None = None,
    use_array: bool = True,
    gate: float | None = 0.9999,
    adaptive: float | None = None,
    slope_window: int = 25,
    model_std: float | None = None,
    covariance: str = "full",
    gravity: float | None = None,
) -> AttitudeEstimate:
    """Run the MEKF over every run of ``log`` (batch form).

    ``params`` default: :meth:`MekfParameters.from_spec` when the log's metadata names a sensor
    spec, else tuned to the thesis's sensors.  ``initial``: quaternion (4,) or (B, 4); default a
    static alignment from the first specific force.  ``gate``: chi-square probability for the
    NIS gate (``None`` disables).  ``covariance``: ``"full"`` keeps P at every sample,
    ``"diag"`` only its diagonal (for large Monte Carlo batches).  ``gravity`` (m/s^2): the
    local gravity magnitude; default the log's ``metadata['gravity_m_s2']`` (or that of its
    trajectory), else standard gravity (JSBSim's plant, for one, has 9.7615 m/s^2 at 20,000 ft).
    """
    source = choice("source", source, SOURCES)
    g_loc = _gravity(log, gravity)
    covariance = choice("covariance", covariance, ("full", "diag"))
    t = as_array("log.time", log.time, ndim=1)
    gyro = as_array("log.gyro", log.gyro, trailing=(3,), ndim=3, finite=False)
    b, n_s = gyro.shape[:2]
    dt_med = float(np.median(np.diff(t))) if t.size > 1 else 0.01
    if params is None:
        params = _default_params(log, dt_med)
    n = 9 if source == "gnss" else 6
    y_vec = np.full((b, n_s, 3), np.nan)
    r_base = np.zeros((b, 3, 3))
    r_add = np.zeros((b, n_s))
    y_vel = np.full((b, n_s, 3), np.nan)
    r_vel = np.zeros((b, 3, 3))
    f_body = np.zeros((b, n_s, 3))
    ref = np.array([0.0, 0.0, g_loc])
    label = ""
    meta: dict[str, Any] = {"source": source, "params": params.name}
    if source == "gravity":
        y_vec, r_base, r_add, label = gravity_observation(
            log, acceleration=acceleration, reference_acceleration=reference_acceleration,
            use_array=use_array, model_std=model_std, adaptive=adaptive,
            slope_window=slope_window, gravity=g_loc)
        meta["acceleration"] = acceleration
    elif source == "gnss":
        gv = getattr(log, "gnss_velocity", None)
        if gv is None:
            raise ValueError("source='gnss' needs log.gnss_velocity; it is missing")
        y_vel = np.asarray(gv, dtype=float)
        s_g = float(gnss_std if gnss_std is not None
                    else dict(log.metadata or {}).get("gnss_velocity_std", 0.1))
        r_vel = np.broadcast_to(np.eye(3) * s_g**2, (b, 3, 3)).copy()
        f_body, _ = specific_force_lsq(log, use_array=use_array)
        label = "INS with GNSS velocity aiding"
    else:
        thesis_reference = choice("thesis_reference", thesis_reference, THESIS_REFERENCES)
        if thesis_reference == "filter":
            return _thesis_closed_loop(log, params, initial, initial_bias, thesis_method,
                                       thesis_sigma, covariance)
        y_vec, label = thesis_observation(log, thesis_method, g_loc)
        r_base = np.broadcast_to(np.eye(3) * (thesis_sigma * G0) ** 2, (b, 3, 3)).copy()
        meta["thesis_method"] = thesis_method
    gate_vec = chi2.ppf(gate, 3) if gate is not None and source != "thesis" else 0.0
    gate_vel = chi2.ppf(gate, 3) if gate is not None else 0.0

    f0 = None
    if source == "thesis" and initial is None:
        initial = np.array([1.0, 0.0, 0.0, 0.0])  # the thesis starts its filter at zero
    if source == "gravity":
        f0 = -y_vec[:, 0]  # compensated specific force
    state, P0 = _initial_state(log, initial, params, n, f0=f0)
    if initial_bias is not None:
        state[:, K.S_B : K.S_B + 3] = np.broadcast_to(
            as_array("initial_bias", initial_bias, trailing=(3,)), (b, 3))
    if n == 9:
        first = np.argmax(np.all(np.isfinite(y_vel), axis=-1), axis=1)
        state[:, K.S_V : K.S_V + 3] = np.nan_to_num(y_vel[np.arange(b), first])
    meta["gravity_m_s2"] = g_loc
    est = _run(t, gyro, f_body, y_vec, r_base, r_add, y_vel, r_vel, params, ref, gate_vec,
               gate_vel, state, P0, n, covariance, label, meta)
    # the true attitude feeds the thesis pipeline; the true acceleration the 'reference' model
    # when none is given
    truth_fed = source == "thesis" or (source == "gravity" and acceleration == "reference"
                                        and reference_acceleration is None)
    return replace(est, truth_fed=truth_fed)


def _gravity(log: Any, gravity: float | None) -> float:
    """Local gravity magnitude for the filter (argument, log metadata, or standard)."""
    if gravity is not None:
        return positive("gravity", gravity, unit="m/s^2")
    meta = dict(getattr(log, "metadata", {}) or {})
    value = meta.get("gravity_m_s2") or dict(meta.get("trajectory") or {}).get("gravity_m_s2")
    return float(value) if value else G0


def _default_params(log: Any, dt: float) -> MekfParameters:
    meta = dict(getattr(log, "metadata", {}) or {})
    spec_name = meta.get("sensor_spec") or meta.get("spec")
    if spec_name:
        try:
            from ..sensors.errors import get_preset

            return MekfParameters.from_spec(get_preset(str(spec_name)), dt)
        except (ImportError, ValueError):
            pass
    s = float(meta.get("gyro_noise_std", np.sqrt(0.15) * DEG))
    return MekfParameters(sigma_v=s * np.sqrt(dt), sigma_u=1e-5, name="default (thesis sensors)",
                          sigma_accel=float(meta.get("accel_noise_std", np.sqrt(0.000015) * G0)))


def _run(t, gyro, f_body, y_vec, r_base, r_add, y_vel, r_vel, params, ref, gate_vec, gate_vel,
         state, P0, n, covariance, label, meta) -> AttitudeEstimate:
    b, n_s = gyro.shape[:2]
    dts = np.diff(t) if t.size > 1 else np.zeros(0)
    full = covariance == "full"
    q_out = np.empty((b, n_s, 4))
    b_out = np.empty((b, n_s, 3))
    v_out = np.empty((b, n_s, 3))
    P_out = np.empty((b, n_s, n, n if full else 1))
    innov = np.empty((b, n_s, 6))
    nis = np.empty((b, n_s, 2))
    flags = np.zeros((b, n_s), dtype=np.int64)
    dt_med = float(np.median(dts)) if dts.size else 0.01
    sv2 = np.full(b, params.sigma_v**2)
    su2 = np.full(b, params.sigma_u**2)
    sa2 = np.full(b, params.sigma_accel**2 * dt_med)
    g_ned = ref.copy()
    status = K.run_batch(
        np.ascontiguousarray(gyro), np.ascontiguousarray(f_body), np.ascontiguousarray(y_vec),
        np.ascontiguousarray(r_base), np.ascontiguousarray(r_add), np.ascontiguousarray(y_vel),
        np.ascontiguousarray(r_vel), np.ascontiguousarray(dts, dtype=float), sv2, su2, sa2, ref,
        g_ned, float(gate_vec), float(gate_vel), state, np.ascontiguousarray(P0), n, full,
        q_out, b_out, v_out, P_out, innov, nis, flags)
    if full:
        cov = P_out
        std = np.sqrt(np.maximum(np.einsum("bnii->bni", P_out), 0.0))
    else:
        cov = None
        std = np.sqrt(np.maximum(P_out[..., 0], 0.0))
    meta = dict(meta)
    meta["failed_runs"] = [int(i) for i in np.flatnonzero(status >= 0)]
    return AttitudeEstimate(
        time=t, quaternion=q_out, euler=quat_to_euler(np.nan_to_num(q_out, nan=1.0)),
        bias=b_out, velocity=v_out if n == 9 else None, covariance=cov, std=std,
        innovations=innov, nis=nis, flags=flags, status=status, label=f"MEKF: {label}",
        metadata=meta)


def thesis_observation(log: Any, method: str, gravity: float = G0):
    """The thesis pipeline's observation: the array attitude fed the true attitude (as the
    thesis ran it), as the gravity direction in body axes (B, N, 3), with its label."""
    from .thesis_array import arc_readings_from_log, array_attitude

    readings = arc_readings_from_log(log)
    truth = getattr(log, "truth", {}) or {}
    if "euler" in truth:
        euler = np.asarray(truth["euler"], dtype=float)
    elif getattr(log, "reference_quaternion", None) is not None:
        euler = quat_to_euler(log.reference_quaternion)
    else:
        raise ValueError("the thesis pipeline with thesis_reference='truth' needs the true "
                         "attitude (log.truth['euler'] or log.reference_quaternion)")
    att = array_attitude(readings, method=method, reference="truth", true_euler=euler,
                         rates=np.asarray(log.gyro, dtype=float))
    y = gravity * np.stack([-np.sin(att.pitch), np.sin(att.roll) * np.cos(att.pitch),
                            np.cos(att.roll) * np.cos(att.pitch)], axis=-1)
    return y, f"{TRUTH_FED} thesis pipeline: {att.label}"


class Mekf:
    """Streaming MEKF for one run: ``step`` per sample.

    ``step(gyro, dt, vector=None, velocity=None, specific_force=None, R_vector=None)``
    propagates from the previous sample over ``dt`` and updates with the observations at this
    sample, returning the posterior (quaternion, bias, velocity, P, flags).  Identical
    arithmetic to :func:`estimate` (same compiled functions).  ``gravity`` (m/s^2): the local
    gravity that drives the velocity in GNSS mode (give the value :func:`estimate` takes from
    the log's metadata, e.g. 9.7615 for JSBSim at 20,000 ft).
    """

    def __init__(self, params: MekfParameters, *, initial=None, initial_bias=None,
                 velocity0=None, gnss: bool = False, gate: float | None = 0.9999,
                 vector_reference=(0.0, 0.0, G0), gnss_std: float = 0.1,
                 gravity: float = G0,
                 dt_nominal: float | None = None) -> None:
        self.params = params
        self.n = 9 if gnss else 6
        self.state = np.zeros(K.N_STATE)
        q0 = np.array([1.0, 0.0, 0.0, 0.0]) if initial is None else as_array(
            "initial", initial, trailing=(4,), ndim=1)
        self.state[K.S_Q : K.S_Q + 4] = q0
        if initial_bias is not None:
            self.state[K.S_B : K.S_B + 3] = as_array("initial_bias", initial_bias, trailing=(3,))
        if velocity0 is not None:
            self.state[K.S_V : K.S_V + 3] = as_array("velocity0", velocity0, trailing=(3,))
        self.P = np.zeros((self.n, self.n))
        self.P[0:3, 0:3] = _diag3(params.p0_attitude)
        self.P[3:6, 3:6] = _diag3(params.p0_bias)
        if self.n == 9:
            self.P[6:9, 6:9] = np.eye(3) * params.p0_velocity
        self.ref = np.asarray(vector_reference, dtype=float)
        self.gate_vec = float(chi2.ppf(gate, 3)) if gate is not None else 0.0
        self.gate_vel = self.gate_vec
        self.R_vel = np.eye(3) * gnss_std**2
        self._innov = np.empty(6)
        self._nis = np.empty(2)
        self._nan3 = np.full(3, np.nan)
        self._zero3 = np.zeros(3)
        self._g = np.array([0.0, 0.0, positive("gravity", gravity, unit="m/s^2")])
        self.dt_nominal = dt_nominal
        self._sv2 = params.sigma_v**2
        self._su2 = params.sigma_u**2
        self._R_default = np.eye(3) * 1e-4

    def advance(self, gyro, dt: float, vector=None, R_vector=None, velocity=None,
                specific_force=None) -> int:
        """Lean streaming step: propagate over ``dt`` with ``gyro`` (float64 (3,)), update with
        ``vector`` / ``velocity``, return the flag bit field.  The posterior is in
        :attr:`quaternion`, :attr:`bias`, :attr:`velocity` and :attr:`P` (views, not copies)."""
        return K.stream_step(
            self.state, self.P, gyro, self._zero3 if specific_force is None else specific_force,
            dt, self._sv2, self._su2, self.sa2(dt), self._g, self.n,
            self._nan3 if vector is None else vector,
            self._R_default if R_vector is None else R_vector,
            self._nan3 if velocity is None else velocity, self.R_vel, self.ref, self.gate_vec,
            self.gate_vel, self._innov, self._nis)

    def step(self, gyro, dt: float, vector=None, velocity=None, specific_force=None,
             R_vector=None) -> dict[str, Any]:
        """Advance to a new sample: propagate over ``dt`` (s since the previous sample; 0 for
        the first) with the mean of the previous and this ``gyro`` (rad/s), then update with
        this sample's ``vector`` (body, m/s^2, e.g. ``a - f``) and/or NED ``velocity``.
        Returns the posterior at this sample (copies)."""
        def f64(x):
            return None if x is None else np.asarray(x, dtype=float)

        fl = self.advance(f64(gyro), float(dt), vector=f64(vector), R_vector=f64(R_vector),
                          velocity=f64(velocity), specific_force=f64(specific_force))
        return {
            "quaternion": self.quaternion.copy(),
            "bias": self.bias.copy(),
            "velocity": self.velocity.copy(),
            "P": self.P.copy(),
            "innovations": self._innov.copy(),
            "nis": self._nis.copy(),
            "flags": fl,
            "healthy": bool(K.healthy(self.state, self.P, self.n)),
        }

    @property
    def quaternion(self) -> np.ndarray:
        """Current quaternion (body to NED), a view into the state."""
        return self.state[K.S_Q : K.S_Q + 4]

    @property
    def bias(self) -> np.ndarray:
        """Current gyro bias estimate (rad/s), a view."""
        return self.state[K.S_B : K.S_B + 3]

    @property
    def velocity(self) -> np.ndarray:
        """Current NED velocity estimate (m/s, GNSS mode), a view."""
        return self.state[K.S_V : K.S_V + 3]

    def sa2(self, dt: float) -> float:
        """Velocity process-noise PSD ``sigma_accel^2 dt_nominal`` (m^2/s^3)."""
        return self.params.sigma_accel**2 * (self.dt_nominal if self.dt_nominal else dt)


def _thesis_closed_loop(log, params, initial, initial_bias, method, sigma, covariance):
    """Thesis pipeline with the array's reference attitude taken from the filter itself."""
    from .thesis_array import ArcReadings, arc_readings_from_log, imposed_loading, present_angles

    readings = arc_readings_from_log(log)
    t = np.asarray(log.time, dtype=float)
    gyro = np.asarray(log.gyro, dtype=float)
    b, n_s = gyro.shape[:2]
    q_out = np.empty((b, n_s, 4))
    b_out = np.empty((b, n_s, 3))
    std = np.empty((b, n_s, 6))
    cov = np.empty((b, n_s, 6, 6)) if covariance == "full" else None
    innov = np.full((b, n_s, 6), np.nan)
    nis = np.full((b, n_s, 2), np.nan)
    flags = np.zeros((b, n_s), dtype=np.int64)
    Rv = np.eye(3) * (sigma * G0) ** 2
    q_init = np.broadcast_to(
        np.array([1.0, 0.0, 0.0, 0.0]) if initial is None
        else as_array("initial", initial, trailing=(4,)), (b, 4))
    b_init = None if initial_bias is None else np.broadcast_to(
        as_array("initial_bias", initial_bias, trailing=(3,)), (b, 3))
    filters = [Mekf(params, initial=q_init[i], gate=None,
                    initial_bias=None if b_init is None else b_init[i]) for i in range(b)]
    for k in range(n_s):
        # the array's reference attitude is the filter's previous estimate (Section 4.2.1);
        # the arcs of every run at once, then each run's filter step
        e = quat_to_euler(np.stack([f.state[K.S_Q : K.S_Q + 4] for f in filters]))[:, None]
        sel = (slice(None), slice(k, k + 1))
        sub = ArcReadings(readings.lon[sel], readings.lat[sel], readings.cg[sel],
                          readings.theta_i, readings.phi_i, readings.radius, readings.g)
        loads = imposed_loading(sub, e[..., 1], e[..., 0], method=method,
                                rates=gyro[:, k : k + 1])
        p_arr, r_arr = present_angles(sub, loads, e[..., 0], "atan")
        pitch, roll = p_arr[:, 0], r_arr[:, 0]
        y_all = G0 * np.stack([-np.sin(pitch), np.sin(roll) * np.cos(pitch),
                               np.cos(roll) * np.cos(pitch)], axis=-1)
        dt = t[k] - t[k - 1] if k > 0 else 0.0
        for i, flt in enumerate(filters):
            out = flt.step(gyro[i, k], dt, vector=y_all[i], R_vector=Rv)
            q_out[i, k], b_out[i, k] = out["quaternion"], out["bias"]
            std[i, k] = np.sqrt(np.maximum(np.diag(out["P"]), 0.0))
            if cov is not None:
                cov[i, k] = out["P"]
            innov[i, k], nis[i, k], flags[i, k] = out["innovations"], out["nis"], out["flags"]
    return AttitudeEstimate(t, q_out, quat_to_euler(q_out), b_out, None, cov, std, innov, nis,
                            flags, np.full(b, -1), "MEKF: thesis pipeline, closed loop (array "
                            "reference = the filter's own estimate)",
                            {"source": "thesis", "thesis_reference": "filter"})
