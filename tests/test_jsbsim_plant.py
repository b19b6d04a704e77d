"""JSBSim as an independent truth source: the record is self-consistent and on the envelope.

Skipped where the ``jsbsim`` package (extra ``dualarc[jsbsim]``) is not installed, except the
check that its absence gives a clear ImportError.
"""

from __future__ import annotations

import builtins
import sys

import numpy as np
import pytest

from dualarc.attitude import (
    quat_conjugate,
    quat_multiply,
    quat_propagate,
    quat_rotate,
    quat_to_rotvec,
)
from dualarc.plant import jsbsim_plant as J
from dualarc.trajectory import Trajectory
from dualarc.units import DEG, FT, G0, KT

needs_jsbsim = pytest.mark.skipif(not J.jsbsim_available(),
                                  reason="jsbsim is not installed (pip install dualarc[jsbsim])")

#: Earth radius used for the transport rate of the local NED frame (m).
R_EARTH = 6378137.0 + 20_000 * FT


@pytest.fixture(scope="module")
def calm():
    if not J.jsbsim_available():
        pytest.skip("jsbsim is not installed")
    return {name: J.fly_jsbsim(name) for name in ("phase1", "phase2", "phase3")}


@pytest.fixture(scope="module")
def severe():
    if not J.jsbsim_available():
        pytest.skip("jsbsim is not installed")
    return J.fly_jsbsim("phase3", turbulence="severe", rng=np.random.default_rng(11))


def _integrate(q0, w, dt):
    """Quaternion kinematics with the trapezoidal mean of the two rate samples of each step."""
    q = [q0]
    for k in range(w.shape[0] - 1):
        q.append(quat_propagate(q[-1], 0.5 * (w[k] + w[k + 1]), dt))
    return np.array(q)


def _angle_deg(q_a, q_b):
    return np.linalg.norm(quat_to_rotvec(quat_multiply(quat_conjugate(q_a), q_b)), axis=-1) / DEG


def test_missing_jsbsim_gives_a_clear_import_error(monkeypatch):
    real_import = builtins.__import__

    def fake_import(name, *args, **kwargs):
        if name == "jsbsim":
            raise ImportError("No module named 'jsbsim'")
        return real_import(name, *args, **kwargs)

    monkeypatch.delitem(sys.modules, "jsbsim", raising=False)
    monkeypatch.setattr(builtins, "__import__", fake_import)
    assert not J.jsbsim_available()
    with pytest.raises(ImportError, match=r"dualarc\[jsbsim\]"):
        J.fly_jsbsim("phase1")


@needs_jsbsim
def test_record_validates_with_documented_shapes_and_metadata(calm):
    tr = calm["phase3"]
    assert isinstance(tr, Trajectory)
    assert tr.n_runs == 1 and tr.n_samples == 1001
    np.testing.assert_allclose(tr.time, np.arange(1001) * 0.01, atol=1e-12)
    assert tr.dt == pytest.approx(0.01)
    for name in ("position_ned", "velocity_ned", "velocity_body", "euler", "omega",
                 "omega_dot", "specific_force", "acceleration_body", "gust_velocity",
                 "gust_rates"):
        assert getattr(tr, name).shape == (1, 1001, 3), name
        assert np.all(np.isfinite(getattr(tr, name))), name
    assert tr.quaternion.shape == (1, 1001, 4)
    assert tr.controls.shape == (1, 1001, 5) and tr.commands.shape == (1, 1001, 4)
    np.testing.assert_allclose(np.linalg.norm(tr.quaternion, axis=-1), 1.0, atol=1e-12)
    assert np.all(tr.quaternion[..., 0] >= 0.0)
    m = tr.metadata
    assert m["model"] == "f16" and m["jsbsim_version"].startswith("1.")
    assert "Earth rotation" in m["earth"] or "rotating" in m["earth"]
    assert m["trim"]["airspeed_kt"] == pytest.approx(300.0, abs=1e-6)
    assert m["stick_commands"].shape == (1, 1001, 4)
    assert m["fbw_override"] == 1 and m["seeds"] == [None]
    assert tr.commands[0, 150, 0] > 15 * DEG  # the Phase III pull is commanded at 1.5 s


@needs_jsbsim
def test_batch_stacks_runs(tmp_path):
    tr = J.fly_jsbsim("phase2", batch=2, duration=2.0)
    assert tr.n_runs == 2 and tr.n_samples == 201
    np.testing.assert_array_equal(tr.omega[0], tr.omega[1])  # calm air: identical runs
    back = Trajectory.load(tr.save(tmp_path / "jsb.npz"))
    np.testing.assert_array_equal(back.specific_force, tr.specific_force)


@needs_jsbsim
def test_attitude_is_the_integral_of_the_body_rates(calm, severe):
    """Trapezoidal quaternion integration of the recorded rates reproduces JSBSim's attitude.

    Tolerance 0.03 deg over 10 s: JSBSim integrates the attitude with its own rule (here
    Adams-Bashforth 2, equivalent to the trapezoid to second order) and relative to a local
    NED frame that turns with the aircraft's motion over the round, rotating Earth (transport
    rate V/R = 2.4e-5 rad/s, 0.014 deg in 10 s; the rates are Earth-relative, so Earth rate
    itself drops out).  Removing the transport rate leaves under 0.01 deg in calm air.
    """
    for name, tr in [*calm.items(), ("phase3 severe", severe)]:
        q, w, v = tr.quaternion[0], tr.omega[0], tr.velocity_ned[0]
        err = _angle_deg(_integrate(q[0], w, tr.dt), q)
        rho = np.stack([v[:, 1] / R_EARTH, -v[:, 0] / R_EARTH, np.zeros(len(v))], axis=-1)
        err_t = _angle_deg(_integrate(q[0], w - quat_rotate(quat_conjugate(q), rho), tr.dt), q)
        print(f"{name}: attitude from integrated rates, max error {err.max():.4f} deg, "
              f"{err_t.max():.4f} deg without the transport rate")
        assert err.max() < 0.03, name
        if "severe" not in name:
            assert err_t.max() < 0.01, name


@needs_jsbsim
def test_omega_dot_is_the_derivative_jsbsim_integrated(calm, severe):
    """``accelerations/pdot..`` at t_k drive JSBSim's AB2 rate step: exact to round-off."""
    for tr in [*calm.values(), severe]:
        w, wd, dt = tr.omega[0], tr.omega_dot[0], tr.dt
        ab2 = 1.5 * wd[1:-1] - 0.5 * wd[:-2]
        np.testing.assert_allclose((w[2:] - w[1:-1]) / dt, ab2, atol=1e-6)


@needs_jsbsim
def test_specific_force_matches_forces_over_mass_and_the_load_factors():
    raw = J.fly_jsbsim_raw("phase3", turbulence="moderate", seed=5, duration=5.0)
    tr = J.fly_jsbsim("phase3", duration=5.0)
    from dualarc.units import LBF, SLUG

    f_raw = (np.stack([raw["fx_lbs"], raw["fy_lbs"], raw["fz_lbs"]], -1) * LBF
             / (raw["mass_slugs"][:, None] * SLUG))
    # the load factors, read one step late (accelerations/N? lag), are the same forces / m g0
    n_next = np.stack([raw["nx_next"], raw["ny_next"], -raw["nz_next"]], -1)
    np.testing.assert_allclose(f_raw, G0 * n_next, atol=1e-6)
    # read at the same step they do not match: the lag is real
    n_same = np.stack([raw["nx"], raw["ny"], -raw["nz"]], -1)
    assert np.abs(f_raw - G0 * n_same).max() > 0.05
    assert tr.metadata["load_factor_check_m_s2"] < 1e-6


@needs_jsbsim
def test_level_trimmed_flight_gives_minus_g_and_holds():
    level = J.JsbsimManoeuvre("level", "straight and level, loops holding zero rates")
    tr = J.fly_jsbsim(level)
    f = tr.specific_force[0]
    th = tr.euler[0, :, 1]
    g = np.linalg.norm(f, axis=-1)
    print(f"level: f = {f[0].round(4)} m/s^2, |f| = {g.mean():.4f}, theta = "
          f"{th[0] / DEG:.3f} deg")
    # about (0, 0, -9.81): body axes pitched up by the trim angle of attack
    np.testing.assert_allclose(f, np.stack([g * np.sin(th), 0 * th, -g * np.cos(th)], -1),
                               atol=1e-3)
    assert np.allclose(f, [0.0, 0.0, -G0], atol=0.9)
    # JSBSim's gravity on the equator at 20,000 ft less the centrifugal term: 9.76 m/s^2
    assert g == pytest.approx(9.7615, abs=0.002)
    assert np.abs(tr.acceleration_body[0]).max() < 1e-3
    assert np.ptp(tr.airspeed[0]) < 0.05 * KT
    assert np.abs(tr.position_ned[0, :, 2]).max() < 2.0 * FT
    assert np.ptp(th) < 0.05 * DEG
    assert np.abs(tr.omega[0]).max() < 0.01 * DEG


@needs_jsbsim
def test_acceleration_body_is_the_derivative_of_the_velocity_in_calm_air(calm):
    """``a = f + g_eff`` against ``dV_b/dt + w x V_b`` (central differences): within 0.05 m/s^2
    (the Coriolis term JSBSim applies and the project's flat Earth omits, <= 0.023 m/s^2, plus
    the difference error)."""
    for name, tr in calm.items():
        vb, w, dt = tr.velocity_body[0], tr.omega[0], tr.dt
        a_kin = (vb[2:] - vb[:-2]) / (2 * dt) + np.cross(w[1:-1], vb[1:-1])
        err = np.abs(tr.acceleration_body[0, 1:-1] - a_kin).max()
        print(f"{name}: |a - dV/dt - w x V| max {err:.4f} m/s^2")
        assert err < 0.05, name
        np.testing.assert_allclose(quat_rotate(tr.quaternion[0], vb), tr.velocity_ned[0],
                                   atol=1e-6)
        v_int = np.concatenate([np.zeros((1, 3)), np.cumsum(
            0.5 * (tr.velocity_ned[0, 1:] + tr.velocity_ned[0, :-1]) * dt, axis=0)])
        assert np.abs(tr.position_ned[0] - v_int).max() < 0.1


@needs_jsbsim
def test_manoeuvres_reach_the_thesis_envelope(calm):
    peaks = {}
    for name, tr in calm.items():
        w = np.abs(tr.omega[0]) / DEG
        nz = tr.load_factor[0]
        peaks[name] = (w[:, 0].max(), w[:, 1].max(), nz.max(), nz.min(),
                       np.abs(tr.beta[0]).max() / DEG)
        print(f"{name}: peak p {peaks[name][0]:.1f} deg/s, q {peaks[name][1]:.1f} deg/s, "
              f"n_z {nz.min():.2f}..{nz.max():.2f} g, |beta| <= {peaks[name][4]:.2f} deg, "
              f"largest pitch step {np.abs(np.diff(tr.euler[0, :, 1])).max() / DEG:.4f} deg, "
              f"roll step {np.abs(np.diff(tr.euler[0, :, 0])).max() / DEG:.4f} deg")
    p1, p2, p3 = peaks["phase1"], peaks["phase2"], peaks["phase3"]
    assert 18 < p1[1] < 24 and 3.0 < p1[2] < 4.0 and p1[0] < 0.5  # pitch only
    assert 19 < p2[0] < 26 and p2[1] < 1.0 and p2[4] < 1.0  # roll only, coordinated
    assert 18 < p3[0] < 26 and 18 < p3[1] < 24 and 2.8 < p3[2] < 4.0
    # surfaces and commands are recorded, in the project's sign conventions
    tr = calm["phase1"]
    k = int(np.argmax(tr.commands[0, :, 0]))
    assert tr.controls[0, k - 30, 0] < tr.metadata["trim"]["elevator_deg"] * DEG  # pull: TE up
    tr = calm["phase2"]
    assert tr.controls[0, 110:130, 1].min() < 0  # rolling right: project aileron negative


@needs_jsbsim
def test_turbulence_gusts_and_seeds(severe):
    tr = severe
    gust_peak = np.abs(tr.gust_velocity).max() / FT
    print(f"severe Milspec: gust peak {gust_peak:.1f} ft/s, gust rate peak "
          f"{np.abs(tr.gust_rates).max() / DEG:.1f} deg/s")
    assert 20 < gust_peak < 120
    assert np.abs(tr.gust_rates).max() > 0.01
    assert tr.metadata["turbulence"]["severity"] == 6
    assert len(tr.metadata["seeds"]) == 1 and tr.metadata["seeds"][0] > 0
    # same seed, same record; another seed, another record
    again = J.fly_jsbsim("phase3", turbulence="severe", rng=np.random.default_rng(11))
    for name in ("omega", "specific_force", "gust_velocity", "controls"):
        np.testing.assert_array_equal(getattr(again, name), getattr(tr, name))
    other = J.fly_jsbsim("phase3", turbulence="severe", rng=np.random.default_rng(12))
    assert not np.allclose(other.gust_velocity, tr.gust_velocity)
    # gusts: the rotated Milspec output is body minus air-relative velocity (as the project)
    raw = J.fly_jsbsim_raw("phase2", turbulence="light", seed=3, duration=3.0)
    rec = J._record(raw)
    v_air = np.stack([raw["u_aero"], raw["v_aero"], raw["w_aero"]], -1) * FT
    np.testing.assert_allclose(rec["gust_velocity"], rec["velocity_body"] - v_air, atol=1e-6)
    assert np.abs(rec["gust_velocity"]).max() > 0.1
    # the batch draws one seed per run
    two = J.fly_jsbsim("phase1", turbulence="light", rng=np.random.default_rng(1), batch=2,
                       duration=2.0)
    assert two.n_runs == 2 and len(set(two.metadata["seeds"])) == 2
    assert not np.allclose(two.gust_velocity[0], two.gust_velocity[1])


@needs_jsbsim
def test_input_checks():
    with pytest.raises(ValueError, match="rng"):
        J.fly_jsbsim("phase1", turbulence="severe")
    with pytest.raises(ValueError, match="scenario"):
        J.fly_jsbsim("phase4")
    with pytest.raises(ValueError, match="turbulence"):
        J.fly_jsbsim("phase1", turbulence="extreme", rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match="batch"):
        J.fly_jsbsim("phase1", batch=0)


@needs_jsbsim
def test_feasibility_study_flies_jsbsim():
    from dualarc.studies.feasibility import CaseConfig, fly

    cfg = CaseConfig(scenario="phase2", runs=2, plant="jsbsim", duration=2.0)
    tr = fly(cfg, np.random.default_rng(0))
    assert tr.n_runs == 2 and tr.metadata["plant"] == "jsbsim"


@needs_jsbsim
def test_banked_turn_holds_bank_and_load_factor():
    """``turn60``: 20 s level, roll into 60 deg of bank over 20-25 s, hold the level turn to
    85 s, roll out over 85-90 s, level to 100 s (the manoeuvre's default duration)."""
    tr = J.fly_jsbsim("turn60")
    assert tr.n_samples == 10001 and tr.time[-1] == pytest.approx(100.0)
    for name in ("quaternion", "omega", "specific_force", "acceleration_body", "position_ned",
                 "velocity_ned", "controls", "commands"):
        assert np.all(np.isfinite(getattr(tr, name))), name
    t = tr.time
    hold = (t >= 30.0) & (t <= 85.0)
    phi = tr.euler[0, :, 0] / DEG
    nz = tr.load_factor[0]
    dh = -tr.position_ned[0, :, 2]
    print(f"turn60 JSBSim: hold bank mean {phi[hold].mean():.2f} deg "
          f"({phi[hold].min():.2f}..{phi[hold].max():.2f}), n_z mean {nz[hold].mean():.3f} g, "
          f"|f| / g0 {np.linalg.norm(tr.specific_force[0, hold], axis=-1).mean() / G0:.3f}, "
          f"altitude change {dh.min():.1f}..{dh.max():.1f} m, |beta| <= "
          f"{np.abs(tr.beta[0, hold]).max() / DEG:.2f} deg in the hold")
    assert phi[hold].mean() == pytest.approx(60.0, abs=3.0)
    assert nz[hold].mean() == pytest.approx(1.0 / np.cos(60.0 * DEG), rel=0.1)
    assert np.abs(phi[(t < 20.0) | (t > 92.0)]).max() < 1.0  # wings level before and after
    assert np.abs(dh).max() < 30.0  # level turn (altitude hold)
    assert np.abs(tr.beta[0, hold]).max() < 1.0 * DEG  # coordinated
    np.testing.assert_allclose(tr.commands[0, hold, 3], 60.0 * DEG, atol=1e-12)
