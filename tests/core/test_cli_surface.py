"""The command line as a user first meets it: ``--help`` everywhere, a bare ``adaptix``,
and wrong flags or values, each answered without a traceback.

The subcommands are read from the parser itself, so a new subcommand is covered
without a new test.
"""

from __future__ import annotations

import argparse
import re

import pytest

from adaptix.cli import build_parser, main
from adaptix.cli.numbers import Number


def _subcommands() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    for action in parser._actions:  # argparse keeps the subparsers only here
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    raise AssertionError("adaptix has no subcommands")


SUBCOMMANDS = sorted(_subcommands())


def test_root_help_lists_every_command(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["--help"])
    assert exit_.value.code == 0
    out = capsys.readouterr().out
    for name in SUBCOMMANDS:
        assert name in out


def test_bare_adaptix_prints_usage_and_commands(capsys):
    assert main([]) == 2
    out = capsys.readouterr().out
    assert out.startswith("usage: adaptix")
    for name in SUBCOMMANDS:
        assert name in out


@pytest.mark.parametrize("command", SUBCOMMANDS)
def test_every_subcommand_help(command, capsys):
    with pytest.raises(SystemExit) as exit_:
        main([command, "--help"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.startswith(f"usage: adaptix {command}")


@pytest.mark.parametrize("command", SUBCOMMANDS)
def test_every_subcommand_refuses_an_unknown_flag(command, capsys):
    with pytest.raises(SystemExit) as exit_:
        main([command, "--no-such-flag-anywhere"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    # one error line (a missing required option may be named before the unknown one)
    assert re.match(rf"adaptix( {command})?: error: ", err.splitlines()[-1])


def _checked_option(parser: argparse.ArgumentParser):
    """The first option of ``parser`` whose value argparse checks (a number or a choice), if any."""
    for action in parser._actions:
        if action.option_strings and action.nargs is None and (isinstance(action.type, Number) or action.choices):
            return action
    return None


@pytest.mark.parametrize("command", SUBCOMMANDS)
def test_every_subcommand_refuses_a_wrong_value(command, capsys):
    action = _checked_option(_subcommands()[command])
    if action is None:
        pytest.skip(f"adaptix {command} has no option whose value argparse checks")
    with pytest.raises(SystemExit) as exit_:
        main([command, action.option_strings[-1], "not-a-number"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert "not-a-number" in err  # the error names the value it refused
