"""Where an output's inputs came from.

:data:`TRUTH_FED` marks an output computed with the simulation's truth fed in: the true
attitude (the thesis's array algorithms and its EKF took the true attitude as their reference,
Section 4.2.1) or the true acceleration (the MEKF's ``reference`` mode).  Such an output is an
upper bound on what the sensors can deliver, not a flight estimate; labels start with it, the
tidy rows carry ``truth_fed``, and the report and the sweep tables badge those rows.
"""

from __future__ import annotations

__all__ = ["TRUTH_FED"]

#: The label of an output computed with the true attitude or the true acceleration fed in.
TRUTH_FED = "TRUTH-FED"
