"""``dualarc design``: what an accelerometer array observes, how well, and what would help.

Register it in the main parser with::

    from .design.cli import add_design_parser, cmd_design
    add_design_parser(sub)                       # in _parser(), after the other sub-commands
    if args.command == "design":                 # in main()
        return cmd_design(args)

It writes into ``--out``: ``design.txt`` and ``design.md`` (the same report: rank, observable
and unobservable quantities, Cramer-Rao bounds, the body-rate bounds, the radius and sensor-count
scaling, the verified suggestions, the posterior bound along a manoeuvre beside the Monte Carlo
RMSE of the one filter, :mod:`dualarc.estimators.filter`, a multiplicative EKF: the "MEKF" of
the file names), ``design.json`` (the numbers), and the figures ``pcrb_vs_mekf.png``,
``pcrb_vs_mekf_gnss.png`` and ``crb_scaling.png`` (matplotlib; skipped with a note when it is
absent or with ``--no-plot``).
Degrees, inches and g appear only here, at the edge.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..units import DEG, G0, INCH
from ..validation import describe, integer, positive

__all__ = ["ReportSettings", "add_design_parser", "cmd_design", "design_report"]

EXIT_OK = 0
EXIT_ERROR = 1
EXIT_USAGE = 2

#: Sustained rates of the body-rate bound table (rad/s; docs/design.md, "Body rate from the
#: centripetal terms").
RATE_TABLE = (0.1, 0.5, 1.0)
RADII_IN = (1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 9.0, 12.0)
COUNTS = (3, 5, 7, 9, 13, 19, 25, 37, 49)
THESIS_NOISE_G = math.sqrt(0.000015)
BIAS_DEG_S = 0.2


def add_design_parser(subparsers, parents=()) -> argparse.ArgumentParser:
    """Add the ``design`` sub-command to an ``argparse`` sub-parser collection (``parents``:
    parsers whose options it shares, e.g. the CLI's -q / -v / --json)."""
    d = subparsers.add_parser(
        "design", help="observability and Cramer-Rao bounds of an accelerometer array",
        parents=list(parents),
        description="Analyse the dual-arc accelerometer array: rank of its measurement model, "
                    "observable and unobservable kinematic quantities, Cramer-Rao bounds "
                    "(specific force, rate products, the body rate from the centripetal "
                    "terms), scaling with radius and sensor count, verified suggestions, and "
                    "the posterior Cramer-Rao bound of attitude and gyro bias along a "
                    "manoeuvre beside the filter's Monte Carlo RMSE.  Writes design.txt, "
                    "design.md, design.json and figures into --out.",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    d.add_argument("--n-per-arc", type=int, default=13,
                   help="sensors per arc (default: 13, the thesis's)")
    d.add_argument("--radius-in", type=float, default=3.0,
                   help="arc radius in inches (default: 3, the thesis's)")
    d.add_argument("--noise-g", type=float, default=THESIS_NOISE_G,
                   help="accelerometer white noise per sample, g "
                        f"(default: {THESIS_NOISE_G:.5f}, the thesis's 0.000015 g^2)")
    d.add_argument("--rate-hz", type=float, default=100.0,
                   help="sample rate, Hz (default: 100)")
    d.add_argument("--duration", type=float, default=10.0,
                   help="averaging time of the bounds and length of the manoeuvre, s "
                        "(default: 10)")
    d.add_argument("--scenario", default="phase3", choices=("phase1", "phase2", "phase3"),
                   help="manoeuvre for the posterior bound (default: phase3, calm air)")
    d.add_argument("--runs", type=int, default=50,
                   help="Monte Carlo runs of the filter per aiding mode (default: 50)")
    d.add_argument("--seed", type=int, default=0, help="random seed (default: 0)")
    d.add_argument("--out", type=Path, default=Path("dualarc-design"),
                   help="output folder (default: ./dualarc-design); a folder dualarc did not "
                        "make must be empty, or given with --force")
    d.add_argument("--force", action="store_true",
                   help="write into a non-empty --out folder that dualarc did not make")
    d.add_argument("--no-plot", action="store_true", help="do not write the figures")
    d.add_argument("--array-rates", action="store_true",
                   help="instead: the array as a rate sensor, gyro-bias accuracy against "
                        "baseline, sensor grade, rate and duration, the filter beside the "
                        "Cramer-Rao bound, lever-arm errors (dualarc.design.array_study)")
    d.add_argument("--array-rates-runs", type=int, default=20,
                   help="Monte Carlo runs per filter cell of --array-rates (default: 20)")
    d.add_argument("--array-rates-full", action="store_true",
                   help="with --array-rates: the full grid (every radius in the filter "
                        "Monte Carlo; about a minute on 2 cores)")
    return d


def _inf(x: float) -> float | None:
    return None if not np.isfinite(x) else float(x)


@dataclass(frozen=True)
class ReportSettings:
    """What :func:`design_report` analyses (SI; the defaults are ``dualarc design``'s): the
    thesis's dual arc of ``n_per_arc`` (13) sensors per arc and ``radius`` (m, 3 in), each
    accelerometer's white noise ``noise`` (m/s^2, the thesis's 0.0039 g) sampled at
    ``rate_hz`` (Hz, 100) for ``duration`` (s, 10); the posterior bound along the manoeuvre
    ``scenario`` (``"phase3"``) beside ``runs`` (50) Monte Carlo runs of the one filter per
    aiding mode, the generator seeded by ``seed`` (0)."""

    n_per_arc: int = 13
    radius: float = 3 * INCH
    noise: float = THESIS_NOISE_G * G0
    rate_hz: float = 100.0
    duration: float = 10.0
    scenario: str = "phase3"
    runs: int = 50
    seed: int = 0

    def __post_init__(self) -> None:
        integer("n_per_arc", self.n_per_arc, low=3)
        positive("radius", self.radius, unit="m")
        positive("noise", self.noise, unit="m/s^2")
        positive("rate_hz", self.rate_hz, unit="Hz")
        positive("duration", self.duration, unit="s")
        if not isinstance(self.scenario, str):
            raise TypeError(f"argument 'scenario' must be a scenario name; got "
                            f"{describe(self.scenario)}")
        integer("runs", self.runs, low=2)
        integer("seed", self.seed)


def design_report(settings: ReportSettings | None = None, *,
                  keep: bool = False) -> dict[str, Any]:
    """Every number of the report on ``settings`` (:class:`ReportSettings`, default its
    defaults; SI inside; ``*_deg*`` entries in degrees).  With ``keep`` the result also holds
    the objects needed for the figures under ``"_objects"``."""
    from ..sensors.array import thesis_array
    from . import observability as O

    st = ReportSettings() if settings is None else settings
    if not isinstance(st, ReportSettings):
        raise TypeError(f"argument 'settings' must be a ReportSettings; got {describe(st)}")
    n_per_arc, radius, noise, rate_hz = st.n_per_arc, st.radius, st.noise, st.rate_hz
    duration = st.duration
    arr = thesis_array(n_per_arc, radius)
    rep = O.analyse(arr, noise, rate_hz=rate_hz, duration=duration)
    out: dict[str, Any] = {
        "array": {**O.describe_array(arr), "n_per_arc": n_per_arc},
        "noise_m_s2": noise, "noise_g": noise / G0, "rate_hz": rate_hz, "duration_s": duration,
        "observability": {
            "rank": rep.rank, "unknowns": list(O.QUANTITIES),
            "observable": list(rep.observable), "unobservable": list(rep.unobservable),
            "unobservable_directions": list(rep.null_combinations),
            "observable_combinations": list(rep.observable_combinations),
            "crb_per_sample": {k: _inf(v) for k, v in rep.crb_per_sample.items()},
            "crb_after": {k: _inf(v) for k, v in rep.crb_after.items()},
            "units": dict(zip(O.QUANTITIES, O.UNITS, strict=True)),
        },
    }
    out["rate_bounds"] = _rate_bounds(arr, noise, rate_hz, duration)
    out["scaling"], sr, sc = _scaling(n_per_arc, radius, noise, rate_hz, duration)
    out["suggestions"] = _suggestions(arr, noise, rate_hz, duration)
    objects: dict[str, Any] = {"array": arr, "sweep_radius": sr, "sweep_count": sc}
    out["pcrb"] = _pcrb_section(arr, noise, rate_hz, duration, st.scenario, st.runs, st.seed,
                                objects)
    if keep:
        out["_objects"] = objects
    return out


def _rate_bounds(arr: Any, noise: float, rate_hz: float, duration: float) -> dict[str, Any]:
    """The body-rate bounds from the centripetal terms: sustained pure pitch and roll, the
    whole array and its arcs alone, and pure pitch with several rate components unknown."""
    from . import observability as O

    arcs = arr.subset(list(arr.groups["longitudinal"]) + list(arr.groups["transverse"]))
    rows = []
    for axis, name in ((1, "pitch"), (0, "roll")):
        for w in RATE_TABLE:
            om = np.zeros(3)
            om[axis] = w
            unk = (O.RATE_NAMES[axis],)
            row = {"motion": f"pure {name}", "rate_rad_s": w}
            for label, a in (("array", arr), ("arcs_only", arcs)):
                b = O.rate_crb(a, noise, om, unknown=unk, rate_hz=rate_hz, duration=duration)
                row[f"{label}_per_sample_deg_s"] = _inf(b.per_sample[unk[0]] / DEG)
                row[f"{label}_after_deg_s"] = _inf(b.after[unk[0]] / DEG)
                if label == "array":
                    per = b.per_sample[unk[0]]
                    row["time_to_resolve_bias_s"] = _inf((per / (BIAS_DEG_S * DEG)) ** 2
                                                         / rate_hz)
            rows.append(row)
    sing = O.rate_crb(arr, noise, (0.0, 0.5, 0.0), unknown=("p", "q", "r"), rate_hz=rate_hz,
                      duration=duration)
    qr = O.rate_crb(arr, noise, (0.0, 0.5, 0.0), unknown=("q", "r"), rate_hz=rate_hz,
                    duration=duration)
    return {
        "note": "sustained rate, wdot = 0, f unknown, the other rate components known",
        "table": rows,
        "all_unknown_at_pure_pitch": {
            "singular": sing.singular, "singular_directions": list(sing.singular_directions),
            "per_sample_deg_s": {k: _inf(v / DEG) for k, v in sing.per_sample.items()}},
        "q_and_r_unknown_at_pure_pitch": {
            "singular": qr.singular,
            "per_sample_deg_s": {k: _inf(v / DEG) for k, v in qr.per_sample.items()},
            "after_deg_s": {k: _inf(v / DEG) for k, v in qr.after.items()}},
    }


def _scaling(n_per_arc: int, radius: float, noise: float, rate_hz: float,
             duration: float) -> tuple[dict[str, Any], Any, Any]:
    """The bound on q against the radius and the sensor count: the report's entry and the
    two sweeps (for the figure)."""
    from . import observability as O

    sr = O.sweep_radius([r * INCH for r in RADII_IN], n_per_arc=n_per_arc, sigma=noise,
                        rate_hz=rate_hz, duration=duration)
    sc = O.sweep_count(COUNTS, radius=radius, sigma=noise, rate_hz=rate_hz, duration=duration)
    slope_r = float(np.polyfit(np.log(sr["radius"]), np.log(sr["after"]), 1)[0])
    slope_n = float(np.polyfit(np.log(sc["sensors"] - 3), np.log(sc["after"]), 1)[0])
    scaling = {
        "rate_rad_s": 0.5, "motion": "pure pitch",
        "radius_in": list(RADII_IN), "radius_after_deg_s": (sr["after"] / DEG).tolist(),
        "radius_per_sample_deg_s": (sr["per_sample"] / DEG).tolist(),
        "n_per_arc": list(COUNTS), "sensors": sc["sensors"].tolist(),
        "count_after_deg_s": (sc["after"] / DEG).tolist(),
        "count_per_sample_deg_s": (sc["per_sample"] / DEG).tolist(),
        "exponent_radius": slope_r, "exponent_arc_sensors": slope_n,
        "exponent_arc_sensors_end": float(
            np.log(sc["after"][-1] / sc["after"][-2])
            / np.log((sc["sensors"][-1] - 3) / (sc["sensors"][-2] - 3))),
    }
    return scaling, sr, sc


def _suggestions(arr: Any, noise: float, rate_hz: float,
                 duration: float) -> list[dict[str, Any]]:
    """The verified suggestions (:func:`~dualarc.design.observability.suggestions`)."""
    from . import observability as O

    sugg = O.suggestions(arr, sigma=noise, rate_hz=rate_hz, duration=duration)
    return [
        {"label": s.label, "sensors_added": s.added, "rank_before": s.rank_before,
         "rank_after": s.rank_after, "verified": s.verified,
         "newly_observable": list(s.newly_observable),
         "new_combinations": list(s.new_combinations),
         "still_unobservable": list(s.still_unobservable),
         "crb_per_sample": {k: _inf(v) for k, v in s.crb_per_sample.items()},
         "crb_after": {k: _inf(v) for k, v in s.crb_after.items()}} for s in sugg]


def _pcrb_section(arr: Any, noise: float, rate_hz: float, duration: float, scenario: str,
                  runs: int, seed: int, objects: dict[str, Any]) -> dict[str, Any]:
    """The posterior bound along the manoeuvre ``scenario`` and the one filter beside it, per
    aiding mode; each mode's ``(bound, Monte Carlo)`` goes into ``objects``."""
    from ..plant.scenarios import get_scenario, run_scenario
    from ..sensors.errors import get_preset
    from . import pcrb as P

    spec = get_preset("thesis")
    spec = replace(spec, accelerometer=replace(spec.accelerometer, noise_std=noise),
                   name=f"thesis, accelerometer noise {noise / G0:.5g} g")
    sce = get_scenario(scenario).with_options(duration=duration, dt=1.0 / rate_hz)
    traj = run_scenario(sce)
    rng = np.random.default_rng(seed)
    pc: dict[str, Any] = {"scenario": sce.name, "description": sce.description,
                          "turbulence": None, "runs": runs, "seed": seed, "modes": {}}
    for mode in P.MODES:
        setup = P.PcrbSetup(array=arr, spec=spec, mode=mode)
        bound = P.attitude_pcrb(traj, setup)
        mc = P.mekf_monte_carlo(traj, setup, runs=runs, rng=rng)
        pc["modes"][mode] = P.compare(bound, mc, skip=0.0)
        pc["modes"][mode]["label"] = mc.label
        pc["modes"][mode]["rest_samples"] = mc.rest_samples
        objects[mode] = (bound, mc)
    prm = objects["gnss"][0].params
    pc["prior"] = {"attitude_deg": float(np.sqrt(np.max(prm["p0_attitude"]))) / DEG,
                   "gyro_bias_deg_s": float(np.sqrt(np.max(prm["p0_bias"]))) / DEG,
                   "velocity_m_s": float(np.sqrt(prm["p0_velocity"])),
                   "accel_bias_m_s2": prm["accel_bias_sigma"]}
    return pc


# ----------------------------------------------------------------------------------------
# rendering
# ----------------------------------------------------------------------------------------
def _fmt(x: float | None, spec: str = ".4g") -> str:
    return "unobservable" if x is None else format(x, spec)


class _Doc:
    """The lines of a report, as plain text or markdown (``md``): headings and tables."""

    def __init__(self, md: bool) -> None:
        self.md = md
        self.L: list[str] = []

    def h(self, text: str, level: int = 2) -> None:
        L = self.L
        L.append("")
        if self.md:
            L.append("#" * level + " " + text)
        else:
            L.append(text)
            L.append(("=" if level == 1 else "-") * len(text))
        L.append("")

    def table(self, head: list[str], rows: list[list[str]]) -> None:
        L = self.L
        if self.md:
            L.append("| " + " | ".join(head) + " |")
            L.append("|" + "|".join("---" for _ in head) + "|")
            L.extend("| " + " | ".join(r) + " |" for r in rows)
        else:
            wid = [max(len(head[i]), *(len(r[i]) for r in rows)) for i in range(len(head))]
            L.append("  ".join(head[i].ljust(wid[i]) for i in range(len(head))))
            L.append("  ".join("-" * w for w in wid))
            L.extend("  ".join(r[i].ljust(wid[i]) for i in range(len(head))) for r in rows)


def _lines(rep: dict[str, Any], md: bool) -> list[str]:
    """The report (:func:`design_report`) as lines of text or (``md``) markdown."""
    doc = _Doc(md)
    _title_lines(doc, rep)
    _observability_lines(doc, rep)
    _rate_bound_lines(doc, rep)
    _scaling_lines(doc, rep)
    _suggestion_lines(doc, rep)
    _pcrb_lines(doc, rep)
    doc.L.append("")
    return doc.L


def _title_lines(doc: _Doc, rep: dict[str, Any]) -> None:
    a, L = rep["array"], doc.L
    title = "Accelerometer array design report"
    if doc.md:
        L.append(f"# {title}")
    else:
        L += [title, "=" * len(title)]
    L.append("")
    groups = ", ".join(f"{k} {v}" for k, v in a["groups"].items())
    L.append(f"Array: {a['sensors']} sensors ({groups}), {a['n_per_arc']} per arc, radius "
             f"{a['radius_in']:.3g} in ({a['radius_m']:.4g} m). "
             f"Noise {rep['noise_g']:.5g} g = {rep['noise_m_s2']:.4g} m/s^2 per sample at "
             f"{rep['rate_hz']:g} Hz; bounds 'after' average {rep['duration_s']:g} s.")


def _observability_lines(doc: _Doc, rep: dict[str, Any]) -> None:
    o, L = rep["observability"], doc.L
    doc.h("Observability")
    L.append(f"Rank {o['rank']} of {len(o['unknowns'])} unknowns "
             f"[{', '.join(o['unknowns'])}].")
    L.append(f"Observable: {', '.join(o['observable']) or 'none'}.")
    L.append(f"Unobservable: {', '.join(o['unobservable']) or 'none'}.")
    if o["unobservable_directions"]:
        L.append("Unobservable directions (null space, reduced): "
                 + "; ".join(o["unobservable_directions"]) + ".")
    if {"pdot", "qdot", "rdot"} & set(o["unobservable"]):
        L.append("Angular acceleration: radial sensors are blind to it (wdot x r_i is "
                 "perpendicular to a radial axis u_i), and the centre triad sits at r = 0.")
    if "pq" in o["unobservable"]:
        L.append("pq: no sensor has a pq coefficient (r_x u_y + r_y u_x = 0 on both arcs and at "
                 "the centre), so the rate is known only up to sign, and with r = 0 the sign "
                 "of (p, q) against (p, -q) is lost.")
    L.append("")
    rows = []
    for k in o["unknowns"]:
        rows.append([k, o["units"][k], _fmt(o["crb_per_sample"][k]), _fmt(o["crb_after"][k])])
    doc.table(["quantity", "unit", "CRB per sample (1 sigma)",
               f"after {rep['duration_s']:g} s"], rows)


def _rate_bound_lines(doc: _Doc, rep: dict[str, Any]) -> None:
    rb, L = rep["rate_bounds"], doc.L
    doc.h("Body rate from the centripetal terms")
    L.append(f"Cramer-Rao bound on the rate ({rb['note']}), deg/s; 'time to 0.2 deg/s' is "
             "how long the array must average to resolve the thesis's gyro bias.")
    L.append("")
    rows = [[r["motion"], f"{r['rate_rad_s']:g}", _fmt(r["array_per_sample_deg_s"], ".3g"),
             _fmt(r["array_after_deg_s"], ".3g"), _fmt(r["arcs_only_per_sample_deg_s"], ".3g"),
             _fmt(r["arcs_only_after_deg_s"], ".3g"), _fmt(r["time_to_resolve_bias_s"], ".3g")]
            for r in rb["table"]]
    doc.table(["motion", "rate (rad/s)", "array: per sample", f"after {rep['duration_s']:g} s",
               "arcs only: per sample", f"after {rep['duration_s']:g} s",
               "time to 0.2 deg/s (s)"], rows)
    s = rb["all_unknown_at_pure_pitch"]
    L.append("")
    if s["singular"]:
        L.append("With p, q and r all unknown at pure pitch (p = r = 0) the information matrix is "
                 "singular along: " + ", ".join(s["singular_directions"])
                 + " (dy/dp involves only pq and pr, both zero there, and pq is unobservable).")
    qr = rb["q_and_r_unknown_at_pure_pitch"]
    L.append("q and r unknown (p known): q "
             f"{_fmt(qr['per_sample_deg_s']['q'], '.3g')} deg/s, r "
             f"{_fmt(qr['per_sample_deg_s']['r'], '.3g')} deg/s per sample (r through qr).")


def _scaling_lines(doc: _Doc, rep: dict[str, Any]) -> None:
    sc, L = rep["scaling"], doc.L
    doc.h("Scaling with radius and sensor count")
    L.append(f"Bound on q after {rep['duration_s']:g} s at 0.5 rad/s pure pitch. It falls as "
             f"radius^{sc['exponent_radius']:.2f} (the centripetal signal is r_d |w|^2) and, "
             f"fitted over {sc['n_per_arc'][0]}..{sc['n_per_arc'][-1]} per arc, as (arc "
             f"sensors)^{sc['exponent_arc_sensors']:.2f}, tending to -1/2 only for many sensors "
             f"(locally {sc['exponent_arc_sensors_end']:.2f} at the top of the sweep): the part "
             "of the centripetal signal that is not confounded with the specific force shrinks "
             "as an arc fills in (a radial reading's constant rate term resembles f_z through "
             "the mean of cos th_i; over a full half-circle only 1 - (2/pi)^2/(1/2) = 19% of the "
             "longitudinal arc's q^2 information survives the estimate of f_z).")
    L.append("")
    doc.table(["radius (in)", "per sample (deg/s)", f"after {rep['duration_s']:g} s (deg/s)"],
              [[f"{r:g}", f"{p:.3g}", f"{x:.3g}"] for r, p, x in
               zip(sc["radius_in"], sc["radius_per_sample_deg_s"], sc["radius_after_deg_s"],
                   strict=True)])
    L.append("")
    doc.table(["per arc", "sensors", "per sample (deg/s)",
               f"after {rep['duration_s']:g} s (deg/s)"],
              [[str(n), str(m), f"{p:.3g}", f"{x:.3g}"] for n, m, p, x in
               zip(sc["n_per_arc"], sc["sensors"], sc["count_per_sample_deg_s"],
                   sc["count_after_deg_s"], strict=True)])


def _suggestion_lines(doc: _Doc, rep: dict[str, Any]) -> None:
    doc.h("Suggestions, verified")
    doc.L.append("Each candidate was appended to the array and the design rebuilt.")
    doc.L.append("")
    rows = []
    for s in rep["suggestions"]:
        new = ", ".join(s["newly_observable"]) or (
            "combination " + "; ".join(s["new_combinations"]) if s["new_combinations"] else "-")
        crb = ", ".join(f"{k} {v:.3g}" for k, v in s["crb_per_sample"].items()
                        if v is not None) or "-"
        rows.append([s["label"], str(s["sensors_added"]),
                     f"{s['rank_before']} -> {s['rank_after']}", new, crb,
                     ", ".join(s["still_unobservable"]) or "none"])
    doc.table(["suggestion", "added", "rank", "newly observable", "CRB per sample (SI)",
               "still unobservable"], rows)


def _pcrb_lines(doc: _Doc, rep: dict[str, Any]) -> None:
    pc, L = rep["pcrb"], doc.L
    doc.h("Posterior Cramer-Rao bound along a manoeuvre, beside the filter")
    pr = pc["prior"]
    L.append(f"{pc['description']} ({pc['scenario']}, calm air, built-in plant), "
             f"{rep['duration_s']:g} s. The one filter (dualarc.estimators.filter) over "
             f"{pc['runs']} Monte Carlo logs (seed {pc['seed']}), each run started with errors "
             f"drawn from its prior ({pr['attitude_deg']:.3g} deg, "
             f"{pr['gyro_bias_deg_s']:.3g} deg/s; GNSS mode also {pr['velocity_m_s']:.3g} m/s "
             f"and {pr['accel_bias_m_s2']:.3g} m/s^2 of accelerometer bias, its 12 error "
             "states), as the bound assumes. Time-RMS of the bound and of the RMSE over the "
             "runs; ratio = RMSE / bound (1 = efficient; sampling error about "
             f"{1 / math.sqrt(2 * max(pc['runs'], 1)):.0%}).")
    for mode, c in pc["modes"].items():
        L.append("")
        L.append(f"{mode} aiding: {c['label']}")
        L.append("")
        doc.table(["state", "unit", "bound (rms)", "filter RMSE (rms)", "ratio", "bound at end",
                   "RMSE at end"], _pcrb_rows(c))


def _pcrb_rows(c: dict[str, Any]) -> list[list[str]]:
    """The rows of one aiding mode's table of the bound beside the filter."""
    rows = []
    for name, v in c["states"].items():
        unit, k = ("deg/s", 1 / DEG) if "beta" in name else (
            ("m/s", 1.0) if name.startswith("dv") else
            ("m/s^2", 1.0) if name.startswith("dba") else ("deg", 1 / DEG))
        rows.append([name, unit, f"{v['bound_rms'] * k:.4g}", f"{v['rmse_rms'] * k:.4g}",
                     f"{v['ratio']:.3f}", f"{v['bound_final'] * k:.4g}",
                     f"{v['rmse_final'] * k:.4g}"])
    for key, name in (("tilt", "tilt (gravity direction, heading excluded)"),
                      ("body_xy", "body x/y attitude (not roll/pitch: carries heading)")):
        if key not in c:
            continue
        t = c[key]
        rows.append([name, "deg", f"{t['bound_rms_deg']:.4g}", f"{t['rmse_rms_deg']:.4g}",
                     f"{t['ratio']:.3f}", f"{t['bound_final_deg']:.4g}",
                     f"{t['rmse_final_deg']:.4g}"])
    return rows


def _plots(rep: dict[str, Any], out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .pcrb import plot_pcrb

    obj = rep["_objects"]
    paths = []
    bound, mc = obj["reference"]
    paths.append(plot_pcrb(bound, mc, out / "pcrb_vs_mekf.png",
                           title=f"PCRB vs filter RMSE, {rep['pcrb']['scenario']}, reference "
                                 f"acceleration, {mc.runs} runs"))
    bound, mc = obj["gnss"]
    paths.append(plot_pcrb(bound, mc, out / "pcrb_vs_mekf_gnss.png",
                           title=f"PCRB vs filter RMSE, {rep['pcrb']['scenario']}, GNSS velocity "
                                 f"aiding, {mc.runs} runs"))
    sc = rep["scaling"]
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    ax[0].loglog(sc["radius_in"], sc["radius_after_deg_s"], "o-", label="after")
    ax[0].loglog(sc["radius_in"], sc["radius_per_sample_deg_s"], "s--", label="per sample")
    ax[0].axvline(rep["array"]["radius_in"], color="k", lw=0.6)
    ax[0].set_xlabel("arc radius (in)")
    ax[0].set_ylabel("CRB on q (deg/s)")
    ax[1].loglog(sc["sensors"], sc["count_after_deg_s"], "o-", label="after")
    ax[1].loglog(sc["sensors"], sc["count_per_sample_deg_s"], "s--", label="per sample")
    ax[1].axvline(rep["array"]["sensors"], color="k", lw=0.6)
    ax[1].set_xlabel("sensors (2 arcs + centre triad)")
    for a in ax:
        a.axhline(BIAS_DEG_S, color="C3", lw=0.8, ls=":", label="0.2 deg/s bias")
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=8)
    fig.suptitle(f"Cramer-Rao bound on the pitch rate at 0.5 rad/s sustained, "
                 f"after {rep['duration_s']:g} s at {rep['rate_hz']:g} Hz", fontsize=9)
    fig.tight_layout()
    p = out / "crb_scaling.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    paths.append(p)
    return paths


#: Valid ranges of the numeric options (the bounds' numerics and the flight simulation):
#: below about 1e-8 g of noise the posterior bound's matrices are numerically singular (it
#: returned NaN at 1e-9 g) and the filter divides by zero; below about 4 Hz the simulated
#: aircraft's integration diverges (it did at 3 Hz), so 10 Hz is the floor.
NOISE_G_RANGE = (1e-6, 1.0)
#: The smallest arc radius --radius-in accepts (inches); the largest is the radius limit of
#: config files, :data:`dualarc.validation.CONFIG_RANGES` ``radius`` (m).
RADIUS_IN_MIN = 0.1
RATE_HZ_RANGE = (10.0, 2000.0)


def radius_in_range() -> tuple[float, float]:
    """The arc radii --radius-in accepts, in inches: :data:`RADIUS_IN_MIN` to the radius limit
    of config files."""
    from ..validation import CONFIG_RANGES

    return RADIUS_IN_MIN, CONFIG_RANGES["radius"][1] / INCH


def _check_args(args: argparse.Namespace) -> str | None:
    """The first problem with the options, as a message naming the flag, or None."""
    def finite(x: float) -> bool:
        return math.isfinite(x)

    if args.n_per_arc < 2:
        return f"--n-per-arc must be at least 2; got {args.n_per_arc}"
    lo, hi = radius_in_range()
    if not (finite(args.radius_in) and lo <= args.radius_in <= hi):
        return (f"--radius-in must be between {lo:g} and {hi:.4g} inches ({lo:g} in to "
                f"{hi * INCH:g} m, the radius limit of config files); got {args.radius_in:g}")
    lo, hi = NOISE_G_RANGE
    if not (finite(args.noise_g) and lo <= args.noise_g <= hi):
        return (f"--noise-g must be between {lo:g} and {hi:g} g per sample; got "
                f"{args.noise_g:g} (below about 1e-8 g the bounds are numerically singular; "
                f"the thesis's sensors have {THESIS_NOISE_G:.3g} g)")
    lo, hi = RATE_HZ_RANGE
    if not (finite(args.rate_hz) and lo <= args.rate_hz <= hi):
        return (f"--rate-hz must be between {lo:g} and {hi:g} Hz; got {args.rate_hz:g} (the "
                "flight simulation along which the bound is computed needs at least 10 Hz; "
                "the thesis samples at 100 Hz)")
    if not (finite(args.duration) and args.duration > 0):
        return f"--duration must be positive (seconds); got {args.duration:g}"
    samples = args.duration * args.rate_hz
    if abs(samples - round(samples)) > 1e-6 or round(samples) < 2:
        return (f"--duration must be a whole number of samples at --rate-hz {args.rate_hz:g} "
                f"(a multiple of {1 / args.rate_hz:g} s, at least 2 samples); got "
                f"{args.duration:g} s")
    if args.runs < 2:
        return f"--runs must be at least 2; got {args.runs}"
    if args.seed < 0:
        return f"--seed must be non-negative; got {args.seed}"
    return None


def _non_finite(rep: dict[str, Any]) -> list[str]:
    """The bounds of the posterior-bound section that came out NaN or infinite."""
    bad = []
    for mode, c in rep["pcrb"]["modes"].items():
        for name, v in [*c["states"].items(),
                        *((k, c[k]) for k in ("tilt", "body_xy") if k in c)]:
            for k, x in v.items():
                if k.startswith("bound") and isinstance(x, float) and not math.isfinite(x):
                    bad.append(f"{mode} {name} {k}")
    return bad


def cmd_design(args: argparse.Namespace) -> int:
    """Run ``dualarc design``; returns the exit code (0 ok, 1 failed, 2 usage)."""
    from ..outputs import OutputError, check_out, json_ready

    problem = _check_args(args)
    if problem:
        print(f"dualarc design: error: {problem}", file=sys.stderr)
        return EXIT_USAGE
    if getattr(args, "array_rates", False):
        from .array_study import cmd_array_rates

        return cmd_array_rates(args)
    try:
        check_out(args.out, force=getattr(args, "force", False))
    except OutputError as exc:
        print(f"dualarc design: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    t0 = time.perf_counter()
    rep = _analysed(args)
    if isinstance(rep, int):
        return rep
    written, note = _write_design(rep, args)
    if getattr(args, "json", False):
        data = {"command": "design", "files": [str(p) for p in written],
                "wall_s": time.perf_counter() - t0, **rep}
        print(json.dumps(json_ready(data, drop_private=True), indent=2, allow_nan=False))
        return EXIT_OK
    _print_summary(rep, args, written, note, t0)
    return EXIT_OK


def _analysed(args: argparse.Namespace) -> dict[str, Any] | int:
    """The report of the options (with its figures' objects), or the exit code when the
    analysis fails or its posterior bound is not finite (the error printed)."""
    from ..progress import Progress

    progress = Progress(not getattr(args, "quiet", False))
    try:
        with progress.phase(f"design: bounds and {args.runs} filter runs per mode",
                            estimate_s=1.0 + 0.02 * args.runs * args.duration
                            * args.rate_hz / 100.0, tick=True), np.errstate(all="ignore"):
            settings = ReportSettings(n_per_arc=args.n_per_arc, radius=args.radius_in * INCH,
                                      noise=args.noise_g * G0, rate_hz=args.rate_hz,
                                      duration=args.duration, scenario=args.scenario,
                                      runs=args.runs, seed=args.seed)
            rep = design_report(settings, keep=True)
    except (ValueError, TypeError, RuntimeError, ArithmeticError) as exc:
        print(f"dualarc design: error: the analysis failed for these settings "
              f"({type(exc).__name__}: {exc})", file=sys.stderr)
        return EXIT_ERROR
    bad = _non_finite(rep)
    if bad:
        print(f"dualarc design: error: the posterior bound is not finite for these settings "
              f"({', '.join(bad[:4])}{', ...' if len(bad) > 4 else ''}): its information "
              "matrices are numerically singular; try a larger --noise-g or a shorter "
              "--duration", file=sys.stderr)
        return EXIT_ERROR
    return rep


def _write_design(rep: dict[str, Any], args: argparse.Namespace) -> tuple[list[Path], str]:
    """Write the report and (unless ``--no-plot``) its figures into ``--out``; returns the
    paths written and a note (why the figures were skipped, or "")."""
    from ..outputs import Staging, json_ready

    out: Path = args.out
    figures: list[str] = []
    note = ""
    with Staging(out, command="design") as stage:
        stage.path("design.txt").write_text("\n".join(_lines(rep, md=False)))
        stage.path("design.md").write_text("\n".join(_lines(rep, md=True)))
        stage.path("design.json").write_text(
            json.dumps(json_ready(rep, drop_private=True), indent=2))
        if not args.no_plot:
            try:
                import matplotlib  # noqa: F401
            except ImportError:
                note = "figures skipped: matplotlib is not installed (pip install dualarc[plot])"
            else:
                figures = [p.name for p in _plots(rep, stage.folder)]
                for name in figures:
                    stage.sources[name] = ""
        stage.commit()
    return [out / n for n in ("design.txt", "design.md", "design.json", *figures)], note


def _print_summary(rep: dict[str, Any], args: argparse.Namespace, written: list[Path],
                   note: str, t0: float) -> None:
    """The command's summary on stdout: rank, the rate bound, the tilt bound beside the
    filter, the files written."""
    o = rep["observability"]
    row = next(r for r in rep["rate_bounds"]["table"]
               if r["motion"] == "pure pitch" and r["rate_rad_s"] == 0.5)
    ref = rep["pcrb"]["modes"]["reference"]["tilt"]
    print(f"dualarc design: {rep['array']['sensors']} sensors, rank {o['rank']} of "
          f"{len(o['unknowns'])}; unobservable: {', '.join(o['unobservable']) or 'none'}")
    print(f"  CRB on q at 0.5 rad/s: {row['array_per_sample_deg_s']:.3g} deg/s per sample, "
          f"{row['array_after_deg_s']:.3g} deg/s after {args.duration:g} s")
    print(f"  tilt, {rep['pcrb']['scenario']}: PCRB {ref['bound_rms_deg']:.3g} deg rms, filter "
          f"RMSE {ref['rmse_rms_deg']:.3g} deg rms ({args.runs} runs)")
    for p in written:
        print(f"  wrote {p}")
    if note:
        print(f"  {note}")
    print(f"  wall time {time.perf_counter() - t0:.1f} s")
