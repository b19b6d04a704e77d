"""Rows missing from a BROAD file (its time is row / sampling_rate) are found where the optical
reference shows them: its step across the gap far beyond the gyro's (issue 21, item 4;
``dualarc.readers_rows``)."""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np
import pytest

from dualarc.estimators.filter import estimate, estimate_to_disk
from dualarc.readers import read_broad, read_broad_blocks
from dualarc.sensors.log import SensorLogWarning
from dualarc.units import G0

h5py = pytest.importorskip("h5py")
RATE = 285.714
N = 6000
GAP_AT, GAP_ROWS = 3000, 30


def _qmul(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    w1, x1, y1, z1 = np.moveaxis(p, -1, 0)
    w2, x2, y2, z2 = np.moveaxis(q, -1, 0)
    return np.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2],
                    axis=-1)


def _trial(rng: np.random.Generator) -> dict[str, np.ndarray]:
    """A BROAD-like trial (IMU frame z up, IMU->ENU reference): 5 s at rest, then the sensor
    swings about a slowly turning axis at up to 1.5 rad/s; gyro and reference noisy."""
    t = np.arange(N) / RATE
    move = t > 5.0
    axis = np.stack([np.cos(0.3 * t), np.sin(0.3 * t), 0.5 * np.ones(N)], axis=-1)
    axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
    rate = np.where(move, 1.5 * np.sin(2.0 * np.pi * 0.4 * (t - 5.0)), 0.0)
    w = rate[:, None] * axis  # body rates (rad/s) of the IMU frame
    q = np.empty((N, 4))
    q[0] = [1.0, 0.0, 0.0, 0.0]
    for k in range(1, N):  # exact integration of the rate held over each step
        r = 0.5 * (w[k - 1] + w[k]) / RATE
        a = np.linalg.norm(r)
        dq = np.r_[np.cos(a / 2), r * (np.sin(a / 2) / a if a > 0 else 0.5)]
        q[k] = _qmul(q[k - 1], dq)
    noise = np.c_[np.zeros(N), 1e-4 * rng.standard_normal((N, 3))]  # ~0.01 deg
    q_ref = q + _qmul(q, noise)
    q_ref /= np.linalg.norm(q_ref, axis=-1, keepdims=True)
    f_nav = np.array([0.0, 0.0, G0])  # ENU: the specific force at rest points up
    conj = q * np.array([1.0, -1.0, -1.0, -1.0])
    f_body = _qmul(_qmul(conj, np.c_[np.zeros(N), np.tile(f_nav, (N, 1))]), q)[:, 1:]
    return {"imu_gyr": w + 0.002 * rng.standard_normal((N, 3)),
            "imu_acc": f_body + 0.05 * rng.standard_normal((N, 3)),
            "opt_quat": q_ref, "movement": move}


def _write(path: Path, data: dict[str, np.ndarray], drop: slice | None = None) -> Path:
    keep = np.ones(N, bool)
    if drop is not None:
        keep[drop] = False
    with h5py.File(path, "w") as fh:
        for k, v in data.items():
            fh[k] = v[keep]
        fh.attrs["sampling_rate"] = RATE
    return path


@pytest.fixture(scope="module")
def trial() -> dict[str, np.ndarray]:
    return _trial(np.random.default_rng(21))


def test_rows_removed_in_motion_are_warned_at_their_row(tmp_path, trial):
    p = _write(tmp_path / "gap.hdf5", trial, slice(GAP_AT, GAP_AT + GAP_ROWS))
    with pytest.warns(SensorLogWarning, match=rf"rows missing\? opt_quat turns .* from row "
                                              rf"{GAP_AT - 1} to row {GAP_AT} "):
        log = read_broad(p)
    found = log.metadata["rows_missing"]
    assert found["steps"] == 1 and [r["row"] for r in found["rows"]] == [GAP_AT]
    # the apparent gap (the reference's step at the gyro's rate): the 30 rows, 0.105 s
    assert found["rows"][0]["apparent_gap_s"] == pytest.approx(GAP_ROWS / RATE, rel=0.1)
    assert "data are not changed" in found["warning"]
    assert log.n_samples == N - GAP_ROWS  # the data as they are
    # the block reader finds the same
    with pytest.warns(SensorLogWarning, match=r"rows missing\?"):
        blocks, _ = read_broad_blocks(p, block=997)
    assert blocks.metadata["rows_missing"]["rows"] == found["rows"]


def test_missing_rows_degrade_the_estimate_and_reach_its_health_warnings(tmp_path, trial):
    p = _write(tmp_path / "gap.hdf5", trial, slice(GAP_AT, GAP_AT + GAP_ROWS))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SensorLogWarning)
        log = read_broad(p)
    health = estimate(log).metadata["health"]
    assert health["verdict"] == "degraded"
    assert any(w.startswith("rows missing?") and f"to row {GAP_AT} " in w
               for w in health["warnings"])
    chunked = estimate_to_disk(log, tmp_path / "out", chunk=1000)["health"]
    assert chunked["verdict"] == "degraded" and chunked["warnings"] == health["warnings"]


def test_an_intact_trial_is_not_flagged(tmp_path, trial):
    with warnings.catch_warnings():
        warnings.simplefilter("error", SensorLogWarning)  # no warning at all
        log = read_broad(_write(tmp_path / "intact.hdf5", trial))
    assert "rows_missing" not in log.metadata
    check = log.metadata["rows_missing_check"]
    assert check["steps_tested"] == N - 1 and check["threshold_z"] > 5.0


def test_rows_removed_at_rest_cannot_be_seen(tmp_path, trial):
    # the limit: at rest the reference and the gyro both stand still across the gap
    with warnings.catch_warnings():
        warnings.simplefilter("error", SensorLogWarning)
        log = read_broad(_write(tmp_path / "rest.hdf5", trial, slice(500, 530)))
    assert "rows_missing" not in log.metadata


def test_rows_removed_where_the_reference_is_occluded_cannot_be_seen(tmp_path, trial):
    data = dict(trial, opt_quat=trial["opt_quat"].copy())
    data["opt_quat"][GAP_AT - 20 : GAP_AT + 50] = np.nan  # markers lost over the gap
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SensorLogWarning)
        log = read_broad(_write(tmp_path / "occl.hdf5", data, slice(GAP_AT, GAP_AT + GAP_ROWS)))
    assert "rows_missing" not in log.metadata
    assert log.metadata["rows_missing_check"]["steps_tested"] < N - GAP_ROWS - 1


def _shared(name: str) -> Path:
    env = os.environ.get("DUALARC_SHARED_DATA")
    root = Path(env) if env else Path(__file__).resolve().parents[1] / ".." / "shared" / "data"
    return root.resolve() / "broad" / name


@pytest.mark.parametrize("name", ["02_undisturbed_slow_rotation_B.hdf5",
                                  "15_undisturbed_fast_translation_A.hdf5"])
def test_intact_shared_trials_are_not_flagged(name):
    path = _shared(name)
    if not path.exists():
        pytest.skip(f"real data not found: {path} (set DUALARC_SHARED_DATA to the folder that "
                    "holds broad/; test_intact_shared_trials_are_not_flagged)")
    log = read_broad(path)
    assert "rows_missing" not in log.metadata
    assert not any("rows missing" in w for w in log.metadata.get("warnings", []))
    assert log.metadata["rows_missing_check"]["steps_tested"] > 40_000
