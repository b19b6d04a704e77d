"""Claims of ``benchmarks/refresh_docs.py`` whose figures the test suite computes but does not
print: each measurement here runs the scenario of the test named in its docstring (the same
calls, the same seeds) and returns what the test asserts a bound on, so that the document's
figure is compared with the current code's value.  Added to the registry of ``refresh_docs``
beside ``doc_claims.py``'s.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from doc_registry import Claim, row_claims

__all__ = ["CLAIMS", "MEASURES"]

DEG = math.pi / 180.0
AXES = ("x", "y", "z")
N = r"[-\d.]+"
G = r"([\d.]*\d)"


def _per_axis(out: dict[str, float], name: str, values) -> None:
    for axis, v in zip(AXES, values, strict=True):
        out[f"{name}/{axis}"] = float(v)


# --------------------------------------------------------------------------- docs/array-rates.md
def _array_normalised() -> dict[str, float]:
    """``tests/test_array_rates.py::test_noise_model_and_normalised_bias_observation``: Phase
    III, 10 runs, the thesis sensors (seed 5); the normalised bias observation ``(gyro -
    w_array - beta) / std`` where its std is under 2 rad/s: the largest ``|mean|`` over the
    axes and the range of the std."""
    import numpy as np

    from dualarc.estimators import array_rates as AR
    from dualarc.plant.scenarios import run_scenario
    from dualarc.sensors.simulate import measure

    log = measure(run_scenario("phase3").repeat_run(10), "thesis", np.random.default_rng(5))
    res = AR.array_rates(log)
    z = (res.bias_obs - log.truth["gyro_bias"]) / res.bias_std
    used = res.bias_std < 2.0
    zi = [z[..., i][used[..., i]] for i in range(3)]
    stds = [float(np.std(v)) for v in zi]
    return {"mean_abs_max": max(abs(float(np.mean(v))) for v in zi),
            "std_lo": min(stds), "std_hi": max(stds)}


def _array_thesis_device() -> dict[str, float]:
    """``tests/test_array_rates.py::test_thesis_device_bias_error_matches_the_crb_50_runs``:
    Phase III calm, the thesis device, 50 runs (seeds 6 and 7), the array the only aiding,
    the initial bias drawn from a 5 deg/s prior: per axis (deg/s, at 10 s) the bound, the
    filter's RMSE, their ratio, the filter's own std (rms over the runs) and the gyro alone at
    rest over the same samples."""
    import numpy as np

    from dualarc.estimators import array_rates as AR
    from dualarc.estimators.filter import FilterConfig, estimate
    from dualarc.plant.scenarios import run_scenario
    from dualarc.sensors.array import thesis_array
    from dualarc.sensors.errors import get_preset
    from dualarc.sensors.simulate import measure

    runs, p0 = 50, 5 * DEG
    phase3 = run_scenario("phase3")
    log = measure(phase3.repeat_run(runs), "thesis", np.random.default_rng(6),
                  air_data_noise=None, gnss_velocity_std=None, reference=False)
    b0 = log.truth["gyro_bias"][:, 0] + np.random.default_rng(7).normal(size=(runs, 3)) * p0
    est = estimate(log, AR.ArrayRates(),
                   config=FilterConfig(bias_sigma=p0, bias_clip=50 * DEG, gate=None),
                   initial_bias=b0)
    rmse = np.sqrt(np.mean((est.bias - log.truth["gyro_bias"])[:, -1] ** 2, axis=0))
    sp = get_preset("thesis")
    b = AR.bias_crb(phase3.omega[0], geometry=thesis_array(),
                    accel_noise=sp.accelerometer.noise_std, gyro_noise=sp.gyro.noise_std,
                    prior_std=p0)
    crb = b.std[-1]
    own = np.sqrt(np.mean(est.std[:, -1, 3:6] ** 2, axis=0))
    out: dict[str, float] = {}
    _per_axis(out, "crb", crb / DEG)
    _per_axis(out, "rmse", rmse / DEG)
    _per_axis(out, "ratio", rmse / crb)
    _per_axis(out, "own_std", own / DEG)
    _per_axis(out, "rest", np.broadcast_to(b.rest_std[-1], (3,)) / DEG)
    return out


def _array_chosen() -> dict[str, float]:
    """``tests/test_array_rates.py::test_chosen_geometry_phase3_bias_within_0p02_deg_s_truth_
    fed_nowhere``: the chosen geometry (airframe triads at 4 m, Table 4.32 study A sensors),
    Phase III, 30 runs (seed 8), the filter's defaults: per axis (deg/s, at 10 s) the RMSE and
    the largest error of the runs with ``ArrayRates()`` only, the bound with a 0.5 deg/s
    prior, and the RMSE with ``default_models(log)`` beside ``ArrayRates()`` and alone."""
    import numpy as np

    from dualarc.design import array_study as S
    from dualarc.estimators import array_rates as AR
    from dualarc.estimators.filter import default_models, estimate
    from dualarc.plant.scenarios import run_scenario
    from dualarc.sensors.errors import get_preset
    from dualarc.sensors.simulate import measure

    geo = S.study_geometry("airframe", 4.0)
    grade = "adxrs450-adxl326-a"
    phase3 = run_scenario("phase3")
    log = measure(phase3.repeat_run(30), grade, np.random.default_rng(8), array=geo,
                  reference=False)
    out: dict[str, float] = {}
    for name, models in (("array", (AR.ArrayRates(),)),
                         ("default_array", (*default_models(log), AR.ArrayRates())),
                         ("default", tuple(default_models(log)))):
        err = estimate(log, *models).bias[:, -1] - log.truth["gyro_bias"][:, -1]
        _per_axis(out, f"{name}/rmse", np.sqrt(np.mean(err**2, axis=0)) / DEG)
        if name == "array":
            _per_axis(out, "array/max", np.max(np.abs(err), axis=0) / DEG)
    sp = get_preset(grade)
    b = AR.bias_crb(phase3.omega[0], geometry=geo, accel_noise=sp.accelerometer.noise_std,
                    gyro_noise=sp.gyro.noise_std, prior_std=0.5 * DEG)
    _per_axis(out, "bound", b.std[-1] / DEG)
    return out


def _array_claims() -> list[Claim]:
    f = "docs/array-rates.md"
    out = [Claim("tests_array_normalised_mean", f, r"is N\(0, 1\) on every axis: mean within "
                 + G + ",", "array_normalised", "mean_abs_max", bound="high"),
           Claim("tests_array_normalised_std_lo", f, r"mean within " + N + ", std " + G + "-",
                 "array_normalised", "std_lo"),
           Claim("tests_array_normalised_std_hi", f, r"mean within " + N + ", std " + N + "-"
                 + G + " on Phase III", "array_normalised", "std_hi")]
    for label, key in (("Cramer-Rao bound", "crb"), ("filter RMSE, 50 runs", "rmse"),
                       ("ratio", "ratio"), ("the filter's own std", "own_std"),
                       ("gyro alone at rest, 10 s", "rest")):
        out += row_claims(f"tests_array_thesis_{key}", f, label, "array_thesis_device",
                          [f"{key}/{a}" for a in AXES])
    for label, key in (("filter RMSE, `ArrayRates()` only", "array/rmse"),
                       ("largest of 30 runs", "array/max"),
                       ("bound (0.5 deg/s prior)", "bound"),
                       ("`default_models(log)` (GNSS + zero rate) + `ArrayRates()`",
                        "default_array/rmse"),
                       ("`default_models(log)` alone", "default/rmse")):
        out += row_claims(f"tests_array_chosen_{key.replace('/', '_')}", f, label,
                          "array_chosen", [f"{key}/{a}" for a in AXES])
    return out


# --------------------------------------------------------------------------- docs/reliability.md
def _tests_folder() -> None:
    """Put ``tests/`` on the path for ``fault_cases`` (the fault suite's logs, which
    ``benchmarks/fault_table.py`` imports the same way)."""
    folder = str(Path(__file__).resolve().parents[1] / "tests")
    if folder not in sys.path:
        sys.path.insert(0, folder)


def _roll_error_deg(est, roll):
    import numpy as np

    from dualarc.attitude import quat_to_euler

    return np.degrees(np.abs(quat_to_euler(est.quaternion)[0, :, 0] - roll))


def _fault_tests() -> dict[str, float]:
    """The figures of the fault tests that print nothing, as the tests compute them:
    ``tests/test_filter.py::test_filter_recovers_from_a_stuck_gyro_and_flags_it_with_its_time``
    (a level log at rest, seed 5, the gyro stuck 5 deg/s off for 2 s from 10 s: the tilt at
    its end and 8 s later, deg); ``tests/test_faults.py::test_no_re_levelling_onto_a_low_pass_
    restarted_after_a_hold`` (the largest roll error after the 70 deg sample, deg);
    ``test_no_rest_at_the_turning_points_of_an_oscillation`` (the 600 s oscillation with a
    0.2 deg/s x bias: the largest roll error after 10 s, deg, and the x bias's error at the
    end, deg/s)."""
    import dataclasses

    import numpy as np

    _tests_folder()
    import fault_cases
    from dualarc.attitude import quat_to_euler
    from dualarc.estimators.filter import estimate
    from dualarc.sensors.log import SensorLog
    from dualarc.units import DEG, G0

    out: dict[str, float] = {}
    rng = np.random.default_rng(5)  # tests/test_filter.py's _level_log
    gyro = np.radians(0.2) + 0.002 * rng.standard_normal((3000, 3))
    acc = np.array([0.0, 0.0, -G0]) + 0.03 * rng.standard_normal((3000, 3))
    log = SensorLog.from_arrays(gyro, acc, rate_hz=100.0, metadata={
        "gyro_noise_std": 0.002, "accel_noise_std": 0.03})
    g = log.gyro.copy()
    g[0, 1000:1200] = g[0, 1000] + np.radians([5.0, 0.0, 0.0])
    e = quat_to_euler(estimate(dataclasses.replace(log, gyro=g)).quaternion)
    tilt = np.degrees(np.hypot(e[..., 0], e[..., 1]))[0]
    out["stuck_rest/end"], out["stuck_rest/after_8s"] = tilt[1199], tilt[2000]

    t, gyro, f, roll, meta = fault_cases.still(seconds=30.0)
    meta["allow_missing"] = True
    g = gyro.copy()
    k1 = 1150
    g[1000:k1] = np.nan
    fa = f.copy()
    fa[k1] = G0 * np.array([0.0, np.sin(70.0 * DEG), -np.cos(70.0 * DEG)])
    est = estimate(SensorLog.from_arrays(g, fa, time=t, metadata=meta))
    out["no_relevel/max"] = _roll_error_deg(est, roll)[k1:].max()

    t, gyro, f, roll, meta = fault_cases.oscillation(seconds=600.0, bias=(0.2 * DEG, 0.0, 0.0))
    est = estimate(SensorLog.from_arrays(gyro, f, time=t, metadata=meta))
    out["no_rest/roll_max"] = _roll_error_deg(est, roll)[1000:].max()
    out["no_rest/bias_err"] = abs(np.degrees(est.bias[0, -1, 0]) - 0.2)
    return {k: float(v) for k, v in out.items()}


def _fault_suite() -> dict[str, float]:
    """``tests/test_faults.py``'s suite (``fault_cases.suite()``, the default models, the full
    covariance) and its errors against the filter's own tilt sigma (``fault_cases.errors``):
    over the clean runs after the settling time (6 s) the largest ratio and the mean tilt NEES
    of each; before it, the largest tilt error (deg) and ratio on the clean 120 s oscillation
    (``fault_cases.oscillation()``) and on the tumble (the ``mag_turned`` case's)."""
    import numpy as np

    _tests_folder()
    import fault_cases
    from dualarc.estimators.filter import estimate
    from dualarc.sensors.log import SensorLog

    def run(log, q_true, models=()):
        est = estimate(log, *models, covariance="full")
        e = fault_cases.errors(est, q_true)
        return est.time >= est.time[0] + 6.0, e, e["tilt"] / e["tilt_sigma"]

    out: dict[str, float] = {}
    ratios = []
    for case in fault_cases.suite():
        if case.name not in ("clean_motion", "clean_rest", "mag_turned"):
            continue
        k, e, r = run(case.log, case.q_true, case.models(case.log) if case.models else ())
        if case.name == "mag_turned":
            out["tumble/start_tilt"] = np.degrees(e["tilt"][~k]).max()
            out["tumble/start_ratio"] = r[~k].max()
            continue
        ratios.append(r[k].max())
        out[f"{case.name}/nees"] = e["tilt_nees"][k].mean()
    out["clean/ratio_max"] = max(ratios)
    t, gyro, f, roll, meta = fault_cases.oscillation()
    k, e, r = run(SensorLog.from_arrays(gyro, f, time=t, metadata=meta),
                  fault_cases.roll_quaternion(roll))
    out["oscillation/start_tilt"] = np.degrees(e["tilt"][~k]).max()
    out["oscillation/start_ratio"] = r[~k].max()
    return {k: float(v) for k, v in out.items()}


def _fault_claims() -> list[Claim]:
    f = "docs/reliability.md"
    return [Claim(f"tests_faults_{name}", f, pattern, measure, key)
            for name, pattern, measure, key in (
        ("stuck_rest_end", r"stuck for 2 s at rest: " + G + " deg at its end", "fault_tests",
         "stuck_rest/end"),
        ("stuck_rest_after", r"stuck for 2 s at rest: " + N + " deg at its end, " + G
         + " deg 8 s later", "fault_tests", "stuck_rest/after_8s"),
        ("no_relevel", r"after a 1\.5 s dropout, " + G + r" deg\)", "fault_tests",
         "no_relevel/max"),
        ("no_rest_roll", r"no rest, roll within " + G + " deg", "fault_tests",
         "no_rest/roll_max"),
        ("no_rest_bias", r"no rest, roll within " + N + " deg and the bias within " + G
         + " deg/s", "fault_tests", "no_rest/bias_err"),
        ("clean_ratio", r"^\s*clean runs stay under " + G + " sigma", "fault_suite",
         "clean/ratio_max"),
        ("clean_nees_motion", r"their tilt NEES averages " + G + " in motion", "fault_suite",
         "clean_motion/nees"),
        ("clean_nees_rest", r"averages " + N + " in motion and " + G + " at rest",
         "fault_suite", "clean_rest/nees"),
        ("start_oscillation_tilt", r"\(a start in motion: " + G + " deg and", "fault_suite",
         "oscillation/start_tilt"),
        ("start_oscillation_ratio", r"\(a start in motion: " + N + " deg and " + G
         + r"\s+sigma at most", "fault_suite", "oscillation/start_ratio"),
        ("start_tumble_tilt", r"on the oscillation; " + G + " deg,", "fault_suite",
         "tumble/start_tilt"),
        ("start_tumble_ratio", r"on the oscillation; " + N + " deg, " + G + " sigma",
         "fault_suite", "tumble/start_ratio"))]


# --------------------------------------------------------------------------- docs/design.md
def _rate_monte_carlo() -> dict[str, float]:
    """``tests/test_design.py::test_rate_estimator_monte_carlo_matches_the_rate_bound``: ``q``
    from the least squares of ``(f, q^2)`` over 10 s at 100 Hz on the thesis array (0.5 rad/s,
    400 trials, seed 7): the spread (std, deg/s) of ``sqrt(q^2)`` and the bound of
    ``rate_crb``."""
    import numpy as np

    from dualarc.design import observability as O
    from dualarc.sensors.array import thesis_array
    from dualarc.sensors.errors import THESIS_ACCEL_NOISE_STD as SIGMA

    arr = thesis_array()
    H = O.design_matrix(arr)
    G = np.column_stack([H[:, 0:3], H[:, 7]])
    f, q = np.array([0.8, 0.0, -9.7]), 0.5
    rng = np.random.default_rng(7)
    y = arr.readings(f, (0.0, q, 0.0), np.zeros(3)) + SIGMA * rng.standard_normal(
        (400, 1000, arr.M))
    sol = np.linalg.lstsq(G, y.mean(axis=1).T, rcond=None)[0].T
    bound = O.rate_crb(arr, SIGMA, (0.0, q, 0.0), unknown=("q",), duration=10.0).after["q"]
    return {"std": float(np.sqrt(sol[:, 3]).std(ddof=1) / DEG), "bound": float(bound / DEG)}


# --------------------------------------------------------------------------- docs/architecture.md
def _free_heading() -> dict[str, float]:
    """``tests/test_models.py::test_the_worked_example_model_fixes_the_heading_and_reports_
    itself``: the tilted sensor turning at 5 deg/s with a 0.3 deg/s z bias (seed 4, 60 s),
    ``default_models(log)`` without aiding: the heading error at the end (deg, its size)."""
    import numpy as np

    from dualarc.attitude import euler_to_quat, quat_to_dcm, quat_to_euler
    from dualarc.estimators.filter import default_models, estimate
    from dualarc.sensors.log import SensorLog

    rng = np.random.default_rng(4)
    n = 6000
    yaw = np.radians(5.0) * np.arange(n) / 100.0
    R = quat_to_dcm(euler_to_quat(np.full(n, 0.1), np.full(n, -0.05), yaw))
    w_body = np.einsum("nji,j->ni", R, np.array([0.0, 0.0, np.radians(5.0)]))
    f = np.einsum("nji,j->ni", R, np.array([0.0, 0.0, -9.80665]))
    gyro = w_body + np.radians([0.0, 0.0, 0.3]) + 0.002 * rng.standard_normal((n, 3))
    acc = f + 0.03 * rng.standard_normal((n, 3))
    log = SensorLog.from_arrays(gyro, acc, rate_hz=100.0, metadata={
        "gyro_noise_std": 0.002, "accel_noise_std": 0.03})
    est = estimate(log, *default_models(log), initial=euler_to_quat(0.1, -0.05, 0.0))
    e = quat_to_euler(est.quaternion)[0, -1, 2] - yaw[-1]
    return {"drift_deg": float(abs(np.degrees(np.arctan2(np.sin(e), np.cos(e)))))}


def _small_claims() -> list[Claim]:
    return [Claim("tests_design_rate_monte_carlo", "docs/design.md",
                  r"has the spread of the bound \(" + G + " against", "rate_monte_carlo", "std"),
            Claim("tests_architecture_free_heading", "docs/architecture.md",
                  r"without aiding its heading drifts\s+" + G + " deg in 60 s", "free_heading",
                  "drift_deg")]


# --------------------------------------------------------------------------- docs/estimators.md
def _magnet_attached() -> dict[str, float]:
    """``tests/test_magnetometer.py::test_magnet_attached_to_the_sensor``: the slow tumble
    (120 s, seed 0, gyro bias (0.1, -0.1, 0.3) deg/s), a magnet fixed to the sensor from 40 s
    (15, -10, 8 uT in body axes); ``Gravity``, ``ZeroRate`` and ``Magnetometer`` with and
    without its rejection (``FilterConfig(scale_factor=0.002)``): over 40-100 s the share of
    the samples flagged disturbed (%) and the largest heading error of each (deg)."""
    import numpy as np

    from dualarc.attitude import euler_to_quat, quat_conjugate, quat_propagate, quat_rotate
    from dualarc.estimators.filter import FilterConfig, estimate_arrays
    from dualarc.estimators.models import Gravity, Magnetometer, ZeroRate
    from dualarc.estimators.models.magnetometer import F_MAG_DISTURBED
    from dualarc.readers import heading_error

    rate, field = 100.0, 48.0 * np.array([np.cos(65 * DEG), 0.0, np.sin(65 * DEG)])
    rng = np.random.default_rng(0)
    t = np.arange(12001) / rate
    w = np.stack([0.4 * np.sin(0.3 * t), 0.3 * np.cos(0.23 * t), 0.25 + 0.0 * t], axis=-1)
    q = np.empty((t.size, 4))
    q[0] = euler_to_quat(0.0, 0.0, 0.0)
    for k in range(1, t.size):
        q[k] = quat_propagate(q[k - 1], 0.5 * (w[k - 1] + w[k]), 1.0 / rate)
    a_q = quat_conjugate(q)
    gyro = w + np.array([0.1, -0.1, 0.3]) * DEG + rng.normal(0.0, 0.003, (t.size, 3))
    accel = quat_rotate(a_q, np.array([0.0, 0.0, -9.81])) + rng.normal(0.0, 0.02, (t.size, 3))
    mag = quat_rotate(a_q, field) + rng.normal(0.0, 0.3, (t.size, 3))
    mag = mag + np.where((t >= 40.0)[:, None], np.array([15.0, -10.0, 8.0]), 0.0)
    cfg = FilterConfig(scale_factor=0.002)
    first = (t >= 40.0) & (t < 100.0)
    out = {}
    for name, mag_model in (("guarded", Magnetometer()), ("naive", Magnetometer(rejection=None))):
        est = estimate_arrays(gyro, accel, Gravity(), ZeroRate(), mag_model, rate_hz=rate,
                              magnetometer=mag, config=cfg)
        out[f"{name}/heading_max"] = float(np.degrees(np.abs(
            heading_error(est.quaternion[0], q)))[first].max())
        if name == "guarded":
            out["flagged_pct"] = float(100.0 * ((est.flags[0] & F_MAG_DISTURBED) > 0)[first]
                                       .mean())
    return out


def _estimators_claims() -> list[Claim]:
    f = "docs/estimators.md"
    return [Claim("tests_magnet_flagged", f, r"it is flagged on (\d+) % of the samples of its",
                  "magnet_attached", "flagged_pct"),
            Claim("tests_magnet_guarded", f, r"the Earth's \(heading error " + G + " deg, against",
                  "magnet_attached", "guarded/heading_max"),
            Claim("tests_magnet_naive", f, r"\(heading error " + N + " deg, against " + G
                  + " deg without the rejection", "magnet_attached", "naive/heading_max")]


MEASURES: dict[str, Callable[[], dict[str, Any]]] = {
    "array_normalised": _array_normalised, "array_thesis_device": _array_thesis_device,
    "array_chosen": _array_chosen, "fault_tests": _fault_tests, "fault_suite": _fault_suite,
    "rate_monte_carlo": _rate_monte_carlo, "free_heading": _free_heading,
    "magnet_attached": _magnet_attached,
}

CLAIMS: list[Claim] = [
    *_array_claims(),
    *_fault_claims(),
    *_small_claims(),
    *_estimators_claims(),
]
