"""Consistency of the filter's covariance (issue 20): the time-averaged NEES of tilt (2 dof),
heading (1) and gyro bias (3) over Monte Carlo runs whose initial attitude and bias errors are
drawn from the filter's own prior, inside the 99 % band of the run average,
``chi2(dof R) / R`` (:mod:`dualarc.estimators.consistency`).  The bands are never widened; a
case that is not consistent is asserted outside its band, with the reason."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from dualarc.estimators import consistency as C

RUNS = 12
SEEDS = (1, 2)
TEN_SEEDS = tuple(range(1, 11))


def test_band_is_the_chi_square_interval_of_the_run_average():
    lo, hi = C.band(2, 25)
    assert (lo, hi) == pytest.approx((1.12, 3.18), abs=0.01)
    assert C.band(3, 25) == pytest.approx((1.89, 4.41), abs=0.01)
    assert C.band(1, 1, 0.99)[1] == pytest.approx(7.88, abs=0.01)


def test_nees_of_the_truth_is_zero_and_draws_follow_the_prior():
    """The prior draw has the prior's spread (tilt and bias NEES of the draw itself ~ dof)."""
    rng = np.random.default_rng(0)
    q0 = np.tile([1.0, 0.0, 0.0, 0.0], (4000, 1))
    cfg = C.FilterConfig()
    q, b = C.draw_initial(q0, np.zeros((4000, 3)), cfg, rng)
    e = 2.0 * q[:, 1:] / q[:, :1]
    sig = np.asarray(cfg.attitude_sigma)
    assert np.mean(np.sum((e[:, :2] / sig[:2]) ** 2, axis=1)) == pytest.approx(2.0, rel=0.05)
    assert np.mean(np.sum((b / cfg.bias_sigma) ** 2, axis=1)) == pytest.approx(3.0, rel=0.05)


#: The flights of the matrix's cases: scenario and turbulence.
FLIGHTS = {"level-calm": (None, None), "level-light": (None, "light"),
           "phase3-severe": ("phase3", "severe"), "turn60-calm": ("turn60", None),
           "turn60-light": ("turn60", "light"), "phase2-calm": ("phase2", None),
           "phase1-severe": ("phase1", "severe")}


@functools.cache
def _flight(name: str, seed: int, seconds: float) -> tuple:
    """The simulated flights of a case, ``(log, q_true, bias_true)`` (cached: every aiding
    and the smoother fly the same ones), drawn as :func:`~.consistency.monte_carlo` draws
    them: the plant and the sensors from the first two children of ``default_rng(seed)``,
    so a case given them is bit for bit the case it would have flown itself."""
    from dualarc.plant.scenarios import run_scenario
    from dualarc.sensors.simulate import measure

    scenario, turbulence = FLIGHTS[name]
    r_plant, r_sens, _ = np.random.default_rng(seed).spawn(3)
    traj = run_scenario(C.level_scenario(seconds) if scenario is None else scenario,
                        turbulence=turbulence, rng=r_plant, batch=RUNS)
    log = measure(traj, "thesis", r_sens)
    return (log, np.asarray(log.truth["quaternion"], dtype=float),
            np.asarray(log.truth["gyro_bias"], dtype=float))


@functools.cache
def _case(name: str, models: str, seed: int, seconds: float = 30.0,
          smoothed: bool = False) -> C.NeesResult:
    """One Monte Carlo case (cached: several tests read the same case); ``smoothed``: the
    same flights and initial draws, estimated by the smoother."""
    rng = np.random.default_rng(seed)
    kw = dict(runs=RUNS, models=models, smoothed=smoothed)
    if name == "handheld":
        r_log, r_est = rng.spawn(2)
        return C.monte_carlo(rng=r_est, log=C.handheld_log(RUNS, r_log), **kw)
    # the initial draws come from the third child of default_rng(seed), as when flown
    return C.monte_carlo(rng=rng, log=_flight(name, seed, seconds), **kw)


@pytest.mark.parametrize("seed", TEN_SEEDS)
@pytest.mark.parametrize("name, models, what", [
    # measured over seeds 1-10 (docs/estimators.md); the entries left out are named with how
    # many of the 10 seeds are inside
    ("level-calm", "none", ("heading", "bias")),  # tilt: 6/10 inside, 4 below
    ("level-calm", "air-data", ("heading", "bias")),  # tilt conservative: 9/10 below
    ("level-calm", "gnss", ("tilt", "heading", "bias")),
    ("level-light", "none", ("tilt", "heading", "bias")),
    ("level-light", "air-data", ("tilt", "heading", "bias")),
    ("level-light", "gnss", ("tilt", "heading", "bias")),
    ("turn60-calm", "none", ("tilt", "heading", "bias")),
    ("turn60-calm", "air-data", ("heading", "bias")),  # tilt conservative: 9/10 below
    ("turn60-calm", "gnss", ("tilt", "heading", "bias")),
    ("phase3-severe", "none", ("tilt", "heading", "bias")),
    ("phase3-severe", "air-data", ("tilt", "heading", "bias")),
    ("phase3-severe", "gnss", ("tilt", "heading", "bias")),
    ("handheld", "none", ("heading",)),  # tilt and bias 0/10: conservative, below
])
def test_time_averaged_nees_inside_the_99_percent_band_on_ten_seeds(name, models, what,
                                                                    seed):
    """Each case's time-averaged NEES inside ``chi2(dof R)/R`` (99 %), R = 12 runs, on each of
    ten seeds."""
    res = _case(name, models, seed)
    s = res.summary()
    for w in what:
        assert s[w]["inside"], (name, models, seed, w, s[w])


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("name, models, what", [
    # the true acceleration (TRUTH-FED, the bound of perfect acceleration knowledge): tilt
    # and bias consistent (heading is not: 12.6-18.1 against 1 on seeds 1-3, outside
    # 0.26-2.36; docs/estimators.md, claimed there)
    ("phase3-severe", "reference", ("tilt", "bias")),
])
def test_time_averaged_nees_inside_the_99_percent_band(name, models, what, seed):
    """The reference case's time-averaged NEES inside ``chi2(dof R)/R`` (99 %), R = 12 runs,
    on seeds 1 and 2."""
    res = _case(name, models, seed)
    s = res.summary()
    for w in what:
        assert s[w]["inside"], (name, models, seed, w, s[w])


@pytest.mark.parametrize("seed", TEN_SEEDS)
def test_conservative_cases_are_below_their_band(seed):
    """Where the covariance errs, it errs on the safe side here: the time-averaged NEES never
    above its band, below it on most seeds (measured, 12 runs, seeds 1-10).  Calm level
    flight with air data, tilt 0.38-1.05 (band 0.82-3.80; below on 9 of the 10 seeds), and
    the calm 60-deg turn with air data, tilt 0.37-1.00 (below on 9): ``AirData`` counts the
    air data's own white noise as turbulence (``AirData.turbulence_weight``; without it calm
    level flight is over-confident in bias on 3 of 10 seeds), pessimistic in calm air.  Calm
    level flight without aiding, tilt 0.57-1.31 (below on 4): at rest the zero-rate update
    holds the attitude (its noise's covariance with the attitude error carried,
    ``models.zero_rate.update_zero_rate``), so the tilt error shrinks further than the
    gravity variance's bound on the gyro's angle random walk over the low-pass window admits
    (:func:`~dualarc.estimators.models.gravity.gravity_variance`, an upper bound of its
    effect).  The handheld tumble, tilt 0.18-0.38 and bias 0.41-0.98 (band 1.49-5.13; both below
    on all 10), the same bound."""
    _, hi_t = C.band(2, RUNS)
    _, hi_b = C.band(3, RUNS)
    assert _case("level-calm", "air-data", seed).time_average("tilt") < hi_t
    assert _case("turn60-calm", "air-data", seed).time_average("tilt") < hi_t
    assert _case("level-calm", "none", seed).time_average("tilt") < hi_t
    assert _case("handheld", "none", seed).time_average("tilt") < hi_t
    assert _case("handheld", "none", seed).time_average("bias") < hi_b


def test_calm_level_flight_is_conservative_in_tilt():
    """Calm level flight, without aiding and with air data: the tilt NEES averaged over the
    ten seeds below half its expectation of 2 (measured 0.87, below the band on 4 seeds,
    and 0.66, below on 9; the reasons: the conservative cases' test above)."""
    for models in ("none", "air-data"):
        mean = np.mean([_case("level-calm", models, s).time_average("tilt")
                        for s in TEN_SEEDS])
        assert mean < 1.0, models


@functools.cache
def _gravity_without_rest(sensor_noise: bool, sensors: str = "thesis", seed: int = 1,
                          seconds: float = 60.0) -> C.NeesResult:
    from dualarc.estimators.models import CoordinatedTurn, Gravity

    return C.monte_carlo(C.level_scenario(seconds), rng=np.random.default_rng(seed),
                         runs=RUNS, sensors=sensors,
                         models=lambda log: (Gravity(sensor_noise=sensor_noise),
                                             CoordinatedTurn()))


def test_gravity_alone_in_calm_level_flight_is_consistent():
    """Calm level flight, 60 s, seed 1, no rest detection (``Gravity`` and the turn model
    only).  With the gravity variance fixed at ``residual_std`` (the default before issue 20,
    ``Gravity(sensor_noise=False)``) the tilt NEES is above its band (measured 6.1; 14.2
    with the constant-input shift below): the quasi-inertial frame is integrated with the
    noisy gyro, so the low-passed gravity carries the angle random walk of the last ~3 s,
    which that variance does not hold.  The default variance
    (``sensor_noise=True``) holds it, and tilt and bias are inside their bands (measured 1.83
    and 3.08; 4.5 and 7.9 while the low-pass was shifted for a bias correction as by a
    constant input, ``models.gravity.shift_lowpass_for_bias_change``)."""
    lo_t, hi_t = C.band(2, RUNS)
    lo_b, hi_b = C.band(3, RUNS)
    fixed = _gravity_without_rest(False).time_average("tilt")
    default = _gravity_without_rest(True)
    assert fixed > hi_t
    assert lo_t < default.time_average("tilt") < hi_t
    assert lo_b < default.time_average("bias") < hi_b


@pytest.mark.parametrize("seed", SEEDS)
def test_a_low_noise_sensor_learning_its_bias_keeps_an_honest_covariance(seed):
    """The same flight, 60 s, sensed by the thesis's alternative sensor (Table 4.26: gyro
    0.03 deg/s, accelerometer 2e-4 g per sample): the filter learns its initial bias error
    (drawn from its prior, 0.5 deg/s per axis) from gravity alone.  While the bias estimate
    moves, the low-pass holds samples rotated with the older estimates; shifted as by a
    constant input, its correction decayed at the wrong rate and the tilt stayed up to 0.7
    deg off where the filter said 0.07 (tilt NEES 47.8 and bias 118.7 on seed 1, 47.6 and
    98.1 on seed 2).  Shifted exactly (the low-pass states of the frame's lag,
    ``models.gravity.shift_lowpass_for_bias_change``), both are inside their bands
    (measured 1.08 and 3.22, 1.12 and 3.24; seeds 3-7: tilt 0.94-1.25, bias 1.60-3.59)."""
    lo_t, hi_t = C.band(2, RUNS)
    lo_b, hi_b = C.band(3, RUNS)
    res = _gravity_without_rest(True, "table-4.26", seed, 60.0)
    assert lo_t < res.time_average("tilt") < hi_t
    assert lo_b < res.time_average("bias") < hi_b


@functools.cache
def _turn30(seed: int, onset_window: float) -> C.NeesResult:
    from dataclasses import replace

    from dualarc.estimators.models import ZeroRate

    def models(log):
        return tuple(replace(m, onset_window=onset_window) if isinstance(m, ZeroRate) else m
                     for m in C.MODEL_SETS["none"](log))

    return C.monte_carlo("turn30", rng=np.random.default_rng(seed), runs=RUNS, models=models)


@pytest.mark.parametrize("seed", SEEDS)
def test_a_motion_starting_at_rest_is_not_held_by_the_zero_rate_update(seed):
    """The calm 30-deg turn without aiding (20 s of level flight at rest, then the roll-in):
    the rest detector's low-passes still report rest for a moment into the roll-in, while
    the rate ramps up with each zero-rate innovation inside its gate, and the update held
    the attitude against the real rotation (tilt NEES 3.48 and 3.55 on seeds 1 and 2 with
    the onset test off, ``ZeroRate(onset_window=0)``: inside the band's top, 3.80, but
    1.75 times the expectation of 2; on one of the held-out seeds 11-15, 3.81, above it).
    The persistence of the innovations over 0.1 s withholds it (``models.zero_rate.onset``):
    1.83 and 1.92, inside the band (windows of 0.05-0.2 s give 1.88-2.03)."""
    lo, _ = C.band(2, RUNS)
    off = _turn30(seed, 0.0).time_average("tilt")
    on = _turn30(seed, 0.1).time_average("tilt")
    assert off > 3.0
    assert lo < on < 2.5


def test_rest_is_not_detected_in_light_turbulence():
    """Light turbulence, level flight: the rest detector's rate thresholds admit the true
    rates (0.34 deg/s median), and before the steady-specific-force test it fired in flight,
    putting them into the bias (bias NEES 24.3 / 20.8 on seeds 1 / 2, 6.1 / 5.1 once the
    zero-rate variance held the admitted rate, inside its band on 6 of 10 seeds).  The
    accelerometer of an aircraft in turbulence is not steady, so no sample of these flights
    is taken for rest, and the bias NEES is inside its band on all ten seeds (asserted
    above)."""
    for seed in (1, 2):
        res = _case("level-light", "none", seed)
        assert res.info["rest_fraction"] == 0.0


def test_gnss_aided_bias_converges_on_a_level_then_manoeuvre_flight():
    """20 s of straight and level flight, then Phase III's pull and roll, thesis sensors, the
    one filter with GNSS velocity (``models_for(log, "gnss")``), started from the true
    attitude: the final x and y gyro-bias errors are inside 3 sigma of the filter's own
    covariance, and 3 sigma itself is below 0.05 deg/s (a quarter of the 0.2 deg/s bias).
    Measured (seed 77, 4 runs): errors up to 0.0086 deg/s, 3 sigma 0.018 deg/s."""
    from dualarc.estimators import filter as F
    from dualarc.plant.scenarios import Scenario, get_scenario, run_scenario
    from dualarc.plant.simulate import Inputs
    from dualarc.sensors.simulate import measure
    from dualarc.units import DEG

    q = get_scenario("phase3").inputs
    inputs = Inputs(pitch_rate=lambda t: q.pitch_rate(t - 20.0) * (t > 20.0),
                    roll_rate=lambda t: q.roll_rate(t - 20.0) * (t > 20.0), loops=q.loops)
    sc = Scenario("level-then-phase3", "20 s level, then Phase III", inputs, duration=30.0,
                  law=get_scenario("phase3").law)
    traj = run_scenario(sc, batch=4)
    log = measure(traj, "thesis", np.random.default_rng(77))
    est = F.estimate(log, *F.models_for(log, "gnss"), initial=traj.quaternion[:, 0])
    err = log.truth["gyro_bias"][:, -1] - est.bias[:, -1]
    sig = est.std[:, -1, 3:6]
    assert np.all(np.abs(err[:, :2]) <= 3 * sig[:, :2])
    assert np.all(3 * sig[:, :2] < 0.05 * DEG)



@pytest.mark.slow
@pytest.mark.parametrize("seed", (1, 2, 3))
def test_smoothed_air_data_turn_from_the_forward_final_bias(seed):
    """The calm 60-deg turn with air data, smoothed: the backward pass starts after the
    roll-out and, started from a zero bias, learnt the bias on entering the turn through a
    transient its covariance did not follow (bias NEES 8.54-20.02 over seeds 1-10, none inside
    the band).  Started from the forward estimate's final bias (an artificial prior the
    fusion divides out), its bias NEES is inside the 99 % band (10 of 10 seeds in
    docs/estimators.md, three here) and its tilt NEES below the band's top (conservative, as
    the forward filter's: 0 of 10 inside, all below)."""
    s = _case("turn60-calm", "air-data", seed, smoothed=True).summary()
    assert s["bias"]["inside"], s["bias"]
    assert s["tilt"]["nees"] < s["tilt"]["band"][1], s["tilt"]


@pytest.mark.parametrize("seed", TEN_SEEDS)
def test_a_short_manoeuvre_smoothed_without_aiding_is_not_over_confident(seed):
    """Phase II (10 s, calm) without aiding, smoothed: the backward pass starts at the forward
    pass's final attitude and so inherits its error, which 10 s of a manoeuvre leave it no
    time to forget.  With the forward's final tilt covariance added to the start once (the
    start counted twice in the fusion) the smoothed tilt NEES was 1.63-4.24 over seeds 1-10,
    above the 99 % band on seed 1; with it added ``BACKWARD_TILT_DILUTION`` (100) times
    (an uninformative start) 1.23-3.12, inside on all ten, as the forward filter's."""
    s = _case("phase2-calm", "none", seed, smoothed=True).summary()
    assert s["tilt"]["inside"], s["tilt"]
    f = _case("phase2-calm", "none", seed).summary()
    assert f["tilt"]["inside"], f["tilt"]


@pytest.mark.slow
def test_smoothed_gnss_bias_in_light_turbulence_is_above_its_band_on_one_seed_at_most():
    """The smoothed bias of level flight in light turbulence with GNSS, left out of the
    ten-seed test above: with the INS's heading fused it is above the 99 % band on seed 2
    (5.26 against 5.13; 5.00 with the heading never fused, the forward filter's 4.41), inside
    on the other nine; more than one seed above would be a new over-confidence."""
    above = [seed for seed in TEN_SEEDS
             if _case("level-light", "gnss", seed, smoothed=True).summary()["bias"]["nees"]
             > C.band(3, RUNS)[1]]
    assert len(above) <= 1, above
    below = [seed for seed in TEN_SEEDS
             if _case("level-light", "gnss", seed, smoothed=True).summary()["bias"]["nees"]
             < C.band(3, RUNS)[0]]
    assert not below, below


@pytest.mark.parametrize("seed", (14, 15))
def test_a_short_gnss_manoeuvre_smoothed_with_its_heading_is_not_over_confident(seed):
    """Phase I (10 s) in severe turbulence with GNSS, smoothed, on the two held-out seeds
    where it failed: the forward INS is still finding its heading from the 10-deg prior (12
    deg off at 3.7 s on one run), and its tilt-velocity-bias covariance holds the heading's
    share.  Fused without the heading the smoothed tilt NEES was 6.29 and 5.80 (band top
    3.80); with the heading in the INS's joint fusion (``smoother.INS_FUSED``) 3.08 and 3.02,
    the heading NEES inside its band too."""
    s = _case("phase1-severe", "gnss", seed, seconds=10.0, smoothed=True).summary()
    assert s["tilt"]["inside"], s["tilt"]
    assert s["heading"]["inside"], s["heading"]


@pytest.mark.parametrize("seed", (11, 12, 13))
def test_air_data_turn_in_light_turbulence_is_not_over_confident(seed):
    """The 60-deg turn in light turbulence with air data, held-out seeds: the variance of the
    air-data compensation grows with the high-passed air-data velocity, whose mean square was
    a second-order low-pass that swung below zero for seconds after the roll-in; clipped to
    zero there it made the observation some hundred times too confident: the bias NEES was
    26.1, 54.0 and 13.3 on seeds 11-13 (tilt 4.84, 5.54 and 4.71), outside the 99 % band on
    each.  A running mean (never below zero, :func:`.signals.running_mean`) keeps it: tilt and
    bias at or below the band's top (measured on seeds 11-20: 8 and 9 of 10 inside, the others
    below)."""
    s = _case("turn60-light", "air-data", seed).summary()
    assert s["tilt"]["nees"] <= s["tilt"]["band"][1], s["tilt"]
    assert s["bias"]["nees"] <= s["bias"]["band"][1], s["bias"]


@pytest.mark.slow
@pytest.mark.parametrize("seed", TEN_SEEDS)
@pytest.mark.parametrize("name, models, what", [
    # measured over seeds 1-10 (docs/estimators.md); the smoother's matrix there has the rest
    ("level-calm", "none", ("bias",)),  # tilt conservative: 10/10 below
    ("level-calm", "gnss", ("bias",)),  # tilt conservative: 6/10 below
    ("level-light", "none", ("tilt", "bias")),
    # bias 9/10: seed 2 5.26 against 5.13 (5.00 while the INS's heading was not fused, the
    # forward filter's 4.41 there; docs/estimators.md)
    ("level-light", "gnss", ("tilt",)),
    ("turn60-calm", "none", ("tilt", "bias")),
    ("turn60-calm", "gnss", ("tilt", "bias")),
    ("phase3-severe", "none", ("tilt", "bias")),
    ("phase3-severe", "gnss", ("tilt", "bias")),
    ("phase3-severe", "air-data", ("tilt", "bias")),
])
def test_smoothed_nees_inside_the_99_percent_band_on_ten_seeds(name, models, what, seed):
    """The smoothed estimate's covariance (issue 20: "the smoothed covariance as consistent as
    the forward one"): its time-averaged NEES inside ``chi2(dof R)/R`` (99 %) on each of ten
    seeds.  Without aiding and with air data, the tilt in light and severe turbulence was
    above the band on one seed of ten each (level-light 3.83, phase3-severe 3.96 without
    aiding and 3.91 with air data) while the backward pass's start counted the forward's
    final tilt covariance twice (``smoother.BACKWARD_TILT_DILUTION``)."""
    s = _case(name, models, seed, smoothed=True).summary()
    for w in what:
        assert s[w]["inside"], (name, models, seed, w, s[w])
