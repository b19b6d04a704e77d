"""The thesis's array algorithms: faithful forms, the identity finding, triggers, dead reckoning.

The identity tests document the thesis's result honestly (findings.md section 2): the
signal-differencing attitude returns the reference attitude it is given, for any readings.
They are not failures of the code.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from dualarc.attitude import euler_to_quat, quat_to_dcm_ned_to_body
from dualarc.estimators.complementary import (
    ComplementaryConfig,
    TriggerReadings,
    complementary_filter,
    trigger_angles,
)
from dualarc.estimators.dead_reckoning import DeadReckoningStart, dead_reckon
from dualarc.estimators.thesis_array import (
    ArcReadings,
    array_attitude,
    imposed_loading,
    pure_rotation_readings,
    static_attitude,
)
from dualarc.plant.scenarios import run_scenario
from dualarc.sensors.array import thesis_array
from dualarc.units import DEG, G0, INCH, to_deg

ARRAY = thesis_array()
LON = list(ARRAY.groups["longitudinal"])
LAT = list(ARRAY.groups["transverse"])
TH_I = np.asarray(ARRAY.arc_angles["longitudinal"])
PH_I = np.asarray(ARRAY.arc_angles["transverse"])
RD = 3 * INCH


def _readings_from_kinematics(f, w, wd, noise=0.0, rng=None) -> ArcReadings:
    """Thesis-convention readings (g) from specific force / rates via the exact formula."""
    y = ARRAY.readings(f, w, wd)
    lon, lat = y[..., LON] / G0, y[..., LAT] / G0
    cg = -np.asarray(f) / G0
    if noise:
        lon = lon + noise * rng.standard_normal(lon.shape)
        lat = lat + noise * rng.standard_normal(lat.shape)
        cg = cg + noise * rng.standard_normal(cg.shape)
    return ArcReadings(lon, lat, cg, TH_I, PH_I, RD)


@pytest.fixture(scope="module")
def phase3():
    return run_scenario("phase3")


@pytest.fixture(scope="module")
def phase3_noisy(phase3):
    rng = np.random.default_rng(7)
    return _readings_from_kinematics(phase3.specific_force, phase3.omega, phase3.omega_dot,
                                     noise=np.sqrt(0.000015), rng=rng)


readings_g = arrays(np.float64, (1, 1, 13), elements=st.floats(-5.0, 5.0))
cg_g = arrays(np.float64, (1, 1, 3), elements=st.floats(-5.0, 5.0))
angle = st.floats(-80.0 * DEG, 80.0 * DEG)


@settings(max_examples=200, deadline=None)
@given(lon=readings_g, lat=readings_g, cg=cg_g, theta=angle, phi=angle)
def test_signal_differencing_returns_the_reference_attitude_for_any_readings(
    lon, lat, cg, theta, phi
):
    """The identity finding: every sensor reading cancels, noise included."""
    r = ArcReadings(lon, lat, cg, TH_I, PH_I, RD)
    loads = imposed_loading(r, theta, phi, method="signal-differencing")
    for formula in ("atan", "asin"):
        ref = np.array([[[phi, theta, 0.0]]])
        out = array_attitude(r, reference="truth", true_euler=ref, pitch_formula=formula)
        assert out.pitch[0, 0] == pytest.approx(theta, abs=1e-12)
        assert out.roll[0, 0] == pytest.approx(phi, abs=1e-12)
    # the imposed loads are the centre readings minus gravity at the reference attitude
    assert loads["z"][0, 0] == pytest.approx(cg[0, 0, 2] - np.cos(theta) * np.cos(phi), abs=1e-9)


def test_truth_fed_pipeline_reproduces_tables_4_3_and_4_4(phase3, phase3_noisy):
    """Fed the true attitude, the SD errors are round-off (thesis: 5.8e-15 .. 3.9e-14 deg)."""
    out = array_attitude(phase3_noisy, reference="truth", true_euler=phase3.euler)
    e_th = np.abs(to_deg(out.pitch - phase3.euler[..., 1]))
    e_ph = np.abs(to_deg(out.roll - phase3.euler[..., 0]))
    print(f"truth-fed SD: pitch max {e_th.max():.3e} deg, roll max {e_ph.max():.3e} deg")
    assert e_th.max() < 1e-12 and e_ph.max() < 1e-12
    assert out.label.startswith("TRUTH-FED")


def test_closed_loop_signal_differencing_freezes_and_does_not_track(phase3, phase3_noisy):
    out = array_attitude(phase3_noisy, reference="estimate", initial=(0.0, 0.0))
    assert "TRUTH" not in out.label
    np.testing.assert_allclose(out.pitch, 0.0, atol=1e-12)
    np.testing.assert_allclose(out.roll, 0.0, atol=1e-12)
    err = np.abs(to_deg(out.pitch - phase3.euler[..., 1])).max()
    print(f"closed-loop SD: max pitch error {err:.1f} deg")
    assert err > 15.0


def test_closed_loop_rate_gyro_variant_does_not_track(phase3, phase3_noisy):
    rates = phase3.omega + 0.2 * DEG
    out = array_attitude(phase3_noisy, method="rate-gyro", reference="estimate", rates=rates)
    err = max(np.abs(to_deg(out.pitch - phase3.euler[..., 1])).max(),
              np.abs(to_deg(out.roll - phase3.euler[..., 0])).max())
    print(f"closed-loop rate-gyro variant: max error {err:.1f} deg")
    assert err > 10.0


def test_rate_gyro_variant_is_exact_with_perfect_data(phase3):
    """With noise-free readings and true rates the consistent Eqs 4.5-4.6/4.15-4.16 invert the
    measurement model exactly (so the physical sign of the rate bracket is the right one)."""
    r = _readings_from_kinematics(phase3.specific_force, phase3.omega, phase3.omega_dot)
    out = array_attitude(r, method="rate-gyro", reference="truth", true_euler=phase3.euler,
                         rates=phase3.omega)
    assert np.abs(out.pitch - phase3.euler[..., 1]).max() < 1e-10
    # with the printed sign (rates enter with the opposite sign) the loads would be wrong:
    loads = imposed_loading(r, phase3.euler[..., 1], phase3.euler[..., 0], method="rate-gyro",
                            rates=phase3.omega)
    true_z = -phase3.acceleration_body[..., 2] / G0
    assert np.abs(loads["z"] - true_z).max() < 1e-9


def test_truth_previous_reference_lags_by_one_sample(phase3, phase3_noisy):
    out = array_attitude(phase3_noisy, reference="truth-previous", true_euler=phase3.euler)
    np.testing.assert_allclose(out.pitch[:, 1:], phase3.euler[:, :-1, 1], atol=1e-12)
    assert out.label.startswith("TRUTH-FED")


def _static_log(pitch, roll):
    """Readings of a static device (f = -A(q) g, no rotation) at the given attitudes."""
    q = euler_to_quat(roll, pitch, 0.0)
    f = -np.einsum("...ij,j->...i", quat_to_dcm_ned_to_body(q), np.array([0.0, 0.0, G0]))
    f = f.reshape(1, -1, 3)
    z = np.zeros_like(f)
    return _readings_from_kinematics(f, z, z)


def test_static_attitude_thesis_and_least_squares():
    pitch = np.deg2rad(np.linspace(-80, 80, 33))
    r = _static_log(pitch, np.zeros_like(pitch))
    for method in ("thesis", "least-squares"):
        th, ph = static_attitude(r, method=method)
        np.testing.assert_allclose(th[0], pitch, atol=1e-9)
        np.testing.assert_allclose(ph[0], 0.0, atol=1e-9)
    roll = np.deg2rad(np.linspace(-80, 80, 33))
    r = _static_log(np.zeros_like(roll), roll)
    for method in ("thesis", "least-squares"):
        th, ph = static_attitude(r, method=method)
        np.testing.assert_allclose(ph[0], roll, atol=1e-9)


def test_triggers_fire_where_gravity_bisects_neighbouring_sensors():
    """A slow static pitch sweep (-40..40 deg) and roll sweep: the complementary filter's
    triggers fire only near the bisection angles (+/-7.5, +/-22.5, +/-37.5 deg), and every
    bisection angle inside the sweep fires.  Near a bisection the difference of the two
    readings grows as 2 sin(7.5 deg) per radian, so a trigger can fire up to
    threshold / (2 sin 7.5 deg) away from it: 0.066 deg (longitudinal, 0.0003 g) and 0.110 deg
    (transverse, 0.0005 g)."""
    n = 8001
    t = np.arange(n) * 0.01
    sweep = np.deg2rad(np.linspace(-40.0, 40.0, n))
    for axis in ("pitch", "roll"):
        pitch = sweep if axis == "pitch" else np.zeros(n)
        roll = sweep if axis == "roll" else np.zeros(n)
        r = _static_log(pitch, roll)
        loads = imposed_loading(r, pitch[None], roll[None], method="signal-differencing")
        pr_lon, pr_lat = pure_rotation_readings(r, loads)
        gyro = np.zeros((1, n, 3))
        res = complementary_filter(t, gyro, pitch[None], roll[None],
                                   TriggerReadings(pr_lon, pr_lat, TH_I, PH_I))
        fired = res.trigger_lon[0] >= 0 if axis == "pitch" else res.trigger_lat[0] >= 0
        implied = (res.trigger_pitch if axis == "pitch" else res.trigger_roll)[0, fired]
        truth = sweep[fired]
        print(f"{axis} sweep: {fired.sum()} trigger samples, max |implied - true| "
              f"{to_deg(np.abs(implied - truth)).max():.4f} deg")
        threshold = 0.0003 if axis == "pitch" else 0.0005
        window = threshold / (2.0 * np.sin(7.5 * DEG))
        assert fired.sum() > 0
        assert np.abs(implied - truth).max() <= window * (1.0 + 1e-6)
        hit = np.unique(np.round(to_deg(implied), 6))
        np.testing.assert_allclose(np.sort(hit), [-37.5, -22.5, -7.5, 7.5, 22.5, 37.5],
                                   atol=1e-9)
        # the other arc never triggers in a single-axis sweep away from its bisections
        other = res.trigger_lat[0] if axis == "pitch" else res.trigger_lon[0]
        assert np.all(other < 0)


def test_trigger_angles_formula():
    pitch, roll = trigger_angles(TH_I, PH_I)
    np.testing.assert_allclose(to_deg(pitch), -(to_deg(TH_I[:-1]) + 7.5), atol=1e-9)
    np.testing.assert_allclose(to_deg(roll), 90.0 - (to_deg(PH_I[:-1]) + 7.5), atol=1e-9)


def test_complementary_filter_tracks_with_truth_fed_array_and_reports_triggers(phase3):
    r = _readings_from_kinematics(phase3.specific_force, phase3.omega, phase3.omega_dot)
    arr = array_attitude(r, reference="truth", true_euler=phase3.euler)
    pr_lon, pr_lat = pure_rotation_readings(r, arr.loads)
    gyro = phase3.omega + 0.2 * DEG
    res = complementary_filter(phase3.time, gyro, arr.pitch, arr.roll,
                               TriggerReadings(pr_lon, pr_lat, TH_I, PH_I),
                               label=f"complementary filter on {arr.label}")
    err = np.abs(to_deg(res.pitch - phase3.euler[..., 1])).max()
    print(f"CF on truth-fed array: max pitch error {err:.3f} deg, triggers {res.n_triggers}")
    assert err < 1.0
    assert "TRUTH-FED" in res.label


def test_dead_reckoning_with_perfect_inputs_reproduces_the_truth(phase3):
    """True specific force, rates and attitude: position error over 10 s (about 1.5 km flown)
    below 0.15 m, the second-order truncation of integrating 100 Hz samples."""
    e = phase3.euler
    dr = dead_reckon(phase3.time, phase3.specific_force, phase3.omega, e,
                     DeadReckoningStart(phase3.velocity_body[:, 0], phase3.position_ned[:, 0]))
    pos_err = np.abs(dr.position_ned - phase3.position_ned).max()
    vel_err = np.abs(dr.velocity_ned - phase3.velocity_ned).max()
    print(f"dead reckoning, perfect inputs: position {pos_err:.3f} m, velocity {vel_err:.4f} m/s")
    assert pos_err < 0.15 and vel_err < 0.05
    dr_yaw = dead_reckon(phase3.time, phase3.specific_force, phase3.omega, e[..., :2],
                         DeadReckoningStart(phase3.velocity_body[:, 0],
                                            phase3.position_ned[:, 0], yaw=e[0, 0, 2]))
    assert np.abs(dr_yaw.yaw - e[..., 2]).max() < 1e-3


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda r: array_attitude(r, reference="oracle"), "reference"),
        (lambda r: array_attitude(r, method="magic"), "method"),
        (lambda r: array_attitude(r, reference="truth"), "true_euler"),
        (lambda r: array_attitude(r, reference="truth", true_euler=np.zeros((1, 3, 3))),
         "true_euler"),
        (lambda r: imposed_loading(r, 0.0, 0.0, method="rate-gyro"), "rates"),
    ],
)
def test_bad_input_to_array_algorithms(call, match):
    r = _static_log(np.zeros(5), np.zeros(5))
    with pytest.raises((ValueError, TypeError), match=match):
        call(r)


def test_bad_arc_readings():
    z = np.zeros((1, 2, 13))
    with pytest.raises(ValueError, match="odd"):
        ArcReadings(np.zeros((1, 2, 12)), z, np.zeros((1, 2, 3)), TH_I[:12], PH_I, RD)
    with pytest.raises(ValueError, match="share"):
        ArcReadings(z, z, np.zeros((1, 3, 3)), TH_I, PH_I, RD)
    with pytest.raises(ValueError, match="radius"):
        ArcReadings(z, z, np.zeros((1, 2, 3)), TH_I, PH_I, -1.0)
    with pytest.raises(ValueError, match="argument 'tau' must be a finite positive"):
        ComplementaryConfig(tau=0.0)
    with pytest.raises(ValueError, match="argument 'threshold_lat' must be a finite positive"):
        ComplementaryConfig(threshold_lat=-1.0)
    with pytest.raises(TypeError, match="argument 'reinitialise' must be True or False"):
        ComplementaryConfig(reinitialise="yes")
    with pytest.raises(ValueError, match="argument 'lon' must have 3 dimension"):
        TriggerReadings(np.zeros((2, 13)), z, TH_I, PH_I)
    with pytest.raises(TypeError, match="argument 'config' must be a ComplementaryConfig"):
        complementary_filter(np.arange(2.0), np.zeros((1, 2, 3)), np.zeros((1, 2)),
                             np.zeros((1, 2)), TriggerReadings(z, z, TH_I, PH_I), {"tau": 1.0})
    start = DeadReckoningStart(np.zeros(3))
    with pytest.raises(ValueError, match="omega"):
        dead_reckon(np.arange(2.0), np.zeros((1, 2, 3)), np.zeros((1, 3, 3)),
                    np.zeros((1, 2, 2)), start)
    with pytest.raises(ValueError, match="argument 'attitude' must have shape"):
        dead_reckon(np.arange(2.0), np.zeros((1, 2, 3)), np.zeros((1, 2, 3)),
                    np.zeros((1, 2, 4)), start)
    with pytest.raises(ValueError, match="argument 'velocity_body' must have shape"):
        DeadReckoningStart(np.zeros(2))
    with pytest.raises(TypeError, match="argument 'start' must be a DeadReckoningStart"):
        dead_reckon(np.arange(2.0), np.zeros((1, 2, 3)), np.zeros((1, 2, 3)),
                    np.zeros((1, 2, 2)), np.zeros(3))


def test_signal_differencing_needs_five_sensors_per_arc():
    small = thesis_array(3)
    f = np.tile([0.0, 0.0, -G0], (1, 2, 1))
    y = small.readings(f, np.zeros_like(f), np.zeros_like(f))
    lon = y[..., list(small.groups["longitudinal"])] / G0
    lat = y[..., list(small.groups["transverse"])] / G0
    r = ArcReadings(lon, lat, -f / G0, np.asarray(small.arc_angles["longitudinal"]),
                    np.asarray(small.arc_angles["transverse"]), RD)
    with pytest.raises(ValueError, match="at least 5 sensors"):
        imposed_loading(r, 0.0, 0.0, method="signal-differencing")
    loads = imposed_loading(r, 0.0, 0.0, method="rate-gyro", rates=np.zeros((1, 2, 3)))
    assert np.all(np.isfinite(loads["x"]))
