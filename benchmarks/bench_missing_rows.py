"""The missing-rows test of ``read_broad`` on real BROAD trials (``docs/reliability.md``, "Rows
missing from a BROAD trial"): per trial, whether the intact file is flagged (a false alarm),
its threshold, and how many of ``--gaps`` blocks of ``--rows`` rows, removed at seeded
positions inside the movement phase, are found at their row.

    python benchmarks/bench_missing_rows.py [FOLDER] [--rows 10 30] [--gaps 20] [--seed 1]

FOLDER holds the ``.hdf5`` trials (default: ``$DUALARC_SHARED_DATA/broad``).
"""

from __future__ import annotations

import argparse
import os
import warnings
from pathlib import Path

import numpy as np

from dualarc.readers import read_broad
from dualarc.readers_rows import check_missing_rows
from dualarc.sensors.log import SensorLogWarning


def _found(q: np.ndarray, w: np.ndarray, rate: float, at: int, rows: int) -> bool:
    keep = np.r_[0:at, at + rows : q.shape[0]]
    meta: dict = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SensorLogWarning)
        check_missing_rows(q[keep], w[keep], rate, meta)
    return at in [r["row"] for r in meta.get("rows_missing", {}).get("rows", [])]


def trial(path: Path, rows: list[int], gaps: int, rng: np.random.Generator) -> str:
    """One trial's line: intact flagged or not, the threshold, the gaps found per size."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", SensorLogWarning)
        log = read_broad(path)
    flagged = [str(w.message) for w in caught if "rows missing" in str(w.message)]
    check = log.metadata["rows_missing_check"]
    q, w, rate = log.reference_quaternion[0], log.gyro[0], log.sample_rate
    move = np.flatnonzero(log.truth["movement"][0])
    move = move[(move > 100) & (move < log.n_samples - 200)]
    at = rng.choice(move, gaps)
    found = {m: sum(_found(q, w, rate, int(a), m) for a in at) for m in rows}
    return (f"{path.stem[:34]:34s} steps {check['steps_tested']:6d}  threshold z "
            f"{check['threshold_z']:5.1f}  intact: {'FLAGGED' if flagged else 'ok':7s}  "
            + "  ".join(f"{m} rows: {found[m]}/{gaps}" for m in rows))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    default = Path(os.environ.get("DUALARC_SHARED_DATA", "../shared/data")) / "broad"
    ap.add_argument("folder", nargs="?", type=Path, default=default)
    ap.add_argument("--rows", type=int, nargs="+", default=[10, 30])
    ap.add_argument("--gaps", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    for path in sorted(args.folder.glob("*.hdf5")):
        print(trial(path, args.rows, args.gaps, rng), flush=True)


if __name__ == "__main__":
    main()
