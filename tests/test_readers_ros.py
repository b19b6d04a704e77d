"""The ROS 2 bag reader (``read_rosbag``, ``read_log`` on a bag's folder, ``.db3``, ``.mcap``)
on bags written in the test by rosbags' own Writer (sqlite3, its default, and MCAP).

The motion is the project's simulated 60 deg turn.  The bag holds it as a ROS driver
publishes it (REP-103/105/145): ``sensor_msgs/msg/Imu`` in the IMU's FLU axes with the
orientation ``q_ENU<-FLU`` (scalar last), the velocity as ``TwistStamped`` in ENU, the field as
``MagneticField`` in tesla, FLU.  Every conversion is computed here independently, with
scipy's rotation matrices, and the reader must give back the simulation's FRD/NED values.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from dualarc.attitude import quat_to_dcm
from dualarc.readers import SUPPORTED_FORMATS, inclination_error, log_format, read_log
from dualarc.readers_ros import read_rosbag

pytest.importorskip("rosbags", reason="rosbags is not installed (pip install rosbags, or the "
                                      "'ros' extra)")

M = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])  # v_ned = M v_enu
C = np.diag([1.0, -1.0, -1.0])                                      # v_frd = C v_flu
B_NED_UT = np.array([20.0, 1.5, 44.0])                              # the field, uT
T0_NS = 1_700_000_000 * 10**9 + 123_456_789


def _sim(duration: float = 40.0):
    from dualarc.plant.scenarios import get_scenario, run_scenario
    from dualarc.sensors.simulate import measure

    rng = np.random.default_rng(11)
    sc = get_scenario("turn60").with_options(duration=duration)
    return measure(run_scenario(sc, rng=rng), "thesis", rng, array=None)


class Bag:
    """A ROS 2 bag being written with rosbags' Writer."""

    def __init__(self, path: Path, mcap: bool = False) -> None:
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.typesys import Stores, get_typestore

        self.ts = get_typestore(Stores.ROS2_HUMBLE)
        plugin = StoragePlugin.MCAP if mcap else StoragePlugin.SQLITE3
        try:
            self.writer = Writer(path, version=9, storage_plugin=plugin)
        except TypeError:  # rosbags before 0.11 takes no version
            self.writer = Writer(path, storage_plugin=plugin)
        self.writer.open()
        self.conns: dict[str, object] = {}

    def T(self, name: str):
        return self.ts.types[name]

    def header(self, ns: int, frame: str = "imu_link"):
        stamp = self.T("builtin_interfaces/msg/Time")(sec=ns // 10**9, nanosec=ns % 10**9)
        return self.T("std_msgs/msg/Header")(stamp=stamp, frame_id=frame)

    def vec(self, v) -> object:
        return self.T("geometry_msgs/msg/Vector3")(x=float(v[0]), y=float(v[1]), z=float(v[2]))

    def write(self, topic: str, msgtype: str, ns: int, msg) -> None:
        if topic not in self.conns:
            self.conns[topic] = self.writer.add_connection(topic, msgtype, typestore=self.ts)
        self.writer.write(self.conns[topic], ns, self.ts.serialize_cdr(msg, msgtype))

    def imu(self, topic: str, ns: int, gyr_flu, acc_flu, q_xyzw, cov0: float = 0.0,
            stamp: int | None = None) -> None:
        Q = self.T("geometry_msgs/msg/Quaternion")
        cov = np.zeros(9)
        cov[0] = cov0
        msg = self.T("sensor_msgs/msg/Imu")(
            header=self.header(ns if stamp is None else stamp),
            orientation=Q(x=float(q_xyzw[0]), y=float(q_xyzw[1]), z=float(q_xyzw[2]),
                          w=float(q_xyzw[3])),
            orientation_covariance=cov, angular_velocity=self.vec(gyr_flu),
            angular_velocity_covariance=np.zeros(9), linear_acceleration=self.vec(acc_flu),
            linear_acceleration_covariance=np.zeros(9))
        self.write(topic, "sensor_msgs/msg/Imu", ns, msg)

    def close(self) -> None:
        self.writer.close()


def _expected(sim):
    """What a ROS driver publishes for the simulation (FLU, ENU, tesla, q scalar last),
    from rotation matrices."""
    q_bn = sim.truth["quaternion"][0]
    R_bn = Rotation.from_quat(q_bn[:, [1, 2, 3, 0]]).as_matrix()       # FRD -> NED
    R_enu_flu = np.einsum("ij,njk,kl->nil", M.T, R_bn, C)             # FLU -> ENU
    q_ros = Rotation.from_matrix(R_enu_flu).as_quat()                 # x, y, z, w
    mag_flu_t = np.einsum("ij,nkj,k->ni", C, R_bn, B_NED_UT) * 1e-6   # C R^T B, tesla
    return {"R_bn": R_bn, "q_ros": q_ros, "mag_flu_t": mag_flu_t,
            "gyr_flu": sim.gyro[0] @ C.T, "acc_flu": sim.accel[0] @ C.T,
            "v_enu": sim.gnss_velocity[0] @ M}  # rows: M^T v (M symmetric)


def _write(path: Path, sim, *, mcap: bool = False, n: int | None = None, cov0: float = 0.0,
           velocity: str = "twist", mag: bool = True, second_imu: bool = False) -> dict:
    exp = _expected(sim)
    bag = Bag(path, mcap=mcap)
    ns = T0_NS + np.rint((sim.time - sim.time[0]) * 1e9).astype(np.int64)
    for k in range(sim.n_samples if n is None else n):
        t = int(ns[k])
        bag.imu("/imu/data", t, exp["gyr_flu"][k], exp["acc_flu"][k], exp["q_ros"][k], cov0)
        if second_imu:
            bag.imu("/imu/raw", t, exp["gyr_flu"][k] + 1.0, exp["acc_flu"][k],
                    exp["q_ros"][k], -1.0)
        if np.isfinite(exp["v_enu"][k, 0]):
            if velocity == "twist":
                tw = bag.T("geometry_msgs/msg/Twist")(linear=bag.vec(exp["v_enu"][k]),
                                                      angular=bag.vec([0, 0, 0]))
                bag.write("/gps/vel", "geometry_msgs/msg/TwistStamped", t + 1000,
                          bag.T("geometry_msgs/msg/TwistStamped")(header=bag.header(t, "map"),
                                                                  twist=tw))
            else:
                _odometry(bag, t, exp, sim, k)
        if mag and k % 4 == 0:
            bag.write("/imu/mag", "sensor_msgs/msg/MagneticField", t,
                      bag.T("sensor_msgs/msg/MagneticField")(
                          header=bag.header(t), magnetic_field=bag.vec(exp["mag_flu_t"][k]),
                          magnetic_field_covariance=np.zeros(9)))
    bag.close()
    return {"ns": ns, **exp}


def _odometry(bag: Bag, t: int, exp: dict, sim, k: int) -> None:
    """nav_msgs/Odometry: the pose's orientation q_ENU<-FLU, the twist in the body (child)
    frame FLU: v_flu = C R_bn^T v_ned."""
    v_flu = C @ exp["R_bn"][k].T @ sim.gnss_velocity[0, k]
    q = exp["q_ros"][k]
    T = bag.T
    pose = T("geometry_msgs/msg/Pose")(
        position=T("geometry_msgs/msg/Point")(x=0.0, y=0.0, z=0.0),
        orientation=T("geometry_msgs/msg/Quaternion")(x=q[0], y=q[1], z=q[2], w=q[3]))
    twist = T("geometry_msgs/msg/Twist")(linear=bag.vec(v_flu), angular=bag.vec([0, 0, 0]))
    msg = T("nav_msgs/msg/Odometry")(
        header=bag.header(t, "odom"), child_frame_id="base_link",
        pose=T("geometry_msgs/msg/PoseWithCovariance")(pose=pose, covariance=np.zeros(36)),
        twist=T("geometry_msgs/msg/TwistWithCovariance")(twist=twist, covariance=np.zeros(36)))
    bag.write("/odom", "nav_msgs/msg/Odometry", t, msg)


@pytest.fixture(scope="module")
def sim():
    return _sim()


@pytest.fixture(scope="module")
def bag(sim, tmp_path_factory):
    path = tmp_path_factory.mktemp("ros") / "turn"
    info = _write(path, sim)
    return path, info


def test_imu_converted_to_frd_ned(sim, bag):
    """Gyro and accelerometer FLU -> FRD exactly (sign changes of float64); time from the
    header stamps; the orientation turned into body FRD -> NED: the simulation's attitude,
    its rotation matrix that of scipy's (the round trip of the frames)."""
    path, info = bag
    log = read_rosbag(path)
    assert log.n_samples == sim.n_samples
    np.testing.assert_allclose(log.time, (info["ns"] - T0_NS) * 1e-9, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(log.gyro[0], sim.gyro[0])
    np.testing.assert_array_equal(log.accel[0], sim.accel[0])
    ref = log.reference_quaternion[0]
    np.testing.assert_allclose(quat_to_dcm(ref), info["R_bn"], atol=1e-12)
    q = sim.truth["quaternion"][0]
    d = np.minimum(np.abs(ref - q).max(-1), np.abs(ref + q).max(-1))
    assert d.max() < 1e-12
    meta = log.metadata
    assert "FLU -> FRD" in meta["frames"] and "ENU -> NED" in meta["frames"]
    assert meta["reference"].startswith("ROS Imu orientation")
    assert meta["topics"]["imu"].startswith("/imu/data")
    assert meta["start_time_ns"] == T0_NS


def test_velocity_and_magnetometer(sim, bag):
    """TwistStamped (ENU) -> NED at the fixes' own samples, NaN between; MagneticField tesla
    FLU -> uT FRD, held between its 25 Hz samples."""
    path, info = bag
    log = read_rosbag(path)
    v = sim.gnss_velocity[0]
    fixes = np.isfinite(v[:, 0])
    # the twist is stamped at the fix but received 1 us later: the header stamp counts
    np.testing.assert_array_equal(np.isfinite(log.gnss_velocity[0, :, 0]), fixes)
    np.testing.assert_allclose(log.gnss_velocity[0, fixes], v[fixes], rtol=0, atol=1e-12)
    k = np.arange(log.n_samples)
    want = np.einsum("nji,j->ni", info["R_bn"], B_NED_UT)[k // 4 * 4]
    np.testing.assert_allclose(log.magnetometer[0], want, rtol=1e-12, atol=1e-12)
    assert "TwistStamped" in log.metadata["topics"]["velocity"]


def test_odometry_velocity_turned_into_the_world(sim, tmp_path):
    path = tmp_path / "odom"
    _write(path, sim, n=400, velocity="odometry", mag=False)
    log = read_rosbag(path)
    v = sim.gnss_velocity[0, :400]
    fixes = np.isfinite(v[:, 0])
    np.testing.assert_allclose(log.gnss_velocity[0, fixes], v[fixes], rtol=0, atol=1e-9)
    assert "Odometry" in log.metadata["topics"]["velocity"]
    assert log.magnetometer is None and log.metadata["topics"]["magnetometer"] == "none in the bag"


def test_topic_choice(sim, tmp_path):
    """Two Imu topics: the first alphabetically by default ('/imu/data'), ``topic=`` the
    other; a topic absent or of another type is an error naming the argument."""
    path = tmp_path / "two"
    _write(path, sim, n=300, second_imu=True)
    log = read_rosbag(path)
    np.testing.assert_array_equal(log.gyro[0], sim.gyro[0, :300])
    assert log.metadata["imu_topics"] == ["/imu/data", "/imu/raw"]
    raw = read_log(path, topic="/imu/raw")
    np.testing.assert_array_equal(raw.gyro[0], (sim.gyro[0, :300] @ C.T + 1.0) @ C.T)
    assert raw.reference_quaternion is None  # orientation_covariance[0] = -1: none given
    with pytest.raises(ValueError, match=r"argument 'topic': no topic '/imu/nope'"):
        read_rosbag(path, topic="/imu/nope")
    with pytest.raises(ValueError, match=r"argument 'topic': topic '/imu/mag' carries "
                                         r"sensor_msgs/msg/MagneticField"):
        read_rosbag(path, topic="/imu/mag")
    with pytest.raises(TypeError, match=r"options \['frame'\] do not apply to ROS 2 bags"):
        read_log(path, frame="FLU")


def test_read_log_forms_and_one_table(sim, bag, tmp_path):
    """The folder, its .db3 file and an MCAP bag read the same; to_dataframe states the rule."""
    pytest.importorskip("pandas")
    path, _ = bag
    assert log_format(path) in SUPPORTED_FORMATS and ".db3" in SUPPORTED_FORMATS
    a = read_log(path)
    b = read_log(next(path.glob("*.db3")))
    np.testing.assert_array_equal(a.gyro, b.gyro)
    mc = tmp_path / "mc"
    _write(mc, sim, mcap=True, n=500)
    c = read_log(mc)
    np.testing.assert_array_equal(c.gyro[0], a.gyro[0, :500])
    np.testing.assert_array_equal(read_log(next(mc.glob("*.mcap"))).accel, c.accel)
    df = a.to_dataframe()
    assert len(df) == sim.n_samples
    for col in ("gyro_x_rad_s", "gnss_vn_m_s", "ref_q0", "mag_x"):
        assert col in df.columns
    assert "header stamps" in df.attrs["alignment"]


def test_the_estimator_runs_without_a_frame_warning(bag):
    """The converted log is upright to the estimator: no frame warning, and it follows the
    bag's orientation through the roll into the turn."""
    from dualarc.estimators.filter import estimate

    path, _ = bag
    log = read_rosbag(path)
    est = estimate(log)
    assert np.all(est.status == -1)
    warnings = est.metadata["health"].get("warnings", [])
    assert not any("upside down" in w or "disagrees" in w for w in warnings)
    inc = np.degrees(inclination_error(est, log.reference_quaternion)[0])
    print(f"ROS bag: inclination against the Imu orientation, RMSE "
          f"{np.sqrt(np.mean(inc**2)):.3f} deg, max {inc.max():.3f} deg")
    assert np.sqrt(np.mean(inc**2)) < 0.5


def test_zero_stamp_and_missing_orientation(sim, tmp_path):
    """A zero header stamp falls back on the bag's receive time; a zero quaternion (an
    orientation not filled in) is no reference for that sample."""
    path = tmp_path / "stamp"
    exp = _expected(sim)
    bag = Bag(path)
    for k in range(200):
        q = exp["q_ros"][k] if k % 2 else np.zeros(4)
        bag.imu("/imu", T0_NS + k * 10_000_000, exp["gyr_flu"][k], exp["acc_flu"][k], q,
                stamp=0)
    bag.close()
    log = read_rosbag(path)
    np.testing.assert_allclose(np.diff(log.time), 0.01, rtol=0, atol=1e-12)
    ref = log.reference_quaternion[0]
    assert np.all(np.isnan(ref[0::2])) and np.all(np.isfinite(ref[1::2]))


# ------------------------------------------------------------------------------ bad input
def test_bad_bags_are_refused_naming_the_path(sim, tmp_path):
    empty = tmp_path / "notabag"
    empty.mkdir()
    with pytest.raises(ValueError, match=r"notabag; a ROS 2 bag's folder holds metadata.yaml"):
        read_log(empty)
    junk = tmp_path / "junk.db3"
    junk.write_bytes(b"not sqlite" * 100)
    with pytest.raises(ValueError, match=r"junk\.db3: cannot be read as a ROS 2 bag"):
        read_log(junk)
    noimu = tmp_path / "noimu"
    bag = Bag(noimu)
    bag.write("/imu/mag", "sensor_msgs/msg/MagneticField", T0_NS,
              bag.T("sensor_msgs/msg/MagneticField")(header=bag.header(T0_NS),
                                                     magnetic_field=bag.vec([1e-5, 0, 4e-5]),
                                                     magnetic_field_covariance=np.zeros(9)))
    bag.close()
    with pytest.raises(ValueError, match=r"noimu: no sensor_msgs/msg/Imu topic in the bag.*"
                                         r"/imu/mag"):
        read_rosbag(noimu)


def test_missing_rosbags_names_the_extra(bag, monkeypatch):
    path, _ = bag
    monkeypatch.setitem(sys.modules, "rosbags", None)
    monkeypatch.setitem(sys.modules, "rosbags.rosbag2", None)
    with pytest.raises(ImportError, match=r"rosbags.*dualarc\[ros\]"):
        read_rosbag(path)


# ------------------------------------------------------------------------------ stamps
def _stamped_bag(path: Path, stamps: np.ndarray) -> np.ndarray:
    """A bag of still Imu messages received 10 ms apart, their header stamps ``stamps``
    (ns), each message's gyro x (FLU) its row number x 1e-4 rad/s; returns those rates."""
    bag = Bag(path)
    gx = 1e-4 * np.arange(stamps.size)
    for k in range(stamps.size):
        bag.imu("/imu", T0_NS + k * 10_000_000, [gx[k], 0.0, 0.0], [0.0, 0.0, 9.8],
                [0.0, 0.0, 0.0, 1.0], stamp=int(stamps[k]))
    bag.close()
    return gx


def test_imu_messages_with_a_repeated_stamp_are_dropped_and_said(tmp_path):
    """Two Imu messages with the header stamp of the one before them: dropped (the first of
    the three kept), ``metadata['dropped_samples']`` 2 and one warning; the time then
    strictly increasing."""
    stamps = T0_NS + 10_000_000 * np.arange(200)
    stamps[[60, 61]] = stamps[59]
    gx = _stamped_bag(tmp_path / "repeated", stamps)
    with pytest.warns(UserWarning, match="dropped to keep time strictly increasing"):
        log = read_rosbag(tmp_path / "repeated")
    assert log.metadata["dropped_samples"] == 2
    said = [w for w in log.metadata["warnings"] if "dropped" in w]
    assert said == ["2 Imu message(s) with a repeated or earlier stamp dropped to keep time "
                    "strictly increasing (metadata['dropped_samples'])"]
    assert log.n_samples == 198 and np.all(np.diff(log.time) > 0)
    np.testing.assert_allclose(log.gyro[0, :, 0], np.delete(gx, [60, 61]), rtol=0, atol=1e-12)


def test_an_imu_message_with_an_earlier_stamp_is_dropped_and_said(tmp_path):
    """An Imu message stamped before the one received ahead of it (and repeating no stamp):
    dropped, counted and warned, as the failure-mode table says."""
    stamps = T0_NS + 10_000_000 * np.arange(200)
    stamps[150] = stamps[100] + 5_000_000
    _stamped_bag(tmp_path / "earlier", stamps)
    log = read_rosbag(tmp_path / "earlier")
    assert log.metadata["dropped_samples"] == 1 and log.n_samples == 199
    assert any("dropped" in w for w in log.metadata.get("warnings", []))
