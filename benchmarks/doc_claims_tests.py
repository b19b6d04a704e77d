"""Claims of ``benchmarks/refresh_docs.py`` whose figures the test suite computes but does not
print: each measurement here runs the scenario of the test named in its docstring (the same
calls, the same seeds) and returns what the test asserts a bound on, so that the document's
figure is compared with the current code's value.  Added to the registry of ``refresh_docs``
beside ``doc_claims.py``'s.
"""

from __future__ import annotations

import math
from collections.abc import Callable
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


MEASURES: dict[str, Callable[[], dict[str, Any]]] = {
    "array_normalised": _array_normalised, "array_thesis_device": _array_thesis_device,
    "array_chosen": _array_chosen,
}

CLAIMS: list[Claim] = [
    *_array_claims(),
]
