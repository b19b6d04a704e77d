"""A BROAD-style HDF5 file whose datasets would be read from elsewhere is refused before any
dataset is read (issue 21, item 3)."""

from __future__ import annotations

import numpy as np
import pytest

from dualarc.readers import read_broad
from dualarc.units import G0

h5py = pytest.importorskip("h5py")
N = 1200


def _data() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(0)
    return {
        "imu_gyr": 0.002 * rng.standard_normal((N, 3)),
        "imu_acc": np.tile([0.0, 0.0, G0], (N, 1)) + 0.05 * rng.standard_normal((N, 3)),
        "opt_quat": np.tile([1.0, 0.0, 0.0, 0.0], (N, 1)),
        "movement": np.r_[np.zeros(N // 2, bool), np.ones(N - N // 2, bool)],
    }


def _file(path, skip=(), **links):
    with h5py.File(path, "w") as fh:
        for k, v in _data().items():
            if k not in skip:
                fh[k] = v
        for k, link in links.items():
            fh[k] = link
        fh.attrs["sampling_rate"] = 285.714
    return path


def test_external_link_is_refused_not_followed(tmp_path):
    other = tmp_path / "other.hdf5"
    with h5py.File(other, "w") as fh:
        fh["gyr"] = 0.5 * np.ones((N, 3))  # what following the link would read
    p = _file(tmp_path / "ext.hdf5", skip=("imu_gyr",),
              imu_gyr=h5py.ExternalLink(str(other), "/gyr"))
    with pytest.raises(ValueError, match=r"ext\.hdf5: dataset 'imu_gyr' is an external link "
                                         r"to '/gyr' in the file '.*other\.hdf5'"):
        read_broad(p)


def test_soft_link_to_an_external_link_is_refused(tmp_path):
    other = tmp_path / "other.hdf5"
    with h5py.File(other, "w") as fh:
        fh["acc"] = np.tile([0.0, 0.0, G0], (N, 1))
    p = _file(tmp_path / "soft.hdf5", skip=("imu_acc",),
              hidden=h5py.ExternalLink(str(other), "/acc"), imu_acc=h5py.SoftLink("/hidden"))
    with pytest.raises(ValueError, match=r"soft\.hdf5: dataset 'imu_acc -> /hidden' is an "
                                         r"external link"):
        read_broad(p)


def test_dangling_soft_link_is_refused(tmp_path):
    p = _file(tmp_path / "dangle.hdf5", skip=("movement",), movement=h5py.SoftLink("/gone"))
    with pytest.raises(ValueError, match=r"dangle\.hdf5: dataset 'movement' is a soft link to "
                                         r"'/gone', which is not in the file"):
        read_broad(p)


def test_soft_link_inside_the_file_is_read(tmp_path):
    p = _file(tmp_path / "inside.hdf5", skip=("opt_quat",),
              ref=np.tile([1.0, 0.0, 0.0, 0.0], (N, 1)), opt_quat=h5py.SoftLink("/ref"))
    assert read_broad(p).n_samples == N


def test_external_raw_storage_is_refused(tmp_path):
    raw = tmp_path / "raw.bin"
    raw.write_bytes(np.zeros((N, 3)).tobytes())
    p = tmp_path / "raw.hdf5"
    with h5py.File(p, "w") as fh:
        for k, v in _data().items():
            if k != "imu_gyr":
                fh[k] = v
        fh.create_dataset("imu_gyr", (N, 3), "f8", external=[(str(raw), 0, N * 24)])
        fh.attrs["sampling_rate"] = 285.714
    with pytest.raises(ValueError, match=r"raw\.hdf5: dataset 'imu_gyr' stores its data in "
                                         r"external files"):
        read_broad(p)
