"""ArduPilot DataFlash (``.bin``) logs, read through ``pymavlink`` (the ``ardupilot`` extra).

:func:`read_ardupilot` returns a single-run :class:`~dualarc.sensors.log.SensorLog` in the
project's conventions.  ArduPilot's body frame is FRD and its earth frame NED, the project's
own, so nothing is rotated; its logs are SI except where the messages say otherwise (the
magnetometer in milligauss, the attitude in degrees), which the reader converts.

=============================  ===============================================================
field                          from
=============================  ===============================================================
``time``                       ``IMU.TimeUS`` of the first IMU instance, s from its first sample
``gyro``                       ``IMU.GyrX/Y/Z`` (rad/s, FRD)
``accel``                      ``IMU.AccX/Y/Z`` (m/s^2, specific force: about -9.8 on z at rest)
``gnss_velocity``              ``GPS.Spd`` (m/s), ``GPS.GCrs`` (deg), ``GPS.VZ`` (m/s, down):
                               ``(Spd cos GCrs, Spd sin GCrs, VZ)`` NED, fixes with
                               ``Status >= 3`` (3D) only
``airspeed``                   ``ARSP.Airspeed`` (m/s; ArduPilot's equivalent airspeed, taken
                               as true airspeed: no density correction)
``magnetometer``               ``MAG.MagX/Y/Z`` (milligauss, FRD, calibrated) x 0.1 -> uT
``reference_quaternion``       ``ATT.Roll/Pitch/Yaw`` (deg, 3-2-1) -> body->NED quaternion:
                               ArduPilot's own EKF estimate, not ground truth
=============================  ===============================================================

The streams are aligned onto the IMU's samples by the rules of :mod:`dualarc.readers_base`
(the reference interpolated, airspeed and magnetometer held, GNSS fixes as events).
"""

from __future__ import annotations

import contextlib
import io
import mmap
import re
from pathlib import Path
from typing import Any

import numpy as np

from .attitude import euler_to_quat
from .readers_base import (
    build_log,
    hold_last,
    increasing_order,
    interp_quaternion,
    missing_extra,
    place_events,
    require_file,
    source_metadata,
)
from .sensors.log import UNITS, SensorLog, add_warning
from .units import DEG

__all__ = ["ARDUPILOT_REFERENCE", "DATAFLASH_HEAD", "read_ardupilot"]

#: The bytes every DataFlash message starts with (HEAD1, HEAD2), and the FMT message's id.
DATAFLASH_HEAD = b"\xa3\x95"
FMT_ID = 0x80
FMT_LENGTH = 89
ARDUPILOT_REFERENCE = "ArduPilot ATT (ArduPilot's own EKF estimate, not ground truth)"
#: The messages read, and the fields each must have (besides ``TimeUS``).
MESSAGES = {"IMU": ("GyrX", "GyrY", "GyrZ", "AccX", "AccY", "AccZ"),
            "GPS": ("Status", "Spd", "GCrs", "VZ"),
            "ARSP": ("Airspeed",),
            "MAG": ("MagX", "MagY", "MagZ"),
            "ATT": ("Roll", "Pitch", "Yaw")}
#: Longest gap (s) the reference is interpolated across; oldest airspeed and magnetometer
#: sample (s) still held.
ATT_MAX_GAP_S = 0.5
ARSP_MAX_AGE_S = 1.0
MAG_MAX_AGE_S = 0.5
#: GPS ``Status`` of a 3D fix (0 no GPS, 1 no fix, 2 2D, 3 3D, 4 DGPS, 5 RTK float, 6 RTK fixed).
GPS_FIX_3D = 3
#: ``VER.BU`` (build type) of ArduPlane.
BUILD_PLANE = 3
#: The fields read of each message (those its format has; :data:`MESSAGES` are required).
_FIELDS = {**{k: ("TimeUS", "I", *v, "H", "Health") for k, v in MESSAGES.items()},
           "IMU": ("TimeUS", "I", *MESSAGES["IMU"], "GH", "AH"),
           "MSG": ("Message",), "PARM": ("Name", "Value"), "VER": ("BU",)}
_FIRMWARE = re.compile(r"^(ArduPlane|ArduCopter|ArduRover|Rover|ArduSub|AntennaTracker|Blimp"
                       r"|ArduHeli)\b")


def dataflash_scan(data: bytes | mmap.mmap) -> dict[str, Any]:
    """Walk the messages of a DataFlash log (lengths from its FMT messages): how many,
    whether the last is cut short (``truncated_bytes``), bytes that are no message
    (``bad_bytes``, first at ``bad_at``; zero or 0xFF padding after the last message is
    ``padding_bytes``)."""
    out: dict[str, Any] = {"file_bytes": len(data), "messages": 0, "truncated_bytes": 0,
                           "bad_bytes": 0, "bad_at": None, "padding_bytes": 0}
    if data[:3] != DATAFLASH_HEAD + bytes([FMT_ID]):
        out["bad_header"] = True
        return out
    lengths = {FMT_ID: FMT_LENGTH}
    pos, end, n = 0, len(data), 0
    while pos + 3 <= end:
        kind = data[pos + 2]
        if data[pos : pos + 2] != DATAFLASH_HEAD or kind not in lengths:
            nxt = data.find(DATAFLASH_HEAD, pos + 1)
            stop = end if nxt < 0 else nxt
            if nxt < 0 and not bytes(data[pos:]).strip(b"\x00\xff"):
                out["padding_bytes"] = end - pos
            else:
                out["bad_at"] = pos if out["bad_at"] is None else out["bad_at"]
                out["bad_bytes"] += stop - pos
            pos = stop
            continue
        size = lengths[kind]
        if pos + size > end:
            out["truncated_bytes"] = end - pos
            pos = end
            break
        if kind == FMT_ID:
            lengths[data[pos + 3]] = data[pos + 4]
        pos += size
        n += 1
    if 0 < end - pos:
        out["truncated_bytes"] = end - pos
    out["messages"] = n
    return out


def _scan_file(path: Path) -> dict[str, Any]:
    """:func:`dataflash_scan` of the file, memory-mapped (not read into memory)."""
    with path.open("rb") as fh:
        if path.stat().st_size == 0:
            return dataflash_scan(b"")
        with mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as data:
            return dataflash_scan(data)


def _collect(path: Path, damaged: bool) -> tuple[dict[str, list[dict[str, Any]]], list[str],
                                                 str]:
    """Every IMU, GPS, ARSP, MAG, ATT, MSG, PARM and VER message as a dict (pymavlink), the
    names of the message types the log defines, and what pymavlink printed.  A ``damaged``
    file (bytes that are no message) is indexed by pymavlink's Python indexer, whose
    messages about them are kept here: its compiled one prints them on the terminal."""
    try:
        from pymavlink import DFReader
    except ImportError as exc:
        raise missing_extra("pymavlink", "ArduPilot DataFlash logs", "ardupilot") from exc

    class PythonIndexed(DFReader.DFReader_binary):
        def init_arrays_fast(self, progress_callback=None):
            self.init_arrays(progress_callback=progress_callback)

    printed = io.StringIO()
    found: dict[str, list[dict[str, Any]]] = {k: [] for k in (*MESSAGES, "MSG", "PARM", "VER")}
    cls = PythonIndexed if damaged else DFReader.DFReader_binary
    try:
        with contextlib.redirect_stdout(printed), contextlib.redirect_stderr(printed):
            reader = cls(str(path), zero_time_base=True)
            try:
                names = sorted(set(reader.name_to_id))
                fields: dict[str, list[str]] = {}
                while (m := reader.recv_match(type=set(found))) is not None:
                    kind = m.get_type()
                    if kind not in fields:  # the wanted fields this log's format has
                        fields[kind] = [k for k in _FIELDS[kind] if k in m.fmt.colhash]
                    found[kind].append({k: getattr(m, k) for k in fields[kind]})
            finally:
                reader.close()
    except Exception as exc:  # pymavlink raises bare Exceptions (and struct errors) on bad files
        raise ValueError(f"{path}: cannot be read as an ArduPilot DataFlash log "
                         f"({type(exc).__name__}: {exc})") from None
    return found, names, printed.getvalue()


def _first_instance(rows: list[dict[str, Any]]) -> tuple[list[dict[str, Any]], list[int]]:
    """The rows of the lowest instance ``I`` (all rows when the message has no ``I``), and
    the instances present."""
    if not rows or "I" not in rows[0]:
        return rows, ([0] if rows else [])
    inst = sorted({int(r["I"]) for r in rows})
    return [r for r in rows if int(r["I"]) == inst[0]], inst


def _table(rows: list[dict[str, Any]], name: str, path: Path) -> dict[str, np.ndarray]:
    """The fields of :data:`MESSAGES` ``[name]`` and ``TimeUS`` as arrays; refused when the
    message lacks one."""
    want = ("TimeUS", *MESSAGES[name])
    missing = [k for k in want if k not in rows[0]]
    if missing:
        raise ValueError(f"{path}: message {name} lacks field(s) {missing} (of those read it "
                         f"has {sorted(rows[0])}); a DataFlash log of ArduPilot 3.5 or later "
                         "logs them")
    out = {k: np.array([r[k] for r in rows], dtype=float) for k in want[1:]}
    out["TimeUS"] = np.array([int(r["TimeUS"]) for r in rows], dtype=np.int64)
    for extra in ("H", "Health"):
        if extra in rows[0]:
            out["healthy"] = np.array([bool(r[extra]) for r in rows])
    return out


def _vehicle(found: dict[str, list[dict[str, Any]]]) -> dict[str, Any]:
    """``vehicle``: ``"aircraft"`` for ArduPlane (a firmware MSG ``ArduPlane ...`` or
    ``VER.BU`` = 3) without ``Q_ENABLE`` (a QuadPlane hovers: ``"generic"``), ``"generic"``
    for other firmware; nothing when the log names none."""
    fw = next((str(m["Message"]) for m in found["MSG"] if _FIRMWARE.match(str(m["Message"]))),
              None)
    bu = next((int(m["BU"]) for m in found["VER"] if "BU" in m), None)
    q_enable = next((float(m["Value"]) for m in reversed(found["PARM"])
                     if str(m.get("Name")) == "Q_ENABLE"), None)
    if fw is None and bu is None:
        return {}
    plane = (fw is not None and fw.startswith("ArduPlane")) or (fw is None and bu == BUILD_PLANE)
    why = f"firmware message {fw!r}" if fw is not None else f"VER.BU = {bu}"
    if plane and q_enable is not None:
        why += f", parameter Q_ENABLE = {q_enable:g}"
    vehicle = "aircraft" if plane and not (q_enable or 0.0) > 0.0 else "generic"
    return {"vehicle": vehicle, "vehicle_from": why,
            "system": {"firmware": fw} if fw is not None else {"build_type": bu}}


def _file_check(scan: dict[str, Any], printed: str, meta: dict[str, Any]) -> dict[str, Any]:
    """What is known about the file's integrity, with a warning for each finding."""
    check = {k: scan[k] for k in ("file_bytes", "messages", "truncated_bytes", "bad_bytes",
                                  "bad_at", "padding_bytes")}
    check["corrupted"] = scan["bad_bytes"] > 0
    if scan["truncated_bytes"]:
        add_warning(meta, (f"the file is truncated: its last message is cut short "
                           f"({scan['truncated_bytes']} bytes); read up to there"), stacklevel=4)
    if check["corrupted"]:
        add_warning(meta, (f"the file is corrupted: {scan['bad_bytes']} byte(s) that are no "
                           f"DataFlash message (first at byte {scan['bad_at']}) were skipped, "
                           "so samples may be missing"), stacklevel=4)
    lines = [ln.strip() for ln in printed.splitlines() if ln.strip()]
    if lines:
        check["reader_messages"] = lines[:20]
    return check


#: The time-alignment rule, as recorded in the metadata.
ALIGNMENT = ("time grid = the IMU samples (first instance); ATT interpolated (normalised "
             f"linear, NaN outside it and across gaps over {ATT_MAX_GAP_S:g} s); ARSP and MAG "
             f"held (the latest sample at or before, NaN before the first and once older than "
             f"{ARSP_MAX_AGE_S:g} / {MAG_MAX_AGE_S:g} s); GPS fixes at the first IMU sample at "
             "or after their TimeUS, NaN between; no lag correction (GPS_DELAY_MS not applied)")


def _stream(found: dict[str, list[dict[str, Any]]], name: str, path: Path, t0: int
            ) -> tuple[dict[str, np.ndarray], np.ndarray, str] | None:
    """The first instance of message ``name`` (healthy rows, increasing time): its table, its
    times (s from ``t0``) and a description; None when the log has none."""
    rows, inst = _first_instance(found[name])
    if not rows:
        return None
    tab = _table(rows, name, path)
    ok = tab.pop("healthy", np.ones(len(rows), bool))
    keep, _ = increasing_order(tab["TimeUS"][ok])
    tab = {k: v[ok][keep] for k, v in tab.items()}
    t = (tab["TimeUS"] - t0).astype(float) * 1e-6
    which = f"instance {inst[0]} of {inst}" if len(inst) > 1 else "one instance"
    unhealthy = int((~ok).sum())
    note = f", {unhealthy} unhealthy sample(s) left out" if unhealthy else ""
    return tab, t, f"{name} ({which}, {t.size} samples{note})"


def _gnss(found, path: Path, t0: int, time: np.ndarray):
    got = _stream(found, "GPS", path, t0)
    if got is None:
        return None, "none in the log"
    tab, t, text = got
    fix = tab["Status"] >= GPS_FIX_3D
    if not np.any(fix):
        return None, f"{text}: no 3D fix (Status >= 3), not used"
    crs = tab["GCrs"][fix] * DEG
    v = np.stack([tab["Spd"][fix] * np.cos(crs), tab["Spd"][fix] * np.sin(crs),
                  tab["VZ"][fix]], axis=-1)
    vel, lost = place_events(t[fix], v, time)
    text += (f": {int(fix.sum())} 3D fixes as NED (Spd cos GCrs, Spd sin GCrs, VZ), each at "
             "the first IMU sample at or after its TimeUS")
    return vel, text + (f" ({lost} not placed: after the last IMU sample or two on one)"
                        if lost else "")


def _held(found, name: str, path: Path, t0: int, time: np.ndarray):
    got = _stream(found, name, path, t0)
    if got is None:
        return None, "none in the log"
    tab, t, text = got
    if name == "ARSP":
        vals, age = tab["Airspeed"], ARSP_MAX_AGE_S
        text += ": Airspeed (m/s, equivalent airspeed taken as true airspeed)"
    else:
        vals = 0.1 * np.stack([tab["MagX"], tab["MagY"], tab["MagZ"]], axis=-1)
        age = MAG_MAX_AGE_S
        text += ": MagX/Y/Z milligauss x 0.1 = uT, body FRD"
    out = hold_last(t, vals, time, age)
    if not np.any(np.isfinite(out)):
        return None, text + ": no sample within the IMU record, not used"
    return out, text + f", held up to {age:g} s"


def _reference(found, path: Path, t0: int, time: np.ndarray):
    got = _stream(found, "ATT", path, t0)
    if got is None or got[1].size < 2:
        return None, 0.0, "none in the log" if got is None else "fewer than 2 ATT samples"
    tab, t, text = got
    q = euler_to_quat(tab["Roll"] * DEG, tab["Pitch"] * DEG, tab["Yaw"] * DEG)
    rate = 1.0 / float(np.median(np.diff(t)))
    return (interp_quaternion(t, q, time, ATT_MAX_GAP_S), rate,
            text + ": Roll/Pitch/Yaw (deg, 3-2-1) as body->NED quaternions, interpolated")


def _imu(found, path: Path, meta: dict[str, Any]):
    """Time (us), gyro, accel of the first IMU instance, and what was done to them."""
    rows, inst = _first_instance(found["IMU"])
    tab = _table(rows, "IMU", path)
    healthy = np.ones(len(rows), bool)
    if all(k in rows[0] for k in ("GH", "AH")):
        healthy = np.array([bool(r["GH"]) and bool(r["AH"]) for r in rows])
    keep, dropped = increasing_order(tab["TimeUS"])
    t_us = tab["TimeUS"][keep]
    gyro = np.stack([tab[k] for k in ("GyrX", "GyrY", "GyrZ")], axis=-1)[keep]
    accel = np.stack([tab[k] for k in ("AccX", "AccY", "AccZ")], axis=-1)[keep]
    info = {"instance": inst[0], "instances": inst, "dropped_samples": dropped,
            "unhealthy_samples": int((~healthy[keep]).sum())}
    if dropped:
        add_warning(meta, (f"{dropped} IMU sample(s) with a repeated or earlier TimeUS dropped "
                           "to keep time strictly increasing (metadata['file_check'])"),
                    stacklevel=4)
    if info["unhealthy_samples"]:
        add_warning(meta, (f"{info['unhealthy_samples']} IMU sample(s) flagged unhealthy by "
                           "ArduPilot (GH or AH = 0) kept as logged"), stacklevel=4)
    return t_us, gyro, accel, info


def read_ardupilot(path: str | Path) -> SensorLog:
    """Read an ArduPilot DataFlash log (``.bin``) as a single-run :class:`SensorLog`.

    Fields and units: the module docstring.  Frames: ArduPilot's body FRD and earth NED are the
    project's, nothing is rotated (``metadata['frames']``).

    * The first IMU instance (lowest ``I``; ``metadata['messages']['imu']`` says which of
      which) gives the time grid, from 0 at its first sample (``TimeUS``, microseconds since
      boot; ``metadata['start_time_us']``); repeated or out-of-order samples are dropped.
      The same rule picks GPS, ARSP and MAG instances; unhealthy ARSP/MAG rows (``H`` /
      ``Health`` = 0) are left out.
    * Alignment (``metadata['time_alignment']``, :mod:`dualarc.readers_base`): ATT
      interpolated, ARSP and MAG held, GPS fixes as events.
    * ``metadata['vehicle']``: ``"aircraft"`` for ArduPlane (its firmware message, or
      ``VER.BU`` = 3) unless ``Q_ENABLE`` > 0 (a QuadPlane: ``"generic"``); ``"generic"``
      for other firmware; absent when the log names none (``metadata['vehicle_from']``).
    * ``metadata['gyro_sample'] = "instantaneous"``: ArduPilot logs the latest (filtered)
      sample at ``TimeUS``, not a mean over the interval.
    * A damaged file is read as far as it goes and says so (``metadata['file_check']``:
      ``truncated_bytes``, ``bad_bytes`` skipped, ``reader_messages`` printed by pymavlink;
      a sentence in ``metadata['warnings']`` for each finding); a file that does not start
      as a DataFlash log, or has no IMU message, is refused naming the file.
    """
    path = require_file(path)
    scan, found, printed = _scanned(path)
    meta: dict[str, Any] = {}
    check = _file_check(scan, printed, meta)
    t_us, gyro, accel, imu = _imu(found, path, meta)
    t0 = int(t_us[0])
    time = (t_us - t0).astype(float) * 1e-6
    vel, vel_text = _gnss(found, path, t0, time)
    air, air_text = _held(found, "ARSP", path, t0, time)
    mag, mag_text = _held(found, "MAG", path, t0, time)
    q_ref, ref_rate, ref_text = _reference(found, path, t0, time)
    rate = 1.0 / float(np.median(np.diff(time))) if time.size > 1 else 0.0
    check.update(imu_samples=int(time.size), dropped_samples=imu["dropped_samples"],
                 imu_unhealthy_samples=imu["unhealthy_samples"])
    _time_gaps(time, check, meta)
    meta.update({
        **_log_description(path, q_ref is not None, rate, ref_rate),
        "messages": {"imu": f"IMU (instance {imu['instance']} of {imu['instances']})",
                     "gnss": vel_text, "airspeed": air_text, "magnetometer": mag_text,
                     "reference": ref_text},
        "time_alignment": ALIGNMENT,
        "start_time_us": t0,
        "dropped_samples": imu["dropped_samples"],
        "file_check": check,
        **_vehicle(found),
    })
    if not (np.all(np.isfinite(gyro)) and np.all(np.isfinite(accel))) or (
            air is not None and not np.all(np.isfinite(air))):
        meta["allow_missing"] = True
    return build_log(path, time=time, gyro=gyro[None], accel=accel[None],
                     gnss_velocity=None if vel is None else vel[None],
                     airspeed=None if air is None else air[None],
                     magnetometer=None if mag is None else mag[None],
                     reference_quaternion=None if q_ref is None else q_ref[None],
                     metadata=meta)


def _scanned(path: Path) -> tuple[dict[str, Any], dict[str, list[dict[str, Any]]], str]:
    """The file's scan and its messages by type, with what pymavlink printed; refused: a file
    that does not start as a DataFlash log, a log with no IMU message."""
    scan = _scan_file(path)
    if scan.get("bad_header"):
        raise ValueError(
            f"{path}: not an ArduPilot DataFlash log (a DataFlash .bin log starts with the "
            f"bytes A3 95 80, its first FMT message; this file has {scan['file_bytes']} "
            "bytes and starts otherwise)")
    found, names, printed = _collect(path, scan["bad_bytes"] > 0)
    if not found["IMU"]:
        damaged = scan["truncated_bytes"] or scan["bad_bytes"]
        raise ValueError(
            f"{path}: no IMU message in the log, so no gyro and accelerometer samples "
            f"(message types defined: {names})"
            + ("; the file is truncated or corrupted" if damaged else ""))
    return scan, found, printed


def _log_description(path: Path, has_reference: bool, rate: float,
                     ref_rate: Any) -> dict[str, Any]:
    """The metadata describing the log: its source, rates, units, frames and gyro sample."""
    return {
        **source_metadata(f"ArduPilot DataFlash log {path.name}", path,
                          ARDUPILOT_REFERENCE if has_reference else None, rate),
        "reference_rate_hz": ref_rate,
        "units": dict(UNITS, magnetometer="uT (MAG milligauss x 0.1), body FRD",
                      airspeed="m/s, ARSP.Airspeed (equivalent airspeed, used as true)"),
        "frames": "body = ArduPilot's FRD, navigation = ArduPilot's NED: the project's own "
                  "frames, no conversion (nothing rotated)",
        "gyro_sample": "instantaneous",
    }


def _time_gaps(time: np.ndarray, check: dict[str, Any], meta: dict[str, Any]) -> None:
    """Steps of the IMU time over 5x the median: counted, and warned about beyond 0.1 s."""
    if time.size <= 2:
        return
    steps = np.diff(time)
    gaps = steps > 5.0 * float(np.median(steps))
    if not np.any(gaps):
        return
    k = int(np.argmax(steps))
    check["time_gaps"] = {"count": int(gaps.sum()), "longest_s": float(steps[k]),
                          "longest_at_s": float(time[k])}
    if float(steps[k]) > 0.1:
        add_warning(meta, (f"the IMU record has {int(gaps.sum())} gap(s) longer than 5 sample "
                           f"steps; the longest {float(steps[k]):.3g} s at t = "
                           f"{float(time[k]):.6g} s (metadata['file_check']['time_gaps'])"),
                    stacklevel=4)
