r"""The accelerometer array as a rate sensor: body rates from the rotational terms, the gyro
bias from the gyro minus those rates, a gyro-free mode and gyro fault detection.

The measurement (:mod:`dualarc.sensors.array`, :mod:`dualarc.sensors.geometry`)
------------------------------------------------------------------------------
Every single-axis sensor reads ``y_i = u_i . (f + wdot x r_i + w x (w x r_i)) + n_i``.  Relative
to the centre triad (``f_c = f + n_c``)

    d_i = y_i - u_i . f_c = u_i . (wdot x r_i + w x (w x r_i)) + n_i - u_i . n_c,

linear in ``wdot`` and in the six rate products ``pi(w) = [p^2, q^2, r^2, pq, pr, qr]``
(columns 3-12 of :func:`~dualarc.sensors.geometry.design_matrix`); for the thesis's radial
arc sensors ``wdot x r_i`` is perpendicular to ``u_i`` and the ``wdot`` term vanishes.  The
differences share the centre triad's noise, ``Cov(d) = diag(sigma_i^2) + U Sigma_c U^T``.

The estimator solves the equivalent joint problem: weighted least squares over *all* sensors
(the centre triad included) with the specific force ``f`` and the angular acceleration
``wdot`` as nuisance parameters, eliminated exactly (:func:`product_information`).  With a
complete centre triad this is the generalised least squares of the differences ``d`` above,
to round-off (``tests/test_array_rates.py``); without one (arcs only, or a saturated triad
axis) ``f`` comes from the arcs themselves.  Per sample it yields the score
``b = B^T W y`` and the Fisher information ``Lambda = B^T W B`` of the rate products
(``B`` the product columns, ``W`` the weight left after eliminating ``f`` and ``wdot``);
``pi_hat = Lambda^+ b`` is the least-squares estimate of the products on the observable
subspace (the rank analysis of :mod:`dualarc.design.observability`: on the thesis device
``p^2, q^2, r^2, pr, qr``; ``pq`` and ``wdot`` unobservable).  Saturated
(``log.saturated``) and NaN sensors are left out of the samples where they occur (one set of
matrices per pattern of missing sensors).  Noise: ``noise_std`` (m/s^2 per sample, one value
or one per sensor), default ``metadata['accel_noise_std']`` of the log (the sensor spec),
else 0.04.

From products to the body rate
------------------------------
The rate ``w`` maximises the likelihood of ``pi_hat``, ``(pi_hat - pi(w))^T Lambda (pi_hat -
pi(w))``; Gauss-Newton with the exact Jacobian ``G(w) = d pi / d w`` (6 x 3) gives

    w = w0 + (G^T Lambda G + I / s_p^2)^-1 G^T (b - Lambda pi(w0)),
    Cov(w) = (G^T Lambda G + I / s_p^2)^-1          (G at the estimate),

``s_p`` (:data:`PRIOR_RATE_STD`, 100 rad/s) a vague prior that keeps unobservable directions
finite (their std is then about ``s_p``: "huge").  Because ``pi`` is quadratic,
``pi(w0 + e) = pi(w0) + G(w0) e + pi(e)`` exactly.

**The sign.** ``pi(w) = pi(-w)``: the array alone cannot tell ``w`` from ``-w``.  With
``r = 0`` and ``pr = qr = 0``, and ``pq`` unobservable (the thesis device), ``(p, q)`` and
``(p, -q)`` give the same readings too: the sign of ``q`` relative to ``p`` is lost.  With a
gyro the sign is resolved by linearising at the gyro (``w0`` = the measured rate): one
Gauss-Newton step from the gyro lands on the branch nearest to it, and since the gyro is
accurate to its bias and noise (``|e|`` well under ``|w|`` wherever the array is informative)
the step is unbiased to second order, ``y = gyro - w_array = beta + n_g - K e + K pi(e)``
(``K pi(e)`` of order ``|beta + n_g|^2 / (2 |w|)``, 0.004 deg/s for the thesis's gyro at
0.4 rad/s; its mean, dominated by the gyro noise, is subtracted: :func:`array_rates`).
Gyro-free (:func:`array_rate_estimate`, all six products observable: a rank-12 geometry) the
global sign is resolved by the measured angular acceleration: the recursion
``w_k = w_{k-1} + wdot dt`` carries the sign through zero crossings, and of the two global
signs only one makes the rate's change agree with the measured ``wdot``; a rate that never
changes (``wdot = 0`` throughout) leaves the global sign undetermined (reported).

The gyro-bias observation (:class:`ArrayRates`)
------------------------------------------------
``y = gyro - w_array`` observes ``beta + n_g - K e``, with per-axis variance
``sigma_g^2 + Cov(w)_ii``; it is handed to the filter's bias-observation slot
(:class:`~dualarc.estimators.models.BiasObservation`, NIS-gated).  The slot takes one variance
per axis: the correlation between the axes of ``Cov(w)`` is dropped (the per-axis marginal is
kept).  Samples where every axis's std exceeds ``max_std`` (a rate too small for the array to
see) carry no observation; an axis above ``max_std`` gets a std of :data:`UNINFORMATIVE_STD`.
The gyro scale factor is *not* estimated: the filter has no scale-factor states, and fitting
one outside it would not be the filter's estimate.

Fault detection (:func:`detect_gyro_faults`)
--------------------------------------------
Per axis, the residual ``z = gyro - w_array - beta_hat`` and its std ``s`` drive a bank of
two-sided Page CUSUMs on the exact log-likelihood ratio of a shift ``delta`` (several sizes),
``S = max(0, S + (delta z - delta^2 / 2) / s^2)``, with an alarm at ``S > h``.  For Gaussian
residuals with the stated std each CUSUM's false-alarm probability over ``n`` samples is at
most ``n exp(-h)``; ``h`` is set from the requested false-alarm rate per hour by that bound
and the number of CUSUMs.  A stuck axis (its output frozen) is also flagged directly: the
output repeats exactly for ``frozen_time`` s, which a noisy sensor never does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..sensors.array import AccelerometerArray
from ..sensors.geometry import (
    design_matrix,
    rate_product_jacobians,
    rate_products,
    true_sensor_geometry,
)
from ..units import DEG
from ..validation import describe, positive
from .models import BiasObservation, KernelInputs, MeasurementModel
from .models.bias import MAX_BIAS_OBSERVATIONS

__all__ = [
    "PRIOR_RATE_STD",
    "UNINFORMATIVE_STD",
    "ArrayRateResult",
    "ArrayRates",
    "FaultDetector",
    "GyroFaultReport",
    "GyroFreeRates",
    "ProductEstimate",
    "SensorSet",
    "array_rate_estimate",
    "array_rates",
    "bias_crb",
    "detect_gyro_faults",
    "integrate_attitude",
    "product_information",
    "rate_product_jacobians",
    "rate_products",
    "rates_from_products",
    "sensor_set",
]

#: Vague prior on the body rate (rad/s) that keeps the unobservable directions finite.
PRIOR_RATE_STD = 100.0
#: Std (rad/s) given to an axis the array does not inform (its weight in the filter is nil).
UNINFORMATIVE_STD = 1.0e3
#: Default accelerometer noise (m/s^2) for a log whose metadata does not say.
DEFAULT_ACCEL_NOISE = 0.04
#: Default gyro noise (rad/s per sample) for a log whose metadata does not say.
DEFAULT_GYRO_NOISE = 0.005
#: Relative eigenvalue threshold of the rank decisions.
RANK_TOL = 1e-9


# ---------------------------------------------------------------------------------------
# the sensors and their noise
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SensorSet:
    """The accelerometers behind the rate estimate: ``geometry`` (every array sensor, plus a
    separate centre triad, ``cx_sep .. cz_sep``, when the log's ``accel`` is not part of the
    array), their per-sample noise ``sigma`` (M,) m/s^2, and ``readings`` (B, N, M) m/s^2 with
    NaN where a sensor is saturated or missing."""

    geometry: AccelerometerArray
    sigma: np.ndarray
    readings: np.ndarray
    separate_triad: bool

    @property
    def usable(self) -> np.ndarray:
        return np.isfinite(self.readings)


def _meta(log: Any) -> dict[str, Any]:
    return dict(getattr(log, "metadata", {}) or {})


def accel_noise_of(log: Any) -> float:
    """Accelerometer white noise per sample (m/s^2) from the log's metadata (the sensor
    spec), else :data:`DEFAULT_ACCEL_NOISE`."""
    meta = _meta(log)
    s = meta.get("accel_noise_std")
    if s is None:
        spec = meta.get("spec_parameters") or {}
        s = dict(spec.get("accelerometer") or {}).get("noise_std") if isinstance(spec, dict) \
            else None
    return float(s) if s else DEFAULT_ACCEL_NOISE


def gyro_noise_of(log: Any) -> float:
    """Gyro white noise per sample (rad/s) from the log's metadata, else the default."""
    meta = _meta(log)
    s = meta.get("gyro_noise_std")
    if s is None:
        spec = meta.get("spec_parameters") or {}
        s = dict(spec.get("gyro") or {}).get("noise_std") if isinstance(spec, dict) else None
    return float(s) if s else DEFAULT_GYRO_NOISE


def sensor_set(log: Any, geometry: AccelerometerArray | None = None,
               noise_std: Any = None) -> SensorSet:
    """The sensors of ``log`` used for the rates (see :class:`SensorSet`).

    ``geometry``: the geometry the estimator *believes* (default ``log.geometry``); a
    perturbed copy models lever-arm errors.  ``noise_std``: m/s^2, scalar or one per array
    sensor (default :func:`accel_noise_of`)."""
    arr = getattr(log, "array", None)
    if arr is None:
        raise ValueError("the array rates need log.array (single-axis array readings); the log "
                         "has none")
    geo = geometry if geometry is not None else getattr(log, "geometry", None)
    if not isinstance(geo, AccelerometerArray):
        raise TypeError("the array rates need the array geometry (log.geometry or "
                        f"geometry=AccelerometerArray); got {describe(geo)}")
    y = np.array(arr, dtype=float)
    if y.ndim == 2:
        y = y[None]
    if y.shape[-1] != geo.M:
        raise ValueError(f"log.array has {y.shape[-1]} sensors, the geometry {geo.M}")
    sat = getattr(log, "saturated", None)
    if sat is not None:
        s = np.asarray(sat, dtype=bool)
        if s.ndim == 2:
            s = s[None]
        y = np.where(s, np.nan, y)
    s0 = accel_noise_of(log) if noise_std is None else noise_std
    sig = np.broadcast_to(np.asarray(s0, dtype=float), (geo.M,)).copy()
    if np.any(~(sig > 0)):
        raise ValueError("argument 'noise_std' must be positive (m/s^2)")
    separate = False
    accel = getattr(log, "accel", None)
    if geo.centre_triad() is None and accel is not None:
        a = np.array(accel, dtype=float)
        if a.ndim == 2:
            a = a[None]
        tri = AccelerometerArray(positions=np.zeros((3, 3)), axes=np.eye(3),
                                 names=("cx_sep", "cy_sep", "cz_sep"))
        geo = AccelerometerArray(positions=np.concatenate([geo.positions, tri.positions]),
                                 axes=np.concatenate([geo.axes, tri.axes]),
                                 names=geo.names + tri.names, radius=geo.radius)
        y = np.concatenate([y, a], axis=-1)
        sig = np.concatenate([sig, np.full(3, float(np.median(sig)))])
        separate = True
    return SensorSet(geometry=geo, sigma=sig, readings=y, separate_triad=separate)


# ---------------------------------------------------------------------------------------
# products: score and information per pattern of usable sensors
# ---------------------------------------------------------------------------------------
def product_information(geometry: AccelerometerArray, sigma, mask=None
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Fisher information of the rate products from one sample of ``geometry``'s sensors
    (``mask`` (M,) bool: the usable ones; default all), ``f`` and ``wdot`` eliminated.

    Returns ``(Lambda (6, 6), score_map (6, M), theta_map (12, M), theta_cov (12, 12))``:
    ``b = score_map @ y`` is the score ``B^T W y`` (``Lambda pi_hat``; zero columns for the
    sensors not used), ``theta_map @ y`` the joint least-squares estimate of all twelve
    unknowns ``[f, wdot, pi]`` (minimum norm; NaN rows where unobservable) and ``theta_cov``
    its covariance ``J^+``.
    """
    H = design_matrix(geometry)
    m = geometry.M
    sig = np.broadcast_to(np.asarray(sigma, dtype=float), (m,))
    use = np.ones(m, dtype=bool) if mask is None else np.asarray(mask, dtype=bool)
    w = np.where(use, 1.0 / sig**2, 0.0)
    A = H[:, 0:6]
    B = H[:, 6:12]
    WA = w[:, None] * A
    JA = A.T @ WA
    JAp = _pinv_sym(JA)
    # W = diag(w) - diag(w) A (A^T diag(w) A)^+ A^T diag(w)
    Wm = np.diag(w) - WA @ JAp @ WA.T
    Lam = B.T @ Wm @ B
    Lam = 0.5 * (Lam + Lam.T)
    score = B.T @ Wm
    J = H.T @ (w[:, None] * H)
    Jp = _pinv_sym(J)
    tmap = Jp @ (H.T * w[None, :])
    # unobservable quantities: components of the null space of J
    ev, V = np.linalg.eigh(0.5 * (J + J.T))
    null = V[:, ev <= RANK_TOL * max(float(ev.max()), 1e-300)]
    if null.size:
        bad = np.linalg.norm(null, axis=1) > 1e-6
        tmap = tmap.copy()
        tmap[bad] = np.nan
    return Lam, score, tmap, Jp


def _pinv_sym(J: np.ndarray) -> np.ndarray:
    ev, V = np.linalg.eigh(0.5 * (J + J.T))
    keep = ev > RANK_TOL * max(float(ev.max()) if ev.size else 0.0, 1e-300)
    inv = np.where(keep, 1.0 / np.where(keep, ev, 1.0), 0.0)
    return (V * inv) @ V.T


@dataclass(frozen=True)
class ProductEstimate:
    """Per-sample rate-product information from the array (:func:`array_products`).

    ``score`` (B, N, 6) ``b = B^T W y``; ``pattern`` (B, N) index into ``information``
    (P, 6, 6), the products' Fisher information of each pattern of usable sensors (-1: too
    few sensors, no estimate); ``products`` (B, N, 6) the least-squares ``pi_hat`` (NaN
    where unobservable); ``wdot`` (B, N, 3) and ``wdot_std`` the joint least-squares angular
    acceleration where observable (NaN elsewhere); ``rank`` of each pattern's product
    information; ``observable`` the products observable with every sensor."""

    score: np.ndarray
    pattern: np.ndarray
    information: np.ndarray
    products: np.ndarray
    wdot: np.ndarray
    wdot_std: np.ndarray
    rank: np.ndarray
    observable: tuple[str, ...]
    sensors: SensorSet

    def lam(self) -> np.ndarray:
        """(B, N, 6, 6) information at every sample (zeros where there is none)."""
        info = np.concatenate([self.information, np.zeros((1, 6, 6))])
        return info[self.pattern]


PRODUCT_NAMES = ("p^2", "q^2", "r^2", "pq", "pr", "qr")


def array_products(log: Any, *, geometry: AccelerometerArray | None = None,
                   noise_std: Any = None, sensors: SensorSet | None = None) -> ProductEstimate:
    """Score and information of the rate products at every sample of ``log`` (see the module
    docstring; ``geometry`` and ``noise_std`` as :func:`sensor_set`)."""
    ss = sensors if sensors is not None else sensor_set(log, geometry, noise_std)
    y = ss.readings
    b, n, m = y.shape
    use = np.isfinite(y)
    flat = use.reshape(-1, m)
    pats, inv = np.unique(flat, axis=0, return_inverse=True)
    inv = inv.reshape(-1)
    score = np.zeros((b * n, 6))
    prods = np.full((b * n, 6), np.nan)
    wdot = np.full((b * n, 3), np.nan)
    wstd = np.full((b * n, 3), np.nan)
    infos, ranks = [], []
    pattern = np.full(b * n, -1, dtype=np.int64)
    y0 = np.nan_to_num(y.reshape(-1, m))
    observable: tuple[str, ...] = ()
    for k, pat in enumerate(pats):
        sel = np.flatnonzero(inv == k)
        if pat.sum() < 4:
            continue
        Lam, smap, tmap, tcov = product_information(ss.geometry, ss.sigma, pat)
        idx = len(infos)
        infos.append(Lam)
        ev = np.linalg.eigvalsh(Lam)
        rk = int(np.sum(ev > RANK_TOL * max(float(ev.max()), 1e-300)))
        ranks.append(rk)
        pattern[sel] = idx
        yy = y0[sel]
        score[sel] = yy @ smap.T
        Lp = _pinv_sym(Lam)
        pv = score[sel] @ Lp.T
        # products with a component in the null space of Lambda are unobservable
        evl, V = np.linalg.eigh(Lam)
        null = V[:, evl <= RANK_TOL * max(float(evl.max()), 1e-300)]
        bad = np.linalg.norm(null, axis=1) > 1e-6 if null.size else np.zeros(6, bool)
        pv[:, bad] = np.nan
        prods[sel] = pv
        th = yy @ np.nan_to_num(tmap, nan=0.0).T
        ok = np.all(np.isfinite(tmap[3:6]), axis=1)
        wdot[sel] = np.where(ok[None, :], th[:, 3:6], np.nan)
        wstd[sel] = np.where(ok[None, :], np.sqrt(np.maximum(np.diag(tcov)[3:6], 0.0)), np.nan)
        if pat.all():
            observable = tuple(nm for nm, bd in zip(PRODUCT_NAMES, bad, strict=True) if not bd)
    if not infos:
        infos = [np.zeros((6, 6))]
        ranks = [0]
    return ProductEstimate(score=score.reshape(b, n, 6), pattern=pattern.reshape(b, n),
                           information=np.array(infos), products=prods.reshape(b, n, 6),
                           wdot=wdot.reshape(b, n, 3), wdot_std=wstd.reshape(b, n, 3),
                           rank=np.array(ranks), observable=observable, sensors=ss)


def rates_from_products(pe: ProductEstimate, w0: np.ndarray, *, iterations: int = 1,
                        prior_std: float = PRIOR_RATE_STD, max_step: float | None = None,
                        offset: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Newton from ``w0`` (B, N, 3) on the products' likelihood.

    Returns the rate (B, N, 3) and its covariance (B, N, 3, 3), ``(G^T Lambda G + I /
    prior_std^2)^-1`` with the exact Jacobian at the last linearisation point: for one
    iteration (the default) that is ``w0``, and the result is the linear estimator
    ``w0 + K (pi_hat - pi(w0))`` with that covariance.  ``max_step`` (rad/s) limits each
    step's length (damping for the iterations of the gyro-free mode).  ``offset`` (6,): the
    expected ``pi(e)`` of the linearisation point's error ``e`` (see :func:`array_rates`),
    subtracted from ``pi(w0)``.  NaN where the sample has no usable pattern of sensors."""
    w = np.array(np.broadcast_to(w0, (*pe.score.shape[:2], 3)), dtype=float)
    lam = pe.lam()
    reg = np.eye(3) / prior_std**2
    J = np.broadcast_to(reg, (*w.shape, 3)).copy()
    for _ in range(max(1, int(iterations))):
        G = rate_product_jacobians(w)
        J = np.swapaxes(G, -1, -2) @ (lam @ G) + reg
        pw = rate_products(w) if offset is None else rate_products(w) - offset
        res = pe.score - np.einsum("...ij,...j->...i", lam, pw)
        s = np.einsum("...ji,...j->...i", G, res)
        step = np.linalg.solve(J, s[..., None])[..., 0]
        if max_step is not None:
            n = np.linalg.norm(step, axis=-1, keepdims=True)
            step = step * np.minimum(1.0, max_step / np.maximum(n, 1e-300))
        w = w + step
    cov = np.linalg.inv(J)
    bad = pe.pattern < 0
    w[bad] = np.nan
    cov[bad] = np.nan
    return w, cov


# ---------------------------------------------------------------------------------------
# with the gyro
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ArrayRateResult:
    """:func:`array_rates`: ``rates`` (B, N, 3) rad/s, the array's body rate on the gyro's
    branch; ``covariance`` (B, N, 3, 3) and ``std`` (B, N, 3) of the array's rate; the
    bias observation ``bias_obs = gyro - rates`` (B, N, 3) with ``bias_std`` (B, N, 3) =
    ``sqrt(sigma_g^2 + Cov(w)_ii)``; ``products`` the :class:`ProductEstimate`."""

    rates: np.ndarray
    covariance: np.ndarray
    std: np.ndarray
    bias_obs: np.ndarray
    bias_std: np.ndarray
    gyro_noise: float
    products: ProductEstimate


def array_rates(log: Any, *, geometry: AccelerometerArray | None = None, noise_std: Any = None,
                gyro_noise: float | None = None, iterations: int = 1,
                second_order: bool = True) -> ArrayRateResult:
    """The array's body rate at every sample of ``log``, linearised at the gyro (which picks
    the sign branch; see the module docstring), and the gyro-bias observation
    ``gyro - w_array``.  ``iterations`` > 1 iterates Gauss-Newton from there (the array's own
    least-squares rate; biased where the array is weak, so the default is the single step).

    ``second_order``: remove the mean of the second-order term.  With ``e = gyro - w`` (bias
    plus noise) ``pi(w) = pi(gyro) - G(gyro) e + pi(e)`` exactly, so the linear step carries
    ``-K pi(e)``, whose mean ``-K E[pi(e)]`` is dominated by the gyro noise:
    ``E[pi(e)] = [s_g^2, s_g^2, s_g^2, 0, 0, 0] + pi(beta)``; the noise part is subtracted
    (the bias part, ``|beta|^2`` against ``s_g^2``, is left: 0.002 deg/s for the thesis's
    0.2 deg/s bias at 0.4 rad/s)."""
    pe = array_products(log, geometry=geometry, noise_std=noise_std)
    gyro = np.asarray(log.gyro, dtype=float)
    if gyro.ndim == 2:
        gyro = gyro[None]
    sg = gyro_noise_of(log) if gyro_noise is None else positive("gyro_noise", gyro_noise,
                                                                 unit="rad/s")
    w0 = np.nan_to_num(gyro)
    offset = np.array([sg**2] * 3 + [0.0] * 3) if second_order else None
    w, cov = rates_from_products(pe, w0, iterations=iterations, offset=offset)
    std = np.sqrt(np.maximum(np.einsum("...ii->...i", cov), 0.0))
    obs = gyro - w
    bstd = np.sqrt(sg**2 + std**2)
    return ArrayRateResult(rates=w, covariance=cov, std=std, bias_obs=obs, bias_std=bstd,
                           gyro_noise=sg, products=pe)


@dataclass(frozen=True)
class ArrayRates(MeasurementModel):
    """The array as a gyro-bias observation in the composable filter: ``gyro - w_array`` and
    its per-axis std (:func:`array_rates`), handed to
    :class:`~dualarc.estimators.models.BiasObservation` (NIS-gated, flagged
    ``F_BIASOBS_GATED``).

    ``geometry``: the geometry the filter believes (default ``log.geometry``; a perturbed one
    models a lever-arm error); ``noise_std`` accelerometer noise (m/s^2; default from the log);
    ``gyro_noise`` (rad/s per sample; default from the log); ``max_std`` (rad/s): samples
    whose every axis is less certain than this carry no observation, an axis above it gets
    :data:`UNINFORMATIVE_STD`.  The gyro scale factor is not estimated (no state for it)."""

    geometry: AccelerometerArray | None = None
    noise_std: Any = None
    gyro_noise: float | None = None
    max_std: float = 2.0
    name: str = "gyro bias from the accelerometer array's rates"

    claims = ("gyro-bias observation",)
    max_instances = MAX_BIAS_OBSERVATIONS

    @property
    def label(self) -> str:  # type: ignore[override]
        return self.name

    def available(self, log: Any) -> bool:
        return getattr(log, "array", None) is not None and (
            self.geometry is not None or getattr(log, "geometry", None) is not None)

    def observation(self, log: Any) -> tuple[np.ndarray, np.ndarray, ArrayRateResult]:
        """``(values (B, N, 3), std (B, N, 3), result)`` as handed to the filter."""
        res = array_rates(log, geometry=self.geometry, noise_std=self.noise_std,
                          gyro_noise=self.gyro_noise)
        return (*bias_observation_arrays(res, self.max_std), res)

    def prepare(self, log: Any, inputs: KernelInputs) -> None:
        positive("max_std", self.max_std, unit="rad/s")
        values, std, res = self.observation(log)
        n_used = int(np.sum(np.all(np.isfinite(values), axis=-1)))
        BiasObservation(values, std, name=self.label).prepare(log, inputs)
        inputs.notes.append(
            f"array rates: {n_used} of {values.shape[0] * values.shape[1]} samples observe the "
            f"gyro bias (products observable: {', '.join(res.products.observable) or 'none'})")


def bias_observation_arrays(res: ArrayRateResult, max_std: float
                            ) -> tuple[np.ndarray, np.ndarray]:
    """``(values, std)`` for :class:`BiasObservation` from :func:`array_rates`: NaN rows where
    no axis is better than ``max_std``, :data:`UNINFORMATIVE_STD` on the axes above it."""
    values = np.array(res.bias_obs)
    std = np.array(res.bias_std)
    finite = np.all(np.isfinite(values), axis=-1) & np.all(np.isfinite(std), axis=-1)
    weak = ~(std <= max_std)
    none = np.all(weak, axis=-1) | ~finite
    values[none] = np.nan
    std = np.where(weak, UNINFORMATIVE_STD, std)
    std[none] = UNINFORMATIVE_STD
    values = np.where(weak & ~none[..., None], 0.0, values)
    return values, std


# ---------------------------------------------------------------------------------------
# the Cramer-Rao bound of the bias, independent of any filter
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class BiasBound:
    """:func:`bias_crb`: ``std`` (N, 3) rad/s, the bound on the gyro bias from the samples up
    to each time; ``information`` (N, 3, 3) the accumulated Fisher information (rad/s)^-2;
    ``rest_std`` (N,) the gyro alone at rest over the same samples (``sigma_g / sqrt(k)``);
    ``rate_std`` (N, 3) the array's own per-sample rate bound (``inf`` where unobservable)."""

    time: np.ndarray
    std: np.ndarray
    information: np.ndarray
    rest_std: np.ndarray
    rate_std: np.ndarray
    params: dict[str, Any] = field(default_factory=dict)


def bias_crb(omega, *, geometry: AccelerometerArray, accel_noise: float, gyro_noise: float,
             rate_hz: float = 100.0, prior_std: float | None = None, time=None,
             accel_noise_per_sensor=None) -> BiasBound:
    """Cramer-Rao bound on a constant gyro bias from the gyro and the array along a true rate
    history ``omega`` (N, 3) rad/s.

    The true measurement model at every sample ``k``: the gyro ``w_k + beta + n_g`` (white,
    ``gyro_noise``), every accelerometer ``u_i . (f_k + wdot_k x r_i + w_k x (w_k x r_i)) +
    n_i`` (white, ``accel_noise``; ``geometry`` plus a separate centre triad if it has none, as
    simulated).  Unknowns: the bias ``beta`` and, at every sample, the nuisances ``f_k``,
    ``wdot_k`` and ``w_k`` (no model of the rate's dynamics: the same information the filter's
    bias observation uses).  The Fisher information of the array about ``w_k`` is
    ``J_k = G(w_k)^T Lambda G(w_k)`` (:func:`product_information`, exact Jacobian at the true
    rate); with the gyro's ``S = I / sigma_g^2`` the information about ``beta`` after
    eliminating ``w_k`` is ``S - S (J_k + S)^-1 S`` per sample, summed over the samples, plus
    ``I / prior_std^2`` when given.  ``accel_noise_per_sensor`` (M,): per-sensor noise of
    ``geometry``'s sensors instead of ``accel_noise`` (a separate triad keeps
    ``accel_noise``).  Nothing here runs or imitates a filter.
    """
    w = np.asarray(omega, dtype=float)
    if w.ndim != 2 or w.shape[1] != 3:
        raise ValueError(f"argument 'omega' must be (N, 3) rad/s; got shape {w.shape}")
    positive("accel_noise", accel_noise, unit="m/s^2")
    positive("gyro_noise", gyro_noise, unit="rad/s")
    geo = true_sensor_geometry(geometry)
    sig = np.full(geo.M, float(accel_noise))
    if accel_noise_per_sensor is not None:
        sig[: geometry.M] = np.broadcast_to(np.asarray(accel_noise_per_sensor, float),
                                            (geometry.M,))
    Lam, _, _, _ = product_information(geo, sig)
    G = rate_product_jacobians(w)
    Ja = np.swapaxes(G, -1, -2) @ Lam @ G
    S = np.eye(3) / gyro_noise**2
    # S - S (J + S)^-1 S = (S^-1 + J^-1)^-1, evaluated without inverting a singular J
    per = S - S @ np.linalg.solve(Ja + S, np.broadcast_to(S, Ja.shape))
    per = 0.5 * (per + np.swapaxes(per, -1, -2))
    info = np.cumsum(per, axis=0)
    if prior_std is not None:
        info = info + np.eye(3) / positive("prior_std", prior_std, unit="rad/s") ** 2
    cov = np.linalg.inv(info + np.eye(3) * 1e-300)
    std = np.sqrt(np.maximum(np.einsum("nii->ni", cov), 0.0))
    k = np.arange(1, w.shape[0] + 1)
    rest = gyro_noise / np.sqrt(k)
    if prior_std is not None:
        rest = 1.0 / np.sqrt(k / gyro_noise**2 + 1.0 / prior_std**2)
    # the array's own per-sample rate bound (singular directions: inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        rate_std = np.full((w.shape[0], 3), np.inf)
        ev = np.linalg.eigvalsh(Ja)
        ok = ev[:, 0] > RANK_TOL * np.maximum(ev[:, -1], 1e-300)
        if np.any(ok):
            rate_std[ok] = np.sqrt(np.einsum("nii->ni", np.linalg.inv(Ja[ok])))
    t = np.arange(w.shape[0]) / rate_hz if time is None else np.asarray(time, dtype=float)
    return BiasBound(time=t, std=std, information=info, rest_std=rest, rate_std=rate_std,
                     params={"accel_noise": accel_noise, "gyro_noise": gyro_noise,
                             "sensors": geo.M, "prior_std": prior_std})


# ---------------------------------------------------------------------------------------
# gyro-free: the rates from the array alone
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class GyroFreeRates:
    """:func:`array_rate_estimate`: ``rates`` (B, N, 3) rad/s and ``std`` (B, N, 3) of the
    recursive estimate (the products at every sample, the measured angular acceleration
    between samples); ``ls_rates`` / ``ls_std`` the per-sample least-squares rate (no
    memory), its sign aligned with ``rates``; ``sign_determined`` (B,) whether the measured
    angular acceleration told the two global signs apart (``sign_evidence`` (B,): the
    difference of the two hypotheses' summed NIS; above :data:`SIGN_EVIDENCE` counts);
    ``reference`` the sign reference used (``"wdot"`` or ``"given"``)."""

    time: np.ndarray
    rates: np.ndarray
    std: np.ndarray
    ls_rates: np.ndarray
    ls_std: np.ndarray
    sign_determined: np.ndarray
    sign_evidence: np.ndarray
    reference: str
    products: ProductEstimate


#: Summed-NIS difference between the two global signs that counts as decided (a likelihood
#: ratio of e^5, about 150 to 1).
SIGN_EVIDENCE = 10.0


def _rank1_rates(products: np.ndarray) -> np.ndarray:
    """Rate from products by the principal eigenvector of ``w w^T`` (sign arbitrary)."""
    p = np.nan_to_num(products)
    Mx = np.stack([np.stack([p[..., 0], p[..., 3], p[..., 4]], -1),
                   np.stack([p[..., 3], p[..., 1], p[..., 5]], -1),
                   np.stack([p[..., 4], p[..., 5], p[..., 2]], -1)], -2)
    ev, V = np.linalg.eigh(Mx)
    lam = np.maximum(ev[..., -1], 0.0)
    v = V[..., :, -1]
    # a deterministic sign: largest component positive
    k = np.argmax(np.abs(v), axis=-1)
    s = np.sign(np.take_along_axis(v, k[..., None], -1))
    return v * s * np.sqrt(lam)[..., None]


def array_rate_estimate(log: Any, *, geometry: AccelerometerArray | None = None,
                        noise_std: Any = None, reference: np.ndarray | None = None,
                        rate_noise: float = 0.01, iterations: int = 4) -> GyroFreeRates:
    """Body rates from the array alone (a gyro-free IMU), for geometries that observe all six
    rate products (rank 12: e.g. the thesis array with a tangential sensor per arc and both
    end pairs, :func:`dualarc.design.observability.suggestions`).

    Per sample: the least-squares products, the rank-1 rate ``w = sqrt(l) v`` of the estimated
    ``w w^T`` as the starting point, then ``iterations`` damped Gauss-Newton steps with the
    exact Jacobian (``ls_rates``, covariance at the estimate).  Over time: an extended Kalman
    filter with the state ``w``, driven by the measured angular acceleration (``w_k = w_{k-1}
    + (wdot_{k-1} + wdot_k) dt / 2``, its least-squares noise plus ``rate_noise`` rad/s^1.5 of
    unmodelled change) and updated with the products.  The products cannot tell ``w`` from
    ``-w``; the angular acceleration can (module docstring): the filter runs from both signs
    of the first informative sample and keeps the one whose products agree (smaller summed
    NIS).  ``reference`` (B, N, 3), e.g. a gyro, replaces that with the nearest branch.
    Raises ``ValueError`` when the geometry leaves a product (or, with no reference, the
    angular acceleration) unobservable."""
    pe = array_products(log, geometry=geometry, noise_std=noise_std)
    missing = [n for n in PRODUCT_NAMES if n not in pe.observable]
    if missing:
        raise ValueError(
            "the gyro-free rates need all six rate products observable (a rank-12 geometry: "
            "add a tangential sensor to each arc and the two end pairs, see dualarc design); "
            f"this geometry leaves {', '.join(missing)} unobservable")
    t = np.asarray(log.time, dtype=float)
    b = pe.score.shape[0]
    w0 = _rank1_rates(pe.products)
    w_ls, cov_ls = rates_from_products(pe, w0, iterations=iterations, max_step=0.5)
    # covariance at the estimate
    lam = pe.lam()
    G = rate_product_jacobians(w_ls)
    cov_ls = np.linalg.inv(np.swapaxes(G, -1, -2) @ (lam @ G) + np.eye(3) / PRIOR_RATE_STD**2)
    ls_std = np.sqrt(np.maximum(np.einsum("...ii->...i", cov_ls), 0.0))
    if reference is not None:
        ref = np.asarray(reference, dtype=float)
        if ref.ndim == 2:
            ref = ref[None]
        s = np.where(np.einsum("...i,...i->...", w_ls, np.nan_to_num(ref)) < 0, -1.0, 1.0)
        w_ls = w_ls * s[..., None]
        return GyroFreeRates(time=t, rates=w_ls, std=ls_std, ls_rates=w_ls, ls_std=ls_std,
                             sign_determined=np.ones(b, bool), sign_evidence=np.full(b, np.inf),
                             reference="given", products=pe)
    if np.all(np.isnan(pe.wdot)):
        raise ValueError("without a sign reference the gyro-free rates need the angular "
                         "acceleration observable (tangential sensors); give reference=")
    out_w, out_P, nis = _both_sign_filter(pe, t, w_ls, cov_ls, ls_std, lam, rate_noise)
    pick = nis[b:] < nis[:b]  # True: the negated start fits better
    evidence = np.abs(nis[b:] - nis[:b])
    rates = np.where(pick[:, None, None], out_w[b:], out_w[:b])
    Pw = np.where(pick[:, None, None, None], out_P[b:], out_P[:b])
    std = np.sqrt(np.maximum(np.einsum("...ii->...i", Pw), 0.0))
    s = np.where(np.einsum("...i,...i->...", w_ls, np.nan_to_num(rates)) < 0, -1.0, 1.0)
    return GyroFreeRates(time=t, rates=rates, std=std, ls_rates=w_ls * s[..., None],
                         ls_std=ls_std, sign_determined=evidence > SIGN_EVIDENCE,
                         sign_evidence=evidence, reference="wdot", products=pe)


def _both_sign_filter(pe: Any, t: np.ndarray, w_ls: np.ndarray, cov_ls: np.ndarray,
                      ls_std: np.ndarray, lam: np.ndarray, rate_noise: float):
    """The rate filter of :func:`array_rate_estimate` run from both signs of each run's first
    confident least-squares rate (the first B rows: as estimated, the last B: negated).
    Returns the rates (2B, N, 3) and covariances (2B, N, 3, 3), NaN before the start, and
    each row's summed NIS (2B,)."""
    b, n = pe.score.shape[:2]
    dts = np.diff(t)
    wd = np.nan_to_num(pe.wdot)
    wd_var = np.nan_to_num(pe.wdot_std, nan=PRIOR_RATE_STD) ** 2
    # start at the first sample with a confident rate
    conf = np.max(ls_std, axis=-1) < 0.5 * np.maximum(np.linalg.norm(w_ls, axis=-1), 1e-9)
    k0 = np.where(np.any(conf, axis=1), np.argmax(conf, axis=1), 0)
    rows = np.arange(b)
    W = np.concatenate([w_ls[rows, k0], -w_ls[rows, k0]])  # (2B, 3): both signs
    P = np.concatenate([cov_ls[rows, k0], cov_ls[rows, k0]])
    nis = np.zeros(2 * b)
    out_w = np.full((2 * b, n, 3), np.nan)
    out_P = np.full((2 * b, n, 3, 3), np.nan)
    kk0 = np.concatenate([k0, k0])
    score = np.concatenate([pe.score, pe.score])
    lam2 = np.concatenate([lam, lam])
    wd2 = np.concatenate([wd, wd])
    wv2 = np.concatenate([wd_var, wd_var])
    has = np.concatenate([pe.pattern >= 0, pe.pattern >= 0])
    for k in range(n):
        if k > 0:
            dt = float(dts[k - 1])
            act = k > kk0
            inc = 0.5 * (wd2[:, k - 1] + wd2[:, k]) * dt
            W = np.where(act[:, None], W + inc, W)
            Q = (0.5 * (wv2[:, k - 1] + wv2[:, k]) * dt * dt)[..., None] * np.eye(3) \
                + np.eye(3) * rate_noise**2 * dt
            P = np.where(act[:, None, None], P + Q, P)
        upd = (k >= kk0) & has[:, k] & (k != kk0)
        if np.any(upd):
            _update_rates(W, P, nis, upd, score[upd, k], lam2[upd, k])
        live = k >= kk0
        out_w[live, k] = W[live]
        out_P[live, k] = P[live]
    return out_w, out_P, nis


def _update_rates(W: np.ndarray, P: np.ndarray, nis: np.ndarray, upd: np.ndarray,
                  score: np.ndarray, Lk: np.ndarray) -> None:
    """One update of the rows ``upd`` of the rate filter with the products' information
    (``score`` = Lambda pi_hat, ``Lk`` = Lambda): ``W``, ``P`` and the summed ``nis`` in
    place."""
    Gk = rate_product_jacobians(W[upd])
    Pi = np.linalg.inv(P[upd])
    # innovation in the products' information form: nu = b - Lambda pi(w)
    nu = score - np.einsum("...ij,...j->...i", Lk, rate_products(W[upd]))
    # NIS = nu^T (Lambda + Lambda G P G^T Lambda)^-1 nu  (= e^T S^-1 e, e = pi_hat -
    # pi(w), S = Lambda^-1 + G P G^T)
    LG = Lk @ Gk
    Sinfo = Lk + LG @ P[upd] @ np.swapaxes(LG, -1, -2)
    idx = np.arange(nis.size)
    nis[idx[upd]] += np.einsum("...i,...i->...", nu,
                               np.linalg.solve(Sinfo, nu[..., None])[..., 0])
    Jn = Pi + np.swapaxes(Gk, -1, -2) @ LG
    Pn = np.linalg.inv(Jn)
    W[upd] = W[upd] + np.einsum("...ij,...j->...i", Pn,
                                np.einsum("...ji,...j->...i", Gk, nu))
    P[upd] = 0.5 * (Pn + np.swapaxes(Pn, -1, -2))


def integrate_attitude(rates: np.ndarray, time: np.ndarray, q0) -> np.ndarray:
    """Attitude (B, N, 4), body -> NED, from body rates (B, N, 3) rad/s: ``q_k = q_{k-1} (x)
    exp((w_{k-1} + w_k) dt / 4)`` from ``q0`` (4,) or (B, 4).  Non-finite rates hold the
    previous attitude."""
    from ..attitude import quat_multiply, quat_normalize, rotvec_to_quat

    w = np.asarray(rates, dtype=float)
    if w.ndim == 2:
        w = w[None]
    t = np.asarray(time, dtype=float)
    b, n = w.shape[:2]
    q = np.empty((b, n, 4))
    q[:, 0] = np.broadcast_to(np.asarray(q0, dtype=float), (b, 4))
    wf = np.nan_to_num(w)
    for k in range(1, n):
        dt = t[k] - t[k - 1]
        dq = rotvec_to_quat(0.5 * (wf[:, k - 1] + wf[:, k]) * dt)
        q[:, k] = quat_normalize(quat_multiply(q[:, k - 1], dq))
    return q


# ---------------------------------------------------------------------------------------
# gyro fault detection and isolation
# ---------------------------------------------------------------------------------------
#: Shift sizes (rad/s) of the CUSUM bank: 0.2 to 25.6 deg/s, doubling.
DEFAULT_SHIFTS = tuple(0.2 * DEG * 2.0**j for j in range(8))
AXES = ("x", "y", "z")


@dataclass(frozen=True)
class GyroFaultReport:
    """:func:`detect_gyro_faults`.

    ``alarms`` per run: a list of ``{"axis", "time_s", "onset_s", "kind", "shift_deg_s",
    "sign"}`` in time order (``kind`` ``"stuck"``: the output repeated exactly for
    ``frozen_time``; ``"rate disagreement"``: a CUSUM crossed ``threshold``; ``onset_s`` the
    CUSUM's change-time estimate, the last time its statistic was zero); ``first_alarm``
    (B, 3) s, NaN where an axis never alarmed; ``statistic`` (B, N, 3) the largest CUSUM over
    the bank and both signs, divided by the threshold; ``residual`` (B, N, 3) the normalised
    innovation ``(gyro - w_array - beta_hat) / s``; ``threshold`` the CUSUM threshold ``h``
    and ``false_alarm_bound_per_hour`` what it guarantees for Gaussian residuals with the
    stated std (``3 x 2 x len(shifts) x fs x 3600 x exp(-h)``)."""

    time: np.ndarray
    alarms: list[list[dict[str, Any]]]
    first_alarm: np.ndarray
    statistic: np.ndarray
    residual: np.ndarray
    threshold: float
    shifts: tuple[float, ...]
    false_alarm_bound_per_hour: float

    def isolated(self, run: int = 0) -> str | None:
        """The axis of the first alarm of ``run`` (``None``: no alarm)."""
        a = self.alarms[run]
        return a[0]["axis"] if a else None


@dataclass(frozen=True)
class FaultDetector:
    """The settings of :func:`detect_gyro_faults` (the defaults: ``docs/array-rates.md``).

    ``shifts`` (rad/s; 0.2 to 25.6 deg/s, doubling): the bias shifts ``delta`` of the bank of
    CUSUMs, per axis and sign; ``arming`` (8): a CUSUM for ``delta`` is armed once the std of
    ``beta_hat`` is below ``delta / arming``; ``false_alarm_per_hour`` (1/h, 0.1): what sets
    the threshold (:func:`cusum_threshold`) unless ``threshold`` (the CUSUM threshold ``h``;
    default ``None``: from ``false_alarm_per_hour``) is given; ``frozen_time`` (s, 0.1;
    ``None``: off) how long an axis's output must repeat exactly to be flagged stuck;
    ``bias_tau`` (s, 60), ``bias_lag`` (s, 1) and ``bias_prior`` (rad/s, 0.5 deg/s): the
    detector's own bias reference, the information-weighted mean of the bias observations up
    to ``bias_lag`` before each sample, forgetting over ``bias_tau``, prior
    ``N(0, bias_prior^2)``."""

    shifts: tuple[float, ...] = DEFAULT_SHIFTS
    arming: float = 8.0
    false_alarm_per_hour: float = 0.1
    threshold: float | None = None
    frozen_time: float | None = 0.1
    bias_tau: float = 60.0
    bias_lag: float = 1.0
    bias_prior: float = 0.5 * DEG

    def __post_init__(self) -> None:
        try:
            d = np.asarray(tuple(self.shifts), dtype=float)
        except (TypeError, ValueError) as exc:
            raise TypeError("argument 'shifts' must be a sequence of shift sizes (rad/s); "
                            f"got {describe(self.shifts)}") from exc
        if d.ndim != 1 or d.size == 0 or np.any(~(d > 0)) or not np.all(np.isfinite(d)):
            raise ValueError("argument 'shifts' must hold positive shift sizes (rad/s); got "
                             f"{self.shifts!r}")
        object.__setattr__(self, "shifts", tuple(float(x) for x in d))
        positive("arming", self.arming)
        positive("false_alarm_per_hour", self.false_alarm_per_hour, unit="1/h")
        if self.threshold is not None:
            positive("threshold", self.threshold)
        if self.frozen_time is not None:
            positive("frozen_time", self.frozen_time, unit="s")
        positive("bias_tau", self.bias_tau, unit="s")
        positive("bias_lag", self.bias_lag, allow_zero=True, unit="s")
        positive("bias_prior", self.bias_prior, unit="rad/s")


def cusum_threshold(false_alarm_per_hour: float, rate_hz: float, n_cusums: int) -> float:
    """CUSUM threshold ``h`` such that ``n_cusums`` Page CUSUMs on exact log-likelihood ratios
    raise fewer than ``false_alarm_per_hour`` false alarms per hour at ``rate_hz``: each one's
    probability of an alarm within ``n`` samples is at most ``n exp(-h)``."""
    positive("false_alarm_per_hour", false_alarm_per_hour, unit="1/h")
    return float(math.log(n_cusums * rate_hz * 3600.0 / false_alarm_per_hour))


def _running_bias(y: np.ndarray, s: np.ndarray, tau_samples: float, lag: int,
                  prior_std: float) -> tuple[np.ndarray, np.ndarray]:
    """Information-weighted mean of ``y`` over the samples before ``k - lag`` with
    exponential forgetting (``tau_samples``); returns the mean and its variance."""
    from scipy.signal import lfilter

    w = np.where(np.isfinite(y) & np.isfinite(s), 1.0 / np.where(np.isfinite(s), s, 1.0) ** 2,
                 0.0)
    wy = w * np.nan_to_num(y)
    a = math.exp(-1.0 / tau_samples)
    sw = lfilter([1.0], [1.0, -a], w, axis=1)
    swy = lfilter([1.0], [1.0, -a], wy, axis=1)
    p = 1.0 / prior_std**2
    sw = np.concatenate([np.zeros_like(sw[:, : lag + 1]), sw[:, : -lag - 1]], axis=1) + p
    swy = np.concatenate([np.zeros_like(swy[:, : lag + 1]), swy[:, : -lag - 1]], axis=1)
    return swy / sw, 1.0 / sw


def detect_gyro_faults(log: Any, detector: FaultDetector | None = None, *,
                       rates: ArrayRateResult | None = None, bias: np.ndarray | None = None,
                       bias_std: np.ndarray | None = None,
                       geometry: AccelerometerArray | None = None,
                       noise_std: Any = None) -> GyroFaultReport:
    """Detect and isolate a gyro axis that sticks, jumps in bias or drifts, from the
    innovations of the array's bias observation, with the settings of ``detector``
    (:class:`FaultDetector`, default its defaults).

    ``rates``: :func:`array_rates` of the log (computed when not given, with ``geometry`` and
    ``noise_std``).  ``bias`` (B, N, 3): the bias estimate ``beta_hat`` to compare with (e.g. a
    filter's ``est.bias``); default: the detector's own, the information-weighted mean of the
    bias observations up to ``bias_lag`` s before each sample, forgetting over ``bias_tau`` s,
    prior ``N(0, bias_prior^2)``; ``bias_std`` (B, N, 3) the std of a given ``bias`` (e.g.
    ``est.std[..., 3:6]``; default 0).  Per axis the residual drives two-sided Page CUSUMs for
    every shift ``delta`` in ``shifts`` (rad/s).  The error of ``beta_hat`` is common to all
    samples, not white: a CUSUM for ``delta`` is armed only once the std of ``beta_hat`` is
    below ``delta / arming`` (then a bias error within three of its sigmas stays below
    ``3 delta / 8``, short of the ``delta / 2`` at which the log-likelihood ratio drifts
    upwards);
    ``threshold`` default :func:`cusum_threshold` of ``false_alarm_per_hour``.  After an
    alarm the CUSUMs of that axis restart from zero (every alarm of a fault-free log is a
    false alarm).  ``frozen_time`` (s; ``None`` off): flag an axis whose output repeats
    exactly that long (a stuck sensor; a noisy one never repeats).
    """
    det = FaultDetector() if detector is None else detector
    if not isinstance(det, FaultDetector):
        raise TypeError(f"argument 'detector' must be a FaultDetector; got {describe(det)}")
    shifts, arming, threshold = det.shifts, det.arming, det.threshold
    frozen_time, false_alarm_per_hour = det.frozen_time, det.false_alarm_per_hour
    res = rates if rates is not None else array_rates(log, geometry=geometry,
                                                      noise_std=noise_std)
    t = np.asarray(log.time, dtype=float)
    dt = float(np.median(np.diff(t))) if t.size > 1 else 0.01
    fs = 1.0 / dt
    y = res.bias_obs
    s = res.bias_std
    b, n = y.shape[:2]
    if bias is None:
        bh, bv = _running_bias(y, s, det.bias_tau * fs, max(0, round(det.bias_lag * fs)),
                               det.bias_prior)
    else:
        bh = np.broadcast_to(np.asarray(bias, dtype=float), y.shape)
        bv = (np.zeros(y.shape) if bias_std is None
              else np.broadcast_to(np.asarray(bias_std, dtype=float), y.shape) ** 2)
    sd = s
    z = (y - bh)
    ok = np.isfinite(z) & np.isfinite(sd)
    z = np.where(ok, z, 0.0)
    inv_var = np.where(ok, 1.0 / np.where(ok, sd, 1.0) ** 2, 0.0)
    d = np.asarray(tuple(shifts), dtype=float)
    if d.ndim != 1 or d.size == 0 or np.any(~(d > 0)):
        raise ValueError("argument 'shifts' must hold positive shift sizes (rad/s)")
    nc = 3 * 2 * d.size
    h = cusum_threshold(false_alarm_per_hour, fs, nc) if threshold is None else float(threshold)
    S = np.zeros((b, 3, 2, d.size))
    last0 = np.zeros((b, 3, 2, d.size), dtype=np.int64)
    stat = np.zeros((b, n, 3))
    sign = np.array([1.0, -1.0])[None, None, :, None]
    alarms: list[list[dict[str, Any]]] = [[] for _ in range(b)]
    first = np.full((b, 3), np.nan)
    positive("arming", arming)
    armed_all = np.sqrt(bv)[..., None] * arming < d  # (B, N, 3, n_shifts)
    for k in range(n):
        zk = z[:, k][:, :, None, None]
        ik = inv_var[:, k][:, :, None, None]
        S = np.maximum(0.0, S + (d * sign * zk - 0.5 * d * d) * ik)
        S = np.where(armed_all[:, k][:, :, None, :], S, 0.0)
        last0 = np.where(S == 0.0, k, last0)
        stat[:, k] = S.reshape(b, 3, -1).max(axis=-1) / h
        hit = S > h
        if np.any(hit):
            for bi, ax in zip(*np.nonzero(hit.any(axis=(2, 3))), strict=True):
                flat = np.where(hit[bi, ax], S[bi, ax], -np.inf)
                si, di = np.unravel_index(int(np.argmax(flat)), flat.shape)
                alarms[bi].append({"axis": AXES[ax], "time_s": float(t[k]),
                                   "onset_s": float(t[min(int(last0[bi, ax, si, di]) + 1,
                                                          n - 1)]),
                                   "kind": "rate disagreement",
                                   "shift_deg_s": float(d[di] / DEG),
                                   "sign": "+" if si == 0 else "-"})
                if np.isnan(first[bi, ax]):
                    first[bi, ax] = t[k]
                S[bi, ax] = 0.0
                last0[bi, ax] = k
    if frozen_time is not None:
        g = np.asarray(log.gyro, dtype=float)
        if g.ndim == 2:
            g = g[None]
        m = max(2, round(positive("frozen_time", frozen_time, unit="s") * fs))
        same = np.zeros(g.shape, dtype=bool)
        same[:, 1:] = (g[:, 1:] == g[:, :-1]) & np.isfinite(g[:, 1:])
        for bi in range(b):
            for ax in range(3):
                run = 0
                for k in np.flatnonzero(same[bi, :, ax]):
                    run = run + 1 if k > 0 and same[bi, k - 1, ax] else 1
                    if run == m - 1:
                        alarms[bi].append({"axis": AXES[ax], "time_s": float(t[k]),
                                           "onset_s": float(t[k - m + 1]), "kind": "stuck",
                                           "shift_deg_s": None, "sign": None})
                        if np.isnan(first[bi, ax]) or t[k] < first[bi, ax]:
                            first[bi, ax] = t[k]
        for a in alarms:
            a.sort(key=lambda e: e["time_s"])
    bound = nc * fs * 3600.0 * math.exp(-h)
    return GyroFaultReport(time=t, alarms=alarms, first_alarm=first, statistic=stat,
                           residual=np.where(ok, z * np.sqrt(inv_var), np.nan), threshold=h,
                           shifts=tuple(float(x) for x in d), false_alarm_bound_per_hour=bound)
