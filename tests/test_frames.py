"""Sensor axes and navigation frames (``dualarc.frames``, issue 22): FRD/FLU/matrix mountings,
quaternions into NED or ENU in either component order, checked against scipy's independent
construction and against ``vqf`` (ENU navigation frame, quaternions sensor -> ENU)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from dualarc import frames as F
from dualarc.attitude import euler_to_quat, quat_to_dcm
from dualarc.units import DEG

G = 9.80665


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    """Rotation angle between two scalar-first unit quaternions (sign-blind)."""
    return float(np.degrees(2 * np.arccos(min(1.0, abs(float(np.dot(a, b)))))))


def _wxyz(r: Rotation) -> np.ndarray:
    return r.as_quat()[..., [3, 0, 1, 2]]


# ------------------------------------------------------------------------- vectors


def test_frd_is_the_identity_bit_for_bit():
    rng = np.random.default_rng(0)
    v = rng.normal(size=(50, 3))
    assert np.array_equal(F.vectors_to_body(v), v)
    assert np.array_equal(F.vectors_to_body(v, "frd"), v)
    q = _wxyz(Rotation.random(20, random_state=1))
    assert np.array_equal(F.quaternion_to_frames(q), q)
    assert np.array_equal(F.quaternion_from_frames(q), q)


def test_flu_flips_y_and_z_and_round_trips():
    rng = np.random.default_rng(1)
    v = rng.normal(size=(40, 3))
    b = F.vectors_to_body(v, "FLU")
    np.testing.assert_array_equal(b, v * [1.0, -1.0, -1.0])
    np.testing.assert_array_equal(F.vectors_from_body(b, "FLU"), v)
    np.testing.assert_array_equal(F.vectors_to_body(b, "FLU"), v)  # its own inverse
    # an FLU accelerometer at rest, level, reads +g on z; in body FRD that is -g on z
    np.testing.assert_array_equal(F.vectors_to_body([0.0, 0.0, G], "FLU"), [0.0, 0.0, -G])


def test_a_mounting_matrix_round_trips_and_nan_rows_stay_nan():
    R = Rotation.from_euler("xyz", [12, -40, 75], degrees=True).as_matrix()
    rng = np.random.default_rng(2)
    v = rng.normal(size=(30, 3))
    v[5] = np.nan
    b = F.vectors_to_body(v, R)
    np.testing.assert_allclose(b[0], R @ v[0])
    assert np.all(np.isnan(b[5]))
    np.testing.assert_allclose(F.vectors_from_body(b, R), v, atol=1e-14)
    # "RFU": x right, y forward, z up
    np.testing.assert_array_equal(F.vectors_to_body([1.0, 2.0, 3.0], "RFU"), [2.0, 1.0, -3.0])


# ------------------------------------------------------------------------- quaternions


@pytest.mark.parametrize("frame", ["FRD", "FLU", "RFU", "matrix"])
@pytest.mark.parametrize("output_frame", ["NED", "ENU"])
@pytest.mark.parametrize("order", ["wxyz", "xyzw"])
def test_quaternions_rotate_sensor_vectors_into_the_nav_frame(frame, output_frame, order):
    if frame == "matrix":
        frame = Rotation.from_euler("zyx", [33, 5, -170], degrees=True).as_matrix()
    q_bn = _wxyz(Rotation.random(25, random_state=3))
    q = F.quaternion_to_frames(q_bn, frame, output_frame, order)
    # the rule: v_nav = R(q) v_sensor with v_nav = C v_ned, v_body = R_sb v_sensor
    q_w = q if order == "wxyz" else q[..., [3, 0, 1, 2]]
    expect = F.nav_rotation(output_frame) @ quat_to_dcm(q_bn) @ F.sensor_to_body(frame)
    np.testing.assert_allclose(quat_to_dcm(q_w), expect, atol=1e-13)
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-14)
    back = F.quaternion_from_frames(q, frame, output_frame, order)
    np.testing.assert_allclose(back, q_bn, atol=1e-14)  # same sign: continuity kept


def test_known_attitude_in_enu_flu_against_scipy():
    # roll 30, pitch 10, yaw 40 deg, aerospace 3-2-1 in NED with body FRD
    q_bn = euler_to_quat(30 * DEG, 10 * DEG, 40 * DEG)
    np.testing.assert_allclose(
        q_bn, _wxyz(Rotation.from_euler("ZYX", [40, 10, 30], degrees=True)), atol=1e-14)
    # independently: a heading 40 deg east of north is 50 deg from east counter-clockwise; a
    # nose-up pitch is negative about FLU's y (left); a right-wing-down roll is positive about
    # x in both (ROS REP 103's ENU/FLU).  scipy, intrinsic Z-Y-X, scalar last.
    r_enu_flu = Rotation.from_euler("ZYX", [50, -10, 30], degrees=True)
    q_xyzw = F.quaternion_to_frames(q_bn, "FLU", "ENU", "xyzw")
    assert _angle_deg(q_xyzw[[3, 0, 1, 2]], _wxyz(r_enu_flu)) < 1e-9
    np.testing.assert_allclose(np.abs(q_xyzw), np.abs(r_enu_flu.as_quat()), atol=1e-14)
    # the body's nose in ENU: heading 40 deg from north, 10 deg up
    nose = Rotation.from_quat(q_xyzw).apply([1.0, 0.0, 0.0])
    np.testing.assert_allclose(nose, [np.sin(40 * DEG) * np.cos(10 * DEG),
                                      np.cos(40 * DEG) * np.cos(10 * DEG), np.sin(10 * DEG)],
                               atol=1e-14)
    # and the constant rotations the module derives
    np.testing.assert_allclose(np.abs(F.quaternion_to_frames([1.0, 0, 0, 0], "FLU")),
                               [0, 1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(np.abs(F.quaternion_to_frames([1.0, 0, 0, 0], "FRD", "ENU")),
                               [0, 2 ** -0.5, 2 ** -0.5, 0], atol=1e-15)


def test_reorder_round_trips():
    q = _wxyz(Rotation.random(5, random_state=4))
    x = F.reorder_quaternion(q, "wxyz", "xyzw")
    np.testing.assert_array_equal(x[:, 3], q[:, 0])
    np.testing.assert_array_equal(F.reorder_quaternion(x, "xyzw", "wxyz"), q)


# ------------------------------------------------------------------------- errors


@pytest.mark.parametrize(("frame", "words"), [
    ("XYZ", ["'frame'", "'FRD'", "'FLU'", "'XYZ'"]),
    ("ENU", ["'frame'", "navigation frame", "'FLU'", "output_frame"]),
    (np.eye(3) * 2.0, ["'frame'", "orthonormal", "[[2.0"]),
    (np.diag([1.0, 1.0, -1.0]), ["'frame'", "det +1", "reflection", "-1"]),
    (np.eye(2), ["'frame'", "3x3", "(2, 2)"]),
    ("", ["'frame'", "''"]),
])
def test_a_bad_frame_is_named(frame, words):
    with pytest.raises(ValueError) as info:
        F.sensor_to_body(frame)
    for w in words:
        assert w in str(info.value), (w, str(info.value))


def test_a_non_numeric_frame_is_named():
    with pytest.raises(TypeError, match=r"'frame'.*3x3.*dict"):
        F.sensor_to_body({"x": 1})


def test_bad_output_frame_and_order_are_named():
    with pytest.raises(ValueError, match=r"'output_frame'.*'NED', 'ENU'.*'NWU'"):
        F.quaternion_to_frames([1.0, 0, 0, 0], "FRD", "NWU")
    with pytest.raises(ValueError, match=r"'quaternion_order'.*'wxyz', 'xyzw'.*'wxzy'"):
        F.quaternion_to_frames([1.0, 0, 0, 0], "FRD", "NED", "wxzy")


# ------------------------------------------------------------------------- against vqf


def test_converted_estimate_matches_vqf_on_a_static_flu_log():
    """A synthetic static log in FLU at a known tilt (ENU): vqf's 6D quaternion (sensor ->
    ENU, heading arbitrary) and its 9D one (heading from the magnetometer) against the filter's
    estimate converted with ``frame="FLU", output_frame="ENU"``."""
    vqf = pytest.importorskip("vqf")
    from dualarc.estimators.filter import estimate_arrays

    rate, n = 100.0, 3000
    r_true = Rotation.from_euler("ZYX", [70, 10, -25], degrees=True)  # FLU -> ENU
    R = r_true.as_matrix()
    rng = np.random.default_rng(1)
    acc = np.tile(R.T @ [0.0, 0.0, G], (n, 1)) + rng.normal(0, 0.02, (n, 3))
    mag = np.tile(R.T @ [0.0, 20.0, -40.0], (n, 1)) + rng.normal(0, 0.1, (n, 3))  # uT
    gyr = rng.normal(0, 0.002, (n, 3))
    out = vqf.offlineVQF(gyr, acc, mag, 1 / rate)
    q6, q9 = out["quat6D"][-1], out["quat9D"][-1]

    est6 = estimate_arrays(F.vectors_to_body(gyr, "FLU"), F.vectors_to_body(acc, "FLU"),
                           rate_hz=rate)
    ours6 = F.quaternion_to_frames(est6.quaternion[0, -1], "FLU", "ENU")

    def up(q: np.ndarray) -> np.ndarray:  # ENU's up axis in sensor axes
        return quat_to_dcm(q).T @ [0.0, 0.0, 1.0]

    inclination = np.degrees(np.arccos(np.clip(up(ours6) @ up(q6), -1.0, 1.0)))
    assert inclination < 0.1, inclination

    est9 = estimate_arrays(F.vectors_to_body(gyr, "FLU"), F.vectors_to_body(acc, "FLU"),
                           rate_hz=rate, magnetometer=F.vectors_to_body(mag, "FLU"))
    ours9 = F.quaternion_to_frames(est9.quaternion[0, -1], "FLU", "ENU")
    truth = _wxyz(r_true)
    assert _angle_deg(q9, truth) < 0.1
    # the whole attitude, heading included: the filter's magnetometer heading settles within
    # 0.05-0.3 deg on such logs (vqf's within 0.05 deg); a frame error would be >= 90 deg
    assert _angle_deg(ours9, q9) < 0.15, _angle_deg(ours9, q9)


@pytest.mark.parametrize("frame, output_frame", [("RFU", "NED"), ("FLU", "ENU"), ("FRD", "ENU")])
def test_quaternion_rows_that_are_not_finite_stay_nan_both_ways(frame, output_frame):
    """A reference the tracker lost (NaN rows, as in BROAD trial 15) or a failed run's
    estimate: those rows stay NaN, every other row is what the all-finite call gives
    (``dualarc estimate --frame RFU`` failed on such a log: 'argument p must be finite')."""
    q = Rotation.random(40, random_state=5).as_quat(scalar_first=True)[None]
    bad = q.copy()
    bad[0, [3, 17, 18]] = np.nan
    bad[0, 30, 2] = np.inf
    for fn in (F.quaternion_to_frames, F.quaternion_from_frames):
        full = fn(q, frame, output_frame)
        part = fn(bad, frame, output_frame)
        lost = ~np.all(np.isfinite(bad), axis=-1)
        assert np.all(np.isnan(part[lost]))
        np.testing.assert_array_equal(part[~lost], full[~lost])
