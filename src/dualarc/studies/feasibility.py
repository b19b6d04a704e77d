"""The thesis's feasibility study (Chapter 4), regenerated, and the honest estimators beside it.

For each case (phase I-III, with and without turbulence, a sensor set, a gyro bias) the study
flies ``runs`` Monte Carlo runs, simulates the sensors and runs every estimator on the same
logs:

=========================  =====================================================  ===========
key                        estimator                                               thesis
=========================  =====================================================  ===========
``array_rate_based``       array attitude, rate-gyro imposed loading, truth-fed   Tables 4.1-2
``array_signal_differencing``  array attitude, signal differencing, truth-fed     Tables 4.3-6
``array_sd_closed_loop``   the same fed its own previous output                    (new)
``ekf``                    thesis pipeline: truth-fed SD array into the Table 2.5  Tables 4.8-
                           EKF with the Table 4.7 parameters                       4.25, 4.28-36
``ekf_closed_loop``        the same pipeline, array reference = the filter         (new)
``complementary_filter``   Eq 4.41 with dynamic triggering on the truth-fed array  Tables 4.37-42
``dead_reckoning``         Eqs 4.42-4.44, 3.57 with the ``ekf`` attitude           Table 4.43
``mekf_none``              MEKF, gravity with a = 0 (adaptive R, NIS gate)         (new)
``mekf_air_data``          MEKF, gravity with air-data acceleration compensation   (new)
``mekf_gnss``              MEKF/INS with GNSS velocity aiding                      (new)
``mekf_reference``         MEKF given the true acceleration (upper bound)          (new)
``dead_reckoning_gnss``    dead reckoning with the ``mekf_gnss`` attitude          (new)
``filter_auto``            the project's filter (:mod:`dualarc.estimators.filter`)  (new)
                           with its default models: every aiding source the log
                           holds (here GNSS velocity), levelled from the log
``filter_array_rates``     the same plus the array as a rate sensor              (new)
                           (:class:`~dualarc.estimators.array_rates.ArrayRates`:
                           the gyro minus the array's rates observes the bias)
peers                      gyro-only, Madgwick, Mahony, ahrs EKF, Fusion, VQF      (new)
=========================  =====================================================  ===========

Every estimator fed by the truth carries ``truth_fed = True`` and a label starting with
``TRUTH-FED``.  Metrics are computed per run and reported as mean and spread over the runs.

A case can be split into parts (:func:`run_part`: some estimators, some runs) that run in
parallel and join (:func:`merge_parts`) into exactly the rows of the whole case: every part flies
and senses the whole case from the case's seed, and each estimator's per-run metrics do not
depend on the other runs (except the pooled NEES of the MEKF modes, which never split by runs).
:func:`run_cases` runs many cases so, on any executor of :mod:`dualarc.scale.executors`.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass, field, replace
from typing import Any, Protocol

import numpy as np

from ..attitude import quat_multiply, rotvec_to_quat
from ..estimators import filter as one_filter
from ..estimators.complementary import (
    ComplementaryConfig,
    TriggerReadings,
    complementary_filter,
)
from ..estimators.dead_reckoning import DeadReckoningStart, dead_reckon
from ..estimators.metrics import consistency, nees, rmse, thesis_table_row, wrap
from ..estimators.thesis_array import (
    arc_readings_from_log,
    array_attitude,
    pure_rotation_readings,
)
from ..estimators.thesis_mekf import THESIS_SIGMA_G, MekfParameters, ThesisMekf
from ..plant.scenarios import get_scenario, run_scenario
from ..provenance import TRUTH_FED
from ..sensors.array import thesis_array
from ..sensors.errors import PRESETS, get_preset
from ..sensors.simulate import measure
from ..units import DEG, FT, G0, HOUR, INCH, to_deg, to_ft
from ..validation import choice, positive
from .hypotheses import DEFAULT as DEFAULT_HYPOTHESES
from .hypotheses import ThesisHypotheses, delayed, describe

__all__ = ["CONFIRMATION_STREAM", "CaseConfig", "CaseResult", "StudyConfig",
           "flight_hypotheses", "run_case", "run_cases", "stream_key"]

PHASES = {"phase1": "I", "phase2": "II", "phase3": "III"}
PLANTS = ("builtin", "jsbsim")
#: The estimators fed the truth (their rows' ``truth_fed``).
TRUTH_FED_ESTIMATORS = {"array_rate_based", "array_signal_differencing", "ekf",
                        "complementary_filter", "dead_reckoning", "mekf_reference"}
THESIS_ESTIMATORS = ("array_rate_based", "array_signal_differencing", "array_sd_closed_loop",
                     "ekf", "ekf_closed_loop", "complementary_filter", "dead_reckoning")
HONEST_ESTIMATORS = ("mekf_none", "mekf_air_data", "mekf_gnss", "mekf_reference",
                     "dead_reckoning_gnss", "filter_auto")
#: Estimators whose metrics pool every run of a case (the Monte Carlo NEES of the MEKF modes).
POOLED = frozenset({"mekf_none", "mekf_air_data", "mekf_gnss", "mekf_reference"})
#: Row order of a case (then the peers).
ESTIMATOR_ORDER = ("array_rate_based", "array_signal_differencing", "array_sd_closed_loop", "ekf",
                   "ekf_closed_loop", "complementary_filter", "dead_reckoning", "mekf_none",
                   "mekf_air_data", "mekf_gnss", "mekf_reference", "dead_reckoning_gnss",
                   "filter_auto", "filter_array_rates")


#: The seed stream of the as-published confirmation (``dualarc study --as-published``): runs
#: that the as-published search (the study's own stream) never drew.
CONFIRMATION_STREAM = "confirmation"
#: The spawn key, under a named stream, of the initial-attitude draw (the plant and sensor
#: streams take 0 and 1).
_INIT_SPAWN = 2


def stream_key(name: str) -> int:
    """The 32-bit spawn key of a named seed stream: the first four bytes of the SHA-256 of
    its name, with the top bit set (2**31 or more: beyond any spawn index of a study)."""
    import hashlib

    check_stream(name)
    word = int.from_bytes(hashlib.sha256(name.encode()).digest()[:4], "big")
    return word | 0x8000_0000


def check_stream(name: Any) -> None:
    """A seed stream is a string of letters, digits, '-' and '_' ("" the study's own)."""
    if not isinstance(name, str) or not all(c.isalnum() or c in "-_" for c in name):
        raise ValueError("argument 'seed_stream' must be a name of letters, digits, '-' and "
                         f"'_' (\"\": the study's own stream); got {name!r}")


@dataclass(frozen=True)
class CaseConfig:
    """One study case.  Angles and rates in SI inside (deg only in ``describe``)."""

    scenario: str = "phase1"
    turbulence: bool = False
    runs: int = 10
    seed: int = 0
    sensors: str = "thesis"
    gyro_bias: float = 0.2 * DEG  # rad/s, every axis
    bias_slope: float = 0.05 * DEG / HOUR  # rad/s per s
    duration: float = 10.0
    study: str = "nominal"
    estimators: tuple[str, ...] = THESIS_ESTIMATORS + HONEST_ESTIMATORS
    peers: tuple[str, ...] = ()
    cf_tau: float = 1.0
    keep_data: bool = False
    plant: str = "builtin"
    turbulence_level: str = "severe"
    n_per_arc: int = 13
    radius: float = 3.0 * INCH
    #: how the thesis may have run (:mod:`dualarc.studies.hypotheses`); default: corrected
    hypotheses: ThesisHypotheses = DEFAULT_HYPOTHESES
    #: the named seed stream the case draws from ("": the study's own, see :meth:`seed_root`)
    seed_stream: str = ""

    def __post_init__(self) -> None:
        check_stream(self.seed_stream)
        if isinstance(self.hypotheses, dict):  # from asdict (a sweep cell, a config.json)
            object.__setattr__(self, "hypotheses", ThesisHypotheses.from_dict(self.hypotheses))
        if not isinstance(self.hypotheses, ThesisHypotheses):
            raise ValueError("argument 'hypotheses' must be a ThesisHypotheses; got "
                             f"{type(self.hypotheses).__name__}")
        choice("scenario", self.scenario, tuple(PHASES))
        choice("plant", self.plant, PLANTS)
        choice("turbulence_level", self.turbulence_level, ("light", "moderate", "severe"))
        if not isinstance(self.n_per_arc, int) or self.n_per_arc < 3 or self.n_per_arc % 2 == 0:
            raise ValueError(
                f"argument 'n_per_arc' must be an odd integer >= 3; got {self.n_per_arc!r}"
            )
        positive("radius", self.radius, unit="m")
        if not isinstance(self.runs, int) or self.runs < 1:
            raise ValueError(f"argument 'runs' must be a positive integer; got {self.runs!r}")
        positive("duration", self.duration, unit="s")
        positive("gyro_bias", self.gyro_bias, allow_zero=True, unit="rad/s")
        positive("bias_slope", self.bias_slope, allow_zero=True, unit="rad/s^2")
        choice("sensors", self.sensors, tuple(PRESETS))

    @property
    def phase(self) -> str:
        return PHASES[self.scenario]

    def seed_sequence(self) -> list[int]:
        """Entropy of this case's generator: the study seed plus the case identity, so that
        every case has its own reproducible stream."""
        return [int(self.seed), list(PHASES).index(self.scenario), int(self.turbulence),
                round(self.gyro_bias / DEG * 1000),
                round(self.bias_slope / (DEG / HOUR) * 1000),
                sum(map(ord, self.sensors)), round(self.duration * 100),
                sum(map(ord, self.plant + self.turbulence_level)), self.n_per_arc,
                round(self.radius / INCH * 1000)]

    def seed_root(self) -> np.random.SeedSequence:
        """The root of every draw of the case (its plant and sensor streams are spawned from
        it).  The study's own stream (``seed_stream`` empty) is
        ``SeedSequence(seed_sequence())``; a named stream is
        ``SeedSequence(seed_sequence(), spawn_key=(stream_key(name),))``, a key of 2**31 or
        more that no spawn of the study's own stream reaches (its spawn keys count runs and
        error sources), so a named stream shares no draw with the study's."""
        if not self.seed_stream:
            return np.random.SeedSequence(self.seed_sequence())
        return np.random.SeedSequence(self.seed_sequence(),
                                      spawn_key=(stream_key(self.seed_stream),))

    def init_seed(self) -> np.random.SeedSequence:
        """The seed of the honest filters' initial attitude draw (:func:`run_part`)."""
        if not self.seed_stream:
            return np.random.SeedSequence([*self.seed_sequence(), 1])
        return np.random.SeedSequence(self.seed_sequence(),
                                      spawn_key=(stream_key(self.seed_stream), _INIT_SPAWN))


@dataclass
class CaseResult:
    """Metric rows of one case (tidy: one row per estimator, quantity and statistic) and,
    when ``keep_data``, the data behind the figures (first run only)."""

    config: CaseConfig
    rows: list[dict[str, Any]]
    labels: dict[str, str]
    wall_s: float
    data: dict[str, Any] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)


def _spec(cfg: CaseConfig):
    spec = get_preset(cfg.sensors)
    gyro = replace(spec.gyro, bias=(cfg.gyro_bias,) * 3, bias_slope=(cfg.bias_slope,) * 3)
    h = cfg.hypotheses
    accel = spec.accelerometer
    if h.accel_noise_as_psd or h.gyro_noise_as_psd:
        # a noise variance entered as the power of a Simulink Band-Limited White Noise block:
        # its samples have variance power / dt
        boost = 1.0 / np.sqrt(h.dt)
        if h.accel_noise_as_psd:
            accel = replace(accel, noise_std=accel.noise_std * boost)
        if h.gyro_noise_as_psd:
            gyro = replace(gyro, noise_std=gyro.noise_std * boost)
        return replace(spec, gyro=gyro, accelerometer=accel)
    return replace(spec, gyro=gyro)


def _stats(per_run: np.ndarray) -> dict[str, float]:
    v = np.asarray(per_run, dtype=float)
    return {"mean": float(np.nanmean(v)), "std": float(np.nanstd(v)),
            "min": float(np.nanmin(v)), "max": float(np.nanmax(v))}


def _rows_from_runs(cfg: CaseConfig, estimator: str, per_run: list[dict[str, float]],
                    units: dict[str, str], label: str) -> list[dict[str, Any]]:
    rows = []
    for key in per_run[0]:
        quantity, statistic = key.rsplit(":", 1)
        st = _stats([r[key] for r in per_run])
        rows.append({
            "study": cfg.study, "scenario": cfg.scenario, "phase": cfg.phase,
            "turbulence": cfg.turbulence, "sensors": cfg.sensors,
            "gyro_bias_deg_s": round(cfg.gyro_bias / DEG, 6),
            "bias_slope_deg_s_hr": round(cfg.bias_slope / (DEG / HOUR), 6),
            "estimator": estimator, "truth_fed": estimator in TRUTH_FED_ESTIMATORS
            or label.startswith("TRUTH") or TRUTH_FED in label,
            "quantity": quantity, "statistic": statistic, "unit": units.get(quantity, ""),
            "value": st["mean"], "spread_std": st["std"], "run_min": st["min"],
            "run_max": st["max"], "runs": len(per_run), "label": label,
        })
    return rows


def _attitude_metrics(est_euler, true_euler, est_bias=None, true_bias=None):
    per_run = []
    for b in range(true_euler.shape[0]):
        row = thesis_table_row(est_euler[b : b + 1], true_euler[b : b + 1],
                               None if est_bias is None else est_bias[b : b + 1],
                               None if true_bias is None else true_bias[b : b + 1])
        e = wrap(est_euler[b] - true_euler[b])
        out = {
            "pitch_error:max_abs": row["theta_max_deg"],
            "pitch_error:mean_abs": row["theta_mean_deg"],
            "pitch_error:rmse": float(to_deg(rmse(e[:, 1]))),
            "roll_error:max_abs": row["phi_max_deg"],
            "roll_error:mean_abs": row["phi_mean_deg"],
            "roll_error:rmse": float(to_deg(rmse(e[:, 0]))),
        }
        if est_bias is not None:
            out.update({
                "pitch_rate_bias_error:max_abs": row["q_bias_max_deg_s"],
                "pitch_rate_bias_error:mean_abs": row["q_bias_mean_deg_s"],
                "roll_rate_bias_error:max_abs": row["p_bias_max_deg_s"],
                "roll_rate_bias_error:mean_abs": row["p_bias_mean_deg_s"],
            })
        per_run.append(out)
    return per_run


UNITS = {"pitch_error": "deg", "roll_error": "deg", "pitch_rate_bias_error": "deg/s",
         "roll_rate_bias_error": "deg/s", "position_x_error": "ft", "position_y_error": "ft",
         "position_z_error": "ft", "nees_inside_95": "fraction", "nees_mean": "",
         "within_3sigma": "fraction", "triggers": "count"}


def fly(cfg: CaseConfig, rng: np.random.Generator):
    """The truth trajectories of a case: the built-in plant, or JSBSim (``plant="jsbsim"``)."""
    if cfg.plant == "jsbsim":
        from ..plant.jsbsim_plant import fly_jsbsim

        return fly_jsbsim(cfg.scenario, turbulence=cfg.turbulence_level if cfg.turbulence
                          else None, rng=rng, batch=cfg.runs, duration=cfg.duration)
    sc = get_scenario(cfg.scenario)
    if cfg.duration != sc.duration:
        sc = sc.with_options(duration=cfg.duration)
    h = cfg.hypotheses
    if h.density != sc.condition.density:
        sc = sc.with_options(condition=replace(sc.condition, density=h.density))
    if h.sample_rate_hz != DEFAULT_HYPOTHESES.sample_rate_hz:
        sc = sc.with_options(dt=h.dt)
    return run_scenario(sc, turbulence=cfg.turbulence_level if cfg.turbulence else None,
                        rng=rng, batch=cfg.runs)


@dataclass
class CasePart:
    """Per-run metrics of some of a case's estimators on some of its runs (one task of a
    parallel study; :func:`merge_parts` joins the parts of a case into a :class:`CaseResult`).

    ``per_run[name]`` holds one metric dict per run of ``runs`` (``start``, ``stop``)."""

    config: CaseConfig
    runs: tuple[int, int]
    per_run: dict[str, list[dict[str, float]]]
    labels: dict[str, str]
    wall_s: float
    data: dict[str, Any] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)


def _slice_runs(obj, start: int, stop: int):
    """Runs ``start:stop`` of a Trajectory or SensorLog (same class, fewer runs)."""
    from ..sensors.log import SensorLog
    from ..trajectory import Trajectory

    sl = slice(start, stop)
    if isinstance(obj, Trajectory):
        from ..trajectory import BATCH_FIELDS

        return Trajectory(time=obj.time, metadata=dict(obj.metadata),
                          **{n: getattr(obj, n)[sl] for n in BATCH_FIELDS})
    if isinstance(obj, SensorLog):
        def cut(x):
            return None if x is None else x[sl]

        return SensorLog(time=obj.time, gyro=obj.gyro[sl], accel=obj.accel[sl],
                         array=cut(obj.array), geometry=obj.geometry,
                         airspeed=cut(obj.airspeed), alpha=cut(obj.alpha), beta=cut(obj.beta),
                         gnss_velocity=cut(obj.gnss_velocity),
                         reference_quaternion=cut(obj.reference_quaternion),
                         saturated=cut(obj.saturated),
                         truth={k: v[sl] for k, v in obj.truth.items()},
                         metadata=dict(obj.metadata))
    raise TypeError(f"cannot slice runs of {type(obj).__name__}")


#: The last cases flown and sensed in this process (a worker runs several parts of a case).
_SENSED: dict[CaseConfig, tuple] = {}
_SENSED_MAX = 2


def flight_hypotheses(h: ThesisHypotheses) -> ThesisHypotheses:
    """The part of ``h`` the flight and the sensor draws depend on (the other fields change
    the estimators only): cases whose hypotheses agree here share one flown and sensed log."""
    return ThesisHypotheses(density=h.density, sample_rate_hz=h.sample_rate_hz,
                            accel_noise_as_psd=h.accel_noise_as_psd,
                            gyro_noise_as_psd=h.gyro_noise_as_psd)


def _fly_and_sense(cfg: CaseConfig):
    """Truth and sensor log of a case (every run), from its seed; the last few are kept, so
    the parts of one case that land on one process fly it once.  The cached objects are
    never modified (estimators read them; :func:`_slice_runs` makes new ones)."""
    key = replace(cfg, estimators=(), peers=(), keep_data=False,
                  hypotheses=flight_hypotheses(cfg.hypotheses))
    hit = _SENSED.pop(key, None)
    if hit is None:
        rng = np.random.default_rng(cfg.seed_root())
        r_plant, r_sensor = rng.spawn(2)
        traj = fly(cfg, r_plant)
        log = measure(traj, _spec(cfg), r_sensor, array=thesis_array(cfg.n_per_arc,
                                                                     cfg.radius))
        for obj in (traj, log):  # shared by the parts of the case: read-only
            for value in vars(obj).values():
                if isinstance(value, np.ndarray):
                    value.flags.writeable = False
            for value in getattr(obj, "truth", {}).values():
                if isinstance(value, np.ndarray):
                    value.flags.writeable = False
        hit = (traj, log)
    _SENSED[key] = hit
    while len(_SENSED) > _SENSED_MAX:
        _SENSED.pop(next(iter(_SENSED)))
    return hit


def run_case(cfg: CaseConfig, *, progress: Callable[[str], None] | None = None) -> CaseResult:
    """Fly, sense and estimate one case; return its metric rows."""
    return merge_parts(cfg, [run_part(cfg, progress=progress)])


def run_part(cfg: CaseConfig, runs: tuple[int, int] | None = None, *,
             progress: Callable[[str], None] | None = None) -> CasePart:
    """Fly and sense the whole case (every run: the draws do not depend on which estimators
    run), then run ``cfg.estimators`` and ``cfg.peers`` on the runs ``runs = (start, stop)``
    (default: all).  Estimators whose metrics pool the runs (the MEKF modes' Monte Carlo
    NEES) must see every run of the case."""
    t0 = time.perf_counter()
    c = _part_inputs(cfg, runs, progress)
    rows = _PartRows()
    want = _runnable(cfg, rows.notes)
    c.say("array algorithms")
    arr_rate, arr_sd = _array_rows(c, want, rows)
    ekf = None
    if want & {"ekf", "dead_reckoning"}:
        c.say("thesis EKF")
        ekf = _thesis_ekf(c.log, c.ref_e, c.params_thesis, cfg.hypotheses)
        if "ekf" in want:
            rows.add("ekf", _attitude_metrics(ekf.euler, c.true_e, ekf.bias, c.true_b),
                     ekf.label)
    if "complementary_filter" in want:
        _cf_rows(c, arr_sd, rows)
    if "dead_reckoning" in want and ekf is not None:
        dr = _dr_rows(c, "dead_reckoning", ekf, f"dead reckoning with the {ekf.label}", rows)
        if cfg.keep_data:
            rows.data["dead_reckoning"] = dr
    honest_out = _table_rows(c, want, rows)
    if "dead_reckoning_gnss" in want and "mekf_gnss" in honest_out:
        _dr_rows(c, "dead_reckoning_gnss", honest_out["mekf_gnss"],
                 f"dead reckoning with the {honest_out['mekf_gnss'].label}", rows)
    if cfg.keep_data and "filter_auto" in honest_out:
        rows.data["filter_auto"] = _first(honest_out["filter_auto"])
    _peer_rows(c, rows)
    if cfg.keep_data:
        _keep_figure_data(c, rows.data, arr_rate, arr_sd, ekf,
                          {k: v for k, v in honest_out.items() if k in POOLED})
    return CasePart(cfg, c.runs, rows.per_runs, rows.labels, time.perf_counter() - t0,
                    rows.data, rows.notes)


@dataclass
class _PartRows:
    """What :func:`run_part` collects: per estimator its per-run metrics and label (in the
    order they are added), the notes, and (``keep_data``) the data behind the figures."""

    per_runs: dict[str, list[dict[str, float]]] = field(default_factory=dict)
    labels: dict[str, str] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    data: dict[str, Any] = field(default_factory=dict)

    def add(self, name: str, per_run: list[dict[str, float]], label: str) -> None:
        self.labels[name] = label
        self.per_runs[name] = per_run


@dataclass(frozen=True)
class _PartInputs:
    """The flown and sensed runs of a part and what every estimator group of
    :func:`run_part` reads from them."""

    cfg: CaseConfig
    runs: tuple[int, int]
    traj: Any
    log: Any
    q_init: np.ndarray
    params_spec: MekfParameters
    params_thesis: MekfParameters
    #: the TRUTH-FED reference attitude of the array algorithms, possibly late (a unit delay)
    ref_e: np.ndarray
    readings: Any
    progress: Callable[[str], None] | None

    @property
    def true_e(self) -> np.ndarray:
        return self.traj.euler

    @property
    def true_b(self) -> np.ndarray:
        return self.log.truth["gyro_bias"]

    def say(self, what: str) -> None:
        if self.progress:
            cfg = self.cfg
            self.progress(f"{cfg.study} {cfg.scenario} turbulence={cfg.turbulence}: {what}")


def _part_inputs(cfg: CaseConfig, runs: tuple[int, int] | None,
                 progress: Callable[[str], None] | None) -> _PartInputs:
    """Fly and sense the case, draw the honest filters' initial attitudes, and keep the runs
    ``runs`` (checked) of it."""
    traj, log = _fly_and_sense(cfg)
    spec = _spec(cfg)
    # initial attitude of the honest filters: an external alignment good to sqrt(P0) per axis
    # (the truth perturbed by a draw from P0, seeded); the bias starts at zero
    dt = float(np.median(np.diff(log.time)))
    params_spec = MekfParameters.from_spec(spec, dt)
    r_init = np.random.default_rng(cfg.init_seed())
    d_alpha = r_init.standard_normal((traj.n_runs, 3)) * np.sqrt(params_spec.p0_attitude)
    q_init = quat_multiply(traj.quaternion[:, 0], rotvec_to_quat(-d_alpha))
    start, stop = (0, traj.n_runs) if runs is None else (int(runs[0]), int(runs[1]))
    if not 0 <= start < stop <= traj.n_runs:
        raise ValueError(f"runs {runs} out of range for a case of {traj.n_runs} run(s)")
    if (start, stop) != (0, traj.n_runs):
        if set(cfg.estimators) & POOLED:
            raise ValueError(f"{sorted(set(cfg.estimators) & POOLED)} pool every run of a case "
                             "and cannot run on a subset of its runs")
        traj, log, q_init = _slice_runs(traj, start, stop), _slice_runs(log, start, stop), \
            q_init[start:stop]
    params_thesis = MekfParameters.table_4_7(turbulent=cfg.turbulence)
    hyp = cfg.hypotheses
    if hyp.ekf_noise == "matched":
        params_thesis = replace(params_thesis, sigma_v=params_spec.sigma_v,
                                name=params_thesis.name + "-sigma-v-matched")
    return _PartInputs(cfg, (start, stop), traj, log, q_init, params_spec, params_thesis,
                       delayed(traj.euler, hyp.reference_delay), arc_readings_from_log(log),
                       progress)


#: The estimators built on the array's signal differencing (5 sensors per arc at least).
_SD_BASED = frozenset({"array_signal_differencing", "array_sd_closed_loop", "ekf",
                       "ekf_closed_loop", "complementary_filter", "dead_reckoning"})


def _runnable(cfg: CaseConfig, notes: list[str]) -> set[str]:
    """The estimators of ``cfg`` that can run on its array (a note in ``notes`` for the
    others)."""
    want = set(cfg.estimators)
    if cfg.n_per_arc < 5 and want & _SD_BASED:
        notes.append(f"{sorted(want & _SD_BASED)} skipped: signal differencing needs at least 5 "
                     f"sensors per arc, this case has {cfg.n_per_arc}")
        want -= _SD_BASED
    return want


def _array_rows(c: _PartInputs, want: set[str], rows: _PartRows) -> tuple[Any, Any]:
    """The array algorithms' rows (roll and pitch; heading from the truth); returns the
    rate-based and the signal-differencing attitudes (``None`` where not run)."""
    true_e, readings, ref_e = c.true_e, c.readings, c.ref_e

    def add(name: str, att: Any) -> None:
        est_e = np.stack([att.roll, att.pitch, true_e[..., 2]], axis=-1)
        rows.add(name, _attitude_metrics(est_e, true_e), att.label)

    arr_rate = arr_sd = None
    if want & {"array_rate_based"} and c.cfg.hypotheses.rate_gyro_printed:
        from ..estimators.thesis_printed import printed_rate_gyro_attitude

        arr_rate = printed_rate_gyro_attitude(readings, ref_e[..., 1], ref_e[..., 0],
                                              c.log.gyro)
        add("array_rate_based", arr_rate)
    elif want & {"array_rate_based"}:
        arr_rate = array_attitude(readings, method="rate-gyro", reference="truth",
                                  true_euler=ref_e, rates=c.log.gyro)
        add("array_rate_based", arr_rate)
    if want & {"array_signal_differencing", "complementary_filter"}:
        arr_sd = array_attitude(readings, method="signal-differencing", reference="truth",
                                true_euler=ref_e)
        if "array_signal_differencing" in want:
            add("array_signal_differencing", arr_sd)
    if "array_sd_closed_loop" in want:
        add("array_sd_closed_loop", array_attitude(readings, method="signal-differencing",
                                                   reference="estimate"))
    return arr_rate, arr_sd


def _cf_rows(c: _PartInputs, arr_sd: Any, rows: _PartRows) -> None:
    """The complementary filter on the signal-differencing array, with its trigger counts."""
    hyp, true_e = c.cfg.hypotheses, c.true_e
    pr_lon, pr_lat = pure_rotation_readings(c.readings, arr_sd.loads)
    triggers = TriggerReadings(pr_lon, pr_lat, c.readings.theta_i, c.readings.phi_i)
    config = ComplementaryConfig(tau=c.cfg.cf_tau if hyp.cf_tau is None else hyp.cf_tau,
                                 **_cf_triggers(hyp))
    cf = complementary_filter(c.log.time, c.log.gyro, arr_sd.pitch, arr_sd.roll, triggers,
                              config, label=f"complementary filter on the {arr_sd.label}")
    est_e = np.stack([cf.roll, cf.pitch, true_e[..., 2]], axis=-1)
    per_run = _attitude_metrics(est_e, true_e)
    for b, r in enumerate(per_run):
        r["triggers:longitudinal"] = float(np.sum(cf.trigger_lon[b] >= 0))
        r["triggers:transverse"] = float(np.sum(cf.trigger_lat[b] >= 0))
    rows.add("complementary_filter", per_run, cf.label)
    if c.cfg.keep_data:
        rows.data["complementary_filter"] = cf


def _dr_label(h: ThesisHypotheses, label: str) -> str:
    """The label of a dead-reckoning row under the hypotheses ``h``."""
    if h.is_default:
        return label + (" (bias-corrected gyro; initial position, velocity and heading from "
                        "the truth)")
    fed = "truth" in (h.dr_attitude, h.dr_bias, h.dr_inputs)
    return (f"{TRUTH_FED} " if fed and not label.startswith("TRUTH") else "") \
        + label + f" (hypotheses: {describe(h)})"


def _dr_rows(c: _PartInputs, name: str, est: Any, label: str, rows: _PartRows) -> Any:
    """Dead reckoning with the attitude and bias of ``est`` (or as the hypotheses say: only
    the row ``dead_reckoning`` takes them), its position errors as the row ``name``."""
    traj, log, true_e = c.traj, c.log, c.true_e
    h = c.cfg.hypotheses if name == "dead_reckoning" else DEFAULT_HYPOTHESES
    label = _dr_label(h, label)
    e = true_e if h.dr_attitude == "truth" else est.euler
    # body rates corrected with the filter's own bias estimate (or as the hypothesis says)
    bias = {"ekf": est.bias, "none": 0.0, "truth": c.true_b}[h.dr_bias]
    v0 = traj.velocity_body[:, 0] if h.dr_velocity0 == "truth" else np.stack(
        [traj.airspeed[:, 0], np.zeros(traj.n_runs), np.zeros(traj.n_runs)], axis=-1)
    f_in, w_in = (log.accel, log.gyro - bias) if h.dr_inputs == "sensors" else (
        traj.specific_force, traj.omega)
    start = DeadReckoningStart(v0, traj.position_ned[:, 0], yaw=true_e[:, 0, 2])
    dr = dead_reckon(log.time, f_in, w_in, e[..., :2], start, label=label,
                     integrator=h.dr_integrator)
    err = np.abs(to_ft(dr.position_ned - _reference_position(traj, h)))
    per_run = []
    for b in range(traj.n_runs):
        r = {}
        for i, ax in enumerate("xyz"):
            r[f"position_{ax}_error:max_abs"] = float(err[b, :, i].max())
            r[f"position_{ax}_error:mean_abs"] = float(err[b, :, i].mean())
        per_run.append(r)
    rows.add(name, per_run, label)
    return dr


def _table_rows(c: _PartInputs, want: set[str], rows: _PartRows) -> dict[str, Any]:
    """The estimators that take a log and return an AttitudeEstimate: one loop over the
    table (:func:`estimator_table`).  Returns their estimates (``mekf_gnss`` also when only
    ``dead_reckoning_gnss`` wants it)."""
    params_spec = c.params_spec
    honest_out = {}
    for name, estimator in estimator_table(params_spec, c.q_init).items():
        if name not in want and not (name == "mekf_gnss" and "dead_reckoning_gnss" in want):
            continue
        c.say(name)
        est = estimator.run(c.log)
        if name in POOLED:
            p0_deg = float(to_deg(np.sqrt(params_spec.p0_attitude)))
            est = replace(est, label=f"{est.label} (started from the true attitude with an "
                                     f"alignment error drawn from P0 = ({p0_deg:g} deg)^2 per "
                                     "axis)")
        honest_out[name] = est
        if name not in want:
            continue
        per_run = _attitude_metrics(est.euler, c.true_e, est.bias, c.true_b)
        if name in POOLED:
            _nees_metrics(per_run, est, c.traj.quaternion, c.true_b)
        rows.add(name, per_run, est.label)
    return honest_out


def _peer_rows(c: _PartInputs, rows: _PartRows) -> None:
    """The peers' rows (a note for each peer whose package is not installed)."""
    if c.cfg.peers:
        c.say("peers")
    for peer in c.cfg.peers:
        try:
            from ..estimators.peers import run_peer

            est = run_peer(peer, c.log)
        except ImportError as exc:
            rows.notes.append(f"peer {peer} skipped: {exc}")
            continue
        no_bias = bool(np.all(np.isnan(est.bias)))
        rows.add(f"peer_{peer}", _attitude_metrics(est.euler, c.true_e,
                                                   None if no_bias else est.bias,
                                                   None if no_bias else c.true_b),
                 est.label)


def _keep_figure_data(c: _PartInputs, data: dict[str, Any], arr_rate: Any, arr_sd: Any,
                      ekf: Any, mekf_out: dict[str, Any]) -> None:
    """The data behind the figures (run 0 of the part) into ``data``."""
    log = c.log
    data.update(traj=c.traj.run(0), time=log.time, log_array=log.array[0],
                geometry=log.geometry, gyro=log.gyro[0], true_bias=c.true_b[0],
                arr_rate=None if arr_rate is None else (arr_rate.pitch[0], arr_rate.roll[0]),
                arr_sd=None if arr_sd is None else (arr_sd.pitch[0], arr_sd.roll[0],
                                                   {k: v[0] for k, v in arr_sd.loads.items()}),
                ekf=None if ekf is None else _first(ekf),
                **{k: _first(v) for k, v in mekf_out.items()})


class Estimator(Protocol):
    """What the study's table holds: an estimator that takes a log, whole."""

    def run(self, log: Any) -> Any:  # -> AttitudeEstimate
        ...


@dataclass(frozen=True)
class OneFilter:
    """The one filter (:func:`dualarc.estimators.filter.estimate`) with the models of the
    command line's vocabulary (``filter.models_for(log, mode, acceleration)``; ``mode="auto"``
    with no ``extra``: the filter's defaults), plus ``extra`` models."""

    mode: str = "auto"
    acceleration: str = "none"
    config: Any = None
    initial: Any = None
    extra: tuple[Any, ...] = ()
    covariance: str = "diag"

    def run(self, log: Any) -> Any:
        models = (*one_filter.models_for(log, self.mode, self.acceleration), *self.extra)
        return one_filter.estimate(log, *models, config=self.config, initial=self.initial,
                                   covariance=self.covariance)


def estimator_table(params_spec: MekfParameters, q_init: np.ndarray) -> dict[str, Estimator]:
    """Name -> estimator of every study row that is an estimator run on the log (the others
    are stages of the thesis pipeline, which feed one another).  ``params_spec``: the tuning
    from the sensor spec; ``q_init``: the initial attitudes of the honest filters (the truth
    perturbed by a draw from ``params_spec.p0_attitude``)."""
    from ..estimators.array_rates import ArrayRates

    honest = one_filter.FilterConfig(
        attitude_sigma=(float(np.sqrt(params_spec.p0_attitude)),) * 3)

    def aided(mode: str, acceleration: str = "none") -> OneFilter:
        return OneFilter(mode, acceleration, honest, q_init, covariance="full")

    return {
        "ekf_closed_loop": ThesisMekf(params_spec, reference="filter"),
        "mekf_none": aided("gravity"),
        "mekf_air_data": aided("gravity", "air-data"),
        "mekf_gnss": aided("gnss"),
        "mekf_reference": aided("gravity", "reference"),
        "filter_auto": OneFilter(),
        "filter_array_rates": OneFilter(extra=(ArrayRates(),)),
    }


def _nees_metrics(per_run: list[dict[str, float]], est: Any, q_true: np.ndarray,
                  b_true: np.ndarray) -> None:
    """The Monte Carlo consistency metrics of a pooled row (attitude and bias NEES, 6 dof)."""
    err = np.concatenate([est.attitude_error(q_true), b_true - est.bias], axis=-1)
    if est.covariance is None:
        return
    stat = nees(err, est.covariance[..., :6, :6])
    for b, r in enumerate(per_run):
        r["nees_mean:mean"] = float(np.nanmean(stat[b]))
        r["within_3sigma:attitude"] = float(np.mean(
            np.abs(err[b, :, :2]) <= 3 * est.std[b, :, :2]))
    cons = consistency(stat, dof=6)
    for r in per_run:
        r["nees_inside_95:monte_carlo"] = cons["fraction_inside"]


def _cf_triggers(h: ThesisHypotheses) -> dict[str, Any]:
    """The :class:`~dualarc.estimators.complementary.ComplementaryConfig` fields of the
    complementary filter's triggering under the hypotheses (none
    for the default: the filter's own thresholds)."""
    if h.cf_trigger == "g":
        return {}
    if h.cf_trigger == "off":
        return {"reinitialise": False}
    ft_per_g = G0 / FT  # the printed numbers applied to readings in ft/s^2
    return {"threshold_lon": 0.0003 / ft_per_g, "threshold_lat": 0.0005 / ft_per_g}


def _thesis_ekf(log, ref_e: np.ndarray, params: MekfParameters, hyp: ThesisHypotheses):
    """The thesis pipeline's EKF (TRUTH-FED) under the hypotheses: the reference attitude
    ``ref_e`` (possibly late), the measurement noise scaled, the bias estimate started where
    the hypothesis says.  With the default hypotheses exactly the study's call."""
    if hyp.is_default:
        return ThesisMekf(params).run(log)
    if hyp.reference_delay:
        log = replace(log, truth={**log.truth, "euler": ref_e})
    b0 = hyp.ekf_bias_initial_deg_s
    # one accelerometer's noise in g (Section 4.1: variance 0.000015 g^2), scaled; the
    # per-axis filter takes the same number as its angle's noise in rad (the tilt error of
    # that specific-force error at 1 g)
    sigma_g = THESIS_SIGMA_G * hyp.ekf_r_scale
    if hyp.ekf_model == "euler-axes":
        from ..estimators.thesis_euler_filter import EulerAxesTuning, euler_axes_filter

        att = array_attitude(arc_readings_from_log(log), method="signal-differencing",
                             reference="truth", true_euler=ref_e)
        tuning = EulerAxesTuning(params, sigma_g, initial_bias=np.full(3, b0 * DEG))
        return euler_axes_filter(log.time, log.gyro, att.roll, att.pitch, tuning,
                                 yaw=log.truth["euler"][..., 2],
                                 label=f"{TRUTH_FED} per-axis Euler filter on the {att.label} "
                                       f"(hypotheses: {describe(hyp)})")
    est = ThesisMekf(params, sigma_g=sigma_g,
                     initial_bias=None if b0 == 0 else np.full(3, b0 * DEG)).run(log)
    return replace(est, label=f"{est.label} (hypotheses: {describe(hyp)})")


def _reference_position(traj, h: ThesisHypotheses) -> np.ndarray:
    """The position dead reckoning is compared against: the inertial one, or (hypothesis
    ``dr_truth = "air-relative"``) the integral of the air-relative velocity."""
    if h.dr_truth == "inertial":
        return traj.position_ned
    from ..attitude import euler_to_dcm

    e = traj.euler
    rot = euler_to_dcm(e[..., 0], e[..., 1], e[..., 2])
    v_air = np.einsum("bnij,bnj->bni", rot, traj.velocity_body - traj.gust_velocity)
    dt = np.diff(traj.time)[None, :, None]
    pos = np.empty_like(v_air)
    pos[:, 0] = traj.position_ned[:, 0]
    pos[:, 1:] = pos[:, :1] + np.cumsum(0.5 * (v_air[:, 1:] + v_air[:, :-1]) * dt, axis=1)
    return pos


def _order(cfg: CaseConfig) -> list[str]:
    """Row order of a case: the estimators in :data:`ESTIMATOR_ORDER`, then the peers."""
    return [*ESTIMATOR_ORDER, *(f"peer_{p}" for p in cfg.peers)]


def merge_parts(cfg: CaseConfig, parts: list[CasePart]) -> CaseResult:
    """Join the parts of one case (any split by estimator and by runs) into its
    :class:`CaseResult`: the same rows, in the same order, as running it whole."""
    parts = sorted(parts, key=lambda p: p.runs[0])
    per_run: dict[str, list[dict[str, float]]] = {}
    labels: dict[str, str] = {}
    data: dict[str, Any] = {}
    notes: list[str] = []
    for p in parts:
        for name, runs in p.per_run.items():
            per_run.setdefault(name, []).extend(runs)
        for name, label in p.labels.items():
            labels.setdefault(name, label)
        data.update(p.data)
        notes.extend(n for n in p.notes if n not in notes)
    order = _order(cfg)
    names = sorted(per_run, key=lambda n: order.index(n) if n in order else len(order))
    rows: list[dict[str, Any]] = []
    for name in names:
        if len(per_run[name]) != cfg.runs:
            raise ValueError(f"case {cfg.scenario}: {name} has {len(per_run[name])} of "
                             f"{cfg.runs} runs")
        rows.extend(_rows_from_runs(cfg, name, per_run[name], UNITS, labels[name]))
    return CaseResult(cfg, rows, {n: labels[n] for n in names},
                      sum(p.wall_s for p in parts), data, notes)


def _first(est):
    """Run 0 of an estimate, reduced to what the figures need."""
    out = {"euler": est.euler[0], "bias": est.bias[0], "std": est.std[0],
           "quaternion": est.quaternion[0], "label": est.label}
    if est.covariance is not None:
        out["cov_attitude"] = est.covariance[0, :, :3, :3]
    return out


@dataclass(frozen=True)
class StudyConfig:
    """The whole study: which cases, how many runs, which seed (defaults: the thesis's)."""

    runs: int = 10
    seed: int = 0
    scenarios: tuple[str, ...] = ("phase1", "phase2", "phase3")
    turbulence: tuple[bool, ...] = (False, True)
    sensors: str = "thesis"
    gyro_bias_deg_s: float = 0.2
    bias_slope_deg_s_hr: float = 0.05
    duration: float = 10.0
    peers: tuple[str, ...] = ()
    cf_tau: float = 1.0
    plant: str = "builtin"
    #: how the thesis may have run (:mod:`dualarc.studies.hypotheses`); default: corrected
    hypotheses: ThesisHypotheses = DEFAULT_HYPOTHESES
    #: the cases' seed stream (:meth:`CaseConfig.seed_root`; "": the study's own)
    seed_stream: str = ""

    def __post_init__(self) -> None:
        check_stream(self.seed_stream)
        # a mapping of ThesisHypotheses fields (a config.json's "hypotheses", a TOML table)
        if isinstance(self.hypotheses, dict):
            object.__setattr__(self, "hypotheses",
                               ThesisHypotheses.from_dict(self.hypotheses))

    def cases(self, study: str = "nominal", **over: Any) -> list[CaseConfig]:
        base = {
            "runs": self.runs, "seed": self.seed, "sensors": self.sensors,
            "gyro_bias": self.gyro_bias_deg_s * DEG,
            "bias_slope": self.bias_slope_deg_s_hr * DEG / HOUR, "duration": self.duration,
            "study": study, "peers": self.peers, "cf_tau": self.cf_tau, "plant": self.plant,
            "hypotheses": self.hypotheses, "seed_stream": self.seed_stream,
        }
        base.update(over)
        return [CaseConfig(scenario=s, turbulence=t, keep_data=(study == "nominal"), **base)
                for s in self.scenarios for t in self.turbulence]

    def to_dict(self) -> dict[str, Any]:
        """The fields as a dict; ``seed_stream`` only when it names one (a study on its own
        stream writes the same config.json as before the field existed)."""
        d = asdict(self)
        if not d["seed_stream"]:
            del d["seed_stream"]
        return d


#: Cost of one run of 1001 samples (10 s at 100 Hz), in seconds of one core of the 2-core
#: development machine: for ordering the tasks of a parallel study and estimating its time.
RUN_COST_S = {"base": 0.007, "array": 0.01, "ekf": 0.01, "ekf_closed_loop": 0.27,
              "complementary_filter": 0.005, "dead_reckoning": 0.005, "mekf": 0.016,
              "dead_reckoning_gnss": 0.005, "filter_auto": 0.02, "filter_array_rates": 0.03,
              "peer_ahrs-ekf": 0.17,
              "peer_madgwick": 0.06, "peer_mahony": 0.057, "peer_gyro-only": 0.006,
              "peer_fusion": 0.01, "peer_vqf": 0.008}
#: Fixed cost of a task (flying and sensing a case, process overhead), s.
TASK_COST_S = 0.12
#: Split a splittable estimator's runs into tasks of about this cost (s).
CHUNK_COST_S = 1.4
#: Estimators and peers that run in a task of their own, split by runs when they are slow.
_SPLIT = ("ekf_closed_loop",)
_SPLIT_PEERS = ("ahrs-ekf", "madgwick", "mahony")


def _cost_key(name: str) -> str:
    if name.startswith("mekf_"):
        return "mekf"
    if name.startswith("array_"):
        return "array"
    return name


def _cost(cfg: CaseConfig, estimators, peers, n_runs: int) -> float:
    scale = cfg.duration / 10.0 * n_runs
    c = sum(RUN_COST_S.get(_cost_key(e), 0.01) for e in estimators)
    c += sum(RUN_COST_S.get(f"peer_{p}", 0.02) for p in peers)
    return TASK_COST_S + (c + RUN_COST_S["base"]) * scale


@dataclass(frozen=True)
class Task:
    """One unit of a parallel study: ``config`` (some of a case's estimators) on ``runs``."""

    case: int
    config: CaseConfig
    runs: tuple[int, int] | None
    cost: float
    kind: str  # "estimators" or "peers"


def plan_tasks(cases: list[CaseConfig]) -> list[Task]:
    """Split cases into tasks: per case, one task with the estimators that share data (the
    thesis pipeline, the MEKF modes, the filter) and the fast peers; the slow estimators and
    peers in tasks of their own, split by runs into pieces of about :data:`CHUNK_COST_S`.
    Ordered case by case (the workers then share each case's flight and sensor log, see
    :func:`_fly_and_sense`), each case's tasks by decreasing cost."""
    tasks: list[Task] = []
    for i, cfg in enumerate(cases):
        split = [e for e in cfg.estimators if e in _SPLIT]
        rest = tuple(e for e in cfg.estimators if e not in _SPLIT)
        slow = [p for p in cfg.peers if p in _SPLIT_PEERS]
        fast = tuple(p for p in cfg.peers if p not in _SPLIT_PEERS)
        if rest or fast or not (split or slow):
            tasks.append(Task(i, replace(cfg, estimators=rest, peers=fast), None,
                              _cost(cfg, rest, fast, cfg.runs), "estimators"))
        for est, peers, kind in ([((e,), (), "estimators") for e in split]
                                 + [((), (p,), "peers") for p in slow]):
            total = _cost(cfg, est, peers, cfg.runs) - TASK_COST_S
            n = max(1, min(cfg.runs, round(total / CHUNK_COST_S)))
            edges = np.linspace(0, cfg.runs, n + 1).round().astype(int)
            sub = replace(cfg, estimators=est, peers=peers, keep_data=False)
            for a, b in itertools.pairwise(edges):
                if b > a:
                    tasks.append(Task(i, sub, (int(a), int(b)) if n > 1 else None,
                                      _cost(cfg, est, peers, int(b - a)), kind))
    return sorted(tasks, key=lambda t: (t.case, -t.cost))


def _run_task(task: Task) -> tuple[int, CasePart]:
    """Worker side of a task (module level: picklable by reference)."""
    import signal
    import warnings

    try:  # Ctrl-C is the parent's to handle: a worker finishes or is terminated
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread (a threaded executor)
        pass
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return task.case, run_part(task.config, task.runs)


#: The warm-up of a study's kernels: tiny cases that call every kernel a study calls (every
#: estimator of the study runs on the one filter's loop, :mod:`dualarc.estimators.filter_kernel`,
#: so one warm-up compiles it once), with the same argument types as the study's cases
#: (:func:`dualarc._jit.kernel_input`).
_WARM_ESTIMATORS = ("ekf", "mekf_none", "mekf_air_data", "mekf_gnss", "mekf_reference",
                    "ekf_closed_loop", "filter_auto")
_WARM_PEERS = ("gyro-only",)


def warm_up(estimators: tuple[str, ...] = _WARM_ESTIMATORS) -> None:
    """Run the warm-up cases in this process (compiling or loading every study kernel;
    ``estimators=()``: the plant's and the peers' only)."""
    for turbulence in (True, False):
        run_part(CaseConfig(scenario="phase3", turbulence=turbulence, runs=1, duration=1.0,
                            estimators=estimators, peers=_WARM_PEERS))


def warm_kernels(executor=None, *, progress=None, plant_ready: Callable[[], None] | None = None
                 ) -> float:
    """Compile the study's kernels that have no on-disk cache yet (a fresh install's first
    run), in this process, before the cases start: a progress line per kernel with its
    estimate (:func:`dualarc.kernels.compile_progress`); the executor's workers then load
    them from the cache.  Returns the seconds it took (0 when every kernel was cached).
    ``plant_ready``: called once the plant's kernels are compiled (their cache written), before
    the filter's, which take most of the time: :func:`run_cases` then starts the peers'
    tasks on a worker (:class:`_EarlyTasks`).  ``executor`` is accepted for the callers'
    symmetry; the compile does not use it."""
    from ..kernels import JOBS, cold_kernels, compile_progress

    if not cold_kernels(JOBS["study"]):
        return 0.0
    t0 = time.perf_counter()
    with compile_progress(progress, JOBS["study"]):
        if plant_ready is not None:
            warm_up(estimators=())
            plant_ready()
        warm_up()
    return time.perf_counter() - t0


class _EarlyTasks:
    """Tasks run one at a time on an executor's worker while this process compiles the
    filter's kernels (a fresh install's first study): the peers' (pure Python, the plant's
    kernels only), so that one core works on them instead of waiting for the compile, and
    the other core compiles undisturbed.  The worker processes are started before any
    compile (:meth:`~dualarc.scale.executors.Executor.start`: none is forked while this
    process holds numba's compiler lock or watches its compiles), and the first task is
    sent once the plant's kernels are in numba's cache (:meth:`release`).  :meth:`finish`
    stops sending, waits for the task in flight and returns what ran; the rest run with the
    others.  Each task computes what it would have later (its runs' own draws), so the
    study's rows are the same."""

    def __init__(self, executor: Any, items: list[tuple[int, Task]]) -> None:
        import threading

        self._items = items
        self._ready = threading.Event()
        self._stop = threading.Event()
        self.results: list[tuple[int, tuple[int, CasePart]]] = []
        self._error: BaseException | None = None
        executor.start()
        self._thread = threading.Thread(target=self._run, args=(executor,), daemon=True,
                                        name="dualarc-early-tasks")
        self._thread.start()

    def _run(self, executor: Any) -> None:
        try:
            self._ready.wait()
            for item in self._items:
                if self._stop.is_set():
                    return
                self.results.extend(executor.imap_unordered(_run_indexed, [item]))
        except BaseException as exc:  # re-raised by finish(), in the caller's thread
            self._error = exc

    def release(self) -> None:
        """The plant's kernels are cached: start sending the tasks."""
        self._ready.set()

    def finish(self) -> list[tuple[int, tuple[int, CasePart]]]:
        """Stop sending, wait for the task in flight; the results of the tasks that ran."""
        self._stop.set()
        self._ready.set()
        self._thread.join()
        if self._error is not None:
            raise self._error
        return self.results


def _start_early(executor: Any, tasks: list[Task]) -> _EarlyTasks | None:
    """:class:`_EarlyTasks` of the peers' tasks, where the study compiles (a cold numba cache)
    and the executor has a worker to spare on this machine's cache; else ``None``."""
    from ..kernels import JOBS, cold_kernels

    items = [(k, t) for k, t in enumerate(tasks) if t.kind == "peers"]
    if (not items or getattr(executor, "workers", 1) < 2
            or not getattr(executor, "same_cache", False) or not cold_kernels(JOBS["study"])):
        return None
    return _EarlyTasks(executor, items)


def _progress_phase(progress, name, total, estimate_s, total_weight=None, tick=False, unit=""):
    phase = getattr(progress, "phase", None)
    if phase is None:
        return None
    return phase(name, total, unit=unit, estimate_s=estimate_s, total_weight=total_weight,
                 tick=tick)


def run_cases(cases: list[CaseConfig], *, progress: Callable[[str], None] | None = None,
              executor=None) -> list[CaseResult]:
    """Run several cases; return their results in the order of ``cases``.

    Without ``executor`` they run one after the other in this process, reporting
    ``[i/n] ...`` messages to ``progress``.  With an executor of :mod:`dualarc.scale.executors`
    (e.g. ``LocalExecutor()``: one process per core) the cases are split into tasks
    (:func:`plan_tasks`) that run in parallel and are joined into the same rows; a
    :class:`~dualarc.progress.Progress` then shows the compile step (a fresh install's first
    run), the cases and the peers with the time left.
    """
    if executor is None:
        warm_kernels(None, progress=progress)
        out = []
        for i, c in enumerate(cases):
            def tagged(msg: str, i: int = i) -> None:
                if progress is not None:
                    progress(f"[{i + 1}/{len(cases)}] {msg}")

            out.append(run_case(c, progress=tagged))
        return out

    tasks = plan_tasks(cases)
    early = _start_early(executor, tasks)
    try:
        warm_kernels(executor, progress=progress,
                     plant_ready=None if early is None else early.release)
    finally:
        ran = [] if early is None else early.finish()
    parts: dict[int, list[CasePart]] = {i: [] for i in range(len(cases))}
    for i, part in _run_tasks(executor, tasks, ran, len(cases), progress):
        parts[i].append(part)
    return [merge_parts(c, parts[i]) for i, c in enumerate(cases)]


def _run_tasks(executor, tasks: list[Task], ran: list, n_cases: int,
               progress) -> Iterator[tuple[int, CasePart]]:
    """``(case index, part)`` of every task: those that ``ran`` while the kernels compiled
    (:class:`_EarlyTasks`) first, then the others on ``executor``, with a progress phase over
    the others (its time left from their costs alone; the detail counts all)."""
    workers = max(1, getattr(executor, "workers", 1))
    done = {k for k, _ in ran}
    later = [(k, t) for k, t in enumerate(tasks) if k not in done]
    cost = sum(t.cost for _, t in later)
    n_est = sum(t.kind == "estimators" for t in tasks)
    n_peer = len(tasks) - n_est
    name = "cases and peers" if n_peer else "cases"
    ph = _progress_phase(progress, f"{name} ({n_cases} cases on {workers} processes)",
                         len(later), cost / workers, total_weight=cost, unit="tasks")
    done_est = done_peer = 0
    for k, (i, part) in itertools.chain(ran, executor.imap_unordered(_run_indexed, later)):
        t = tasks[k]
        if t.kind == "estimators":
            done_est += 1
        else:
            done_peer += 1
        if ph is not None and k not in done:
            detail = f"estimators {done_est}/{n_est}" + (
                f", peers {done_peer}/{n_peer}" if n_peer else "")
            ph.advance(weight=t.cost, detail=detail)
        elif ph is None and progress is not None:
            progress(f"[{done_est + done_peer}/{len(tasks)}] {t.config.study} "
                     f"{t.config.scenario} turbulence={t.config.turbulence}")
        yield i, part
    if ph is not None:
        ph.finish()


def _run_indexed(item: tuple[int, Task]) -> tuple[int, tuple[int, CasePart]]:
    k, task = item
    return k, _run_task(task)
