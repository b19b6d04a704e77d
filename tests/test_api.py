"""The top-level API (issue 22): ``dualarc.estimate`` on arrays, a SensorLog and a DataFrame,
in other sensor axes and output frames; ``dualarc.read_log``; the lazy re-export."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import dualarc as da
from dualarc import frames as F
from dualarc.estimators.filter import estimate as filter_estimate
from dualarc.estimators.smoother import smooth
from dualarc.sensors.log import CSV_COLUMNS, SensorLog

G = 9.80665
RATE = 100.0


def _static_frd(n: int = 600, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A static, tilted sensor (roll 20, pitch -5 deg), body FRD: gyro, accel, mag."""
    r_bn = Rotation.from_euler("ZYX", [30, -5, 20], degrees=True)
    R = r_bn.as_matrix()
    rng = np.random.default_rng(seed)
    acc = np.tile(R.T @ [0.0, 0.0, -G], (n, 1)) + rng.normal(0, 0.02, (n, 3))
    mag = np.tile(R.T @ [20.0, 0.0, 40.0], (n, 1)) + rng.normal(0, 0.1, (n, 3))
    gyr = rng.normal(0, 0.002, (n, 3))
    return gyr, acc, mag


def test_import_dualarc_stays_light():
    code = ("import sys, dualarc; heavy = [m for m in ('dualarc.api', 'dualarc.estimators', "
            "'dualarc.readers', 'numpy', 'pandas') if m in sys.modules]; print(heavy); "
            "dualarc.estimate; print('dualarc.api' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split("\n")
    assert out[0] == "[]", out
    assert out[1] == "True"
    assert {"estimate", "read_log", "Estimate"} <= set(dir(da))
    with pytest.raises(AttributeError, match="no attribute 'estimat'"):
        da.estimat  # noqa: B018


def test_the_dataframe_columns_are_the_csv_columns():
    from dualarc.api import DATAFRAME_COLUMNS

    assert {c for cols in DATAFRAME_COLUMNS.values() for c in cols} == set(CSV_COLUMNS)


def test_default_frame_gives_the_smoothers_numbers_unchanged():
    """By default ``da.estimate`` smooths (a recorded log is offline data): the smoother's
    numbers unchanged; ``smoother=False`` gives the causal filter's."""
    gyr, acc, mag = _static_frd()
    est = da.estimate(gyr, acc, rate_hz=RATE, mag=mag)
    log = SensorLog.from_arrays(gyr, acc, rate_hz=RATE, magnetometer=mag)
    ref = smooth(log)
    causal = da.estimate(gyr, acc, rate_hz=RATE, mag=mag, smoother=False)
    np.testing.assert_array_equal(causal.quaternion, filter_estimate(log).quaternion)
    assert est.label.startswith("smoothed") and not causal.label.startswith("smoothed")
    with pytest.raises(TypeError, match="smoother"):
        da.estimate(gyr, acc, rate_hz=RATE, smoother="yes")
    assert isinstance(est, da.Estimate)
    np.testing.assert_array_equal(est.quaternion, ref.quaternion)
    np.testing.assert_array_equal(est.euler, ref.euler)
    np.testing.assert_array_equal(est.bias, ref.bias)
    assert est.metadata["frame"] == "FRD" and est.metadata["output_frame"] == "NED"
    assert est.metadata["quaternion_order"] == "wxyz"
    df = est.to_dataframe()
    assert list(df.columns[:5]) == ["time_s", "q0", "qx", "qy", "qz"]
    np.testing.assert_array_equal(df["q0"], ref.quaternion[0, :, 0])


def test_flu_data_give_the_same_attitude_as_frd_data():
    gyr, acc, mag = _static_frd()
    flu = [F.vectors_from_body(v, "FLU") for v in (gyr, acc, mag)]
    ref = da.estimate(gyr, acc, rate_hz=RATE, mag=mag)
    est = da.estimate(flu[0], flu[1], rate_hz=RATE, mag=flu[2], frame="FLU",
                      output_frame="ENU", quaternion_order="xyzw")
    # the same filter run on the same body data: body quaternion, bias and Euler agree
    np.testing.assert_allclose(est.body_quaternion, ref.quaternion, atol=1e-12)
    np.testing.assert_allclose(est.euler, ref.euler, atol=1e-12)
    # its quaternion rotates FLU vectors into ENU, scalar last
    expect = F.quaternion_to_frames(ref.quaternion, "FLU", "ENU", "xyzw")
    np.testing.assert_allclose(est.quaternion, expect, atol=1e-12)
    r = Rotation.from_quat(est.quaternion[0, -1])
    np.testing.assert_allclose(r.apply(flu[1][:50].mean(0)), [0, 0, G], atol=0.05)
    assert est.metadata["quaternion"] == "rotates FLU sensor vectors into ENU, scalar last " \
        "(x, y, z, w)"
    assert list(est.to_dataframe().columns[1:5]) == ["qx", "qy", "qz", "qw"]
    np.testing.assert_allclose(est.quaternion_in("NED", "wxyz", frame="FRD"), ref.quaternion,
                               atol=1e-12)
    np.testing.assert_allclose(est.attitude_error(est.quaternion), 0.0, atol=1e-12)
    assert not est.metadata["health"].get("warnings")


def test_z_up_data_given_as_frd_get_a_health_warning():
    gyr, acc, _ = _static_frd()
    est = da.estimate(*(F.vectors_from_body(v, "FLU") for v in (gyr, acc)), rate_hz=RATE)
    assert any("FLU" in w for w in est.metadata["health"].get("warnings", [])), \
        est.metadata["health"]


def test_a_sensorlog_and_a_dataframe_in_flu():
    pd = pytest.importorskip("pandas")
    gyr, acc, mag = _static_frd(seed=3)
    flu = [F.vectors_from_body(v, "FLU") for v in (gyr, acc, mag)]
    ref = da.estimate(gyr, acc, rate_hz=RATE, mag=mag)
    log = SensorLog.from_arrays(flu[0], flu[1], rate_hz=RATE, magnetometer=flu[2])
    via_log = da.estimate(log, frame="FLU")
    np.testing.assert_allclose(via_log.body_quaternion, ref.quaternion, atol=1e-12)
    # the log's own metadata['frame'] is honoured when frame= is not given
    tagged = SensorLog.from_arrays(flu[0], flu[1], rate_hz=RATE, magnetometer=flu[2],
                                   metadata={"frame": "FLU"})
    np.testing.assert_allclose(da.estimate(tagged).body_quaternion, ref.quaternion,
                               atol=1e-12)
    cols = {"time_s": np.arange(len(gyr)) / RATE}
    for name, v in (("gyro_{}_rad_s", flu[0]), ("accel_{}_m_s2", flu[1]),
                    ("mag_{}", flu[2])):
        for i, c in enumerate("xyz"):
            cols[name.format(c)] = v[:, i]
    df = pd.DataFrame(cols)
    via_df = da.estimate(df, frame="FLU", output_frame="ENU")
    np.testing.assert_allclose(via_df.body_quaternion, ref.quaternion, atol=1e-12)
    assert via_df.metadata["output_frame"] == "ENU"


def test_a_reference_quaternion_in_flu_is_turned_into_body_frd():
    gyr, acc, _ = _static_frd()
    q_bn = np.tile(Rotation.from_euler("ZYX", [30, -5, 20], degrees=True).as_quat()[
        [3, 0, 1, 2]], (len(gyr), 1))
    q_sn = F.quaternion_to_frames(q_bn, "FLU")  # FLU -> NED
    est = da.estimate(F.vectors_from_body(gyr, "FLU"), F.vectors_from_body(acc, "FLU"),
                      rate_hz=RATE, frame="FLU", reference_quaternion=q_sn)
    # the tilt (NED's down axis in sensor axes) of the estimate and of the reference agree
    down = [Rotation.from_quat(q[[1, 2, 3, 0]]).inv().apply([0.0, 0.0, 1.0])
            for q in (est.quaternion[0, -1], q_sn[-1])]
    assert np.degrees(np.arccos(min(1.0, down[0] @ down[1]))) < 0.2
    # the filter compared its estimate with the (converted) reference: no frame warning
    assert not est.metadata["health"].get("warnings"), est.metadata["health"]
    unconverted = da.estimate(F.vectors_from_body(gyr, "FLU"), F.vectors_from_body(acc, "FLU"),
                              rate_hz=RATE, frame="FLU", reference_quaternion=q_bn)
    # a body FRD reference given with frame="FLU" is read as FLU -> NED: 170 deg off, said
    assert any("reference" in w for w in unconverted.metadata["health"].get("warnings", []))


@pytest.mark.parametrize(("call", "error", "words"), [
    (lambda g, a: da.estimate(g, a, rate_hz=RATE, frame="ENU"), ValueError,
     ["'frame'", "navigation frame", "'FLU'"]),
    (lambda g, a: da.estimate(g, a, rate_hz=RATE, frame=np.diag([1.0, 1, -1])), ValueError,
     ["'frame'", "det +1"]),
    (lambda g, a: da.estimate(g, a, rate_hz=RATE, output_frame="NWU"), ValueError,
     ["'output_frame'", "'ENU'", "'NWU'"]),
    (lambda g, a: da.estimate(g, a, rate_hz=RATE, quaternion_order="qxyz"), ValueError,
     ["'quaternion_order'", "'xyzw'", "'qxyz'"]),
    (lambda g, a: da.estimate(g, rate_hz=RATE), TypeError, ["'acc'", "(N, 3)"]),
    (lambda g, a: da.estimate(SensorLog.from_arrays(g, a, rate_hz=RATE), a), TypeError,
     ["SensorLog", "['acc']"]),
    (lambda g, a: da.estimate(SensorLog.from_arrays(g, a, rate_hz=RATE), rate_hz=RATE),
     TypeError, ["['rate_hz']"]),
])
def test_errors_name_the_argument(call, error, words):
    gyr, acc, _ = _static_frd(n=50)
    with pytest.raises(error) as info:
        call(gyr, acc)
    for w in words:
        assert w in str(info.value), (w, str(info.value))


def test_dataframe_errors():
    pd = pytest.importorskip("pandas")
    gyr, acc, _ = _static_frd(n=50)
    base = {f"gyro_{c}_rad_s": gyr[:, i] for i, c in enumerate("xyz")}
    base |= {f"accel_{c}_m_s2": acc[:, i] for i, c in enumerate("xyz")}
    with pytest.raises(ValueError, match=r"columns .* does not define.*\['gyro_w'\]"):
        da.estimate(pd.DataFrame({**base, "gyro_w": gyr[:, 0]}), rate_hz=RATE)
    with pytest.raises(ValueError, match=r"all-or-nothing.*missing \['mag_z'\]"):
        da.estimate(pd.DataFrame({**base, "mag_x": gyr[:, 0], "mag_y": gyr[:, 0]}),
                    rate_hz=RATE)
    with pytest.raises(ValueError, match=r"'time_s' column or 'rate_hz'"):
        da.estimate(pd.DataFrame({**base, "time_s": np.arange(50) / RATE}), rate_hz=RATE)
    with pytest.raises(ValueError, match=r"columns \['accel_x_m_s2'"):
        da.estimate(pd.DataFrame({k: v for k, v in base.items() if "accel" not in k}),
                    rate_hz=RATE)


def test_read_log_reads_every_format(tmp_path):
    gyr, acc, _ = _static_frd(n=200)
    log = SensorLog.from_arrays(gyr, acc, rate_hz=RATE)
    csv = log.to_csv(tmp_path / "run.csv")
    npz = log.save(tmp_path / "run.npz")
    for path in (csv, npz):
        back = da.read_log(path)
        np.testing.assert_allclose(back.gyro, log.gyro)
    with pytest.raises(ValueError, match="unknown sensor log format"):
        da.read_log(tmp_path / "run.txt")


# ------------------------------------------------------------------------- the command line


def _cli_estimate(tmp_path, csv, out: str, *extra: str) -> tuple[np.ndarray, dict]:
    import json

    from dualarc.cli import main

    folder = tmp_path / out
    assert main(["estimate", str(csv), "--out", str(folder), "--no-plot", "-q",
                 *extra]) == 0
    with np.load(folder / f"{csv.stem}-estimate.npz") as data:
        q = data["quaternion"]
    return q, json.loads((folder / f"{csv.stem}-metrics.json").read_text())


def test_cli_frame_output_frame_and_order(tmp_path):
    gyr, acc, mag = _static_frd(n=400)
    frd = SensorLog.from_arrays(gyr, acc, rate_hz=RATE, magnetometer=mag).to_csv(
        tmp_path / "frd.csv")
    flu = SensorLog.from_arrays(*(F.vectors_from_body(v, "FLU") for v in (gyr, acc)),
                                rate_hz=RATE, magnetometer=F.vectors_from_body(mag, "FLU")
                                ).to_csv(tmp_path / "flu.csv")
    q_frd, m_frd = _cli_estimate(tmp_path, frd, "a")
    # the default output is the filter's, unchanged
    ref = smooth(SensorLog.from_csv(frd))
    np.testing.assert_array_equal(q_frd, ref.quaternion)
    assert (m_frd["frame"], m_frd["output_frame"], m_frd["quaternion_order"]) == \
        ("FRD", "NED", "wxyz")
    q, m = _cli_estimate(tmp_path, flu, "b", "--frame", "FLU", "--output-frame", "ENU",
                         "--quaternion-order", "xyzw")
    np.testing.assert_allclose(q, F.quaternion_to_frames(ref.quaternion, "FLU", "ENU", "xyzw"),
                               atol=1e-9)
    assert m["quaternion"] == "rotates FLU sensor vectors into ENU, scalar last (x, y, z, w)"
    assert not m["health"].get("warnings")
    # the same FLU log without --frame: upside down, and the health record says so
    _, m_bad = _cli_estimate(tmp_path, flu, "c")
    assert any("FLU" in w for w in m_bad["health"].get("warnings", []))


def test_cli_honours_the_sidecar_frame(tmp_path, capsys):
    import json

    from dualarc.cli import main

    gyr, acc, _ = _static_frd(n=400)
    log = SensorLog.from_arrays(*(F.vectors_from_body(v, "FLU") for v in (gyr, acc)),
                                rate_hz=RATE, metadata={"frame": "FLU"})
    csv = log.to_csv(tmp_path / "tagged.csv")
    side = json.loads((tmp_path / "tagged.csv.metadata.json").read_text())
    assert side["frame"] == "FLU"
    ref = smooth(SensorLog.from_arrays(gyr, acc, rate_hz=RATE))
    q, m = _cli_estimate(tmp_path, csv, "a")
    np.testing.assert_allclose(q, F.quaternion_to_frames(ref.quaternion, "FLU"), atol=1e-9)
    assert m["frame"] == "FLU" and not m["health"].get("warnings")
    # --frame overrides it
    _, m2 = _cli_estimate(tmp_path, csv, "b", "--frame", "FRD")
    assert m2["frame"] == "FRD" and any("FLU" in w for w in m2["health"]["warnings"])
    # a bad frame: a usage error (exit 2) for the option, a failed run (exit 1) for the file
    assert main(["estimate", str(csv), "--out", str(tmp_path / "c"), "-q",
                 "--frame", "ENU"]) == 2
    assert "--frame" in capsys.readouterr().err
    side["frame"] = "up"
    (tmp_path / "tagged.csv.metadata.json").write_text(json.dumps(side))
    assert main(["estimate", str(csv), "--out", str(tmp_path / "d"), "-q"]) == 1
    err = capsys.readouterr().err
    assert "metadata 'frame'" in err and "'up'" in err, err


def test_cli_chunked_estimate_writes_the_asked_frame(tmp_path, monkeypatch):
    import dualarc.commands.estimate as cmd
    from dualarc.cli import main

    gyr, acc, _ = _static_frd(n=400)
    flu = SensorLog.from_arrays(*(F.vectors_from_body(v, "FLU") for v in (gyr, acc)),
                                rate_hz=RATE).to_csv(tmp_path / "flu.csv")
    ref = filter_estimate(SensorLog.from_arrays(gyr, acc, rate_hz=RATE))
    monkeypatch.setattr(cmd, "LONG_LOG_SAMPLES", 100)
    out = tmp_path / "long"
    assert main(["estimate", str(flu), "--out", str(out), "-q", "--frame", "FLU",
                 "--output-frame", "ENU", "--quaternion-order", "xyzw"]) == 0
    q = np.load(out / "flu-estimate" / "quaternion.npy")
    np.testing.assert_allclose(q, F.quaternion_to_frames(ref.quaternion, "FLU", "ENU", "xyzw"),
                               atol=1e-6)


def test_the_readme_example_runs():
    """README's five-line example, on the BROAD trial when the shared data are present."""
    import os
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    text = (root / "README.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    first = next(b for b in blocks if "da.read_log" in b)
    assert text.index(first) < text.index("## Set-up")  # early in the README
    assert any('da.estimate(gyr, acc, rate_hz=100, frame="FLU")' in b for b in blocks)
    shared = Path(os.environ.get("DUALARC_SHARED_DATA", root.parent / "shared" / "data"))
    trial = shared / "broad" / "02_undisturbed_slow_rotation_B.hdf5"
    if not trial.exists():
        pytest.skip(f"BROAD trial not found at {trial} (set DUALARC_SHARED_DATA)")
    pytest.importorskip("h5py")
    pytest.importorskip("pandas")
    code = first.replace("../shared/data", str(shared))
    scope: dict = {}
    exec(compile(code, "README.md", "exec"), scope)
    assert scope["est"].metadata["health"]["verdict"] == "ok"
    gyr, acc, _ = _static_frd()
    scope.update(gyr=F.vectors_from_body(gyr, "FLU"), acc=F.vectors_from_body(acc, "FLU"))
    arrays = next(b for b in blocks if 'frame="FLU"' in b)
    exec(compile(arrays, "README.md", "exec"), scope)
    assert scope["est"].metadata["quaternion_order"] == "xyzw"
