"""Error metrics: wrapping, RMSE, convergence time, sigma fractions, NEES, thesis rows."""

from __future__ import annotations

import numpy as np
import pytest

from dualarc.estimators.metrics import (
    consistency,
    nees,
    rmse,
    sigma_fractions,
    thesis_table_row,
    time_to_converge,
    wrap,
)
from dualarc.units import DEG


def test_wrap_and_rmse():
    np.testing.assert_allclose(wrap(np.array([3.5 * np.pi, -3.5 * np.pi, 0.1])),
                               [-0.5 * np.pi, 0.5 * np.pi, 0.1])
    assert rmse([3.0, -4.0, np.nan]) == pytest.approx(np.sqrt(12.5))


def test_time_to_converge():
    t = np.arange(6) * 1.0
    err = np.array([[5.0, 3.0, 0.5, 2.0, 0.1, 0.1], [0.1] * 6, [5.0] * 6])
    np.testing.assert_array_equal(time_to_converge(t, err, 1.0), [4.0, 0.0, np.inf])


def test_sigma_fractions_of_gaussian_errors():
    rng = np.random.default_rng(0)
    s = np.full((4, 20000, 2), 0.3)
    e = rng.standard_normal(s.shape) * s
    fr = sigma_fractions(e, s)
    np.testing.assert_allclose(fr["within_1sigma"], 0.6827, atol=0.01)
    np.testing.assert_allclose(fr["within_3sigma"], 0.9973, atol=0.002)


def test_nees_and_consistency_of_a_consistent_gaussian():
    rng = np.random.default_rng(1)
    a = rng.standard_normal((3, 3))
    P = a @ a.T + 3 * np.eye(3)
    L = np.linalg.cholesky(P)
    e = np.einsum("ij,bnj->bni", L, rng.standard_normal((25, 400, 3)))
    stat = nees(e, np.broadcast_to(P, (25, 400, 3, 3)))
    res = consistency(stat, dof=3)
    assert res["mean"] == pytest.approx(3.0, rel=0.05)
    assert res["fraction_inside"] > 0.9
    bad = consistency(4.0 * stat, dof=3)  # errors twice as large as claimed
    assert bad["fraction_inside"] < 0.05
    with pytest.raises(ValueError, match="covariance"):
        nees(e, np.eye(3))


def test_thesis_table_row_pairs_pitch_with_q_bias():
    true = np.zeros((1, 3, 3))
    est = np.zeros((1, 3, 3))
    est[0, :, 1] = np.array([1.0, -2.0, 0.5]) * DEG  # pitch errors
    est[0, :, 0] = 0.1 * DEG
    bias_t = np.zeros((1, 3, 3))
    bias_e = np.zeros((1, 3, 3))
    bias_e[0, :, 1] = 0.3 * DEG
    row = thesis_table_row(est, true, bias_e, bias_t)
    assert row["theta_max_deg"] == pytest.approx(2.0)
    assert row["theta_mean_deg"] == pytest.approx(3.5 / 3)
    assert row["phi_max_deg"] == pytest.approx(0.1)
    assert row["q_bias_max_deg_s"] == pytest.approx(0.3)
    assert row["p_bias_max_deg_s"] == pytest.approx(0.0)
