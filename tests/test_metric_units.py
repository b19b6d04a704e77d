"""Units at the edges: every metric function's name or docstring says its unit
(``*_deg``, or radians stated), and ``broad_rmse_deg`` is ``broad_rmse`` (radians) in
degrees."""

from __future__ import annotations

import inspect

import numpy as np
import pytest

from dualarc import readers
from dualarc.attitude import euler_to_quat
from dualarc.estimators import metrics
from dualarc.sensors.log import SensorLog

#: The metric functions (errors, RMSEs, summaries) of the two metric modules.
METRICS = [readers.inclination_error, readers.broad_rmse, readers.broad_rmse_deg,
           readers.heading_error, readers.heading_rmse, readers.heading_rmse_deg,
           readers.attitude_metrics, metrics.rmse, metrics.time_to_converge,
           metrics.wrap, metrics.thesis_table_row]


@pytest.mark.parametrize("fn", METRICS, ids=lambda f: f.__name__)
def test_metric_names_or_docstrings_say_the_unit(fn):
    doc = inspect.getdoc(fn) or ""
    assert fn.__name__.endswith("_deg") or "rad" in doc or "degrees" in doc or "deg" in doc, (
        f"{fn.__name__}: neither its name (*_deg) nor its docstring states its unit")


def _log_and_estimate(n: int = 400):
    rng = np.random.default_rng(5)
    t = np.arange(n) / 100.0
    ref = euler_to_quat(0.2 * np.sin(t), 0.1 * np.cos(t), 0.5 * t)
    est = euler_to_quat(0.2 * np.sin(t) + 0.01 * rng.standard_normal(n),
                        0.1 * np.cos(t) + 0.01 * rng.standard_normal(n), 0.5 * t + 0.3)
    log = SensorLog.from_arrays(np.zeros((n, 3)), np.tile([0.0, 0.0, -9.81], (n, 1)),
                                rate_hz=100.0, reference_quaternion=ref)
    return log, est[None]


def test_broad_rmse_deg_is_broad_rmse_in_degrees():
    log, est = _log_and_estimate()
    rad = readers.broad_rmse(est, log)
    deg = readers.broad_rmse_deg(est, log)
    assert isinstance(deg, float) and 0.0 < rad < 0.05
    assert deg == pytest.approx(np.degrees(rad), rel=1e-12)
    h, off = readers.heading_rmse(est, log)
    h_deg, off_deg = readers.heading_rmse_deg(est, log)
    assert h_deg == pytest.approx(np.degrees(h), rel=1e-12)
    assert off_deg == pytest.approx(np.degrees(off), rel=1e-12)
    assert abs(off_deg) == pytest.approx(np.degrees(0.3), abs=1.0)
