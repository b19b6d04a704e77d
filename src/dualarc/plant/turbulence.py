r"""MIL-F-8785C continuous atmospheric turbulence: Dryden and von Karman forming filters.

Everything here is SI: metres, seconds, m/s for the linear gust velocities and rad/s for the
angular gust rates.  Feet and knots appear only in this docstring and in the table constants, which
are converted once (through :mod:`dualarc.units`) when the module is imported.

Model
-----
Frozen-field turbulence seen by an aircraft flying at true airspeed ``V`` through a spatially fixed
gust field; spatial frequency ``Omega = omega / V`` (rad/m).  Gusts are resolved in body axes
(x forward, y right, z down): ``u_g, v_g, w_g`` (m/s) and ``p_g, q_g, r_g`` (rad/s).  ``b`` is the
wingspan, ``L_u, L_v, L_w`` the scale lengths, ``sigma_u, sigma_v, sigma_w`` the intensities and
``tau = L / V``.

Dryden forming filters (MIL-F-8785C; **not** MIL-HDBK-1797, which halves ``L_v, L_w`` and writes
``2L`` in their place)::

    H_u(s) = sigma_u sqrt(2 L_u / (pi V)) / (1 + tau_u s)
    H_v(s) = sigma_v sqrt(L_v / (pi V)) (1 + sqrt(3) tau_v s) / (1 + tau_v s)^2
    H_w(s) = sigma_w sqrt(L_w / (pi V)) (1 + sqrt(3) tau_w s) / (1 + tau_w s)^2

von Karman rational approximations (these are the forms the thesis prints as "Dryden" in its
Table 3.2)::

    H_u(s)   = sigma_u sqrt(2 L_u / (pi V)) (1 + 0.25 tau s) / (1 + 1.357 tau s + 0.1987 tau^2 s^2)
    H_v,w(s) = sigma sqrt(L / (pi V)) (1 + 2.7478 tau s + 0.3398 tau^2 s^2)
                                    / (1 + 2.9958 tau s + 1.9754 tau^2 s^2 + 0.1539 tau^3 s^3)

Angular gusts (the same for both models)::

    H_p(s) = sigma_w sqrt(0.8 / V) (pi / (4 b))^(1/6) / (L_w^(1/3) (1 + (4 b / (pi V)) s))
    H_q(s) = -(s / V) / (1 + (4 b / (pi V)) s) * H_w(s)
    H_r(s) = +(s / V) / (1 + (3 b / (pi V)) s) * H_v(s)

Sign convention: aerodynamic rates = body rates - gust rates, so ``q_g = -d w_g / dx`` (minus
sign on ``H_q``) and ``r_g = +d v_g / dx`` (plus sign on ``H_r``).  JSBSim uses ``+`` on both;
flip ``q`` before comparing.  ``H_q`` is applied to the ``w`` gust and shares its driving noise,
``H_r`` is applied to the ``v`` gust and shares its noise, ``p`` has its own noise: four
independent white-noise sources (u, v, w, p).  Every ``H`` above is strictly proper, so every
realisation has ``D = 0``.

The exact spectra (one-sided in ``Omega``, integrating over ``[0, inf)`` to ``sigma^2``)::

    Dryden:      Phi_u = sigma_u^2 (2 L_u / pi) / (1 + (L_u Omega)^2)
                 Phi_v,w = sigma^2 (L / pi) (1 + 3 (L Omega)^2) / (1 + (L Omega)^2)^2
    von Karman:  Phi_u = sigma_u^2 (2 L_u / pi) / (1 + (1.339 L_u Omega)^2)^(5/6)
                 Phi_v,w = sigma^2 (L / pi) (1 + (8/3)(1.339 L Omega)^2)
                                            / (1 + (1.339 L Omega)^2)^(11/6)
    both:        Phi_p = (sigma_w^2 / L_w) 0.8 (pi L_w / (4 b))^(1/3) / (1 + (4 b Omega / pi)^2)
                 Phi_q = (Omega^2 / (1 + (4 b Omega / pi)^2)) Phi_w
                 Phi_r = (Omega^2 / (1 + (3 b Omega / pi)^2)) Phi_v

The von Karman rational filters reproduce the exact spectra to within a ratio of 0.955-1.028 for
``0.01 <= omega L / V <= 10``; their output variance is about 0.96-0.97 ``sigma^2`` (the Dryden
forms are exact, variance ``sigma^2``).

PSD convention
--------------
:func:`analytic_psd` and :func:`exact_spectrum` return the **one-sided density per rad/s**,
``Phi(omega) = Phi(Omega = omega / V) / V``, with ``integral_0^inf Phi(omega) d omega = variance``.
The forming filters are driven by white noise of two-sided PSD ``pi`` (autocorrelation
``pi delta(t)``), for which the one-sided output density is exactly ``|H(j omega)|^2``.
:func:`scipy.signal.welch` with ``fs = 1 / dt`` (default ``return_onesided=True``,
``scaling='density'``) returns ``P(f)`` in units^2/Hz integrating over ``[0, fs/2]`` to the
variance; compare ``P(f) / (2 pi)`` with ``analytic_psd(2 pi f)``.  A record is the continuous
process sampled, so its spectrum is the aliased sum ``sum_k Phi(omega + k 2 pi / dt)``: compare
well below Nyquist.

Scale lengths and intensities (MIL-F-8785C)
-------------------------------------------
* Above 2000 ft: ``L_u = L_v = L_w`` = 1750 ft (Dryden) or 2500 ft (von Karman; the thesis's
  Table 3.3 uses 2500 ft), and ``sigma_u = sigma_v = sigma_w`` (thesis Eq 3.53) from
  MIL-F-8785C Figure 7 by probability of exceedance (light 1e-2, moderate 1e-3, severe 1e-5),
  interpolated linearly in altitude and in ``log10`` of the probability.
* Below 1000 ft (``h`` in ft, floored at 10 ft): ``L_w = h``,
  ``L_u = L_v = h / (0.177 + 0.000823 h)^1.2``; ``sigma_w = 0.1 W20``,
  ``sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4`` with ``W20`` = 15 / 30 / 45 kt for
  light / moderate / severe.
* 1000-2000 ft: linear interpolation in altitude between the two regimes.

Driving noise and discretisation
--------------------------------
:func:`generate_gusts` realises each noise group (``u``; ``v`` + ``r``; ``w`` + ``q``; ``p``) as a
continuous state-space system ``x' = A x + B n`` with ``E[n(t) n(t')] = pi delta(t - t')``, and
discretises it exactly: ``Phi = expm(A dt)`` and the process-noise covariance ``Qd`` by Van Loan's
method.  The initial state is drawn from the stationary covariance ``P = Phi P Phi^T + Qd``
(discrete Lyapunov equation), so every sample of the record, ``t = 0`` included, has the stationary
distribution.  (Drawing ``N(0, pi / dt)`` per zero-order-hold step and Euler-stepping the filters
approximates the same thing; with ``N(0, 1 / dt)`` the output comes out ``sqrt(pi)`` too small.)
Each group is stepped as ``x_{k+1} = Phi x_k + S n_k`` with ``S S^T = Qd`` (Cholesky), from
``x_0 = L0 n_0`` with ``L0 L0^T`` the stationary covariance; the groups are independent.

Draw order (fixed): ``rng.spawn(B)`` gives one child generator per run; run ``b`` draws its
standard normals from child ``b`` in time order, ``[k, j]`` for sample ``k = 0 .. N-1`` and
state ``j``, with the states stacked as ``[u filter | v filter, r lag | w filter, q lag | p
filter]`` (von Karman: 2 + 4 + 4 + 1 = 11 states; Dryden: 1 + 3 + 3 + 1 = 8).  Sample
``k = 0`` sets the initial state, sample ``k >= 1`` the noise of the step ``k-1 -> k``.  They
are drawn in chunks of whole time steps, which does not change the stream.  Hence the same
generator state gives the same record, run ``b`` of a batch is the same whatever the batch
size (member 0 of a batch of 4 equals a batch of 1 from the same generator state), and
``include_rates`` does not change the velocities.

Thesis misprints (the dual-arc accelerometer array thesis, Section 3.3)
-----------------------------------------------------------------------
* Table 3.2 is labelled "Dryden" but prints the von Karman rational approximations; it prints
  ``sigma_u`` in ``H_v`` and ``H_w`` (``sigma_v``, ``sigma_w`` belong there); as transcribed, the
  gains read ``sqrt(2/pi) L/V`` instead of ``sqrt(2 L / (pi V))`` and ``H_p`` lacks ``1/V`` under
  its root.
* Table 3.1 prints the ``Phi_u`` prefactor as ``2 sigma_u^2 / (V L_w)`` (it is
  ``2 sigma_u^2 L_u / (pi V)``), an extra factor 2 in ``Phi_v``, and ``-/+`` signs on the
  (non-negative) ``Phi_q`` and ``Phi_r``.  The forms above are the MIL-F-8785C ones.

References: MIL-F-8785C, *Flying Qualities of Piloted Airplanes* (1980), Sec. 3.7 and Figure 7;
thesis Tables 3.1-3.3 and Eq 3.53; Van Loan, "Computing integrals involving the matrix
exponential", IEEE TAC 23(3), 1978.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy import linalg, signal

from ..units import FT, KT
from ..validation import as_array, choice, generator, positive

__all__ = [
    "LEVELS",
    "GustRecord",
    "TurbulenceConfig",
    "TurbulenceModel",
    "analytic_psd",
    "exact_spectrum",
    "forming_filters",
    "generate_gusts",
    "scale_lengths",
    "smooth_gusts",
    "turbulence_intensities",
]

TurbulenceModel = Literal["dryden", "von_karman"]
_MODELS: tuple[str, ...] = ("dryden", "von_karman")

#: Probability of exceedance of each named turbulence level (MIL-F-8785C).
LEVELS: dict[str, float] = {"light": 1e-2, "moderate": 1e-3, "severe": 1e-5}

#: Wind speed at 20 ft for the low-altitude model, m/s (15 / 30 / 45 kt).
_W20: dict[str, float] = {"light": 15.0 * KT, "moderate": 30.0 * KT, "severe": 45.0 * KT}

#: Component names in record order.
COMPONENTS: tuple[str, ...] = ("u", "v", "w", "p", "q", "r")

# MIL-F-8785C Figure 7 (as tabulated in turbulence.md): altitude (ft) rows, probability columns,
# sigma in ft/s; converted to SI below.
_P_COLUMNS = np.array([2e-1, 1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6])
_H_ROWS_FT = np.array(
    [500, 1750, 3750, 7500, 15000, 25000, 35000, 45000, 55000, 65000, 75000, 80000], dtype=float
)
_SIGMA_TABLE_FTS = np.array(
    [
        [3.2, 4.2, 6.6, 8.6, 11.8, 15.6, 18.7],
        [2.2, 3.6, 6.9, 9.6, 13.0, 17.6, 21.5],
        [1.5, 3.3, 7.4, 10.6, 16.0, 23.0, 28.4],
        [0.0, 1.6, 6.7, 10.1, 15.1, 23.6, 30.2],
        [0.0, 0.0, 4.6, 8.0, 11.6, 22.1, 30.7],
        [0.0, 0.0, 2.7, 6.6, 9.7, 20.0, 31.0],
        [0.0, 0.0, 0.4, 5.0, 8.1, 16.0, 25.2],
        [0.0, 0.0, 0.0, 4.2, 8.2, 15.1, 23.1],
        [0.0, 0.0, 0.0, 2.7, 7.9, 12.1, 17.5],
        [0.0, 0.0, 0.0, 0.0, 4.9, 7.9, 10.7],
        [0.0, 0.0, 0.0, 0.0, 3.2, 6.2, 8.4],
        [0.0, 0.0, 0.0, 0.0, 2.1, 5.1, 7.2],
    ]
)
_H_ROWS = _H_ROWS_FT * FT  # m
_SIGMA_TABLE = _SIGMA_TABLE_FTS * FT  # m/s
_LOG_P = np.log10(_P_COLUMNS)

_H_LOW = 1000.0 * FT  # m, top of the low-altitude model
_H_HIGH = 2000.0 * FT  # m, bottom of the medium/high-altitude model
_H_FLOOR = 10.0 * FT  # m, the low-altitude formulas are used no lower than this
_H_TOP = 80000.0 * FT  # m, top of the intensity table
_L_HIGH = {"dryden": 1750.0 * FT, "von_karman": 2500.0 * FT}  # m
_P_MIN, _P_MAX = 1e-6, 0.2

#: Continuous two-sided PSD of the white noise driving every forming filter.
NOISE_PSD: float = math.pi


# --------------------------------------------------------------------------------------------
# Configuration
# --------------------------------------------------------------------------------------------


def _check_level(name: str, level: object) -> str | float:
    """Return a level name (lower case) or a probability of exceedance as float."""
    if isinstance(level, str):
        return choice(name, level, tuple(LEVELS))
    if isinstance(level, bool) or not isinstance(level, numbers.Real):
        raise TypeError(
            f"argument '{name}' must be one of {', '.join(map(repr, LEVELS))} or a probability "
            f"of exceedance in [{_P_MIN:g}, {_P_MAX:g}]; got {level!r} ({type(level).__name__})"
        )
    p = float(level)
    if not (np.isfinite(p) and _P_MIN <= p <= _P_MAX):
        raise ValueError(
            f"argument '{name}' as a probability of exceedance must lie in "
            f"[{_P_MIN:g}, {_P_MAX:g}]; got {level!r}"
        )
    return p


def _level_probability(level: str | float) -> float:
    return LEVELS[level] if isinstance(level, str) else float(level)


def _level_name(name: str, level: str | float) -> str:
    """Named level for the low-altitude model (a probability must equal one of LEVELS)."""
    if isinstance(level, str):
        return level
    for key, p in LEVELS.items():
        if math.isclose(level, p, rel_tol=1e-9):
            return key
    raise ValueError(
        f"argument '{name}' = {level!r}: below 2000 ft the MIL-F-8785C low-altitude model is "
        f"defined only for the levels {', '.join(f'{k!r} ({v:g})' for k, v in LEVELS.items())}"
    )


@dataclass(frozen=True)
class TurbulenceConfig:
    """Settings of the MIL-F-8785C continuous turbulence model (defaults are the thesis's).

    Attributes
    ----------
    model:
        ``'von_karman'`` (default; the thesis's Table 3.2 forms are the von Karman rational
        approximations) or ``'dryden'`` (MIL-F-8785C Dryden forms).
    level:
        ``'light'``, ``'moderate'``, ``'severe'`` (default, the thesis's choice), or a probability
        of exceedance in [1e-6, 0.2] (used above 1000 ft; below 2000 ft only the three named
        levels, or their probabilities, are defined).  May be ``None`` only when ``sigma`` is given.
    sigma:
        m/s.  If given, overrides ``level`` at every altitude: ``sigma_u = sigma_v = sigma_w =
        sigma`` (the isotropic, above-2000-ft relation, thesis Eq 3.53).  Default ``None``.
    scale_length:
        m.  If given, overrides ``L_u = L_v = L_w`` at every altitude (the thesis's Table 3.3:
        2500 ft = 762 m).  Default ``None`` (MIL-F-8785C altitude-dependent values).
    include_rates:
        If ``False`` the angular gust rates of :func:`generate_gusts` are returned as zeros (the
        velocities are the same numbers either way for the same generator).  Default ``True``.
    smoothing_time:
        s.  Time constant ``T`` of an optional first-order low-pass ``1 / (1 + T s)`` applied
        to the generated gust velocities and rates (:func:`smooth_gusts`).  Default ``0``: off,
        the record is the forming filters' output unchanged (bit-identical to before the
        option existed).  Why: the von Karman and Dryden forms have relative degree 1, so the
        gust velocity is not differentiable; the plant interpolates it linearly between samples
        and its slope, which enters ``alpha_dot``, changes at every sample, so the specific
        force jumps there (``docs/plant.md``: up to 1.2 m/s^2 at dt = 0.01 s, severe).  With
        ``T > 0`` the gust has relative degree 2 and its slope is continuous in time; the
        per-sample jump falls by about ``T / dt`` (``tests/test_turbulence.py``).  It also
        attenuates the gust spectrum by ``1 / (1 + (omega T)^2)`` (3 dB at ``1 / (2 pi T)``
        Hz); a physical reading is the aircraft's finite size averaging the gust field
        (``T`` of the order of the chord over the airspeed).
    """

    model: str = "von_karman"
    level: str | float | None = "severe"
    sigma: float | None = None
    scale_length: float | None = None
    include_rates: bool = True
    smoothing_time: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "model", choice("model", self.model, _MODELS))
        if self.level is not None:
            object.__setattr__(self, "level", _check_level("level", self.level))
        if self.sigma is not None:
            object.__setattr__(
                self, "sigma", positive("sigma", self.sigma, allow_zero=True, unit="m/s")
            )
        if self.scale_length is not None:
            object.__setattr__(
                self, "scale_length", positive("scale_length", self.scale_length, unit="m")
            )
        if self.level is None and self.sigma is None:
            raise ValueError(
                "argument 'level' may be None only when 'sigma' is given; got level=None, "
                "sigma=None"
            )
        if not isinstance(self.include_rates, bool | np.bool_):
            raise TypeError(
                f"argument 'include_rates' must be a bool; got {self.include_rates!r} "
                f"({type(self.include_rates).__name__})"
            )
        object.__setattr__(self, "include_rates", bool(self.include_rates))
        object.__setattr__(
            self, "smoothing_time",
            positive("smoothing_time", self.smoothing_time, allow_zero=True, unit="s"),
        )


def _check_config(config: object) -> TurbulenceConfig:
    if not isinstance(config, TurbulenceConfig):
        raise TypeError(
            f"argument 'config' must be a TurbulenceConfig; got {config!r} "
            f"({type(config).__name__})"
        )
    return config


# --------------------------------------------------------------------------------------------
# Intensities and scale lengths
# --------------------------------------------------------------------------------------------


def _high_altitude_sigma(h: float, p: float) -> float:
    """Figure 7 value (m/s) at altitude h (m) and probability p, bilinear in (h, log10 p)."""
    column = np.array([np.interp(h, _H_ROWS, _SIGMA_TABLE[:, j]) for j in range(_P_COLUMNS.size)])
    # np.interp needs increasing abscissae: log10 p runs -0.7 ... -6, so reverse.
    return float(np.interp(math.log10(p), _LOG_P[::-1], column[::-1]))


def _low_altitude_sigmas(h: float, name: str) -> tuple[float, float, float]:
    h_ft = max(h, _H_FLOOR) / FT
    sigma_w = 0.1 * _W20[name]
    sigma_uv = sigma_w / (0.177 + 0.000823 * h_ft) ** 0.4
    return sigma_uv, sigma_uv, sigma_w


def _low_altitude_lengths(h: float) -> tuple[float, float, float]:
    h_ft = max(h, _H_FLOOR) / FT
    l_uv = h_ft / (0.177 + 0.000823 * h_ft) ** 1.2
    return l_uv * FT, l_uv * FT, h_ft * FT


def turbulence_intensities(
    altitude: float, level: str | float, *, model: str = "von_karman"
) -> tuple[float, float, float]:
    """MIL-F-8785C turbulence intensities ``(sigma_u, sigma_v, sigma_w)`` in m/s.

    Parameters
    ----------
    altitude:
        Altitude above ground, m (positive, at most 80,000 ft = 24,384 m).
    level:
        ``'light'``, ``'moderate'``, ``'severe'`` or a probability of exceedance in [1e-6, 0.2].
        Below 2000 ft (610 m) only the three named levels (or exactly their probabilities) exist.
    model:
        ``'dryden'`` or ``'von_karman'``; MIL-F-8785C uses the same intensities for both, so it only
        is validated.

    Above 2000 ft: Figure 7 (``sigma_u = sigma_v = sigma_w``), linear in altitude and in
    ``log10`` probability.  Below 1000 ft: ``sigma_w = 0.1 W20``, ``sigma_u = sigma_v = sigma_w /
    (0.177 + 0.000823 h)^0.4`` (``h`` in ft, floored at 10 ft).  In between: linear in altitude.
    """
    choice("model", model, _MODELS)
    h = positive("altitude", altitude, unit="m")
    lvl = _check_level("level", level)
    if h > _H_TOP * (1.0 + 1e-12):
        raise ValueError(
            f"argument 'altitude' must be at most {_H_TOP:.0f} m (80,000 ft, the top of "
            f"MIL-F-8785C Figure 7); got {altitude!r}"
        )
    if h >= _H_HIGH:
        s = _high_altitude_sigma(h, _level_probability(lvl))
        return s, s, s
    name = _level_name("level", lvl)
    low = _low_altitude_sigmas(min(h, _H_LOW), name)
    if h <= _H_LOW:
        return low
    s_high = _high_altitude_sigma(_H_HIGH, LEVELS[name])
    frac = (h - _H_LOW) / (_H_HIGH - _H_LOW)
    return tuple((1.0 - frac) * x + frac * s_high for x in low)  # type: ignore[return-value]


def scale_lengths(altitude: float, model: str) -> tuple[float, float, float]:
    """MIL-F-8785C scale lengths ``(L_u, L_v, L_w)`` in m.

    Parameters
    ----------
    altitude:
        Altitude above ground, m (positive).
    model:
        ``'dryden'`` (1750 ft above 2000 ft) or ``'von_karman'`` (2500 ft above 2000 ft).

    Below 1000 ft: ``L_w = h``, ``L_u = L_v = h / (0.177 + 0.000823 h)^1.2`` (``h`` in ft, floored
    at 10 ft); between 1000 and 2000 ft linear in altitude.
    """
    name = choice("model", model, _MODELS)
    h = positive("altitude", altitude, unit="m")
    high = _L_HIGH[name]
    if h >= _H_HIGH:
        return high, high, high
    low = _low_altitude_lengths(min(h, _H_LOW))
    if h <= _H_LOW:
        return low
    frac = (h - _H_LOW) / (_H_HIGH - _H_LOW)
    return tuple((1.0 - frac) * x + frac * high for x in low)  # type: ignore[return-value]


def _resolve(
    config: TurbulenceConfig, airspeed: float, altitude: float, wingspan: float
) -> tuple[tuple[float, float, float], tuple[float, float, float], float, float]:
    """Validated (sigmas, lengths, V, b) for a configuration and flight condition."""
    config = _check_config(config)
    v = positive("airspeed", airspeed, unit="m/s")
    h = positive("altitude", altitude, unit="m")
    b = positive("wingspan", wingspan, unit="m")
    if config.sigma is not None:
        sig = (config.sigma,) * 3
    else:
        sig = turbulence_intensities(h, config.level, model=config.model)  # type: ignore[arg-type]
    if config.scale_length is not None:
        lengths = (config.scale_length,) * 3
    else:
        lengths = scale_lengths(h, config.model)
    return sig, lengths, v, b


# --------------------------------------------------------------------------------------------
# Forming filters and spectra
# --------------------------------------------------------------------------------------------


def _unit_filters(
    model: str,
    sig: tuple[float, float, float],
    lengths: tuple[float, float, float],
    v: float,
    b: float,
) -> dict[str, tuple[float, np.ndarray, np.ndarray]]:
    """Per component: (gain, num / gain, den), polynomials in s, descending powers."""
    su, sv, sw = sig
    lu, lv, lw = lengths
    out: dict[str, tuple[float, np.ndarray, np.ndarray]] = {}
    for comp, s, length, k in (("u", su, lu, 2.0), ("v", sv, lv, 1.0), ("w", sw, lw, 1.0)):
        tau = length / v
        gain = s * math.sqrt(k * length / (math.pi * v))
        if model == "dryden":
            if comp == "u":
                num, den = [1.0], [tau, 1.0]
            else:
                num, den = [math.sqrt(3.0) * tau, 1.0], [tau**2, 2.0 * tau, 1.0]
        elif comp == "u":
            num, den = [0.25 * tau, 1.0], [0.1987 * tau**2, 1.357 * tau, 1.0]
        else:
            num = [0.3398 * tau**2, 2.7478 * tau, 1.0]
            den = [0.1539 * tau**3, 1.9754 * tau**2, 2.9958 * tau, 1.0]
        out[comp] = (gain, np.array(num), np.array(den))
    t_p = 4.0 * b / (math.pi * v)
    t_r = 3.0 * b / (math.pi * v)
    gain_p = sw * math.sqrt(0.8 / v) * (math.pi / (4.0 * b)) ** (1.0 / 6.0) / lw ** (1.0 / 3.0)
    out["p"] = (gain_p, np.array([1.0]), np.array([t_p, 1.0]))
    g_w, n_w, d_w = out["w"]
    out["q"] = (g_w, np.convolve([-1.0 / v, 0.0], n_w), np.convolve([t_p, 1.0], d_w))
    g_v, n_v, d_v = out["v"]
    out["r"] = (g_v, np.convolve([1.0 / v, 0.0], n_v), np.convolve([t_r, 1.0], d_v))
    return out


def forming_filters(
    config: TurbulenceConfig, airspeed: float, altitude: float, wingspan: float
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Continuous forming filters ``H(s) = num(s) / den(s)`` for u, v, w, p, q, r.

    Parameters
    ----------
    config:
        The :class:`TurbulenceConfig`.
    airspeed:
        True airspeed ``V``, m/s.
    altitude:
        Altitude, m (sets the intensities and scale lengths unless ``config`` overrides them).
    wingspan:
        Wingspan ``b``, m.

    Returns
    -------
    dict
        ``{'u': (num, den), ...}``, coefficients in descending powers of ``s`` (the
        :mod:`scipy.signal` convention).  ``H_u, H_v, H_w`` map driving noise (two-sided PSD
        ``pi``) to m/s; ``H_p`` to rad/s; ``'q'`` and ``'r'`` are the full ``H_q = G_q H_w``
        (minus sign) and ``H_r = G_r H_v`` (plus sign) from the respective noise to rad/s.  All six
        are strictly proper.  Returned regardless of ``config.include_rates``.
    """
    sig, lengths, v, b = _resolve(config, airspeed, altitude, wingspan)
    parts = _unit_filters(config.model, sig, lengths, v, b)
    return {c: (g * num, den.copy()) for c, (g, num, den) in parts.items()}


def _component(component: object) -> str:
    return choice("component", component, COMPONENTS)


def analytic_psd(
    component: str,
    omega: np.ndarray,
    config: TurbulenceConfig,
    airspeed: float,
    altitude: float,
    wingspan: float,
) -> np.ndarray:
    """One-sided PSD of the forming-filter output, ``|H(j omega)|^2``, per rad/s.

    Convention: ``integral_0^inf analytic_psd(omega) d omega`` is the variance of the component
    the filters produce (units (m/s)^2 per rad/s for u, v, w; (rad/s)^2 per rad/s for p, q, r).
    With a record sampled at ``dt``, ``f, P = scipy.signal.welch(x, fs=1/dt)`` estimates
    ``2 pi * analytic_psd(2 pi f)`` (density per Hz), up to aliasing near Nyquist.

    Parameters
    ----------
    component:
        One of ``'u', 'v', 'w', 'p', 'q', 'r'``.
    omega:
        Angular frequency, rad/s (any shape; the spectrum is even in ``omega``).
    config, airspeed, altitude, wingspan:
        As for :func:`forming_filters` (m/s, m, m).
    """
    comp = _component(component)
    w = as_array("omega", omega)
    num, den = forming_filters(config, airspeed, altitude, wingspan)[comp]
    jw = 1j * w
    return np.abs(np.polyval(num, jw) / np.polyval(den, jw)) ** 2


def _phi_u(su: float, lu: float, big_omega: np.ndarray, von_karman: bool) -> np.ndarray:
    """The exact longitudinal spectrum in ``Omega`` (one-sided, per rad/m)."""
    if von_karman:
        x = (1.339 * lu * big_omega) ** 2
        return su**2 * (2.0 * lu / math.pi) / (1.0 + x) ** (5.0 / 6.0)
    return su**2 * (2.0 * lu / math.pi) / (1.0 + (lu * big_omega) ** 2)


def _phi_lateral(s: float, length: float, big_omega: np.ndarray,
                 von_karman: bool) -> np.ndarray:
    """The exact lateral or vertical spectrum in ``Omega`` (one-sided, per rad/m)."""
    if von_karman:
        x = (1.339 * length * big_omega) ** 2
        return s**2 * (length / math.pi) * (1.0 + (8.0 / 3.0) * x) / (1.0 + x) ** (11.0 / 6.0)
    x = (length * big_omega) ** 2
    return s**2 * (length / math.pi) * (1.0 + 3.0 * x) / (1.0 + x) ** 2


def exact_spectrum(
    component: str,
    omega: np.ndarray,
    config: TurbulenceConfig,
    airspeed: float,
    altitude: float,
    wingspan: float,
) -> np.ndarray:
    """Exact (non-rational) MIL-F-8785C spectrum, one-sided per rad/s (as :func:`analytic_psd`).

    For ``config.model == 'von_karman'`` this is the von Karman spectrum with its fractional
    exponents, ``Phi(Omega = omega / V) / V``; for ``'dryden'`` it equals :func:`analytic_psd`.
    ``p`` is the same for both models; ``q`` and ``r`` are ``|G_q|^2 Phi_w`` and ``|G_r|^2 Phi_v``
    with the exact ``Phi_w``, ``Phi_v``.

    Parameters
    ----------
    component:
        One of ``'u', 'v', 'w', 'p', 'q', 'r'``.
    omega:
        Angular frequency, rad/s (any shape).
    config, airspeed, altitude, wingspan:
        As for :func:`forming_filters` (m/s, m, m).
    """
    comp = _component(component)
    w = as_array("omega", omega)
    (su, sv, sw), (lu, lv, lw), v, b = _resolve(config, airspeed, altitude, wingspan)
    big_omega = np.abs(w) / v  # rad/m
    von_karman = config.model == "von_karman"
    if comp == "u":
        phi = _phi_u(su, lu, big_omega, von_karman)
    elif comp == "v":
        phi = _phi_lateral(sv, lv, big_omega, von_karman)
    elif comp == "w":
        phi = _phi_lateral(sw, lw, big_omega, von_karman)
    elif comp == "p":
        phi = (
            (sw**2 / lw)
            * 0.8
            * (math.pi * lw / (4.0 * b)) ** (1.0 / 3.0)
            / (1.0 + (4.0 * b * big_omega / math.pi) ** 2)
        )
    elif comp == "q":
        phi = (big_omega**2 / (1.0 + (4.0 * b * big_omega / math.pi) ** 2)
               * _phi_lateral(sw, lw, big_omega, von_karman))
    else:
        phi = (big_omega**2 / (1.0 + (3.0 * b * big_omega / math.pi) ** 2)
               * _phi_lateral(sv, lv, big_omega, von_karman))
    return phi / v


# --------------------------------------------------------------------------------------------
# State-space realisation, exact discretisation, generation
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class GustRecord:
    """Generated turbulence record.

    Attributes
    ----------
    time:
        ``(N,)`` s, ``time[k] = k dt`` starting at 0.
    velocity:
        ``(B, N, 3)`` m/s, body-axis gust velocity ``u_g, v_g, w_g``.
    rates:
        ``(B, N, 3)`` rad/s, gust rates ``p_g, q_g, r_g`` (aero rates = body rates - gust rates);
        zeros if ``include_rates=False``.
    sigma:
        ``(sigma_u, sigma_v, sigma_w)`` used, m/s.
    scale_length:
        ``(L_u, L_v, L_w)`` used, m.
    """

    time: np.ndarray
    velocity: np.ndarray
    rates: np.ndarray
    sigma: tuple[float, float, float]
    scale_length: tuple[float, float, float]


def _realise(num: np.ndarray, den: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Controllable-canonical (A, B, C) of a strictly proper num/den; raises if D != 0."""
    a, bm, c, d = signal.tf2ss(num, den)
    if np.any(d != 0.0):  # pragma: no cover - every filter here is strictly proper
        raise RuntimeError("forming filter is not strictly proper")
    return a, bm, c


def _cascade(
    a: np.ndarray, bm: np.ndarray, c: np.ndarray, t_lag: float, sign: float, v: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Append G(s) = sign (s / V) / (1 + t_lag s) driven by y = C x.

    With the lag state z' = (y - z) / t_lag, ``G y = sign (y - z) / (V t_lag)``: no feedthrough
    because ``y`` itself has none.  Returns (A, B, C_velocity, C_rate).
    """
    n = a.shape[0]
    a_aug = np.zeros((n + 1, n + 1))
    a_aug[:n, :n] = a
    a_aug[n, :n] = c[0] / t_lag
    a_aug[n, n] = -1.0 / t_lag
    b_aug = np.vstack([bm, np.zeros((1, 1))])
    c_vel = np.hstack([c, np.zeros((1, 1))])
    c_rate = sign / (v * t_lag) * np.hstack([c, -np.ones((1, 1))])
    return a_aug, b_aug, c_vel, c_rate


def _van_loan(a: np.ndarray, bm: np.ndarray, q: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretisation of x' = A x + B n, E[n n'] = q delta: (Phi, Qd).

    Van Loan's block exponential contains ``expm(-A h)``, which overflows or cancels when
    ``|A| h`` is large (a 0.06 s gust-rate lag with dt = 10 s), so it is evaluated at
    ``h = dt / 2^k`` with ``|A| h <= 1/2`` and doubled back: ``Phi(2h) = Phi(h)^2``,
    ``Qd(2h) = Phi(h) Qd(h) Phi(h)^T + Qd(h)``.
    """
    n = a.shape[0]
    norm = float(np.abs(a).sum(axis=0).max()) * dt
    k = max(0, math.ceil(math.log2(2.0 * norm))) if norm > 0.0 else 0
    h = dt / 2.0**k
    m = np.zeros((2 * n, 2 * n))
    m[:n, :n] = -a
    m[:n, n:] = q * (bm @ bm.T)
    m[n:, n:] = a.T
    f = linalg.expm(m * h)
    phi = f[n:, n:].T
    qd = phi @ f[:n, n:]
    for _ in range(k):
        qd = phi @ qd @ phi.T + qd
        phi = phi @ phi
    return phi, 0.5 * (qd + qd.T)


def _factor(m: np.ndarray) -> np.ndarray:
    """F with F F^T = M for a symmetric positive semi-definite M (Cholesky, else eigen)."""
    m = 0.5 * (m + m.T)
    try:
        return linalg.cholesky(m, lower=True)
    except linalg.LinAlgError:
        lam, vec = linalg.eigh(m)
        return vec * np.sqrt(np.clip(lam, 0.0, None))


def _discrete_system(
    config: TurbulenceConfig, airspeed: float, altitude: float, wingspan: float, dt: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, tuple, tuple]:
    """Block-diagonal (Phi, S, L0, C) over the groups u | v, r | w, q | p.

    ``S S^T = Qd``, ``L0 L0^T = P`` (stationary covariance), ``C`` maps the stacked state to
    ``(u, v, w, p, q, r)``.
    """
    sig, lengths, v, b = _resolve(config, airspeed, altitude, wingspan)
    parts = _unit_filters(config.model, sig, lengths, v, b)
    t_p = 4.0 * b / (math.pi * v)
    t_r = 3.0 * b / (math.pi * v)

    groups = []  # (A, B, {output index: C row})
    a, bm, c = _realise(parts["u"][1], parts["u"][2])
    groups.append((a, bm, {0: parts["u"][0] * c[0]}))
    a, bm, c = _realise(parts["v"][1], parts["v"][2])
    a, bm, c_vel, c_rate = _cascade(a, bm, c, t_r, +1.0, v)
    groups.append((a, bm, {1: parts["v"][0] * c_vel[0], 5: parts["v"][0] * c_rate[0]}))
    a, bm, c = _realise(parts["w"][1], parts["w"][2])
    a, bm, c_vel, c_rate = _cascade(a, bm, c, t_p, -1.0, v)
    groups.append((a, bm, {2: parts["w"][0] * c_vel[0], 4: parts["w"][0] * c_rate[0]}))
    a, bm, c = _realise(parts["p"][1], parts["p"][2])
    groups.append((a, bm, {3: parts["p"][0] * c[0]}))

    phis, s_list, l0_list, c_blocks = [], [], [], []
    for a, bm, rows in groups:
        phi, qd = _van_loan(a, bm, NOISE_PSD, dt)
        p_stat = linalg.solve_discrete_lyapunov(phi, qd)
        phis.append(phi)
        s_list.append(_factor(qd))
        l0_list.append(_factor(p_stat))
        block = np.zeros((6, a.shape[0]))
        for i, row in rows.items():
            block[i] = row
        c_blocks.append(block)
    return (
        linalg.block_diag(*phis),
        linalg.block_diag(*s_list),
        linalg.block_diag(*l0_list),
        np.hstack(c_blocks),
        sig,
        lengths,
    )


def smooth_gusts(values: np.ndarray, dt: float, smoothing_time: float) -> np.ndarray:
    """First-order low-pass ``y' = (g - y) / T`` of a record sampled every ``dt`` s along
    axis 1 (``(B, N, ...)``), exact for the piecewise-linear gust the plant integrates
    (first-order hold): with ``a = exp(-dt / T)`` and the step's slope ``s = (g_{k+1} - g_k)
    / dt``, ``y_{k+1} = g_{k+1} - s T + a (y_k - g_k + s T)``; ``y_0 = g_0``.  Returns a new
    array; ``T = 0`` returns a copy unchanged."""
    g = np.asarray(values, dtype=float)
    dt = positive("dt", dt, unit="s")
    smoothing_time = positive("smoothing_time", smoothing_time, allow_zero=True, unit="s")
    y = g.copy()
    if smoothing_time == 0.0 or g.shape[1] < 2:
        return y
    a = math.exp(-dt / smoothing_time)
    for k in range(g.shape[1] - 1):
        st = (g[:, k + 1] - g[:, k]) * (smoothing_time / dt)
        y[:, k + 1] = g[:, k + 1] - st + a * (y[:, k] - g[:, k] + st)
    return y


def _batch_count(batch: object) -> int:
    """The number of records of ``batch`` (``None``: 1), checked."""
    if batch is None:
        return 1
    if isinstance(batch, bool) or not isinstance(batch, numbers.Integral):
        raise TypeError(f"argument 'batch' must be None or a positive int; got {batch!r}")
    if batch < 1:
        raise ValueError(f"argument 'batch' must be None or a positive int; got {batch!r}")
    return int(batch)


def _stepped(phi: np.ndarray, s_mat: np.ndarray, l0: np.ndarray, c_out: np.ndarray,
             n_steps: int, streams: list[np.random.Generator]) -> np.ndarray:
    """The outputs (n_steps, B, 6) of the discrete system ``(phi, s_mat, l0, c_out)`` driven
    by the standard normals of ``streams`` (one per run; the draw order of the module
    docstring), drawn in chunks of whole time steps."""
    n_batch = len(streams)
    n_x = phi.shape[0]
    phi_t, s_t, l0_t, c_t = phi.T.copy(), s_mat.T.copy(), l0.T.copy(), c_out.T.copy()
    out = np.empty((n_steps, n_batch, 6))
    chunk = max(1, min(n_steps, (1 << 20) // (n_batch * n_x)))
    x = np.zeros((n_batch, n_x))
    k0 = 0
    while k0 < n_steps:
        k1 = min(n_steps, k0 + chunk)
        z = np.empty((k1 - k0, n_batch, n_x))
        for b, g in enumerate(streams):
            z[:, b, :] = g.standard_normal((k1 - k0, n_x))
        states = np.empty_like(z)
        start = 0
        if k0 == 0:
            x = z[0] @ l0_t
            states[0] = x
            start = 1
        e = z[start:] @ s_t
        for i in range(e.shape[0]):
            x = x @ phi_t
            x += e[i]
            states[start + i] = x
        out[k0:k1] = states @ c_t
        k0 = k1
    return out


def generate_gusts(
    config: TurbulenceConfig,
    *,
    airspeed: float,
    altitude: float,
    wingspan: float,
    duration: float,
    dt: float,
    rng: np.random.Generator,
    batch: int | None = None,
) -> GustRecord:
    """Generate stationary MIL-F-8785C gust records by exact discretisation.

    Parameters
    ----------
    config:
        The :class:`TurbulenceConfig`.
    airspeed, altitude, wingspan:
        True airspeed ``V``, m/s (frozen field: constant over the record); altitude, m;
        wingspan ``b``, m.
    duration:
        Record length, s (> 0).  The record has ``N = floor(duration / dt) + 1`` samples.
    dt:
        Sample interval, s (> 0).  Exact discretisation: any ``dt`` gives samples of the continuous
        process (its spectrum aliased about ``pi / dt``).
    rng:
        :class:`numpy.random.Generator`, the only source of randomness.
    batch:
        Number of independent records ``B`` (``None`` means 1; the arrays keep their batch axis).

    Returns a :class:`GustRecord`.

    Notes
    -----
    Each noise group (``u``; ``v`` with the ``r`` lag; ``w`` with the ``q`` lag; ``p``) is a
    continuous system with white noise of two-sided PSD ``pi``, discretised exactly
    (``Phi = expm(A dt)``, ``Qd`` by Van Loan), started from its stationary distribution.  The
    draw order is fixed (the module docstring, "Driving noise and discretisation"): run ``b``
    of a batch is the same whatever the batch size, and ``include_rates`` does not change the
    velocities.
    """
    config = _check_config(config)
    duration = positive("duration", duration, unit="s")
    dt = positive("dt", dt, unit="s")
    rng = generator("rng", rng)
    n_batch = _batch_count(batch)
    n_steps = math.floor(duration / dt * (1.0 + 1e-12)) + 1
    phi, s_mat, l0, c_out, sig, lengths = _discrete_system(config, airspeed, altitude, wingspan, dt)
    out = _stepped(phi, s_mat, l0, c_out, n_steps, rng.spawn(n_batch))
    out = np.ascontiguousarray(out.transpose(1, 0, 2))
    if config.smoothing_time > 0.0:
        out = smooth_gusts(out, dt, config.smoothing_time)
    velocity = out[..., :3].copy()
    rates = out[..., 3:].copy() if config.include_rates else np.zeros_like(velocity)
    return GustRecord(time=np.arange(n_steps) * dt, velocity=velocity, rates=rates,
                      sigma=tuple(float(s) for s in sig),  # type: ignore[arg-type]
                      scale_length=tuple(float(x) for x in lengths))  # type: ignore[arg-type]
