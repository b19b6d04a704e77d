"""The experiments behind docs/array-rates.md that are not tests or `dualarc design --array-rates`.

Run on demand::

    python benchmarks/bench_array_rates.py            # both, about 4 minutes
    python benchmarks/bench_array_rates.py fdi        # gyro fault detection only
    python benchmarks/bench_array_rates.py gyro-free  # gyro-free rates only

1. Gyro fault detection (seeds 21-23) on the thesis device and the chosen geometry (airframe
   triads at 4 m, Table 4.32 study A): false alarms over 2 h of Phases I-III (calm and severe
   turbulence, 120 runs of 10 s per cell) and 1.1 h of the banked turns; a stuck axis (output
   frozen, or frozen with its noise on) from a random onset in 1-8 s on a random axis, 40
   runs per cell, with the innovations alone and with the frozen-output check; bias jumps of
   1 and 5 deg/s and a 0.5 deg/s/s drift in Phase III.
2. Gyro-free rates on Phase III (calm, thesis sensors, 10 runs): rank-12 dual arcs at 3 in,
   0.3 m, 1 m and the airframe triads at 4 m; the 3 in arcs again in severe turbulence (seed
   2).
"""

from __future__ import annotations

import sys

import numpy as np

from dualarc.design import array_study as S
from dualarc.estimators import array_rates as AR
from dualarc.plant.scenarios import run_scenario
from dualarc.sensors.array import thesis_array
from dualarc.sensors.simulate import measure
from dualarc.units import DEG

CHOSEN = (S.study_geometry("airframe", 4.0), "adxrs450-adxl326-a")


def _pct(x: float) -> str:
    return f"{100 * x:.0f} %"


#: The geometries of :func:`fdi_results`: name, (geometry, grade).
FDI_GEOMETRIES = (("thesis device", (thesis_array(), "thesis")), ("chosen geometry", CHOSEN))

#: The bias faults of :func:`fdi_results`: kind, magnitude (rad/s, or rad/s per s).
FDI_BIAS_FAULTS = (("jump", 1.0 * DEG), ("jump", 5.0 * DEG), ("drift", 0.5 * DEG))


def fdi_results() -> dict[str, dict]:
    """Per geometry of :data:`FDI_GEOMETRIES` the Monte Carlo of ``fdi_monte_carlo``:
    ``phases`` (Phases I-III, seed 21: false alarms and the stuck axes), ``turns`` (the
    banked turns' false alarms, seed 22) and ``bias`` (per fault of :data:`FDI_BIAS_FAULTS`:
    kind, magnitude and its result, Phase III, seed 23)."""
    out = {}
    for name, (geo, grade) in FDI_GEOMETRIES:
        r = S.fdi_monte_carlo(geo, grade, S.FdiSettings(runs=40, false_alarm_runs=120, seed=21,
                                                        kinds=("stuck", "stuck-noisy")))
        t = S.fdi_monte_carlo(geo, grade, S.FdiSettings(runs=0, false_alarm_runs=10, seed=22,
                                                        kinds=(), scenarios=("turn60", "turn30")))
        bias = [(kind, mag, S.fdi_monte_carlo(geo, grade, S.FdiSettings(
                    runs=40, false_alarm_runs=0, seed=23, kinds=(kind,), magnitude=mag,
                    scenarios=("phase3",), onset_window=(2.0, 4.0))))
                for kind, mag in FDI_BIAS_FAULTS]
        out[name] = {"geometry": geo, "grade": grade, "phases": r, "turns": t, "bias": bias}
    return out


def moved_within_1s(cell: dict) -> float:
    """The share of a stuck cell's runs flagged within 1 s by the innovations alone, among
    those whose true rate moved by more than 2 deg/s in that second (NaN: none moved)."""
    moved = np.array(cell["rate_moved_within_1s_deg_s"])
    d = np.array(cell["innovations"]["delay_s"])
    return float(np.mean(d[moved > 2.0] <= 1.0)) if np.any(moved > 2.0) else float("nan")


def fdi() -> None:
    for name, res in fdi_results().items():
        geo, grade, r, t = res["geometry"], res["grade"], res["phases"], res["turns"]
        print(f"== {name} ({geo.M} sensors, {grade})")
        print(f"  false alarms: {r['false_alarms']} in {r['flight_h']:.2f} h of Phases I-III, "
              f"{t['false_alarms']} in {t['flight_h']:.2f} h of banked turns")
        for c in r["cells"]:
            if c["fault"] is None:
                continue
            inn, frz = c["innovations"], c["with_frozen_check"]
            print(f"  {c['scenario']} turbulence={c['turbulence']!s:5} {c['fault']:11s} "
                  f"innovations within 1 s {_pct(inn['within_1s'])}, where the rate moved "
                  f"> 2 deg/s {_pct(moved_within_1s(c))}; with the frozen check "
                  f"{_pct(frz['within_1s'])} (isolated {_pct(frz['isolated'])}, max "
                  f"{np.max(frz['delay_s']):.2f} s)")
        for kind, mag, j in res["bias"]:
            for c in j["cells"]:
                if c["fault"] is None:
                    continue
                d = np.array(c["innovations"]["delay_s"])
                print(f"  {kind} {mag / DEG:g} deg/s{'/s' if kind == 'drift' else ''}, "
                      f"turbulence={c['turbulence']!s:5}: within 1 s {_pct(np.mean(d <= 1))}, "
                      f"3 s {_pct(np.mean(d <= 3))}, median {np.median(d):.2f} s, isolated "
                      f"{_pct(c['innovations']['isolated'])}")


#: The geometries of :func:`gyro_free_rows`: family, baseline (m).
GYRO_FREE = (("arc12", 0.0762), ("arc12", 0.3), ("arc12", 1.0), ("airframe", 4.0))


def gyro_free_rows(turbulence: str | None = None,
                   geometries: tuple[tuple[str, float], ...] = GYRO_FREE) -> list[dict]:
    """Gyro-free rates on Phase III (calm, or ``turbulence`` flown from seed 2; thesis
    sensors, 10 runs) per geometry of ``geometries`` (default :data:`GYRO_FREE`): the rate
    error's rms and the filter's std per axis (deg/s), the share of runs whose sign is
    decided and of the samples (rate above 0.1 rad/s) of the wrong sign."""
    tr = (run_scenario("phase3").repeat_run(10) if turbulence is None else
          run_scenario("phase3", turbulence=turbulence, rng=np.random.default_rng(2), batch=10))
    out = []
    for fam, L in geometries:
        log = measure(tr, "thesis", np.random.default_rng(2), array=S.study_geometry(fam, L))
        g = AR.array_rate_estimate(log)
        w = log.truth["omega"]
        e = g.rates - w
        live = np.isfinite(e).all(axis=-1)
        big = live & (np.linalg.norm(w, axis=-1) > 0.1)
        out.append({"family": fam, "baseline_m": L,
                    "rms": np.sqrt(np.mean(e[live] ** 2, axis=0)) / DEG,
                    "std": np.sqrt(np.mean(g.std[live] ** 2, axis=0)) / DEG,
                    "decided": float(g.sign_determined.mean()),
                    "wrong": float(np.mean(np.einsum("...i,...i->...", g.rates, w)[big] < 0))})
    return out


def gyro_free() -> None:
    for turbulence, geometries in ((None, GYRO_FREE), ("severe", GYRO_FREE[:1])):
        print(f"== gyro-free rates, Phase III {turbulence or 'calm'}, thesis sensors, 10 runs")
        for r in gyro_free_rows(turbulence, geometries):
            print(f"  {r['family']} L = {r['baseline_m']:g} m: error rms "
                  f"{np.round(r['rms'], 2)} deg/s, the filter's std {np.round(r['std'], 2)}, "
                  f"sign decided {_pct(r['decided'])}, wrong-sign samples "
                  f"{100 * r['wrong']:.1f} %")


if __name__ == "__main__":
    what = sys.argv[1] if len(sys.argv) > 1 else "all"
    if what in ("all", "fdi"):
        fdi()
    if what in ("all", "gyro-free"):
        gyro_free()
