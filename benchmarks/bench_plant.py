"""Plant benchmark: one 10 s scenario, a batch of 100, and JSBSim's f16 in the same run.

Run on demand (not part of the test suite)::

    python benchmarks/bench_plant.py            # prints a table
    python benchmarks/bench_plant.py --json     # machine-readable

Reported: wall time and real-time factor (simulated seconds per wall second) for

* one Phase III run (severe turbulence), including building the trajectory record;
* the same with the gusts pre-generated (plant only);
* a batch of 100 runs of Phase III with turbulence (aggregate real-time factor);
* JSBSim f16 trimmed at 300 kt / 20,000 ft, 10 s, with and without reading a truth record per
  step (when the ``jsbsim`` extra is installed),

and the ratio of our single-run real-time factor to JSBSim's.  Each figure is the fastest of
``--repeats`` runs after a warm-up (which also triggers numba compilation).
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))


def _best(fn, repeats: int) -> float:
    fn()  # warm-up (compilation, caches)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def run(repeats: int = 5, batch: int = 100) -> dict:
    from dualarc._jit import HAVE_NUMBA
    from dualarc.plant.scenarios import THESIS_SCALE_LENGTH, get_scenario, run_scenario
    from dualarc.plant.simulate import simulate, trim
    from dualarc.plant.turbulence import TurbulenceConfig, generate_gusts

    sc = get_scenario("phase3")
    tr = trim()
    cfg = TurbulenceConfig(model="von_karman", level="severe", scale_length=THESIS_SCALE_LENGTH)

    def one_full():
        run_scenario(sc, turbulence=True, rng=np.random.default_rng(0), trim_result=tr)

    gusts1 = generate_gusts(cfg, airspeed=sc.condition.airspeed, altitude=sc.condition.altitude,
                            wingspan=30 * 0.3048, duration=sc.duration, dt=sc.dt,
                            rng=np.random.default_rng(0))

    def one_plant():
        simulate(sc.duration, dt=sc.dt, inputs=sc.inputs, initial=tr, gusts=gusts1, law=sc.law)

    def many():
        run_scenario(sc, turbulence=True, rng=np.random.default_rng(0), batch=batch,
                     trim_result=tr)

    t_full = _best(one_full, repeats)
    t_plant = _best(one_plant, repeats)
    t_batch = _best(many, max(1, repeats // 2))
    out = {
        "machine": f"{platform.processor() or platform.machine()}, {platform.system()}, "
        f"python {platform.python_version()}",
        "numba": HAVE_NUMBA,
        "dt_s": sc.dt,
        "duration_s": sc.duration,
        "single_run_s": t_full,
        "single_run_rtf": sc.duration / t_full,
        "single_run_plant_only_s": t_plant,
        "single_run_plant_only_rtf": sc.duration / t_plant,
        f"batch{batch}_s": t_batch,
        f"batch{batch}_aggregate_rtf": batch * sc.duration / t_batch,
    }
    try:
        import jsbsim_reference as jr

        if jr.jsbsim_available():
            best = {}
            for read in (False, True):
                runs = [jr.fly_f16_trimmed(duration=10.0, read_outputs=read) for _ in range(
                    repeats + 1)][1:]
                best[read] = min(r["wall_s"] for r in runs)
            out["jsbsim_f16_s"] = best[False]
            out["jsbsim_f16_rtf"] = 10.0 / best[False]
            out["jsbsim_f16_with_reads_s"] = best[True]
            out["jsbsim_f16_with_reads_rtf"] = 10.0 / best[True]
            out["ratio_single_rtf_to_jsbsim"] = out["single_run_rtf"] / out["jsbsim_f16_rtf"]
            out["ratio_single_rtf_to_jsbsim_with_reads"] = (
                out["single_run_rtf"] / out["jsbsim_f16_with_reads_rtf"]
            )
        else:
            out["jsbsim"] = "not installed (pip install 'dualarc[jsbsim]')"
    except ImportError as exc:  # pragma: no cover
        out["jsbsim"] = f"unavailable: {exc}"
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--batch", type=int, default=100)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    res = run(args.repeats, args.batch)
    if args.json:
        print(json.dumps(res, indent=2))
    else:
        for k, v in res.items():
            print(f"{k:42s} {v:.4g}" if isinstance(v, float) else f"{k:42s} {v}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
