"""Heading from the magnetometer, with VQF's magnetic disturbance rejection."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ...units import DEG
from ...validation import positive
from .. import filter_kernel as K
from .base import KernelInputs, MeasurementModel, any_field, any_finite, per_sample_vectors


@dataclass(frozen=True)
class MagneticRejection:
    """Magnetic disturbance rejection (VQF's, Laidig & Seel 2023; the same defaults).

    The field's norm and dip angle (low-passed over ``current_tau`` s) are compared with a
    reference that follows them, over ``reference_tau`` s, while they stay within
    ``norm_tolerance`` (fraction of the reference norm) and ``dip_tolerance`` (rad): outside,
    the field is disturbed and the heading update is skipped, for at most
    ``max_rejection_time`` s; after that it is used with its standard deviation times
    ``rejection_factor``.  A different but stable field becomes the new reference after
    ``new_field_time`` s of rotation faster than ``new_field_min_rate`` (rad/s) (the first
    reference after ``first_field_time`` s): a field that stays consistent while the sensor
    turns is the Earth's (a magnet fixed to the sensor keeps its norm and dip at rest but not
    while turning).  The field is undisturbed again after ``min_undisturbed_time`` s within
    the tolerances.  Until the first reference exists the field counts as disturbed: a run
    that starts at rest holds the heading of the initial alignment (the magnetometer over the
    first 0.1 s) and the gyro, and uses the magnetometer, discounted, after
    ``max_rejection_time``, as VQF does."""

    norm_tolerance: float = 0.1
    dip_tolerance: float = 10.0 * DEG
    current_tau: float = 0.05
    reference_tau: float = 20.0
    new_field_time: float = 20.0
    first_field_time: float = 5.0
    new_field_min_rate: float = 20.0 * DEG
    min_undisturbed_time: float = 0.5
    max_rejection_time: float = 60.0
    rejection_factor: float = 2.0

    def __post_init__(self) -> None:
        for name in ("norm_tolerance", "dip_tolerance", "new_field_time", "first_field_time",
                     "rejection_factor"):
            positive(f"MagneticRejection.{name}", getattr(self, name))
        for name in ("current_tau", "reference_tau", "new_field_min_rate",
                     "min_undisturbed_time", "max_rejection_time"):
            positive(f"MagneticRejection.{name}", getattr(self, name), allow_zero=True)


@dataclass(frozen=True)
class Magnetometer(MeasurementModel):
    """Heading from the magnetometer; tilt never (a magnetic disturbance cannot tilt the
    estimate, as in VQF's 9D mode).

    The field ``m`` (body axes, any unit: only its direction and its norm relative to a
    reference are used; hard- and soft-iron calibrated) is rotated into the navigation frame
    with the current attitude; the angle of its horizontal part against ``declination`` (rad,
    the heading of the horizontal field: 0 for magnetic north, the local declination for true
    north) is the heading innovation, observed as a rotation about the navigation vertical
    (:func:`.filter_kernel._update_heading`).  Through the covariance it also makes the gyro
    bias about the vertical observable.  ``values``: (B, N, 3) or (N, 3), NaN rows where
    absent; default ``log.magnetometer``.  ``heading_std`` (rad): the heading error of the
    magnetometer (residual calibration, local field distortion), correlated over ``tau`` s;
    as for :class:`Gravity` its variance per sample is the white equivalent
    ``heading_std^2 * 2 tau / dt``; the defaults (3 deg over 5 s) stand for the field
    distortion of a building or an airframe, a few degrees that change as the sensor moves.
    ``rejection``: :class:`MagneticRejection` (``None``:
    every sample is used)."""

    values: Any = None
    heading_std: float = 3.0 * DEG
    tau: float = 5.0
    declination: float = 0.0
    rejection: MagneticRejection | None = MagneticRejection()

    label = "magnetometer heading (disturbance rejection)"
    claims = ("magnetometer heading",)

    def __post_init__(self) -> None:
        positive("Magnetometer.heading_std", self.heading_std, unit="rad")
        positive("Magnetometer.tau", self.tau, unit="s")
        if not (isinstance(self.declination, (int, float)) and math.isfinite(self.declination)
                and abs(self.declination) <= math.pi):
            raise ValueError("Magnetometer.declination must be an angle in rad within +-pi; "
                             f"got {self.declination!r}")
        if self.rejection is not None and not isinstance(self.rejection, MagneticRejection):
            raise TypeError("Magnetometer.rejection must be a MagneticRejection or None; got "
                            f"{self.rejection!r}")

    def available(self, log: Any) -> bool:
        m = getattr(log, "magnetometer", None)
        return m is not None and any_finite(m)

    def prepare(self, log: Any, inputs: KernelInputs) -> None:
        m = self.values if self.values is not None else getattr(log, "magnetometer", None)
        if m is None:
            raise ValueError("Magnetometer needs log.magnetometer or values=(N, 3) field "
                             "readings; the log has none")
        y = per_sample_vectors("Magnetometer.values", m, inputs, whole=True)
        if not inputs.carry.get("checked"):
            if not any_field(y):
                raise ValueError("Magnetometer.values: no finite, non-zero field sample")
            inputs.carry["checked"] = True
        inputs.y_mag = inputs.part(y)
        cfg = inputs.cfg
        cfg[K.C_MAG_R] = self.heading_std**2 * 2.0 * self.tau / inputs.dt
        gate3 = cfg[K.C_GATE]
        if gate3 > 0.0:
            from scipy.stats import chi2

            cfg[K.C_MAG_GATE] = float(chi2.ppf(chi2.cdf(gate3, 3), 1))
        cfg[K.C_MAG_DECL] = float(self.declination)
        rej = self.rejection
        cfg[K.C_MAG_REJECT] = 0.0 if rej is None else 1.0
        if rej is not None:
            cfg[K.C_MAG_NORM_TH] = rej.norm_tolerance
            cfg[K.C_MAG_DIP_TH] = rej.dip_tolerance
            cfg[K.C_MAG_CUR_TAU] = rej.current_tau
            cfg[K.C_MAG_REF_TAU] = rej.reference_tau
            cfg[K.C_MAG_NEW_TIME] = rej.new_field_time
            cfg[K.C_MAG_NEW_FIRST] = rej.first_field_time
            cfg[K.C_MAG_NEW_MIN_GYR] = rej.new_field_min_rate
            cfg[K.C_MAG_MIN_UNDIST] = rej.min_undisturbed_time
            cfg[K.C_MAG_MAX_REJ_T] = rej.max_rejection_time
            cfg[K.C_MAG_REJ_FACTOR] = rej.rejection_factor
        inputs.labels.append(self.label if rej is not None else "magnetometer heading")
