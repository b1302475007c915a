"""`adaptix sweep`, `montecarlo`, `runs` as a user runs them, on the landscape plant."""

import csv
import json
import os
import signal
import sqlite3
import subprocess
import sys
import time

import pytest

from adaptix.cli import main


def test_sweep_quick_writes_grid_minima_and_heatmap(tmp_path, capsys):
    store, out = tmp_path / "s.db", tmp_path / "sweep"
    assert main(["sweep", "--plant", "landscape", "--quick", "--store", str(store), "--out", str(out),
                 "--executor", "serial", "-q"]) == 0
    text = capsys.readouterr().out
    assert "global" in text and f"results: {out}" in text
    rows = list(csv.DictReader(open(out / "grid.csv")))
    assert len(rows) == 7 * 5  # 2.5 deg x 2e5 Pa over the paper's region
    minima = json.loads((out / "minima.json").read_text())["minima"]
    assert minima[0] == {"cost": pytest.approx(0.2513 + 0.01 * 0.5 ** 2), "stride_angle": 15.0, "touchdown_pressure": 2.0}
    assert (out / "heatmap.png").stat().st_size > 10_000


def test_sweep_wrong_grid_is_refused(tmp_path, capsys):
    assert main(["sweep", "--plant", "landscape", "--grid", "stride=1:2", "--store", str(tmp_path / "s.db"),
                 "--out", str(tmp_path / "o"), "-q"]) == 2
    assert "NAME=LOWER:UPPER:STEP" in capsys.readouterr().err
    assert not (tmp_path / "o").exists() and not (tmp_path / "s.db").exists()


def test_montecarlo_and_runs_export(tmp_path, capsys):
    store, out = tmp_path / "s.db", tmp_path / "mc"
    assert main(["montecarlo", "--plant", "landscape", "--runs", "4", "--blocks", "60", "--optimum", "0.2513",
                 "--store", str(store), "--out", str(out), "--workers", "2", "-q"]) == 0
    stats = json.loads((out / "statistics.json").read_text())
    assert stats["runs"] == 4 and stats["windows"]["final"]["first_block"] == 41  # 60 blocks: the last third
    assert "excess_pct" in stats["windows"]["final"]
    assert len((out / "per_block.csv").read_text().splitlines()) == 61
    capsys.readouterr()
    assert main(["runs", "--store", str(store)]) == 0
    listing = capsys.readouterr().out
    assert "montecarlo" in listing and "complete" in listing
    export = tmp_path / "blocks.csv"
    assert main(["runs", "--store", str(store), "export", str(stats["experiment_id"]), "--what", "blocks",
                 "-o", str(export)]) == 0
    assert len(export.read_text().splitlines()) == 1 + 4 * 60


def test_montecarlo_bad_change_is_refused(tmp_path, capsys):
    assert main(["montecarlo", "--plant", "landscape", "--change", "301:hip=70", "--store", str(tmp_path / "s.db"),
                 "-q"]) == 2
    assert "BLOCK:(plant|gait).SETTING=VALUE" in capsys.readouterr().err


def _completed(store):
    try:
        with sqlite3.connect(store, timeout=5) as conn:
            return conn.execute("SELECT count(*) FROM work_units WHERE status = 'complete'").fetchone()[0]
    except sqlite3.OperationalError:
        return 0


def test_sweep_killed_with_sigkill_resumes_to_identical_numbers(tmp_path):
    args = ["sweep", "--plant", "landscape", "--noise", "--grid", "stride_angle=10:25:0.5",
            "--grid", "touchdown_pressure=2:10:0.5", "--duration", "2000", "--workers", "2", "-q"]
    store = tmp_path / "killed.db"
    cmd = [sys.executable, "-m", "adaptix", *args, "--store", str(store), "--out", str(tmp_path / "killed")]
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while _completed(store) < 40 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert proc.poll() is None, "the sweep finished before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done_before = _completed(store)
    assert 40 <= done_before < 31 * 17
    resumed = subprocess.run(cmd + ["--resume"], capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    with sqlite3.connect(store) as conn:
        attempts = dict(conn.execute("SELECT unit_key, attempts FROM work_units"))
        experiments = conn.execute("SELECT count(*) FROM experiments").fetchone()[0]
    assert experiments == 1 and len(attempts) == 31 * 17
    # units finished before the kill were not computed again; only those in flight at the kill ran twice
    assert sum(1 for a in attempts.values() if a > 1) <= 2
    fresh = subprocess.run([sys.executable, "-m", "adaptix", *args, "--store", str(tmp_path / "fresh.db"),
                            "--out", str(tmp_path / "fresh")], capture_output=True, text=True, timeout=300)
    assert fresh.returncode == 0, fresh.stderr
    assert (tmp_path / "killed" / "grid.csv").read_text() == (tmp_path / "fresh" / "grid.csv").read_text()
