"""The fault table of ``docs/reliability.md`` (issue 20): every case of
``tests/fault_cases.py`` (``table()``) run with the default models, its largest tilt (and,
with a magnetometer, heading) error, the largest ratio of the error to the filter's own
sigma, and the health verdict with its reasons.

    python benchmarks/fault_table.py [--only name,name]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from dualarc.estimators.filter import estimate
from fault_cases import errors, table


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default="", help="comma-separated case names")
    args = ap.parse_args()
    only = {s for s in args.only.split(",") if s}
    print(f"{'case':22s} {'tilt max':>8s} {'/sigma':>7s} {'hdg max':>8s} {'/sigma':>7s}  "
          "verdict (reasons)")
    for case in table():
        if only and case.name not in only:
            continue
        models = case.models(case.log) if case.models else ()
        est = estimate(case.log, *models, covariance="full")
        e = errors(est, case.q_true)
        k = slice(None) if case.check is None else case.check
        tilt = np.degrees(e["tilt"][k])
        ratio = (e["tilt"] / e["tilt_sigma"])[k]
        hdg = np.degrees(e["heading"][k]) if case.heading else np.array([np.nan])
        hratio = (e["heading"] / e["heading_sigma"])[k] if case.heading else np.array([np.nan])
        run = est.metadata["health"]["runs"][0]
        why = "; ".join(run["reasons"])
        warn = est.metadata["health"].get("warnings", [])
        after = ""
        if "after_s" in case.extra:
            k_after = int(np.searchsorted(est.time, case.extra["after_s"]))
            after = (f" [{np.degrees(e['tilt'][k_after]):.2f} deg at t = "
                     f"{case.extra['after_s']:g} s]")
        hdg_max = f"{np.nanmax(hdg):8.2f} {np.nanmax(hratio):7.2f}" if case.heading else " " * 16
        print(f"{case.name:22s} {np.nanmax(tilt):8.2f} {np.nanmax(ratio):7.2f} {hdg_max}  "
              f"{est.metadata['health']['verdict']} ({why})" + (" [warning]" if warn else "")
              + after)


if __name__ == "__main__":
    main()
