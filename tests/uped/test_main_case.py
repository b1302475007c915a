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
    # On stage 7's model, the final one (docs/identify/README.md), seed 1 measured 0.4037 -> 0.3749 (-7%): it
    # stays on the plateau of P_td >= 3.5e5 Pa, flat in P_td, above the valley and the 105 deg/s grid minimum
    # 0.268 at (16 deg, 2.5e5 Pa) (docs/identify/scores/stage7-best); seed 2 reaches the valley (0.3953 ->
    # 0.2519), seed 3 half-way (0.3861 -> 0.3379). How often a run does is issue 17's held-out result
    # (docs/reproduction.md).
    assert summary["steady_state_mean_cost"] < 0.97 * summary["initial_cost"]
    assert abs(tail - summary["steady_state_mean_cost"]) < 1e-6  # blocks.csv and the summary agree
    final = summary["final_parameters"]
    # measured (13.64 deg, 4.84e5 Pa): inside the region, where Table 1's steps left it
    assert 10 < final["stride_angle"] < 17.5 and 2 < final["touchdown_pressure"] < 6
