"""Attitude mathematics in the project convention (see ``docs/conventions.md``).

* Quaternions are scalar-first Hamilton, ``q = [q0, qx, qy, qz]``.
* ``q`` rotates body vectors into NED: ``v_ned = q (x) [0, v_body] (x) q*``.
* ``R(q)`` (:func:`quat_to_dcm`) is the body-to-NED matrix; ``A(q) = R(q)^T``
  (:func:`quat_to_dcm_ned_to_body`) is the NED-to-body matrix of thesis Eq 2.37, whose printed
  entry (2,3) is read as ``2(q_y q_z + q_x q_0)`` (as printed the matrix is not orthogonal).
* Euler angles are the aerospace 3-2-1 sequence (yaw psi, pitch theta, roll phi).

Every function is vectorised over any number of leading (batch) axes: quaternions have shape
``(..., 4)``, vectors ``(..., 3)``, matrices ``(..., 3, 3)``.
"""

from __future__ import annotations

import numpy as np

from .validation import as_array

__all__ = [
    "dcm_to_quat",
    "euler_rates",
    "euler_to_dcm",
    "euler_to_quat",
    "omega_matrix",
    "quat_conjugate",
    "quat_error_angle",
    "quat_multiply",
    "quat_normalize",
    "quat_propagate",
    "quat_rotate",
    "quat_to_dcm",
    "quat_to_dcm_ned_to_body",
    "quat_to_euler",
    "quat_to_rotvec",
    "rotvec_to_quat",
    "skew",
    "tilt_angle",
]

#: Below this rotation angle (rad) the series forms of sin(x)/x are used.
_SMALL_ANGLE = 1e-4


def skew(v) -> np.ndarray:
    """Cross-product matrix ``[v x]`` with ``skew(a) @ b == cross(a, b)``; shape ``(..., 3, 3)``."""
    v = as_array("v", v, trailing=(3,))
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    o = np.zeros_like(x)
    return np.stack(
        [np.stack([o, -z, y], -1), np.stack([z, o, -x], -1), np.stack([-y, x, o], -1)], -2
    )


def quat_multiply(p, q) -> np.ndarray:
    """Hamilton product ``p (x) q`` (thesis Eq 2.35 / B.4), scalar first; broadcasts."""
    p = as_array("p", p, trailing=(4,))
    q = as_array("q", q, trailing=(4,))
    p0, px, py, pz = np.moveaxis(p, -1, 0)
    q0, qx, qy, qz = np.moveaxis(q, -1, 0)
    return np.stack(
        [
            p0 * q0 - px * qx - py * qy - pz * qz,
            p0 * qx + px * q0 + py * qz - pz * qy,
            p0 * qy - px * qz + py * q0 + pz * qx,
            p0 * qz + px * qy - py * qx + pz * q0,
        ],
        -1,
    )


def quat_conjugate(q) -> np.ndarray:
    """Conjugate ``q*`` (Eq 2.33); the inverse of a unit quaternion."""
    q = as_array("q", q, trailing=(4,))
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def quat_normalize(q) -> np.ndarray:
    """Unit quaternion ``q / |q|`` (Eq 2.34) with the sign chosen so that ``q0 >= 0``.

    Raises ``ValueError`` for a zero quaternion.
    """
    q = as_array("q", q, trailing=(4,))
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    if np.any(n == 0.0):
        raise ValueError("argument 'q' must be non-zero to normalise; got a zero quaternion")
    out = q / n
    return np.where(out[..., :1] < 0.0, -out, out)


def quat_to_dcm(q) -> np.ndarray:
    """Body-to-NED rotation matrix ``R(q)``: ``v_ned = R @ v_body``.  Shape ``(..., 3, 3)``."""
    q = as_array("q", q, trailing=(4,))
    w, x, y, z = np.moveaxis(q, -1, 0)
    ww, xx, yy, zz = w * w, x * x, y * y, z * z
    return np.stack(
        [
            np.stack([ww + xx - yy - zz, 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), ww - xx + yy - zz, 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), ww - xx - yy + zz], -1),
        ],
        -2,
    )


def quat_to_dcm_ned_to_body(q) -> np.ndarray:
    """NED-to-body matrix ``A(q) = R(q)^T`` of thesis Eq 2.37 (entry (2,3) corrected)."""
    return np.swapaxes(quat_to_dcm(q), -1, -2)


def quat_rotate(q, v) -> np.ndarray:
    """Rotate body vectors into NED: ``R(q) @ v`` (broadcasts over leading axes)."""
    R = quat_to_dcm(q)
    v = as_array("v", v, trailing=(3,))
    return np.einsum("...ij,...j->...i", R, v)


def dcm_to_quat(R) -> np.ndarray:
    """Unit quaternion from a body-to-NED matrix ``R`` (inverse of :func:`quat_to_dcm`).

    Eqs 2.46-2.47 divide by ``q0`` and fail near 180 deg rotations; this uses Shepperd's method
    (largest of the four squared components) instead, which is exact everywhere.  ``q0 >= 0``.
    """
    R = as_array("R", R, trailing=(3, 3))
    t = np.stack(
        [
            1 + R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2],
            1 + R[..., 0, 0] - R[..., 1, 1] - R[..., 2, 2],
            1 - R[..., 0, 0] + R[..., 1, 1] - R[..., 2, 2],
            1 - R[..., 0, 0] - R[..., 1, 1] + R[..., 2, 2],
        ],
        -1,
    )
    k = np.argmax(t, axis=-1)
    s = 0.5 / np.sqrt(np.take_along_axis(t, k[..., None], -1)[..., 0])
    r21m12 = R[..., 2, 1] - R[..., 1, 2]
    r02m20 = R[..., 0, 2] - R[..., 2, 0]
    r10m01 = R[..., 1, 0] - R[..., 0, 1]
    r01p10 = R[..., 0, 1] + R[..., 1, 0]
    r02p20 = R[..., 0, 2] + R[..., 2, 0]
    r12p21 = R[..., 1, 2] + R[..., 2, 1]
    tk = 0.25 / s
    cand = np.stack(
        [
            np.stack([tk, r21m12 * s, r02m20 * s, r10m01 * s], -1),
            np.stack([r21m12 * s, tk, r01p10 * s, r02p20 * s], -1),
            np.stack([r02m20 * s, r01p10 * s, tk, r12p21 * s], -1),
            np.stack([r10m01 * s, r02p20 * s, r12p21 * s, tk], -1),
        ],
        -2,
    )
    q = np.take_along_axis(cand, k[..., None, None], -2)[..., 0, :]
    return quat_normalize(q)


def euler_to_quat(phi, theta, psi) -> np.ndarray:
    """Quaternion from 3-2-1 Euler angles (rad), thesis Eq 2.45 with its ``q_z`` corrected.

    Eq 2.45 prints ``q_z = s(ph/2)s(th/2)c(ps/2) - c(ph/2)c(th/2)s(ps/2)``, the negative of the
    correct ``c(ph/2)c(th/2)s(ps/2) - s(ph/2)s(th/2)c(ps/2)`` (see thesis-deviations.md).
    """
    phi = as_array("phi", phi)
    theta = as_array("theta", theta)
    psi = as_array("psi", psi)
    cph, sph = np.cos(phi / 2), np.sin(phi / 2)
    cth, sth = np.cos(theta / 2), np.sin(theta / 2)
    cps, sps = np.cos(psi / 2), np.sin(psi / 2)
    q = np.stack(
        np.broadcast_arrays(
            cph * cth * cps + sph * sth * sps,
            sph * cth * cps - cph * sth * sps,
            cph * sth * cps + sph * cth * sps,
            cph * cth * sps - sph * sth * cps,
        ),
        -1,
    )
    return np.where(q[..., :1] < 0.0, -q, q)


def euler_to_dcm(phi, theta, psi) -> np.ndarray:
    """Body-to-NED matrix from 3-2-1 Euler angles (Eq 2.18)."""
    return quat_to_dcm(euler_to_quat(phi, theta, psi))


def quat_to_euler(q, *, unit: bool = False, out: np.ndarray | None = None) -> np.ndarray:
    """3-2-1 Euler angles ``[phi, theta, psi]`` (rad) from a unit quaternion, Eqs 2.48-2.49.

    Returns shape ``(..., 3)``.  At gimbal lock (``|q0 qy - qx qz| = 1/2``, pitch +/-90 deg)
    only ``phi -/+ psi`` is defined: ``psi`` is set to zero and ``phi = 2 atan2(qx, q0)``
    (the printed Eq 2.49 branch ``asin(2 qx / cos(pi/4))`` does not return the roll angle; see
    thesis-deviations.md).  Within ``1e-10`` of the singularity in ``|q0 qy - qx qz|`` (pitch
    within about 2e-5 rad of +/-90 deg) Eq 2.48 is ill-conditioned, so there the well-conditioned
    forms are used: ``theta = atan2(2(q0 qy - qx qz), cos theta)`` with ``cos theta`` from the
    first column of ``R``, ``psi`` from Eq 2.48 and ``phi = psi + 2 atan2(qx - qz, q0 + qy)``
    (pitch up) or ``phi = -psi + 2 atan2(qx + qz, q0 - qy)`` (pitch down), both exact
    identities.  Only where ``cos theta < 1e-12`` are ``theta = +/-pi/2`` and ``psi = 0`` imposed
    (which moves the matrix by less than ``4e-12``).

    ``unit=True``: the quaternions are known to be unit (an estimator's output, renormalised at
    every step), so the normalisation is skipped (NaN rows then give NaN angles).  ``out``: an
    array of the result's shape to write the angles into (returned).
    """
    q = as_array("q", q, trailing=(4,), finite=False) if unit else quat_normalize(q)
    q0, x, y, z = np.moveaxis(q, -1, 0)
    s = q0 * y - x * z
    theta = np.arcsin(np.clip(2.0 * s, -1.0, 1.0))
    phi = np.arctan2(2 * (q0 * x + y * z), q0 * q0 - x * x - y * y + z * z)
    psi = np.arctan2(2 * (q0 * z + x * y), q0 * q0 + x * x - y * y - z * z)
    lock = np.abs(np.abs(s) - 0.5) < 1e-10
    if np.any(lock):
        # Near +/-90 deg pitch only phi -/+ psi is well conditioned, and it follows exactly from
        # q0 + qy = (c + s) cos((phi - psi)/2), qx - qz = (c + s) sin((phi - psi)/2) and
        # q0 - qy = (c - s) cos((phi + psi)/2), qx + qz = (c - s) sin((phi + psi)/2), with
        # c, s = cos, sin of theta/2.  Snapping theta to +/-pi/2 with psi = 0 across the whole
        # band (as before) moved the attitude by up to 2e-5 rad.
        up = s > 0.0
        comb = np.where(up, 2.0 * np.arctan2(x - z, q0 + y), 2.0 * np.arctan2(x + z, q0 - y))
        c_theta = np.hypot(q0 * q0 + x * x - y * y - z * z, 2 * (q0 * z + x * y))
        exact = c_theta < 1e-12
        psi_lock = np.where(exact, 0.0, psi)
        phi_lock = np.where(up, comb + psi_lock, comb - psi_lock)
        phi_lock = (phi_lock + np.pi) % (2 * np.pi) - np.pi
        theta_lock = np.where(exact, np.sign(s) * np.pi / 2, np.arctan2(2.0 * s, c_theta))
        phi = np.where(lock, phi_lock, phi)
        psi = np.where(lock, psi_lock, psi)
        theta = np.where(lock, theta_lock, theta)
    if out is None:
        return np.stack([phi, theta, psi], -1)
    out[..., 0], out[..., 1], out[..., 2] = phi, theta, psi
    return out


def euler_rates(euler, omega) -> np.ndarray:
    """Euler-angle rates ``[phi_dot, theta_dot, psi_dot]`` from body rates (Eq 2.22).

    Singular at ``theta = +/-90 deg`` (raises ``ValueError`` there).
    """
    euler = as_array("euler", euler, trailing=(3,))
    omega = as_array("omega", omega, trailing=(3,))
    phi, theta = euler[..., 0], euler[..., 1]
    ct = np.cos(theta)
    if np.any(np.abs(ct) < 1e-12):
        raise ValueError("argument 'euler' has pitch at +/-90 deg, where Eq 2.22 is singular")
    p, q, r = omega[..., 0], omega[..., 1], omega[..., 2]
    sp, cp, tt = np.sin(phi), np.cos(phi), np.tan(theta)
    return np.stack(
        [p + (q * sp + r * cp) * tt, q * cp - r * sp, (q * sp + r * cp) / ct], -1
    )


def rotvec_to_quat(v) -> np.ndarray:
    """Exponential map: rotation vector (axis times angle, rad) to unit quaternion."""
    v = as_array("v", v, trailing=(3,))
    a = np.linalg.norm(v, axis=-1, keepdims=True)
    half = 0.5 * a
    small = a < _SMALL_ANGLE
    safe = np.where(small, 1.0, a)
    k = np.where(small, 0.5 - a * a / 48.0, np.sin(half) / safe)
    return np.concatenate([np.cos(half), k * v], -1)


def quat_to_rotvec(q) -> np.ndarray:
    """Logarithm map: unit quaternion to rotation vector with angle in ``[0, pi]``."""
    q = quat_normalize(q)
    w = q[..., :1]
    v = q[..., 1:]
    s = np.linalg.norm(v, axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(s, w)
    small = s < _SMALL_ANGLE
    safe = np.where(small, 1.0, s)
    # Both branches are evaluated; keep the unused series branch off w = 0 (half turns).
    w_safe = np.where(small, w, 1.0)
    k = np.where(small, 2.0 / w_safe * (1.0 - s * s / (3.0 * w_safe * w_safe)), angle / safe)
    return k * v


def omega_matrix(omega) -> np.ndarray:
    """The 4x4 matrix ``K`` of Eq 2.51 with ``q_dot = K q = (1/2) q (x) [0, omega]``."""
    omega = as_array("omega", omega, trailing=(3,))
    p, q, r = omega[..., 0], omega[..., 1], omega[..., 2]
    o = np.zeros_like(p)
    return 0.5 * np.stack(
        [
            np.stack([o, -p, -q, -r], -1),
            np.stack([p, o, r, -q], -1),
            np.stack([q, -r, o, p], -1),
            np.stack([r, q, -p, o], -1),
        ],
        -2,
    )


def quat_propagate(q, omega, dt) -> np.ndarray:
    """Closed-form propagation at constant body rate, thesis Eq 2.52.

    ``q(t + dt) = [I cos(|w| dt / 2) + (2 / |w|) K sin(|w| dt / 2)] q(t)``, which equals
    ``q (x) exp([0, w dt / 2])``.  ``dt`` may be a scalar or broadcast against the batch.
    Small ``|w| dt`` uses the series of ``sin(x)/x``, so ``w = 0`` is exact.
    """
    q = as_array("q", q, trailing=(4,))
    omega = as_array("omega", omega, trailing=(3,))
    dt = as_array("dt", dt)
    return quat_multiply(q, rotvec_to_quat(omega * dt[..., None] if dt.ndim else omega * dt))


def quat_error_angle(q_est, q_ref) -> np.ndarray:
    """Angle (rad, in ``[0, pi]``) of the rotation between two attitudes."""
    q_est = as_array("q_est", q_est, trailing=(4,))
    q_ref = as_array("q_ref", q_ref, trailing=(4,))
    d = quat_multiply(quat_conjugate(q_ref), q_est)
    return 2.0 * np.arctan2(np.linalg.norm(d[..., 1:], axis=-1), np.abs(d[..., 0]))


def tilt_angle(q_a, q_b) -> np.ndarray:
    """Heading-free (inclination) angle, rad, between two attitudes that rotate body vectors
    into the same navigation frame with its vertical on z (NED, or ENU), shape
    ``q.shape[:-1]``: of the error rotation ``d = q_a (x) q_b^-1`` split into a rotation about
    the vertical (heading) and one about a horizontal axis, the latter's angle, ``2 acos(sqrt(
    d_w^2 + d_z^2))`` computed as the well-conditioned ``2 atan2(sqrt(d_x^2 + d_y^2),
    sqrt(d_w^2 + d_z^2))``; the same as the angle between the two verticals seen in body
    axes, whatever the headings.  Neither needs to be of unit length.  NaN where either is
    NaN."""
    qa = np.asarray(q_a, dtype=float)
    qb = np.asarray(q_b, dtype=float)
    shape = np.broadcast_shapes(qa.shape, qb.shape)
    bad = ~(np.all(np.isfinite(qa), axis=-1) & np.all(np.isfinite(qb), axis=-1))
    one = np.array([1.0, 0.0, 0.0, 0.0])
    qa = np.where(np.all(np.isfinite(qa), axis=-1, keepdims=True), qa, one)
    qb = np.where(np.all(np.isfinite(qb), axis=-1, keepdims=True), qb, one)
    d = quat_multiply(qa, quat_conjugate(qb))
    c = np.hypot(d[..., 0], d[..., 3])
    s = np.hypot(d[..., 1], d[..., 2])
    inc = np.broadcast_to(2.0 * np.arctan2(s, c), shape[:-1]).copy()
    inc[np.broadcast_to(bad, shape[:-1])] = np.nan
    return inc
