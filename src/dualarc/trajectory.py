"""The truth record of a simulated flight: one object, documented shapes, batch-first.

A :class:`Trajectory` holds ``B`` runs of ``N`` samples on a common time grid.  Every array
has the batch axis first (``B`` may be 1).  Units are SI and radians; frames are body
(x forward, y right, z down) and NED; quaternions scalar-first, rotating body vectors into
NED (``docs/conventions.md``).

=====================  ===========  =======================================================
field                  shape        meaning
=====================  ===========  =======================================================
``time``               (N,)         s, from 0
``position_ned``       (B, N, 3)    m, CG position in NED (``-z`` is altitude)
``velocity_ned``       (B, N, 3)    m/s, inertial CG velocity in NED
``velocity_body``      (B, N, 3)    m/s, inertial CG velocity in body axes (u, v, w)
``quaternion``         (B, N, 4)    body-to-NED attitude, scalar first
``euler``              (B, N, 3)    rad, 3-2-1 Euler angles (phi, theta, psi)
``omega``              (B, N, 3)    rad/s, body rates (p, q, r)
``omega_dot``          (B, N, 3)    rad/s^2, body angular acceleration
``specific_force``     (B, N, 3)    m/s^2, specific force at the CG, body axes (f = a - g;
                                    level unaccelerated flight gives (0, 0, -9.81))
``acceleration_body``  (B, N, 3)    m/s^2, inertial acceleration of the CG, body axes
``airspeed``           (B, N)       m/s, true airspeed
``alpha``              (B, N)       rad, angle of attack (air-relative)
``beta``               (B, N)       rad, sideslip (air-relative)
``alpha_dot``          (B, N)       rad/s
``gust_velocity``      (B, N, 3)    m/s, body-axis gust velocity (u_g, v_g, w_g)
``gust_rates``         (B, N, 3)    rad/s, gust rates (p_g, q_g, r_g)
``controls``           (B, N, 5)    elevator, aileron, rudder, flap (rad), thrust (N)
``commands``           (B, N, 4)    pitch-rate, roll-rate (rad/s), airspeed (m/s), bank (rad)
``metadata``           dict         scenario, seeds, dt, aircraft, density model, ...
=====================  ===========  =======================================================

Records are saved to and loaded from NumPy's ``.npz`` format (:meth:`Trajectory.save`,
:meth:`Trajectory.load`), with the metadata stored as a JSON string.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["BATCH_FIELDS", "CONTROL_NAMES", "Trajectory"]

CONTROL_NAMES = ("elevator", "aileron", "rudder", "flap", "thrust")

#: The batch-first array fields of a :class:`Trajectory` (all but ``time`` and ``metadata``)
#: and their trailing shapes after ``(B, N)``.
BATCH_FIELDS: dict[str, tuple[int, ...]] = {
    "position_ned": (3,),
    "velocity_ned": (3,),
    "velocity_body": (3,),
    "quaternion": (4,),
    "euler": (3,),
    "omega": (3,),
    "omega_dot": (3,),
    "specific_force": (3,),
    "acceleration_body": (3,),
    "airspeed": (),
    "alpha": (),
    "beta": (),
    "alpha_dot": (),
    "gust_velocity": (3,),
    "gust_rates": (3,),
    "controls": (5,),
    "commands": (4,),
}


@dataclass(frozen=True)
class Trajectory:
    """Truth record of ``B`` simulated runs on one time grid (see the module docstring)."""

    time: np.ndarray
    position_ned: np.ndarray
    velocity_ned: np.ndarray
    velocity_body: np.ndarray
    quaternion: np.ndarray
    euler: np.ndarray
    omega: np.ndarray
    omega_dot: np.ndarray
    specific_force: np.ndarray
    acceleration_body: np.ndarray
    airspeed: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray
    alpha_dot: np.ndarray
    gust_velocity: np.ndarray
    gust_rates: np.ndarray
    controls: np.ndarray
    commands: np.ndarray
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        t = np.asarray(self.time)
        if t.ndim != 1 or t.size < 1:
            raise ValueError(f"Trajectory 'time' must be a 1-D array; got shape {t.shape}")
        if t.size > 1 and not np.all(np.diff(t) > 0):
            raise ValueError("Trajectory 'time' must be strictly increasing")
        n = t.size
        b = None
        for name, trail in BATCH_FIELDS.items():
            arr = np.asarray(getattr(self, name))
            want_nd = 2 + len(trail)
            if arr.ndim != want_nd or arr.shape[1] != n or tuple(arr.shape[2:]) != trail:
                want = "(B, N" + "".join(f", {d}" for d in trail) + ")"
                raise ValueError(
                    f"Trajectory field '{name}' must have shape {want} with N={n}; "
                    f"got {arr.shape}"
                )
            if b is None:
                b = arr.shape[0]
            elif arr.shape[0] != b:
                raise ValueError(
                    f"Trajectory field '{name}' has batch size {arr.shape[0]}, expected {b}"
                )

    @property
    def n_runs(self) -> int:
        """Number of runs ``B``."""
        return int(self.quaternion.shape[0])

    @property
    def n_samples(self) -> int:
        """Number of samples ``N``."""
        return int(self.time.size)

    @property
    def dt(self) -> float:
        """Sample interval (s)."""
        return float(self.time[1] - self.time[0]) if self.time.size > 1 else 0.0

    @property
    def load_factor(self) -> np.ndarray:
        """Normal load factor ``n_z = -f_z / g0`` (g), shape (B, N): +1 in level flight."""
        from .units import G0

        return -self.specific_force[..., 2] / G0

    def run(self, index: int) -> Trajectory:
        """The single run ``index`` as a Trajectory with ``B = 1``."""
        if not -self.n_runs <= index < self.n_runs:
            raise IndexError(f"run index {index} out of range for {self.n_runs} run(s)")
        sl = slice(index, index + 1 if index != -1 else None)
        kw = {name: getattr(self, name)[sl] for name in BATCH_FIELDS}
        return Trajectory(time=self.time, metadata=dict(self.metadata), **kw)

    def repeat_run(self, runs: int, run: int = 0) -> Trajectory:
        """The run ``run`` repeated ``runs`` times (``B = runs``): one flight for a Monte Carlo
        over the sensors' noise."""
        one = self.run(run)
        kw = {name: np.repeat(getattr(one, name), runs, axis=0) for name in BATCH_FIELDS}
        return Trajectory(time=one.time, metadata=dict(one.metadata), **kw)

    def save(self, path: str | Path) -> Path:
        """Write the record to ``path`` (``.npz``, compressed).  Returns the path written."""
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_suffix(".npz")
        arrays = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "metadata"}
        np.savez_compressed(
            path, **arrays, metadata=np.array(json.dumps(self.metadata, default=_json_default))
        )
        return path

    @classmethod
    def load(cls, path: str | Path) -> Trajectory:
        """Read a record written by :meth:`save`."""
        path = Path(path)
        if not path.exists():
            raise FileNotFoundError(f"trajectory file not found: {path}")
        with np.load(path, allow_pickle=False) as data:
            missing = [f.name for f in fields(cls) if f.name not in data.files]
            if missing:
                raise ValueError(f"{path} is not a dualarc trajectory: missing {missing}")
            kw = {f.name: np.array(data[f.name]) for f in fields(cls) if f.name != "metadata"}
            meta = json.loads(str(data["metadata"]))
        return cls(metadata=meta, **kw)


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    return str(obj)
