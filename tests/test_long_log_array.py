"""A long log with an accelerometer array (issue 21): the long-log filter combines the
array's least-squares specific force slice by slice (``specific_force.SlicedSpecificForce``)
instead of over the whole log at once, with the numbers of the whole-log combination to the
last bit: the slices, the noise std (a median of the whole log, taken in one pass of
slices), and the estimate (``filter.estimate`` on a log forced long by lowering
``LONG_LOG_SAMPLES``, against the in-memory estimate)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import dualarc.estimators.filter as one_filter
import dualarc.estimators.specific_force as sf
from dualarc.estimators.filter import estimate, estimate_mapped
from dualarc.estimators.mapped import MappedFolder
from dualarc.plant.scenarios import run_scenario
from dualarc.sensors.simulate import measure
from test_long_log_api import _assert_mapped_equal

N = 4000


@pytest.fixture(scope="module")
def array_log():
    """40 s of the 60 deg banked turn measured by the thesis's sensors (the dual-arc array
    of 29 accelerometers, GNSS velocity), with damage that takes the per-sample paths of the
    least squares: one arc sensor saturated for 2 s, another missing for 1 s, and 20 samples
    where all but two sensors are missing (their valid sensors do not span three axes)."""
    rng = np.random.default_rng(20261217)
    traj = run_scenario("turn60", turbulence=None, rng=rng, batch=1)
    log = measure(traj, "thesis", rng)
    n = log.n_samples

    def head(v):
        long = isinstance(v, np.ndarray) and v.ndim >= 2 and v.shape[1] == n
        return v[:, :N] if long else v

    cut = {f.name: head(getattr(log, f.name)) for f in dataclasses.fields(log)
           if f.name not in ("time", "metadata", "truth")}
    cut["truth"] = {k: head(v) for k, v in (log.truth or {}).items()}
    array = cut["array"].copy()
    sat = np.zeros(array.shape, dtype=bool)
    sat[0, 1200:1400, 3] = True
    array[0, 2100:2200, 7] = np.nan
    array[0, 3010:3030, 2:] = np.nan
    accel = cut["accel"].copy()
    accel[0, 3010:3030] = np.nan
    meta = {**log.metadata, "allow_missing": True}
    cut.update(array=array, accel=accel, saturated=sat)
    return dataclasses.replace(log, time=log.time[:N], metadata=meta, **cut)


def test_slices_hold_the_whole_logs_specific_force(array_log):
    f, cov = sf.specific_force_lsq(array_log)
    assert np.isnan(f[0, 3010:3030]).all() and np.isfinite(f[0, :3000]).all()
    sliced = sf.SlicedSpecificForce(array_log)
    assert sliced.shape == f.shape
    for s0, s1 in ((0, 97), (1190, 1410), (2099, 2101), (3000, 3040), (3333, N), (0, N)):
        np.testing.assert_array_equal(sliced[0:1, s0:s1], f[:, s0:s1], err_msg=f"{s0}:{s1}")
    want = float(np.sqrt(np.nanmedian(np.trace(cov, axis1=-2, axis2=-1)) / 3.0))
    for block in (97, 1000, N):
        assert sliced.noise_std(block) == want
    with pytest.raises(TypeError, match=r"two slices \(f\[r0:r1, s0:s1\]\)"):
        sliced[0]


@pytest.mark.parametrize("values, count", [((), 5), ((1.0, 3.0), 4), ((1.0, 3.0), 3),
                                           ((0.5, 2.0, 2.0, 7.0), 0), ((9.0,), 2)])
def test_the_median_of_shared_and_kept_traces_is_numpys(values, count):
    shared = 2.0
    whole = np.concatenate([np.full(count, shared), values])
    want = float(np.sqrt(np.nanmedian(whole) / 3.0))
    assert sf.lsq_noise_std(shared, count, np.array(values)) == want


def test_a_long_array_log_is_combined_slice_by_slice_with_the_same_numbers(
        array_log, monkeypatch, tmp_path):
    ref = estimate(array_log)
    assert ref.metadata["notes"][-1] == "specific force from 29 accelerometer(s)"
    rows: list[int] = []
    lsq = sf._weighted_lsq

    def recording(U, Y, wgt):
        rows.append(Y.shape[1])
        return lsq(U, Y, wgt)

    monkeypatch.setattr(one_filter, "LONG_LOG_SAMPLES", 1000)
    est = estimate(array_log)  # one chunk (the default's 65,536 samples hold the log)
    monkeypatch.setattr(sf, "_weighted_lsq", recording)
    monkeypatch.setattr(sf, "SLICE_BLOCK", 97)
    with MappedFolder(tmp_path / "chunks") as folder:
        est333 = estimate_mapped(array_log, folder, chunk=333)
    # never the whole log at once: a chunk and the screening's context (0.2 s each side)
    assert rows and max(rows) <= 333 + 2 * 20 < N
    for got in (est, est333):
        _assert_mapped_equal(got, ref)
