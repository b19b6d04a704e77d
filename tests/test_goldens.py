"""The estimator's outputs kept to the last bit (issue 19: goldens before anything moves).

Every case of :data:`golden_cases.FILTER_CASES` (turn60 calm, Phase III in severe turbulence
under each aiding mode, BROAD 02 and 15, the PX4 sample log) is run as a user runs it and its
outputs are compared with ``tests/goldens/``: exact hashes on the platform the goldens were
recorded on (``golden_cases.compare``).  The quick study's tables are checked in
``test_study.py::test_study_quick_end_to_end``; the default study by
``python benchmarks/goldens.py --check``.
"""

from __future__ import annotations

import pytest

import golden_cases as G


@pytest.mark.parametrize("name", sorted(G.FILTER_CASES))
def test_filter_outputs_match_their_goldens(name):
    need, run = G.FILTER_CASES[name]
    if need is not None and not (G.data_dir() / need).exists():
        pytest.skip(f"{name}: real data not found: {G.data_dir() / need} (set "
                    "DUALARC_SHARED_DATA to the folder that holds broad/ and px4/)")
    hashes, dec = G.estimate_record(run())
    problems = G.compare(name, hashes, dec)
    assert not problems, "\n".join(problems)


def test_a_changed_output_is_caught(tmp_path, monkeypatch):
    """The comparison is not vacuous: one flipped bit in one sample is reported."""
    import numpy as np

    est = G.FILTER_CASES["turn60_calm_default"][1]()
    est.bias[0, 500, 1] = np.nextafter(est.bias[0, 500, 1], 1.0)
    hashes, dec = G.estimate_record(est)
    problems = G.compare("turn60_calm_default", hashes, dec)
    assert any("bias" in p for p in problems), problems
    assert not any("quaternion" in p for p in problems), problems
