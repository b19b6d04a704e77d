"""Per-sample results held in ``.npy`` files and returned memory-mapped (issue 21): the folder
an estimate of a long log is written into by :func:`~dualarc.estimators.filter.estimate`
(and ``dualarc.estimate``), chunk by chunk, and mapped back read-only
(``numpy.load(path, mmap_mode="r")``).

A :class:`MappedFolder` is either the user's (``out_dir=``: the files are kept) or a private
temporary folder (``tempfile.mkdtemp``), removed as soon as its files are mapped.  Why removed
once mapped rather than when the estimate is collected (``weakref.finalize``): on POSIX
systems (Linux, macOS) a file that is removed while it is mapped lives on, unnamed, until its
last mapping goes, so the data stay valid for as long as any array or view of them does and
the disk space is freed with the last of them; nothing is left to clean up later, not even
when the interpreter is killed after the call.  A finalizer would have to follow every
array and view out of the estimate (``q = est.quaternion[0]`` outlives ``est``) and does not
run at all on ``kill -9``.  Where a mapped file cannot be removed (Windows:
:data:`REMOVE_WHEN_MAPPED` is False there) the folder is removed by a ``weakref.finalize`` of
the object that owns the arrays, when it is collected or at exit, as far as the files are no
longer mapped then.

Writes and reads of whole files go through plain file I/O, block by block
(:func:`convert_blocks`): a page touched through a memory map stays resident, and counted in
the process's resident memory, until it is unmapped.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import weakref
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["REMOVE_WHEN_MAPPED", "MappedFolder", "convert_blocks"]

#: Whether a private folder is removed as soon as its files are mapped (POSIX: a removed file
#: stays alive while mapped); otherwise it is removed when its owner is collected (module
#: docstring).
REMOVE_WHEN_MAPPED = os.name == "posix"


class MappedFolder:
    """The folder an estimate's per-sample arrays are written into and mapped from:
    ``out_dir`` (created, kept) or, with ``out_dir=None``, a private temporary folder removed
    once mapped (module docstring).  Use it as a context manager: leaving it removes a private
    folder (on an error too), or, where :data:`REMOVE_WHEN_MAPPED` is False, hands its
    removal to a finalizer of the object given to :meth:`own`."""

    def __init__(self, out_dir: str | os.PathLike | None = None) -> None:
        self.keep = out_dir is not None
        if self.keep:
            self.path = Path(out_dir)
            if self.path.exists() and not self.path.is_dir():
                raise NotADirectoryError(f"argument 'out_dir' must be a folder (created if "
                                         f"missing); got the file {self.path}")
        else:
            self.path = Path(tempfile.mkdtemp(prefix="dualarc-estimate-"))
        self._owner: Any = None

    def __enter__(self) -> MappedFolder:
        return self

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> None:
        if self.keep:
            return
        if REMOVE_WHEN_MAPPED or exc_type is not None or self._owner is None:
            shutil.rmtree(self.path, ignore_errors=True)
        else:
            weakref.finalize(self._owner, shutil.rmtree, str(self.path), True)

    def own(self, owner: Any) -> Any:
        """``owner`` (the estimate holding the arrays) marked as what the folder lives as long
        as, where it is not removed once mapped; returns ``owner``."""
        self._owner = owner
        return owner

    def map(self, name: str) -> np.ndarray:
        """The file ``<name>.npy`` of this folder, memory-mapped read-only."""
        return np.load(self.path / f"{name}.npy", mmap_mode="r")

    def note(self) -> str:
        """What ``metadata['notes']`` says of the arrays mapped from this folder."""
        where = (f"files in {self.path}, kept (out_dir)" if self.keep else
                 f"files in the temporary folder {self.path}, " +
                 ("removed once mapped: the data live while an array of them does"
                  if REMOVE_WHEN_MAPPED else "removed when the estimate is collected"))
        return (f"the per-sample arrays are read-only memory maps (numpy.memmap) of {where}; "
                "the log was estimated in chunks (estimate_to_disk)")


def convert_blocks(source: Path, target: Path, fn: Callable[[np.ndarray], np.ndarray],
                   block: int = 1 << 18) -> None:
    """``target`` (.npy, float64) = ``fn`` of the (B, N, ...) array in ``source`` (.npy),
    ``block`` samples of one run at a time (``fn`` keeps the shape of what it is given), by
    plain reads and writes: no page of either file is mapped."""
    m = np.load(source, mmap_mode="r")  # the header only
    shape, dtype, offset = m.shape, m.dtype, int(m.offset)
    del m
    width = int(np.prod(shape[2:], dtype=np.int64))
    b, n = shape[0], shape[1]
    with open(source, "rb") as src, open(target, "wb") as out:
        np.lib.format.write_array_header_1_0(out, {"descr": "<f8", "fortran_order": False,
                                                   "shape": shape})
        src.seek(offset)
        for _ in range(b):
            for s0 in range(0, n, block):
                m_ = min(n, s0 + block) - s0
                x = np.fromfile(src, dtype=dtype, count=m_ * width).reshape(m_, *shape[2:])
                out.write(np.ascontiguousarray(fn(x), dtype="<f8").tobytes())
