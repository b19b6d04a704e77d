r"""Geometry of rigidly mounted single-axis accelerometers and their exact readings.

Measurement model
-----------------
An accelerometer at body position ``r_i`` (m, body axes, relative to the centre of gravity)
with unit sensing axis ``u_i`` reads (thesis Appendix D.3, misprints corrected:
docs/thesis-deviations.md)::

    y_i = u_i . ( f_cg + wdot x r_i + w x (w x r_i) )            [m/s^2]

with ``f_cg = a_cg - g`` the specific force at the CG in body axes (level, unaccelerated flight:
``(0, 0, -9.81)``), ``w`` the body rate and ``wdot`` its derivative.  Sensor noise and the other
errors are added by :mod:`dualarc.sensors.errors`; this module is the noise-free geometry.
:meth:`AccelerometerArray.readings` evaluates the formula without a Python loop as

    y = f.U^T + wdot.(r x u)^T + (w.r)(w.u) - |w|^2 (r.u)

for every leading (batch, time) axis at once.

The thesis's dual-arc device (Section 3.2, Appendix D): :func:`thesis_array`
--------------------------------------------------------------------------
The device centre is taken at the CG (the thesis's assumption).  ``r_d = 3 in = 0.0762 m``.

* **Longitudinal arc** (names ``lon01`` .. ``lon13``), in the body x-z plane:
  ``r_i = r_d (sin th_i, 0, cos th_i)``, ``th_i`` from -90 to +90 deg in 15 deg steps, measured
  from body +z (down) and positive towards +x (forward); ``lon07`` (``th = 0``) sits directly
  below the CG.  Table D.1 lists these offsets; its radian column has the wrong sign for
  sensors 8-13 (it prints ``-0.26180 .. -1.5708`` where the degree column has +15 .. +90):
  the degree column is used.
* **Transverse arc** (names ``lat01`` .. ``lat13``), in the body y-z plane:
  ``r_i = r_d (0, cos ph_i, sin ph_i)``, ``ph_i`` from 0 to 180 deg (Table D.2), measured from
  body +y (right wing) towards +z (down); ``lat07`` (``ph = 90 deg``) sits below the CG.
* **Centre triad** (names ``cx``, ``cy``, ``cz``), at the origin, sensing axes ``+x, +y, +z``.

Sign convention of the sensing axes (important)
~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~
* Every **arc** sensor is radial and points **inward**: ``u_i = -e_i`` with ``e_i = r_i / r_d``
  the outward radial unit vector.  Then ``u_i . f_cg = g (e_i . A_cg)`` and the output in m/s^2
  equals ``g`` times the thesis's reading ``A_{z,i}`` (longitudinal) or ``A_{y,i}`` (transverse):
  in level flight ``lon07`` reads ``+1 g`` (Eq 3.1: ``g cos th_i``) and the transverse arc
  reads ``g sin ph_i`` (Eq 3.5).
* The **centre** sensors follow the usual IMU convention (axes ``+x, +y, +z``): level flight
  reads ``(0, 0, -g)``.  The thesis's ``A_{x,cg}, A_{y,cg}, A_{z,cg}`` are the load-factor
  convention ``A_cg = -f_cg / g`` (+1 g level); algorithm code converts.

Thesis arc equations, corrected
~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~
For a radial sensor ``wdot x r_i`` is perpendicular to ``u_i`` and drops out exactly, and the
centripetal term is ``-r_d (|w|^2 - (w.e_i)^2)`` along ``e_i``.  In g with ``A_cg = -f/g``::

    A_{z,i} = A_{x,cg} sin th_i + A_{z,cg} cos th_i
              + (r_d/g) [r^2 sin^2 th_i - 2 p r cos th_i sin th_i + p^2 cos^2 th_i + q^2]   (3.12)
    A_{y,i} = A_{y,cg} cos ph_i + A_{z,cg} sin ph_i
              + (r_d/g) [p^2 + r^2 cos^2 ph_i + q^2 sin^2 ph_i - 2 q r sin ph_i cos ph_i]   (3.20)

The thesis prints a minus sign in front of both brackets (Eqs 3.12, 3.20, 4.1, 4.2): gravity and
centripetal acceleration add at the bottom of a spinning arc, so the plus sign is the physical
one (``tests/test_sensors_array.py`` checks both forms against the vector formula).
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np

from ..units import DEG, INCH
from ..validation import as_array, describe, positive

if TYPE_CHECKING:  # pragma: no cover
    from ..trajectory import Trajectory

__all__ = ["AccelerometerArray", "array_readings", "thesis_array"]

#: Tolerance on the unit norm of a sensing axis.
AXIS_NORM_TOL = 1e-9

_NAME_RE = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")


def _frozen(arr: np.ndarray) -> np.ndarray:
    out = np.array(arr, dtype=float, copy=True)
    out.flags.writeable = False
    return out


def _checked_axes(axes: Any, m: int, shape: tuple[int, ...]) -> np.ndarray:
    """The sensing axes (M, 3), checked: the shape of the positions, unit norm."""
    ax = as_array("axes", axes, trailing=(3,), ndim=2)
    if ax.shape != shape:
        raise ValueError(
            f"argument 'axes' must have the shape of 'positions' ({m}, 3); got {ax.shape}"
        )
    norms = np.linalg.norm(ax, axis=1)
    bad = np.flatnonzero(np.abs(norms - 1.0) > AXIS_NORM_TOL)
    if bad.size:
        raise ValueError(
            f"argument 'axes' must hold unit vectors (norm 1 to {AXIS_NORM_TOL:g}); "
            f"sensor(s) {bad.tolist()[:8]} have norm(s) {norms[bad][:8].tolist()}"
        )
    return ax


def _checked_names(names: Any, m: int) -> tuple[str, ...]:
    """The ``m`` sensor names, checked: identifiers, unique."""
    if isinstance(names, str) or not isinstance(names, Iterable):
        raise TypeError(
            f"argument 'names' must be a sequence of {m} strings; got {describe(names)}"
        )
    names = tuple(names)
    if len(names) != m:
        raise ValueError(
            f"argument 'names' must hold {m} names (one per sensor); got {len(names)}"
        )
    for nm in names:
        if not isinstance(nm, str) or not _NAME_RE.match(nm):
            raise ValueError(
                "argument 'names' must hold identifiers (a letter, then letters, digits or "
                f"underscores); got {nm!r}"
            )
    if len(set(names)) != m:
        dup = sorted({nm for nm in names if names.count(nm) > 1})
        raise ValueError(f"argument 'names' must be unique; repeated: {dup}")
    return names


def _checked_groups(groups: Any, m: int) -> dict[str, tuple[int, ...]]:
    """The named index groups, checked: non-empty names, distinct indices in ``0..m-1``."""
    if not isinstance(groups, Mapping):
        raise TypeError(f"argument 'groups' must be a mapping; got {describe(groups)}")
    out: dict[str, tuple[int, ...]] = {}
    for gname, idx in groups.items():
        if not isinstance(gname, str) or not gname:
            raise ValueError(f"argument 'groups' keys must be non-empty strings; got {gname!r}")
        try:
            tup = tuple(int(i) for i in idx)
            if any(int(i) != i for i in idx):
                raise ValueError
        except (TypeError, ValueError) as exc:
            raise TypeError(
                f"argument 'groups[{gname!r}]' must be a sequence of sensor indices; "
                f"got {describe(idx)}"
            ) from exc
        if any(i < 0 or i >= m for i in tup) or len(set(tup)) != len(tup):
            raise ValueError(
                f"argument 'groups[{gname!r}]' must hold distinct indices in 0..{m - 1}; "
                f"got {tup}"
            )
        out[gname] = tup
    return out


def _checked_arc_angles(arc_angles: Any,
                        groups: dict[str, tuple[int, ...]]) -> dict[str, np.ndarray]:
    """The arc angles (read-only), checked: each names a group and holds one angle per
    sensor of it."""
    if not isinstance(arc_angles, Mapping):
        raise TypeError(
            f"argument 'arc_angles' must be a mapping; got {describe(arc_angles)}"
        )
    angles: dict[str, np.ndarray] = {}
    for gname, ang in arc_angles.items():
        if gname not in groups:
            raise ValueError(
                f"argument 'arc_angles' key {gname!r} must name a group "
                f"(groups: {sorted(groups)})"
            )
        a = as_array(f"arc_angles[{gname!r}]", ang, ndim=1)
        if a.size != len(groups[gname]):
            raise ValueError(
                f"argument 'arc_angles[{gname!r}]' must hold {len(groups[gname])} angles "
                f"(one per sensor of the group); got {a.size}"
            )
        angles[gname] = _frozen(a)
    return angles


@dataclass(frozen=True, eq=False)
class AccelerometerArray:
    """Any number ``M`` of single-axis accelerometers rigidly mounted on the body.

    Attributes
    ----------
    positions:
        ``(M, 3)`` m, body axes (x forward, y right, z down), relative to the CG.
    axes:
        ``(M, 3)`` unit sensing axes in body axes (unit norm to 1e-9, checked).
    names:
        ``M`` unique names (letters, digits, underscores; starting with a letter): they become
        CSV column names ``<name>_m_s2`` (``docs/sensor-log.md``).
    groups:
        Named index groups, e.g. ``{"longitudinal": (0, .., 12), "transverse": (13, .., 25),
        "centre": (26, 27, 28)}``.  Default: none.
    arc_angles:
        rad, one array per arc group aligned with that group's indices: the longitudinal
        ``theta_i`` (Table D.1, -90..90 deg from body z, positive towards +x) and the transverse
        ``phi_i`` (Table D.2, 0..180 deg from +y towards +z).  Default: none.
    radius:
        m, arc radius ``r_d`` where the array has one; ``None`` otherwise.

    The arrays are stored read-only.  Build the thesis's device with :func:`thesis_array`.
    """

    positions: np.ndarray
    axes: np.ndarray
    names: tuple[str, ...]
    groups: Mapping[str, tuple[int, ...]] = field(default_factory=dict)
    arc_angles: Mapping[str, np.ndarray] = field(default_factory=dict)
    radius: float | None = None

    def __post_init__(self) -> None:
        pos = as_array("positions", self.positions, trailing=(3,), ndim=2)
        m = pos.shape[0]
        if m < 1:
            raise ValueError("argument 'positions' must hold at least one sensor; got shape (0, 3)")
        ax = _checked_axes(self.axes, m, pos.shape)
        names = _checked_names(self.names, m)
        groups = _checked_groups(self.groups, m)
        angles = _checked_arc_angles(self.arc_angles, groups)
        radius = None if self.radius is None else positive("radius", self.radius, unit="m")

        pos, ax = _frozen(pos), _frozen(ax)
        object.__setattr__(self, "positions", pos)
        object.__setattr__(self, "axes", ax)
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "groups", MappingProxyType(groups))
        object.__setattr__(self, "arc_angles", MappingProxyType(angles))
        object.__setattr__(self, "radius", radius)
        # Precomputed terms of the projected formula: u.(wdot x r) = wdot.(r x u).
        object.__setattr__(self, "_cross", _frozen(np.cross(pos, ax)))
        object.__setattr__(self, "_dot", _frozen(np.einsum("mk,mk->m", pos, ax)))

    # ------------------------------------------------------------------ basic properties
    @property
    def M(self) -> int:
        """Number of sensors ``M``."""
        return int(self.positions.shape[0])

    def __len__(self) -> int:
        return self.M

    def __repr__(self) -> str:
        grp = ", ".join(f"{k}: {len(v)}" for k, v in self.groups.items()) or "none"
        rad = "None" if self.radius is None else f"{self.radius:g} m"
        return f"AccelerometerArray(M={self.M}, groups={{{grp}}}, radius={rad})"

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, AccelerometerArray):
            return NotImplemented
        return (
            self.names == other.names
            and np.array_equal(self.positions, other.positions)
            and np.array_equal(self.axes, other.axes)
            and dict(self.groups) == dict(other.groups)
            and self.arc_angles.keys() == other.arc_angles.keys()
            and all(np.array_equal(self.arc_angles[k], other.arc_angles[k])
                    for k in self.arc_angles)
            and self.radius == other.radius
        )

    __hash__ = None  # type: ignore[assignment]  # holds arrays

    def __reduce__(self):
        # picklable (process pools, Dask): rebuilt from its fields, exactly
        return (_rebuild, (np.array(self.positions), np.array(self.axes), tuple(self.names),
                           {k: tuple(v) for k, v in self.groups.items()},
                           {k: np.array(v) for k, v in self.arc_angles.items()}, self.radius))

    # ------------------------------------------------------------------ measurement
    def point_specific_force(self, specific_force, omega, omega_dot) -> np.ndarray:
        """Specific force vector at every sensor position, body axes, ``(..., M, 3)`` m/s^2.

        ``f_i = f_cg + wdot x r_i + w x (w x r_i)``; inputs ``(..., 3)`` (m/s^2, rad/s,
        rad/s^2), broadcast against each other.
        """
        f, w, wd = _inputs(specific_force, omega, omega_dot)
        r = self.positions
        wr = np.einsum("...k,mk->...m", w, r)  # w . r_i
        ww = np.einsum("...k,...k->...", w, w)[..., None, None]
        cross_wd_r = np.cross(wd[..., None, :], r)
        # w x (w x r) = w (w.r) - r |w|^2
        return f[..., None, :] + cross_wd_r + wr[..., None] * w[..., None, :] - ww * r

    def readings(self, specific_force, omega, omega_dot) -> np.ndarray:
        """Exact noise-free readings ``y_i = u_i . (f_cg + wdot x r_i + w x (w x r_i))``.

        Parameters
        ----------
        specific_force:
            ``(..., 3)`` m/s^2, specific force at the CG in body axes (level: ``(0, 0, -g)``).
        omega:
            ``(..., 3)`` rad/s, body rates ``(p, q, r)``.
        omega_dot:
            ``(..., 3)`` rad/s^2, body angular acceleration.

        The three inputs broadcast against each other.  Returns ``(..., M)`` m/s^2.
        """
        f, w, wd = _inputs(specific_force, omega, omega_dot)
        u, r = self.axes, self.positions
        return (
            np.einsum("...k,mk->...m", f, u)
            + np.einsum("...k,mk->...m", wd, self._cross)
            + np.einsum("...k,mk->...m", w, r) * np.einsum("...k,mk->...m", w, u)
            - np.einsum("...k,...k->...", w, w)[..., None] * self._dot
        )

    # ------------------------------------------------------------------ selection
    def indices(self, selector: str | int | Iterable[int | str]) -> tuple[int, ...]:
        """Sensor indices for a group name, a sensor name, an index or a sequence of those."""
        if isinstance(selector, str):
            if selector in self.groups:
                return self.groups[selector]
            if selector in self.names:
                return (self.names.index(selector),)
            raise ValueError(
                f"argument 'group_or_indices' must be a group ({', '.join(map(repr, self.groups))})"
                f" or a sensor name; got {selector!r}"
            )
        if isinstance(selector, (int, np.integer)) and not isinstance(selector, bool):
            items: list[int | str] = [int(selector)]
        elif isinstance(selector, Iterable):
            items = list(selector)
        else:
            raise TypeError(
                "argument 'group_or_indices' must be a group name, a sensor name, an index or a "
                f"sequence of them; got {describe(selector)}"
            )
        out: list[int] = []
        for it in items:
            if isinstance(it, str):
                if it not in self.names:
                    raise ValueError(
                        f"argument 'group_or_indices' names an unknown sensor {it!r} "
                        f"(sensors: {', '.join(self.names[:6])}, ...)"
                    )
                out.append(self.names.index(it))
            elif isinstance(it, (int, np.integer)) and not isinstance(it, bool):
                i = int(it)
                if not -self.M <= i < self.M:
                    raise ValueError(
                        f"argument 'group_or_indices' index {i} is out of range for M={self.M}"
                    )
                out.append(i % self.M)
            else:
                raise TypeError(
                    "argument 'group_or_indices' must hold sensor indices or names; "
                    f"got {describe(it)}"
                )
        if not out:
            raise ValueError("argument 'group_or_indices' selects no sensor")
        if len(set(out)) != len(out):
            raise ValueError(f"argument 'group_or_indices' repeats sensors: {out}")
        return tuple(out)

    def subset(self, group_or_indices: str | int | Iterable[int | str]) -> AccelerometerArray:
        """The array restricted to a group (by name) or to sensors (indices or names, in order).

        Groups and arc angles are carried over for the sensors kept (renumbered); groups left
        empty are dropped.
        """
        sel = self.indices(group_or_indices)
        new_index = {old: new for new, old in enumerate(sel)}
        groups: dict[str, tuple[int, ...]] = {}
        angles: dict[str, np.ndarray] = {}
        for gname, idx in self.groups.items():
            keep = [k for k, i in enumerate(idx) if i in new_index]
            if not keep:
                continue
            groups[gname] = tuple(new_index[idx[k]] for k in keep)
            if gname in self.arc_angles:
                angles[gname] = self.arc_angles[gname][keep]
        return AccelerometerArray(
            positions=self.positions[list(sel)],
            axes=self.axes[list(sel)],
            names=tuple(self.names[i] for i in sel),
            groups=groups,
            arc_angles=angles,
            radius=self.radius,
        )

    def centre_triad(self) -> tuple[int, int, int] | None:
        """Indices of sensors at the origin sensing ``+x, +y, +z`` (in that order), or ``None``.

        Found by geometry (position within 1e-12 m of the origin, axis within 1e-9 of the body
        axis), whatever the names.
        """
        at_origin = np.linalg.norm(self.positions, axis=1) <= 1e-12
        found = []
        for k in range(3):
            e = np.zeros(3)
            e[k] = 1.0
            hit = np.flatnonzero(at_origin & (np.abs(self.axes @ e - 1.0) <= AXIS_NORM_TOL))
            if hit.size == 0:
                return None
            found.append(int(hit[0]))
        return (found[0], found[1], found[2])

    # ------------------------------------------------------------------ serialisation
    def to_dict(self) -> dict[str, Any]:
        """JSON-ready description (SI: positions in m, angles in rad)."""
        return {
            "format": "dualarc.AccelerometerArray/1",
            "units": {"positions": "m, body axes from the CG", "axes": "unit vectors, body axes",
                      "arc_angles": "rad", "radius": "m"},
            "names": list(self.names),
            "positions": self.positions.tolist(),
            "axes": self.axes.tolist(),
            "groups": {k: list(v) for k, v in self.groups.items()},
            "arc_angles": {k: v.tolist() for k, v in self.arc_angles.items()},
            "radius": self.radius,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> AccelerometerArray:
        """Inverse of :meth:`to_dict`."""
        if not isinstance(data, Mapping):
            raise TypeError(f"argument 'data' must be a mapping; got {describe(data)}")
        missing = [k for k in ("names", "positions", "axes") if k not in data]
        if missing:
            raise ValueError(f"argument 'data' is not an accelerometer array: missing {missing}")
        return cls(
            positions=np.asarray(data["positions"], dtype=float).reshape(-1, 3),
            axes=np.asarray(data["axes"], dtype=float).reshape(-1, 3),
            names=tuple(data["names"]),
            groups={k: tuple(v) for k, v in data.get("groups", {}).items()},
            arc_angles={k: np.asarray(v, dtype=float)
                        for k, v in data.get("arc_angles", {}).items()},
            radius=data.get("radius"),
        )


def _rebuild(positions, axes, names, groups, arc_angles, radius) -> AccelerometerArray:
    return AccelerometerArray(positions=positions, axes=axes, names=names, groups=groups,
                              arc_angles=arc_angles, radius=radius)


def _inputs(specific_force, omega, omega_dot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    f = as_array("specific_force", specific_force, trailing=(3,))
    w = as_array("omega", omega, trailing=(3,))
    wd = as_array("omega_dot", omega_dot, trailing=(3,))
    try:
        return tuple(np.broadcast_arrays(f, w, wd))  # type: ignore[return-value]
    except ValueError as exc:
        raise ValueError(
            "arguments 'specific_force', 'omega' and 'omega_dot' must broadcast together; "
            f"got shapes {f.shape}, {w.shape}, {wd.shape}"
        ) from exc


def _count(name: str, value: Any, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(
            f"argument '{name}' must be an integer >= {minimum}; got {describe(value)}"
        )
    if value < minimum:
        raise ValueError(f"argument '{name}' must be an integer >= {minimum}; got {value}")
    return int(value)


def thesis_array(
    n_per_arc: int = 13,
    radius: float = 3 * INCH,
    *,
    longitudinal: bool = True,
    transverse: bool = True,
    centre: bool = True,
    plane_azimuth: float = 0.0,
) -> AccelerometerArray:
    """The thesis's dual-arc device (Section 3.2, Tables D.1/D.2), device centre at the CG.

    Parameters
    ----------
    n_per_arc:
        Sensors per arc (>= 2), equally spaced over 180 deg (13: 15 deg steps, the thesis's).
        Odd numbers keep a sensor on the body z axis.
    radius:
        Arc radius ``r_d``, m (default 3 in = 0.0762 m, the thesis's).
    longitudinal, transverse, centre:
        Which parts to build (any can be switched off; at least one must stay).
    plane_azimuth:
        Rotation (rad) of both arc planes about body z (default 0: the thesis's x-z and y-z
        planes; pi/4 puts them on the diagonals).  The centre triad stays on the body axes.
        The thesis's arc algorithms assume the default planes; the least-squares force and
        the design analysis use any geometry.

    Sensor order: longitudinal arc (``lon01``.. , ``th`` = -90..90 deg), transverse arc
    (``lat01``.., ``ph`` = 0..180 deg), centre triad (``cx``, ``cy``, ``cz``).  Arc sensing
    axes point radially inward (see the module docstring); groups ``"longitudinal"``,
    ``"transverse"``, ``"centre"`` with ``arc_angles`` for the two arcs.
    """
    n = _count("n_per_arc", n_per_arc, 2)
    rd = positive("radius", radius, unit="m")
    rot = _azimuth_rotation(plane_azimuth)
    if not (longitudinal or transverse or centre):
        raise ValueError(
            "arguments 'longitudinal', 'transverse' and 'centre' must not all be False; "
            "the array would be empty"
        )
    parts = []
    if longitudinal:
        th = np.linspace(-90.0, 90.0, n) * DEG
        parts.append(("longitudinal", "lon", np.stack([np.sin(th), np.zeros(n), np.cos(th)],
                                                      axis=1), th))
    if transverse:
        ph = np.linspace(0.0, 180.0, n) * DEG
        parts.append(("transverse", "lat", np.stack([np.zeros(n), np.cos(ph), np.sin(ph)],
                                                    axis=1), ph))
    return _dual_arc(parts, rd, rot, centre, width=max(2, len(str(n))))


def _azimuth_rotation(plane_azimuth: float) -> np.ndarray:
    """The rotation (3, 3) about body z by ``plane_azimuth`` (rad, checked finite)."""
    az = float(plane_azimuth)
    if not np.isfinite(az):
        raise ValueError(f"argument 'plane_azimuth' must be finite (rad); got {plane_azimuth!r}")
    c_az, s_az = np.cos(az), np.sin(az)
    return np.array([[c_az, -s_az, 0.0], [s_az, c_az, 0.0], [0.0, 0.0, 1.0]])


def _dual_arc(arcs: list[tuple[str, str, np.ndarray, np.ndarray]], rd: float, rot: np.ndarray,
              centre: bool, width: int) -> AccelerometerArray:
    """The array of the ``arcs`` (group, name prefix, outward radial unit vectors (n, 3) in
    the thesis's planes, angles), rotated by ``rot``, at radius ``rd``, sensing radially
    inward, and (``centre``) the centre triad; names numbered with ``width`` digits."""
    pos: list[np.ndarray] = []
    ax: list[np.ndarray] = []
    names: list[str] = []
    groups: dict[str, tuple[int, ...]] = {}
    angles: dict[str, np.ndarray] = {}
    for group, prefix, e, ang in arcs:
        e = e @ rot.T
        start = len(names)
        pos.append(rd * e)
        ax.append(-e)  # radially inward
        names.extend(f"{prefix}{k + 1:0{width}d}" for k in range(e.shape[0]))
        groups[group] = tuple(range(start, start + e.shape[0]))
        angles[group] = ang
    if centre:
        start = len(names)
        pos.append(np.zeros((3, 3)))
        ax.append(np.eye(3))
        names.extend(["cx", "cy", "cz"])
        groups["centre"] = (start, start + 1, start + 2)
    axes = np.concatenate(ax)
    # Exact unit norm (cos/sin pairs are unit to round-off, well inside the 1e-9 check).
    axes = axes / np.linalg.norm(axes, axis=1, keepdims=True)
    return AccelerometerArray(
        positions=np.concatenate(pos),
        axes=axes,
        names=tuple(names),
        groups=groups,
        arc_angles=angles,
        radius=rd if arcs else None,
    )


def array_readings(array: AccelerometerArray, traj: Trajectory) -> np.ndarray:
    """Noise-free readings of ``array`` along a :class:`~dualarc.trajectory.Trajectory`.

    Returns ``(B, N, M)`` m/s^2 from the record's ``specific_force``, ``omega`` and
    ``omega_dot`` (body axes, at the sample times).
    """
    if not isinstance(array, AccelerometerArray):
        raise TypeError(f"argument 'array' must be an AccelerometerArray; got {describe(array)}")
    return array.readings(traj.specific_force, traj.omega, traj.omega_dot)
