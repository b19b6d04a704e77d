"""The compiled kernels: which a job compiles, how long each takes to compile, and a progress
line per kernel while a fresh install compiles them.

numba compiles a kernel on its first call and caches it on disk (:mod:`dualarc._jit`); a
fresh install's first run therefore compiles, every later run loads.  So that a first run
never looks hung, a command wraps its work in :func:`compile_progress`, which watches numba
compile (:func:`dualarc._jit.watch_compiles`) and shows one line per kernel::

    compiling filter kernel 4/8 (first run only): 12 s elapsed, about 36 s left; 4 more after
    it, about 9 s

Its estimate is the kernel's own compile time on this machine, as last measured (every
compile is timed and stored beside numba's cache, ``dualarc-compile-times.json``), else its
time on the 2-core development machine (:data:`KERNELS`, cold compiles of commit
``616176f`` in a fresh ``NUMBA_CACHE_DIR``, the smoother's of ``e94f47a``, Python 3.11.7,
numba 0.68.1, other jobs running), scaled by how much
slower or faster the kernels compiled so far in the run took against theirs (weighted
toward 1 while few seconds of them are measured).  A kernel that
outlasts its estimate says so ("longer than its 48 s estimate"), never "about 0 s left".
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from importlib import import_module
from pathlib import Path
from typing import Any

from ._jit import cache_folder, uncached, watch_compiles
from .progress import format_duration

__all__ = ["JOBS", "KERNELS", "STORE_NAME", "CompileMonitor", "Kernel", "cold_kernels",
           "compile_progress", "stored_time"]


@dataclass(frozen=True)
class Kernel:
    """A compiled function a command calls from Python (``module:function``), what the
    progress line calls it, and its cold compile time on the development machine (s)."""

    name: str
    label: str
    default_s: float

    @property
    def module(self) -> str:
        return self.name.split(":", 1)[0]

    @property
    def function(self) -> str:
        return self.name.split(":", 1)[1]


def _kernels(*entries: tuple[str, str, float]) -> dict[str, Kernel]:
    return {name: Kernel(name, label, seconds) for name, label, seconds in entries}


#: Every kernel called from Python (a kernel's callees compile with it).  The seconds: cold
#: compiles on the 2-core development machine (see the module docstring).
KERNELS: dict[str, Kernel] = _kernels(
    ("dualarc.plant.kernel:derivative", "plant dynamics", 1.0),
    ("dualarc.plant.kernel:simulate_batch", "plant simulation loop", 2.2),
    ("dualarc.estimators.filter:_screen_loop", "input screening", 1.2),
    ("dualarc.estimators.filter_kernel:run", "filter kernel", 48.5),
    ("dualarc.estimators.models.zero_rate:_rest_loop", "rest detector", 3.6),
    ("dualarc.estimators.models.turn:_turn_loop", "turn detector", 1.5),
    ("dualarc.estimators.models.signals:lowpass_series", "low-pass filter", 0.5),
    ("dualarc.estimators.peers:_integrate", "gyro integration (peer)", 1.2),
    ("dualarc.estimators.smoother:_fuse_run", "smoother fusion", 18.7),
)

_PLANT = ("dualarc.plant.kernel:derivative", "dualarc.plant.kernel:simulate_batch")
_FILTER = ("dualarc.estimators.filter:_screen_loop",
           "dualarc.estimators.models.zero_rate:_rest_loop",
           "dualarc.estimators.models.turn:_turn_loop",
           "dualarc.estimators.filter_kernel:run")
#: The kernels each command compiles, in the order it first calls them (a kernel a job does
#: not call in the end is simply never counted as compiled; one it calls that is not listed
#: is added to the count when it starts compiling).
JOBS: dict[str, tuple[str, ...]] = {
    "simulate": _PLANT,
    "estimate": _FILTER,
    "smooth": (*_FILTER, "dualarc.estimators.smoother:_fuse_run"),
    "study": (*_PLANT, *_FILTER, "dualarc.estimators.models.signals:lowpass_series",
              "dualarc.estimators.peers:_integrate"),
}

#: The file, in each kernel's numba cache folder, of this machine's measured compile times.
STORE_NAME = "dualarc-compile-times.json"
#: Bounds of the factor by which this run's compiles are slower than the defaults'.
_SPEED_RANGE = (0.3, 5.0)
#: The speed factor's prior weight (s of default compile time counted as taken at the
#: development machine's speed): a few small kernels, whose first also pays numba's own
#: start-up, do not scale the filter kernel's 48 s (a cold default job on the busy 2-core
#: machine: the plant and screening took 7 s against 4.4, the filter kernel 51 s against
#: 48.5; the unweighted factor 1.6 had estimated it at 76 s).
_SPEED_PRIOR_S = 10.0


def cold_kernels(names: Iterable[str]) -> list[str]:
    """The kernels among ``names`` (``module:function``) that numba would compile on first
    use (no usable on-disk cache); empty without numba."""
    pairs = [tuple(n.split(":", 1)) for n in names]
    return uncached(pairs)  # type: ignore[arg-type]


def _dispatcher(name: str) -> Any:
    module, function = name.split(":", 1)
    try:
        return getattr(import_module(module), function)
    except (ImportError, AttributeError):
        return None


def _store(name: str) -> Path | None:
    folder = cache_folder(_dispatcher(name))
    return None if folder is None else folder / STORE_NAME


def _read(path: Path) -> dict[str, float]:
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    return {str(k): float(v) for k, v in data.items()
            if isinstance(v, (int, float)) and v > 0} if isinstance(data, dict) else {}


def stored_time(name: str) -> float | None:
    """This machine's last measured compile time of kernel ``name`` (s), or ``None``."""
    path = _store(name)
    return None if path is None else _read(path).get(name)


def _record(name: str, seconds: float) -> None:
    """Store a measured compile time beside the kernel's cache (atomically; a folder that is
    not writable keeps nothing)."""
    path = _store(name)
    if path is None:
        return
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        data = _read(path)
        data[name] = round(float(seconds), 2)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".compile-times-")
        with os.fdopen(fd, "w") as fh:
            json.dump(data, fh, indent=1, sort_keys=True)
        os.replace(tmp, path)
    except OSError:
        return


class CompileMonitor:
    """What :func:`compile_progress` saw: ``compiled`` maps each kernel compiled to its
    seconds.  Drives one progress phase per kernel (``progress``: a
    :class:`~dualarc.progress.Progress`, a plain ``callable(message)``, or ``None``)."""

    def __init__(self, progress: Any, cold: list[str]) -> None:
        self.progress = progress
        self.cold = list(cold)
        self.compiled: dict[str, float] = {}
        self.done: set[str] = set()
        self._stored = {n: stored_time(n) for n in self.cold}
        self._measured = 0.0  # this run's compiles, and the defaults' of the same kernels
        self._defaults = 0.0
        self._phase: Any = None
        self._held: list[Any] = []  # the phases held while a kernel compiles
        self._estimate_s = 0.0  # the estimate of the kernel compiling now

    def speed(self) -> float:
        """This run's compile times over the development machine's, so far, weighted toward
        1 by :data:`_SPEED_PRIOR_S` (1 at first)."""
        lo, hi = _SPEED_RANGE
        ratio = (self._measured + _SPEED_PRIOR_S) / (self._defaults + _SPEED_PRIOR_S)
        return min(hi, max(lo, ratio))

    def estimate(self, name: str) -> float:
        """Seconds kernel ``name`` should take to compile here."""
        stored = self._stored.get(name)
        if stored is not None:
            return stored
        default = KERNELS[name].default_s if name in KERNELS else 5.0
        return default * self.speed()

    def left_after(self, name: str) -> tuple[int, float]:
        """The kernels still to compile after ``name`` and their estimated seconds."""
        rest = [n for n in self.cold if n != name and n not in self.done]
        return len(rest), sum(self.estimate(n) for n in rest)

    def announce(self) -> None:
        """One line before the first kernel: how many, about how long, from what."""
        total = sum(self.estimate(n) for n in self.cold)
        known = sum(self._stored.get(n) is not None for n in self.cold)
        source = ("this machine's previous compiles" if known == len(self.cold) else
                  "the 2-core development machine's compile times" if not known else
                  f"this machine's previous compiles ({known} of {len(self.cold)}) and the "
                  "development machine's times")
        self._say(f"compiling {len(self.cold)} numba kernel(s), first run only (later runs "
                  f"load them from numba's cache): about {format_duration(total)} in all, "
                  f"estimated from {source}")

    def _say(self, message: str) -> None:
        note = getattr(self.progress, "note", None)
        if note is not None:
            note(message)
        elif callable(self.progress):
            self.progress(message)

    def start(self, name: str) -> None:
        if name not in self.cold:
            self.cold.append(name)
            self._stored[name] = stored_time(name)
        label = KERNELS[name].label if name in KERNELS else name
        i = len([n for n in self.cold if n in self.done]) + 1
        title = f"compiling {label} {i}/{len(self.cold)} (first run only)"
        more, more_s = self.left_after(name)
        detail = (f"{more} more after it, about {format_duration(more_s)}" if more else
                  "the last to compile")
        phase = getattr(self.progress, "phase", None)
        if phase is None:
            self._say(f"{title}: about {format_duration(self.estimate(name))}; {detail}")
            return
        suspend = getattr(self.progress, "suspend", None)
        self._held = suspend() if suspend is not None else []
        self._estimate_s = self.estimate(name)
        self._phase = phase(title, estimate_s=self._estimate_s, tick=True, announce=True,
                            detail=detail)

    def end(self, name: str, seconds: float, callees: list[str]) -> None:
        self.compiled[name] = self.compiled.get(name, 0.0) + seconds
        self.done.update(n for n in (name, *callees) if n in self.cold)
        if self._stored.get(name) is None and name in KERNELS:
            self._measured += seconds
            self._defaults += KERNELS[name].default_s
        _record(name, seconds)
        if self._phase is not None:
            self._phase.finish(detail=f"done (estimated "
                                      f"{format_duration(self._estimate_s)})")
            self._phase = None
        self._resume()

    def _resume(self) -> None:
        if self._held:
            self.progress.resume(self._held)
            self._held = []

    def abandon(self) -> None:
        if self._phase is not None:
            self._phase.stop()
            self._phase = None
        self._resume()


@contextmanager
def compile_progress(progress: Any, names: Iterable[str]) -> Iterator[CompileMonitor]:
    """Within the block, a progress line per kernel numba compiles (the job's kernels
    ``names``, see :data:`JOBS`, and any other it compiles), each with its estimate (see the
    module docstring); every compile's time is stored for the next estimate.  Prints nothing
    when the job's kernels are all cached (a kernel compiled anyway, for a type signature the
    cache lacks, still gets its line).  Yields the :class:`CompileMonitor`."""
    monitor = CompileMonitor(progress, cold_kernels(names))
    if monitor.cold:
        monitor.announce()
    try:
        with watch_compiles(monitor.start, monitor.end):
            yield monitor
    except BaseException:
        monitor.abandon()
        raise

