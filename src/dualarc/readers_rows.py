"""Rows missing from a log whose time comes from its sample rate (a BROAD trial: no time
stamps, ``time = row / sampling_rate``), found where its attitude reference shows them.

A block of rows removed from every dataset alike leaves a valid file; the samples after it
are placed too early, and an estimate misses the rotation made during the gap.  The optical
reference and the gyro cover the same rows: across the gap the reference turns by the motion
over the whole gap, the gyro's one sample by one sample's.  Per step (rows ``k - 1`` and
``k``, both with a reference), the excess

    e_k = theta_k - gamma_k,  theta_k = angle(q_ref[k-1], q_ref[k]),
                              gamma_k = (|w_k-1| + |w_k|) / 2 * dt

is the reference's step beyond the gyro's.  A rotation turns no farther than its rate's
integral (``theta <= integral |w| dt``), so without a gap ``e_k`` is noise: the reference's
own and the gyro's, and their timing (the reference is resampled from the camera's frames).
Its scale is the log's own: ``z_k = (e_k - median e) / (1.4826 MAD e)`` over every step
tested.  That noise has heavier tails than a Gaussian (the shared trials 02 and 15 reach
``z`` = 29 and 25 in 53,000 steps), so the threshold comes from the log's own tail: the steps
above its 99th percentile ``u`` of ``z`` fitted by an exponential tail (mean excess ``beta``,
a generalised Pareto tail of shape 0), the threshold the ``z`` it exceeds with the
probability :data:`ROWS_FALSE_ALARM` per step, ``u + beta ln(0.01 / p)``, and never below a
Gaussian's for ``p``.  Only steps where the sensor moves can show a gap (at rest reference
and gyro both stand still), and only steps whose two rows hold a reference (not across
occlusions).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.special import ndtri

from .sensors.log import add_warning

__all__ = [
    "ROWS_FALSE_ALARM",
    "ROWS_MIN_STEPS",
    "ROWS_TAIL_FRACTION",
    "check_missing_rows",
    "step_excess",
]

#: False-alarm probability per step of the missing-rows test (under the exponential tail
#: fitted to the log's own largest steps).
ROWS_FALSE_ALARM = 1e-8
#: The fraction of the tested steps, the largest, that the tail is fitted to.
ROWS_TAIL_FRACTION = 0.01
#: The fewest steps with a reference on both rows for the test to run.
ROWS_MIN_STEPS = 1000
#: A flagged step's ``z`` must be more than this many times both its neighbours'.
ROWS_ISOLATION = 2.0
#: At most this many flagged rows are kept in ``metadata['rows_missing']``.
ROWS_KEEP = 100
#: Rows per block of the passes over the log.
ROWS_BLOCK = 1 << 16
#: The least robust scale of the excess (rad): a log whose reference and gyro agree to the
#: last bit still has one.
ROWS_MIN_SCALE = 1e-12


def step_excess(q: np.ndarray, gyro: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """The reference's step angle ``theta`` and the gyro's ``gamma`` (rad) for the steps
    between consecutive rows of ``q`` (M, 4) unit quaternions (NaN rows: no reference) and
    ``gyro`` (M, 3) rad/s: two (M - 1,) arrays, ``theta`` NaN where a row has no reference
    or no gyro sample."""
    dot = np.einsum("ij,ij->i", q[:-1], q[1:])
    sign = np.where(dot < 0.0, -1.0, 1.0)[:, None]
    chord = np.linalg.norm(q[1:] - sign * q[:-1], axis=1)  # |q1 - q2| = 2 sin(theta / 4)
    theta = 4.0 * np.arcsin(np.minimum(1.0, 0.5 * chord))
    rate = np.linalg.norm(gyro, axis=1)
    gamma = 0.5 * (rate[:-1] + rate[1:]) * dt
    theta[~np.isfinite(gamma)] = np.nan
    return theta, gamma


def _excess(q: Any, gyro: Any, n: int, dt: float) -> np.ndarray:
    """``theta - gamma`` for the steps 1..n-1 (index k - 1 for step k), float32, block by
    block (``q``, ``gyro``: (N, 4), (N, 3) arrays or block-read runs)."""
    out = np.empty(n - 1, dtype=np.float32)
    for s0 in range(0, n - 1, ROWS_BLOCK):
        s1 = min(n, s0 + ROWS_BLOCK + 1)
        theta, gamma = step_excess(np.asarray(q[s0:s1]), np.asarray(gyro[s0:s1]), dt)
        out[s0 : s1 - 1] = theta - gamma
    return out


def _threshold(z: np.ndarray) -> tuple[float, float, float]:
    """The ``z`` threshold for :data:`ROWS_FALSE_ALARM` per step from the finite ``z``
    (module docstring): an exponential tail above the ``1 - ROWS_TAIL_FRACTION`` quantile
    ``u``, its scale ``beta`` from the median of the exceedances (``beta ln 2``: robust to
    the largest, a gap's own step among them); with ``u`` and ``beta``."""
    u = float(np.quantile(z, 1.0 - ROWS_TAIL_FRACTION))
    x = z[z > u] - u
    beta = float(np.median(x)) / math.log(2.0) if x.size else 0.0
    tail = u + beta * math.log(ROWS_TAIL_FRACTION / ROWS_FALSE_ALARM)
    return max(tail, float(-ndtri(ROWS_FALSE_ALARM))), u, beta


def _isolated(z: np.ndarray, steps: np.ndarray) -> np.ndarray:
    """The ``steps`` (indices into ``z``) whose ``z`` is more than
    :data:`ROWS_ISOLATION` times both neighbours' (NaN and negative ones count as 0): a
    block removed from the file is one discontinuity, between two rows; a reference that
    jumps or lags spreads its excess over neighbouring steps."""
    zn = np.nan_to_num(z, nan=0.0)
    prev = np.where(steps > 0, zn[np.maximum(steps - 1, 0)], 0.0)
    nxt = np.where(steps + 1 < z.size, zn[np.minimum(steps + 1, z.size - 1)], 0.0)
    return steps[zn[steps] > ROWS_ISOLATION * np.maximum(np.maximum(prev, nxt), 0.0)]


def check_missing_rows(q: Any, gyro: Any, rate: float, meta: dict[str, Any],
                       label: str = "opt_quat") -> None:
    """Test a log whose time is ``row / rate`` for missing rows (module docstring):
    ``q`` (N, 4) body->NED reference quaternions (NaN: none), ``gyro`` (N, 3) rad/s, arrays
    or block-read runs.  Records ``meta['rows_missing_check']`` (the steps tested, the
    scale, the threshold) and, where steps exceed it, ``meta['rows_missing']`` and a
    warning naming the rows and the apparent gap; the data are not changed."""
    n, dt = int(gyro.shape[0]), 1.0 / rate
    e = _excess(q, gyro, n, dt)
    ok = np.isfinite(e)
    tested = int(np.count_nonzero(ok))
    check: dict[str, Any] = {"steps_tested": tested, "false_alarm_per_step": ROWS_FALSE_ALARM}
    meta["rows_missing_check"] = check
    if tested < ROWS_MIN_STEPS:
        check["note"] = (f"not tested: {tested} step(s) with a reference on both rows, fewer "
                         f"than {ROWS_MIN_STEPS}")
        return
    fin = e[ok]  # float32, 4 bytes a step: a long log's statistics in bounded memory
    med = float(np.median(fin))
    fin -= np.float32(med)
    scale = max(1.4826 * float(np.median(np.abs(fin))), ROWS_MIN_SCALE)
    fin /= np.float32(scale)
    thr, u, beta = _threshold(fin)
    del fin
    check.update({"median_rad": med, "scale_rad": scale, "tail_start_z": u,
                  "tail_scale_z": beta, "threshold_z": thr})
    z = (e - med) / scale
    del e
    above = np.flatnonzero(ok & (z > thr))
    steps = _isolated(z, above)
    check["steps_above_threshold"] = int(above.size)
    check["steps_not_isolated"] = int(above.size - steps.size)
    del z
    rows = steps + 1  # index k - 1 of step k: rows k - 1 and k
    if rows.size:
        _flag(q, gyro, rows, (rate, med, scale), meta, label)


def _flag(q: Any, gyro: Any, rows: np.ndarray, scales: tuple[float, float, float],
          meta: dict[str, Any], label: str) -> None:
    """``meta['rows_missing']`` and the warning for the flagged ``rows`` (the first row
    after each suspected gap); ``scales``: the rate, the excess's median and scale."""
    rate, med, scale = scales
    dt = 1.0 / rate
    found = []
    for k in rows[:ROWS_KEEP].tolist():
        theta, gamma = step_excess(np.asarray(q[k - 1 : k + 1]), np.asarray(gyro[k - 1 : k + 1]),
                                   dt)
        th, ga = float(theta[0]), float(gamma[0])
        gap = th / (ga / dt) - dt if ga > 0.0 else math.inf  # the step at the gyro's rate
        found.append({"row": int(k), "time_s": k * dt, "reference_step_deg": math.degrees(th),
                      "gyro_step_deg": math.degrees(ga), "z": (th - ga - med) / scale,
                      "apparent_gap_s": gap})
    meta["rows_missing"] = {"steps": int(rows.size), "rows": found}
    first = found[0]
    more = (f"; {rows.size - 1} more such step(s), rows "
            f"{', '.join(str(f['row']) for f in found[1:6])}{', ...' if rows.size > 6 else ''}"
            if rows.size > 1 else "")
    gap = first["apparent_gap_s"]
    gap_text = (f"about {gap:.3g} s ({gap * rate:.0f} rows at {rate:.6g} Hz)"
                if math.isfinite(gap) else "an unknown time (the gyro reads no rotation)")
    text = (
        f"rows missing? {label} turns {first['reference_step_deg']:.3g} deg from row "
        f"{first['row'] - 1} to row {first['row']} (t = {first['time_s']:.4g} s), where the "
        f"gyro turns {first['gyro_step_deg']:.2g} deg: as if {gap_text} were missing there, "
        "or the reference jumps; the file has no time stamps (time = row / sampling_rate), "
        f"so samples after a gap are placed too early{more}. Found by the reference's steps "
        f"against the gyro's ({first['z']:.0f} times their robust scale, false-alarm "
        f"probability {ROWS_FALSE_ALARM:g} per step; metadata['rows_missing']); the data "
        "are not changed")
    meta["rows_missing"]["warning"] = text
    add_warning(meta, text, stacklevel=5)
