"""Tests of the MIL-F-8785C turbulence model (dualarc.plant.turbulence).

Layers: table and formula values, transfer-function identities, the rational von Karman fit
against the exact spectrum, and statistics of generated records (Welch PSD, variance,
independence, peaks) against the analytic oracles.  Every random draw is seeded.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy import integrate, signal

from dualarc.plant.turbulence import (
    LEVELS,
    GustRecord,
    TurbulenceConfig,
    analytic_psd,
    exact_spectrum,
    forming_filters,
    generate_gusts,
    scale_lengths,
    smooth_gusts,
    turbulence_intensities,
)
from dualarc.units import FT, KT

# Thesis flight condition: 300 kt, 20,000 ft, 30 ft span, severe, von Karman, L = 2500 ft.
V = 300.0 * KT
H = 20000.0 * FT
B = 30.0 * FT
L_THESIS = 2500.0 * FT
COMPS = ("u", "v", "w", "p", "q", "r")
MODELS = ("dryden", "von_karman")


def _cfg(model: str, **kw) -> TurbulenceConfig:
    return TurbulenceConfig(model=model, level="severe", scale_length=L_THESIS, **kw)


def _gusts(cfg, *, duration, dt, seed, batch=None, airspeed=V, altitude=H, wingspan=B):
    return generate_gusts(
        cfg,
        airspeed=airspeed,
        altitude=altitude,
        wingspan=wingspan,
        duration=duration,
        dt=dt,
        rng=np.random.default_rng(seed),
        batch=batch,
    )


def _series(rec: GustRecord) -> np.ndarray:
    """(B, N, 6) in the order u, v, w, p, q, r."""
    return np.concatenate([rec.velocity, rec.rates], axis=-1)


# --------------------------------------------------------------------------------------------
# Intensities and scale lengths
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("level", "ft_s"), [("light", 3.65), ("moderate", 7.3), ("severe", 21.05)])
def test_intensity_at_20000_ft(level, ft_s):
    sig = turbulence_intensities(H, level)
    assert sig == pytest.approx((ft_s * FT,) * 3, rel=1e-12)
    assert turbulence_intensities(H, LEVELS[level], model="dryden") == pytest.approx(sig)


def test_intensity_log_probability_interpolation():
    # 1e-4 is a table column; 10**-4.5 is halfway between 1e-4 and 1e-5 in log10.
    assert turbulence_intensities(H, 1e-4)[0] == pytest.approx(0.5 * (11.6 + 9.7) * FT)
    halfway = 0.5 * (0.5 * (11.6 + 9.7) + 21.05)
    assert turbulence_intensities(H, 10**-4.5)[0] == pytest.approx(halfway * FT)


def test_intensity_low_altitude_formula_500_ft():
    h_ft = 500.0
    sigma_w = 0.1 * 45.0 * KT  # severe W20 = 45 kt
    sigma_uv = sigma_w / (0.177 + 0.000823 * h_ft) ** 0.4
    got = turbulence_intensities(h_ft * FT, "severe")
    assert got == pytest.approx((sigma_uv, sigma_uv, sigma_w), rel=1e-12)
    assert turbulence_intensities(h_ft * FT, 1e-3)[2] == pytest.approx(0.1 * 30.0 * KT)


def test_intensity_transition_is_continuous():
    at_1000 = turbulence_intensities(1000.0 * FT, "moderate")
    at_2000 = turbulence_intensities(2000.0 * FT, "moderate")
    assert turbulence_intensities(1000.0 * FT * (1 + 1e-9), "moderate") == pytest.approx(at_1000)
    assert turbulence_intensities(2000.0 * FT * (1 - 1e-9), "moderate") == pytest.approx(at_2000)
    mid = turbulence_intensities(1500.0 * FT, "moderate")
    assert mid == pytest.approx(tuple(0.5 * (a + b) for a, b in zip(at_1000, at_2000, strict=True)))


def test_intensity_numeric_probability_below_2000_ft_needs_a_named_level():
    with pytest.raises(ValueError, match="level"):
        turbulence_intensities(500.0 * FT, 1e-4)
    with pytest.raises(ValueError, match="level"):
        turbulence_intensities(1500.0 * FT, 0.05)


def test_scale_lengths():
    assert scale_lengths(H, "dryden") == pytest.approx((1750.0 * FT,) * 3)
    assert scale_lengths(H, "von_karman") == pytest.approx((2500.0 * FT,) * 3)
    h_ft = 500.0
    lu, lv, lw = scale_lengths(h_ft * FT, "dryden")
    assert lw == pytest.approx(h_ft * FT)
    assert lu == pytest.approx(lv)
    assert lu == pytest.approx(h_ft / (0.177 + 0.000823 * h_ft) ** 1.2 * FT)
    # 1000-2000 ft: linear between 1000 ft (L = 1000 ft) and the high-altitude value.
    assert scale_lengths(1500.0 * FT, "von_karman") == pytest.approx((1750.0 * FT,) * 3)


def test_config_overrides_sigma_and_length():
    cfg = TurbulenceConfig(model="dryden", sigma=2.0, scale_length=300.0)
    rec = _gusts(cfg, duration=1.0, dt=0.1, seed=0)
    assert rec.sigma == (2.0, 2.0, 2.0)
    assert rec.scale_length == (300.0, 300.0, 300.0)
    num, den = forming_filters(cfg, V, H, B)["u"]
    assert np.polyval(num, 0.0) / np.polyval(den, 0.0) == pytest.approx(
        2.0 * math.sqrt(2.0 * 300.0 / (math.pi * V))
    )


# --------------------------------------------------------------------------------------------
# Filters and spectra
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("model", MODELS)
def test_filters_strictly_proper_and_rate_signs(model):
    cfg = _cfg(model)
    h = forming_filters(cfg, V, H, B)
    for comp in COMPS:
        num, den = h[comp]
        assert len(np.trim_zeros(num, "f")) < len(np.trim_zeros(den, "f")), comp
    s = 1j * 3.7

    def ev(comp):
        return np.polyval(h[comp][0], s) / np.polyval(h[comp][1], s)

    assert ev("q") == pytest.approx(-(s / V) / (1 + 4 * B / (math.pi * V) * s) * ev("w"))
    assert ev("r") == pytest.approx(+(s / V) / (1 + 3 * B / (math.pi * V) * s) * ev("v"))


@pytest.mark.parametrize("model", MODELS)
def test_analytic_psd_integrates_to_variance(model):
    cfg = _cfg(model)
    for comp in ("u", "v", "w"):
        var = integrate.quad(
            lambda w, c=comp: analytic_psd(c, np.array([w]), cfg, V, H, B)[0],
            0.0,
            np.inf,
            limit=400,
        )[0]
        ratio = var / (21.05 * FT) ** 2
        if model == "dryden":
            assert ratio == pytest.approx(1.0, rel=1e-6), comp
        else:
            assert 0.95 <= ratio <= 0.98, (comp, ratio)


def test_dryden_exact_spectrum_is_the_filter():
    cfg = _cfg("dryden")
    w = np.logspace(-3, 3, 200)
    for comp in COMPS:
        np.testing.assert_allclose(
            analytic_psd(comp, w, cfg, V, H, B), exact_spectrum(comp, w, cfg, V, H, B), rtol=1e-10
        )


def test_von_karman_rational_fit_against_exact_spectrum():
    cfg = _cfg("von_karman")
    x = np.logspace(-2, 1, 3001)  # omega L / V
    w = x * V / L_THESIS
    for comp in ("u", "v", "w"):
        ratio = analytic_psd(comp, w, cfg, V, H, B) / exact_spectrum(comp, w, cfg, V, H, B)
        # turbulence.md quotes 0.955-1.028 (rounded to three places).
        assert ratio.min() >= 0.955 - 5e-4, (comp, ratio.min())
        assert ratio.max() <= 1.028 + 5e-4, (comp, ratio.max())


# --------------------------------------------------------------------------------------------
# Generated records: PSD
# --------------------------------------------------------------------------------------------

# Two records per model: a coarse one for the velocity knee (V / L = 0.2 rad/s) and a fine one
# for the angular-rate band (pi V / (4 b) = 13 rad/s).  Bands stay below 0.2 of Nyquist, where
# aliasing of the sampled continuous process is about 2 %, and start at >= 10 Welch bins.
PSD_CASES = {
    # name: (dt s, samples per run, runs, nperseg, band rad/s, components)
    "slow": (0.2, 1 << 16, 16, 2048, (0.15, 3.0), ("u", "v", "w")),
    "fast": (0.01, 1 << 15, 16, 2048, (3.0, 60.0), COMPS),
}


@pytest.fixture(scope="module", params=[(m, c) for m in MODELS for c in PSD_CASES], ids=str)
def psd_case(request):
    model, case = request.param
    dt, n, runs, nperseg, band, comps = PSD_CASES[case]
    cfg = _cfg(model)
    rec = _gusts(cfg, duration=(n - 1) * dt, dt=dt, seed=1234, batch=runs)
    assert rec.velocity.shape == (runs, n, 3)
    return cfg, rec, dt, nperseg, band, comps


def test_welch_psd_matches_analytic(psd_case):
    cfg, rec, dt, nperseg, band, comps = psd_case
    data = _series(rec)
    f, pxx = signal.welch(data, fs=1.0 / dt, nperseg=nperseg, axis=1)
    omega = 2.0 * np.pi * f
    measured = pxx.mean(axis=0) / (2.0 * np.pi)  # per rad/s, one-sided
    in_band = (omega >= band[0]) & (omega <= band[1])
    assert in_band.sum() > 50
    edges = np.geomspace(band[0], band[1], 7)
    for comp in comps:
        i = COMPS.index(comp)
        model_psd = analytic_psd(comp, omega, cfg, V, H, B)
        ratios = []
        for lo, hi in itertools.pairwise(edges):
            sel = (omega >= lo) & (omega < hi)
            ratios.append(measured[sel, i].mean() / model_psd[sel].mean())
        ratios = np.array(ratios)
        assert np.all(np.abs(ratios - 1.0) < 0.2), (cfg.model, comp, ratios)
        # and bin by bin, looser (each bin averages ~500-1000 Welch segments)
        err = np.abs(measured[in_band, i] / model_psd[in_band] - 1.0)
        assert np.median(err) < 0.1, (cfg.model, comp, np.median(err))
        assert err.max() < 0.3, (cfg.model, comp, err.max())


# --------------------------------------------------------------------------------------------
# Generated records: variance, independence, sign of the rates
# --------------------------------------------------------------------------------------------


@pytest.fixture(scope="module", params=MODELS)
def ensemble(request):
    cfg = _cfg(request.param)
    return cfg, _gusts(cfg, duration=50.0, dt=0.1, seed=7, batch=2000)


def test_variance_against_sigma(ensemble):
    cfg, rec = ensemble
    sigma2 = np.array(rec.sigma) ** 2
    ratio = np.mean(rec.velocity**2, axis=(0, 1)) / sigma2  # zero mean is known
    if cfg.model == "dryden":
        np.testing.assert_allclose(ratio, 1.0, atol=0.05)
    else:
        assert np.all((ratio >= 0.93) & (ratio <= 1.00)), ratio
    # stationary from t = 0: the first sample alone has the right spread too
    first = np.mean(rec.velocity[:, 0, :] ** 2, axis=0) / sigma2
    np.testing.assert_allclose(first, ratio, atol=0.12)


@pytest.mark.parametrize(("dt", "duration"), [(1e-4, 0.02), (5.0, 100.0)])
def test_variance_exact_for_extreme_steps(dt, duration):
    # Very fine steps (near-singular Qd) and steps far beyond the 0.06 s rate lags (where Van
    # Loan's expm(-A dt) would overflow) both keep every component at its analytic variance.
    cfg = _cfg("von_karman")
    rec = _gusts(cfg, duration=duration, dt=dt, seed=11, batch=4000)
    got = np.mean(_series(rec) ** 2, axis=(0, 1))
    for i, comp in enumerate(COMPS):
        want = integrate.quad(
            lambda w, c=comp: analytic_psd(c, np.array([w]), cfg, V, H, B)[0],
            0.0,
            np.inf,
            limit=400,
        )[0]
        assert got[i] == pytest.approx(want, rel=0.1), comp


def test_components_uncorrelated(ensemble):
    _, rec = ensemble
    data = _series(rec).reshape(-1, 6)
    corr = np.corrcoef(data, rowvar=False)
    dependent = {(1, 5), (2, 4)}  # r is built on v, q on w
    for i, j in itertools.combinations(range(6), 2):
        if (i, j) not in dependent:
            assert abs(corr[i, j]) < 0.05, (COMPS[i], COMPS[j], corr[i, j])


def test_rate_signs_follow_the_frozen_field():
    # q_g = -(1/V) dw_g/dt through the lag 1/(1 + 4b/(pi V) s); r_g = +(1/V) dv_g/dt through
    # 1/(1 + 3b/(pi V) s).  Finite differences and a bilinear lag approximate both.
    dt = 0.01
    rec = _gusts(_cfg("von_karman"), duration=200.0, dt=dt, seed=3, batch=4)
    for rate, vel, t_lag, sign in (
        (1, 2, 4 * B / (math.pi * V), -1.0),
        (2, 1, 3 * B / (math.pi * V), 1.0),
    ):
        approx = sign * np.diff(rec.velocity[..., vel], axis=1) / (dt * V)
        bz, az = signal.bilinear([1.0], [t_lag, 1.0], fs=1.0 / dt)
        approx = signal.lfilter(bz, az, approx, axis=1)[:, 100:]
        got = rec.rates[:, 101:, rate]
        assert np.corrcoef(got.ravel(), approx.ravel())[0, 1] > 0.9, COMPS[3 + rate]


# --------------------------------------------------------------------------------------------
# Generated records: reproducibility and shapes
# --------------------------------------------------------------------------------------------


def test_same_seed_same_record_different_seed_differs():
    cfg = _cfg("von_karman")
    a = _gusts(cfg, duration=5.0, dt=0.01, seed=42, batch=3)
    b = _gusts(cfg, duration=5.0, dt=0.01, seed=42, batch=3)
    c = _gusts(cfg, duration=5.0, dt=0.01, seed=43, batch=3)
    np.testing.assert_array_equal(a.velocity, b.velocity)
    np.testing.assert_array_equal(a.rates, b.rates)
    assert not np.allclose(a.velocity, c.velocity)
    assert not np.allclose(a.velocity[0], a.velocity[1])  # batch members differ


def test_shapes_time_grid_and_include_rates():
    cfg = _cfg("dryden")
    rec = _gusts(cfg, duration=10.0, dt=0.01, seed=5)
    assert rec.time.shape == (1001,)
    assert rec.time[0] == 0.0
    assert rec.time[-1] == pytest.approx(10.0)
    assert rec.velocity.shape == rec.rates.shape == (1, 1001, 3)
    assert np.all(rec.rates.std(axis=1) > 0.0)
    no_rates = _gusts(_cfg("dryden", include_rates=False), duration=10.0, dt=0.01, seed=5)
    assert not no_rates.rates.any()
    np.testing.assert_array_equal(no_rates.velocity, rec.velocity)


# --------------------------------------------------------------------------------------------
# Thesis condition
# --------------------------------------------------------------------------------------------


def test_thesis_condition_peak_gusts():
    cfg = TurbulenceConfig(model="von_karman", level="severe", scale_length=L_THESIS)
    peaks = []
    for seed in range(200):
        rec = _gusts(cfg, duration=10.0, dt=0.01, seed=seed)
        peaks.append(np.abs(rec.velocity[0, :, 0]).max() / rec.sigma[0])
    peaks = np.array(peaks)
    median, p90 = np.median(peaks), np.percentile(peaks, 90)
    sigma_ft = turbulence_intensities(H, "severe")[0] / FT
    print(
        f"\nthesis condition: sigma = {sigma_ft:.2f} ft/s; max|u_g| over 10 s: "
        f"median {median:.2f} sigma ({median * sigma_ft:.1f} ft/s), "
        f"90th percentile {p90:.2f} sigma ({p90 * sigma_ft:.1f} ft/s)"
    )
    assert 1.5 <= median <= 3.0


# --------------------------------------------------------------------------------------------
# Bad input
# --------------------------------------------------------------------------------------------


def test_config_rejects_bad_values():
    with pytest.raises(ValueError, match="model"):
        TurbulenceConfig(model="karman")
    with pytest.raises(ValueError, match="level"):
        TurbulenceConfig(level="extreme")
    with pytest.raises(ValueError, match="level"):
        TurbulenceConfig(level=0.5)
    with pytest.raises(ValueError, match="sigma"):
        TurbulenceConfig(sigma=-1.0)
    with pytest.raises(ValueError, match="scale_length"):
        TurbulenceConfig(scale_length=0.0)
    with pytest.raises(ValueError, match="level"):
        TurbulenceConfig(level=None)
    with pytest.raises(TypeError, match="include_rates"):
        TurbulenceConfig(include_rates="yes")
    assert TurbulenceConfig(model="Dryden", level="SEVERE").model == "dryden"


@pytest.mark.parametrize(
    ("kwargs", "exc", "name"),
    [
        ({"duration": -1.0}, ValueError, "duration"),
        ({"dt": 0.0}, ValueError, "dt"),
        ({"dt": -0.01}, ValueError, "dt"),
        ({"rng": 42}, TypeError, "rng"),
        ({"rng": np.random.RandomState(0)}, TypeError, "rng"),
        ({"airspeed": float("nan")}, ValueError, "airspeed"),
        ({"altitude": -5.0}, ValueError, "altitude"),
        ({"wingspan": 0.0}, ValueError, "wingspan"),
        ({"batch": 0}, ValueError, "batch"),
        ({"config": "von_karman"}, TypeError, "config"),
    ],
)
def test_generate_rejects_bad_input(kwargs, exc, name):
    args = {
        "config": _cfg("von_karman"),
        "airspeed": V,
        "altitude": H,
        "wingspan": B,
        "duration": 1.0,
        "dt": 0.01,
        "rng": np.random.default_rng(0),
    }
    args.update(kwargs)
    config = args.pop("config")
    with pytest.raises(exc, match=name):
        generate_gusts(config, **args)


def test_functions_reject_bad_input():
    with pytest.raises(ValueError, match="model"):
        scale_lengths(H, "karman")
    with pytest.raises(ValueError, match="level"):
        turbulence_intensities(H, "extreme")
    with pytest.raises(ValueError, match="altitude"):
        turbulence_intensities(float("nan"), "light")
    with pytest.raises(ValueError, match="component"):
        analytic_psd("x", np.ones(3), _cfg("dryden"), V, H, B)
    with pytest.raises(ValueError, match="omega"):
        exact_spectrum("u", np.array([np.nan]), _cfg("dryden"), V, H, B)


def test_run_b_does_not_depend_on_the_batch_size():
    """Each run draws from its own child generator: Monte Carlo chunking cannot change it."""
    kw = {"airspeed": 150.0, "altitude": 6000.0, "wingspan": 9.0, "duration": 2.0, "dt": 0.01}
    cfg = TurbulenceConfig(model="von_karman", level="severe")
    one = generate_gusts(cfg, rng=np.random.default_rng(3), batch=1, **kw)
    four = generate_gusts(cfg, rng=np.random.default_rng(3), batch=4, **kw)
    # equal up to the rounding of batched matrix products (BLAS kernels vary with the shape)
    np.testing.assert_allclose(one.velocity[0], four.velocity[0], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(one.rates[0], four.rates[0], rtol=1e-12, atol=1e-14)
    assert np.abs(four.velocity[1] - four.velocity[0]).max() > 0.1


# --------------------------------------------------------------------------- smoothing option
def _jump_rms(smoothing_time: float, rng_seed: int = 4):
    from dualarc.plant.scenarios import THESIS_SCALE_LENGTH, get_scenario, run_scenario
    from dualarc.plant.simulate import specific_force_jumps

    cfg = TurbulenceConfig(model="von_karman", level="severe", scale_length=THESIS_SCALE_LENGTH,
                           smoothing_time=smoothing_time)
    sc = get_scenario("phase3").with_options(duration=3.0)
    tr = run_scenario(sc, turbulence=cfg, rng=np.random.default_rng(rng_seed), batch=4)
    jumps = np.linalg.norm(specific_force_jumps(tr), axis=-1)[:, 1:-1]
    return tr, float(np.sqrt(np.mean(jumps**2))), float(jumps.max())


def test_gust_smoothing_shrinks_the_specific_force_jump_at_each_sample():
    """The gust slope changes at every sample and enters alpha_dot: the specific force jumps
    (rms 0.30 m/s^2, up to 1.2 m/s^2, severe, dt = 0.01 s; docs/plant.md).  A 0.05 s
    first-order low-pass (smoothing_time) makes the slope continuous in time: the jump falls
    by about T/dt (measured 11 times on 20 runs of Phase III); asserted here: at least 5 times
    smaller, rms and maximum."""
    raw = _jump_rms(0.0)
    smooth = _jump_rms(0.05)
    print(f"specific-force jump at the samples: rms {raw[1]:.4f} -> {smooth[1]:.4f}, max "
          f"{raw[2]:.3f} -> {smooth[2]:.3f} m/s^2")
    assert raw[1] > 0.1
    assert smooth[1] < raw[1] / 5 and smooth[2] < raw[2] / 5
    from dualarc.plant.scenarios import get_scenario, run_scenario
    from dualarc.plant.simulate import specific_force_jumps

    calm = run_scenario(get_scenario("phase3").with_options(duration=1.0))
    assert not np.any(specific_force_jumps(calm))  # calm air: no gust slope, no jump
    with pytest.raises(TypeError, match="Trajectory"):
        specific_force_jumps(calm.specific_force)


def test_gust_smoothing_attenuates_the_intensity_as_its_transfer_function_says():
    """The low-pass keeps sqrt(int Phi / (1 + (omega T)^2) / int Phi) of each gust's standard
    deviation (0.992 for u, 0.988 for v and w at T = 0.05 s, thesis condition): measured on
    16 records of 60 s within 0.005."""
    from dualarc.plant.scenarios import THESIS_SCALE_LENGTH, get_scenario

    cond = get_scenario("phase3").condition
    cfg = TurbulenceConfig(model="von_karman", level="severe", scale_length=THESIS_SCALE_LENGTH)
    T, span = 0.05, 9.144
    rec = generate_gusts(cfg, airspeed=cond.airspeed, altitude=cond.altitude, wingspan=span,
                         duration=60.0, dt=0.01, rng=np.random.default_rng(1), batch=16)
    measured = smooth_gusts(rec.velocity, 0.01, T).std(axis=(0, 1)) / rec.velocity.std(
        axis=(0, 1))
    for j, c in enumerate("uvw"):
        def psd(w, c=c):
            return analytic_psd(c, np.array([w]), cfg, cond.airspeed, cond.altitude, span)[0]
        total = integrate.quad(psd, 0, np.inf, limit=400)[0]
        kept = integrate.quad(lambda w, psd=psd: psd(w) / (1 + (w * T) ** 2), 0, np.inf,
                              limit=400)[0]
        expected = math.sqrt(kept / total)
        print(f"{c}: std ratio measured {measured[j]:.4f}, expected {expected:.4f}")
        assert abs(measured[j] - expected) < 0.005, c


def test_gust_smoothing_is_off_by_default_and_leaves_the_draws_alone():
    kw = {"airspeed": 150.0, "altitude": 6000.0, "wingspan": 9.0, "duration": 2.0, "dt": 0.01,
          "batch": 3}
    base = generate_gusts(TurbulenceConfig(), rng=np.random.default_rng(8), **kw)
    assert TurbulenceConfig().smoothing_time == 0.0
    zero = generate_gusts(TurbulenceConfig(smoothing_time=0.0), rng=np.random.default_rng(8),
                          **kw)
    np.testing.assert_array_equal(base.velocity, zero.velocity)
    np.testing.assert_array_equal(base.rates, zero.rates)
    on = generate_gusts(TurbulenceConfig(smoothing_time=0.03), rng=np.random.default_rng(8),
                        **kw)
    both = np.concatenate([base.velocity, base.rates], axis=-1)
    np.testing.assert_array_equal(np.concatenate([on.velocity, on.rates], axis=-1),
                                  smooth_gusts(both, 0.01, 0.03))
    with pytest.raises(ValueError, match="smoothing_time"):
        TurbulenceConfig(smoothing_time=-0.1)


def test_smooth_gusts_is_exact_for_the_piecewise_linear_gust():
    """y' = (g - y)/T with g = c t from y(0) = 0: y = c (t - T + T exp(-t/T)), exactly at the
    samples whatever dt."""
    t = np.arange(50) * 0.02
    g = (1.7 * t)[None, :, None]
    y = smooth_gusts(g, 0.02, 0.1)
    np.testing.assert_allclose(y[0, :, 0], 1.7 * (t - 0.1 + 0.1 * np.exp(-t / 0.1)),
                               rtol=0, atol=1e-13)
    np.testing.assert_array_equal(smooth_gusts(g, 0.02, 0.0), g)
