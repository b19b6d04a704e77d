"""Tests of the attitude mathematics (dualarc.attitude).

Convention under test: scalar-first Hamilton quaternion ``q = [q0, qx, qy, qz]`` rotating body
vectors into NED; ``R(q) = quat_to_dcm(q)`` is body->NED, ``A(q) = R(q)^T`` is NED->body (thesis
Eq 2.37 with entry (2,3) read as ``2(q_y q_z + q_x q_0)``); Euler angles are 3-2-1 (phi roll,
theta pitch, psi yaw) with Eq 2.18 the body->NED matrix and Eq 2.19 its transpose.

Oracles: the thesis equations written out symbolically here, an independent 4x4-matrix and
vector-form Hamilton product, ``scipy.spatial.transform.Rotation`` (scalar-LAST quaternions,
converted explicitly below), ``scipy.linalg.expm`` and a hand-written RK4 integrator.  Every
random draw comes from a seeded ``numpy.random.Generator``; hypothesis runs derandomised.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal
from scipy.linalg import expm
from scipy.spatial.transform import Rotation

from dualarc.attitude import (
    dcm_to_quat,
    euler_rates,
    euler_to_dcm,
    euler_to_quat,
    omega_matrix,
    quat_conjugate,
    quat_error_angle,
    quat_multiply,
    quat_normalize,
    quat_propagate,
    quat_rotate,
    quat_to_dcm,
    quat_to_dcm_ned_to_body,
    quat_to_euler,
    quat_to_rotvec,
    rotvec_to_quat,
    skew,
)

IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])
HALF_PI = np.pi / 2

HYP = settings(max_examples=60, deadline=None, derandomize=True, database=None)

# Unit quaternions for hypothesis: four bounded floats, kept away from the zero vector.
_components = st.floats(min_value=-1.0, max_value=1.0, allow_nan=False, allow_infinity=False)
unit_quats = (
    st.tuples(_components, _components, _components, _components)
    .map(np.array)
    .filter(lambda v: np.linalg.norm(v) > 0.1)
    .map(lambda v: v / np.linalg.norm(v))
)
angles_pm_pi = st.floats(
    min_value=-np.pi, max_value=np.pi, exclude_min=True, exclude_max=True, allow_nan=False
)
angles_pitch = st.floats(
    min_value=-HALF_PI, max_value=HALF_PI, exclude_min=True, exclude_max=True, allow_nan=False
)


# --------------------------------------------------------------------------------------------
# Independent oracles
# --------------------------------------------------------------------------------------------


def random_quats(rng: np.random.Generator, *shape: int) -> np.ndarray:
    """Unit quaternions, uniformly distributed on S^3, shape ``(*shape, 4)``."""
    q = rng.standard_normal((*shape, 4))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def random_axes(rng: np.random.Generator, n: int) -> np.ndarray:
    v = rng.standard_normal((n, 3))
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def random_euler(rng: np.random.Generator, n: int, pitch_margin: float = 0.0):
    phi = rng.uniform(-np.pi, np.pi, n)
    theta = rng.uniform(-HALF_PI + pitch_margin, HALF_PI - pitch_margin, n)
    psi = rng.uniform(-np.pi, np.pi, n)
    return phi, theta, psi


def to_scipy(q: np.ndarray) -> np.ndarray:
    """Scalar-first [q0, qx, qy, qz] -> scipy's scalar-last [qx, qy, qz, q0]."""
    q = np.asarray(q)
    return np.concatenate([q[..., 1:], q[..., :1]], -1)


def from_scipy(q_xyzw: np.ndarray) -> np.ndarray:
    """scipy's scalar-last [qx, qy, qz, q0] -> scalar-first [q0, qx, qy, qz]."""
    q_xyzw = np.asarray(q_xyzw)
    return np.concatenate([q_xyzw[..., 3:], q_xyzw[..., :3]], -1)


def left_matrix(p: np.ndarray) -> np.ndarray:
    """4x4 matrix L(p) with L(p) @ q = p (x) q (Hamilton, scalar first)."""
    p0, px, py, pz = p
    return np.array(
        [
            [p0, -px, -py, -pz],
            [px, p0, -pz, py],
            [py, pz, p0, -px],
            [pz, -py, px, p0],
        ]
    )


def product_vector_form(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Eq 2.35: PQ = p0 q0 - p.q + p0 q + q0 p + p x q."""
    p0, pv = p[..., 0], p[..., 1:]
    q0, qv = q[..., 0], q[..., 1:]
    scalar = p0 * q0 - np.sum(pv * qv, axis=-1)
    vector = p0[..., None] * qv + q0[..., None] * pv + np.cross(pv, qv)
    return np.concatenate([scalar[..., None], vector], -1)


def eq_2_37(q: np.ndarray, *, printed: bool = False) -> np.ndarray:
    """Thesis Eq 2.37 (NED->body), written out entry by entry.

    ``printed=True`` keeps the misprinted entry (2,3) = 2(q_y q_z - q_x q_0); otherwise the
    corrected 2(q_y q_z + q_x q_0).
    """
    q0, qx, qy, qz = q
    e23 = 2 * (qy * qz - qx * q0) if printed else 2 * (qy * qz + qx * q0)
    return np.array(
        [
            [qx**2 + q0**2 - qy**2 - qz**2, 2 * (qx * qy + qz * q0), 2 * (qx * qz - qy * q0)],
            [2 * (qx * qy - qz * q0), qy**2 + q0**2 - qx**2 - qz**2, e23],
            [2 * (qx * qz + qy * q0), 2 * (qy * qz - qx * q0), qz**2 + q0**2 - qx**2 - qy**2],
        ]
    )


def eq_2_18(phi: float, theta: float, psi: float) -> np.ndarray:
    """Thesis Eq 2.18: body->NED matrix in 3-2-1 Euler angles, written out."""
    cph, sph = np.cos(phi), np.sin(phi)
    cth, sth = np.cos(theta), np.sin(theta)
    cps, sps = np.cos(psi), np.sin(psi)
    return np.array(
        [
            [cth * cps, sph * sth * cps - cph * sps, cph * sth * cps + sph * sps],
            [cth * sps, sph * sth * sps + cph * cps, cph * sth * sps - sph * cps],
            [-sth, sph * cth, cph * cth],
        ]
    )


def eq_2_19(phi: float, theta: float, psi: float) -> np.ndarray:
    """Thesis Eq 2.19: NED->body matrix in 3-2-1 Euler angles, written out."""
    cph, sph = np.cos(phi), np.sin(phi)
    cth, sth = np.cos(theta), np.sin(theta)
    cps, sps = np.cos(psi), np.sin(psi)
    return np.array(
        [
            [cth * cps, cth * sps, -sth],
            [sph * sth * cps - cph * sps, sph * sth * sps + cph * cps, sph * cth],
            [cph * sth * cps + sph * sps, cph * sth * sps - sph * cps, cph * cth],
        ]
    )


def eq_2_45(phi: float, theta: float, psi: float, *, printed: bool = False) -> np.ndarray:
    """Thesis Eq 2.45 (one of its +/- solutions); ``printed=True`` keeps the misprinted q_z."""
    c1, s1 = np.cos(phi / 2), np.sin(phi / 2)
    c2, s2 = np.cos(theta / 2), np.sin(theta / 2)
    c3, s3 = np.cos(psi / 2), np.sin(psi / 2)
    qz = s1 * s2 * c3 - c1 * c2 * s3 if printed else c1 * c2 * s3 - s1 * s2 * c3
    return np.array(
        [c1 * c2 * c3 + s1 * s2 * s3, s1 * c2 * c3 - c1 * s2 * s3, c1 * s2 * c3 + s1 * c2 * s3, qz]
    )


def eq_2_54(omega: np.ndarray, t: float) -> np.ndarray:
    """Thesis Eq 2.54: closed-form quaternion from identity at constant body rate."""
    w = np.linalg.norm(omega)
    return np.concatenate([[np.cos(w * t / 2)], omega / w * np.sin(w * t / 2)])


def axis_quat(axis: int, angle: float) -> np.ndarray:
    """Quaternion of a rotation by ``angle`` about coordinate axis 0, 1 or 2 (Eqs 2.39-2.41)."""
    q = np.zeros(4)
    q[0] = np.cos(angle / 2)
    q[1 + axis] = np.sin(angle / 2)
    return q


def euler_by_composition(phi: float, theta: float, psi: float) -> np.ndarray:
    """3-2-1 body->NED quaternion as Q_Z(psi) (x) Q_Y(theta) (x) Q_X(phi)."""
    return quat_multiply(quat_multiply(axis_quat(2, psi), axis_quat(1, theta)), axis_quat(0, phi))


def wrap(a):
    """Wrap angles to (-pi, pi]."""
    return np.angle(np.exp(1j * np.asarray(a)))


def assert_same_rotation_quat(actual, expected, atol):
    """Quaternions equal up to the double cover (q and -q), element-wise over a batch."""
    actual = np.asarray(actual)
    expected = np.asarray(expected)
    d_plus = np.max(np.abs(actual - expected), axis=-1)
    d_minus = np.max(np.abs(actual + expected), axis=-1)
    assert np.all(np.minimum(d_plus, d_minus) <= atol), np.max(np.minimum(d_plus, d_minus))


def rk4_quaternion(q: np.ndarray, omega: np.ndarray, t_end: float, n: int) -> np.ndarray:
    """Classical RK4 on q_dot = K(omega) q (Eq 2.50), vectorised over a batch of (q, omega)."""
    K = omega_matrix(omega)
    h = t_end / n

    def f(x):
        return np.einsum("...ij,...j->...i", K, x)

    for _ in range(n):
        k1 = f(q)
        k2 = f(q + 0.5 * h * k1)
        k3 = f(q + 0.5 * h * k2)
        k4 = f(q + h * k3)
        q = q + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return q


# --------------------------------------------------------------------------------------------
# Quaternion product
# --------------------------------------------------------------------------------------------


def test_multiply_matches_left_matrix_and_vector_form():
    rng = np.random.default_rng(101)
    p = rng.standard_normal((200, 4))
    q = rng.standard_normal((200, 4))
    got = quat_multiply(p, q)
    by_matrix = np.stack([left_matrix(pi) @ qi for pi, qi in zip(p, q, strict=True)])
    assert_allclose(got, by_matrix, rtol=0, atol=1e-14)
    assert_allclose(got, product_vector_form(p, q), rtol=0, atol=1e-14)


def test_multiply_matches_scipy_composition():
    rng = np.random.default_rng(102)
    p = random_quats(rng, 300)
    q = random_quats(rng, 300)
    composed = Rotation.from_quat(to_scipy(p)) * Rotation.from_quat(to_scipy(q))
    assert_same_rotation_quat(quat_multiply(p, q), from_scipy(composed.as_quat()), atol=1e-14)


def test_multiply_composes_matrices_in_order():
    """R(p (x) q) = R(p) R(q): q acts first; the product is not commutative."""
    rng = np.random.default_rng(103)
    p = random_quats(rng, 100)
    q = random_quats(rng, 100)
    assert_allclose(
        quat_to_dcm(quat_multiply(p, q)), quat_to_dcm(p) @ quat_to_dcm(q), rtol=0, atol=1e-14
    )
    assert np.max(np.abs(quat_multiply(p, q) - quat_multiply(q, p))) > 0.1


@HYP
@given(unit_quats, unit_quats, unit_quats)
def test_multiply_associative(a, b, c):
    assert_allclose(
        quat_multiply(quat_multiply(a, b), c),
        quat_multiply(a, quat_multiply(b, c)),
        rtol=0,
        atol=1e-15 * 8,
    )


@HYP
@given(unit_quats)
def test_multiply_identity_and_inverse(q):
    assert_array_equal(quat_multiply(IDENTITY, q), q)
    assert_array_equal(quat_multiply(q, IDENTITY), q)
    assert_allclose(quat_multiply(q, quat_conjugate(q)), IDENTITY, rtol=0, atol=1e-15)
    assert_allclose(quat_multiply(quat_conjugate(q), q), IDENTITY, rtol=0, atol=1e-15)


def test_multiply_norm_is_multiplicative():
    rng = np.random.default_rng(104)
    p = rng.standard_normal((100, 4))
    q = rng.standard_normal((100, 4))
    assert_allclose(
        np.linalg.norm(quat_multiply(p, q), axis=-1),
        np.linalg.norm(p, axis=-1) * np.linalg.norm(q, axis=-1),
        rtol=1e-14,
    )


def test_multiply_broadcasts_over_batches():
    rng = np.random.default_rng(105)
    p = random_quats(rng, 5, 3)
    q = random_quats(rng)
    out = quat_multiply(p, q)
    assert out.shape == (5, 3, 4)
    for i in range(5):
        for j in range(3):
            assert_allclose(out[i, j], left_matrix(p[i, j]) @ q, rtol=0, atol=1e-15)
    out_rev = quat_multiply(q, p)
    assert out_rev.shape == (5, 3, 4)
    assert_allclose(out_rev[2, 1], left_matrix(q) @ p[2, 1], rtol=0, atol=1e-15)
    # (5, 1, 4) with (3, 4) -> (5, 3, 4)
    r = random_quats(rng, 3)
    out2 = quat_multiply(p[:, :1], r)
    assert out2.shape == (5, 3, 4)
    assert_allclose(out2[4, 2], left_matrix(p[4, 0]) @ r[2], rtol=0, atol=1e-15)


def test_conjugate_and_normalize():
    rng = np.random.default_rng(106)
    q = rng.standard_normal((50, 4)) * 3.0
    n = quat_normalize(q)
    assert_allclose(np.linalg.norm(n, axis=-1), 1.0, rtol=0, atol=1e-15)
    assert np.all(n[:, 0] >= 0.0)
    assert_same_rotation_quat(n, q / np.linalg.norm(q, axis=-1, keepdims=True), atol=1e-15)
    assert_array_equal(quat_conjugate(q), q * np.array([1.0, -1.0, -1.0, -1.0]))


def test_skew_is_cross_product():
    rng = np.random.default_rng(107)
    a = rng.standard_normal((20, 3))
    b = rng.standard_normal((20, 3))
    assert_allclose(np.einsum("...ij,...j->...i", skew(a), b), np.cross(a, b), atol=1e-14)
    assert_array_equal(skew(a), -np.swapaxes(skew(a), -1, -2))


# --------------------------------------------------------------------------------------------
# Quaternion -> direction cosine matrix
# --------------------------------------------------------------------------------------------


def test_dcm_matches_scipy_body_to_ned():
    rng = np.random.default_rng(201)
    q = random_quats(rng, 500)
    expected = Rotation.from_quat(to_scipy(q)).as_matrix()
    assert_allclose(quat_to_dcm(q), expected, rtol=0, atol=1e-14)
    # And the matrix is the map of the module docstring: v_ned = q (x) [0, v] (x) q*.
    v = rng.standard_normal((500, 3))
    v4 = np.concatenate([np.zeros((500, 1)), v], -1)
    rotated = quat_multiply(quat_multiply(q, v4), quat_conjugate(q))
    assert_allclose(rotated[:, 0], 0.0, atol=1e-14)
    assert_allclose(quat_rotate(q, v), rotated[:, 1:], rtol=0, atol=1e-14)


@HYP
@given(unit_quats)
def test_dcm_is_proper_rotation(q):
    R = quat_to_dcm(q)
    assert_allclose(R @ R.T, np.eye(3), rtol=0, atol=1e-14)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)


def test_dcm_is_proper_rotation_batch():
    rng = np.random.default_rng(202)
    R = quat_to_dcm(random_quats(rng, 7, 11))
    assert R.shape == (7, 11, 3, 3)
    eye = np.broadcast_to(np.eye(3), R.shape)
    assert_allclose(R @ np.swapaxes(R, -1, -2), eye, rtol=0, atol=1e-14)
    assert_allclose(np.linalg.det(R), 1.0, rtol=0, atol=1e-14)


def test_ned_to_body_is_eq_2_37_corrected():
    rng = np.random.default_rng(203)
    q = random_quats(rng, 200)
    A = quat_to_dcm_ned_to_body(q)
    for qi, Ai in zip(q, A, strict=True):
        assert_allclose(Ai, eq_2_37(qi), rtol=0, atol=1e-15)
    assert_array_equal(A, np.swapaxes(quat_to_dcm(q), -1, -2))
    # A maps NED vectors into the body frame: A(q) R(q) v = v.
    v = rng.standard_normal((200, 3))
    back = np.einsum("nij,nj->ni", A, quat_rotate(q, v))
    assert_allclose(back, v, rtol=0, atol=1e-14)


def test_printed_eq_2_37_is_not_a_rotation():
    """Documents the misprint: as printed (entry (2,3) = 2(q_y q_z - q_x q_0)), Eq 2.37 is not
    orthogonal unless q_x q_0 = 0.  It differs from the corrected matrix in that entry alone."""
    rng = np.random.default_rng(204)
    q = random_quats(rng, 300)
    q = q[np.abs(q[:, 0] * q[:, 1]) > 0.05]
    assert len(q) > 100
    deviations = []
    for qi in q:
        printed = eq_2_37(qi, printed=True)
        corrected = eq_2_37(qi)
        diff = printed - corrected
        assert diff[1, 2] == pytest.approx(-4 * qi[1] * qi[0], abs=1e-15)
        diff[1, 2] = 0.0
        assert np.all(diff == 0.0)
        deviations.append(np.linalg.norm(printed @ printed.T - np.eye(3)))
    deviations = np.array(deviations)
    assert np.min(deviations) > 1e-3
    assert np.median(deviations) > 0.1
    # Where q_x q_0 = 0 (a pure yaw, say) the misprint is harmless.
    q_yaw = axis_quat(2, 0.7)
    assert_allclose(eq_2_37(q_yaw, printed=True), quat_to_dcm_ned_to_body(q_yaw), atol=1e-15)
    # A 90 deg roll is the one place the printed matrix is orthogonal -- as a reflection.
    q_roll = axis_quat(0, HALF_PI)
    printed = eq_2_37(q_roll, printed=True)
    assert_allclose(printed @ printed.T, np.eye(3), atol=1e-15)
    assert np.linalg.det(printed) == pytest.approx(-1.0, abs=1e-15)


# --------------------------------------------------------------------------------------------
# Euler angles
# --------------------------------------------------------------------------------------------


def test_euler_to_dcm_is_eq_2_18():
    rng = np.random.default_rng(301)
    phi, theta, psi = random_euler(rng, 200)
    R = euler_to_dcm(phi, theta, psi)
    assert R.shape == (200, 3, 3)
    for i in range(200):
        assert_allclose(R[i], eq_2_18(phi[i], theta[i], psi[i]), rtol=0, atol=1e-14)
        assert_allclose(
            quat_to_dcm_ned_to_body(euler_to_quat(phi[i], theta[i], psi[i])),
            eq_2_19(phi[i], theta[i], psi[i]),
            rtol=0,
            atol=1e-14,
        )
    # Intrinsic Z-Y'-X'' in scipy is the aerospace 3-2-1 body->NED sequence.
    scipy_R = Rotation.from_euler("ZYX", np.stack([psi, theta, phi], -1)).as_matrix()
    assert_allclose(R, scipy_R, rtol=0, atol=1e-14)


def test_euler_to_quat_is_eq_2_45_corrected():
    rng = np.random.default_rng(302)
    phi, theta, psi = random_euler(rng, 200)
    q = euler_to_quat(phi, theta, psi)
    assert q.shape == (200, 4)
    assert np.all(q[:, 0] >= 0.0)
    for i in range(200):
        assert_same_rotation_quat(q[i], eq_2_45(phi[i], theta[i], psi[i]), atol=1e-15)
        assert_same_rotation_quat(q[i], euler_by_composition(phi[i], theta[i], psi[i]), atol=1e-15)


def test_printed_eq_2_45_gives_another_attitude():
    """Documents the misprint: the printed q_z of Eq 2.45 is the negative of the correct one, and
    its quaternion does not reproduce Eq 2.18 unless that component vanishes."""
    rng = np.random.default_rng(303)
    phi, theta, psi = random_euler(rng, 100)
    errs = []
    for i in range(100):
        good = eq_2_45(phi[i], theta[i], psi[i])
        bad = eq_2_45(phi[i], theta[i], psi[i], printed=True)
        assert_array_equal(bad[:3], good[:3])
        assert bad[3] == pytest.approx(-good[3], abs=1e-15)
        assert_allclose(quat_to_dcm(good), eq_2_18(phi[i], theta[i], psi[i]), atol=1e-14)
        err = np.max(np.abs(quat_to_dcm(bad) - eq_2_18(phi[i], theta[i], psi[i])))
        # Flipping q_z changes R_01, R_02, R_12 by 4 q_z q_0, 4 q_z q_x, 4 q_z q_y.
        assert err >= 4 * abs(good[3]) * np.max(np.abs(good[:3])) - 1e-14
        errs.append(err)
    assert np.median(errs) > 0.1


def test_euler_to_quat_broadcasts():
    q = euler_to_quat(np.array([0.1, 0.2, 0.3]), 0.4, np.array([[0.5], [-0.6]]))
    assert q.shape == (2, 3, 4)
    assert_same_rotation_quat(q[1, 2], eq_2_45(0.3, 0.4, -0.6), atol=1e-15)


def test_euler_quat_round_trip_random():
    rng = np.random.default_rng(304)
    phi, theta, psi = random_euler(rng, 2000)
    e = quat_to_euler(euler_to_quat(phi, theta, psi))
    assert e.shape == (2000, 3)
    # Away from +/-90 deg pitch the angles are recovered individually; Eq 2.48 loses about
    # eps / cos(theta) there.
    tol = 1e-14 / np.cos(theta) + 1e-14
    assert np.all(np.abs(wrap(e[:, 0] - phi)) <= tol)
    assert np.all(np.abs(e[:, 1] - theta) <= tol)
    assert np.all(np.abs(wrap(e[:, 2] - psi)) <= tol)
    assert np.all(np.abs(e[:, [0, 2]]) <= np.pi)


@HYP
@given(angles_pm_pi, angles_pitch, angles_pm_pi)
def test_euler_quat_round_trip_property(phi, theta, psi):
    q = euler_to_quat(phi, theta, psi)
    e = quat_to_euler(q)
    # The attitude is always reproduced, even when theta sits at the gimbal lock in floats.
    assert_allclose(euler_to_dcm(*e), quat_to_dcm(q), rtol=0, atol=1e-12)
    assert -HALF_PI <= e[1] <= HALF_PI
    if np.cos(theta) > 1e-3:
        assert wrap(e[0] - phi) == pytest.approx(0.0, abs=1e-12)
        assert e[1] == pytest.approx(theta, abs=1e-12)
        assert wrap(e[2] - psi) == pytest.approx(0.0, abs=1e-12)


@HYP
@given(unit_quats)
def test_quat_to_euler_reproduces_any_attitude(q):
    e = quat_to_euler(q)
    assert_allclose(euler_to_dcm(*e), quat_to_dcm(q), rtol=0, atol=1e-12)
    assert_same_rotation_quat(euler_to_quat(*e), q, atol=1e-12)


# --------------------------------------------------------------------------------------------
# Matrix -> quaternion
# --------------------------------------------------------------------------------------------


def test_dcm_to_quat_round_trip_random():
    rng = np.random.default_rng(401)
    q = random_quats(rng, 1000)
    back = dcm_to_quat(quat_to_dcm(q))
    assert np.all(back[:, 0] >= 0.0)
    assert_same_rotation_quat(back, q, atol=1e-15 * 4)
    scipy_q = from_scipy(Rotation.from_matrix(quat_to_dcm(q)).as_quat())
    assert_same_rotation_quat(back, scipy_q, atol=1e-14)


def _half_turn_cases():
    rng = np.random.default_rng(402)
    cases = [IDENTITY]
    axes = [*np.eye(3), *random_axes(rng, 6), np.array([1.0, 1.0, 0.0]) / np.sqrt(2)]
    for axis in axes:
        for angle in (np.pi, np.pi - 1e-6, np.pi - 1e-9, np.pi - 1e-12, np.pi + 1e-9, 1e-9):
            cases.append(rotvec_to_quat(angle * axis))
    return np.array(cases)


@pytest.mark.parametrize("q", list(_half_turn_cases()), ids=lambda q: np.array2string(q, 3))
def test_dcm_to_quat_half_turns_and_near(q):
    back = dcm_to_quat(quat_to_dcm(q))
    assert_same_rotation_quat(back, q, atol=1e-15 * 4)
    assert np.linalg.norm(back) == pytest.approx(1.0, abs=1e-15)


def test_dcm_to_quat_exact_half_turns_about_axes():
    for axis, R in enumerate(
        (np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]), np.diag([-1.0, -1.0, 1.0]))
    ):
        expected = np.zeros(4)
        expected[1 + axis] = 1.0
        q = dcm_to_quat(R)
        assert_same_rotation_quat(q, expected, atol=0.0)
        assert_allclose(quat_to_dcm(q), R, atol=0.0)


def test_dcm_to_quat_batch_shape():
    rng = np.random.default_rng(403)
    q = random_quats(rng, 4, 6)
    back = dcm_to_quat(quat_to_dcm(q))
    assert back.shape == (4, 6, 4)
    assert_same_rotation_quat(back, q, atol=1e-15 * 4)


# --------------------------------------------------------------------------------------------
# Gimbal lock (Eq 2.49)
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("sign", [1.0, -1.0], ids=["pitch+90", "pitch-90"])
@pytest.mark.parametrize("builder", ["eq_2_45", "composition"])
def test_gimbal_lock_exact(sign, builder):
    rng = np.random.default_rng(501 if sign > 0 else 502)
    phis = np.concatenate([rng.uniform(-np.pi, np.pi, 40), [0.0, np.pi, -np.pi, HALF_PI]])
    psis = np.concatenate([rng.uniform(-np.pi, np.pi, 40), [0.0, 0.0, np.pi, -HALF_PI]])
    for phi, psi in zip(phis, psis, strict=True):
        if builder == "eq_2_45":
            q = euler_to_quat(phi, sign * HALF_PI, psi)
        else:
            q = euler_by_composition(phi, sign * HALF_PI, psi)
        assert 2 * (q[0] * q[2] - q[1] * q[3]) == pytest.approx(sign, abs=1e-15)
        e = quat_to_euler(q)
        assert e[1] == pytest.approx(sign * HALF_PI, abs=1e-15)
        assert_allclose(euler_to_dcm(*e), quat_to_dcm(q), rtol=0, atol=1e-14)
        # Only phi -/+ psi is defined at the lock: the convention puts it all in phi.
        assert e[2] == 0.0
        assert wrap(e[0] - (phi - sign * psi)) == pytest.approx(0.0, abs=1e-14)
        assert -np.pi <= e[0] <= np.pi


@pytest.mark.parametrize("sign", [1.0, -1.0], ids=["pitch+90", "pitch-90"])
@pytest.mark.parametrize("delta", [1e-3, 1e-4, 3e-5, 2e-5, 1e-5, 1e-6, 1e-8, 1e-10, 1e-13])
def test_near_gimbal_lock_is_continuous(sign, delta):
    """Within about 2e-5 rad of the lock the angles must still reproduce the attitude (the
    earlier code snapped pitch to +/-90 deg there and was off by delta)."""
    rng = np.random.default_rng(503)
    phi, _, psi = random_euler(rng, 100)
    theta = sign * (HALF_PI - delta)
    q = euler_to_quat(phi, theta, psi)
    e = quat_to_euler(q)
    R = quat_to_dcm(q)
    assert_allclose(euler_to_dcm(e[:, 0], e[:, 1], e[:, 2]), R, rtol=0, atol=1e-10)
    assert_allclose(e[:, 1], theta, rtol=0, atol=1e-10)
    # phi -/+ psi, the well-defined combination, is recovered throughout.
    comb = e[:, 0] - sign * e[:, 2]
    assert np.all(np.abs(wrap(comb - (phi - sign * psi))) < 1e-10)


def test_gimbal_lock_batch_mixed():
    phi = np.array([0.3, 0.3, 0.3, -2.0])
    theta = np.array([HALF_PI, -HALF_PI, 0.2, HALF_PI])
    psi = np.array([1.1, 1.1, 1.1, 2.5])
    q = euler_to_quat(phi, theta, psi)
    e = quat_to_euler(q)
    assert_allclose(euler_to_dcm(e[:, 0], e[:, 1], e[:, 2]), quat_to_dcm(q), atol=1e-14)
    assert_allclose(e[2], [0.3, 0.2, 1.1], atol=1e-14)
    assert_allclose(e[[0, 1, 3], 2], 0.0, atol=0.0)
    assert_allclose(
        wrap(e[[0, 1, 3], 0] - np.array([0.3 - 1.1, 0.3 + 1.1, -2.0 - 2.5])), 0.0, atol=1e-14
    )


# --------------------------------------------------------------------------------------------
# Rotation vector: exponential and logarithm maps
# --------------------------------------------------------------------------------------------


def test_rotvec_zero_is_identity_exactly():
    assert_array_equal(rotvec_to_quat(np.zeros(3)), IDENTITY)
    assert_array_equal(rotvec_to_quat(np.zeros((4, 2, 3))), np.broadcast_to(IDENTITY, (4, 2, 4)))
    assert_array_equal(quat_to_rotvec(IDENTITY), np.zeros(3))


@pytest.mark.parametrize(
    "angle",
    [
        0.0,
        1e-300,
        1e-12,
        1e-9,
        1e-6,
        1e-4 * (1 - 1e-9),
        1e-4,
        1e-4 * (1 + 1e-9),
        1e-2,
        0.5,
        1.0,
        2.0,
        3.0,
        np.pi - 1e-6,
        np.pi - 1e-9,
    ],
)
def test_rotvec_round_trip(angle):
    rng = np.random.default_rng(601)
    v = random_axes(rng, 50) * angle
    q = rotvec_to_quat(v)
    assert_allclose(np.linalg.norm(q, axis=-1), 1.0, rtol=0, atol=1e-15)
    # Closed form [cos(a/2), axis sin(a/2)] and scipy agree.
    a = np.linalg.norm(v, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        axis = np.where(a > 0, v / np.where(a > 0, a, 1.0), 0.0)
    assert_allclose(
        q, np.concatenate([np.cos(a / 2), axis * np.sin(a / 2)], -1), rtol=1e-15, atol=1e-300
    )
    assert_same_rotation_quat(q, from_scipy(Rotation.from_rotvec(v).as_quat()), atol=1e-15)
    back = quat_to_rotvec(q)
    assert_allclose(back, v, rtol=4e-16 * 8, atol=1e-300 if angle < 1 else 1e-15)


def test_rotvec_exactly_half_turn():
    rng = np.random.default_rng(602)
    v = random_axes(rng, 20) * np.pi
    back = quat_to_rotvec(rotvec_to_quat(v))
    assert_allclose(np.linalg.norm(back, axis=-1), np.pi, rtol=1e-15)
    same = np.max(np.abs(back - v), axis=-1)
    opposite = np.max(np.abs(back + v), axis=-1)
    assert np.all(np.minimum(same, opposite) < 1e-14)


def test_log_of_half_turn_is_warning_free():
    q = np.array([[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.6, 0.8], IDENTITY])
    with np.errstate(all="raise"):
        v = quat_to_rotvec(q)
    assert_allclose(
        v, [[np.pi, 0.0, 0.0], [0.0, 0.6 * np.pi, 0.8 * np.pi], [0.0, 0.0, 0.0]], rtol=0, atol=1e-15
    )


def test_rotvec_beyond_half_turn_wraps():
    rng = np.random.default_rng(603)
    axis = random_axes(rng, 20)
    angle = rng.uniform(np.pi + 0.01, 2 * np.pi - 0.01, (20, 1))
    back = quat_to_rotvec(rotvec_to_quat(angle * axis))
    assert_allclose(back, (angle - 2 * np.pi) * axis, rtol=0, atol=1e-14)


@HYP
@given(unit_quats)
def test_log_then_exp_is_identity_on_rotations(q):
    v = quat_to_rotvec(q)
    assert np.linalg.norm(v) <= np.pi + 1e-15
    assert_same_rotation_quat(rotvec_to_quat(v), q, atol=1e-14)


# --------------------------------------------------------------------------------------------
# Kinematics: Eq 2.51 matrix and Eq 2.52 propagation
# --------------------------------------------------------------------------------------------


def test_omega_matrix_is_eq_2_51():
    p, q, r = 0.3, -1.2, 2.5
    expected = 0.5 * np.array(
        [[0, -p, -q, -r], [p, 0, r, -q], [q, -r, 0, p], [r, q, -p, 0]], dtype=float
    )
    assert_array_equal(omega_matrix([p, q, r]), expected)


def test_omega_matrix_is_half_right_product():
    rng = np.random.default_rng(701)
    w = rng.standard_normal((100, 3))
    q = random_quats(rng, 100)
    K = omega_matrix(w)
    assert K.shape == (100, 4, 4)
    w4 = np.concatenate([np.zeros((100, 1)), w], -1)
    assert_allclose(np.einsum("nij,nj->ni", K, q), 0.5 * quat_multiply(q, w4), atol=1e-15)
    # Skew-symmetric with K^2 = -(|w|^2 / 4) I, the identity behind Eq 2.52.
    assert_array_equal(K, -np.swapaxes(K, -1, -2))
    w2 = np.sum(w * w, axis=-1)[:, None, None]
    assert_allclose(K @ K, -w2 / 4 * np.eye(4), rtol=0, atol=1e-14)


def test_propagate_equals_matrix_exponential():
    rng = np.random.default_rng(702)
    for _ in range(60):
        q = random_quats(rng)
        angle = rng.uniform(1e-3, np.pi)  # rotation per step up to a half turn
        dt = rng.uniform(0.001, 2.0)
        w = random_axes(rng, 1)[0] * angle / dt
        expected = expm(omega_matrix(w) * dt) @ q
        assert_allclose(quat_propagate(q, w, dt), expected, rtol=0, atol=1e-14)
    # Several turns in one step: scipy's expm (Pade, scaling and squaring) itself drifts to
    # about 1e-13 there, while the closed form stays a unit quaternion to round-off.
    for _ in range(20):
        q = random_quats(rng)
        w = random_axes(rng, 1)[0] * rng.uniform(np.pi, 30.0)
        got = quat_propagate(q, w, 1.0)
        assert_allclose(got, expm(omega_matrix(w)) @ q, rtol=0, atol=5e-13)
        assert np.linalg.norm(got) == pytest.approx(1.0, abs=1e-15)


def test_propagate_equals_eq_2_52_written_out():
    rng = np.random.default_rng(703)
    for _ in range(30):
        q = random_quats(rng)
        w = rng.standard_normal(3)
        t = rng.uniform(0.0, 5.0)
        wn = np.linalg.norm(w)
        M = np.eye(4) * np.cos(wn * t / 2) + (2 / wn) * omega_matrix(w) * np.sin(wn * t / 2)
        assert_allclose(quat_propagate(q, w, t), M @ q, rtol=0, atol=1e-14)


@pytest.mark.parametrize("omega", [[0.3, -0.2, 0.5], [2.0, 1.0, -1.5], [0.0, 0.0, 0.7]])
def test_propagate_steps_agree_with_one_step_and_eq_2_54(omega):
    omega = np.array(omega)
    q = IDENTITY.copy()
    for _ in range(1000):
        q = quat_propagate(q, omega, 0.01)
    one_step = quat_propagate(IDENTITY, omega, 10.0)
    closed = eq_2_54(omega, 10.0)
    assert quat_error_angle(q, one_step) < 1e-12
    assert quat_error_angle(q, closed) < 1e-12
    assert quat_error_angle(one_step, closed) < 1e-14
    assert np.linalg.norm(q) == pytest.approx(1.0, abs=1e-13)


def test_propagate_zero_rate_is_exact():
    rng = np.random.default_rng(704)
    q = random_quats(rng, 10)
    assert_array_equal(quat_propagate(q, np.zeros(3), 0.01), q)
    assert_array_equal(quat_propagate(q, np.zeros((10, 3)), 123.0), q)
    assert_array_equal(quat_propagate(q, rng.standard_normal(3), 0.0), q)


@pytest.mark.parametrize("angle", [1e-14, 1e-10, 1e-7, 1e-5, 1e-4, 3e-4])
def test_propagate_small_rotation(angle):
    rng = np.random.default_rng(705)
    q = random_quats(rng, 20)
    axis = random_axes(rng, 20)
    dt = 0.01
    w = axis * angle / dt
    got = quat_propagate(q, w, dt)
    K = omega_matrix(w)
    # Third-order Taylor series of expm(K dt); the remainder is (angle/2)^4 / 24.
    Kq = np.einsum("nij,nj->ni", K, q)
    K2q = np.einsum("nij,nj->ni", K, Kq)
    K3q = np.einsum("nij,nj->ni", K, K2q)
    taylor = q + dt * Kq + dt**2 / 2 * K2q + dt**3 / 6 * K3q
    assert_allclose(got, taylor, rtol=0, atol=1e-15 + (angle / 2) ** 4 / 24)
    assert_allclose(quat_error_angle(got, q), angle, rtol=1e-9, atol=2e-15)


def test_propagate_batches_and_array_dt():
    rng = np.random.default_rng(706)
    q = random_quats(rng, 8)
    w = rng.standard_normal((8, 3))
    dt = rng.uniform(0.0, 1.0, 8)
    got = quat_propagate(q, w, dt)
    for i in range(8):
        assert_allclose(got[i], quat_propagate(q[i], w[i], dt[i]), atol=1e-15)
    # One attitude and rate over several time steps.
    ts = np.linspace(0.0, 2.0, 5)
    traj = quat_propagate(q[0], w[0], ts)
    assert traj.shape == (5, 4)
    assert_allclose(traj[-1], quat_propagate(q[0], w[0], 2.0), atol=1e-15)


def test_rk4_agrees_with_propagate():
    rng = np.random.default_rng(707)
    q = random_quats(rng, 8)
    w = random_axes(rng, 8) * rng.uniform(0.1, 2.0, (8, 1))
    t_end = 2.0
    exact = quat_propagate(q, w, t_end)
    fine = rk4_quaternion(q, w, t_end, 2000)
    assert_allclose(fine, exact, rtol=0, atol=1e-10)
    # The integrator is a genuine fourth-order one: halving h cuts the error by about 16.
    e1 = np.max(np.abs(rk4_quaternion(q, w, t_end, 20) - exact))
    e2 = np.max(np.abs(rk4_quaternion(q, w, t_end, 40) - exact))
    assert 12.0 < e1 / e2 < 20.0


# --------------------------------------------------------------------------------------------
# Euler-angle rates (Eq 2.22)
# --------------------------------------------------------------------------------------------


def test_euler_rates_match_finite_differences():
    rng = np.random.default_rng(801)
    h = 1e-5
    for _ in range(40):
        phi, theta, psi = random_euler(rng, 1, pitch_margin=0.35)
        q0 = euler_to_quat(phi[0], theta[0], psi[0])
        w = rng.standard_normal(3)
        e0 = quat_to_euler(q0)
        e_plus = quat_to_euler(quat_propagate(q0, w, h))
        e_minus = quat_to_euler(quat_propagate(q0, w, -h))
        fd = wrap(e_plus - e_minus) / (2 * h)
        assert_allclose(euler_rates(e0, w), fd, rtol=0, atol=1e-7)


def test_euler_rates_level_attitude_is_body_rate():
    rng = np.random.default_rng(802)
    w = rng.standard_normal((5, 3))
    assert_allclose(euler_rates(np.zeros(3), w), w, atol=0.0)
    # Pure yaw leaves the rates untouched as well (only phi and theta enter Eq 2.22).
    assert_allclose(euler_rates(np.array([0.0, 0.0, 2.0]), w), w, atol=1e-16)


@pytest.mark.parametrize("theta", [HALF_PI, -HALF_PI])
def test_euler_rates_raise_at_gimbal_lock(theta):
    with pytest.raises(ValueError, match="argument 'euler'"):
        euler_rates(np.array([0.1, theta, 0.2]), np.array([0.1, 0.2, 0.3]))
    batch = np.array([[0.0, 0.1, 0.0], [0.1, theta, 0.2]])
    with pytest.raises(ValueError, match="argument 'euler'"):
        euler_rates(batch, np.zeros(3))
    # Just off the singularity it still returns finite rates.
    assert np.all(np.isfinite(euler_rates(np.array([0.1, theta * (1 - 1e-6), 0.2]), np.ones(3))))


# --------------------------------------------------------------------------------------------
# Attitude error angle
# --------------------------------------------------------------------------------------------


def test_error_angle_symmetric_and_sign_blind():
    rng = np.random.default_rng(901)
    a = random_quats(rng, 200)
    b = random_quats(rng, 200)
    e_ab = quat_error_angle(a, b)
    assert e_ab.shape == (200,)
    assert_allclose(e_ab, quat_error_angle(b, a), rtol=0, atol=1e-15)
    assert_allclose(quat_error_angle(-a, b), e_ab, rtol=0, atol=1e-15)
    assert_allclose(quat_error_angle(a, -a), 0.0, atol=1e-15)
    assert_allclose(quat_error_angle(a, a), 0.0, atol=1e-15)
    assert np.all((e_ab >= 0.0) & (e_ab <= np.pi))
    scipy_angle = Rotation.from_quat(to_scipy(b)).inv() * Rotation.from_quat(to_scipy(a))
    assert_allclose(e_ab, scipy_angle.magnitude(), rtol=0, atol=1e-12)


@pytest.mark.parametrize("angle", [0.0, 1e-9, 1e-4, 0.1, 1.0, 2.5, np.pi - 1e-6, np.pi])
def test_error_angle_of_known_rotation(angle):
    rng = np.random.default_rng(902)
    q_ref = random_quats(rng, 30)
    delta = rotvec_to_quat(random_axes(rng, 30) * angle)
    # Perturbation in the body frame (right) or in NED (left): the angle is the same.
    assert_allclose(
        quat_error_angle(quat_multiply(q_ref, delta), q_ref), angle, rtol=1e-12, atol=2e-15
    )
    assert_allclose(
        quat_error_angle(quat_multiply(delta, q_ref), q_ref), angle, rtol=1e-12, atol=2e-15
    )


# --------------------------------------------------------------------------------------------
# Bad input
# --------------------------------------------------------------------------------------------

_NAN_Q = np.array([1.0, np.nan, 0.0, 0.0])
_GOOD_Q = np.array([1.0, 0.0, 0.0, 0.0])

BAD_INPUTS = [
    ("multiply-p-shape", lambda: quat_multiply(np.ones(3), _GOOD_Q), "p", "shape"),
    ("multiply-q-shape", lambda: quat_multiply(_GOOD_Q, np.ones((2, 3))), "q", "shape"),
    ("multiply-nan", lambda: quat_multiply(_GOOD_Q, _NAN_Q), "q", "finite"),
    ("multiply-scalar", lambda: quat_multiply(1.0, _GOOD_Q), "p", "shape"),
    ("conjugate-shape", lambda: quat_conjugate(np.ones(5)), "q", "shape"),
    ("normalize-zero", lambda: quat_normalize(np.zeros(4)), "q", "non-zero"),
    (
        "normalize-zero-in-batch",
        lambda: quat_normalize(np.stack([_GOOD_Q, np.zeros(4)])),
        "q",
        "non-zero",
    ),
    ("normalize-nan", lambda: quat_normalize(_NAN_Q), "q", "finite"),
    ("normalize-inf", lambda: quat_normalize(np.array([np.inf, 0, 0, 0])), "q", "finite"),
    ("dcm-shape", lambda: quat_to_dcm(np.ones(3)), "q", "shape"),
    ("dcm-nan", lambda: quat_to_dcm(_NAN_Q), "q", "finite"),
    ("ned-to-body-shape", lambda: quat_to_dcm_ned_to_body(np.ones(3)), "q", "shape"),
    ("rotate-v-shape", lambda: quat_rotate(_GOOD_Q, np.ones(4)), "v", "shape"),
    ("dcm-to-quat-shape", lambda: dcm_to_quat(np.eye(3)[:, :2]), "R", "shape"),
    ("dcm-to-quat-nan", lambda: dcm_to_quat(np.full((3, 3), np.nan)), "R", "finite"),
    ("euler-to-quat-nan", lambda: euler_to_quat(0.0, np.nan, 0.0), "theta", "finite"),
    ("euler-to-dcm-nan", lambda: euler_to_dcm(0.0, 0.0, np.inf), "psi", "finite"),
    ("quat-to-euler-shape", lambda: quat_to_euler(np.ones(3)), "q", "shape"),
    ("quat-to-euler-zero", lambda: quat_to_euler(np.zeros(4)), "q", "non-zero"),
    ("euler-rates-shape", lambda: euler_rates(np.ones(2), np.ones(3)), "euler", "shape"),
    ("euler-rates-omega-nan", lambda: euler_rates(np.zeros(3), [np.nan, 0, 0]), "omega", "finite"),
    ("rotvec-shape", lambda: rotvec_to_quat(np.ones(4)), "v", "shape"),
    ("rotvec-nan", lambda: rotvec_to_quat([0.0, np.nan, 0.0]), "v", "finite"),
    ("log-zero", lambda: quat_to_rotvec(np.zeros(4)), "q", "non-zero"),
    ("omega-matrix-shape", lambda: omega_matrix(np.ones(4)), "omega", "shape"),
    ("propagate-q-shape", lambda: quat_propagate(np.ones(3), np.ones(3), 0.1), "q", "shape"),
    ("propagate-omega-shape", lambda: quat_propagate(_GOOD_Q, np.ones(2), 0.1), "omega", "shape"),
    ("propagate-dt-nan", lambda: quat_propagate(_GOOD_Q, np.ones(3), np.nan), "dt", "finite"),
    ("error-angle-est-shape", lambda: quat_error_angle(np.ones(3), _GOOD_Q), "q_est", "shape"),
    ("error-angle-ref-nan", lambda: quat_error_angle(_GOOD_Q, _NAN_Q), "q_ref", "finite"),
    ("skew-shape", lambda: skew(np.ones(2)), "v", "shape"),
]


@pytest.mark.parametrize(
    ("call", "name", "what"), [c[1:] for c in BAD_INPUTS], ids=[c[0] for c in BAD_INPUTS]
)
def test_bad_input_names_the_argument(call, name, what):
    with pytest.raises(ValueError, match=f"argument '{name}'") as info:
        call()
    assert what in str(info.value)


def test_non_numeric_input_is_type_error():
    with pytest.raises(TypeError, match="argument 'q'"):
        quat_to_dcm("not a quaternion")
