"""The default job (``dualarc`` with no arguments) from a fresh install: cold and warm.

Run on demand (not part of the test suite)::

    python benchmarks/bench_default_job.py            # cold run, then 2 warm runs
    python benchmarks/bench_default_job.py --warm 3   # more warm runs
    python benchmarks/bench_default_job.py --json     # machine-readable

Clones the repository's committed HEAD into a temporary folder, installs it into a fresh
virtual environment (``benchmarks/_clean_clone.py``: no numba cache, so the first run compiles
every kernel as a new user's does) and runs ``dualarc`` there: once cold (compiling), then
``--warm`` times with the cache the first run left.  Reported for each run: wall time, the CPU
time of the processes (user + system), the machine's steal time over the run (CPU time the
hypervisor gave to other guests: on a shared virtual machine a busy neighbour slows every
figure) and whether the run stayed under its target (cold 120 s, warm 45 s).  The machine is
described in the output.
"""

from __future__ import annotations

import argparse
import json
import re
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _clean_clone import REPO, CleanInstall, load_average, machine, timed_run, wait_quiet

TARGET_COLD_S = 120.0
TARGET_WARM_S = 45.0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--warm", type=int, default=2, help="warm runs after the cold one "
                                                       "(default: 2)")
    p.add_argument("--repo", type=Path, default=REPO, help="repository to clone (default: "
                                                           "this one)")
    p.add_argument("--wait-quiet", type=float, default=0.0, metavar="S",
                   help="before each run wait up to S seconds for the other processes of the "
                        "machine to use less than 0.3 cores (default: 0, do not wait)")
    p.add_argument("--keep", action="store_true", help="keep the clone and its environment")
    p.add_argument("--json", action="store_true", help="print JSON only")
    p.add_argument("--report-to", type=Path, default=None, metavar="DIR",
                   help="copy the last run's report folder here (its numbers come from the "
                        "clean clone)")
    args = p.parse_args(argv)

    results = []
    with CleanInstall(args.repo, keep=args.keep) as inst:
        for i in range(1 + args.warm):
            kind = "cold" if i == 0 else "warm"
            out = inst.work / f"report-{i}"
            quiet = wait_quiet(args.wait_quiet) if args.wait_quiet > 0 else None
            load = load_average()
            t = timed_run([str(inst.dualarc), "--out", str(out)], cwd=inst.work,
                          env=inst.env())
            if t.returncode != 0:
                print(t.stderr[-3000:], file=sys.stderr)
                return 1
            compiled = "numba kernel(s), first run only" in t.stderr
            # the final line of each kernel's compile (dualarc.kernels.compile_progress)
            lines = re.findall(r"^compiling .* \d+/\d+ \(first run only\): .*, done .*$",
                               t.stderr, flags=re.M)
            results.append({
                "run": kind, "wall_s": round(t.wall_s, 1),
                "cpu_s": round(t.user_s + t.sys_s, 1),
                "steal_pct": None if t.steal_pct is None else round(t.steal_pct, 1),
                "idle_pct": None if t.idle_pct is None else round(t.idle_pct, 1),
                "load_average_before": load, "compiled": compiled,
                "others_cpu_s": None if t.others_cpu_s is None else round(t.others_cpu_s, 1),
                "others_cores_before": None if quiet is None else round(quiet, 2),
                "compile_lines": lines,
                "target_s": TARGET_COLD_S if kind == "cold" else TARGET_WARM_S,
                "result_lines": t.stdout.strip().splitlines(),
            })
        commit = inst.commit
        if args.report_to is not None:
            import shutil

            shutil.copytree(inst.work / f"report-{args.warm}", args.report_to,
                            dirs_exist_ok=True)
    warm = [r["wall_s"] for r in results if r["run"] == "warm"]
    summary = {"benchmark": "default job (dualarc, no arguments) from a fresh install",
               "commit": commit, "machine": machine(), "runs": results,
               "cold_wall_s": results[0]["wall_s"],
               "warm_wall_s_median": statistics.median(warm) if warm else None}
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    mach = summary["machine"]
    print(f"default job from a fresh install of {commit}")
    print(f"machine: {mach['cpu']}, {mach['cores']} cores, {mach['memory_gib']} GiB, "
          f"{mach['os']}, Python {mach['python']}")
    for r in results:
        ok = "under" if r["wall_s"] < r["target_s"] else "OVER"
        print(f"  {r['run']:4s}  wall {r['wall_s']:6.1f} s  cpu {r['cpu_s']:6.1f} s  other "
              f"processes' cpu {r['others_cpu_s']} s  steal {r['steal_pct']}%  ({ok} the "
              f"{r['target_s']:.0f} s target"
              f"{'; compiled kernels' if r['compiled'] else ''})")
    print("  result lines of the last run:")
    for line in results[-1]["result_lines"]:
        print(f"    {line}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
