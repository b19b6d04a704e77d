"""Inertial velocity and position from attitude and the centre accelerometers (Section 4.6).

Body-axis velocity from the consistent form of Eqs 4.42-4.44 (3.54-3.56)::

    u_dot = f_x - g sin th          + r v - q w
    v_dot = f_y + g sin ph cos th   + p w - r u
    w_dot = f_z + g cos ph cos th   + q u - p v

with ``f`` the centre-accelerometer specific force (m/s^2, body axes).  As printed, Eqs 4.42-4.44
divide the accelerometer term by the mass, Eq 4.43 has the opposite sign on ``A_y,cg`` and
drops ``cos th`` (thesis-deviations.md).  The NED velocity follows from Eq 3.57 (the Eq 2.18
body-to-NED matrix) and is integrated once for position.

Yaw is not estimated by the thesis's filters: :func:`dead_reckon` takes it as an input, or
integrates the gyro's Euler-rate (Eq 2.22) from an initial heading.

Integration: Heun's method (trapezoidal) on the samples, with the inputs linear between
samples; second order in the sample interval.  ``integrator="euler"`` (forward Euler for the
velocity, the position and the integrated yaw; first order) is offered for the search of how
the thesis ran (``ThesisHypotheses.dr_integrator``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..attitude import euler_to_dcm
from ..units import G0
from ..validation import as_array, choice, describe

__all__ = ["DeadReckoning", "DeadReckoningStart", "dead_reckon"]


@dataclass(frozen=True)
class DeadReckoning:
    """Dead-reckoned velocity (body and NED, m/s) and NED position (m), shapes (B, N, 3)."""

    time: np.ndarray
    velocity_body: np.ndarray
    velocity_ned: np.ndarray
    position_ned: np.ndarray
    yaw: np.ndarray
    label: str
    metadata: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class DeadReckoningStart:
    """Where :func:`dead_reckon` starts: ``velocity_body`` (B, 3) or (3,) the body velocity
    (m/s), ``position_ned`` (B, 3) or (3,) the NED position (m; default zero) and ``yaw``
    (B,) or scalar the heading (rad; default 0), used only where the heading is integrated
    from the gyro (an attitude given without it)."""

    velocity_body: Any
    position_ned: Any = None
    yaw: Any = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "velocity_body",
                           as_array("velocity_body", self.velocity_body, trailing=(3,)))
        if self.position_ned is not None:
            object.__setattr__(self, "position_ned",
                               as_array("position_ned", self.position_ned, trailing=(3,)))
        object.__setattr__(self, "yaw", as_array("yaw", self.yaw, ndim=(0, 1)))


def _body_accel(vb, f, w, roll, pitch, g):
    u, v, wz = vb[..., 0], vb[..., 1], vb[..., 2]
    p, q, r = w[..., 0], w[..., 1], w[..., 2]
    sth, cth = np.sin(pitch), np.cos(pitch)
    sph, cph = np.sin(roll), np.cos(roll)
    return np.stack(
        [
            f[..., 0] - g * sth + r * v - q * wz,
            f[..., 1] + g * sph * cth + p * wz - r * u,
            f[..., 2] + g * cph * cth + q * u - p * v,
        ],
        axis=-1,
    )


def _heading(w: np.ndarray, att: np.ndarray, yaw0: np.ndarray, dt: np.ndarray,
             euler: bool) -> np.ndarray:
    """The heading (B, N): the third column of ``att`` where given, else the Euler yaw rate of
    ``w`` integrated from ``yaw0`` (forward Euler or trapezoidal)."""
    b, n = att.shape[:2]
    if att.shape[2] == 3:
        return att[..., 2]
    ph, th = att[..., 0], att[..., 1]
    y0 = np.broadcast_to(yaw0, (b,))[:, None]
    psi = np.empty((b, n))
    psi[:, :1] = y0
    psi_dot = (w[..., 1] * np.sin(ph) + w[..., 2] * np.cos(ph)) / np.cos(th)
    step = psi_dot[:, :-1] if euler else 0.5 * (psi_dot[:, 1:] + psi_dot[:, :-1])
    psi[:, 1:] = y0 + np.cumsum(step * dt, axis=1)
    return psi


def _body_velocity(v0: np.ndarray, f: np.ndarray, w: np.ndarray, ph: np.ndarray,
                   th: np.ndarray, dt: np.ndarray, g: float, euler: bool) -> np.ndarray:
    """Eqs 4.42-4.44: the body velocity (B, N, 3) from ``v0``, forward Euler or Heun."""
    b, n = ph.shape
    vb = np.empty((b, n, 3))
    vb[:, 0] = v0
    for k in range(n - 1):
        a0 = _body_accel(vb[:, k], f[:, k], w[:, k], ph[:, k], th[:, k], g)
        pred = vb[:, k] + dt[k] * a0
        if euler:
            vb[:, k + 1] = pred
            continue
        a1 = _body_accel(pred, f[:, k + 1], w[:, k + 1], ph[:, k + 1], th[:, k + 1], g)
        vb[:, k + 1] = vb[:, k] + 0.5 * dt[k] * (a0 + a1)
    return vb


def dead_reckon(time, specific_force, omega, attitude, start: DeadReckoningStart, *,
                g: float = G0, label: str = "dead reckoning",
                integrator: str = "heun") -> DeadReckoning:
    """Integrate Eqs 4.42-4.44 and 3.57.

    ``specific_force`` and ``omega`` (B, N, 3) in SI; ``attitude`` (B, N, 2) roll and pitch
    (rad, from an estimator), or (B, N, 3) roll, pitch and yaw; without the yaw, the Euler yaw
    rate of the given ``omega`` is integrated from ``start.yaw``; ``start`` the initial body
    velocity, NED position and heading (:class:`DeadReckoningStart`).  ``integrator``:
    ``"heun"`` (default) or ``"euler"``.
    """
    integrator = choice("integrator", integrator, ("heun", "euler"))
    euler = integrator == "euler"
    if not isinstance(start, DeadReckoningStart):
        raise TypeError(f"argument 'start' must be a DeadReckoningStart; got {describe(start)}")
    t = as_array("time", time, ndim=1)
    f = as_array("specific_force", specific_force, trailing=(3,), ndim=3)
    w = as_array("omega", omega, trailing=(3,), ndim=3)
    b, n = f.shape[:2]
    if w.shape != f.shape or t.size != n:
        raise ValueError(
            f"arguments 'specific_force' {f.shape}, 'omega' {w.shape} and 'time' ({t.size},) "
            "must agree"
        )
    att = as_array("attitude", attitude, ndim=3)
    if att.shape[2] not in (2, 3):
        raise ValueError("argument 'attitude' must have shape (B, N, 2) (roll, pitch) or "
                         f"(B, N, 3) (roll, pitch, yaw); got shape {att.shape}")
    att = np.broadcast_to(att, (b, n, att.shape[2]))
    ph, th = att[..., 0], att[..., 1]
    v0 = np.broadcast_to(start.velocity_body, (b, 3))
    p0 = np.zeros((b, 3)) if start.position_ned is None else np.broadcast_to(
        start.position_ned, (b, 3))
    dt = np.diff(t)
    psi = _heading(w, att, start.yaw, dt, euler)
    vb = _body_velocity(v0, f, w, ph, th, dt, g, euler)
    rot = euler_to_dcm(ph, th, psi)
    vn = np.einsum("bnij,bnj->bni", rot, vb)
    pos = np.empty((b, n, 3))
    pos[:, 0] = p0
    v_step = vn[:, :-1] if euler else 0.5 * (vn[:, 1:] + vn[:, :-1])
    pos[:, 1:] = p0[:, None, :] + np.cumsum(v_step * dt[None, :, None], axis=1)
    return DeadReckoning(t, vb, vn, pos, psi, label,
                         {"integrator": "forward Euler" if euler else "Heun (trapezoidal)"})
