"""More claims of ``benchmarks/refresh_docs.py``: the figures of the documents' results tables
and sentences, each with the measurement that regenerates it (:data:`MEASURES`, :data:`CLAIMS`,
added to the registry of ``refresh_docs``).  Each measurement returns a flat dict of values in
the unit the document prints; its docstring names the command behind the figures.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from doc_registry import Claim, row_claims

__all__ = ["CLAIMS", "MEASURES"]

DEG = math.pi / 180.0
G0 = 9.80665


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
    b = P.attitude_pcrb(traj, mode="gnss")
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
            bound = P.attitude_pcrb(traj, mode=mode)
            mc = P.mekf_monte_carlo(traj, runs=runs, rng=rng, mode=mode)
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


MEASURES: dict[str, Callable[[], dict[str, Any]]] = {
    "design": _design, "design_more": _design_more,
    "design_400": _pcrb_monte_carlo(400, 1, "builtin"),
    "design_jsbsim": _pcrb_monte_carlo(50, 0, "jsbsim"),
}

CLAIMS: list[Claim] = [
    *_design_claims(),
]
