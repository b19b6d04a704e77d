"""Measurement models of the composable filter (:mod:`dualarc.estimators.filter`).

Each model is a small frozen dataclass that carries its own physics, noise and validity: it
*prepares* dense per-sample arrays before the compiled loop (:mod:`.filter_kernel`), which
then evaluates the state-dependent parts (``h(x)``, the Jacobian, the gate) sample by sample.
Combine any of them in one run, each at its own rate (a NaN row means "no observation here").

=============================  ==============================================================
model                          what it observes
=============================  ==============================================================
:class:`Gravity`               gravity from the accelerometer, low-passed over ``tau`` in the
                               quasi-inertial (gyro-integrated) frame, weighted by how far the
                               low-passed specific force is from ``g`` (sustained acceleration)
:class:`AirData`               the same after subtracting the air-data acceleration
                               ``dV/dt + (w - beta_hat) x V`` (filtered ``V``-dot, bias-corrected
                               rates), with noise growing with the measured turbulence
:class:`ZeroRate`              at rest (VQF's rest detector): the gyro reads its bias
:class:`CoordinatedTurn`       in a steady level turn the body rate vector is vertical: the
                               gravity direction is ``+-(w - beta_hat)/|w|``
:class:`GnssVelocity`          NED velocity (INS error states, accelerometer bias states)
:class:`GnssHeading`           the heading of a GNSS compass (dual-antenna) baseline
:class:`VectorObservation`     any body-frame vector ``y = A(q) ref`` given per sample
:class:`BiasObservation`       the gyro bias, from the gyro minus an independent rate
:class:`Magnetometer`          heading only, from the horizontal direction of the magnetic
                               field, with VQF's magnetic disturbance rejection
:class:`ReferenceAcceleration` gravity from ``a - f`` with a given (e.g. true) acceleration
:class:`ThesisPipeline`        the thesis's array attitude turned into a gravity direction
=============================  ==============================================================

Models that are fed the simulation truth say so: their ``label`` starts with ``TRUTH-FED``.
"""

from __future__ import annotations

from .air_velocity import AirDataVelocity, update_air_velocity
from .base import BLOCK, KernelInputs, MeasurementModel, check_claims
from .bias import BiasObservation, update_bias
from .gnss import GnssVelocity, update_gnss_velocity
from .gnss_heading import GnssHeading, update_gnss_heading
from .gravity import AirData, Gravity, update_gravity
from .magnetometer import MagneticRejection, Magnetometer, update_heading
from .signals import butterworth2, lowpass, lowpass_state
from .turn import CoordinatedTurn, update_turn
from .vector import ReferenceAcceleration, ThesisPipeline, VectorObservation, update_vector
from .zero_rate import ZeroRate, rest_detection, rest_state, update_zero_rate

#: The models' compiled updates, in the order the kernel runs them at every sample
#: (:data:`.filter_kernel.update_sample`, composed by :func:`.filter_core.compose_sample`); each
#: takes :data:`.filter_core.UPDATE_ARGS`.  A model registers here: one entry (its update,
#: imported on its export line above).  The order is part of the results (each update sees
#: the state the ones before it left): the zero rate first (gravity reads its result,
#: ``CTX_REST``), the low-passed gravity next.
UPDATES = (
    update_zero_rate,
    update_gravity,
    update_turn,
    update_heading,
    update_bias,
    update_vector,
    update_air_velocity,
    update_gnss_velocity,
    update_gnss_heading,
)

__all__ = [
    "BLOCK",
    "UPDATES",
    "AirData",
    "AirDataVelocity",
    "BiasObservation",
    "CoordinatedTurn",
    "GnssHeading",
    "GnssVelocity",
    "Gravity",
    "KernelInputs",
    "MagneticRejection",
    "Magnetometer",
    "MeasurementModel",
    "ReferenceAcceleration",
    "ThesisPipeline",
    "VectorObservation",
    "ZeroRate",
    "butterworth2",
    "check_claims",
    "lowpass",
    "lowpass_state",
    "rest_detection",
    "rest_state",
]
