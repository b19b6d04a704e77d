"""The thesis's array attitude algorithms, implemented faithfully (Sections 3.2.3, 4.2).

Everything here works in the thesis's own quantities: readings in g in the load-factor
convention, ``A = -f/g`` for the centre triad (+1 g on z in level flight, Eqs 4.3-4.4) and
``A_i = u_i . f / g`` for the arc sensors, whose sensing axes point radially inwards (sensor 7
of each arc reads +1 g level, Eqs 3.1 and 3.5).  Angles in radians.

Measurement model (the physically consistent form of Eqs 3.12 and 3.20; the thesis prints a
minus sign in front of the rate bracket, findings.md section 1)::

    A_z,i = A_x,cg sin th_i + A_z,cg cos th_i + (r_d/g)[p^2 cos^2 th_i + q^2 + r^2 sin^2 th_i
                                                    - 2 p r sin th_i cos th_i]
    A_y,i = A_y,cg cos ph_i + A_z,cg sin ph_i + (r_d/g)[p^2 + q^2 sin^2 ph_i + r^2 cos^2 ph_i
                                                    - 2 q r sin ph_i cos ph_i]

and the split of the centre readings into imposed load and gravity (Eqs 3.13, 4.3-4.4,
4.13-4.14)::

    A_x,cg = A_x,imp/g - sin th,  A_y,cg = A_y,imp/g + cos th sin ph,
    A_z,cg = A_z,imp/g + cos th cos ph.

The algorithms take a **reference ("previous") attitude** as an explicit input:

* ``reference="truth"``: the simulator's true attitude at the current sample, which is what
  reproduces the thesis's Tables 4.3/4.4 (errors at round-off).  Every output computed this way
  carries the label ``TRUTH-FED``.
* ``reference="truth-previous"``: the true attitude one sample earlier (what Section 4.2.1
  describes in words); also labelled ``TRUTH-FED``.
* ``reference="estimate"``: the algorithm's own previous output (closed loop, honest).

With the consistent equations, the signal-differencing pitch and roll *equal the reference
angles for any readings whatsoever* (noise included): the sensor terms cancel identically
(findings.md section 2; ``tests/test_thesis_array.py`` proves it with hypothesis).  In closed
loop the estimate therefore freezes at its initial value.  This is the thesis's result, stated
honestly; it is not a defect of the code.

Where several sensors give the same quantity (e.g. Eq 4.5 "for i = 2..12"), the per-sensor
values are averaged; the thesis does not say how it combined them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..attitude import quat_to_euler
from ..provenance import TRUTH_FED
from ..units import G0
from ..validation import as_array, choice, positive

__all__ = [
    "REFERENCES",
    "ArcReadings",
    "ArrayAttitude",
    "arc_readings_from_log",
    "array_attitude",
    "imposed_loading",
    "mean_last",
    "present_angles",
    "pure_rotation_readings",
    "static_attitude",
    "thesis_observation",
]

REFERENCES = ("truth", "truth-previous", "estimate")
METHODS = ("signal-differencing", "rate-gyro", "pure-rotation")


@dataclass(frozen=True)
class ArcReadings:
    """Arc and centre readings in the thesis's convention (g), batch first.

    ``lon`` (B, N, n_lon) longitudinal arc ``A_z,i``; ``lat`` (B, N, n_lat) transverse arc
    ``A_y,i``; ``cg`` (B, N, 3) centre triad ``A_cg = -f/g``; ``theta_i`` (n_lon,) and ``phi_i``
    (n_lat,) arc angles (rad, Tables D.1/D.2); ``radius`` r_d (m); ``g`` (m/s^2) the unit.
    """

    lon: np.ndarray
    lat: np.ndarray
    cg: np.ndarray
    theta_i: np.ndarray
    phi_i: np.ndarray
    radius: float
    g: float = G0

    def __post_init__(self) -> None:
        lon = as_array("lon", self.lon, ndim=3)
        lat = as_array("lat", self.lat, ndim=3)
        cg = as_array("cg", self.cg, trailing=(3,), ndim=3)
        if lon.shape[:2] != cg.shape[:2] or lat.shape[:2] != cg.shape[:2]:
            raise ValueError(
                f"ArcReadings arrays must share (B, N): lon {lon.shape}, lat {lat.shape}, "
                f"cg {cg.shape}"
            )
        for name, arr, angles in (("lon", lon, self.theta_i), ("lat", lat, self.phi_i)):
            if arr.shape[2] != np.size(angles):
                raise ValueError(
                    f"ArcReadings '{name}' has {arr.shape[2]} sensors but "
                    f"{np.size(angles)} arc angles"
                )
            if arr.shape[2] < 3 or arr.shape[2] % 2 == 0:
                raise ValueError(
                    f"ArcReadings '{name}' needs an odd number (>= 3) of sensors so that "
                    f"mirror pairs and a centre sensor exist; got {arr.shape[2]}"
                )
        positive("radius", self.radius, unit="m")


def arc_readings_from_log(log: Any) -> ArcReadings:
    """Convert a :class:`~dualarc.sensors.log.SensorLog` (SI, ``u . f``) to thesis units."""
    geom = getattr(log, "geometry", None)
    if geom is None or getattr(log, "array", None) is None:
        raise ValueError(
            "argument 'log' has no array readings: the thesis algorithms need both arcs"
        )
    groups = geom.groups
    for name in ("longitudinal", "transverse"):
        if name not in groups:
            raise ValueError(f"argument 'log' geometry has no '{name}' arc group")
    lon_idx = list(groups["longitudinal"])
    lat_idx = list(groups["transverse"])
    arr = np.asarray(log.array, dtype=float)
    return ArcReadings(
        lon=arr[..., lon_idx] / G0,
        lat=arr[..., lat_idx] / G0,
        cg=-np.asarray(log.accel, dtype=float) / G0,
        theta_i=np.asarray(geom.arc_angles["longitudinal"], dtype=float),
        phi_i=np.asarray(geom.arc_angles["transverse"], dtype=float),
        radius=float(geom.radius),
    )


def _rate_bracket_lon(rates, th, rd, g):
    p, q, r = rates[..., 0:1], rates[..., 1:2], rates[..., 2:3]
    s, c = np.sin(th), np.cos(th)
    return rd / g * (p * p * c * c + q * q + r * r * s * s - 2.0 * p * r * s * c)


def _rate_bracket_lat(rates, ph, rd, g):
    p, q, r = rates[..., 0:1], rates[..., 1:2], rates[..., 2:3]
    s, c = np.sin(ph), np.cos(ph)
    return rd / g * (p * p + q * q * s * s + r * r * c * c - 2.0 * q * r * s * c)


def _sd_bracket(readings, first_coef, second_coef, cg_first, cg_second):
    """Signal differencing (Eqs 4.26-4.29, 4.35-4.38 in consistent form).

    For mirror pairs (i, n+1-i) the sum removes the antisymmetric rate term and the difference
    removes the symmetric one; recombined, the rate bracket of sensor i is
    ``R_i = B_i + A_i`` with ``B_i = (S - 2 cg_second c2_i)/2`` and
    ``A_i = (D' - 2 cg_first c1_i)/2`` for the left-half sensor, where ``S``/``D'`` are the
    pair's sum and (i minus mirror) difference.  Returns R for every sensor (the centre
    sensor, having no mirror, gets NaN).
    """
    n = readings.shape[-1]
    half = n // 2
    left = np.arange(half)
    right = n - 1 - left
    a_l = readings[..., left]
    a_r = readings[..., right]
    total = a_l + a_r
    diff = a_l - a_r
    sym = 0.5 * (total - 2.0 * cg_second[..., None] * second_coef[left])
    anti = 0.5 * (diff - 2.0 * cg_first[..., None] * first_coef[left])
    rb = np.full(readings.shape, np.nan)
    rb[..., left] = sym + anti
    rb[..., right] = sym - anti
    return rb


def mean_last(a: np.ndarray) -> np.ndarray:
    """Mean over the last axis (the sensors), summed in sensor order: the same bits for a run
    whatever the batch around it (numpy's reduction order depends on the array's shape)."""
    total = a[..., 0].copy()
    for j in range(1, a.shape[-1]):
        total += a[..., j]
    return total / a.shape[-1]


def imposed_loading(
    readings: ArcReadings,
    theta_ref,
    phi_ref,
    *,
    method: str = "signal-differencing",
    rates=None,
) -> dict[str, np.ndarray]:
    """Imposed loads (in g) from the arcs given a reference attitude.

    ``method``:

    * ``"rate-gyro"``: Eqs 4.5-4.6 and 4.15-4.16 with the rate brackets from the gyro ``rates``
      (B, N, 3) rad/s (4.5's ``A_z,cg`` read as ``A_x,cg`` and 4.6's transverse bracket replaced
      by the longitudinal one, findings.md section 1);
    * ``"signal-differencing"``: Eqs 4.30-4.31 and 4.39-4.40 with the brackets from mirror
      pairs (Eqs 4.27, 4.29, 4.36, 4.38), g applied once, 4.31's ``A_x,cg cos th_i`` read as
      ``A_z,cg cos th_i``;
    * ``"pure-rotation"``: Eqs 4.7-4.8 and 4.18-4.19: the bracket approximated by the rate
      magnitude seen by sensor 7 of each arc, ``A_7 - A_z,cg = (r_d/g)(p^2 + q^2)`` (the printed
      ``A_z,cg - A_z,7`` has the wrong sign and is not a function of ``q^2`` alone).

    ``theta_ref``/``phi_ref`` broadcast against (B, N).  Returns ``x, z`` (longitudinal arc) and
    ``y, z_t`` (transverse arc) imposed loads ``A_imp/g``, each (B, N), averaged over the
    sensors the thesis lists (longitudinal z: 2..n-1; x: all but the centre; transverse z:
    2..n-1; y: all but the centre).
    """
    method = choice("method", method, METHODS)
    ax = readings.cg[..., 0]
    th = np.broadcast_to(np.asarray(theta_ref, dtype=float), ax.shape)
    ph = np.broadcast_to(np.asarray(phi_ref, dtype=float), ax.shape)
    r_lon, r_lat = _brackets(readings, method, rates)
    return _arc_loads(readings, r_lon, r_lat, th, ph, method == "signal-differencing")


def _brackets(readings: ArcReadings, method: str, rates: Any
              ) -> tuple[np.ndarray, np.ndarray]:
    """The rate brackets ``R_i`` of the longitudinal and transverse arcs' sensors by
    ``method`` (see :func:`imposed_loading`)."""
    lon, lat, cg = readings.lon, readings.lat, readings.cg
    th_i, ph_i = readings.theta_i, readings.phi_i
    ax, ay, az = cg[..., 0], cg[..., 1], cg[..., 2]
    if method == "rate-gyro":
        if rates is None:
            raise ValueError("argument 'rates' (gyro, rad/s) is required for method='rate-gyro'")
        w = as_array("rates", rates, trailing=(3,))
        return (_rate_bracket_lon(w, th_i, readings.radius, readings.g),
                _rate_bracket_lat(w, ph_i, readings.radius, readings.g))
    if method == "signal-differencing":
        for name, arr in (("lon", lon), ("lat", lat)):
            if arr.shape[-1] < 5:
                raise ValueError(
                    f"signal differencing needs at least 5 sensors per arc (mirror pairs off "
                    f"the arc's ends and centre); the '{name}' arc has {arr.shape[-1]}"
                )
        return (_sd_bracket(lon, np.sin(th_i), np.cos(th_i), ax, az),
                _sd_bracket(lat, np.cos(ph_i), np.sin(ph_i), ay, az))
    n_lon, n_lat = lon.shape[-1], lat.shape[-1]
    return (np.broadcast_to((lon[..., n_lon // 2] - az)[..., None], lon.shape),
            np.broadcast_to((lat[..., n_lat // 2] - az)[..., None], lat.shape))


def _arc_loads(readings: ArcReadings, r_lon: np.ndarray, r_lat: np.ndarray, th: np.ndarray,
               ph: np.ndarray, differencing: bool) -> dict[str, np.ndarray]:
    """Eqs 4.5-4.6 and 4.15-4.16: the imposed loads of both arcs given their rate brackets
    and the reference pitch ``th`` and roll ``ph`` (B, N), averaged over the sensors the
    thesis lists (without the centre one too for signal differencing)."""
    lon, lat, cg = readings.lon, readings.lat, readings.cg
    th_i, ph_i = readings.theta_i, readings.phi_i
    st, ct = np.sin(th_i), np.cos(th_i)
    sp, cp = np.sin(ph_i), np.cos(ph_i)
    ax, ay, az = cg[..., 0], cg[..., 1], cg[..., 2]
    n_lon, n_lat = lon.shape[-1], lat.shape[-1]
    not_centre_lon = np.arange(n_lon) != n_lon // 2
    not_centre_lat = np.arange(n_lat) != n_lat // 2
    inner_lon = (np.arange(n_lon) > 0) & (np.arange(n_lon) < n_lon - 1)
    inner_lat = (np.arange(n_lat) > 0) & (np.arange(n_lat) < n_lat - 1)
    if differencing:
        inner_lon = inner_lon & not_centre_lon
        inner_lat = inner_lat & not_centre_lat
    g_x = -np.sin(th)
    g_y = np.cos(th) * np.sin(ph)
    g_z = np.cos(th) * np.cos(ph)
    # Eq 4.5: A_z,imp/g = [A_z,i - A_x,cg sin th_i - R_i]/cos th_i - cos th cos ph
    z_lon = (lon - ax[..., None] * st - r_lon)[..., inner_lon] / ct[inner_lon]
    z_lon = mean_last(z_lon) - g_z
    # Eq 4.6: A_x,imp/g = [A_z,i - A_z,cg cos th_i - R_i]/sin th_i + sin th
    x_lon = (lon - az[..., None] * ct - r_lon)[..., not_centre_lon] / st[not_centre_lon]
    x_lon = mean_last(x_lon) - g_x
    # Eq 4.15: A_y,imp/g = [A_y,i - A_z,cg sin ph_i - R_i]/cos ph_i - cos th sin ph
    y_lat = (lat - az[..., None] * sp - r_lat)[..., not_centre_lat] / cp[not_centre_lat]
    y_lat = mean_last(y_lat) - g_y
    # Eq 4.16: A_z,imp/g = [A_y,i - A_y,cg cos ph_i - R_i]/sin ph_i - cos th cos ph
    z_lat = (lat - ay[..., None] * cp - r_lat)[..., inner_lat] / sp[inner_lat]
    z_lat = mean_last(z_lat) - g_z
    return {"x": x_lon, "z": z_lon, "y": y_lat, "z_t": z_lat}


def present_angles(readings: ArcReadings, loads: dict[str, np.ndarray], phi_ref: Any,
                   pitch_formula: str) -> tuple[np.ndarray, np.ndarray]:
    """Pitch and roll (rad) from the centre readings less the imposed ``loads``
    (:func:`imposed_loading`): pitch by Eq 4.9 in consistent form (``pitch_formula="atan"``,
    with the reference roll ``phi_ref``) or Eq 4.10 (``"asin"``), roll by Eq 4.20."""
    ax, ay, az = readings.cg[..., 0], readings.cg[..., 1], readings.cg[..., 2]
    gx = ax - loads["x"]  # = -sin th
    if pitch_formula == "asin":
        # Eq 4.10
        pitch = np.arcsin(np.clip(-gx, -1.0, 1.0))
    else:
        # Eq 4.9 in consistent form: atan2(sin th, cos th) with cos th = (A_z,cg - A_z,imp)/cos ph
        cphi = np.cos(np.broadcast_to(np.asarray(phi_ref, dtype=float), ax.shape))
        pitch = np.arctan2(-gx, (az - loads["z"]) / cphi)
    # Eq 4.20: phi = atan2(A_y,cg - A_y,imp, A_z,cg - A_z,imp)
    roll = np.arctan2(ay - loads["y"], az - loads["z_t"])
    return pitch, roll


@dataclass(frozen=True)
class ArrayAttitude:
    """Pitch and roll from the array (rad, (B, N)) with the imposed loads that produced them.

    ``label`` starts with ``TRUTH-FED`` whenever the reference attitude came from the truth.
    """

    pitch: np.ndarray
    roll: np.ndarray
    loads: dict[str, np.ndarray]
    method: str
    reference: str
    label: str
    metadata: dict[str, Any] = field(default_factory=dict)


def array_attitude(
    readings: ArcReadings,
    *,
    method: str = "signal-differencing",
    reference: str = "truth",
    true_euler=None,
    rates=None,
    initial=(0.0, 0.0),
    pitch_formula: str = "atan",
) -> ArrayAttitude:
    """Array pitch and roll over a whole record (Eqs 4.9/4.10 and 4.20).

    ``reference`` in :data:`REFERENCES`; ``"truth"`` and ``"truth-previous"`` need
    ``true_euler`` (B, N, 3) rad.  ``"estimate"`` runs the loop sample by sample, feeding each
    output back as the next reference, starting from ``initial`` = (pitch, roll) rad (the
    thesis starts its filter at zero, Section 3.4.1).
    """
    method = choice("method", method, METHODS)
    reference = choice("reference", reference, REFERENCES)
    pitch_formula = choice("pitch_formula", pitch_formula, ("atan", "asin"))
    shape = readings.cg.shape[:2]
    if reference in ("truth", "truth-previous"):
        if true_euler is None:
            raise ValueError(f"argument 'true_euler' is required for reference='{reference}'")
        eul = as_array("true_euler", true_euler, trailing=(3,), ndim=3)
        if eul.shape[:2] != shape:
            raise ValueError(
                f"argument 'true_euler' must have shape {(*shape, 3)}; got {eul.shape}"
            )
        th_ref, ph_ref = eul[..., 1], eul[..., 0]
        if reference == "truth-previous":
            th_ref = np.concatenate([th_ref[:, :1], th_ref[:, :-1]], axis=1)
            ph_ref = np.concatenate([ph_ref[:, :1], ph_ref[:, :-1]], axis=1)
        loads = imposed_loading(readings, th_ref, ph_ref, method=method, rates=rates)
        pitch, roll = present_angles(readings, loads, ph_ref, pitch_formula)
        label = f"{TRUTH_FED} array attitude ({method}, reference = {reference})"
    else:
        init = as_array("initial", initial, trailing=(2,))
        b, n = shape
        pitch = np.empty(shape)
        roll = np.empty(shape)
        loads = {k: np.empty(shape) for k in ("x", "z", "y", "z_t")}
        th_ref = np.broadcast_to(init[..., 0], (b,)).copy()
        ph_ref = np.broadcast_to(init[..., 1], (b,)).copy()
        w = None if rates is None else as_array("rates", rates, trailing=(3,), ndim=3)
        for k in range(n):
            sub = ArcReadings(readings.lon[:, k : k + 1], readings.lat[:, k : k + 1],
                              readings.cg[:, k : k + 1], readings.theta_i, readings.phi_i,
                              readings.radius, readings.g)
            lk = imposed_loading(sub, th_ref[:, None], ph_ref[:, None], method=method,
                                 rates=None if w is None else w[:, k : k + 1])
            pk, rk = present_angles(sub, lk, ph_ref[:, None], pitch_formula)
            pitch[:, k], roll[:, k] = pk[:, 0], rk[:, 0]
            for key in loads:
                loads[key][:, k] = lk[key][:, 0]
            th_ref, ph_ref = pitch[:, k], roll[:, k]
        label = f"array attitude ({method}, closed loop: reference = own previous estimate)"
    return ArrayAttitude(pitch, roll, loads, method, reference, label,
                         {"pitch_formula": pitch_formula})


def thesis_observation(log: Any, method: str, gravity: float = G0):
    """The thesis pipeline's observation for its MEKF: the array attitude fed the true attitude
    (as the thesis ran it), as the gravity direction in body axes (B, N, 3), with its label.
    What :class:`~dualarc.estimators.models.ThesisPipeline` feeds the one filter (here, below
    the filter, so that the models can import it)."""
    readings = arc_readings_from_log(log)
    truth = getattr(log, "truth", {}) or {}
    if "euler" in truth:
        euler = np.asarray(truth["euler"], dtype=float)
    elif getattr(log, "reference_quaternion", None) is not None:
        euler = quat_to_euler(log.reference_quaternion)
    else:
        raise ValueError("the thesis pipeline with thesis_reference='truth' needs the true "
                         "attitude (log.truth['euler'] or log.reference_quaternion)")
    att = array_attitude(readings, method=method, reference="truth", true_euler=euler,
                         rates=np.asarray(log.gyro, dtype=float))
    y = gravity * np.stack([-np.sin(att.pitch), np.sin(att.roll) * np.cos(att.pitch),
                            np.cos(att.roll) * np.cos(att.pitch)], axis=-1)
    return y, f"{TRUTH_FED} thesis pipeline: {att.label}"


def pure_rotation_readings(readings: ArcReadings, loads: dict[str, np.ndarray]):
    """Eqs 4.12 and 4.22: arc readings with the imposed loads removed (g), (B, N, n)."""
    st, ct = np.sin(readings.theta_i), np.cos(readings.theta_i)
    sp, cp = np.sin(readings.phi_i), np.cos(readings.phi_i)
    lon = readings.lon - loads["x"][..., None] * st - loads["z"][..., None] * ct
    lat = readings.lat - loads["y"][..., None] * cp - loads["z_t"][..., None] * sp
    return lon, lat


def static_attitude(readings: ArcReadings, *, method: str = "least-squares"):
    """Pitch and roll (rad, (B, N)) of a static device from the arcs alone (Section 3.2.3).

    * ``"thesis"``: Eqs 3.1-3.4 (pitch magnitude ``arccos(A_z,7)``, sign of ``A_z,1``) and
      Eqs 3.5-3.8 (roll ``arcsin(A_y,1)``, the sign following from ``A_y,1``), valid for
      ``|theta| <= 90 deg`` and ``|phi| <= 90 deg`` with the other angle zero;
    * ``"least-squares"``: fit ``A_z,i = cos th cos th_i - sin th sin th_i`` and
      ``A_y,i = sin ph cos ph_i + cos ph sin ph_i`` over every sensor of each arc (uses all the
      information; exact without noise).
    """
    method = choice("method", method, ("thesis", "least-squares"))
    lon, lat = readings.lon, readings.lat
    if method == "thesis":
        c7 = lon.shape[-1] // 2
        pitch = np.arccos(np.clip(lon[..., c7], -1.0, 1.0)) * np.sign(lon[..., 0])
        roll = np.arcsin(np.clip(lat[..., 0], -1.0, 1.0))
        return pitch, roll
    th_i, ph_i = readings.theta_i, readings.phi_i
    m_lon = np.stack([np.cos(th_i), -np.sin(th_i)], axis=1)  # [cos th, sin th]
    m_lat = np.stack([np.cos(ph_i), np.sin(ph_i)], axis=1)  # [sin ph, cos ph]
    sol_lon = lon @ np.linalg.pinv(m_lon).T
    sol_lat = lat @ np.linalg.pinv(m_lat).T
    pitch = np.arctan2(sol_lon[..., 1], sol_lon[..., 0])
    roll = np.arctan2(sol_lat[..., 0], sol_lat[..., 1])
    return pitch, roll
