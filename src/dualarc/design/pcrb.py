r"""Posterior Cramer-Rao bound of attitude and gyro bias along a trajectory, the MEKF beside it.

The bound (Tichavsky, Muravchik and Nehorai, IEEE Trans. Signal Processing 46(5), 1998)
--------------------------------------------------------------------------------------
For ``x_{k+1} = f_k(x_k) + w_k`` and ``z_k = h_k(x_k) + v_k`` the Bayesian information of the
state obeys

    J_{k+1} = D22_k - D21_k (J_k + D11_k)^-1 D12_k,

    D11 = E[F^T Q^-1 F],  D12 = D21^T = -E[F^T] Q^-1,  D22 = Q^-1 + E[H^T R^-1 H],

with ``F``, ``H`` the Jacobians.  Here the models are the MEKF's (:mod:`dualarc.estimators.
mekf_kernel`), error state ``x = [dalpha (3, body, rad), dbeta (3, rad/s)]`` (plus ``dv``, NED
m/s, for GNSS aiding), linearised along the TRUE trajectory: ``F`` is the MEKF's closed-form
transition at the true rate (trapezoidal mean of the two samples of a step, as the filter
uses), ``Q`` its process noise (gyro angle random walk ``sigma_v``, bias random walk
``sigma_u``), and

* ``mode="reference"`` (the MEKF's gravity source with the acceleration known,
  ``acceleration="reference"``): ``z = A(q) g + v``, ``H = [[A(q) g x], 0]`` at every sample,
  ``R`` the least-squares covariance of the specific force from all accelerometers,
  ``sigma^2 (U^T U)^-1`` (:func:`specific_force_covariance`);
* ``mode="gnss"``: NED velocity fixes, ``H = [0, 0, I]`` at the fix samples, ``R =
  sigma_gnss^2 I``; the velocity is driven by the specific force, whose noise (the same
  least-squares covariance, rotated to NED) is the velocity process noise.

The expectations are trivial (Jacobians evaluated on the known true path), so this is the
information filter of the linearised model; it is computed in the equivalent covariance form
``P^- = F P F^T + Q``, ``J = (P^-)^-1 + H^T R^-1 H`` because ``Q^-1`` is of order ``1e14`` for
the bias and the D-form loses every digit to cancellation (:func:`tichavsky_step` is the D-form;
``tests/test_design.py`` checks the two agree on a well-conditioned model).  ``J_0 = P_0^-1``
plus the first measurement, as the MEKF.  The bound ``sqrt(diag(J^-1))`` holds for the mean
square error *averaged over the prior* ``N(0, P_0)``: :func:`mekf_monte_carlo` therefore draws
each run's initial attitude and bias errors from ``P_0``.

:func:`mekf_monte_carlo` simulates ``runs`` sensor logs of the same trajectory
(:func:`dualarc.sensors.simulate.measure`) and runs :func:`dualarc.estimators.mekf.estimate` on
them; :func:`compare` and :func:`plot_pcrb` put its RMSE beside the bound.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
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
    "attitude_pcrb",
    "compare",
    "horizontal_projection",
    "mekf_monte_carlo",
    "plot_pcrb",
    "specific_force_covariance",
    "tichavsky_step",
]

MODES = ("reference", "gnss")
STATE_LABELS = ("dalpha_x", "dalpha_y", "dalpha_z", "dbeta_x", "dbeta_y", "dbeta_z",
                "dv_n", "dv_e", "dv_d")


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
    accelerometers, ``sigma^2 (U^T U)^-1``, counted as :func:`~dualarc.estimators.mekf.
    specific_force_lsq` does (the array's own centre triad, or a separate one when it has
    none; ``None``: the triad alone)."""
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
    ``J^-1``; ``body_to_ned`` (N, 3, 3) the true attitude the bound was computed along.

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
    from ..estimators.mekf import MekfParameters

    return MekfParameters.from_spec(spec, dt)


def attitude_pcrb(
    traj: Trajectory,
    *,
    array: AccelerometerArray | str | None = "thesis",
    spec: Any = "thesis",
    mode: str = "reference",
    params: Any = None,
    gnss_std: float = 0.1,
    gnss_rate_hz: float = 10.0,
    run: int = 0,
) -> Pcrb:
    """PCRB of the MEKF's error state along run ``run`` of ``traj`` (see the module docstring).

    ``spec``: the sensor set (preset name or :class:`~dualarc.sensors.errors.SensorSpec`);
    its accelerometer noise and the array geometry give ``R`` (reference mode) or the velocity
    process noise (GNSS mode).  ``params``: the MEKF's :class:`~dualarc.estimators.mekf.
    MekfParameters` (``P_0``, ``sigma_v``, ``sigma_u``); default ``from_spec``.
    """
    from ..estimators import mekf_kernel as K

    if not isinstance(traj, Trajectory):
        raise TypeError(f"argument 'traj' must be a Trajectory; got {describe(traj)}")
    mode = choice("mode", mode, MODES)
    spec = _spec(spec)
    arr = _array(array)
    t = np.asarray(traj.time, dtype=float)
    dts = np.diff(t)
    dt_med = float(np.median(dts)) if dts.size else 0.01
    params = params if params is not None else _default_params(spec, dt_med)
    tr = traj.run(run)
    q = tr.quaternion[0]
    w = tr.omega[0]
    f = tr.specific_force[0]
    Rq = quat_to_dcm(q)  # body to NED
    Sf = specific_force_covariance(arr, spec.accelerometer.noise_std)
    n = 6 if mode == "reference" else 9
    ns = t.size
    P = np.zeros((n, n))
    P[0:3, 0:3] = np.eye(3) * params.p0_attitude
    P[3:6, 3:6] = np.eye(3) * params.p0_bias
    if n == 9:
        P[6:9, 6:9] = np.eye(3) * params.p0_velocity
    g_ned = np.array([0.0, 0.0, G0])
    sv2, su2 = params.sigma_v**2, params.sigma_u**2
    fixes = np.zeros(ns, dtype=bool)
    if mode == "gnss":
        gnss_std = positive("gnss_std", gnss_std, unit="m/s")
        gnss_rate_hz = positive("gnss_rate_hz", gnss_rate_hz, unit="Hz")
        fixes[_gnss_fix_indices(t, gnss_rate_hz)] = True
        Rg_inv = np.eye(3) / gnss_std**2
    Rv_inv = np.linalg.inv(Sf)
    H_vel = np.zeros((3, n))
    if n == 9:
        H_vel[:, 6:9] = np.eye(3)
    Phi = np.empty((n, n))
    Q = np.empty((n, n))
    out = np.empty((ns, n, n))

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

    J = np.linalg.inv(P) + info_of_measurement(0)
    P = np.linalg.inv(J)
    out[0] = P
    for k in range(1, ns):
        dt = float(dts[k - 1])
        wm = np.ascontiguousarray(0.5 * (w[k - 1] + w[k]))
        fm = np.ascontiguousarray(0.5 * (f[k - 1] + f[k]))
        K.transition(wm, dt, n, fm, np.ascontiguousarray(Rq[k - 1]), Phi)
        K.process_noise(dt, n, sv2, su2, 0.0, Q)
        if n == 9:
            Rm = 0.5 * (Rq[k - 1] + Rq[k])
            Q[6:9, 6:9] = Rm @ Sf @ Rm.T * dt * dt
        Pm = Phi @ P @ Phi.T + Q
        J = np.linalg.inv(0.5 * (Pm + Pm.T)) + info_of_measurement(k)
        P = np.linalg.inv(J)
        P = 0.5 * (P + P.T)
        out[k] = P
    std = np.sqrt(np.maximum(np.einsum("nii->ni", out), 0.0))
    return Pcrb(time=t, std=std, covariance=out, mode=mode, labels=STATE_LABELS[:n],
                params={"sigma_v": params.sigma_v, "sigma_u": params.sigma_u,
                        "p0_attitude": params.p0_attitude, "p0_bias": params.p0_bias,
                        "p0_velocity": params.p0_velocity,
                        "accel_noise_std": spec.accelerometer.noise_std,
                        "specific_force_cov": Sf.tolist(),
                        "gnss_std": gnss_std if mode == "gnss" else None,
                        "gnss_rate_hz": gnss_rate_hz if mode == "gnss" else None,
                        "sensors": None if arr is None else arr.M},
                body_to_ned=Rq)


# ----------------------------------------------------------------------------------------
# the MEKF on Monte Carlo logs
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class MonteCarlo:
    """MEKF errors over ``runs`` logs of one trajectory: ``rmse`` (N, n) of the error state
    (``labels``; the MEKF's attitude error ``2 vec(q_hat^-1 q_true)`` and ``b_true - b_hat``,
    plus the velocity error in GNSS mode), ``rmse_se`` (N, n) its standard error, ``tilt`` (N,)
    the RMS tilt error (the north and east components of the attitude error rotated to NED:
    the error of the gravity direction, heading excluded; see :class:`Pcrb`), ``body_xy`` (N,)
    the RMS of the body x and y attitude errors (not roll and pitch), ``filter_std`` (N, n)
    the root-mean filter variance (its own claim), ``errors`` (runs, N, n)."""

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


def mekf_monte_carlo(
    traj: Trajectory,
    *,
    runs: int = 50,
    rng: np.random.Generator,
    array: AccelerometerArray | str | None = "thesis",
    spec: Any = "thesis",
    mode: str = "reference",
    params: Any = None,
    gnss_std: float = 0.1,
    gnss_rate_hz: float = 10.0,
    run: int = 0,
) -> MonteCarlo:
    """Run the MEKF on ``runs`` simulated logs of run ``run`` of ``traj``; return its RMSE.

    Each log gets its own sensor noise (``dualarc.sensors.simulate.measure`` with ``spec`` and
    ``array``), and each filter its own initial errors drawn from the prior ``P_0`` of
    ``params`` (attitude ``q_hat = q_true (x) exp(-e/2)``, ``e ~ N(0, p0_attitude I)``; bias
    ``b_hat = b_true + N(0, p0_bias I)``), as the PCRB assumes.  ``mode="reference"``: gravity
    source with the true acceleration (``TRUTH-FED`` acceleration: the information bound of
    perfect acceleration knowledge); ``mode="gnss"``: GNSS velocity aiding, with the filter's
    ``sigma_accel`` set to the least-squares specific-force noise of the array.  No NIS gate.
    """
    from ..estimators.mekf import estimate
    from ..sensors.simulate import measure

    if not isinstance(traj, Trajectory):
        raise TypeError(f"argument 'traj' must be a Trajectory; got {describe(traj)}")
    generator("rng", rng)
    mode = choice("mode", mode, MODES)
    if isinstance(runs, bool) or not isinstance(runs, (int, np.integer)) or runs < 2:
        raise ValueError(f"argument 'runs' must be an integer >= 2; got {runs!r}")
    runs = int(runs)
    spec = _spec(spec)
    arr = _array(array)
    dt = traj.dt if traj.dt > 0 else 0.01
    params = params if params is not None else _default_params(spec, dt)
    rep = traj.repeat_run(runs, run)
    s_log, s_init = rng.spawn(2)
    log = measure(rep, spec, s_log, array=arr, air_data_noise=None,
                  gnss_velocity_std=gnss_std if mode == "gnss" else None,
                  gnss_rate_hz=gnss_rate_hz, reference=True)
    q_true = log.truth["quaternion"]
    b_true = log.truth["gyro_bias"]
    e0 = s_init.standard_normal((runs, 3)) * np.sqrt(params.p0_attitude)
    q0 = quat_multiply(q_true[:, 0], quat_conjugate(rotvec_to_quat(e0)))
    b0 = b_true[:, 0] + s_init.standard_normal((runs, 3)) * np.sqrt(params.p0_bias)
    if mode == "reference":
        est = estimate(log, source="gravity", acceleration="reference", params=params,
                       initial=q0, initial_bias=b0, gate=None, covariance="diag")
    else:
        Sf = specific_force_covariance(arr, spec.accelerometer.noise_std)
        p_gnss = replace(params, sigma_accel=float(np.sqrt(np.trace(Sf) / 3.0)))
        est = estimate(log, source="gnss", params=p_gnss, initial=q0, initial_bias=b0,
                       gnss_std=gnss_std, gate=None, covariance="diag")
    err_att = est.attitude_error(q_true)
    err_b = b_true - est.bias
    parts = [err_att, err_b]
    if mode == "gnss":
        parts.append(rep.velocity_ned - est.velocity)
    err = np.concatenate(parts, axis=-1)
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
    return MonteCarlo(time=np.asarray(traj.time, dtype=float), rmse=rmse, rmse_se=rmse_se,
                      tilt=tilt, filter_std=fstd, errors=err, runs=int(e.shape[0]), mode=mode,
                      labels=STATE_LABELS[:err.shape[-1]], label=est.label, failed_runs=failed,
                      body_xy=body_xy)


def compare(bound: Pcrb, mc: MonteCarlo, *, skip: float = 0.0) -> dict[str, Any]:
    """Summary of MEKF RMSE against the bound (SI; ``_deg`` keys in degrees): time means of the
    bound and the RMSE per state after ``skip`` s, their ratio, and the final values."""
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
    """Bound and MEKF RMSE against time: attitude (deg) and bias (deg/s) per body axis.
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
                           label=f"MEKF RMSE {mc.labels[j]}")
            ax[1].semilogy(t, mc.rmse[:, 3 + j] / DEG, f"C{j}--", lw=0.8,
                           label=f"MEKF RMSE {mc.labels[3 + j]}")
    ax[0].set_ylabel("attitude error (deg)")
    ax[1].set_ylabel("gyro bias error (deg/s)")
    ax[1].set_xlabel("time (s)")
    for a in ax:
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=7, ncol=2, loc="upper right")
    runs = f", MEKF over {mc.runs} runs" if mc is not None else ""
    fig.suptitle(title or f"posterior Cramer-Rao bound ({bound.mode} aiding){runs}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
