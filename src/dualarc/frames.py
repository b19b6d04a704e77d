"""Sensor axes and navigation frames other than the project's body FRD / NED (issue 22).

Inside ``dualarc`` every vector is in body axes x forward, y right, z down (FRD) and every
attitude rotates body vectors into NED (``docs/conventions.md``).  Data from elsewhere often use
other axes: ``vqf``, ``ahrs`` and ``imufusion`` users with z-up data have sensor axes x forward,
y left, z up (FLU, an accelerometer at rest reads +9.81 on z) and want quaternions into ENU.
This module converts at the edges, in both directions.

**The sensor frame** (``frame=``): a name of :data:`SENSOR_FRAMES` (``"FRD"``, ``"FLU"``,
``"RFU"``) or a 3x3 proper rotation matrix ``R_sensor_to_body`` (``v_body = R @ v_sensor``:
its columns are the sensor axes written in body FRD axes), checked orthonormal with
determinant +1.  Gyro, accelerometer and magnetometer vectors (``(..., 3)``) go into body FRD
with :func:`vectors_to_body`.

**The output quaternion rule**: the quaternion returned for ``frame=S`` and
``output_frame=N`` rotates *sensor-S* vectors into *navigation frame N*,
``v_N = q (x) [0, v_S] (x) q*``, i.e. the attitude in the user's own frames (what ``vqf``
returns for its ENU frame and the sensor axes it is given).  From the filter's body-FRD-to-NED
quaternion ``q_bn``::

    q_out = q(NED -> N) (x) q_bn (x) q(S -> FRD)

(Hamilton products, scalar first; ``R(q1 (x) q2) = R(q1) R(q2)``).  ``q(NED -> ENU)`` is the
180 deg turn about ``(1, 1, 0)/sqrt(2)`` in NED, ``[0, 1/sqrt2, 1/sqrt2, 0]``
(``x_ENU = y_NED``, ``y_ENU = x_NED``, ``z_ENU = -z_NED``); ``q(FLU -> FRD)`` is the 180 deg
turn about x, ``[0, 1, 0, 0]``.  With ``frame="FRD"`` and ``output_frame="NED"`` nothing is
multiplied: the filter's numbers come back unchanged.  The conversion multiplies by constant
quaternions, so the sign continuity of the filter's output is kept (``q`` and ``-q`` are the
same rotation; no ``q0 >= 0`` normalisation is applied).  ``quaternion_order="xyzw"`` (scipy,
ROS, Eigen's storage) puts the scalar last; ``"wxyz"`` (the default, ``vqf``, ``ahrs``) first.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .attitude import dcm_to_quat, quat_conjugate, quat_multiply
from .validation import as_array, choice, describe

__all__ = ["NAV_FRAMES", "QUATERNION_ORDERS", "SENSOR_FRAMES", "frame_label",
           "is_identity", "nav_rotation", "quaternion_from_frames", "quaternion_to_frames",
           "reorder_quaternion", "sensor_to_body", "vectors_from_body", "vectors_to_body"]

#: Named sensor axes -> ``R_sensor_to_body`` (``v_body = R @ v_sensor``).  ``"FLU"``: x
#: forward, y left, z up; ``"RFU"``: x right, y forward, z up (phones, some ENU-style boards).
SENSOR_FRAMES: dict[str, np.ndarray] = {
    "FRD": np.eye(3),
    "FLU": np.diag([1.0, -1.0, -1.0]),
    "RFU": np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]),
}
#: Navigation frames -> ``R_NED_to_nav`` (``v_nav = R @ v_ned``).
NAV_FRAMES: dict[str, np.ndarray] = {
    "NED": np.eye(3),
    "ENU": np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]),
}
#: Quaternion component orders: scalar first or scalar last.
QUATERNION_ORDERS = ("wxyz", "xyzw")

#: Tolerance of the orthonormality and determinant checks of a mounting matrix.
ROTATION_TOL = 1e-6

for _m in (*SENSOR_FRAMES.values(), *NAV_FRAMES.values()):
    _m.setflags(write=False)


def sensor_to_body(frame: Any = "FRD", name: str = "frame") -> np.ndarray:
    """``R_sensor_to_body`` (3, 3) for ``frame``: a name of :data:`SENSOR_FRAMES`
    (case-insensitive) or a 3x3 proper rotation matrix, checked.  ``name`` is the argument
    named in the errors."""
    if isinstance(frame, str):
        key = frame.upper()
        if key in SENSOR_FRAMES:
            return SENSOR_FRAMES[key]
        hint = ""
        if key in NAV_FRAMES:
            hint = (f" ('{frame}' names a navigation frame: for z-up sensor axes pass 'FLU' "
                    "(x forward, y left, z up) or 'RFU' (x right, y forward, z up); the "
                    "navigation frame of the output is 'output_frame')")
        raise ValueError(f"argument '{name}' must be one of "
                         f"{', '.join(repr(k) for k in SENSOR_FRAMES)} or a 3x3 rotation matrix "
                         f"R_sensor_to_body; got {frame!r}{hint}")
    try:
        R = np.asarray(frame, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"argument '{name}' must be a sensor frame name "
                        f"({', '.join(repr(k) for k in SENSOR_FRAMES)}) or a 3x3 rotation "
                        f"matrix R_sensor_to_body; got {describe(frame)}") from None
    if R.shape != (3, 3):
        raise ValueError(f"argument '{name}' must be a sensor frame name "
                         f"({', '.join(repr(k) for k in SENSOR_FRAMES)}) or a 3x3 rotation "
                         f"matrix R_sensor_to_body; got shape {R.shape}")
    if not np.all(np.isfinite(R)):
        raise ValueError(f"argument '{name}' must be a finite 3x3 rotation matrix; got "
                         f"{R.tolist()}")
    err = float(np.max(np.abs(R.T @ R - np.eye(3))))
    if err > ROTATION_TOL:
        raise ValueError(f"argument '{name}' must be an orthonormal 3x3 matrix (R^T R = I to "
                         f"{ROTATION_TOL:g}); got {R.tolist()} (largest |R^T R - I| = "
                         f"{err:.3g})")
    det = float(np.linalg.det(R))
    if det < 0.0:
        raise ValueError(f"argument '{name}' must be a proper rotation (det +1), not a "
                         f"reflection: a left-handed sensor frame cannot be rotated into body "
                         f"axes; got det = {det:.6g} for {R.tolist()}")
    out = R.copy()
    out.setflags(write=False)
    return out


def nav_rotation(output_frame: str = "NED") -> np.ndarray:
    """``R_NED_to_nav`` (3, 3) for ``output_frame`` (``"NED"`` or ``"ENU"``)."""
    key = choice("output_frame", output_frame, tuple(NAV_FRAMES))
    return NAV_FRAMES[key]


def is_identity(R: np.ndarray) -> bool:
    """Whether ``R`` is exactly the identity (then conversions are skipped, bit for bit)."""
    return bool(np.array_equal(R, np.eye(3)))


def frame_label(frame: Any) -> str | list[list[float]]:
    """``frame`` as recorded in metadata: its upper-case name, or the matrix as nested lists."""
    R = sensor_to_body(frame)
    if isinstance(frame, str):
        return frame.upper()
    return [[float(x) for x in row] for row in R]


def vectors_to_body(v: Any, frame: Any = "FRD", name: str = "v") -> np.ndarray:
    """Vectors ``(..., 3)`` in the sensor axes ``frame`` -> body FRD (``R @ v``).  NaN rows
    (missing samples) stay NaN.  ``frame="FRD"`` returns the values unchanged (as float)."""
    R = sensor_to_body(frame)
    arr = as_array(name, v, trailing=(3,), finite=False)
    if is_identity(R):
        return arr
    return arr @ R.T


def vectors_from_body(v: Any, frame: Any = "FRD", name: str = "v") -> np.ndarray:
    """Body FRD vectors ``(..., 3)`` -> the sensor axes ``frame`` (``R^T @ v``)."""
    R = sensor_to_body(frame)
    arr = as_array(name, v, trailing=(3,), finite=False)
    if is_identity(R):
        return arr
    return arr @ R


def reorder_quaternion(q: Any, from_order: str = "wxyz", to_order: str = "xyzw") -> np.ndarray:
    """``q`` (..., 4) from one component order of :data:`QUATERNION_ORDERS` to another."""
    a = choice("quaternion_order", from_order, QUATERNION_ORDERS)
    b = choice("quaternion_order", to_order, QUATERNION_ORDERS)
    arr = as_array("q", q, trailing=(4,), finite=False)
    if a == b:
        return arr
    if a == "wxyz":
        return np.concatenate([arr[..., 1:], arr[..., :1]], axis=-1)
    return np.concatenate([arr[..., 3:], arr[..., :3]], axis=-1)


def _times(left: np.ndarray | None, q: np.ndarray, right: np.ndarray | None) -> np.ndarray:
    """``left (x) q (x) right`` (either side ``None``: left out) for every row of ``q``
    (..., 4); a row that is not finite (a failed run, a reference the tracker lost) stays
    NaN, the others are exactly the product of the whole array."""
    ok = np.all(np.isfinite(q), axis=-1)
    rows = q if ok.all() else np.where(ok[..., None], q, np.array([1.0, 0.0, 0.0, 0.0]))
    if left is not None:
        rows = quat_multiply(left, rows)
    if right is not None:
        rows = quat_multiply(rows, right)
    return rows if ok.all() else np.where(ok[..., None], rows, np.nan)


def quaternion_to_frames(q_bn: Any, frame: Any = "FRD", output_frame: str = "NED",
                         quaternion_order: str = "wxyz") -> np.ndarray:
    """The filter's quaternions ``q_bn`` (..., 4), body FRD -> NED, scalar first, as the
    quaternions rotating ``frame`` sensor vectors into ``output_frame`` in
    ``quaternion_order`` (the module's rule: ``q(NED -> N) (x) q_bn (x) q(S -> FRD)``).
    The defaults return ``q_bn`` unchanged.  NaN rows stay NaN."""
    R_sb = sensor_to_body(frame)
    R_nav = nav_rotation(output_frame)
    order = choice("quaternion_order", quaternion_order, QUATERNION_ORDERS)
    q = as_array("q_bn", q_bn, trailing=(4,), finite=False)
    if not is_identity(R_sb):
        q = _times(None, q, dcm_to_quat(R_sb))
    if not is_identity(R_nav):
        q = _times(dcm_to_quat(R_nav), q, None)
    return reorder_quaternion(q, "wxyz", order)


def quaternion_from_frames(q: Any, frame: Any = "FRD", output_frame: str = "NED",
                           quaternion_order: str = "wxyz") -> np.ndarray:
    """The inverse of :func:`quaternion_to_frames`: quaternions rotating ``frame`` sensor
    vectors into ``output_frame`` (in ``quaternion_order``) -> body FRD -> NED, scalar first.
    NaN rows stay NaN."""
    R_sb = sensor_to_body(frame)
    R_nav = nav_rotation(output_frame)
    out = reorder_quaternion(q, quaternion_order, "wxyz")
    if not is_identity(R_nav):
        out = _times(quat_conjugate(dcm_to_quat(R_nav)), out, None)
    if not is_identity(R_sb):
        out = _times(None, out, quat_conjugate(dcm_to_quat(R_sb)))
    return out
