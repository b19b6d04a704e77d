"""Per-sample fields of a long recorded log read from their file block by block.

A :class:`BlockArray` stands for one field of a single-run log, shape ``(1, N, *trailing)``
(float64), without holding it: indexing it (``x[:, s0:s1]``, ``x[0, idx]`` with an integer
array, ``x[:, ::k]``) reads the samples asked for from the file, at most ``block`` samples
per request to its source, and returns a plain array.  Converting the whole field
(``np.asarray(x)``) raises: whatever would need the field whole has to go through its
blocks.  The readers build them (``dualarc.readers.read_log_in_blocks``) and
:class:`~dualarc.sensors.log.BlockSensorLog` checks and carries them; the long-log filter
(``dualarc.estimators.filter.estimate_to_disk``) and the metrics read them slice by slice.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["BLOCK", "BlockArray", "sliceable"]

#: Samples per request of a :class:`BlockArray` to its source (its default).
BLOCK = 1 << 16
#: Indices of a gather (``x[0, idx]``) closer than this are read in one request (a request
#: costs about as much as reading some hundred samples).
GATHER_GAP = 128


def _as_index(key: Any) -> Any:
    """An index of the sample axis: an int, a slice, or an integer array."""
    if isinstance(key, slice) or (isinstance(key, (int, np.integer)) and \
            not isinstance(key, bool)):
        return key
    idx = np.asarray(key)
    if idx.dtype.kind not in "iu":
        raise TypeError(f"a block-read log field takes ints, slices and integer arrays as "
                        f"sample indices; got {key!r}")
    return idx


class BlockArray:
    """One per-sample field of a single-run log, read from its file block by block (module
    docstring).  ``read(s0, s1, step)`` returns samples ``s0:s1:step`` as a fresh float64
    array ``(len(range(s0, s1, step)), *trailing)``, each sample as it is read alone (a
    row-wise conversion); it is asked for at most ``block`` samples at a time.  ``what``
    names the field in errors."""

    dtype = np.dtype(np.float64)

    def __init__(self, n: int, trailing: tuple[int, ...],
                 read: Callable[[int, int, int], np.ndarray], *, what: str, block: int = BLOCK,
                 batched: bool = True) -> None:
        self.n, self.trailing, self.read = int(n), tuple(trailing), read
        self.what, self.block, self.batched = what, max(1, int(block)), batched

    # ------------------------------------------------------------------ array protocol
    @property
    def shape(self) -> tuple[int, ...]:
        return ((1,) if self.batched else ()) + (self.n, *self.trailing)

    @property
    def ndim(self) -> int:
        return len(self.shape)

    @property
    def size(self) -> int:
        return int(np.prod(self.shape))

    def __len__(self) -> int:
        return self.shape[0]

    def __repr__(self) -> str:
        return f"BlockArray({self.what}, shape={self.shape}, block={self.block})"

    def __array__(self, dtype: Any = None, copy: Any = None) -> np.ndarray:
        raise TypeError(f"{self.what} of a log read block by block ({self.shape} float64) is "
                        "not held in memory and is not converted whole: index it (x[:, s0:s1]) "
                        "block by block, or read the log into memory with "
                        "dualarc.read_log(path, blocks=False)")

    def map(self, fn: Callable[[np.ndarray], np.ndarray], what: str | None = None
            ) -> BlockArray:
        """The field with ``fn`` applied to every block read (a row-wise conversion)."""
        read = self.read
        return BlockArray(self.n, self.trailing, lambda s0, s1, k: fn(read(s0, s1, k)),
                          what=what or self.what, block=self.block, batched=self.batched)

    def run(self) -> BlockArray:
        """The single run as an (N, *trailing) field (``x[0]``)."""
        return BlockArray(self.n, self.trailing, self.read, what=self.what, block=self.block,
                          batched=False)

    # ------------------------------------------------------------------ reads
    def __getitem__(self, key: Any) -> Any:
        key = key if isinstance(key, tuple) else (key,)
        if not self.batched:
            return self._samples(key)
        if not key:
            key = (slice(None),)
        first, rest = key[0], key[1:]
        if isinstance(first, (int, np.integer)) and not isinstance(first, bool):
            if first not in (0, -1):
                raise IndexError(f"run index {first} out of range for 1 run ({self.what})")
            return self.run()[rest] if rest else self.run()
        if not isinstance(first, slice):
            raise TypeError(f"{self.what}: the run index must be an int or a slice; got "
                            f"{first!r}")
        runs = range(*first.indices(1))
        out = self._samples(rest if rest else (slice(None),))
        return out[None] if len(runs) else out[None][:0]

    def _samples(self, key: tuple) -> Any:
        if not key:
            key = (slice(None),)
        idx, tail = _as_index(key[0]), key[1:]
        if isinstance(idx, slice):
            out, lead = self._range(*idx.indices(self.n)), 1
        elif isinstance(idx, np.ndarray):
            out, lead = self._gather(idx), idx.ndim
        else:
            i = int(idx) + (self.n if idx < 0 else 0)
            if not 0 <= i < self.n:
                raise IndexError(f"sample index {idx} out of range for {self.n} ({self.what})")
            out, lead = self._read(i, i + 1, 1)[0], 0
        return out[(slice(None),) * lead + tail] if tail else out

    def _read(self, s0: int, s1: int, step: int) -> np.ndarray:
        """Samples ``s0:s1:step`` (at most ``block`` of them), checked to be what was
        asked."""
        out = self.read(s0, s1, step)
        if out.shape != (len(range(s0, s1, step)), *self.trailing) or out.dtype != np.float64:
            raise RuntimeError(f"{self.what}: its source returned {out.shape} {out.dtype} "
                               f"for samples {s0}:{s1}:{step}")
        return out

    def _range(self, start: int, stop: int, step: int) -> np.ndarray:
        if step < 1:
            raise TypeError(f"{self.what}: a negative slice step is not supported")
        count = len(range(start, stop, step))
        out = np.empty((count, *self.trailing))
        for j0 in range(0, count, self.block):
            j1 = min(count, j0 + self.block)
            out[j0:j1] = self._read(start + j0 * step, start + (j1 - 1) * step + 1, step)
        return out

    def _gather(self, idx: np.ndarray) -> np.ndarray:
        flat = idx.ravel().astype(np.int64)
        flat = np.where(flat < 0, flat + self.n, flat)
        if flat.size and (flat.min() < 0 or flat.max() >= self.n):
            raise IndexError(f"sample index out of range for {self.n} ({self.what})")
        out = np.empty((flat.size, *self.trailing))
        order = np.argsort(flat, kind="stable")
        s = flat[order]
        i = 0
        while i < s.size:  # runs of nearby indices, at most one block each
            j = i + 1
            while j < s.size and s[j] - s[j - 1] <= GATHER_GAP and s[j] - s[i] < self.block:
                j += 1
            lo, hi = int(s[i]), int(s[j - 1]) + 1
            out[order[i:j]] = self._read(lo, hi, 1)[s[i:j] - lo]
            i = j
        return out.reshape(*idx.shape, *self.trailing)


def sliceable(x: Any) -> Any:
    """``x`` as something indexed slice by slice: a :class:`BlockArray` as it is, anything else
    as an array (``numpy.asarray``, no copy of an array)."""
    return x if isinstance(x, BlockArray) else np.asarray(x)
