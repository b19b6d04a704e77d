"""``dualarc sweep NAME``: run (or resume) a built-in Monte Carlo sweep.

The command itself is :mod:`dualarc.scale.cli` (:func:`~dualarc.scale.cli.add_sweep_parser`,
:func:`~dualarc.scale.cli.cmd_sweep`); this module gives it the options every command takes
(-q, -v, --json) and, with --json, sends the sweep's text to stderr and prints a JSON summary
(``summary.csv``'s rows) on stdout.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import math
import sys
from pathlib import Path
from typing import Any

from .. import __version__
from .common import EXIT_OK, emit_json

__all__ = ["add_parser", "run"]


def add_parser(subparsers: argparse._SubParsersAction,
               common: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add the ``sweep`` sub-command to ``subparsers`` (its -q / -v / --json are its own, with
    their own help: ``common`` is not used)."""
    from ..scale.cli import add_sweep_parser

    sw = add_sweep_parser(subparsers)
    # dualarc.scale.cli has no -q / -v / --json of its own: run() below provides them
    sw.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    sw.add_argument("-v", "--verbose", action="store_true",
                    help="the traceback of a failure")
    sw.add_argument("--json", action="store_true",
                    help="print a machine-readable JSON summary (summary.csv) on stdout")
    return sw


def _summary_rows(summary: Path) -> list[dict[str, Any]]:
    """The rows of ``summary.csv``, numbers as floats and non-finite ones as None."""
    with summary.open(newline="") as fh:
        rows: list[dict[str, Any]] = list(csv.DictReader(fh))
    for r in rows:
        for k, v in r.items():
            with contextlib.suppress(TypeError, ValueError):
                r[k] = float(v) if v not in ("", None) else None
                if r[k] is not None and not math.isfinite(r[k]):
                    r[k] = None
    return rows


def run(args: argparse.Namespace) -> int:
    """Run ``dualarc sweep``; returns the exit code of :func:`~dualarc.scale.cli.cmd_sweep`."""
    from ..scale.cli import cmd_sweep

    if args.quiet:
        args.no_progress = True
    if not args.json:
        return cmd_sweep(args)
    with contextlib.redirect_stdout(sys.stderr):  # the sweep's text goes to stderr
        code = cmd_sweep(args)
    out = args.out if args.out is not None else Path("dualarc-sweeps") / args.name
    data: dict[str, Any] = {"command": "sweep", "version": __version__, "name": args.name,
                            "exit_code": code, "out": str(out)}
    summary = out / "summary.csv"
    if code == EXIT_OK and summary.exists():
        data.update({"summary_csv": str(summary), "results_csv": str(out / "results.csv"),
                     "summary": _summary_rows(summary)})
    emit_json(data)
    return code
