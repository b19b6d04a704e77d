"""Command line: ``dualarc`` (also ``python -m dualarc``).

With no sub-command it runs the main job on its built-in default: the feasibility study
(``dualarc study``: thesis Chapter 4 regenerated beside the published values, with the honest
estimators), written to ``dualarc-report/``.

Exit codes: 0 success, 1 a failed run (including an input file that is missing or cannot be
read), 2 a usage error (a bad option or value, an unusable ``--out``), 130 interrupted (Ctrl-C;
no traceback, no partial output file).  Every command takes ``-q`` (no progress), ``-v`` (more
detail; tracebacks of failures) and ``--json`` (a machine-readable summary on stdout instead of
the text).  Output folders follow :mod:`dualarc.outputs`.

Each command is a module of :mod:`dualarc.commands` (``add_parser`` and ``run``), registered
here from :data:`COMMAND_TABLE`; this module builds the parser and maps errors to exit codes.
Degrees, feet, knots and g appear only at this edge (the command modules); everything inside
is SI.
"""

from __future__ import annotations

import argparse
import sys
import traceback
from collections.abc import Sequence
from types import ModuleType

from . import __version__
from .commands import design, estimate, measure, simulate, study, sweep, trim
from .commands.common import (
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


def _parser() -> argparse.ArgumentParser:
    common = common_parser()
    p = argparse.ArgumentParser(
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
            "exit codes: 0 ok, 1 the run failed, 2 usage error, 130 interrupted\n"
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
    """Entry point of the ``dualarc`` command; returns the process exit code."""
    argv = _normalise(list(sys.argv[1:] if argv is None else argv))
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: usage errors exit 2, --help / --version 0
        return int(exc.code or 0)
    module = dict(COMMAND_TABLE).get(args.command)
    if module is None:
        parser.print_help()
        return EXIT_USAGE
    verbose = getattr(args, "verbose", False)
    try:
        return module.run(args)
    except KeyboardInterrupt:
        print("\ndualarc: interrupted (no output file was left half-written)", file=sys.stderr)
        return EXIT_INTERRUPTED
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
