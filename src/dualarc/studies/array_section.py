"""The feasibility report's section "the array as a rate sensor": markdown and figures.

:func:`array_rate_section` computes what the section says (the thesis device on Phase III, the
filter beside the independent Cramer-Rao bound, the bound against the baseline and the sensor
grade, the geometry chosen for the 0.02 deg/s target, the break-even baseline, gyro fault
detection) and returns the markdown with the paths of its figures.  Every number is computed
here, nothing is fed by the truth but the scoring (labelled ``honest``); the thesis's claim
stands beside it as published (its pipeline is ``TRUTH-FED``).  The report includes it with::

    from .array_section import array_rate_section          # in the report's renderer
    md, figures = array_rate_section(out_dir)               # then place md and figures

See ``docs/array-rates.md`` for the method and the limits.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..units import DEG, INCH

__all__ = ["CHOSEN", "array_rate_section", "section_numbers"]

#: The geometry chosen for the Phase III target (:func:`dualarc.design.array_study.
#: study_geometry` family, length in m, sensor preset).
CHOSEN = ("airframe", 4.0, "adxrs450-adxl326-a")


def _thesis_claim() -> dict[str, float]:
    """Table 4.20 (Phase III, calm): the thesis pipeline's bias errors, mean |.|, deg/s, from
    the shipped reference values."""
    import csv
    from importlib.resources import files

    text = files("dualarc").joinpath("data/thesis_results.csv").read_text()
    out = {}
    for row in csv.DictReader(text.splitlines()):
        if row["table"] == "4.20" and row["statistic"] == "mean_abs" \
                and "bias" in row["quantity"]:
            out[row["quantity"]] = float(row["value"])
    return out


def section_numbers(*, runs: int = 50, seed: int = 0, fdi_runs: int = 20,
                    grades: tuple[str, ...] | None = None) -> dict[str, Any]:
    """The numbers of the section (deg/s unless named otherwise); ``grades`` of the baseline
    rows (default every grade of the study)."""
    from ..design import array_study as S
    from ..plant.scenarios import run_scenario
    from ..sensors.array import thesis_array

    rng = np.random.default_rng(seed)
    p3 = run_scenario("phase3")
    out: dict[str, Any] = {"runs": runs, "seed": seed}
    out["thesis_device"] = _thesis_device(p3, runs, rng)
    fam, L, grade = CHOSEN
    geo = S.study_geometry(fam, L)
    out["chosen"] = _chosen_geometry(p3, geo, runs, rng)
    grades = S.GRADES if grades is None else tuple(grades)
    con = S.rate_manoeuvre(0.3, 10.0)
    out["baseline"] = _baseline_rows(p3, con, grades)
    out["breakeven_m"] = {g: S.breakeven_radius("arc", g, con) for g in grades}
    # fault detection: a stuck axis, Phase III in turbulence, thesis device and chosen
    fdi = {}
    for name, geo_f, g in (("thesis device", thesis_array(), "thesis"),
                           ("chosen", geo, grade)):
        r = S.fdi_monte_carlo(geo_f, g, S.FdiSettings(
            runs=fdi_runs, false_alarm_runs=fdi_runs, scenarios=("phase3",),
            turbulence=(True,), seed=seed + 1, kinds=("stuck",)))
        c = next(c for c in r["cells"] if c["fault"])
        fdi[name] = {"innovations_within_1s": c["innovations"]["within_1s"],
                     "with_frozen_within_1s": c["with_frozen_check"]["within_1s"],
                     "isolated": c["with_frozen_check"]["isolated"],
                     "flight_h": r["flight_h"], "false_alarms": r["false_alarms"]}
    out["fdi"] = fdi
    out["thesis_claim"] = _thesis_claim()
    return out


def _final_rmse(est: Any, log: Any) -> np.ndarray:
    """The RMSE over the runs (3,) of the bias estimate at the end, rad/s."""
    return np.sqrt(np.mean((est.bias[:, -1] - log.truth["gyro_bias"][:, -1]) ** 2, axis=0))


def _thesis_device(p3: Any, runs: int, rng: np.random.Generator) -> dict[str, Any]:
    """The thesis device on Phase III: the filter (initial bias drawn from a 5 deg/s prior)
    beside the bound, and the gyro at rest."""
    from ..estimators.array_rates import ArrayRates, bias_crb
    from ..estimators.filter import FilterConfig, estimate
    from ..sensors.array import thesis_array
    from ..sensors.errors import get_preset
    from ..sensors.simulate import measure

    sp = get_preset("thesis")
    log = measure(p3.repeat_run(runs), sp, rng, air_data_noise=None, gnss_velocity_std=None,
                  reference=False)
    p0 = 5 * DEG
    b0 = log.truth["gyro_bias"][:, 0] + rng.standard_normal((runs, 3)) * p0
    est = estimate(log, ArrayRates(), config=FilterConfig(bias_sigma=p0, bias_clip=50 * DEG),
                   initial_bias=b0)
    rmse = _final_rmse(est, log)
    b = bias_crb(p3.omega[0], geometry=thesis_array(), accel_noise=sp.accelerometer.noise_std,
                 gyro_noise=sp.gyro.noise_std, prior_std=p0)
    return {"crb": (b.std[-1] / DEG).tolist(), "rmse": (rmse / DEG).tolist(),
            "rest": float(b.rest_std[-1] / DEG)}


def _chosen_geometry(p3: Any, geo: Any, runs: int, rng: np.random.Generator) -> dict[str, Any]:
    """The chosen geometry on Phase III: the default filter (nothing from the truth) beside
    the bound."""
    from ..estimators.array_rates import ArrayRates, bias_crb
    from ..estimators.filter import estimate
    from ..sensors.errors import get_preset
    from ..sensors.simulate import measure

    fam, L, grade = CHOSEN
    log = measure(p3.repeat_run(runs), grade, rng, array=geo, reference=False)
    rmse = _final_rmse(estimate(log, ArrayRates()), log)
    spg = get_preset(grade)
    b = bias_crb(p3.omega[0], geometry=geo, accel_noise=spg.accelerometer.noise_std,
                 gyro_noise=spg.gyro.noise_std, prior_std=0.5 * DEG)
    return {"geometry": f"{fam}, L = {L:g} m, {geo.M} sensors", "grade": grade,
            "crb": (b.std[-1] / DEG).tolist(), "rmse": (rmse / DEG).tolist()}


def _baseline_rows(p3: Any, con: Any, grades: tuple[str, ...]) -> list[dict[str, Any]]:
    """The bound against the baseline, Phase III and a sustained 0.3 rad/s (``con``), per
    grade."""
    from ..design import array_study as S

    radii = (3 * INCH, 0.3, 1.0, 2.0, 4.0)
    rows = []
    for g in grades:
        for r in radii:
            geo_r = S.study_geometry("arc", r)
            rows.append({"grade": g, "radius_m": r,
                         "phase3": (S.crb_for(p3, geo_r, g).std[-1] / DEG).tolist(),
                         "coning": (S.crb_for(con, geo_r, g).std[-1] / DEG).tolist(),
                         "rest": float(S.crb_for(p3, geo_r, g).rest_std[-1] / DEG)})
    return rows


def _figure(nums: dict[str, Any], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    for i, g in enumerate(dict.fromkeys(r["grade"] for r in nums["baseline"])):
        rows = [r for r in nums["baseline"] if r["grade"] == g]
        L = [r["radius_m"] for r in rows]
        short = g.replace("adxrs450-adxl326-", "Table 4.32 ")
        ax[0].loglog(L, [r["phase3"][0] for r in rows], "o-", color=f"C{i}", label=short)
        ax[0].axhline(rows[0]["rest"], color=f"C{i}", ls="--", lw=0.7)
        ax[1].loglog(L, [r["coning"][0] for r in rows], "o-", color=f"C{i}", label=short)
        ax[1].axhline(rows[0]["rest"], color=f"C{i}", ls="--", lw=0.7)
    for a, title in ((ax[0], "Phase III, 10 s"), (ax[1], "sustained 0.3 rad/s, 10 s")):
        a.axhline(0.2, color="k", ls=":", lw=0.8)
        a.axvline(3 * INCH, color="k", lw=0.5)
        a.set_xlabel("arc radius / lever arm (m)")
        a.set_ylabel("Cramer-Rao bound, bias x (deg/s)")
        a.set_title(f"{title} (dashed: gyro at rest; dotted: 0.2 deg/s)", fontsize=8)
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def array_rate_section(out_dir: str | Path, *, runs: int = 50, seed: int = 0,
                       fdi_runs: int = 20, numbers: dict[str, Any] | None = None
                       ) -> tuple[str, list[Path]]:
    """``(markdown, [figure paths])`` of the section; the figure is written into
    ``out_dir`` (``array_rates_section.png``).  ``numbers``: from :func:`section_numbers`
    (computed when not given: about 6 s, docs/array-rates.md)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    n = numbers if numbers is not None else section_numbers(runs=runs, seed=seed,
                                                            fdi_runs=fdi_runs)
    figs: list[Path] = []
    try:
        figs.append(_figure(n, out_dir / "array_rates_section.png"))
    except ImportError:
        pass
    L = ["## The array as a rate sensor", ""]
    L.append("The thesis's title claim is gyro-bias estimation *utilizing the accelerometer "
             "array*. The array's one real measurement of rotation is the centripetal terms "
             "(the rate products p^2, q^2, r^2, pr, qr on the thesis device; pq and the "
             "angular acceleration are unobservable with radial sensors). Used as a rate "
             "sensor against the gyro (`dualarc.estimators.array_rates`), this is what it "
             "can honestly do (`docs/array-rates.md`).")
    L.append("")
    L += _results_table(n)
    L.append("")
    L.append(_bound_paragraph(n))
    L.append("")
    L.append(_faults_paragraph(n["fdi"]))
    for p in figs:
        L += ["", f"![the array's bias bound against the baseline]({p.name})"]
    L.append("")
    return "\n".join(L), figs


def _trip(v: Any, f: str = ".3g") -> str:
    return " / ".join(format(x, f) for x in v)


def _results_table(n: dict[str, Any]) -> list[str]:
    """The table of the section: the thesis's claim as published beside the honest bound and
    filter, on the thesis device and the chosen geometry."""
    td, ch = n["thesis_device"], n["chosen"]
    claim = n.get("thesis_claim") or {}
    L = ["| result | label | bias x / y / z (deg/s) |", "|---|---|---|"]
    if claim:
        xyz = [claim.get("roll_rate_bias_error"), claim.get("pitch_rate_bias_error")]
        L.append("| thesis, Table 4.20: pipeline bias error, Phase III calm, mean abs (x roll "
                 "rate, y pitch rate; z not published) | TRUTH-FED (published) | "
                 + " / ".join("-" if v is None else f"{v:.3g}" for v in xyz) + " / - |")
    L.append(f"| thesis device, Phase III 10 s: Cramer-Rao bound (1 sigma) | honest | "
             f"{_trip(td['crb'])} |")
    L.append(f"| thesis device, Phase III 10 s: filter RMSE, {n['runs']} runs | honest | "
             f"{_trip(td['rmse'])} |")
    L.append(f"| gyro alone at rest, 10 s | honest | {td['rest']:.3g} |")
    L.append(f"| {ch['geometry']}, {ch['grade']}: bound | honest | {_trip(ch['crb'])} |")
    L.append(f"| {ch['geometry']}, {ch['grade']}: filter RMSE, default tuning | honest | "
             f"{_trip(ch['rmse'])} |")
    return L


def _bound_paragraph(n: dict[str, Any]) -> str:
    """What the bound on the thesis device says, and the break-even baselines."""
    td, be = n["thesis_device"], n["breakeven_m"]
    crb = np.asarray(td["crb"], dtype=float)
    ratio = np.asarray(td["rmse"], dtype=float) / crb
    return (f"On the thesis device the bound after the 10 s of Phase III is "
            f"{crb.min():.2g}-{crb.max():.2g} deg/s, {crb.min() / 0.2:.0f} to "
            f"{crb.max() / 0.2:.0f} times the 0.2 deg/s bias it is meant to resolve; the "
            f"filter's error over {n['runs']} run(s) is {ratio.min():.2f}-{ratio.max():.2f} "
            "times the bound: the array does not estimate the bias of the thesis's gyro; the "
            "published bias errors come from a pipeline fed the true attitude. The bound falls as "
            "1 / radius (the centripetal signal is r |w|^2) until the gyro's own noise "
            "dominates; at a sustained 0.3 rad/s the array's rate noise equals the gyro's at "
            "a lever arm of "
            + ", ".join(f"{_m(be[g])} ({g})" for g in be)
            + ". It can never beat the gyro at rest over the same time: the bias is seen as "
            "the gyro minus the array's rate, so the gyro's noise is in it.")


def _faults_paragraph(f: dict[str, Any]) -> str:
    """What the fault detection found (a stuck axis)."""
    return ("Gyro faults: a stuck axis (Phase III, severe turbulence) is flagged within 1 s "
            f"in {100 * f['thesis device']['with_frozen_within_1s']:.0f} % of runs on the "
            "thesis device by its frozen output; the array's innovations alone manage "
            f"{100 * f['thesis device']['innovations_within_1s']:.0f} % (thesis device) and "
            f"{100 * f['chosen']['innovations_within_1s']:.0f} % (chosen geometry; the rest "
            "are axes whose true rate stays at the stuck value). False alarms: "
            f"{f['thesis device']['false_alarms']['with_frozen_check']} and "
            f"{f['chosen']['false_alarms']['with_frozen_check']} in "
            f"{f['thesis device']['flight_h'] * 60:.0f} min of flight each "
            "(docs/array-rates.md: none in 3 h).")


def _m(x: float) -> str:
    return "beyond 1 km" if not math.isfinite(x) else f"{x:.3g} m"
