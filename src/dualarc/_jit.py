"""Optional compilation of the inner loops with numba.

The kernels of :mod:`dualarc.plant.kernel` are written as plain scalar Python that numba can
compile.  When numba is installed (extras ``fast``, ``test`` and ``all``) they are compiled on
first use (and cached on disk); without it the very same functions run as ordinary Python,
slower but with identical results.  Set the environment variable ``DUALARC_NO_JIT=1`` to force
the pure-Python path.

Where the cache goes: numba writes it next to the source, in the ``__pycache__`` folder of each
kernel module, when that folder is writable (an editable install or a clone: the first run of
a fresh checkout compiles, every later run loads), else in the user's cache folder
(``~/.cache/numba``; ``NUMBA_CACHE_DIR`` overrides both).  Editing a kernel's source makes its
cache stale and the next run compiles it again.  :func:`uncached` says which kernels a run
would have to compile (the study shows a "compiling kernels (first run only)" progress line
and compiles them in parallel worker processes).
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

__all__ = ["HAVE_NUMBA", "drop_stale_caches", "is_cached", "njit", "uncached"]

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


def drop_stale_caches(group: str, sources: list[Path]) -> bool:
    """Delete numba's on-disk cache of every module in ``sources`` when any of them changed.

    numba checks a cached function against its own source file only, but a compiled function
    that calls one from another module holds that callee's machine code too: after an edit to
    the callee's module it would load the old code.  The modules of one compiled family (the
    filter's core, its loop and its measurement models) are therefore stamped together (a
    SHA-256 of their sources in ``__pycache__/<group>.sources`` beside the first of them) and
    their caches dropped together when the stamp changes.  Returns whether caches were
    dropped.  Does nothing without numba, or where the folder is not writable (numba then
    caches elsewhere, ``NUMBA_CACHE_DIR``)."""
    if _numba is None or os.environ.get("NUMBA_CACHE_DIR"):
        return False
    digest = hashlib.sha256()
    for path in sorted(sources):
        digest.update(path.name.encode() + b"\0" + path.read_bytes())
    stamp = sources[0].parent / "__pycache__" / f"{group}.sources"
    try:
        if stamp.exists() and stamp.read_text() == digest.hexdigest():
            return False
        for path in sources:
            cache = path.parent / "__pycache__"
            for f in cache.glob(f"{path.stem}.*.nb[ic]"):
                f.unlink(missing_ok=True)
        stamp.parent.mkdir(exist_ok=True)
        stamp.write_text(digest.hexdigest())
    except OSError:
        return False
    return True


def is_cached(kernel: Any) -> bool | None:
    """Whether a compiled kernel (a numba dispatcher made by :func:`njit`) has a usable entry
    in numba's on-disk cache: ``True``, ``False`` (the next call compiles), or ``None`` when
    it cannot tell (numba absent, or its cache internals changed)."""
    if _numba is None:
        return None
    try:
        index = kernel._cache._cache_file._load_index()
    except Exception:  # numba's private API: any change means "cannot tell"
        return None
    return bool(index)


def uncached(kernels: list[tuple[str, str]]) -> list[str]:
    """The ``module:function`` names among ``kernels`` (pairs of module and function name)
    that numba would compile on first use (no usable on-disk cache).  Empty without numba or
    when it cannot tell."""
    from importlib import import_module

    if _numba is None:
        return []
    out = []
    for module, name in kernels:
        try:
            kernel = getattr(import_module(module), name)
        except (ImportError, AttributeError):
            continue
        if is_cached(kernel) is False:
            out.append(f"{module}:{name}")
    return out
