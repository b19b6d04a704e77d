r"""The accelerometer array's measurement model as a linear map: the design matrix and the rate
products.

A sensor at body position ``r_i`` with unit axis ``u_i`` reads
``y_i = u_i . (f + wdot x r_i + w x (w x r_i)) + noise`` (:mod:`dualarc.sensors.array`).  With
``w x (w x r) = w (w.r) - r |w|^2`` the reading is *linear* in twelve kinematic unknowns

    theta = [f_x, f_y, f_z, pdot, qdot, rdot, p^2, q^2, r^2, pq, pr, qr]

(:data:`QUANTITIES`), with the design row (:func:`design_matrix`)

    h_i = [u_i, r_i x u_i, r_x u_x - r.u, r_y u_y - r.u, r_z u_z - r.u,
           r_x u_y + r_y u_x, r_x u_z + r_z u_x, r_y u_z + r_z u_y].

The last six unknowns are the rate products ``pi(w)`` (:func:`rate_products`, their Jacobians
:func:`rate_product_jacobians`).  The observability analysis
(:mod:`dualarc.design.observability`) and the array's rate estimator
(:mod:`dualarc.estimators.array_rates`) both build on this module.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..validation import as_array, describe
from .array import AccelerometerArray, thesis_array

__all__ = [
    "QUANTITIES",
    "RATE_NAMES",
    "UNITS",
    "design_matrix",
    "rate_product_jacobian",
    "rate_product_jacobians",
    "rate_products",
    "resolve_array",
    "true_sensor_geometry",
]

#: The twelve kinematic unknowns, in the column order of :func:`design_matrix`.
QUANTITIES: tuple[str, ...] = ("f_x", "f_y", "f_z", "pdot", "qdot", "rdot",
                               "p^2", "q^2", "r^2", "pq", "pr", "qr")
#: Units of the quantities (for reports).
UNITS: tuple[str, ...] = ("m/s^2",) * 3 + ("rad/s^2",) * 3 + ("rad^2/s^2",) * 6
#: Names of the body-rate components.
RATE_NAMES: tuple[str, ...] = ("p", "q", "r")


def resolve_array(array: AccelerometerArray | str | None) -> AccelerometerArray:
    """``array`` itself, or the thesis's device (:func:`~dualarc.sensors.array.thesis_array`)
    for ``None`` or ``"thesis"``; ``TypeError`` for anything else."""
    if array is None or (isinstance(array, str) and array == "thesis"):
        return thesis_array()
    if not isinstance(array, AccelerometerArray):
        raise TypeError(
            f"argument 'array' must be an AccelerometerArray or 'thesis'; got {describe(array)}"
        )
    return array


def design_matrix(array: AccelerometerArray | str = "thesis") -> np.ndarray:
    """The ``(M, 12)`` design matrix ``H`` with ``y = H theta`` (columns :data:`QUANTITIES`)."""
    a = resolve_array(array)
    r, u = a.positions, a.axes
    ru = np.einsum("mk,mk->m", r, u)
    cx = np.cross(r, u)
    cols = [u[:, 0], u[:, 1], u[:, 2], cx[:, 0], cx[:, 1], cx[:, 2],
            r[:, 0] * u[:, 0] - ru, r[:, 1] * u[:, 1] - ru, r[:, 2] * u[:, 2] - ru,
            r[:, 0] * u[:, 1] + r[:, 1] * u[:, 0], r[:, 0] * u[:, 2] + r[:, 2] * u[:, 0],
            r[:, 1] * u[:, 2] + r[:, 2] * u[:, 1]]
    return np.stack(cols, axis=1)


def rate_products(w: Any) -> np.ndarray:
    """``(..., 6)`` products ``[p^2, q^2, r^2, pq, pr, qr]`` of rates ``(..., 3)`` (rad/s).

    Not checked (NaN rates give NaN products): the estimators call it on every sample;
    :func:`dualarc.design.observability.rate_products` is the checked form."""
    w = np.asarray(w, dtype=float)
    p, q, r = w[..., 0], w[..., 1], w[..., 2]
    return np.stack([p * p, q * q, r * r, p * q, p * r, q * r], axis=-1)


def rate_product_jacobians(w: Any) -> np.ndarray:
    """``(..., 6, 3)`` exact Jacobians ``d pi / d w`` of :func:`rate_products` (not checked)."""
    w = np.asarray(w, dtype=float)
    p, q, r = w[..., 0], w[..., 1], w[..., 2]
    z = np.zeros_like(p)
    rows = [[2 * p, z, z], [z, 2 * q, z], [z, z, 2 * r], [q, p, z], [r, z, p], [z, r, q]]
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def rate_product_jacobian(omega: Any) -> np.ndarray:
    """``(6, 3)`` derivative of :func:`rate_products` with respect to ``(p, q, r)`` at one
    finite rate ``omega`` (3,) (checked)."""
    p, q, r = as_array("omega", omega, trailing=(3,), ndim=1)
    return np.array([[2 * p, 0, 0], [0, 2 * q, 0], [0, 0, 2 * r],
                     [q, p, 0], [r, 0, p], [0, r, q]], dtype=float)


def true_sensor_geometry(geometry: AccelerometerArray) -> AccelerometerArray:
    """The geometry :func:`~dualarc.sensors.simulate.measure` simulates: ``geometry`` plus a
    separate centre triad when it has none."""
    if geometry.centre_triad() is not None:
        return geometry
    return AccelerometerArray(positions=np.concatenate([geometry.positions, np.zeros((3, 3))]),
                              axes=np.concatenate([geometry.axes, np.eye(3)]),
                              names=(*geometry.names, "cx_sep", "cy_sep", "cz_sep"),
                              radius=geometry.radius)
