"""Every command of README.md's command list runs as written.

The commands are read from the README's "Using it" block, so a new line there is covered
without a new test. Each is run exactly as written in one fresh folder, in the README's
order (a later line may use what an earlier one wrote: ``--resume runs/seed3``), shrunk
only by appending size flags. A command of a kind the table below does not know fails the
test: whoever adds a command to the README says here how to shrink it.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from adaptix.cli import main

ROOT = Path(__file__).resolve().parents[2]

#: Size flags appended to each kind of command (argparse keeps the last value of a repeated flag).
SHRINK = {
    "adaptix run --help": [],
    "adaptix run": ["--blocks", "4"],
    "adaptix run --resume": [],  # the run it resumes was shrunk already; with no flags it is that run's own config
    "adaptix sweep": ["--duration", "0.3"],
    "adaptix montecarlo": ["--runs", "2", "--blocks", "4"],
    "adaptix compare": ["--runs", "2", "--blocks", "12"],
    # one condition of Table 2, no Table 3: the sweeps and online runs of every condition are the same code
    "adaptix reproduce": ["--quick", "--conditions", "4", "--no-speed-changes", "--runs", "1", "--blocks", "4",
                          "--duration", "0.3"],
    "adaptix runs": [],
    "adaptix plugins": [],
    "adaptix bench": ["--quick"],
    "adaptix animate": [],
}


def readme_commands() -> list[str]:
    """The shell lines of the README's "Using it" block, comments dropped, ``&&`` split."""
    text = (ROOT / "README.md").read_text()
    block = re.search(r"## Using it\s+```bash\n(.*?)```", text, re.S).group(1)
    lines = [line.split("  #")[0].strip() for line in block.splitlines()]
    return [part.strip() for line in lines if line for part in line.split("&&")]


def _shrink(command: str) -> list[str]:
    kind = max((k for k in SHRINK if command == k or command.startswith(k + " ")), key=len, default=None)
    if kind is None:
        raise AssertionError(f"README command {command!r}: add how to shrink it to SHRINK in {__file__}")
    return shlex.split(command) + SHRINK[kind]


def _run(argv: list[str]) -> int:
    assert argv[0] == "adaptix", f"{shlex.join(argv)}: only adaptix commands belong in the README's list"
    try:
        return main(argv[1:])
    except SystemExit as exc:  # --help
        return int(exc.code or 0)


def test_the_readme_lists_commands():
    assert len(readme_commands()) >= 10


def test_every_readme_command_runs_as_written(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("ADAPTIX_STORE", raising=False)  # the default store, as a user has it
    readme = (ROOT / "README.md").read_text()
    config = re.search(r"A run config is TOML.*?```toml\n(.*?)```", readme, re.S).group(1)
    (tmp_path / "my-run.toml").write_text(config)  # the README's own example config
    failures = []
    for command in readme_commands():
        argv = _shrink(command)
        code = _run(argv)
        captured = capsys.readouterr()
        if code != 0 or "Traceback" in captured.err:
            failures.append(f"{shlex.join(argv)} -> exit {code}\n{captured.err[-2000:]}")
    assert not failures, "\n\n".join(failures)


@pytest.mark.parametrize("command", readme_commands())
def test_every_readme_command_has_a_shrink_rule(command):
    _shrink(command)
