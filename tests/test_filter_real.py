"""The default estimator on real recordings (BROAD, PX4) beside the best open peer.

Needs ``../shared/data`` (or ``DUALARC_SHARED_DATA``); skips with the reason otherwise.
"""

from __future__ import annotations

import numpy as np
import pytest

from dualarc.estimators.filter import estimate
from dualarc.readers import Q_ENU_TO_NED, attitude_metrics, broad_rmse, read_px4
from test_readers import BROAD, PX4, _broad, _need

#: VQF 2.1 6D inclination RMSE (deg) on these trials, measured with the `peers` extra
#: (shared/notes/peers.md); used when vqf is not installed.
VQF_PUBLISHED = {"02": 0.429, "15": 0.470}


def _vqf_rmse(key: str, log) -> float:
    try:
        import vqf
    except ImportError:
        return VQF_PUBLISHED[key]
    from dualarc.attitude import quat_multiply

    out = vqf.VQF(log.dt).updateBatch(np.ascontiguousarray(log.gyro[0]),
                                     np.ascontiguousarray(log.accel[0]))
    q = quat_multiply(Q_ENU_TO_NED, out["quat6D"])
    return float(np.degrees(broad_rmse(q[None], log)))


@pytest.mark.parametrize("key", sorted(BROAD))
def test_default_estimate_on_broad_is_at_or_below_vqf(key):
    log = _broad(key)
    est = estimate(log)  # what `dualarc estimate` runs: every default
    ours = float(np.degrees(broad_rmse(est, log)))
    peer = _vqf_rmse(key, log)
    assert ours <= peer, f"BROAD {key}: dualarc {ours:.3f} deg, VQF {peer:.3f} deg"
    assert est.metadata["health"]["verdict"] == "ok"
    assert est.metadata["gyro_sample"] == "interval-mean"


def test_px4_log_against_px4s_own_estimate():
    pytest.importorskip("pyulog", reason="pyulog is not installed (pip install pyulog)")
    _need(PX4)
    log = read_px4(PX4)
    est = estimate(log)
    m = attitude_metrics(est, log)
    # PX4's EKF2 (with its magnetometer and GNSS) is a reference, not ground truth: agreement
    # within half a degree rms on a 69 s multicopter flight
    assert m["inclination_rmse_deg"] < 0.5
    assert est.metadata["health"]["verdict"] == "ok"
