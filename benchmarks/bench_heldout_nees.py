"""The forward filter's NEES on cases the consistency tests never run: held-out seeds and
scenarios outside ``tests/test_consistency.py``'s matrix (Phase I and II, the 30-deg turn,
the 60-deg turn in light and severe turbulence, level flight in moderate turbulence), each
without aiding, with air data and with GNSS, initial errors drawn from the filter's prior.

Run on demand::

    python benchmarks/bench_heldout_nees.py                 # seeds 11-15, 12 runs each
    python benchmarks/bench_heldout_nees.py --seeds 21-30 --smoothed

Per case: the mean of the seeds' time-averaged NEES, their range and on how many seeds it
lies inside the 99 % band of ``consistency.band`` (below / above it counted apart), for tilt
(2 dof), heading (1) and bias (3).  A case above its band on a seed is what a held-out score
would find first (this battery found the light-turbulence turn with air data at a bias NEES
of 27.6, fixed in commit 2d704b9).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from dualarc.estimators import consistency as C

CASES = (("phase1", "severe"), ("phase2", None), ("phase2", "severe"), ("turn30", None),
         ("turn60", "light"), ("turn60", "severe"), ("level", "moderate"))
AIDINGS = ("none", "air-data", "gnss")
RUNS = 12


def _seeds(text: str) -> list[int]:
    a, _, b = text.partition("-")
    try:
        lo, hi = int(a), int(b or a)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"--seeds must be N or N-M; got {text!r}") from exc
    if hi < lo:
        raise argparse.ArgumentTypeError(f"--seeds must be N-M with M >= N; got {text!r}")
    return list(range(lo, hi + 1))


def case_nees(scenario: str, turbulence: str | None, aiding: str, seeds: list[int],
              smoothed: bool = False) -> dict[str, np.ndarray]:
    """The time-averaged NEES per seed (tilt, heading, bias) of one case."""
    out: dict[str, list[float]] = {w: [] for w in C.DOF}
    for seed in seeds:
        flight = C.level_scenario(30.0) if scenario == "level" else scenario
        res = C.monte_carlo(flight, rng=np.random.default_rng(seed), runs=RUNS,
                            models=aiding, turbulence=turbulence, smoothed=smoothed)
        for w in C.DOF:
            out[w].append(res.time_average(w))
    return {w: np.asarray(v) for w, v in out.items()}


def _cell(x: np.ndarray, dof: int) -> str:
    lo, hi = C.band(dof, RUNS)
    below, above = int(np.sum(x < lo)), int(np.sum(x > hi))
    inside = x.size - below - above
    return (f"{x.mean():5.2f} [{x.min():.2f}-{x.max():.2f}] {inside}/{x.size}"
            + (f" ({below} below)" if below else "") + (f" ({above} ABOVE)" if above else ""))


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seeds", type=_seeds, default=_seeds("11-15"),
                   help="seeds N-M (default 11-15, outside the tests' 1-10)")
    p.add_argument("--smoothed", action="store_true", help="the smoother's NEES instead")
    a = p.parse_args()
    bands = {w: C.band(d, RUNS) for w, d in C.DOF.items()}
    print(f"{RUNS} runs per seed, seeds {a.seeds[0]}-{a.seeds[-1]}, "
          f"{'smoothed' if a.smoothed else 'forward'}; 99 % bands "
          + ", ".join(f"{w} {lo:.2f}-{hi:.2f}" for w, (lo, hi) in bands.items()))
    print("| case | aiding | tilt | heading | bias |")
    print("|---|---|---|---|---|")
    t0 = time.perf_counter()
    for scenario, turbulence in CASES:
        for aiding in AIDINGS:
            r = case_nees(scenario, turbulence, aiding, a.seeds, a.smoothed)
            print(f"| {scenario} {turbulence or 'calm'} | {aiding} | "
                  + " | ".join(_cell(r[w], C.DOF[w]) for w in C.DOF) + " |", flush=True)
    print(f"({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
