r"""Where the array pays as a rate sensor: gyro-bias accuracy against baseline, sensor grade,
manoeuvre rate and duration; the filter beside the Cramer-Rao bound; lever-arm errors.

``dualarc design --array-rates`` runs :func:`bias_study` and writes ``array_rates.md``,
``array_rates.json``, ``array_rates_crb.csv`` and the figure ``array_rates.png``.

What is computed
----------------
* **Geometries** (:func:`study_geometry`), each scaled by one length ``L``: ``arc`` the
  thesis's dual arc of radius ``L`` (13 radial sensors per arc and the centre triad, rank 8);
  ``arc12`` the same plus one tangential sensor per arc and both end pairs (35 sensors,
  rank 12: :func:`~dualarc.design.observability.suggestions`); ``airframe`` three-axis sensor
  triads at the nose and tail (``+-L`` on x), the wing tips (``+-L`` on y), the top of the fin
  (``-L`` on x, ``0.375 L`` above) and the CG (18 sensors, rank 12): where a real installation
  would put them.  A dual arc of metres stands for sensors at lever arms of that size.
* **Manoeuvre** (:func:`rate_manoeuvre`): a sustained rotation of constant magnitude ``Omega``
  (a coning at 0.25 Hz, the rate vector 30 deg out of the body x-y plane) on a rate table
  (no translation): every axis sees rate, the products ``pr``, ``qr`` that fix the relative
  signs are non-zero.  The thesis's Phase III (:func:`dualarc.plant.scenarios.run_scenario`)
  is evaluated beside it.
* **The bound** (:func:`dualarc.estimators.array_rates.bias_crb`): Fisher information of the
  gyro and every accelerometer with the true measurement model along the true rate history;
  the rate, specific force and angular acceleration are free at every sample.  It is
  independent of the filter (no recursion, no tuning).
* **The filter** (:func:`filter_monte_carlo`): the composable filter with
  :class:`~dualarc.estimators.array_rates.ArrayRates` as its only aiding, on Monte Carlo logs
  (:func:`dualarc.sensors.simulate.measure`), each run's initial bias drawn from the filter's prior
  (as the Bayesian bound assumes; the bound includes that prior).
* **The gyro at rest**: ``sigma_g / sqrt(fs T)``.  The array in flight can approach it but
  never beat it over the same time: the bias is observed as ``gyro - w_array``, whose noise
  is the gyro's plus the array's.  :func:`breakeven_radius` gives the baseline at which the
  array's rate noise equals the gyro's (the in-flight bound is then ``sqrt(2)`` times the rest
  bound) and at which it is within 10 % of it.
* **Lever-arm knowledge** (:func:`perturbed_geometry`): the filter believes sensor positions
  off by ``N(0, s^2)`` per component (and axes misaligned), the log is simulated with the true
  ones.  A position error ``dr`` turns the centripetal term ``w x (w x r)`` into a bias of
  order ``|w|^2 dr`` per sensor, i.e. a rate error of order ``|w| dr / L``: a scale-factor
  error of ``dr / L`` on the array's rate, which the bias absorbs where the manoeuvre is not
  symmetric.
"""

from __future__ import annotations

import functools
import json
import math
import time as _time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..outputs import json_ready
from ..sensors.array import AccelerometerArray, thesis_array
from ..trajectory import Trajectory
from ..units import DEG, G0, INCH
from ..validation import choice, describe, finite_scalar, integer, positive

__all__ = [
    "FAMILIES",
    "FAULTS",
    "GRADES",
    "BiasStudySettings",
    "FdiSettings",
    "GeometryError",
    "bias_study",
    "breakeven_radius",
    "cmd_array_rates",
    "crb_for",
    "fdi_monte_carlo",
    "filter_monte_carlo",
    "inject_gyro_fault",
    "perturbed_geometry",
    "plot_bias_study",
    "quick_study",
    "rate_manoeuvre",
    "render_markdown",
    "study_geometry",
    "write_study",
]

FAMILIES = ("arc", "arc12", "airframe")
#: Sensor grades: the thesis's simulation and Tables 4.30-4.32 (studies A-C).
GRADES = ("thesis", "adxrs450-adxl326-a", "adxrs450-adxl326-b", "adxrs450-adxl326-c")
RADII_M = (3 * INCH, 6 * INCH, 12 * INCH, 0.5, 1.0, 2.0, 4.0)
RATES = (0.1, 0.3, 1.0)
DURATIONS = (10.0, 60.0)
#: Fin height of the airframe geometry as a fraction of ``L``.
FIN = 0.375
#: Prior std of the filter's bias in the Monte Carlo (rad/s; also in the bound).
MC_PRIOR = 2.0 * DEG


@functools.lru_cache(maxsize=64)
def study_geometry(family: str, length: float) -> AccelerometerArray:
    """The geometry ``family`` (:data:`FAMILIES`) scaled by ``length`` (m; cached: the
    arrays are immutable)."""
    from . import observability as O

    if family == "arc":
        return thesis_array(13, length)
    if family == "arc12":
        return O.suggestions(thesis_array(13, length))[-1].array
    if family == "airframe":
        L = float(length)
        locs = {"nose": (L, 0, 0), "tail": (-L, 0, 0), "rtip": (0, L, 0), "ltip": (0, -L, 0),
                "fin": (-L, 0, -FIN * L), "cg": (0, 0, 0)}
        pos, ax, names, groups = [], [], [], {}
        for where, p in locs.items():
            groups[where] = tuple(range(len(names), len(names) + 3))
            for j, c in enumerate("xyz"):
                pos.append(p)
                e = np.zeros(3)
                e[j] = 1.0
                ax.append(e)
                names.append(f"c{c}" if where == "cg" else f"{where}_{c}")
        return AccelerometerArray(positions=np.array(pos, float), axes=np.array(ax),
                                  names=tuple(names), groups=groups, radius=L)
    raise ValueError(f"argument 'family' must be one of {FAMILIES}; got {family!r}")


def rate_manoeuvre(rate: float, duration: float, *, dt: float = 0.01, batch: int = 1,
                   cone_hz: float = 0.25, elevation: float = 30.0 * DEG) -> Trajectory:
    """A coning of constant rate magnitude ``rate`` (rad/s): ``w = rate [cos(e) cos(nu t),
    cos(e) sin(nu t), sin(e)]``, ``nu = 2 pi cone_hz``, on a rate table (the CG at rest: the
    specific force is gravity's reaction, ``f = -A^T g``)."""
    from ..attitude import quat_multiply, quat_normalize, quat_to_dcm, quat_to_euler, rotvec_to_quat

    n = round(duration / dt) + 1
    t = np.arange(n) * dt
    nu = 2.0 * math.pi * cone_hz
    ce, se = math.cos(elevation), math.sin(elevation)
    w = rate * np.stack([ce * np.cos(nu * t), ce * np.sin(nu * t), np.full(n, se)], -1)
    wd = rate * nu * ce * np.stack([-np.sin(nu * t), np.cos(nu * t), np.zeros(n)], -1)
    q = np.empty((n, 4))
    q[0] = [1.0, 0.0, 0.0, 0.0]
    for k in range(1, n):
        q[k] = quat_normalize(quat_multiply(q[k - 1], rotvec_to_quat(0.5 * (w[k - 1] + w[k])
                                                                      * dt)))
    R = quat_to_dcm(q)
    f = -np.einsum("nji,j->ni", R, np.array([0.0, 0.0, G0]))
    z3 = np.zeros((n, 3))
    z1 = np.zeros(n)

    def rep(x):
        return np.repeat(np.asarray(x)[None], batch, axis=0)

    return Trajectory(time=t, position_ned=rep(z3), velocity_ned=rep(z3),
                      velocity_body=rep(z3), quaternion=rep(q), euler=rep(quat_to_euler(q)),
                      omega=rep(w), omega_dot=rep(wd), specific_force=rep(f),
                      acceleration_body=rep(z3), airspeed=rep(z1), alpha=rep(z1),
                      beta=rep(z1), alpha_dot=rep(z1), gust_velocity=rep(z3),
                      gust_rates=rep(z3), controls=rep(np.zeros((n, 5))),
                      commands=rep(np.zeros((n, 4))),
                      metadata={"scenario": f"coning {rate:g} rad/s", "rate_rad_s": rate,
                                "cone_hz": cone_hz, "elevation_rad": elevation})


def perturbed_geometry(geometry: AccelerometerArray, lever_arm_std: float,
                       rng: np.random.Generator, misalignment_std: float = 0.0,
                       scale: float = 0.0) -> AccelerometerArray:
    """``geometry`` as an estimator with imperfect knowledge believes it: every position off
    by ``N(0, lever_arm_std^2)`` (m) per component and scaled by ``1 + scale`` (a systematic
    error, e.g. a wrong radius), every axis tilted by ``N(0, misalignment_std^2)`` (rad)
    about two perpendicular directions; sensors at the CG (the centre triad: the reference
    point itself) keep their position."""
    pos = np.array(geometry.positions) * (1.0 + scale)
    at_cg = np.linalg.norm(pos, axis=1) <= 1e-12
    pos = pos + np.where(at_cg[:, None], 0.0, rng.standard_normal(pos.shape) * lever_arm_std)
    ax = np.array(geometry.axes)
    if misalignment_std > 0:
        tilt = rng.standard_normal(ax.shape) * misalignment_std
        tilt -= np.einsum("mk,mk->m", tilt, ax)[:, None] * ax
        ax = ax + tilt
        ax /= np.linalg.norm(ax, axis=1, keepdims=True)
    return AccelerometerArray(positions=pos, axes=ax, names=geometry.names,
                              groups=dict(geometry.groups), arc_angles=dict(geometry.arc_angles),
                              radius=geometry.radius)


def _spec(grade: str):
    from ..sensors.errors import get_preset

    return get_preset(grade)


def crb_for(traj: Trajectory, geometry: AccelerometerArray, grade: str, *,
            prior_std: float | None = None, extra_noise: dict[int, float] | None = None):
    """:func:`~dualarc.estimators.array_rates.bias_crb` of run 0 of ``traj`` for ``grade``'s
    noise (``extra_noise``: per-sensor std added in quadrature, e.g. structural vibration)."""
    from ..estimators.array_rates import bias_crb

    sp = _spec(grade)
    return bias_crb(traj.omega[0], geometry=geometry, accel_noise=sp.accelerometer.noise_std,
                    gyro_noise=sp.gyro.noise_std, rate_hz=1.0 / traj.dt, prior_std=prior_std,
                    time=traj.time, accel_noise_per_sensor=_noise_vector(geometry, sp,
                                                                         extra_noise))


def _noise_vector(geometry, sp, extra):
    if not extra:
        return None
    s = np.full(geometry.M, sp.accelerometer.noise_std)
    for i, e in extra.items():
        s[i] = math.hypot(s[i], e)
    return s


@dataclass(frozen=True)
class GeometryError:
    """How wrong the geometry a filter believes is (:func:`perturbed_geometry`):
    ``lever_arm_std`` (m, default 0) per position component, ``misalignment_std`` (rad,
    default 0) per axis, ``scale`` (default 0) every position scaled by ``1 + scale``."""

    lever_arm_std: float = 0.0
    misalignment_std: float = 0.0
    scale: float = 0.0

    def __post_init__(self) -> None:
        positive("lever_arm_std", self.lever_arm_std, allow_zero=True, unit="m")
        positive("misalignment_std", self.misalignment_std, allow_zero=True, unit="rad")
        finite_scalar("scale", self.scale)

    @property
    def is_zero(self) -> bool:
        """True where the filter believes the true geometry."""
        return not (self.lever_arm_std > 0 or self.misalignment_std > 0 or self.scale != 0)


def filter_monte_carlo(traj: Trajectory, geometry: AccelerometerArray, grade: str, *,
                       runs: int, rng: np.random.Generator,
                       believed: GeometryError | None = None,
                       prior_std: float = MC_PRIOR) -> dict[str, Any]:
    """RMSE of the filter's bias (aided only by :class:`~.estimators.array_rates.ArrayRates`;
    initial attitude levelled from the log, nothing taken from the truth but the scoring)
    over ``runs`` logs of run 0 of ``traj``.  Each run draws its sensor noise, its initial
    bias error from ``N(0, prior_std^2)`` and (``believed`` not zero: a
    :class:`GeometryError`) the geometry the filter believes (:func:`perturbed_geometry`);
    the log uses the true one.  Returns ``rmse`` (N, 3)
    rad/s, ``final`` (3,) the RMSE at the end, ``final_se`` its standard error,
    ``filter_std`` (3,) the filter's own final std (rms over runs) and ``wall_s``."""
    from ..estimators.array_rates import ArrayRates
    from ..estimators.filter import FilterConfig, estimate
    from ..sensors.simulate import measure

    t0 = _time.perf_counter()
    rep = traj.repeat_run(runs)
    s_log, s_init, s_geo = rng.spawn(3)
    sp = _spec(grade)
    log = measure(rep, sp, s_log, array=geometry, air_data_noise=None, gnss_velocity_std=None,
                  reference=False)
    tb = log.truth["gyro_bias"]
    b0 = tb[:, 0] + s_init.standard_normal((runs, 3)) * prior_std
    cfg = FilterConfig(bias_sigma=prior_std, bias_clip=max(50 * DEG, 20 * prior_std))
    err = GeometryError() if believed is None else believed
    if not isinstance(err, GeometryError):
        raise TypeError(f"argument 'believed' must be a GeometryError; got {describe(err)}")
    perturbed = not err.is_zero
    if perturbed:
        errs = np.empty((runs, traj.n_samples, 3))
        fstd = np.empty((runs, 3))
        gens = s_geo.spawn(runs)
        for i in range(runs):
            wrong = perturbed_geometry(geometry, err.lever_arm_std, gens[i],
                                       err.misalignment_std, err.scale)
            one = log.run(i)
            est = estimate(one, ArrayRates(geometry=wrong), config=cfg, initial_bias=b0[i])
            errs[i] = est.bias[0] - one.truth["gyro_bias"][0]
            fstd[i] = est.std[0, -1, 3:6]
    else:
        est = estimate(log, ArrayRates(), config=cfg, initial_bias=b0)
        errs = est.bias - tb
        fstd = est.std[:, -1, 3:6]
    rmse = np.sqrt(np.mean(errs**2, axis=0))
    final = rmse[-1]
    out = {"rmse": rmse, "final": final, "final_se": final / math.sqrt(2 * runs),
           "filter_std": np.sqrt(np.mean(fstd**2, axis=0)), "runs": runs}
    if not perturbed:
        out["full_cov_final"] = _full_cov_final(log, b0, prior_std)
    out["wall_s"] = _time.perf_counter() - t0
    return out


def _full_cov_final(log: Any, b0: np.ndarray, prior_std: float) -> np.ndarray:
    """RMSE (3,) at the end of the array's bias observations of ``log`` combined with their
    full 3 x 3 covariance (what the filter would do with a full-covariance bias-observation
    slot): the batch GLS estimate with the prior ``N(b0, prior_std^2)``."""
    from ..estimators.array_rates import ArrayRates, array_rates

    res = array_rates(log)
    cov = res.covariance + np.eye(3) * res.gyro_noise**2
    ok = np.all(res.bias_std <= ArrayRates().max_std, axis=-1)
    info = np.where(ok[..., None, None], np.linalg.inv(cov), 0.0)
    iy = np.einsum("bnij,bnj->bi", info, np.nan_to_num(res.bias_obs))
    J = info.sum(axis=1) + np.eye(3) / prior_std**2
    bg = np.linalg.solve(J, (iy + b0 / prior_std**2)[..., None])[..., 0]
    e = bg - log.truth["gyro_bias"][:, -1]
    return np.sqrt(np.mean(e**2, axis=0))


def breakeven_radius(family: str, grade: str, traj: Trajectory, factor: float = math.sqrt(2),
                     axis: int = 0, lo: float = 0.01, hi: float = 1000.0) -> float:
    """The length ``L`` at which the array's bound on bias axis ``axis`` at the end of
    ``traj`` is ``factor`` times the gyro-at-rest bound over the same samples (``inf`` beyond
    ``hi``).  ``factor = sqrt(2)``: the array's rate noise equals the gyro's.  The bound falls
    towards the rest bound as ``L`` grows and never below it.

    Every family scales exactly: positions are proportional to ``L``, so the product columns
    and the angular-acceleration columns of the design matrix are, the elimination of ``f``
    and ``wdot`` does not change, and the products' information is ``L^2`` times that at
    ``L = 1``; the bisection (in ``log L``) works on that."""
    from ..estimators.array_rates import product_information
    from ..sensors.geometry import rate_product_jacobians, true_sensor_geometry

    sp = _spec(grade)
    geo = true_sensor_geometry(study_geometry(family, 1.0))
    Lam, _, _, _ = product_information(geo, sp.accelerometer.noise_std)
    G = rate_product_jacobians(traj.omega[0])
    J1 = np.swapaxes(G, -1, -2) @ Lam @ G
    sg2 = sp.gyro.noise_std**2
    S_ = np.eye(3) / sg2
    n = traj.n_samples
    rest = math.sqrt(sg2 / n)

    def ratio(L: float) -> float:
        Ja = J1 * L * L
        per = S_ - S_ @ np.linalg.solve(Ja + S_, np.broadcast_to(S_, Ja.shape))
        info = per.sum(axis=0)
        return float(math.sqrt(np.linalg.inv(info)[axis, axis]) / rest)

    if ratio(hi) > factor:
        return math.inf
    if ratio(lo) < factor:
        return lo
    a, c = math.log(lo), math.log(hi)
    for _ in range(40):
        m = 0.5 * (a + c)
        if ratio(math.exp(m)) > factor:
            a = m
        else:
            c = m
    return float(math.exp(0.5 * (a + c)))


FAULTS = ("stuck", "stuck-noisy", "jump", "drift")


def inject_gyro_fault(gyro: np.ndarray, time: np.ndarray, kind: str, axis: np.ndarray,
                      onset: np.ndarray, magnitude: float, rng: np.random.Generator,
                      noise_std: float = 0.0) -> np.ndarray:
    """A copy of ``gyro`` (B, N, 3) with one fault per run on ``axis[b]`` from ``onset[b]``
    (s): ``"stuck"`` the output frozen at its value at the onset; ``"stuck-noisy"`` frozen
    with the gyro's white noise (``noise_std``) still on it; ``"jump"`` a bias step of
    ``magnitude`` (rad/s); ``"drift"`` a bias ramp of ``magnitude`` (rad/s per s)."""
    if kind not in FAULTS:
        raise ValueError(f"argument 'kind' must be one of {FAULTS}; got {kind!r}")
    g = np.array(gyro, dtype=float)
    k0 = np.searchsorted(time, onset)
    for b in range(g.shape[0]):
        k, a = int(k0[b]), int(axis[b])
        if kind == "stuck":
            g[b, k:, a] = g[b, k, a]
        elif kind == "stuck-noisy":
            g[b, k:, a] = g[b, k, a] + noise_std * rng.standard_normal(g.shape[1] - k)
        elif kind == "jump":
            g[b, k:, a] += magnitude
        else:
            g[b, k:, a] += magnitude * (time[k:] - time[k])
    return g


@dataclass(frozen=True)
class FdiSettings:
    """What :func:`fdi_monte_carlo` flies: each of ``scenarios`` (default Phases I-III) x
    ``turbulence`` (default calm and severe); per cell ``false_alarm_runs`` (default ``runs``)
    fault-free runs, flown ``batch`` (50) at a time, and per fault of ``kinds`` (of
    :data:`FAULTS`; default the stuck ones) ``runs`` (40) runs with the fault of
    ``magnitude`` (rad/s, or rad/s per s for a drift; 0) on a random axis from a random
    onset in ``onset_window`` (s, 1 to 8); ``seed`` (0) the generator's."""

    scenarios: Sequence[str] = ("phase1", "phase2", "phase3")
    turbulence: Sequence[bool] = (False, True)
    runs: int = 40
    kinds: Sequence[str] = ("stuck", "stuck-noisy")
    magnitude: float = 0.0
    onset_window: tuple[float, float] = (1.0, 8.0)
    seed: int = 0
    batch: int = 50
    false_alarm_runs: int | None = None

    def __post_init__(self) -> None:
        integer("runs", self.runs)
        integer("seed", self.seed)
        integer("batch", self.batch, low=1)
        if self.false_alarm_runs is not None:
            integer("false_alarm_runs", self.false_alarm_runs)
        for kind in self.kinds:
            choice("kinds", kind, FAULTS)
        positive("magnitude", self.magnitude, allow_zero=True)
        lo, hi = (finite_scalar("onset_window", v, unit="s") for v in self.onset_window)
        if not 0.0 <= lo < hi:
            raise ValueError("argument 'onset_window' must be (start, end) s with "
                             f"0 <= start < end; got {self.onset_window!r}")


def fdi_monte_carlo(geometry: AccelerometerArray, grade: str,
                    settings: FdiSettings | None = None,
                    detector: Any = None) -> dict[str, Any]:
    """Detection delay, isolation and false alarms of
    :func:`~dualarc.estimators.array_rates.detect_gyro_faults` on the thesis's scenarios,
    flown as ``settings`` say (:class:`FdiSettings`, default its defaults), detected with
    ``detector`` (a :class:`~dualarc.estimators.array_rates.FaultDetector`, default its
    defaults).

    For each scenario x turbulence: ``false_alarm_runs`` fault-free runs counted for false
    alarms (every alarm is one), and for each fault kind ``runs`` runs with the fault on a
    random axis from a random onset in ``onset_window``; ``delay`` is the first alarm on the
    faulty axis at or after the onset (``inf``: none before the end), with and without the
    frozen-output check (``innovations`` only: the detector with ``frozen_time=None``).
    Returns ``cells`` (rows), ``flight_h`` (fault-free hours) and ``false_alarms``."""
    from ..estimators.array_rates import FaultDetector
    from ..plant.scenarios import get_scenario

    st = FdiSettings() if settings is None else settings
    if not isinstance(st, FdiSettings):
        raise TypeError(f"argument 'settings' must be an FdiSettings; got {describe(st)}")
    det = FaultDetector() if detector is None else detector
    if not isinstance(det, FaultDetector):
        raise TypeError(f"argument 'detector' must be a FaultDetector; got {describe(det)}")
    fdi = _Fdi(geometry, _spec(grade), np.random.default_rng(st.seed), det)
    cells = []
    total_s = 0.0
    total_fa = {"innovations": 0, "with_frozen_check": 0}
    fa_runs = st.runs if st.false_alarm_runs is None else st.false_alarm_runs
    for sc in st.scenarios:
        dur = get_scenario(sc).duration
        for turb in st.turbulence:
            cell = fdi.false_alarm_cell(sc, turb, fa_runs, st.batch)
            total_s += cell["flight_s"]
            for k in total_fa:
                total_fa[k] += cell["false_alarms"][k]
            cells.append(cell)
            for kind in st.kinds:
                lo, hi = st.onset_window
                cells.append(fdi.fault_cell(sc, turb, kind, st.runs, st.magnitude,
                                            (lo, min(hi, dur - 1.0))))
    return {"cells": cells, "flight_h": total_s / 3600.0, "false_alarms": total_fa,
            "grade": grade, "sensors": geometry.M}


#: The two detectors of :func:`fdi_monte_carlo`: the innovations alone, and with the
#: frozen-output check.
_DETECTORS = ("innovations", "with_frozen_check")


@dataclass(frozen=True)
class _Fdi:
    """The sensors, the generator and the detector of :func:`fdi_monte_carlo`."""

    geometry: AccelerometerArray
    sp: Any
    rng: np.random.Generator
    detector: Any

    def fly(self, sc: str, n: int, turb: bool) -> tuple[Any, Any]:
        """``n`` runs of the scenario ``sc`` and their log (the array only)."""
        from ..plant.scenarios import run_scenario
        from ..sensors.simulate import measure

        tr = run_scenario(sc, batch=n, turbulence=turb, rng=self.rng)
        return tr, measure(tr, self.sp, self.rng, array=self.geometry, air_data_noise=None,
                           gnss_velocity_std=None, reference=False)

    def detect(self, log: Any) -> dict[str, Any]:
        """Each detector's report on ``log``."""
        from ..estimators.array_rates import array_rates, detect_gyro_faults

        res = array_rates(log)
        detectors = (replace(self.detector, frozen_time=None), self.detector)
        return {label: detect_gyro_faults(log, det, rates=res)
                for label, det in zip(_DETECTORS, detectors, strict=True)}

    def false_alarm_cell(self, sc: str, turb: bool, fa_runs: int, batch: int
                         ) -> dict[str, Any]:
        """The alarms of each detector on ``fa_runs`` fault-free runs (flown ``batch`` at a
        time)."""
        fa = dict.fromkeys(_DETECTORS, 0)
        flown = 0.0
        done = 0
        while done < fa_runs:
            nb = min(batch, fa_runs - done)
            tr, log = self.fly(sc, nb, turb)
            for label, rep in self.detect(log).items():
                fa[label] += sum(len(a) for a in rep.alarms)
            flown += nb * float(tr.time[-1] - tr.time[0])
            done += nb
        return {"scenario": sc, "turbulence": turb, "fault": None, "flight_s": flown,
                "false_alarms": fa}

    def fault_cell(self, sc: str, turb: bool, kind: str, runs: int, magnitude: float,
                   window: tuple[float, float]) -> dict[str, Any]:
        """``runs`` runs with the fault ``kind`` on a random axis from a random onset in
        ``window``: each detector's delay and isolation."""
        _, log = self.fly(sc, runs, turb)
        axis = self.rng.integers(0, 3, runs)
        onset = self.rng.uniform(window[0], window[1], runs)
        g = inject_gyro_fault(log.gyro, log.time, kind, axis, onset, magnitude, self.rng,
                              self.sp.gyro.noise_std)
        row = {"scenario": sc, "turbulence": turb, "fault": kind, "runs": runs,
               "magnitude": magnitude}
        for label, rep in self.detect(replace(log, gyro=g)).items():
            row[label] = _detection(rep, log.time, onset, axis)
        # how far the true rate moved from the stuck value within 1 s of the onset
        if kind.startswith("stuck"):
            row["rate_moved_within_1s_deg_s"] = _rate_moved(log, onset, axis)
        return row


def _detection(rep: Any, time: np.ndarray, onset: np.ndarray,
               axis: np.ndarray) -> dict[str, Any]:
    """Per run the delay of the first alarm on the faulty ``axis`` at or after the onset
    (``inf``: none) and whether the first alarm after it isolates that axis."""
    runs = onset.size
    delay = np.full(runs, np.inf)
    iso = np.zeros(runs, bool)
    for b in range(runs):
        t_on = float(time[np.searchsorted(time, onset[b])])
        after = [a for a in rep.alarms[b] if a["time_s"] >= t_on - 1e-9]
        hit = [a for a in after if a["axis"] == "xyz"[axis[b]]]
        if hit:
            delay[b] = hit[0]["time_s"] - t_on
        iso[b] = bool(after) and after[0]["axis"] == "xyz"[axis[b]]
    return {"delay_s": delay.tolist(), "within_1s": float(np.mean(delay <= 1.0)),
            "median_delay_s": float(np.median(delay)), "isolated": float(np.mean(iso))}


def _rate_moved(log: Any, onset: np.ndarray, axis: np.ndarray) -> list[float]:
    """Per run how far (deg/s) the true rate of the faulty axis moved from its value at the
    onset within 1 s."""
    w = log.truth["omega"] + log.truth["gyro_bias"]
    k0 = np.searchsorted(log.time, onset)
    k1 = np.minimum(k0 + round(1.0 / log.dt), log.time.size - 1)
    moved = np.array([np.max(np.abs(w[b, k0[b]:k1[b] + 1, axis[b]] - w[b, k0[b], axis[b]]))
                      for b in range(onset.size)])
    return (moved / DEG).tolist()


def _phase3(batch: int = 1) -> Trajectory:
    from ..plant.scenarios import run_scenario

    return run_scenario("phase3", batch=batch)


@dataclass(frozen=True)
class BiasStudySettings:
    """The grid of :func:`bias_study` (SI): the bound over ``families`` (:data:`FAMILIES`) x
    ``radii`` (m) x ``grades`` (sensor presets) x ``rates`` (rad/s) x ``durations`` (s) of the
    coning; the filter's Monte Carlo (``runs`` runs per cell, generator seeded by ``seed``)
    at ``mc_radii`` (default ``radii``) x ``mc_grades`` (default the thesis's and Table 4.32
    A) on the coning at ``mc_rate`` (rad/s) for the first duration, and Phase III; the
    filter believing a geometry off by ``lever_arm_mm`` (mm, per component) or scaled by
    ``1 + lever_arm_scale_pct / 100``, at ``lever_arm_radii`` (m)."""

    radii: Sequence[float] = RADII_M
    grades: Sequence[str] = GRADES
    rates: Sequence[float] = RATES
    durations: Sequence[float] = DURATIONS
    families: Sequence[str] = FAMILIES
    runs: int = 20
    seed: int = 0
    mc_radii: Sequence[float] | None = None
    mc_grades: Sequence[str] | None = None
    mc_rate: float = 0.3
    lever_arm_mm: Sequence[float] = (0.0, 1.0, 3.0, 10.0, 30.0)
    lever_arm_radii: Sequence[float] = (0.3, 1.0, 4.0)
    lever_arm_scale_pct: Sequence[float] = (0.3, 1.0, 3.0)

    def __post_init__(self) -> None:
        integer("runs", self.runs, low=1)
        integer("seed", self.seed)
        positive("mc_rate", self.mc_rate, unit="rad/s")
        for name, unit in (("radii", "m"), ("rates", "rad/s"), ("durations", "s"),
                           ("lever_arm_radii", "m"), ("mc_radii", "m")):
            for v in getattr(self, name) or ():
                positive(name, v, unit=unit)
        for v in self.lever_arm_mm:
            positive("lever_arm_mm", v, allow_zero=True, unit="mm")
        for f in self.families:
            choice("families", f, FAMILIES)
        if not self.durations:
            raise ValueError("argument 'durations' must hold at least one duration (s); "
                             "got none")


def bias_study(settings: BiasStudySettings | None = None, *,
               progress: Any = None) -> dict[str, Any]:
    """Every number of the study on the grid ``settings`` (:class:`BiasStudySettings`,
    default its defaults; SI inside; see the module docstring).  ``progress``: called with
    a message per step (default: silent).

    ``crb``: rows (family, grade, rate, duration, radius) with the bound at the end on each
    axis and the rest bound; ``phase3``: the same on the thesis's Phase III (10 s);
    ``filter``: the filter's Monte Carlo RMSE beside the bound (``arc`` family, ``mc_radii``
    x ``mc_grades`` at ``mc_rate`` for the first duration, and Phase III); ``breakeven``:
    :func:`breakeven_radius` per family, grade and rate; ``lever_arm``: the filter with a
    believed geometry off by ``lever_arm_mm`` (mm, per component) at ``lever_arm_radii``;
    ``lever_arm_scale``: every position scaled by ``1 + lever_arm_scale_pct / 100`` (a
    systematic error); ``flex``: the bound with white vibration at the wing tips.
    """
    st = BiasStudySettings() if settings is None else settings
    if not isinstance(st, BiasStudySettings):
        raise TypeError(f"argument 'settings' must be a BiasStudySettings; got "
                        f"{describe(st)}")

    def say(msg: str) -> None:
        if progress is not None:
            progress(msg)

    t_start = _time.perf_counter()
    rng = np.random.default_rng(st.seed)
    radii, grades, rates, families, runs = st.radii, st.grades, st.rates, st.families, st.runs
    mc_radii = tuple(radii) if st.mc_radii is None else tuple(st.mc_radii)
    mc_grades = ("thesis", "adxrs450-adxl326-a") if st.mc_grades is None else tuple(
        st.mc_grades)
    out: dict[str, Any] = {"params": {"radii_m": list(radii), "grades": list(grades),
                                      "rates_rad_s": list(rates),
                                      "durations_s": list(st.durations),
                                      "families": list(families), "runs": runs,
                                      "seed": st.seed, "mc_rate": st.mc_rate,
                                      "mc_prior_deg_s": MC_PRIOR / DEG,
                                      "manoeuvre": "coning 0.25 Hz, rate vector 30 deg out of "
                                                   "the x-y plane, rate table"}}
    trajs = {(w, T): rate_manoeuvre(w, T) for w in rates for T in st.durations}
    say(f"bounds: {len(families) * len(grades) * len(rates) * len(st.durations) * len(radii)}"
        " cells")
    out["crb"] = _crb_rows_of(families, radii, grades, trajs)
    p3 = _phase3()
    out["phase3"] = _phase3_crb_rows(families, radii, grades, p3)
    say("break-even radii")
    T0 = st.durations[0]
    out["breakeven"] = _breakeven_rows(families, grades, rates, trajs, T0, p3)
    mc_traj = rate_manoeuvre(st.mc_rate, T0)
    out["filter"] = _filter_rows(mc_grades, mc_radii, mc_traj, p3, st.mc_rate, runs, rng, say)
    base = {"rate_rad_s": st.mc_rate, "duration_s": T0}
    out["lever_arm"] = _lever_arm_rows("lever_arm_mm", st.lever_arm_radii, st.lever_arm_mm,
                                       mc_traj, base, runs, rng, say)
    out["lever_arm_scale"] = _lever_arm_rows("scale_pct", st.lever_arm_radii,
                                             st.lever_arm_scale_pct, mc_traj, base, runs, rng,
                                             say)
    out["flex"] = _flex_rows(p3)
    out["wall_s"] = _time.perf_counter() - t_start
    return out


def _crb_rows_of(families: Sequence[str], radii: Sequence[float], grades: Sequence[str],
                 trajs: dict[tuple[float, float], Trajectory]) -> list[dict[str, Any]]:
    """The bound of every family, radius, grade and rate manoeuvre ``trajs[(rate,
    duration)]``."""
    rows = []
    for fam in families:
        for L in radii:
            geo = study_geometry(fam, L)
            for g in grades:
                for (w, T), tr in trajs.items():
                    b = crb_for(tr, geo, g)
                    rows.append({"family": fam, "grade": g, "rate_rad_s": w, "duration_s": T,
                                 "radius_m": L, "sensors": geo.M,
                                 "crb_deg_s": (b.std[-1] / DEG).tolist(),
                                 "rest_deg_s": float(b.rest_std[-1] / DEG)})
    return rows


def _phase3_crb_rows(families: Sequence[str], radii: Sequence[float], grades: Sequence[str],
                     p3: Trajectory) -> list[dict[str, Any]]:
    """The bound of every family, radius and grade on Phase III."""
    rows = []
    for fam in families:
        for L in radii:
            geo = study_geometry(fam, L)
            for g in grades:
                b = crb_for(p3, geo, g)
                rows.append({"family": fam, "grade": g, "radius_m": L, "sensors": geo.M,
                             "crb_deg_s": (b.std[-1] / DEG).tolist(),
                             "rest_deg_s": float(b.rest_std[-1] / DEG)})
    return rows


def _breakeven_rows(families: Sequence[str], grades: Sequence[str], rates: Sequence[float],
                    trajs: dict[tuple[float, float], Trajectory], T0: float,
                    p3: Trajectory) -> list[dict[str, Any]]:
    """:func:`breakeven_radius` (sqrt(2) and 1.1 times rest, every axis) per family, grade
    and rate at the duration ``T0``, then on Phase III."""
    rows = []
    for fam in families:
        for g in grades:
            for w in rates:
                tr = trajs[(w, T0)]
                rows.append({"family": fam, "grade": g, "rate_rad_s": w, "duration_s": T0,
                             "sqrt2_m": [breakeven_radius(fam, g, tr, axis=a) for a in range(3)],
                             "ten_percent_m": [breakeven_radius(fam, g, tr, 1.1, axis=a)
                                               for a in range(3)]})
        for g in grades:
            rows.append({"family": fam, "grade": g, "rate_rad_s": None, "duration_s": 10.0,
                         "scenario": "phase3",
                         "sqrt2_m": [breakeven_radius(fam, g, p3, axis=a) for a in range(3)],
                         "ten_percent_m": [breakeven_radius(fam, g, p3, 1.1, axis=a)
                                           for a in range(3)]})
    return rows


def _filter_rows(mc_grades: tuple[str, ...], mc_radii: tuple[float, ...], mc_traj: Trajectory,
                 p3: Trajectory, mc_rate: float, runs: int, rng: np.random.Generator,
                 say: Any) -> list[dict[str, Any]]:
    """The filter's Monte Carlo beside the bound (``arc`` family), on the coning ``mc_traj``
    and on Phase III, per grade and radius."""
    rows = []
    cells = [(g, L, "coning", mc_traj) for g in mc_grades for L in mc_radii] + \
            [(g, L, "phase3", p3) for g in mc_grades for L in mc_radii]
    for i, (g, L, what, tr) in enumerate(cells):
        say(f"filter Monte Carlo {i + 1}/{len(cells)}: {what}, {g}, L = {L:.3g} m")
        geo = study_geometry("arc", L)
        b = crb_for(tr, geo, g, prior_std=MC_PRIOR)
        mc = filter_monte_carlo(tr, geo, g, runs=runs, rng=rng)
        rows.append({"family": "arc", "grade": g, "radius_m": L, "manoeuvre": what,
                     "rate_rad_s": mc_rate if what == "coning" else None,
                     "duration_s": float(tr.time[-1]),
                     "crb_deg_s": (b.std[-1] / DEG).tolist(),
                     "rmse_deg_s": (mc["final"] / DEG).tolist(),
                     "rmse_se_deg_s": (mc["final_se"] / DEG).tolist(),
                     "filter_std_deg_s": (mc["filter_std"] / DEG).tolist(),
                     "full_cov_deg_s": (mc["full_cov_final"] / DEG).tolist(),
                     "ratio": (mc["final"] / b.std[-1]).tolist(), "runs": runs})
    return rows


#: The lever-arm rows of :func:`bias_study`: the row's key -> the :class:`GeometryError` of
#: :func:`filter_monte_carlo` for a value of it, and the progress message.
_LEVER_ARM_ERRORS: dict[str, tuple[Any, str]] = {
    "lever_arm_mm": (lambda mm: GeometryError(lever_arm_std=mm * 1e-3),
                     "lever-arm error {v:g} mm at L = {L:g} m"),
    "scale_pct": (lambda pc: GeometryError(scale=pc / 100.0),
                  "lever-arm scale error {v:g} % at L = {L:g} m"),
}


def _lever_arm_rows(key: str, radii: Sequence[float], values: Sequence[float],
                    traj: Trajectory, base: dict[str, Any], runs: int,
                    rng: np.random.Generator, say: Any) -> list[dict[str, Any]]:
    """The filter believing a wrong geometry (``arc`` family, Table 4.32 A): per radius and
    per value of ``values`` (the row's ``key`` of :data:`_LEVER_ARM_ERRORS`), the Monte Carlo
    on ``traj`` beside the bound of the true geometry; ``base``: the rate and duration of
    ``traj`` for the rows."""
    error_of, message = _LEVER_ARM_ERRORS[key]
    rows = []
    g = "adxrs450-adxl326-a"
    for L in radii:
        geo = study_geometry("arc", L)
        b = crb_for(traj, geo, g, prior_std=MC_PRIOR)
        for v in values:
            say(message.format(v=v, L=L))
            mc = filter_monte_carlo(traj, geo, g, runs=runs, rng=rng, believed=error_of(v))
            rows.append({"family": "arc", "grade": g, "radius_m": L, key: v, **base,
                         "crb_deg_s": (b.std[-1] / DEG).tolist(),
                         "rmse_deg_s": (mc["final"] / DEG).tolist(),
                         "rmse_se_deg_s": (mc["final_se"] / DEG).tolist(), "runs": runs})
    return rows


def _flex_rows(p3: Trajectory) -> list[dict[str, Any]]:
    """Structural vibration at the wing tips (white approximation), airframe family, on
    Phase III."""
    rows = []
    for L in (1.0, 4.0):
        geo = study_geometry("airframe", L)
        tips = [i for k in ("rtip", "ltip") for i in geo.groups[k]]
        for vib_g in (0.0, 0.01, 0.05, 0.2):
            b = crb_for(p3, geo, "adxrs450-adxl326-a",
                        extra_noise={i: vib_g * G0 for i in tips})
            rows.append({"family": "airframe", "grade": "adxrs450-adxl326-a", "radius_m": L,
                         "tip_vibration_g": vib_g, "scenario": "phase3",
                         "crb_deg_s": (b.std[-1] / DEG).tolist()})
    return rows


# ---------------------------------------------------------------------------------------
# rendering
# ---------------------------------------------------------------------------------------
def _crb_rows(study, **sel):
    return [r for r in study["crb"] if all(r[k] == v for k, v in sel.items())]


def plot_bias_study(study: dict[str, Any], path: str | Path) -> Path:
    """The designer's figure (PNG): (a) bias bound after 10 s against the baseline for every
    grade at 0.3 rad/s, the gyro-at-rest bounds dashed, the filter's RMSE as markers; (b)
    against the rate; (c) against the duration; (d) the lever-arm error."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    p = study["params"]
    fig, ax = plt.subplots(2, 2, figsize=(11, 8.5))
    s = _PlotSetup(
        study=study, p=p, T0=p["durations_s"][0],
        w0=p["mc_rate"] if p["mc_rate"] in p["rates_rad_s"] else p["rates_rad_s"][0],
        colors={g: f"C{i}" for i, g in enumerate(p["grades"])},
        short={g: g.replace("adxrs450-adxl326-", "Table 4.32 ").replace("thesis", "thesis")
               for g in p["grades"]})
    _plot_baseline(ax[0, 0], s)
    _plot_rate(ax[0, 1], s)
    _plot_duration(ax[1, 0], s)
    _plot_lever_arm(ax[1, 1], s)
    for a in ax.flat:
        a.grid(True, which="both", alpha=0.3)
    fig.suptitle("Gyro-bias estimation from the accelerometer array's rates: Cramer-Rao bound "
                 "(lines) and the filter (markers)", fontsize=10)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


@dataclass(frozen=True)
class _PlotSetup:
    """What the panels of :func:`plot_bias_study` share: the study, its parameters, the first
    duration ``T0``, the rate ``w0`` of the panels, and per grade a colour and a short name."""

    study: dict[str, Any]
    p: dict[str, Any]
    T0: float
    w0: float
    colors: dict[str, str]
    short: dict[str, str]


def _plot_baseline(a: Any, s: _PlotSetup) -> None:
    """(a) the bound against the baseline per grade, the filter's RMSE as markers."""
    study, p, T0, w0, colors, short = s.study, s.p, s.T0, s.w0, s.colors, s.short
    for g in p["grades"]:
        rows = sorted(_crb_rows(study, family="arc", grade=g, rate_rad_s=w0, duration_s=T0),
                      key=lambda r: r["radius_m"])
        if not rows:
            continue
        L = [r["radius_m"] for r in rows]
        a.loglog(L, [r["crb_deg_s"][0] for r in rows], "-", color=colors[g],
                 label=f"{short[g]}: CRB")
        a.axhline(rows[0]["rest_deg_s"], color=colors[g], ls="--", lw=0.8)
        if "arc12" in p["families"]:
            r12 = sorted(_crb_rows(study, family="arc12", grade=g, rate_rad_s=w0,
                                   duration_s=T0), key=lambda r: r["radius_m"])
            a.loglog([r["radius_m"] for r in r12], [r["crb_deg_s"][0] for r in r12], ":",
                     color=colors[g], lw=1)
        mc = [r for r in study["filter"] if r["grade"] == g and r["manoeuvre"] == "coning"]
        if mc:
            a.errorbar([r["radius_m"] for r in mc], [r["rmse_deg_s"][0] for r in mc],
                       yerr=[r["rmse_se_deg_s"][0] for r in mc], fmt="o", color=colors[g],
                       ms=4, label=f"{short[g]}: filter RMSE")
            if all("full_cov_deg_s" in r for r in mc):
                a.plot([r["radius_m"] for r in mc], [r["full_cov_deg_s"][0] for r in mc], "x",
                       color=colors[g], ms=6, label=f"{short[g]}: full-covariance combination")
    a.axvline(3 * INCH, color="k", lw=0.6)
    a.text(3 * INCH, a.get_ylim()[0] * 1.3, " thesis 3 in", fontsize=7)
    a.set_xlabel("arc radius / lever arm L (m)")
    a.set_ylabel(f"bias x after {T0:g} s, 1 sigma (deg/s)")
    a.set_title(f"(a) baseline, sustained {w0:g} rad/s (dashed: gyro at rest; dotted: rank 12)",
                fontsize=8)
    a.legend(fontsize=6, ncol=2)


def _plot_rate(a: Any, s: _PlotSetup) -> None:
    """(b) the bound against the manoeuvre rate, three baselines, two grades."""
    p = s.p
    for i, L in enumerate((3 * INCH, 1.0, 4.0)):
        for g in ("thesis", "adxrs450-adxl326-a"):
            if g not in p["grades"] or L not in p["radii_m"]:
                continue
            rows = sorted(_crb_rows(s.study, family="arc", grade=g, radius_m=L,
                                    duration_s=s.T0), key=lambda r: r["rate_rad_s"])
            a.loglog([r["rate_rad_s"] for r in rows], [r["crb_deg_s"][0] for r in rows],
                     ["o-", "s--", "^:"][i], color=s.colors[g], ms=4,
                     label=f"{s.short[g]}, L = {L:.3g} m")
    a.set_xlabel("sustained rate (rad/s)")
    a.set_ylabel(f"bias x after {s.T0:g} s (deg/s)")
    a.set_title("(b) manoeuvre rate", fontsize=8)
    a.legend(fontsize=6)


def _plot_duration(a: Any, s: _PlotSetup) -> None:
    """(c) the bound against the duration, three baselines, the gyro at rest in grey."""
    p = s.p
    g = "adxrs450-adxl326-a" if "adxrs450-adxl326-a" in p["grades"] else p["grades"][0]
    for i, L in enumerate((3 * INCH, 1.0, 4.0)):
        if L not in p["radii_m"]:
            continue
        rows = sorted(_crb_rows(s.study, family="arc", grade=g, radius_m=L, rate_rad_s=s.w0),
                      key=lambda r: r["duration_s"])
        a.loglog([r["duration_s"] for r in rows], [r["crb_deg_s"][0] for r in rows],
                 ["o-", "s--", "^:"][i], color=f"C{i}", ms=4, label=f"L = {L:.3g} m, CRB")
        if rows:
            Ts = np.array([r["duration_s"] for r in rows])
            a.loglog(Ts, rows[0]["rest_deg_s"] * np.sqrt(Ts[0] / Ts), color="0.5", lw=0.8)
    a.set_xlabel("duration (s)")
    a.set_ylabel("bias x (deg/s)")
    a.set_title(f"(c) duration, {s.w0:g} rad/s, {s.short.get(g, g)} (grey: gyro at rest)",
                fontsize=8)
    a.legend(fontsize=6)


def _plot_lever_arm(a: Any, s: _PlotSetup) -> None:
    """(d) the filter's RMSE against the lever-arm error, the bound dashed."""
    study = s.study
    for i, L in enumerate(sorted({r["radius_m"] for r in study["lever_arm"]})):
        rows = sorted([r for r in study["lever_arm"] if r["radius_m"] == L],
                      key=lambda r: r["lever_arm_mm"])
        mm = [max(r["lever_arm_mm"], 0.3) for r in rows]
        a.errorbar(mm, [r["rmse_deg_s"][0] for r in rows],
                   yerr=[r["rmse_se_deg_s"][0] for r in rows], fmt="o-", color=f"C{i}",
                   ms=4, label=f"L = {L:g} m: filter RMSE")
        a.axhline(rows[0]["crb_deg_s"][0], color=f"C{i}", ls="--", lw=0.8)
    a.set_xscale("log")
    a.set_yscale("log")
    a.set_xlabel("lever-arm error, 1 sigma per component (mm; 0 plotted at 0.3)")
    a.set_ylabel(f"bias x after {s.T0:g} s (deg/s)")
    a.set_title(f"(d) lever-arm knowledge, {s.w0:g} rad/s, Table 4.32 A (dashed: CRB, "
                "true geometry)", fontsize=8)
    a.legend(fontsize=6)


def _f(x: float | None, spec: str = ".3g") -> str:
    if x is None or not math.isfinite(x):
        return "never" if x is not None else "-"
    return format(x, spec)


def render_markdown(study: dict[str, Any], figure: str | None = None) -> str:
    """The study as a markdown report."""
    p = study["params"]
    L: list[str] = ["# The accelerometer array as a rate sensor: where it pays", ""]
    L.append(f"Manoeuvre: {p['manoeuvre']}; bounds at the end of the run, one sigma, "
             "deg/s; 'rest' is the gyro alone at rest over the same samples.  Filter: "
             f"{p['runs']} Monte Carlo runs, array-only aiding, bias prior "
             f"{p['mc_prior_deg_s']:g} deg/s drawn per run (the bound includes it).")
    if figure:
        L += ["", f"![bias accuracy]({figure})"]
    L += _md_bounds(study)
    L += _md_phase3(study)
    L += _md_filter(study)
    L += _md_breakeven(study)
    L += _md_lever_arm_and_flex(study)
    L += ["", f"Wall time {study['wall_s']:.0f} s.", ""]
    return "\n".join(L)


def _md_row(cells: list[str]) -> str:
    return "| " + " | ".join(cells) + " |"


def _md_bounds(study: dict[str, Any]) -> list[str]:
    """The bound against the baseline, one table per rate (bias x)."""
    p = study["params"]
    L = ["", "## Bound against baseline (bias x)", ""]
    T0 = p["durations_s"][0]
    for w in p["rates_rad_s"]:
        head = ["family", "grade"] + [f"{r:.3g} m" for r in p["radii_m"]] + ["rest"]
        L.append(f"Sustained {w:g} rad/s, {T0:g} s:")
        L.append("")
        L.append(_md_row(head))
        L.append("|" + "---|" * len(head))
        for fam in p["families"]:
            for g in p["grades"]:
                rows = sorted(_crb_rows(study, family=fam, grade=g, rate_rad_s=w,
                                        duration_s=T0), key=lambda r: r["radius_m"])
                if rows:
                    L.append(_md_row([fam, g] + [_f(r["crb_deg_s"][0]) for r in rows]
                                     + [_f(rows[0]["rest_deg_s"])]))
        L.append("")
    return L


def _md_phase3(study: dict[str, Any]) -> list[str]:
    """The bound on Phase III, every axis."""
    p = study["params"]
    L = ["## Phase III (10 s), bound on bias x / y / z", ""]
    head = ["family", "grade"] + [f"{r:.3g} m" for r in p["radii_m"]]
    L.append(_md_row(head))
    L.append("|" + "---|" * len(head))
    for fam in p["families"]:
        for g in p["grades"]:
            rows = sorted([r for r in study["phase3"] if r["family"] == fam
                           and r["grade"] == g], key=lambda r: r["radius_m"])
            L.append(_md_row([fam, g] + [" / ".join(_f(x, ".2g") for x in r["crb_deg_s"])
                                         for r in rows]))
    return L


def _md_filter(study: dict[str, Any]) -> list[str]:
    """The filter beside the bound."""
    L = ["", "## The filter beside the bound (arc family, bias x / y / z at the end)", ""]
    L.append("'full cov.': the same observations combined with their full 3 x 3 covariance "
             "(batch least squares, what a full-covariance bias slot would give).")
    L.append("")
    L.append("| manoeuvre | grade | L (m) | CRB | filter RMSE | ratio | full cov. | runs |")
    L.append("|---|---|---|---|---|---|---|---|")
    for r in study["filter"]:
        what = (f"coning {r['rate_rad_s']:g} rad/s" if r["manoeuvre"] == "coning"
                else "Phase III")
        L.append(f"| {what} | {r['grade']} | {r['radius_m']:.3g} | "
                 + " / ".join(_f(x) for x in r["crb_deg_s"]) + " | "
                 + " / ".join(_f(x) for x in r["rmse_deg_s"]) + " | "
                 + " / ".join(_f(x, ".2f") for x in r["ratio"]) + " | "
                 + " / ".join(_f(x) for x in r["full_cov_deg_s"]) + f" | {r['runs']} |")
    return L


def _md_breakeven(study: dict[str, Any]) -> list[str]:
    """The break-even baselines."""
    L = ["", "## Break-even baseline", "",
         "The array cannot beat the gyro at rest over the same time (the bias is seen as "
         "gyro minus the array's rate: the gyro's noise is in it). Baseline L (m) at which "
         "the array's rate noise equals the gyro's (bound = sqrt(2) x rest) and at which the "
         "bound is within 10 % of rest, axes x / y / z:", ""]
    L.append("| family | grade | manoeuvre | sqrt(2) x rest | 1.1 x rest |")
    L.append("|---|---|---|---|---|")
    for r in study["breakeven"]:
        what = (f"{r['rate_rad_s']:g} rad/s, {r['duration_s']:g} s" if r["rate_rad_s"]
                else "Phase III")
        L.append(f"| {r['family']} | {r['grade']} | {what} | "
                 + " / ".join(_f(x) for x in r["sqrt2_m"]) + " | "
                 + " / ".join(_f(x) for x in r["ten_percent_m"]) + " |")
    return L


def _md_lever_arm_and_flex(study: dict[str, Any]) -> list[str]:
    """The lever-arm knowledge (random and systematic) and the wing tips' vibration."""
    L = ["", "## Lever-arm knowledge (filter believes positions off by N(0, s^2) per "
         "component)", ""]
    L.append("| L (m) | s (mm) | CRB (true geometry) | filter RMSE x / y / z |")
    L.append("|---|---|---|---|")
    for r in study["lever_arm"]:
        L.append(f"| {r['radius_m']:g} | {r['lever_arm_mm']:g} | {_f(r['crb_deg_s'][0])} | "
                 + " / ".join(_f(x) for x in r["rmse_deg_s"]) + " |")
    L += ["", "## Systematic lever-arm error (every position scaled by 1 + e)", ""]
    L.append("| L (m) | e (%) | CRB (true geometry) | filter RMSE x / y / z |")
    L.append("|---|---|---|---|")
    for r in study.get("lever_arm_scale", []):
        L.append(f"| {r['radius_m']:g} | {r['scale_pct']:g} | {_f(r['crb_deg_s'][0])} | "
                 + " / ".join(_f(x) for x in r["rmse_deg_s"]) + " |")
    L += ["", "## Structural vibration at the wing tips (airframe, Table 4.32 A, Phase III)",
          ""]
    L.append("| L (m) | tip vibration (g rms, white) | CRB x / y / z |")
    L.append("|---|---|---|")
    for r in study["flex"]:
        L.append(f"| {r['radius_m']:g} | {r['tip_vibration_g']:g} | "
                 + " / ".join(_f(x) for x in r["crb_deg_s"]) + " |")
    return L


def write_study(study: dict[str, Any], out: Path, *, plot: bool = True) -> list[Path]:
    """Write ``array_rates.md``, ``array_rates.json``, ``array_rates_crb.csv`` and (``plot``)
    ``array_rates.png`` into ``out``; returns the paths."""
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    fig = None
    if plot:
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            plot = False
    if plot:
        fig = plot_bias_study(study, out / "array_rates.png")
        paths.append(fig)
    md = out / "array_rates.md"
    md.write_text(render_markdown(study, fig.name if fig else None))
    js = out / "array_rates.json"
    js.write_text(json.dumps(json_ready(study, drop_private=True), indent=1))
    csv = out / "array_rates_crb.csv"
    lines = ["family,grade,rate_rad_s,duration_s,radius_m,sensors,crb_x_deg_s,crb_y_deg_s,"
             "crb_z_deg_s,rest_deg_s"]
    for r in study["crb"]:
        lines.append(",".join(str(v) for v in (r["family"], r["grade"], r["rate_rad_s"],
                                               r["duration_s"], r["radius_m"], r["sensors"],
                                               *r["crb_deg_s"], r["rest_deg_s"])))
    csv.write_text("\n".join(lines) + "\n")
    return [md, js, csv, *paths]


def quick_study(runs: int = 10, seed: int = 0, progress=None) -> dict[str, Any]:
    """A smaller grid (about a minute): radii 3 in, 1 m, 4 m for the filter."""
    return bias_study(BiasStudySettings(runs=runs, seed=seed, mc_radii=(3 * INCH, 1.0, 4.0),
                                        lever_arm_mm=(0.0, 3.0, 30.0), lever_arm_radii=(1.0,),
                                        lever_arm_scale_pct=(1.0,), durations=(10.0, 60.0)),
                      progress=progress)


def cmd_array_rates(args: Any) -> int:
    """``dualarc design --array-rates``: run the study (:func:`quick_study`, or
    :func:`bias_study` with ``--array-rates-full``) and write it into ``--out``."""
    import sys

    from ..outputs import OutputError, Staging, check_out

    t0 = _time.perf_counter()
    try:
        check_out(args.out, force=getattr(args, "force", False))
    except OutputError as exc:
        print(f"dualarc design: error: {exc}", file=sys.stderr)
        return 2
    quiet = bool(getattr(args, "quiet", False))

    def progress(msg: str) -> None:
        if not quiet:
            print(f"  {msg}", file=sys.stderr, flush=True)

    runs = int(getattr(args, "array_rates_runs", None) or 20)
    if runs < 2:
        print(f"dualarc design: error: --array-rates-runs must be at least 2; got {runs}",
              file=sys.stderr)
        return 2
    full = bool(getattr(args, "array_rates_full", False))
    study = (bias_study(BiasStudySettings(runs=runs, seed=args.seed), progress=progress)
             if full
             else quick_study(runs=runs, seed=args.seed, progress=progress))
    with Staging(Path(args.out), command="design") as stage:
        paths = write_study(study, stage.folder, plot=not args.no_plot)
        for p in paths:
            stage.sources[p.name] = ""
        stage.commit()
    written = [Path(args.out) / p.name for p in paths]
    if getattr(args, "json", False):
        print(json.dumps({"command": "design --array-rates",
                          "files": [str(p) for p in written],
                          "wall_s": _time.perf_counter() - t0,
                          **json_ready(study, drop_private=True)}, indent=1))
        return 0
    print(f"dualarc design --array-rates: {len(study['crb'])} bound cells, "
          f"{len(study['filter'])} filter cells ({runs} runs)")
    for r in study["filter"]:
        if r["manoeuvre"] == "phase3":
            print(f"  Phase III, {r['grade']}, L = {r['radius_m']:.3g} m: bias x / y / z CRB "
                  + " / ".join(f"{x:.3g}" for x in r["crb_deg_s"]) + ", filter "
                  + " / ".join(f"{x:.3g}" for x in r["rmse_deg_s"]) + " deg/s")
    for p in written:
        print(f"  wrote {p}")
    print(f"  wall time {_time.perf_counter() - t0:.1f} s")
    return 0
