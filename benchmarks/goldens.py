"""Record or check the golden outputs of ``tests/golden_cases.py`` (issue 19: the refactor of
the estimator keeps them to the last bit).

    python benchmarks/goldens.py --check            # every case, the default study included
    python benchmarks/goldens.py --write            # record them (a change of numbers on
                                                    # purpose: the commit says why)
    python benchmarks/goldens.py --check --only broad_02_default,study_quick

The filter cases and ``study_quick`` also run in the suite (``tests/test_goldens.py``);
``study_default`` is the main job as ``dualarc`` runs it (20 runs per case, seed 0, the peer
filters included), about two minutes on 2 cores, so it runs here only.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import golden_cases as G

STUDIES = {"study_quick": ["study", "--quick"], "study_default": ["study"]}


def _study(args: list[str]) -> dict[str, str]:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "report"
        subprocess.run([sys.executable, "-m", "dualarc", *args, "--out", str(out), "-q"],
                       check=True)
        return G.study_record(out)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    mode = p.add_mutually_exclusive_group(required=True)
    mode.add_argument("--write", action="store_true", help="record the goldens")
    mode.add_argument("--check", action="store_true", help="compare with the goldens")
    p.add_argument("--only", default=None, help="comma-separated case names")
    a = p.parse_args()
    names = [*G.FILTER_CASES, *STUDIES]
    if a.only:
        names = [n for n in names if n in a.only.split(",")]
    failed = 0
    for name in names:
        if name in STUDIES:
            hashes, dec = _study(STUDIES[name]), {}
        else:
            need, run = G.FILTER_CASES[name]
            if need is not None and not (G.data_dir() / need).exists():
                print(f"{name}: skipped (no {G.data_dir() / need})")
                continue
            hashes, dec = G.estimate_record(run())
        if a.write:
            G.save(name, hashes, dec)
            print(f"{name}: written")
            continue
        problems = G.compare(name, hashes, dec)
        failed += bool(problems)
        print(f"{name}: " + ("identical" if not problems else "; ".join(problems)))
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
