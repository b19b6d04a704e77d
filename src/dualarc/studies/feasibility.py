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
peers                      gyro-only, Madgwick, Mahony, ahrs EKF, Fusion, VQF      (new)
=========================  =====================================================  ===========

Every estimator fed by the truth carries ``truth_fed = True`` and a label starting with
``TRUTH-FED``.  Metrics are computed per run and reported as mean and spread over the runs.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

from ..attitude import quat_multiply, rotvec_to_quat
from ..estimators.complementary import complementary_filter
from ..estimators.dead_reckoning import dead_reckon
from ..estimators.mekf import MekfParameters, estimate
from ..estimators.metrics import consistency, nees, rmse, thesis_table_row, wrap
from ..estimators.thesis_array import (
    arc_readings_from_log,
    array_attitude,
    pure_rotation_readings,
)
from ..plant.scenarios import get_scenario, run_scenario
from ..sensors.array import thesis_array
from ..sensors.errors import PRESETS, get_preset
from ..sensors.log import measure
from ..units import DEG, HOUR, INCH, to_deg, to_ft
from ..validation import choice, positive

__all__ = ["CaseConfig", "CaseResult", "StudyConfig", "run_case", "run_cases"]

PHASES = {"phase1": "I", "phase2": "II", "phase3": "III"}
PLANTS = ("builtin", "jsbsim")
TRUTH_FED = {"array_rate_based", "array_signal_differencing", "ekf", "complementary_filter",
             "dead_reckoning", "mekf_reference"}
THESIS_ESTIMATORS = ("array_rate_based", "array_signal_differencing", "array_sd_closed_loop",
                     "ekf", "ekf_closed_loop", "complementary_filter", "dead_reckoning")
HONEST_ESTIMATORS = ("mekf_none", "mekf_air_data", "mekf_gnss", "mekf_reference",
                     "dead_reckoning_gnss")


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

    def __post_init__(self) -> None:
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
            "estimator": estimator, "truth_fed": estimator in TRUTH_FED or label.startswith(
                "TRUTH") or "TRUTH-FED" in label,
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
    return run_scenario(sc, turbulence=cfg.turbulence_level if cfg.turbulence else None,
                        rng=rng, batch=cfg.runs)


def run_case(cfg: CaseConfig, *, progress: Callable[[str], None] | None = None) -> CaseResult:
    """Fly, sense and estimate one case; return its metric rows."""
    t0 = time.perf_counter()
    rng = np.random.default_rng(cfg.seed_sequence())
    r_plant, r_sensor = rng.spawn(2)
    traj = fly(cfg, r_plant)
    spec = _spec(cfg)
    array = thesis_array(cfg.n_per_arc, cfg.radius)
    log = measure(traj, spec, r_sensor, array=array)
    true_e = traj.euler
    true_b = log.truth["gyro_bias"]
    rows: list[dict[str, Any]] = []
    labels: dict[str, str] = {}
    notes: list[str] = []
    data: dict[str, Any] = {}
    want = set(cfg.estimators)
    sd_based = {"array_signal_differencing", "array_sd_closed_loop", "ekf", "ekf_closed_loop",
                "complementary_filter", "dead_reckoning"}
    if cfg.n_per_arc < 5 and want & sd_based:
        notes.append(f"{sorted(want & sd_based)} skipped: signal differencing needs at least 5 "
                     f"sensors per arc, this case has {cfg.n_per_arc}")
        want -= sd_based
    readings = arc_readings_from_log(log)
    dt = float(np.median(np.diff(log.time)))
    params_spec = MekfParameters.from_spec(spec, dt)
    params_thesis = MekfParameters.table_4_7(turbulent=cfg.turbulence)

    def add(name, per_run, label):
        labels[name] = label
        rows.extend(_rows_from_runs(cfg, name, per_run, UNITS, label))

    if progress:
        progress(f"{cfg.study} {cfg.scenario} turbulence={cfg.turbulence}: array algorithms")
    arr_rate = arr_sd = None
    if want & {"array_rate_based"}:
        arr_rate = array_attitude(readings, method="rate-gyro", reference="truth",
                                  true_euler=true_e, rates=log.gyro)
        est_e = np.stack([arr_rate.roll, arr_rate.pitch, true_e[..., 2]], axis=-1)
        add("array_rate_based", _attitude_metrics(est_e, true_e), arr_rate.label)
    if want & {"array_signal_differencing", "complementary_filter"}:
        arr_sd = array_attitude(readings, method="signal-differencing", reference="truth",
                                true_euler=true_e)
        est_e = np.stack([arr_sd.roll, arr_sd.pitch, true_e[..., 2]], axis=-1)
        if "array_signal_differencing" in want:
            add("array_signal_differencing", _attitude_metrics(est_e, true_e), arr_sd.label)
    if "array_sd_closed_loop" in want:
        cl = array_attitude(readings, method="signal-differencing", reference="estimate")
        est_e = np.stack([cl.roll, cl.pitch, true_e[..., 2]], axis=-1)
        add("array_sd_closed_loop", _attitude_metrics(est_e, true_e), cl.label)

    ekf = None
    if want & {"ekf", "dead_reckoning"}:
        if progress:
            progress(f"{cfg.study} {cfg.scenario} turbulence={cfg.turbulence}: thesis EKF")
        ekf = estimate(log, source="thesis", params=params_thesis)
        if "ekf" in want:
            add("ekf", _attitude_metrics(ekf.euler, true_e, ekf.bias, true_b), ekf.label)
    if "ekf_closed_loop" in want:
        ekf_cl = estimate(log, source="thesis", thesis_reference="filter", params=params_spec)
        add("ekf_closed_loop", _attitude_metrics(ekf_cl.euler, true_e, ekf_cl.bias, true_b),
            ekf_cl.label)
    if "complementary_filter" in want:
        pr_lon, pr_lat = pure_rotation_readings(readings, arr_sd.loads)
        cf = complementary_filter(log.time, log.gyro, arr_sd.pitch, arr_sd.roll, pr_lon, pr_lat,
                                  readings.theta_i, readings.phi_i, tau=cfg.cf_tau,
                                  label=f"complementary filter on the {arr_sd.label}")
        est_e = np.stack([cf.roll, cf.pitch, true_e[..., 2]], axis=-1)
        per_run = _attitude_metrics(est_e, true_e)
        for b, r in enumerate(per_run):
            r["triggers:longitudinal"] = float(np.sum(cf.trigger_lon[b] >= 0))
            r["triggers:transverse"] = float(np.sum(cf.trigger_lat[b] >= 0))
        add("complementary_filter", per_run, cf.label)
        if cfg.keep_data:
            data["complementary_filter"] = cf

    def dr_rows(name, est, label):
        label += " (bias-corrected gyro; initial position, velocity and heading from the truth)"
        e = est.euler
        # body rates corrected with the filter's own bias estimate
        dr = dead_reckon(log.time, log.accel, log.gyro - est.bias, e[..., 0], e[..., 1],
                         velocity0=traj.velocity_body[:, 0], position0=traj.position_ned[:, 0],
                         yaw0=true_e[:, 0, 2], label=label)
        err = np.abs(to_ft(dr.position_ned - traj.position_ned))
        per_run = []
        for b in range(traj.n_runs):
            r = {}
            for i, ax in enumerate("xyz"):
                r[f"position_{ax}_error:max_abs"] = float(err[b, :, i].max())
                r[f"position_{ax}_error:mean_abs"] = float(err[b, :, i].mean())
            per_run.append(r)
        add(name, per_run, label)
        return dr

    if "dead_reckoning" in want and ekf is not None:
        dr = dr_rows("dead_reckoning", ekf, f"dead reckoning with the {ekf.label}")
        if cfg.keep_data:
            data["dead_reckoning"] = dr

    if progress:
        progress(f"{cfg.study} {cfg.scenario} turbulence={cfg.turbulence}: MEKF modes")
    mekf_modes = {
        "mekf_none": {"source": "gravity", "acceleration": "none"},
        "mekf_air_data": {"source": "gravity", "acceleration": "air-data"},
        "mekf_gnss": {"source": "gnss"},
        "mekf_reference": {"source": "gravity", "acceleration": "reference"},
    }
    mekf_out = {}
    # initial attitude of the honest filters: an external alignment good to sqrt(P0) per axis
    # (the truth perturbed by a draw from P0, seeded); the bias starts at zero
    r_init = np.random.default_rng([*cfg.seed_sequence(), 1])
    d_alpha = r_init.standard_normal((traj.n_runs, 3)) * np.sqrt(params_spec.p0_attitude)
    q_init = quat_multiply(traj.quaternion[:, 0], rotvec_to_quat(-d_alpha))
    for name, kw in mekf_modes.items():
        if name not in want and not (name == "mekf_gnss" and "dead_reckoning_gnss" in want):
            continue
        est = estimate(log, params=params_spec, initial=q_init, **kw)
        p0_deg = float(to_deg(np.sqrt(params_spec.p0_attitude)))
        est = replace(est, label=f"{est.label} (started from the true attitude with an "
                                 f"alignment error drawn from P0 = ({p0_deg:g} deg)^2 per axis)")
        mekf_out[name] = est
        if name not in want:
            continue
        per_run = _attitude_metrics(est.euler, true_e, est.bias, true_b)
        err = np.concatenate([est.attitude_error(traj.quaternion), true_b - est.bias], axis=-1)
        if est.covariance is not None:
            stat = nees(err, est.covariance[..., :6, :6])
            for b, r in enumerate(per_run):
                r["nees_mean:mean"] = float(np.nanmean(stat[b]))
                r["within_3sigma:attitude"] = float(np.mean(
                    np.abs(err[b, :, :2]) <= 3 * est.std[b, :, :2]))
            cons = consistency(stat, dof=6)
            for r in per_run:
                r["nees_inside_95:monte_carlo"] = cons["fraction_inside"]
        add(name, per_run, est.label)
    if "dead_reckoning_gnss" in want and "mekf_gnss" in mekf_out:
        dr_rows("dead_reckoning_gnss", mekf_out["mekf_gnss"],
                f"dead reckoning with the {mekf_out['mekf_gnss'].label}")

    for peer in cfg.peers:
        try:
            from ..estimators.peers import run_peer

            est = run_peer(peer, log)
        except ImportError as exc:
            notes.append(f"peer {peer} skipped: {exc}")
            continue
        add(f"peer_{peer}", _attitude_metrics(est.euler, true_e,
                                              None if np.all(np.isnan(est.bias)) else est.bias,
                                              None if np.all(np.isnan(est.bias)) else true_b),
            est.label)

    if cfg.keep_data:
        data.update(traj=traj.run(0), time=log.time, log_array=log.array[0],
                    geometry=log.geometry, gyro=log.gyro[0], true_bias=true_b[0],
                    arr_rate=None if arr_rate is None else (arr_rate.pitch[0], arr_rate.roll[0]),
                    arr_sd=None if arr_sd is None else (arr_sd.pitch[0], arr_sd.roll[0],
                                                       {k: v[0] for k, v in arr_sd.loads.items()}),
                    ekf=None if ekf is None else _first(ekf),
                    **{k: _first(v) for k, v in mekf_out.items()})
    return CaseResult(cfg, rows, labels, time.perf_counter() - t0, data, notes)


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

    def cases(self, study: str = "nominal", **over: Any) -> list[CaseConfig]:
        base = {
            "runs": self.runs, "seed": self.seed, "sensors": self.sensors,
            "gyro_bias": self.gyro_bias_deg_s * DEG,
            "bias_slope": self.bias_slope_deg_s_hr * DEG / HOUR, "duration": self.duration,
            "study": study, "peers": self.peers, "cf_tau": self.cf_tau, "plant": self.plant,
        }
        base.update(over)
        return [CaseConfig(scenario=s, turbulence=t, keep_data=(study == "nominal"), **base)
                for s in self.scenarios for t in self.turbulence]

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def run_cases(cases: list[CaseConfig], *, progress: Callable[[str], None] | None = None
              ) -> list[CaseResult]:
    """Run several cases in order, reporting ``[i/n] ...`` progress messages."""
    out = []
    for i, c in enumerate(cases):
        def tagged(msg: str, i: int = i) -> None:
            if progress is not None:
                progress(f"[{i + 1}/{len(cases)}] {msg}")

        out.append(run_case(c, progress=tagged))
    return out
