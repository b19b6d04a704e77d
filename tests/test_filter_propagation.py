"""The one filter's covariance propagation, the code that the design tools' posterior bound
shares (:func:`dualarc.estimators.filter_kernel.transition` and :func:`~dualarc.estimators.
filter_kernel.add_process_noise`): the closed-form transition against the matrix exponential,
the process noise against Van Loan's exact discretisation."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm

from dualarc.attitude import quat_to_dcm, rotvec_to_quat, skew
from dualarc.estimators import filter_core as L
from dualarc.estimators import filter_kernel as K

DT = 0.01
SV2 = (0.00676 * np.sqrt(DT)) ** 2  # the thesis gyro's angle random walk (rad^2/s)
SU2 = (1e-5) ** 2


def _cfg(**values: float) -> np.ndarray:
    cfg = L.CONFIG.vector()
    cfg[L.C_SV2], cfg[L.C_SU2] = SV2, SU2
    cfg[L.C_P0_BIAS] = (1.0 * np.pi / 180) ** 2
    cfg[L.C_P0_BA] = 0.01
    for key, v in values.items():
        cfg[getattr(L, key)] = v
    return cfg


def _f_matrix(w, f=None, R=None, n=6):
    """Continuous error dynamics: dalpha' = -[w x] dalpha - dbeta, dv' = -R [f x] dalpha - R
    dba (n = 12)."""
    F = np.zeros((n, n))
    F[:3, :3] = -skew(w)
    F[:3, 3:6] = -np.eye(3)
    if n == 12:
        F[6:9, 0:3] = -R @ skew(f)
        F[6:9, 9:12] = -R
    return F


@pytest.mark.parametrize("w", [(0.0, 0.0, 0.0), (1e-5, -2e-5, 3e-6), (0.01, 0.02, -0.03),
                               (0.3, -0.5, 0.8), (2.0, 1.0, -3.0)])
def test_transition_matches_matrix_exponential(w):
    w = np.asarray(w, dtype=float)
    phi = np.eye(6)  # the bias rows of a 6-state Phi are the caller's (the identity)
    ew = K.transition(w, np.zeros(3), np.eye(3), DT, 6, _cfg(), phi, np.zeros((6, 3)))
    assert ew == 1.0
    np.testing.assert_allclose(phi, expm(_f_matrix(w) * DT), rtol=0, atol=1e-12)


def test_transition_with_velocity_and_accelerometer_bias():
    """n = 12: the attitude rows as for n = 6; the velocity rows first order in the rotation
    over the step (their error against the exponential below |f| |w| dt^2 / 2); the
    accelerometer bias enters the velocity as ``-R dt`` exactly."""
    w = np.array([0.3, -0.5, 0.8])
    f = np.array([1.0, -2.0, -9.5])
    R = quat_to_dcm(rotvec_to_quat(np.array([0.2, -0.1, 1.0])))
    phi = np.full((12, 12), np.nan)
    K.transition(w, f, np.ascontiguousarray(R), DT, 12, _cfg(), phi, np.zeros((6, 3)))
    exact = expm(_f_matrix(w, f, R, 12) * DT)
    np.testing.assert_allclose(phi[:6], exact[:6], rtol=0, atol=1e-12)
    tol = np.linalg.norm(f) * np.linalg.norm(w) * DT**2 / 2
    assert np.abs(phi[6:9] - exact[6:9]).max() < tol
    np.testing.assert_array_equal(phi[6:9, 9:12], -R * DT)
    np.testing.assert_array_equal(phi[9:12], np.eye(12)[9:12])
    np.testing.assert_array_equal(phi[6:9, 6:9], np.eye(3))


@pytest.mark.parametrize("w", [(0.0, 0.0, 0.0), (0.3, -0.5, 0.8)])
def test_process_noise_matches_van_loan(w):
    """Closed-form Q_k against Van Loan's exact discretisation of G Q G^T.

    Exact at w = 0; at |w| = 1 rad/s the closed form neglects the rotation of the noise within
    the step, a relative 3e-9 (absolute 1e-17), far below anything a filter can see."""
    w = np.asarray(w, dtype=float)
    q = np.zeros((6, 6))
    K.add_process_noise(q, 6, _cfg(), w, DT, 0.0, 1.0)
    G = np.diag([-1.0, -1, -1, 1, 1, 1])
    Qc = np.diag([SV2] * 3 + [SU2] * 3)  # densities: sigma_v^2 (rad^2/s), sigma_u^2
    F = _f_matrix(w)
    M = np.zeros((12, 12))
    M[:6, :6] = -F
    M[:6, 6:] = G @ Qc @ G.T
    M[6:, 6:] = F.T
    E = expm(M * DT)
    q_vl = E[6:, 6:].T @ E[:6, 6:]
    assert np.abs(q - q_vl).max() < 1e-12
    rel = np.abs(q - q_vl).max() / np.abs(q_vl).max()
    assert rel < (1e-12 if not np.any(w) else 1e-7)


def test_process_noise_caps_the_bias_at_its_turn_on_variance():
    """A gyro-bias variance at its turn-on value does not grow (nor its cross term), the
    attitude's does; the velocity and accelerometer-bias walks enter for n = 12."""
    cfg = _cfg(C_SA2=2e-5, C_SBA2=1e-8)
    P = np.zeros((12, 12))
    P[3:6, 3:6] = np.eye(3) * cfg[L.C_P0_BIAS]
    P[9:12, 9:12] = np.eye(3) * cfg[L.C_P0_BA]
    before = P.copy()
    K.add_process_noise(P, 12, cfg, np.zeros(3), DT, 0.0, 1.0)
    d = P - before
    np.testing.assert_allclose(np.diag(d)[0:3], SV2 * DT + SU2 * DT**3 / 3, rtol=1e-15)
    assert np.all(d[0:3, 3:6] == 0.0) and np.all(np.diag(d)[3:6] == 0.0)
    np.testing.assert_allclose(np.diag(d)[6:9], 2e-5 * DT, rtol=1e-15)
    assert np.all(np.diag(d)[9:12] == 0.0)
