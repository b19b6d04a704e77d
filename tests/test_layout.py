"""The filter's layouts are built from what each part declares (issue 19): the packed state
and configuration vectors block by block, the flags and the innovation / NIS slots checked
against one another, the health record's sources from the models, the scratch workspace row
by row."""

from __future__ import annotations

import ast
import importlib
import itertools
import re
from pathlib import Path

import numpy as np
import pytest

from dualarc.estimators import filter_core as L
from dualarc.estimators import filter_kernel as K
from dualarc.estimators.models import gravity, magnetometer, vector


def _spans(layout):
    return sorted(layout.fields.values())


def _assert_tiles(layout):
    spans = _spans(layout)
    assert spans[0][0] == 0
    for (a, wa), (b, _) in itertools.pairwise(spans):
        assert b == a + wa, (a, wa, b)
    assert spans[-1][0] + spans[-1][1] == layout.size
    assert layout.frozen


@pytest.mark.parametrize("layout", [L.STATE, L.CONFIG], ids=["state", "config"])
def test_blocks_tile_the_vector_without_overlap(layout):
    _assert_tiles(layout)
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


def test_the_workspace_is_allocated_from_its_declared_spans():
    # every declared span inside one block, no two overlapping, every block declared
    used = np.zeros((L.SCRATCH.size, L.WS_WIDTH), dtype=int)
    for block, row, rows in L.SCRATCH.fields.values():
        assert 0 <= block < L.SCRATCH.size and 0 <= row and row + rows <= L.WS_WIDTH
        used[block, row : row + rows] += 1
    assert used.max() == 1 and used.any(axis=1).all()
    assert L.SCRATCH.frozen
    ws = K.workspace()
    assert ws.shape == (K.N_WS, L.WS_WIDTH, L.WS_WIDTH) == (L.SCRATCH.size, 12, 12)
    assert not ws.any()
    # each constant indexes its own span: a block, a row, a span of rows
    ws[L.WS_K] = 1.0
    ws[magnetometer.WS_MAG_R][:, 0:3] = 2.0
    ws[L.WS_CTX][:] = 3.0
    assert np.count_nonzero(ws == 1.0) == 144 and np.count_nonzero(ws == 3.0) == 12
    assert np.count_nonzero(ws == 2.0) == 9 and ws[magnetometer.WS_MAG_R].shape == (3, 12)
    # each model's spans are declared in its own module, the core's in the core's
    assert L.SCRATCH.indices["magnetometer.R"] == magnetometer.WS_MAG_R
    assert L.SCRATCH.indices["gravity.lag"] == gravity.WS_GRAV_LAG
    assert L.SCRATCH.indices["propagation.Phi"] == K.WS_PHI
    # the direct vector's prior, x[0:X_QI], is wider than a row: its span holds it whole
    assert L.SCRATCH.fields["vector.prior"][2] * L.WS_WIDTH >= L.X_QI > L.WS_WIDTH
    assert K.N_CTX <= L.WS_WIDTH  # the sample's context fits its row


def test_late_spans_and_an_early_workspace_are_refused():
    with pytest.raises(RuntimeError, match="frozen"):
        L.SCRATCH.rows("late model", "u R:3")
    with pytest.raises(RuntimeError, match="frozen"):
        L.SCRATCH.block("late model", "P")
    scratch = L.Scratch()
    assert scratch.rows("a", "u R:3", shared="a test") == ((0, 0), (0, slice(1, 4)))
    assert scratch.block("a", "M") == (1,)
    assert scratch.rows("b", "v:3") == ((0, slice(4, 7)),)  # rows fill the open block
    assert scratch.rows("b", "w:6") == ((2, slice(0, 6)),)  # which has 5 left: a new one
    with pytest.raises(ValueError, match="13 rows"):
        scratch.rows("b", "wide:13")
    with pytest.raises(ValueError, match="twice"):
        scratch.rows("a", "u")
    with pytest.raises(RuntimeError, match="frozen"):
        scratch.workspace()
    assert scratch.freeze() == 3
    assert scratch.workspace().shape == (3, L.WS_WIDTH, L.WS_WIDTH)
    assert scratch.shared == {"a.u": "a test", "a.R": "a test"}


def _kernel_modules():
    for path in L.KERNEL_SOURCES:
        rel = path.relative_to(Path(L.__file__).resolve().parents[2]).with_suffix("")
        name = ".".join(rel.parts).removesuffix(".__init__")
        yield importlib.import_module(name), ast.parse(path.read_text())


def test_rows_handed_from_one_module_to_another_are_declared_shared():
    """A workspace span used outside the module that declares it (a name ``WS_*`` imported,
    or read as ``module.WS_*``) is one whose sharing its declaration states."""
    def key_of(index):
        (key,) = [k for k, i in L.SCRATCH.indices.items() if i == index]
        return key

    handed = {}
    for module, tree in _kernel_modules():
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                names = [a.name for a in node.names if a.name.startswith("WS_")]
                values = [getattr(module, name) for name in names]
            elif (isinstance(node, ast.Attribute) and node.attr.startswith("WS_")
                  and isinstance(node.value, ast.Name)):
                names = [node.attr]
                values = [getattr(getattr(module, node.value.id), node.attr)]
            else:
                continue
            for name, value in zip(names, values, strict=True):
                if name != "WS_WIDTH":
                    handed.setdefault(key_of(value), set()).add(module.__name__.split(".")[-1])
    assert {"update3.S", "update3.M", "context.ctx", "observation.H"} <= set(handed)
    assert handed["update3.S"] == {"gravity"}
    assert handed["update3.M"] == {"zero_rate"}
    undeclared = {key: users for key, users in handed.items() if key not in L.SCRATCH.shared}
    assert not undeclared, f"workspace rows used across modules but not declared shared: " \
                           f"{undeclared}"


def test_no_workspace_index_is_numbered_by_hand():
    """Every ``ws[...]`` of the kernel family starts at a declared row, never a literal."""
    literal = re.compile(r"\bws\[\s*\d")
    found = [f"{path.name}:{i}" for path in L.KERNEL_SOURCES
             for i, line in enumerate(path.read_text().splitlines(), 1)
             if literal.search(line)]
    assert not found, found
    uses = sum(path.read_text().count("ws[WS_") for path in L.KERNEL_SOURCES)
    assert uses >= 50  # the check reads the sources that index the workspace
