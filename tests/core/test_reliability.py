"""What docs/reliability.md promises, against a real `adaptix run` subprocess where it matters:
every told block on disk at once (kill -9 at any moment), SIGTERM/SIGHUP like Ctrl-C, resume bit
for bit, a full disk, outputs refused before block 1, umask, and one-line errors for bad inputs."""

import csv
import errno
import json
import math
import os
import signal
import stat
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from adaptix.cli import main
from adaptix.landscape import LandscapePlant
from adaptix.runs.config import ConfigError, RunConfig
from adaptix.runs.resolve import resolve
from adaptix.runs.run import RunInterrupted, default_out_dir, run_to_dir

SLOW_PLUGIN = '''
"""A landscape that takes a while per block, so a test can signal a run mid-way."""
import time

from pydantic import Field

from adaptix.hooks import hookimpl
from adaptix.landscape import LandscapePlant, LandscapeSettings


class SlowSettings(LandscapeSettings):
    delay_s: float = Field(default=0.02, ge=0)


class SlowLandscape(LandscapePlant):
    Settings = SlowSettings

    def run_block(self, gait, values_si, n_strides=5):
        time.sleep(self.settings.delay_s)
        return super().run_block(gait, values_si, n_strides)


@hookimpl
def adaptix_plants():
    return {"slow-landscape": SlowLandscape}
'''


@pytest.fixture(scope="module")
def slow_env(tmp_path_factory):
    """Environment for subprocesses that see the `slow-landscape` plant, from a tiny installed distribution."""
    root = tmp_path_factory.mktemp("slowplugin")
    (root / "slowland.py").write_text(SLOW_PLUGIN)
    info = root / "slowland-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: slowland\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[adaptix]\nslowland = slowland\n")
    (info / "top_level.txt").write_text("slowland\n")
    (info / "RECORD").write_text("")
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(root), *filter(None, [env.get("PYTHONPATH")])])
    return env


def _as_in_a_terminal() -> None:
    # a command started from a terminal has Ctrl-C's default action; one the suite starts inherits the
    # suite's, and a suite run as a background job of a shell (``.ci/run &``) has SIGINT ignored
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def adaptix(*args, env, **kw):
    return subprocess.Popen([sys.executable, "-m", "adaptix", *map(str, args)], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_as_in_a_terminal, **kw)


def told_lines(out: Path) -> int:
    try:
        return max(0, (out / "blocks.csv").read_text().count("\n") - 1)
    except FileNotFoundError:
        return 0


def wait_for_rows(out: Path, n: int, proc, timeout_s: float = 60.0) -> None:
    deadline = time.monotonic() + timeout_s
    while told_lines(out) < n:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the run wrote no blocks"
        time.sleep(0.005)


def assert_whole_rows(out: Path) -> list[dict]:
    text = (out / "blocks.csv").read_text()
    assert text.endswith("\n")  # no half line
    rows = list(csv.DictReader(text.splitlines()))
    assert [int(r["block"]) for r in rows] == list(range(1, len(rows) + 1))
    for r in rows:
        assert math.isfinite(float(r["cost"])) and r["told_cost"] == r["cost"]
    return rows


def reference_blocks(tmp_path, blocks: int, seed: int) -> str:
    """blocks.csv of an uninterrupted in-process run of the (fast) landscape: the same numbers."""
    out = tmp_path / f"reference-{blocks}-{seed}"
    assert main(["run", "--plant", "landscape", "--blocks", str(blocks), "--seed", str(seed), "--out", str(out),
                 "-q", "--no-plots"]) == 0
    return (out / "blocks.csv").read_text()


def test_kill_9_at_any_moment_keeps_every_told_block_and_resume_continues_bit_for_bit(tmp_path, slow_env):
    out = tmp_path / "run"
    store = tmp_path / "store.db"
    # 200 blocks of 20 ms: the last kill leaves ~3 s of slack however loaded the machine
    args = ["run", "--plant", "slow-landscape", "--blocks", 200, "--seed", 3, "--store", store, "-q", "--no-plots"]
    proc = adaptix(*args, "--out", out, env=slow_env)
    for kill_at in (7, 31, 55):  # three kills, each followed by a resume
        wait_for_rows(out, kill_at, proc)
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        rows = assert_whole_rows(out)
        assert len(rows) >= kill_at
        assert json.loads((out / "summary.json").read_text())["status"] == "running"
        proc = adaptix(*args, "--resume", out, env=slow_env)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 0, stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "complete" and summary["blocks_completed"] == 200
    assert summary["versions"]["slowland"] == "0.1" and "adaptix" in summary["versions"]
    # the slow landscape walks the landscape's numbers: identical to one uninterrupted run, every digit
    assert (out / "blocks.csv").read_text() == reference_blocks(tmp_path, 200, 3)


@pytest.mark.parametrize("signum, code", [(signal.SIGTERM, 143), (signal.SIGHUP, 129), (signal.SIGINT, 130)])
def test_sigterm_and_sighup_end_a_run_like_ctrl_c(tmp_path, slow_env, signum, code):
    out = tmp_path / "run"
    proc = adaptix("run", "--plant", "slow-landscape", "--blocks", 300, "--out", out, "-q", "--no-plots",
                   env=slow_env)
    wait_for_rows(out, 5, proc)
    proc.send_signal(signum)
    _, stderr = proc.communicate(timeout=30)
    assert proc.returncode == code, stderr
    assert "Traceback" not in stderr and f"adaptix run --resume {out}" in stderr
    summary = json.loads((out / "summary.json").read_text())
    rows = assert_whole_rows(out)
    assert summary["status"] == "interrupted" and summary["reason"] == f"interrupted by {signal.Signals(signum).name}"
    assert summary["blocks_completed"] == len(rows) >= 5


def test_montecarlo_ends_on_sigterm_like_ctrl_c_and_resumes(tmp_path, slow_env):
    store = tmp_path / "store.db"
    args = ["montecarlo", "--plant", "slow-landscape", "--runs", 12, "--blocks", 30, "--executor", "serial",
            "--store", store, "-q"]
    proc = adaptix(*args, "--out", tmp_path / "mc", env=slow_env)
    time.sleep(0.5)
    deadline = time.monotonic() + 60
    import sqlite3

    def complete_units():
        try:
            with sqlite3.connect(store) as conn:
                return conn.execute("SELECT COUNT(*) FROM work_units WHERE status = 'complete'").fetchone()[0]
        except sqlite3.Error:
            return 0

    while complete_units() < 1:
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.02)
    proc.send_signal(signal.SIGTERM)
    _, stderr = proc.communicate(timeout=30)
    assert proc.returncode == 143, stderr
    with sqlite3.connect(store) as conn:
        assert conn.execute("SELECT status FROM experiments").fetchone()[0] == "interrupted"
    proc = adaptix(*args, "--out", tmp_path / "mc", "--resume", env=slow_env)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 0, stderr
    with sqlite3.connect(store) as conn:
        assert conn.execute("SELECT status FROM experiments").fetchone()[0] == "complete"
        assert conn.execute("SELECT COUNT(*) FROM work_units WHERE status = 'complete'").fetchone()[0] == 12


class Interrupting(LandscapePlant):
    """Ctrl-C arrives during block ``at``."""

    at = 17

    def run_block(self, gait, values_si, n_strides=5):
        if self._block == self.at:
            raise KeyboardInterrupt
        return super().run_block(gait, values_si, n_strides)


def interrupted_run(out: Path, blocks: int = 40, seed: int = 1, at: int = 17) -> None:
    cfg = RunConfig(plant="landscape", blocks=blocks, seed=seed)
    setup = resolve(cfg)
    setup.plant = Interrupting()
    setup.plant.at = at
    with pytest.raises(RunInterrupted):
        run_to_dir(cfg, out, setup=setup, plots=False)


def test_a_second_ctrl_c_while_the_first_is_being_written_loses_nothing(tmp_path, monkeypatch):
    import adaptix.runs.run as run_module

    real = run_module.write_json

    def second_ctrl_c(path, data):
        if data["status"] != "running":
            os.kill(os.getpid(), signal.SIGINT)  # arrives in the middle of writing what the first kept
            time.sleep(0.05)
        real(path, data)

    monkeypatch.setattr(run_module, "write_json", second_ctrl_c)
    out = tmp_path / "o"
    interrupted_run(out)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["blocks_completed"] == 17
    assert len(assert_whole_rows(out)) == 17


def test_resume_in_process_matches_an_uninterrupted_run_and_refuses_another_config(tmp_path, capsys):
    out = tmp_path / "o"
    interrupted_run(out, blocks=40, seed=5, at=13)
    assert main(["run", "--resume", str(out), "--plant", "landscape", "--blocks", "40", "--seed", "6", "-q"]) == 2
    message = capsys.readouterr().err
    assert "seed: stored 5, given 6" in message and "Traceback" not in message
    assert main(["run", "--resume", str(out), "-q"]) == 0  # no config given: the run's own
    assert (out / "blocks.csv").read_text() == reference_blocks(tmp_path, 40, 5)
    assert (out / "cost.png").stat().st_size > 0 and (out / "parameters.png").stat().st_size > 0
    capsys.readouterr()
    before = (out / "blocks.csv").read_bytes()
    assert main(["run", "--resume", str(out), "-q"]) == 0  # complete: nothing to do, and not an error
    assert "the run is complete; nothing to resume" in capsys.readouterr().err
    assert (out / "blocks.csv").read_bytes() == before
    assert main(["run", "--resume", str(out), "--plant", "landscape", "--blocks", "40", "--seed", "6", "-q"]) == 2
    assert "seed: stored 5, given 6" in capsys.readouterr().err


def test_a_run_interrupted_before_its_first_block_resumes(tmp_path):
    out = tmp_path / "o"
    interrupted_run(out, blocks=10, seed=2, at=0)
    assert (out / "blocks.csv").read_text().count("\n") == 1  # the header
    assert main(["run", "--resume", str(out), "-q", "--no-plots"]) == 0
    assert (out / "blocks.csv").read_text() == reference_blocks(tmp_path, 10, 2)


def test_resume_refuses_a_run_made_by_other_versions_unless_told(tmp_path, capsys):
    out = tmp_path / "o"
    interrupted_run(out, blocks=30, at=9)
    summary = json.loads((out / "summary.json").read_text())
    summary["versions"]["adaptix"] = "0.0.1"
    (out / "summary.json").write_text(json.dumps(summary))
    assert main(["run", "--resume", str(out), "-q"]) == 2
    assert "adaptix: stored 0.0.1, installed" in capsys.readouterr().err
    assert main(["run", "--resume", str(out), "-q", "--allow-version-change"]) == 0


def test_a_replay_that_does_not_reproduce_the_record_is_refused(tmp_path, capsys):
    out = tmp_path / "o"
    interrupted_run(out, blocks=30, at=9)
    text = (out / "blocks.csv").read_text().splitlines(keepends=True)
    cells = text[5].split(",")
    cells[4] = repr(float(cells[4]) + 1e-12)  # block 5's cost, tampered with
    text[5] = ",".join(cells)
    (out / "blocks.csv").write_text("".join(text))
    assert main(["run", "--resume", str(out), "-q"]) == 1
    err = capsys.readouterr().err
    assert "replaying block 5" in err and "does not reproduce the record" in err


@pytest.fixture
def small_disk(tmp_path):
    """A 48 KiB tmpfs: a real full disk (skipped where mounting is not allowed)."""
    mnt = tmp_path / "small"
    mnt.mkdir()
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=48k", "tmpfs", str(mnt)], capture_output=True)
    if mounted.returncode != 0:
        pytest.skip(f"cannot mount a small tmpfs here: {mounted.stderr.decode().strip()}")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", str(mnt)], check=True)


def test_full_disk_ends_the_run_with_one_message_and_keeps_what_was_written(tmp_path, small_disk, capsys):
    out = small_disk / "run"
    code = main(["run", "--plant", "landscape", "--blocks", "5000", "--out", str(out), "-q",
                 "--store", str(tmp_path / "store.db")])
    err = capsys.readouterr().err
    assert code == 74
    assert "disk is full" in err and "Traceback" not in err
    rows = assert_whole_rows(out)
    assert 50 < len(rows) < 5000
    assert json.loads((out / "summary.json").read_text())["status"] in ("running", "failed")


def test_a_full_disk_under_a_montecarlos_results_is_one_message(tmp_path, small_disk, capsys):
    (small_disk / "filler").write_bytes(b"x" * 40_000)
    code = main(["montecarlo", "--plant", "landscape", "--runs", "2", "--blocks", "300", "--executor", "serial",
                 "-q", "--out", str(small_disk / "mc"), "--store", str(tmp_path / "store.db")])
    err = capsys.readouterr().err
    assert code == 74 and "cannot write the results" in err and "--resume" in err


def test_a_simulated_enospc_cuts_back_to_the_last_whole_row(tmp_path, monkeypatch, capsys):
    import adaptix.runs.runio as runio

    real_write = os.write
    calls = {"n": 0}

    def write(fd, data):
        calls["n"] += 1
        if calls["n"] > 30:
            real_write(fd, bytes(data)[:7])  # half a row reaches the file, then the disk is full
            raise OSError(errno.ENOSPC, "No space left on device")
        return real_write(fd, data)

    monkeypatch.setattr(runio.os, "write", write)
    out = tmp_path / "o"
    assert main(["run", "--plant", "landscape", "--blocks", "100", "--out", str(out), "-q", "--no-plots"]) == 74
    assert "disk is full" in capsys.readouterr().err
    monkeypatch.undo()
    rows = assert_whole_rows(out)
    assert 10 < len(rows) < 100


def test_outputs_are_checked_before_block_1(tmp_path, capsys):
    a_file = tmp_path / "file"
    a_file.write_text("x")
    base = ["run", "--plant", "landscape", "--blocks", "5", "-q", "--no-plots"]
    assert main([*base, "--out", str(a_file)]) == 2
    assert "is a file" in capsys.readouterr().err
    assert main([*base, "--out", str(a_file / "sub")]) == 2
    out = tmp_path / "run"
    assert main([*base, "--out", str(out)]) == 0
    first = (out / "blocks.csv").read_text()
    assert main([*base, "--out", str(out), "--seed", "9"]) == 2
    assert "already holds a run" in capsys.readouterr().err
    assert (out / "blocks.csv").read_text() == first
    assert main([*base, "--out", str(out), "--seed", "9", "--overwrite"]) == 0
    assert (out / "blocks.csv").read_text() != first
    store_dir = tmp_path / "store-dir"
    store_dir.mkdir()
    assert main([*base, "--out", str(tmp_path / "r2"), "--store", str(store_dir)]) == 2
    assert "is a directory" in capsys.readouterr().err
    assert not (tmp_path / "r2").exists()  # refused before block 1: the folder it made is gone again
    assert main([*base, "--out", str(out), "--overwrite", "--store", str(store_dir)]) == 2
    assert (out / "blocks.csv").exists()  # a refused --overwrite deletes nothing
    # the experiment commands: an output folder that holds results, a store that is a directory
    (tmp_path / "mc").mkdir()
    (tmp_path / "mc" / "statistics.json").write_text("{}")
    assert main(["montecarlo", "--plant", "landscape", "--runs", "1", "--blocks", "5", "--out", str(tmp_path / "mc"),
                 "--executor", "serial", "-q"]) == 2
    assert "already holds a montecarlo result" in capsys.readouterr().err
    assert main(["sweep", "--plant", "landscape", "--quick", "--out", str(a_file), "--executor", "serial",
                 "-q"]) == 2
    assert main(["montecarlo", "--plant", "landscape", "--runs", "1", "--blocks", "5", "--executor", "serial",
                 "--out", str(tmp_path / "mc2"), "--store", str(store_dir), "-q"]) == 2
    assert "is a directory" in capsys.readouterr().err


def test_two_runs_in_the_same_second_get_two_folders(tmp_path):
    cfg = RunConfig(plant="landscape")
    first, second = default_out_dir(cfg, tmp_path), default_out_dir(cfg, tmp_path)
    assert first != second and first.is_dir() and second.is_dir()


def test_two_commands_in_the_same_second_get_two_folders(tmp_path, monkeypatch):
    import argparse
    import datetime
    import types

    from adaptix.cli.common import out_dir

    one_second = types.SimpleNamespace(now=lambda: datetime.datetime(2026, 12, 21, 8, 0, 0))
    monkeypatch.setattr("adaptix.runs.run._dt", types.SimpleNamespace(datetime=one_second))
    monkeypatch.chdir(tmp_path)
    args = argparse.Namespace(out=None)
    first, second = out_dir(args, "sweep"), out_dir(args, "sweep")
    assert (first.as_posix(), second.as_posix()) == ("adaptix-runs/sweep-20261221-080000",
                                                     "adaptix-runs/sweep-20261221-080000-2")
    assert first.is_dir() and second.is_dir()
    run = default_out_dir(RunConfig(plant="landscape"), tmp_path)
    assert run.name == "20261221-080000-landscape-sgd-tanh-seed1"


@pytest.mark.parametrize("umask, mode", [(0o022, 0o644), (0o002, 0o664), (0o077, 0o600)])
def test_files_honour_the_umask(tmp_path, umask, mode):
    old = os.umask(umask)
    try:
        out = tmp_path / "o"
        assert main(["run", "--plant", "landscape", "--blocks", "5", "--out", str(out), "-q"]) == 0
    finally:
        os.umask(old)
    for name in ("blocks.csv", "summary.json", "cost.png"):
        assert stat.S_IMODE((out / name).stat().st_mode) == mode, name


def test_adaptix_run_is_in_the_store_with_its_noiseless_costs(tmp_path, capsys):
    store = tmp_path / "s.db"
    out = tmp_path / "o"
    assert main(["run", "--plant", "landscape", "--blocks", "12", "--out", str(out), "--store", str(store), "-q"]) == 0
    capsys.readouterr()
    assert main(["runs", "--store", str(store)]) == 0
    listing = capsys.readouterr().out
    assert " run " in listing and "complete" in listing and str(out) in listing
    from adaptix.runs.store import RunStore

    with RunStore(store) as s:
        [exp] = s.list_experiments()
        blocks = s.blocks(exp["id"])
        assert exp["versions"]["adaptix"]
    rows = list(csv.DictReader((out / "blocks.csv").open()))
    assert [b["cost"] for b in blocks] == [float(r["cost"]) for r in rows]
    plant = LandscapePlant()
    for b in blocks:  # the landscape's noiseless cost is its surface: the metric's compute() without noise
        # (the plant sees SI values, so deg -> rad -> deg may move the last bit)
        assert b["noiseless_cost"] == pytest.approx(
            plant.cost(b["values"]["stride_angle"], b["values"]["touchdown_pressure"], b["block"] - 1), rel=1e-12)
        assert abs(b["cost"] - b["noiseless_cost"]) < 0.03
    summary = json.loads((out / "summary.json").read_text())
    assert summary["store"]["experiment_id"] == exp["id"]


def test_runs_export_of_a_missing_run_is_an_error(tmp_path, capsys):
    store = tmp_path / "s.db"
    assert main(["run", "--plant", "landscape", "--blocks", "3", "--out", str(tmp_path / "o"), "--store", str(store),
                 "-q"]) == 0
    capsys.readouterr()
    assert main(["runs", "--store", str(store), "export", "99"]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and "no experiment 99" in captured.err


@pytest.mark.parametrize("damage", ["garbage", "truncated", "directory"])
def test_a_damaged_store_is_a_one_line_error(tmp_path, capsys, damage):
    store = tmp_path / "s.db"
    if damage == "directory":
        store.mkdir()
    else:
        assert main(["run", "--plant", "landscape", "--blocks", "300", "--out", str(tmp_path / "o"), "--store",
                     str(store), "-q", "--no-plots"]) == 0
        data = store.read_bytes()
        store.write_bytes(os.urandom(4096) if damage == "garbage" else data[: len(data) // 3])
    capsys.readouterr()
    for args in (["runs", "--store", str(store)],
                 ["montecarlo", "--plant", "landscape", "--runs", "1", "--blocks", "5", "--executor", "serial",
                  "--store", str(store), "--out", str(tmp_path / "mc"), "-q"],
                 ["run", "--plant", "landscape", "--blocks", "5", "--store", str(store), "--out",
                  str(tmp_path / "r"), "-q"]):
        assert main(args) == 2, args  # an exception (a traceback) would fail here
        err = capsys.readouterr().err
        assert str(store) in err
        lines = [ln for ln in err.splitlines() if not ln.startswith("montecarlo: ")]  # its header line
        assert len(lines) == 1, err


def write_config(tmp_path, text: str) -> Path:
    path = tmp_path / "run.toml"
    path.write_text(textwrap.dedent(text))
    return path


@pytest.mark.parametrize("toml, needle", [
    ('plant = "landscape"\nblocks = 20\n[[schedule]]\nblock = 50\nplant_settings = {cost_noise_std = 0.0}\n',
     "schedule[0].block: block 50 is past the run's last block (20)"),
    ('plant = "landscape"\nblocks = 20\n[[schedule]]\nblock = 5\nplant_settings = {no_such_setting = 1}\n',
     "schedule[0].plant_settings.no_such_setting"),
    ('plant = "landscape"\nblocks = 20\n[[schedule]]\nblock = 5\nplant_settings = {cost_noise_std = -1}\n',
     "schedule[0].plant_settings.cost_noise_std"),
    ('plant = "landscape"\nblocks = 20\n[[schedule]]\nblock = 5\ngait_settings = {hip_angular_velocity_deg_s = 70}\n',
     "schedule[0].gait_settings: plant 'landscape' walks without a gait"),
    ('plant = "landscape"\nmetric = "electrical-cot"\nmetric_options = {gravity_m_s2 = "strong"}\n',
     "metric_options.gravity_m_s2"),
    ('plant = "landscape"\nmetric_options = {scale = 2}\n', "metric_options.scale"),
    ('plant = "landscape"\nblocks = 1000000000\n', "blocks: Input should be less than or equal to 100000"),
    ('plant = "landscape"\nstrides_per_block = 1000000000\n', "strides_per_block"),
])
def test_the_whole_config_is_validated_before_block_1(tmp_path, capsys, toml, needle):
    path = write_config(tmp_path, toml)
    assert main(["run", str(path), "--out", str(tmp_path / "o"), "-q"]) == 2
    err = capsys.readouterr().err
    assert needle in " ".join(err.split()) and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_montecarlo_change_and_sizes_are_validated_at_once(tmp_path, capsys):
    base = ["montecarlo", "--plant", "landscape", "--blocks", "20", "--executor", "serial", "-q",
            "--out", str(tmp_path / "mc")]
    for extra, needle in ((["--change", "50:plant.cost_noise_std=0"], "schedule[0].block"),
                          (["--change", "5:plant.nope=1"], "schedule[0].plant_settings.nope"),
                          (["--change", "5:gait.hip_angular_velocity_deg_s=70"], "walks without a gait")):
        assert main([*base, *extra]) == 2
        assert needle in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_:  # sizes: the parser's (tests/core/test_cli_numbers.py)
        main([*base, "--runs", "100000000"])
    assert exit_.value.code == 2
    assert "--runs: '100000000' is not an integer at least 1 and at most 10000" in capsys.readouterr().err


def test_sweep_nonsense_is_refused(tmp_path, capsys):
    assert main(["sweep", "--plant", "landscape", "--executor", "serial", "-q", "--out", str(tmp_path / "s"),
                 "--grid", "stride_angle=10:25:1e-9", "--grid", "touchdown_pressure=2:10:1"]) == 2
    assert "at most 100000" in capsys.readouterr().err
    for flag, value in (("--duration", "nan"), ("--duration", "-5"), ("--repeats", "0")):  # the parser's
        with pytest.raises(SystemExit) as exit_:
            main(["sweep", "--plant", "landscape", "-q", "--out", str(tmp_path / "s"), flag, value])
        assert exit_.value.code == 2 and f"argument {flag}: '{value}' is not" in capsys.readouterr().err
    assert not (tmp_path / "s").exists()


def test_the_experiment_api_refuses_sizes_the_parser_never_lets_through():
    from adaptix.experiments.runner import check_sweep

    with pytest.raises(ConfigError, match="--duration must be"):
        check_sweep([], float("nan"), 1)
    with pytest.raises(ConfigError, match="--repeats must be"):
        check_sweep([], 1.0, 0)


def test_config_path_that_is_a_directory_or_not_utf8(tmp_path, capsys):
    assert main(["run", str(tmp_path), "-q"]) == 2
    assert "is a directory" in capsys.readouterr().err
    binary = tmp_path / "run.toml"
    binary.write_bytes(b"plant = \"\xff\xfe\"\n")
    assert main(["run", str(binary), "-q"]) == 2
    assert "is not UTF-8" in capsys.readouterr().err


def test_a_plants_safe_set_cannot_be_widened(tmp_path):
    from adaptix.registry import Entry, Registry, default_registry

    class Guarded(LandscapePlant):
        def safe_bounds(self):
            return {"stride_angle": (10.0, 25.0)}

    registry = Registry()
    for entry in default_registry().all():
        registry.add(entry)
    registry.add(Entry("plants", "guarded", Guarded, "test", "test"))
    resolve(RunConfig(plant="guarded"), registry).close()
    narrowed = RunConfig(plant="guarded", parameters={"stride_angle": {"lower": 12.0, "upper": 20.0}})
    resolve(narrowed, registry).close()
    widened = RunConfig(plant="guarded", parameters={"stride_angle": {"upper": 30.0}})
    with pytest.raises(ConfigError, match=r"parameters\.stride_angle\.upper: 30 deg widens the safe set"):
        resolve(widened, registry)


class Falling(LandscapePlant):
    """Falls in about a fifth of its blocks, drawn from its seeded generator (so a replay falls alike);
    ``interrupt_at``: Ctrl-C at that walk of a block (counting every attempt)."""

    interrupt_at = None
    walks = 0

    def run_block(self, gait, values_si, n_strides=5):
        self.walks += 1
        if self.walks == self.interrupt_at:
            raise KeyboardInterrupt
        if self._rng.random() < 0.2:
            self._block += 1
            from adaptix.records import BlockRecord

            return BlockRecord(valid=False, invalid_reason="fell over", extras={"pitch_deg": 40.0})
        return super().run_block(gait, values_si, n_strides)


def falling_setup(cfg, interrupt_at=None):
    setup = resolve(cfg)
    setup.plant = Falling()
    setup.plant.interrupt_at = interrupt_at
    return setup


@pytest.mark.parametrize("policy", ["retry", "penalty"])
def test_resume_replays_falls_and_restarts_exactly(tmp_path, policy):
    cfg = RunConfig(plant="landscape", blocks=40, seed=4, invalid_blocks={"policy": policy, "max_retries": 6})
    whole = tmp_path / "whole"
    run_to_dir(cfg, whole, setup=falling_setup(cfg), store_path=None, plots=False)
    rows = list(csv.DictReader((whole / "blocks.csv").open()))
    assert sum(r["valid"] == "0" for r in rows) >= 4
    assert any(r["invalid_reason"] == "fell over" and r["pitch_deg"] == "40.0" for r in rows)
    out = tmp_path / "cut"
    with pytest.raises(RunInterrupted):
        run_to_dir(cfg, out, setup=falling_setup(cfg, interrupt_at=23), store_path=None, plots=False)
    run_to_dir(cfg, out, setup=falling_setup(cfg), resume=True, store_path=None, plots=False)
    assert (out / "blocks.csv").read_text() == (whole / "blocks.csv").read_text()


def test_an_invalid_block_is_recorded_before_the_restart_that_fails(tmp_path):
    class Latching(Falling):
        def reset(self, seed):
            if getattr(self, "fell", False):
                raise RuntimeError("a link fault is latched; the robot was commanded to its safe state")
            super().reset(seed)

        def run_block(self, gait, values_si, n_strides=5):
            record = super().run_block(gait, values_si, n_strides)
            self.fell = not record.valid
            return record

    cfg = RunConfig(plant="landscape", blocks=40, seed=4)
    setup = resolve(cfg)
    setup.plant = Latching()
    with pytest.raises(RuntimeError, match="latched"):
        run_to_dir(cfg, tmp_path / "o", setup=setup, store_path=None, plots=False)
    rows = list(csv.DictReader((tmp_path / "o" / "blocks.csv").open()))
    assert rows[-1]["valid"] == "0" and rows[-1]["invalid_reason"] == "fell over"
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["status"] == "failed" and "latched" in summary["reason"]


@pytest.mark.parametrize("plant", ["uped", "solo12"])
def test_a_vanishing_ground_cell_is_refused_before_block_1(tmp_path, capsys, plant):
    # the ground is generated cell by cell as the robot walks: a 1 nm cell would eat memory
    assert main(["run", "--plant", plant, "--set", "plant_settings.ground_cell_length_m=1e-9",
                 "--out", str(tmp_path / "o"), "-q"]) == 2
    err = capsys.readouterr().err
    assert "plant_settings.ground_cell_length_m" in " ".join(err.split()) and "Traceback" not in err
    assert not (tmp_path / "o").exists()
