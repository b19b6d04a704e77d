"""Two gyro-bias observations in one run (issue 19, "two instances of one model get two column
sets"): each :class:`BiasObservation` has its own input columns, noise, gate decision, flag
bits, innovation and NIS slots; both are fused, in either order, by every path that runs the
compiled loop (``estimate``, ``estimate_to_disk``, ``AttitudeFilter``); a third is refused."""

from __future__ import annotations

import numpy as np
import pytest

from dualarc.estimators import filter_kernel as K
from dualarc.estimators.array_rates import UNINFORMATIVE_STD, ArrayRates
from dualarc.estimators.filter import (
    AttitudeFilter,
    FilterConfig,
    estimate,
    estimate_to_disk,
)
from dualarc.estimators.models import BiasObservation, Gravity, check_claims
from dualarc.estimators.models.bias import (
    F_BIASOBS2_GATED,
    F_BIASOBS2_USED,
    F_BIASOBS_GATED,
    F_BIASOBS_USED,
    I_BIAS,
    I_BIAS2,
    MAX_BIAS_OBSERVATIONS,
    NIS_BIAS,
    NIS_BIAS2,
)
from dualarc.sensors.log import SensorLog
from dualarc.units import DEG

N, RATE = 3000, 100.0
TRUE_BIAS = np.array([0.3, -0.2, 0.25]) * DEG
#: The cfg of every run here: the gyro's white noise as simulated.
CFG = FilterConfig(gyro_noise=0.002, gyro_sample="instantaneous")
STD_A, STD_B = 0.05 * DEG, 0.08 * DEG


def _log(seed: int = 3) -> SensorLog:
    """A still, level IMU with a constant gyro bias (100 Hz, 30 s)."""
    rng = np.random.default_rng(seed)
    gyro = TRUE_BIAS + 0.002 * rng.standard_normal((N, 3))
    acc = np.array([0.0, 0.0, -9.80665]) + 0.03 * rng.standard_normal((N, 3))
    return SensorLog.from_arrays(gyro, acc, rate_hz=RATE, metadata={
        "gyro_noise_std": 0.002, "accel_noise_std": 0.03})


def _observed(rng: np.random.Generator, std: float, every: int, phase: int = 0) -> np.ndarray:
    """The true bias plus white noise of ``std`` at every ``every``-th sample, NaN between."""
    y = np.full((N, 3), np.nan)
    k = np.arange(phase, N, every)
    y[k] = TRUE_BIAS + std * rng.standard_normal((k.size, 3))
    return y


def _pair(seed: int = 11) -> tuple[BiasObservation, BiasObservation]:
    """Two independent references of the whole bias with their own noise and rates: A every
    2nd sample, B every 3rd (both at every 6th)."""
    rng = np.random.default_rng(seed)
    a = BiasObservation(_observed(rng, STD_A, 2), STD_A, name="reference A")
    b = BiasObservation(_observed(rng, STD_B, 3), STD_B, name="reference B")
    return a, b


def test_two_references_fuse_as_their_stacked_measurement():
    """Two instances observing the same bias are, for this linear observation, one
    measurement with the stacked information: where both are present the single instance
    gets ``y = (y_a / r_a + y_b / r_b) / (1 / r_a + 1 / r_b)`` with ``r = 1 / (1 / r_a + 1 /
    r_b)``, elsewhere the one present.  Sequential Kalman updates with independent noise
    equal the batch update, and the kernel applies the two corrections as one (their sum in
    the error state), so only rounding differs (at most 1e-15 rad/s, 1e-15 on the quaternion
    and 2e-14 relative on the std here; asserted to 1e-12).  The gate is off, since the two
    NIS (and so the gate's decisions) differ by design."""
    log = _log()
    a, b = _pair()
    cfg = FilterConfig(gyro_noise=0.002, gyro_sample="instantaneous", gate=None)
    both = estimate(log, Gravity(), a, b, config=cfg)
    ya, yb = a.values, b.values
    ra, rb = STD_A**2, STD_B**2
    fa, fb = np.isfinite(ya[:, 0]), np.isfinite(yb[:, 0])
    y = np.where(fa[:, None], ya, yb)
    r = np.where(fa, ra, rb)
    two = fa & fb
    r[two] = 1.0 / (1.0 / ra + 1.0 / rb)
    y[two] = (ya[two] / ra + yb[two] / rb) * r[two, None]
    stacked = estimate(log, Gravity(), BiasObservation(y, np.sqrt(r)[:, None] * np.ones(3)),
                       config=cfg)
    assert np.all((both.flags[0, fa] & F_BIASOBS_USED) > 0)
    assert np.all((both.flags[0, fb] & F_BIASOBS2_USED) > 0)
    np.testing.assert_allclose(both.bias, stacked.bias, rtol=0, atol=1e-12)
    np.testing.assert_allclose(both.quaternion, stacked.quaternion, rtol=0, atol=1e-12)
    np.testing.assert_allclose(both.std, stacked.std, rtol=1e-12, atol=0)
    # and B's information is used with B's noise: a random-walk bias observed at an
    # information rate I settles at a std of (q / I)^(1/4), so adding B (every 3rd sample,
    # its variance rb) to A (every 2nd, ra) shrinks it by that power of their rates' ratio
    alone = estimate(log, Gravity(), a, config=cfg)
    i_a, i_b = RATE / 2 / ra, RATE / 3 / rb
    np.testing.assert_allclose(both.std[0, -1, 3:6] / alone.std[0, -1, 3:6],
                               (i_a / (i_a + i_b)) ** 0.25, rtol=0.01)


def _axes_pair(seed: int = 12) -> tuple[BiasObservation, BiasObservation]:
    """A reference of the x and y bias (its z axis uninformative, as ``ArrayRates`` marks an
    axis it cannot see) and one of the z bias."""
    rng = np.random.default_rng(seed)
    xy = BiasObservation(_observed(rng, STD_A, 1), [STD_A, STD_A, UNINFORMATIVE_STD],
                         name="x/y reference")
    z = BiasObservation(_observed(rng, STD_B, 1), [UNINFORMATIVE_STD, UNINFORMATIVE_STD,
                                                   STD_B], name="z reference")
    return xy, z


def test_instances_on_different_axes_each_teach_their_own():
    """An x/y reference alone leaves the z bias at its prior, a z reference alone the x/y
    bias; with both, each axis is as certain as with the reference that sees it, and the
    estimate is the true bias on every axis."""
    log = _log()
    xy, z = _axes_pair()
    only_xy = estimate(log, xy, config=CFG)
    only_z = estimate(log, z, config=CFG)
    both = estimate(log, xy, z, config=CFG)
    s_xy, s_z, s = (e.std[0, -1, 3:6] for e in (only_xy, only_z, both))
    prior = CFG.bias_sigma
    assert np.all(s_xy[:2] < 0.05 * prior) and s_xy[2] > 0.9 * prior
    assert np.all(s_z[:2] > 0.9 * prior) and s_z[2] < 0.05 * prior
    np.testing.assert_allclose(s[:2], s_xy[:2], rtol=1e-3)
    np.testing.assert_allclose(s[2], s_z[2], rtol=1e-3)
    err = np.abs(both.bias[0, -1] - TRUE_BIAS)
    assert np.all(err < 3.0 * s)  # every axis learnt, within 3 sigma
    assert abs(only_xy.bias[0, -1, 2] - TRUE_BIAS[2]) > 0.5 * TRUE_BIAS[2]  # z not learnt


@pytest.mark.parametrize("pair", [_pair, _axes_pair], ids=["references", "axes"])
def test_the_order_of_the_two_does_not_change_the_estimate(pair):
    """The instances are given out in the models' order; swapped, the same observations are
    fused (their flags and NIS in the other instance's bits and slot), with the gate on.  The
    estimate agrees to rounding (the two corrections are summed before they are applied:
    applied one by one, their attitude increments would not commute, and the two orders
    differed by 2e-7 on the quaternion after 30 s here)."""
    log = _log()
    a, b = pair()
    ab = estimate(log, Gravity(), a, b, config=CFG)
    ba = estimate(log, Gravity(), b, a, config=CFG)
    np.testing.assert_allclose(ab.bias, ba.bias, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ab.quaternion, ba.quaternion, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ab.std, ba.std, rtol=1e-12, atol=0)

    def bits(flags, used, gated):
        return (flags & used) > 0, (flags & gated) > 0

    first = (F_BIASOBS_USED, F_BIASOBS_GATED)
    second = (F_BIASOBS2_USED, F_BIASOBS2_GATED)
    for x, y in ((first, second), (second, first)):
        for u, v in zip(bits(ab.flags[0], *x), bits(ba.flags[0], *y), strict=True):
            np.testing.assert_array_equal(u, v)


def test_a_third_bias_observation_is_refused(tmp_path):
    """The filter has two column sets for the gyro-bias observation: a third model (a
    ``BiasObservation`` or the accelerometer array's ``ArrayRates``, which hands its
    observation to one) is refused before anything runs, naming what they share."""
    log = _log()
    a, b = _pair()
    c = BiasObservation(a.values, STD_B, name="reference C")
    assert MAX_BIAS_OBSERVATIONS == 2
    for models in ((a, b, c), (ArrayRates(), a, b)):
        with pytest.raises(ValueError, match="gyro-bias observation") as err:
            check_claims(models)
        assert "fuses 2 of it" in str(err.value)
        assert type(models[-1]).__name__ in str(err.value)
    with pytest.raises(ValueError, match=r"gyro-bias observation.*fuses 2"):
        estimate(log, a, b, c, config=CFG)
    with pytest.raises(ValueError, match=r"gyro-bias observation.*fuses 2"):
        estimate_to_disk(log, tmp_path / "never", a, b, c, config=CFG)
    assert not (tmp_path / "never").exists()
    check_claims((ArrayRates(), a))  # two are fine, whichever kinds


def test_each_instance_reports_in_its_own_slot():
    """Each instance's innovation, NIS and flag bits are its own: A's NIS is finite exactly
    where A observes, B's where B does; B's reference fails (its x reads 2 deg/s off from
    15 s on) and only B is gated, A is still used; the health record has a source for each,
    A's mean NIS inside its chi-square band.  A run with one instance leaves the second's
    slots NaN and its bits clear."""
    log = _log()
    a, b = _pair()
    yb = b.values.copy()
    yb[1500:, 0] += 2.0 * DEG
    bad = BiasObservation(yb, STD_B, name="failing reference B")
    est = estimate(log, a, bad, config=CFG, innovations=True)  # nothing else moves the bias
    fa, fb = np.isfinite(a.values[:, 0]), np.isfinite(yb[:, 0])
    nis, innov, flags = est.nis[0], est.innovations[0], est.flags[0]
    assert est.nis.shape[-1] == K.N_NIS and est.innovations.shape[-1] == K.N_INNOV
    np.testing.assert_array_equal(np.isfinite(nis[:, NIS_BIAS]), fa)
    np.testing.assert_array_equal(np.isfinite(nis[:, NIS_BIAS2]), fb)
    np.testing.assert_array_equal(np.isfinite(innov[:, I_BIAS]), fa)
    np.testing.assert_array_equal(np.isfinite(innov[:, I_BIAS2]), fb)
    # where one observes alone, its innovation is its observation minus the bias before
    for y, i, only in ((a.values, I_BIAS, fa & ~fb), (yb, I_BIAS2, fb & ~fa)):
        k = np.flatnonzero(only[1:]) + 1
        np.testing.assert_array_equal(innov[k, i : i + 3], y[k] - est.bias[0, k - 1])
    used_a, gated_a = (flags & F_BIASOBS_USED) > 0, (flags & F_BIASOBS_GATED) > 0
    used_b, gated_b = (flags & F_BIASOBS2_USED) > 0, (flags & F_BIASOBS2_GATED) > 0
    np.testing.assert_array_equal(used_a, fa)
    assert not gated_a.any()
    assert used_b[:1500].sum() == fb[:1500].sum() and not gated_b[:1500].any()
    late = np.flatnonzero(fb[1500:]) + 1500
    assert gated_b[late].all() and not used_b[late].any()
    assert nis[late, NIS_BIAS2].min() > 100.0  # 2 deg/s against a std of 0.08 deg/s
    rec = est.metadata["health"]["runs"][0]
    ra, rb = rec["bias_observation"], rec["bias_observation #2"]
    assert ra["used"] == fa.sum() and ra["gated"] == 0
    assert rb["gated"] == late.size and rb["used"] == fb[:1500].sum()
    lo, hi = ra["nis_band_95"]
    assert lo <= ra["mean_nis"] <= hi
    assert any("bias_observation #2 gated" in r for r in rec["reasons"])
    one = estimate(log, a, config=CFG, innovations=True)
    assert np.isnan(one.nis[0, :, NIS_BIAS2]).all()
    assert np.isnan(one.innovations[0, :, I_BIAS2 : I_BIAS2 + 3]).all()
    assert not (one.flags[0] & (F_BIASOBS2_USED | F_BIASOBS2_GATED)).any()
    assert "bias_observation #2" not in one.metadata["health"]["runs"][0]


def test_long_log_and_replay_give_the_estimate(tmp_path):
    """``estimate_to_disk`` (in chunks of 700 samples, each giving the models the same
    instances) and ``AttitudeFilter.replay`` (the plan stepped sample by sample) give
    ``estimate``'s numbers with two instances, the flag bits of the second (up to 2**31)
    kept on disk."""
    log = _log()
    a, b = _pair()
    yb = b.values.copy()
    yb[1500:, 0] += 2.0 * DEG  # gated from 15 s on: the second instance's top flag bit
    b = BiasObservation(yb, STD_B, name="failing reference B")
    est = estimate(log, Gravity(), a, b, config=CFG)
    assert (est.flags[0] & F_BIASOBS2_GATED).any()
    meta = estimate_to_disk(log, tmp_path / "long", Gravity(), a, b, config=CFG, chunk=700)
    folder = tmp_path / "long"
    np.testing.assert_array_equal(np.load(folder / "quaternion.npy"), est.quaternion)
    np.testing.assert_array_equal(np.load(folder / "bias.npy"), est.bias)
    np.testing.assert_array_equal(np.load(folder / "nis.npy"), est.nis.astype(np.float32))
    flags = np.load(folder / "flags.npy")
    assert flags.dtype == np.uint32
    np.testing.assert_array_equal(flags.astype(np.int64), est.flags)
    assert meta["models"] == ["Gravity", "BiasObservation", "BiasObservation"]
    disk, mem = meta["health"]["runs"][0], est.metadata["health"]["runs"][0]
    for key in ("bias_observation", "bias_observation #2"):
        assert disk[key]["used"] == mem[key]["used"]
        assert disk[key]["gated"] == mem[key]["gated"]
        assert disk[key]["mean_nis"] == pytest.approx(mem[key]["mean_nis"], rel=1e-12)
    flt = AttitudeFilter(log, Gravity(), a, b, config=CFG)
    q = flt.replay()
    np.testing.assert_allclose(q, est.quaternion[0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(flt.bias, est.bias[0, -1], rtol=0, atol=1e-12)
