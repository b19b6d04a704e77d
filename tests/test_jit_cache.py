"""numba's cache of a compiled family that calls across modules is dropped when any of its
modules changes (numba itself checks a function's own file only)."""

from __future__ import annotations

import pytest

from dualarc import _jit


def test_a_changed_module_drops_the_whole_familys_cache(tmp_path, monkeypatch):
    if not _jit.HAVE_NUMBA:
        pytest.skip("numba is not installed (extra 'fast'): nothing is cached")
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    a, b = tmp_path / "core.py", tmp_path / "loop.py"
    a.write_text("X = 1\n")
    b.write_text("Y = 2\n")
    cache = tmp_path / "__pycache__"
    cache.mkdir()

    def plant():
        for name in ("core.f-10.py311.nbi", "core.f-10.py311.1.nbc", "loop.run-3.py311.nbi"):
            (cache / name).write_text("cached")
        (cache / "other.g-1.py311.nbi").write_text("not ours")

    assert _jit.drop_stale_caches("family", [a, b])  # no stamp yet: dropped, stamped
    plant()
    assert not _jit.drop_stale_caches("family", [a, b])  # unchanged: kept
    assert len(list(cache.glob("*.nb?"))) == 4
    a.write_text("X = 3\n")  # the callee's module changes: the caller's cache goes too
    assert _jit.drop_stale_caches("family", [a, b])
    assert sorted(p.name for p in cache.glob("*.nb?")) == ["other.g-1.py311.nbi"]


def _needs_numba():
    if not _jit.HAVE_NUMBA:
        pytest.skip("numba is not installed (extra 'fast'): nothing is compiled")


def test_compile_once_types_a_calls_constants_as_plain_values():
    """numba compiles a callee once per set of literal constants and of arguments left at
    their defaults; a ``compile_once`` callee compiles once, with the same values."""
    _needs_numba()

    def scale(x, k, add=0, neg=False):
        v = x * k + add
        return -v if neg else v

    plain = _jit.njit(cache=False)(scale)
    once = _jit.njit(cache=False, unliteral=True)(scale)

    def calls(f):
        def caller(x):
            return f(x, 2) + f(x, 3, 1) + f(x, 4, 2, True) + f(x, k=5, neg=True)
        return _jit.njit(cache=False)(caller)

    assert calls(plain)(1.5) == calls(once)(1.5) == 3.0 + 5.5 - 8.0 - 7.5
    assert len(plain.overloads) == 4  # one per literal k (and per omitted default)
    assert len(once.overloads) == 1
    (sig,) = once.overloads
    assert [str(t) for t in sig] == ["float64", "int64", "int64", "bool"]


def test_the_filters_generic_update_compiles_once_for_every_models_call():
    """``update3`` is called by every model with its own innovation slots and columns: one
    specialisation serves them all (it was compiled seven times in the default filter)."""
    _needs_numba()
    import numba
    import numpy as np

    from dualarc.estimators import filter_core as fc
    from dualarc.estimators import filter_kernel as fk

    def two_models(x, P, n, H, nu, Rm, ws, innov, nis):
        a = fc.update3(x, P, n, H, nu, Rm, 0.0, ws, innov, nis, 0, 0, True, 0, 6)
        b = fc.update3(x, P, n, H, nu, Rm, 9.0, ws, innov, nis, 3, 1, False, 3, 6, True)
        c = fc.update3(x, P, n, H, nu, Rm, 9.0, ws, innov, nis, 6, 2, True)
        return a + b + c

    before = set(fc.update3.overloads)
    ws = fk.workspace()
    H, _, nu, Rm = fc.observation_scratch.py_func(ws)
    args = (np.zeros(fk.NX), np.eye(12), 6, H, nu, Rm, ws, np.zeros(fk.N_INNOV),
            np.zeros(fk.N_NIS))
    numba.njit(cache=False)(two_models).compile(tuple(numba.typeof(a) for a in args))
    new = set(fc.update3.overloads) - before
    assert len(new) <= 1
    # a specialisation the calls from compiled code made holds none of their constants (a
    # literal or a default); a call from Python (another test's) is typed by numba itself
    from numba.core import types

    assert all(not isinstance(t, (types.Literal, types.Omitted)) for sig in new for t in sig)
