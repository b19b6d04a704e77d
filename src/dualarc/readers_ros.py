"""ROS 2 bags (a folder with ``metadata.yaml``, or its ``.db3`` / ``.mcap`` file), read
through ``rosbags`` (pure Python; the ``ros`` extra).

ROS's frames (REP-103, REP-105, REP-145) are not the project's: a body frame is x forward,
y left, z up (FLU) and the world ENU, and an IMU's ``linear_acceleration`` is the specific
force in that frame (+9.81 on z at rest).  :func:`read_rosbag` converts, and says so in
``metadata['frames']``:

* body vectors (gyro, accelerometer, magnetometer) FLU -> FRD: ``(x, -y, -z)``
  (:func:`dualarc.frames.vectors_to_body` with ``"FLU"``);
* world vectors (velocity) ENU -> NED: ``(y, x, -z)``;
* the orientation (``q_ENU<-FLU``, scalar last in the message) ->
  ``q_NED<-FRD = q_NED<-ENU (x) q_ENU<-FLU (x) q_FLU<-FRD``, scalar first
  (:func:`dualarc.frames.quaternion_from_frames` with ``"FLU"``, ``"ENU"``, ``"xyzw"``).

=========================  ====================================================================
field                      from
=========================  ====================================================================
``time``                   the ``sensor_msgs/msg/Imu`` messages' ``header.stamp`` (the bag's
                           receive time where a stamp is 0), s from the first
``gyro``, ``accel``        ``angular_velocity`` (rad/s), ``linear_acceleration`` (m/s^2)
``reference_quaternion``   ``orientation`` where ``orientation_covariance[0] != -1`` (REP-145:
                           -1 means no orientation) and the quaternion is not zero: the
                           driver's own estimate, not ground truth
``gnss_velocity``          ``geometry_msgs/msg/TwistStamped`` ``twist.linear`` (world ENU), or
                           ``nav_msgs/msg/Odometry`` ``twist.twist.linear`` (in its
                           ``child_frame_id``, REP-105: turned into the world by its
                           ``pose.pose.orientation``), m/s
``magnetometer``           ``sensor_msgs/msg/MagneticField`` ``magnetic_field`` (tesla) x 1e6
                           -> uT
=========================  ====================================================================

The frame named by a message's ``frame_id`` is taken as it is: no ``tf`` transform is applied
(an IMU mounted rotated in ``base_link`` needs ``frame=`` at the estimate).  Alignment: the
rules of :mod:`dualarc.readers_base` (velocity fixes as events, the magnetometer held).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from .attitude import quat_rotate
from .frames import quaternion_from_frames, vectors_to_body
from .readers_base import (
    build_log,
    hold_last,
    increasing_order,
    missing_extra,
    place_events,
    source_metadata,
    unit_quaternions,
)
from .sensors.log import UNITS, SensorLog, add_warning

__all__ = ["IMU_TYPE", "ROS_REFERENCE", "read_rosbag"]

IMU_TYPE = "sensor_msgs/msg/Imu"
TWIST_TYPE = "geometry_msgs/msg/TwistStamped"
ODOMETRY_TYPE = "nav_msgs/msg/Odometry"
MAG_TYPE = "sensor_msgs/msg/MagneticField"
ROS_REFERENCE = "ROS Imu orientation (the driver's own estimate, not ground truth)"
#: Oldest magnetometer sample (s) still held.
MAG_MAX_AGE_S = 0.5
ALIGNMENT = ("time grid = the Imu messages' header stamps; the orientation from the same "
             f"messages; the magnetometer held (the latest sample at or before, up to "
             f"{MAG_MAX_AGE_S:g} s); velocities at the first Imu sample at or after their "
             "stamp, NaN between")


def _open(path: Path):
    """A ``rosbags`` reader of the bag at ``path`` (a folder, or its .db3/.mcap file) and the
    typestore to decode it."""
    try:
        from rosbags.rosbag2 import Reader
        from rosbags.typesys import Stores, get_typestore
    except ImportError as exc:
        raise missing_extra("rosbags", "ROS 2 bags", "ros") from exc
    if not path.exists():
        raise FileNotFoundError(f"ROS 2 bag not found: {path}")
    try:
        reader = Reader(path)
        reader.open()
    except Exception as exc:  # rosbags raises its own errors, and sqlite3's or yaml's
        raise ValueError(
            f"{path}: cannot be read as a ROS 2 bag ({type(exc).__name__}: {exc}); a bag is a "
            "folder holding metadata.yaml and its .db3 or .mcap file(s)") from None
    return reader, get_typestore(Stores.LATEST)


def _topic(reader, types: tuple[str, ...], name: str | None, what: str, path: Path,
           required: bool) -> Any:
    """The connection of topic ``name`` (checked to carry one of ``types``), else the first
    topic (alphabetically) of the first of ``types`` the bag has; None when absent and not
    ``required``."""
    conns = sorted(reader.connections, key=lambda c: c.topic)
    listing = sorted({f"{c.topic} ({c.msgtype})" for c in conns})
    if name is not None:
        hit = [c for c in conns if c.topic == name]
        if not hit:
            raise ValueError(f"{path}: argument '{what}': no topic {name!r} in the bag "
                             f"(topics: {listing})")
        if hit[0].msgtype not in types:
            raise ValueError(f"{path}: argument '{what}': topic {name!r} carries "
                             f"{hit[0].msgtype}, not {' or '.join(types)}")
        return hit[0]
    for kind in types:
        hit = [c for c in conns if c.msgtype == kind]
        if hit:
            return hit[0]
    if required:
        raise ValueError(f"{path}: no {' or '.join(types)} topic in the bag, so no gyro and "
                         f"accelerometer samples (topics: {listing})")
    return None


def _stamp_ns(msg: Any, received: int) -> int:
    """The header stamp in ns, the bag's receive time where the stamp is 0."""
    s = msg.header.stamp
    ns = int(s.sec) * 1_000_000_000 + int(s.nanosec)
    return ns if ns else int(received)


def _decode(reader, typestore, conn, fields) -> tuple[np.ndarray, np.ndarray]:
    """Stamps (ns) and ``fields(msg)`` rows of every message of ``conn``."""
    stamps, rows = [], []
    for c, received, raw in reader.messages(connections=[conn]):
        msg = typestore.deserialize_cdr(raw, c.msgtype)
        stamps.append(_stamp_ns(msg, received))
        rows.append(fields(msg))
    return np.array(stamps, dtype=np.int64), np.array(rows, dtype=float).reshape(len(rows), -1)


def _xyz(v: Any) -> list[float]:
    return [float(v.x), float(v.y), float(v.z)]


def _imu_row(m: Any) -> list[float]:
    o = m.orientation
    return [*_xyz(m.angular_velocity), *_xyz(m.linear_acceleration), float(o.x), float(o.y),
            float(o.z), float(o.w), float(m.orientation_covariance[0])]


def _odometry_row(m: Any) -> list[float]:
    """The twist's linear velocity (child frame) turned into the world frame by the pose's
    orientation; NaN where that orientation is not set (zero)."""
    o = m.pose.pose.orientation
    q = np.array([o.w, o.x, o.y, o.z], dtype=float)
    n = float(np.linalg.norm(q))
    if not n > 0.5:
        return [math.nan] * 3
    return list(quat_rotate(q / n, np.array(_xyz(m.twist.twist.linear))))


def _enu_to_ned(v: np.ndarray) -> np.ndarray:
    return np.stack([v[:, 1], v[:, 0], -v[:, 2]], axis=-1)


def _reference(path: Path, rows: np.ndarray, meta: dict[str, Any]) -> np.ndarray | None:
    """Body FRD -> NED quaternions of the Imu orientations (NaN where absent: covariance[0]
    = -1 or a zero quaternion); None when none is given."""
    q_xyzw = rows[:, 6:10]
    given = (rows[:, 10] != -1.0) & (np.linalg.norm(q_xyzw, axis=-1) > 0.0)
    given &= np.all(np.isfinite(q_xyzw), axis=-1)
    if not np.any(given):
        return None
    q = np.full((rows.shape[0], 4), np.nan)
    q[given] = quaternion_from_frames(q_xyzw[given], "FLU", "ENU", "xyzw")
    q = unit_quaternions(path, q, "Imu orientation", meta)
    return np.where(q[:, :1] < 0.0, -q, q)


def _velocity(reader, typestore, conn, t0: int, time: np.ndarray):
    if conn is None:
        return None, "none in the bag"
    if conn.msgtype == TWIST_TYPE:
        stamps, v = _decode(reader, typestore, conn, lambda m: _xyz(m.twist.linear))
        how = "twist.linear, world ENU -> NED (y, x, -z)"
    else:
        stamps, v = _decode(reader, typestore, conn, _odometry_row)
        how = ("twist.twist.linear (child_frame_id) turned into the world by "
               "pose.pose.orientation, ENU -> NED (y, x, -z)")
    keep, _ = increasing_order(stamps)
    t = (stamps[keep] - t0).astype(float) * 1e-9
    vel, lost = place_events(t, _enu_to_ned(v[keep]), time)
    text = (f"{conn.topic} ({conn.msgtype}, {t.size} messages): {how}, each at the first Imu "
            "sample at or after its stamp")
    return vel, text + (f" ({lost} not placed)" if lost else "")


def _magnetometer(reader, typestore, conn, t0: int, time: np.ndarray):
    if conn is None:
        return None, "none in the bag"
    stamps, m = _decode(reader, typestore, conn, lambda msg: _xyz(msg.magnetic_field))
    keep, _ = increasing_order(stamps)
    t = (stamps[keep] - t0).astype(float) * 1e-9
    mag = hold_last(t, vectors_to_body(m[keep] * 1e6, "FLU"), time, MAG_MAX_AGE_S)
    text = (f"{conn.topic} ({conn.msgtype}, {t.size} messages): magnetic_field tesla x 1e6 = "
            f"uT, FLU -> FRD (x, -y, -z), held up to {MAG_MAX_AGE_S:g} s")
    if not np.any(np.isfinite(mag)):
        return None, text + ": no sample within the Imu record, not used"
    return mag, text


def _imu(reader, typestore, conn, path: Path, meta: dict[str, Any]):
    stamps, rows = _decode(reader, typestore, conn, _imu_row)
    if stamps.size == 0:
        raise ValueError(f"{path}: topic {conn.topic!r} ({IMU_TYPE}) holds no messages")
    keep, dropped = increasing_order(stamps)
    if dropped:
        add_warning(meta, (f"{dropped} Imu message(s) with a repeated or earlier stamp dropped "
                           "to keep time strictly increasing (metadata['dropped_samples'])"),
                    stacklevel=4)
    return stamps[keep], rows[keep], dropped


def _bag_description(path: Path, has_reference: bool, rate: float) -> dict[str, Any]:
    """The metadata describing a bag's log: its source, rate, units and frames."""
    return {
        **source_metadata(f"ROS 2 bag {path.name}", path,
                          ROS_REFERENCE if has_reference else None, rate),
        "units": dict(UNITS, magnetometer="uT (MagneticField tesla x 1e6), body FRD"),
        "frames": ("converted by the reader from ROS REP-103/105: body FLU -> FRD (x, -y, -z) "
                   "for gyro, accelerometer and magnetometer; world ENU -> NED (y, x, -z) for "
                   "velocity; orientation q_NED<-FRD = q_NED<-ENU (x) q_ENU<-FLU (x) "
                   "q_FLU<-FRD, scalar first (frames.quaternion_from_frames('FLU', 'ENU', "
                   "'xyzw')); message frame_ids taken as they are (no tf)"),
    }


def read_rosbag(path: str | Path, *, topic: str | None = None,
                velocity_topic: str | None = None,
                magnetometer_topic: str | None = None) -> SensorLog:
    """Read a ROS 2 bag as a single-run :class:`SensorLog` (fields, units and the FLU/ENU ->
    FRD/NED conversion: the module docstring; ``metadata['frames']`` says what was done).

    ``topic``: the ``sensor_msgs/msg/Imu`` topic to read; default the first (alphabetically)
    of the bag's Imu topics (``metadata['topics']`` lists what was used, ``imu_topics`` all
    of them).  ``velocity_topic``: a ``TwistStamped`` or ``Odometry`` topic (default the first
    TwistStamped, else the first Odometry); ``magnetometer_topic``: a ``MagneticField`` topic
    (default the first).  A topic named but absent, or of another type, is an error naming
    the argument.  Time from 0 at the first Imu stamp (``metadata['start_time_ns']``);
    repeated or earlier stamps are dropped.
    """
    path = Path(path)
    reader, typestore = _open(path)
    meta: dict[str, Any] = {}
    try:
        imu_conn = _topic(reader, (IMU_TYPE,), topic, "topic", path, required=True)
        vel_conn = _topic(reader, (TWIST_TYPE, ODOMETRY_TYPE), velocity_topic,
                          "velocity_topic", path, required=False)
        mag_conn = _topic(reader, (MAG_TYPE,), magnetometer_topic, "magnetometer_topic", path,
                          required=False)
        stamps, rows, dropped = _imu(reader, typestore, imu_conn, path, meta)
        t0 = int(stamps[0])
        time = (stamps - t0).astype(float) * 1e-9
        vel, vel_text = _velocity(reader, typestore, vel_conn, t0, time)
        mag, mag_text = _magnetometer(reader, typestore, mag_conn, t0, time)
        imu_topics = sorted(c.topic for c in reader.connections if c.msgtype == IMU_TYPE)
        distro = getattr(reader, "ros_distro", None)
    finally:
        reader.close()
    gyro = vectors_to_body(rows[:, 0:3], "FLU")
    accel = vectors_to_body(rows[:, 3:6], "FLU")
    q_ref = _reference(path, rows, meta)
    rate = 1.0 / float(np.median(np.diff(time))) if time.size > 1 else 0.0
    meta.update({
        **_bag_description(path, q_ref is not None, rate),
        "topics": {"imu": f"{imu_conn.topic} ({IMU_TYPE}, {time.size} messages)",
                   "velocity": vel_text, "magnetometer": mag_text},
        "imu_topics": imu_topics,
        "time_alignment": ALIGNMENT,
        "start_time_ns": t0,
        "dropped_samples": dropped,
        "ros_distro": distro,
    })
    if not (np.all(np.isfinite(gyro)) and np.all(np.isfinite(accel))):
        meta["allow_missing"] = True
    return build_log(path, time=time, gyro=gyro[None], accel=accel[None],
                     gnss_velocity=None if vel is None else vel[None],
                     magnetometer=None if mag is None else mag[None],
                     reference_quaternion=None if q_ref is None else q_ref[None],
                     metadata=meta)
