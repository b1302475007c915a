"""Issue #3, "Done when": `adaptix run` with no arguments runs the paper's main case on UPed and ends
with a lower CoT than it started with (docs/uped.md, "What it reproduces, and what it misses")."""

import csv
import json

import numpy as np

from adaptix.cli import main


def test_the_default_run_lowers_the_cost_from_the_papers_start(tmp_path):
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
    # On stage 6's model (docs/identify/README.md) seed 1 measured 0.3790 -> 0.3527 (-7%): it stays on the
    # plateau of P_td >= 3.5e5 Pa (0.35-0.37 on the identify grid, flat in P_td), above the valley at 3e5 Pa and
    # the 105 deg/s grid minimum 0.244 at (16 deg, 2.5e5 Pa) (docs/identify/scores/stage6-final); seed 2 reaches
    # the valley (0.3612 -> 0.2343). How often a run does is issue 17's held-out result (docs/reproduction.md).
    assert summary["steady_state_mean_cost"] < 0.97 * summary["initial_cost"]
    assert abs(tail - summary["steady_state_mean_cost"]) < 1e-6  # blocks.csv and the summary agree
    final = summary["final_parameters"]
    # measured (13.10 deg, 4.11e5 Pa): inside the region, where Table 1's steps left it
    assert 10 < final["stride_angle"] < 17.5 and 2 < final["touchdown_pressure"] < 6
