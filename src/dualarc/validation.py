"""Input checks shared by every public function.

Each check raises :class:`ValueError` (or :class:`TypeError`) with a message that names the
argument, says what was expected and shows what was given.  ``assert`` is never used for input
checking, so the checks survive ``python -O``.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np


def describe(value: Any) -> str:
    """``value`` as error messages show it: an array's shape and dtype, else its ``repr``
    (cut to 80 characters) and its type name."""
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
        raise TypeError(f"argument '{name}' must be numeric; got {describe(value)}") from exc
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
        raise TypeError(f"argument '{name}' must be a number; got {describe(value)}") from exc
    ok = np.isfinite(x) and (x >= 0.0 if allow_zero else x > 0.0)
    if not ok:
        kind = "non-negative" if allow_zero else "positive"
        suffix = f" {unit}" if unit else ""
        raise ValueError(f"argument '{name}' must be a finite {kind} number{suffix}; got {value!r}")
    return x


def probability(name: str, value: Any) -> float:
    """Check a scalar is a probability strictly between 0 and 1 (a false-alarm rate) and
    return it as float."""
    try:
        x = float(value)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"argument '{name}' must be a number; got {describe(value)}") from exc
    if not 0.0 < x < 1.0:
        raise ValueError(f"argument '{name}' must be a probability in (0, 1); got {value!r}")
    return x


def finite_scalar(name: str, value: Any, *, unit: str = "") -> float:
    """Check a scalar is a finite number and return it as float."""
    try:
        x = float(value)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"argument '{name}' must be a number; got {describe(value)}") from exc
    if not np.isfinite(x):
        suffix = f" ({unit})" if unit else ""
        raise ValueError(f"argument '{name}' must be a finite number{suffix}; got {value!r}")
    return x


def integer(name: str, value: Any, *, low: int = 0) -> int:
    """Check ``value`` is an integer (not a bool) of at least ``low`` and return it as int."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"argument '{name}' must be an integer; got {describe(value)}")
    if value < low:
        raise ValueError(f"argument '{name}' must be an integer >= {low}; got {value!r}")
    return int(value)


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
            f"(e.g. numpy.random.default_rng(seed)); got {describe(value)}"
        )
    return value


# ----------------------------------------------------------------------------------------
# configuration files
# ----------------------------------------------------------------------------------------
#: Allowed ranges of the numeric configuration fields (study TOML files, sweep cells, the
#: manifest of a sweep): ``field: (low, high, unit, low_inclusive)``.  They bound what one
#: run can ask of the machine (an hour of flight at 100 Hz is 360,000 samples per run) and
#: reject values no configuration means (a negative bias, 1e308 s).
CONFIG_RANGES: dict[str, tuple[float, float, str, bool]] = {
    "runs": (1, 1_000_000, "", True),
    "seed": (0, 2**63 - 1, "", True),
    "duration": (0.0, 3600.0, "s", False),
    "gyro_bias_deg_s": (0.0, 100.0, "deg/s", True),
    "bias_slope_deg_s_hr": (0.0, 10_000.0, "deg/s/hr", True),
    "gyro_bias": (0.0, 100.0 * np.pi / 180.0, "rad/s", True),
    "bias_slope": (0.0, 10_000.0 * np.pi / 180.0 / 3600.0, "rad/s^2", True),
    "cf_tau": (0.0, 1000.0, "s", False),
    "radius": (0.0, 10.0, "m", False),
    "n_per_arc": (3, 1001, "sensors per arc", True),
}

_INTEGER_FIELDS = ("runs", "seed", "n_per_arc")


def check_config(values: Any, source: str) -> None:
    """Check the numeric fields of a configuration mapping against :data:`CONFIG_RANGES`.

    ``source`` names where the values come from (``"config file study.toml"``, ``"sweep
    'x', cell {...}"``); the error names it, the field, the allowed range and the value."""
    for name, (lo, hi, unit, lo_incl) in CONFIG_RANGES.items():
        if name not in values:
            continue
        value = values[name]
        integer = name in _INTEGER_FIELDS
        ok_type = (isinstance(value, (int, np.integer)) if integer
                   else isinstance(value, (int, float, np.integer, np.floating)))
        if isinstance(value, (bool, np.bool_)) or not ok_type:
            kind = "an integer" if integer else "a number"
            raise ValueError(f"{source}: field '{name}' must be {kind}; got {describe(value)}")
        x = float(value)
        inside = np.isfinite(x) and (x >= lo if lo_incl else x > lo) and x <= hi
        if not inside:
            low = f"{lo:g} <=" if lo_incl else f"{lo:g} <"
            suffix = f" {unit}" if unit else ""
            raise ValueError(
                f"{source}: field '{name}' must be {low} {name} <= {hi:g}{suffix}; got {value!r}"
            )


def load_toml(path: Any, *, table: str | None = None) -> dict[str, Any]:
    """Parse a TOML configuration file; errors name the file (missing, not UTF-8, not TOML).

    With ``table``, the content of ``[table]`` when the file has it, else the top level.
    The numeric fields are checked with :func:`check_config`."""
    import tomllib
    from pathlib import Path

    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"config file not found: {path}")
    if not path.is_file():
        raise ValueError(f"config path is not a file: {path}")
    raw = path.read_bytes()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(
            f"config file {path}: not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset "
            f"{exc.start}); save it as UTF-8"
        ) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"config file {path}: not valid TOML ({exc})") from None
    if table is not None and isinstance(data.get(table), dict):
        data = data[table]
    check_config(data, f"config file {path}")
    return data
