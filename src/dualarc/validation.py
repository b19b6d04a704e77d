"""Input checks shared by every public function.

Each check raises :class:`ValueError` (or :class:`TypeError`) with a message that names the
argument, says what was expected and shows what was given.  ``assert`` is never used for input
checking, so the checks survive ``python -O``.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np


def _describe(value: Any) -> str:
    if isinstance(value, np.ndarray):
        return f"an array of shape {value.shape} and dtype {value.dtype}"
    text = repr(value)
    if len(text) > 80:
        text = text[:77] + "..."
    return f"{text} ({type(value).__name__})"


def as_array(
    name: str,
    value: Any,
    *,
    trailing: tuple[int, ...] | None = None,
    ndim: int | Iterable[int] | None = None,
    finite: bool = True,
) -> np.ndarray:
    """Convert ``value`` to a float64 array and check its shape and values.

    Parameters
    ----------
    name:
        Argument name used in error messages.
    value:
        Anything :func:`numpy.asarray` accepts.
    trailing:
        Required trailing dimensions, e.g. ``(4,)`` for quaternions; leading (batch) axes free.
    ndim:
        Allowed number of dimensions (an int or a collection of ints).
    finite:
        Reject NaN and infinities.
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"argument '{name}' must be numeric; got {_describe(value)}") from exc
    if ndim is not None:
        allowed = (ndim,) if isinstance(ndim, int) else tuple(ndim)
        if arr.ndim not in allowed:
            raise ValueError(
                f"argument '{name}' must have {' or '.join(map(str, allowed))} dimension(s); "
                f"got shape {arr.shape}"
            )
    if trailing is not None:
        k = len(trailing)
        if arr.ndim < k or tuple(arr.shape[arr.ndim - k :]) != tuple(trailing):
            want = "(..., " + ", ".join(map(str, trailing)) + ")"
            raise ValueError(f"argument '{name}' must have shape {want}; got shape {arr.shape}")
    if finite and arr.size and not np.all(np.isfinite(arr)):
        bad = int(np.size(arr) - np.count_nonzero(np.isfinite(arr)))
        raise ValueError(
            f"argument '{name}' must be finite; got {bad} NaN or infinite value(s) "
            f"in shape {arr.shape}"
        )
    return arr


def positive(name: str, value: Any, *, allow_zero: bool = False, unit: str = "") -> float:
    """Check a scalar is a finite positive (or non-negative) number and return it as float."""
    try:
        x = float(value)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"argument '{name}' must be a number; got {_describe(value)}") from exc
    ok = np.isfinite(x) and (x >= 0.0 if allow_zero else x > 0.0)
    if not ok:
        kind = "non-negative" if allow_zero else "positive"
        suffix = f" {unit}" if unit else ""
        raise ValueError(f"argument '{name}' must be a finite {kind} number{suffix}; got {value!r}")
    return x


def finite_scalar(name: str, value: Any, *, unit: str = "") -> float:
    """Check a scalar is a finite number and return it as float."""
    try:
        x = float(value)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"argument '{name}' must be a number; got {_describe(value)}") from exc
    if not np.isfinite(x):
        suffix = f" ({unit})" if unit else ""
        raise ValueError(f"argument '{name}' must be a finite number{suffix}; got {value!r}")
    return x


def choice(name: str, value: Any, allowed: Iterable[str]) -> str:
    """Check ``value`` is one of the ``allowed`` strings (case-insensitive) and return it."""
    options = tuple(allowed)
    if not isinstance(value, str) or value.lower() not in {a.lower() for a in options}:
        raise ValueError(
            f"argument '{name}' must be one of {', '.join(repr(a) for a in options)}; "
            f"got {value!r}"
        )
    return next(a for a in options if a.lower() == value.lower())


def generator(name: str, value: Any) -> np.random.Generator:
    """Check ``value`` is a :class:`numpy.random.Generator` (never the global state)."""
    if not isinstance(value, np.random.Generator):
        raise TypeError(
            f"argument '{name}' must be a numpy.random.Generator "
            f"(e.g. numpy.random.default_rng(seed)); got {_describe(value)}"
        )
    return value
