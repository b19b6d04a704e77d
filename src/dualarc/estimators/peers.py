r"""Peer attitude filters behind one interface, in the project's conventions.

Each adapter takes a :class:`~dualarc.sensors.log.SensorLog` (gyro and centre accelerometer
triad, SI, body axes x forward / y right / z down) and returns an
:class:`~dualarc.estimators.attitude_estimate.AttitudeEstimate` whose quaternion rotates body
vectors into NED, scalar first (``docs/conventions.md``), with 3-2-1 Euler angles.  The peers
are single-run filters: a batch log is processed run by run, each run with a fresh filter.

=================  ==========  ==========================  ==============================
name               package     algorithm                   bias estimate
=================  ==========  ==========================  ==============================
``gyro-only``      (none)      exact quaternion            none (the assumed ``bias``)
                               integration
``madgwick``       ``ahrs``    gradient descent            none (NaN)
``mahony``         ``ahrs``    complementary + integral    integral term ``b``
``ahrs-ekf``       ``ahrs``    4-state quaternion EKF      none (NaN)
``fusion``         imufusion   complementary, accel.       none (NaN)
                               rejection
``vqf``            ``vqf``     VQF (``updateBatch``)       rest + motion bias, biasSigma
=================  ==========  ==========================  ==============================

Frames
------
Every peer is fed the *same* body-axis readings: the gyro (FRD, rad/s, or deg/s for Fusion) and
the centre accelerometer's specific force (FRD, m/s^2, or g for Fusion; level reads
``(0, 0, -1 g)``).  None of the peers cares which right-handed body frame it is given (their
equations involve the body frame only through ``q (x) omega`` and ``R(q)^T e``), so no body-axis
remapping is needed; what differs is the navigation frame, fixed by the direction in which each
peer expects the accelerometer to point when the body is at rest:

* ``ahrs`` Madgwick and Mahony: expected accelerometer ``R^T [0, 0, 1]`` (earth z in body
  axes) with the accelerometer reading specific force (up): the earth frame is z **up**.  With
  x north that is NWU.
* ``ahrs`` EKF, ``frame='NED'``: expected accelerometer ``C a_ref`` with ``C = R^T`` and
  ``a_ref = [0, 0, 1]``: the same as Madgwick's, so with a specific-force accelerometer its
  "NED" frame is in effect z **up** (NWU).  (Feeding ``-f`` instead would make it a true NED
  filter; the two are the same filter up to the constant rotation below, since the EKF's
  equations are invariant under left multiplication of ``q`` and its initial ``P = I``.)
* ``imufusion`` with ``CONVENTION_NED``: expected half-gravity
  ``(qw qy - qx qz, -(qy qz + qw qx), 1/2 - qw^2 - qz^2) = -R^T e_z / 2``, i.e. the specific
  force (up) for a body->NED ``q``: a true NED filter, no conversion.
* ``vqf``: ENU, the accelerometer reads ``+g`` on the earth z (up) axis.

A peer's quaternion ``q_P`` rotates body vectors into its frame ``P``; the project's quaternion
is ``q = q_{P->NED} (x) q_P`` and the peer's initial quaternion ``q_P0 = q_{P->NED}^* (x) q_0``,
with ``q_{NWU->NED} = [0, 1, 0, 0]`` (half turn about north, ``(x, y, z) -> (x, -y, -z)``) and
``q_{ENU->NED} = [0, 1/sqrt 2, 1/sqrt 2, 0]`` (half turn about the north-east bisector,
``(e, n, u) -> (n, e, -u)``).  Yaw is unobservable without a magnetometer, so only roll and
pitch are checked (``tests/test_peers.py``: a static log at roll 20 deg, pitch -10 deg,
started level, every adapter settles within 0.5 deg; started at the truth, it stays there).

Initialisation
--------------
All adapters start from the same attitude: ``initial`` (quaternion body->NED, (4,) or (B, 4))
or, by default, the static alignment of the first accelerometer sample (roll
``atan2(-f_y, -f_z)``, pitch ``atan2(f_x, hypot(f_y, f_z))``, yaw 0; the one filter,
:func:`~dualarc.estimators.filter.estimate`, levels from the median of the first 0.1 s).  The
``ahrs`` filters take it as the prior ``q`` of the first update; Fusion through
``set_quaternion`` after ``skip_startup`` (its start-up gain ramp would otherwise override it
within about 3 s; ``skip_startup=False`` keeps Fusion's own start); VQF through its state
(``gyrQuat`` = the initial attitude in ENU, ``accQuat`` = identity).  Every adapter accepts
one; sample 0 of every output is that initial attitude, and sample ``k >= 1`` is the peer's
estimate after the readings at ``t_1 .. t_k``.

Outputs: ``bias`` (body axes, rad/s, ``gyro = omega + bias``) where the peer estimates one,
NaN otherwise; ``std`` (B, N, 6) NaN except VQF's ``biasSigma`` in ``std[..., 3:6]`` (one
scalar sigma, repeated on the three axes) and the ahrs EKF's attitude sigma in ``std[..., 0:3]``
(its 4x4 quaternion covariance mapped to the body-frame attitude error); ``innovations`` (B, N,
6) and ``nis`` (B, N, 2) NaN; ``flags`` zeros (gyro-only: ``F_GYRO_HELD`` where a NaN gyro
sample was replaced by the last finite one: the one filter's bit of that meaning,
:data:`~dualarc.estimators.filter_core.F_GYRO_HELD`, so that its health record reads it);
``status`` -1, or the first sample with a
non-finite quaternion.
"""

from __future__ import annotations

import importlib
import math
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np

from .._jit import kernel_input, njit
from ..attitude import euler_to_quat, quat_conjugate, quat_multiply, quat_normalize, quat_to_euler
from ..units import DEG, G0
from ..validation import as_array
from .attitude_estimate import AttitudeEstimate
from .filter_core import F_GYRO_HELD

__all__ = [
    "PEERS",
    "PEER_PACKAGES",
    "Q_ENU_TO_NED",
    "Q_NWU_TO_NED",
    "ahrs_ekf",
    "available_peers",
    "fusion",
    "gyro_only",
    "madgwick",
    "mahony",
    "run_peer",
    "static_alignment",
    "to_ned",
    "to_peer",
    "vqf",
]

#: Extra of ``pyproject.toml`` that installs the peer packages.
EXTRA = "peers"

#: Half turn about north: NWU (x north, y west, z up) -> NED.
Q_NWU_TO_NED = np.array([0.0, 1.0, 0.0, 0.0])
#: Half turn about the north-east bisector: ENU -> NED.
Q_ENU_TO_NED = np.array([0.0, math.sqrt(0.5), math.sqrt(0.5), 0.0])
#: NED -> NED (peers that are NED already).
Q_IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])

#: Package (import name, PyPI name) each peer needs; ``None``: no package.
PEER_PACKAGES: dict[str, tuple[str, str] | None] = {
    "gyro-only": None,
    "madgwick": ("ahrs", "ahrs"),
    "mahony": ("ahrs", "ahrs"),
    "ahrs-ekf": ("ahrs", "ahrs"),
    "fusion": ("imufusion", "imufusion"),
    "vqf": ("vqf", "vqf"),
}


# ------------------------------------------------------------------ helpers
def _require(peer: str):
    """Import the package of ``peer`` or raise an ImportError naming the extra."""
    pkg = PEER_PACKAGES[peer]
    if pkg is None:
        return None
    mod, dist = pkg
    try:
        return importlib.import_module(mod)
    except ImportError as exc:
        raise ImportError(
            f"peer '{peer}' needs the package '{dist}', which is not installed; install the "
            f"extra with `pip install 'dualarc[{EXTRA}]'` (or `pip install {dist}`)"
        ) from exc


def _version(mod) -> str:
    try:
        from importlib.metadata import version

        return version(mod.__name__)
    except Exception:  # pragma: no cover - metadata missing
        return str(getattr(mod, "__version__", "unknown"))


def static_alignment(accel0) -> np.ndarray:
    """Body->NED quaternion (..., 4) levelled from a specific force sample (..., 3), yaw 0.

    Roll ``atan2(-f_y, -f_z)``, pitch ``atan2(f_x, hypot(f_y, f_z))`` (a level body reads
    ``f = (0, 0, -g)``)."""
    f = as_array("accel0", accel0, trailing=(3,))
    roll = np.arctan2(-f[..., 1], -f[..., 2])
    pitch = np.arctan2(f[..., 0], np.hypot(f[..., 1], f[..., 2]))
    return euler_to_quat(roll, pitch, np.zeros_like(roll))


def _inputs(log: Any, peer: str):
    t = as_array("log.time", log.time, ndim=1)
    gyro = as_array("log.gyro", log.gyro, trailing=(3,), ndim=3, finite=False)
    acc = as_array("log.accel", log.accel, trailing=(3,), ndim=3, finite=False)
    if gyro.shape != acc.shape or gyro.shape[1] != t.size:
        raise ValueError(
            f"log.gyro {gyro.shape}, log.accel {acc.shape} and log.time ({t.size},) disagree")
    if peer != "gyro-only":
        bad = ~(np.all(np.isfinite(gyro), axis=-1) & np.all(np.isfinite(acc), axis=-1))
        if np.any(bad):
            b, k = np.argwhere(bad)[0]
            raise ValueError(
                f"peer '{peer}' needs finite gyro and accel samples; run {b} sample {k} "
                f"(t = {t[k]:g} s) has a NaN (only 'gyro-only' holds missing gyro samples)")
    return t, gyro, acc


def _initial(initial, acc: np.ndarray) -> tuple[np.ndarray, str]:
    b = acc.shape[0]
    if initial is None:
        return quat_normalize(static_alignment(acc[:, 0])), "static alignment of accel[0]"
    q0 = as_array("initial", initial, trailing=(4,), ndim=(1, 2))
    return quat_normalize(np.broadcast_to(q0, (b, 4)).copy()), "given"


def to_peer(q_ned: np.ndarray, q_p2n: np.ndarray) -> np.ndarray:
    """Body->NED to body->peer frame: ``q_{P->NED}^* (x) q``, with ``q_p2n`` the peer's frame
    to NED (:data:`Q_NWU_TO_NED`, :data:`Q_ENU_TO_NED`)."""
    return quat_multiply(quat_conjugate(q_p2n), q_ned)


def to_ned(q_peer: np.ndarray, q_p2n: np.ndarray) -> np.ndarray:
    """Body->peer frame to body->NED: ``q_{P->NED} (x) q_P``, normalised, ``q0 >= 0``."""
    q = quat_multiply(q_p2n, q_peer)
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    q = q / np.where(n > 0.0, n, np.nan)
    return np.where(q[..., :1] < 0.0, -q, q)


def _dt_info(t: np.ndarray) -> tuple[np.ndarray, float, bool]:
    dts = np.diff(t)
    dt_med = float(np.median(dts)) if dts.size else 0.01
    uniform = bool(dts.size == 0 or np.max(np.abs(dts - dt_med)) <= 1e-6 * dt_med)
    return dts, dt_med, uniform


def _package(name: str, label: str, t, q_ned, bias, std, meta, flags=None) -> AttitudeEstimate:
    b, n = q_ned.shape[:2]
    finite = np.all(np.isfinite(q_ned), axis=-1)
    status = np.where(finite.all(axis=1), -1, np.argmin(finite, axis=1)).astype(np.int64)
    euler = np.full((b, n, 3), np.nan)
    euler[finite] = quat_to_euler(q_ned[finite])
    meta = {"peer": name, **meta, "failed_runs": [int(i) for i in np.flatnonzero(status >= 0)]}
    return AttitudeEstimate(
        time=t, quaternion=q_ned, euler=euler, bias=bias, velocity=None, covariance=None,
        std=std, innovations=np.full((b, n, 6), np.nan), nis=np.full((b, n, 2), np.nan),
        flags=np.zeros((b, n), dtype=np.int64) if flags is None else flags, status=status,
        label=label, metadata=meta)


# ------------------------------------------------------------------ gyro only
@njit
def _integrate(q0, gyro, dts, bias, held, q_out, flags):
    """q_k = q_{k-1} (x) exp([0, (mean of gyro k-1, k - bias) dt / 2]); NaN gyro held."""
    nb, ns = gyro.shape[0], gyro.shape[1]
    for b in range(nb):
        w, x, y, z = q0[b, 0], q0[b, 1], q0[b, 2], q0[b, 3]
        gx, gy, gz = gyro[b, 0, 0], gyro[b, 0, 1], gyro[b, 0, 2]
        if not (math.isfinite(gx) and math.isfinite(gy) and math.isfinite(gz)):
            gx, gy, gz = bias[b, 0], bias[b, 1], bias[b, 2]
            flags[b, 0] = held
        q_out[b, 0, 0], q_out[b, 0, 1], q_out[b, 0, 2], q_out[b, 0, 3] = w, x, y, z
        for k in range(1, ns):
            hx, hy, hz = gyro[b, k, 0], gyro[b, k, 1], gyro[b, k, 2]
            if not (math.isfinite(hx) and math.isfinite(hy) and math.isfinite(hz)):
                hx, hy, hz = gx, gy, gz
                flags[b, k] = held
            dt = dts[k - 1]
            ax = (0.5 * (gx + hx) - bias[b, 0]) * dt
            ay = (0.5 * (gy + hy) - bias[b, 1]) * dt
            az = (0.5 * (gz + hz) - bias[b, 2]) * dt
            gx, gy, gz = hx, hy, hz
            ang = math.sqrt(ax * ax + ay * ay + az * az)
            if ang < 1e-4:
                s = 0.5 - ang * ang / 48.0
            else:
                s = math.sin(0.5 * ang) / ang
            pw, px, py, pz = math.cos(0.5 * ang), s * ax, s * ay, s * az
            w, x, y, z = (w * pw - x * px - y * py - z * pz,
                          w * px + x * pw + y * pz - z * py,
                          w * py - x * pz + y * pw + z * px,
                          w * pz + x * py - y * px + z * pw)
            nq = math.sqrt(w * w + x * x + y * y + z * z)
            w, x, y, z = w / nq, x / nq, y / nq, z / nq
            q_out[b, k, 0], q_out[b, k, 1], q_out[b, k, 2], q_out[b, k, 3] = w, x, y, z


def gyro_only(log: Any, initial=None, *, bias=None) -> AttitudeEstimate:
    """Integrate the gyro alone (no peer library): ``q_k = q_{k-1} (x) exp([0, w dt / 2])``
    with ``w`` the trapezoidal mean of the gyro samples at ``t_{k-1}`` and ``t_k`` minus the
    assumed ``bias`` (rad/s, (3,) or (B, 3), default 0), exact for a rate constant over the
    step.  ``initial`` body->NED (default: static alignment of the first accel sample).  A NaN
    gyro sample is replaced by the last finite one (flag ``F_GYRO_HELD``)."""
    t, gyro, acc = _inputs(log, "gyro-only")
    q0, how = _initial(initial, acc)
    nb, ns = gyro.shape[:2]
    b = np.zeros((nb, 3)) if bias is None else np.broadcast_to(
        as_array("bias", bias, trailing=(3,), ndim=(1, 2)), (nb, 3)).copy()
    q = np.empty((nb, ns, 4))
    flags = np.zeros((nb, ns), dtype=np.int64)
    _integrate(kernel_input(q0), kernel_input(gyro), kernel_input(np.diff(t)), b, F_GYRO_HELD,
               q, flags)
    q = np.where(q[..., :1] < 0.0, -q, q)
    return _package("gyro-only", "gyro integration only", t, q,
                    np.repeat(b[:, None, :], ns, axis=1), np.full((nb, ns, 6), np.nan),
                    {"package": None, "nav_frame": "NED", "initial": how,
                     "integration": "exact quaternion, trapezoidal mean of the gyro"}, flags)


# ------------------------------------------------------------------ ahrs
def _ahrs_loop(peer: str, log: Any, initial, make, q_p2n, *, label: str, nav: str,
               kw: dict) -> AttitudeEstimate:
    mod = _require(peer)
    t, gyro, acc = _inputs(log, peer)
    q0, how = _initial(initial, acc)
    qp0 = to_peer(q0, q_p2n)
    dts, dt_med, _ = _dt_info(t)
    nb, ns = gyro.shape[:2]
    qp = np.empty((nb, ns, 4))
    bias = np.full((nb, ns, 3), np.nan)
    std = np.full((nb, ns, 6), np.nan)
    for i in range(nb):
        flt, step, after = make(mod, 1.0 / dt_med, kw)
        q = qp0[i].copy()
        qp[i, 0] = q
        after(flt, q, i, 0, bias, std)
        g, a = gyro[i], acc[i]
        for k in range(1, ns):
            q = step(flt, q, g[k], a[k], float(dts[k - 1]))
            qp[i, k] = q
            after(flt, q, i, k, bias, std)
    return _package(peer, label, t, to_ned(qp, q_p2n), bias, std,
                    {"package": "ahrs", "version": _version(mod), "nav_frame": nav,
                     "q_peer_to_ned": q_p2n.tolist(), "initial": how, "params": dict(kw),
                     "inputs": "gyro rad/s and specific force m/s^2, body FRD, unchanged"})


def _noop(flt, q, i, k, bias, std) -> None:
    return None


def madgwick(log: Any, initial=None, **kw) -> AttitudeEstimate:
    """``ahrs.filters.Madgwick.updateIMU`` per sample (keyword arguments go to the
    constructor, e.g. ``gain``; default ``frequency`` = the log's rate).  Earth frame z up
    (NWU); no bias estimate."""

    def make(mod, fs, kw):
        flt = mod.filters.Madgwick(**{"frequency": fs, **kw})
        return flt, lambda f, q, g, a, dt: f.updateIMU(q, gyr=g, acc=a, dt=dt), _noop

    return _ahrs_loop("madgwick", log, initial, make, Q_NWU_TO_NED,
                      label="Madgwick (ahrs), gyro + accelerometer", nav="NWU (z up)", kw=kw)


def mahony(log: Any, initial=None, **kw) -> AttitudeEstimate:
    """``ahrs.filters.Mahony.updateIMU`` per sample (constructor keywords ``k_P``, ``k_I``,
    ``b0``, ...).  Earth frame z up (NWU); its integral term ``b`` (body, rad/s, subtracted
    from the gyro) is returned as the bias estimate."""

    def make(mod, fs, kw):
        flt = mod.filters.Mahony(**{"frequency": fs, **kw})

        def after(f, q, i, k, bias, std):
            bias[i, k] = f.b

        return flt, lambda f, q, g, a, dt: f.updateIMU(q, gyr=g, acc=a, dt=dt), after

    return _ahrs_loop("mahony", log, initial, make, Q_NWU_TO_NED,
                      label="Mahony (ahrs), gyro + accelerometer", nav="NWU (z up)", kw=kw)


def _quat_left_conj_vec(q: np.ndarray) -> np.ndarray:
    """Rows 1..3 of the matrix of ``dq -> q^* (x) dq`` (3 x 4)."""
    w, x, y, z = q
    return np.array([[-x, w, z, -y], [-y, -z, w, x], [-z, y, -x, w]])


def ahrs_ekf(log: Any, initial=None, **kw) -> AttitudeEstimate:
    """``ahrs.filters.EKF(frame='NED').update`` per sample (constructor keywords, e.g.
    ``noises``).  With the specific force as input its "NED" frame is z up (module docstring).
    No bias; ``std[..., 0:3]`` is the body-frame attitude sigma ``2 [q^* (x) dq]_vec`` of its
    4x4 quaternion covariance (invariant under the frame conversion)."""
    if kw.get("frame", "NED") != "NED":
        raise ValueError("ahrs_ekf: the adapter fixes frame='NED' (see the module docstring)")
    kw = {k: v for k, v in kw.items() if k != "frame"}

    def make(mod, fs, kw):
        flt = mod.filters.EKF(**{"frequency": fs, **kw, "frame": "NED"})

        def after(f, q, i, k, bias, std):
            M = _quat_left_conj_vec(q)
            C = 4.0 * M @ f.P @ M.T
            std[i, k, 0:3] = np.sqrt(np.maximum(np.diag(C), 0.0))

        return flt, lambda f, q, g, a, dt: f.update(q, gyr=g, acc=a, dt=dt), after

    return _ahrs_loop("ahrs-ekf", log, initial, make, Q_NWU_TO_NED,
                      label="EKF (ahrs), gyro + accelerometer",
                      nav="ahrs 'NED' with specific force = NWU (z up)", kw=kw)


# ------------------------------------------------------------------ imufusion
def fusion(log: Any, initial=None, *, gain: float = 0.5, gyroscope_range: float = 2000.0,
           acceleration_rejection: float = 10.0, rejection_timeout: float = 5.0,
           skip_startup: bool = True) -> AttitudeEstimate:
    """x-io Fusion (``imufusion.Ahrs.update_no_magnetometer``) in its NED convention.

    Inputs converted to deg/s and g.  Settings: ``gain``, ``gyroscope_range`` (deg/s),
    ``acceleration_rejection`` (deg), ``rejection_timeout`` (s); the settings are assigned one
    by one after construction and read back, because imufusion 1.3.3's ``AhrsSettings(...)``
    constructor ignores ``convention``.  ``skip_startup`` (default) starts from ``initial``
    instead of Fusion's 3 s high-gain start-up.  No bias estimate."""
    mod = _require("fusion")
    t, gyro, acc = _inputs(log, "fusion")
    q0, how = _initial(initial, acc)
    dts, dt_med, uniform = _dt_info(t)
    nb, ns = gyro.shape[:2]
    g_deg = np.ascontiguousarray(gyro / DEG)
    a_g = np.ascontiguousarray(acc / G0)
    want = {"sample_rate": 1.0 / dt_med, "convention": mod.CONVENTION_NED, "gain": gain,
            "gyroscope_range": gyroscope_range, "acceleration_rejection": acceleration_rejection,
            "magnetic_rejection": 0.0, "rejection_timeout": rejection_timeout}
    settings = mod.AhrsSettings()
    for key, val in want.items():
        setattr(settings, key, val)
    for key, val in want.items():
        got = getattr(settings, key)
        if not np.isclose(float(got), float(val)):
            raise RuntimeError(f"imufusion ignored AhrsSettings.{key} = {val!r} (reads {got!r})")
    q = np.empty((nb, ns, 4))
    for i in range(nb):
        ahrs = mod.Ahrs()
        ahrs.set_settings(settings)
        if skip_startup:
            ahrs.skip_startup()
        ahrs.set_quaternion(np.ascontiguousarray(q0[i]))
        q[i, 0] = ahrs.get_quaternion()
        gi, ai = g_deg[i], a_g[i]
        upd, get = ahrs.update_no_magnetometer, ahrs.get_quaternion
        for k in range(1, ns):
            if not uniform:
                ahrs.set_sample_period(float(dts[k - 1]))
            upd(gi[k], ai[k])
            q[i, k] = get()
    return _package("fusion", "Fusion (imufusion), gyro + accelerometer", t,
                    to_ned(q, Q_IDENTITY), np.full((nb, ns, 3), np.nan),
                    np.full((nb, ns, 6), np.nan),
                    {"package": "imufusion", "version": _version(mod), "nav_frame": "NED",
                     "q_peer_to_ned": Q_IDENTITY.tolist(), "initial": how,
                     "skip_startup": skip_startup, "params": want,
                     "inputs": "gyro deg/s, specific force g, body FRD"})


# ------------------------------------------------------------------ vqf
def vqf(log: Any, initial=None, **kw) -> AttitudeEstimate:
    """VQF (``vqf.VQF.updateBatch``, 6D) with its rest and motion bias estimation.

    Keyword arguments go to ``vqf.VQF(gyrTs, **kw)`` (e.g. ``tauAcc``,
    ``motionBiasEstEnabled``).  ``gyrTs`` is the log's median step (VQF needs a uniform rate).
    Earth frame ENU; the body frame is the log's FRD, so VQF's bias (rad/s, subtracted from the
    gyro) is already the project's; its ``biasSigma`` goes to ``std[..., 3:6]``.  The initial
    attitude enters as VQF's ``gyrQuat`` state (``accQuat`` identity)."""
    mod = _require("vqf")
    t, gyro, acc = _inputs(log, "vqf")
    q0, how = _initial(initial, acc)
    qp0 = to_peer(q0, Q_ENU_TO_NED)
    _, dt_med, uniform = _dt_info(t)
    if not uniform:
        warnings.warn(f"vqf: the log's time grid is not uniform; VQF runs at its median step "
                      f"{dt_med:g} s", RuntimeWarning, stacklevel=2)
    nb, ns = gyro.shape[:2]
    qp = np.empty((nb, ns, 4))
    bias = np.empty((nb, ns, 3))
    std = np.full((nb, ns, 6), np.nan)
    for i in range(nb):
        flt = mod.VQF(dt_med, **kw)
        state = flt.state
        state["gyrQuat"] = np.ascontiguousarray(qp0[i])
        flt.state = state
        qp[i, 0] = qp0[i]
        bias[i, 0] = flt.getBiasEstimate()[0]
        std[i, 0, 3:6] = flt.getBiasEstimate()[1]
        if ns > 1:
            out = flt.updateBatch(np.ascontiguousarray(gyro[i, 1:], dtype=np.float64),
                                  np.ascontiguousarray(acc[i, 1:], dtype=np.float64))
            qp[i, 1:] = out["quat6D"]
            bias[i, 1:] = out["bias"]
            std[i, 1:, 3:6] = np.asarray(out["biasSigma"])[:, None]
    return _package("vqf", "VQF (vqf), gyro + accelerometer", t, to_ned(qp, Q_ENU_TO_NED),
                    bias, std,
                    {"package": "vqf", "version": _version(mod), "nav_frame": "ENU",
                     "q_peer_to_ned": Q_ENU_TO_NED.tolist(), "initial": how,
                     "params": {"gyrTs": dt_med, **kw}, "uniform_time": uniform,
                     "inputs": "gyro rad/s and specific force m/s^2, body FRD, unchanged"})


# ------------------------------------------------------------------ registry
PEERS: dict[str, Callable[..., AttitudeEstimate]] = {
    "gyro-only": gyro_only,
    "madgwick": madgwick,
    "mahony": mahony,
    "ahrs-ekf": ahrs_ekf,
    "fusion": fusion,
    "vqf": vqf,
}


def available_peers() -> list[str]:
    """Names of the peers whose package imports here (``gyro-only`` always)."""
    out = []
    for name in PEERS:
        try:
            _require(name)
        except ImportError:
            continue
        out.append(name)
    return out


def run_peer(name: str, log: Any, **kw) -> AttitudeEstimate:
    """Run the peer ``name`` (a key of :data:`PEERS`) on ``log``; ``kw`` go to its adapter.

    Raises ``ValueError`` for an unknown name and ``ImportError`` naming the extra when the
    peer's package is missing."""
    if name not in PEERS:
        raise ValueError(f"unknown peer {name!r}; choose one of {sorted(PEERS)}")
    _require(name)
    return PEERS[name](log, **kw)
