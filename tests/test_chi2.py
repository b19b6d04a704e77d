"""dualarc.estimators.chi2: scipy.stats.chi2's ppf, cdf and isf from scipy.special alone,
to the last bit, and the filter's import path without scipy.stats (47 MiB resident)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import chi2 as scipy_chi2

from dualarc.estimators.chi2 import chi2

SRC = str(Path(__file__).resolve().parents[1] / "src")
DOF = [1, 2, 3, 6, 7, 0.5, 14, 60, 300, 3000, 0, -1, np.nan]


def _probabilities() -> np.ndarray:
    edges = [0.0, 1.0, -0.1, 1.1, np.nan, 1e-300, 1e-12, 0.5, 1 - 1e-16, 0.025, 0.975]
    return np.concatenate([edges, np.linspace(0, 1, 101),
                           np.random.default_rng(7).random(300)])


@pytest.mark.parametrize("name", ["ppf", "isf"])
@pytest.mark.parametrize("dof", DOF)
def test_quantiles_are_scipys_to_the_bit(name, dof):
    q = _probabilities()
    ours, theirs = getattr(chi2, name)(q, dof), getattr(scipy_chi2, name)(q, dof)
    np.testing.assert_array_equal(ours, theirs)
    for v in q[:11]:  # scalars give numpy scalars, as scipy's
        a, b = getattr(chi2, name)(v, dof), getattr(scipy_chi2, name)(v, dof)
        assert type(a) is type(b)
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("dof", DOF)
def test_cdf_is_scipys_to_the_bit(dof):
    x = np.concatenate([[0.0, -1.0, np.inf, -np.inf, np.nan, 1e-300],
                        np.linspace(0, 50, 301), 1e3 * np.random.default_rng(8).random(100)])
    np.testing.assert_array_equal(chi2.cdf(x, dof), scipy_chi2.cdf(x, dof))


def test_broadcasting_as_scipy():
    q = [0.025, 0.975]
    dof = 3 * np.arange(1, 6)[:, None]
    np.testing.assert_array_equal(chi2.ppf(q, dof), scipy_chi2.ppf(q, dof))


def test_the_estimate_path_does_not_import_scipy_stats(tmp_path):
    code = ("import sys, numpy as np\n"
            "from dualarc.sensors.log import SensorLog\n"
            "from dualarc.estimators.filter import estimate\n"
            "import dualarc.readers, dualarc.commands.estimate\n"
            "rng = np.random.default_rng(0)\n"
            "log = SensorLog.from_arrays(0.003 * rng.standard_normal((500, 3)),\n"
            "    [0, 0, -9.81] + 0.03 * rng.standard_normal((500, 3)), rate_hz=100)\n"
            "estimate(log)\n"
            "print(sorted(m for m in sys.modules if m.startswith('scipy.stats')))\n")
    env = dict(os.environ, PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=tmp_path, env=env)
    assert out.stdout.strip() == "[]", out.stdout
