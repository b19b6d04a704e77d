"""Error metrics: the thesis's tables, RMSE, convergence, covariance bounds, NEES and NIS.

All inputs are batch first, ``(B, N, ...)``, in SI/radians; functions that report in degrees
say so in their name or keys (``_deg``).  Angle differences are wrapped to ``(-pi, pi]``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..units import to_deg
from ..validation import as_array
from .chi2 import chi2

__all__ = [
    "by_sample_blocks",
    "chi2_bounds",
    "consistency",
    "nees",
    "rmse",
    "sigma_fractions",
    "thesis_table_row",
    "time_to_converge",
    "wrap",
]


def by_sample_blocks(fn: Any, *arrays: np.ndarray, block: int = 1 << 16) -> np.ndarray:
    """``fn(*arrays)`` for a function that maps every sample on its own (the arrays
    (B, N, ...), the result (B, N, ...)), evaluated ``block`` samples at a time into one
    result: the same values, without ``fn``'s full-length temporaries (a quaternion product
    holds several arrays of the whole log at once)."""
    n = arrays[0].shape[1]
    first = np.asarray(fn(*(a[:, :block] for a in arrays)))
    out = np.empty((first.shape[0], n, *first.shape[2:]), dtype=first.dtype)
    out[:, : first.shape[1]] = first
    for s0 in range(block, n, block):
        out[:, s0 : s0 + block] = fn(*(a[:, s0 : s0 + block] for a in arrays))
    return out


def wrap(angle) -> np.ndarray:
    """Wrap angles (rad) to ``(-pi, pi]``."""
    a = np.asarray(angle, dtype=float)
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


def rmse(error, axis=None) -> np.ndarray:
    """Root mean square, ignoring NaN, in the unit of ``error`` (radians for the angle
    errors of this package, which are SI inside)."""
    e = np.asarray(error, dtype=float)
    return np.sqrt(np.nanmean(e * e, axis=axis))


def time_to_converge(time, error, threshold) -> np.ndarray:
    """First time (in the unit of ``time``, s) after which ``|error|`` stays at or below
    ``threshold`` (in the unit of ``error``: radians for an angle) per run, (B,); ``inf`` if
    it never settles.  ``error`` (B, N)."""
    t = as_array("time", time, ndim=1)
    e = np.abs(as_array("error", error, ndim=2, finite=False))
    bad = ~(e <= threshold)
    out = np.full(e.shape[0], np.inf)
    for b in range(e.shape[0]):
        idx = np.flatnonzero(bad[b])
        if idx.size == 0:
            out[b] = t[0]
        elif idx[-1] < t.size - 1:
            out[b] = t[idx[-1] + 1]
    return out


def sigma_fractions(error, std) -> dict[str, np.ndarray]:
    """Fraction of samples with ``|error| <= 1 sigma`` and ``<= 3 sigma`` (68.3 % / 99.7 %
    expected for a consistent Gaussian filter), per run and component: arrays (B, n)."""
    e = np.abs(np.asarray(error, dtype=float))
    s = np.asarray(std, dtype=float)
    ok = np.isfinite(e) & np.isfinite(s)
    n_ok = np.maximum(ok.sum(axis=1), 1)
    return {
        "within_1sigma": ((e <= s) & ok).sum(axis=1) / n_ok,
        "within_3sigma": ((e <= 3 * s) & ok).sum(axis=1) / n_ok,
    }


def nees(error, covariance) -> np.ndarray:
    """Normalised estimation error squared ``e^T P^-1 e`` per run and sample, (B, N).

    ``error`` (B, N, n) must be expressed in the frame of the filter's error state (body-frame
    attitude error for the right-multiplicative MEKF: ``AttitudeEstimate.attitude_error``).
    """
    e = np.asarray(error, dtype=float)
    P = np.asarray(covariance, dtype=float)
    if P.shape[:-1] != e.shape or P.shape[-1] != e.shape[-1]:
        raise ValueError(
            f"argument 'covariance' must have shape {(*e.shape, e.shape[-1])}; got {P.shape}"
        )
    sol = np.linalg.solve(P, e[..., None])[..., 0]
    return np.einsum("...i,...i->...", e, sol)


def chi2_bounds(dof: int, n_runs: int, probability: float = 0.95) -> tuple[float, float]:
    """Two-sided bounds on the average over ``n_runs`` of a chi-square(``dof``) statistic."""
    lo = chi2.ppf(0.5 * (1 - probability), dof * n_runs) / n_runs
    hi = chi2.ppf(0.5 * (1 + probability), dof * n_runs) / n_runs
    return float(lo), float(hi)


def consistency(stat, dof: int, probability: float = 0.95) -> dict[str, Any]:
    """Monte Carlo consistency of a NEES or NIS statistic ``stat`` (B, N).

    Averages over runs (ignoring NaN), compares with the chi-square bounds for ``B`` runs and
    reports the fraction of samples inside them and the mean of the average.
    """
    s = np.asarray(stat, dtype=float)
    counts = np.sum(np.isfinite(s), axis=0)
    avg = np.where(counts > 0, np.nansum(s, axis=0) / np.maximum(counts, 1), np.nan)
    n_runs = int(s.shape[0])
    lo, hi = chi2_bounds(dof, n_runs, probability)
    valid = np.isfinite(avg)
    inside = (avg >= lo) & (avg <= hi) & valid
    return {
        "average": avg,
        "bounds": (lo, hi),
        "fraction_inside": float(inside.sum() / max(valid.sum(), 1)),
        "mean": float(np.nanmean(avg)),
        "runs": n_runs,
        "dof": dof,
    }


def thesis_table_row(est_euler, true_euler, est_bias=None, true_bias=None,
                     mask=None) -> dict[str, float]:
    """Max and mean absolute errors in the layout of the thesis's tables (deg, deg/s).

    Pitch ``theta`` with the pitch-rate (q) bias, roll ``phi`` with the roll-rate (p) bias, as
    Tables 4.8-4.25 pair them.  Statistics over all runs and samples (``mask`` (B, N) selects).
    """
    e = wrap(np.asarray(est_euler, dtype=float) - np.asarray(true_euler, dtype=float))
    sel = np.ones(e.shape[:2], dtype=bool) if mask is None else np.asarray(mask, dtype=bool)
    row = {
        "theta_max_deg": float(np.nanmax(np.abs(to_deg(e[..., 1][sel])))),
        "theta_mean_deg": float(np.nanmean(np.abs(to_deg(e[..., 1][sel])))),
        "phi_max_deg": float(np.nanmax(np.abs(to_deg(e[..., 0][sel])))),
        "phi_mean_deg": float(np.nanmean(np.abs(to_deg(e[..., 0][sel])))),
    }
    if est_bias is not None and true_bias is not None:
        eb = np.asarray(est_bias, dtype=float) - np.asarray(true_bias, dtype=float)
        row.update({
            "q_bias_max_deg_s": float(np.nanmax(np.abs(to_deg(eb[..., 1][sel])))),
            "q_bias_mean_deg_s": float(np.nanmean(np.abs(to_deg(eb[..., 1][sel])))),
            "p_bias_max_deg_s": float(np.nanmax(np.abs(to_deg(eb[..., 0][sel])))),
            "p_bias_mean_deg_s": float(np.nanmean(np.abs(to_deg(eb[..., 0][sel])))),
        })
    return row
