"""MEKF and peer filters: streaming updates per second and batch run-steps per second.

Run on demand (not part of the test suite)::

    python benchmarks/bench_mekf.py               # table + profile of the streaming MEKF
    python benchmarks/bench_mekf.py --json        # machine-readable

Input, the same for every filter: a 100 Hz gyro + 3-axis accelerometer log (``--seconds``, 60 s
by default) of a body rotating about its centre of gravity on all three axes (rates up to
20 deg/s), thesis sensor errors (gyro bias 0.2 deg/s, gyro noise 0.387 deg/s, accelerometer
noise 0.038 m/s^2); the batch has ``--batch`` runs (100) of the same motion with independent
noise.  Reported, each the fastest of ``--repeats`` after a warm-up (numba compilation):

* the project's streaming MEKF, ``Mekf(params).step(gyro, dt, vector=a - f, R_vector=R)`` per
  sample (a = 0 here: ``vector = -f``), and its batch ``estimate(...)`` over the batch
  (run-steps/s, ``covariance='diag'`` and ``'full'``);
* the peers, each on one run: ahrs Madgwick / Mahony ``updateIMU`` and EKF ``update``, VQF
  ``update`` (+ ``getQuat6D``) and ``updateBatch``, Fusion ``update_no_magnetometer``
  (+ ``get_quaternion``), called directly, and through the adapters of
  :mod:`dualarc.estimators.peers` (unit and frame conversion included).  Peers whose package
  is missing are skipped with a note.

The streaming target is 100,000 updates/s for the gyro + 3-axis accelerometer case; the
profile section splits one streaming step into its compiled arithmetic, numba's per-call
dispatch, and the Python around it.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from collections.abc import Callable
from importlib import metadata

import numpy as np

from _timing import best_of

DT = 0.01
TARGET = 100_000.0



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


def make_log(seconds: float, batch: int, seed: int = 0):
    """Rotation about the CG on all axes; the accelerometer sees gravity only."""
    from dualarc.attitude import euler_to_quat, quat_to_dcm
    from dualarc.estimators.peers import gyro_only
    from dualarc.sensors.errors import get_preset
    from dualarc.sensors.log import SensorLog
    from dualarc.units import DEG, G0

    spec = get_preset("thesis")
    n = round(seconds / DT) + 1
    t = np.arange(n) * DT
    w = DEG * np.stack([20.0 * np.sin(2 * np.pi * t / 8.0), 10.0 * np.sin(2 * np.pi * t / 5.0),
                        15.0 * np.cos(2 * np.pi * t / 7.0)], axis=-1)
    q0 = euler_to_quat(5 * DEG, 3 * DEG, 0.0)
    ideal = SensorLog(time=t, gyro=w[None], accel=np.tile([0.0, 0.0, -G0], (1, n, 1)))
    q = gyro_only(ideal, initial=q0).quaternion[0]  # truth (trapezoid, exact enough here)
    f = np.einsum("nji,j->ni", quat_to_dcm(q), np.array([0.0, 0.0, -G0]))
    rng = np.random.default_rng(seed)
    bias = np.asarray(spec.gyro.bias)
    gyro = w + bias + spec.gyro.noise_std * rng.standard_normal((batch, n, 3))
    acc = f + spec.accelerometer.noise_std * rng.standard_normal((batch, n, 3))
    meta = {"accel_noise_std": spec.accelerometer.noise_std,
            "gyro_noise_std": spec.gyro.noise_std}
    ref = np.ascontiguousarray(np.broadcast_to(q, (batch, n, 4)))
    return (SensorLog(time=t, gyro=gyro, accel=acc, reference_quaternion=ref, metadata=meta), q,
            spec)


def _row(name: str, mode: str, steps: int, seconds: float, note: str = "") -> dict:
    return {"estimator": name, "mode": mode, "steps": steps, "seconds": seconds,
            "per_s": steps / seconds, "us_per_step": 1e6 * seconds / steps, "note": note}


def bench_mekf(log, spec, repeats: int) -> tuple[list[dict], dict]:
    from dualarc.estimators.mekf import Mekf, MekfParameters, estimate
    from dualarc.estimators.mekf_kernel import F_VEC_USED

    params = MekfParameters.from_spec(spec, DT)
    g = np.ascontiguousarray(log.gyro[0])
    y = np.ascontiguousarray(-log.accel[0])  # a - f with a = 0
    n = g.shape[0]
    s_a = spec.accelerometer.noise_std
    R = np.eye(3) * (s_a**2 + 0.05**2)

    q0 = log.reference_quaternion[0, 0]

    def stream():
        m = Mekf(params, initial=q0)
        m.step(g[0], 0.0, vector=y[0], R_vector=R)
        for k in range(1, n):
            m.step(g[k], DT, vector=y[k], R_vector=R)

    t_stream = best_of(stream, repeats)

    def stream_lean():
        m = Mekf(params, initial=q0)
        m.advance(g[0], 0.0, vector=y[0], R_vector=R)
        for k in range(1, n):
            m.advance(g[k], DT, vector=y[k], R_vector=R)

    t_lean = best_of(stream_lean, repeats)
    m = Mekf(params, initial=q0)
    used = sum(bool(m.step(g[k], DT if k else 0.0, vector=y[k], R_vector=R)["flags"]
                    & F_VEC_USED) for k in range(n))
    rows = [_row("dualarc MEKF", "streaming Mekf.step", n - 1, t_stream,
                 f"one run; accel update used at {100 * used / n:.0f} % of samples"),
            _row("dualarc MEKF", "streaming Mekf.advance (lean)", n - 1, t_lean,
                 "same arithmetic; posterior read from views")]
    one = log.run(0)
    t1 = best_of(lambda: estimate(one, source="gravity", params=params, use_array=False,
                                covariance="diag"), repeats)
    rows.append(_row("dualarc MEKF", "batch estimate, B=1, diag", n, t1))
    for cov in ("diag", "full"):
        tb = best_of(lambda cov=cov: estimate(log, source="gravity", params=params,
                                            use_array=False, covariance=cov),
                   max(1, repeats // 2))
        rows.append(_row("dualarc MEKF", f"batch estimate, B={log.n_runs}, {cov}",
                         log.n_runs * n, tb, "run-steps/s"))
    return rows, {"params": params, "g": g, "y": y, "R": R, "q0": q0}


def _kernel_args(ctx: dict, b: int) -> tuple:
    """Arguments of ``mekf_kernel.run_batch`` for ``b`` copies of run 0 (diagonal P out)."""
    from dualarc.estimators import mekf_kernel as K
    from dualarc.units import G0

    params, g, y, R = ctx["params"], ctx["g"], ctx["y"], ctx["R"]
    n = g.shape[0]
    gn = np.array([0.0, 0.0, G0])
    state0 = np.zeros((b, K.N_STATE))
    state0[:, 0:4] = ctx["q0"]
    state0[:, K.S_G : K.S_G + 3] = g[0]
    P0 = np.tile(np.diag([ctx["params"].p0_attitude] * 3 + [ctx["params"].p0_bias] * 3),
                 (b, 1, 1))
    return (np.ascontiguousarray(np.broadcast_to(g, (b, n, 3))), np.zeros((b, n, 3)),
            np.ascontiguousarray(np.broadcast_to(y, (b, n, 3))), np.tile(R, (b, 1, 1)),
            np.zeros((b, n)), np.full((b, n, 3), np.nan), np.tile(np.eye(3) * 0.01, (b, 1, 1)),
            np.full(n - 1, DT), np.full(b, params.sigma_v**2), np.full(b, params.sigma_u**2),
            np.zeros(b), gn, gn, 16.27, 16.27, state0, P0, 6, False,
            np.empty((b, n, 4)), np.empty((b, n, 3)), np.empty((b, n, 3)),
            np.empty((b, n, 6, 1)), np.empty((b, n, 6)), np.empty((b, n, 2)),
            np.zeros((b, n), dtype=np.int64))


def profile_stream(ctx: dict, repeats: int) -> dict:
    """Split one streaming step into compiled work, numba dispatch and the Python around it.

    Besides timing the pieces, two leaner step functions written here (not in the package)
    show what the suggested changes would give: ``lean`` = the same three kernel calls
    without ``Mekf.step``'s input conversion and output dict; ``fused`` = one njit function
    doing propagate + update + health check (one dispatch per sample)."""
    from dualarc._jit import njit
    from dualarc.estimators import mekf_kernel as K
    from dualarc.estimators.mekf import Mekf
    from dualarc.units import G0

    params, g, y, R = ctx["params"], ctx["g"], ctx["y"], ctx["R"]
    n = g.shape[0]
    m = Mekf(params, initial=ctx["q0"])
    m.step(g[0], 0.0, vector=y[0], R_vector=R)
    st, P = m.state, m.P
    st0, P00 = st.copy(), P.copy()
    inn, nis = np.empty(6), np.empty(2)
    z3, nan3 = np.zeros(3), np.full(3, np.nan)
    gn = np.array([0.0, 0.0, G0])
    rvel = np.eye(3) * 0.01
    sv2, su2 = params.sigma_v**2, params.sigma_u**2
    gate = m.gate_vec
    out: dict[str, float] = {}

    def per_step(body) -> float:
        def run():
            # every repeat restarts from sample 0's posterior: replaying the data from a
            # state at the end of the run would gate (skip) every update
            st[:] = st0
            P[:] = P00
            for k in range(1, n):
                body(k)
        return 1e6 * best_of(run, repeats) / (n - 1)

    out["step_total_us"] = per_step(lambda k: m.step(g[k], DT, vector=y[k], R_vector=R))
    out["propagate_held_us"] = per_step(lambda k: K.propagate_held(st, P, g[k], z3, DT, sv2, su2,
                                                                   0.0, gn, 6))
    out["update_all_us"] = per_step(lambda k: K.update_all(st, P, y[k], R, nan3, rvel, gn, gate,
                                                           gate, 6, inn, nis))
    out["healthy_us"] = per_step(lambda k: K.healthy(st, P, 6))

    # numba's per-call cost (argument unboxing) with the kernels' own signatures
    @njit(cache=False)
    def nop_prop(a, b, c, d, e, f, g_, h, i, j):
        return 0

    @njit(cache=False)
    def nop_upd(a, b, c, d, e, f, g_, h, i, j, k_, m_):
        return 0

    @njit(cache=False)
    def nop_healthy(a, b, c):
        return True

    d1 = per_step(lambda k: nop_prop(st, P, g[k], z3, DT, sv2, su2, 0.0, gn, 6))
    d2 = per_step(lambda k: nop_upd(st, P, y[k], R, nan3, rvel, gn, gate, gate, 6, inn, nis))
    d3 = per_step(lambda k: nop_healthy(st, P, 6))
    out["dispatch_us"] = d1 + d2 + d3
    kernels = out["propagate_held_us"] + out["update_all_us"] + out["healthy_us"]
    out["kernels_from_python_us"] = kernels
    out["compiled_us"] = kernels - out["dispatch_us"]
    out["python_in_step_us"] = out["step_total_us"] - kernels
    # cross-check: the same arithmetic with no Python per sample (run_batch over one run)
    args = _kernel_args(ctx, 1)
    out["run_batch_per_step_us"] = 1e6 * best_of(lambda: K.run_batch(*args), repeats) / n

    def lean(k):
        K.propagate_held(st, P, g[k], z3, DT, sv2, su2, 0.0, gn, 6)
        K.update_all(st, P, y[k], R, nan3, rvel, gn, gate, gate, 6, inn, nis)
        K.healthy(st, P, 6)

    out["lean_step_us"] = per_step(lean)

    @njit(cache=False)
    def fused(state, P_, gyro, f_body, dt, sv2_, su2_, sa2, g_ned, y_vec, R_vec, y_vel, R_vel,
              ref, gate_vec, gate_vel, n_, innov, nis_):
        fl = K.propagate_held(state, P_, gyro, f_body, dt, sv2_, su2_, sa2, g_ned, n_)
        fl |= K.update_all(state, P_, y_vec, R_vec, y_vel, R_vel, ref, gate_vec, gate_vel, n_,
                           innov, nis_)
        return fl, K.healthy(state, P_, n_)

    out.update(_small_matrix_costs())
    out["fused_step_us"] = per_step(lambda k: fused(st, P, g[k], z3, DT, sv2, su2, 0.0, gn, y[k],
                                                    R, nan3, rvel, gn, gate, gate, 6, inn, nis))
    return out


def _small_matrix_costs(reps: int = 200_000) -> dict:
    """What the kernels' building blocks cost inside numba (ns per operation)."""
    from dualarc._jit import njit

    @njit(cache=False)
    def mm_blas(A, B, reps):
        s = 0.0
        for _ in range(reps):
            C = A @ B
            s += C[0, 0]
        return s

    @njit(cache=False)
    def mm_loops(A, B, reps):
        s = 0.0
        C = np.empty((6, 6))
        for _ in range(reps):
            for i in range(6):
                for j in range(6):
                    acc = 0.0
                    for k in range(6):
                        acc += A[i, k] * B[k, j]
                    C[i, j] = acc
            s += C[0, 0]
            A[0, 0] += 1e-300
        return s

    @njit(cache=False)
    def inv_lapack(S, reps):
        s = 0.0
        for _ in range(reps):
            s += np.linalg.inv(S)[0, 0]
        return s

    @njit(cache=False)
    def inv_cofactor(S, reps):
        s = 0.0
        for _ in range(reps):
            a, b, c = S[0, 0], S[0, 1], S[0, 2]
            d, e, f = S[1, 0], S[1, 1], S[1, 2]
            g, h, i = S[2, 0], S[2, 1], S[2, 2]
            c00, c01, c02 = e * i - f * h, c * h - b * i, b * f - c * e
            c10, c11, c12 = f * g - d * i, a * i - c * g, c * d - a * f
            c20, c21, c22 = d * h - e * g, b * g - a * h, a * e - b * d
            r = 1.0 / (a * c00 + b * c10 + c * c20)
            s += r * (c00 + c01 + c02 + c10 + c11 + c12 + c20 + c21 + c22)
            S[0, 0] += 1e-300
        return s

    @njit(cache=False)
    def alloc(reps):
        s = 0.0
        for r in range(reps):
            X = np.empty((6, 6))
            X[0, 0] = r
            s += X[0, 0]
        return s

    A, B = np.random.default_rng(0).random((2, 6, 6))
    S = np.eye(3) * 2.0 + 0.1
    out = {}
    for key, fn, args in (("matmul_6x6_blas_ns", mm_blas, (A, B)),
                          ("matmul_6x6_loops_ns", mm_loops, (A, B)),
                          ("inv_3x3_lapack_ns", inv_lapack, (S,)),
                          ("inv_3x3_cofactor_ns", inv_cofactor, (S,)),
                          ("alloc_6x6_ns", alloc, ())):
        fn(*args, 10)
        t0 = time.perf_counter()
        fn(*args, reps)
        out[key] = 1e9 * (time.perf_counter() - t0) / reps
    return out


def profile_batch(log, ctx: dict, repeats: int) -> dict:
    """Where ``estimate`` spends its time on the batch: observation building (numpy), the
    compiled loop, and the packaging (Euler angles, std)."""
    from dualarc.estimators import mekf_kernel as K
    from dualarc.estimators.mekf import estimate, gravity_observation

    b, n = log.n_runs, log.n_samples
    r = max(1, repeats // 2)
    t_total = best_of(lambda: estimate(log, source="gravity", params=ctx["params"],
                                     use_array=False, covariance="diag"), r)
    t_obs = best_of(lambda: gravity_observation(log, use_array=False), r)
    args = _kernel_args(ctx, b)
    t_kernel = best_of(lambda: K.run_batch(*args), r)
    steps = b * n
    return {"total_us": 1e6 * t_total / steps, "observation_us": 1e6 * t_obs / steps,
            "run_batch_us": 1e6 * t_kernel / steps,
            "rest_us": 1e6 * (t_total - t_obs - t_kernel) / steps}


def _peer_direct(name: str, log, q_true) -> tuple[str, Callable[[], object], int] | None:
    """Raw library calls on run 0 (no dualarc adapter)."""
    from dualarc.estimators.peers import Q_NWU_TO_NED, to_peer
    from dualarc.units import DEG, G0

    g = np.ascontiguousarray(log.gyro[0])
    a = np.ascontiguousarray(log.accel[0])
    n = g.shape[0]
    q0 = q_true[0]
    if name in ("madgwick", "mahony", "ahrs-ekf"):
        import ahrs

        qp0 = to_peer(q0, Q_NWU_TO_NED)
        if name == "madgwick":
            flt, call = ahrs.filters.Madgwick(frequency=1 / DT), "updateIMU"
        elif name == "mahony":
            flt, call = ahrs.filters.Mahony(frequency=1 / DT), "updateIMU"
        else:
            flt, call = ahrs.filters.EKF(frequency=1 / DT, frame="NED"), "update"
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
        st.sample_rate, st.convention, st.gain = 1 / DT, imufusion.CONVENTION_NED, 0.5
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
            f = vqf.VQF(DT)
            upd, get = f.update, f.getQuat6D
            for k in range(1, n):
                upd(g[k], a[k])
                get()
        return "update + getQuat6D", run, n - 1
    if name == "vqf-batch":
        import vqf

        def run():
            vqf.VQF(DT).updateBatch(g, a)
        return "updateBatch (one run)", run, n
    return None


PEER_MODULES = {"madgwick": "ahrs", "mahony": "ahrs", "ahrs-ekf": "ahrs", "fusion": "imufusion",
                "vqf-stream": "vqf", "vqf-batch": "vqf"}


def bench_peers(log, q_true, repeats: int) -> tuple[list[dict], list[str]]:
    from dualarc.estimators.peers import available_peers, run_peer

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


def run(seconds: float = 60.0, batch: int = 100, repeats: int = 3, profile: bool = True,
        peers: bool = True) -> dict:
    from dualarc._jit import HAVE_NUMBA

    log, q_true, spec = make_log(seconds, batch)
    rows, ctx = bench_mekf(log, spec, repeats)
    notes: list[str] = []
    if peers:
        prow, notes = bench_peers(log, q_true, repeats)
        rows += prow
    # the streaming figure is the lean API (Mekf.advance); Mekf.step adds copies into a dict
    stream = rows[1]["per_s"]
    res = {"machine": _machine(), "numba": HAVE_NUMBA, "seconds_of_data": seconds,
           "rate_hz": 1 / DT, "batch": batch, "rows": rows, "notes": notes,
           "target_streaming_per_s": TARGET, "streaming_per_s": stream,
           "target_met": bool(stream >= TARGET)}
    if profile:
        res["profile_us"] = profile_stream(ctx, repeats)
        res["profile_batch_us"] = profile_batch(log, ctx, repeats)
    return res


def _print(res: dict) -> None:
    m = res["machine"]
    v = ", ".join(f"{k} {x}" for k, x in m["versions"].items() if x)
    print(f"machine: {m['cpu']}, {m['cores']} cores, {m['system']}, python {m['python']}; {v}; "
          f"numba {'on' if res['numba'] else 'OFF'}")
    print(f"input: {res['seconds_of_data']:g} s at {res['rate_hz']:g} Hz, gyro + 3-axis accel; "
          f"batch of {res['batch']} runs\n")
    print(f"{'estimator':14s} {'mode':40s} {'updates/s':>12s} {'us/update':>10s}  note")
    for r in res["rows"]:
        print(f"{r['estimator']:14s} {r['mode']:40s} {r['per_s']:12,.0f} "
              f"{r['us_per_step']:10.2f}  {r['note']}")
    for note in res["notes"]:
        print("note:", note)
    verdict = "MET" if res["target_met"] else "NOT MET"
    print(f"\nstreaming MEKF: {res['streaming_per_s']:,.0f} updates/s; target "
          f"{res['target_streaming_per_s']:,.0f}: {verdict}")
    p = res.get("profile_us")
    if p:
        print("\nprofile of one streaming step (us per update):")
        print(f"  Mekf.step total                          {p['step_total_us']:6.2f}")
        print(f"  3 kernels called from Python             {p['kernels_from_python_us']:6.2f}"
              f"  (propagate_held {p['propagate_held_us']:.2f}, update_all "
              f"{p['update_all_us']:.2f}, healthy {p['healthy_us']:.2f})")
        print(f"    numba dispatch of the 3 calls          {p['dispatch_us']:6.2f}"
              "  (no-op njit functions with the same arguments)")
        print(f"    compiled arithmetic                    {p['compiled_us']:6.2f}"
              f"  (cross-check: run_batch over one run {p['run_batch_per_step_us']:.2f})")
        print(f"  Python in Mekf.step (asarray, dict, 6 copies) {p['python_in_step_us']:5.2f}")
        print(f"  prototype 'lean' step (3 calls, no dict)  {p['lean_step_us']:6.2f}"
              f"  -> {1e6 / p['lean_step_us']:,.0f} updates/s")
        print(f"  prototype 'fused' step (1 njit call)      {p['fused_step_us']:6.2f}"
              f"  -> {1e6 / p['fused_step_us']:,.0f} updates/s")
        print("  inside the kernels (ns per operation, numba): 6x6 matmul via BLAS "
              f"{p['matmul_6x6_blas_ns']:.0f} vs loops {p['matmul_6x6_loops_ns']:.0f}; 3x3 "
              f"np.linalg.inv {p['inv_3x3_lapack_ns']:.0f} vs cofactors "
              f"{p['inv_3x3_cofactor_ns']:.0f}; np.empty((6, 6)) {p['alloc_6x6_ns']:.0f}")
    q = res.get("profile_batch_us")
    if q:
        print(f"\nprofile of batch estimate (us per run-step, B={res['batch']}, diag): "
              f"total {q['total_us']:.2f} = gravity_observation {q['observation_us']:.2f} + "
              f"run_batch {q['run_batch_us']:.2f} + packaging {q['rest_us']:.2f}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--batch", type=int, default=100)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--no-profile", action="store_true")
    ap.add_argument("--no-peers", action="store_true")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    res = run(args.seconds, args.batch, args.repeats, not args.no_profile, not args.no_peers)
    if args.json:
        print(json.dumps(res, indent=2, default=str))
    else:
        _print(res)
    return 0


if __name__ == "__main__":
    sys.exit(main())
