"""The thesis MEKF as a preset of the one filter (:mod:`dualarc.estimators.thesis_mekf`): the
one filter's propagation is the exact discretisation, the preset is Table 2.5's filter (checked
against a plain NumPy implementation of it), provenance, closed loop and bad input."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from scipy.linalg import expm

from dualarc.attitude import quat_multiply, quat_to_dcm, rotvec_to_quat, skew
from dualarc.estimators import filter as F
from dualarc.estimators.models import VectorObservation
from dualarc.estimators.thesis_mekf import (
    MekfParameters,
    ThesisMekf,
    thesis_config,
    without_bias_cap,
)
from dualarc.plant.scenarios import run_scenario
from dualarc.sensors.errors import get_preset
from dualarc.sensors.log import SensorLog
from dualarc.sensors.simulate import measure
from dualarc.units import DEG, G0

DT = 0.01
SPEC = get_preset("thesis")


def _f_matrix(w):
    Fm = np.zeros((6, 6))
    Fm[:3, :3] = -skew(w)
    Fm[:3, 3:] = -np.eye(3)
    return Fm


def _van_loan(w, sv2, su2, dt):
    """Exact discrete ``Phi`` and ``Q`` of ``dx' = F dx + G n`` (Van Loan)."""
    Fm = _f_matrix(w)
    G = np.diag([-1.0, -1, -1, 1, 1, 1])
    Qc = np.diag([sv2] * 3 + [su2] * 3)
    M = np.zeros((12, 12))
    M[:6, :6] = -Fm
    M[:6, 6:] = G @ Qc @ G.T
    M[6:, 6:] = Fm.T
    E = expm(M * dt)
    return expm(Fm * dt), E[6:, 6:].T @ E[:6, 6:]


def _still_log(w, n=3):
    t = np.arange(n) * DT
    return SensorLog(time=t, gyro=np.tile(w, (1, n, 1)), accel=np.tile([0.0, 0.0, -G0],
                                                                       (1, n, 1)),
                     metadata={"unit_check": False})


@pytest.mark.parametrize("w", [(0.0, 0.0, 0.0), (1e-6, -2e-6, 5e-7), (3e-3, 0.0, -1e-3),
                               (0.3, -0.5, 0.8), (2.0, 1.0, -3.0)])
def test_one_step_covariance_is_the_exact_discretisation(w):
    """One covariance step of the one filter (no observation) against ``Phi P0 Phi^T + Q`` with
    ``Phi = expm(F dt)`` and Van Loan's ``Q``: Phi exact (closed form, series for small
    ``|w| dt``), Q exact at w = 0; at |w| = 3.7 rad/s the closed-form Q neglects the rotation of
    the noise within the step (relative 1e-7 of Q, far below what a filter can see).  The
    bias-variance cap of the one filter holds the z bias (its variance at the cap) and lets
    x, y grow: the thesis preset removes the cap."""
    w = np.asarray(w, dtype=float)
    log = _still_log(w)
    params = MekfParameters(sigma_v=1e-3, sigma_u=1e-4, p0_attitude=(1e-2, 2e-2, 3e-2),
                            p0_bias=(1e-4, 2e-4, 4e-4))
    cfg = thesis_config(params, DT)
    none = VectorObservation(np.full((3, 3), np.nan), 1.0)
    q0 = np.array([1.0, 0.0, 0.0, 0.0])
    plan = F.prepare(log, none, config=cfg, initial=q0)
    P0 = plan.P0[0]
    est = F.run(plan, covariance="full")
    phi, q_vl = _van_loan(w, params.sigma_v**2, params.sigma_u**2, DT)
    capped = q_vl.copy()
    for i in range(3):
        if P0[3 + i, 3 + i] >= 4e-4:  # at the cap: no growth
            capped[i, 3 + i] = capped[3 + i, i] = capped[3 + i, 3 + i] = 0.0
    expected = phi @ P0 @ phi.T + capped
    got = est.covariance[0, 1]
    tol = 1e-12 if not np.any(w) else 1e-7 * np.abs(q_vl).max() + 1e-15
    assert np.abs(got - expected).max() < tol + 1e-12 * np.abs(expected).max()
    # the preset (Table 2.5): no cap, every axis grows
    plan = without_bias_cap(F.prepare(log, none, config=cfg, initial=q0))
    free = F.run(plan, covariance="full").covariance[0, 1]
    assert np.abs(free - (phi @ P0 @ phi.T + q_vl)).max() < tol + 1e-12 * np.abs(P0).max()


def test_quaternion_stays_unit_over_one_hour_at_100_hz():
    n = 360_001
    rng = np.random.default_rng(3)
    t = np.arange(n) * DT
    gyro = (np.array([0.3, -0.2, 0.5]) + 0.05 * rng.standard_normal((n, 3)))[None]
    log = SensorLog(time=t, gyro=gyro, accel=np.tile([0.0, 0.0, -G0], (1, n, 1)),
                    metadata={"unit_check": False})
    params = MekfParameters(sigma_v=5e-4, sigma_u=1e-5)
    none = VectorObservation(np.full((n, 3), np.nan), 1.0)
    est = F.estimate(log, none, config=thesis_config(params, DT),
                     initial=np.array([1.0, 0.0, 0.0, 0.0]))
    norm = np.linalg.norm(est.quaternion[0], axis=-1)
    assert np.abs(norm - 1.0).max() < 1e-12
    assert est.status[0] == -1


# ---------------------------------------------------------------------------------------
# Table 2.5 in plain NumPy, the reference the preset must equal
# ---------------------------------------------------------------------------------------
def _exp_q(a):
    ang = np.linalg.norm(a)
    if ang < 1e-12:
        return np.array([1.0, *(0.5 * a)]) / np.linalg.norm([1.0, *(0.5 * a)])
    return np.array([np.cos(ang / 2), *(np.sin(ang / 2) * a / ang)])


def _table_2_5(time, gyro, y, r, ref, params, q0, iterations=3):
    """The MEKF of thesis Table 2.5 (body-frame error, right-multiplicative), literally:
    propagate with the trapezoidal mean rate, ``P = Phi P Phi^T + Q`` (``Phi = expm(F dt)``,
    the closed-form ``Q`` of mekf.md), then the vector update ``y = A(q) ref`` iterated
    (Gauss-Newton on the manifold, Eqs 2.66-2.68) with the Joseph product form."""
    n_s = time.size
    q = q0.copy()
    b = np.zeros(3)
    P = np.zeros((6, 6))
    P[:3, :3] = np.diag(np.broadcast_to(params.p0_attitude, (3,)))
    P[3:, 3:] = np.diag(np.broadcast_to(params.p0_bias, (3,)))
    sv2, su2 = params.sigma_v**2, params.sigma_u**2
    Rm = np.eye(3) * r
    out_q, out_b = np.empty((n_s, 4)), np.empty((n_s, 3))
    for k in range(n_s):
        if k > 0:
            dt = time[k] - time[k - 1]
            w = 0.5 * (gyro[k - 1] + gyro[k]) - b
            phi = expm(_f_matrix(w) * dt)
            Q = np.zeros((6, 6))
            Q[:3, :3] = np.eye(3) * (sv2 * dt + su2 * dt**3 / 3)
            Q[:3, 3:] = Q[3:, :3] = -np.eye(3) * su2 * dt**2 / 2
            Q[3:, 3:] = np.eye(3) * su2 * dt
            q = quat_multiply(q, _exp_q(w * dt))
            P = phi @ P @ phi.T + Q
        qp, bp = q.copy(), b.copy()
        for it in range(iterations):
            h = quat_to_dcm(q).T @ ref
            H = np.zeros((3, 6))
            H[:, :3] = skew(h)
            nu = y[k] - h
            if it > 0:
                from dualarc.attitude import quat_conjugate, quat_to_rotvec

                d = np.concatenate([quat_to_rotvec(quat_multiply(quat_conjugate(qp), q)),
                                    b - bp])
                nu = nu + H @ d
            S = H @ P @ H.T + Rm
            K = P @ H.T @ np.linalg.inv(S)
            dx = K @ nu
            q = quat_multiply(qp, _exp_q(dx[:3]))
            b = bp + dx[3:]
        A = np.eye(6) - K @ H
        P = A @ P @ A.T + K @ Rm @ K.T
        out_q[k], out_b[k] = q, b
    return out_q, out_b


@pytest.fixture(scope="module")
def phase3():
    rng = np.random.default_rng(11)
    traj = run_scenario("phase3", turbulence=True, rng=rng, batch=2)
    return traj, measure(traj, SPEC, rng)


def test_thesis_preset_is_the_table_2_5_filter(phase3):
    """The preset (the one filter's loop, :func:`thesis_config`, no bias cap) equals a plain
    NumPy Table 2.5 MEKF on the same observations, to 1e-9 rad and 1e-11 rad/s, over the 10 s of
    Phase III in severe turbulence.  The prior is 0.1 rad^2: with Table 4.7's 1e9 rad^2 the
    first update keeps the observation's variance only to the 1e-14 relative digits of ``S``,
    and any two implementations then differ by rounding (measured 0.007 deg in the first
    samples between this filter and the former private MEKF kernel, which agreed to 1e-11 deg
    at 1e4 rad^2 and below): a property of the thesis's P0, ``docs/thesis-deviations.md``."""
    _, log = phase3
    from dualarc.estimators.thesis_mekf import thesis_observation

    params = replace(MekfParameters.table_4_7(turbulent=True), p0_attitude=0.1)
    est = ThesisMekf(params).run(log)
    assert est.truth_fed and est.label.startswith("MEKF: TRUTH-FED")
    y, _ = thesis_observation(log, "signal-differencing", G0)
    r = (np.sqrt(0.000015) * G0) ** 2
    for run in range(2):
        q_ref, b_ref = _table_2_5(log.time, log.gyro[run], y[run], r,
                                  np.array([0.0, 0.0, G0]), params,
                                  np.array([1.0, 0.0, 0.0, 0.0]))
        sign = np.sign(np.sum(q_ref * est.quaternion[run], axis=-1))[:, None]
        assert np.abs(est.quaternion[run] - sign * q_ref).max() < 1e-9
        assert np.abs(est.bias[run] - b_ref).max() < 1e-11


def test_closed_loop_is_not_truth_fed_and_batch_equals_single_runs(phase3):
    _, log = phase3
    params = MekfParameters.from_spec(SPEC, DT)
    est = ThesisMekf(params, reference="filter").run(log)
    assert not est.truth_fed and "TRUTH" not in est.label and "closed loop" in est.label
    assert np.all(est.status == -1) and np.all(np.isfinite(est.quaternion))
    one = ThesisMekf(params, reference="filter").run(log.run(1))
    np.testing.assert_allclose(one.quaternion[0], est.quaternion[1], rtol=0, atol=1e-12)


def test_initial_conditions_and_per_axis_variances(phase3):
    traj, log = phase3
    params = MekfParameters(sigma_v=6.8e-4, sigma_u=1e-5, p0_attitude=(1e-4, 2e-4, 3e-4),
                            p0_bias=(1e-6, 2e-6, 3e-6))
    q0 = quat_multiply(traj.quaternion[:, 0], rotvec_to_quat(np.array([0.01, 0.0, 0.0])))
    est = ThesisMekf(params, initial=q0, initial_bias=np.full(3, 0.1 * DEG)).run(log)
    np.testing.assert_allclose(est.covariance[:, 0, 3:6, 3:6].diagonal(axis1=-2, axis2=-1)[0],
                               [1e-6, 2e-6, 3e-6], rtol=0.5)
    cfg = thesis_config(params, DT)
    assert cfg.gate is None and cfg.max_rejection_time == 0.0 and cfg.bias_clip == 0.0
    assert cfg.update_rate_hz is None and not cfg.decouple_heading
    assert cfg.attitude_sigma == pytest.approx(np.sqrt([1e-4, 2e-4, 3e-4]))


@pytest.mark.parametrize("kwargs, match", [
    ({"reference": "estimate"}, "reference"),
    ({"covariance": "none"}, "covariance"),
    ({"sigma_g": -1.0}, "sigma_g"),
])
def test_bad_input_names_the_argument(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ThesisMekf(**kwargs)


def test_truth_needed_for_the_truth_fed_pipeline(phase3):
    _, log = phase3
    bare = replace(log, truth={}, reference_quaternion=None)
    with pytest.raises(ValueError, match="true attitude"):
        ThesisMekf().run(bare)


def test_parameters_are_checked():
    with pytest.raises(ValueError, match="sigma_v"):
        MekfParameters(sigma_v=-1.0, sigma_u=0.0)
    with pytest.raises(ValueError, match="p0_bias"):
        MekfParameters(sigma_v=1e-3, sigma_u=0.0, p0_bias=(1e-4, 1e-4))


def test_saturated_sensors_are_excluded_from_the_least_squares_force(phase3):
    """A clipped arc sensor flagged as saturated leaves the specific force as if the sensor
    were absent."""
    from dualarc.estimators.specific_force import specific_force_lsq

    _, log = phase3
    sat = np.zeros(log.array.shape, dtype=bool)
    sat[..., 0] = True
    clipped = log.array.copy()
    clipped[..., 0] = 3.0
    with_sat = SensorLog(time=log.time, gyro=log.gyro, accel=log.accel, array=clipped,
                         geometry=log.geometry, saturated=sat, metadata=log.metadata)
    sub = log.geometry.subset(list(range(1, log.geometry.M)))
    without = SensorLog(time=log.time, gyro=log.gyro, accel=log.accel,
                        array=log.array[..., 1:], geometry=sub, metadata=log.metadata)
    np.testing.assert_allclose(specific_force_lsq(with_sat)[0], specific_force_lsq(without)[0],
                               atol=1e-9)


def test_chi2_bounds_match_the_notes():
    from dualarc.estimators.metrics import chi2_bounds

    assert chi2_bounds(6, 1) == pytest.approx((1.24, 14.45), abs=0.01)
    assert chi2_bounds(6, 50) == pytest.approx((5.08, 7.00), abs=0.01)
    assert chi2_bounds(2, 25) == pytest.approx((1.29, 2.86), abs=0.01)
    assert chi2_bounds(3, 25) == pytest.approx((2.12, 4.03), abs=0.01)
