"""Array design: observability, Cramer-Rao bounds, the posterior bound beside the one filter
(the MEKF of the design tools), the CLI."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

from dualarc.design import observability as O
from dualarc.design import pcrb as P
from dualarc.sensors.array import AccelerometerArray, thesis_array
from dualarc.sensors.errors import THESIS_ACCEL_NOISE_STD
from dualarc.units import DEG, INCH

SIGMA = THESIS_ACCEL_NOISE_STD  # 0.00387 g


@pytest.fixture(scope="module")
def phase3():
    from dualarc.plant.scenarios import run_scenario

    return run_scenario("phase3")


# ------------------------------------------------------------------ observability
def test_design_matrix_reproduces_the_exact_readings():
    rng = np.random.default_rng(0)
    arrays = [thesis_array(), AccelerometerArray(
        positions=rng.normal(size=(7, 3)) * 0.1,
        axes=(ax := rng.normal(size=(7, 3))) / np.linalg.norm(ax, axis=1, keepdims=True),
        names=tuple(f"s{i}" for i in range(7)))]
    for arr in arrays:
        H = O.design_matrix(arr)
        for _ in range(5):
            f, w, wd = rng.normal(size=3) * 9, rng.normal(size=3), rng.normal(size=3) * 3
            theta = np.concatenate([f, wd, O.rate_products(w)])
            np.testing.assert_allclose(H @ theta, arr.readings(f, w, wd), atol=1e-12)
        w = rng.normal(size=3)
        eps = 1e-6
        num = np.stack([(O.rate_products(w + eps * e) - O.rate_products(w - eps * e)) / (2 * eps)
                        for e in np.eye(3)], axis=1)
        np.testing.assert_allclose(O.rate_product_jacobian(w), num, atol=1e-8)


def test_thesis_array_has_rank_8_with_wdot_and_pq_unobservable():
    rep = O.analyse(thesis_array(), SIGMA)
    print(rep.summary())
    assert rep.rank == 8 and rep.n_unknowns == 12 and rep.M == 29
    assert set(rep.unobservable) == {"pdot", "qdot", "rdot", "pq"}
    assert set(rep.observable) == {"f_x", "f_y", "f_z", "p^2", "q^2", "r^2", "pr", "qr"}
    assert set(rep.null_combinations) == {"pdot", "qdot", "rdot", "pq"}
    assert all(np.isinf(rep.crb_per_sample[q]) for q in rep.unobservable)
    assert all(np.isfinite(rep.crb_per_sample[q]) for q in rep.observable)
    # after T s at fs the bound falls by sqrt(fs T)
    for q in rep.observable:
        assert rep.crb_after[q] == pytest.approx(rep.crb_per_sample[q] / np.sqrt(1000), rel=1e-9)
    # estimated jointly with the rate products, f is known less well than with the rates
    # known (the MEKF's least squares: 8, 8 and 13 sensor-equivalents on x, y, z)
    s_known = np.sqrt(np.diag(P.specific_force_covariance(thesis_array(), SIGMA)))
    assert rep.crb_per_sample["f_x"] == pytest.approx(rep.crb_per_sample["f_y"], rel=1e-9)
    assert np.all(np.array([rep.crb_per_sample[q] for q in ("f_x", "f_y", "f_z")]) > s_known)


def test_other_arrays_show_their_unobservable_combinations():
    centre = O.analyse(thesis_array(longitudinal=False, transverse=False), SIGMA)
    assert centre.rank == 3 and centre.observable == ("f_x", "f_y", "f_z")
    lon = O.analyse(thesis_array(transverse=False, centre=False), SIGMA)
    assert "f_y" in lon.unobservable and "pr" in lon.observable
    assert "p^2 - q^2 + r^2" in lon.null_combinations  # the arc sees only combinations
    assert any("q^2" in c for c in lon.observable_combinations)


@pytest.mark.parametrize(
    ("rate", "full_per", "full_after", "arcs_per", "arcs_after"),
    [(0.1, 63.0, 2.0, 70.7, 2.24), (0.5, 12.6, 0.40, 14.1, 0.447), (1.0, 6.3, 0.20, 7.07, 0.224)],
)
def test_rate_bound_reproduces_findings_section_3(rate, full_per, full_after, arcs_per,
                                                  arcs_after):
    """Sustained pure pitch, f unknown, p = r = 0 known, 100 Hz, 10 s (findings.md table)."""
    arr = thesis_array()
    arcs = arr.subset(list(range(26)))
    b = O.rate_crb(arr, SIGMA, (0.0, rate, 0.0), unknown=("q",), rate_hz=100.0, duration=10.0)
    c = O.rate_crb(arcs, SIGMA, (0.0, rate, 0.0), unknown=("q",), rate_hz=100.0, duration=10.0)
    print(f"{rate} rad/s: {b.per_sample['q'] / DEG:.2f} / {b.after['q'] / DEG:.3f} deg/s "
          f"(26 + 3), {c.per_sample['q'] / DEG:.2f} / {c.after['q'] / DEG:.3f} deg/s (26 arc)")
    assert not b.singular
    assert b.per_sample["q"] / DEG == pytest.approx(full_per, rel=0.02)
    assert b.after["q"] / DEG == pytest.approx(full_after, rel=0.02)
    assert c.per_sample["q"] / DEG == pytest.approx(arcs_per, rel=0.02)
    assert c.after["q"] / DEG == pytest.approx(arcs_after, rel=0.02)


def test_rate_bound_is_singular_at_pure_pitch_with_p_unknown():
    b = O.rate_crb(thesis_array(), SIGMA, (0.0, 0.5, 0.0), unknown=("p", "q", "r"))
    assert b.singular and b.singular_directions == ("p",)
    assert np.isinf(b.per_sample["p"]) and np.isfinite(b.per_sample["q"])
    assert np.isfinite(b.per_sample["r"])  # r is seen through qr
    # away from p = r = 0 the matrix is regular
    assert not O.rate_crb(thesis_array(), SIGMA, (0.3, 0.5, 0.2), unknown=("p", "q", "r")).singular


def test_least_squares_monte_carlo_attains_the_crb():
    """Noisy readings of known (f, wdot, rate products): the LS estimate on the observable
    subspace is unbiased and its empirical covariance is the CRB, within sampling error."""
    arr = thesis_array()
    rng = np.random.default_rng(42)
    f, w, wd = np.array([1.2, -0.4, -9.6]), np.array([0.3, -0.5, 0.2]), np.array([1.0, 2, -1])
    theta = np.concatenate([f, wd, O.rate_products(w)])
    K = 20_000
    y = arr.readings(f, w, wd) + SIGMA * rng.standard_normal((K, arr.M))
    est, cov = O.least_squares(arr, y, SIGMA)
    rep = O.analyse(arr, SIGMA)
    obs = [O.QUANTITIES.index(q) for q in rep.observable]
    assert np.all(np.isnan(est[:, [O.QUANTITIES.index(q) for q in rep.unobservable]]))
    e = est[:, obs] - theta[obs]
    sd = np.sqrt(np.diag(cov)[obs])
    np.testing.assert_allclose(sd, [rep.crb_per_sample[q] for q in rep.observable], rtol=1e-9)
    assert np.all(np.abs(e.mean(axis=0)) < 4 * sd / np.sqrt(K))
    emp = np.cov(e, rowvar=False)
    rel = np.sqrt(np.diag(emp)) / sd
    print("empirical / CRB standard deviation:", dict(zip(rep.observable, rel.round(4),
                                                          strict=True)))
    assert np.all(np.abs(rel - 1) < 4 * np.sqrt(0.5 / K))  # std of a sample std: 1/sqrt(2K)
    # the whole covariance, not just the diagonal: correlation coefficients agree
    corr_e = emp / np.sqrt(np.outer(np.diag(emp), np.diag(emp)))
    C = cov[np.ix_(obs, obs)]
    corr_c = C / np.sqrt(np.outer(np.diag(C), np.diag(C)))
    assert np.abs(corr_e - corr_c).max() < 5 / np.sqrt(K)


def test_rate_estimator_monte_carlo_matches_the_rate_bound():
    """q from the LS estimate of (f, q^2) over 10 s at 100 Hz, p = r = 0 known: its spread is the
    bound of :func:`rate_crb` (0.40 deg/s at 0.5 rad/s)."""
    arr = thesis_array()
    H = O.design_matrix(arr)
    G = np.column_stack([H[:, 0:3], H[:, 7]])  # f and q^2
    f, q = np.array([0.8, 0.0, -9.7]), 0.5
    rng = np.random.default_rng(7)
    trials, n = 400, 1000
    y = arr.readings(f, (0.0, q, 0.0), np.zeros(3)) + SIGMA * rng.standard_normal(
        (trials, n, arr.M))
    ybar = y.mean(axis=1)  # LS with constant unknowns only needs the mean reading
    sol = np.linalg.lstsq(G, ybar.T, rcond=None)[0].T
    q_hat = np.sqrt(sol[:, 3])
    bound = O.rate_crb(arr, SIGMA, (0.0, q, 0.0), unknown=("q",), duration=10.0).after["q"]
    print(f"rate estimator: std {q_hat.std(ddof=1) / DEG:.4f} deg/s, bound {bound / DEG:.4f}")
    assert q_hat.std(ddof=1) == pytest.approx(bound, rel=4 / np.sqrt(2 * trials))
    assert abs(q_hat.mean() - q) < 4 * bound / np.sqrt(trials)


def test_tangential_sensors_make_angular_acceleration_observable():
    arr = thesis_array()
    base = O.analyse(arr, SIGMA)
    tan = O.combine(arr, O.tangential_sensors(arr, "longitudinal"))
    rep = O.analyse(tan, SIGMA)
    assert rep.rank == base.rank + 1 and "qdot" in rep.observable
    assert np.isfinite(rep.crb_per_sample["qdot"]) and rep.crb_per_sample["qdot"] < 1.0
    sugg = {s.label: s for s in O.suggestions(arr, sigma=SIGMA)}
    for s in sugg.values():
        print(f"{s.label}: rank {s.rank_before} -> {s.rank_after}, new "
              f"{s.newly_observable or s.new_combinations}")
        assert s.verified and s.rank_after > s.rank_before
    lon = sugg["tangential sensors at all 13 longitudinal-arc positions"]
    assert lon.newly_observable == ("qdot",)
    assert lon.crb_per_sample["qdot"] == pytest.approx(rep.crb_per_sample["qdot"])
    tr = sugg["tangential sensors at all 13 transverse-arc positions"]
    assert tr.newly_observable == ("pdot",)
    pair = sugg["lateral (+y) sensors at the fore and aft ends of the longitudinal arc"]
    assert pair.newly_observable == () and pair.new_combinations == ("rdot + pq",)
    full = next(s for s in sugg.values()
                if s.label.startswith("one tangential sensor at the middle of each arc"))
    assert full.rank_after == 12 and full.still_unobservable == () and full.added == 6
    assert all(np.isfinite(v) for v in full.crb_after.values())


def test_bounds_scale_with_radius_and_sensor_count():
    sr = O.sweep_radius([1 * INCH, 3 * INCH, 6 * INCH], sigma=SIGMA)
    np.testing.assert_allclose(sr["after"] * sr["radius"], sr["after"][1] * sr["radius"][1],
                               rtol=1e-9)  # exactly 1 / r_d
    sc = O.sweep_count([3, 7, 13, 25], sigma=SIGMA)
    assert np.all(np.diff(sc["after"]) < 0) and list(sc["sensors"]) == [9, 17, 29, 53]
    # the thesis geometry at 0.5 rad/s (findings): 0.40 deg/s after 10 s
    assert sc["after"][2] / DEG == pytest.approx(0.40, rel=0.02)


# ------------------------------------------------------------------ the posterior bound
def test_tichavsky_recursion_equals_the_covariance_form():
    rng = np.random.default_rng(3)
    n, m = 4, 2
    J = np.eye(n) * 2.0
    P_ = np.linalg.inv(J)
    for _ in range(20):
        F = np.eye(n) + 0.1 * rng.normal(size=(n, n))
        A = rng.normal(size=(n, n))
        Q = 0.05 * (A @ A.T) + 0.01 * np.eye(n)
        H = rng.normal(size=(m, n))
        R = np.diag(rng.uniform(0.1, 1.0, size=m))
        J = P.tichavsky_step(J, *P.linear_gaussian_terms(F, Q, H, R))
        P_ = np.linalg.inv(np.linalg.inv(F @ P_ @ F.T + Q) + H.T @ np.linalg.solve(R, H))
        np.testing.assert_allclose(np.linalg.inv(J), P_, rtol=1e-9, atol=1e-12)


def test_specific_force_covariance_counts_the_centre_triad_once():
    S = P.specific_force_covariance(thesis_array(), SIGMA)
    np.testing.assert_allclose(np.diag(S), SIGMA**2 / np.array([8.0, 8.0, 13.0]), rtol=1e-9)
    arcs = thesis_array(centre=False)  # then a separate triad is added, as the MEKF does
    np.testing.assert_allclose(P.specific_force_covariance(arcs, SIGMA), S, rtol=1e-9)
    np.testing.assert_allclose(P.specific_force_covariance(None, SIGMA), SIGMA**2 * np.eye(3))


def _independent_pcrb(traj, *, mode="reference", p0_attitude, p0_bias, p0_velocity=0.0,
                      p0_accel_bias=0.0, gnss_std=0.1, gnss_rate_hz=10.0):
    """The posterior CRB along the true path, computed without the filter's code.

    Information form, J_{k+1} = (Q_k + F_k J_k^-1 F_k^T)^-1 + H_{k+1}^T R^-1 H_{k+1},
    J_0 = P_0^-1 + H_0^T R^-1 H_0, with

    * the state: attitude deviation theta (rotation vector, q = q_true (x) exp(theta)), gyro
      bias deviation, and in GNSS mode the NED velocity deviation and the accelerometer-bias
      deviation (body; a constant, prior variance p0_accel_bias: the filter's GNSS mode
      carries it);
    * F_k: the central-difference Jacobian of one step of the TRUE kinematics (q' = q (x)
      exp((w_m - b) dt), the true rate the mean of the step's two samples; v' = v + dt (R(q)
      (f - b_a) + g)) evaluated on the true trajectory;
    * Q_k = G sigma_g^2 G^T + (velocity) dt^2 R Sf R^T: G the Jacobian of the step with respect
      to the rate (the gyro's per-sample white noise, thesis spec sigma_g; its rate random walk
      is 0, so no bias process noise: the bias is a constant of the prior P_0), Sf = sigma_a^2
      (U^T U)^-1 the least-squares specific-force noise of the 29 accelerometers (U their axes);
    * reference mode: z = A(q) g + v with R^-1 = U^T U / sigma_a^2 (the true acceleration known:
      every accelerometer reading is the body gravity plus noise once it is removed), H the
      central-difference Jacobian of A(q (x) exp(theta)) g; GNSS mode: H = [0 0 I] at the fix
      samples (every 1/rate s from the first sample), R = gnss_std^2 I.
    """
    from dualarc.attitude import quat_multiply, quat_to_dcm, quat_to_rotvec, rotvec_to_quat
    from dualarc.sensors.errors import get_preset
    from dualarc.units import G0

    spec = get_preset("thesis")
    sig_g, sig_a = spec.gyro.noise_std, spec.accelerometer.noise_std
    q = traj.quaternion[0]
    w = traj.omega[0]
    f = traj.specific_force[0]
    t = traj.time
    n = 6 if mode == "reference" else 12
    U = thesis_array().axes
    info_f = U.T @ U / sig_a**2
    Sf = np.linalg.inv(info_f)
    g_n = np.array([0.0, 0.0, G0])
    eps = 1e-6

    def perturb(qk, x):
        return quat_multiply(qk, rotvec_to_quat(x[..., 0:3]))

    def step(k, x):  # x (m, n) deviations at sample k -> deviations at k + 1
        dt = t[k + 1] - t[k]
        wm = 0.5 * (w[k] + w[k + 1])
        fm = 0.5 * (f[k] + f[k + 1])
        qx = perturb(q[k], x)
        q1 = quat_multiply(qx, rotvec_to_quat((wm - x[..., 3:6]) * dt))
        q_nom = quat_multiply(q[k], rotvec_to_quat(wm * dt))
        out = [quat_to_rotvec(quat_multiply(q_nom * np.array([1.0, -1, -1, -1]), q1)),
               x[..., 3:6]]
        if n == 12:
            out.append(x[..., 6:9] + dt * (np.einsum("mij,mj->mi", quat_to_dcm(qx),
                                                     fm - x[..., 9:12])
                                           - quat_to_dcm(q[k]) @ fm))
            out.append(x[..., 9:12])
        return np.concatenate(out, axis=-1)

    def jac(fun, m):
        d = np.eye(m) * eps
        return ((fun(d) - fun(-d)) / (2 * eps)).T

    def h_info(k):
        if mode == "reference":
            def h(x):
                return np.einsum("mji,j->mi", quat_to_dcm(perturb(q[k], x)), g_n)
            H = np.zeros((3, n))
            H[:, 0:3] = jac(lambda x: h(np.pad(x, ((0, 0), (0, n - 3)))), 3)
            return H.T @ info_f @ H
        J = np.zeros((n, n))
        if k % round(1.0 / (gnss_rate_hz * (t[1] - t[0]))) == 0:
            J[6:9, 6:9] = np.eye(3) / gnss_std**2
        return J

    p0 = [p0_attitude] * 3 + [p0_bias] * 3 + ([p0_velocity] * 3 + [p0_accel_bias] * 3
                                              if n == 12 else [])
    J = np.diag(1.0 / np.asarray(p0)) + h_info(0)
    std = np.empty((t.size, n))
    cov = np.empty((t.size, n, n))
    cov[0] = np.linalg.inv(J)
    for k in range(t.size - 1):
        F = jac(lambda x, k=k: step(k, x), n)
        G = F[:, 3:6].copy()  # the rate noise enters the kinematics as the bias does ...
        G[3:6] = 0.0  # ... but does not move the bias
        Q = sig_g**2 * G @ G.T
        if n == 12:
            R = quat_to_dcm(q[k])
            dt = t[k + 1] - t[k]
            Q[6:9, 6:9] += dt**2 * R @ Sf @ R.T
        Pm = Q + F @ cov[k] @ F.T
        J = np.linalg.inv(0.5 * (Pm + Pm.T)) + h_info(k + 1)
        cov[k + 1] = np.linalg.inv(J)
        cov[k + 1] = 0.5 * (cov[k + 1] + cov[k + 1].T)
    std = np.sqrt(np.einsum("nii->ni", cov))
    R_b2n = quat_to_dcm(q)
    tilt = np.sqrt(np.einsum("nij,njk,nik->n", R_b2n[:, 0:2], cov[:, 0:3, 0:3], R_b2n[:, 0:2]))
    return std, tilt


def _efficiency(errors, bound_std, alpha):
    r"""Efficiency checks of Monte Carlo errors (M runs, N samples, n) against a bound (N, n).

    Derivation.  If the estimator is efficient its error at sample k is zero-mean Gaussian
    with variance B_k^2 (the bound), independent over the M runs, so
    M RMSE_k^2 / B_k^2 ~ chi-square(M): at one sample, with probability 1 - alpha,
    chi2_{alpha/2}(M)/M <= RMSE^2/B^2 <= chi2_{1-alpha/2}(M)/M.  Checked at the last sample for
    each state, Bonferroni over the states (valid under any correlation between them).  Over
    time: per run, T_i = mean_k e_ik^2 / B_k^2 has expectation exactly 1 whatever the time
    correlation, and the T_i are iid over runs, so |mean(T) - 1| <= t_{1-alpha/2}(M-1)
    s_T/sqrt(M) (Student t, CLT), again per state with Bonferroni.
    """
    from scipy import stats

    M, _, n = errors.shape
    a = alpha / n
    lo, hi = stats.chi2.ppf([a / 2, 1 - a / 2], M) / M
    final = np.mean(errors[:, -1] ** 2, axis=0) / bound_std[-1] ** 2
    T = np.mean(errors**2 / bound_std[None] ** 2, axis=1)  # (M, n)
    half = stats.t.ppf(1 - a / 2, M - 1) * T.std(axis=0, ddof=1) / np.sqrt(M)
    return {"final": final, "final_band": (float(lo), float(hi)), "time": T.mean(axis=0),
            "time_half": half}


def _assert_efficient(mc, bound_std) -> tuple[float, float]:
    """:func:`_efficiency` of a Monte Carlo run against ``bound_std``, printed per state and
    asserted (at the last sample and over time); the last sample's band."""
    res = _efficiency(mc.errors, bound_std, ALPHA)
    for j, name in enumerate(mc.labels):
        print(f"  {name}: RMSE^2/bound^2 at the end {res['final'][j]:.3f} (band "
              f"{res['final_band'][0]:.3f}-{res['final_band'][1]:.3f}); time mean "
              f"{res['time'][j]:.3f} +/- {res['time_half'][j]:.3f}")
    lo, hi = res["final_band"]
    assert np.all((lo <= res["final"]) & (res["final"] <= hi))
    assert np.all(np.abs(res["time"] - 1) <= res["time_half"])
    return lo, hi


ALPHA = 0.01  # false-alarm probability of each efficiency check for an efficient filter


def test_pcrb_is_below_the_mekf_rmse_and_the_mekf_is_efficient(phase3):
    """Reference mode (true acceleration) along Phase III: the bound computed independently of
    the filter's code (:func:`_independent_pcrb`) equals the module's, and the one filter's
    RMSE over
    M = 96 runs matches it within the sampling bounds derived for M (:func:`_efficiency`):
    at 10 s, RMSE^2 / bound^2 within chi2(96) / 96 at 99 % (Bonferroni over the 6 states:
    0.61-1.52), and the time mean of the normalised squared error within its Student-t
    interval."""
    from dualarc.estimators.thesis_mekf import MekfParameters
    from dualarc.sensors.errors import get_preset

    bound = P.attitude_pcrb(phase3, P.PcrbSetup(mode="reference"))
    assert bound.std.shape == (phase3.n_samples, 6) and np.all(np.isfinite(bound.std))
    prior = MekfParameters.from_spec(get_preset("thesis"), phase3.dt)
    std, tilt = _independent_pcrb(phase3, p0_attitude=prior.p0_attitude,
                                  p0_bias=prior.p0_bias)
    rel = np.abs(std / bound.std - 1).max(axis=0)
    print("independent / module bound, max relative difference per state:", rel.round(5))
    assert np.all(rel < 0.01)
    assert np.abs(tilt / bound.tilt - 1).max() < 0.01
    assert std[0, 0] < np.sqrt(prior.p0_attitude)  # the first measurement
    assert std[-1, 3] < 0.05 * DEG  # the bias is learnt in 10 s of manoeuvre
    # the tilt (gravity direction) is known far better than the body x/y attitude, which
    # carries the unobserved heading once the body is banked
    print(f"  at 10 s: tilt {tilt[-1] / DEG:.4f} deg, body x/y {bound.body_xy[-1] / DEG:.4f} deg")
    assert tilt[-1] < 0.03 * DEG and bound.body_xy[-1] > 4 * tilt[-1]

    mc = P.mekf_monte_carlo(phase3, P.PcrbSetup(mode="reference"), runs=96,
                            rng=np.random.default_rng(5))
    assert mc.runs == 96 and not mc.failed_runs
    assert mc.label.startswith("filter: ") and "TRUTH-FED" in mc.label
    print("reference aiding, Phase III, 96 runs:")
    lo, hi = _assert_efficient(mc, std)
    c = P.compare(bound, mc)
    print(f"  tilt: bound {c['tilt']['bound_rms_deg']:.4f} deg, RMSE "
          f"{c['tilt']['rmse_rms_deg']:.4f} deg (time rms); body x/y: bound "
          f"{c['body_xy']['bound_rms_deg']:.3f} deg, RMSE {c['body_xy']['rmse_rms_deg']:.3f}")
    assert lo <= (mc.tilt[-1] / tilt[-1]) ** 2 <= hi  # the tilt error at 10 s, same band
    # the filter's own covariance follows the bound (it is the same linearised model)
    np.testing.assert_allclose(np.median(mc.filter_std / bound.std, axis=0), 1.0, atol=0.05)


def test_pcrb_with_gnss_aiding(phase3):
    """GNSS velocity aiding, 6 s of Phase III, 64 runs, the filter's GNSS mode with its 12
    error states (accelerometer bias included): the independent bound equals the module's,
    and the one filter's RMSE is not below it: at 6 s, RMSE^2 / bound^2 above the lower
    chi2(64)/64 quantile (Bonferroni over the 12 states), the time mean above its Student-t
    interval; the upper side is tested the same way.  The zero-rate update of the GNSS mode
    never fires in flight (the bound has none)."""
    from dualarc.estimators.thesis_mekf import MekfParameters
    from dualarc.plant.scenarios import get_scenario, run_scenario
    from dualarc.sensors.errors import get_preset

    short = run_scenario(get_scenario("phase3").with_options(duration=6.0))
    bound = P.attitude_pcrb(short, P.PcrbSetup(mode="gnss"))
    assert bound.std.shape == (short.n_samples, 12) and bound.labels[6] == "dv_n"
    assert bound.labels[9:] == ("dba_x", "dba_y", "dba_z")
    prior = MekfParameters.from_spec(get_preset("thesis"), short.dt)
    # the accelerometer-bias prior: the filter's default for the thesis sensors (their spec's
    # bias std, 0, floored at 0.1 mg)
    from dualarc.estimators.filter import accel_bias_prior

    cfg = P.design_config(prior, "thesis", short.dt)
    assert cfg.accel_bias_sigma == 0.0
    s_ba = accel_bias_prior(cfg)
    assert s_ba == pytest.approx(1e-3)
    # the same value given explicitly (benchmarks/bench_smoothing_bound.py passes it)
    given = P.design_config(prior, "thesis", short.dt, accel_bias_sigma=cfg.accel_bias_sigma)
    assert accel_bias_prior(given) == s_ba
    std, tilt = _independent_pcrb(short, mode="gnss", p0_attitude=prior.p0_attitude,
                                  p0_bias=prior.p0_bias, p0_velocity=prior.p0_velocity,
                                  p0_accel_bias=s_ba**2)
    rel = np.abs(std / bound.std - 1).max(axis=0)
    print("independent / module bound, max relative difference per state:", rel.round(5))
    assert np.all(rel < 0.01)
    assert np.abs(tilt / bound.tilt - 1).max() < 0.01
    mc = P.mekf_monte_carlo(short, P.PcrbSetup(mode="gnss"), runs=64,
                            rng=np.random.default_rng(6))
    assert mc.errors.shape == (64, short.n_samples, 12) and not mc.failed_runs
    assert mc.rest_samples == 0
    print("GNSS aiding, Phase III (6 s), 64 runs:")
    _assert_efficient(mc, std)


def test_rts_covariance_is_the_inverse_of_the_whole_record_s_information():
    """The smoothing bound's recursion (``rts_covariance``) on a random linear-Gaussian model
    (5 states, 30 steps, a measurement of 2 components at every other step) equals the
    inverse of the information matrix of the whole record, built independently: the prior,
    each step's ``[[Phi^T Q^-1 Phi, -Phi^T Q^-1], [-Q^-1 Phi, Q^-1]]`` and each
    measurement's ``H^T R^-1 H``."""
    rng = np.random.default_rng(3)
    n, steps = 5, 30
    P0 = np.diag(rng.uniform(0.5, 2.0, n))
    phis = np.empty((steps, n, n))
    Qs = np.empty((steps, n, n))
    Hs = [rng.normal(size=(2, n)) if k % 2 == 0 else None for k in range(steps)]
    Ri = np.linalg.inv(np.diag([0.3, 0.7]))
    filt, pred = np.empty((steps, n, n)), np.empty((steps, n, n))
    Pk = P0
    for k in range(steps):
        phis[k] = np.eye(n) + 0.1 * rng.normal(size=(n, n)) if k else np.eye(n)
        A = rng.normal(size=(n, n))
        Qs[k] = 0.05 * A @ A.T + 0.01 * np.eye(n)
        Pm = P0 if k == 0 else phis[k] @ Pk @ phis[k].T + Qs[k]
        pred[k] = Pm
        info = np.linalg.inv(Pm) + (Hs[k].T @ Ri @ Hs[k] if Hs[k] is not None else 0.0)
        Pk = np.linalg.inv(info)
        filt[k] = Pk
    smoothed = P.rts_covariance(filt, pred, phis)
    J = np.zeros((steps * n, steps * n))
    J[:n, :n] += np.linalg.inv(P0)
    for k in range(steps):
        sl = slice(k * n, (k + 1) * n)
        if Hs[k] is not None:
            J[sl, sl] += Hs[k].T @ Ri @ Hs[k]
        if k:
            Qi = np.linalg.inv(Qs[k])
            pr = slice((k - 1) * n, k * n)
            J[pr, pr] += phis[k].T @ Qi @ phis[k]
            J[pr, sl] -= phis[k].T @ Qi
            J[sl, pr] -= Qi @ phis[k]
            J[sl, sl] += Qi
    cov = np.linalg.inv(J)
    batch = np.stack([cov[k * n:(k + 1) * n, k * n:(k + 1) * n] for k in range(steps)])
    np.testing.assert_allclose(smoothed, batch, rtol=1e-9, atol=1e-12)
    np.testing.assert_array_equal(smoothed[-1], filt[-1])


def test_the_smoothing_bound_is_below_the_filtering_bound_and_meets_it_at_the_end(phase3):
    """Along Phase III with GNSS: the bound of an estimator using the whole record is at or
    below the causal bound at every sample (their difference positive semi-definite), equal
    at the last sample, and far below it while the filter still converges."""
    causal = P.attitude_pcrb(phase3, P.PcrbSetup(mode="gnss"))
    smooth = P.attitude_pcrb(phase3, P.PcrbSetup(mode="gnss"), smoothed=True)
    assert smooth.smoothed and not causal.smoothed
    gap = np.linalg.eigvalsh(causal.covariance - smooth.covariance)
    assert gap.min() > -1e-12 * np.abs(causal.covariance).max()
    np.testing.assert_allclose(smooth.covariance[-1], causal.covariance[-1], rtol=1e-12)
    half = phase3.n_samples // 2
    assert smooth.tilt[half] < 0.5 * causal.tilt[half]
    with pytest.raises(TypeError, match="smoothed"):
        P.attitude_pcrb(phase3, smoothed="yes")
    with pytest.raises(TypeError, match="argument 'setup' must be a PcrbSetup"):
        P.attitude_pcrb(phase3, {"mode": "gnss"})
    with pytest.raises(ValueError, match="argument 'mode' must be one of"):
        P.PcrbSetup(mode="gps")
    with pytest.raises(ValueError, match="argument 'gnss_std' must be a finite positive"):
        P.PcrbSetup(gnss_std=0.0)


def test_plot_pcrb_writes_a_png(tmp_path, phase3):
    pytest.importorskip("matplotlib")
    bound = P.attitude_pcrb(phase3)
    mc = P.mekf_monte_carlo(phase3, runs=4, rng=np.random.default_rng(1))
    path = P.plot_pcrb(bound, mc, tmp_path / "p.png")
    assert path.exists() and path.stat().st_size > 10_000


# ------------------------------------------------------------------ the command
def _parser():
    from dualarc.design.cli import add_design_parser

    p = argparse.ArgumentParser(prog="dualarc")
    sub = p.add_subparsers(dest="command")
    add_design_parser(sub)
    return p


def test_design_command_writes_its_report(tmp_path, capsys):
    from dualarc.design.cli import cmd_design

    out = tmp_path / "design"
    args = _parser().parse_args(["design", "--runs", "6", "--out", str(out)])
    assert args.n_per_arc == 13 and args.radius_in == 3.0 and args.rate_hz == 100.0
    assert cmd_design(args) == 0
    printed = capsys.readouterr().out
    assert "rank 8 of 12" in printed
    for name in ("design.txt", "design.md", "design.json"):
        assert (out / name).stat().st_size > 1000, name
    md = (out / "design.md").read_text()
    txt = (out / "design.txt").read_text()
    for text in (md, txt):
        assert "Rank 8 of 12" in text and "Unobservable: pdot, qdot, rdot, pq." in text
        assert "12.6" in text and "0.399" in text  # findings.md section 3
        assert "8 -> 12" in text  # the verified full-rank suggestion
        assert "PCRB" in text or "Posterior" in text
    assert md.startswith("# ") and "| quantity |" in md
    data = json.loads((out / "design.json").read_text())
    assert data["observability"]["rank"] == 8
    assert data["observability"]["crb_per_sample"]["pdot"] is None
    assert set(data["pcrb"]["modes"]) == {"reference", "gnss"}
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        return
    for name in ("pcrb_vs_mekf.png", "crb_scaling.png"):
        assert (out / name).stat().st_size > 10_000, name


def test_design_command_options_and_errors(tmp_path, capsys):
    from dualarc.design.cli import cmd_design

    args = _parser().parse_args(["design", "--n-per-arc", "7", "--radius-in", "6",
                                 "--noise-g", "0.001", "--rate-hz", "50", "--runs", "3",
                                 "--duration", "2", "--no-plot", "--out", str(tmp_path)])
    assert cmd_design(args) == 0
    data = json.loads((tmp_path / "design.json").read_text())
    assert data["array"]["sensors"] == 17 and data["rate_hz"] == 50.0
    assert not (tmp_path / "crb_scaling.png").exists()
    bad = _parser().parse_args(["design", "--n-per-arc", "1", "--out", str(tmp_path)])
    assert cmd_design(bad) == 2
    assert "--n-per-arc" in capsys.readouterr().err


def test_design_refuses_extreme_input_naming_the_flag(tmp_path, capsys):
    from dualarc.cli import main

    cases = ((["--noise-g", "1e-12"], "--noise-g"), (["--noise-g", "1e-10"], "--noise-g"),
             (["--rate-hz", "0.5"], "--rate-hz"), (["--duration", "0.001"], "--duration"),
             (["--radius-in", "nan"], "--radius-in"))
    for argv, flag in cases:
        assert main(["design", *argv, "--out", str(tmp_path / "d")]) == 2, argv
        err = capsys.readouterr().err
        assert flag in err and "'q'" not in err and "Traceback" not in err, err
    assert not (tmp_path / "d").exists()


def test_design_reports_a_non_finite_bound_as_a_failure(tmp_path, capsys, monkeypatch):
    from dualarc.design import cli as D

    nan = float("nan")
    fake = {"pcrb": {"modes": {"reference": {"states": {"dalpha_x": {"bound_rms": nan}},
                                             "tilt": {"bound_rms_deg": nan}}}}}
    monkeypatch.setattr(D, "design_report", lambda settings, **kw: fake)
    args = _parser().parse_args(["design", "--out", str(tmp_path / "d"), "--runs", "2"])
    assert D.cmd_design(args) == 1
    err = capsys.readouterr().err
    assert "not finite" in err and "nan" not in err.lower().split("error:")[0]
    assert not (tmp_path / "d").exists()


@pytest.mark.parametrize(("field", "value", "match"), [
    ("n_per_arc", 2, "argument 'n_per_arc' must be an integer >= 3"),
    ("runs", 1.5, "argument 'runs' must be an integer"),
    ("noise", -1.0, "argument 'noise' must be a finite positive"),
])
def test_report_settings_refuse_bad_values(field, value, match):
    from dualarc.design.cli import ReportSettings, design_report

    with pytest.raises((TypeError, ValueError), match=match):
        ReportSettings(**{field: value})
    with pytest.raises(TypeError, match="argument 'settings' must be a ReportSettings"):
        design_report({"runs": 2})
