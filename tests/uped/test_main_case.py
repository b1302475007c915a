"""Issue #3, "Done when": `adaptix run` with no arguments runs the paper's main case on UPed and ends
with a lower CoT than it started with (docs/uped.md, "What it reproduces, and what it misses")."""

import csv
import json

import numpy as np

from adaptix.cli import main


def test_the_default_run_leaves_the_plateau_for_the_valley(tmp_path):
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), "--quiet"]) == 0  # defaults: uped, trot, sgd-tanh, 300 blocks, seed 1
    summary = json.loads((out / "summary.json").read_text())
    config = summary["config"]
    assert (config["plant"], config["gait"], config["adapter"], config["blocks"]) == ("uped", "trot", "sgd-tanh", 300)
    with open(out / "blocks.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 300 and all(r["valid"] == "1" for r in rows)
    start = (float(rows[0]["stride_angle"]), float(rows[0]["touchdown_pressure"]))
    assert start == (12.0, 4.0)  # the paper's initial values (deg, 1e5 Pa)
    tail = float(np.mean([float(r["cost"]) for r in rows[-100:]]))
    assert summary["steady_state_mean_cost"] < 0.85 * summary["initial_cost"]  # measured 0.3540 -> 0.2397
    # within 5% of the 105 deg/s grid minimum, 0.2348 at (14 deg, 3e5 Pa) (the identify scale's 1 deg x 0.5e5 Pa,
    # 5 s a point; docs/identify/scores/stage5-best); measured 0.2397, 2.1% above it
    assert tail < 1.05 * 0.2348
    final = summary["final_parameters"]
    # in the valley, below the rigid-leg plateau that begins at ~4e5 Pa; measured (14.98 deg, 3.00e5 Pa)
    assert 12.5 < final["stride_angle"] < 17.5 and final["touchdown_pressure"] < 3.9
