"""Plausibility of a sensor log's units and time base, from more than the peak values.

Used by :class:`~dualarc.sensors.log.SensorLog` validation (``metadata['unit_check'] = False``
switches every check here off).  Everything is vectorised and bounded: at most
:data:`MAX_WINDOW_SAMPLES` samples per run and :data:`MAX_RUNS` runs are examined, so a check
costs milliseconds whatever the length of the log.

Time
    The median step must give a sample rate between :data:`MIN_RATE_HZ` and
    :data:`MAX_RATE_HZ`; a log outside names the implied rate and the likely unit (time in ms,
    us or ns gives 1e-3, 1e-6, 1e-9 of the true rate).

Gyro in deg/s instead of rad/s (:func:`gyro_unit_evidence`)
    *Rotation agreement.*  In windows of :data:`WINDOW_S` where the specific force is about one
    g (quasi-static: it is then mostly gravity), the direction of the accelerometer reading
    turns as the gyro says: ``d f/dt = -w x f``.  The gyro's rotation over the window
    (``sum w dt``) is applied to the direction at the window's start, once reading the gyro as
    rad/s and once as deg/s, and compared with the direction at its end.  Windows where the
    accelerometer turned by at least :data:`MIN_TURN_DEG` vote: for deg/s when the deg/s reading
    explains the turn (misfit under half of it) while the rad/s reading overshoots (misfit
    over twice the turn, plus :data:`VOTE_MARGIN_DEG`); for rad/s the other way round.  A
    gyro in deg/s read as rad/s turns 57 times too far, so a flight log peaking at 24 deg/s
    is caught as surely as one at 500 deg/s.  Thrust-dominated flight (a coordinated turn, a
    multirotor) turns the gyro while the accelerometer stays along the body's z axis: those
    windows do not turn the accelerometer, so they do not vote.
    *Rest.*  Windows where the accelerometer is steady (direction fixed to
    :data:`REST_TURN_DEG`, magnitude within :data:`REST_G_TOL` of g) are at rest or in
    uniform motion: the gyro's white noise there (first differences / sqrt 2) above
    :data:`REST_NOISE_LIMIT` rad/s per sample (about 3 deg/s, 10x the noisiest MEMS gyro), or
    its rotation of the gravity direction above :data:`REST_RATE_LIMIT` rad/s while the
    accelerometer says the direction did not move, point to deg/s (bias and noise read 57
    times too large).  When the spec's noise level is known (``metadata['gyro_noise_std']``),
    a measured noise 20-200x the spec says the same.
    *Peak.*  Values beyond :data:`GYRO_DEG_LIMIT` (about 2000 deg/s as rad/s) in more than
    :data:`OUTLIER_FRACTION` of the samples, with nothing that says rad/s, are deg/s; fewer
    are isolated outliers (corrupted or saturated samples): kept and flagged, not a unit
    error.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..units import DEG, G0

__all__ = [
    "GYRO_DEG_LIMIT",
    "MAX_RATE_HZ",
    "MIN_RATE_HZ",
    "GyroEvidence",
    "Peaks",
    "gyro_unit_evidence",
    "nanmedian_blocks",
    "peaks",
    "subsample",
    "time_unit_problem",
]

#: Sample rates a log may have (Hz): outside, the time column is in another unit.
MIN_RATE_HZ = 1.0
MAX_RATE_HZ = 10_000.0
#: Gyro values above this (rad/s, about 2000 deg/s: the largest full scale of common MEMS
#: gyros) cannot be rad/s.
GYRO_DEG_LIMIT = 35.0
#: Above this fraction of the samples, values beyond GYRO_DEG_LIMIT are not outliers.
OUTLIER_FRACTION = 0.01
#: Specific force beyond this (m/s^2, about 1000 g) is an outlier whatever the unit.
ACCEL_OUTLIER_LIMIT = 1.0e4

#: Window of the rotation comparison (s) and averaging at its ends (s).
WINDOW_S = 1.0
END_AVERAGE_S = 0.05
#: Samples examined per run at most (windows are spread over the log), and runs at most.
MAX_WINDOW_SAMPLES = 50_000
MAX_RUNS = 4
#: Quasi-static windows: |f| within this fraction of g at both ends.
QUASI_STATIC_G_TOL = 0.05
#: A window votes when the accelerometer turned by at least this much (deg).
MIN_TURN_DEG = 2.0
VOTE_MARGIN_DEG = 2.0
#: Verdicts need this many voting windows.
MIN_VOTES = 3
#: Rest windows: accelerometer direction fixed to this (deg) and |f| within this of g.
REST_TURN_DEG = 0.5
REST_G_TOL = 0.03
#: Rest: rate perpendicular to gravity (rad/s) above which the gyro looks like deg/s.
REST_RATE_LIMIT = 0.2
MIN_REST_WINDOWS = 3
#: White noise per sample (rad/s, about 3 deg/s) and median |w| of the calmest tenth of the
#: log (rad/s, about 6 deg/s) above which a gyro looks like deg/s (two weak indications).
NOISE_LIMIT = 0.05
CALM_RATE_LIMIT = 0.1
#: A peak above this (rad/s, about 570 deg/s) is a weak sign too (fast only for aerobatic
#: multirotors and hand-held waving).
PEAK_WEAK_LIMIT = 10.0
#: Reference comparison: window (s), least turn of the reference (deg), windows needed.
REF_WINDOW_S = 0.2
REF_MIN_TURN_DEG = 1.0
MIN_REF_WINDOWS = 5


def median_step(time: np.ndarray, most: int = 1_000_000) -> float:
    """Median time step, from at most ``most`` steps spread over the log (bounded memory)."""
    k = max(1, -(-(time.size - 1) // most))
    return float(np.median(time[1::k] - time[:-1:k]))


def time_unit_problem(time: np.ndarray) -> str | None:
    """``None`` when the median step of ``time`` gives a rate in 1 Hz - 10 kHz; otherwise
    the sentence saying what is wrong and the likely unit."""
    if time.size < 2:
        return None
    step = median_step(time)
    if not (math.isfinite(step) and step > 0.0):
        return None
    rate = 1.0 / step
    if MIN_RATE_HZ <= rate <= MAX_RATE_HZ:
        return None
    text = (f"the median time step {step:.6g} implies a sample rate of {rate:.6g} Hz, "
            f"outside {MIN_RATE_HZ:g} Hz - {MAX_RATE_HZ:g} Hz")
    if rate < MIN_RATE_HZ:
        for unit, factor, how in (("milliseconds", 1e-3, "divide by 1e3"),
                                  ("microseconds", 1e-6, "divide by 1e6"),
                                  ("nanoseconds", 1e-9, "divide by 1e9")):
            if MIN_RATE_HZ <= rate / factor <= MAX_RATE_HZ:
                return (f"{text}: time looks like it is in {unit} (that would be "
                        f"{rate / factor:.6g} Hz); convert to seconds ({how})")
        return f"{text}: give time in seconds"
    return (f"{text}: give time in seconds (is it in minutes or hours, or are samples "
            "repeated?)")


@dataclass
class GyroEvidence:
    """What the data say about the gyro's unit (see the module docstring)."""

    verdict: str | None = None  # "deg/s", "rad/s" or None (no evidence either way)
    reasons: list[str] = field(default_factory=list)
    votes_verdict: str | None = None
    noise: float | None = None
    calm_rate: float | None = None
    reference_ratio: float | None = None
    reference_windows: int = 0
    votes_deg: int = 0
    votes_rad: int = 0
    voting_windows: int = 0
    rest_windows: int = 0
    rest_noise: float | None = None
    rest_rate: float | None = None
    big_samples: int = 0
    big_fraction: float = 0.0
    max_abs: float = 0.0
    first_big: tuple[int, int] | None = None  # (run, sample)

    def summary(self) -> dict[str, Any]:
        return {"verdict": self.verdict, "noise_per_sample": self.noise,
                "calm_rate": self.calm_rate, "reference_ratio": self.reference_ratio,
                "reference_windows": self.reference_windows, "votes_deg_s": self.votes_deg,
                "votes_rad_s": self.votes_rad, "voting_windows": self.voting_windows,
                "rest_windows": self.rest_windows, "rest_noise": self.rest_noise,
                "rest_rate": self.rest_rate}


def _rotate(v: np.ndarray, rv: np.ndarray) -> np.ndarray:
    """Rotate vectors ``v`` (K, 3) by rotation vectors ``rv`` (K, 3) (Rodrigues)."""
    ang = np.linalg.norm(rv, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        k = np.where(ang > 0.0, rv / np.where(ang > 0.0, ang, 1.0), 0.0)
    c, s = np.cos(ang), np.sin(ang)
    kv = np.sum(k * v, axis=-1, keepdims=True)
    return v * c + np.cross(k, v) * s + k * kv * (1.0 - c)


def _angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle (rad) between unit vectors, well conditioned."""
    return 2.0 * np.arctan2(np.linalg.norm(a - b, axis=-1), np.linalg.norm(a + b, axis=-1))


def _windows(n: int, step: float, time_span: float) -> tuple[np.ndarray, int, int] | None:
    """Window starts, window length and end-average length in samples; None if the log is
    too short."""
    length = round(WINDOW_S / step)
    if length < 4 or time_span < 2.0 * WINDOW_S:
        return None
    m = max(1, round(END_AVERAGE_S / step))
    m = min(m, length // 4)
    count = (n - 1) // length
    if count < 2:
        return None
    keep = max(2, min(count, MAX_WINDOW_SAMPLES // length))
    starts = np.linspace(0, count - 1, keep).round().astype(np.int64) * length
    return np.unique(starts), length, m


#: Samples per chunk of the full-length scans (bounded temporaries for long logs).
CHUNK = 1 << 18


@dataclass
class Peaks:
    """Rows (run, sample) of ``x`` (B, N, K) whose largest ``|x|`` (or norm) exceeds a
    limit: how many, the first few, and the largest value (NaN ignored; with ``norm``, the
    largest norm only where some row exceeds the limit)."""

    count: int = 0
    max_abs: float = 0.0
    first: tuple[int, int] | None = None
    rows: list[tuple[int, int]] = field(default_factory=list)
    values: list[float] = field(default_factory=list)


def peaks(x: np.ndarray, limit: float, *, norm: bool = False, keep: int = 20) -> Peaks:
    """Scan ``x`` (B, N, K) in chunks of :data:`CHUNK` samples for rows beyond ``limit``
    (largest component, or the norm with ``norm=True``); memory bounded by the chunk."""
    out = Peaks()
    if x.size == 0:
        return out
    with np.errstate(invalid="ignore", over="ignore"):
        for a in range(0, x.shape[1], CHUNK):
            c = x[:, a : a + CHUNK]
            top = float(np.max(np.abs(c)))  # fast whole-chunk bound (NaN if any NaN)
            bound = top * math.sqrt(c.shape[-1]) if norm else top
            if bound <= limit:  # nothing beyond the limit here (a NaN comparison is False)
                out.max_abs = max(out.max_abs, top if not norm else out.max_abs)
                continue
            m = np.linalg.norm(c, axis=-1) if norm else np.max(np.abs(c), axis=-1)
            m = np.where(np.isnan(m), 0.0, m)
            out.max_abs = max(out.max_abs, float(m.max()))
            big = m > limit
            if not big.any():
                continue
            out.count += int(big.sum())
            if len(out.rows) < keep:
                runs, samples = np.nonzero(big)
                order = np.lexsort((runs, samples))[: keep - len(out.rows)]
                for i in order:
                    out.rows.append((int(runs[i]), int(samples[i]) + a))
                    out.values.append(float(m[runs[i], samples[i]]))
    if out.rows:
        out.first = out.rows[0]
    return out


def subsample(n: int, most: int = 1_000_000) -> slice:
    """A stride that keeps at most ``most`` of ``n`` samples (for medians of long logs)."""
    return slice(None, None, max(1, -(-n // most)))


#: Values a bounded median (:func:`nanmedian_blocks`) gathers at most to select among.
MEDIAN_GATHER = 1 << 20
_SIGN = np.uint64(1 << 63)
_DIGIT = 16  # bits of the key a pass narrows by (a histogram of 65,536 bins)


def _keys(x: np.ndarray) -> np.ndarray:
    """The non-NaN values of ``x`` as float64 bit patterns that sort as the values do."""
    x = np.asarray(x, dtype=np.float64).ravel()
    bits = x[~np.isnan(x)].view(np.uint64)
    return np.where(bits >= _SIGN, ~bits, bits | _SIGN)


def _from_key(key: np.uint64) -> float:
    bits = key ^ _SIGN if key >= _SIGN else ~key
    return float(np.array([bits], dtype=np.uint64).view(np.float64)[0])


def nanmedian_blocks(blocks: Callable[[], Iterable[np.ndarray]]) -> tuple[float, int]:
    """``np.nanmedian`` of the values ``blocks()`` yields (float arrays, any shape), exactly
    (the middle value, or the mean of the two middle ones as ``np.median`` takes it), and how
    many are finite; NaN for no value.  Memory bounded by a block and
    :data:`MEDIAN_GATHER` values: a pass counts the values per leading 16 bits of their bit
    patterns (sorted as the values), each further pass narrows the rank's bin by 16 more
    bits until it holds no more than :data:`MEDIAN_GATHER` values, which one more pass
    gathers to select from (``blocks()`` is called once per pass: 2 to 5 passes, one more
    for an even count)."""
    hist = np.zeros(1 << _DIGIT, dtype=np.int64)
    n = finite = 0
    for b in blocks():
        k = _keys(b)
        n += k.size
        finite += int(np.count_nonzero(np.isfinite(np.asarray(b, dtype=np.float64))))
        hist += np.bincount((k >> np.uint64(64 - _DIGIT)).astype(np.intp),
                            minlength=1 << _DIGIT)
    if n == 0:
        return math.nan, 0
    low = _select(blocks, (n - 1) // 2, hist)
    if n % 2:
        return _from_key(low), finite
    below, above = 0, None  # the values up to the lower middle one, the least one above it
    for b in blocks():
        k = _keys(b)
        below += int(np.count_nonzero(k <= low))
        up = k[k > low]
        if up.size:
            above = up.min() if above is None else min(above, up.min())
    high = low if below > n // 2 or above is None else above
    return float(np.mean(np.array([_from_key(low), _from_key(high)]))), finite


def _select(blocks: Callable[[], Iterable[np.ndarray]], rank: int, hist: np.ndarray
            ) -> np.uint64:
    """The key of rank ``rank`` (0-based) among the keys of ``blocks()``, ``hist`` the
    count per leading :data:`_DIGIT` bits (:func:`nanmedian_blocks`)."""
    prefix, known = 0, 0
    while True:
        cum = np.cumsum(hist)
        d = int(np.searchsorted(cum, rank, side="right"))
        rank -= int(cum[d - 1]) if d else 0
        prefix, known = (prefix << _DIGIT) | d, known + _DIGIT
        if known == 64:
            return np.uint64(prefix)
        shift, want = np.uint64(64 - known), np.uint64(prefix)
        if int(hist[d]) <= MEDIAN_GATHER:
            part = [k[(k >> shift) == want] for k in map(_keys, blocks())]
            return np.partition(np.concatenate(part), rank)[rank]
        hist = np.zeros(1 << _DIGIT, dtype=np.int64)
        low = np.uint64((1 << _DIGIT) - 1)
        for b in blocks():
            k = _keys(b)
            k = k[(k >> shift) == want]
            hist += np.bincount(((k >> np.uint64(64 - known - _DIGIT)) & low).astype(np.intp),
                                minlength=1 << _DIGIT)


def _robust_noise(w: np.ndarray) -> float | None:
    """White-noise std per sample from first differences, robustly (MAD), mean over axes."""
    d = np.diff(w, axis=0)
    d = d[np.all(np.isfinite(d), axis=-1)]
    if d.shape[0] < 8:
        return None
    mad = np.median(np.abs(d - np.median(d, axis=0)), axis=0)
    return float(np.mean(mad) * 1.4826 / math.sqrt(2.0))


def _calm_rate(w: np.ndarray, length: int) -> float | None:
    """``|mean w|`` over windows of ``length`` samples (the mean removes the white noise: a
    noisy gyro at rest is not turning), at the calmest tenth of the windows."""
    nw = w.shape[0] // length
    if nw < 2:
        return None
    blocks = w[: nw * length].reshape(nw, length, 3)
    with np.errstate(all="ignore"), warnings.catch_warnings():
        # a window with no finite sample has no mean (NaN, dropped below): not worth a warning
        warnings.simplefilter("ignore", RuntimeWarning)
        mean = np.nanmean(blocks, axis=1) if np.isnan(blocks).any() else blocks.mean(axis=1)
        mags = np.linalg.norm(mean, axis=-1)
    mags = mags[np.isfinite(mags)]
    return float(np.percentile(mags, 10)) if mags.size >= 2 else None


def _reference_ratio(time: np.ndarray, w: np.ndarray, q: np.ndarray) -> tuple[float, int]:
    """Median ratio of the gyro's rotation angle (read as rad/s) to the reference's, over
    windows of :data:`REF_WINDOW_S` where the reference turned by more than
    :data:`REF_MIN_TURN_DEG`; and the number of such windows."""
    n = time.size
    step = median_step(time)
    length = max(2, round(REF_WINDOW_S / step))
    count = (n - 1) // length
    if count < 1:
        return math.nan, 0
    keep = max(1, min(count, MAX_WINDOW_SAMPLES // length))
    starts = np.unique(np.linspace(0, count - 1, keep).round().astype(np.int64) * length)
    ends = starts + length
    idx = starts[:, None] + np.arange(length)[None, :]
    with np.errstate(all="ignore"):
        dts = time[idx + 1] - time[idx]
        theta = np.linalg.norm(np.sum(w[idx] * dts[..., None], axis=1), axis=-1)
        dot = np.abs(np.sum(q[starts] * q[ends], axis=-1))
        ref = 2.0 * np.arccos(np.clip(dot, 0.0, 1.0))
        ok = np.isfinite(theta) & np.isfinite(ref) & (ref > REF_MIN_TURN_DEG * DEG)
        if not np.any(ok):
            return math.nan, 0
        return float(np.median(theta[ok] / ref[ok])), int(ok.sum())


def gyro_unit_evidence(time: np.ndarray, gyro: np.ndarray, accel: np.ndarray, *,
                       reference: np.ndarray | None = None, gravity: float = G0,
                       noise_spec: float | None = None) -> GyroEvidence:
    """Evidence on the gyro's unit from ``time`` (N,), ``gyro`` (B, N, 3), ``accel``
    (B, N, 3) and, when given, the reference quaternions (B, N, 4) (NaN allowed; never
    raises).  See the module docstring for the tests and :class:`GyroEvidence` for the
    result."""
    ev = GyroEvidence()
    pk = peaks(gyro, GYRO_DEG_LIMIT)
    ev.big_samples, ev.max_abs, ev.first_big = pk.count, pk.max_abs, pk.first
    ev.big_fraction = pk.count / max(1, gyro.shape[0] * gyro.shape[1])
    n = time.size
    if n < 8:
        return ev
    step = median_step(time)
    if not (math.isfinite(step) and step > 0.0):
        return ev
    runs = np.unique(np.linspace(0, gyro.shape[0] - 1, min(gyro.shape[0], MAX_RUNS)).round()
                     .astype(np.int64))
    _noise_evidence(ev, gyro, runs, step)
    win = _windows(n, step, float(time[-1] - time[0]))
    if reference is not None:
        _reference_evidence(ev, time, gyro, reference, runs)
    if win is not None:
        _rotation_votes(ev, time, gyro, accel, runs, win, gravity)
    strong_deg, strong_rad = _strong_evidence(ev, noise_spec)
    weak = _weak_evidence(ev)
    if strong_rad:
        ev.verdict = "rad/s"
    elif strong_deg:
        ev.verdict = "deg/s"
        ev.reasons = strong_deg + weak
    elif len(weak) >= 2:  # two independent weak signs (noise, calm stretch, peak)
        ev.verdict = "deg/s"
        ev.reasons = weak
    return ev


def _noise_evidence(ev: GyroEvidence, gyro: np.ndarray, runs: np.ndarray,
                    step: float) -> None:
    """The gyro's white noise and its calmest rate (medians over ``runs``) into ``ev``, from
    whole windows spread over the log."""
    n = gyro.shape[1]
    # samples examined per run: whole windows spread over the log, a bounded number
    wlen = max(4, round(WINDOW_S / step))
    sel = None if n <= MAX_WINDOW_SAMPLES else _spread(n, wlen)
    noises, calms = [], []
    for b in runs:
        w = gyro[b][:] if sel is None else gyro[b][sel]  # an array (of a block-read log too)
        noise = _robust_noise(w)
        if noise is not None:
            noises.append(noise)
        calm = _calm_rate(w, wlen)
        if calm is not None:
            calms.append(calm)
    ev.noise = float(np.median(noises)) if noises else None
    ev.calm_rate = float(np.median(calms)) if calms else None


def _reference_evidence(ev: GyroEvidence, time: np.ndarray, gyro: np.ndarray,
                        reference: np.ndarray, runs: np.ndarray) -> None:
    """How far the gyro read as rad/s turns against the reference attitude (the median
    ratio over ``runs``, with enough windows) into ``ev``."""
    ratios, counts = [], 0
    for b in runs:
        r, c = _reference_ratio(time, gyro[b], reference[b])
        if c:
            ratios.append(r)
            counts += c
    if counts >= MIN_REF_WINDOWS:
        ev.reference_ratio = float(np.median(ratios))
        ev.reference_windows = counts


def _strong_evidence(ev: GyroEvidence, noise_spec: float | None) -> tuple[list[str], bool]:
    """The strong signs of deg/s (their sentences) and whether any strong sign says rad/s:
    the rotation votes, the reference attitude, the spec's noise, the peaks."""
    strong_deg, strong_rad = [], False
    if ev.votes_verdict == "deg/s":
        strong_deg.append(
            f"the accelerometer's change of direction in {ev.votes_deg} of "
            f"{ev.voting_windows} quasi-static {WINDOW_S:g} s windows is what the gyro gives "
            "read as deg/s, and 57 times less than it gives read as rad/s")
    elif ev.votes_verdict == "rad/s":
        strong_rad = True
    if ev.reference_ratio is not None:
        if 20.0 < ev.reference_ratio < 200.0:
            strong_deg.append(
                f"read as rad/s it turns {ev.reference_ratio:.1f} times as far as the log's "
                f"reference attitude ({ev.reference_windows} windows of {REF_WINDOW_S:g} s; "
                "deg/s: 57)")
        elif 0.5 < ev.reference_ratio < 2.0:
            strong_rad = True
    if noise_spec is not None and noise_spec > 0.0 and ev.noise is not None:
        ratio = ev.noise / noise_spec
        if ratio > 20.0:
            strong_deg.append(
                f"its white noise, {ev.noise:.3g} per sample, is {ratio:.0f} times the log's "
                f"gyro_noise_std {noise_spec:.3g} rad/s (deg/s: 57)")
        elif 0.3 < ratio < 5.0:
            strong_rad = True  # the noise is the spec's, in rad/s
    if not strong_rad and ev.big_fraction > OUTLIER_FRACTION:
        strong_deg.insert(0, (
            f"max |w| = {ev.max_abs:.1f}; {100 * ev.big_fraction:.1f} % of the samples beyond "
            f"{GYRO_DEG_LIMIT:g} rad/s (about 2000 deg/s, the largest full scale of common "
            "gyros)"))
    return strong_deg, strong_rad


def _weak_evidence(ev: GyroEvidence) -> list[str]:
    """The weak signs of deg/s (their sentences): the noise, a calm stretch that still
    turns, the peak."""
    weak = []
    noisy = [x for x in (ev.noise, ev.rest_noise) if x is not None and x > NOISE_LIMIT]
    if noisy:
        weak.append(
            f"its white noise is {max(noisy):.3g} per sample: {max(noisy) / DEG:.0f} deg/s as "
            f"rad/s, implausible for a gyro (MEMS: 0.01-0.5 deg/s)")
    calm = []
    if ev.calm_rate is not None and ev.calm_rate > CALM_RATE_LIMIT:
        calm.append(f"even its calmest tenth of the log reads a median {ev.calm_rate:.3g} "
                    f"({ev.calm_rate / DEG:.0f} deg/s as rad/s)")
    if ev.rest_rate is not None and ev.rest_rate > REST_RATE_LIMIT:
        calm.append(f"while the accelerometer's direction stays fixed it turns gravity at a "
                    f"median {ev.rest_rate:.3g} ({ev.rest_rate / DEG:.0f} deg/s as rad/s)")
    if calm:
        weak.append(calm[0])
    if ev.max_abs > PEAK_WEAK_LIMIT:
        weak.append(f"its peak {ev.max_abs:.3g} would be {ev.max_abs / DEG:.0f} deg/s as rad/s")
    return weak


def _spread(n: int, length: int) -> np.ndarray:
    """Indices of whole windows of ``length`` samples spread over ``n`` samples, at most
    :data:`MAX_WINDOW_SAMPLES` in all."""
    count = max(1, n // length)
    keep = max(1, min(count, MAX_WINDOW_SAMPLES // length))
    starts = np.unique(np.linspace(0, count - 1, keep).round().astype(np.int64) * length)
    return (starts[:, None] + np.arange(length)[None, :]).ravel()


def _rotation_votes(ev: GyroEvidence, time, gyro, accel, runs, win, gravity) -> None:
    """The rotation-agreement and rest tests (module docstring), into ``ev``."""
    starts, length, m = win
    idx = starts[:, None] + np.arange(length)[None, :]          # (K, L)
    dts = time[idx + 1] - time[idx]                               # step after each sample
    lo = (m - 1) // 2
    hi = length - m + 1 + (m - 1) // 2                            # centre of the end average
    e_rad, e_deg, turn, rest_noise, rest_rate = [], [], [], [], []
    with np.errstate(all="ignore"):
        for b in runs:
            w = gyro[b][idx]                                      # (K, L, 3)
            f = accel[b]
            f0 = f[starts[:, None] + np.arange(m)[None, :]].mean(axis=1)
            f1 = f[(starts + length - m)[:, None] + np.arange(m)[None, :]].mean(axis=1)
            n0, n1 = np.linalg.norm(f0, axis=-1), np.linalg.norm(f1, axis=-1)
            theta = np.sum(w[:, lo:hi] * dts[:, lo:hi, None], axis=1)
            ok = (np.all(np.isfinite(theta), axis=-1) & np.isfinite(n0) & np.isfinite(n1)
                  & (np.abs(n0 / gravity - 1.0) < QUASI_STATIC_G_TOL)
                  & (np.abs(n1 / gravity - 1.0) < QUASI_STATIC_G_TOL)
                  & (np.linalg.norm(theta, axis=-1) < 1e6))
            if not np.any(ok):
                continue
            u0, u1, th = f0[ok] / n0[ok, None], f1[ok] / n1[ok, None], theta[ok]
            a = _angle(u0, u1)
            # a direction fixed in the navigation frame turns by -theta in the body frame
            e_rad.append(_angle(_rotate(u0, -th), u1))
            e_deg.append(_angle(_rotate(u0, -th * DEG), u1))
            turn.append(a)
            fn = np.linalg.norm(f[idx[ok]], axis=-1)
            steady = ((a < REST_TURN_DEG * DEG)
                      & (np.abs(n0[ok] / gravity - 1.0) < REST_G_TOL)
                      & (np.max(np.abs(fn / gravity - 1.0), axis=1) < 5.0 * REST_G_TOL))
            if np.any(steady):
                ws = w[ok][steady]
                d = np.diff(ws, axis=1)
                rest_noise.append(np.mean(np.std(d, axis=1), axis=-1) / math.sqrt(2.0))
                perp = np.linalg.norm(np.cross(th[steady], u0[steady]), axis=-1)
                span = np.sum(dts[ok][steady][:, lo:hi], axis=1)
                rest_rate.append(perp / span)
    if turn:
        e1, e2, a = np.concatenate(e_rad), np.concatenate(e_deg), np.concatenate(turn)
        voting = a > MIN_TURN_DEG * DEG
        margin = VOTE_MARGIN_DEG * DEG
        ev.voting_windows = int(voting.sum())
        ev.votes_deg = int(np.sum(voting & (e2 < 0.5 * a) & (e1 > 2.0 * a + margin)))
        ev.votes_rad = int(np.sum(voting & (e1 < 0.5 * a) & (e2 > 0.7 * a)))
        if ev.voting_windows >= MIN_VOTES:
            frac_deg = ev.votes_deg / ev.voting_windows
            frac_rad = ev.votes_rad / ev.voting_windows
            if frac_deg >= 0.5 and frac_deg > 3.0 * frac_rad:
                ev.votes_verdict = "deg/s"
            elif frac_rad >= 0.5 and frac_rad > 3.0 * frac_deg:
                ev.votes_verdict = "rad/s"
    if rest_noise:
        rn, rr = np.concatenate(rest_noise), np.concatenate(rest_rate)
        rn, rr = rn[np.isfinite(rn)], rr[np.isfinite(rr)]
        ev.rest_windows = int(rn.size)
        if rn.size >= MIN_REST_WINDOWS:
            ev.rest_noise = float(np.median(rn))
            ev.rest_rate = float(np.median(rr)) if rr.size else None
