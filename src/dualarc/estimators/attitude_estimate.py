"""The output every estimator of :mod:`dualarc.estimators` returns: :class:`AttitudeEstimate`
(attitude, gyro bias, covariance, innovations, flags and health, batch first), with its
provenance (:attr:`AttitudeEstimate.truth_fed`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..attitude import quat_conjugate, quat_multiply, quat_to_dcm, quat_to_rotvec
from ..validation import as_array

__all__ = ["AttitudeEstimate"]


@dataclass(frozen=True)
class AttitudeEstimate:
    """Estimator output, batch first.  Frames as in ``docs/conventions.md``.

    ``quaternion`` (B, N, 4) body to NED; ``euler`` (B, N, 3) rad 3-2-1; ``bias`` (B, N, 3)
    rad/s; ``velocity`` (B, N, 3) m/s NED or None; ``covariance`` (B, N, n, n) full (or None when
    only ``std`` was kept); ``std`` (B, N, n) one-sigma of the error state
    ``[dalpha (rad, body), dbeta (rad/s), dv (m/s), dba (m/s^2, body)]`` (as many as the
    estimator carries); ``innovations`` (B, N, k), or None where they were not kept; ``nis``
    (B, N, m) per observation (the one filter's slots: :data:`.filter_core.SLOTS`); ``flags``
    (B, N) bit field (the one filter's bits: :data:`.filter_core.FLAG_NAMES`); ``status`` (B,)
    -1 healthy or the first sample where the filter failed; ``label`` says what fed the filter
    (``TRUTH-FED`` first when the truth did).
    """

    time: np.ndarray
    quaternion: np.ndarray
    euler: np.ndarray
    bias: np.ndarray
    velocity: np.ndarray | None
    covariance: np.ndarray | None
    std: np.ndarray
    innovations: np.ndarray | None
    nis: np.ndarray
    flags: np.ndarray
    status: np.ndarray
    label: str
    metadata: dict[str, Any] = field(default_factory=dict)
    truth_fed: bool = False

    @property
    def n_states(self) -> int:
        return int(self.std.shape[-1])

    def to_dataframe(self, run: int = 0):
        """One run as a ``pandas.DataFrame`` (needs pandas): time (s), quaternion (body ->
        NED), roll/pitch/yaw (deg, 3-2-1), gyro bias (deg/s), NED velocity (m/s, when carried),
        the one-sigma of the attitude and bias errors (deg, deg/s) and the flag bits."""
        try:
            import pandas as pd
        except ImportError as exc:  # pragma: no cover - depends on the environment
            raise ImportError("to_dataframe needs pandas (pip install pandas)") from exc
        r = int(run)
        if not -self.quaternion.shape[0] <= r < self.quaternion.shape[0]:
            raise IndexError(f"run {run} out of range for {self.quaternion.shape[0]} run(s)")
        cols: dict[str, Any] = {"time_s": self.time}
        for i, c in enumerate(("q0", "qx", "qy", "qz")):
            cols[c] = self.quaternion[r, :, i]
        for i, c in enumerate(("roll_deg", "pitch_deg", "yaw_deg")):
            cols[c] = np.degrees(self.euler[r, :, i])
        for i, c in enumerate("xyz"):
            cols[f"bias_{c}_deg_s"] = np.degrees(self.bias[r, :, i])
        if self.velocity is not None:
            for i, c in enumerate(("vn_m_s", "ve_m_s", "vd_m_s")):
                cols[c] = self.velocity[r, :, i]
        for i, c in enumerate("xyz"):
            cols[f"att_std_{c}_deg"] = np.degrees(self.std[r, :, i])
        for i, c in enumerate("xyz"):
            cols[f"bias_std_{c}_deg_s"] = np.degrees(self.std[r, :, 3 + i])
        cols["flags"] = self.flags[r]
        return pd.DataFrame(cols)

    def navigation_covariance(self, run: int = 0) -> np.ndarray:
        """The attitude covariance of run ``run`` about the navigation axes north, east and
        down (N, 3, 3) rad^2: ``R(q) P_aa R(q)^T`` of the body-axis error state (needs the
        full ``covariance``)."""
        if self.covariance is None:
            raise ValueError("navigation_covariance needs the full covariance: estimate with "
                             "covariance='full'")
        R = quat_to_dcm(self.quaternion[run])
        return R @ self.covariance[run, :, :3, :3] @ np.swapaxes(R, -1, -2)

    def tilt_sigma(self, run: int = 0) -> np.ndarray:
        """The tilt's one-sigma (N,) rad of run ``run``: the larger std of the north-east
        block of :meth:`navigation_covariance` (the bound an inclination error is read
        against)."""
        P = self.navigation_covariance(run)[:, :2, :2]
        return np.sqrt(np.linalg.eigvalsh(P)[:, 1])

    def attitude_error(self, true_quaternion) -> np.ndarray:
        """Body-frame attitude error ``2 vec(q_hat^-1 (x) q_true)`` as a rotation vector (rad)."""
        qt = as_array("true_quaternion", true_quaternion, trailing=(4,))
        return quat_to_rotvec(quat_multiply(quat_conjugate(self.quaternion), qt))
