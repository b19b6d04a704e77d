"""Measurement models checked through the models themselves (navlie-style): each compiled
observation's Jacobian against finite differences of its own prediction, the worked
example of a new model (:mod:`dualarc.estimators.models.gnss_heading`) end to end, and the
registry the kernel runs the models' updates from (:data:`dualarc.estimators.models.UPDATES`)."""

from __future__ import annotations

import numpy as np
import pytest

from dualarc.attitude import euler_to_quat, quat_to_euler
from dualarc.estimators import filter_core as L
from dualarc.estimators import filter_kernel as K
from dualarc.estimators.filter import default_models, estimate
from dualarc.estimators.models import UPDATES, GnssHeading
from dualarc.estimators.models.gnss_heading import F_HDG_USED, NIS_HDG, heading_observation
from dualarc.estimators.models.gravity import update_gravity
from dualarc.estimators.models.zero_rate import update_zero_rate
from dualarc.sensors.log import SensorLog


def _state(q):
    x = np.zeros(K.NX)
    x[L.X_Q : L.X_Q + 4] = q
    return x


def _fd_jacobian(observe, q, eps=1e-6):
    """Columns d h / d dalpha_i by central differences, the attitude error applied on the
    right as the kernel applies it (``quat_step``)."""
    cols = []
    for i in range(3):
        d = np.zeros(3)
        d[i] = eps
        xp, xm = _state(q), _state(q)
        L.quat_step(xp, L.X_Q, *d)
        L.quat_step(xm, L.X_Q, *(-d))
        cols.append((observe(xp) - observe(xm)) / (2 * eps))
    return np.stack(cols, axis=-1)


def _gravity(x):
    H, h = np.zeros((3, 6)), np.zeros(3)
    L.gravity_H(x, 6, 9.81, H, h)
    return h, H[:, :3]


def _heading(x):
    H = np.zeros(6)
    psi = heading_observation(x, 6, np.zeros((3, 3)), H)
    return np.array([psi]), H[None, :3]


@pytest.mark.parametrize("observe", [_gravity, _heading], ids=["gravity", "gnss_heading"])
@pytest.mark.parametrize("euler", [(0.4, -0.3, 1.1), (-1.2, 0.7, -2.9), (0.05, 0.02, 3.1)])
def test_observation_jacobians_match_finite_differences(observe, euler):
    q = euler_to_quat(*euler)
    h0, H = observe(_state(q))
    J = _fd_jacobian(lambda x: observe(x)[0], q)
    np.testing.assert_allclose(J, H, rtol=1e-5, atol=1e-8)
    if observe is _heading:
        assert h0[0] == pytest.approx(euler[2])


def _turning_6axis(n=6000, rate=100.0, seed=4):
    """A sensor tilted (roll 0.1, pitch -0.05 rad) turning about the vertical at 5 deg/s, its
    gyro z biased by 0.3 deg/s (unobservable from gravity while it turns): the truth's yaw,
    and the log."""
    from dualarc.attitude import quat_to_dcm

    rng = np.random.default_rng(seed)
    t = np.arange(n) / rate
    yaw = np.radians(5.0) * t
    q = euler_to_quat(np.full(n, 0.1), np.full(n, -0.05), yaw)
    R = quat_to_dcm(q)
    w_body = np.einsum("nji,j->ni", R, np.array([0.0, 0.0, np.radians(5.0)]))
    f = np.einsum("nji,j->ni", R, np.array([0.0, 0.0, -9.80665]))
    gyro = w_body + np.radians([0.0, 0.0, 0.3]) + 0.002 * rng.standard_normal((n, 3))
    acc = f + 0.03 * rng.standard_normal((n, 3))
    log = SensorLog.from_arrays(gyro, acc, rate_hz=rate, metadata={
        "gyro_noise_std": 0.002, "accel_noise_std": 0.03})
    return log, yaw, rng


def _yaw_error_deg(est, yaw):
    e = quat_to_euler(est.quaternion)[0, :, 2] - yaw
    return np.degrees(np.arctan2(np.sin(e), np.cos(e)))


def test_the_worked_example_model_fixes_the_heading_and_reports_itself():
    """A tilted sensor turning at 5 deg/s whose gyro z drifts 0.3 deg/s: without aiding its
    6-axis heading drifts (18.7 deg in 60 s: at this tilt nearly all of the bias lies along
    the vertical, which gravity cannot observe, 0.3 deg/s x 60 s; 6.3 deg while the gravity
    low-pass was shifted as by a constant input for a bias correction, which lent gravity
    information on the vertical bias it does not hold); a GNSS compass at 10 Hz (0.5 deg)
    holds it
    and learns the z bias, is flagged as used, has its own NIS slot (chi-square(1): mean
    about 1) and health entry, and its label is in the run's."""
    log, yaw, rng = _turning_6axis()
    n = log.n_samples
    psi = np.full(n, np.nan)
    psi[::10] = yaw[::10] + np.radians(0.5) * rng.standard_normal(psi[::10].shape)
    models = default_models(log)
    free = estimate(log, *models, initial=euler_to_quat(0.1, -0.05, 0.0))
    est = estimate(log, *models, GnssHeading(psi, np.radians(0.5)),
                   initial=euler_to_quat(0.1, -0.05, 0.0))
    assert abs(_yaw_error_deg(free, yaw)[-1]) > 5.0
    assert np.max(np.abs(_yaw_error_deg(est, yaw)[1000:])) < 1.0
    assert abs(np.degrees(est.bias[0, -1, 2]) - 0.3) < 0.05
    used = (est.flags[0] & F_HDG_USED) > 0
    assert used.sum() == pytest.approx(n / 10, rel=0.02)
    nis = est.nis[0, used, NIS_HDG]
    assert 0.5 < float(np.mean(nis[100:])) < 2.0
    assert "gnss_heading" in est.metadata["health"]["runs"][0]
    assert "GNSS heading" in est.label
    with pytest.raises(ValueError, match=r"GnssHeading\.values"):
        estimate(log, GnssHeading(psi[:10], 0.01))
    with pytest.raises(ValueError, match="GNSS heading"):
        estimate(log, GnssHeading(psi, 0.01), GnssHeading(psi, 0.01))


def test_the_persistence_statistic_is_chi_square_for_consistent_innovations():
    """The persistence test of the gravity and magnetometer models
    (:func:`~dualarc.estimators.filter_core.persistence3`, ``persistence1``) on innovations
    that are what a consistent filter's are, independent with the covariances ``S`` given
    (here changing tenfold along the run and correlated between axes): the statistic is
    chi-square(3) (scalar: chi-square(1)) at every update, whatever ``S`` did over the window,
    so its mean is 3 (1) and it exceeds its 1 % quantile 1 % of the time; a persistent offset
    of one sigma per update passes its 1e-6 quantile within a window."""
    from scipy.stats import chi2

    rng = np.random.default_rng(1)
    n, a = 200_000, 0.02  # a window of 50 updates
    x = np.zeros(16)
    x[:] = np.nan
    C, Ci = np.empty((3, 3)), np.empty((3, 3))
    d3, d1 = np.empty(n), np.empty(n)
    A = np.array([[1.0, 0.0, 0.0], [0.5, 1.0, 0.0], [0.2, -0.3, 0.6]])
    for k in range(n):
        scale = 1.0 + 9.0 * (0.5 + 0.5 * np.sin(2.0 * np.pi * k / 5000.0))
        S = scale * A @ A.T
        nu = np.linalg.cholesky(S) @ rng.standard_normal(3)
        d3[k] = L.persistence3(x, 0, nu, S, a, float(nu @ np.linalg.solve(S, nu)), 0.0, C, Ci)
        d1[k] = L.persistence1(x, 12, nu[0], S[0, 0], a, 0.0)
    for d, dof in ((d3, 3), (d1, 1)):
        assert np.mean(d) == pytest.approx(dof, rel=0.05)
        assert np.mean(d > chi2.isf(0.01, dof)) == pytest.approx(0.01, abs=0.003)
    # a persistent offset of one sigma per update on the scalar: past the 1e-6 quantile
    x[12:14] = np.nan
    d = np.array([L.persistence1(x, 12, 1.0 + rng.standard_normal(), 1.0, a, 0.0)
                  for _ in range(200)])
    past = d > chi2.isf(1e-6, 1)
    assert past.any() and np.argmax(past) < 1.0 / a


def _recording(bit, calls):
    """A stand-in model update that records its call, adds its bit to ``ctx[0]`` (the context
    the updates after it see) and returns its bit as its flags."""
    def update(x, P, n, cfg, gyro, f_meas, o, ws, innov, nis, ctx):
        calls.append((bit, float(ctx[0])))
        ctx[0] += bit
        return bit
    return update


def _stand_in_core(calls):
    """A stand-in context, begin and end of a sample (:func:`compose_sample`'s)."""
    ctx = np.zeros(4)

    def context(ws):
        return ctx

    def begin(x, P, n, cfg, gyro, f_meas, dt_k, o, ws, innov, nis, due, dt_upd, ctx):
        calls.append(("begin", float(ctx[0])))
        ctx[0] = 100.0
        return 16

    def end(x, P, n, cfg, gyro, f_meas, dt_k, o, ws, innov, nis, due, dt_upd, ctx, flags):
        calls.append(("end", float(ctx[0])))
        return flags | 32

    return context, begin, end


def test_the_composed_sample_runs_begin_each_registered_update_in_order_then_end():
    """:func:`~dualarc.estimators.filter_core.compose_sample` (the kernel's ``update_sample``):
    the core's begin, each update in turn, each seeing the context the ones before it left,
    the core's end with their flag bits ORed; the kernel's has every registered update at
    its place."""
    calls = []
    context, begin, end = _stand_in_core(calls)
    updates = (_recording(1, calls), _recording(8, calls), _recording(2, calls))
    composed = L.compose_sample("three_updates", context, begin, updates, end)
    flags = composed.py_func(*(None,) * len(L.SAMPLE_ARGS))
    assert flags == 16 | 1 | 8 | 2 | 32
    assert calls == [("begin", 0.0), (1, 100.0), (8, 101.0), (2, 109.0), ("end", 111.0)]
    # the kernel's: every registered update, the zero rate before the gravity that reads
    # its result in the context
    assert UPDATES.index(update_zero_rate) < UPDATES.index(update_gravity)
    scope = K.update_sample.py_func.__globals__
    assert (scope["context"], scope["begin"], scope["end"]) == (
        K.sample_context, K.begin_sample, K.end_sample)
    for i, update in enumerate(UPDATES):
        assert scope[f"update_{i}"] is update
    assert f"update_{len(UPDATES)}" not in scope


def test_an_update_of_another_signature_is_refused_by_name():
    def update_wrong(x, P, n, cfg, o, ws, innov, nis):
        return 0

    context, begin, end = _stand_in_core([])
    with pytest.raises(TypeError, match=r"must take .*'ctx'.*update_wrong takes"):
        L.compose_sample("wrong", context, begin, (*UPDATES, update_wrong), end)
