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
