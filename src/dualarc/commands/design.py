"""``dualarc design``: what an accelerometer array observes, how well, and what would help
(rank, observable quantities, Cramer-Rao bounds, radius and sensor-count scaling, the posterior
bound along a manoeuvre beside the MEKF's Monte Carlo RMSE), written into ``--out``.

The command itself is :mod:`dualarc.design.cli` (:func:`~dualarc.design.cli.add_design_parser`,
:func:`~dualarc.design.cli.cmd_design`), registered with the options every command takes.
"""

from __future__ import annotations

import argparse

__all__ = ["add_parser", "run"]


def add_parser(subparsers: argparse._SubParsersAction,
               common: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add the ``design`` sub-command (with the ``common`` options) to ``subparsers``."""
    from ..design.cli import add_design_parser

    return add_design_parser(subparsers, parents=[common])


def run(args: argparse.Namespace) -> int:
    """Run ``dualarc design``; returns the exit code of :func:`~dualarc.design.cli.cmd_design`."""
    from ..design.cli import cmd_design

    return cmd_design(args)
