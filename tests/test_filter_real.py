"""The default estimator on real recordings (BROAD, PX4) beside the best open peer.

Needs ``../shared/data`` (or ``DUALARC_SHARED_DATA``); skips with the reason otherwise.
"""

from __future__ import annotations

import numpy as np
import pytest

from dualarc.estimators.filter import default_models, estimate
from dualarc.readers import attitude_metrics, broad_rmse, read_px4
from test_readers import BROAD, PX4, _broad, _need

#: VQF 2.1 6D inclination RMSE (deg) on these trials, measured with the `peers` extra
#: (shared/notes/peers.md); used when vqf is not installed.
VQF_PUBLISHED = {"02": 0.429, "15": 0.470}
#: VQF 2.1 9D heading RMSE (deg, constant offset removed: dualarc.readers.heading_rmse),
#: online ``updateBatch`` with ``imu_mag``; used when vqf is not installed.
VQF_HEADING = {"02": 0.709, "15": 1.143}


def _vqf(key: str, log):
    """VQF's online 9D estimate (quaternions body -> NED, (1, N, 4)), or None without vqf.
    VQF is given the IMU's own z-up axes (FLU: the reader's body y and z negated back, as
    BROAD recorded them; VQF starts at the identity of its ENU frame, so this is the data it
    was published on) and its quaternion is turned into body FRD -> NED."""
    try:
        import vqf
    except ImportError:
        return None
    from dualarc.frames import quaternion_from_frames, vectors_from_body

    g, a, m = (np.ascontiguousarray(vectors_from_body(x[0], "FLU"))
               for x in (log.gyro, log.accel, log.magnetometer))
    out = vqf.VQF(log.dt).updateBatch(g, a, m)
    return {k: quaternion_from_frames(out[k], "FLU", "ENU")[None] for k in ("quat6D", "quat9D")}


def _block_se(ours_sq: np.ndarray, peer_sq: np.ndarray, time: np.ndarray,
              block_s: float = 10.0) -> float:
    """Standard error of the mean of ``ours_sq - peer_sq`` (squared errors per scored
    sample) from the means of ``block_s``-second blocks: the errors are correlated over
    seconds, the blocks nearly independent."""
    blocks = np.floor((time - time[0]) / block_s).astype(int)
    d = ours_sq - peer_sq
    means = np.array([d[blocks == k].mean() for k in np.unique(blocks)])
    return float(means.std(ddof=1) / np.sqrt(means.size))


def test_default_estimate_on_broad_matches_causal_vqf():
    """Against causal VQF (``vqf.VQF.updateBatch``, run here to full precision): on each trial
    the difference of the mean squared inclination errors below two standard errors of its
    own sampling noise (block means of 10 s): "not worse", as far as one recording can tell;
    and the benchmark's summary, the mean inclination RMSE over the trials, at or below
    VQF's.  Measured: 0.4272 / 0.4591 deg against VQF's 0.4288 / 0.4705 (published 0.429 /
    0.470).  Before issue 20's honest covariance the default gave 0.4288 / 0.4223: the
    gravity variance from the sensor (``Gravity.sensor_noise``, a lower gain) and the
    zero-rate variance holding the true rate its detector admits (trial 15's handling
    stretches teach the bias less) cost trial 15 0.037 deg and leave trial 02 where it was;
    the covariance is then consistent (tests/test_consistency.py)."""
    from dualarc.readers import inclination_error

    ours_all, peer_all = [], []
    for key in sorted(BROAD):
        log = _broad(key)
        est = estimate(log)  # what `dualarc estimate` runs: every default
        assert est.metadata["health"]["verdict"] == "ok"
        assert est.metadata["gyro_sample"] == "interval-mean"
        assert "Magnetometer" in est.metadata["models"]
        ours = float(np.degrees(broad_rmse(est, log)))
        vq = _vqf(key, log)
        peer = VQF_PUBLISHED[key] if vq is None else float(
            np.degrees(broad_rmse(vq["quat6D"], log)))
        ours_all.append(ours)
        peer_all.append(peer)
        if vq is None:
            # no VQF here: at or below its published value
            assert ours <= VQF_PUBLISHED[key], f"BROAD {key}: dualarc {ours:.4f} deg"
            continue
        e_o = inclination_error(est.quaternion, log.reference_quaternion)[0]
        e_p = inclination_error(vq["quat6D"], log.reference_quaternion)[0]
        mask = np.isfinite(e_o) & np.isfinite(e_p) & log.truth["movement"][0]
        diff = float(np.mean(e_o[mask] ** 2 - e_p[mask] ** 2))
        se = _block_se(e_o[mask] ** 2, e_p[mask] ** 2, log.time[mask])
        assert diff <= 2.0 * se, (f"BROAD {key}: dualarc {ours:.4f} deg, VQF {peer:.4f} deg "
                                  f"(difference of mean squares {diff:.3g}, 2 SE {2 * se:.3g})")
    assert np.mean(ours_all) <= np.mean(peer_all), (ours_all, peer_all)


@pytest.mark.parametrize("key", sorted(BROAD))
def test_heading_on_broad(key):
    """Heading (offset removed): the 6-axis default holds it through the whole trial (before
    the decoupling of tilt and heading it drifted by 23 deg on trial 15), and the
    magnetometer keeps it within 1.5 deg, near VQF's 9D."""
    from dualarc.readers import heading_rmse

    log = _broad(key)
    six = estimate(log, *default_models(log, magnetometer=False))
    nine = estimate(log)
    h6 = float(np.degrees(heading_rmse(six, log)[0]))
    h9 = float(np.degrees(heading_rmse(nine, log)[0]))
    assert h6 < 1.5, f"BROAD {key}: 6-axis heading RMSE {h6:.2f} deg"
    assert h9 < 1.5, f"BROAD {key}: 9-axis heading RMSE {h9:.2f} deg"
    vq = _vqf(key, log)
    peer = VQF_HEADING[key] if vq is None else float(np.degrees(heading_rmse(vq["quat9D"],
                                                                             log)[0]))
    assert h9 < 1.5 * peer, f"BROAD {key}: dualarc 9D {h9:.2f} deg, VQF 9D {peer:.2f} deg"
    health = nine.metadata["health"]["runs"][0]
    assert health["magnetometer"]["used"] > 0 and health["verdict"] == "ok"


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
