r"""Posterior Cramer-Rao bound of attitude and gyro bias along a trajectory, the one filter
beside it.

The bound (Tichavsky, Muravchik and Nehorai, IEEE Trans. Signal Processing 46(5), 1998)
--------------------------------------------------------------------------------------
For ``x_{k+1} = f_k(x_k) + w_k`` and ``z_k = h_k(x_k) + v_k`` the Bayesian information of the
state obeys

    J_{k+1} = D22_k - D21_k (J_k + D11_k)^-1 D12_k,

    D11 = E[F^T Q^-1 F],  D12 = D21^T = -E[F^T] Q^-1,  D22 = Q^-1 + E[H^T R^-1 H],

with ``F``, ``H`` the Jacobians.  Here the models are those of the one filter
(:mod:`dualarc.estimators.filter`, an error-state multiplicative EKF: the "MEKF" of this
module's names), error state ``x = [dalpha (3, body, rad), dbeta (3, rad/s)]``, plus for GNSS
aiding ``dv`` (3, NED, m/s) and ``dba`` (3, body, m/s^2: the accelerometer bias, which the
filter's GNSS mode carries), linearised along the TRUE trajectory: ``F`` is the filter's own
closed-form transition (:func:`dualarc.estimators.filter_kernel.transition`, the code of its
covariance step) at the true rate and specific force (trapezoidal mean of the two samples of
a step, as the filter takes them with instantaneous gyro samples), ``Q`` its own process noise
(:func:`~dualarc.estimators.filter_kernel.add_process_noise`: gyro angle random walk
``sigma_v``, bias random walk ``sigma_u``, the accelerometer-bias walk; the bias variances
capped at their turn-on values as in the filter), and

* ``mode="reference"`` (gravity from the true acceleration, ``models_for(log, "gravity",
  "reference")``): ``z = A(q) g + v``, ``H = [[A(q) g x], 0]`` at every sample, ``R`` the
  least-squares covariance of the specific force from all accelerometers, ``sigma^2 (U^T
  U)^-1`` (:func:`specific_force_covariance`);
* ``mode="gnss"`` (``models_for(log, "gnss")``: GNSS velocity, 12 error states): NED velocity
  fixes, ``H = [0, 0, I, 0]`` at the fix samples, ``R = sigma_gnss^2 I``; the velocity is
  driven by the specific force, whose noise (the same least-squares covariance, rotated to
  NED) is the velocity process noise.

Where the bound and the filter differ: the bound takes the true noise of the least-squares
specific force, ``Sf`` (per axis: 1/8, 1/8 and 1/13 of one sensor's variance for the thesis
array), for the observation noise (reference mode) and the velocity process noise (GNSS mode);
the filter takes one variance for all three axes, the mean ``trace(Sf) / 3`` (its vector
observation and its velocity random walk are isotropic), and is therefore not quite the
optimal filter of the simulation.  The filter linearises at its estimate, the bound at the
truth, and the filter's gravity update is iterated (Gauss-Newton, three iterations).  Its
GNSS mode also runs the zero-rate update, which the bound does not have; it fires only at rest
(none in the thesis manoeuvres: the Monte Carlo counts its updates,
``MonteCarlo.rest_samples``).  Everything else (gate off, no re-alignment, no
bias clip, no scale-factor noise, a covariance step at every sample) is set to match the
bound (:func:`design_config`).

The expectations are trivial (Jacobians evaluated on the known true path), so this is the
information filter of the linearised model; it is computed in the equivalent covariance form
``P^- = F P F^T + Q``, ``J = (P^-)^-1 + H^T R^-1 H`` because ``Q^-1`` is of order ``1e14`` for
the bias and the D-form loses every digit to cancellation (:func:`tichavsky_step` is the D-form;
``tests/test_design.py`` checks the two agree on a well-conditioned model).  ``J_0 = P_0^-1``
plus the first measurement, as the filter.  The bound ``sqrt(diag(J^-1))`` holds for the mean
square error *averaged over the prior* ``N(0, P_0)``: :func:`mekf_monte_carlo` therefore draws
each run's initial errors of every state from ``P_0`` (:func:`prior_covariance`).

The smoothing bound (``attitude_pcrb(..., smoothed=True)``)
----------------------------------------------------------
An estimator that may use the whole record (a smoother) is bounded by the posterior
information of the state at ``k`` given every measurement, before and after ``k``.  For the
linearised model above (linear and Gaussian along the truth) that is the covariance of the
Rauch-Tung-Striebel smoother over the same steps::

    C_k = P_k Phi_k^T (P^-_{k+1})^-1,   P^s_k = P_k + C_k (P^s_{k+1} - P^-_{k+1}) C_k^T,

from the filtering bound ``P_k``, the predicted ``P^-_{k+1}`` and the transition ``Phi_k`` of
each step; ``P^s`` equals the filtering bound at the last sample and is below it before.
``tests/test_design.py`` checks it against the inverse of the information matrix of the whole
record, built independently (the prior, every step's ``Phi`` and ``Q``, every measurement).

:func:`mekf_monte_carlo` simulates ``runs`` sensor logs of the same trajectory
(:func:`dualarc.sensors.simulate.measure`) and runs the one filter
(:func:`dualarc.estimators.filter.run` on the batch) on them; :func:`compare` and
:func:`plot_pcrb` put its RMSE beside the bound.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from ..attitude import quat_conjugate, quat_multiply, quat_to_dcm, rotvec_to_quat
from ..sensors.array import AccelerometerArray, thesis_array
from ..trajectory import Trajectory
from ..units import DEG, G0
from ..validation import choice, describe, generator, positive

__all__ = [
    "MODES",
    "MonteCarlo",
    "Pcrb",
    "PcrbSetup",
    "attitude_pcrb",
    "compare",
    "design_config",
    "horizontal_projection",
    "mekf_monte_carlo",
    "plot_pcrb",
    "prior_covariance",
    "rts_covariance",
    "specific_force_covariance",
    "tichavsky_step",
]

MODES = ("reference", "gnss")
STATE_LABELS = ("dalpha_x", "dalpha_y", "dalpha_z", "dbeta_x", "dbeta_y", "dbeta_z",
                "dv_n", "dv_e", "dv_d", "dba_x", "dba_y", "dba_z")
#: Error states of each mode: the one filter's (GNSS: with the accelerometer bias).
N_STATES = {"reference": 6, "gnss": 12}


def _spec(spec: Any):
    from ..sensors.errors import SensorSpec, get_preset

    if isinstance(spec, str):
        return get_preset(spec)
    if not isinstance(spec, SensorSpec):
        raise TypeError(f"argument 'spec' must be a preset name or a SensorSpec; got "
                        f"{describe(spec)}")
    return spec


def _array(array: AccelerometerArray | str | None) -> AccelerometerArray | None:
    if isinstance(array, str):
        choice("array", array, ("thesis",))
        return thesis_array()
    if array is not None and not isinstance(array, AccelerometerArray):
        raise TypeError(f"argument 'array' must be 'thesis', an AccelerometerArray or None; "
                        f"got {describe(array)}")
    return array


def specific_force_covariance(array: AccelerometerArray | str | None = "thesis",
                              sigma: float = np.sqrt(0.000015) * G0) -> np.ndarray:
    """Covariance (3 x 3, (m/s^2)^2) of the weighted least-squares specific force from all
    accelerometers, ``sigma^2 (U^T U)^-1``, counted as :func:`~dualarc.estimators.
    specific_force.specific_force_lsq` does (the array's own centre triad, or a separate one
    when it has none; ``None``: the triad alone)."""
    arr = _array(array)
    sigma = positive("sigma", sigma, unit="m/s^2")
    axes = [np.eye(3)] if arr is None or arr.centre_triad() is None else []
    if arr is not None:
        axes.append(arr.axes)
    U = np.concatenate(axes, axis=0)
    return sigma**2 * np.linalg.inv(U.T @ U)


def tichavsky_step(J: np.ndarray, D11: np.ndarray, D12: np.ndarray,
                   D22: np.ndarray) -> np.ndarray:
    """One step of the PCRB recursion, ``J_{k+1} = D22 - D21 (J_k + D11)^-1 D12``."""
    return D22 - D12.T @ np.linalg.solve(J + D11, D12)


def linear_gaussian_terms(F: np.ndarray, Q: np.ndarray, H: np.ndarray | None,
                          R: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``D11, D12, D22`` of :func:`tichavsky_step` for ``x' = F x + w``, ``z = H x' + v``."""
    Qi = np.linalg.inv(Q)
    D22 = Qi.copy()
    if H is not None:
        D22 = D22 + H.T @ np.linalg.solve(R, H)
    return F.T @ Qi @ F, -F.T @ Qi, D22


def horizontal_projection(body_to_ned: np.ndarray) -> np.ndarray:
    """``(N, 2, 3)``: the rows of ``R`` (body to NED) for north and east.  ``T @ dalpha`` is
    the part of a body-frame attitude error that tilts the gravity direction; the part about
    the NED vertical (heading) drops out.  ``|T dalpha|`` is the tilt error angle to first
    order, whatever the heading and bank."""
    R = np.asarray(body_to_ned, dtype=float)
    return R[..., 0:2, :]


@dataclass(frozen=True)
class Pcrb:
    """The bound along a trajectory: ``std`` (N, n) one-sigma of the error state
    ``[dalpha (rad), dbeta (rad/s), dv (m/s)]`` (``labels``), ``covariance`` (N, n, n) =
    ``J^-1``; ``body_to_ned`` (N, 3, 3) the true attitude the bound was computed along;
    ``smoothed``: the bound of an estimator using the whole record (else a causal one's).

    ``tilt`` (N,): the bound on the tilt error, the error of the gravity direction,
    ``sqrt(trace(T P_aa T^T))`` with ``T`` the north and east rows of the body-to-NED matrix
    (:func:`horizontal_projection`): the rotation about the NED vertical (heading, unobservable
    from gravity) is excluded.  ``body_xy`` (N,): ``sqrt(P_xx + P_yy)`` of the body-frame
    attitude error about body x and y; NOT roll and pitch: when the body is banked or pitched
    these axes are not horizontal and carry part of the heading uncertainty (Phase III,
    reference aiding, 10 s: tilt 0.025 deg, body x/y 0.17 deg)."""

    time: np.ndarray
    std: np.ndarray
    covariance: np.ndarray
    mode: str
    labels: tuple[str, ...]
    params: dict[str, Any] = field(default_factory=dict)
    body_to_ned: np.ndarray | None = None
    smoothed: bool = False

    @property
    def body_xy(self) -> np.ndarray:
        return np.sqrt(self.covariance[:, 0, 0] + self.covariance[:, 1, 1])

    @property
    def tilt(self) -> np.ndarray:
        if self.body_to_ned is None:
            raise ValueError("the tilt needs the true attitude (body_to_ned); this bound has "
                             "none: use body_xy for the body-frame x/y error")
        T = horizontal_projection(self.body_to_ned)
        Paa = self.covariance[:, 0:3, 0:3]
        return np.sqrt(np.maximum(np.einsum("nij,njk,nik->n", T, Paa, T), 0.0))


def _gnss_fix_indices(time: np.ndarray, rate_hz: float) -> np.ndarray:
    """First sample at or after each fix time ``t_0 + j / rate`` (as the sensor simulation)."""
    t0, t_end = float(time[0]), float(time[-1])
    dt = float(np.median(np.diff(time))) if time.size > 1 else 1.0
    n_fix = int(np.floor((t_end - t0) * rate_hz + 1e-9)) + 1
    idx = np.searchsorted(time, t0 + np.arange(n_fix) / rate_hz - 1e-6 * dt, side="left")
    return np.unique(idx[idx < time.size])


def _default_params(spec, dt: float):
    from ..estimators.thesis_mekf import MekfParameters

    return MekfParameters.from_spec(spec, dt)


def _gravity(traj: Trajectory) -> float:
    """The trajectory's local gravity (m/s^2), as the filter reads it from a log of it."""
    meta = dict(traj.metadata or {})
    return float(meta.get("gravity_m_s2") or G0)


def design_config(params: Any, spec: Any, dt: float, *,
                  array: AccelerometerArray | str | None = "thesis",
                  accel_bias_sigma: float | None = None, accel_bias_walk: float = 0.0):
    """The one filter's :class:`~dualarc.estimators.filter.FilterConfig` that the bound and the
    Monte Carlo share: the thesis MEKF's tuning (:func:`~dualarc.estimators.thesis_mekf.
    thesis_config`: ``params``' noise and initial variances, gate off, no re-alignment, no
    bias clip, no scale-factor noise, a covariance step at every sample, instantaneous gyro
    samples, heading not decoupled) with, for GNSS aiding, the velocity prior
    ``sqrt(p0_velocity)``, the velocity random walk of the least-squares specific force of
    ``array`` (``sqrt(trace(Sf) / 3)`` per axis), the accelerometer-bias prior
    ``accel_bias_sigma`` (m/s^2; default the filter's for a log of ``spec``:
    :func:`~dualarc.estimators.filter.resolved`) and its random walk ``accel_bias_walk``
    (m/s^2.5; default 0: the simulated accelerometers' bias is constant)."""
    from ..estimators.filter import resolved
    from ..estimators.thesis_mekf import thesis_config

    spec = _spec(spec)
    Sf = specific_force_covariance(_array(array), spec.accelerometer.noise_std)
    if accel_bias_sigma is not None:
        accel_bias_sigma = positive("accel_bias_sigma", accel_bias_sigma, allow_zero=True,
                                    unit="m/s^2")
    config = replace(thesis_config(params, dt), velocity_sigma=float(np.sqrt(params.p0_velocity)),
                     accel_noise=float(np.sqrt(np.trace(Sf) / 3.0)),
                     accel_bias_sigma=accel_bias_sigma,
                     accel_bias_walk=positive("accel_bias_walk", accel_bias_walk,
                                              allow_zero=True, unit="m/s^2.5"))
    # the filter's defaults for a log of this sensor set (only its metadata is read)
    return resolved(config, SimpleNamespace(metadata={"spec_parameters": asdict(spec)}))


def prior_covariance(params: Any, config: Any, n: int) -> np.ndarray:
    """``P_0`` (n, n) of the bound and of every Monte Carlo filter: ``p0_attitude`` (body x,
    y, z), ``p0_bias``, ``p0_velocity`` and the accelerometer-bias variance of ``config``
    (:func:`design_config`), uncorrelated."""
    var = [*np.broadcast_to(np.asarray(params.p0_attitude, dtype=float), (3,)),
           *np.broadcast_to(np.asarray(params.p0_bias, dtype=float), (3,))]
    if n >= 9:
        var += [float(params.p0_velocity)] * 3
    if n >= 12:
        from ..estimators.filter import accel_bias_prior

        var += [accel_bias_prior(config) ** 2] * 3
    return np.diag(np.asarray(var, dtype=float))


@dataclass(frozen=True)
class _Tuning:
    """What the bound and the Monte Carlo share: the sensors (``spec``, ``arr``), the
    trajectory's time and median step, the filter's tuning ``params`` and its
    :func:`design_config`."""

    spec: Any
    arr: AccelerometerArray | None
    t: np.ndarray
    dt: float
    params: Any
    config: Any


def _tuning(traj: Trajectory, setup: PcrbSetup) -> _Tuning:
    """The sensors and the filter's tuning of ``setup`` along ``traj`` (``params`` default:
    ``from_spec`` at the trajectory's median step)."""
    spec = _spec(setup.spec)
    arr = _array(setup.array)
    t = np.asarray(traj.time, dtype=float)
    dt = float(np.median(np.diff(t))) if t.size > 1 else 0.01
    params = setup.params if setup.params is not None else _default_params(spec, dt)
    config = design_config(params, spec, dt, array=arr,
                           accel_bias_sigma=setup.accel_bias_sigma,
                           accel_bias_walk=setup.accel_bias_walk)
    return _Tuning(spec, arr, t, dt, params, config)


@dataclass(frozen=True)
class PcrbSetup:
    """What :func:`attitude_pcrb` bounds and :func:`mekf_monte_carlo` flies: the sensors, the
    aiding and the filter's tuning.

    ``array``: the accelerometer array (an :class:`~dualarc.sensors.array.AccelerometerArray`,
    ``"thesis"`` (default) or ``None``: the centre triad alone); ``spec``: the sensor set
    (preset name, default ``"thesis"``, or :class:`~dualarc.sensors.errors.SensorSpec`); its
    accelerometer noise and the array geometry give ``R`` (reference mode) or the velocity
    process noise (GNSS mode).  ``mode``: the aiding, ``"reference"`` (6 states, gravity from
    the true acceleration) or ``"gnss"`` (12, GNSS velocity); ``gnss_std`` (m/s, 0.1) and
    ``gnss_rate_hz`` (Hz, 10) its fixes.  ``params``: the filter's tuning, a
    :class:`~dualarc.estimators.thesis_mekf.MekfParameters` (``P_0``, ``sigma_v``,
    ``sigma_u``); default ``from_spec``.  ``accel_bias_sigma`` (m/s^2; default the
    filter's) and ``accel_bias_walk`` (m/s^2 per sqrt(s), 0): the accelerometer-bias prior and
    random walk of the GNSS mode (:func:`design_config`)."""

    array: AccelerometerArray | str | None = "thesis"
    spec: Any = "thesis"
    mode: str = "reference"
    params: Any = None
    gnss_std: float = 0.1
    gnss_rate_hz: float = 10.0
    accel_bias_sigma: float | None = None
    accel_bias_walk: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "mode", choice("mode", self.mode, MODES))
        positive("gnss_std", self.gnss_std, unit="m/s")
        positive("gnss_rate_hz", self.gnss_rate_hz, unit="Hz")
        if self.accel_bias_sigma is not None:
            positive("accel_bias_sigma", self.accel_bias_sigma, allow_zero=True, unit="m/s^2")
        positive("accel_bias_walk", self.accel_bias_walk, allow_zero=True,
                 unit="m/s^2 per sqrt(s)")


def _setup(setup: PcrbSetup | None) -> PcrbSetup:
    """``setup``, or the default one; anything else is refused."""
    su = PcrbSetup() if setup is None else setup
    if not isinstance(su, PcrbSetup):
        raise TypeError(f"argument 'setup' must be a PcrbSetup; got {describe(su)}")
    return su


def attitude_pcrb(traj: Trajectory, setup: PcrbSetup | None = None, *, run: int = 0,
                  smoothed: bool = False) -> Pcrb:
    """PCRB of the one filter's error state along run ``run`` of ``traj`` (see the module
    docstring) for the sensors, aiding and tuning of ``setup`` (:class:`PcrbSetup`, default
    its defaults): 6 states with reference aiding, 12 with GNSS velocity.  ``smoothed``: the
    bound of an estimator that uses
    the whole record (the module docstring; :attr:`Pcrb.smoothed` says which).
    """
    if not isinstance(smoothed, bool):
        raise TypeError(f"argument 'smoothed' must be True or False; got {smoothed!r}")
    from ..estimators.filter import config_vector
    from ..estimators.filter_core import C_SA2

    if not isinstance(traj, Trajectory):
        raise TypeError(f"argument 'traj' must be a Trajectory; got {describe(traj)}")
    su = _setup(setup)
    mode, gnss_std, gnss_rate_hz = su.mode, su.gnss_std, su.gnss_rate_hz
    tu = _tuning(traj, su)
    t = tu.t
    g = _gravity(traj)
    # the filter's configuration vector; the velocity random walk is the true one, below
    cfg = config_vector(None, tu.config, tu.dt, g)
    cfg[C_SA2] = 0.0
    tr = traj.run(run)
    Rq = np.ascontiguousarray(quat_to_dcm(tr.quaternion[0]))  # body to NED
    Sf = specific_force_covariance(tu.arr, tu.spec.accelerometer.noise_std)
    n = N_STATES[mode]
    P = prior_covariance(tu.params, tu.config, n)
    fixes = np.zeros(t.size, dtype=bool)
    if mode == "gnss":
        gnss_std = positive("gnss_std", gnss_std, unit="m/s")
        gnss_rate_hz = positive("gnss_rate_hz", gnss_rate_hz, unit="Hz")
        fixes[_gnss_fix_indices(t, gnss_rate_hz)] = True
    info = _measurement_information(mode, n, Rq, g, Sf, fixes, gnss_std)
    steps = _pcrb_recursion(P, tr, np.diff(t), cfg, Rq, Sf, info)
    out = rts_covariance(*steps) if smoothed else steps[0]
    std = np.sqrt(np.maximum(np.einsum("nii->ni", out), 0.0))
    gnss = (gnss_std, gnss_rate_hz) if mode == "gnss" else (None, None)
    return Pcrb(time=t, std=std, covariance=out, mode=mode, labels=STATE_LABELS[:n],
                params=_bound_params(tu, Sf, n, *gnss), body_to_ned=Rq, smoothed=smoothed)


def _bound_params(tu: _Tuning, Sf: np.ndarray, n: int, gnss_std: float | None,
                  gnss_rate_hz: float | None) -> dict[str, Any]:
    """The parameters a bound of ``n`` error states was computed with (:attr:`Pcrb.params`):
    the filter's tuning, the specific force's covariance ``Sf``, the GNSS fixes (``None``
    without)."""
    from ..estimators.filter import accel_bias_prior

    params, config, arr = tu.params, tu.config, tu.arr
    return {"sigma_v": params.sigma_v, "sigma_u": params.sigma_u,
            "p0_attitude": params.p0_attitude, "p0_bias": params.p0_bias,
            "p0_velocity": params.p0_velocity,
            "accel_bias_sigma": accel_bias_prior(config) if n >= 12 else None,
            "accel_bias_walk": config.accel_bias_walk if n >= 12 else None,
            "accel_noise_std": tu.spec.accelerometer.noise_std,
            "specific_force_cov": Sf.tolist(),
            "gnss_std": gnss_std, "gnss_rate_hz": gnss_rate_hz,
            "sensors": None if arr is None else arr.M}


def _measurement_information(mode: str, n: int, Rq: np.ndarray, g: float, Sf: np.ndarray,
                             fixes: np.ndarray, gnss_std: float) -> Any:
    """The information ``H^T R^-1 H`` (n, n) of the measurement at sample ``k``, as a
    function of ``k``: gravity (reference mode, every sample, ``R = Sf``) or the GNSS
    velocity (at the ``fixes``, ``R = gnss_std^2 I``)."""
    g_ned = np.array([0.0, 0.0, g])
    if mode == "gnss":
        Rg_inv = np.eye(3) / gnss_std**2
    Rv_inv = np.linalg.inv(Sf)
    H_vel = np.zeros((3, n))
    if n >= 9:
        H_vel[:, 6:9] = np.eye(3)

    def info_of_measurement(k: int) -> np.ndarray:
        Jm = np.zeros((n, n))
        if mode == "reference":
            b = Rq[k].T @ g_ned
            Hk = np.zeros((3, n))
            Hk[:, 0:3] = np.array([[0.0, -b[2], b[1]], [b[2], 0.0, -b[0]], [-b[1], b[0], 0.0]])
            Jm += Hk.T @ Rv_inv @ Hk
        elif fixes[k]:
            Jm += H_vel.T @ Rg_inv @ H_vel
        return Jm

    return info_of_measurement


def rts_covariance(filtered: np.ndarray, predicted: np.ndarray, phi: np.ndarray
                   ) -> np.ndarray:
    """The Rauch-Tung-Striebel smoothed covariance (N, n, n) of a linear-Gaussian model from
    its filtered covariances ``P_k`` (N, n, n), the predicted ``P^-_k`` and the transitions
    ``Phi`` into sample ``k`` (rows ``1..N-1`` used): the module docstring."""
    out = np.array(filtered, dtype=float)
    for k in range(out.shape[0] - 2, -1, -1):
        C = np.linalg.solve(predicted[k + 1], phi[k + 1] @ filtered[k]).T
        Pk = filtered[k] + C @ (out[k + 1] - predicted[k + 1]) @ C.T
        out[k] = 0.5 * (Pk + Pk.T)
    return out


def _pcrb_recursion(P: np.ndarray, tr: Trajectory, dts: np.ndarray, cfg: np.ndarray,
                    Rq: np.ndarray, Sf: np.ndarray, info: Any
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The bound's covariance ``J^-1`` (N, n, n) at every sample from the prior ``P``: the
    filter's own covariance step along the true rate and specific force of the one run
    ``tr``, then the information of each sample's measurement (``info(k)``).  Returns it,
    the predicted covariances ``P^-_k`` and the transitions into each sample ``k`` (row 0:
    the prior and the identity), what :func:`rts_covariance` takes."""
    from ..estimators import filter_kernel as K

    n = P.shape[0]
    w = tr.omega[0]
    f = tr.specific_force[0]
    Phi = np.eye(n)  # transition() leaves the bias rows of a 6-state Phi as they are
    scratch = np.zeros((6, 3))
    out = np.empty((dts.size + 1, n, n))
    predicted = np.empty_like(out)
    phis = np.empty_like(out)
    predicted[0], phis[0] = P, np.eye(n)
    J = np.linalg.inv(P) + info(0)
    P = np.linalg.inv(J)
    out[0] = P
    for k in range(1, dts.size + 1):
        dt = float(dts[k - 1])
        wm = np.ascontiguousarray(0.5 * (w[k - 1] + w[k]))
        fm = np.ascontiguousarray(0.5 * (f[k - 1] + f[k]))
        # the filter's own covariance step: Phi P Phi^T + Q
        ew = K.transition(wm, fm, Rq[k - 1], dt, n, cfg, Phi, scratch)
        Pm = np.ascontiguousarray(Phi @ P @ Phi.T)
        K.add_process_noise(Pm, n, cfg, wm, dt, 0.0, ew)
        if n >= 9:
            Rm = 0.5 * (Rq[k - 1] + Rq[k])
            Pm[6:9, 6:9] += Rm @ Sf @ Rm.T * dt * dt
        predicted[k] = 0.5 * (Pm + Pm.T)
        phis[k] = Phi
        J = np.linalg.inv(predicted[k]) + info(k)
        P = np.linalg.inv(J)
        P = 0.5 * (P + P.T)
        out[k] = P
    return out, predicted, phis


# ----------------------------------------------------------------------------------------
# the one filter on Monte Carlo logs
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class MonteCarlo:
    """The filter's errors over ``runs`` logs of one trajectory: ``rmse`` (N, n) of the error
    state (``labels``; the attitude error ``2 vec(q_hat^-1 q_true)`` and ``b_true - b_hat``,
    plus in GNSS mode the velocity error and the accelerometer-bias error ``ba_true -
    ba_hat``), ``rmse_se`` (N, n) its standard error, ``tilt`` (N,) the RMS tilt error (the
    north and east components of the attitude error rotated to NED: the error of the gravity
    direction, heading excluded; see :class:`Pcrb`), ``body_xy`` (N,) the RMS of the body x
    and y attitude errors (not roll and pitch), ``filter_std`` (N, n) the root-mean filter
    variance (its own claim), ``errors`` (runs, N, n); ``rest_samples`` the samples (all runs
    together) where the filter's zero-rate update fired (GNSS mode; the bound has none)."""

    time: np.ndarray
    rmse: np.ndarray
    rmse_se: np.ndarray
    tilt: np.ndarray
    filter_std: np.ndarray
    errors: np.ndarray
    runs: int
    mode: str
    labels: tuple[str, ...]
    label: str
    failed_runs: tuple[int, ...] = ()
    body_xy: np.ndarray | None = None
    rest_samples: int = 0


def _cg_accel_bias(log: Any, arr: AccelerometerArray | None) -> np.ndarray:
    """The bias (B, 3) of the least-squares specific force the filter is given, from the
    simulated sensors' biases (equal noise: ``(U^T U)^-1 U^T b``, the centre triad counted
    once as :func:`specific_force_covariance` does)."""
    truth = log.truth
    axes, biases = [], []
    if arr is None or arr.centre_triad() is None:
        axes.append(np.eye(3))
        biases.append(np.asarray(truth["accel_bias"], dtype=float))
    if arr is not None:
        axes.append(arr.axes)
        biases.append(np.asarray(truth["array_bias"], dtype=float))
    U = np.concatenate(axes, axis=0)
    return np.concatenate(biases, axis=-1) @ np.linalg.pinv(U).T


def mekf_monte_carlo(traj: Trajectory, setup: PcrbSetup | None = None, *, runs: int = 50,
                     rng: np.random.Generator, run: int = 0) -> MonteCarlo:
    """Run the one filter on ``runs`` simulated logs of run ``run`` of ``traj`` with the
    sensors, aiding and tuning of ``setup`` (:class:`PcrbSetup`, default its defaults, as
    :func:`attitude_pcrb` bounds them); return its RMSE.

    Each log gets its own sensor noise (``dualarc.sensors.simulate.measure`` with ``spec`` and
    ``array``), and each filter its own initial errors drawn from the prior ``P_0`` of the
    bound (:func:`prior_covariance`; the filter's ``P_0`` is set to it): attitude ``q_hat =
    q_true (x) exp(-e/2)``, ``e ~ N(0, p0_attitude)`` in body axes; bias ``b_hat = b_true +
    N(0, p0_bias)``; in GNSS mode also the velocity ``v_hat = v_true + N(0, p0_velocity)`` and
    the accelerometer bias ``ba_hat = ba_true + N(0, accel_bias_sigma^2)``.  The filter
    (:func:`dualarc.estimators.filter.run`, all runs in one batch) runs with the models of
    ``models_for(log, "gravity", "reference")`` (``mode="reference"``: gravity from the true
    acceleration, ``TRUTH-FED``: the information bound of perfect acceleration knowledge) or
    ``models_for(log, "gnss")`` (GNSS velocity, with accelerometer-bias states, and the
    zero-rate update), no magnetometer, and :func:`design_config`.  No NIS gate.
    """
    from ..estimators import filter as F
    from ..sensors.simulate import measure

    if not isinstance(traj, Trajectory):
        raise TypeError(f"argument 'traj' must be a Trajectory; got {describe(traj)}")
    generator("rng", rng)
    su = _setup(setup)
    mode = su.mode
    if isinstance(runs, bool) or not isinstance(runs, (int, np.integer)) or runs < 2:
        raise ValueError(f"argument 'runs' must be an integer >= 2; got {runs!r}")
    runs = int(runs)
    tu = _tuning(traj, su)
    rep = traj.repeat_run(runs, run)
    s_log, s_init = rng.spawn(2)
    log = measure(rep, tu.spec, s_log, array=tu.arr, air_data_noise=None,
                  gnss_velocity_std=su.gnss_std if mode == "gnss" else None,
                  gnss_rate_hz=su.gnss_rate_hz, reference=True)
    n = N_STATES[mode]
    P0 = prior_covariance(tu.params, tu.config, n)
    sd0 = np.sqrt(np.diag(P0))
    q0, b0 = _initial_attitude_and_bias(log, sd0, s_init)
    models = (F.models_for(log, "gravity", "reference") if mode == "reference"
              else F.models_for(log, "gnss", magnetometer=False))
    plan = F.prepare(log, *models, config=tu.config, initial=q0, initial_bias=b0)
    if plan.n_states != n:
        raise RuntimeError(f"the filter has {plan.n_states} error states, the bound {n}")
    plan.P0[:] = P0
    ba_true = _initial_ins_states(plan, log, rep, tu.arr, sd0, s_init)
    est = F.run(plan, covariance="diag")
    err = _filter_errors(est, log, rep, ba_true, n)
    return _monte_carlo(est, err, log.truth["quaternion"], tu.t, mode)


def _initial_attitude_and_bias(log: Any, sd0: np.ndarray, s_init: np.random.Generator
                               ) -> tuple[np.ndarray, np.ndarray]:
    """The runs' initial attitude (B, 4) and gyro bias (B, 3), the truth perturbed by draws
    from the prior (``sd0``): ``q_true (x) exp(-e/2)``, ``b_true + db``."""
    q_true = log.truth["quaternion"]
    runs = q_true.shape[0]
    e0 = s_init.standard_normal((runs, 3)) * sd0[0:3]
    q0 = quat_multiply(q_true[:, 0], quat_conjugate(rotvec_to_quat(e0)))
    b0 = log.truth["gyro_bias"][:, 0] + s_init.standard_normal((runs, 3)) * sd0[3:6]
    return q0, b0


def _initial_ins_states(plan: Any, log: Any, rep: Trajectory, arr: AccelerometerArray | None,
                        sd0: np.ndarray, s_init: np.random.Generator) -> np.ndarray:
    """Draw the initial velocity (9 error states or more) and accelerometer bias (12) of the
    plan's runs from their prior (``sd0``) about the truth; returns the true accelerometer
    bias (B, 3) of the specific force the filter is given (zeros without that state)."""
    from ..estimators.filter_core import X_BA, X_V

    n = sd0.size
    runs = rep.n_runs
    ba_true = np.zeros((runs, 3))
    if n >= 9:
        v0 = rep.velocity_ned[:, 0] + s_init.standard_normal((runs, 3)) * sd0[6:9]
        plan.x0[:, X_V : X_V + 3] = v0
    if n >= 12:
        ba_true = _cg_accel_bias(log, arr)
        plan.x0[:, X_BA : X_BA + 3] = (ba_true
                                       + s_init.standard_normal((runs, 3)) * sd0[9:12])
    return ba_true


def _filter_errors(est: Any, log: Any, rep: Trajectory, ba_true: np.ndarray,
                   n: int) -> np.ndarray:
    """The filter's error state (B, N, n): attitude, gyro bias, then (9 states or more) the
    velocity and (12) the accelerometer bias, truth minus estimate."""
    parts = [est.attitude_error(log.truth["quaternion"]), log.truth["gyro_bias"] - est.bias]
    if n >= 9:
        parts.append(rep.velocity_ned - est.velocity)
    if n >= 12:
        parts.append(ba_true[:, None, :] - est.metadata["accel_bias"])
    return np.concatenate(parts, axis=-1)


def _monte_carlo(est: Any, err: np.ndarray, q_true: np.ndarray, t: np.ndarray,
                 mode: str) -> MonteCarlo:
    """The statistics of the errors ``err`` over the runs that did not fail."""
    from ..estimators.models.zero_rate import F_REST

    runs = err.shape[0]
    failed = tuple(int(i) for i in np.flatnonzero(est.status >= 0))
    ok = np.setdiff1d(np.arange(runs), failed)
    e = err[ok]
    mse = np.mean(e**2, axis=0)
    rmse = np.sqrt(mse)
    se_mse = np.std(e**2, axis=0, ddof=1) / np.sqrt(e.shape[0])
    rmse_se = se_mse / np.maximum(2.0 * rmse, 1e-300)
    body_xy = np.sqrt(np.mean(e[..., 0] ** 2 + e[..., 1] ** 2, axis=0))
    e_h = np.einsum("bnij,bnj->bni", horizontal_projection(quat_to_dcm(q_true[ok])),
                    e[..., 0:3])
    tilt = np.sqrt(np.mean(np.sum(e_h**2, axis=-1), axis=0))
    fstd = np.sqrt(np.mean(est.std[ok] ** 2, axis=0))
    return MonteCarlo(time=t, rmse=rmse, rmse_se=rmse_se,
                      tilt=tilt, filter_std=fstd, errors=err, runs=int(e.shape[0]), mode=mode,
                      labels=STATE_LABELS[:err.shape[-1]], label=est.label, failed_runs=failed,
                      body_xy=body_xy, rest_samples=int(np.count_nonzero(est.flags & F_REST)))


def compare(bound: Pcrb, mc: MonteCarlo, *, skip: float = 0.0) -> dict[str, Any]:
    """Summary of the filter's RMSE against the bound (SI; ``_deg`` keys in degrees): time
    means of the bound and the RMSE per state after ``skip`` s, their ratio, and the final
    values."""
    sel = bound.time >= bound.time[0] + skip
    out: dict[str, Any] = {"mode": bound.mode, "runs": mc.runs, "skip_s": skip,
                           "labels": list(bound.labels), "states": {}}
    for j, name in enumerate(bound.labels):
        b = float(np.sqrt(np.mean(bound.std[sel, j] ** 2)))
        r = float(np.sqrt(np.mean(mc.rmse[sel, j] ** 2)))
        out["states"][name] = {"bound_rms": b, "rmse_rms": r, "ratio": r / b,
                               "bound_final": float(bound.std[-1, j]),
                               "rmse_final": float(mc.rmse[-1, j])}
    for key, b_arr, r_arr in (("tilt", bound.tilt, mc.tilt),
                              ("body_xy", bound.body_xy, mc.body_xy)):
        if r_arr is None:
            continue
        bt = float(np.sqrt(np.mean(b_arr[sel] ** 2)))
        rt = float(np.sqrt(np.mean(r_arr[sel] ** 2)))
        out[key] = {"bound_rms_deg": bt / DEG, "rmse_rms_deg": rt / DEG, "ratio": rt / bt,
                    "bound_final_deg": float(b_arr[-1]) / DEG,
                    "rmse_final_deg": float(r_arr[-1]) / DEG}
    return out


def plot_pcrb(bound: Pcrb, mc: MonteCarlo | None, path: str | Path, *,
              title: str = "") -> Path:
    """Bound and the filter's RMSE against time: attitude (deg) and bias (deg/s) per body axis.
    Needs matplotlib (Agg backend)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    fig, ax = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    t = bound.time
    for j in range(3):
        ax[0].semilogy(t, bound.std[:, j] / DEG, f"C{j}-", lw=1.2,
                       label=f"PCRB {bound.labels[j]}")
        ax[1].semilogy(t, bound.std[:, 3 + j] / DEG, f"C{j}-", lw=1.2,
                       label=f"PCRB {bound.labels[3 + j]}")
        if mc is not None:
            ax[0].semilogy(t, mc.rmse[:, j] / DEG, f"C{j}--", lw=0.8,
                           label=f"filter RMSE {mc.labels[j]}")
            ax[1].semilogy(t, mc.rmse[:, 3 + j] / DEG, f"C{j}--", lw=0.8,
                           label=f"filter RMSE {mc.labels[3 + j]}")
    ax[0].set_ylabel("attitude error (deg)")
    ax[1].set_ylabel("gyro bias error (deg/s)")
    ax[1].set_xlabel("time (s)")
    for a in ax:
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=7, ncol=2, loc="upper right")
    runs = f", filter over {mc.runs} runs" if mc is not None else ""
    fig.suptitle(title or f"posterior Cramer-Rao bound ({bound.mode} aiding){runs}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
