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
would have to compile; :func:`watch_compiles` reports each compile as it starts and ends
(:func:`dualarc.kernels.compile_progress` turns that into a progress line per kernel).
"""

from __future__ import annotations

import hashlib
import os
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["HAVE_NUMBA", "cache_folder", "compile_once", "drop_stale_caches", "is_cached",
           "kernel_input", "njit", "uncached", "watch_compiles"]

try:  # pragma: no cover - depends on the environment
    if os.environ.get("DUALARC_NO_JIT", "") not in ("", "0"):
        raise ImportError("disabled by DUALARC_NO_JIT")
    import numba as _numba

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover
    _numba = None
    HAVE_NUMBA = False


def njit(*args: Any, unliteral: bool = False, **kwargs: Any) -> Callable:
    """``numba.njit(cache=True, ...)`` when numba is available, otherwise the identity.

    The undecorated Python function stays reachable as ``.py_func`` in both cases.
    ``unliteral``: a call from compiled code types its constant arguments as their plain
    types (:func:`compile_once`).
    """
    kwargs.setdefault("cache", True)

    def wrap(func: Callable) -> Callable:
        if _numba is None:
            func.py_func = func  # type: ignore[attr-defined]
            return func
        disp = _numba.njit(**kwargs)(func)
        return compile_once(disp) if unliteral else disp

    if args and callable(args[0]):
        return wrap(args[0])
    return wrap


def compile_once(dispatcher: Any) -> Any:
    """``dispatcher`` (a numba dispatcher), made to compile one specialisation for every
    call from compiled code whatever constants the call passes: numba types a constant
    argument (``update3(..., I_GRAV, NIS_GRAV, True, 0, 6)``) as a literal, ``Literal[int](0)``,
    and compiles the callee once per distinct set of literals (the generic update was
    compiled once per model, seven times in the default filter), and an argument left at its
    default as ``omitted(default=...)``, one more specialisation per set of arguments left
    out.  Here each call's arguments are folded onto the signature and their types made
    plain (``int64``, ``bool``; a default as its value's type) before the dispatcher
    compiles or looks up its specialisation.  The machine code computes the same values:
    the constants only reach the callee as run-time arguments."""
    from numba.core import types
    from numba.core.typing.typeof import Purpose, typeof

    get_template = dispatcher.get_call_template

    def plain(t: Any) -> Any:
        if isinstance(t, types.Omitted):
            return typeof(t.value, Purpose.argument)
        return types.unliteral(t)

    def get_call_template(args: tuple, kws: dict) -> tuple:
        _, folded = dispatcher.fold_argument_types(args, kws)
        return get_template(tuple(plain(a) for a in folded), {})

    dispatcher.get_call_template = get_call_template
    return dispatcher


def kernel_input(a: Any, dtype: Any = float) -> np.ndarray:
    """A kernel's read-only input as one numba type whatever the caller holds: a C-contiguous
    read-only view of ``a`` (a copy only where ``a`` is not C-contiguous or not of
    ``dtype``).  numba compiles one specialisation per argument type, and "read-only" and
    the memory layout are part of the type: the study's shared logs are read-only, a slice of
    one run is not, a single run's column slice is contiguous where several runs' is not.
    Passing every pure input through here compiles each kernel once per job (and lets the
    warm-up of :func:`dualarc.kernels.compile_progress` compile what the job runs)."""
    out = np.ascontiguousarray(a, dtype=dtype)
    if out.flags.writeable:
        out = out.view()
        out.flags.writeable = False
    return out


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


def cache_folder(kernel: Any) -> Path | None:
    """The folder of a compiled kernel's on-disk cache (``None`` without numba, or when numba's
    cache internals changed)."""
    if _numba is None:
        return None
    try:
        return Path(kernel._cache._cache_path)
    except Exception:  # numba's private API: any change means "unknown"
        return None


@contextmanager
def watch_compiles(on_start: Callable[[str], None],
                   on_end: Callable[[str, float, list[str]], None]) -> Iterator[None]:
    """Within the block, ``on_start(name)`` when numba starts compiling a function (a type
    signature it has neither in memory nor in its on-disk cache) and ``on_end(name, seconds,
    callees)`` when it is done; ``name`` is ``module:function``, ``callees`` the functions
    compiled inside it.  Only outermost compiles are reported (a callee compiled while its
    caller is typed is part of the caller's time), in whichever thread compiles.  Does
    nothing without numba."""
    if _numba is None:
        yield
        return
    from numba.core import event

    local = threading.local()

    def report(call: Callable[..., None], *args: Any) -> None:
        try:
            call(*args)
        except Exception:  # a display's failure must not fail a compile
            pass

    class _Listener(event.Listener):
        def on_start(self, ev: Any) -> None:
            stack = local.__dict__.setdefault("stack", [])
            name = _function_name(ev.data["dispatcher"])
            if not stack:
                report(on_start, name)
            stack.append((name, time.perf_counter(), []))

        def on_end(self, ev: Any) -> None:
            stack = local.__dict__.setdefault("stack", [])
            if not stack:
                return
            name, t0, callees = stack.pop()
            if stack:
                stack[-1][2].extend([name, *callees])
            else:
                report(on_end, name, time.perf_counter() - t0, callees)

    listener = _Listener()
    event.register("numba:compile", listener)
    try:
        yield
    finally:
        event.unregister("numba:compile", listener)


def _function_name(dispatcher: Any) -> str:
    func = getattr(dispatcher, "py_func", None)
    return f"{getattr(func, '__module__', '?')}:{getattr(func, '__name__', '?')}"
