"""Peak resident memory of a long log per path (issue 21): ``dualarc estimate`` on a
10-million-sample NPZ, on a 2-million-row CSV, on a tiled BROAD HDF5 file, and the API
``estimate_to_disk`` on 10 million samples, each in a fresh process.

Run on demand (not a unit test; a few minutes per case, one process at a time)::

    python benchmarks/bench_memory.py                        # every path
    python benchmarks/bench_memory.py --paths cli-npz api    # some
    python benchmarks/bench_memory.py --samples 2000000 --csv-rows 1000000

The log is the synthetic single IMU of ``bench_long_log.py`` (100 Hz, seeded, rests 10 s of
every minute, rolls and swings its heading in between), written block by block into a
temporary folder (deleted at the end): an uncompressed ``.npz`` (``SensorLog.save``'s
entries, stored), a ``.csv`` (17 significant digits, as ``SensorLog.to_csv``) and a BROAD-style
``.hdf5`` (``imu_gyr``, ``imu_acc``, ``opt_quat``, ``movement``, ``sampling_rate``; float64
datasets, written with h5py).  Each case runs in its own process (``python -m dualarc
estimate ... --no-plot`` for the CLI) and its peak resident memory is
``ru_maxrss`` of that process alone (``os.wait4``), which is what ``/usr/bin/time -v``
reports as "Maximum resident set size" (Linux keeps it across ``exec``: at least this
process's size when it starts the case, some 30 MiB).

ULog is not measured: pyulog reads a ``.ulg`` but writes none, and dualarc has no ULog writer
(``docs/reliability.md``, "Long logs").
"""

from __future__ import annotations

import argparse
import io
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from bench_long_log import BLOCK, RATE  # noqa: E402

META = {"gyro_noise_std": 0.003, "accel_noise_std": 0.03, "source": "bench_memory"}
PATHS = ("cli-npz", "cli-csv", "cli-hdf5", "api")


def _npy_header(dtype: np.dtype, shape: tuple[int, ...]) -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": np.lib.format.dtype_to_descr(dtype),
                                               "fortran_order": False, "shape": shape})
    return buf.getvalue()


def write_npz(npy: Path, out: Path) -> None:
    """The ``.npy`` log as a dualarc ``.npz`` sensor log (entries stored, not compressed;
    ``gyro`` and ``accel`` as (1, N, 3)), copied block by block."""
    with zipfile.ZipFile(out, "w", zipfile.ZIP_STORED, allowZip64=True) as zf:
        for name, value in (("format", np.array("dualarc.SensorLog/1")),
                            ("metadata", np.array(json.dumps(META)))):
            buf = io.BytesIO()
            np.save(buf, value)
            zf.writestr(f"{name}.npy", buf.getvalue())
        for name in ("time", "gyro", "accel"):
            src = np.load(npy / f"{name}.npy", mmap_mode="r")
            shape = src.shape if name == "time" else (1, *src.shape)
            with zf.open(f"{name}.npy", "w", force_zip64=True) as fh:
                fh.write(_npy_header(src.dtype, shape))
                for s0 in range(0, src.shape[0], BLOCK):
                    fh.write(np.ascontiguousarray(src[s0:s0 + BLOCK]).tobytes())
            del src


def write_csv(npy: Path, out: Path, rows: int) -> None:
    """The first ``rows`` samples as a CSV sensor log (``%.17g``: an exact round trip)."""
    t = np.load(npy / "time.npy", mmap_mode="r")
    g = np.load(npy / "gyro.npy", mmap_mode="r")
    a = np.load(npy / "accel.npy", mmap_mode="r")
    with out.open("w", newline="") as fh:
        fh.write("time_s,gyro_x_rad_s,gyro_y_rad_s,gyro_z_rad_s,"
                 "accel_x_m_s2,accel_y_m_s2,accel_z_m_s2\n")
        for s0 in range(0, rows, 200_000):
            s1 = min(rows, s0 + 200_000)
            np.savetxt(fh, np.column_stack([t[s0:s1], g[s0:s1], a[s0:s1]]), delimiter=",",
                       fmt="%.17g")
    Path(str(out) + ".metadata.json").write_text(json.dumps(META))


def write_hdf5(npy: Path, out: Path) -> None:
    """A BROAD-style trial: the synthetic IMU as ``imu_gyr`` / ``imu_acc`` (float64) in
    BROAD's z-up IMU axes (the synthetic FRD readings with y and z negated, which the reader
    negates back), the attitude of a level sensor at rest as ``opt_quat`` (ENU, the same on
    every row: the reference is not the synthetic truth, only its memory matters here),
    ``movement`` (False in the first 10 s of every minute) and ``sampling_rate``."""
    import h5py

    g = np.load(npy / "gyro.npy", mmap_mode="r")
    a = np.load(npy / "accel.npy", mmap_mode="r")
    n = g.shape[0]
    with h5py.File(out, "w") as fh:
        fh.attrs["sampling_rate"] = RATE
        dg = fh.create_dataset("imu_gyr", (n, 3), dtype="f8")
        da = fh.create_dataset("imu_acc", (n, 3), dtype="f8")
        dq = fh.create_dataset("opt_quat", (n, 4), dtype="f8")
        dm = fh.create_dataset("movement", (n,), dtype="u1")
        # IMU->ENU of a level IMU lying z up (BROAD's IMU frame)
        q = np.array([1.0, 0.0, 0.0, 0.0])
        z_up = np.array([1.0, -1.0, -1.0])  # FRD -> the IMU's z-up axes
        for s0 in range(0, n, BLOCK):
            s1 = min(n, s0 + BLOCK)
            dg[s0:s1] = g[s0:s1] * z_up
            da[s0:s1] = a[s0:s1] * z_up
            dq[s0:s1] = q
            dm[s0:s1] = (np.arange(s0, s1) / RATE) % 60.0 >= 10.0


def _status_mb(field: str) -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


def api_child(npy: Path, out: Path) -> dict:
    """The API path in this (fresh) process: load the ``.npy`` log into memory, build the
    ``SensorLog``, ``estimate_to_disk`` with the default models."""
    from dualarc.estimators.filter import estimate_to_disk
    from dualarc.sensors.log import SensorLog

    log = SensorLog(time=np.load(npy / "time.npy"), gyro=np.load(npy / "gyro.npy")[None],
                    accel=np.load(npy / "accel.npy")[None], metadata=dict(META))
    t0 = time.perf_counter()
    meta = estimate_to_disk(log, out)
    return {"samples": log.n_samples, "wall_s": round(time.perf_counter() - t0, 1),
            "verdict": meta["health"]["verdict"], "vm_hwm_mb": round(_status_mb("VmHWM"), 1)}


def measure(cmd: list[str], env: dict[str, str], log: Path) -> tuple[float, float, str]:
    """Run ``cmd`` in a process of its own; its peak RSS (MiB: ``ru_maxrss`` of that child
    alone, from ``os.wait4``), wall time and the last line of its output."""
    t0 = time.perf_counter()
    err = log.with_suffix(".err")
    with log.open("w") as fh, err.open("w") as fe:
        p = subprocess.Popen(cmd, stdout=fh, stderr=fe, env=env)
        _, status, usage = os.wait4(p.pid, 0)
        p.returncode = os.waitstatus_to_exitcode(status)
    wall = time.perf_counter() - t0
    text = log.read_text()
    if p.returncode != 0:
        raise RuntimeError(f"{cmd} failed ({p.returncode}):\n{text[-2000:]}\n"
                           f"{err.read_text()[-4000:]}")
    lines = text.strip().splitlines() or [""]
    return usage.ru_maxrss / 1024.0, wall, lines[-1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--samples", type=int, default=10_000_000)
    ap.add_argument("--csv-rows", type=int, default=2_000_000)
    ap.add_argument("--paths", nargs="+", choices=PATHS, default=list(PATHS))
    ap.add_argument("--src", type=Path, default=HERE.parent / "src",
                    help="the dualarc source tree to measure (default: this checkout's; "
                         "another's to compare: its src folder)")
    ap.add_argument("--api-child", nargs=2, type=Path, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.api_child:
        print(json.dumps(api_child(*a.api_child)))
        return
    env = dict(os.environ)
    src = str(a.src.resolve())
    env["PYTHONPATH"] = src + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, python "
          f"{platform.python_version()}, numpy {np.__version__}; dualarc from {src}")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        npy = root / "npy"
        npy.mkdir()
        t0 = time.perf_counter()
        subprocess.run([sys.executable, str(HERE / "bench_long_log.py"), "--write", str(npy),
                        "--samples", str(max(a.samples, a.csv_rows))], check=True, env=env)
        print(f"synthetic log: {max(a.samples, a.csv_rows):,} samples "
              f"({time.perf_counter() - t0:.0f} s)")
        for path in a.paths:
            out = root / f"out-{path}"
            if path == "api":
                cmd = [sys.executable, __file__, "--api-child", str(npy), str(out)]
                what, n = "API estimate_to_disk (.npy log loaded into memory)", a.samples
            else:
                ext = {"cli-npz": "npz", "cli-csv": "csv", "cli-hdf5": "hdf5"}[path]
                f = root / f"log.{ext}"
                t0 = time.perf_counter()
                if ext == "npz":
                    write_npz(npy, f)
                    n = a.samples
                elif ext == "csv":
                    write_csv(npy, f, a.csv_rows)
                    n = a.csv_rows
                else:
                    write_hdf5(npy, f)
                    n = a.samples
                print(f"{f.name}: {f.stat().st_size / 2**20:,.0f} MiB "
                      f"({time.perf_counter() - t0:.0f} s)")
                cmd = [sys.executable, "-m", "dualarc", "estimate", str(f), "--out", str(out),
                       "--no-plot", "--json"]
                what = f"dualarc estimate log.{ext} --no-plot"
            peak, wall, last = measure(cmd, env, root / f"{path}.log")
            row = {"path": path, "samples": n, "peak_rss_mib": round(peak), "wall_s":
                   round(wall, 1), "command": what}
            if path == "api":
                row.update(json.loads(last))
            rows.append(row)
            print(json.dumps(row), flush=True)
            if path != "api":
                f.unlink()
    print("\n| path | samples | peak RSS (MiB) | wall (s) |\n|---|---|---|---|")
    for r in rows:
        print(f"| {r['command']} | {r['samples']:,} | {r['peak_rss_mib']:,} | {r['wall_s']} |")


if __name__ == "__main__":
    main()
