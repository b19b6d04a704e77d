"""The filter's layouts are built from what each part declares (issue 19): the packed state
and configuration vectors block by block, the flags and the innovation / NIS slots checked
against one another, the health record's sources from the models."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from dualarc.estimators import filter_core as L
from dualarc.estimators import filter_kernel as K
from dualarc.estimators.models import magnetometer, vector


def _spans(layout):
    return sorted(layout.fields.values())


@pytest.mark.parametrize("layout", [L.STATE, L.CONFIG], ids=["state", "config"])
def test_blocks_tile_the_vector_without_overlap(layout):
    spans = _spans(layout)
    assert spans[0][0] == 0
    for (a, wa), (b, _) in itertools.pairwise(spans):
        assert b == a + wa, (a, wa, b)
    assert spans[-1][0] + spans[-1][1] == layout.size
    assert layout.frozen
    owners = {key.split(".")[0] for key in layout.fields}
    assert "core" in owners and len(owners) >= 3


def test_each_model_owns_its_own_block():
    # the magnetometer's detector state and configuration are declared in its own module
    assert L.STATE.fields["magnetometer.mag"] == (magnetometer.X_MAG, 10)
    assert L.CONFIG.fields["magnetometer.decl"][0] == magnetometer.C_MAG_DECL
    assert K.NX == L.STATE.size and K.N_CFG == L.CONFIG.size


def test_declared_defaults_fill_the_configuration_vector():
    cfg = L.CONFIG.vector()
    assert cfg[L.C_LP_B0] == 1.0  # the low-pass passes everything until Gravity sets it
    assert cfg[vector.C_ITER] == 1.0 and cfg[vector.C_ITER2] == 1.0  # each direct vector's
    assert cfg[L.C_RESET] == 1.0  # the error-state reset, on unless a config turns it off
    assert np.count_nonzero(cfg) == 4


def test_a_late_block_is_refused():
    with pytest.raises(RuntimeError, match="frozen"):
        L.STATE.block("late model", "x:3")


def test_flag_bits_and_slots_are_checked():
    table = L.FlagTable()
    table.bit("a", 4, "one")
    with pytest.raises(ValueError, match="already a's"):
        table.bit("b", 4, "two")
    with pytest.raises(ValueError, match="single bit"):
        table.bit("b", 6, "two")
    slots = L.SlotTable()
    slots.declare("a", 0, 3, 0)
    with pytest.raises(ValueError, match="overlap"):
        slots.declare("b", 2, 3, 1)
    with pytest.raises(ValueError, match="taken"):
        slots.declare("b", 3, 3, 0)


def test_every_flag_has_a_name_and_one_owner():
    bits = list(L.FLAG_NAMES)
    assert len(bits) == len(set(bits)) >= 20
    assert all(b & (b - 1) == 0 for b in bits)
    assert sum(bits) == int(np.bitwise_or.reduce(np.array(bits)))


def test_the_health_sources_come_from_the_models():
    src = L.SLOTS.health_sources()
    assert list(src) == ["gravity", "vector", "gnss_velocity", "bias_observation",
                         "magnetometer", "gnss_heading", "vector #2", "bias_observation #2"]
    used, gated, slot, white = src["magnetometer"]
    assert (used, gated, slot, white) == (magnetometer.F_MAG_USED, magnetometer.F_MAG_GATED,
                                          magnetometer.NIS_MAG, False)
    assert set(L.SLOTS.fractions) == {"rest_fraction", "turn_fraction",
                                      "magnetic_disturbance_fraction"}
