"""What the ``dualarc`` commands share: exit codes, the usage errors, the common output options
(-q / -v / --json, --out / --force), the checks of option values in the user's units, the
error-message wording (CLI flags, not library arguments), JSON and text output, progress, and
the study's local worker processes.

Nothing here loads the numerical stack: building the parser stays light.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import re
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..progress import Progress

if TYPE_CHECKING:  # pragma: no cover
    from ..scale.executors import Executor

__all__ = [
    "EXIT_BROKEN_PIPE",
    "EXIT_ERROR",
    "EXIT_INTERRUPTED",
    "EXIT_OK",
    "EXIT_USAGE",
    "FLAGS",
    "ConfigError",
    "UsageError",
    "add_out_args",
    "check_float",
    "check_int",
    "common_parser",
    "emit_json",
    "flagify",
    "json_emitted",
    "local_executor",
    "make_progress",
    "say",
]

EXIT_OK = 0
EXIT_ERROR = 1
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130
#: stdout closed early (``dualarc ... | head``): 128 + SIGPIPE, what the shell reports for a
#: Unix tool that the closed pipe stopped.
EXIT_BROKEN_PIPE = 141


class UsageError(Exception):
    """A bad option or value: exit code 2."""


class ConfigError(UsageError):
    """A bad value in a --config file (its message names the file's key, not a flag)."""


# --------------------------------------------------------------------------- parser pieces


def common_parser() -> argparse.ArgumentParser:
    """The options every command takes (-q, -v, --json), as a parent parser."""
    c = argparse.ArgumentParser(add_help=False)
    g = c.add_argument_group("output")
    g.add_argument("-q", "--quiet", action="store_true",
                   help="no progress output (errors and the result only)")
    g.add_argument("-v", "--verbose", action="store_true",
                   help="more detail, and the traceback of a failure")
    g.add_argument("--json", action="store_true",
                   help="print a machine-readable JSON summary on stdout instead of the text")
    return c


def add_out_args(p: argparse.ArgumentParser, default: str, what: str) -> None:
    """Add ``--out`` (default ``./<default>``, described as ``what``) and ``--force``."""
    p.add_argument("--out", type=Path, default=Path(default),
                   help=f"{what} (default: ./{default}); a folder dualarc did not make must "
                        "be empty, or given with --force")
    p.add_argument("--force", action="store_true",
                   help="write into a non-empty --out folder that dualarc did not make "
                        "(other files there are left alone)")


# --------------------------------------------------------------------------- messages, checks

#: Library argument names and the CLI flags they come from, for error messages.
FLAGS = {"seed": "--seed", "runs": "--runs", "duration": "--duration", "airspeed":
         "--airspeed-kt", "altitude": "--altitude-ft", "gyro_noise": "--gyro-noise",
         "accel_noise": "--accel-noise", "gravity": "--gravity", "n_per_arc": "--n-per-arc",
         "radius": "--radius-in", "noise": "--noise-g", "rate_hz": "--rate-hz",
         "workers": "--workers"}


def flagify(message: object) -> str:
    """Name CLI flags, not library arguments, in a library's error message; offer only fixes
    the CLI has."""
    def repl(m: re.Match) -> str:
        flag = FLAGS.get(m.group(1))
        return flag if flag else m.group(0)

    msg = re.sub(r"argument '(\w+)'", repl, str(message))
    msg = msg.replace("(or pass unknown_columns='ignore')",
                      "(or rerun with --ignore-unknown-columns)")
    msg = msg.replace("missing samples are accepted only with metadata['allow_missing'] = True",
                      "missing samples are accepted with --allow-missing (CSV logs), or "
                      "\"allow_missing\": true in the log's sidecar <log>.metadata.json")
    msg = msg.replace("pass geometry= or put the geometry in",
                      "put the array geometry in")
    return msg


def check_int(flag: str, value: int | None, low: int) -> None:
    """A :class:`UsageError` naming ``flag`` unless ``value`` is None or at least ``low``."""
    if value is not None and value < low:
        what = "non-negative" if low == 0 else f"at least {low}"
        raise UsageError(f"{flag} must be {what}; got {value}")


def check_float(flag: str, value: float | None, *, positive: bool = True,
                low: float | None = None, high: float | None = None, unit: str = "") -> None:
    """A :class:`UsageError` naming ``flag`` (and ``unit``) unless ``value`` is None, or finite,
    positive when ``positive`` and within ``low`` .. ``high`` when they are given."""
    if value is None:
        return
    u = f" {unit}" if unit else ""
    if not math.isfinite(value):
        raise UsageError(f"{flag} must be a finite number; got {value}")
    if positive and not value > 0.0:
        raise UsageError(f"{flag} must be positive; got {value:g}{u}")
    if (low is not None and value < low) or (high is not None and value > high):
        raise UsageError(f"{flag} must be between {low:g} and {high:g}{u}; got {value:g}{u}")


# --------------------------------------------------------------------------- output


_EMITTED = [0]  # JSON objects printed by emit_json in this process


def emit_json(data: dict[str, Any]) -> None:
    """Print ``data`` as the command's JSON summary on stdout (NaN and infinities refused)."""
    from ..outputs import json_ready

    text = json.dumps(json_ready(data), indent=2, allow_nan=False)
    _EMITTED[0] += 1
    print(text)


def json_emitted() -> int:
    """How many JSON objects :func:`emit_json` has printed in this process (the command line
    prints its ``--json`` error object only when the failed command printed none)."""
    return _EMITTED[0]


def say(args: argparse.Namespace, *lines: str) -> None:
    """Human output on stdout (suppressed by --json)."""
    if not getattr(args, "json", False):
        for line in lines:
            print(line)


def make_progress(args: argparse.Namespace) -> Progress:
    """Progress on stderr, off with -q (or --no-progress)."""
    quiet = getattr(args, "quiet", False) or getattr(args, "no_progress", False)
    return Progress(not quiet)


@contextlib.contextmanager
def local_executor(workers: int | None) -> Iterator[Executor]:
    """Local worker processes for a study (one per core, or ``workers``; 1: this process).
    On Ctrl-C the workers are stopped at once."""
    from ..scale.executors import make_executor

    ex = make_executor(workers)
    try:
        yield ex
    except BaseException:
        pool = getattr(ex, "_pool", None)
        for proc in list(getattr(pool, "_processes", {}).values()) if pool else []:
            with contextlib.suppress(Exception):
                proc.terminate()
        raise
    finally:
        ex.close()
