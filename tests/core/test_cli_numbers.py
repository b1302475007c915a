"""Every numeric flag of every command refuses 0, -1, nan, inf and an absurdly large value
where its domain does not hold them: a one-line error, exit 2, nothing written.

Generated from the parsers: a new numeric flag is covered without a new test, and a flag
typed as a bare ``int`` or ``float`` (which takes -1 and nan) fails the census below.
"""

from __future__ import annotations

import argparse
import math
import os
import re

import pytest

from adaptix.cli import build_parser, main
from adaptix.cli.numbers import Number

PROBES = ("0", "-1", "nan", "inf", "1e300", "100000000000000000000000000000")


def _parsers(parser: argparse.ArgumentParser, path: tuple[str, ...] = ()):
    """(command path, parser) for the root and every nested subcommand."""
    yield path, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _parsers(sub, (*path, name))


def _numeric_actions():
    for path, parser in _parsers(build_parser()):
        for action in parser._actions:
            if isinstance(action.type, Number) or action.type in (int, float):
                yield path, action


NUMERIC = list(_numeric_actions())


def _id(case) -> str:
    path, action = case
    return " ".join(path) + " " + (action.option_strings[-1] if action.option_strings else action.dest)


def test_the_census_finds_the_numeric_flags():
    flags = {_id(c) for c in NUMERIC}
    assert {"run --blocks", "montecarlo --workers", "sweep --duration", "runs show id"} <= flags


@pytest.mark.parametrize("case", NUMERIC, ids=_id)
def test_every_numeric_flag_has_a_checked_type(case):
    path, action = case
    assert isinstance(action.type, Number), f"adaptix {_id(case)} takes a bare {action.type.__name__}"


def _argv(path: tuple[str, ...], action: argparse.Action, value: str) -> list[str]:
    # the value right after the command, so that argparse meets it before any missing argument
    if action.option_strings:
        return [*path, f"{action.option_strings[-1]}={value}"]
    return [*path, value]


@pytest.mark.parametrize("case", NUMERIC, ids=_id)
def test_every_numeric_flag_refuses_what_its_domain_does_not_hold(case, tmp_path, monkeypatch, capsys):
    path, action = case
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("ADAPTIX_STORE", str(tmp_path / "store.db"))
    refused = [v for v in PROBES if not action.type.accepts(float(v))]
    assert {"nan", "inf", "1e300"} <= set(refused)  # no domain holds these
    for value in refused:
        with pytest.raises(SystemExit) as exit_:
            main(_argv(path, action, value))
        assert exit_.value.code == 2, value
        err = capsys.readouterr().err
        last = err.strip().splitlines()[-1]
        assert re.match(rf"adaptix {' '.join(path)}: error: argument ", last), err
        assert "Traceback" not in err
        assert os.listdir(tmp_path) == [], f"{value}: something was written"


def test_a_negative_worker_count_is_refused_before_a_store_exists(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exit_:
        main(["montecarlo", "--plant", "landscape", "--runs", "2", "--workers", "-3", "--store", "store.db"])
    assert exit_.value.code == 2
    assert capsys.readouterr().err.strip().splitlines()[-1] == (
        "adaptix montecarlo: error: argument --workers: '-3' is not an integer at least 1 and at most 1024")
    assert not (tmp_path / "store.db").exists()


def test_numbers_inside_the_domain_pass_through():
    from adaptix.cli.numbers import BLOCKS, DURATION_S, RUNS, SEED
    from adaptix.runs.config import MAX_RUNS

    assert BLOCKS("300") == 300 and SEED("0") == 0 and DURATION_S("0.5") == 0.5
    assert not BLOCKS.accepts(math.nan)
    assert RUNS.accepts(MAX_RUNS) and not RUNS.accepts(MAX_RUNS + 1)  # the limits are the config's, stated once
    with pytest.raises(argparse.ArgumentTypeError, match="'2.5' is not an integer"):
        BLOCKS("2.5")
