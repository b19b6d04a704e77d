"""dualarc: attitude and rate-gyro-bias estimation for aircraft.

Data flow: :mod:`dualarc.plant` (truth: 6-DOF aircraft, turbulence, scenarios) ->
sensors -> estimators -> studies -> report.  ``import dualarc`` stays light: only numpy and
scipy are imported; plotting and peer libraries are imported where they are used.

Conventions (SI, radians, body x-forward/y-right/z-down, NED, scalar-first Hamilton
quaternion rotating body vectors into NED, Euler 3-2-1) are documented in
``docs/conventions.md``.

The top-level API, ``dualarc.estimate``, ``dualarc.read_log``, ``dualarc.Estimate`` and the
streaming ``dualarc.Filter``
(:mod:`dualarc.api`), is loaded on first use by the module ``__getattr__`` below, so that
``import dualarc`` imports nothing more.
"""

from typing import Any

__version__ = "0.1.0"

#: Names re-exported from :mod:`dualarc.api` on first access.
API_NAMES = ("Estimate", "Filter", "estimate", "read_log")


def __getattr__(name: str) -> Any:
    if name in API_NAMES:
        from importlib import import_module

        value = getattr(import_module("dualarc.api"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'dualarc' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *API_NAMES})
