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
    (``fault_cases.oscillation()``) and on the tumble (the ``mag_turned`` case's); the still
    sensor's (``clean_rest``) tilt error and sigma 3 s on (deg)."""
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
        if case.name == "clean_rest":  # 3 s on: the start-up variance's share
            i = int(np.searchsorted(case.log.time, case.log.time[0] + 3.0))
            out["clean_rest/tilt_3s"] = np.degrees(e["tilt"][i])
            out["clean_rest/sigma_3s"] = np.degrees(e["tilt_sigma"][i])
    out["clean/ratio_max"] = max(ratios)
    t, gyro, f, roll, meta = fault_cases.oscillation()
    k, e, r = run(SensorLog.from_arrays(gyro, f, time=t, metadata=meta),
                  fault_cases.roll_quaternion(roll))
    out["oscillation/start_tilt"] = np.degrees(e["tilt"][~k]).max()
    out["oscillation/start_ratio"] = r[~k].max()
    return {k: float(v) for k, v in out.items()}


def _pool_workers_exit() -> dict[str, float]:
    """``tests/test_sweep_integrity.py::test_pool_workers_die_with_the_killed_sweep`` run with
    ``pytest -n 0 -s`` (in one process, so that its prints show; a sweep killed with SIGKILL,
    reaped and left a zombie): the seconds its two workers took to exit, as the test prints
    them (``max``, ``min`` over the cases)."""
    import re
    import subprocess

    root = Path(__file__).resolve().parents[1]
    text = subprocess.run([sys.executable, "-m", "pytest", "-q", "-n", "0", "-s", "-p",
                           "no:cacheprovider",
                           str(root / "tests" / "test_sweep_integrity.py"), "-k",
                           "test_pool_workers_die_with_the_killed_sweep"], check=True,
                          capture_output=True, text=True, cwd=root).stdout
    times = [float(x) for x in re.findall(r"workers gone ([\d.]+) s after SIGKILL", text)]
    if len(times) != 2:
        raise RuntimeError(f"expected the test's two cases' times; got {times}")
    return {"max": max(times), "min": min(times)}


def _fault_claims() -> list[Claim]:
    f = "docs/reliability.md"
    exit_time = Claim("tests_pool_workers_exit", f, r"within 5 s \(measured: at most " + G
                      + " s, one 0\\.25 s poll", "pool_workers_exit", "max", bound="high",
                      tolerance=0.2)
    return [exit_time] + [Claim(f"tests_faults_{name}", f, pattern, measure, key)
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
         "fault_suite", "tumble/start_ratio"))] + [
        Claim(f"tests_faults_clean_rest_{k}", "docs/estimators.md", rx, "fault_suite",
              f"clean_rest/{k}_3s") for k, rx in (
            ("tilt", r"`clean_rest`\) had\s+" + G + " deg of tilt error 3 s on"),
            ("sigma", r"where the filter said [\d.]+ \(sigma now " + G + r"\)"))]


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


def _recording(seconds: float, body_rate: Callable, bias_deg, seed: int = 0):
    """``tests/test_magnetometer.py::_recording`` without its magnetometer: ``(time, gyro,
    accel, q_true)`` of an attitude history from ``body_rate(t)`` (trapezoidal), the gyro with
    ``bias_deg`` and white noise, the accelerometer reading gravity with white noise."""
    import numpy as np

    from dualarc.attitude import euler_to_quat, quat_conjugate, quat_propagate, quat_rotate

    rng = np.random.default_rng(seed)
    n = int(seconds * 100.0) + 1
    t = np.arange(n) / 100.0
    w = body_rate(t)
    q = np.empty((n, 4))
    q[0] = euler_to_quat(0.0, 0.0, 0.0)
    for k in range(1, n):
        q[k] = quat_propagate(q[k - 1], 0.5 * (w[k - 1] + w[k]), 1.0 / 100.0)
    gyro = w + np.asarray(bias_deg) * DEG + rng.normal(0.0, 0.003, (n, 3))
    accel = (quat_rotate(quat_conjugate(q), np.array([0.0, 0.0, -9.81]))
             + rng.normal(0.0, 0.02, (n, 3)))
    return t, gyro, accel, q


def _wander(t):
    """``tests/test_magnetometer.py::_wander``: the slow tumble."""
    import numpy as np

    return np.stack([0.4 * np.sin(0.3 * t), 0.3 * np.cos(0.23 * t), 0.25 + 0.0 * t], axis=-1)


def _slow(t):
    """``tests/test_smoother.py::_slow``: the slower tumble."""
    import numpy as np

    return np.stack([0.1 * np.sin(0.3 * t), 0.1 * np.cos(0.23 * t), 0.05 + 0.0 * t], axis=-1)


def _lag_turn() -> dict[str, float]:
    """``tests/test_filter_rotation.py::test_lag_aware_gravity_learns_the_bias_of_a_turning_
    sensor``, the steady turn (23 deg/s about the vertical, 120 s, seed 0, gyro bias (0.1,
    -0.1, 0.3) deg/s): ``Gravity(bias_lag=..., sensor_noise=False)`` and ``ZeroRate()``,
    ``FilterConfig(scale_factor=0.002)``; with and without the lag term the inclination
    error's rms and largest value after 20 s (deg) and the final bias error's largest axis
    (deg/s)."""
    import numpy as np

    from dualarc.estimators.filter import FilterConfig, estimate_arrays
    from dualarc.estimators.models import Gravity, ZeroRate
    from dualarc.readers import inclination_error

    bias = np.array([0.1, -0.1, 0.3])

    def turning(t):
        return np.stack([0.02 * np.sin(0.5 * t), 0.02 * np.cos(0.4 * t), 0.4 + 0.0 * t],
                        axis=-1)

    t, g, a, q = _recording(120.0, turning, bias)
    late = t > 20.0
    out: dict[str, float] = {}
    for name, lag in (("lag", True), ("no_lag", False)):
        est = estimate_arrays(g, a, Gravity(bias_lag=lag, sensor_noise=False), ZeroRate(),
                              rate_hz=100.0, config=FilterConfig(scale_factor=0.002))
        inc = np.degrees(inclination_error(est.quaternion[0], q))[late]
        out[f"{name}/tilt_rms"] = float(np.sqrt(np.mean(inc**2)))
        out[f"{name}/tilt_max"] = float(np.max(np.abs(inc)))
        out[f"{name}/bias_err"] = float(np.max(np.abs(np.degrees(est.bias[0, -1]) - bias)))
    return out


def _smoother_scores(est, q, t) -> dict[str, Any]:
    """``tests/test_smoother.py::_scores``: run 0's navigation-frame tilt error rms (deg),
    over the first 5 s, the bias error rms per axis (deg/s) and the tilt NEES (2 dof) on
    samples 5 s apart."""
    import numpy as np

    from dualarc.attitude import quat_conjugate, quat_multiply, quat_to_dcm, quat_to_rotvec

    qe = est.quaternion[0]
    R = quat_to_dcm(qe)
    e = np.einsum("nij,nj->ni", R, quat_to_rotvec(quat_multiply(quat_conjugate(qe), q)))[:, :2]
    P = (R @ est.covariance[0, :, :3, :3] @ np.swapaxes(R, -1, -2))[:, :2, :2]
    every = slice(0, None, 500)
    nees = np.einsum("ni,nij,nj->n", e[every], np.linalg.inv(P[every]), e[every])
    bias_err = np.degrees(est.bias[0]) - np.array([0.1, -0.1, 0.3])
    return {"tilt": float(np.degrees(np.sqrt(np.mean(np.sum(e**2, -1))))),
            "start": float(np.degrees(np.sqrt(np.mean(np.sum(e[t < 5.0] ** 2, -1))))),
            "bias": float(np.sqrt(np.mean(bias_err**2))), "nees": nees}


def _smoother_tumbles() -> dict[str, float]:
    """The recordings of ``tests/test_smoother.py`` (60 s at 100 Hz, the tumble and the slow
    tumble, gyro bias (0.1, -0.1, 0.3) deg/s), seeds 0-9 (the test runs 0-2), the forward
    filter (``estimate``, full covariance) and ``smooth``, both told the gyro samples are
    instantaneous: per motion and pass the rms over the seeds of each seed's tilt rms, its
    first 5 s and the bias rms (deg, deg/s), and the mean tilt NEES of every seed's samples 5 s
    apart (``<tumble|slow>/<forward|smoothed>/<tilt|start|bias|nees>``)."""
    import numpy as np

    from dualarc.estimators.filter import FilterConfig, estimate
    from dualarc.estimators.smoother import smooth
    from dualarc.sensors.log import SensorLog

    cfg = FilterConfig(scale_factor=0.002, gyro_sample="instantaneous")
    out: dict[str, float] = {}
    for name, motion in (("tumble", _wander), ("slow", _slow)):
        scores: dict[str, list] = {"forward": [], "smoothed": []}
        for seed in range(10):
            t, g, a, q = _recording(60.0, motion, (0.1, -0.1, 0.3), seed)
            # no accelerometer bias simulated: none considered, as the test's logs say
            log = SensorLog.from_arrays(g, a, rate_hz=100.0, metadata={"accel_bias_std": 0.0})
            scores["forward"].append(_smoother_scores(
                estimate(log, config=cfg, covariance="full"), q, t))
            scores["smoothed"].append(_smoother_scores(smooth(log, config=cfg), q, t))
        for p, s in scores.items():
            for k in ("tilt", "start", "bias"):
                out[f"{name}/{p}/{k}"] = float(np.sqrt(np.mean([x[k] ** 2 for x in s])))
            out[f"{name}/{p}/nees"] = float(np.mean(np.concatenate([x["nees"] for x in s])))
    return out


def _reference_nees() -> dict[str, float]:
    """``tests/test_consistency.py::test_time_averaged_nees_inside_the_99_percent_band``'s
    case on seeds 1-3 (the test asserts 1 and 2): Phase III in severe turbulence, 12 runs,
    the true acceleration (``models="reference"``, TRUTH-FED), the initial errors drawn from
    the filter's prior: the time-averaged NEES of tilt, bias and heading per seed
    (``<what>/<seed>``) and the heading's range over the three."""
    import numpy as np

    from dualarc.estimators import consistency as C

    out: dict[str, float] = {}
    for seed in (1, 2, 3):
        res = C.monte_carlo("phase3", rng=np.random.default_rng(seed), runs=12,
                            turbulence="severe", models="reference")
        for w in ("tilt", "bias", "heading"):
            out[f"{w}/{seed}"] = res.time_average(w)
    out["heading/min"] = min(out[f"heading/{s}"] for s in (1, 2, 3))
    out["heading/max"] = max(out[f"heading/{s}"] for s in (1, 2, 3))
    return out


def _air_turn_light() -> dict[str, float]:
    """``tests/test_consistency.py::test_air_data_turn_in_light_turbulence_is_not_over_
    confident``'s case on seeds 11-20 (the test asserts 11-13): the 60-deg turn in light
    turbulence with air data, 12 runs: on how many seeds the tilt and the bias NEES are inside
    the 99 % band (``<what>/inside``) and below it (``<what>/below``)."""
    import numpy as np

    from dualarc.estimators import consistency as C

    out = {f"{w}/{k}": 0.0 for w in ("tilt", "bias") for k in ("inside", "below", "above")}
    for seed in range(11, 21):
        s = C.monte_carlo("turn60", rng=np.random.default_rng(seed), runs=12,
                          turbulence="light", models="air-data").summary()
        for w in ("tilt", "bias"):
            lo, hi = s[w]["band"]
            k = "below" if s[w]["nees"] < lo else "above" if s[w]["nees"] > hi else "inside"
            out[f"{w}/{k}"] += 1.0
    return out


def _estimators_claims() -> list[Claim]:
    f = "docs/estimators.md"
    return [Claim("tests_magnet_flagged", f, r"it is flagged on (\d+) % of the samples of its",
                  "magnet_attached", "flagged_pct"),
            Claim("tests_magnet_guarded", f, r"the Earth's \(heading error " + G + " deg, against",
                  "magnet_attached", "guarded/heading_max"),
            Claim("tests_magnet_naive", f, r"\(heading error " + N + " deg, against " + G
                  + " deg without the rejection", "magnet_attached", "naive/heading_max"),
            *_lag_and_smoother_claims(f), *_consistency_test_claims(f)]


def _lag_and_smoother_claims(f: str) -> list[Claim]:
    arrow = r"\s*->\s*"
    tumble = r"forward -> smoothed: tilt RMS "
    slow = r"slow tumble "
    spec = [("lag_bias", r"the\s+estimate runs into its clip \(" + G + " deg/s off",
             "lag_turn", "no_lag/bias_err"),
            ("lag_tilt_max", r"and the tilt error reaches\s+" + G + " deg; with it",
             "lag_turn", "no_lag/tilt_max"),
            ("lag_tilt_rms", r"deg; with it " + G + r" deg RMS \(`tests/test_filter_rotation",
             "lag_turn", "lag/tilt_rms")]
    seq = [(tumble, "tumble", "tilt"), (r"deg, first 5 s ", "tumble", "start"),
           (r"deg, bias RMS ", "tumble", "bias"), (r"samples 5 s apart,\s+mean\) ", "tumble",
                                                   "nees"),
           (r"; slow tumble ", "slow", "tilt"), (slow + N + arrow + N + " deg, ", "slow",
                                                 "start"),
           (slow + N + arrow + N + " deg, " + N + arrow + N + " deg, ", "slow", "bias"),
           (r"deg/s,\s+NEES ", "slow", "nees")]
    for lead, motion, what in seq:
        for pass_, rx in (("forward", lead + G), ("smoothed", lead + N + arrow + G)):
            spec.append((f"smoother_{motion}_{what}_{pass_}", rx, "smoother_tumbles",
                         f"{motion}/{pass_}/{what}"))
    return [Claim(f"tests_{name}", f, rx, m, k) for name, rx, m, k in spec]


def _consistency_test_claims(f: str) -> list[Claim]:
    ref = r"With the true acceleration: tilt "
    sl = r"\s*/\s*"
    spec = [(f"reference_tilt_{s}", ref + (N + sl) * i + G, f"tilt/{s}")
            for i, s in enumerate((1, 2, 3))]
    spec += [(f"reference_bias_{s}", ref + N + sl + N + sl + N + ", bias " + (N + sl) * i + G,
              f"bias/{s}") for i, s in enumerate((1, 2, 3))]
    spec += [("reference_heading_min", r"not consistent in that mode \(" + G + "-",
              "heading/min"),
             ("reference_heading_max", r"not consistent in that mode \(" + N + "-" + G
              + " against", "heading/max")]
    out = [Claim(f"tests_{name}", f, rx, "reference_nees", k) for name, rx, k in spec]
    turn = r"the same turn on seeds 11-20 is inside the band on "
    out += [Claim("tests_air_turn_light_tilt", f, turn + r"(\d+) of 10", "air_turn_light",
                  "tilt/inside"),
            Claim("tests_air_turn_light_bias", f, turn + r"\d+ of 10 seeds in tilt and (\d+) "
                  "in bias", "air_turn_light", "bias/inside")]
    return out


MEASURES: dict[str, Callable[[], dict[str, Any]]] = {
    "array_normalised": _array_normalised, "array_thesis_device": _array_thesis_device,
    "array_chosen": _array_chosen, "fault_tests": _fault_tests, "fault_suite": _fault_suite,
    "rate_monte_carlo": _rate_monte_carlo, "free_heading": _free_heading,
    "magnet_attached": _magnet_attached, "lag_turn": _lag_turn,
    "smoother_tumbles": _smoother_tumbles, "reference_nees": _reference_nees,
    "air_turn_light": _air_turn_light, "pool_workers_exit": _pool_workers_exit,
}

CLAIMS: list[Claim] = [
    *_array_claims(),
    *_fault_claims(),
    *_small_claims(),
    *_estimators_claims(),
]
