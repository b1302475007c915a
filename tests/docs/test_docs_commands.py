"""Every ``adaptix`` command of a shell block in docs/ is one the command line accepts as written.

Running them all would be hours (they are the full-scale experiments the docs report), so
this test parses each with the real parser: a renamed flag, a removed choice or a value out of
its domain fails here. The README's own command list is run as well as parsed
(tests/docs/test_readme_commands.py). A block that is a synopsis with placeholders says so in
its fence (```` ```text ````) and is not read.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from adaptix.cli import build_parser

ROOT = Path(__file__).resolve().parents[2]
FENCE = re.compile(r"^```(?P<lang>bash|sh|shell|console)\n(?P<code>.*?)^```", re.S | re.M)


def shell_commands() -> list[tuple[str, str]]:
    """(where, command) of every adaptix command in a shell block of docs/, with the block's
    ``NAME=value`` assignments substituted and backslash continuations joined."""
    found = []
    for path in sorted((ROOT / "docs").rglob("*.md")):
        text = path.read_text()
        for m in FENCE.finditer(text):
            line_no = text.count("\n", 0, m.start()) + 2
            variables: dict[str, str] = {}
            for line in m["code"].replace("\\\n", " ").splitlines():
                if m["lang"] == "console":  # a session: the commands are the "$ " lines, the rest is output
                    if not line.startswith("$ "):
                        continue
                    line = line[2:]
                line = re.sub(r"(^|\s)#.*$", "", line).strip()
                assignment = re.fullmatch(r"([A-Z_]+)=(\S+)", line)
                if assignment:
                    variables[assignment[1]] = assignment[2]
                    continue
                for part in line.split("&&"):
                    part = re.sub(r"\$(\w+)", lambda v: variables.get(v[1], v[0]), part.strip())
                    if part.startswith("adaptix "):
                        found.append((f"{path.relative_to(ROOT)}:{line_no}", part))
    return found


COMMANDS = shell_commands()


def test_the_docs_hold_adaptix_commands():
    assert len(COMMANDS) >= 15


@pytest.mark.parametrize("where,command", COMMANDS, ids=[w for w, _ in COMMANDS])
def test_every_docs_command_parses(where, command, capsys):
    try:
        build_parser().parse_args(shlex.split(command)[1:])
    except SystemExit:
        pytest.fail(f"{where}: {command}\n{capsys.readouterr().err}")
