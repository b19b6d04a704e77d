"""The error-state algebra of the filter (issue 20, honest covariance): the covariance reset
after a correction, the Kalman update whose observation noise is correlated with the state's
error, and the zero-rate update's use of both.  Each is checked against its definition
computed independently here (finite differences of the quaternion error, the textbook
correlated-noise update written out with numpy), not against the code's own formulas."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm

from dualarc.attitude import quat_conjugate, quat_multiply, rotvec_to_quat
from dualarc.estimators import filter_core as L
from dualarc.estimators.filter_kernel import N_INNOV, N_NIS, NX, workspace


def _skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _body_error(q_hat, q):
    """The filter's attitude error: ``q = q_hat (x) exp(e)`` (body axes)."""
    d = quat_multiply(quat_conjugate(q_hat), q)
    return 2.0 * d[1:] * np.sign(d[0])


def _spd(n, rng):
    A = rng.standard_normal((n, n))
    return A @ A.T + n * np.eye(n)


def test_reset_is_the_first_order_map_of_the_error_after_a_correction():
    """After the estimate is turned by a correction ``a``, the old error ``e`` becomes
    ``e' = log(exp(-a) exp(e))``: its Jacobian at ``e = 0`` (finite differences) is
    ``I - [a/2 x]`` to second order in ``a``, and ``reset_covariance`` is ``G P G^T``."""
    rng = np.random.default_rng(3)
    q_hat = rotvec_to_quat(rng.standard_normal(3))
    a = np.array([0.004, -0.003, 0.002])
    q_new = quat_multiply(q_hat, rotvec_to_quat(a))
    J = np.empty((3, 3))
    h = 1e-6
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        plus = _body_error(q_new, quat_multiply(q_hat, rotvec_to_quat(e)))
        minus = _body_error(q_new, quat_multiply(q_hat, rotvec_to_quat(-e)))
        J[:, j] = (plus - minus) / (2.0 * h)
    G = np.eye(3) - 0.5 * _skew(a)
    assert np.abs(J - G).max() < 1e-5  # |a|^2 ~ 3e-5; the plain identity misses by 2e-3
    assert np.abs(J - np.eye(3)).max() > 1e-3
    for n in (6, 9, 12):
        P = _spd(n, rng)
        Gn = np.eye(n)
        Gn[:3, :3] = G
        out = P.copy()
        dx = np.zeros(n)
        dx[:3] = a
        L.reset_covariance(out, n, dx)
        assert out == pytest.approx(Gn @ P @ Gn.T, rel=1e-12, abs=1e-12)


def _update3(P, H, nu, R, M, c0, c1, tilt_only=False):
    n = P.shape[0]
    x = np.zeros(NX)
    x[L.X_Q] = 1.0
    ws = workspace()
    ws[L.WS_CROSS, :n, 0:3] = M  # the cross-covariance update3 reads
    Hw = np.zeros((3, n))
    Hw[:, :] = H
    Pw = P.copy()
    innov = np.zeros(N_INNOV)
    nis = np.zeros(N_NIS)
    ok = L.update3(x, Pw, n, Hw, nu.copy(), R, 0.0, ws, innov, nis, 0, 0, True, c0, c1,
                   tilt_only, True)
    return ok, x, Pw, nis[0]


def test_update_with_correlated_noise_is_the_textbook_one():
    """``update3`` with ``cross`` against Simon (2006) sec. 7.1 written out: ``S = H P H^T + R
    + H M + M^T H^T``, ``K = (P H^T + M) S^-1``, ``P+ = P - K (H P + M^T) - (P H^T + M) K^T +
    K S K^T``; with ``M = 0`` it is the plain update."""
    rng = np.random.default_rng(4)
    n = 9
    P = _spd(n, rng) * 1e-3
    H = np.zeros((3, n))
    H[:, 3:6] = np.eye(3) + 0.1 * rng.standard_normal((3, 3))
    R = np.diag([2e-3, 3e-3, 1e-3])
    M = np.zeros((n, 3))
    M[0:3, :] = -2e-4 * np.eye(3) + 1e-5 * rng.standard_normal((3, 3))
    M[6:9, :] = 1e-5 * rng.standard_normal((3, 3))  # rows the observation does not read
    nu = np.array([0.01, -0.02, 0.005])
    S = H @ P @ H.T + R + H @ M + M.T @ H.T
    K = (P @ H.T + M) @ np.linalg.inv(S)
    P_plus = P - K @ (H @ P + M.T) - (P @ H.T + M) @ K.T + K @ S @ K.T
    ok, x, Pw, v = _update3(P, H, nu, R, M, 3, 6)
    assert ok
    assert v == pytest.approx(nu @ np.linalg.solve(S, nu), rel=1e-12)
    assert Pw == pytest.approx(P_plus, rel=1e-9, abs=1e-15)
    dx = K @ nu
    assert x[L.X_B:L.X_B + 3] == pytest.approx(dx[3:6], rel=1e-12)
    assert x[L.X_V:L.X_V + 3] == pytest.approx(dx[6:9], rel=1e-12)
    assert _body_error(np.array([1.0, 0, 0, 0]), x[L.X_Q:L.X_Q + 4]) == pytest.approx(
        dx[0:3], rel=1e-6)
    # with no correlation the cross update is the plain one
    plain = P.copy()
    ws = workspace()
    L.update3(np.r_[1.0, np.zeros(NX - 1)], plain, n, H.copy(), nu.copy(), R, 0.0, ws,
              np.zeros(N_INNOV), np.zeros(N_NIS), 0, 0, True, 3, 6)
    assert _update3(P, H, nu, R, np.zeros((n, 3)), 3, 6)[2] == pytest.approx(plain,
                                                                               rel=1e-12)


def test_the_error_at_rest_turns_by_half_the_estimated_rotation():
    """The body-frame error's rate is ``-[(w + w_hat)/2 x] e - (w_hat - w)``: at rest
    (``w = 0``) one step of the true and the estimated attitude moves a heading-like error as
    ``exp(-[w_hat dt/2 x])`` predicts, and neither as the whole rotation (the covariance
    step's) nor as none; the zero-rate update turns ``P`` back by the half the step applied
    too much."""
    rng = np.random.default_rng(5)
    q_hat = rotvec_to_quat(rng.standard_normal(3))
    e0 = np.array([0.0, 0.0, 0.17])
    q = quat_multiply(q_hat, rotvec_to_quat(e0))
    w_hat, dt = np.array([0.3, -0.1, 0.05]), 0.01
    e1 = _body_error(quat_multiply(q_hat, rotvec_to_quat(w_hat * dt)), q)
    pred = {k: expm(-_skew(w_hat * dt * f)) @ e0 - w_hat * dt
            for k, f in (("half", 0.5), ("whole", 1.0), ("none", 0.0))}
    miss = {k: np.abs(p - e1)[:2].max() for k, p in pred.items()}
    assert miss["half"] < 0.05 * miss["whole"]
    assert miss["half"] < 0.05 * miss["none"]


def _tilt_after(models: str, seed: int, t0: float = 10.0):
    """Calm level flight (30 s, 12 runs, initial errors from the prior): the rms tilt error
    on the navigation horizontal after ``t0`` and the rms of the filter's own tilt sigma."""
    from dualarc.attitude import quat_to_dcm
    from dualarc.estimators import consistency as C
    from dualarc.estimators.filter import FilterConfig, estimate
    from dualarc.plant.scenarios import run_scenario
    from dualarc.sensors.simulate import measure

    r_plant, r_sens, r_init = np.random.default_rng(seed).spawn(3)
    traj = run_scenario(C.level_scenario(30.0), rng=r_plant, batch=12)
    log = measure(traj, "thesis", r_sens)
    qt = log.truth["quaternion"]
    b0 = np.broadcast_to(log.truth["gyro_bias"], (*qt.shape[:-1], 3))[:, 0]
    ini, ini_b = C.draw_initial(qt[:, 0], b0, FilterConfig(), r_init)
    est = estimate(log, *C.MODEL_SETS[models](log), initial=ini, initial_bias=ini_b,
                   covariance="full")
    k = est.time >= t0
    e = np.array([_body_error(a, b) for a, b in zip(est.quaternion[:, k].reshape(-1, 4),
                                                   qt[:, k].reshape(-1, 4), strict=True)])
    R = quat_to_dcm(est.quaternion[:, k].reshape(-1, 4))
    en = np.einsum("kij,kj->ki", R, e)
    Pn = np.einsum("kij,kjl,kml->kim", R, est.covariance[:, k, :3, :3].reshape(-1, 3, 3), R)
    return (float(np.degrees(np.sqrt(np.mean(en[:, :2] ** 2)))),
            float(np.degrees(np.sqrt(np.mean((Pn[:, 0, 0] + Pn[:, 1, 1]) / 2.0)))))


@pytest.mark.slow
@pytest.mark.parametrize("seed", (1, 2))
def test_at_rest_with_gnss_the_tilt_is_held_and_its_sigma_says_so(seed):
    """Calm level flight with GNSS velocity, the aircraft at rest in the detector's sense on
    92 % of its samples: with the zero-rate noise's covariance with the attitude error
    carried, the update holds the attitude (the noise it reads is the noise the attitude
    integrated), so the tilt error after 10 s is a fraction of what the angle random walk
    left before (measured seeds 1-3: 0.013 deg rms against 0.065 without it), and the
    filter's sigma follows it (0.015 deg)."""
    err, sig = _tilt_after("gnss", seed)  # degrees
    assert err < 0.03
    assert 0.5 < err / sig < 1.5
