"""JSBSim reference timing: the f16 trimmed at the thesis flight condition, flown with no input.

Used by the plant benchmark as an outside yardstick: how fast an established flight dynamics
library flies 10 s of straight and level flight at 300 kt true airspeed and 20,000 ft, with and
without reading a truth record (rates, attitude, specific force, body velocities, air data)
per step.

Nothing runs at import and ``jsbsim`` is imported inside the functions, so the module can be
imported where JSBSim is not installed; check :func:`jsbsim_available` first.

Notes on JSBSim 1.3.x (PyPI ``jsbsim``), as used here:

* ``FGFDMExec(jsbsim.get_default_root_dir())`` finds the shipped f16 model and data.
* The start-up banner is printed by the ``FGFDMExec`` constructor, before ``set_debug_level``
  can be called; the ``JSBSIM_DEBUG=0`` environment variable, read by the constructor, silences it.
* ``simulation/do_simple_trim = 1`` (full longitudinal trim) raises ``jsbsim.TrimFailureError``
  when it fails, and writes the elevator trim to ``fcs/pitch-trim-cmd-norm`` (the f16's
  fly-by-wire FCS is left engaged, ``fcs/fbw-override = 0``).
* ``accelerations/Nx|Ny|Nz`` read after step k belong to step k-1 (shift them by one step).
* Earth rotation is modelled, so the trimmed ``Nz`` is about 0.992, not 1.
"""

from __future__ import annotations

import os
import time

import numpy as np

KTS_TO_FPS = 1.6878098571011957

#: Thesis flight condition.
VT_KTS = 300.0
ALTITUDE_FT = 20_000.0

#: Properties of a truth record, in the order of the columns of ``outputs``.
TRUTH_PROPERTIES: dict[str, str] = {
    "p": "velocities/p-rad_sec",
    "q": "velocities/q-rad_sec",
    "r": "velocities/r-rad_sec",
    "phi": "attitude/phi-rad",
    "theta": "attitude/theta-rad",
    "psi": "attitude/psi-rad",
    "nx": "accelerations/Nx",
    "ny": "accelerations/Ny",
    "nz": "accelerations/Nz",
    "u": "velocities/u-fps",
    "v": "velocities/v-fps",
    "w": "velocities/w-fps",
    "alpha": "aero/alpha-rad",
    "beta": "aero/beta-rad",
    "vt": "velocities/vt-fps",
}

#: The specific-force columns lag the others by this many steps.
ACCEL_LAG_STEPS = 1

#: Timed runs per case in ``main`` (the fastest is reported).
REPEATS = 5


def jsbsim_available() -> bool:
    """True where the ``jsbsim`` package imports and its data directory holds the f16."""
    try:
        import jsbsim
    except ImportError:
        return False
    root = jsbsim.get_default_root_dir()
    return os.path.isfile(os.path.join(root, "aircraft", "f16", "f16.xml"))


# the banner-silencing context manager lives with the plant adapter
from dualarc.plant.jsbsim_plant import quiet_jsbsim  # noqa: E402


def _trimmed_f16(dt: float, vt_kts: float, altitude_ft: float):
    """Load the f16, set the initial condition, start the engine and trim straight and level."""
    import jsbsim

    with quiet_jsbsim():
        fdm = jsbsim.FGFDMExec(jsbsim.get_default_root_dir())
    fdm.set_debug_level(0)
    if not fdm.load_model("f16"):
        raise RuntimeError("JSBSim could not load the f16 model")
    fdm.set_dt(dt)

    fdm["ic/h-sl-ft"] = altitude_ft
    fdm["ic/vt-kts"] = vt_kts
    fdm["ic/gamma-deg"] = 0.0
    fdm["ic/phi-deg"] = 0.0
    fdm["ic/beta-deg"] = 0.0
    fdm["ic/psi-true-deg"] = 0.0
    if not fdm.run_ic():
        raise RuntimeError("JSBSim run_ic() failed")
    fdm["propulsion/set-running"] = -1  # all engines running

    try:
        fdm["simulation/do_simple_trim"] = 1  # full longitudinal trim
    except jsbsim.TrimFailureError as exc:
        raise RuntimeError(f"f16 trim failed at {vt_kts} kt, {altitude_ft} ft: {exc}") from exc
    if fdm["simulation/trim-completed"] != 1:
        raise RuntimeError("f16 trim did not report completion")
    return fdm


def _state(fdm) -> dict[str, float]:
    return {
        "vt_kts": fdm["velocities/vt-fps"] / KTS_TO_FPS,
        "h_ft": fdm["position/h-sl-ft"],
        "theta_deg": fdm["attitude/theta-deg"],
        "phi_deg": fdm["attitude/phi-deg"],
        "alpha_deg": fdm["aero/alpha-deg"],
        "nz": fdm["accelerations/Nz"],
    }


def fly_f16_trimmed(duration: float = 10.0, dt: float = 1 / 120, read_outputs: bool = True) -> dict:
    """Trim the f16 at 300 kt TAS, 20,000 ft, wings level, and fly `duration` s with no input.

    Returns a dict with:

    * ``wall_s``: wall time of the run loop only (including the per-step reads if any);
      ``setup_s``: load and trim; ``steps``, ``dt``, ``duration``;
      ``realtime_factor`` = ``duration / wall_s``.
    * ``trim``: ``alpha_deg``, ``theta_deg``, ``pitch_trim_cmd_norm``, ``elevator_deg``,
      ``throttle_cmd_norm``, ``throttle_pos_norm``, ``nz``.
    * ``initial`` and ``final`` states and ``delta`` (final - initial) of ``vt_kts``,
      ``h_ft``, ``theta_deg`` (also ``phi_deg``, ``alpha_deg``), to show it holds trim.
    * If `read_outputs`: ``outputs``, a dict of ``steps`` long float arrays keyed as
      :data:`TRUTH_PROPERTIES` (plus ``t``), read after each step with ``get_property_value``
      as a logging run does; ``read_s``, the part of ``wall_s`` spent reading; and
      ``accel_lag_steps`` (the ``nx, ny, nz`` entries belong to the previous step).
    """
    steps = round(duration / dt)
    if steps < 1:
        raise ValueError("duration must be at least one step")

    t0 = time.perf_counter()
    fdm = _trimmed_f16(dt, VT_KTS, ALTITUDE_FT)
    setup_s = time.perf_counter() - t0

    trim = {
        "alpha_deg": fdm["aero/alpha-deg"],
        "theta_deg": fdm["attitude/theta-deg"],
        "pitch_trim_cmd_norm": fdm["fcs/pitch-trim-cmd-norm"],
        "elevator_deg": fdm["fcs/elevator-pos-deg"],
        "throttle_cmd_norm": fdm["fcs/throttle-cmd-norm"],
        "throttle_pos_norm": fdm["fcs/throttle-pos-norm"],
        "nz": fdm["accelerations/Nz"],
    }
    initial = _state(fdm)

    run = fdm.run
    read_s = 0.0
    if read_outputs:
        names = list(TRUTH_PROPERTIES.values())
        record = np.empty((steps, len(names)))
        times = np.empty(steps)
        get = fdm.get_property_value
        get_time = fdm.get_sim_time
        clock = time.perf_counter
        t0 = clock()
        for k in range(steps):
            run()
            t1 = clock()
            times[k] = get_time()
            row = record[k]
            for j, name in enumerate(names):
                row[j] = get(name)
            read_s += clock() - t1
        wall_s = time.perf_counter() - t0
    else:
        t0 = time.perf_counter()
        for _ in range(steps):
            run()
        wall_s = time.perf_counter() - t0

    final = _state(fdm)
    result = {
        "duration": steps * dt,
        "dt": dt,
        "steps": steps,
        "setup_s": setup_s,
        "wall_s": wall_s,
        "realtime_factor": steps * dt / wall_s,
        "trim": trim,
        "initial": initial,
        "final": final,
        "delta": {key: final[key] - initial[key] for key in initial},
        "read_outputs": read_outputs,
    }
    if read_outputs:
        outputs = {"t": times}
        outputs.update({key: record[:, j] for j, key in enumerate(TRUTH_PROPERTIES)})
        result["outputs"] = outputs
        result["read_s"] = read_s
        result["accel_lag_steps"] = ACCEL_LAG_STEPS
    return result


def _print_result(label: str, res: dict) -> None:
    print(f"{label}: {res['steps']} steps of {res['dt']:.6f} s = {res['duration']:.2f} s")
    print(f"  setup (load + trim) {res['setup_s'] * 1e3:8.1f} ms")
    print(
        f"  run loop            {res['wall_s'] * 1e3:8.1f} ms   "
        f"real-time factor {res['realtime_factor']:7.0f}x"
    )
    if res["read_outputs"]:
        n = len(TRUTH_PROPERTIES)
        print(
            f"  of which reads      {res['read_s'] * 1e3:8.1f} ms   "
            f"({n} properties/step, {res['read_s'] / (res['steps'] * n) * 1e9:.0f} ns each)"
        )
    d = res["delta"]
    print(
        f"  change over the run: airspeed {d['vt_kts']:+.3f} kt, altitude {d['h_ft']:+.2f} ft, "
        f"theta {d['theta_deg']:+.4f} deg, phi {d['phi_deg']:+.4f} deg"
    )


def main() -> None:
    if not jsbsim_available():
        print("jsbsim is not installed (pip install jsbsim)")
        return
    import jsbsim

    fly_f16_trimmed(duration=1.0, read_outputs=False)  # warm-up: file cache, imports
    # A 10 s run takes only tens of milliseconds: keep the fastest of a few.
    bare = min(
        (fly_f16_trimmed(read_outputs=False) for _ in range(REPEATS)), key=lambda r: r["wall_s"]
    )
    logged = min(
        (fly_f16_trimmed(read_outputs=True) for _ in range(REPEATS)), key=lambda r: r["wall_s"]
    )

    t = bare["trim"]
    print(
        f"JSBSim {jsbsim.__version__}, f16 at {VT_KTS:.0f} kt TAS, {ALTITUDE_FT:,.0f} ft, "
        "straight and level, no control input"
    )
    print(
        f"trim: alpha {t['alpha_deg']:.3f} deg, theta {t['theta_deg']:.3f} deg, "
        f"pitch-trim-cmd {t['pitch_trim_cmd_norm']:+.4f}, elevator {t['elevator_deg']:+.3f} deg, "
        f"throttle cmd {t['throttle_cmd_norm']:.4f} (pos {t['throttle_pos_norm']:.4f}), "
        f"Nz {t['nz']:.4f}"
    )
    print(f"(fastest of {REPEATS} runs each)")
    _print_result("no output reads", bare)
    _print_result("reading a truth record", logged)
    out = logged["outputs"]
    print(
        f"  record: p,q,r max |.| {max(np.abs(out[k]).max() for k in 'pqr'):.2e} rad/s, "
        f"Nz {out['nz'][1:].min():.4f}..{out['nz'][1:].max():.4f}, "
        f"vt {out['vt'].min() / KTS_TO_FPS:.3f}..{out['vt'].max() / KTS_TO_FPS:.3f} kt"
    )


if __name__ == "__main__":
    main()
