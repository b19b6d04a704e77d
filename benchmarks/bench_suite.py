"""The test suite (``python -m pytest``) on a fresh install: cold (compiling) and warm.

Run on demand (not part of the test suite)::

    python benchmarks/bench_suite.py              # cold run, then one warm run
    python benchmarks/bench_suite.py --warm 0     # cold only
    python benchmarks/bench_suite.py --json

Clones the repository's committed HEAD into a fresh virtual environment
(``benchmarks/_clean_clone.py``), runs the README's test command there with ``--durations=15``
and reports the wall time, the CPU time, the machine's steal time, the pass/skip counts, the
slowest tests and whether the run stayed under the 4-minute target.  The real-data tests use
``DUALARC_SHARED_DATA`` when set, else ``../shared/data`` beside this repository when it
exists (otherwise they skip, as in any clone).
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _clean_clone import REPO, CleanInstall, load_average, machine, timed_run, wait_quiet

TARGET_S = 240.0


def _counts(text: str) -> dict[str, int]:
    last = [ln for ln in text.splitlines() if re.search(r"\d+ (passed|failed)", ln)]
    out: dict[str, int] = {}
    if last:
        for n, what in re.findall(r"(\d+) (passed|failed|skipped|errors?|xfailed|xpassed)",
                                  last[-1]):
            out[what] = int(n)
    return out


def _slowest(text: str, n: int = 15) -> list[str]:
    lines = text.splitlines()
    try:
        i = next(k for k, ln in enumerate(lines) if "slowest" in ln and "durations" in ln)
    except StopIteration:
        return []
    return [ln.strip() for ln in lines[i + 1: i + 1 + n] if re.match(r"\s*\d", ln)]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--warm", type=int, default=1, help="warm runs after the cold one "
                                                       "(default: 1)")
    p.add_argument("--repo", type=Path, default=REPO)
    p.add_argument("--wait-quiet", type=float, default=0.0, metavar="S",
                   help="before each run wait up to S seconds for the other processes of the "
                        "machine to use less than 0.3 cores (default: 0, do not wait)")
    p.add_argument("--keep", action="store_true")
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    results = []
    with CleanInstall(args.repo, keep=args.keep) as inst:
        env = inst.env()
        for i in range(1 + args.warm):
            quiet = wait_quiet(args.wait_quiet) if args.wait_quiet > 0 else None
            load = load_average()
            t = timed_run([str(inst.python), "-m", "pytest", "-q", "--durations=15",
                           "-p", "no:cacheprovider"], cwd=inst.clone, env=env)
            results.append({"run": "cold" if i == 0 else "warm", "wall_s": round(t.wall_s, 1),
                            "cpu_s": round(t.user_s + t.sys_s, 1),
                            "steal_pct": None if t.steal_pct is None else round(t.steal_pct, 1),
                            "load_average_before": load, "returncode": t.returncode,
                            "others_cpu_s": None if t.others_cpu_s is None
                            else round(t.others_cpu_s, 1),
                            "others_cores_before": None if quiet is None else round(quiet, 2),
                            "counts": _counts(t.stdout), "slowest": _slowest(t.stdout),
                            "real_data": "DUALARC_SHARED_DATA" in env})
        commit = inst.commit
    summary = {"benchmark": "test suite (python -m pytest) on a fresh install",
               "commit": commit, "machine": machine(), "target_s": TARGET_S, "runs": results}
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0 if all(r["returncode"] == 0 for r in results) else 1
    mach = summary["machine"]
    print(f"test suite on a fresh install of {commit}")
    print(f"machine: {mach['cpu']}, {mach['cores']} cores, {mach['memory_gib']} GiB, "
          f"{mach['os']}, Python {mach['python']}")
    for r in results:
        ok = "under" if r["wall_s"] < TARGET_S else "OVER"
        print(f"  {r['run']:4s}  wall {r['wall_s']:6.1f} s  cpu {r['cpu_s']:6.1f} s  other "
              f"processes' cpu {r['others_cpu_s']} s  steal {r['steal_pct']}%  {r['counts']}  "
              f"({ok} the {TARGET_S:.0f} s target)")
    print("  slowest tests of the cold run:")
    for line in results[0]["slowest"]:
        print(f"    {line}")
    return 0 if all(r["returncode"] == 0 for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
