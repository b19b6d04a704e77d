"""Peak resident memory of a long log per path (issue 21): ``dualarc estimate`` on an NPZ,
a CSV, a BROAD-style HDF5 file and a PX4 ULog file, and the API (``estimate_to_disk``, the
one-shot ``estimate``, memory-mapped above ``LONG_LOG_SAMPLES``, and ``dualarc.estimate`` on
arrays with its default, smoothed up to ``SMOOTH_MAX_SAMPLES``, and with z-up axes asked for
in ENU), 10 million samples each by default, each in a fresh process.

Run on demand (not a unit test; minutes per case, one process at a time)::

    python benchmarks/bench_memory.py                        # every path, 10 M samples
    python benchmarks/bench_memory.py --paths cli-npz api    # some
    python benchmarks/bench_memory.py --samples 2000000 --plot

The log is the synthetic single IMU of ``bench_long_log.py`` (100 Hz, seeded, rests 10 s of
every minute, rolls and swings its heading in between), written block by block into a
temporary folder (deleted at the end): an uncompressed ``.npz`` (``SensorLog.save``'s
entries, stored), a ``.csv`` (17 significant digits, as ``SensorLog.to_csv``), a BROAD-style
``.hdf5`` (``imu_gyr``, ``imu_acc``, ``opt_quat`` on every row, ``movement``,
``sampling_rate``; float64 datasets, written with h5py) and a PX4 ``.ulg``
(``sensor_combined`` at every sample, float32 as PX4 logs it, and ``vehicle_attitude``, the
synthetic attitude, at every second sample: :func:`write_ulog`, the ULog format written
directly, since pyulog reads ULog files but writes none).  Each case runs in its own process
(``dualarc estimate ... --no-plot --json`` for the CLI, run by :data:`CLI_CHILD`, ``--plot``
to keep the plot) and two peaks are reported: ``ru_maxrss`` of that process (``os.wait4``,
what ``/usr/bin/time -v`` reports as "Maximum resident set size"), and its own ``VmHWM``
(``/proc/self/status``, read by the process as it exits).  They differ where the case's
own peak is below this process's: Linux carries the parent's high-water mark into the child
(``fork`` copies it, ``exec`` keeps it in ``ru_maxrss``), and writing the 10 M sample files
raises this process's own (each row's ``writer_vm_hwm_mb``: its ``VmHWM`` once the case's
file is written); ``VmHWM`` counts the case's process alone.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import platform
import struct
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
PATHS = ("cli-npz", "cli-csv", "cli-hdf5", "cli-ulog", "api", "api-estimate", "api-top",
         "api-top-flu")
#: Paths run only when asked for (``--paths``): a log with an accelerometer array, the full
#: covariance and innovations kept, an HDF5 file in chunks of more rows than a block, an HDF5
#: file stored as BROAD stores its trials (one gzip chunk per dataset: 240 MB for the gyro,
#: 320 MB for the reference at 10 M samples).
EXTRA_PATHS = ("api-array", "api-array-estimate", "api-full", "cli-hdf5-big-chunks",
               "cli-hdf5-one-chunk")
#: The accelerometer array of the array cases: the thesis's dual arc with 3 sensors per arc
#: and the centre triad (9 single-axis accelerometers; 72 bytes a sample as float64).
ARRAY_PER_ARC = 3
#: Rows per HDF5 chunk of the ``cli-hdf5-big-chunks`` case (gzip): more than the 1,048,576
#: above which the reader used to read the file whole.
BIG_CHUNK_ROWS = 2_097_152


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


def write_hdf5(npy: Path, out: Path, chunk_rows: int | None = None) -> None:
    """A BROAD-style trial: the synthetic IMU as ``imu_gyr`` / ``imu_acc`` (float64) in
    BROAD's z-up IMU axes (the synthetic FRD readings with y and z negated, which the reader
    negates back), the attitude of a level sensor at rest as ``opt_quat`` (ENU, the same on
    every row: the reference is not the synthetic truth, only its memory matters here),
    ``movement`` (False in the first 10 s of every minute) and ``sampling_rate``.
    ``chunk_rows``: gzip chunks of that many rows (resizable datasets), or 0: one gzip
    chunk per dataset, as BROAD stores its trials (written a dataset at a time through a
    chunk cache that holds the chunk, so that it is compressed once); None: contiguous."""
    import h5py

    g = np.load(npy / "gyro.npy", mmap_mode="r")
    a = np.load(npy / "accel.npy", mmap_mode="r")
    n = g.shape[0]
    def kw(width: int) -> dict:
        """``chunk_rows`` (gzip) chunks, one chunk, or contiguous datasets."""
        if chunk_rows is None:
            return {}
        if chunk_rows == 0:
            return {"chunks": (n, width) if width else (n,), "compression": "gzip"}
        return {"chunks": (chunk_rows, width) if width else (chunk_rows,),
                "compression": "gzip", "maxshape": (None, width) if width else (None,)}

    # IMU->ENU of a level IMU lying z up (BROAD's IMU frame)
    q = np.array([1.0, 0.0, 0.0, 0.0])
    z_up = np.array([1.0, -1.0, -1.0])  # FRD -> the IMU's z-up axes
    rows = {"imu_gyr": (3, "f8", lambda s0, s1: g[s0:s1] * z_up),
            "imu_acc": (3, "f8", lambda s0, s1: a[s0:s1] * z_up),
            "opt_quat": (4, "f8", lambda s0, s1: np.ascontiguousarray(
                np.broadcast_to(q, (s1 - s0, 4)))),
            "movement": (0, "u1", lambda s0, s1: (
                (np.arange(s0, s1) / RATE) % 60.0 >= 10.0).astype(np.uint8))}

    def make(fh, name: str):
        width, dtype, _ = rows[name]
        return fh.create_dataset(name, (n, width) if width else (n,), dtype=dtype,
                                 **kw(width))

    def fill(made: dict) -> None:
        for s0 in range(0, n, BLOCK):
            s1 = min(n, s0 + BLOCK)
            for name, ds in made.items():
                ds[s0:s1] = rows[name][2](s0, s1)

    one = chunk_rows == 0
    with h5py.File(out, "w", **({"rdcc_nbytes": n * 4 * 8 + (1 << 20)} if one else {})) as fh:
        fh.attrs["sampling_rate"] = RATE
        if one:
            for name in rows:  # a dataset at a time: the cache holds its chunk while written
                fill({name: make(fh, name)})
                fh.flush()
        else:
            fill({name: make(fh, name) for name in rows})


#: The ULog topics :func:`write_ulog` writes (PX4's field names and types; the payload
#: packed, as PX4 writes it).
ULOG_SENSOR = ("sensor_combined:uint64_t timestamp;float[3] gyro_rad;float gyro_integral_dt;"
               "int32_t accelerometer_timestamp_relative;float[3] accelerometer_m_s2;"
               "float accelerometer_integral_dt;")
ULOG_ATTITUDE = "vehicle_attitude:uint64_t timestamp;uint64_t timestamp_sample;float[4] q;"


def _ulog_message(kind: bytes, payload: bytes) -> bytes:
    return struct.pack("<HB", len(payload), kind[0]) + payload


def _ulog_records() -> tuple[np.dtype, np.dtype]:
    """The packed data messages ('D') of the two topics as numpy record types."""
    head = [("size", "<u2"), ("kind", "u1"), ("msg_id", "<u2")]
    sensor = np.dtype([*head, ("timestamp", "<u8"), ("gyro", "<f4", (3,)), ("gdt", "<f4"),
                       ("arel", "<i4"), ("accel", "<f4", (3,)), ("adt", "<f4")])
    att = np.dtype([*head, ("timestamp", "<u8"), ("sample", "<u8"), ("q", "<f4", (4,))])
    return sensor, att


def write_ulog(npy: Path, out: Path) -> None:
    """A PX4 ULog file of the synthetic log: ``sensor_combined`` (gyro and accelerometer as
    float32, every sample) and ``vehicle_attitude`` (the synthetic attitude, every second
    sample, after the sensor sample it follows), written with the ULog format's messages
    (header, formats 'F', info 'I', subscriptions 'A', data 'D'), block by block; pyulog reads
    it, and so ``dualarc.readers.read_px4``."""
    from bench_long_log import motion
    from dualarc.attitude import euler_to_quat

    g = np.load(npy / "gyro.npy", mmap_mode="r")
    a = np.load(npy / "accel.npy", mmap_mode="r")
    n = g.shape[0] - g.shape[0] % 2
    sensor, att = _ulog_records()
    pair = np.dtype([("s0", sensor), ("s1", sensor), ("a", att)])
    with out.open("wb") as fh:
        fh.write(b"ULog\x01\x12\x35\x01" + struct.pack("<Q", 0))
        for fmt in (ULOG_SENSOR, ULOG_ATTITUDE):
            fh.write(_ulog_message(b"F", fmt.encode()))
        key = b"char[7] sys_name"
        fh.write(_ulog_message(b"I", bytes([len(key)]) + key + b"dualarc"))
        for msg_id, name in enumerate((b"sensor_combined", b"vehicle_attitude")):
            fh.write(_ulog_message(b"A", struct.pack("<BH", 0, msg_id) + name))
        for s0 in range(0, n, BLOCK):
            s1 = min(n, s0 + BLOCK)
            k = np.arange(s0, s1)
            rec = np.zeros((s1 - s0) // 2, dtype=pair)
            for name, rows in (("s0", slice(0, None, 2)), ("s1", slice(1, None, 2))):
                r = rec[name]
                r["size"], r["kind"], r["msg_id"] = sensor.itemsize - 3, ord("D"), 0
                r["timestamp"] = k[rows] * round(1e6 / RATE)
                r["gyro"], r["accel"] = g[s0:s1][rows], a[s0:s1][rows]
                r["gdt"], r["adt"] = 1.0 / RATE, 1.0 / RATE
            r = rec["a"]
            r["size"], r["kind"], r["msg_id"] = att.itemsize - 3, ord("D"), 1
            r["timestamp"] = r["sample"] = rec["s0"]["timestamp"]
            roll, _, yaw, _ = motion(k[::2] / RATE)
            r["q"] = euler_to_quat(roll, np.zeros_like(roll), yaw)
            fh.write(rec.tobytes())


def _status_mb(field: str) -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


def api_child(npy: Path, out: Path, mode: str) -> dict:
    """The API path in this (fresh) process: load the ``.npy`` log into memory, build the
    ``SensorLog``, then ``estimate_to_disk`` (``mode`` "disk") or the one-shot ``estimate``
    ("memory": above ``LONG_LOG_SAMPLES`` its result memory-mapped from files in a temporary
    folder) with the default models; or ("top") hand the arrays to ``dualarc.estimate`` with
    its defaults, or ("top-flu") as z-up FLU axes, its quaternion asked for in ENU, scalar
    last (the arrays negated in place on y and z first).  The row says what the inputs take
    (``inputs_mb``: their bytes; ``rss_inputs_mib``: ``VmRSS`` once they are loaded, before
    the estimate) and what the result maps (``result_mib``)."""
    from dualarc.estimators.filter import estimate, estimate_to_disk
    from dualarc.sensors.log import SensorLog

    if mode.startswith("array") or mode == "full":
        return _api_array_or_full(npy, out, mode)
    if mode.startswith("top"):  # dualarc.estimate(gyr, acc, rate_hz=...): arrays in, the
        import dualarc  # default (smoothed up to SMOOTH_MAX_SAMPLES samples, else causal)

        g, a = np.load(npy / "gyro.npy"), np.load(npy / "accel.npy")
        kw: dict = {}
        if mode == "top-flu":
            g[:, 1:] *= -1.0
            a[:, 1:] *= -1.0
            kw = {"frame": "FLU", "output_frame": "ENU", "quaternion_order": "xyzw"}
        inputs, rss = g.nbytes + a.nbytes, _status_mb("VmRSS")
        t0 = time.perf_counter()
        est = dualarc.estimate(g, a, rate_hz=RATE, metadata=dict(META), **kw)
        arrays = (est.quaternion, est.body_quaternion, est.euler, est.bias, est.std, est.nis,
                  est.flags)
        return {"samples": g.shape[0], "wall_s": round(time.perf_counter() - t0, 1),
                "verdict": est.metadata["health"]["verdict"], "label": est.label,
                "inputs_mb": round(inputs / 1e6), "rss_inputs_mib": round(rss),
                "result_mib": round(sum({id(x): x.nbytes for x in arrays}.values()) / 2**20),
                "mapped": isinstance(est.quaternion, np.memmap),
                "vm_hwm_mb": round(_status_mb("VmHWM"), 1)}
    log = SensorLog(time=np.load(npy / "time.npy"), gyro=np.load(npy / "gyro.npy")[None],
                    accel=np.load(npy / "accel.npy")[None], metadata=dict(META))
    rss = _status_mb("VmRSS")
    t0 = time.perf_counter()
    if mode == "disk":
        verdict = estimate_to_disk(log, out)["health"]["verdict"]
    else:
        est = estimate(log)
        verdict = est.metadata["health"]["verdict"]
        result = sum(a.nbytes for a in (est.quaternion, est.euler, est.bias, est.std, est.nis,
                                        est.flags))
    row = {"samples": log.n_samples, "wall_s": round(time.perf_counter() - t0, 1),
           "verdict": verdict, "rss_inputs_mib": round(rss),
           "vm_hwm_mb": round(_status_mb("VmHWM"), 1)}
    if mode != "disk":
        row["result_mib"] = round(result / 2**20)
        row["mapped"] = isinstance(est.quaternion, np.memmap)
    return row


def _array_log(npy: Path):
    """The synthetic log with the array of :data:`ARRAY_PER_ARC` sensors per arc: its
    readings those of the array on the rigid body (the synthetic specific force and rate,
    the angular acceleration taken as zero), computed block by block."""
    from dualarc.sensors.array import thesis_array
    from dualarc.sensors.log import SensorLog

    geo = thesis_array(ARRAY_PER_ARC)
    g, a = np.load(npy / "gyro.npy"), np.load(npy / "accel.npy")
    arr = np.empty((1, g.shape[0], geo.M))
    for s0 in range(0, g.shape[0], BLOCK):
        sl = slice(s0, s0 + BLOCK)
        arr[0, sl] = geo.readings(a[sl], g[sl], np.zeros_like(g[sl]))
    return SensorLog(time=np.load(npy / "time.npy"), gyro=g[None], accel=a[None], array=arr,
                     geometry=geo, metadata=dict(META))


def _api_array_or_full(npy: Path, out: Path, mode: str) -> dict:
    """:func:`api_child`'s array cases (``array-disk``: ``estimate_to_disk``,
    ``array-memory``: ``estimate``, on the log with an array) and ``full``
    (``estimate(log, covariance="full", innovations=True)`` on the single IMU).  Its
    ``vm_hwm_mb`` is the estimate's own peak (the high-water mark reset once the log is
    built), ``vm_hwm_log_mb`` the peak while the log was built."""
    from dualarc.estimators.filter import estimate, estimate_to_disk
    from dualarc.sensors.log import SensorLog

    if mode == "full":
        log = SensorLog(time=np.load(npy / "time.npy"), gyro=np.load(npy / "gyro.npy")[None],
                        accel=np.load(npy / "accel.npy")[None], metadata=dict(META))
    else:
        log = _array_log(npy)
    rss = _status_mb("VmRSS")
    row: dict = {"samples": log.n_samples, "vm_hwm_log_mb": round(_status_mb("VmHWM"), 1)}
    # the high-water mark reset (Linux: "5" into clear_refs), so that VmHWM is the
    # estimate's own peak, not building the log's (SensorLog's checks of the log)
    Path("/proc/self/clear_refs").write_text("5")
    t0 = time.perf_counter()
    if mode == "array-disk":
        row["verdict"] = estimate_to_disk(log, out)["health"]["verdict"]
    else:
        kw = {"covariance": "full", "innovations": True} if mode == "full" else {}
        est = estimate(log, **kw)
        row["verdict"] = est.metadata["health"]["verdict"]
        arrays = [est.quaternion, est.euler, est.bias, est.std, est.nis, est.flags,
                  est.covariance, est.innovations]
        row["result_mib"] = round(sum(x.nbytes for x in arrays if x is not None) / 2**20)
        row["mapped"] = isinstance(est.quaternion, np.memmap)
    row.update({"wall_s": round(time.perf_counter() - t0, 1), "rss_inputs_mib": round(rss),
                "vm_hwm_mb": round(_status_mb("VmHWM"), 1)})
    return row


def measure(cmd: list[str], env: dict[str, str], log: Path
            ) -> tuple[float, float, str, str]:
    """Run ``cmd`` in a process of its own; its peak RSS (MiB: ``ru_maxrss`` of that child,
    from ``os.wait4``: at least this process's own high-water mark, module docstring), wall
    time, its output and its error output."""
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
    return usage.ru_maxrss / 1024.0, wall, text, err.read_text()


#: Each API path: its mode in :func:`api_child` and what it is.
API_MODES = {"api": ("disk", "API filter.estimate_to_disk"),
             "api-estimate": ("memory", "API filter.estimate (memory-mapped above "
                                        "LONG_LOG_SAMPLES)"),
             "api-top": ("top", "API dualarc.estimate(gyr, acc, rate_hz=100), its default"),
             "api-top-flu": ("top-flu", "API dualarc.estimate(gyr, acc, rate_hz=100, "
                                        "frame='FLU', output_frame='ENU', "
                                        "quaternion_order='xyzw')"),
             "api-array": ("array-disk", "API filter.estimate_to_disk(log, folder), a log "
                                         "with an array of 9 accelerometers"),
             "api-array-estimate": ("array-memory", "API filter.estimate(log), a log with "
                                                    "an array of 9 accelerometers"),
             "api-full": ("full", "API filter.estimate(log, covariance='full', "
                                  "innovations=True)")}
#: The CLI cases' process: ``dualarc`` with its arguments, then its own peak (``VmHWM``,
#: MiB) as a JSON line on stderr when it exits.
CLI_CHILD = ("import atexit, json, sys\n"
             "def _hwm():\n"
             "    kb = [ln.split()[1] for ln in open('/proc/self/status')\n"
             "          if ln.startswith('VmHWM')]\n"
             "    print(json.dumps({'vm_hwm_mib': int(kb[0]) / 1024}), file=sys.stderr)\n"
             "atexit.register(_hwm)\n"
             "from dualarc.cli import console_main\n"
             "sys.argv[0] = 'dualarc'\n"
             "console_main()\n")
#: Each CLI path: the file it reads and how it is written from the ``.npy`` log.
WRITERS = {"cli-npz": ("npz", write_npz), "cli-hdf5": ("hdf5", write_hdf5),
           "cli-ulog": ("ulg", write_ulog)}


def case(path: str, a: argparse.Namespace, root: Path, npy: Path
         ) -> tuple[list[str], str, int, Path | None]:
    """The command of one path, what it is, its samples and the file it reads (written)."""
    out = root / f"out-{path}"
    if path in API_MODES:
        mode, what = API_MODES[path]
        return ([sys.executable, __file__, "--api-child", str(npy), str(out), mode],
                f"{what}, the .npy arrays loaded into memory", a.samples, None)
    t0 = time.perf_counter()
    if path == "cli-csv":
        f, n = root / "log.csv", a.csv_rows
        write_csv(npy, f, n)
    elif path in ("cli-hdf5-big-chunks", "cli-hdf5-one-chunk"):
        f, n = root / "log.hdf5", a.samples
        write_hdf5(npy, f, BIG_CHUNK_ROWS if path == "cli-hdf5-big-chunks" else 0)
    else:
        ext, write = WRITERS[path]
        f, n = root / f"log.{ext}", a.samples
        write(npy, f)
    print(f"{f.name}: {f.stat().st_size / 2**20:,.0f} MiB ({time.perf_counter() - t0:.0f} s; "
          f"this process's own VmHWM now {_status_mb('VmHWM'):,.0f} MiB)", flush=True)
    plot = [] if a.plot else ["--no-plot"]
    return ([sys.executable, "-c", CLI_CHILD, "estimate", str(f), "--out", str(out),
             "--json", *plot], f"dualarc estimate log.{f.suffix[1:]} {' '.join(plot)}".strip(),
            n, f)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--samples", type=int, default=10_000_000)
    ap.add_argument("--csv-rows", type=int, default=None,
                    help="rows of the CSV case (default: --samples)")
    ap.add_argument("--paths", nargs="+", choices=(*PATHS, *EXTRA_PATHS), default=list(PATHS),
                    help="the paths to run (default: %(default)s; also "
                         f"{', '.join(EXTRA_PATHS)})")
    ap.add_argument("--plot", action="store_true",
                    help="the CLI cases with their plot (default: --no-plot)")
    ap.add_argument("--src", type=Path, default=HERE.parent / "src",
                    help="the dualarc source tree to measure (default: this checkout's; "
                         "another's to compare: its src folder)")
    ap.add_argument("--api-child", nargs=3, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.api_child:
        print(json.dumps(api_child(Path(a.api_child[0]), Path(a.api_child[1]),
                                   a.api_child[2])))
        return
    a.csv_rows = a.samples if a.csv_rows is None else a.csv_rows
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
        total = max(a.samples, a.csv_rows)
        subprocess.run([sys.executable, str(HERE / "bench_long_log.py"), "--write", str(npy),
                        "--samples", str(total)], check=True, env=env)
        print(f"synthetic log: {total:,} samples ({time.perf_counter() - t0:.0f} s)")
        for path in a.paths:
            cmd, what, n, f = case(path, a, root, npy)
            writer = _status_mb("VmHWM")  # this process's own peak so far (writing the file)
            peak, wall, last, err = measure(cmd, env, root / f"{path}.log")
            row = {"path": path, "samples": n, "peak_rss_mib": round(peak), "wall_s":
                   round(wall, 1), "command": what, "writer_vm_hwm_mb": round(writer, 1)}
            if f is None:
                row.update(json.loads(last.strip().splitlines()[-1]))
            else:
                row["verdict"] = json.loads(last)["health"]["verdict"]
                row["vm_hwm_mb"] = round(json.loads(err.strip().splitlines()[-1])["vm_hwm_mib"],
                                         1)
                f.unlink()
            rows.append(row)
            print(json.dumps(row), flush=True)
    print("\n| path | samples | peak RSS: ru_maxrss / own VmHWM (MiB) | wall (s) |\n"
          "|---|---|---|---|")
    for r in rows:
        print(f"| {r['command']} | {r['samples']:,} | {r['peak_rss_mib']:,} / "
              f"{round(r['vm_hwm_mb']):,} | {r['wall_s']} |")


if __name__ == "__main__":
    main()
