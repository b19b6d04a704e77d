"""The offline smoother (``dualarc.estimators.smoother.smooth``) against the forward filter and
VQF, causal and offline, on the shared BROAD trials, and its speed.

Run on demand::

    python benchmarks/bench_smoother.py                 # the BROAD table, 200,000 samples timed
    python benchmarks/bench_smoother.py --samples 400000 --repeats 3
    python benchmarks/bench_smoother.py --zero-phase    # also: where offlineVQF's lead comes from
    python benchmarks/bench_smoother.py --aligned       # also: against the reference aligned

The table is the inclination RMSE (deg) over the movement samples (``broad_rmse``) of
``estimate(log)`` (the forward filter, default models), ``smooth(log)`` (same models),
``vqf.VQF(dt).updateBatch`` (causal, 6D) and ``vqf.offlineVQF`` (forward-backward, 6D).  The
timing: BROAD trial 02 tiled to ``--samples``, best of ``--repeats`` (a shared machine: the
minimum is the least disturbed run), ``smooth`` on a ready ``SensorLog`` (both passes and the
fusion) against ``offlineVQF`` on the arrays, in the same process.

``--zero-phase`` adds a diagnosis (:func:`zero_phase_table`): ``offlineVQF``'s last step,
restated in :func:`zero_phase_inclination`, run on three gyro-bias series (VQF's own fused
bias, ``smooth``'s, the forward filter's).  If the three give the same RMSE, the bias is not
what separates ``smooth`` from ``offlineVQF``; the zero-phase low-pass is.

``--aligned`` adds the same table scored against the reference read at the gyro's times
(``dualarc.sensors.timing.reference_delay`` and ``aligned_reference``: BROAD's reference runs
about half a sample ahead of its IMU), which no longer counts the clocks' offset as error.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import platform
import time
from pathlib import Path

import numpy as np

from _timing import best_of
from dualarc.estimators.filter import estimate
from dualarc.estimators.smoother import smooth
from dualarc.frames import quaternion_from_frames, vectors_from_body
from dualarc.readers import broad_rmse, read_broad
from dualarc.sensors.log import SensorLog
from dualarc.sensors.timing import aligned_reference, reference_delay

ROOT = Path(__file__).resolve().parents[1]


def _broad_dir() -> Path:
    env = os.environ.get("DUALARC_SHARED_DATA")
    data = Path(env) if env else (ROOT / ".." / "shared" / "data").resolve()
    return data / "broad"


def aligned(log: SensorLog) -> SensorLog:
    """``log`` with its reference read at the gyro's times (its delay found from the rates)."""
    ref = log.reference_quaternion[0]
    delay = reference_delay(log.gyro[0], ref, log.dt)[0]
    return dataclasses.replace(log, reference_quaternion=aligned_reference(ref, delay)[None])


def table(files: list[Path], align: bool = False) -> list[str]:
    """The inclination table (see the module doc); ``align``: against the reference read at
    the gyro's times (:func:`aligned`)."""
    import vqf

    out = ["| trial | forward `estimate` | `smooth` | `vqf.VQF(dt).updateBatch` | "
           "`vqf.offlineVQF` | smooth / offlineVQF |", "|---|---|---|---|---|---|"]
    for f in files:
        log = read_broad(f)
        # VQF on the IMU's own z-up axes (FLU), its ENU quaternion back into body FRD -> NED
        g = np.ascontiguousarray(vectors_from_body(log.gyro[0], "FLU"))
        a = np.ascontiguousarray(vectors_from_body(log.accel[0], "FLU"))
        causal = vqf.VQF(log.dt).updateBatch(g, a)["quat6D"]
        offline = vqf.offlineVQF(g, a, None, log.dt)["quat6D"]
        scored = aligned(log) if align else log
        r = [broad_rmse(estimate(log), scored), broad_rmse(smooth(log), scored),
             broad_rmse(quaternion_from_frames(causal, "FLU", "ENU")[None], scored),
             broad_rmse(quaternion_from_frames(offline, "FLU", "ENU")[None], scored)]
        deg = [f"{np.degrees(v):.3f}" for v in r]
        out.append(f"| {f.stem} | " + " | ".join(deg) + f" | {r[1] / r[3]:.3f} |")
    return out


def _integrate(gyro: np.ndarray, bias: np.ndarray, dt: float) -> np.ndarray:
    """Body -> quasi-inertial quaternions (N, 4), ``q_k = q_{k-1} (x) exp((w_k - b_k) dt / 2)``
    from the identity (a rate sample is the mean over the interval before it)."""
    from dualarc.attitude import rotvec_to_quat

    steps = rotvec_to_quat((gyro - bias) * dt)
    q = np.empty_like(steps)
    w, x, y, z = 1.0, 0.0, 0.0, 0.0
    for k, (a, b, c, d) in enumerate(steps.tolist()):
        w, x, y, z = (w * a - x * b - y * c - z * d, w * b + x * a + y * d - z * c,
                      w * c - x * d + y * a + z * b, w * d + x * c - y * b + z * a)
        n = math.sqrt(w * w + x * x + y * y + z * z)
        w, x, y, z = w / n, x / n, y / n, z / n
        q[k] = (w, x, y, z)
    return q


def zero_phase_inclination(gyro: np.ndarray, accel: np.ndarray, bias: np.ndarray, dt: float,
                           tau: float = 3.0, combine: str = "cascade") -> np.ndarray:
    """Body FRD -> NED quaternions (N, 4; heading arbitrary) from the algorithm of
    ``vqf.offlineVQF``'s last step (``vqf/cpp/offline_vqf.cpp``, ``../shared/notes/smoothing.md``)
    on a given gyro bias (N, 3) rad/s: the gyro integrated with that bias into a quasi-inertial
    frame, the accelerometer rotated into it and low-passed forward and backward (the
    second-order Butterworth of time constant ``tau``, VQF's ``tauAcc``), and each sample
    turned so that its zero-phase low-passed specific force points up.  Written for this
    diagnosis from the published algorithm (its start of the low-pass differs: the forward
    pass starts at the mean over the first ``tau``, the backward one at the last output).
    ``combine="average"`` instead averages the two one-sided low-passes, each run over the
    raw samples in its own direction (the backward one started at the mean over the last
    ``tau``): the structure of a two-filter smoother whose passes each low-pass the
    accelerometer causally in their own time.  Above the cut-off the cascade attenuates a
    frequency ``w`` as ``|H(w)|^2`` (about ``(w_c / w)^4``), the average as ``Re H(w)``
    (about ``(w_c / w)^2``); at the cut-off the average passes nothing and the cascade half."""
    from scipy.signal import lfilter, lfilter_zi

    from dualarc.attitude import quat_multiply, quat_rotate
    from dualarc.estimators.models.signals import butterworth2

    q3 = _integrate(gyro, bias, dt)
    f = quat_rotate(q3, accel)
    b0, b1, b2, a1, a2 = butterworth2(tau, dt)
    b, a = np.array([b0, b1, b2]), np.array([1.0, a1, a2])
    zi = lfilter_zi(b, a)
    first = max(1, int(tau / dt))
    if combine not in ("cascade", "average"):
        raise ValueError(f"argument 'combine' must be 'cascade' or 'average'; got {combine!r}")
    for j in range(3):
        fwd, _ = lfilter(b, a, f[:, j], zi=zi * f[:first, j].mean())
        if combine == "cascade":
            f[:, j] = lfilter(b, a, fwd[::-1], zi=zi * fwd[-1])[0][::-1]
        else:
            bwd = lfilter(b, a, f[::-1, j], zi=zi * f[-first:, j].mean())[0][::-1]
            f[:, j] = 0.5 * (fwd + bwd)
    up = f / np.linalg.norm(f, axis=1, keepdims=True)  # specific force at rest: up, -z in NED
    axis = np.cross(up, [0.0, 0.0, -1.0])
    s = np.linalg.norm(axis, axis=1)
    half = 0.5 * np.arctan2(s, -up[:, 2])
    s[s == 0.0] = 1.0
    turn = np.column_stack([np.cos(half), (np.sin(half) / s)[:, None] * axis])
    return quat_multiply(turn, q3)


#: The columns of :func:`zero_phase_rows`: key, the table's header.
ZERO_PHASE = (("offline_vqf", "`vqf.offlineVQF`"),
              ("cascade_vqf_bias", "its last step on VQF's fused bias"),
              ("cascade_smooth_bias", "... on `smooth`'s bias"),
              ("cascade_forward_bias", "... on the forward filter's bias"),
              ("average_smooth_bias", "the two one-sided low-passes averaged, on `smooth`'s "
                                      "bias"),
              ("smooth", "`smooth`"))


def zero_phase_rows(files: list[Path]) -> dict[str, dict[str, float]]:
    """Per trial (its file's stem) the inclination RMSE (deg) of each column of
    :data:`ZERO_PHASE`: ``offlineVQF``, :func:`zero_phase_inclination` on three biases
    (``cascade_*``), its ``combine="average"`` on ``smooth``'s bias, and ``smooth``."""
    import vqf

    out: dict[str, dict[str, float]] = {}
    for f in files:
        log = read_broad(f)
        g = np.ascontiguousarray(vectors_from_body(log.gyro[0], "FLU"))
        a = np.ascontiguousarray(vectors_from_body(log.accel[0], "FLU"))
        off = vqf.offlineVQF(g, a, None, log.dt)
        sm = smooth(log)
        biases = (vectors_from_body(off["bias"], "FLU"), sm.bias[0], estimate(log).bias[0])
        r = [broad_rmse(quaternion_from_frames(off["quat6D"], "FLU", "ENU")[None], log)]
        r += [broad_rmse(zero_phase_inclination(log.gyro[0], log.accel[0], b, log.dt)[None],
                         log) for b in biases]
        r.append(broad_rmse(zero_phase_inclination(log.gyro[0], log.accel[0], sm.bias[0],
                                                   log.dt, combine="average")[None], log))
        r.append(broad_rmse(sm, log))
        out[f.stem] = {k: float(np.degrees(v)) for (k, _), v in zip(ZERO_PHASE, r, strict=True)}
    return out


def zero_phase_table(files: list[Path]) -> list[str]:
    """:func:`zero_phase_rows` as a Markdown table, with the mean over the trials."""
    rows = zero_phase_rows(files)
    out = ["| trial | " + " | ".join(h for _, h in ZERO_PHASE) + " |",
           "|---|" + "---|" * len(ZERO_PHASE)]
    for stem, r in rows.items():
        out.append(f"| {stem} | " + " | ".join(f"{r[k]:.3f}" for k, _ in ZERO_PHASE) + " |")
    m = [np.mean([r[k] for r in rows.values()]) for k, _ in ZERO_PHASE]
    out.append(f"| mean of {len(rows)} | " + " | ".join(f"{v:.3f}" for v in m) + " |")
    return out


#: The timed calls of :func:`timings`: key, the row's label.
TIMED = (("smooth", "dualarc `smooth(log)` (both passes + fusion)"),
         ("estimate", "dualarc `estimate(log)` (forward only)"),
         ("offline_vqf", "`vqf.offlineVQF`"),
         ("update_batch", "`vqf.VQF.updateBatch` (causal)"))


def timings(samples: int = 200_000, repeats: int = 3) -> dict[str, float]:
    """BROAD trial 02 tiled to ``samples``: the best wall time (s) of ``repeats`` calls per
    key of :data:`TIMED`, ``smooth``'s CPU time of one more call (``smooth_cpu``), the ratio
    of ``smooth``'s wall time to ``offlineVQF``'s (``smooth_over_offline``) and the sample
    rate (``rate_hz``)."""
    import vqf

    log0 = read_broad(_broad_dir() / "02_undisturbed_slow_rotation_B.hdf5")
    reps = -(-samples // log0.n_samples)
    g = np.ascontiguousarray(np.tile(log0.gyro[0], (reps, 1))[:samples])
    a = np.ascontiguousarray(np.tile(log0.accel[0], (reps, 1))[:samples])
    log = SensorLog.from_arrays(g, a, rate_hz=log0.sample_rate)
    calls = {"smooth": lambda: smooth(log), "estimate": lambda: estimate(log),
             "offline_vqf": lambda: vqf.offlineVQF(g, a, None, log0.dt),
             "update_batch": lambda: vqf.VQF(log0.dt).updateBatch(g, a)}
    out = {key: best_of(calls[key], repeats) for key, _ in TIMED}
    t0 = time.process_time()
    smooth(log)
    out["smooth_cpu"] = time.process_time() - t0
    out["smooth_over_offline"] = out["smooth"] / out["offline_vqf"]
    out["rate_hz"] = log0.sample_rate
    return out


def timing(samples: int, repeats: int) -> list[str]:
    r = timings(samples, repeats)
    out = [f"BROAD 02 tiled to {samples} samples at {r['rate_hz']:.1f} Hz, 6-axis, best of "
           f"{repeats}", "", "| call | time (s) | samples/s |", "|---|---|---|"]
    out += [f"| {name} | {r[key]:.3f} | {samples / r[key] / 1e6:.2f} M |" for key, name in TIMED]
    out.append(f"\n`smooth` CPU time (both threads) {r['smooth_cpu']:.3f} s; wall / offlineVQF "
               f"{r['smooth_over_offline']:.2f}")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=200_000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--zero-phase", action="store_true",
                    help="also offlineVQF's last step on three gyro-bias series")
    ap.add_argument("--aligned", action="store_true",
                    help="also the table against the reference aligned to the gyro's clock")
    args = ap.parse_args(argv)
    files = sorted(_broad_dir().glob("*.hdf5"))
    if not files:
        print(f"no BROAD trials under {_broad_dir()}")
        return 1
    print(f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}\n")
    print("Inclination RMSE (deg) over the movement samples, default models\n")
    print("\n".join(table(files)))
    print()
    if args.aligned:
        print("The same against the reference read at the gyro's times (reference_delay)\n")
        print("\n".join(table(files, align=True)))
        print()
    if args.zero_phase:
        print("offlineVQF's last step (the zero-phase low-pass) on three gyro biases, "
              "inclination RMSE (deg)\n")
        print("\n".join(zero_phase_table(files)))
        print()
    print("\n".join(timing(args.samples, args.repeats)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
