"""Command line: ``dualarc`` (also ``python -m dualarc``).

With no sub-command it runs the main job on its built-in default: the feasibility study
(``dualarc study``: thesis Chapter 4 regenerated beside the published values, with the honest
estimators), written to ``dualarc-report/``.

Exit codes: 0 success, 1 a failed run (including an input file that is missing or cannot be
read), 2 a usage error (a bad option or value, an unusable ``--out``), 130 interrupted (Ctrl-C;
no traceback, no partial output file), 141 stdout closed early (``dualarc ... | head``: no
message, as a Unix tool killed by SIGPIPE; the shell reports 128 + 13 for those too).  Every
command takes ``-q`` (no progress), ``-v`` (more detail; tracebacks of failures) and ``--json``
(a machine-readable summary on stdout instead of the text; on an error, one JSON object
``{"command", "version", "error", "exit_code"}`` on stdout, the message still on stderr).
Output folders follow :mod:`dualarc.outputs`.

Each command is a module of :mod:`dualarc.commands` (``add_parser`` and ``run``), registered
here from :data:`COMMAND_TABLE`; this module builds the parser and maps errors to exit codes.
Degrees, feet, knots and g appear only at this edge (the command modules); everything inside
is SI.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import traceback
from collections.abc import Sequence
from types import ModuleType
from typing import IO, NoReturn

from . import __version__
from .commands import common as _common
from .commands import design, estimate, measure, simulate, study, sweep, trim
from .commands.common import (
    EXIT_BROKEN_PIPE,
    EXIT_ERROR,
    EXIT_INTERRUPTED,
    EXIT_USAGE,
    ConfigError,
    UsageError,
    common_parser,
    flagify,
)
from .outputs import OutputError

#: Every command and its module (``add_parser(subparsers, common)``, ``run(args)``), in the
#: order of ``dualarc --help``.
COMMAND_TABLE: tuple[tuple[str, ModuleType], ...] = (
    ("simulate", simulate),
    ("measure", measure),
    ("trim", trim),
    ("study", study),
    ("estimate", estimate),
    ("design", design),  # dualarc.design.cli
    ("sweep", sweep),  # dualarc.scale.cli
)
COMMANDS = tuple(name for name, _ in COMMAND_TABLE)
GLOBAL_FLAGS = ("-q", "--quiet", "-v", "--verbose", "--json")


class ArgumentError(SystemExit):
    """argparse's usage error (exit 2), carrying its message (for the ``--json`` error)."""

    def __init__(self, message: str) -> None:
        super().__init__(EXIT_USAGE)
        self.message = message


class _Parser(argparse.ArgumentParser):
    """argparse's parser, whose usage errors keep their message (:class:`ArgumentError`)."""

    def error(self, message: str) -> NoReturn:
        self.print_usage(sys.stderr)
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        raise ArgumentError(message)


class _ErrorTee:
    """stderr, remembering the last ``dualarc ...: error: ...`` line written (the message of
    a command that prints its own error), for the ``--json`` error object."""

    def __init__(self, stream: IO[str]) -> None:
        self.stream = stream
        self.last_error: str | None = None
        self._line = ""

    def write(self, text: str) -> int:
        self._line += text
        *lines, self._line = self._line.split("\n")
        for line in lines:
            if line.startswith("dualarc") and ": error: " in line:
                self.last_error = line.split(": error: ", 1)[1]
        return self.stream.write(text)

    def __getattr__(self, name: str) -> object:
        return getattr(self.stream, name)


def _parser() -> argparse.ArgumentParser:
    common = common_parser()
    p = _Parser(
        prog="dualarc",
        description=(
            "Attitude and rate-gyro-bias estimation with a dual-arc accelerometer array.\n"
            "Run with no arguments for the default job: the feasibility study and its report."
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=(
            "examples:\n"
            "  dualarc                               default job: the feasibility study\n"
            "  dualarc study --quick --out /tmp/r    a short smoke-test study\n"
            "  dualarc study sensitivity --runs 5    bias magnitude x slope study\n"
            "  dualarc simulate --scenario phase1 --turbulence none   Phase I, calm air\n"
            "  dualarc simulate --scenario turn60 --seed 7 --out runs/\n"
            "  dualarc measure runs/turn60-severe-seed7.npz --out runs/   its sensor log\n"
            "  dualarc estimate runs/turn60-severe-seed7-thesis-seed0-log.npz\n"
            "  dualarc trim --density thesis         trim with the thesis's air density\n"
            "  dualarc estimate flight.csv           attitude from a recorded log\n"
            "  dualarc design --radius-in 6          array observability and bounds\n"
            "  dualarc sweep arc_count --runs 5      Monte Carlo sweep of sensors per arc\n"
            "  dualarc estimate $DUALARC_SHARED_DATA/broad/02_undisturbed_slow_rotation_B.hdf5\n"
            "\n"
            "exit codes: 0 ok, 1 the run failed, 2 usage error, 130 interrupted, 141 stdout "
            "closed early\n"
        ),
    )
    p.add_argument("--version", action="version", version=f"dualarc {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    for _, module in COMMAND_TABLE:
        module.add_parser(sub, common)
    return p


def _normalise(argv: list[str]) -> list[str]:
    """``dualarc [options]`` is ``dualarc study [options]`` (the default job), and the output
    flags (-q, -v, --json) may come before the command."""
    lead = []
    while argv and argv[0] in GLOBAL_FLAGS:
        lead.append(argv.pop(0))
    if argv and argv[0] in COMMANDS:
        return [argv[0], *lead, *argv[1:]]
    if argv and argv[0] in ("-h", "--help", "--version") and not lead:
        return argv
    return ["study", *lead, *argv]  # the default job


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``dualarc`` command; returns the process exit code.

    stdout closed early (``dualarc trim --json | head -c 10``) exits quietly with
    :data:`~dualarc.commands.common.EXIT_BROKEN_PIPE`: the rest of the output goes to
    ``os.devnull``, as the Python documentation advises (signal module, "Note on SIGPIPE")."""
    try:
        code = _main(argv)
        sys.stdout.flush()  # a closed pipe fails here, not at the interpreter's exit
    except BrokenPipeError:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
        return EXIT_BROKEN_PIPE
    return code


def console_main() -> None:
    """The ``dualarc`` console script and ``python -m dualarc``: :func:`main`, then the exit.

    After Ctrl-C (exit code 130) the process ends at once (``os._exit``, the output streams
    flushed), once every ``with`` block has cleaned up: a process pool whose worker was
    stopped in the middle of sending a result can leave the pool's management thread waiting
    for the rest of it, and the interpreter joins that thread at exit (a Ctrl-C that never
    ends the command)."""
    code = main()
    if code == EXIT_INTERRUPTED:
        for stream in (sys.stdout, sys.stderr):
            with contextlib.suppress(Exception):
                stream.flush()
        os._exit(code)
    sys.exit(code)


def _emit_error(command: str | None, message: str, code: int) -> None:
    """The ``--json`` error object on stdout (the message is on stderr too)."""
    _common.emit_json({"command": command, "version": __version__, "error": message,
                       "exit_code": code})


def _main(argv: Sequence[str] | None) -> int:
    argv = _normalise(list(sys.argv[1:] if argv is None else argv))
    want_json = "--json" in argv
    command = argv[0] if argv and argv[0] in COMMANDS else None
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except ArgumentError as exc:  # a usage error, already on stderr
        if want_json:
            _emit_error(command, exc.message, EXIT_USAGE)
        return EXIT_USAGE
    except SystemExit as exc:  # --help / --version
        return int(exc.code or 0)
    module = dict(COMMAND_TABLE).get(args.command)
    if module is None:
        parser.print_help()
        return EXIT_USAGE
    if not getattr(args, "json", False):
        return _run(module, args)
    tee = _ErrorTee(sys.stderr)
    emitted = _common.json_emitted()
    sys.stderr = tee  # type: ignore[assignment]
    try:
        code = _run(module, args)
    finally:
        sys.stderr = tee.stream
    if code not in (0, EXIT_INTERRUPTED) and _common.json_emitted() == emitted:
        message = tee.last_error or f"dualarc {args.command} failed (see stderr)"
        _emit_error(args.command, message, code)
    return code


def _run(module: ModuleType, args: argparse.Namespace) -> int:
    """Run one command, mapping its errors to exit codes (the message on stderr)."""
    verbose = getattr(args, "verbose", False)
    try:
        return module.run(args)
    except KeyboardInterrupt:
        print("\ndualarc: interrupted (no output file was left half-written)", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        raise  # stdout closed early: main exits quietly
    except ConfigError as exc:
        print(f"dualarc {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except (UsageError, OutputError) as exc:
        print(f"dualarc {args.command}: error: {flagify(exc)}", file=sys.stderr)
        return EXIT_USAGE
    except ImportError as exc:
        print(f"dualarc {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    except (ValueError, TypeError, RuntimeError, OSError, ArithmeticError) as exc:
        if verbose:
            traceback.print_exc()
        print(f"dualarc {args.command}: error: {flagify(exc)}", file=sys.stderr)
        return EXIT_ERROR


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
