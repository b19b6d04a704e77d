"""Causal filters and array helpers the measurement models share: the second-order
Butterworth low-pass (VQF's), the first-order running mean of a positive quantity, forward
fill, hold-for-a-duration."""

from __future__ import annotations

import functools
import math
import warnings
from typing import Any

import numpy as np

from ..._jit import kernel_input, njit
from ...validation import positive


def butterworth2(tau: float, dt: float) -> tuple[float, float, float, float, float]:
    """Second-order Butterworth low-pass ``(b0, b1, b2, a1, a2)`` by the bilinear transform,
    with the cut-off ``fc = sqrt(2) / (2 pi tau)`` that gives a step response with time
    constant ``tau`` (the convention of VQF's ``tauAcc``)."""
    positive("tau", tau, unit="s")
    positive("dt", dt, unit="s")
    fc = math.sqrt(2.0) / (2.0 * math.pi * tau)
    c = math.tan(math.pi * min(fc * dt, 0.499))
    d = c * c + math.sqrt(2.0) * c + 1.0
    b0 = c * c / d
    return b0, 2.0 * b0, b0, 2.0 * (c * c - 1.0) / d, (1.0 - math.sqrt(2.0) * c + c * c) / d


def _series(x: np.ndarray, state: np.ndarray | None, fresh: Any
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``x`` as floats, as (B, N, C), and the filter's ``state`` (``fresh(B, C)`` when None,
    else checked against that shape)."""
    x = np.asarray(x, dtype=float)
    x3 = x.reshape(x.shape[0], x.shape[1], -1)
    want = fresh(x3.shape[0], x3.shape[2])
    if state is None:
        state = want
    elif state.shape != want.shape:
        raise ValueError(f"argument 'state' must have shape {want.shape}; got {state.shape}")
    return x, x3, state


def lowpass(x: np.ndarray, tau: float, dt: float, state: np.ndarray | None = None
            ) -> np.ndarray:
    """Causal second-order Butterworth low-pass of ``x`` (B, N[, C]) along axis 1 (time),
    started at the steady state of the first finite sample (the initial state the compiled
    filter uses); a NaN sample repeats the previous input (0 before the first finite one).

    ``state``: (B, C, 3) float array (held input, two filter states per run and channel),
    updated in place, so that a long series filtered slice by slice with the same ``state``
    gives the numbers of one call on the whole series; all NaN (:func:`lowpass_state`) starts
    the filter as above, on the first finite sample of the slice."""
    b0, b1, b2, a1, a2 = butterworth2(tau, dt)
    x, x3, state = _series(x, state, lowpass_state)
    out = np.empty_like(x3)
    lowpass_series(kernel_input(x3), b0, b1, b2, a1, a2, out, state)
    return out.reshape(x.shape)


def lowpass_state(b: int, channels: int = 1) -> np.ndarray:
    """A fresh state for :func:`lowpass` (B runs, ``channels`` channels): not started."""
    return np.full((b, channels, 3), np.nan)


def lowpass_state_at(u: np.ndarray, tau: float, dt: float) -> np.ndarray:
    """A state for :func:`lowpass` (B runs, C channels) steady at ``u`` (B, C): the filter
    then starts as if it had seen ``u`` for ever (NaN entries: not started)."""
    b0, _, b2, _, a2 = butterworth2(tau, dt)
    u = np.asarray(u, dtype=float)
    return np.stack([u, u * (1.0 - b0), u * (b2 - a2)], axis=-1)


@njit
def lowpass_series(x, b0, b1, b2, a1, a2, out, state):
    """The loop of :func:`lowpass` (transposed direct form II, per run and channel); ``state``
    (B, C, 3): held input ``u``, ``z1``, ``z2`` (NaN ``u``: start on the first finite sample)."""
    nb, n, nc = x.shape
    for b in range(nb):
        for c in range(nc):
            u = state[b, c, 0]
            if math.isnan(u):
                u = 0.0
                for k in range(n):
                    if math.isfinite(x[b, k, c]):
                        u = x[b, k, c]
                        break
                z1 = u * (1.0 - b0)
                z2 = u * (b2 - a2)
            else:
                z1 = state[b, c, 1]
                z2 = state[b, c, 2]
            for k in range(n):
                v = x[b, k, c]
                if math.isfinite(v):
                    u = v
                y = b0 * u + z1
                z1 = b1 * u - a1 * y + z2
                z2 = b2 * u - a2 * y
                out[b, k, c] = y
            state[b, c, 0] = u
            state[b, c, 1] = z1
            state[b, c, 2] = z2


def running_mean(x: np.ndarray, tau: float, dt: float, state: np.ndarray | None = None
                 ) -> np.ndarray:
    """Causal first-order (exponential) mean of ``x`` (B, N[, C]) along axis 1 (time), time
    constant ``tau``: ``y_k = y_{k-1} + a_k (x_k - y_{k-1})`` with ``a_k = max(1 - exp(-dt /
    tau), 1 / k)`` on the ``k``-th sample since the first finite one (the plain mean of the
    samples so far until the window has filled: no start-up bias towards the first sample);
    a NaN sample repeats the previous input (before the first finite one it is skipped).

    For a variance or a mean square: each output is a convex combination of the inputs, so
    the mean of a positive quantity is positive and never undershoots.  The second-order
    :func:`lowpass` has a negative lobe in its impulse response: after a large transient (the
    high-passed air-data velocity of a roll-in) its output falls below zero for seconds, and
    a variance clipped there to zero made the air-data observation hundreds of times too
    confident (``tests/test_signals.py``).

    ``state``: (B, C, 3) float array (held input, mean, samples so far), updated in place, as
    in :func:`lowpass`; all NaN (:func:`running_mean_state`) starts on the slice's first finite
    sample."""
    positive("tau", tau, unit="s")
    positive("dt", dt, unit="s")
    x, x3, state = _series(x, state, running_mean_state)
    out = np.empty_like(x3)
    running_mean_series(kernel_input(x3), 1.0 - math.exp(-dt / tau), out, state)
    return out.reshape(x.shape)


def running_mean_state(b: int, channels: int = 1) -> np.ndarray:
    """A fresh state for :func:`running_mean` (B runs, ``channels`` channels): not started."""
    return np.full((b, channels, 3), np.nan)


@njit
def running_mean_series(x, alpha, out, state):
    """The loop of :func:`running_mean`; ``state`` (B, C, 3): held input ``u``, mean ``y``
    and the samples averaged so far (NaN ``u``: not started)."""
    nb, n, nc = x.shape
    for b in range(nb):
        for c in range(nc):
            u = state[b, c, 0]
            y = state[b, c, 1]
            k = state[b, c, 2]
            for i in range(n):
                v = x[b, i, c]
                if math.isfinite(v):
                    u = v
                if math.isnan(u):  # not started: no finite sample yet
                    out[b, i, c] = math.nan
                    continue
                if math.isnan(k):
                    k = 0.0
                    y = 0.0
                k += 1.0
                a = 1.0 / k
                if a < alpha:
                    a = alpha
                y += a * (u - y)
                out[b, i, c] = y
            state[b, c, 0] = u
            state[b, c, 1] = y
            state[b, c, 2] = k


def highpass_power(v: np.ndarray, tau: float, dt: float, state: dict[str, Any],
                   noise_window: float = 5.0) -> tuple[np.ndarray, np.ndarray]:
    """``(total, floor)`` (B, N): the mean square of ``v`` (B, N, C) about its
    :func:`lowpass` (``tau``), and the most of it the signal's own white noise explains.

    ``total`` is the :func:`running_mean` (``tau``) of ``|v - LP(v)|^2``.  The white noise is
    measured from the data: half the mean square of the sample-to-sample differences (a slow
    signal barely changes between samples) over ``noise_window`` times ``tau``, of which the
    high-pass keeps the fraction :func:`highpass_gain`; ``floor`` is that plus three standard
    errors of the two means (each from the samples it holds so far, at most ``2 tau / dt``
    and ``2 noise_window tau / dt``), so that ``total > floor`` for a signal of noise alone
    with a probability of about 0.1 % (plus what rounding leaves in a noise-free signal).
    ``state``: a dict (empty to start) that carries the filters between slices."""
    b, n, ch = v.shape
    if not state:
        # the low-pass starts steady at the mean of the first ``tau`` (not at the first
        # sample, whose noise would read as a fluctuation until the low-pass has forgotten it)
        head = v[:, : max(1, min(n, round(tau / dt)))]
        with np.errstate(invalid="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            start = np.nanmean(head, axis=1)
        state.update(lp=lowpass_state_at(start, tau, dt), ms=running_mean_state(b, 1),
                     noise=running_mean_state(b, 1), prev=np.full((b, 1, ch), np.nan),
                     count=np.zeros(b))
    hp = v - lowpass(v, tau, dt, state=state["lp"])
    total = running_mean(np.sum(hp**2, axis=-1, keepdims=True), tau, dt, state=state["ms"])
    dv = np.diff(v, axis=1, prepend=state["prev"])  # NaN first: no difference yet
    state["prev"] = v[:, -1:].copy()
    noise = running_mean(0.5 * np.sum(dv**2, axis=-1, keepdims=True), noise_window * tau, dt,
                         state=state["noise"])
    # a mean of k squares of ch channels has the relative variance 2 / (ch k)
    k = state["count"][:, None] + np.arange(1, n + 1)
    state["count"] = k[:, -1].copy()
    rel = np.sqrt(2.0 / (ch * np.minimum(k, 2.0 * tau / dt))
                  + 2.0 / (ch * np.minimum(k, 2.0 * noise_window * tau / dt)))
    floor = highpass_gain(*butterworth2(tau, dt)) * noise[..., 0] * (1.0 + 3.0 * rel)
    # and what rounding leaves in a noise-free signal (1e-8 of its size, squared)
    floor += 1e-16 * np.sum((v - hp) ** 2, axis=-1)
    return total[..., 0], floor


@functools.lru_cache(maxsize=32)
def highpass_gain(b0: float, b1: float, b2: float, a1: float, a2: float) -> float:
    """The fraction of a white input's variance in ``x - LP(x)`` for the low-pass ``LP``
    with these coefficients: the sum of squares of the impulse response of ``1 - LP``."""
    h = np.zeros(4096)
    z1 = z2 = 0.0
    for k in range(h.size):
        u = 1.0 if k == 0 else 0.0
        y = b0 * u + z1
        z1 = b1 * u - a1 * y + z2
        z2 = b2 * u - a2 * y
        h[k] = y
    h = -h
    h[0] += 1.0
    return float(np.sum(h * h))


def norm3(v: np.ndarray) -> np.ndarray:
    """Euclidean norm over the last axis (3); faster than ``np.linalg.norm`` on (B, N, 3)."""
    return np.sqrt(v[..., 0] * v[..., 0] + v[..., 1] * v[..., 1] + v[..., 2] * v[..., 2])


def ffill(x: np.ndarray, last: np.ndarray | None = None,
           fill: np.ndarray | None = None) -> np.ndarray:
    """Forward-fill NaN along axis 1 (leading NaN from the mean of the finite values; 0 if
    none).  For a slice of a longer series: ``last`` (B, C), updated in place, the last
    filled value before the slice (NaN: none yet), and ``fill`` (B, C) the value of leading
    NaN (the mean over the whole series)."""
    started = last is not None and bool(np.all(np.isfinite(last)))
    if np.all(np.isfinite(x)):
        if last is not None and x.shape[1]:
            last[:] = x[:, -1]
        return x
    out = np.array(x, dtype=float)
    bad = ~np.isfinite(out)
    n = out.shape[1]
    idx = np.where(~bad, np.arange(n).reshape((1, n) + (1,) * (out.ndim - 2)), 0)
    idx = np.maximum.accumulate(idx, axis=1)
    out = np.take_along_axis(out, idx, axis=1)
    still = ~np.isfinite(out)
    if np.any(still):
        if started:
            firsts = last[:, None]
        elif fill is not None:
            firsts = fill[:, None]
        else:
            firsts = np.nan_to_num(np.nanmean(np.where(np.isfinite(x), x, np.nan), axis=1,
                                              keepdims=True))
        out = np.where(still, firsts, out)
    if last is not None and n:
        last[:] = out[:, -1]
    return out


def held_for(cond: np.ndarray, samples: int, carry: np.ndarray | None = None) -> np.ndarray:
    """True where ``cond`` (B, N) has held for at least ``samples`` consecutive samples.
    ``carry`` (B,) int64, updated in place: how long ``cond`` had held before this slice (0 at
    the start of a log)."""
    n = cond.shape[1]
    k = np.arange(n)
    last_false = np.maximum.accumulate(np.where(~cond, k, -1), axis=1)
    before = 0 if carry is None else carry[:, None]
    length = np.where(last_false >= 0, k - last_false, k + 1 + before)
    if carry is not None and n:
        carry[:] = length[:, -1]
    return length >= samples


@njit
def lp_start(x, b, z, u, b0, b2, a2):
    """Start a low-pass ``z`` of run ``b`` of ``x`` at rest on its first finite sample ``u``."""
    for c in range(3):
        u[c] = 0.0
        for k in range(x.shape[1]):
            if math.isfinite(x[b, k, c]):
                u[c] = x[b, k, c]
                break
        z[c, 0] = u[c] * (1.0 - b0)
        z[c, 1] = u[c] * (b2 - a2)


@njit(unliteral=True)
def lp_load(state, b, at, z, u):
    """Low-pass ``z`` (3, 2) and held input ``u`` (3) from ``state[b, at : at + 9]``."""
    for c in range(3):
        z[c, 0] = state[b, at + 2 * c]
        z[c, 1] = state[b, at + 2 * c + 1]
        u[c] = state[b, at + 6 + c]


@njit(unliteral=True)
def lp_save(state, b, at, z, u):
    for c in range(3):
        state[b, at + 2 * c] = z[c, 0]
        state[b, at + 2 * c + 1] = z[c, 1]
        state[b, at + 6 + c] = u[c]
