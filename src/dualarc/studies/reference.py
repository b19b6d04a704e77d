"""The thesis's published numbers (Chapter 4), shipped with the package.

``dualarc/data/thesis_results.csv`` is the project's copy of the machine-readable tables: one row
per published value with columns ``table, study, phase, turbulence, estimator, quantity,
statistic, value, unit, note``.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

__all__ = ["PublishedValue", "published", "published_value"]


@dataclass(frozen=True)
class PublishedValue:
    """One published number."""

    table: str
    study: str
    phase: str
    turbulence: bool
    estimator: str
    quantity: str
    statistic: str
    value: float
    unit: str
    note: str


@lru_cache(maxsize=1)
def published() -> tuple[PublishedValue, ...]:
    """All published values, in file order."""
    text = resources.files("dualarc").joinpath("data/thesis_results.csv").read_text()
    rows = []
    for r in csv.DictReader(text.splitlines()):
        rows.append(PublishedValue(r["table"], r["study"], r["phase"], r["turbulence"] == "yes",
                                   r["estimator"], r["quantity"], r["statistic"],
                                   float(r["value"]), r["unit"], r["note"]))
    return tuple(rows)


def published_value(*, study: str, phase: str, turbulence: bool, estimator: str,
                    quantity: str, statistic: str) -> PublishedValue | None:
    """The published value matching all keys, or None when the thesis did not print it."""
    for r in published():
        if (r.study, r.phase, r.turbulence, r.estimator, r.quantity, r.statistic) == (
                study, phase, turbulence, estimator, quantity, statistic):
            return r
    return None
