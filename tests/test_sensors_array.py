"""Tests of the accelerometer-array geometry and its exact readings (dualarc.sensors.array).

Oracles: an explicit per-sensor loop with ``np.cross``; the thesis's simplified arc equations
(3.12, 3.20) with the sign of the rate bracket corrected (findings.md section 1), written out
here term by term; the second time derivative of the NED position of a body-fixed point, taken
numerically, for a smooth analytic motion (tight) and for the simulated Phase III manoeuvre
(tolerances set by the finite differences, see the tests).  Every random draw is seeded;
hypothesis runs derandomised.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal
from scipy.spatial.transform import Rotation

from dualarc.attitude import quat_to_dcm
from dualarc.sensors.array import AccelerometerArray, array_readings, thesis_array
from dualarc.units import DEG, G0, INCH

HYP = settings(max_examples=80, deadline=None, derandomize=True, database=None)
RD = 3 * INCH

_f = st.floats(min_value=-40.0, max_value=40.0, allow_nan=False)  # m/s^2
_w = st.floats(min_value=-3.0, max_value=3.0, allow_nan=False)  # rad/s
_wd = st.floats(min_value=-20.0, max_value=20.0, allow_nan=False)  # rad/s^2
vec_f = st.tuples(_f, _f, _f).map(np.array)
vec_w = st.tuples(_w, _w, _w).map(np.array)
vec_wd = st.tuples(_wd, _wd, _wd).map(np.array)


@pytest.fixture(scope="module")
def arr():
    return thesis_array()


@pytest.fixture(scope="module")
def phase3():
    from dualarc.plant.scenarios import run_scenario

    return run_scenario("phase3")


def _random_array(rng, m=7, scale=1.0):
    pos = rng.normal(size=(m, 3)) * scale
    ax = rng.normal(size=(m, 3))
    ax /= np.linalg.norm(ax, axis=1, keepdims=True)
    return AccelerometerArray(pos, ax, tuple(f"s{i}" for i in range(m)))


def _loop_readings(array, f, w, wd):
    """Independent oracle: one sensor at a time, np.cross, for one sample."""
    out = []
    for r, u in zip(array.positions, array.axes, strict=True):
        a = f + np.cross(wd, r) + np.cross(w, np.cross(w, r))
        out.append(float(u @ a))
    return np.array(out)


# ------------------------------------------------------------------------------------------
# Geometry of the thesis device
# ------------------------------------------------------------------------------------------
def test_thesis_geometry(arr):
    assert arr.M == 29 and len(arr) == 29
    assert arr.radius == pytest.approx(0.0762)
    assert arr.names[:2] == ("lon01", "lon02") and arr.names[12] == "lon13"
    assert arr.names[13] == "lat01" and arr.names[25] == "lat13"
    assert arr.names[26:] == ("cx", "cy", "cz")
    assert arr.groups["longitudinal"] == tuple(range(13))
    assert arr.groups["transverse"] == tuple(range(13, 26))
    assert arr.groups["centre"] == (26, 27, 28)
    # Table D.1 degree column (-90..90, 15 deg steps) and Table D.2 (0..180).
    assert_allclose(arr.arc_angles["longitudinal"], np.arange(-90, 91, 15) * DEG, atol=1e-15)
    assert_allclose(arr.arc_angles["transverse"], np.arange(0, 181, 15) * DEG, atol=1e-15)
    th = arr.arc_angles["longitudinal"]
    ph = arr.arc_angles["transverse"]
    lon = arr.positions[:13]
    lat = arr.positions[13:26]
    assert_allclose(lon, RD * np.stack([np.sin(th), 0 * th, np.cos(th)], 1), atol=1e-17)
    assert_allclose(lat, RD * np.stack([0 * ph, np.cos(ph), np.sin(ph)], 1), atol=1e-17)
    # Sensor 7 of each arc sits directly below the CG (body +z is down).
    assert_allclose(arr.positions[6], [0, 0, RD], atol=1e-17)
    assert_allclose(arr.positions[19], [0, 0, RD], atol=1e-17)
    # Arc sensing axes radially inward; centre triad at the origin along +x, +y, +z.
    assert_allclose(arr.axes[:26], -arr.positions[:26] / RD, atol=1e-15)
    assert_allclose(arr.positions[26:], 0.0)
    assert_array_equal(arr.axes[26:], np.eye(3))
    assert_allclose(np.linalg.norm(arr.axes, axis=1), 1.0, atol=1e-15)
    assert arr.centre_triad() == (26, 27, 28)


def test_arrays_read_only(arr):
    with pytest.raises(ValueError):
        arr.positions[0, 0] = 1.0
    with pytest.raises(ValueError):
        arr.axes[0, 0] = 1.0
    with pytest.raises(TypeError):
        arr.groups["x"] = (0,)  # type: ignore[index]


def test_parts_switch_off_and_even_count():
    a = thesis_array(transverse=False)
    assert a.M == 16 and set(a.groups) == {"longitudinal", "centre"}
    assert a.groups["centre"] == (13, 14, 15)
    b = thesis_array(longitudinal=False, centre=False)
    assert b.M == 13 and b.names[0] == "lat01" and b.centre_triad() is None
    c = thesis_array(longitudinal=False, transverse=False)
    assert c.M == 3 and c.radius is None and c.centre_triad() == (0, 1, 2)
    d = thesis_array(4, radius=0.1, centre=False)
    assert_allclose(d.arc_angles["longitudinal"], np.array([-90, -30, 30, 90]) * DEG)
    assert not np.any(np.all(np.abs(d.positions - [0, 0, 0.1]) < 1e-12, axis=1))
    e = thesis_array(101)
    assert e.names[0] == "lon001" and e.names[100] == "lon101"


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"n_per_arc": 1}, "n_per_arc.*>= 2"),
        ({"n_per_arc": 2.5}, "n_per_arc.*integer"),
        ({"n_per_arc": True}, "n_per_arc.*integer"),
        ({"radius": 0.0}, "radius.*positive"),
        ({"radius": -1.0}, "radius.*positive"),
        ({"longitudinal": False, "transverse": False, "centre": False}, "empty"),
    ],
)
def test_thesis_array_errors(kwargs, match):
    with pytest.raises((ValueError, TypeError), match=match):
        thesis_array(**kwargs)


def test_validation_errors():
    pos = np.zeros((2, 3))
    ax = np.array([[1.0, 0, 0], [0, 1.0, 0]])
    with pytest.raises(ValueError, match=r"'axes' must hold unit vectors.*sensor\(s\) \[1\]"):
        AccelerometerArray(pos, np.array([[1.0, 0, 0], [0, 1.0 + 1e-6, 0]]), ("a", "b"))
    with pytest.raises(ValueError, match="'axes' must have the shape of 'positions'"):
        AccelerometerArray(pos, ax[:1], ("a", "b"))
    with pytest.raises(ValueError, match=r"'positions' must have shape \(\.\.\., 3\)"):
        AccelerometerArray(np.zeros((2, 2)), ax, ("a", "b"))
    with pytest.raises(ValueError, match="'names' must hold 2 names"):
        AccelerometerArray(pos, ax, ("a",))
    with pytest.raises(ValueError, match=r"'names' must be unique.*'a'"):
        AccelerometerArray(pos, ax, ("a", "a"))
    with pytest.raises(ValueError, match="'names' must hold identifiers"):
        AccelerometerArray(pos, ax, ("a", "b,c"))
    with pytest.raises(ValueError, match=r"'groups\['g'\]' must hold distinct indices"):
        AccelerometerArray(pos, ax, ("a", "b"), groups={"g": (0, 2)})
    with pytest.raises(ValueError, match="'arc_angles' key 'h' must name a group"):
        AccelerometerArray(pos, ax, ("a", "b"), groups={"g": (0, 1)}, arc_angles={"h": [0, 1]})
    with pytest.raises(ValueError, match=r"'arc_angles\['g'\]' must hold 2 angles"):
        AccelerometerArray(pos, ax, ("a", "b"), groups={"g": (0, 1)}, arc_angles={"g": [0.0]})
    with pytest.raises(ValueError, match="'positions' must be finite"):
        AccelerometerArray(np.array([[np.nan, 0, 0], [0, 0, 0]]), ax, ("a", "b"))
    with pytest.raises(ValueError, match="'radius' must be a finite positive"):
        AccelerometerArray(pos, ax, ("a", "b"), radius=0.0)


# ------------------------------------------------------------------------------------------
# The formula
# ------------------------------------------------------------------------------------------
@HYP
@given(vec_f, vec_w, vec_wd, st.integers(0, 2**31 - 1))
def test_readings_match_loop_oracle(f, w, wd, seed):
    array = _random_array(np.random.default_rng(seed))
    assert_allclose(array.readings(f, w, wd), _loop_readings(array, f, w, wd),
                    rtol=1e-12, atol=1e-11)
    # The vector at each sensor projects onto the axes to the same readings.
    vec = array.point_specific_force(f, w, wd)
    assert vec.shape == (array.M, 3)
    assert_allclose(np.einsum("mk,mk->m", vec, array.axes), array.readings(f, w, wd),
                    rtol=1e-12, atol=1e-11)


def test_readings_vectorised_shapes(arr):
    rng = np.random.default_rng(3)
    f = rng.normal(size=(4, 50, 3)) * 10
    w = rng.normal(size=(4, 50, 3))
    wd = rng.normal(size=(4, 50, 3)) * 5
    y = arr.readings(f, w, wd)
    assert y.shape == (4, 50, arr.M)
    assert_allclose(y[2, 17], _loop_readings(arr, f[2, 17], w[2, 17], wd[2, 17]), atol=1e-12)
    # Broadcasting: one specific force for a whole history of rates.
    y2 = arr.readings(np.array([0.0, 0.0, -G0]), w[0], np.zeros(3))
    assert y2.shape == (50, arr.M)
    assert arr.readings(f[0, 0], w[0, 0], wd[0, 0]).shape == (arr.M,)
    with pytest.raises(ValueError, match="'omega' must have shape"):
        arr.readings(f, w[..., :2], wd)
    with pytest.raises(ValueError, match="must broadcast together"):
        arr.readings(f, w[:, :3], wd)


def test_level_static(arr):
    y = arr.readings([0.0, 0.0, -G0], np.zeros(3), np.zeros(3))
    th = arr.arc_angles["longitudinal"]
    ph = arr.arc_angles["transverse"]
    assert_allclose(y[:13], G0 * np.cos(th), atol=1e-14)  # Eq 3.1
    assert_allclose(y[13:26], G0 * np.sin(ph), atol=1e-14)  # Eq 3.5
    assert y[6] == pytest.approx(G0) and y[19] == pytest.approx(G0)  # below the CG: +1 g
    assert_allclose(y[26:], [0.0, 0.0, -G0], atol=1e-15)  # IMU convention


def _eq312(a_cg, w, th, rd, sign=+1.0):
    """Eq 3.12 (longitudinal arc), in g, with A_cg = -f/g; sign=-1 as printed."""
    ax, _, az = a_cg
    p, q, r = w
    s, c = np.sin(th), np.cos(th)
    bracket = r**2 * s**2 - 2 * p * r * c * s + p**2 * c**2 + q**2
    return ax * s + az * c + sign * (rd / G0) * bracket


def _eq320(a_cg, w, ph, rd, sign=+1.0):
    """Eq 3.20 (transverse arc), in g, with A_cg = -f/g; sign=-1 as printed."""
    _, ay, az = a_cg
    p, q, r = w
    s, c = np.sin(ph), np.cos(ph)
    bracket = p**2 + r**2 * c**2 + q**2 * s**2 - 2 * q * r * s * c
    return ay * c + az * s + sign * (rd / G0) * bracket


@HYP
@given(vec_f, vec_w, vec_wd)
def test_corrected_arc_equations_match_vector_formula(f, w, wd):
    arr = thesis_array()
    y = arr.readings(f, w, wd) / G0  # in g: the thesis's A_{z,i} / A_{y,i}
    a_cg = -f / G0
    lon = _eq312(a_cg, w, arr.arc_angles["longitudinal"], RD)
    lat = _eq320(a_cg, w, arr.arc_angles["transverse"], RD)
    assert_allclose(y[:13], lon, rtol=0, atol=1e-12)
    assert_allclose(y[13:26], lat, rtol=0, atol=1e-12)
    # Radial sensors: the angular acceleration drops out exactly.
    y0 = arr.readings(f, w, np.zeros(3)) / G0
    assert_allclose(y[:26], y0[:26], rtol=0, atol=1e-12)
    # Centre triad: specific force itself.
    assert_allclose(y[26:] * G0, f, rtol=0, atol=1e-12)


def test_printed_sign_disagrees():
    arr = thesis_array()
    rng = np.random.default_rng(11)
    worst_lon = worst_lat = np.inf
    for _ in range(50):
        f = rng.normal(size=3) * 10
        w = rng.uniform(0.3, 1.5, size=3) * rng.choice([-1, 1], size=3)
        y = arr.readings(f, w, rng.normal(size=3)) / G0
        a_cg = -f / G0
        lon_printed = _eq312(a_cg, w, arr.arc_angles["longitudinal"], RD, sign=-1.0)
        lat_printed = _eq320(a_cg, w, arr.arc_angles["transverse"], RD, sign=-1.0)
        worst_lon = min(worst_lon, np.max(np.abs(y[:13] - lon_printed)))
        worst_lat = min(worst_lat, np.max(np.abs(y[13:26] - lat_printed)))
    # The printed form is off by twice the centripetal bracket: r_d |w_perp|^2 / g * 2, at
    # least ~1e-3 g for these rates, nine orders of magnitude above round-off.
    assert worst_lon > 1e-3 and worst_lat > 1e-3
    # Explicitly: spinning at q = 1 rad/s, level, the bottom sensor reads 1 g + r_d q^2 / g.
    y = arr.readings([0, 0, -G0], [0.0, 1.0, 0.0], np.zeros(3)) / G0
    assert y[6] == pytest.approx(1.0 + RD / G0, abs=1e-14)
    assert _eq312([0, 0, 1.0], [0, 1.0, 0], 0.0, RD, sign=-1.0) == pytest.approx(1.0 - RD / G0)


# ------------------------------------------------------------------------------------------
# Independent check: second derivative of the NED position of a body-fixed point
# ------------------------------------------------------------------------------------------
N1 = np.array([1.0, 2.0, -0.5]) / np.linalg.norm([1.0, 2.0, -0.5])  # NED-fixed axis
N2 = np.array([0.3, -1.0, 0.8]) / np.linalg.norm([0.3, -1.0, 0.8])  # body-fixed axis


def _motion(t):
    """Smooth analytic rigid-body motion: R = Ra(a(t) about N1) Rb(b(t) about N2)."""
    a, ad, add = 0.8 * np.sin(1.3 * t) + 0.2 * t, 1.04 * np.cos(1.3 * t) + 0.2, \
        -1.352 * np.sin(1.3 * t)
    b, bd, bdd = 0.5 * np.cos(0.7 * t) - 0.15 * t**2, -0.35 * np.sin(0.7 * t) - 0.3 * t, \
        -0.245 * np.cos(0.7 * t) - 0.3
    ra = Rotation.from_rotvec(a * N1).as_matrix()
    rb = Rotation.from_rotvec(b * N2).as_matrix()
    r = ra @ rb
    n1b = rb.T @ N1
    w = ad * n1b + bd * N2
    wd = add * n1b - ad * bd * np.cross(N2, n1b) + bdd * N2
    pos = np.array([3.0 * t + 2.0 * np.sin(t), 5.0 * np.cos(0.5 * t), -2.0 + 1.5 * t**2])
    acc = np.array([-2.0 * np.sin(t), -1.25 * np.cos(0.5 * t), 3.0])
    f_body = r.T @ (acc - np.array([0.0, 0.0, G0]))
    return r, pos, w, wd, f_body


@pytest.mark.parametrize("which", ["thesis", "random"])
def test_against_point_acceleration_smooth_motion(which):
    array = thesis_array() if which == "thesis" else _random_array(np.random.default_rng(5),
                                                                   m=9, scale=2.0)
    h = 2.5e-3
    stencil = np.array([-1.0, 16.0, -30.0, 16.0, -1.0]) / (12.0 * h * h)
    for t in np.linspace(0.0, 6.0, 13):
        pts = []
        for k in range(-2, 3):
            r, pos, *_ = _motion(t + k * h)
            pts.append(pos + array.positions @ r.T)  # NED position of every sensor
        acc_ned = np.tensordot(stencil, np.array(pts), axes=1)  # (M, 3)
        r, _, w, wd, f_body = _motion(t)
        f_i_body = (acc_ned - np.array([0.0, 0.0, G0])) @ r  # A(q) = R^T, row vectors
        y_fd = np.einsum("mk,mk->m", f_i_body, array.axes)
        # 5-point stencil: truncation O(h^4) (measured 3e-7 at h = 1e-2, 2e-8 at 5e-3,
        # 2.3e-9 at 2.5e-3: the h^4 trend), round-off ~1e-10 m/s^2 at this h.
        assert_allclose(array.readings(f_body, w, wd), y_fd, rtol=0, atol=1e-8)


def test_against_point_acceleration_phase3(phase3, arr):
    """Phase III manoeuvre (run_scenario('phase3'), dt = 0.01 s), interior samples.

    The central second difference of p_i = p_cg + R(q) r_i sees the average of the left and
    right limits of the acceleration at each sample, whereas the record holds the right limit:
    the controls are zero-order held and change at every sample, so specific force and
    angular acceleration jump there.  Against the recorded values the residual is therefore
    set by those jumps (measured: median 0.002, 99th percentile 0.03 m/s^2 out of readings up
    to 31 m/s^2; with a 1 m lever arm the angular-acceleration jumps add up to 0.1 m/s^2, so
    that comparison is made for the 3 in device only); against symmetric derivatives of the
    record (central differences of velocity and rate) it is set by O(dt^2) truncation (median
    1.4e-5, p99 1e-3 m/s^2).
    """
    tr, dt = phase3, phase3.dt
    big = _random_array(np.random.default_rng(8), m=12, scale=1.0)  # non-radial, wdot matters
    R = quat_to_dcm(tr.quaternion[0])
    A = np.swapaxes(R, -1, -2)
    g = np.array([0.0, 0.0, G0])
    v, w = tr.velocity_ned[0], tr.omega[0]
    f_sym = np.einsum("nij,nj->ni", A[1:-1], (v[2:] - v[:-2]) / (2 * dt) - g)
    wd_sym = (w[2:] - w[:-2]) / (2 * dt)
    for array in (arr, big):
        p = tr.position_ned[0][:, None, :] + np.einsum("nij,mj->nmi", R, array.positions)
        acc = (p[2:] - 2 * p[1:-1] + p[:-2]) / dt**2
        y_fd = np.einsum("mk,nkj,nmj->nm", array.axes, A[1:-1], acc - g)
        if array is arr:  # the device (radius 3 in) against the recorded right limits
            y_rec = array.readings(tr.specific_force[0, 1:-1], w[1:-1], tr.omega_dot[0, 1:-1])
            err = np.abs(y_fd - y_rec)
            assert np.median(err) < 0.02 and np.percentile(err, 99) < 0.1
        err = np.abs(y_fd - array.readings(f_sym, w[1:-1], wd_sym))
        assert np.median(err) < 1e-4 and np.percentile(err, 99) < 5e-3
        # The lever-arm terms alone (wdot x r + w x (w x r)), relative to their size.
        pl = np.einsum("nij,mj->nmi", R, array.positions)
        acc_l = (pl[2:] - 2 * pl[1:-1] + pl[:-2]) / dt**2
        y_l = np.einsum("mk,nkj,nmj->nm", array.axes, A[1:-1], acc_l)
        ref = array.readings(np.zeros(3), w[1:-1], wd_sym)
        scale = np.abs(ref).max()
        assert scale > 0.015
        assert np.percentile(np.abs(y_l - ref), 99) < 5e-3 * scale
    assert array_readings(arr, tr).shape == (1, tr.n_samples, 29)
    assert_allclose(array_readings(arr, tr)[0, 1:-1],
                    arr.readings(tr.specific_force[0, 1:-1], w[1:-1], tr.omega_dot[0, 1:-1]))


# ------------------------------------------------------------------------------------------
# Selection and serialisation
# ------------------------------------------------------------------------------------------
def test_subset(arr):
    rng = np.random.default_rng(2)
    f, w, wd = rng.normal(size=(3, 20, 3))
    y = arr.readings(f, w, wd)
    lon = arr.subset("longitudinal")
    assert lon.M == 13 and lon.names == arr.names[:13]
    assert dict(lon.groups) == {"longitudinal": tuple(range(13))}
    assert_array_equal(lon.arc_angles["longitudinal"], arr.arc_angles["longitudinal"])
    assert_allclose(lon.readings(f, w, wd), y[:, :13])
    sel = arr.subset([26, 3, "lat02"])
    assert sel.names == ("cx", "lon04", "lat02")
    assert dict(sel.groups) == {"longitudinal": (1,), "transverse": (2,), "centre": (0,)}
    assert_allclose(sel.arc_angles["longitudinal"], [-45 * DEG])
    assert_allclose(sel.readings(f, w, wd), y[:, [26, 3, 14]])
    assert arr.subset("cz").names == ("cz",)
    assert arr.subset(-1).names == ("cz",)
    with pytest.raises(ValueError, match="must be a group"):
        arr.subset("vertical")
    with pytest.raises(ValueError, match="out of range"):
        arr.subset([29])
    with pytest.raises(ValueError, match="repeats"):
        arr.subset([1, 1])
    with pytest.raises(ValueError, match="selects no sensor"):
        arr.subset([])


def test_dict_round_trip(arr):
    import json

    back = AccelerometerArray.from_dict(json.loads(json.dumps(arr.to_dict())))
    assert back == arr
    assert back != arr.subset("transverse")
    other = _random_array(np.random.default_rng(1))
    assert AccelerometerArray.from_dict(other.to_dict()) == other
    assert "M=29" in repr(arr)


def test_arc_planes_as_a_parameter():
    """Rotating the arc planes by 90 deg about body z puts the longitudinal arc in the y-z
    plane: its sensor positions and readings follow the rotation exactly."""
    from dualarc.sensors.array import thesis_array

    base = thesis_array()
    rot = thesis_array(plane_azimuth=np.pi / 2)
    lon = list(base.groups["longitudinal"])
    r90 = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    np.testing.assert_allclose(rot.positions[lon], base.positions[lon] @ r90.T, atol=1e-15)
    np.testing.assert_allclose(rot.positions[list(rot.groups["centre"])], 0.0)
    rng = np.random.default_rng(4)
    f, w, wd = rng.normal(size=(3, 5, 3))
    # readings of the rotated device = readings of the base device in a frame rotated back
    y_rot = rot.readings(f, w, wd)
    y_base = base.readings(f @ r90, w @ r90, wd @ r90)
    np.testing.assert_allclose(y_rot[:, lon], y_base[:, lon], atol=1e-12)
    with pytest.raises(ValueError, match="plane_azimuth"):
        thesis_array(plane_azimuth=np.nan)
