"""Complementary filter with dynamic triggering (thesis Section 4.5, Eq 4.41).

For each of pitch and roll::

    x_hat = tau^2 s / (tau s + 1)^2 * x_dot_Euler + (2 tau s + 1) / (tau s + 1)^2 * x_man

with ``x_dot_Euler`` the Euler-angle rate from the rate gyro (Eq 2.22) and ``x_man`` the array's
attitude estimate.  The realisation used (exactly Eq 4.41)::

    x1_dot = x_dot_Euler + b + (2/tau)(x_man - x1),   b_dot = (x_man - x1) / tau^2,

whose output ``x1`` is the estimate; ``b`` absorbs a constant rate bias.

Dynamic triggering ("re-initialisation"): when two neighbouring sensors of an arc agree within
the threshold (0.0003 g longitudinal, 0.0005 g transverse) after the imposed loads are removed
(the pure-rotation readings of Eqs 4.12 and 4.22), gravity bisects the pair and the attitude is
known: ``theta = atan(-cos(phi) tan(theta_m))`` (``theta_m`` the mean angle of the pair, so
``theta = -theta_m`` wings level) for the longitudinal arc and ``phi = 90 deg - phi_m`` for the
transverse arc.  The filter's angle state is then reset to that value.  The trigger events are
part of the output.

The thesis does not publish the time constant ``tau``; it is a parameter here (default 1 s).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..validation import as_array, describe, positive

__all__ = ["ComplementaryConfig", "ComplementaryResult", "TriggerReadings", "complementary_filter",
           "trigger_angles"]


@dataclass(frozen=True)
class ComplementaryResult:
    """Pitch and roll (rad, (B, N)), with the trigger events.

    ``trigger_lon``/``trigger_lat`` (B, N) are the index of the lower sensor of the triggering
    pair (-1 where no trigger fired); ``trigger_pitch``/``trigger_roll`` (B, N) the attitude the
    trigger implied (NaN where none).
    """

    time: np.ndarray
    pitch: np.ndarray
    roll: np.ndarray
    trigger_lon: np.ndarray
    trigger_lat: np.ndarray
    trigger_pitch: np.ndarray
    trigger_roll: np.ndarray
    tau: float
    label: str
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def n_triggers(self) -> tuple[int, int]:
        """Number of longitudinal and transverse trigger events (all runs)."""
        return int(np.sum(self.trigger_lon >= 0)), int(np.sum(self.trigger_lat >= 0))


@dataclass(frozen=True)
class ComplementaryConfig:
    """The complementary filter's settings: ``tau`` (s, default 1; the thesis does not publish
    it) the time constant of Eq 4.41; ``threshold_lon`` and ``threshold_lat`` (g, default
    0.0003 and 0.0005: Section 4.5) how close two neighbouring pure-rotation readings of the
    longitudinal and the transverse arc must agree to trigger; ``reinitialise`` (default
    True): reset the angles at a trigger (False: the filter alone)."""

    tau: float = 1.0
    threshold_lon: float = 0.0003
    threshold_lat: float = 0.0005
    reinitialise: bool = True

    def __post_init__(self) -> None:
        positive("tau", self.tau, unit="s")
        positive("threshold_lon", self.threshold_lon, unit="g")
        positive("threshold_lat", self.threshold_lat, unit="g")
        if not isinstance(self.reinitialise, bool):
            raise TypeError(f"argument 'reinitialise' must be True or False; got "
                            f"{self.reinitialise!r}")


@dataclass(frozen=True)
class TriggerReadings:
    """What the dynamic triggering reads: the pure-rotation readings (g) of the longitudinal
    arc ``lon`` (B, N, n_lon) and the transverse arc ``lat`` (B, N, n_lat)
    (:func:`~dualarc.estimators.thesis_array.pure_rotation_readings`), and the arcs' sensor
    angles ``theta_i`` (n_lon,) and ``phi_i`` (n_lat,) rad."""

    lon: np.ndarray
    lat: np.ndarray
    theta_i: np.ndarray
    phi_i: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "lon", as_array("lon", self.lon, ndim=3))
        object.__setattr__(self, "lat", as_array("lat", self.lat, ndim=3))
        object.__setattr__(self, "theta_i", np.asarray(self.theta_i, dtype=float))
        object.__setattr__(self, "phi_i", np.asarray(self.phi_i, dtype=float))


def trigger_angles(theta_i, phi_i, roll_estimate=0.0):
    """Attitudes at which gravity bisects each neighbouring pair of sensors.

    Returns ``(pitch (..., n_lon - 1), roll (n_lat - 1,))`` in rad.  Pitch depends on the roll
    (``atan(-cos(phi) tan(theta_m))``); ``roll_estimate`` broadcasts against the leading axes.
    """
    th = np.asarray(theta_i, dtype=float)
    ph = np.asarray(phi_i, dtype=float)
    th_m = 0.5 * (th[:-1] + th[1:])
    ph_m = 0.5 * (ph[:-1] + ph[1:])
    cphi = np.cos(np.asarray(roll_estimate, dtype=float))[..., None]
    pitch = np.arctan(-cphi * np.tan(th_m))
    roll = 0.5 * np.pi - ph_m
    return pitch, roll


def complementary_filter(time, gyro, pitch_man, roll_man, triggers: TriggerReadings,
                         config: ComplementaryConfig | None = None, *, initial=None,
                         label: str = "complementary filter") -> ComplementaryResult:
    """Run Eq 4.41 with dynamic triggering over a record.

    ``gyro`` (B, N, 3) rad/s; ``pitch_man``/``roll_man`` (B, N) rad, the array attitude;
    ``triggers`` the pure-rotation readings and arc angles (:class:`TriggerReadings`);
    ``config`` the time constant and thresholds (:class:`ComplementaryConfig`, default its
    defaults).  ``initial`` = (pitch, roll) rad (default: the first array attitude).
    Integration: explicit Euler at the sample interval, as a digital filter would run.
    """
    cfg = ComplementaryConfig() if config is None else config
    if not isinstance(cfg, ComplementaryConfig):
        raise TypeError(f"argument 'config' must be a ComplementaryConfig; got {describe(cfg)}")
    if not isinstance(triggers, TriggerReadings):
        raise TypeError(f"argument 'triggers' must be a TriggerReadings; got "
                        f"{describe(triggers)}")
    t, w, th_m, ph_m = _checked_inputs(time, gyro, pitch_man, roll_man)
    lon, lat, th_i, ph_i = triggers.lon, triggers.lat, triggers.theta_i, triggers.phi_i
    tau = float(cfg.tau)
    b, n = w.shape[:2]
    pitch = np.empty((b, n))
    roll = np.empty((b, n))
    trig = _Triggers.empty(b, n)
    x_th, x_ph = _initial_angles(initial, th_m, ph_m, b)
    b_th = np.zeros(b)
    b_ph = np.zeros(b)
    k1, k2 = 2.0 / tau, 1.0 / tau**2
    _, roll_pairs = trigger_angles(th_i, ph_i)
    for k in range(n):
        if cfg.reinitialise:
            x_th = trig.pitch(k, lon[:, k, :], cfg.threshold_lon, th_i, ph_i, x_th, x_ph)
            x_ph = trig.roll(k, lat[:, k, :], cfg.threshold_lat, roll_pairs, x_ph)
        pitch[:, k] = x_th
        roll[:, k] = x_ph
        if k == n - 1:
            break
        dt = t[k + 1] - t[k]
        p, q, r = w[:, k, 0], w[:, k, 1], w[:, k, 2]
        sp, cp = np.sin(x_ph), np.cos(x_ph)
        phi_dot = p + (q * sp + r * cp) * np.tan(x_th)
        theta_dot = q * cp - r * sp
        e_th = th_m[:, k] - x_th
        e_ph = ph_m[:, k] - x_ph
        x_th = x_th + dt * (theta_dot + b_th + k1 * e_th)
        x_ph = x_ph + dt * (phi_dot + b_ph + k1 * e_ph)
        b_th = b_th + dt * k2 * e_th
        b_ph = b_ph + dt * k2 * e_ph
    return ComplementaryResult(t, pitch, roll, trig.lon, trig.lat, trig.th, trig.ph, tau, label,
                               {"threshold_lon_g": cfg.threshold_lon,
                                "threshold_lat_g": cfg.threshold_lat,
                                "reinitialise": cfg.reinitialise})


def _checked_inputs(time, gyro, pitch_man, roll_man):
    """:func:`complementary_filter`'s record as arrays, checked (shapes named)."""
    t = as_array("time", time, ndim=1)
    w = as_array("gyro", gyro, trailing=(3,), ndim=3)
    b, n = w.shape[:2]
    if t.size != n:
        raise ValueError(f"argument 'time' has {t.size} samples but 'gyro' has {n}")
    th_m = as_array("pitch_man", pitch_man, ndim=2)
    ph_m = as_array("roll_man", roll_man, ndim=2)
    for name, arr in (("pitch_man", th_m), ("roll_man", ph_m)):
        if arr.shape != (b, n):
            raise ValueError(f"argument '{name}' must have shape {(b, n)}; got {arr.shape}")
    return t, w, th_m, ph_m


def _initial_angles(initial, th_m: np.ndarray, ph_m: np.ndarray, b: int
                    ) -> tuple[np.ndarray, np.ndarray]:
    """The filter's starting pitch and roll (B,): ``initial`` or the first array attitude."""
    if initial is None:
        return th_m[:, 0].copy(), ph_m[:, 0].copy()
    init = as_array("initial", initial, trailing=(2,))
    return (np.broadcast_to(init[..., 0], (b,)).astype(float).copy(),
            np.broadcast_to(init[..., 1], (b,)).astype(float).copy())


@dataclass
class _Triggers:
    """The dynamic re-initialisation's events per run and sample: the pair index that fired
    (-1: none) and the angle it set, longitudinal (pitch) and lateral (roll)."""

    lon: np.ndarray
    lat: np.ndarray
    th: np.ndarray
    ph: np.ndarray

    @classmethod
    def empty(cls, b: int, n: int) -> _Triggers:
        return cls(np.full((b, n), -1, dtype=np.int64), np.full((b, n), -1, dtype=np.int64),
                   np.full((b, n), np.nan), np.full((b, n), np.nan))

    def pitch(self, k, lon_k, threshold, th_i, ph_i, x_th, x_ph) -> np.ndarray:
        """Pitch re-set where two longitudinal pure-rotation readings agree within
        ``threshold`` (g) at sample ``k``; returns the pitch."""
        d = np.abs(np.diff(lon_k, axis=-1))
        i = np.argmin(d, axis=-1)
        rows = np.arange(d.shape[0])
        fire = d[rows, i] < threshold
        if not np.any(fire):
            return x_th
        pitch_pairs, _ = trigger_angles(th_i, ph_i, x_ph)
        val = pitch_pairs[rows, i]
        self.lon[fire, k] = i[fire]
        self.th[fire, k] = val[fire]
        return np.where(fire, val, x_th)

    def roll(self, k, lat_k, threshold, roll_pairs, x_ph) -> np.ndarray:
        """Roll re-set where two lateral readings agree within ``threshold`` (g)."""
        d = np.abs(np.diff(lat_k, axis=-1))
        i = np.argmin(d, axis=-1)
        fire = d[np.arange(d.shape[0]), i] < threshold
        if not np.any(fire):
            return x_ph
        val = roll_pairs[i]
        self.lat[fire, k] = i[fire]
        self.ph[fire, k] = val[fire]
        return np.where(fire, val, x_ph)
