"""The built-in sweeps of ``dualarc sweep NAME`` (:data:`BUILTIN_SWEEPS`)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import Any

from ..sensors.errors import PRESETS
from ..studies.feasibility import CaseConfig
from ..units import INCH
from .grid import Sweep

__all__ = ["ARRAY_ESTIMATORS", "BUILTIN_SWEEPS", "DEFAULT_RUNS", "THESIS_PIPELINE", "arc_count",
           "arc_radius", "array_rate_sensor", "estimator_mode", "sensor_grade",
           "turbulence_level"]

#: The estimators whose input is the least-squares specific force from every accelerometer
#: (centre triad and both arcs): the honest MEKF modes.
ARRAY_ESTIMATORS = ("mekf_none", "mekf_air_data", "mekf_gnss", "mekf_reference")
#: The thesis's array attitude and its pipeline (identity: independent of the sensors).
THESIS_PIPELINE = ("array_signal_differencing", "ekf")


#: Runs per cell of the built-in sweeps (``quick``: 2).
DEFAULT_RUNS = 20


def _runs(runs: int | None, quick: bool) -> int:
    return runs if runs is not None else (2 if quick else DEFAULT_RUNS)


def _base(name: str, base: CaseConfig | None, **kw: Any) -> CaseConfig:
    defaults = {"scenario": "phase3", "turbulence": True, "turbulence_level": "severe",
                "study": name}
    defaults.update(kw)
    return replace(base or CaseConfig(), **defaults)


def arc_count(runs: int | None = None, seed: int = 0, *, quick: bool = False,
              base: CaseConfig | None = None) -> Sweep:
    """Accelerometers per arc, ``n_per_arc`` = 3, 5, ..., 25 (M = 2 n + 3 sensors), Phase III
    in severe turbulence.  Estimators: the MEKF modes (least-squares specific force from all
    M sensors) and the thesis pipeline (signal-differencing array, an identity: it returns its
    reference attitude whatever the readings, so the number of sensors cannot change it)."""
    values = (3, 13, 25) if quick else tuple(range(3, 26, 2))
    return Sweep("arc_count", _base("arc_count", base,
                                    estimators=THESIS_PIPELINE + ARRAY_ESTIMATORS),
                 axes={"n_per_arc": values}, runs=_runs(runs, quick), seed=seed,
                 description="accelerometers per arc, 3-25 (thesis: 13)")


def arc_radius(runs: int | None = None, seed: int = 0, *, quick: bool = False,
               base: CaseConfig | None = None) -> Sweep:
    """Arc radius 1, 2, 3, 4, 6, 8, 12 in (thesis: 3 in), Phase III in severe turbulence,
    the estimators of :func:`arc_count`."""
    inches = (1.0, 3.0, 12.0) if quick else (1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0)
    return Sweep("arc_radius", _base("arc_radius", base,
                                     estimators=THESIS_PIPELINE + ARRAY_ESTIMATORS),
                 axes={"radius": [v * INCH for v in inches]}, runs=_runs(runs, quick),
                 seed=seed, description="arc radius 1-12 in (thesis: 3 in)")


def sensor_grade(runs: int | None = None, seed: int = 0, *, quick: bool = False,
                 base: CaseConfig | None = None) -> Sweep:
    """Every sensor preset of :data:`~dualarc.sensors.errors.PRESETS` (noise, saturation; the
    gyro bias and slope stay the case's), Phase III in severe turbulence, the thesis pipeline
    and the MEKF modes."""
    names = tuple(PRESETS)[:2] if quick else tuple(PRESETS)
    return Sweep("sensor_grade", _base("sensor_grade", base,
                                       estimators=("ekf", *ARRAY_ESTIMATORS)),
                 axes={"sensors": names}, runs=_runs(runs, quick), seed=seed,
                 description="sensor presets")


def turbulence_level(runs: int | None = None, seed: int = 0, *, quick: bool = False,
                     base: CaseConfig | None = None) -> Sweep:
    """Calm air and MIL-F-8785C light, moderate, severe turbulence, Phase III, the thesis
    pipeline and the MEKF modes."""
    levels = ("light", "severe") if quick else ("light", "moderate", "severe")
    pts = [{"turbulence": False}] + [{"turbulence": True, "turbulence_level": lv}
                                     for lv in levels]
    return Sweep("turbulence_level", _base("turbulence_level", base,
                                           estimators=("ekf", *ARRAY_ESTIMATORS)),
                 points=pts, runs=_runs(runs, quick), seed=seed,
                 description="calm, light, moderate, severe turbulence")


def estimator_mode(runs: int | None = None, seed: int = 0, *, quick: bool = False,
                   base: CaseConfig | None = None) -> Sweep:
    """The thesis pipeline (truth-fed and closed-loop) and the four MEKF modes, on Phases
    I-III with and without turbulence.  The modes are compared within each cell: every run
    feeds them the same truth and sensor logs (paired comparison); the ``estimator`` column is
    the mode."""
    modes = ("ekf", "ekf_closed_loop", *ARRAY_ESTIMATORS)
    return Sweep("estimator_mode", _base("estimator_mode", base, estimators=modes),
                 axes={"scenario": ("phase3",) if quick else ("phase1", "phase2", "phase3"),
                       "turbulence": (True,) if quick else (False, True)},
                 runs=_runs(runs, quick), seed=seed,
                 description="estimator modes on Phases I-III, calm and severe turbulence")


def array_rate_sensor(runs: int | None = None, seed: int = 0, *, quick: bool = False,
                      base: CaseConfig | None = None) -> Sweep:
    """The array as a rate sensor (``docs/array-rates.md``): arc radius from the thesis's 3 in
    to fuselage-size baselines of 0.5-4 m, by sensor grade (the thesis's and Table 4.32's
    study A), Phase III in calm air; the filter with its default models beside the same plus
    :class:`~dualarc.estimators.array_rates.ArrayRates` (the bias rows show what the array
    adds)."""
    radii = (3 * INCH, 4.0) if quick else (3 * INCH, 12 * INCH, 0.5, 1.0, 2.0, 4.0)
    grades = ("thesis",) if quick else ("thesis", "adxrs450-adxl326-a")
    return Sweep("array_rate_sensor",
                 _base("array_rate_sensor", base, turbulence=False,
                       estimators=("filter_auto", "filter_array_rates")),
                 axes={"radius": list(radii), "sensors": grades}, runs=_runs(runs, quick),
                 seed=seed, description="the array as a rate sensor: arc radius 3 in to 4 m "
                 "by sensor grade (Phase III, calm)")


#: Built-in sweeps by name: ``f(runs=None, seed=0, *, quick=False, base=None) -> Sweep``
#: (``runs`` default 20, or 2 with ``quick``; ``quick`` also trims the cells; ``base``
#: replaces the default base configuration: Phase III, severe turbulence).
BUILTIN_SWEEPS: dict[str, Callable[..., Sweep]] = {
    "arc_count": arc_count,
    "arc_radius": arc_radius,
    "sensor_grade": sensor_grade,
    "turbulence_level": turbulence_level,
    "estimator_mode": estimator_mode,
    "array_rate_sensor": array_rate_sensor,
}

