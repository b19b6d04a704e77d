"""The offline two-filter smoother (:mod:`dualarc.estimators.smoother`).

Synthetic recordings with known truth (``tests/test_magnetometer.py``: an attitude history from
a chosen body rate, the gyro with a bias, the accelerometer reading gravity, white noise); the
propagation there is trapezoidal, so the filter is told the gyro samples are instantaneous.

Measured when these tests were written (4 seeds, 60 s at 100 Hz, forward -> smoothed; the
current figures are docs/estimators.md's, claimed there): tumble: tilt RMS 0.556 -> 0.133 deg,
first 5 s 1.37 -> 0.12 deg, bias error norm RMS 0.243 -> 0.050 deg/s, tilt NEES (2 dof, every
sample) 9.4 -> 4.7; slow tumble: 0.166 -> 0.045 deg, 0.418 -> 0.065 deg, 0.130 -> 0.011 deg/s,
NEES 1.09 -> 0.67.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from scipy.stats import chi2

from dualarc.attitude import quat_conjugate, quat_multiply, quat_to_dcm, quat_to_rotvec
from dualarc.estimators.filter import estimate
from dualarc.estimators.smoother import (
    BACKWARD_TILT_DILUTION,
    _backward_prior,
    reversed_log,
    smooth,
)
from dualarc.sensors.log import SensorLog
from test_magnetometer import CONFIG, RATE, _recording, _wander

BIAS_DEG = np.array([0.1, -0.1, 0.3])
CFG = replace(CONFIG, gyro_sample="instantaneous")
SEEDS = (0, 1, 2)


def _slow(t):
    return np.stack([0.1 * np.sin(0.3 * t), 0.1 * np.cos(0.23 * t), 0.05 + 0.0 * t], axis=-1)


def _tilt(est, q):
    """Navigation-frame tilt error (N, 2) rad and its covariance (N, 2, 2) of run 0."""
    qe = est.quaternion[0]
    R = quat_to_dcm(qe)
    e = np.einsum("nij,nj->ni", R, quat_to_rotvec(quat_multiply(quat_conjugate(qe), q)))
    P = R @ est.covariance[0, :, :3, :3] @ np.swapaxes(R, -1, -2)
    return e[:, :2], P[:, :2, :2]


def _scores(est, q, t):
    e, P = _tilt(est, q)
    bias_err = np.degrees(est.bias[0]) - BIAS_DEG
    every = slice(0, None, int(5 * RATE))  # samples 5 s apart: nearly independent errors
    nees = np.einsum("ni,nij,nj->n", e[every], np.linalg.inv(P[every]), e[every])
    return {"tilt": float(np.degrees(np.sqrt(np.mean(np.sum(e**2, -1))))),
            "start": float(np.degrees(np.sqrt(np.mean(np.sum(e[t < 5.0] ** 2, -1))))),
            "bias": float(np.sqrt(np.mean(bias_err**2))),
            "nees": nees}


#: The recordings' sensor: no accelerometer bias is simulated, so none is considered in the
#: reported tilt covariance (dualarc.estimators.considered).
NO_ACCEL_BIAS = {"accel_bias_std": 0.0}


@pytest.fixture(scope="module", params=[_wander, _slow], ids=["tumble", "slow tumble"])
def monte_carlo(request):
    fwd, smo = [], []
    for seed in SEEDS:
        t, g, a, _, q = _recording(60.0, request.param, bias=BIAS_DEG, seed=seed)
        log = SensorLog.from_arrays(g, a, rate_hz=RATE, metadata=NO_ACCEL_BIAS)
        fwd.append(_scores(estimate(log, config=CFG, covariance="full"), q, t))
        smo.append(_scores(smooth(log, config=CFG), q, t))
    return fwd, smo


def test_smoothed_attitude_and_bias_beat_the_forward_filter(monte_carlo):
    fwd, smo = monte_carlo
    for f, s in zip(fwd, smo, strict=True):
        assert s["tilt"] < 0.6 * f["tilt"]
        assert s["start"] < 0.5 * f["start"]  # where the forward filter has not converged
        assert s["bias"] < 0.6 * f["bias"]


def test_smoothed_nees_no_more_over_confident_than_the_forward(monte_carlo):
    """Tilt NEES (2 dof) on samples 5 s apart over the seeds: the smoothed one inside the
    chi-square 99 % band's upper bound, or at most the forward filter's own (which is
    over-confident on the tumble while it converges: measured 9.4 forward, 4.7 smoothed over
    every sample; the slow tumble 1.09 and 0.67)."""
    fwd, smo = monte_carlo
    nf = np.concatenate([f["nees"] for f in fwd])
    ns = np.concatenate([s["nees"] for s in smo])
    m = ns.size
    hi = chi2.ppf(0.995, 2 * m) / m
    assert np.mean(ns) <= max(hi, np.mean(nf)), (np.mean(ns), np.mean(nf), hi)


def _log(seconds=20.0, seed=0, **kw):
    _, g, a, m, q = _recording(seconds, _wander, bias=BIAS_DEG, seed=seed)
    return SensorLog.from_arrays(g, a, rate_hz=RATE, metadata=NO_ACCEL_BIAS, **kw), q, m


def test_shapes_label_metadata_and_batch():
    logs = [_log(seed=s)[0] for s in (0, 1)]
    single = [smooth(lg, config=CFG) for lg in logs]
    batch = SensorLog(time=logs[0].time, gyro=np.concatenate([lg.gyro for lg in logs]),
                      accel=np.concatenate([lg.accel for lg in logs]))
    both = smooth(batch, config=CFG)
    fwd = estimate(batch, config=CFG)
    for name in ("quaternion", "euler", "bias", "std", "flags"):
        assert getattr(both, name).shape == getattr(fwd, name).shape
    assert both.covariance.shape == (2, logs[0].time.size, 6, 6)
    np.testing.assert_allclose(np.sqrt(np.einsum("bnii->bni", both.covariance)), both.std)
    for r in range(2):
        np.testing.assert_allclose(both.quaternion[r], single[r].quaternion[0], atol=1e-9)
        np.testing.assert_allclose(both.bias[r], single[r].bias[0], atol=1e-12)
    assert both.label.startswith("smoothed")
    meta = both.metadata["smoother"]
    assert meta["fusion"] == "attitude" and meta["forward_only_samples"] == 0
    assert meta["backward_models"] == ["Gravity", "ZeroRate", "CoordinatedTurn"]
    assert np.allclose(np.linalg.norm(both.quaternion, axis=-1), 1.0)
    eig = np.linalg.eigvalsh(both.covariance[0, ::50])
    assert np.all(eig > 0.0)


def test_joint_fusion_runs_and_counts_the_prior():
    log = _log()[0]
    est = smooth(log, config=CFG, fusion="joint")
    assert est.metadata["smoother"]["fusion"] == "joint"
    assert np.all(np.isfinite(est.quaternion))


def test_no_heading_information_is_invented():
    """A 6-axis log carries no heading: the smoothed heading is the forward one's and its
    standard deviation about the vertical is not below the forward filter's."""
    log = _log()[0]
    fwd = estimate(log, config=CFG, covariance="full")
    smo = smooth(log, config=CFG)
    sd = []
    for est in (fwd, smo):
        up = quat_to_dcm(est.quaternion[0])[:, 2, :]
        sd.append(np.sqrt(np.einsum("ni,nij,nj->n", up, est.covariance[0, :, :3, :3], up)))
    assert np.all(sd[1] >= 0.99 * sd[0])


def test_magnetometer_and_gnss_logs():
    log = _log(magnetometer=_recording(20.0, _wander, bias=BIAS_DEG)[3])[0]
    est = smooth(log, config=CFG)
    assert "Magnetometer" in est.metadata["smoother"]["backward_models"]
    g_log, _, _ = _log()
    v = np.full((g_log.time.size, 3), np.nan)
    v[::10] = 0.0
    gnss = SensorLog.from_arrays(g_log.gyro[0], g_log.accel[0], rate_hz=RATE, gnss_velocity=v)
    est = smooth(gnss, config=CFG)
    meta = est.metadata["smoother"]
    assert meta["dropped_backward"] == []
    assert "GnssVelocity" in meta["backward_models"]
    assert meta["states_not_smoothed"] == list(range(6, est.n_states))
    n = est.n_states
    assert est.covariance.shape == (1, g_log.time.size, n, n)
    assert est.std.shape[-1] == n
    # the fused block is the smoothed one, the whole matrix positive semi-definite
    np.testing.assert_allclose(np.sqrt(np.einsum("bnii->bni", est.covariance[..., :6, :6])),
                               est.std[..., :6], rtol=1e-9)
    assert np.linalg.eigvalsh(est.covariance[0, ::50]).min() > -1e-12


def test_reversed_log_flies_backwards():
    """GNSS velocity and the air-relative velocity change sign under time reversal (so that
    the inertial acceleration, the specific force and the gyro-compensated kinematics of the
    INS and of the air-data model are those of the forward log)."""
    from dualarc.estimators.models.gravity import air_velocity_body

    log = _log(2.0)[0]
    n = log.time.size
    rng = np.random.default_rng(3)
    v = rng.normal(size=(n, 3))
    air = dict(airspeed=150.0 + rng.normal(size=n), alpha=0.05 + 0.01 * rng.normal(size=n),
               beta=0.01 * rng.normal(size=n))
    flying = SensorLog.from_arrays(log.gyro[0], log.accel[0], rate_hz=RATE, gnss_velocity=v,
                                   **air)
    rev = reversed_log(flying, "instantaneous")
    np.testing.assert_array_equal(rev.gnss_velocity[0], -v[::-1])
    np.testing.assert_allclose(air_velocity_body(rev)[0], -air_velocity_body(flying)[0, ::-1],
                               rtol=1e-15, atol=0.0)


def test_gnss_aided_aircraft_smoothed_beats_the_forward_filter():
    """An aircraft log with GNSS velocity: the backward pass is the INS too (started at the
    forward's final attitude), and the smoothed attitude's largest error over a 10 s pull-up
    in severe turbulence is below the forward filter's on every run (seed 5, not the seed 11
    the backward start was chosen on; measured, roll / pitch max, mean of 3 runs: forward
    1.49 / 1.38 deg, smoothed 0.33 / 0.72)."""
    from dualarc.estimators.filter import models_for
    from dualarc.plant.scenarios import run_scenario
    from dualarc.sensors.simulate import measure

    rng = np.random.default_rng(5)
    log = measure(run_scenario("phase3", turbulence="severe", rng=rng, batch=3), "thesis", rng)
    models = models_for(log, "gnss", magnetometer=False)
    q0 = log.truth["quaternion"][:, 0]
    err = []
    for est in (estimate(log, *models, initial=q0), smooth(log, *models, initial=q0)):
        e = (est.euler - log.truth["euler"] + np.pi) % (2 * np.pi) - np.pi
        err.append(np.abs(e[..., :2]).max(axis=1))
    assert np.all(err[1] < err[0])
    assert np.degrees(err[1].mean()) < 0.6 * np.degrees(err[0].mean())


@pytest.mark.parametrize("scenario", ["phase2", "phase3"])
def test_the_ins_is_fused_jointly_by_default_and_that_is_better_there(scenario):
    """``fusion="auto"`` fuses a filter with velocity states (the INS) jointly (tilt, bias and
    velocity with their cross-covariances, through which the GNSS velocity reaches the tilt)
    and a lone IMU block by block.  On the built-in plant's calm 10 s manoeuvres (seed 7, not the
    benchmark's 21 the choice was measured on) the joint fusion's largest roll and pitch errors,
    mean of 3 runs, are below the block fusion's."""
    from dualarc.estimators.filter import models_for
    from dualarc.plant.scenarios import run_scenario
    from dualarc.sensors.simulate import measure

    rng = np.random.default_rng(7)
    log = measure(run_scenario(scenario, rng=rng, batch=3), "thesis", rng)
    models = models_for(log, "gnss", magnetometer=False)
    q0 = log.truth["quaternion"][:, 0]
    auto = smooth(log, *models, initial=q0)
    assert auto.metadata["smoother"]["fusion"] == "joint"
    block = smooth(log, *models, initial=q0, fusion="attitude")
    err = []
    for est in (auto, block):
        e = (est.euler - log.truth["euler"] + np.pi) % (2 * np.pi) - np.pi
        err.append(np.abs(e[..., :2]).max(axis=1).mean(axis=0))
    assert np.all(err[0] < err[1]), np.degrees(err)
    # the INS's velocity is fused too: smoothed, nearer the truth than the forward pass's,
    # and the full covariance stays symmetric positive semi-definite
    fwd = estimate(log, *models, initial=q0)
    v_true = log.truth["velocity_ned"]
    rms = [float(np.sqrt(np.mean((e.velocity - v_true) ** 2))) for e in (auto, fwd)]
    assert rms[0] < rms[1], rms
    P = auto.covariance[:, ::50]
    np.testing.assert_allclose(P, np.swapaxes(P, -1, -2), atol=1e-15)
    assert np.linalg.eigvalsh(P).min() > -1e-12 * np.abs(P).max()
    np.testing.assert_allclose(auto.std, np.sqrt(np.einsum("bnii->bni", auto.covariance)))
    lone = smooth(log, *models_for(log, "gravity", magnetometer=False), initial=q0)
    assert lone.metadata["smoother"]["fusion"] == "attitude"
    # the air-data INS runs backward as the 6-state filter: block by block
    from dualarc.estimators.models import AirDataVelocity, ZeroRate

    air = smooth(log, AirDataVelocity(), ZeroRate(), initial=q0)
    assert air.metadata["smoother"]["fusion"] == "attitude"


def test_the_ins_fusion_keeps_the_forward_estimate_where_a_pass_is_not_positive_definite():
    """A backward covariance that is not positive definite at some samples (here negated:
    what a diverged or failed pass leaves) keeps the forward estimate and covariance there,
    counted as forward-only, and the other samples are fused as before; the fusion does not
    raise on the whole log."""
    from dualarc.estimators import smoother as S
    from dualarc.estimators.filter import models_for
    from dualarc.plant.scenarios import run_scenario
    from dualarc.sensors.simulate import measure

    rng = np.random.default_rng(9)
    log = measure(run_scenario("phase3", rng=rng, batch=1), "thesis", rng)
    models = models_for(log, "gnss", magnetometer=False)
    p = S._two_passes(log, models, None, log.truth["quaternion"][:, 0], None)
    clean = S._fuse_ins_runs(p)
    bad = np.array([100, 101, 500])  # forward-time samples; the backward pass is reversed
    n = p.est_b.quaternion.shape[1]
    p.est_b.covariance[0, n - 1 - bad] *= -1.0
    q, b, v, P, _, forward_only, _ = S._fuse_ins_runs(p)
    assert forward_only == clean[5] + bad.size
    np.testing.assert_array_equal(q[0, bad], p.est_f.quaternion[0, bad])
    np.testing.assert_array_equal(b[0, bad], p.est_f.bias[0, bad])
    np.testing.assert_array_equal(v[0, bad], p.est_f.velocity[0, bad])
    np.testing.assert_array_equal(P[0, bad], p.est_f.covariance[0, bad])
    keep = np.setdiff1d(np.arange(n), bad)
    np.testing.assert_array_equal(q[0, keep], clean[0][0, keep])


@pytest.mark.parametrize("fusion", ["attitude", "joint"])
def test_the_fusion_keeps_the_forward_estimate_where_the_backward_pass_failed(fusion):
    """The 6-state fusion: where the backward pass is not finite (a NaN attitude: what a
    failed run leaves) or its covariance not positive definite (negated), the forward
    estimate and covariance are kept and counted as forward-only; the other samples are fused
    as before (the heading alignment, taken at the backward pass's first sample, included)."""
    from dualarc.estimators import smoother as S

    log = _log()[0]
    p = S._two_passes(log, (), CFG, None, None)
    clean = S._fuse_passes(p, fusion)
    n = p.est_b.quaternion.shape[1]
    bad = np.array([100, 101, 500, 700, n - 1])  # forward-time samples
    p.est_b.covariance[0, n - 1 - bad[:3]] *= -1.0
    p.est_b.quaternion[0, n - 1 - bad[3:]] = np.nan
    q, b, P, _, forward_only, psis = S._fuse_passes(p, fusion)
    assert forward_only == clean[4] + bad.size
    assert psis == [0.0]  # the backward pass's first sample is not finite: no alignment
    np.testing.assert_array_equal(q[0, bad], p.est_f.quaternion[0, bad])
    np.testing.assert_array_equal(b[0, bad], p.est_f.bias[0, bad])
    np.testing.assert_array_equal(P[0, bad], p.est_f.covariance[0, bad])
    keep = np.setdiff1d(np.arange(n), bad)
    assert np.all(np.isfinite(q[0, keep])) and np.all(np.isfinite(P[0, keep]))
    assert not np.array_equal(q[0, keep], p.est_f.quaternion[0, keep])  # fused there


@pytest.mark.parametrize("convention", ["instantaneous", "interval-mean"])
def test_reversed_log(convention):
    log = _log(2.0)[0]
    rev = reversed_log(log, convention)
    n = log.time.size
    np.testing.assert_allclose(rev.time, log.time[-1] - log.time[::-1])
    np.testing.assert_array_equal(rev.accel[0], log.accel[0, ::-1])
    if convention == "instantaneous":
        np.testing.assert_array_equal(rev.gyro[0], -log.gyro[0, ::-1])
    else:
        # reversed interval (t'[j-1], t'[j]] is the original (t[N-1-j], t[N-j]]
        j = np.arange(1, n)
        np.testing.assert_array_equal(rev.gyro[0, 1:], -log.gyro[0, n - j])


def test_bad_arguments():
    log = _log(2.0)[0]
    with pytest.raises(ValueError, match="fusion"):
        smooth(log, fusion="rts")
    with pytest.raises(TypeError, match="config"):
        smooth(log, config={"gate": None})
    with pytest.raises(ValueError, match="gyro_sample"):
        reversed_log(log, "midpoint")
    short = SensorLog.from_arrays(log.gyro[0, :2], log.accel[0, :2], rate_hz=RATE)
    with pytest.raises(ValueError, match="at least"):
        smooth(short)
    with pytest.raises(ValueError, match="initial_bias"):
        smooth(log, config=CFG, initial_bias=[0.0, 0.0])


@pytest.mark.parametrize("scenario", ["phase1", "phase2", "phase3"])
@pytest.mark.parametrize("turbulence", [None, "severe"])
def test_gnss_never_hurts_the_smoothed_attitude(scenario, turbulence):
    """With GNSS velocity the smoothed pitch and roll are no worse than the smoothed estimate
    without it (gravity with the aircraft's flight-regime logic), each run's largest error,
    averaged over 3 runs of the built-in plant, each thesis manoeuvre calm and in severe
    turbulence (seed 21, never used to choose anything; on it the same holds on JSBSim's f16,
    and for the 100 s turn: `benchmarks/bench_accuracy.py` style runs, docs/estimators.md)."""
    from dualarc.estimators.filter import models_for
    from dualarc.plant.scenarios import run_scenario
    from dualarc.sensors.simulate import measure

    rng = np.random.default_rng(21)
    log = measure(run_scenario(scenario, turbulence=turbulence, rng=rng, batch=3), "thesis",
                  rng)
    q0 = log.truth["quaternion"][:, 0]
    worst = {}
    for mode in ("gravity", "gnss"):
        est = smooth(log, *models_for(log, mode, vehicle="aircraft", magnetometer=False),
                     initial=q0)
        e = (est.euler - log.truth["euler"] + np.pi) % (2 * np.pi) - np.pi
        worst[mode] = np.abs(e[..., :2]).max(axis=1).mean(axis=0)
    assert np.all(worst["gnss"] <= worst["gravity"])


def test_the_default_smooths_up_to_a_size_that_scales_with_the_states():
    """``smooth_limit``: SMOOTH_MAX_SAMPLES for a 6-state filter (the covariances of both
    passes are kept per sample: 868 MiB peak at 300,000 samples, docs/reliability.md), times
    (6/n)^2 for the INS's 9 or 12 states (the CLI's fallback and its note:
    ``tests/test_cli.py``)."""
    import dualarc as da
    from dualarc.estimators.models import AirDataVelocity, GnssVelocity, Gravity, ZeroRate
    from dualarc.estimators.smoother import SMOOTH_MAX_SAMPLES, smooth_limit

    assert smooth_limit((Gravity(), ZeroRate())) == SMOOTH_MAX_SAMPLES == 300_000
    assert smooth_limit((GnssVelocity(), ZeroRate())) == 75_000
    assert smooth_limit((GnssVelocity(accel_bias=False),)) == 133_333
    assert smooth_limit((AirDataVelocity(),)) == 75_000
    log = _log(2.0)[0]
    est = da.estimate(log, models=(Gravity(), ZeroRate()))
    assert est.label.startswith("smoothed")


def test_the_backward_start_holds_little_of_the_forward_tilt_information():
    """The backward pass's start adds the forward's final tilt covariance (about the two
    axes normal to the vertical) ``BACKWARD_TILT_DILUTION`` times and its heading part once,
    to the turn-on prior; the rest of the covariance is the prior's."""
    rng = np.random.default_rng(3)
    q = rng.normal(size=(2, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    L = rng.normal(size=(2, 6, 6))
    P_end = L @ np.swapaxes(L, 1, 2) * 1e-4
    P0 = np.tile(np.diag([1e-3, 1e-3, 3e-2, 1e-6, 1e-6, 1e-6]), (2, 1, 1))
    P = _backward_prior(P0, P_end, q)
    u = quat_to_dcm(q)[:, 2, :]  # the vertical in body axes
    T = np.eye(3) - u[:, :, None] * u[:, None, :]
    added = P[:, :3, :3] - P0[:, :3, :3]
    tilt = T @ P_end[:, :3, :3] @ T
    np.testing.assert_allclose(T @ added @ T, BACKWARD_TILT_DILUTION * tilt, rtol=1e-9)
    np.testing.assert_allclose(np.einsum("bi,bij,bj->b", u, added, u),
                               np.einsum("bi,bij,bj->b", u, P_end[:, :3, :3], u), rtol=1e-9)
    np.testing.assert_array_equal(P[:, 3:, :], P0[:, 3:, :])
    assert np.all(np.linalg.eigvalsh(P) > 0.0)


@pytest.mark.parametrize("motion", ["wander", "turning"])
def test_the_backward_magnetometer_heading_is_fused(motion):
    """With a magnetometer the backward pass has a heading of its own, and the smoother fuses
    it (``smoother.FUSE_HEADING``): on the 9-axis tumble and the 23 deg/s turn about the
    vertical of ``tests/test_magnetometer.py`` (60 s, seeds 0-2) the smoothed heading's RMS
    error after 5 s is at most 0.6 times the forward one (0.18-0.46 when written), never
    beyond 3 of its own sigma, and its sigma below the forward one's.  (Until commit
    ``e5497db`` the smoothed heading was the forward one.)"""
    import fault_cases
    from test_magnetometer import _turning

    body_rate = {"wander": _wander, "turning": _turning}[motion]
    for seed in SEEDS:
        t, g, a, m, q = _recording(60.0, body_rate, seed=seed, bias=BIAS_DEG)
        log = SensorLog.from_arrays(g, a, time=t, magnetometer=m)
        fwd, smo = estimate(log, config=CFG, covariance="full"), smooth(log, config=CFG)
        assert smo.metadata["smoother"]["backward_heading"].startswith("own (magnetometer)")
        ef, es = fault_cases.errors(fwd, q), fault_cases.errors(smo, q)
        k = t >= 5.0
        rms = [np.sqrt(np.mean(e["heading"][k] ** 2)) for e in (ef, es)]
        assert rms[1] < 0.6 * rms[0], (motion, seed, np.degrees(rms))
        assert np.max(es["heading"][k] / es["heading_sigma"][k]) < 3.0
        assert np.median(es["heading_sigma"][k]) < np.median(ef["heading_sigma"][k])


@pytest.mark.parametrize("trial", ["02", "15"])
def test_the_smoothed_heading_of_a_real_9_axis_log_is_better_than_the_causal_one(trial):
    """The shared BROAD trials with their magnetometers, default models: the smoothed heading
    RMSE (the constant offset against the optical reference removed) below the causal one
    (when written, with the magnetometer's delay found: 0.326 against 0.542 deg on 02, 0.634
    against 1.333 on 15), and the smoothed inclination below the causal one too."""
    from dualarc.readers import broad_rmse, heading_rmse
    from test_readers import _broad

    log = _broad(trial)
    causal, smoothed = estimate(log), smooth(log)
    assert heading_rmse(smoothed, log)[0] < heading_rmse(causal, log)[0]
    assert broad_rmse(smoothed, log) < broad_rmse(causal, log)
