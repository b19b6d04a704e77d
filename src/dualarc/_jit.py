"""Optional compilation of the inner loops with numba.

The kernels of :mod:`dualarc.plant.kernel` are written as plain scalar Python that numba can
compile.  When numba is installed (extras ``fast``, ``test`` and ``all``) they are compiled on
first use (and cached on disk); without it the very same functions run as ordinary Python,
slower but with identical results.  Set the environment variable ``DUALARC_NO_JIT=1`` to force
the pure-Python path.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any

__all__ = ["HAVE_NUMBA", "njit"]

try:  # pragma: no cover - depends on the environment
    if os.environ.get("DUALARC_NO_JIT", "") not in ("", "0"):
        raise ImportError("disabled by DUALARC_NO_JIT")
    import numba as _numba

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover
    _numba = None
    HAVE_NUMBA = False


def njit(*args: Any, **kwargs: Any) -> Callable:
    """``numba.njit(cache=True, ...)`` when numba is available, otherwise the identity.

    The undecorated Python function stays reachable as ``.py_func`` in both cases.
    """
    kwargs.setdefault("cache", True)

    def wrap(func: Callable) -> Callable:
        if _numba is None:
            func.py_func = func  # type: ignore[attr-defined]
            return func
        return _numba.njit(**kwargs)(func)

    if args and callable(args[0]):
        return wrap(args[0])
    return wrap
