"""The command line's layout: one module per command in dualarc.commands, registered from
dualarc.cli's table, each with add_parser and run, and each command's --help exits 0."""

from __future__ import annotations

import argparse
import inspect

import pytest

from dualarc import cli
from dualarc.cli import main


def test_the_table_names_every_command_once():
    names = [name for name, _ in cli.COMMAND_TABLE]
    assert len(names) == len(set(names))
    assert set(names) == {"simulate", "measure", "trim", "study", "estimate", "design", "sweep"}
    assert cli.COMMANDS == tuple(names)


@pytest.mark.parametrize("name,module", cli.COMMAND_TABLE, ids=[n for n, _ in cli.COMMAND_TABLE])
def test_every_command_module_has_add_parser_and_run(name, module):
    assert module.__name__ == f"dualarc.commands.{name}"
    assert (module.__doc__ or "").strip(), f"{module.__name__} has no docstring"
    for attr, params in (("add_parser", ["subparsers", "common"]), ("run", ["args"])):
        fn = getattr(module, attr, None)
        assert callable(fn), f"{module.__name__}.{attr}"
        assert list(inspect.signature(fn).parameters) == params
    sub = argparse.ArgumentParser(prog="dualarc").add_subparsers(dest="command")
    parser = module.add_parser(sub, cli.common_parser())
    assert isinstance(parser, argparse.ArgumentParser) and parser.prog == f"dualarc {name}"


@pytest.mark.parametrize("name", cli.COMMANDS)
def test_every_command_help_exits_0(name, capsys):
    assert main([name, "--help"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"usage: dualarc {name}")
