"""More claims of ``benchmarks/refresh_docs.py``: the figures of the documents' results tables
and sentences, each with the measurement that regenerates it (:data:`MEASURES`, :data:`CLAIMS`,
added to the registry of ``refresh_docs``).  Each measurement returns a flat dict of values in
the unit the document prints; its docstring names the command behind the figures.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

from doc_registry import NUMBER, Claim, row_claims

__all__ = ["CLAIMS", "MEASURES", "shared_data"]

DEG = math.pi / 180.0
G0 = 9.80665


def shared_data() -> Path:
    """The shared data folder (``DUALARC_SHARED_DATA``, else ``../shared/data`` beside the
    repository), as the benchmarks find it."""
    import os

    env = os.environ.get("DUALARC_SHARED_DATA")
    return Path(env) if env else (Path(__file__).resolve().parents[1] / ".." / "shared" /
                                  "data").resolve()


# --------------------------------------------------------------------------- docs/design.md
def _design() -> dict[str, float]:
    """``python -m dualarc design --runs 50`` (seed 0), timed: its ``design.json``."""
    import json
    import subprocess
    import sys
    import tempfile
    import time
    from pathlib import Path

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "dualarc", "design", "--runs", "50", "--out",
                        str(Path(tmp) / "d"), "-q"], check=True, capture_output=True)
        wall = time.perf_counter() - t0
        rep = json.loads((Path(tmp) / "d" / "design.json").read_text())
    out: dict[str, float] = {"wall_s": wall}
    o = rep["observability"]
    for q in ("f_x", "f_z", "p^2", "r^2", "pr"):
        out[f"crb/{q}"] = o["crb_per_sample"][q]
        out[f"crb_after/{q}"] = o["crb_after"][q]
        out[f"crb_mg/{q}"] = o["crb_per_sample"][q] / G0 * 1000.0
    for r in rep["rate_bounds"]["table"]:
        if r["motion"] != "pure pitch":
            continue
        w = f"{r['rate_rad_s']:g}"
        for k in ("array_per_sample_deg_s", "array_after_deg_s", "arcs_only_per_sample_deg_s",
                  "arcs_only_after_deg_s", "time_to_resolve_bias_s"):
            out[f"rate/{w}/{k}"] = r[k]
    qr = rep["rate_bounds"]["q_and_r_unknown_at_pure_pitch"]
    out["rate/r_through_qr"] = qr["per_sample_deg_s"]["r"]
    out["rate/0.1/minutes_to_resolve"] = out["rate/0.1/time_to_resolve_bias_s"] / 60.0
    sc = rep["scaling"]
    for r, x in zip(sc["radius_in"], sc["radius_after_deg_s"], strict=True):
        out[f"radius/{r:g}"] = x
    for n, m, x in zip(sc["n_per_arc"], sc["sensors"], sc["count_after_deg_s"], strict=True):
        out[f"count/{n}"] = x
        out[f"sensors/{n}"] = m
    out["exponent_arc_sensors"] = sc["exponent_arc_sensors"]
    out["exponent_arc_sensors_end"] = sc["exponent_arc_sensors_end"]
    for i, s in enumerate(rep["suggestions"]):
        out[f"suggestion/{i}/added"] = s["sensors_added"]
        out[f"suggestion/{i}/rank_before"] = s["rank_before"]
        out[f"suggestion/{i}/rank_after"] = s["rank_after"]
        for k, v in s["crb_per_sample"].items():
            out[f"suggestion/{i}/{k}"] = v
    for mode, c in rep["pcrb"]["modes"].items():
        for name, v in c["states"].items():
            k = 1.0 if name.startswith(("dv", "dba")) else 1.0 / DEG
            for stat in ("bound_rms", "rmse_rms", "bound_final", "rmse_final"):
                out[f"pcrb/{mode}/{name}/{stat}"] = v[stat] * k
            out[f"pcrb/{mode}/{name}/ratio"] = v["ratio"]
        for key in ("tilt", "body_xy"):
            for stat in ("bound_rms", "rmse_rms", "bound_final", "rmse_final"):
                out[f"pcrb/{mode}/{key}/{stat}"] = c[key][f"{stat}_deg"]
    prior = rep["pcrb"]["prior"]["accel_bias_m_s2"]
    dba = [out[f"pcrb/gnss/dba_{a}/rmse_rms"] / prior for a in "xyz"]
    out["pcrb/gnss/dba_rmse_over_prior_min"], out["pcrb/gnss/dba_rmse_over_prior_max"] = (
        min(dba), max(dba))
    bias = [out[f"pcrb/reference/dbeta_{a}/bound_final"] for a in "xyz"]
    out["pcrb/reference/bias_final_min"], out["pcrb/reference/bias_final_max"] = (
        min(bias), max(bias))
    return out


def _design_more() -> dict[str, float]:
    """The design page's other figures, from the code ``dualarc design`` runs: the
    least-squares specific force's standard deviation per axis, the GNSS bound along Phase III
    at 5 s, the efficiency test's chi-square band (99 %, Bonferroni over 6 states, M = 96)."""
    import numpy as np
    from scipy import stats

    from dualarc.design import pcrb as P
    from dualarc.plant.scenarios import get_scenario, run_scenario

    sd = np.sqrt(np.diag(P.specific_force_covariance("thesis")))
    traj = run_scenario(get_scenario("phase3").with_options(duration=10.0, dt=0.01))
    b = P.attitude_pcrb(traj, P.PcrbSetup(mode="gnss"))
    i = int(np.searchsorted(b.time, 5.0))
    euler = traj.euler[0] if traj.euler.ndim == 3 else traj.euler
    return {"sf_x": sd[0], "sf_y": sd[1], "sf_z": sd[2],
            "gnss_tilt_5s_deg": float(np.degrees(b.tilt[i])),
            "gnss_body_xy_5s_deg": float(np.degrees(b.body_xy[i])),
            "bank_5s_deg": float(np.degrees(euler[i, 0])),
            "chi2_low": stats.chi2.ppf(0.005 / 6, 96) / 96,
            "chi2_high": stats.chi2.ppf(1 - 0.005 / 6, 96) / 96}


def _pcrb_monte_carlo(runs: int, seed: int, plant: str) -> Callable[[], dict[str, float]]:
    """The bound beside the one filter over ``runs`` Monte Carlo logs of Phase III (10 s,
    calm), as ``dualarc design`` runs them (:func:`dualarc.design.pcrb.mekf_monte_carlo`), on
    the built-in plant or JSBSim's f16: per mode the range of the time-rms ratios over the
    states and of the per-state median of the filter's own sigma over the bound."""
    def measure() -> dict[str, float]:
        import numpy as np

        from dualarc.design import pcrb as P
        from dualarc.plant.scenarios import get_scenario, run_scenario

        if plant == "jsbsim":
            from dualarc.plant.jsbsim_plant import fly_jsbsim

            traj = fly_jsbsim("phase3", turbulence=None, rng=np.random.default_rng(0),
                              duration=10.0)
        else:
            traj = run_scenario(get_scenario("phase3").with_options(duration=10.0, dt=0.01))
        rng = np.random.default_rng(seed)
        out: dict[str, float] = {}
        for mode in P.MODES:
            bound = P.attitude_pcrb(traj, P.PcrbSetup(mode=mode))
            mc = P.mekf_monte_carlo(traj, P.PcrbSetup(mode=mode), runs=runs, rng=rng)
            c = P.compare(bound, mc)
            ratios = [v["ratio"] for v in c["states"].values()]
            out[f"{mode}/ratio_min"], out[f"{mode}/ratio_max"] = min(ratios), max(ratios)
            med = np.median(mc.filter_std / bound.std, axis=0)
            out[f"{mode}/cov_median_min"], out[f"{mode}/cov_median_max"] = (
                float(med.min()), float(med.max()))
            out[f"{mode}/body_xy_final_deg"] = c["body_xy"]["rmse_final_deg"]
            out[f"{mode}/body_xy_bound_final_deg"] = c["body_xy"]["bound_final_deg"]
            s = c["states"]
            if "dba_x" in s:
                out[f"{mode}/dba_ratio"] = min(s[f"dba_{a}"]["ratio"] for a in "xyz")
            if "dv_d" in s:
                out[f"{mode}/dv_d_final_over_bound"] = (s["dv_d"]["rmse_final"]
                                                        / s["dv_d"]["bound_final"])
        for stat, pick in (("cov_median_min", min), ("cov_median_max", max)):
            out[f"all/{stat}"] = pick(out[f"{m}/{stat}"] for m in P.MODES)
        g = traj.metadata.get("gravity_m_s2") if isinstance(traj.metadata, dict) else None
        if g is not None:
            out["gravity_m_s2"] = float(g)
        return out
    return measure


def _pcrb_claims() -> list[Claim]:
    """The PCRB table: per row the bound and the RMSE (time rms, then at 10 s), each over the
    row's states in order; a GNSS row is found after the table's GNSS line."""
    f = "docs/design.md"
    gnss = r"^\| GNSS velocity, 10 Hz[^\n]*\n(?:[^\n]*\n)*?"
    rows = (("reference", r"^\| gravity, true acceleration \| tilt", ("tilt",)),
            ("reference", r"^\| \| body x/y attitude", ("body_xy",)),
            ("reference", r"^\| \| yaw error", ("dalpha_z",)),
            ("reference", r"^\| \| bias x / y / z", ("dbeta_x", "dbeta_y", "dbeta_z")),
            ("gnss", r"^\| GNSS velocity, 10 Hz, 0\.1 m/s \| tilt", ("tilt",)),
            ("gnss", gnss + r"\| \| body x/y attitude", ("body_xy",)),
            ("gnss", gnss + r"\| \| bias x / y / z", ("dbeta_x", "dbeta_y", "dbeta_z")),
            ("gnss", gnss + r"\| \| velocity n / e / d", ("dv_n", "dv_e", "dv_d")),
            ("gnss", gnss + r"\| \| accelerometer bias", ("dba_x", "dba_y", "dba_z")))
    out = []
    for mode, head, states in rows:
        keys = [f"pcrb/{mode}/{s}/{stat}" for stat in ("bound_rms", "rmse_rms", "bound_final",
                                                       "rmse_final") for s in states]
        name = f"design_pcrb_{mode}_{states[0]}"
        out += [Claim(f"{name}[{i}]", f, head + r"[^|]*\|", "design", k, nth=i)
                for i, k in enumerate(keys)]
    return out


def _design_claims() -> list[Claim]:
    f = "docs/design.md"
    out = [
        *row_claims("design_crb_fxy", f, "f_x, f_y ", "design",
                    ["crb/f_x", "crb_mg/f_x", "crb_after/f_x"]),
        *row_claims("design_crb_fz", f, "f_z", "design",
                    ["crb/f_z", "crb_mg/f_z", "crb_after/f_z"]),
        *row_claims("design_crb_p2", f, "p^2, q^2", "design", ["crb/p^2", "crb_after/p^2"]),
        *row_claims("design_crb_r2", f, "r^2", "design", ["crb/r^2", "crb_after/r^2"]),
        *row_claims("design_crb_pr", f, "pr, qr", "design", ["crb/pr", "crb_after/pr"]),
    ]
    for w in ("0.1", "0.5", "1.0"):
        key = f"rate/{float(w):g}/"
        out += row_claims(f"design_rate_{w}", f, f"{w} rad/s", "design",
                          [key + "array_per_sample_deg_s", key + "array_after_deg_s",
                           key + "arcs_only_per_sample_deg_s", key + "arcs_only_after_deg_s",
                           key + "time_to_resolve_bias_s"])
    out += [Claim("design_r_through_qr", f, r"\(([\d.]*\d) deg/s per sample at q = 0.5", "design",
                  "rate/r_through_qr"),
            Claim("design_minutes_at_0.1", f, r"it would take about (\d+) minutes", "design",
                  "rate/0.1/minutes_to_resolve"),
            Claim("design_exponent", f, r"fitted exponent (-[\d.]*\d)", "design",
                  "exponent_arc_sensors"),
            Claim("design_exponent_end", f, r"locally (-[\d.]*\d) at the top", "design",
                  "exponent_arc_sensors_end"),
            Claim("design_halving_29", f, r"\n([\d.]*\d) -> [\d.]+ deg/s\)\. A 6 in", "design",
                  "count/13"),
            Claim("design_halving_101", f, r"\n[\d.]+ -> ([\d.]*\d) deg/s\)\. A 6 in", "design",
                  "count/49"),
            Claim("design_6in", f, r"A 6 in device reaches ([\d.]*\d) deg/s", "design",
                  "radius/6")]
    radii = ("1", "1.5", "2", "3", "4", "6", "9", "12")
    out += [Claim(f"design_radius[{i}]", f, r"^\| radius \(in\).*\n.*\n\| deg/s \|", "design",
                  f"radius/{r}", nth=i) for i, r in enumerate(radii)]
    counts = (3, 5, 7, 9, 13, 19, 25, 37, 49)
    out += [Claim(f"design_count_sensors[{i}]", f, r"^\| sensors per arc .*\n.*\n\| sensors \|",
                  "design", f"sensors/{n}", nth=i) for i, n in enumerate(counts)]
    out += [Claim(f"design_count[{i}]", f, r"^\| sensors per arc .*\n.*\n.*\n\| deg/s \|",
                  "design", f"count/{n}", nth=i) for i, n in enumerate(counts)]
    suggestions = (
        ("tangential sensor at every longitudinal-arc position", ["qdot"]),
        ("one tangential sensor at the middle of the longitudinal arc", ["qdot"]),
        ("tangential sensor at every transverse-arc position", ["pdot"]),
        ("one tangential sensor at the middle of the transverse arc", ["pdot"]),
        ("+y sensors at the fore and aft ends of the longitudinal arc", []),
        ("+x sensors at the two ends of the transverse arc", []),
        ("both end pairs", ["rdot"]),
        ("one tangential per arc and both end pairs", ["pdot", "qdot", "rdot", "pq"]))
    for i, (label, crbs) in enumerate(suggestions):
        base = f"suggestion/{i}/"
        out += row_claims(f"design_suggestion_{i}", f, label, "design",
                          [base + "added", base + "rank_before", base + "rank_after",
                           *(base + q for q in crbs)])
    out += [
        Claim("design_wall", f, r"design --runs 50`, ([\d.]*\d) s wall", "design", "wall_s",
              tolerance=0.4),
        Claim("design_mc_bound", f, r"\(0\.404 against ([\d.]*\d) deg/s, 400 trials",
              "design", "rate/0.5/array_after_deg_s"),
        Claim("design_sf_x", f, r"sensor-equivalents, ([\d.]*\d) /", "design_more", "sf_x"),
        Claim("design_sf_y", f, r"sensor-equivalents, [\d.]+ / ([\d.]*\d)", "design_more",
              "sf_y"),
        Claim("design_sf_z", f, r"sensor-equivalents, [\d.]+ / [\d.]+ / ([\d.]*\d)",
              "design_more", "sf_z"),
        Claim("design_rmse_over_prior_min", f, r"\(([\d.]*\d)-[\d.]+ of the prior", "design",
              "pcrb/gnss/dba_rmse_over_prior_min"),
        Claim("design_rmse_over_prior_max", f, r"\([\d.]+-([\d.]*\d) of the prior", "design",
              "pcrb/gnss/dba_rmse_over_prior_max"),
        Claim("design_gnss_tilt_rmse", f, r"GNSS tilt RMSE ([\d.]*\d) deg", "design",
              "pcrb/gnss/tilt/rmse_rms"),
        Claim("design_body_xy_10s", f, r"heading uncertainty \(([\d.]*\d) deg against", "design",
              "pcrb/reference/body_xy/bound_final"),
        Claim("design_tilt_10s", f, r"against a true tilt of\s+([\d.]*\d) deg at 10 s", "design",
              "pcrb/reference/tilt/bound_final"),
        Claim("design_bank_5s", f, r"while the aircraft is banked \((\d+) deg at 5 s",
              "design_more", "bank_5s_deg"),
        Claim("design_gnss_tilt_5s", f, r"the true tilt \(([\d.]*\d) deg at 5 s", "design_more",
              "gnss_tilt_5s_deg"),
        Claim("design_gnss_body_xy_5s", f, r"body x/y error \(([\d.]*\d) deg\)", "design_more",
              "gnss_body_xy_5s_deg"),
        Claim("design_chi2_low", f, r"Bonferroni over the states: ([\d.]*\d)-", "design_more",
              "chi2_low"),
        Claim("design_chi2_high", f, r"Bonferroni over the states: [\d.]+-([\d.]*\d)",
              "design_more", "chi2_high"),
        Claim("design_known_tilt", f, r"the tilt is ([\d.]*\d) deg after 10 s of", "design",
              "pcrb/reference/tilt/bound_final"),
        Claim("design_known_bias_min", f, r"Phase III and the bias ([\d.]*\d)-", "design",
              "pcrb/reference/bias_final_min"),
        Claim("design_known_bias_max", f, r"Phase III and the bias [\d.]+-([\d.]*\d)", "design",
              "pcrb/reference/bias_final_max"),
        Claim("design_rate_info", f, r"the section above \(([\d.]*\d) deg/s after 10 s", "design",
              "rate/0.5/array_after_deg_s"),
        Claim("design_gravity_bias_min", f, r"beside the ([\d.]*\d)-[\d.]+ deg/s that gravity",
              "design", "pcrb/reference/bias_final_min"),
        Claim("design_gravity_bias_max", f, r"beside the [\d.]+-([\d.]*\d) deg/s that gravity",
              "design", "pcrb/reference/bias_final_max"),
    ]
    for i, (mode, stat, rx) in enumerate((
            ("reference", "ratio_min", r"seed\s+1: time-rms ratios ([\d.]*\d)-"),
            ("reference", "ratio_max", r"seed\s+1: time-rms ratios [\d.]+-([\d.]*\d)"),
            ("gnss", "ratio_min", r"reference aiding, ([\d.]*\d)-[\d.]+ with GNSS over all 12"),
            ("gnss", "ratio_max", r"reference aiding, [\d.]+-([\d.]*\d) with GNSS over all 12"),
            ("all", "cov_median_min", r"\(median ratio ([\d.]*\d)-"),
            ("all", "cov_median_max", r"\(median ratio [\d.]+-([\d.]*\d);"))):
        out.append(Claim(f"design_400_{i}_{mode}_{stat}", f, rx, "design_400", f"{mode}/{stat}"))
    for i, (key, rx) in enumerate((
            ("reference/ratio_min", r"reference aiding, with time-rms ratios ([\d.]*\d)-"),
            ("reference/ratio_max", r"reference aiding, with time-rms ratios [\d.]+-([\d.]*\d)"),
            ("gnss/ratio_min", r"With\s+GNSS the ratios are ([\d.]*\d)-"),
            ("gnss/ratio_max", r"With\s+GNSS the ratios are [\d.]+-([\d.]*\d)"),
            ("gnss/dba_ratio", r"over all 12 states; the ([\d.]*\d) is the accelerometer bias"),
            ("gnss/body_xy_final_deg", r"GNSS body x/y attitude error is ([\d.]*\d)\s+deg"),
            ("gnss/body_xy_bound_final_deg", r"against the bound's ([\d.]*\d) deg, and the down"),
            ("gnss/dv_d_final_over_bound", r"down velocity error is ([\d.]*\d) times its bound"),
            ("gravity_m_s2", r"plumb-bob gravity is\s+([\d.]*\d) m/s\^2"))):
        out.append(Claim(f"design_jsbsim_{i}", f, rx, "design_jsbsim", key))
    return out + _pcrb_claims()


# --------------------------------------------------------------------------- docs/scale.md
def _bench(name: str):
    """A benchmark module of this folder, imported."""
    import importlib
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    return importlib.import_module(name)


#: Runs its arguments as a command from a small process of its own: Linux keeps a process's
#: peak resident memory (``ru_maxrss``) across ``execve``, so a benchmark started straight
#: from this process (large by then) would report this process's peak as its own.
LAUNCHER = "import subprocess, sys; sys.exit(subprocess.run(sys.argv[1:]).returncode)"


def _json_run(*argv: str) -> dict[str, Any]:
    """A benchmark run as a command, its ``--json`` output parsed; started through
    :data:`LAUNCHER`, so that its peak memory is its own."""
    import json
    import subprocess
    import sys
    from pathlib import Path

    out = subprocess.run([sys.executable, "-c", LAUNCHER, sys.executable,
                          str(Path(__file__).resolve().parent / argv[0]), *argv[1:], "--json"],
                         check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def _store() -> dict[str, float]:
    """``python benchmarks/bench_store.py`` (200 blocks of 20 runs, 1,000 flips, best of 3),
    through its own functions, and the template block's run time (ms a run)."""
    import tempfile
    import time
    from pathlib import Path

    B = _bench("bench_store")
    out: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        template = B.template_rows(Path(tmp))
        out["run_ms"] = (time.perf_counter() - t0) / B.RUNS * 1e3
        spec, blocks, rows = B.workload(template, 200)
        for fmt in ("csv", "parquet"):
            r = B.one_format(fmt, spec, blocks, rows, Path(tmp), 3, 1000)
            for k in ("block_bytes_mean", "results_csv_bytes", "write_s", "verify_s",
                      "finalise_s", "read_results_csv_s"):
                out[f"{fmt}/{k}"] = r[k]
            out[f"{fmt}/blocks_mb"] = r["blocks_bytes"] / 1e6
            for k, v in r["format_alone"].items():
                out[f"{fmt}/flips_{k}"] = v
                out[f"{fmt}/flips_{k}_pct"] = 100.0 * v / 1000
            out[f"{fmt}/store_work_s"] = r["write_s"] + r["verify_s"] + r["finalise_s"]
            if fmt == "parquet":
                out["parquet/results_parquet_mb"] = r["results_parquet_bytes"] / 1e6
                out["parquet/read_results_parquet_s"] = r["read_results_parquet_s"]
    out["size_ratio"] = out["csv/block_bytes_mean"] / out["parquet/block_bytes_mean"]
    out["runs_4000_s"] = out["run_ms"] * 4000 / 1e3
    return out


def _arc_sweeps() -> dict[str, float]:
    """``dualarc sweep arc_count --runs 100`` and ``dualarc sweep arc_radius --runs 100``
    (seed 0, 2 local processes), timed, with their trend tables (``summarise_arc_count``,
    ``summarise_arc_radius``): means and 95 % half-intervals (deg), the fitted exponents."""
    import tempfile
    import time
    from pathlib import Path

    from dualarc.scale import (
        LocalExecutor,
        arc_count,
        arc_radius,
        run_sweep,
        summarise_arc_count,
        summarise_arc_radius,
    )

    out: dict[str, float] = {}
    for name, make, summarise, x in (("count", arc_count, summarise_arc_count, "n_per_arc"),
                                     ("radius", arc_radius, summarise_arc_radius,
                                      "radius_in")):
        with tempfile.TemporaryDirectory() as tmp, LocalExecutor(2) as ex:
            t0 = time.perf_counter()
            res = run_sweep(make(runs=100, seed=0), Path(tmp) / name, executor=ex)
            out[f"{name}/wall_s"] = time.perf_counter() - t0
            table = summarise(res)
        for r in table.rows:
            at = f"{name}/{r['estimator']}/{r[x]:g}"
            for q in ("pitch", "roll"):
                m = r[f"{q}_error_mean"]
                out[f"{at}/{q}"] = m
                out[f"{at}/{q}_half"] = r[f"{q}_error_ci95_high"] - m
        for f in table.fits:
            at = f"{name}/{f['estimator']}/{f['quantity'].split('_')[0]}"
            out[f"{at}/k"] = f["exponent"]
            out[f"{at}/k_low"] = f["exponent_ci95_low"]
            out[f"{at}/k_high"] = f["exponent_ci95_high"]
    return out


def _sf_std() -> dict[str, float]:
    """The least-squares specific force's standard deviation per axis (m/s^2) for 3, 13 and
    25 sensors per arc (:func:`dualarc.design.pcrb.specific_force_covariance`)."""
    import numpy as np

    from dualarc.design.pcrb import specific_force_covariance
    from dualarc.sensors.array import thesis_array

    out = {}
    for n in (3, 13, 25):
        sd = np.sqrt(np.diag(specific_force_covariance(thesis_array(n))))
        out[f"{n}/x"], out[f"{n}/z"] = float(sd[0]), float(sd[2])
    return out


def _montecarlo(runs: int) -> Callable[[], dict[str, float]]:
    """``python benchmarks/bench_montecarlo.py --runs N --single 0 --no-sweep --json``, the
    commands of docs/scale.md's table."""
    def measure() -> dict[str, float]:
        r = _json_run("bench_montecarlo.py", "--runs", str(runs), "--single", "0", "--no-sweep")
        out = {k: float(v) for k, v in r.items() if isinstance(v, (int, float))}
        out["bytes_per_run_mb"] = r["bytes_per_run_held"] / 1e6
        out["all_held_gb"] = r["bytes_per_run_held"] * runs / 1e9
        out["serial_cpu_ms_per_run"] = r["serial_wall_s"] / runs * 1e3
        return out
    return measure


def _sweep_cold() -> dict[str, float]:
    """``dualarc sweep arc_count --quick --runs 1`` in an empty ``NUMBA_CACHE_DIR``: the
    kernels' compile times (``dualarc-compile-times.json``) and when the first block's line
    came (its progress time stamp)."""
    import json
    import os
    import re
    import subprocess
    import sys
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "NUMBA_CACHE_DIR": str(Path(tmp) / "numba")}
        err = subprocess.run([sys.executable, "-m", "dualarc", "sweep", "arc_count", "--quick",
                              "--runs", "1", "--out", str(Path(tmp) / "s")], env=env,
                             check=True, capture_output=True, text=True).stderr
        times: dict[str, float] = {}
        for f in (Path(tmp) / "numba").rglob("dualarc-compile-times.json"):
            times.update(json.loads(f.read_text()))
    first = re.search(r"^\s*([\d.]+) s  \[1/", err, flags=re.M)
    return {"filter_kernel_s": times["dualarc.estimators.filter_kernel:run"],
            "all_s": sum(times.values()), "kernels": len(times),
            "first_block_s": float(first.group(1)) if first else float("nan")}


def _sf_speed() -> dict[str, float]:
    """The least-squares specific force of 100 runs of Phase III (1001 samples each, the
    29-sensor array), best of 3 calls (s)."""
    import numpy as np

    from dualarc.estimators.specific_force import specific_force_lsq
    from dualarc.plant.scenarios import run_scenario
    from dualarc.sensors.simulate import measure

    rng = np.random.default_rng(0)
    log = measure(run_scenario("phase3", turbulence=True, rng=rng, batch=100), "thesis", rng)
    import time

    specific_force_lsq(log)
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        specific_force_lsq(log)
        best = min(best, time.perf_counter() - t0)
    return {"best_s": best}


def _trend_row(name: str, label: str, n: str, cols: list[str]) -> list[Claim]:
    """A row of the arc-count table: per column (estimator/quantity) its mean, and the
    half-interval where the column has one."""
    keys = []
    for c in cols:
        est, q, half = c.split("/")
        keys.append(f"count/{est}/{n}/{q}")
        if half == "+":
            keys.append(f"count/{est}/{n}/{q}_half")
    return row_claims(name, "docs/scale.md", label, "arc_sweeps", keys)


def _fit_row(label: str, est: str) -> list[Claim]:
    keys = [f"count/{est}/{q}/{s}" for q in ("pitch", "roll") for s in ("k", "k_low", "k_high")]
    return row_claims(f"scale_fit_{est}", "docs/scale.md", label, "arc_sweeps", keys)


def _scale_claims() -> list[Claim]:
    f = "docs/scale.md"
    cols = ["mekf_reference/pitch/+", "mekf_reference/roll/+", "mekf_gnss/pitch/+",
            "mekf_gnss/roll/+", "ekf/pitch/-", "array_signal_differencing/pitch/-"]
    out: list[Claim] = []
    for n, m in ((5, 13), (9, 21), (13, 29), (17, 37), (21, 45), (25, 53)):
        out += [c for c in _trend_row(f"scale_count_{n}", f"{n} ({m})", str(n), cols)]
    out += _fit_row("`mekf_reference`", "mekf_reference")
    out += _fit_row("`mekf_gnss`", "mekf_gnss") + _fit_row("`mekf_air_data`", "mekf_air_data")
    out += _fit_row("`mekf_none`", "mekf_none") + _fit_row("thesis `ekf`", "ekf")
    rng = {"tolerance": 0.4}
    out += [
        Claim("scale_count_wall", f, r"12 cells x 100 runs, ([\d.]*\d) s on 2 processes",
              "arc_sweeps", "count/wall_s", **rng),
        Claim("scale_radius_wall", f, r"arc_radius --runs 100` \(7 cells, ([\d.]*\d) s\)",
              "arc_sweeps", "radius/wall_s", **rng),
        Claim("scale_sf_3", f, r"geometry: ([\d.]*\d) m/s\^2 at n = 3", "sf_std", "3/x"),
        Claim("scale_sf_13", f, r"m/s\^2 at n = 3, ([\d.]*\d) at n = 13", "sf_std", "13/x"),
        Claim("scale_sf_25", f, r"at n = 13, ([\d.]*\d) at n = 25 on x", "sf_std", "25/x"),
        Claim("scale_sf_25z", f, r"on x and y; ([\d.]*\d) on z at", "sf_std", "25/z"),
        Claim("scale_ref_13", f, r"cuts its error by \d+ % \(([\d.]*\d) ->", "arc_sweeps",
              "count/mekf_reference/13/pitch"),
        Claim("scale_ref_25", f, r"->\s+([\d.]*\d) deg pitch\); going down to 5", "arc_sweeps",
              "count/mekf_reference/25/pitch"),
        Claim("scale_radius_ref_1", f, r"`mekf_reference` ([\d.]*\d) deg at 1 in", "arc_sweeps",
              "radius/mekf_reference/1/pitch"),
        Claim("scale_radius_ref_12", f, r"`mekf_reference` ([\d.]*\d) deg at 1 in", "arc_sweeps",
              "radius/mekf_reference/12/pitch"),
    ]
    out += _store_claims() + _montecarlo_claims()
    return out


def _store_claims() -> list[Claim]:
    f = "docs/scale.md"
    t = {"tolerance": 0.4}
    out = row_claims("scale_store_bytes", f, "bytes per block", "store",
                     ["csv/block_bytes_mean", "parquet/block_bytes_mean", "size_ratio"])
    out += row_claims("scale_store_all", f, "all 200 blocks", "store",
                      ["csv/blocks_mb", "parquet/blocks_mb"])
    for label, key in (("write every block", "write_s"), ("verify every block", "verify_s"),
                       ("finalise into", "finalise_s"), ("`read_table(results.csv)`",
                                                         "read_results_csv_s")):
        pattern = r"^\| " + label.replace("(", r"\(").replace(")", r"\)") + r"[^|]*\|"
        fmts = ("csv",) if key == "read_results_csv_s" else ("csv", "parquet")
        for j, fmt in enumerate(fmts):
            for k, bound in enumerate(("low", "high")):
                out.append(Claim(f"scale_store_{key}_{fmt}_{bound}", f, pattern, "store",
                                 f"{fmt}/{key}", nth=2 * j + k, bound=bound, **t))
    out.append(Claim("scale_store_results", f, r"^\| `results\.csv` \|", "store",
                     "csv/results_csv_bytes", nth=0))
    out += row_claims("scale_store_flips", f, "1,000 single-bit flips", "store",
                      ["csv/flips_refused", "csv/flips_silent", "csv/flips_unchanged",
                       "parquet/flips_refused", "parquet/flips_silent",
                       "parquet/flips_unchanged"])
    out += [
        Claim("scale_store_ratio", f, r"smaller by a factor of ([\d.]*\d);", "store",
              "size_ratio"),
        Claim("scale_store_work_low", f, r"finalise: ([\d.]*\d)-\d+ s either way", "store",
              "csv/store_work_s", bound="low", **t),
        Claim("scale_store_work_high", f, r"finalise: \d+-([\d.]*\d) s either way", "store",
              "parquet/store_work_s", bound="high", **t),
        Claim("scale_store_run_ms_low", f, r"\((\d+)-\d+ ms a run for this cell", "store",
              "run_ms", bound="low", **t),
        Claim("scale_store_run_ms_high", f, r"\(\d+-(\d+) ms a run for this cell", "store",
              "run_ms", bound="high", **t),
        Claim("scale_store_4000_low", f, r"on the same machine: (\d+)-\d+ s\)", "store",
              "runs_4000_s", bound="low", **t),
        Claim("scale_store_4000_high", f, r"on the same machine: \d+-(\d+) s\)", "store",
              "runs_4000_s", bound="high", **t),
        Claim("scale_store_csv_silent", f, r"decoded without it, (\d+) % of single-bit", "store",
              "csv/flips_silent_pct"),
        Claim("scale_store_pq_silent", f, r"flips in a CSV block and (\d+) % in a Parquet",
              "store", "parquet/flips_silent_pct"),
        Claim("scale_store_parquet_mb", f, r"`results.parquet` \(([\d.]*\d) MB for the", "store",
              "parquet/results_parquet_mb"),
        Claim("scale_store_parquet_read_low", f, r"read back in ([\d.]*\d)-", "store",
              "parquet/read_results_parquet_s", bound="low", **t),
        Claim("scale_store_parquet_read_high", f, r"read back in [\d.]+-([\d.]*\d) s", "store",
              "parquet/read_results_parquet_s", bound="high", **t),
        Claim("scale_store_csv_read_low", f, r"s against ([\d.]*\d)-[\d.]+ s for `read_table`",
              "store", "csv/read_results_csv_s", bound="low", **t),
        Claim("scale_store_csv_read_high", f, r"s against [\d.]+-([\d.]*\d) s for `read_table`",
              "store", "csv/read_results_csv_s", bound="high", **t),
    ]
    return out


def _montecarlo_claims() -> list[Claim]:
    f = "docs/scale.md"
    t = {"tolerance": 0.4}
    slow = {"tolerance": 0.4, "slow": True}
    out = []
    for i, key in enumerate(("serial_wall_s", "plant_s", "sensors_s", "filter_s",
                             "serial_runs_per_s")):
        out.append(Claim(f"scale_mc1000_{key}", f, r"^\| serial wall \(plant / sensors / "
                         r"filter\) \|", "montecarlo_1000", key, nth=i, **t))
        out.append(Claim(f"scale_mc10000_{key}", f, r"^\| serial wall \(plant / sensors / "
                         r"filter\) \|[^|]*\|", "montecarlo_10000", key, nth=i, **slow))
    out += [
        Claim("scale_mc1000_pool", f, r"^\| process pool, 2 workers \| ([\d.]*\d) s",
              "montecarlo_1000", "pool_wall_s", **t),
        Claim("scale_mc1000_speedup", f, r"^\| process pool, 2 workers \| [\d.]+ s "
              r"\(([\d.]*\d)x serial", "montecarlo_1000", "pool_speedup", **t),
        Claim("scale_mc10000_quiet_pool", f, r"on the quiet machine at `527eb59`: ([\d.]*\d) s",
              "montecarlo_10000", "pool_wall_s", **slow),
        Claim("scale_mc10000_quiet_speedup", f, r"at `527eb59`: [\d.]+ s \(([\d.]*\d)x its",
              "montecarlo_10000", "pool_speedup", **slow),
        Claim("scale_mc10000_quiet_serial", f, r"x its ([\d.]*\d) s serial\)",
              "montecarlo_10000", "serial_wall_s", **slow),
        Claim("scale_mc10000_target", f, r"met on a quiet machine \(([\d.]*\d) s\)",
              "montecarlo_10000", "pool_wall_s", **slow),
        Claim("scale_mc10000_quiet_serial2", f, r"`527eb59` \(serial ([\d.]*\d) s: plant",
              "montecarlo_10000", "serial_wall_s", **slow),
        Claim("scale_mc10000_quiet_plant", f, r"s: plant ([\d.]*\d), sensors", "montecarlo_10000",
              "plant_s", **slow),
        Claim("scale_mc10000_quiet_sensors", f, r", sensors ([\d.]*\d), filter [\d.]+ s; peak",
              "montecarlo_10000", "sensors_s", **slow),
        Claim("scale_mc10000_quiet_filter", f, r", filter ([\d.]*\d) s; peak RSS",
              "montecarlo_10000", "filter_s", **slow),
        Claim("scale_mc10000_quiet_rss", f, r"s; peak RSS ([\d.]*\d) /", "montecarlo_10000",
              "serial_peak_rss_gb", tolerance=0.2, slow=True),
        Claim("scale_mc10000_quiet_rss_worker", f, r"s; peak RSS [\d.]+ / ([\d.]*\d)",
              "montecarlo_10000", "pool_worker_peak_rss_gb", tolerance=0.2, slow=True),
        Claim("scale_mc_cpu_per_run", f, r"about equal parts, (\d+) ms of CPU a run",
              "montecarlo_10000", "serial_cpu_ms_per_run", **slow),
        Claim("scale_sf_speed", f, r"one by one\):\s+([\d.]*\d) s for 100 runs", "sf_speed",
              "best_s", **t),
    ]
    for i, key in enumerate(("serial_peak_rss_gb", "pool_worker_peak_rss_gb")):
        out.append(Claim(f"scale_mc1000_{key}", f, r"^\| peak RSS, serial process",
                         "montecarlo_1000", key, nth=i, tolerance=0.2))
        out.append(Claim(f"scale_mc10000_{key}", f, r"^\| peak RSS, serial process[^|]*\|"
                         r"[^|]*\|", "montecarlo_10000", key, nth=i, tolerance=0.2, slow=True))
    out += [Claim("scale_mc1000_held", f, r"^\| histories held per run in a chunk \| "
                  r"([\d.]*\d) MB", "montecarlo_1000", "bytes_per_run_mb"),
            Claim("scale_mc1000_all", f, r"MB \(([\d.]*\d) GB if all were held at once",
                  "montecarlo_1000", "all_held_gb"),
            Claim("scale_mc10000_held", f, r"held at once\) \| ([\d.]*\d) MB",
                  "montecarlo_10000", "bytes_per_run_mb", slow=True),
            Claim("scale_mc10000_all", f, r"MB \(([\d.]*\d) GB if all were held\)",
                  "montecarlo_10000", "all_held_gb", slow=True)]
    cold = {"slow": True, "tolerance": 0.5}
    out += [Claim("scale_cold_filter", f, r"The filter kernel took ([\d.]*\d) s, and the eight",
                  "sweep_cold", "filter_kernel_s", **cold),
            Claim("scale_cold_all", f, r"and the eight together ([\d.]*\d) s", "sweep_cold",
                  "all_s", **cold),
            Claim("scale_cold_first", f, r"The first block's line came at ([\d.]*\d) s",
                  "sweep_cold", "first_block_s", **cold)]
    return out


# --------------------------------------------------------------------------- docs/study.md
def _default_study() -> dict[str, float]:
    """The default study's cases (``dualarc study``: 20 runs, seed 0; the peers left out),
    on 2 processes: every row's value keyed ``estimator/phase/calm|turb/quantity/statistic``,
    and per estimator and quantity the largest over the cases (``.../all/...``)."""
    from dualarc.scale import LocalExecutor
    from dualarc.studies.feasibility import StudyConfig, run_cases

    cases = StudyConfig(runs=20, seed=0).cases(peers=())
    with LocalExecutor(2) as ex:
        results = run_cases(cases, executor=ex)
    out: dict[str, float] = {}
    for res in results:
        for r in res.rows:
            t = "turb" if r["turbulence"] else "calm"
            if r["sensors"] != "thesis":
                continue
            key = f"{r['estimator']}/{r['scenario']}/{t}/{r['quantity']}/{r['statistic']}"
            out[key] = r["value"]
            top = f"{r['estimator']}/all/{r['quantity']}/{r['statistic']}"
            out[top] = max(out.get(top, float("-inf")), r["value"])
    return out


def _study_claims() -> list[Claim]:
    f = "docs/study.md"

    def row(label: str, keys: list[str]) -> list[Claim]:
        pattern = r"^\| " + label + r"[^|]*\|"  # past the thesis's column
        name = "study_table_" + keys[0].split("/")[0] + "_" + keys[0].split("/")[-2]
        return [Claim(f"{name}[{i}]", f, pattern, "default_study", k, nth=i)
                for i, k in enumerate(keys)]

    out = [
        *row(r"4\.3 / 4\.4 \| SD array pitch / roll, max \|",
             ["array_signal_differencing/all/pitch_error/max_abs",
              "array_signal_differencing/all/roll_error/max_abs"]),
        *row(r"\(new\) \| SD array in closed loop, Phase III max \|",
             ["array_sd_closed_loop/phase3/calm/pitch_error/max_abs",
              "array_sd_closed_loop/phase3/calm/roll_error/max_abs"]),
        *row(r"4\.1 / 4\.2 \| rate-gyro array, Phase I max / mean \|",
             ["array_rate_based/phase1/calm/pitch_error/max_abs",
              "array_rate_based/phase1/calm/pitch_error/mean_abs"]),
        *row(r"4\.8 \| thesis EKF, Phase I pitch max / mean \|",
             ["ekf/phase1/calm/pitch_error/max_abs", "ekf/phase1/calm/pitch_error/mean_abs"]),
        *row(r"4\.8 \| thesis EKF, q-bias max \|",
             ["ekf/phase1/calm/pitch_rate_bias_error/max_abs"]),
        *row(r"\(new\) \| same pipeline, array reference = the filter, Phase III \|",
             ["ekf_closed_loop/phase3/calm/pitch_error/max_abs",
              "ekf_closed_loop/phase3/calm/roll_error/max_abs"]),
        *row(r"4\.37-4\.42 \| complementary filter, Phase I pitch max \|",
             ["complementary_filter/phase1/calm/pitch_error/max_abs"]),
        *row(r"4\.43 \| dead reckoning, Phase I calm, z max \|",
             ["dead_reckoning/phase1/calm/position_z_error/max_abs"]),
    ]
    out += _plant_rows()
    out.append(Claim("study_ekf_remeasured", f, r"Phase I pitch maximum\s+reads ([\d.]*\d) deg",
                     "default_study", "ekf/phase1/calm/pitch_error/max_abs"))
    stored = "stored_as_published"
    out += [Claim(f"study_stored_{i}", f, rx, stored, k) for i, (k, rx) in enumerate((
        ("confirmation/4.41", r"within 1\.5 in the search only: ([\d.]*\d)\s+on the fresh"),
        ("search/4.8", r"within a factor 1\.5 \(largest ([\d.]*\d) in the 10-run search"),
        ("confirmation/4.8", r"in the 10-run search and ([\d.]*\d) on 20\s+runs of a seed"),
        ("search/4.1", r"factor 1\.5 \(the closest ([\d.]*\d) /"),
        ("search/4.2", r"factor 1\.5 \(the closest [\d.]+ /\s+([\d.]*\d);"),
        ("search/4.13", r"Table 4\.13's largest\s+factor \((\d+)\)"),
        ("search/4.41", r"within 1\.5 in the 10-run search \(([\d.]*\d): thresholds"),
        ("search/4.39", r"in a 5-run search and is at ([\d.]*\d) with 10")))]
    for t in _AS_PUBLISHED_TABLES:
        head = (r"(?s)\| fresh seed \(20 runs\) \|.*?\n\| " + t.replace(".", r"\.")
                + r" [^|]*\|[^|]*\|[^|]*\|[^|]*\|")
        keys = [f"default/{t}"] + ([] if t in _WITHIN_1_5 else
                                   [f"unreachable/{t}", f"joint/{t}", f"rows/{t}"])
        out += [Claim(f"study_as_published_{t}[{i}]", f, head, "stored_as_published", k, nth=i)
                for i, k in enumerate(keys)]
    return out


def _jsbsim_study() -> dict[str, float]:
    """``dualarc study --plant jsbsim --runs 3``'s Phase III cases (seed 0, the peers left
    out): keys as :func:`_default_study`'s."""
    from dataclasses import replace

    from dualarc.studies.feasibility import StudyConfig, run_case

    out: dict[str, float] = {}
    for case in StudyConfig(runs=3, seed=0).cases(peers=()):
        if case.scenario != "phase3" or case.sensors != "thesis":
            continue
        for r in run_case(replace(case, plant="jsbsim")).rows:
            t = "turb" if r["turbulence"] else "calm"
            out[f"{r['estimator']}/phase3/{t}/{r['quantity']}/{r['statistic']}"] = r["value"]
    return out


def _plant_rows() -> list[Claim]:
    """docs/study.md's table of the study on both plants: Phase III mean absolute pitch /
    roll error, the built-in plant (the default study, 20 runs) and JSBSim's f16 (3 runs)."""
    out = []
    for label, est in (("SD array, TRUTH-FED", "array_signal_differencing"),
                       ("thesis EKF, TRUTH-FED", "ekf"),
                       ("thesis pipeline, closed loop", "ekf_closed_loop"),
                       ("the one filter, a = 0 (`mekf_none`)", "mekf_none"),
                       ("the one filter, air data (`mekf_air_data`)", "mekf_air_data"),
                       ("the one filter, GNSS velocity (`mekf_gnss`)", "mekf_gnss"),
                       ("the one filter, true acceleration, TRUTH-FED", "mekf_reference")):
        pattern = r"^\| " + re.escape(label) + r" \|"
        i = 0
        for measure in ("default_study", "jsbsim_study"):
            for t in ("calm", "turb"):
                for q in ("pitch", "roll"):
                    out.append(Claim(f"study_plants_{est}[{i}]", "docs/study.md", pattern,
                                     measure, f"{est}/phase3/{t}/{q}_error/mean_abs", nth=i))
                    i += 1
    return out


#: The tables the search brings within a factor 1.5 (their coverage column reads "all").
_WITHIN_1_5 = ("4.8", "4.14", "4.41")
_AS_PUBLISHED_TABLES = ("4.1", "4.2", "4.3", "4.4", "4.8", "4.9", "4.16", "4.14", "4.15",
                        "4.20", "4.21", "4.28", "4.29", "4.37", "4.38", "4.39", "4.40", "4.41",
                        "4.42", "4.43", "4.10", "4.11", "4.12", "4.13", "4.17", "4.18", "4.19",
                        "4.22", "4.23", "4.24", "4.25", "4.34", "4.35", "4.36")


# --------------------------------------------------------------------------- README.md
def _kernel_defaults() -> dict[str, float]:
    """The development machine's compile times that ``dualarc.kernels.KERNELS`` holds (s):
    the filter kernel's and the default job's (the study's kernels) together."""
    from dualarc.kernels import JOBS, KERNELS

    return {"filter": KERNELS["dualarc.estimators.filter_kernel:run"].default_s,
            "study": sum(KERNELS[n].default_s for n in JOBS["study"])}


def _suite_cold() -> dict[str, float]:
    """``python benchmarks/bench_suite.py --warm 0 --json``: the test suite on a fresh
    install (a clean clone, compiling the kernels)."""
    r = _json_run("bench_suite.py", "--warm", "0")["runs"][0]
    return {"wall_s": r["wall_s"]}


def _real_consistency() -> dict[str, float]:
    """The tilt covariance against the optical reference on the two shared BROAD trials
    (default models, from 10 s on): the share of samples (%) whose inclination error exceeds
    3 times the tilt sigma (the larger std of the north-east attitude covariance), causal with
    the accelerometer bias considered (the default), smoothed, and with the filter's own
    covariance (``accel_bias_sigma=0``, ``own_``); the median tilt sigma at rest and in
    motion, the inclination RMSE there (deg; rest: the trial's own ``movement`` marks) and
    the ratio of the two at rest; the 9-axis heading's median sigma and its RMSE (deg); how
    many samples early the reference is against the gyro (``reference_early``,
    :func:`~dualarc.sensors.timing.reference_delay` negated)."""
    import numpy as np

    from dualarc.estimators.filter import FilterConfig, estimate
    from dualarc.estimators.smoother import smooth
    from dualarc.readers import heading_rmse, inclination_error, read_broad
    from dualarc.sensors.timing import reference_delay

    out: dict[str, float] = {}
    for name, key in (("02_undisturbed_slow_rotation_B", "02"),
                      ("15_undisturbed_fast_translation_A", "15")):
        log = read_broad(shared_data() / "broad" / f"{name}.hdf5")
        out[f"{key}/reference_early"] = -reference_delay(log.gyro[0], log.reference_quaternion[0],
                                                         log.dt)[0]
        moving = np.asarray(log.truth["movement"]).reshape(-1).astype(bool)
        runs = (("", estimate(log, covariance="full")), ("smoothed_", smooth(log)),
                ("own_", estimate(log, covariance="full",
                                  config=FilterConfig(accel_bias_sigma=0.0))))
        for prefix, est in runs:
            sigma = est.tilt_sigma()
            e = inclination_error(est.quaternion[0], log.reference_quaternion[0])
            k = np.isfinite(e) & (est.time >= est.time[0] + 10.0)
            out[f"{key}/{prefix}beyond_3_sigma_pct"] = float(100.0 * np.mean(
                e[k] > 3.0 * sigma[k]))
            if prefix == "smoothed_":
                continue
            for part, m in (("rest", k & ~moving), ("moving", k & moving)):
                out[f"{key}/{prefix}sigma_{part}"] = float(np.degrees(np.median(sigma[m])))
            if prefix == "":  # the error: the same attitude with or without the bias considered
                for part, m in (("rest", k & ~moving), ("moving", k & moving)):
                    out[f"{key}/rmse_{part}"] = float(np.degrees(np.sqrt(np.mean(e[m] ** 2))))
                out[f"{key}/rest_ratio"] = out[f"{key}/sigma_rest"] / out[f"{key}/rmse_rest"]
                out[f"{key}/heading_sigma"] = float(np.degrees(np.median(np.sqrt(
                    est.navigation_covariance()[k, 2, 2]))))
                out[f"{key}/heading_rmse"] = float(np.degrees(heading_rmse(est, log)[0]))
    return out


def _broad_trials() -> dict[str, float]:
    """The two shared BROAD trials (inclination RMSE over the movement samples, deg; heading
    RMSE with the constant offset removed): the causal filter's defaults (``estimate``, with
    the magnetometer), its 6-axis run, the smoother, and the peers as
    ``benchmarks/bench_accuracy.py`` and ``bench_smoother.py`` run them."""
    import numpy as np
    import vqf

    from dualarc.estimators import peers
    from dualarc.estimators.filter import default_models, estimate
    from dualarc.estimators.smoother import smooth
    from dualarc.frames import quaternion_from_frames, vectors_from_body
    from dualarc.readers import broad_rmse, heading_rmse, read_broad
    from dualarc.sensors.timing import magnetometer_delay

    out: dict[str, float] = {}
    folder = shared_data() / "broad"
    for name, key in (("02_undisturbed_slow_rotation_B", "02"),
                      ("15_undisturbed_fast_translation_A", "15")):
        log = read_broad(folder / f"{name}.hdf5")

        def incl(q, log=log) -> float:
            return float(np.degrees(broad_rmse(q, log)))

        nine, six = estimate(log), estimate(log, *default_models(log, magnetometer=False))
        out[f"{key}/causal"], out[f"{key}/six"] = incl(nine), incl(six)
        smoothed = smooth(log)
        out[f"{key}/smoothed"] = incl(smoothed)
        out[f"{key}/heading_six"] = float(np.degrees(heading_rmse(six, log)[0]))
        out[f"{key}/heading_nine"] = float(np.degrees(heading_rmse(nine, log)[0]))
        out[f"{key}/heading_smoothed"] = float(np.degrees(heading_rmse(smoothed, log)[0]))
        delay = magnetometer_delay(log.gyro[0], log.magnetometer[0], log.dt)[0]
        out[f"{key}/mag_delay"], out[f"{key}/mag_delay_ms"] = delay, 1e3 * delay * log.dt
        for p in ("fusion", "madgwick", "mahony"):
            out[f"{key}/{p}"] = incl(peers.run_peer(p, log))
        g, a, m = (np.ascontiguousarray(vectors_from_body(x[0], "FLU"))
                   for x in (log.gyro, log.accel, log.magnetometer))
        res = vqf.VQF(log.dt).updateBatch(g, a, m)
        for q in ("6D", "9D"):
            qq = quaternion_from_frames(res[f"quat{q}"], "FLU", "ENU")[None]
            out[f"{key}/heading_vqf{q}"] = float(np.degrees(heading_rmse(qq, log)[0]))
        q9 = quaternion_from_frames(vqf.offlineVQF(g, a, m, log.dt)["quat9D"], "FLU", "ENU")
        out[f"{key}/heading_offline9D"] = float(np.degrees(heading_rmse(q9[None], log)[0]))
        causal = vqf.VQF(log.dt).updateBatch(g, a)["quat6D"]
        offline = vqf.offlineVQF(g, a, None, log.dt)["quat6D"]
        out[f"{key}/vqf"] = incl(quaternion_from_frames(causal, "FLU", "ENU")[None])
        out[f"{key}/offline_vqf"] = incl(quaternion_from_frames(offline, "FLU", "ENU")[None])
        out[f"{key}/smooth_over_offline"] = out[f"{key}/smoothed"] / out[f"{key}/offline_vqf"]
    return out


#: The 22 BROAD trials of docs/estimators.md's benchmark tables: the two shared ones and the 20
#: more whose files the dataset's public repository (github.com/dlaidig/broad) holds.  Their
#: claims run where ``DUALARC_SHARED_DATA``'s ``broad`` folder holds all 22 (skipped otherwise).
BROAD_BENCHMARK = tuple(f"{n:02d}_{name}" for n, name in (
    (2, "undisturbed_slow_rotation_B"), (3, "undisturbed_slow_rotation_C"),
    (5, "undisturbed_slow_rotation_with_breaks_B"), (7, "undisturbed_fast_rotation_B"),
    (9, "undisturbed_fast_rotation_with_breaks_B"), (10, "undisturbed_slow_translation_A"),
    (11, "undisturbed_slow_translation_B"), (12, "undisturbed_slow_translation_C"),
    (14, "undisturbed_slow_translation_with_breaks_B"), (15, "undisturbed_fast_translation_A"),
    (16, "undisturbed_fast_translation_B"), (18, "undisturbed_fast_translation_with_breaks_B"),
    (24, "disturbed_tapping_A"), (25, "disturbed_tapping_B"),
    (27, "disturbed_phone_vibration_B"), (30, "disturbed_stationary_magnet_C"),
    (31, "disturbed_stationary_magnet_D"), (32, "disturbed_attached_magnet_1cm"),
    (33, "disturbed_attached_magnet_2cm"), (34, "disturbed_attached_magnet_3cm"),
    (35, "disturbed_attached_magnet_4cm"), (36, "disturbed_attached_magnet_5cm")))
BROAD_BENCHMARK_NEEDS = tuple(f"broad/{stem}.hdf5" for stem in BROAD_BENCHMARK)


def _benchmark_files() -> list[Path]:
    folder = shared_data() / "broad"
    return [folder / f"{stem}.hdf5" for stem in BROAD_BENCHMARK]


def _smoother_table(align: bool) -> dict[str, float]:
    """:func:`bench_smoother.table` on the 22 trials of :data:`BROAD_BENCHMARK`, read back as
    printed (``"<trial>#<column>"``), with the columns' means (``mean/<column>``), how far
    ``smooth``'s mean is above ``offlineVQF``'s (``above_pct``) and on how many trials
    ``smooth`` is below it (``below``); ``align``: against the reference read at the gyro's
    times."""
    import numpy as np

    from doc_registry import md_values

    out = md_values(_bench("bench_smoother").table(_benchmark_files(), align=align))
    for i, col in enumerate(("causal", "smoothed", "vqf", "offline_vqf")):
        out[f"mean/{col}"] = float(np.mean([out[f"{s}#{i}"] for s in BROAD_BENCHMARK]))
    out["above_pct"] = 100.0 * (out["mean/smoothed"] / out["mean/offline_vqf"] - 1.0)
    out["below"] = float(sum(out[f"{s}#4"] < 1.0 for s in BROAD_BENCHMARK))
    return out


def _broad_benchmark() -> dict[str, float]:
    """``python benchmarks/bench_smoother.py`` on the 22 trials (:func:`_smoother_table`),
    and how far the forward filter's mean is from causal VQF's (``forward_vs_vqf_pct``)."""
    out = _smoother_table(align=False)
    out["forward_vs_vqf_pct"] = 100.0 * abs(out["mean/causal"] / out["mean/vqf"] - 1.0)
    return out


def _broad_benchmark_aligned() -> dict[str, float]:
    """``python benchmarks/bench_smoother.py --aligned``'s second table on the 22 trials (the
    reference read at the gyro's times; :func:`_smoother_table`)."""
    return _smoother_table(align=True)


def _broad_benchmark_zero_phase() -> dict[str, float]:
    """``python benchmarks/bench_smoother.py --zero-phase`` on the 22 trials
    (:func:`bench_smoother.zero_phase_rows`): the largest difference, as printed, of the
    cascade from ``offlineVQF`` on VQF's bias (``vqf_bias_dev``) and on ``smooth``'s or the forward
    filter's (``other_bias_dev``), of the averaged low-passes from ``smooth``
    (``average_dev``), the columns' means (``mean/<column>``), trial 15's and the ranges over
    the slow translations 10, 11, 12 and 14 (``translations/<column>/lo``, ``/hi``)."""
    import numpy as np

    rows = _bench("bench_smoother").zero_phase_rows(_benchmark_files())

    def dev(a: str, b: str) -> float:  # as the table prints them (to 0.001 deg)
        return round(max(abs(round(r[a], 3) - round(r[b], 3)) for r in rows.values()), 3)

    out = {"vqf_bias_dev": dev("cascade_vqf_bias", "offline_vqf"),
           "other_bias_dev": max(dev("cascade_smooth_bias", "offline_vqf"),
                                 dev("cascade_forward_bias", "offline_vqf")),
           "average_dev": dev("average_smooth_bias", "smooth")}
    cols = next(iter(rows.values())).keys()
    out.update({f"mean/{k}": float(np.mean([r[k] for r in rows.values()])) for k in cols})
    out.update({f"15/{k}": v for k, v in rows["15_undisturbed_fast_translation_A"].items()})
    slow = [r for stem, r in rows.items() if stem[:2] in ("10", "11", "12", "14")]
    for k in ("cascade_smooth_bias", "average_smooth_bias"):
        out[f"translations/{k}/lo"] = min(r[k] for r in slow)
        out[f"translations/{k}/hi"] = max(r[k] for r in slow)
    return out


def _broad_benchmark_consistency() -> dict[str, float]:
    """``python benchmarks/bench_real_consistency.py`` on the 22 trials: its table's mean row
    (``mean#<column>``), the largest share beyond 3 sigma and the next (``top1``, ``top2``,
    with their trials' numbers ``top1_trial``, ``top2_trial``); the reference's delay as
    how many samples early it is, least, most and mean (``delay_early_lo``, ``_hi``,
    ``_mean``; ``delay_ms`` the mean at the trials' 285.7 Hz), the largest share beyond 3
    sigma against the aligned reference (``aligned_top``, its trial ``aligned_top_trial``)
    and trial 07's RMSE as recorded and aligned (``07/rmse``, ``07/aligned_rmse``)."""
    from doc_registry import md_values

    lines = _bench("bench_real_consistency").table(_benchmark_files())
    out = md_values(lines, {f"mean of {len(BROAD_BENCHMARK)}": "mean"})
    ranked = sorted(BROAD_BENCHMARK, key=lambda s: -out[f"{s}#0"])
    for i, stem in enumerate(ranked[:2], start=1):
        out[f"top{i}"], out[f"top{i}_trial"] = out[f"{stem}#0"], float(stem[:2])
    # the reference's delay (#5, samples), beyond 3 sigma (#6) and RMSE (#7) aligned
    delays = [out[f"{s}#5"] for s in BROAD_BENCHMARK]
    out["delay_early_lo"], out["delay_early_hi"] = -max(delays), -min(delays)
    out["delay_early_mean"] = -out["mean#5"]
    out["delay_ms"] = out["delay_early_mean"] * 1e3 / 285.7142857
    worst = max(BROAD_BENCHMARK, key=lambda s: out[f"{s}#6"])
    out["aligned_top"], out["aligned_top_trial"] = out[f"{worst}#6"], float(worst[:2])
    out.update({f"07/{k}": out[f"07_undisturbed_fast_rotation_B#{i}"]
                for k, i in (("rmse", 4), ("aligned_rmse", 7))})
    return out


def _broad_benchmark_heading() -> dict[str, float]:
    """``python benchmarks/bench_accuracy.py --no-aircraft``'s heading table on the 22 trials
    (:func:`bench_accuracy.broad_heading_table`; deg, the constant offset removed): the mean
    row (``mean/<column>``), on how many trials the smoothed heading is below the causal
    one and below causal VQF 9D's (``below_causal``, ``below_vqf9D``), trial 32's row
    (``32/<column>``), and the share of magnetometer rows equal to the row before, least and
    most over the trials (``repeat_lo``, ``repeat_hi``, %), and on how many trials neither
    heading persistence test fires (``mag_quiet``: no sample of the causal default flagged
    ``F_MAG_INCONSISTENT``)."""
    import numpy as np

    from doc_registry import md_values
    from dualarc.estimators.filter import estimate
    from dualarc.estimators.models.magnetometer import F_MAG_INCONSISTENT
    from dualarc.readers import read_broad

    lines: list[str] = []
    _bench("bench_accuracy").broad_heading_table(lines, _benchmark_files())
    values = md_values(lines, {f"mean of {len(BROAD_BENCHMARK)}": "mean"})
    cols = ("six", "nine", "smoothed", "vqf6D", "vqf9D", "offline9D")
    index = (0, 1, 3, 4, 5, 6)  # the causal 9-axis cell also prints its inclination (#2)
    out: dict[str, float] = {}
    for label in (*BROAD_BENCHMARK, "mean"):
        at = (0, 1, 2, 3, 4, 5) if label == "mean" else index
        for c, i in zip(cols, at, strict=True):
            out[f"{label}/{c}"] = values[f"{label}#{i}"]
    out["below_causal"] = float(sum(out[f"{s}/smoothed"] < out[f"{s}/nine"]
                                    for s in BROAD_BENCHMARK))
    out["below_vqf9D"] = float(sum(out[f"{s}/smoothed"] < out[f"{s}/vqf9D"]
                                   for s in BROAD_BENCHMARK))
    out.update({f"32/{c}": out[f"32_disturbed_attached_magnet_1cm/{c}"] for c in cols})
    repeats, quiet = [], 0
    for f in _benchmark_files():
        log = read_broad(f)
        m = log.magnetometer[0]
        repeats.append(100.0 * float(np.mean(np.all(m[1:] == m[:-1], axis=1))))
        quiet += not np.any(estimate(log).flags[0] & F_MAG_INCONSISTENT)
    out["repeat_lo"], out["repeat_hi"] = min(repeats), max(repeats)
    out["mag_quiet"] = float(quiet)
    return out


def _broad_benchmark_rows() -> dict[str, float]:
    """``python benchmarks/bench_missing_rows.py <the 22 trials> --rows 3 10 30`` (20 places
    per trial, seed 1, the trials in :data:`BROAD_BENCHMARK`'s order as the benchmark sorts
    them): the intact trials flagged (``flagged``), the least and largest threshold
    (``threshold_lo``, ``threshold_hi``) and the blocks found at their row per size
    (``found/<rows>``, of 440)."""
    import numpy as np

    bench = _bench("bench_missing_rows")
    rng = np.random.default_rng(1)
    lines = [bench.trial(f, [3, 10, 30], 20, rng) for f in _benchmark_files()]
    thresholds = [float(re.search(r"threshold z\s+([\d.]+)", t).group(1)) for t in lines]
    out = {"flagged": float(sum("FLAGGED" in t for t in lines)),
           "threshold_lo": min(thresholds), "threshold_hi": max(thresholds)}
    for m in (3, 10, 30):
        out[f"found/{m}"] = float(sum(int(x) for t in lines
                                      for x in re.findall(rf" {m} rows: (\d+)/", t)))
    return out


#: What every claim of the 22 BROAD trials needs, and the patterns' number groups.
_BENCH_KW = {"needs": BROAD_BENCHMARK_NEEDS}
_G, _N = r"([\d.]*\d)", r"[\d.]+"


def _broad_benchmark_claims(f: str, root: Path) -> list[Claim]:
    """The figures of the 22 BROAD trials (:data:`BROAD_BENCHMARK`): docs/estimators.md's
    smoother table (its two shared rows are claimed from ``broad_trials``), the means and the
    zero-phase diagnosis below it, the real-data consistency and the heading means, and
    docs/reliability.md's missing-rows test."""
    return [*_benchmark_smoother_claims(f, root), *_benchmark_consistency_claims(f),
            *_benchmark_heading_claims(f), *_benchmark_reliability_claims()]


def _benchmark_smoother_claims(f: str, root: Path) -> list[Claim]:
    """The smoother's 22-trial table, its means, recorded and aligned, and the zero-phase
    diagnosis."""
    from doc_registry import table_claims

    kw, g, n = _BENCH_KW, _G, _N
    out = table_claims("est_broad_benchmark", f, "| trial | forward `estimate` | `smooth` | "
                       "`vqf.VQF(dt).updateBatch` | `vqf.offlineVQF` | smooth / offlineVQF |",
                       "broad_benchmark", root, rows=[s for s in BROAD_BENCHMARK
                                                      if s[:2] not in ("02", "15")], **kw)
    means = (("mean_causal", r"Means over the 22: forward " + g, "mean/causal"),
             ("mean_smoothed", r"Means over the 22: forward [\d.]+, smoothed " + g,
              "mean/smoothed"),
             ("mean_vqf", r"smoothed [\d.]+, causal `VQF\.updateBatch` " + g, "mean/vqf"),
             ("mean_offline", r"^`offlineVQF` " + g + " deg: the smoother is", "mean/offline_vqf"),
             ("above_pct", r"deg: the smoother is " + g + " % above", "above_pct"),
             ("below", r"on average and below it on (\d+)\s+of the 22 trials", "below"),
             ("dilution_mean", r"\(22-trial mean " + g + r" deg\)", "mean/smoothed"))
    out += [Claim(f"est_broad_benchmark_{name}", f, rx, "broad_benchmark", k, **kw)
            for name, rx, k in means]
    out.append(Claim("est_broad_benchmark_forward_vs_vqf", f,
                     r"the forward filter is within\s+(\d+) % of causal VQF", "broad_benchmark",
                     "forward_vs_vqf_pct", bound="high", **kw))
    aligned = (("causal", r"the 22: forward " + g + r", smoothed [\d.]+, causal VQF [\d.]+,\s+"
                 "`offlineVQF`", "mean/causal"),
               ("smoothed", r"the 22: forward [\d.]+, smoothed " + g + ", causal VQF",
                "mean/smoothed"),
               ("vqf", r"smoothed [\d.]+, causal VQF " + g + r",\s+`offlineVQF`", "mean/vqf"),
               ("offline", r"causal VQF [\d.]+,\s+`offlineVQF` " + g + " deg; the smoother",
                "mean/offline_vqf"),
               ("above_pct", r"deg; the smoother " + g + " % above", "above_pct"),
               ("below", r"% above it, below it on (\d+) of the 22", "below"))
    out += [Claim(f"est_broad_benchmark_aligned_{name}", f, rx, "broad_benchmark_aligned", k,
                  **kw) for name, rx, k in aligned]
    zero = (("vqf_bias_dev", r"RMSE on every trial to the printed " + g + " deg", "vqf_bias_dev",
             "high"),
            ("other_bias_dev", r"and within " + g + " deg on `smooth`'s bias", "other_bias_dev",
             "high"),
            *((f"cascade_mean_{b}", r"\(mean " + g + r" deg on all three biases\)",
               f"mean/cascade_{b}_bias", None) for b in ("vqf", "smooth", "forward")),
            ("average_dev", r"`smooth` on every trial, within " + g + " deg", "average_dev", None),
            ("average_mean", r"within [\d.]+ deg \(mean " + g + " against",
             "mean/average_smooth_bias", None),
            ("smooth_mean", r"\(mean [\d.]+ against `smooth`'s " + g + r"\)", "mean/smooth",
             None),
            *((f"translations_{k}_{end}", r"\(trials 10-14: " + rx, f"translations/{k}/{end}",
               None) for k, end, rx in (
                ("cascade_smooth_bias", "lo", g + "-"),
                ("cascade_smooth_bias", "hi", n + "-" + g + " for the cascade"),
                ("average_smooth_bias", "lo", n + "-" + n + " for the cascade against " + g),
                ("average_smooth_bias", "hi", n + "-" + n + " for the cascade against " + n
                 + "-" + g + " averaged"))))
    out += [Claim(f"est_broad_benchmark_zero_{name}", f, rx, "broad_benchmark_zero_phase", k,
                  bound=bound, **kw) for name, rx, k, bound in zero]
    return out


def _benchmark_consistency_claims(f: str) -> list[Claim]:
    """The real-data consistency on the 22 trials, against the reference as recorded and
    aligned to the gyro's clock."""
    kw, g = _BENCH_KW, _G
    clock = (("delay_lo", r"and between " + g + r" and [\d.]+ samples earlier on every one",
              "delay_early_lo"),
             ("delay_hi", r"and between [\d.]+ and " + g + r" samples earlier on every one",
              "delay_early_hi"),
             ("delay_mean", r"22 trials \(mean " + g + ", about", "delay_early_mean"),
             ("delay_ms", r"22 trials \(mean [\d.]+, about (\d+) ms at 285\.7 Hz", "delay_ms"),
             ("aligned_mean", r"sigmas on " + g + " % of the samples on average", "mean#6"),
             ("aligned_top", r"and on at most " + g + " %\nof any trial's", "aligned_top"),
             ("aligned_top_trial", r"of any trial's \(trial (\d+)\)", "aligned_top_trial"),
             ("rmse_mean", r"RMSE from 10 s on falls from " + g + " to", "mean#4"),
             ("aligned_rmse_mean", r"falls from [\d.]+ to " + g + " deg on average",
              "mean#7"),
             ("rmse_07", r"\(trial 07:\n" + g + " -> ", "07/rmse"),
             ("aligned_rmse_07", r"\(trial 07:\n[\d.]+ -> " + g + r"\)", "07/aligned_rmse"))
    out = [Claim(f"est_broad_benchmark_clock_{name}", f, rx, "broad_benchmark_consistency",
                 k, **kw) for name, rx, k in clock]
    cons = (("mean", r"share beyond 3 reported sigmas averages " + g + " %", "mean#0"),
            ("own", r"\(the filter's own covariance: " + g + r" %\)", "mean#1"),
            ("top1", r"fast motions, " + g + " % on trial", "top1"),
            ("top1_trial", r"fast motions, [\d.]+ % on trial (\d+)", "top1_trial"),
            ("top2", r"and " + g + r" % on trial \d+ \(fast rotation\)", "top2"),
            ("top2_trial", r"% on trial (\d+) \(fast rotation\)", "top2_trial"))
    return out + [Claim(f"est_broad_benchmark_consistency_{name}", f, rx,
                        "broad_benchmark_consistency", k, **kw) for name, rx, k in cons]


def _benchmark_heading_claims(f: str) -> list[Claim]:
    """The 9-axis heading's means on the 22 trials, and the magnetometer's repeated rows."""
    kw, g = _BENCH_KW, _G
    head = (("six", r"the mean heading RMSE is\s+" + g + " causal 6-axis", "mean/six"),
            ("nine", r"causal 6-axis, " + g + " causal with the magnetometer", "mean/nine"),
            ("smoothed", r"read as logged\), " + g + " smoothed", "mean/smoothed"),
            ("vqf6D", r"against " + g + " for causal VQF 6D", "mean/vqf6D"),
            ("vqf9D", r"^" + g + " for causal VQF 9D and", "mean/vqf9D"),
            ("offline9D", r"causal VQF 9D and " + g + " for `offlineVQF` 9D", "mean/offline9D"),
            ("below_causal", r"causal one on (\d+) of the 22 trials", "below_causal"),
            ("below_vqf9D", r"than causal VQF 9D's on (\d+)", "below_vqf9D"),
            ("32_nine", r"\(trial 32: causal " + g + " against", "32/nine"),
            ("32_vqf9D", r"against VQF 9D's " + g, "32/vqf9D"),
            ("32_smoothed", r"^smoothed " + g + r"\), whose field", "32/smoothed"),
            ("repeat_lo", r"^(\d+)-\d+ % of its samples on each of the 22", "repeat_lo"),
            ("repeat_hi", r"^\d+-(\d+) % of its samples on each of the 22", "repeat_hi"))
    return [Claim(f"est_broad_benchmark_heading_{name}", f, rx, "broad_benchmark_heading", k,
                  **kw) for name, rx, k in head]


def _benchmark_reliability_claims() -> list[Claim]:
    """docs/reliability.md's missing-rows test on the 22 trials, and the heading persistence
    tests' silence there."""
    kw, g = _BENCH_KW, _G
    rel = "docs/reliability.md"
    rows = (("threshold_lo", r"thresholds `z` " + g + "-", "threshold_lo"),
            ("threshold_hi", r"thresholds `z` [\d.]+-" + g + r"\)", "threshold_hi"),
            ("found_3", r"found at their row (\d+) of 440 times for 3 rows", "found/3"),
            ("found_10", r"for 3 rows, (\d+) of 440 for 10 rows", "found/10"),
            ("found_30", r"for 10 rows and (\d+) of 440\s+for 30 rows", "found/30"))
    out = [Claim(f"rel_broad_benchmark_rows_{name}", rel, rx, "broad_benchmark_rows", k, **kw)
           for name, rx, k in rows]
    out.append(Claim("rel_broad_benchmark_mag_quiet", rel, r"neither test fires on the (\d+) "
                     "BROAD trials", "broad_benchmark_heading", "mag_quiet", **kw))
    return out


def _readme_claims() -> list[Claim]:
    f = "README.md"
    broad = {"measure": "broad_trials", "needs": "broad"}
    return [
        Claim("readme_kernel_filter", f, r"the filter kernel ([\d.]*\d) s of the default job",
              "kernel_defaults", "filter"),
        Claim("readme_kernel_study", f, r"of the default job's ([\d.]*\d) s\)",
              "kernel_defaults", "study"),
        Claim("readme_suite_cold", f, r"--wait-quiet 60` \| ([\d.]*\d) s \| under 900 s",
              "suite_cold", "wall_s", tolerance=0.3, slow=True),
        Claim("readme_cold_cpu_d4c31bf", f, r"the cold one ([\d.]*\d) s: compiling takes",
              "default_job", "cold_cpu_s", tolerance=0.25, slow=True),
        Claim("readme_warm_cpu_d4c31bf", f, r"The warm default job uses ([\d.]*\d) s of CPU",
              "default_job", "warm_cpu_s", tolerance=0.25, slow=True),
        *[Claim(f"readme_broad_{k.replace('/', '_')}", f, rx, key=k, **broad) for k, rx in (
            ("02/causal", r"inclination RMSE of ([\d.]*\d) deg \(trial 02\)"),
            ("15/causal", r"\(trial 02\) and ([\d.]*\d) deg\s+\(trial 15\)"),
            ("02/vqf", r"`VQF\.updateBatch`\) ([\d.]*\d) and"),
            ("15/vqf", r"`VQF\.updateBatch`\) [\d.]+ and ([\d.]*\d) on the same"),
            ("02/smoothed", r"default,\s+scores ([\d.]*\d) and"),
            ("15/smoothed", r"default,\s+scores [\d.]+ and ([\d.]*\d), offline"),
            ("02/offline_vqf", r"offline VQF \(`offlineVQF`\) ([\d.]*\d) and"),
            ("15/offline_vqf", r"offline VQF \(`offlineVQF`\) [\d.]+ and ([\d.]*\d)"))],
    ]


def _readers_speed() -> dict[str, float]:
    """``python benchmarks/bench_readers.py`` (best of 3): its printed times (s)."""
    import subprocess
    import sys
    from pathlib import Path

    text = subprocess.run([sys.executable, str(Path(__file__).resolve().parent /
                                               "bench_readers.py")], check=True,
                          capture_output=True, text=True).stdout
    dataflash = re.search(r"^DataFlash.*: ([\d.]+) s \(", text, flags=re.M)
    bag = re.search(r"^ROS 2 bag.*: ([\d.]+) s$", text, flags=re.M)
    return {"dataflash_s": float(dataflash.group(1)), "bag_s": float(bag.group(1))}


def _isa() -> dict[str, float]:
    """ISA density at 20,000 ft (slug/ft^3) and the altitude (ft) where the ISA density is the
    thesis's printed 0.001496 slug/ft^3 (:func:`dualarc.plant.atmosphere.air_density`)."""
    from scipy.optimize import brentq

    from dualarc.plant.atmosphere import air_density
    from dualarc.units import FT
    from dualarc.units import SLUG_PER_FT3 as slug_ft3
    rho = air_density(20000 * FT) / slug_ft3
    h = brentq(lambda x: air_density(x * FT) / slug_ft3 - 0.001496, 0.0, 30000.0)
    return {"rho_20000": rho, "alt_0.001496": h}


def _small_claims() -> list[Claim]:
    f = "docs/sensor-log.md"
    t = {"tolerance": 0.4}
    d = "docs/thesis-deviations.md"
    return [Claim("deviations_isa_20000", d, r"by default \(([\d.]*\d) at 20,000 ft\)", "isa",
                  "rho_20000"),
            Claim("deviations_isa_alt", d, r"0\.001496 is ISA at about (\d+(?:,\d{3})*) ft",
                  "isa", "alt_0.001496", tolerance=0.05),
            Claim("deviations_isa_alt2", d, r"\(ISA at about (\d+(?:,\d{3})*) ft\) at 20,000",
                  "isa", "alt_0.001496", tolerance=0.05),
            Claim("readers_dataflash", f, r"parses every message in Python\) in ([\d.]*\d) s",
                  "readers_speed", "dataflash_s", **t),
            Claim("readers_bag", f, r"MagneticField\s+messages in ([\d.]*\d) s \(re-measured",
                  "readers_speed", "bag_s", **t)]


# --------------------------------------------------------------------------- docs/reliability.md
def _fault_table() -> dict[str, float]:
    """``python benchmarks/fault_table.py`` (every case of ``tests/fault_cases.py``): per case
    its largest tilt (and heading) error (deg), their largest ratio to the filter's sigma, the
    time of its first flag (``at t = ...``: for the bias steps the time after the step at
    30 s, for the turned field after 60 s) and the error at the case's check time; over the
    cases whose tilt error exceeds 3 sigma, the range of that ratio (``beyond/...``)."""
    import subprocess
    import sys
    from pathlib import Path

    text = subprocess.run([sys.executable, str(Path(__file__).resolve().parent /
                                               "fault_table.py")], check=True,
                          capture_output=True, text=True).stdout
    out: dict[str, float] = {}
    for line in text.splitlines()[1:]:
        name, rest = line.split(maxsplit=1)
        numbers = [float(x) for x in re.findall(r"-?\d+\.\d+", rest.split("ok (")[0]
                                                  .split("degraded (")[0])]
        out[f"{name}/tilt"], out[f"{name}/tilt_sigma"] = numbers[0], numbers[1]
        if len(numbers) >= 4:
            out[f"{name}/hdg"], out[f"{name}/hdg_sigma"] = numbers[2], numbers[3]
        first = re.search(r"at t = ([\d.]+) s\)?", rest)
        if first:
            out[f"{name}/t_first"] = float(first.group(1))
            start = 60.0 if name.startswith("mag_") else 30.0
            out[f"{name}/after_start"] = float(first.group(1)) - start
        missing = re.search(r"missing for ([\d.]+) s", rest)
        if missing:
            out[f"{name}/missing_s"] = float(missing.group(1))
        after = re.search(r"\[([\d.]+) deg at t = ", rest)
        if after:
            out[f"{name}/after"] = float(after.group(1))
    beyond = [v for k, v in out.items() if k.endswith("/tilt_sigma") and v > 3.0]
    out["beyond/tilt_sigma_min"], out["beyond/tilt_sigma_max"] = min(beyond), max(beyond)
    return out


def _memory(*argv: str) -> Callable[[], dict[str, float]]:
    """``python benchmarks/bench_memory.py ARGV``: each path's peak resident memory (MiB,
    ``ru_maxrss`` of its own process), keyed by the path (``cli-npz``, ``api-top``, ...);
    ``<path>/vm_hwm`` the process's own ``VmHWM`` (MiB, the CLI paths: ``ru_maxrss`` carries
    the benchmark's peak from writing the file), ``<path>/wall_s`` its wall time (s) and
    ``<path>/writer`` the benchmark's own ``VmHWM`` once the case's file is written (MiB)."""
    def measure() -> dict[str, float]:
        import json
        import subprocess
        import sys
        from pathlib import Path

        text = subprocess.run([sys.executable, "-c", LAUNCHER, sys.executable,
                               str(Path(__file__).resolve().parent / "bench_memory.py"), *argv],
                              check=True, capture_output=True, text=True).stdout
        rows = [json.loads(line) for line in text.splitlines() if line.startswith("{")]
        out = {r["path"]: float(r["peak_rss_mib"]) for r in rows}
        out.update({f"{r['path']}/wall_s": float(r["wall_s"]) for r in rows})
        out.update({f"{r['path']}/vm_hwm": float(r["vm_hwm_mb"]) for r in rows
                    if "vm_hwm_mb" in r})
        out.update({f"{r['path']}/vm_hwm_log": float(r["vm_hwm_log_mb"]) for r in rows
                    if "vm_hwm_log_mb" in r})
        out.update({f"{r['path']}/inputs": float(r["rss_inputs_mib"]) for r in rows
                    if "rss_inputs_mib" in r})
        out.update({f"{r['path']}/writer": float(r["writer_vm_hwm_mb"]) for r in rows
                    if "writer_vm_hwm_mb" in r})
        return out
    return measure


def _memory_claims() -> list[Claim]:
    f = "docs/reliability.md"
    kw = {"tolerance": 0.1, "slow": True}
    out = []
    # the HDF5 and ULog rows give the process's own VmHWM (ru_maxrss carries the writer's)
    for label, path in (("`dualarc estimate log.npz`", "cli-npz"),
                        ("`dualarc estimate log.csv`", "cli-csv"),
                        ("`dualarc estimate log.hdf5` (BROAD layout)", "cli-hdf5/vm_hwm"),
                        ("`dualarc estimate log.ulg` (PX4)", "cli-ulog/vm_hwm"),
                        ("API `filter.estimate_to_disk(log, folder)`", "api"),
                        ("API `filter.estimate(log)` (chunked and memory-mapped above "
                         "`LONG_LOG_SAMPLES`)", "api-estimate"),
                        ("API `dualarc.estimate(gyr, acc, rate_hz=100)` (its default: causal "
                         "and chunked above `LONG_LOG_SAMPLES`)", "api-top")):
        name = path.split("/")[0]
        out.append(Claim(f"memory_10M_{name}", f, r"^\| " + re.escape(label) + r" \|",
                         "memory_10M", path, nth=1, **kw))
    # the HDF5 row's ru_maxrss is the file's writer's peak: in the run of every path it
    # carries the CSV writer's larger one (588 MiB), so it is the two-path run's (as below)
    out += [Claim(f"memory_blocks_{path}_writer", f, rx, "memory_10M_blocks", f"{path}/writer",
                  **kw) for path, rx in (
        ("cli-hdf5", r"Writing the 10 M sample files takes the benchmark to (\d+) MiB \(HDF5\)"),
        ("cli-ulog", r"takes the benchmark to \d+ MiB \(HDF5\) and (\d+) MiB \(ULog\)"))]
    out.append(Claim("memory_blocks_cli-hdf5_table_ru_maxrss", f,
                     r"^\| `dualarc estimate log\.hdf5` \(BROAD layout\) \|[^|]*\| "
                     r"\*\*\d+ MiB\*\* \(`ru_maxrss` (\d+)\)", "memory_10M_blocks", "cli-hdf5",
                     **kw))
    wall = {"tolerance": 0.4, "slow": True}
    out += [Claim(f"memory_10M_{p}_wall", f, rx, "memory_10M", f"{p}/wall_s", **wall)
            for p, rx in (("api-top-flu", r"MiB, in\s+([\d.]*\d) s against [\d.]+ s for the"),
                          ("api-top", r"s against ([\d.]*\d) s for the body-axis call"))]
    blocks = r"Measured \(`python benchmarks/bench_memory\.py --paths cli-hdf5 cli-ulog`"
    out += [Claim(f"memory_blocks_{p.replace('/', '_')}", f, rx, "memory_10M_blocks", p,
                  **(wall if p.endswith("wall_s") else kw)) for p, rx in (
        ("cli-hdf5/vm_hwm", blocks + r"[^)]*\):\s+the\s+HDF5\s+case's\s+own\s+peak\s+(\d+)"),
        ("cli-hdf5", r"own peak\s+\d+ MiB \(`ru_maxrss` (\d+) MiB, the benchmark's own"),
        ("cli-hdf5/wall_s", r"from writing the file\), ([\d.]*\d) s; the ULog"),
        ("cli-ulog/vm_hwm", r"s; the ULog\s+case's (\d+) MiB,"),
        ("cli-ulog/wall_s", r"s; the ULog\s+case's \d+ MiB, ([\d.]*\d) s \(the wall"))]
    big = "cli-hdf5-big-chunks"
    out.append(Claim(f"memory_10M_{big}", f, r"^\| " + re.escape(
        "`dualarc estimate log.hdf5` (BROAD layout), datasets in gzip chunks of 2,097,152 "
        "rows") + r" \|", "memory_10M_big_chunks", f"{big}/vm_hwm", nth=1, **kw))
    out.append(Claim(f"memory_10M_{big}_ru_maxrss", f, r"^\| `dualarc estimate log\.hdf5` "
                     r"\(BROAD layout\), datasets in gzip chunks[^|]*\|[^|]*\| \*\*[\d,]+ "
                     r"MiB\*\* \(`ru_maxrss` ([\d,]+)\)", "memory_10M_big_chunks", big, **kw))
    out += [Claim(f"memory_10M_{big}_{k}", f, rx, "memory_10M_big_chunks", f"{big}/{k}",
                  **(wall if k == "wall_s" else kw)) for k, rx in (
        ("vm_hwm", r"2,097,152 rows, its own peak ([\d,]*\d) MiB, "),
        ("wall_s", r"2,097,152 rows, its own peak [\d,]+ MiB, ([\d.]*\d) s \(the table\)"))]
    one = "cli-hdf5-one-chunk"
    out.append(Claim(f"memory_10M_{one}", f, r"^\| " + re.escape(
        "`dualarc estimate log.hdf5` (BROAD layout), one gzip chunk per dataset, as BROAD "
        "stores its trials") + r" \|", "memory_10M_one_chunk", f"{one}/vm_hwm", nth=1, **kw))
    out.append(Claim(f"memory_10M_{one}_ru_maxrss", f, r"^\| `dualarc estimate log\.hdf5` "
                     r"\(BROAD layout\), one gzip chunk per dataset[^|]*\|[^|]*\| \*\*[\d,]+ "
                     r"MiB\*\* \(`ru_maxrss` ([\d,]+)\)", "memory_10M_one_chunk", one, **kw))
    out += [Claim(f"memory_10M_{p.replace('/', '_')}_text", f, rx, "memory_10M_one_chunk", p,
                  **(wall if p.endswith("wall_s") else kw)) for p, rx in (
        (f"{one}/vm_hwm", r"as float64\),\s+its own peak ([\d,]*\d) MiB, [\d.]+ s \(the table"),
        (f"{one}/wall_s", r"as float64\),\s+its own peak [\d,]+ MiB, ([\d.]*\d) s \(the table"),
        ("cli-hdf5/vm_hwm", r"contiguous file of the same run took\s+([\d,]*\d) MiB"),
        ("cli-hdf5/wall_s", r"contiguous file of the same run took\s+[\d,]+ MiB, ([\d.]*\d) s"))]
    flu = ('API `dualarc.estimate(gyr, acc, rate_hz=100, frame="FLU", output_frame="ENU", '
           'quaternion_order="xyzw")`')
    out.append(Claim("memory_10M_api-top-flu", f, r"^\| " + re.escape(flu) + r" \|",
                     "memory_10M", "api-top-flu", nth=1, **kw))
    out += [Claim(f"memory_10M_{p}_text", f, rx, "memory_10M", p, **kw) for p, rx in (
        ("api-top", r"The\s+peak is ([\d,]*\d) MiB \(\d+ MB\): under 1 GB"),
        ("api-top-flu", r"\(`output_quaternion\.npy`\): ([\d,]*\d) MiB, in"),
        ("api-estimate", r"of the loaded arrays\s+peaks at ([\d,]*\d) MiB, as"))]
    # the optional paths (bench_memory.py EXTRA_PATHS): the estimate's own peak (VmHWM, reset
    # once the log is built) for the array log; the process's for the others
    for label, path in (("API `filter.estimate(log, covariance=\"full\", innovations=True)`",
                         "api-full/vm_hwm"),
                        ("API `filter.estimate_to_disk(log, folder)`, a log with an "
                         "accelerometer array", "api-array/vm_hwm"),
                        ("API `filter.estimate(log)`, a log with an accelerometer array",
                         "api-array-estimate/vm_hwm")):
        name = path.split("/")[0]
        out.append(Claim(f"memory_10M_extra_{name}", f, r"^\| " + re.escape(label) + r" \|",
                         "memory_10M_extra", path, nth=1, **kw))
    out += [Claim(f"memory_10M_extra_{p.replace('/', '_')}", f, rx, "memory_10M_extra", p,
                  **kw) for p, rx in (
        ("api-array/inputs", r"array log holds ([\d,]*\d) MiB resident"),
        ("api-array/vm_hwm_log", r"building it peaks at ([\d,]*\d) MiB"))]
    one_shot = (r"^\| `dualarc estimate` one-shot \(causal\), with the plot: npz / csv / hdf5 / "
                r"ulg \|")
    out += [Claim(f"memory_2M_{p}", f, one_shot, "memory_2M", p, nth=1 + i, **kw)
            for i, p in enumerate(("cli-npz", "cli-csv", "cli-hdf5", "cli-ulog"))]
    out += [Claim(f"memory_300k_{p}", f, rx, "memory_300k", p, **kw) for p, rx in (
        ("cli-npz", r"--plot`\s+gives ([\d,]*\d) MiB \(npz\)"),
        ("cli-hdf5", r"MiB \(npz\), ([\d,]*\d) MiB \(hdf5\)"),
        ("api-top", r"MiB \(hdf5\) and ([\d,]*\d) MiB \(`dualarc\.estimate`\)"))]
    return out


def _fault_claims() -> list[Claim]:
    f = "docs/reliability.md"
    rows = (
        ("gyro_stuck/tilt", r"roll every 10 s, ([\d.]*\d) deg at its end within"),
        ("gyro_stuck/tilt_sigma", r"deg at its end within ([\d.]*\d) sigma"),
        ("gyro_stuck/after", r"sigma, ([\d.]*\d) deg 5 s later; 5 deg/s"),
        ("gyro_nan_block/tilt", r"5 % of a 20 s log: ([\d.]*\d) deg within"),
        ("gyro_nan_block/tilt_sigma", r"5 % of a 20 s log: [\d.]+ deg within ([\d.]*\d) sigma"),
        ("gyro_nan_block/after", r"sigma, ([\d.]*\d) deg 6 s after"),
        ("gyro_clipped/tilt", r"a gyro clipped at 20 deg/s found, ([\d.]*\d) deg at most"),
        ("gyro_clipped/tilt_sigma", r"deg at most within ([\d.]*\d) sigma \(`python"),
        ("bias_step_motion/tilt", r"2 deg/s step in motion ([\d.]*\d) deg"),
        ("bias_step_motion/after_start", r"step in motion [\d.]+ deg, flagged ([\d.]*\d) s"),
        ("bias_step_rest/tilt", r"after it; at rest ([\d.]*\d) deg"),
        ("bias_step_rest/after_start", r"at rest [\d.]+ deg, flagged after ([\d.]*\d) s"),
        ("bias_step_5_rest/tilt", r"5 deg/s at rest ([\d.]*\d) deg"),
        ("bias_step_5_rest/after_start", r"5 deg/s at rest [\d.]+ deg, flagged after "
                                         r"([\d.]*\d) s"),
        ("bias_ramp_rest/tilt", r"over 60 s at rest ([\d.]*\d) deg"),
        ("bias_ramp_rest/t_first", r"over 60 s at rest [\d.]+ deg, flagged at (\d+) s"),
        ("mag_turned/after_start", r"the field turned 20 deg at once in a tumble: flagged "
                                   r"(\d+) s later"),
        ("mag_turned/hdg", r"flagged \d+ s later, the heading ([\d.]*\d) deg off"),
        ("mag_turned_ramp/after_start", r"turned 20 deg over 30 s: flagged (\d+) s after"),
        ("mag_turned_ramp/hdg", r"flagged \d+ s after its start, the heading ([\d.]*\d) deg"),
        ("mag_turned_10/hdg", r"their own variance at the test's false-alarm probability: "
                              r"heading ([\d.]*\d) deg"),
        ("mag_turned_10/hdg_sigma", r"false-alarm probability: heading [\d.]+ deg, (\d+) "
                                    r"sigma, `ok`, at once"),
    )
    out = [Claim(f"faults_{k.replace('/', '_')}", f, rx, "fault_table", k) for k, rx in rows]
    # the table of the fault cases (the numbers after the row's label)
    table = (
        ("clean roll oscillation (300 s) / rest", ["clean_motion/tilt", "clean_motion/tilt_sigma",
                                                   "clean_rest/tilt", "clean_rest/tilt_sigma"]),
        ("20 gyro spikes", ["gyro_spikes/tilt"]),
        ("gyro clipped at 20 deg/s", ["gyro_clipped/tilt", "gyro_clipped/tilt_sigma"]),
        ("accelerometer sign flipped", ["accel_flipped/tilt"]),
        ("bias step 5 deg/s at rest", ["bias_step_5_rest/tilt"]),
        ("bias step 2 deg/s in motion / at rest", ["bias_step_motion/tilt", "bias_step_rest/tilt"]),
        ("bias ramp 0 -> 3 deg/s in motion / at rest", ["bias_ramp_motion/tilt",
                                                        "bias_ramp_motion/tilt_sigma",
                                                        "bias_ramp_rest/tilt"]),
        ("gyro NaN for 1 s (5 % of the log)", ["gyro_nan_block/tilt",
                                               "gyro_nan_block/tilt_sigma",
                                               "gyro_nan_block/missing_s",
                                               "gyro_nan_block/after"]),
        ("gyro frozen for 3 s", ["gyro_stuck/tilt", "gyro_stuck/tilt_sigma",
                                 "gyro_stuck/after"]),
        ("field turned 20 deg at once (norm, dip kept)", ["mag_turned/hdg"]),
        ("field turned 20 deg over 30 s (norm, dip kept)", ["mag_turned_ramp/hdg"]),
        ("field turned 10 deg at once / over 30 s (left out of the claim)",
         ["mag_turned_10/hdg", "mag_turned_10/hdg_sigma", "mag_turned_10_ramp/hdg",
          "mag_turned_10_ramp/hdg_sigma"]),
    )
    for label, keys in table:
        pattern = r"^\| " + re.escape(label) + r" \|"
        out += [Claim(f"faults_table_{keys[0].split('/')[0]}[{i}]", f, pattern, "fault_table", k,
                      nth=i) for i, k in enumerate(keys)]
    out.append(Claim("faults_table_flu", f, r"^\| FLU axes, FRD reference \| (\d+) deg",
                     "fault_table", "flu_with_reference/tilt"))
    return out


# --------------------------------------------------------------------------- docs/estimators.md
#: The aircraft table's rows: the document's label -> benchmarks/bench_accuracy.py's.
AIRCRAFT_ROWS = {
    "no aiding, aircraft regimes (default for an aircraft log without air data or GNSS)":
        "dualarc, no aiding (aircraft regimes)",
    "no aiding, generic IMU (`Gravity`, no flight regimes)": "dualarc, no aiding (generic IMU)",
    "air data (`AirData`, default without GNSS)": "dualarc, air data (default without GNSS)",
    "air-data INS with wind states (`AirDataVelocity`)": "dualarc, air-data INS with wind states",
    "GNSS velocity (default with GNSS)": "dualarc, GNSS velocity (default)",
    "TRUTH-FED: the true acceleration": "TRUTH-FED dualarc, true acceleration",
    "VQF": "vqf", "Fusion": "fusion", "Madgwick": "madgwick", "Mahony": "mahony",
    "gyro integration": "gyro-only"}


def _aircraft() -> dict[str, float]:
    """``python benchmarks/bench_accuracy.py --no-broad`` (2 runs, seed 7): the turn60 table,
    its numbers keyed by row and position (:func:`doc_registry.md_values`)."""
    from doc_registry import md_values

    lines: list[str] = []
    _bench("bench_accuracy").aircraft_table(lines, 2, 7)
    return md_values(lines)


def _gnss_aiding() -> dict[str, float]:
    """``python benchmarks/bench_gnss_aiding.py`` (seed 21, 3 runs, both plants): its rows."""
    from doc_registry import md_values

    B = _bench("bench_gnss_aiding")
    lines = [B.row(plant, scenario, turbulence, 3, 21) for plant in ("builtin", "jsbsim")
             for scenario in ("phase1", "phase2", "phase3", "turn60")
             for turbulence in (None, "severe")]
    return md_values(lines)


def _smoothing_bound() -> dict[str, float]:
    """``python benchmarks/bench_smoothing_bound.py`` (seed 0, 24 runs): its rows."""
    from doc_registry import md_values

    B = _bench("bench_smoothing_bound")
    return md_values([B.row(phase, 24, 0)[0] for phase in B.PHASES])


def _consistency(smoothed: bool) -> Callable[[], dict[str, float]]:
    """The consistency matrix of ``tests/test_consistency.py`` (12 runs, seeds 1-10, as its
    ``_case`` runs them): per case, aiding and quantity the mean of the ten time-averaged
    NEES, their range and on how many seeds it is inside its 99 % band; with ``smoothed``
    the smoother's on the same flights."""
    def measure() -> dict[str, float]:
        import numpy as np

        from dualarc.estimators import consistency as C

        cases = {"level-calm": ("none", "air-data", "gnss"),
                 "level-light": ("none", "air-data", "gnss"),
                 "turn60-calm": ("none", "air-data", "gnss"),
                 "phase3-severe": ("none", "air-data", "gnss"), "handheld": ("none",)}
        if smoothed:
            cases = {k: tuple(m for m in v
                              if m != "air-data" or k in ("phase3-severe", "turn60-calm"))
                     for k, v in cases.items() if k != "handheld"}
        out: dict[str, float] = {}
        for name, aidings in cases.items():
            for models in aidings:
                stats: dict[str, list] = {}
                for seed in range(1, 11):
                    rng = np.random.default_rng(seed)
                    kw = {"runs": 12, "models": models, "smoothed": smoothed}
                    if name.startswith("level"):
                        light = {"turbulence": "light"} if name == "level-light" else {}
                        res = C.monte_carlo(C.level_scenario(30.0), rng=rng, **light, **kw)
                    elif name == "phase3-severe":
                        res = C.monte_carlo("phase3", rng=rng, turbulence="severe", **kw)
                    elif name == "turn60-calm":
                        res = C.monte_carlo("turn60", rng=rng, **kw)
                    else:
                        r_log, r_est = rng.spawn(2)
                        res = C.monte_carlo(rng=r_est, log=C.handheld_log(12, r_log), **kw)
                    for w, v in res.summary().items():
                        stats.setdefault(w, []).append((v["nees"], v["inside"]))
                for w, vs in stats.items():
                    m = [x for x, _ in vs]
                    key = f"{name}/{models}/{w}"
                    out[f"{key}/mean"] = float(np.mean(m))
                    out[f"{key}/min"], out[f"{key}/max"] = float(min(m)), float(max(m))
                    out[f"{key}/inside"] = float(sum(bool(i) for _, i in vs))
        return out
    return measure


def _px4_default() -> dict[str, float]:
    """The PX4 sample against PX4's own estimate, the filter's defaults (its magnetometer
    included): ``attitude_metrics`` (deg)."""
    from dualarc.estimators import filter as F
    from dualarc.readers import attitude_metrics, read_px4

    log = read_px4(shared_data() / "px4" / "sample.ulg")
    return attitude_metrics(F.estimate(log), log)


def _anchored(header: str, label: str) -> str:
    """A pattern for the row ``label`` of the table whose header line is ``header``."""
    return (re.escape(header) + r"\n(?:[^\n]*\n)*?\s*\| " + re.escape(label) + r" \|")


def _consistency_claims() -> list[Claim]:
    """The two NEES matrices of docs/estimators.md: per cell the mean, the range and the
    seeds inside (the ``/10`` and any further number of a cell is not claimed)."""
    from pathlib import Path

    f = "docs/estimators.md"
    text = (Path(__file__).resolve().parents[1] / f).read_text(encoding="utf-8").split("\n")
    names = {"level flight, calm, 30 s": "level-calm",
             "level flight, light turbulence": "level-light",
             "60 deg turn, calm, 100 s": "turn60-calm", "Phase III, severe turbulence":
             "phase3-severe", "handheld tumble, 60 s": "handheld"}
    aiding = {"none": "none", "air data": "air-data", "GNSS": "gnss", "gnss": "gnss",
              "air-data": "air-data"}
    out: list[Claim] = []
    for header, whats, measure in (
            ("| case | aiding | tilt | heading | bias |", ("tilt", "heading", "bias"),
             "consistency"),
            ("| case | aiding | tilt | bias |", ("tilt", "bias"), "consistency_smoothed")):
        at = next(i for i, line in enumerate(text) if line.strip() == header)
        case = case_line = None
        for line in text[at + 2:]:
            if not line.strip().startswith("|"):
                break
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if cells[0]:
                case, case_line = names.get(cells[0], cells[0]), line.strip()
                pattern = r"^\s*" + re.escape("| " + cells[0] + " | " + cells[1] + " |")
            else:
                pattern = (re.escape(case_line) + r"\n(?:[^\n]*\n)*?\s*"
                           + re.escape("| | " + cells[1] + " |"))
            nth = 0
            for w, cell in zip(whats, cells[2:], strict=True):
                count = len(NUMBER.findall(cell))
                for i, stat in enumerate(("mean", "min", "max", "inside")):
                    out.append(Claim(f"{measure}_{case}_{aiding[cells[1]]}_{w}_{stat}", f,
                                     pattern, measure, f"{case}/{aiding[cells[1]]}/{w}/{stat}",
                                     nth=nth + i, slow=True))
                nth += count
    return out


def _gravity_alone() -> dict[str, float]:
    """Calm level flight, 60 s, 12 runs per seed, ``Gravity`` and ``CoordinatedTurn`` only
    (no rest detection), the initial errors drawn from the filter's prior
    (``consistency.monte_carlo``, as ``tests/test_consistency.py``'s gravity-alone tests):
    the time-averaged tilt and bias NEES on seed 1 and their ranges over seeds 3-7, for the
    thesis's sensors and Table 4.26's (``table-4.26``)."""
    import numpy as np

    from dualarc.estimators import consistency as C
    from dualarc.estimators.models import CoordinatedTurn, Gravity

    out: dict[str, float] = {}
    for sensors in ("thesis", "table-4.26"):
        vals = {}
        for seed in (1, 3, 4, 5, 6, 7):
            r = C.monte_carlo(C.level_scenario(60.0), rng=np.random.default_rng(seed), runs=12,
                              sensors=sensors,
                              models=lambda log: (Gravity(), CoordinatedTurn()))
            vals[seed] = (r.time_average("tilt"), r.time_average("bias"))
        out[f"{sensors}/tilt"], out[f"{sensors}/bias"] = vals[1]
        for i, what in enumerate(("tilt", "bias")):
            v = [vals[s][i] for s in (3, 4, 5, 6, 7)]
            out[f"{sensors}/{what}_lo"], out[f"{sensors}/{what}_hi"] = min(v), max(v)
    return out


def _gravity_alone_claims(f: str) -> list[Claim]:
    n = r"[\d.]+"
    g = r"([\d.]*\d)"
    spec = (
        ("tilt", r"Gravity alone, calm level flight: tilt " + g + " and", "thesis/tilt"),
        ("bias", r"calm level flight: tilt " + n + " and bias " + g + r" \(seed 1;",
         "thesis/bias"),
        ("tilt_lo", r"^\s*seeds 3-7 tilt " + g + "-", "thesis/tilt_lo"),
        ("tilt_hi", r"^\s*seeds 3-7 tilt " + n + "-" + g + ",", "thesis/tilt_hi"),
        ("bias_lo", r"^\s*seeds 3-7 tilt " + n + "-" + n + ", bias " + g + "-", "thesis/bias_lo"),
        ("bias_hi", r"^\s*seeds 3-7 tilt " + n + "-" + n + ", bias " + n + "-" + g + r"\); the",
         "thesis/bias_hi"),
        ("426_tilt", r"the low-noise sensor " + g + " and", "table-4.26/tilt"),
        ("426_bias", r"the low-noise sensor " + n + " and " + g + r" \(seeds",
         "table-4.26/bias"),
        ("426_tilt_lo", r"^\s*tilt " + g + "-" + n + ", bias " + n + "-" + n + r"\), all inside",
         "table-4.26/tilt_lo"),
        ("426_tilt_hi", r"^\s*tilt " + n + "-" + g + ", bias " + n + "-" + n + r"\), all inside",
         "table-4.26/tilt_hi"),
        ("426_bias_lo", r"^\s*tilt " + n + "-" + n + ", bias " + g + "-" + n + r"\), all inside",
         "table-4.26/bias_lo"),
        ("426_bias_hi", r"^\s*tilt " + n + "-" + n + ", bias " + n + "-" + g + r"\), all inside",
         "table-4.26/bias_hi"))
    return [Claim(f"est_gravity_alone_{name}", f, pattern, "gravity_alone", key)
            for name, pattern, key in spec]


def _rest_onset() -> dict[str, float]:
    """The calm 30-deg turn without aiding (``consistency.monte_carlo("turn30")``, 12 runs,
    the ``none`` model set with ``ZeroRate(onset_window=w)``): the time-averaged tilt NEES on
    seeds 1 and 2 with the onset test off (``w = 0``), at its default (0.1 s), and the range
    over windows of 0.05 and 0.2 s on both seeds (``tests/test_consistency.py``'s onset test)."""
    from dataclasses import replace

    import numpy as np

    from dualarc.estimators import consistency as C
    from dualarc.estimators.models import ZeroRate

    out: dict[str, float] = {}
    others = []
    for seed in (1, 2):
        for w in (0.0, 0.1, 0.05, 0.2):
            def models(log, w=w):
                return tuple(replace(m, onset_window=w) if isinstance(m, ZeroRate) else m
                             for m in C.MODEL_SETS["none"](log))

            v = C.monte_carlo("turn30", rng=np.random.default_rng(seed), runs=12,
                              models=models).time_average("tilt")
            if w in (0.0, 0.1):
                out[f"{seed}/{w:g}"] = v
            else:
                others.append(v)
    out["windows_lo"], out["windows_hi"] = min(others), max(others)
    return out


def _estimators_claims() -> list[Claim]:
    from pathlib import Path

    from doc_registry import table_claims

    root = Path(__file__).resolve().parents[1]
    f = "docs/estimators.md"
    broad = {"needs": "broad"}
    out = table_claims("est_aircraft", f, "| estimator | built-in calm | built-in severe | "
                       "JSBSim f16 calm | JSBSim severe |", "aircraft", root,
                       label_map=AIRCRAFT_ROWS)
    out += table_claims("est_gnss_aiding", f, "| case | grav F | grav S | air F | air S | "
                        "gnss F | gnss S |", "gnss_aiding", root, slow=True)
    out += _gravity_alone_claims(f)
    g, n = r"([\d.]*\d)", r"[\d.]+"
    turn = r"calm 30-deg turn without aiding: tilt NEES "
    out += [Claim(f"est_rest_onset_{k.replace('/', '_')}", f, pattern, "rest_onset", k,
                  slow=True)
            for k, pattern in (
                ("1/0", r"^\s*" + turn + g + " -> "),
                ("1/0.1", r"^\s*" + turn + n + " -> " + g + " and"),
                ("2/0", r"^\s*" + turn + n + " -> " + n + " and " + g + " -> "),
                ("2/0.1", r"^\s*" + turn + n + " -> " + n + " and " + n + " -> " + g + " on"),
                ("windows_lo", r"windows of 0\.05-0\.2 s give " + g + "-"),
                ("windows_hi", r"windows of 0\.05-0\.2 s give " + n + "-" + g + r"\)"))]
    out += table_claims("est_smoothing_bound", f, "| manoeuvre | forward RMSE | causal bound | "
                        "smoothed RMSE | smoothing bound | forward / bound | smoothed / bound |",
                        "smoothing_bound", root)
    for t, (header, keys) in enumerate((
            ("| trial | dualarc | causal VQF 2.1 6D (`updateBatch`) | Fusion | Madgwick | "
             "Mahony |", ("causal", "vqf", "fusion", "madgwick", "mahony")),
            ("| trial | dualarc causal 6-axis | dualarc causal with the magnetometer (default) "
             "| dualarc smoothed with the magnetometer (default) | causal VQF 6D | causal VQF "
             "9D | `offlineVQF` 9D |", ("heading_six", "heading_nine", "heading_smoothed",
                                        "heading_vqf6D", "heading_vqf9D",
                                        "heading_offline9D")),
            ("| trial | forward `estimate` | `smooth` | `vqf.VQF(dt).updateBatch` (causal) | "
             "`vqf.offlineVQF` |", ("causal", "smoothed", "vqf", "offline_vqf")),
            ("| trial | forward `estimate` | `smooth` | `vqf.VQF(dt).updateBatch` | "
             "`vqf.offlineVQF` | smooth / offlineVQF |",
             ("causal", "smoothed", "vqf", "offline_vqf", "smooth_over_offline")))):
        labels = ((("02 slow rotation B", "02"), ("15 fast translation A", "15"))
                  if "smooth / offlineVQF" not in header else
                  (("02_undisturbed_slow_rotation_B", "02"),
                   ("15_undisturbed_fast_translation_A", "15")))
        for label, trial in labels:
            out += [Claim(f"est_broad_table{t}_{trial}_{k}", f, _anchored(header, label),
                          "broad_trials", f"{trial}/{k}", nth=i, **broad)
                    for i, k in enumerate(keys)]
    out += _broad_benchmark_claims(f, root)
    real = "| log | the one filter, 6-axis | causal VQF | Fusion |"
    for label, trial in (("BROAD 02 slow rotation B: inclination RMSE", "02"),
                         ("BROAD 15 fast translation A", "15")):
        out += [Claim(f"est_real_{trial}_{k}", f, _anchored(real, label) + r"[^|]*\|",
                      "broad_trials", f"{trial}/{k}", nth=i, **broad)
                for i, k in enumerate(("vqf", "fusion"))]
    out += [Claim("est_px4_inclination", f, r"GNSS\): inclination ([\d.]*\d) deg RMSE",
                  "px4_default", "inclination_rmse_deg", needs="px4"),
            Claim("est_px4_heading", f, r"deg RMSE, heading ([\d.]*\d) deg \(re-measured",
                  "px4_default", "heading_rmse_deg", needs="px4"),
            Claim("est_mag_delay_02", f, r"finds ([\d.]*\d) / [\d.]+ samples on trials 02 / 15",
                  "broad_trials", "02/mag_delay", **broad),
            Claim("est_mag_delay_15", f, r"finds [\d.]+ / ([\d.]*\d) samples on trials 02 / 15",
                  "broad_trials", "15/mag_delay", **broad),
            Claim("est_mag_delay_ms_02", f, r"samples on trials 02 / 15 \(([\d.]*\d) /",
                  "broad_trials", "02/mag_delay_ms", **broad),
            Claim("est_mag_delay_ms_15", f, r"^([\d.]*\d) ms at 285\.7 Hz", "broad_trials",
                  "15/mag_delay_ms", **broad),
            *[Claim(f"est_real_consistency_{k.replace('/', '_')}", f, rx, "real_consistency",
                    k, needs="broad")
              for k, rx in (
                  ("02/own_beyond_3_sigma_pct", r"3 of its tilt sigmas on (\d+) % \(trial 02\)"),
                  ("02/reference_early", r"read ([\d.]*\d) / [\d.]+\nsamples earlier on trials 02"),
                  ("15/reference_early", r"read [\d.]+ / ([\d.]*\d)\nsamples earlier on trials 02"),
                  ("15/own_beyond_3_sigma_pct", r"and\n(\d+) % \(trial 15\) of the samples"),
                  ("02/own_sigma_rest", r"At rest its tilt sigma is ([\d.]*\d) /"),
                  ("15/own_sigma_rest", r"tilt sigma is [\d.]+ / ([\d.]*\d) deg while the error"),
                  ("02/rmse_rest", r"while the error\nis ([\d.]*\d) /"),
                  ("15/rmse_rest", r"while the error\nis [\d.]+ / ([\d.]*\d) deg"),
                  ("02/own_sigma_moving", r"deg; in motion ([\d.]*\d) /"),
                  ("15/own_sigma_moving", r"deg; in motion [\d.]+ / ([\d.]*\d) deg"),
                  ("02/rmse_moving", r"deg against ([\d.]*\d) / [\d.]+ deg\. At rest"),
                  ("15/rmse_moving", r"deg against [\d.]+ / ([\d.]*\d) deg\. At rest"),
                  ("02/beyond_3_sigma_pct", r"exceeds 3 reported sigmas on\n([\d.]+) % /"),
                  ("15/beyond_3_sigma_pct", r"sigmas on\n[\d.]+ % / ([\d.]+) % of the samples"),
                  ("02/smoothed_beyond_3_sigma_pct", r"of the samples \(([\d.]+) % /"),
                  ("15/smoothed_beyond_3_sigma_pct", r"\([\d.]+ % / ([\d.]+) % smoothed\)"),
                  ("02/sigma_rest", r"the tilt sigma at rest is ([\d.]*\d) /\n"),
                  ("15/sigma_rest", r"at rest is [\d.]+ /\n([\d.]*\d) deg: conservative"),
                  ("02/rest_ratio", r"conservative there, ([\d.]*\d) /"),
                  ("15/rest_ratio", r"conservative there, [\d.]+ / ([\d.]*\d) times"),
                  ("02/heading_sigma", r"heading sigma \(median\n([\d.]*\d) /"),
                  ("15/heading_sigma", r"\(median\n[\d.]+ / ([\d.]*\d) deg\) is already"),
                  ("02/heading_rmse", r"\(RMSE ([\d.]*\d) /"),
                  ("15/heading_rmse", r"\(RMSE [\d.]+ / ([\d.]*\d) deg\)\."))],
            Claim("est_mag_trial15", f, r"VQF's 9D \(([\d.]*\d) against", "broad_trials",
                  "15/heading_nine", **broad),
            Claim("est_vqf9_trial15", f, r"VQF's 9D \([\d.]+ against ([\d.]*\d) deg\)",
                  "broad_trials", "15/heading_vqf9D", **broad),
            Claim("est_mag_trial02", f, r"trial 02 better \(([\d.]*\d)", "broad_trials",
                  "02/heading_nine", **broad),
            Claim("est_vqf9_trial02", f, r"^against ([\d.]*\d)\)\. PX4 sample", "broad_trials",
                  "02/heading_vqf9D", **broad),
            Claim("est_nine_incl_02", f, r"give the same inclination, ([\d.]*\d) /", "broad_trials",
                  "02/causal", **broad),
            Claim("est_nine_incl_15", f, r"give the same inclination, [\d.]+ / ([\d.]*\d)\)",
                  "broad_trials", "15/causal", **broad),
            Claim("est_tie_ours", f, r"Trial 02 is a tie \(([\d.]*\d) against", "broad_trials",
                  "02/causal", **broad),
            Claim("est_tie_vqf", f, r"Trial 02 is a tie \([\d.]+ against ([\d.]*\d),",
                  "broad_trials", "02/vqf", **broad),
            Claim("est_15_ours", f, r"5 % below VQF \(([\d.]*\d)", "broad_trials", "15/causal",
                  **broad),
            Claim("est_15_vqf", f, r"^against ([\d.]*\d)\)\. Issue 20's gravity variance",
                  "broad_trials", "15/vqf", **broad)]
    return out + _consistency_claims()


# --------------------------------------------------------------------------- docs/plant.md
def _trim() -> dict[str, float]:
    """``dualarc trim --json`` with the ISA density and with the thesis's."""
    out: dict[str, float] = {}
    for density in ("isa", "thesis"):
        import json
        import subprocess
        import sys

        r = json.loads(subprocess.run([sys.executable, "-m", "dualarc", "trim", "--density",
                                       density, "--json"], check=True, capture_output=True,
                                      text=True).stdout)
        for k in ("alpha_deg", "elevator_deg", "thrust_lbf", "max_residual_accel_m_s2"):
            out[f"{density}/{k}"] = r[k]
    return out


def _jumps() -> dict[str, float]:
    """The command of docs/plant.md's jump table (Phase III, severe von Karman, L = 2500 ft,
    20 runs, seed 0, each smoothing time) and the gust w standard deviation; the consecutive
    and second differences of the specific force, severe (the default gust) and calm."""
    import numpy as np

    from dualarc.plant.scenarios import THESIS_SCALE_LENGTH, run_scenario
    from dualarc.plant.simulate import specific_force_jumps
    from dualarc.plant.turbulence import TurbulenceConfig

    out: dict[str, float] = {}
    for T in (0.0, 0.01, 0.02, 0.05, 0.1):
        cfg = TurbulenceConfig(model="von_karman", level="severe",
                               scale_length=THESIS_SCALE_LENGTH, smoothing_time=T)
        tr = run_scenario("phase3", turbulence=cfg, rng=np.random.default_rng(0), batch=20)
        m = np.linalg.norm(specific_force_jumps(tr), axis=-1)[:, 1:-1]
        key = f"{T:g}"
        out[f"{key}/rms"], out[f"{key}/max"] = float(np.sqrt(np.mean(m**2))), float(m.max())
        out[f"{key}/median_max"] = float(np.median(m.max(axis=1)))
        out[f"{key}/gust_w_std"] = float(np.std(tr.gust_velocity[..., 2]))
        if T == 0.0:
            f = tr.specific_force
            out["severe/diff_z"] = float(np.abs(np.diff(f[..., 2], axis=1)).max())
            out["severe/diff2"] = float(np.abs(np.diff(f, n=2, axis=1)).max())
    calm = run_scenario("phase3", batch=1)
    out["calm/diff_z"] = float(np.abs(np.diff(calm.specific_force[..., 2], axis=1)).max())
    out["calm/diff2"] = float(np.abs(np.diff(calm.specific_force, n=2, axis=1)).max())
    out["calm/jump"] = float(np.abs(specific_force_jumps(calm)).max())
    return out


def _peaks(traj) -> dict[str, float]:
    import numpy as np

    w = np.degrees(np.abs(traj.omega))
    e = np.degrees(np.abs(np.diff(traj.euler, axis=1)))
    return {"p": float(w[..., 0].max()), "q": float(w[..., 1].max()),
            "nz": float(traj.load_factor.max()), "dpitch": float(e[..., 1].max()),
            "droll": float(e[..., 0].max())}


def _scenarios() -> dict[str, float]:
    """The thesis manoeuvres in calm air (built-in plant and JSBSim's f16): peak rates (deg/s),
    the largest load factor (g) and change of pitch and roll in one step (deg); in severe
    turbulence over 30 seeds (built-in): the medians of the peaks and the worst load."""
    import numpy as np

    from dualarc.plant.jsbsim_plant import fly_jsbsim
    from dualarc.plant.scenarios import run_scenario

    out: dict[str, float] = {}
    for sc in ("phase1", "phase2", "phase3"):
        for k, v in _peaks(run_scenario(sc)).items():
            out[f"{sc}/{k}"] = v
        for k, v in _peaks(fly_jsbsim(sc)).items():
            out[f"jsbsim/{sc}/{k}"] = v
    from dualarc.units import FT

    peaks: dict[str, list] = {}
    for sc in ("phase1", "phase2", "phase3"):
        for seed in range(30):  # one run per seed, seeds 0-29
            t = run_scenario(sc, turbulence=True, rng=np.random.default_rng(seed))
            peaks.setdefault(sc, []).append((
                *np.degrees(np.abs(t.omega[0])).max(axis=0)[:2], t.load_factor.max(),
                *(np.abs(t.gust_velocity[0]).max(axis=0) / FT)))
    arr = {sc: np.array(v) for sc, v in peaks.items()}
    med = {sc: np.median(a, axis=0) for sc, a in arr.items()}
    out["severe/p"] = float(med["phase2"][0])
    out["severe/q"] = float(med["phase1"][1])
    out["severe/nz_low"] = float(min(med[sc][2] for sc in ("phase1", "phase3")))
    out["severe/nz_high"] = float(max(med[sc][2] for sc in ("phase1", "phase3")))
    out["severe/nz_worst"] = float(max(a[:, 2].max() for a in arr.values()))
    gusts = np.concatenate([med[sc][3:] for sc in med])
    out["severe/gust_low"], out["severe/gust_high"] = float(gusts.min()), float(gusts.max())
    return out


def _turns() -> dict[str, float]:
    """The banked turns over the hold (30-85 s) as tests/test_scenarios.py and
    tests/test_jsbsim_plant.py fly them: the bank's mean and range, n_z's mean and range,
    |f| / g0's mean, the altitude change over the run, |beta|'s largest in the hold; over the
    run |theta|'s and |beta|'s largest, the airspeed's largest distance from 300 kt (kt), the
    heading turned (deg); the angle of attack at the start (trim) and its mean in the hold;
    the record's gravity (``metadata['gravity_m_s2']``, m/s^2, JSBSim only)."""
    import numpy as np

    from dualarc.plant.jsbsim_plant import fly_jsbsim
    from dualarc.plant.scenarios import run_scenario
    from dualarc.units import KT

    out: dict[str, float] = {}
    cases = [("builtin", n, t) for n in ("turn60", "turn30") for t in (False, True)]
    cases += [("jsbsim", "turn60", False), ("jsbsim", "turn60", True),
              ("jsbsim", "turn30", False)]
    for plant, name, turb in cases:
        rng = np.random.default_rng(0) if turb else None
        if plant == "builtin":
            tr = run_scenario(name, turbulence=turb, rng=rng)
        else:
            tr = fly_jsbsim(name, turbulence="severe" if turb else None, rng=rng)
        t = tr.time
        hold = (t >= 30.0) & (t <= 85.0)
        phi = np.degrees(tr.euler[0, :, 0])[hold]
        nz = tr.load_factor[0][hold]
        f = np.linalg.norm(tr.specific_force[0], axis=-1)[hold] / G0
        h = -tr.position_ned[0, :, 2]
        dh = h - h[0]
        key = f"{plant}/{name}/{'severe' if turb else 'calm'}"
        out.update({f"{key}/bank": phi.mean(), f"{key}/bank_min": phi.min(),
                    f"{key}/bank_max": phi.max(), f"{key}/nz": nz.mean(),
                    f"{key}/nz_min": nz.min(), f"{key}/nz_max": nz.max(),
                    f"{key}/f": f.mean(), f"{key}/dh_min": dh.min(), f"{key}/dh_max": dh.max(),
                    f"{key}/beta": float(np.degrees(np.abs(tr.beta[0, hold])).max())})
        psi = np.unwrap(tr.euler[0, :, 2])
        alpha = np.degrees(tr.alpha[0])
        out.update({f"{key}/theta_max": np.degrees(np.abs(tr.euler[0, :, 1])).max(),
                    f"{key}/beta_run": np.degrees(np.abs(tr.beta[0])).max(),
                    f"{key}/airspeed_dev_kt": np.abs(tr.airspeed[0] / KT - 300.0).max(),
                    f"{key}/heading_deg": np.degrees(psi[-1] - psi[0]),
                    f"{key}/alpha_trim": alpha[0], f"{key}/alpha_hold": alpha[hold].mean()})
        if "gravity_m_s2" in tr.metadata:
            out[f"{key}/gravity"] = tr.metadata["gravity_m_s2"]
    return {k: float(v) for k, v in out.items()}


def _no_altitude_hold() -> dict[str, float]:
    """The built-in ``turn60`` flown without its altitude loop (``Inputs.loops`` less
    ``"altitude"``), calm and in severe turbulence (seed 0): the altitude's largest change
    over the run (m)."""
    from dataclasses import replace

    import numpy as np

    from dualarc.plant.scenarios import get_scenario, run_scenario

    sc = get_scenario("turn60")
    sc = replace(sc, inputs=replace(sc.inputs, loops=tuple(
        loop for loop in sc.inputs.loops if loop != "altitude")))
    out = {}
    for turb in (False, True):
        tr = run_scenario(sc, turbulence=turb, rng=np.random.default_rng(0) if turb else None)
        h = -tr.position_ned[0, :, 2]
        out["severe" if turb else "calm"] = float(np.abs(h - h[0]).max())
    return out


def _short_period() -> dict[str, float]:
    """The short period of the thesis aircraft at its default trim (ISA, 300 kt, 20,000 ft):
    the eigenvalues of the longitudinal plant (u, w, q, theta; controls held at trim),
    linearised by central differences of ``dualarc.plant.simulate.derivative``: the pair of
    the larger modulus' real part, imaginary part and damping ratio."""
    import numpy as np

    from dualarc.attitude import euler_to_quat, quat_to_euler
    from dualarc.plant.simulate import derivative, trim

    tr = trim()
    x0, c = tr.state, tr.controls
    e0 = quat_to_euler(x0[6:10])

    def f(z):
        x = x0.copy()
        x[3], x[5], x[11] = z[0], z[1], z[2]
        x[6:10] = euler_to_quat(e0[0], z[3], e0[2])
        xd, _ = derivative(x, c, condition=tr.condition)
        return np.array([xd[3], xd[5], xd[11], z[2]])  # theta_dot = q, wings level

    z0 = np.array([x0[3], x0[5], x0[11], e0[1]])
    jac = np.zeros((4, 4))
    for i in range(4):
        dz = np.zeros(4)
        dz[i] = 1e-5 * max(1.0, abs(z0[i]))
        jac[:, i] = (f(z0 + dz) - f(z0 - dz)) / (2 * dz[i])
    ev = max(np.linalg.eigvals(jac), key=abs)
    return {"real": float(ev.real), "imag": float(abs(ev.imag)),
            "damping": float(-ev.real / abs(ev))}


def _bench_plant() -> dict[str, float]:
    """``python benchmarks/bench_plant.py --json`` (the one-run times in ms)."""
    r = _json_run("bench_plant.py")
    out = {k: float(v) for k, v in r.items() if isinstance(v, (int, float))}
    for k in ("single_run_s", "single_run_plant_only_s", "jsbsim_f16_s",
              "jsbsim_f16_with_reads_s"):
        out[k[:-2] + "_ms"] = out[k] * 1e3
    return out


def _plant_claims() -> list[Claim]:
    f = "docs/plant.md"
    out = row_claims("plant_trim_isa", f, "ISA (default)", "trim",
                     ["isa/alpha_deg", "isa/elevator_deg", "isa/thrust_lbf"])
    out += row_claims("plant_trim_thesis", f, "thesis 0.001496 slug/ft^3", "trim",
                      ["thesis/alpha_deg", "thesis/elevator_deg", "thesis/thrust_lbf"])
    out.append(Claim("plant_trim_residual", f, r"Residual accelerations are below ([\de.-]*\d)",
                     "trim", "isa/max_residual_accel_m_s2", bound="high"))
    for label, T in (("as generated (default)", "0"), ("`smoothing_time = 0.01 s`", "0.01"),
                     ("`smoothing_time = 0.02 s`", "0.02"), ("`smoothing_time = 0.05 s`", "0.05"),
                     ("`smoothing_time = 0.1 s`", "0.1")):
        out += row_claims(f"plant_jumps_{T}", f, label, "jumps",
                          [f"{T}/rms", f"{T}/max", f"{T}/median_max", f"{T}/gust_w_std"])
    out += [Claim(f"plant_{k.replace('/', '_')}", f, rx, "jumps", k) for k, rx in (
        ("severe/diff_z", r"reaches ([\d.]*\d) m/s\^2 \(z\) in severe turbulence"),
        ("calm/diff_z", r"in severe turbulence against ([\d.]*\d) m/s\^2 from the"),
        ("severe/diff2", r"^reaches ([\d.]*\d) m/s\^2 in turbulence against"),
        ("calm/diff2", r"m/s\^2 in turbulence against ([\d.]*\d) m/s\^2 calm"))]
    for label, sc, keys in (("phase1 (elevator)", "phase1", ("p", "q", "nz", "dpitch")),
                            ("phase2 (aileron, rudder)", "phase2", ("p", "q", "nz", "droll")),
                            ("phase3 (combined)", "phase3", ("p", "q", "nz"))):
        out += row_claims(f"plant_scenario_{sc}", f, label, "scenarios",
                          [f"{sc}/{k}" for k in keys])
    out += [Claim(f"plant_{k.replace('/', '_')}", f, rx, "scenarios", k) for k, rx in (
        ("severe/p", r"the peaks become\s+p (\d+) deg/s"),
        ("severe/q", r"the peaks become\s+p \d+ deg/s, q (\d+) deg/s"),
        ("severe/nz_low", r"q \d+ deg/s and n_max ([\d.]*\d)-"),
        ("severe/nz_high", r"q \d+ deg/s and n_max [\d.]+-([\d.]*\d) g"),
        ("severe/nz_worst", r"worst of the 30: ([\d.]*\d) g"),
        ("severe/gust_low", r"gust peaks' medians\s+are (\d+)-\d+ ft/s"),
        ("severe/gust_high", r"gust peaks' medians\s+are \d+-(\d+) ft/s"),
        ("jsbsim/phase1/q", r"\(peaks:\s+Phase I ([\d.]*\d) deg/s"),
        ("jsbsim/phase1/nz", r"Phase I [\d.]+ deg/s and ([\d.]*\d) g"),
        ("jsbsim/phase2/p", r"Phase II ([\d.]*\d) deg/s roll"),
        ("jsbsim/phase3/q", r"Phase III ([\d.]*\d) / [\d.]+ deg/s"),
        ("jsbsim/phase3/p", r"Phase III [\d.]+ / ([\d.]*\d) deg/s"),
        ("jsbsim/phase3/nz", r"Phase III [\d.]+ / [\d.]+ deg/s, ([\d.]*\d) g"))]
    for label, key in (("turn60, calm", "builtin/turn60/calm"),
                       ("turn60, severe (seed 0)", "builtin/turn60/severe"),
                       ("turn30, calm", "builtin/turn30/calm"),
                       ("turn30, severe (seed 0)", "builtin/turn30/severe")):
        ranged = "severe" in key or "turn60" in key
        keys = ([f"{key}/bank", f"{key}/bank_min", f"{key}/bank_max"] if ranged else
                [f"{key}/bank"])
        keys += ([f"{key}/nz", f"{key}/nz_min", f"{key}/nz_max"] if ranged else [f"{key}/nz"])
        keys += [f"{key}/f"] + (["", "", ""] if key == "builtin/turn60/calm" else
                                [""] if key == "builtin/turn30/calm" else [])
        keys += [f"{key}/dh_min", f"{key}/dh_max", f"{key}/beta"]
        pattern = (r"\| scenario \| bank \(mean, range\) \| n_z = -f_z / g0 \(mean\)[^\n]*\n"
                   r"(?:[^\n]*\n)*?\| " + re.escape(label) + r" \|")
        out += [Claim(f"plant_turn_{key.replace('/', '_')}[{i}]", f, pattern, "turns", k,
                      nth=i) for i, k in enumerate(keys) if k]
    for label, key, ranged in (("turn60, calm", "jsbsim/turn60/calm", True),
                               ("turn60, severe Milspec (`rng=default_rng(0)`)",
                                "jsbsim/turn60/severe", True),
                               ("turn30, calm", "jsbsim/turn30/calm", False)):
        keys = ([f"{key}/bank", f"{key}/bank_min", f"{key}/bank_max"] if ranged else
                [f"{key}/bank"])
        keys += [f"{key}/nz", f"{key}/f", f"{key}/dh_min", f"{key}/dh_max", f"{key}/beta"]
        pattern = (r"\| scenario \| bank \(mean, range\) \| n_z \(mean\)[^\n]*\n"
                   r"(?:[^\n]*\n)*?\| " + re.escape(label) + r" \|")
        out += [Claim(f"plant_turn_{key.replace('/', '_')}[{i}]", f, pattern, "turns", k,
                      nth=i) for i, k in enumerate(keys)]
    out += _plant_turn_claims(f)
    t = {"tolerance": 0.4}
    out += [Claim(f"plant_speed_{k}", f, rx, "bench_plant", k, **t) for k, rx in (
        ("single_run_ms", r"the record, takes ([\d.]*\d) ms"),
        ("single_run_rtf", r"ms \(real-time factor about (\d+)\)"),
        ("single_run_plant_only_ms", r"the plant loop alone ([\d.]*\d) ms"),
        ("single_run_plant_only_rtf", r"the plant loop alone [\d.]+ ms \(about (\d+)x\)"),
        ("batch100_s", r"a batch of 100 runs ([\d.]*\d) s"),
        ("batch100_aggregate_rtf", r"\(aggregate (\d+)x\)"),
        ("jsbsim_f16_ms", r"flies 10 s in (\d+) ms"),
        ("jsbsim_f16_rtf", r"ms \(about (\d+)x, at its default"),
        ("jsbsim_f16_with_reads_ms", r"^(\d+) ms while reading a truth record"),
        ("jsbsim_f16_with_reads_rtf", r"each step \((\d+)x\)"),
        ("ratio_single_rtf_to_jsbsim", r"our single run is about ([\d.]*\d)x JSBSim's"))]
    return out


def _plant_turn_claims(f: str) -> list[Claim]:
    """docs/plant.md's sentences on the short period and the turns (and the JSBSim record's
    gravity, which docs/conventions.md repeats)."""
    g = r"([\d.]*\d)"
    b, j = "builtin/turn60/calm", "jsbsim/turn60/calm"
    out = [Claim("plant_short_period_real", f, r"\(eigenvalues (-[\d.]*\d) \+/-",
                 "short_period", "real"),
           Claim("plant_short_period_imag", f, r"\(eigenvalues -[\d.]+ \+/- " + g + "j",
                 "short_period", "imag"),
           Claim("plant_short_period_damping", f, r"j, damping ratio " + g + ": `C_mq",
                 "short_period", "damping"),
           Claim("plant_turn_theta_max", f, r"taken as 1; theta stays within (\d+) deg",
                 "turns", f"{b}/theta_max", bound="high"),
           Claim("plant_no_hold_calm", f, r"Without it the altitude drifts by (\d+) m in calm",
                 "no_altitude_hold", "calm"),
           Claim("plant_no_hold_severe", f, r"^\s*by (\d+) m in severe turbulence \(seed 0\)",
                 "no_altitude_hold", "severe"),
           Claim("plant_turn_alpha", f, r"angle of attack about (\d+) deg in the turn", "turns",
                 f"{b}/alpha_hold"),
           Claim("plant_turn_airspeed", f, r"Airspeed stays within " + g + " kt of 300 kt",
                 "turns", f"{b}/airspeed_dev_kt", bound="high"),
           Claim("plant_turn60_heading", f, r"^\s*through (\d+) deg \(`turn30`", "turns",
                 f"{b}/heading_deg"),
           Claim("plant_turn30_heading", f, r"^\s*through \d+ deg \(`turn30`: (\d+) deg\)",
                 "turns", "builtin/turn30/calm/heading_deg"),
           Claim("plant_jsbsim_gravity", f, r"its local gravity at 20,000 ft is ([\d.]*\d) m/s",
                 "turns", f"{j}/gravity"),
           Claim("conventions_jsbsim_gravity", "docs/conventions.md",
                 r"JSBSim's plant records ([\d.]*\d) at", "turns", f"{j}/gravity"),
           Claim("plant_f16_alpha_trim", f, r"^\s*" + g + r" deg in trim, [\d.]+ deg in the 2 g",
                 "turns", f"{j}/alpha_trim"),
           Claim("plant_f16_alpha_turn", f, r"^\s*[\d.]+ deg in trim, " + g + " deg in the 2 g",
                 "turns", f"{j}/alpha_hold"),
           Claim("plant_f16_roll_in_beta", f, r"0\.13 deg \(" + g + " deg in the roll-in",
                 "turns", f"{j}/beta_run")]
    return out


# --------------------------------------------------------------------------- docs/array-rates.md
GRADE_LABELS = {"thesis": "thesis", "Table 4.32 A": "adxrs450-adxl326-a",
                "Table 4.32 B": "adxrs450-adxl326-b", "Table 4.32 C": "adxrs450-adxl326-c"}


def _array_bounds() -> dict[str, float]:
    """The design study's bounds (``dualarc.design.array_study``, as ``bias_study`` computes
    them): the dual arc's x-bias bound after 10 s of a sustained rate per grade and baseline
    and the gyro-at-rest bound (deg/s), and the break-even baselines (m) of ``sqrt(2)`` and
    of 10 % per manoeuvre and grade (Phase III per axis)."""
    from dualarc.design import array_study as S

    out: dict[str, float] = {}
    radii = {"3 in": S.RADII_M[0], "6 in": S.RADII_M[1], "12 in": S.RADII_M[2], "0.5 m": 0.5,
             "1 m": 1.0, "2 m": 2.0, "4 m": 4.0}
    trajs = {w: S.rate_manoeuvre(w, 10.0) for w in (0.1, 0.3, 1.0)}
    for label, grade in GRADE_LABELS.items():
        for w, tr in trajs.items():
            for name, L in radii.items():
                b = S.crb_for(tr, S.study_geometry("arc", L), grade)
                out[f"crb/{w:g}/{label}/{name}"] = float(b.std[-1][0] / DEG)
                out[f"crb/{w:g}/{label}/rest"] = float(b.rest_std[-1] / DEG)
    from dualarc.plant.scenarios import run_scenario

    p3 = run_scenario("phase3")  # the study's Phase III (array_study's own, calm, one run)
    for label in ("thesis", "Table 4.32 A", "Table 4.32 C"):
        grade = GRADE_LABELS[label]
        for w, tr in trajs.items():
            out[f"breakeven/{w:g}/{label}"] = S.breakeven_radius("arc", grade, tr)
            out[f"breakeven10/{w:g}/{label}"] = S.breakeven_radius("arc", grade, tr, 1.1)
        for a in range(3):  # Phase III per axis
            out[f"breakeven/phase3/{label}/{a}"] = S.breakeven_radius("arc", grade, p3, axis=a)
    return out


def _array_claims() -> list[Claim]:
    f = "docs/array-rates.md"
    out: list[Claim] = []
    radii = ("3 in", "6 in", "12 in", "0.5 m", "1 m", "2 m", "4 m")
    for w, label in (("0.1", "thesis"), ("0.3", "thesis"), ("1", "thesis"),
                     ("0.3", "Table 4.32 A"), ("0.3", "Table 4.32 B"), ("0.3", "Table 4.32 C")):
        keys = [f"crb/{w}/{label}/{r}" for r in radii] + [f"crb/{w}/{label}/rest"]
        pattern = r"^\| " + re.escape(f"{w} rad/s | {label}") + r" \|"
        out += [Claim(f"array_crb_{w}_{label.replace(' ', '_')}[{i}]", f, pattern,
                      "array_bounds", k, nth=i) for i, k in enumerate(keys)]
    for w, row in (("1", "sustained 1 rad/s, 10 s"), ("0.3", "sustained 0.3 rad/s, 10 s"),
                   ("0.1", "sustained 0.1 rad/s, 10 s")):
        keys = []
        for label in ("thesis", "Table 4.32 A", "Table 4.32 C"):
            keys += [f"breakeven/{w}/{label}", f"breakeven10/{w}/{label}"]
        pattern = r"^\| " + re.escape(row) + r" \|"
        # the first row's thesis cell reads "2.6 m (10 %: 7.1 m)": its "10" is not claimed
        nth = [0, 2, 3, 4, 5, 6] if w == "1" else [0, 1, 2, 3, 4, 5]
        out += [Claim(f"array_breakeven_{w}[{i}]", f, pattern, "array_bounds", k, nth=n)
                for i, (k, n) in enumerate(zip(keys, nth, strict=True))]
    keys = [f"breakeven/phase3/{label}/{a}" for label in ("thesis", "Table 4.32 A",
                                                           "Table 4.32 C") for a in range(3)]
    pattern = r"^\| Phase III, 10 s \(x / y / z\) \|"
    out += [Claim(f"array_breakeven_phase3[{i}]", f, pattern, "array_bounds", k, nth=i,
                  tolerance=0.05) for i, k in enumerate(keys)]
    return out


# ------------------------------------------- quick benchmarks of estimators.md, array-rates.md
def _air_turn() -> dict[str, float]:
    """``python benchmarks/bench_air_turn.py`` (seed 21, 10 runs): the bias NEES per 20 s
    segment of each pass; per pass its range over all segments, over the turn and the lead-in
    (the first four) and its last segment (the backward pass's first 20 s)."""
    rows = _bench("bench_air_turn").segment_nees(21, 10)
    out: dict[str, float] = {}
    for name, cells in rows.items():
        out[f"{name}/min"], out[f"{name}/max"] = min(cells), max(cells)
        out[f"{name}/turn_min"], out[f"{name}/turn_max"] = min(cells[:-1]), max(cells[:-1])
        out[f"{name}/last"] = cells[-1]
    return out


def _heldout_smoothed() -> dict[str, float]:
    """``python benchmarks/bench_heldout_nees.py --smoothed`` (seeds 11-15, 12 runs): the
    number of its tests above their 99 % band (``above``), the least and the largest of their
    NEES (``above/min``, ``above/max``), and per case, aiding and quantity
    the largest of the five seeds' time-averaged NEES (``<scenario> <turbulence>/<aiding>/
    <quantity>/max``, the turbulence ``calm`` where there is none)."""
    import numpy as np

    from dualarc.estimators import consistency as C

    bench = _bench("bench_heldout_nees")
    seeds = list(range(11, 16))
    out: dict[str, float] = {"above": 0.0}
    above: list[float] = []
    nan = float("nan")
    for scenario, turbulence in bench.CASES:
        for aiding in bench.AIDINGS:
            r = bench.case_nees(scenario, turbulence, aiding, seeds, smoothed=True)
            for w, dof in C.DOF.items():
                x = np.asarray(r[w])
                out[f"{scenario} {turbulence or 'calm'}/{aiding}/{w}/max"] = float(x.max())
                high = x[x > C.band(dof, bench.RUNS)[1]]
                out["above"] += float(high.size)
                above.extend(high.tolist())
    out["above/min"], out["above/max"] = (min(above), max(above)) if above else (nan, nan)
    return out


def _gnss_fusions() -> dict[str, float]:
    """Phase I in severe turbulence with GNSS, the held-out seeds 11-15 (12 runs, flown and
    drawn as ``consistency.monte_carlo`` flies and draws them), smoothed with each
    ``fusion`` of :func:`~dualarc.estimators.smoother.smooth`: per fusion the largest of the
    seeds' time-averaged tilt NEES (``<fusion>/nees_max``), the range of the seeds' rms tilt
    error (deg, ``<fusion>/rms_min``, ``/rms_max``) and its mean over the seeds
    (``<fusion>/rms_mean``); ``ratio``: attitude's mean over joint's."""
    import numpy as np

    from dualarc.attitude import quat_conjugate, quat_multiply, quat_rotate, quat_to_rotvec
    from dualarc.estimators import consistency as C
    from dualarc.estimators.filter import FilterConfig
    from dualarc.estimators.smoother import smooth
    from dualarc.plant.scenarios import run_scenario
    from dualarc.sensors.simulate import measure

    stats: dict[str, dict[str, list[float]]] = {f: {"nees": [], "rms": []}
                                                for f in ("joint", "attitude")}
    for seed in range(11, 16):
        r_plant, r_sens, r_init = np.random.default_rng(seed).spawn(3)
        slog = measure(run_scenario("phase1", turbulence="severe", rng=r_plant, batch=12),
                       "thesis", r_sens)
        q = np.asarray(slog.truth["quaternion"], dtype=float)
        b = np.broadcast_to(np.asarray(slog.truth["gyro_bias"], dtype=float),
                            (*q.shape[:-1], 3))
        initial, initial_bias = C.draw_initial(q[:, 0], b[:, 0], FilterConfig(), r_init)
        for fusion, st in stats.items():
            est = smooth(slog, *C.MODEL_SETS["gnss"](slog), initial=initial,
                         initial_bias=initial_bias, fusion=fusion)
            st["nees"].append(C.nees(est, q, b, stride=5).time_average("tilt"))
            e = quat_rotate(q, quat_to_rotvec(quat_multiply(quat_conjugate(q),
                                                            est.quaternion)))
            st["rms"].append(float(np.degrees(np.sqrt(np.mean(e[..., 0]**2 + e[..., 1]**2)))))
    out: dict[str, float] = {}
    for fusion, st in stats.items():
        out[f"{fusion}/nees_max"] = max(st["nees"])
        out[f"{fusion}/rms_min"], out[f"{fusion}/rms_max"] = min(st["rms"]), max(st["rms"])
        out[f"{fusion}/rms_mean"] = float(np.mean(st["rms"]))
    out["ratio"] = out["attitude/rms_mean"] / out["joint/rms_mean"]
    return out


def _zero_phase() -> dict[str, float]:
    """``python benchmarks/bench_smoother.py --zero-phase`` on the shared BROAD trials 02 and
    15 (:func:`bench_smoother.zero_phase_rows`): ``<trial>/<column>`` in deg, the columns of
    ``bench_smoother.ZERO_PHASE``."""
    bench = _bench("bench_smoother")
    folder = shared_data() / "broad"
    rows = bench.zero_phase_rows([folder / "02_undisturbed_slow_rotation_B.hdf5",
                                  folder / "15_undisturbed_fast_translation_A.hdf5"])
    return {f"{stem[:2]}/{k}": v for stem, r in rows.items() for k, v in r.items()}


def _smoother_speed() -> dict[str, float]:
    """``python benchmarks/bench_smoother.py``'s timing part (BROAD 02 tiled to 200,000
    samples, best of 3, :func:`bench_smoother.timings`): seconds per call, and ``smooth``'s
    time over ``offlineVQF``'s."""
    return _bench("bench_smoother").timings(200_000, 3)


def _mekf_speed() -> dict[str, float]:
    """``python benchmarks/bench_mekf.py --json`` (Phase III, 20 runs, best of 3): the thesis
    preset's run-steps/s and its split (us a step); the peers' samples/s on one run, called
    directly (``direct/<name>``) and through :mod:`dualarc.estimators.peers`
    (``adapter/<name>``), in M samples/s where the page prints M (``..._M``).  The split's
    remainder (packaging and health record: the total less three parts timed apart) is left
    out: it moved from -0.03 to 2.6 us over four reruns on the shared machine."""
    r = _json_run("bench_mekf.py")
    rows = r["rows"]
    thesis = [x for x in rows if x["estimator"] == "thesis MEKF"]
    out = {"full": thesis[0]["per_s"], "diag": thesis[1]["per_s"], "closed": thesis[2]["per_s"]}
    q = r["thesis_split_us"]
    out.update({"total_us": q["total_full_us"], "observation_us": q["observation_us"],
                "prepare_us": q["prepare_us"], "loop_us": q["loop_us"]})
    for x in rows[len(thesis):]:
        kind = "direct" if x["note"] == "library called directly" else "adapter"
        out[f"{kind}/{x['estimator']}"] = x["per_s"]
        out[f"{kind}/{x['estimator']}_M"] = x["per_s"] / 1e6
    return out


def _limits() -> dict[str, float]:
    """``python benchmarks/bench_limits.py`` (:func:`bench_limits.turbulence_errors`, seed 3,
    4 runs; :func:`bench_limits.gnss_errors`, seed 7, 2 runs): the roll maxima's range over
    the runs per row (deg; ``air_known``: over the three low-passes), the low-passed air-data
    gravity's median tilt error with the true attitude (``air_gravity/<tau>``,
    :func:`bench_limits.air_gravity_errors`), and per GNSS case its roll, pitch, roll sigma
    and body-z sigma in the bank (``"<std>@<rate>/..."``), the pitch's range over the four."""
    import numpy as np

    B = _bench("bench_limits")
    out: dict[str, float] = {}
    turb = B.turbulence_errors()
    turb["air_known"] = np.concatenate([turb[f"air_{t}_known"] for t in ("3", "10", "30")])
    for key, v in turb.items():
        out[f"{key}/min"], out[f"{key}/max"] = float(np.min(v)), float(np.max(v))
    out.update({f"air_gravity/{k}": v for k, v in B.air_gravity_errors().items()})
    gnss = B.gnss_errors()
    for case, v in gnss.items():
        out.update({f"{case}/{k}": x for k, x in v.items()})
    cases = [c for c in gnss if c != "truth"]
    out["gnss/pitch_min"] = min(gnss[c]["pitch"] for c in cases)
    out["gnss/pitch_max"] = max(gnss[c]["pitch"] for c in cases)
    out["gnss/z_sigma_bank_min"] = min(gnss[c]["z_sigma_bank"] for c in cases)
    out["gnss/z_sigma_bank_max"] = max(gnss[c]["z_sigma_bank"] for c in cases)
    return out


#: The gyro-free table's rows: the document's label -> the geometry of bench_array_rates.
GYRO_FREE_ROWS = {"`arc12`, 3 in (35 sensors)": ("arc12", 0.0762),
                  "`arc12`, 0.3 m": ("arc12", 0.3), "`arc12`, 1 m": ("arc12", 1.0),
                  "`airframe`, 4 m": ("airframe", 4.0)}


def _gyro_free() -> dict[str, float]:
    """``python benchmarks/bench_array_rates.py gyro-free`` (Phase III calm, 10 runs,
    :func:`bench_array_rates.gyro_free_rows`): per geometry (``"<family>@<m>"``) the rate
    error rms and the filter's std per axis (deg/s) and the wrong-sign samples (%); the range
    of the runs whose sign is decided (%) over the geometries; the 3 in arcs' wrong-sign
    samples in severe turbulence (``arc12@0.0762/severe/wrong_pct``)."""
    out: dict[str, float] = {}
    rows = _bench("bench_array_rates").gyro_free_rows()
    for r in rows:
        key = f"{r['family']}@{r['baseline_m']:g}"
        for i, axis in enumerate("xyz"):
            out[f"{key}/rms_{axis}"], out[f"{key}/std_{axis}"] = r["rms"][i], r["std"][i]
        out[f"{key}/wrong_pct"] = 100.0 * r["wrong"]
    decided = [100.0 * r["decided"] for r in rows]
    out["decided_min"], out["decided_max"] = min(decided), max(decided)
    severe = _bench("bench_array_rates").gyro_free_rows("severe", (("arc12", 0.0762),))[0]
    out["arc12@0.0762/severe/wrong_pct"] = 100.0 * severe["wrong"]
    return out


def _array_study() -> dict[str, float]:
    """``python -m dualarc design --array-rates --array-rates-full`` (seed 0, 20 runs a
    filter cell): its ``array_rates.json``, in deg/s; ``phase3/<family>/<grade>/<L>/<axis>``
    the bound on Phase III; per manoeuvre of the filter's Monte Carlo (``coning``,
    ``phase3``) the RMSE / bound ratio's range and mean over the axis-cells (``.../cells``
    their count) and the full-covariance combination's; ``lever/<L>/<mm>/<axis>``,
    ``scale/<L>/<pct>/<axis>`` the filter's RMSE with a believed geometry off (and
    ``crb/<L>`` the bound of the true one), ``lever_cost_4m_30mm_min``/``_max`` what 30 mm at
    4 m adds (%), ``flex/<L>/<g>/<axis>`` the bound with tip vibration."""
    import json
    import subprocess
    import sys
    import tempfile

    import numpy as np

    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([sys.executable, "-m", "dualarc", "design", "--array-rates",
                        "--array-rates-full", "--no-plot", "-q", "--out", str(Path(tmp) / "a")],
                       check=True, capture_output=True)
        d = json.loads((Path(tmp) / "a" / "array_rates.json").read_text())
    out: dict[str, float] = {}
    for r in d["phase3"]:
        for a, v in zip("xyz", r["crb_deg_s"], strict=True):
            out[f"phase3/{r['family']}/{r['grade']}/{r['radius_m']:g}/{a}"] = v
    for m in ("coning", "phase3"):
        rows = [r for r in d["filter"] if r["manoeuvre"] == m]
        ratio = np.array([r["ratio"] for r in rows])
        full = np.array([np.divide(r["full_cov_deg_s"], r["crb_deg_s"]) for r in rows])
        for k, v in (("ratio", ratio), ("full_ratio", full)):
            out[f"{m}/{k}_min"], out[f"{m}/{k}_max"] = float(v.min()), float(v.max())
            out[f"{m}/{k}_mean"] = float(v.mean())
        out[f"{m}/cells"] = ratio.size
        out[f"{m}/excess_max_pct"] = 100.0 * (ratio.max() - 1.0)
        out[f"{m}/excess_mean_pct"] = 100.0 * (ratio.mean() - 1.0)
    for sect, key, name in (("lever_arm", "lever_arm_mm", "lever"),
                            ("lever_arm_scale", "scale_pct", "scale")):
        for r in d[sect]:
            out[f"crb/{r['radius_m']:g}"] = r["crb_deg_s"][0]
            for a, v in zip("xyz", r["rmse_deg_s"], strict=True):
                out[f"{name}/{r['radius_m']:g}/{r[key]:g}/{a}"] = v
    cost = [out[f"lever/4/30/{a}"] / out[f"lever/4/0/{a}"] - 1.0 for a in "xyz"]
    out["lever_cost_4m_30mm_min"] = 100.0 * min(cost)
    out["lever_cost_4m_30mm_max"] = 100.0 * max(cost)
    for r in d["flex"]:
        for a, v in zip("xyz", r["crb_deg_s"], strict=True):
            out[f"flex/{r['radius_m']:g}/{r['tip_vibration_g']:g}/{a}"] = v
    return out


def _array_study_claims() -> list[Claim]:
    a = "docs/array-rates.md"
    m = "array_study"
    out = [Claim(f"array_study_arc_4m_a[{i}]", a, r"The same 4 m lever arm as a dual arc "
                 r"\(`arc`, 29 sensors\) gives", m, f"phase3/arc/adxrs450-adxl326-a/4/{x}",
                 nth=i) for i, x in enumerate("xyz")]
    out += [Claim(f"array_study_arc_4m_thesis[{i}]", a, r"^0\.02 in Phase III \(", m,
                  f"phase3/arc/thesis/4/{x}", nth=i) for i, x in enumerate("xy")]
    out += [Claim(f"array_study_phase3_ratio[{i}]", a, r"on Phase III the ratio RMSE / bound is",
                  m, k, nth=i) for i, k in enumerate(("phase3/ratio_min", "phase3/ratio_max",
                                                      "phase3/ratio_mean", "phase3/cells"))]
    out += [Claim(f"array_study_coning_ratio[{i}]", a, r"on the coning manoeuvre", m, k, nth=i)
            for i, k in enumerate(("coning/ratio_min", "coning/ratio_max", "coning/ratio_mean"))]
    full = r"full-covariance combination of the same observations gives\s+"
    out += [Claim(f"array_study_coning_full_{k}", a, full + rx, m, f"coning/full_ratio_{k}")
            for k, rx in (("min", r"([\d.]*\d)-"), ("max", r"[\d.]+-([\d.]*\d), mean"),
                          ("mean", r"[\d.]+-[\d.]+, mean ([\d.]*\d)"))]
    out += [Claim("array_study_coning_excess_max", a, r"exceeds the\s+bound by \d+-(\d+) % "
                  r"\(mean \d+ %\)", m, "coning/excess_max_pct"),
            Claim("array_study_coning_excess_mean", a, r"exceeds the\s+bound by \d+-\d+ % "
                  r"\(mean (\d+) %\)", m, "coning/excess_mean_pct")]
    little = [f"lever/1/10/{x}" for x in "xyz"] + [f"lever/1/0/{x}" for x in "xyz"]
    out += [Claim(f"array_study_lever_1m[{i}]", a, r"costs little \(", m, k, nth=i)
            for i, k in enumerate(little)]
    out += [Claim(f"array_study_lever_1m_30[{i}]", a, r"30 mm doubles the error \(", m, k, nth=n)
            for i, (k, n) in enumerate(((f"lever/1/30/{x}", j) for j, x in enumerate("xyz")))]
    out += [Claim(f"array_study_lever_4m_cost_{k}", a, r"30 mm doubles the error \(", m,
                  f"lever_cost_4m_30mm_{k}", nth=n) for k, n in (("min", 5), ("max", 6))]
    at4 = [f"lever/4/30/{x}" for x in "xyz"] + [f"lever/4/0/{x}" for x in "xyz"]
    out += [Claim(f"array_study_lever_4m[{i}]", a, r"at 4 m 30 mm costs \d+-\d+ %\s+\(", m, k,
                  nth=i) for i, k in enumerate(at4)]
    out += [Claim(f"array_study_{k.replace('/', '_')}", a, rx, m, k) for k, rx in (
        ("scale/1/1/z", r"1 % gives ([\d.]*\d) deg/s on z at 1 m"),
        ("scale/4/1/z", r"deg/s on z at 1 m and\s+([\d.]*\d) at 4 m"),
        ("scale/1/3/z", r"at 4 m, 3 % ([\d.]*\d) and"),
        ("scale/4/3/z", r"at 4 m, 3 % [\d.]+ and ([\d.]*\d):"),
        ("crb/1", r"against bounds of ([\d.]*\d) and"),
        ("crb/4", r"against bounds of [\d.]+ and ([\d.]*\d),"),
        ("flex/4/0/x", r"x bound from ([\d.]*\d) to"),
        ("flex/4/0.01/x", r"x bound from [\d.]+ to ([\d.]*\d) deg/s at 4 m"),
        ("flex/1/0/x", r"deg/s at 4 m \(([\d.]*\d) to"),
        ("flex/1/0.01/x", r"deg/s at 4 m \([\d.]+ to ([\d.]*\d) at 1 m\)"),
        ("flex/4/0.05/x", r"0\.05 g to ([\d.]*\d);"))]
    return out


def _fdi() -> dict[str, float]:
    """``python benchmarks/bench_array_rates.py fdi`` (:func:`bench_array_rates.fdi_results`,
    seeds 21-23, about 4 minutes), per geometry (``thesis`` / ``chosen``): the fault-free
    hours and alarms (either detector's, the larger), and over the scenario x turbulence
    cells (%): the stuck axis flagged within 1 s with the frozen-output check (its smallest
    share, the largest delay in s), by the innovations alone (range), where the true rate
    moved by more than 2 deg/s (range over both stuck kinds), stuck with its noise on
    (range); per bias fault its range within 1 s / 3 s, the smallest isolated share and the
    largest median delay (s)."""
    import numpy as np

    B = _bench("bench_array_rates")
    out: dict[str, float] = {}
    for name, res in B.fdi_results().items():
        g = name.split()[0]
        for part, key in (("phases", "phases"), ("turns", "turns")):
            r = res[part]
            out[f"{g}/{key}_h"] = r["flight_h"]
            out[f"{g}/{key}_alarms"] = max(r["false_alarms"].values())
        cells = {k: [c for c in res["phases"]["cells"] if c["fault"] == k]
                 for k in ("stuck", "stuck-noisy")}
        frozen = [c["with_frozen_check"] for c in cells["stuck"]]
        out[f"{g}/frozen_within_1s_min"] = 100.0 * min(f["within_1s"] for f in frozen)
        out[f"{g}/frozen_isolated_min"] = 100.0 * min(f["isolated"] for f in frozen)
        out[f"{g}/frozen_delay_max"] = max(max(f["delay_s"]) for f in frozen)
        values = {"stuck": [100.0 * c["innovations"]["within_1s"] for c in cells["stuck"]],
                  "moved": [100.0 * B.moved_within_1s(c)
                            for c in cells["stuck"] + cells["stuck-noisy"]],
                  "noisy": [100.0 * c["innovations"]["within_1s"] for c in cells["stuck-noisy"]]}
        for k, v in values.items():
            out[f"{g}/{k}_min"], out[f"{g}/{k}_max"] = float(np.nanmin(v)), float(np.nanmax(v))
        for kind, mag, j in res["bias"]:
            at = f"{g}/{kind}_{mag / DEG:g}"
            faults = [c["innovations"] for c in j["cells"] if c["fault"] is not None]
            for t in (1, 3):
                share = [100.0 * np.mean(np.array(c["delay_s"]) <= t) for c in faults]
                out[f"{at}/within_{t}s_min"], out[f"{at}/within_{t}s_max"] = (
                    float(min(share)), float(max(share)))
            out[f"{at}/isolated_min"] = 100.0 * min(c["isolated"] for c in faults)
            out[f"{at}/median_max"] = max(float(np.median(c["delay_s"])) for c in faults)
    return out


def _fdi_claims() -> list[Claim]:
    a = "docs/array-rates.md"
    slow = {"slow": True}
    out = []
    rows = (
        ("phases", "fault-free flight, Phases I-III calm and severe turbulence, 100 Hz",
         ["thesis/phases_h", "thesis/phases_alarms", "chosen/phases_h", "chosen/phases_alarms"]),
        ("turns", "fault-free, 60 / 30 deg banked turns, calm and turbulent",
         ["thesis/turns_h", "thesis/turns_alarms", "chosen/turns_h", "chosen/turns_alarms"]),
        ("frozen", "stuck axis (output frozen), flagged within 1 s, right axis",
         ["thesis/frozen_within_1s_min", "thesis/frozen_delay_max",
          "chosen/frozen_within_1s_min", "chosen/frozen_delay_max"]),
        ("stuck", "stuck axis from the innovations alone, within 1 s",
         ["thesis/stuck_min", "thesis/stuck_max", "chosen/stuck_min", "chosen/stuck_max"]),
        ("moved", "... where the true rate moved by > 2 deg/s in that second",
         ["thesis/moved_min", "thesis/moved_max", "chosen/moved_min", "chosen/moved_max"]),
        ("noisy", "stuck with its noise still on, within 1 s",
         ["thesis/noisy_min", "thesis/noisy_max", "chosen/noisy_min", "chosen/noisy_max"]),
        ("jump_1", "bias jump 1 deg/s (Phase III), within 1 s / 3 s",
         ["thesis/jump_1/within_1s_max", "thesis/jump_1/within_3s_max",
          "chosen/jump_1/within_1s_min", "chosen/jump_1/within_1s_max",
          "chosen/jump_1/within_3s_min", "chosen/jump_1/isolated_min"]),
        # "100 % within 1 s (median 0.02 s)": the 1 s (and the 3 s below) not claimed
        ("jump_5", "bias jump 5 deg/s", ["chosen/jump_5/within_1s_min", "",
                                         "chosen/jump_5/median_max"]),
        ("drift", "drift 0.5 deg/s per s", ["chosen/drift_0.5/within_3s_min", "",
                                            "chosen/drift_0.5/median_max"]))
    for name, label, keys in rows:
        out += row_claims(f"array_fdi_{name}", a, label, "fdi", keys, **slow)
    out += [Claim(f"array_fdi_text_{k.replace('/', '_')}", a, rx, "fdi", k, **slow)
            for k, rx in (
        ("thesis/stuck_max", r"for longer than a second \(the experiment above: \d+-(\d+) %\)"),
        ("chosen/moved_min", r"geometry the innovations flag (\d+)-\d+ % of the cases"),
        ("chosen/moved_max", r"geometry the innovations flag \d+-(\d+) % of the cases"))]
    return out


def _quick_bench_claims() -> list[Claim]:
    e, a = "docs/estimators.md", "docs/array-rates.md"
    at = "(?:the lead-in|the turn)"
    out = [Claim(f"est_air_turn_{k.replace('/', '_')}", e, rx, "air_turn", k) for k, rx in (
        ("forward/min", r"NEES per 20 s, forward ([\d.]*\d)-"),
        ("forward/max", r"NEES per 20 s, forward [\d.]+-([\d.]*\d),"),
        ("backward/turn_min", r"started from a zero bias ([\d.]*\d)-[\d.]+ over " + at),
        ("backward/turn_max", r"started from a zero bias [\d.]+-([\d.]*\d) over " + at),
        ("backward/last", r"\(([\d.]*\d) in its first 20 s\)"),
        ("smoothed/turn_min", r"smoothed ([\d.]*\d)-[\d.]+ \([\d.]+ in the last 20 s\)"),
        ("smoothed/turn_max", r"smoothed [\d.]+-([\d.]*\d) \([\d.]+ in the last 20 s\)"),
        ("smoothed/last", r"\(([\d.]*\d) in the last 20 s\)"))]
    out += [Claim(f"est_zero_phase_{i}", e, rx, "zero_phase", k, needs="broad")
            for i, (k, rx) in enumerate((
        ("15/average_smooth_bias", r"^\s*included \(([\d.]*\d) against [\d.]+; the cascade"),
        ("15/smooth", r"^\s*included \([\d.]+ against ([\d.]*\d); the cascade"),
        ("15/cascade_smooth_bias", r"against [\d.]+; the cascade ([\d.]*\d)\)\.")))]
    out += [Claim(f"est_heldout_smoothed_{i}", e, rx, "heldout_smoothed", k, slow=True)
            for i, (k, rx) in enumerate((
        ("above", r"^\s*(\d+) of the smoothed covariance's 315 tests are above their band"),
        ("above/min", r"\(bias NEES\s+([\d.]*\d)-[\d.]+ against the band's 5\.13\)"),
        ("above/max", r"\(bias NEES\s+[\d.]+-([\d.]*\d) against the band's 5\.13\)"),
        ("phase1 severe/gnss/tilt/max", r"Phase I's smoothed tilt NEES is then ([\d.]*\d) at most"),
        ("phase2 calm/none/tilt/max", r"\(Phase II calm without aiding tilt\s+at most "
                                      r"([\d.]*\d), the severe turn"),
        ("turn60 severe/none/tilt/max", r"at most\s+[\d.]+, the severe turn ([\d.]*\d)\)")))]
    out += [Claim(f"est_smoothed_level_light_gnss_{i}", e, rx, "consistency_smoothed",
                  "level-light/gnss/bias/max", slow=True) for i, rx in enumerate((
        r"\(level flight in light turbulence, seed 2: ([\d.]*\d)\)",
        r"\(([\d.]*\d) with the condition, [\d.]+ without the heading\)"))]
    out.append(Claim("est_smoothed_air_phase3_since", e,
                     r"counting the forward's final tilt twice \(above; ([\d.]*\d) at most since\)",
                     "consistency_smoothed", "phase3-severe/air-data/tilt/max", slow=True))
    out += [Claim(f"est_gnss_fusions_{i}", e, rx, "gnss_fusions", k, slow=True)
            for i, (k, rx) in enumerate((
        ("attitude/nees_max", r"in severe turbulence has a tilt NEES of ([\d.]*\d) at most"),
        ("ratio", r"but a tilt error ([\d.]*\d) times the joint"),
        ("attitude/rms_min", r"times the joint fusion's \(rms ([\d.]*\d)-"),
        ("attitude/rms_max", r"times the joint fusion's \(rms [\d.]+-([\d.]*\d)"),
        ("joint/rms_min", r"^\s*([\d.]*\d)-[\d.]+ deg per seed\), so the joint"),
        ("joint/rms_max", r"^\s*[\d.]+-([\d.]*\d) deg per seed\), so the joint")))]
    t = {"tolerance": 0.4, "needs": "broad"}
    out += [Claim(f"est_smoother_speed_{k}", e, rx, "smoother_speed", k, **t) for k, rx in (
        ("smooth", r"on the 2-core machine, no other job running, at commit\s+`[0-9a-f]+`\): "
                   r"`smooth`\s+([\d.]*\d) s"),
        ("estimate", r"forward one ends\), `estimate` ([\d.]*\d) s"),
        ("offline_vqf", r"`offlineVQF` ([\d.]*\d) s, `VQF\.updateBatch`"),
        ("update_batch", r"`VQF\.updateBatch` ([\d.]*\d) s;"))]
    out.append(Claim("est_smoother_speed_ratio", e, r"`smooth` takes ([\d.]*\d) times "
                     r"`offlineVQF`'s time", "smoother_speed", "smooth_over_offline",
                     tolerance=0.25, needs="broad"))
    t = {"tolerance": 0.4}
    out += [Claim(f"est_mekf_speed_{k.replace('/', '_')}", e, rx, "mekf_speed", k, **t)
            for k, rx in (
        ("full", r"truth-fed, full covariance ([\d,]*\d)\s+run-steps/s"),
        ("total_us", r"run-steps/s \(([\d.]*\d) us a step"),
        ("observation_us", r"the array's observation ([\d.]*\d),"),
        ("prepare_us", r"the filter's `prepare` ([\d.]*\d),"),
        ("loop_us", r"its\s+compiled loop ([\d.]*\d), packaging"),
        ("diag", r"health record [\d.]+\), diagonal ([\d,]*\d);"),
        ("closed", r"of the compiled loop per sample\) ([\d,]*\d)\."),
        ("direct/vqf-batch_M", r"called directly: VQF `updateBatch` ([\d.]*\d) M"),
        ("direct/fusion_M", r"samples/s, Fusion ([\d.]*\d) M,"),
        ("direct/vqf-stream_M", r"VQF `update` ([\d.]*\d) M,"),
        ("direct/madgwick", r"ahrs Madgwick ([\d,]*\d),"),
        ("direct/mahony", r"ahrs Madgwick [\d,]+, Mahony ([\d,]*\d),"),
        ("direct/ahrs-ekf", r"Mahony [\d,]+, EKF ([\d,]*\d)\s+\(through"),
        ("adapter/vqf_M", r"`estimators/peers\.py`: ([\d.]*\d) M,"),
        ("adapter/fusion_M", r"`estimators/peers\.py`: [\d.]+ M, ([\d.]*\d) M,"),
        ("adapter/madgwick", r"M, -, ([\d,]*\d),"),
        ("adapter/mahony", r"M, -, [\d,]+, ([\d,]*\d),"),
        ("adapter/ahrs-ekf", r"M, -, [\d,]+, [\d,]+, ([\d,]*\d)\)"))]
    out += [Claim(f"est_limits_{k.replace('/', '_').replace('@', '_at_')}", e, rx, "limits", k)
            for k, rx in (
        ("gyro_known/min", r"gyro integration alone holds\s+([\d.]*\d)-"),
        ("gyro_known/max", r"gyro integration alone holds\s+[\d.]+-([\d.]*\d) deg roll"),
        ("air_known/min", r"deg roll and air data ([\d.]*\d)-[\d.]+ deg \(3 to 30 s"),
        ("air_known/max", r"deg roll and air data [\d.]+-([\d.]*\d) deg \(3 to 30 s"),
        ("air_3/min", r"air data gives ([\d.]*\d)-[\d.]+ deg \(3 s low-pass\)"),
        ("air_3/max", r"air data gives [\d.]+-([\d.]*\d) deg \(3 s low-pass\)"),
        ("gyro/min", r"against the gyro's ([\d.]*\d)-"),
        ("gyro/max", r"against the gyro's [\d.]+-([\d.]*\d)\."),
        ("0.1@10/roll", r"0\.1 m/s at 10 Hz ([\d.]*\d) deg"),
        ("0.1@10/roll_sigma", r"0\.1 m/s at 10 Hz [\d.]+ deg\s+\(sigma ([\d.]*\d)\)"),
        ("0.1@100/roll", r"\(sigma [\d.]+\), at 100 Hz ([\d.]*\d) \("),
        ("0.1@100/roll_sigma", r"\(sigma [\d.]+\), at 100 Hz [\d.]+ \(([\d.]*\d)\)"),
        ("0.01@10/roll", r"0\.01 m/s at 10 Hz ([\d.]*\d) \("),
        ("0.01@10/roll_sigma", r"0\.01 m/s at 10 Hz [\d.]+ \(([\d.]*\d)\)"),
        ("0.01@100/roll", r"0\.01 m/s at 10 Hz [\d.]+ \([\d.]+\), at 100 Hz ([\d.]*\d) \("),
        ("0.01@100/roll_sigma", r"0\.01 m/s at 10 Hz [\d.]+ \([\d.]+\), at 100 Hz [\d.]+ "
                                r"\(([\d.]*\d)\)"),
        ("truth/roll", r"the true acceleration ([\d.]*\d)\. Pitch"),
        ("gnss/pitch_min", r"bank stays at ([\d.]*\d)-[\d.]+ deg in all four"))]
    # "stays at 0.33-0.36 deg in all four": the smallest and the largest of the four
    out.append(Claim("est_limits_gnss_pitch_max", e,
                     r"bank stays at [\d.]+-([\d.]*\d) deg in all four",
                     "limits", "gnss/pitch_max"))
    header = ("| geometry | rate error rms (deg/s) | the filter's std | wrong-sign samples |")
    for label, (fam, L) in GYRO_FREE_ROWS.items():
        key = f"{fam}@{L:g}/"
        keys = ([key + f"rms_{x}" for x in "xyz"] + [key + f"std_{x}" for x in "xyz"]
                + [key + "wrong_pct"])
        out += [Claim(f"array_gyro_free_{fam}_{L:g}[{i}]", a, _anchored(header, label), "gyro_free",
                      k, nth=i) for i, k in enumerate(keys)]
    out.append(Claim("array_gyro_free_arc12_severe_wrong", a,
                     _anchored(header, "`arc12`, 3 in (35 sensors)"), "gyro_free",
                     "arc12@0.0762/severe/wrong_pct", nth=7))
    out += [Claim("array_gyro_free_decided_min", a, r"by the NIS criterion in (\d+)-\d+ %",
                  "gyro_free", "decided_min"),
            Claim("array_gyro_free_decided_max", a, r"by the NIS criterion in \d+-(\d+) %",
                  "gyro_free", "decided_max")]
    return out


# ------------------------------------- figures of the current code once measured by hand
def _thesis_phase3() -> dict[str, float]:
    """The default study's Phase III calm case (``dualarc study``: 20 runs, seed 0, the
    thesis device): the complementary filter's re-initialisations (``run_case`` with
    ``keep_data``), the attitude each implied against the true one at its sample (deg): the
    median over every re-initialisation of pitch and roll (``reset/median``), the largest of
    each (``reset/pitch_max``, ``reset/roll_max``); and the rate-gyro array in closed loop
    (``array_attitude(method="rate-gyro", reference="estimate")`` on the case's own log, as
    the study flies and senses it): its largest pitch and roll error over the runs
    (``rate_gyro_closed/...``)."""
    from dataclasses import replace

    import numpy as np

    from dualarc.estimators.thesis_array import arc_readings_from_log, array_attitude
    from dualarc.sensors.array import thesis_array
    from dualarc.sensors.errors import get_preset
    from dualarc.sensors.simulate import measure
    from dualarc.studies.feasibility import CaseConfig, fly, run_case

    cfg = CaseConfig(scenario="phase3", turbulence=False, runs=20,
                     estimators=("complementary_filter",), keep_data=True)
    cf = run_case(cfg).data["complementary_filter"]
    r_plant, r_sensor = np.random.default_rng(cfg.seed_root()).spawn(2)
    traj = fly(cfg, r_plant)
    true_e = traj.euler
    d_p = np.abs(cf.trigger_pitch - true_e[..., 1])[np.isfinite(cf.trigger_pitch)]
    d_r = np.abs(cf.trigger_roll - true_e[..., 0])[np.isfinite(cf.trigger_roll)]
    out = {"reset/median": float(np.degrees(np.median(np.concatenate([d_p, d_r])))),
           "reset/pitch_max": float(np.degrees(d_p.max())),
           "reset/roll_max": float(np.degrees(d_r.max()))}
    spec = get_preset(cfg.sensors)  # as the study senses a case (its default hypotheses)
    spec = replace(spec, gyro=replace(spec.gyro, bias=(cfg.gyro_bias,) * 3,
                                      bias_slope=(cfg.bias_slope,) * 3))
    log = measure(traj, spec, r_sensor, array=thesis_array(cfg.n_per_arc, cfg.radius))
    att = array_attitude(arc_readings_from_log(log), method="rate-gyro", reference="estimate",
                         rates=log.gyro)
    for name, est, i in (("pitch", att.pitch, 1), ("roll", att.roll, 0)):
        err = (est - true_e[..., i] + np.pi) % (2 * np.pi) - np.pi
        out[f"rate_gyro_closed/{name}_max"] = float(np.degrees(np.abs(err).max()))
    return out


def _heldout_forward() -> dict[str, float]:
    """``python benchmarks/bench_heldout_nees.py`` (the forward filter, seeds 11-15, 12 runs):
    the cells the zero-rate onset test's paragraph quotes, the calm 30-deg turn with every
    aiding and Phase I in severe turbulence with GNSS: per case, aiding and quantity the mean
    of the five seeds' time-averaged NEES, their range and how many are inside, below and
    above the 99 % band (``<scenario> <turbulence>/<aiding>/<quantity>/<stat>``); the bands'
    tops (``band/<quantity>``)."""
    import numpy as np

    from dualarc.estimators import consistency as C

    bench = _bench("bench_heldout_nees")
    out: dict[str, float] = {}
    for scenario, turbulence, aiding in (("turn30", None, "none"), ("turn30", None, "gnss"),
                                         ("turn30", None, "air-data"),
                                         ("phase1", "severe", "gnss")):
        r = bench.case_nees(scenario, turbulence, aiding, list(range(11, 16)))
        for w, dof in C.DOF.items():
            x = np.asarray(r[w])
            lo, hi = C.band(dof, bench.RUNS)
            key = f"{scenario} {turbulence or 'calm'}/{aiding}/{w}"
            out.update({f"{key}/mean": float(x.mean()), f"{key}/min": float(x.min()),
                        f"{key}/max": float(x.max()), f"{key}/below": float(np.sum(x < lo)),
                        f"{key}/above": float(np.sum(x > hi)),
                        f"{key}/inside": float(np.sum((x >= lo) & (x <= hi)))})
    for w, dof in C.DOF.items():
        out[f"band/{w}"] = C.band(dof, bench.RUNS)[1]
    return out


def _heldout_fresh() -> dict[str, float]:
    """``python benchmarks/bench_heldout_nees.py --seeds 101-104`` and the same with
    ``--smoothed`` (12 runs a seed): seeds first drawn at commit ``e192de7``, after every
    change the held-out paragraphs describe.  Per pass (``forward``, ``smoothed``) the
    number of seed-cells (a case, an aiding, a quantity, a seed) whose time-averaged NEES
    lies above its 99 % band, below it, and in all (``<pass>/above``, ``/below``,
    ``/cells``)."""
    import numpy as np

    from dualarc.estimators import consistency as C

    bench = _bench("bench_heldout_nees")
    seeds = list(range(101, 105))
    out: dict[str, float] = {}
    for name, smoothed in (("forward", False), ("smoothed", True)):
        above = below = cells = 0
        for scenario, turbulence in bench.CASES:
            for aiding in bench.AIDINGS:
                r = bench.case_nees(scenario, turbulence, aiding, seeds, smoothed=smoothed)
                for w, dof in C.DOF.items():
                    x = np.asarray(r[w])
                    lo, hi = C.band(dof, bench.RUNS)
                    above += int(np.sum(x > hi))
                    below += int(np.sum(x < lo))
                    cells += x.size
        out.update({f"{name}/above": float(above), f"{name}/below": float(below),
                    f"{name}/cells": float(cells)})
    return out


def _gust_rate_smoothing() -> dict[str, float]:
    """The share of each angular gust rate's standard deviation that
    ``TurbulenceConfig(smoothing_time=0.05)`` keeps, ``sqrt(int Phi / (1 + (omega T)^2) / int
    Phi)`` over the forming filter's spectrum (:func:`~dualarc.plant.turbulence.analytic_psd`)
    at the thesis condition (Phase III's airspeed and altitude, severe von Karman, L = 2500
    ft, a 9.144 m span), as ``tests/test_turbulence.py`` computes it for u, v and w: per rate
    and the range over p, q, r."""
    import math

    import numpy as np
    from scipy import integrate

    from dualarc.plant.scenarios import THESIS_SCALE_LENGTH, get_scenario
    from dualarc.plant.turbulence import TurbulenceConfig, analytic_psd

    cond = get_scenario("phase3").condition
    cfg = TurbulenceConfig(model="von_karman", level="severe", scale_length=THESIS_SCALE_LENGTH)
    T = 0.05
    out: dict[str, float] = {}
    for c in "pqr":
        def psd(w, c=c):
            return analytic_psd(c, np.array([w]), cfg, cond.airspeed, cond.altitude, 9.144)[0]
        total = integrate.quad(psd, 0, np.inf, limit=400)[0]
        kept = integrate.quad(lambda w, psd=psd: psd(w) / (1 + (w * T) ** 2), 0, np.inf,
                              limit=400)[0]
        out[c] = math.sqrt(kept / total)
    out["min"], out["max"] = min(out.values()), max(out.values())
    return out


def _broad_checks() -> dict[str, float]:
    """Checks on the two shared BROAD trials, the causal filter's defaults (``estimate(log)``,
    with the magnetometer): the standard error of the mean of the difference of the squared
    inclination errors against causal VQF 6D over 10 s blocks of the movement samples (deg^2,
    ``tests/test_filter_real.py``'s ``_block_se``) and that difference (``<trial>/se``,
    ``<trial>/diff``); the inclination RMSE lost with the gyro samples taken as instantaneous
    (``FilterConfig(gyro_sample="instantaneous")``, deg; ``instant_loss_min``/``_max`` over the
    trials); on trial 15 the magnetometer's horizontal direction, turned into NED with the
    reference attitude, averaged (circular mean) over the movement samples less over the rest
    (deg, ``15/field_turn``)."""
    import numpy as np
    import vqf

    from dualarc.attitude import quat_to_dcm
    from dualarc.estimators.filter import FilterConfig, estimate
    from dualarc.frames import quaternion_from_frames, vectors_from_body
    from dualarc.readers import broad_rmse, inclination_error, read_broad

    out: dict[str, float] = {}
    folder = shared_data() / "broad"
    for name, key in (("02_undisturbed_slow_rotation_B", "02"),
                      ("15_undisturbed_fast_translation_A", "15")):
        log = read_broad(folder / f"{name}.hdf5")
        est = estimate(log)
        inst = estimate(log, config=FilterConfig(gyro_sample="instantaneous"))
        out[f"{key}/instant_loss"] = float(np.degrees(broad_rmse(inst, log) - broad_rmse(est, log)))
        g, a = (np.ascontiguousarray(vectors_from_body(x[0], "FLU")) for x in (log.gyro, log.accel))
        peer = quaternion_from_frames(vqf.VQF(log.dt).updateBatch(g, a)["quat6D"], "FLU", "ENU")
        e_o = np.degrees(inclination_error(est.quaternion, log.reference_quaternion)[0])
        e_p = np.degrees(inclination_error(peer[None], log.reference_quaternion)[0])
        move = log.truth["movement"][0]
        m = np.isfinite(e_o) & np.isfinite(e_p) & move
        d = e_o[m] ** 2 - e_p[m] ** 2
        blocks = np.floor((log.time[m] - log.time[m][0]) / 10.0).astype(int)
        means = np.array([d[blocks == k].mean() for k in np.unique(blocks)])
        out[f"{key}/diff"] = float(d.mean())
        out[f"{key}/se"] = float(means.std(ddof=1) / np.sqrt(means.size))
        if key == "15":
            q = log.reference_quaternion[0]
            ok = np.isfinite(q).all(axis=-1) & np.isfinite(log.magnetometer[0]).all(axis=-1)
            m_n = np.einsum("nij,nj->ni", quat_to_dcm(q[ok]), log.magnetometer[0][ok])
            psi = np.exp(1j * np.arctan2(m_n[:, 1], m_n[:, 0]))
            turn = np.angle(np.mean(psi[move[ok]]) / np.mean(psi[~move[ok]]))
            out["15/field_turn"] = float(abs(np.degrees(turn)))
    loss = [out["02/instant_loss"], out["15/instant_loss"]]
    out["instant_loss_min"], out["instant_loss_max"] = min(loss), max(loss)
    return out


def _unit_check_cost() -> dict[str, float]:
    """What ``SensorLog``'s unit and plausibility checks cost on a log of 10 million samples (a
    still sensor with white noise, 100 Hz): ``SensorLog.from_arrays`` with them against
    without (``metadata={"unit_check": False}``), best of 3: the extra wall time (s) and the
    extra peak of the temporaries numpy allocates (MB, ``tracemalloc``); and what an
    interpreter holds (``VmRSS``, MiB) after estimating a 3,000-sample log with
    ``filter.estimate`` (numpy, scipy.special, numba and the compiled kernels), then with
    h5py imported too, in a process of its own (``rss/estimate``, ``rss/h5py``)."""
    import subprocess
    import sys
    import time
    import tracemalloc

    import numpy as np

    from dualarc.sensors.log import SensorLog

    n = 10_000_000
    rng = np.random.default_rng(0)
    gyro = 0.002 * rng.standard_normal((n, 3))
    acc = np.array([0.0, 0.0, -9.80665]) + 0.03 * rng.standard_normal((n, 3))
    t = np.arange(n) / 100.0
    best: dict[bool, tuple[float, float]] = {}
    for _ in range(3):
        for check in (False, True):
            tracemalloc.start()
            t0 = time.perf_counter()
            SensorLog.from_arrays(gyro, acc, time=t, metadata={"unit_check": check})
            wall = time.perf_counter() - t0
            peak = tracemalloc.get_traced_memory()[1] / 1e6
            tracemalloc.stop()
            w, m = best.get(check, (np.inf, np.inf))
            best[check] = (min(w, wall), min(m, peak))
    out = {"check_s": best[True][0] - best[False][0], "check_mb": best[True][1] - best[False][1]}
    code = ("import numpy as np\n"
            "from dualarc.estimators.filter import estimate\n"
            "from dualarc.sensors.log import SensorLog\n"
            "def rss():\n"
            "    line = [x for x in open('/proc/self/status') if x.startswith('VmRSS:')][0]\n"
            "    return int(line.split()[1]) / 1024.0\n"
            "t = np.arange(3000) / 100.0\n"
            "g = 0.1 * np.sin(t)[:, None] * np.ones(3)\n"
            "a = np.tile([0.0, 0.0, -9.80665], (3000, 1))\n"
            "estimate(SensorLog.from_arrays(g, a, rate_hz=100.0))\n"
            "print(rss())\n"
            "import h5py\n"
            "print(rss())\n")
    text = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                          text=True).stdout.split()
    out["rss/estimate"], out["rss/h5py"] = float(text[0]), float(text[1])
    return out


def _array_section_time() -> dict[str, float]:
    """``dualarc.studies.array_section.array_rate_section(out_dir)`` with its defaults (50
    filter runs, 20 fault runs), in a fresh interpreter (its imports and figure included):
    the call's wall time (s)."""
    import subprocess
    import sys
    import tempfile

    code = ("import sys, time\n"
            "from dualarc.studies.array_section import array_rate_section\n"
            "t0 = time.perf_counter()\n"
            "array_rate_section(sys.argv[1])\n"
            "print(time.perf_counter() - t0)\n")
    with tempfile.TemporaryDirectory() as tmp:
        text = subprocess.run([sys.executable, "-c", code, tmp], check=True,
                              capture_output=True, text=True).stdout
    return {"wall_s": float(text.split()[-1])}


def _dilution_sensitivity() -> dict[str, float]:
    """The smoother's backward start with ``smoother.BACKWARD_TILT_DILUTION`` at 10 and 1000
    instead of its 100 (set on the module for the run, then restored): the held-out rows
    without aiding of ``python benchmarks/bench_heldout_nees.py --smoothed`` (seeds 11-15, 12
    runs, :func:`bench_heldout_nees.case_nees`), the largest difference of a seed's
    time-averaged tilt NEES from the default's over the rows, the seeds and both dilutions
    (``tilt_diff_max``), and of a row's mean over the seeds (``tilt_mean_diff_max``)."""
    import numpy as np

    from dualarc.estimators import smoother

    bench = _bench("bench_heldout_nees")
    seeds = list(range(11, 16))
    default = smoother.BACKWARD_TILT_DILUTION
    tilt: dict[float, list[np.ndarray]] = {}
    try:
        for d in (default, 10.0, 1000.0):
            smoother.BACKWARD_TILT_DILUTION = d
            tilt[d] = [np.asarray(bench.case_nees(sc, tu, "none", seeds, smoothed=True)["tilt"])
                       for sc, tu in bench.CASES]
    finally:
        smoother.BACKWARD_TILT_DILUTION = default
    diff = [np.abs(a - b) for d in (10.0, 1000.0) for a, b in zip(tilt[d], tilt[default],
                                                                  strict=True)]
    mean = [abs(a.mean() - b.mean()) for d in (10.0, 1000.0)
            for a, b in zip(tilt[d], tilt[default], strict=True)]
    return {"tilt_diff_max": float(max(x.max() for x in diff)),
            "tilt_mean_diff_max": float(max(mean))}


def _hand_measured_claims() -> list[Claim]:
    """Claims of figures of the current code that were measured by hand when written."""
    e, g, n = "docs/estimators.md", r"([\d.]*\d)", r"[\d.]+"
    spec = [
        (e, "est_cf_reset_median", r"re-initialisation is off by " + g + " deg in the median",
         "thesis_phase3", "reset/median"),
        (e, "est_cf_reset_pitch", r"deg in the median and up to " + g + r" deg\s+\(pitch\)",
         "thesis_phase3", "reset/pitch_max"),
        (e, "est_cf_reset_roll", r"\(pitch\) / " + g + r" deg \(roll\) \(the default study",
         "thesis_phase3", "reset/roll_max"),
        ("docs/study.md", "study_cf_reset_median", r"resets the filter to an attitude off by "
         + g + " deg in the median", "thesis_phase3", "reset/median"),
        ("docs/study.md", "study_cf_reset_pitch", r"in the median and up to\s+" + g
         + r" deg \(pitch\) / [\d.]+ deg \(roll\) on Phase III", "thesis_phase3",
         "reset/pitch_max"),
        ("docs/study.md", "study_cf_reset_roll", r"deg \(pitch\) / " + g
         + r" deg \(roll\) on Phase III", "thesis_phase3", "reset/roll_max"),
        (e, "est_rate_gyro_closed_pitch", r"variant in closed loop fails too \(" + g
         + " deg pitch", "thesis_phase3", "rate_gyro_closed/pitch_max"),
        (e, "est_rate_gyro_closed_roll", r"variant in closed loop fails too \(" + n
         + " deg pitch and " + g + " deg roll", "thesis_phase3", "rate_gyro_closed/roll_max"),
        (e, "est_limits_air_gravity_3", r"its tilt error in the turn is " + g
         + r" deg\s+median at a 3 s", "limits", "air_gravity/3"),
        (e, "est_limits_air_gravity_10", r"median at a 3 s low-pass and " + g + " deg at 10 s",
         "limits", "air_gravity/10"),
        (e, "est_limits_z_sigma_min", r"which the bank turns into pitch \(its sigma is\s+" + g
         + "-", "limits", "gnss/z_sigma_bank_min"),
        (e, "est_limits_z_sigma_max", r"which the bank turns into pitch \(its sigma is\s+" + n
         + "-" + g + " deg there", "limits", "gnss/z_sigma_bank_max"),
        ("docs/plant.md", "plant_gust_rate_smoothing_min",
         r"more for the angular gust rates \(" + g + "-", "gust_rate_smoothing", "min"),
        ("docs/plant.md", "plant_gust_rate_smoothing_max",
         r"more for the angular gust rates \(" + n + "-" + g + ", by the same integral",
         "gust_rate_smoothing", "max"),
        ("docs/reliability.md", "faults_beyond_min", r"fault beyond the bound reaches " + g
         + " to", "fault_table", "beyond/tilt_sigma_min"),
        ("docs/reliability.md", "faults_beyond_max", r"fault beyond the bound reaches " + n
         + r" to ([\d,]*\d) sigma", "fault_table", "beyond/tilt_sigma_max"),
    ]
    out = [Claim(name, f, rx, m, k) for f, name, rx, m, k in spec]
    out.append(Claim("est_dilution_sensitivity", e, r"in place of 100 give tilt NEES within\s+"
                     + g + " of it on the rows without aiding", "dilution_sensitivity",
                     "tilt_diff_max", slow=True))
    out.append(Claim("array_section_time", "docs/array-rates.md",
                     r"\(`array_rates_section\.png`, about (\d+) s with its defaults",
                     "array_section_time", "wall_s", tolerance=0.5))
    r = "docs/reliability.md"
    out += [Claim("rel_unit_check_s", r, r"go in chunks: the checks add " + g + " s",
                  "unit_check_cost", "check_s", tolerance=0.5),
            Claim("rel_unit_check_mb", r, r"the checks add [\d.]+ s\s+and " + g + " MB of",
                  "unit_check_cost", "check_mb", tolerance=0.1),
            Claim("rel_rss_estimate", r, r"process holds before the log is " + g + " MiB",
                  "unit_check_cost", "rss/estimate", tolerance=0.1),
            Claim("rel_rss_h5py", r, r"after estimating a 3,000-sample log; " + g
                  + " MiB with h5py", "unit_check_cost", "rss/h5py", tolerance=0.1)]
    broad = [("est_tie_se", r"over 10 s blocks, ([\d.]+e-\d+) deg\^2\)", "02/se"),
             ("est_instant_loss_min", r"as instantaneous samples both\s+trials lose about " + g
              + " deg", "instant_loss_min"),
             ("est_instant_loss_max", r"as instantaneous samples both\s+trials lose about " + g
              + " deg", "instant_loss_max"),
             ("est_field_turn_15", r"its horizontal direction differs by " + g + " deg between",
              "15/field_turn")]
    out += [Claim(name, e, rx, "broad_checks", k, needs="broad") for name, rx, k in broad]
    t30, p1 = "turn30 calm", "phase1 severe"
    held = [
        ("none_tilt_mean", r"without aiding [\d.]+ \[[\d.-]+\] -> " + g, f"{t30}/none/tilt/mean"),
        ("none_tilt_min", r"without aiding [\d.]+ \[[\d.-]+\] -> [\d.]+ \[" + g + "-",
         f"{t30}/none/tilt/min"),
        ("none_tilt_max", r"without aiding [\d.]+ \[[\d.-]+\] -> [\d.]+ \[[\d.]+-" + g + r"\]",
         f"{t30}/none/tilt/max"),
        ("none_tilt_inside", r"-> [\d.]+ \[[\d.-]+\] \(inside on (\d+) of 5 seeds",
         f"{t30}/none/tilt/inside"),
        ("gnss_tilt_mean", r"^\s*GNSS [\d.]+ -> " + g + ", its bias", f"{t30}/gnss/tilt/mean"),
        ("none_bias_mean", r"its bias [\d.]+ -> " + g + " without aiding", f"{t30}/none/bias/mean"),
        ("air_tilt_below", r"with air data its tilt is below the\s+band on all (\d+) \(",
         f"{t30}/air-data/tilt/below"),
        ("air_tilt_mean", r"band on all \d+ \(" + g + ", conservative",
         f"{t30}/air-data/tilt/mean"),
        ("p1_gnss_bias_max", r"turbulence with GNSS \(bias " + g + " against",
         f"{p1}/gnss/bias/max"),
        ("band_bias", r"turbulence with GNSS \(bias [\d.]+ against " + g + ", one seed",
         "band/bias"),
        ("band_tilt", r"tilt without aiding \(3\.81\s+against " + g + r"\), which the onset",
         "band/tilt"),
        ("p1_gnss_bias_max_before", r"its bias \(" + g + r" against [\d.]+\), the one cell still",
         f"{p1}/gnss/bias/max"),
        ("band_bias_before", r"its bias \([\d.]+ against " + g + r"\), the one cell still",
         "band/bias")]
    out += [Claim(f"est_heldout_fwd_{name}", e, rx, "heldout_forward", k, slow=True)
            for name, rx, k in held]
    fresh = [("cells", r"seeds 101-104 \(12 runs each, (\d+) seed-cells", "forward/cells"),
             ("fwd_above", r"`--smoothed`\): forward (\d+) above its band", "forward/above"),
             ("sm_above", r"forward \d+ above its band and smoothed (\d+);", "smoothed/above"),
             ("fwd_below", r"below it:\s+forward (\d+), smoothed", "forward/below"),
             ("sm_below", r"forward \d+, smoothed (\d+), all in", "smoothed/below")]
    out += [Claim(f"est_heldout_fresh_{name}", e, rx, "heldout_fresh", k, slow=True)
            for name, rx, k in fresh]
    return out


MEASURES: dict[str, Callable[[], dict[str, Any]]] = {
    "design": _design, "design_more": _design_more,
    "design_400": _pcrb_monte_carlo(400, 1, "builtin"),
    "design_jsbsim": _pcrb_monte_carlo(50, 0, "jsbsim"),
    "store": _store, "arc_sweeps": _arc_sweeps, "sf_std": _sf_std, "sf_speed": _sf_speed,
    "montecarlo_1000": _montecarlo(1000), "montecarlo_10000": _montecarlo(10000),
    "sweep_cold": _sweep_cold, "default_study": _default_study,
    "jsbsim_study": _jsbsim_study, "kernel_defaults": _kernel_defaults,
    "suite_cold": _suite_cold, "broad_trials": _broad_trials,
    "real_consistency": _real_consistency,
    "readers_speed": _readers_speed, "isa": _isa, "fault_table": _fault_table,
    "memory_10M": _memory(), "memory_10M_blocks": _memory("--paths", "cli-hdf5", "cli-ulog"),
    "memory_10M_extra": _memory("--paths", "api-array", "api-array-estimate", "api-full"),
    "memory_10M_big_chunks": _memory("--paths", "cli-hdf5-big-chunks"),
    "memory_10M_one_chunk": _memory("--paths", "cli-hdf5", "cli-hdf5-one-chunk"),
    "memory_2M": _memory("--samples", "2000000", "--plot", "--paths",
                                                   "cli-npz", "cli-csv", "cli-hdf5", "cli-ulog"),
    "aircraft": _aircraft, "gnss_aiding": _gnss_aiding, "px4_default": _px4_default,
    "smoothing_bound": _smoothing_bound,
    "trim": _trim, "jumps": _jumps, "scenarios": _scenarios, "turns": _turns,
    "no_altitude_hold": _no_altitude_hold, "short_period": _short_period,
    "bench_plant": _bench_plant, "array_bounds": _array_bounds,
    "consistency": _consistency(False), "consistency_smoothed": _consistency(True),
    "memory_300k": _memory("--samples", "300000", "--paths", "cli-npz", "cli-hdf5", "api-top",
                           "--plot"),
    "air_turn": _air_turn, "heldout_smoothed": _heldout_smoothed, "gnss_fusions": _gnss_fusions,
    "smoother_speed": _smoother_speed, "zero_phase": _zero_phase, "mekf_speed": _mekf_speed,
    "limits": _limits, "gyro_free": _gyro_free, "array_study": _array_study,
    "fdi": _fdi, "gravity_alone": _gravity_alone,
    "rest_onset": _rest_onset, "thesis_phase3": _thesis_phase3,
    "heldout_forward": _heldout_forward, "heldout_fresh": _heldout_fresh,
    "gust_rate_smoothing": _gust_rate_smoothing,
    "broad_checks": _broad_checks, "unit_check_cost": _unit_check_cost,
    "array_section_time": _array_section_time, "dilution_sensitivity": _dilution_sensitivity,
    "broad_benchmark": _broad_benchmark, "broad_benchmark_zero_phase": _broad_benchmark_zero_phase,
    "broad_benchmark_consistency": _broad_benchmark_consistency,
    "broad_benchmark_heading": _broad_benchmark_heading,
    "broad_benchmark_rows": _broad_benchmark_rows,
    "broad_benchmark_aligned": _broad_benchmark_aligned,
}

CLAIMS: list[Claim] = [
    *_design_claims(),
    *_scale_claims(),
    *_study_claims(),
    *_readme_claims(),
    *_small_claims(),
    *_fault_claims(),
    *_memory_claims(),
    *_estimators_claims(),
    *_plant_claims(),
    *_array_claims(),
    *_quick_bench_claims(),
    *_array_study_claims(),
    *_fdi_claims(),
    *_hand_measured_claims(),
]
