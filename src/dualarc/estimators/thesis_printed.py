"""The rate-gyro imposed loading with Eqs 4.5-4.10 and 4.15-4.20 exactly as printed.

:mod:`.thesis_array` implements the consistent forms (docs/thesis-deviations.md).  This module
is the hypothesis ``ThesisHypotheses.rate_gyro_printed`` (:mod:`dualarc.studies.hypotheses`):
the printed forms, misprints included, for the search of how the thesis obtained Tables
4.1/4.2.  In the thesis's units (readings in g, ``R`` = ``(r_d/g)`` times a rate bracket):

* Eq 4.5 (i = 2..12): ``A_z,imp = [A_z,i - A_z,cg sin th_i - cos th cos ph cos th_i
  + R_lon,i] / cos th_i`` (``A_z,cg`` where ``A_x,cg`` belongs; the rate bracket enters with
  the sign that the printed measurement model Eq 4.1's minus gives);
* Eq 4.6 (i = 1..6, 8..13): ``A_x,imp = [A_z,i - A_z,cg cos th_i + sin th sin th_i
  + (r_d/g)(2pr cos ph_i sin ph_i - q^2 sin^2 ph_i - r^2 cos^2 ph_i - p^2)] / sin th_i``
  (the transverse bracket, with the angles ``ph_i`` of Table D.2, in a longitudinal equation);
* Eq 4.15 (i = 1..6, 8..13): ``A_y,imp = [A_y,i - A_z,cg sin ph_i - cos th sin ph cos ph_i
  - (r_d/g)(2pr c s - q^2 s^2 - r^2 c^2 - p^2)] / cos ph_i`` with ``s, c`` of ``ph_i``;
* Eq 4.16 (i = 2..12): ``A_z,imp = [A_y,i - A_y,cg cos ph_i - cos th cos ph sin ph_i
  - (r_d/g)(2pr c s - q^2 s^2 - r^2 c^2 - p^2)] / sin ph_i``;
* Eq 4.9: ``th = atan(-(A_x,cg - A_x,imp) / (A_z,cg - A_z,imp))`` (= ``atan(tan th / cos ph)``
  for consistent loads) and Eq 4.20: ``ph = atan((A_y,cg - A_y,imp) / (A_z,cg - A_z,imp))``.

Per-sensor values are averaged over the listed sensors, as in :mod:`.thesis_array`.  The
reference attitude is the truth (the outputs are labelled ``TRUTH-FED``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..provenance import TRUTH_FED
from .thesis_array import ArcReadings, ArrayAttitude, mean_last

__all__ = ["printed_rate_gyro_attitude"]


def _printed_bracket(rates: np.ndarray, ph: np.ndarray, rd: float, g: float) -> np.ndarray:
    """``(r_d/g)(2pr cos ph_i sin ph_i - q^2 sin^2 ph_i - r^2 cos^2 ph_i - p^2)`` (B, N, n)."""
    p, q, r = rates[..., 0:1], rates[..., 1:2], rates[..., 2:3]
    s, c = np.sin(ph), np.cos(ph)
    return rd / g * (2.0 * p * r * c * s - q * q * s * s - r * r * c * c - p * p)


def printed_rate_gyro_attitude(readings: ArcReadings, theta_ref: ArrayLike, phi_ref: ArrayLike,
                               rates: ArrayLike) -> ArrayAttitude:
    """Pitch and roll (rad, (B, N)) from Eqs 4.5-4.6, 4.9, 4.15-4.16, 4.20 as printed,
    given the reference attitude (B, N) and the gyro ``rates`` (B, N, 3) rad/s."""
    lon, lat, cg = readings.lon, readings.lat, readings.cg
    th_i, ph_i = readings.theta_i, readings.phi_i
    rd, g = readings.radius, readings.g
    ax, ay, az = cg[..., 0], cg[..., 1], cg[..., 2]
    th = np.broadcast_to(np.asarray(theta_ref, dtype=float), ax.shape)[..., None]
    ph = np.broadcast_to(np.asarray(phi_ref, dtype=float), ax.shape)[..., None]
    w = np.asarray(rates, dtype=float)
    p, q, r = w[..., 0:1], w[..., 1:2], w[..., 2:3]
    n_lon, n_lat = lon.shape[-1], lat.shape[-1]
    # Eq 4.5's bracket (r sin th_i - p cos th_i)^2 + q^2, entering with the printed sign
    r_45 = rd / g * ((r * np.sin(th_i) - p * np.cos(th_i)) ** 2 + q * q)
    # the transverse-type bracket of Eqs 4.6, 4.15, 4.16, on the Table D.2 angles
    ph_for_lon = ph_i if ph_i.size == n_lon else np.linspace(0.0, np.pi, n_lon)
    t_lon = _printed_bracket(w, ph_for_lon, rd, g)
    t_lat = _printed_bracket(w, ph_i, rd, g)
    idx_lon = np.arange(n_lon)
    idx_lat = np.arange(n_lat)
    inner_lon = (idx_lon > 0) & (idx_lon < n_lon - 1)
    inner_lat = (idx_lat > 0) & (idx_lat < n_lat - 1)
    not_c_lon = idx_lon != n_lon // 2
    not_c_lat = idx_lat != n_lat // 2
    z_lon = (lon - az[..., None] * np.sin(th_i) - np.cos(th) * np.cos(ph) * np.cos(th_i)
             + r_45)[..., inner_lon] / np.cos(th_i[inner_lon])
    x_lon = (lon - az[..., None] * np.cos(th_i) + np.sin(th) * np.sin(th_i)
             + t_lon)[..., not_c_lon] / np.sin(th_i[not_c_lon])
    y_lat = (lat - az[..., None] * np.sin(ph_i) - np.cos(th) * np.sin(ph) * np.cos(ph_i)
             - t_lat)[..., not_c_lat] / np.cos(ph_i[not_c_lat])
    z_lat = (lat - ay[..., None] * np.cos(ph_i) - np.cos(th) * np.cos(ph) * np.sin(ph_i)
             - t_lat)[..., inner_lat] / np.sin(ph_i[inner_lat])
    loads = {"x": mean_last(x_lon), "z": mean_last(z_lon), "y": mean_last(y_lat),
             "z_t": mean_last(z_lat)}
    # Eq 4.9 and Eq 4.20 with atan (not atan2), as printed
    pitch = np.arctan(-(ax - loads["x"]) / (az - loads["z"]))
    roll = np.arctan((ay - loads["y"]) / (az - loads["z_t"]))
    label = (f"{TRUTH_FED} array attitude (rate-gyro, Eqs 4.5-4.10 as printed, "
             "reference = truth)")
    return ArrayAttitude(pitch, roll, loads, "rate-gyro-printed", "truth", label,
                         {"pitch_formula": "Eq 4.9 as printed"})
