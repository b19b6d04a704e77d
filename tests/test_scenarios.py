"""The thesis's manoeuvres land on the envelope the text fixes (findings.md section 5)."""

from __future__ import annotations

import numpy as np
import pytest

from dualarc.plant.scenarios import SCENARIOS, Scenario, get_scenario, pulse, run_scenario
from dualarc.plant.simulate import Inputs
from dualarc.units import DEG, to_deg, to_ft

# Envelope (thesis text): peak pitch rate about 20 deg/s (0.1985 deg per 0.01 s step), peak roll
# rate about 22 deg/s (0.2206 deg per step), loads up to about 3.5 g.
PITCH_RATE = (18.0, 22.0)  # deg/s, calm air
ROLL_RATE = (20.0, 24.0)  # deg/s, calm air
LOAD_MAX = (2.8, 3.6)  # g, calm air, manoeuvres with a pull


def _peaks(traj):
    w = np.abs(to_deg(traj.omega))
    return {
        "p": w[..., 0].max(axis=1),
        "q": w[..., 1].max(axis=1),
        "nz": traj.load_factor.max(axis=1),
        "dtheta_step": np.abs(np.diff(to_deg(traj.euler[..., 1]), axis=1)).max(axis=1),
        "dphi_step": np.abs(np.diff(to_deg(traj.euler[..., 0]), axis=1)).max(axis=1),
        "gust_ft_s": np.abs(to_ft(traj.gust_velocity)).max(axis=1),
    }


@pytest.mark.parametrize("name", ["phase1", "phase2", "phase3"])
def test_calm_air_envelope(name):
    traj = run_scenario(name)
    pk = _peaks(traj)
    print(f"{name} calm: peak p {pk['p'][0]:.2f} deg/s, q {pk['q'][0]:.2f} deg/s, "
          f"n_max {pk['nz'][0]:.2f} g, max dtheta/step {pk['dtheta_step'][0]:.4f} deg, "
          f"max dphi/step {pk['dphi_step'][0]:.4f} deg")
    assert traj.time[-1] == pytest.approx(10.0)
    assert np.all(np.isfinite(traj.quaternion))
    if name in ("phase1", "phase3"):
        assert PITCH_RATE[0] <= pk["q"][0] <= PITCH_RATE[1]
        assert LOAD_MAX[0] <= pk["nz"][0] <= LOAD_MAX[1]
    else:
        assert pk["q"][0] < 2.0  # transverse manoeuvre: no pitch manoeuvre
        assert pk["nz"][0] < 1.2
    if name in ("phase2", "phase3"):
        assert ROLL_RATE[0] <= pk["p"][0] <= ROLL_RATE[1]
    else:
        assert pk["p"][0] < 1.0  # longitudinal manoeuvre stays in its plane
    # the thesis's largest attitude change per 0.01 s step: 0.1985 deg pitch, 0.2206 deg roll
    if name == "phase1":
        assert pk["dtheta_step"][0] == pytest.approx(0.1985, abs=0.02)
    if name == "phase2":
        assert pk["dphi_step"][0] == pytest.approx(0.2206, abs=0.02)


@pytest.mark.parametrize("name", ["phase1", "phase2", "phase3"])
def test_turbulent_envelope_over_seeds(name):
    """Severe von Karman turbulence (thesis: peaks of 50-60 ft/s) over 30 seeds: gust peaks,
    rates and loads stay in the thesis's envelope in the median."""
    traj = run_scenario(name, turbulence=True, rng=np.random.default_rng(2024), batch=30)
    pk = _peaks(traj)
    med = {k: np.median(v, axis=0) for k, v in pk.items()}
    print(f"{name} severe (median of 30): p {med['p']:.1f} deg/s, q {med['q']:.1f} deg/s, "
          f"n_max {med['nz']:.2f} g, gust peaks {np.round(med['gust_ft_s'], 1)} ft/s; "
          f"worst n_max {pk['nz'].max():.2f} g")
    assert traj.metadata["diverged_runs"] == []
    # 10 s gust peaks: 1.9-2.1 sigma in the median with sigma = 21.05 ft/s (turbulence.md)
    assert np.all((med["gust_ft_s"] > 35.0) & (med["gust_ft_s"] < 55.0))
    assert pk["gust_ft_s"].max() > 50.0  # some runs reach the thesis's 50-60 ft/s
    if name != "phase2":
        assert PITCH_RATE[0] <= med["q"] <= PITCH_RATE[1] + 1.0
        assert med["nz"] <= 3.6
        assert pk["nz"].max() < 4.5
    if name != "phase1":
        assert ROLL_RATE[0] <= med["p"] <= ROLL_RATE[1]


def test_same_seed_same_trajectory_and_different_seed_differs():
    a = run_scenario("phase3", turbulence="severe", rng=np.random.default_rng(11))
    b = run_scenario("phase3", turbulence="severe", rng=np.random.default_rng(11))
    c = run_scenario("phase3", turbulence="severe", rng=np.random.default_rng(12))
    np.testing.assert_array_equal(a.quaternion, b.quaternion)
    np.testing.assert_array_equal(a.gust_velocity, b.gust_velocity)
    assert np.abs(a.quaternion - c.quaternion).max() > 1e-3


def test_user_defined_scenario_any_duration():
    sc = Scenario(
        "my-roll",
        "a 5 s roll doublet flown with the aileron loop",
        Inputs(roll_rate=lambda t: 10 * DEG * (pulse(t, 0.5, 1.5) - pulse(t, 2.5, 3.5)),
               loops=("roll", "yaw")),
        duration=5.0,
    )
    traj = run_scenario(sc)
    assert traj.time[-1] == pytest.approx(5.0)
    assert to_deg(traj.omega[0, :, 0]).max() == pytest.approx(10.0, abs=1.0)
    longer = get_scenario("phase3").with_options(duration=50.0)
    assert run_scenario(longer).time[-1] == pytest.approx(50.0)


def test_scenarios_are_documented():
    for name, sc in SCENARIOS.items():
        assert sc.name == name and len(sc.description) > 20
        assert sc.duration == (100.0 if name.startswith("turn") else 10.0) and sc.dt == 0.01


def test_bad_scenario_input():
    with pytest.raises(ValueError, match="scenario"):
        get_scenario("phase4")
    with pytest.raises(ValueError, match="level"):
        run_scenario("phase1", turbulence="hurricane", rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match="rng"):
        run_scenario("phase1", turbulence=True)
    with pytest.raises(TypeError, match="rng"):
        run_scenario("phase1", turbulence=True, rng=42)
    with pytest.raises(TypeError, match="turbulence"):
        run_scenario("phase1", turbulence=3.5)
    with pytest.raises(ValueError, match="duration"):
        Scenario("x", "y", Inputs(), duration=-10.0)


# Banked turns: the hold of the level turn is 25-85 s (bank ramps over 20-25 s and 85-90 s).
TURN_HOLD = (30.0, 85.0)


@pytest.mark.parametrize(("name", "turbulence"),
                         [("turn60", None), ("turn60", True), ("turn30", None)])
def test_banked_turn_holds_bank_load_factor_and_altitude(name, turbulence):
    bank = float(name[4:])
    rng = np.random.default_rng(0) if turbulence else None
    traj = run_scenario(name, turbulence=turbulence, rng=rng)
    t = traj.time
    hold = (t >= TURN_HOLD[0]) & (t <= TURN_HOLD[1])
    phi = to_deg(traj.euler[0, :, 0])
    nz = traj.load_factor[0]
    h = -traj.position_ned[0, :, 2]
    dh = h - h[0]
    print(f"{name} {'severe' if turbulence else 'calm'}: hold bank mean {phi[hold].mean():.2f} "
          f"deg ({phi[hold].min():.2f}..{phi[hold].max():.2f}), n_z mean {nz[hold].mean():.3f} g "
          f"({nz[hold].min():.2f}..{nz[hold].max():.2f}), altitude change {dh.min():.1f}.."
          f"{dh.max():.1f} m (end {dh[-1]:.1f} m), |beta| over the run <= "
          f"{to_deg(np.abs(traj.beta[0])).max():.2f} deg")
    assert traj.time[-1] == pytest.approx(100.0)
    assert traj.metadata["diverged_runs"] == []
    for field_ in ("quaternion", "omega", "specific_force", "position_ned", "velocity_ned",
                   "controls", "commands"):
        assert np.all(np.isfinite(getattr(traj, field_))), field_
    assert phi[hold].mean() == pytest.approx(bank, abs=3.0)
    assert nz[hold].mean() == pytest.approx(1.0 / np.cos(bank * DEG), rel=0.1)
    # wings level before and after, level flight throughout (altitude loop)
    level = (t < 20.0) | (t > 92.0)
    assert np.abs(phi[level]).max() < (3.0 if turbulence else 0.01)
    assert np.abs(dh).max() < (50.0 if turbulence else 5.0)
    if not turbulence:
        assert np.ptp(phi[hold]) < 0.5 and np.ptp(nz[hold]) < 0.05
        assert np.abs(to_deg(traj.beta[0, hold])).max() < 0.1
        # the specific force stays on body z: the accelerometer sees no bank
        f = traj.specific_force[0, hold]
        assert np.abs(f[:, 1]).max() < 0.05 and np.all(f[:, 2] < 0.0)
