"""The 6-DOF plant: analytic oracles, trim, consistency of the truth record, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from dualarc.attitude import quat_error_angle, quat_rotate, rotvec_to_quat
from dualarc.plant import kernel as K
from dualarc.plant.aircraft import THESIS_AIRCRAFT, AircraftParameters, SurfaceLimits
from dualarc.plant.atmosphere import THESIS_DENSITY, air_density
from dualarc.plant.simulate import (
    FlightCondition,
    Inputs,
    _pack,
    derivative,
    simulate,
    trim,
)
from dualarc.trajectory import Trajectory
from dualarc.units import DEG, FT, G0, KT, SLUG_PER_FT3

VACUUM = FlightCondition(gravity=0.0, aerodynamics=False)


def _free_state(omega, q0=(1.0, 0.0, 0.0, 0.0), v=(100.0, 0.0, 0.0)):
    x = np.zeros(13)
    x[3:6] = v
    x[6:10] = q0
    x[10:13] = omega
    return x


def test_integrator_matches_closed_form_quaternion_at_constant_rate():
    """Eq 2.52: with no torque and an isotropic body the rate stays constant; RK4 must track
    the closed-form attitude to better than 1e-9 rad over 10 s."""
    sphere = AircraftParameters(ixx=5.0e4, iyy=5.0e4, izz=5.0e4, ixy=0.0)
    omega = np.array([0.3, -0.5, 0.8])  # rad/s, |w| ~ 1
    q_init = rotvec_to_quat(np.array([0.2, -0.1, 0.4]))
    traj = simulate(10.0, dt=0.01, aircraft=sphere, condition=VACUUM,
                    initial=_free_state(omega, q_init))
    t = traj.time
    closed = np.array([np.asarray(_closed_form(q_init, omega, ti)) for ti in t])
    err = quat_error_angle(traj.quaternion[0], closed)
    print(f"max attitude error vs Eq 2.52 over 10 s: {err.max():.3e} rad")
    assert err.max() < 1e-9
    np.testing.assert_allclose(traj.omega[0], np.broadcast_to(omega, (t.size, 3)), atol=1e-13)


def _closed_form(q0, omega, t):
    from dualarc.attitude import omega_matrix

    w = np.linalg.norm(omega)
    Km = omega_matrix(omega)
    return (np.eye(4) * np.cos(w * t / 2) + 2.0 / w * Km * np.sin(w * t / 2)) @ q0


def test_torque_free_body_conserves_momentum_and_energy():
    """Full thesis inertia tensor (including the published I_xy), aerodynamics and gravity
    off: the NED angular momentum and the rotational kinetic energy are invariants.  RK4 at
    dt = 0.01 s keeps both to a relative 1e-9 over 10 s (truncation error ~ (|w| dt)^5)."""
    omega = np.array([0.8, 0.3, -0.4])
    traj = simulate(10.0, dt=0.01, condition=VACUUM, initial=_free_state(omega))
    inertia = THESIS_AIRCRAFT.inertia
    w = traj.omega[0]
    h_body = w @ inertia.T
    h_ned = quat_rotate(traj.quaternion[0], h_body)
    energy = 0.5 * np.einsum("ni,ni->n", w, h_body)
    dh = np.linalg.norm(h_ned - h_ned[0], axis=1).max() / np.linalg.norm(h_ned[0])
    de = np.abs(energy - energy[0]).max() / energy[0]
    print(f"relative drift over 10 s: momentum {dh:.2e}, energy {de:.2e}")
    assert dh < 1e-9
    assert de < 1e-9
    # the rate itself is not constant (the body tumbles), so the test is not trivial
    assert np.ptp(w, axis=0).max() > 0.05


def test_trim_at_thesis_condition():
    """300 kt TAS, 20,000 ft, straight and level: residual accelerations vanish and the
    published set trims where findings.md section 4 says it does."""
    isa = trim()
    summary = isa.summary()
    print("ISA trim:", summary)
    assert np.max(np.abs(isa.residual[:3])) < 1e-9  # m/s^2
    assert np.max(np.abs(isa.residual[3:])) < 1e-9  # rad/s^2
    assert summary["alpha_deg"] == pytest.approx(-1.0, abs=0.1)
    assert summary["elevator_deg"] == pytest.approx(16.6, abs=0.2)
    thesis = trim(condition=FlightCondition(density="thesis"))
    print("thesis-density trim:", thesis.summary())
    assert thesis.summary()["alpha_deg"] == pytest.approx(-2.3, abs=0.1)
    assert thesis.summary()["elevator_deg"] == pytest.approx(19.5, abs=0.2)
    assert thesis.thrust > 0 and isa.thrust > 0


def test_trimmed_aircraft_holds_its_state_for_10_s():
    tr = trim()
    traj = simulate(10.0, initial=tr)
    dv = np.abs(traj.airspeed[0] - tr.condition.airspeed).max()
    dtheta = np.abs(traj.euler[0, :, 1] - tr.theta).max()
    dh = np.abs(traj.position_ned[0, :, 2] - traj.position_ned[0, 0, 2]).max()
    print(f"hands-off 10 s: dV {dv:.2e} m/s, dtheta {dtheta:.2e} rad, dh {dh:.2e} m")
    assert dv < 1e-6 and dtheta < 1e-8 and dh < 1e-5
    np.testing.assert_allclose(traj.load_factor[0], np.cos(tr.theta), atol=1e-9)


def test_free_response_from_a_disturbed_trim_stays_near_trim():
    """A 2 deg/s pitch-rate kick: the short period damps out and the aircraft stays near
    trim over 10 s (no divergence)."""
    tr = trim()
    x0 = tr.state.copy()
    x0[11] = 2.0 * DEG
    traj = simulate(10.0, initial=x0, base_controls=tr.controls)
    q = np.abs(traj.omega[0, :, 1])
    assert q[-200:].max() < 0.5 * q[0]
    assert np.abs(traj.airspeed[0] - tr.condition.airspeed).max() < 2.0  # m/s
    assert np.abs(traj.alpha[0] - tr.alpha).max() < 3.0 * DEG


def test_alpha_dot_solution_matches_finite_differences_and_specific_force_is_consistent():
    """The closed-form alpha-dot (no algebraic loop) equals d(alpha)/dt of the flown record,
    and the recorded specific force equals the inertial acceleration minus gravity."""
    from dualarc.plant.scenarios import run_scenario

    traj = run_scenario("phase3")
    dt = traj.dt
    alpha = traj.alpha[0]
    fd = (alpha[2:] - alpha[:-2]) / (2 * dt)
    ad = traj.alpha_dot[0, 1:-1]
    scale = np.abs(ad).max()
    assert scale > 0.1  # the manoeuvre really moves alpha
    # controls are held per step, so compare away from the discontinuities of the derivative
    assert np.median(np.abs(fd - ad)) < 1e-3 * scale
    v_ned = traj.velocity_ned[0]
    a_fd = (v_ned[2:] - v_ned[:-2]) / (2 * dt)
    f_ned = quat_rotate(traj.quaternion[0, 1:-1], traj.specific_force[0, 1:-1])
    gravity = np.array([0.0, 0.0, G0])
    resid = a_fd - (f_ned + gravity)
    assert np.median(np.linalg.norm(resid, axis=1)) < 1e-3 * np.linalg.norm(a_fd, axis=1).max()


def test_alpha_dot_terms_enter_lift_and_pitching_moment():
    """Switching C_L_alphadot and C_m_alphadot off changes the open-loop short-period
    response to an elevator step: the terms are live (C_m_alphadot = -11 dominates the
    pitch damping of the published set)."""
    from dataclasses import replace

    step = Inputs(elevator=lambda t: np.where(t > 0.5, -2 * DEG, 0.0))
    base = simulate(4.0, inputs=step)
    aero0 = replace(THESIS_AIRCRAFT.aero, CLalphadot=0.0, Cmalphadot=0.0)
    no_ad = simulate(4.0, inputs=step, aircraft=replace(THESIS_AIRCRAFT, aero=aero0))
    diff = np.abs(base.omega[0, :, 1] - no_ad.omega[0, :, 1]).max()
    assert diff > 0.5 * DEG


def test_derivative_alpha_dot_is_the_fixed_point():
    """At an arbitrary state the returned alpha-dot reproduces itself: evaluating the force
    with it gives back the same w_dot, u_dot (checked by a direct fixed-point residual)."""
    tr = trim()
    x = tr.state.copy()
    x[5] += 8.0  # w perturbation -> alpha away from trim
    x[11] = 0.1
    c = tr.controls.copy()
    c[0] -= 3 * DEG
    xdot, aux = derivative(x, c)
    u, w = x[3], x[5]
    implied = (u * xdot[5] - w * xdot[3]) / (u * u + w * w)
    assert implied == pytest.approx(aux["alpha_dot"], rel=1e-12, abs=1e-15)


def test_batch_equals_single_runs():
    from dualarc.plant.scenarios import run_scenario

    rng = np.random.default_rng(5)
    batch = run_scenario("phase2", turbulence="moderate", rng=rng, batch=3)
    from dualarc.plant.simulate import ControlLaw  # noqa: F401  (import kept local)
    from dualarc.plant.turbulence import GustRecord

    for b in range(3):
        gust = GustRecord(time=batch.time, velocity=batch.gust_velocity[b : b + 1],
                          rates=batch.gust_rates[b : b + 1], sigma=(0, 0, 0),
                          scale_length=(0, 0, 0))
        from dualarc.plant.scenarios import get_scenario

        sc = get_scenario("phase2")
        single = simulate(sc.duration, inputs=sc.inputs, law=sc.law, gusts=gust)
        np.testing.assert_array_equal(single.quaternion[0], batch.quaternion[b])
        np.testing.assert_array_equal(single.specific_force[0], batch.specific_force[b])


def test_pure_python_kernel_equals_compiled_kernel():
    """The numba-compiled loop and its plain-Python source give the same numbers."""
    tr = trim()
    n = 50
    dt = 0.01
    phys, aero, inertia, inv, lo, hi = _pack(THESIS_AIRCRAFT, FlightCondition())
    rng = np.random.default_rng(1)
    gusts = rng.normal(0.0, 3.0, (1, n + 1, 6)) * np.array([1, 1, 1, 0.01, 0.01, 0.01])
    cmds = np.zeros((1, n + 1, K.N_CMD))
    cmds[0, :, K.C_Q] = 0.2
    cmds[0, :, K.C_P] = -0.3
    cmds[0, :, K.C_V] = tr.condition.airspeed
    ffs = np.broadcast_to(tr.controls, (1, n + 1, 5)).copy()
    gains = np.array([[3.0, 6.0, 1.0, 2.0, 2.0, 1.0, 2000.0, 200.0, 2.0]])
    loops = np.ones((1, K.N_LOOPS))
    outs = []
    for fn in (K.simulate_batch, K.simulate_batch.py_func):
        st = np.empty((1, n + 1, 13))
        co = np.empty((1, n + 1, 5))
        au = np.empty((1, n + 1, K.N_AUX))
        fn(tr.state[None, :], n, dt, gusts, cmds, ffs, gains, loops, phys, aero, inertia, inv,
           lo, hi, st, co, au)
        outs.append((st, co, au))
    for a, b in zip(outs[0], outs[1], strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)


def test_surface_limits_are_enforced():
    limits = SurfaceLimits(elevator=(-10 * DEG, 20 * DEG))
    ac = AircraftParameters(limits=limits)
    traj = simulate(3.0, aircraft=ac, inputs=Inputs(pitch_rate=lambda t: 2.0 + 0 * t,
                                                    loops=("pitch",)))
    de = traj.controls[0, :, 0]
    assert de.min() >= -10 * DEG - 1e-15 and de.max() <= 20 * DEG + 1e-15
    assert np.isclose(de.min(), -10 * DEG)  # the command really saturates


def test_open_loop_surface_inputs_as_time_functions():
    """A 2 deg elevator step (open loop, increment on trim) pitches the nose down."""
    traj = simulate(2.0, inputs=Inputs(elevator=lambda t: np.where(t > 0.5, 2 * DEG, 0.0)))
    assert traj.controls[0, -1, 0] == pytest.approx(trim().elevator + 2 * DEG)
    assert traj.omega[0, -1, 1] < -0.5 * DEG


def test_density_models():
    assert air_density(20000 * FT) / SLUG_PER_FT3 == pytest.approx(0.0012673, rel=2e-3)
    assert THESIS_DENSITY / SLUG_PER_FT3 == pytest.approx(0.001496, rel=1e-12)
    assert air_density(0.0) == pytest.approx(1.225, rel=1e-4)
    with pytest.raises(ValueError, match="model"):
        air_density(1000.0, "mars")


def test_trajectory_save_load_round_trip(tmp_path):
    traj = simulate(1.0, metadata={"note": "round trip"})
    path = traj.save(tmp_path / "run")
    back = Trajectory.load(path)
    assert back.metadata["note"] == "round trip"
    for name in ("time", "quaternion", "specific_force", "controls", "euler"):
        np.testing.assert_array_equal(getattr(back, name), getattr(traj, name))
    with pytest.raises(FileNotFoundError):
        Trajectory.load(tmp_path / "missing.npz")


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"duration": -1.0}, "duration"),
        ({"duration": float("nan")}, "duration"),
        ({"duration": 1.0, "dt": 0.0}, "dt"),
        ({"duration": 1.005, "dt": 0.01}, "multiple"),
        ({"duration": 1.0, "inputs": Inputs(elevator=lambda t: np.nan * t)}, "elevator"),
        ({"duration": 1.0, "inputs": Inputs(aileron=np.zeros(7))}, "aileron"),
        ({"duration": 1.0, "initial": np.zeros(12)}, "initial"),
        ({"duration": 1.0, "initial": np.zeros(13)}, "unit quaternion"),
    ],
)
def test_bad_simulation_input_gives_clear_errors(kwargs, match):
    with pytest.raises((ValueError, TypeError), match=match):
        simulate(**kwargs)


def test_bad_conditions_and_parameters():
    with pytest.raises(ValueError, match="airspeed"):
        FlightCondition(airspeed=-5.0)
    with pytest.raises(ValueError, match="density"):
        FlightCondition(density="dense")
    with pytest.raises(ValueError, match="mass"):
        AircraftParameters(mass=0.0)
    with pytest.raises(ValueError, match="loops"):
        Inputs(loops=("warp",))
    with pytest.raises(ValueError, match="elevator"):
        SurfaceLimits(elevator=(0.1, -0.1))
    with pytest.raises(RuntimeError, match="limits"):
        trim(condition=FlightCondition(airspeed=80 * KT))
