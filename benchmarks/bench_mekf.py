"""The thesis's MEKF (the one filter's thesis preset) and the peer filters: run-steps per second.

Run on demand (not part of the test suite)::

    python benchmarks/bench_mekf.py                  # table, Phase III, batch of 20 runs
    python benchmarks/bench_mekf.py --batch 100 --turbulence severe
    python benchmarks/bench_mekf.py --json           # machine-readable

What it times, each the fastest of ``--repeats`` after a warm-up (numba compilation):

* :class:`dualarc.estimators.thesis_mekf.ThesisMekf` ``(MekfParameters.table_4_7()).run(log)``
  over the batch: the thesis pipeline fed the true attitude (``reference="truth"``, the
  thesis's run; ``covariance="full"``, its default, and ``"diag"``), split into the array
  algorithm's observation (:func:`~dualarc.estimators.thesis_mekf.thesis_observation`, numpy)
  and the one filter's compiled loop (:func:`dualarc.estimators.filter.run_loop` with the
  preset's :class:`~dualarc.estimators.models.VectorObservation`), and the closed loop
  (``reference="filter"``: the array's reference is the filter's own previous estimate, one
  call of the compiled loop per sample);
* the peers, each on one run: ahrs Madgwick / Mahony ``updateIMU`` and EKF ``update``, VQF
  ``update`` (+ ``getQuat6D``) and ``updateBatch``, Fusion ``update_no_magnetometer``
  (+ ``get_quaternion``), called directly, and through the adapters of
  :mod:`dualarc.estimators.peers` (unit and frame conversion included).  Peers whose package
  is missing are skipped with a note.

Input: Phase III of the built-in plant (10 s at 100 Hz; ``--turbulence`` none or a MIL-F-8785C
level) flown ``--batch`` times, the thesis sensors with the dual-arc array
(:func:`dualarc.sensors.simulate.measure`: 29 accelerometers and the gyro).

This benchmark timed the earlier MEKF kernel (``estimators/mekf_kernel.py``, its streaming
``Mekf.step`` and a profile of one step) until issue 19 retired it; the one filter's
streaming cost is ``benchmarks/bench_streaming.py``, its batch throughput
``benchmarks/bench_filter_speed.py``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
from collections.abc import Callable
from importlib import metadata

import numpy as np

from _timing import best_of


def _machine() -> dict:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    vers = {}
    for dist in ("numpy", "scipy", "numba", "ahrs", "imufusion", "vqf"):
        try:
            vers[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            vers[dist] = None
    return {"cpu": cpu, "cores": os.cpu_count(), "system": platform.system(),
            "python": platform.python_version(), "versions": vers}


def make_log(batch: int, turbulence: str | None = None, seed: int = 0):
    """Phase III flown ``batch`` times, sensed by the thesis sensors and array."""
    from dualarc.plant.scenarios import run_scenario
    from dualarc.sensors.array import thesis_array
    from dualarc.sensors.simulate import measure

    r_plant, r_sensor = np.random.default_rng(seed).spawn(2)
    traj = run_scenario("phase3", turbulence=turbulence, rng=r_plant, batch=batch)
    return measure(traj, "thesis", r_sensor, array=thesis_array())


def _row(name: str, mode: str, steps: int, seconds: float, note: str = "") -> dict:
    return {"estimator": name, "mode": mode, "steps": steps, "seconds": seconds,
            "per_s": steps / seconds, "us_per_step": 1e6 * seconds / steps, "note": note}


def bench_thesis(log, repeats: int) -> tuple[list[dict], dict]:
    """The preset over the batch (open and closed loop) and its split."""
    from dualarc.estimators import filter as F
    from dualarc.estimators.models import VectorObservation
    from dualarc.estimators.thesis_mekf import (
        ITERATIONS,
        THESIS_SIGMA_G,
        MekfParameters,
        ThesisMekf,
        thesis_config,
        thesis_observation,
    )
    from dualarc.units import G0

    params = MekfParameters.table_4_7()
    b, n = log.n_runs, log.n_samples
    steps = b * n
    rows = []
    for cov in ("full", "diag"):
        t = best_of(lambda cov=cov: ThesisMekf(params, covariance=cov).run(log), repeats)
        rows.append(_row("thesis MEKF", f"ThesisMekf.run, truth-fed, B={b}, {cov}", steps, t,
                         "run-steps/s"))
    # the split of the open loop: the array's observation, then the one filter
    t_obs = best_of(lambda: thesis_observation(log, "signal-differencing"), repeats)
    y, _ = thesis_observation(log, "signal-differencing")
    dt = float(np.median(np.diff(log.time)))
    model = VectorObservation(y, THESIS_SIGMA_G * G0, iterations=ITERATIONS, is_truth=True)
    plan = F.prepare(log, model, config=thesis_config(params, dt),
                     initial=np.array([1.0, 0.0, 0.0, 0.0]))
    outs = F.loop_outputs(plan, "full")
    t_loop = best_of(lambda: F.run_loop(plan, outs), repeats)
    t_prep = best_of(lambda: F.prepare(log, model, config=thesis_config(params, dt),
                                       initial=np.array([1.0, 0.0, 0.0, 0.0])), repeats)
    closed = ThesisMekf(params, reference="filter", covariance="diag")
    t_closed = best_of(lambda: closed.run(log), max(1, repeats // 2))
    rows.append(_row("thesis MEKF", f"ThesisMekf.run, closed loop, B={b}, diag", steps,
                     t_closed, "one compiled-loop call per sample"))
    split = {"observation_us": 1e6 * t_obs / steps, "prepare_us": 1e6 * t_prep / steps,
             "loop_us": 1e6 * t_loop / steps,
             "total_full_us": rows[0]["us_per_step"]}
    return rows, split


def _peer_direct(name: str, log, q_true) -> tuple[str, Callable[[], object], int] | None:
    """Raw library calls on run 0 (no dualarc adapter)."""
    from dualarc.estimators.peers import Q_NWU_TO_NED, to_peer
    from dualarc.units import DEG, G0

    dt = float(np.median(np.diff(log.time)))
    g = np.ascontiguousarray(log.gyro[0])
    a = np.ascontiguousarray(log.accel[0])
    n = g.shape[0]
    q0 = q_true[0]
    if name in ("madgwick", "mahony", "ahrs-ekf"):
        import ahrs

        qp0 = to_peer(q0, Q_NWU_TO_NED)
        if name == "madgwick":
            flt, call = ahrs.filters.Madgwick(frequency=1 / dt), "updateIMU"
        elif name == "mahony":
            flt, call = ahrs.filters.Mahony(frequency=1 / dt), "updateIMU"
        else:
            flt, call = ahrs.filters.EKF(frequency=1 / dt, frame="NED"), "update"
        fn = getattr(flt, call)

        def run():
            q = qp0
            for k in range(1, n):
                q = fn(q, gyr=g[k], acc=a[k])
        return f"{call} per sample", run, n - 1
    if name == "fusion":
        import imufusion

        gd, ag = np.ascontiguousarray(g / DEG), np.ascontiguousarray(a / G0)
        st = imufusion.AhrsSettings()
        st.sample_rate, st.convention, st.gain = 1 / dt, imufusion.CONVENTION_NED, 0.5
        st.gyroscope_range, st.acceleration_rejection, st.rejection_timeout = 2000.0, 10.0, 5.0

        def run():
            f = imufusion.Ahrs()
            f.set_settings(st)
            upd, get = f.update_no_magnetometer, f.get_quaternion
            for k in range(1, n):
                upd(gd[k], ag[k])
                get()
        return "update_no_magnetometer + get_quaternion", run, n - 1
    if name == "vqf-stream":
        import vqf

        def run():
            f = vqf.VQF(dt)
            upd, get = f.update, f.getQuat6D
            for k in range(1, n):
                upd(g[k], a[k])
                get()
        return "update + getQuat6D", run, n - 1
    if name == "vqf-batch":
        import vqf

        def run():
            vqf.VQF(dt).updateBatch(g, a)
        return "updateBatch (one run)", run, n
    return None


PEER_MODULES = {"madgwick": "ahrs", "mahony": "ahrs", "ahrs-ekf": "ahrs", "fusion": "imufusion",
                "vqf-stream": "vqf", "vqf-batch": "vqf"}


def bench_peers(log, repeats: int) -> tuple[list[dict], list[str]]:
    from dualarc.estimators.peers import available_peers, run_peer

    q_true = np.asarray(log.truth["quaternion"][0], dtype=float)
    rows, notes = [], []
    avail = set(available_peers())
    slow = {"madgwick", "mahony", "ahrs-ekf"}
    for name, module in PEER_MODULES.items():
        try:
            __import__(module)
        except ImportError:
            notes.append(f"{name}: skipped, package '{module}' not installed "
                         "(pip install 'dualarc[peers]')")
            continue
        mode, fn, steps = _peer_direct(name, log, q_true)
        rows.append(_row(name, mode, steps, best_of(fn, 1 if name in slow else repeats),
                         "library called directly"))
    one = log.run(0)
    for name in ("gyro-only", "madgwick", "mahony", "ahrs-ekf", "fusion", "vqf"):
        if name not in avail:
            continue
        t = best_of(lambda name=name: run_peer(name, one, initial=q_true[0]),
                  1 if name in slow else repeats)
        rows.append(_row(name, "dualarc adapter (run_peer)", one.n_samples, t,
                         "units, frames, packaging included"))
    return rows, notes


def run(batch: int = 20, turbulence: str | None = None, repeats: int = 3,
        peers: bool = True) -> dict:
    from dualarc._jit import HAVE_NUMBA

    log = make_log(batch, turbulence)
    rows, split = bench_thesis(log, repeats)
    notes: list[str] = []
    if peers:
        prow, notes = bench_peers(log, repeats)
        rows += prow
    return {"machine": _machine(), "numba": HAVE_NUMBA, "scenario": "phase3",
            "turbulence": turbulence, "samples": log.n_samples,
            "rate_hz": 1.0 / float(np.median(np.diff(log.time))), "batch": batch,
            "rows": rows, "notes": notes, "thesis_split_us": split}


def _print(res: dict) -> None:
    m = res["machine"]
    v = ", ".join(f"{k} {x}" for k, x in m["versions"].items() if x)
    print(f"machine: {m['cpu']}, {m['cores']} cores, {m['system']}, python {m['python']}; {v}; "
          f"numba {'on' if res['numba'] else 'OFF'}")
    print(f"input: Phase III ({res['turbulence'] or 'calm'}), {res['samples']} samples at "
          f"{res['rate_hz']:g} Hz, thesis sensors and array; batch of {res['batch']} runs\n")
    print(f"{'estimator':14s} {'mode':44s} {'steps/s':>12s} {'us/step':>10s}  note")
    for r in res["rows"]:
        print(f"{r['estimator']:14s} {r['mode']:44s} {r['per_s']:12,.0f} "
              f"{r['us_per_step']:10.2f}  {r['note']}")
    for note in res["notes"]:
        print("note:", note)
    q = res["thesis_split_us"]
    rest = q["total_full_us"] - q["observation_us"] - q["prepare_us"] - q["loop_us"]
    print(f"\nthesis MEKF, truth-fed, full covariance (us per run-step): total "
          f"{q['total_full_us']:.2f} = array observation {q['observation_us']:.2f} + the "
          f"filter's prepare {q['prepare_us']:.2f} + its compiled loop {q['loop_us']:.2f} + "
          f"packaging and health record {rest:.2f}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batch", type=int, default=20, help="runs (default 20)")
    ap.add_argument("--turbulence", default=None, choices=("light", "moderate", "severe"),
                    help="MIL-F-8785C turbulence (default: calm air)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--no-peers", action="store_true")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    if args.batch < 1:
        ap.error("--batch must be at least 1")
    res = run(args.batch, args.turbulence, args.repeats, not args.no_peers)
    if args.json:
        print(json.dumps(res, indent=2, default=str))
    else:
        _print(res)
    return 0


if __name__ == "__main__":
    sys.exit(main())
