"""Progress output for long commands, on stderr: one updating line on a terminal, plain lines
otherwise (a log file gets a line once a phase has run 1 s, then about every 5 s, and at its
end; a phase shorter than a second prints nothing there).

``progress("message")`` shows a status message; ``progress.phase(name, total)`` a phase with a
count, the elapsed time and an estimate of the time left::

    ph = progress.phase("cases", total=48, estimate_s=40.0)
    for ... :
        ph.advance(weight=cost)        # weights: the expected cost of each item
    ph.finish()

The estimate is the elapsed time scaled by the weight still to do (``estimate_s`` until the
first item is done).  A phase that outlasts its ``estimate_s`` with no item done says so
("longer than its 44 s estimate"), never "about 0 s left".  ``Progress(enabled=False)``
(``-q``) prints nothing.
"""

from __future__ import annotations

import sys
import threading
import time
from typing import TextIO

__all__ = ["Phase", "Progress", "format_duration"]

WIDTH = 110
PLAIN_INTERVAL_S = 5.0


def format_duration(seconds: float) -> str:
    """``42 s``, ``3 min 05 s``."""
    s = max(0.0, float(seconds))
    if s < 59.5:
        return f"{s:.0f} s"
    m, r = divmod(round(s), 60)
    return f"{m} min {r:02d} s"


class Progress:
    """Callable progress display on stderr: ``progress("message")``, then ``done()``."""

    def __init__(self, enabled: bool = True, *, stream: TextIO | None = None) -> None:
        self.enabled = enabled
        self.stream = stream if stream is not None else sys.stderr
        try:
            self.tty = bool(self.stream.isatty())
        except (AttributeError, ValueError):
            self.tty = False
        self.t0 = time.perf_counter()
        self._open = False  # an unterminated line on the terminal
        self._lock = threading.Lock()
        self._phases: list[Phase] = []  # the phases started and not yet ended

    def _write(self, line: str, *, final: bool = False) -> None:
        if not self.enabled:
            return
        with self._lock:
            if self.tty:
                end = "\n" if final else ""
                print("\r" + line[:WIDTH].ljust(WIDTH), end=end, file=self.stream, flush=True)
                self._open = not final
            else:
                print(line, file=self.stream, flush=True)

    def __call__(self, message: str) -> None:
        self._write(f"{time.perf_counter() - self.t0:7.1f} s  {message}")

    def note(self, message: str) -> None:
        """A line that stays (not overwritten on a terminal)."""
        self._write(f"{time.perf_counter() - self.t0:7.1f} s  {message}", final=True)

    def phase(self, name: str, total: int = 0, *, unit: str = "", estimate_s: float | None = None,
              total_weight: float | None = None, tick: bool = False,
              announce: bool = False, detail: str = "") -> Phase:
        """Start a phase of ``total`` items (``total_weight``: their summed weights, default
        ``total``).  ``tick``: on a terminal, redraw the line every second (for phases that
        block without items, such as compiling).  ``announce``: in a log file too, a line at
        once (a phase that may be short but should not pass unseen).  ``detail``: the text
        after the counts (:meth:`Phase.advance` may change it)."""
        return Phase(self, name, total, unit=unit, estimate_s=estimate_s,
                     total_weight=total_weight, detail=detail).start(tick=tick,
                                                                      announce=announce)

    def suspend(self) -> list[Phase]:
        """Hold every open phase (no line of theirs) while something else shows its own, such
        as a kernel compiling inside an "estimating" phase; returns them for :meth:`resume`."""
        held = [p for p in self._phases if not p._finished]
        for p in held:
            p.hold()
        return held

    def resume(self, held: list[Phase]) -> None:
        """Show the phases of :meth:`suspend` again (their estimates moved on by the time they
        were held: it was not their work)."""
        for p in held:
            p.release()

    def done(self) -> None:
        """End an open terminal line."""
        if self.enabled and self.tty and self._open:
            with self._lock:
                print(file=self.stream, flush=True)
                self._open = False


class Phase:
    """One phase of a :class:`Progress` (see the module docstring): made and started by
    :meth:`Progress.phase` (a phase made here shows nothing until :meth:`start`)."""

    def __init__(self, progress: Progress, name: str, total: int, *, unit: str = "",
                 estimate_s: float | None = None, total_weight: float | None = None,
                 detail: str = "") -> None:
        self.progress = progress
        self.name = name
        self.total = int(total)
        self.unit = unit
        self.estimate_s = estimate_s
        self.total_weight = float(total_weight if total_weight is not None else total)
        self.done_count = 0
        self.done_weight = 0.0
        self.detail = detail
        self.t0 = time.perf_counter()
        self._last_plain = -1e9
        self._printed = False
        self._finished = False
        self._held_at: float | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def start(self, *, tick: bool = False, announce: bool = False) -> Phase:
        """Show the phase and return it.  ``tick``: on a terminal, redraw its line every
        second; ``announce``: in a log file too, a line at once (:meth:`Progress.phase`)."""
        self.progress._phases.append(self)
        self._show(force=announce)
        if tick and self.progress.enabled:
            self._thread = threading.Thread(target=self._ticker, daemon=True)
            self._thread.start()
        return self

    def _ticker(self) -> None:
        while not self._stop.wait(1.0):
            try:
                self._show()
            except (ValueError, OSError):  # the stream was closed under us
                return

    def __enter__(self) -> Phase:
        return self

    def __exit__(self, exc_type, *exc: object) -> None:
        if exc_type is None:
            if not self._finished:
                self.finish()
        else:
            self.stop()

    def stop(self) -> None:
        """Stop the ticker without a final line (the phase was abandoned)."""
        self._stop.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=2.0)
        self._finished = True
        self._forget()
        self.progress.done()

    def _forget(self) -> None:
        try:
            self.progress._phases.remove(self)
        except ValueError:
            pass

    def hold(self) -> None:
        """Show nothing until :meth:`release` (see :meth:`Progress.suspend`)."""
        if self._held_at is None:
            self._held_at = time.perf_counter()

    def release(self) -> None:
        """Show again; an ``estimate_s`` moves on by the time held."""
        if self._held_at is None:
            return
        if self.estimate_s is not None:
            self.estimate_s += time.perf_counter() - self._held_at
        self._held_at = None

    def elapsed(self) -> float:
        return time.perf_counter() - self.t0

    def left(self) -> float | None:
        """Estimated seconds left (None when unknown, or when the phase has outlasted its
        ``estimate_s`` with no item done: :meth:`line` then says so)."""
        el = self.elapsed()
        if self.done_weight > 0 and self.total_weight > 0:
            return el * max(self.total_weight - self.done_weight, 0.0) / self.done_weight
        if self.estimate_s is not None and el < self.estimate_s:
            return self.estimate_s - el
        return None

    def overdue(self) -> bool:
        """Whether the phase has outlasted its ``estimate_s`` with no item done."""
        return (self.done_weight <= 0 and self.estimate_s is not None
                and self.elapsed() >= self.estimate_s)

    def line(self) -> str:
        parts = [self.name]
        if self.total:
            parts.append(f"{self.done_count}/{self.total}{' ' + self.unit if self.unit else ''}")
        parts.append(f"{format_duration(self.elapsed())} elapsed")
        left = self.left()
        if left is not None and not self._finished:
            parts.append(f"about {format_duration(left)} left" if left >= 0.5
                         else "under 1 s left")
        elif not self._finished and self.overdue():
            parts.append(f"longer than its {format_duration(self.estimate_s or 0.0)} estimate")
        if self.detail:
            parts.append(self.detail)
        return ": ".join(parts[:1]) + ": " + ", ".join(parts[1:])

    def _show(self, force: bool = False) -> None:
        p = self.progress
        if not p.enabled or self._held_at is not None:
            return
        if p.tty:
            p._write(self.line())
            self._printed = True
            return
        now = time.perf_counter()
        if force or (now - self.t0 >= 1.0 and now - self._last_plain >= PLAIN_INTERVAL_S):
            self._last_plain = now
            self._printed = True
            p._write(self.line())

    def advance(self, n: int = 1, *, weight: float | None = None, detail: str = "") -> None:
        """``n`` more items done, of summed ``weight`` (default ``n``)."""
        self.done_count += n
        self.done_weight += float(n if weight is None else weight)
        if detail:
            self.detail = detail
        self._show()

    def finish(self, detail: str = "") -> float:
        """End the phase (its final line stays); returns its duration in seconds."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        if self._finished:
            return self.elapsed()
        self._finished = True
        self._forget()
        self.release()
        if detail:
            self.detail = detail
        el = self.elapsed()
        p = self.progress
        if p.enabled and el >= 1.0:
            p._write(self.line(), final=True)
        elif p.enabled and p.tty:  # under a second: erase the line
            with p._lock:
                print("\r" + " " * WIDTH + "\r", end="", file=p.stream, flush=True)
                p._open = False
        return el
