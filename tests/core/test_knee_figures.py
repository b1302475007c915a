"""examples/knee_figures.py, the tables of docs/knee.md: when a run counts as settled."""

import importlib.util
from pathlib import Path

import numpy as np

_SPEC = importlib.util.spec_from_file_location(
    "knee_figures", Path(__file__).resolve().parents[2] / "examples" / "knee_figures.py")
knee_figures = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(knee_figures)


def test_a_run_settles_when_its_running_mean_stays_within_5_percent_of_its_final_level():
    costs = np.concatenate((np.linspace(6.0, 3.0, 200), np.full(400, 3.0)))
    block = knee_figures.settle_block(costs)
    # the 50-block mean of blocks b-49..b is within 5% of 3.0 from the first b whose window mean <= 3.15
    means = np.convolve(costs, np.ones(50) / 50, mode="valid")
    assert block == int(np.flatnonzero(means <= 3.15)[0]) + 50
    assert 180 < block < 220
    wandering = costs.copy()
    wandering[450:470] = 4.0  # leaves the band again later: settled only after that
    assert knee_figures.settle_block(wandering) > 470
    ramp = np.linspace(6.0, 3.0, 600)  # still falling at the end: its window never stays
    assert knee_figures.settle_block(ramp) > 500


def test_reach_block_is_the_first_window_at_or_below_the_level():
    costs = np.concatenate((np.full(100, 2.0), np.full(100, 1.0)))
    assert knee_figures.reach_block(costs, 1.55, window=10) == 105  # window 96..105 holds 5 of the 1.0s


def test_sweep_table_pivots_a_knee_sweep_with_its_minimum_bold_and_the_default_italic(tmp_path):
    axes = {"knee_rest_angle": [-2.5, 0.0, 2.5], "knee_stiffness": [10.0, 20.0]}
    costs = {(10.0, -2.5): 0.30, (10.0, 0.0): 0.25, (10.0, 2.5): 0.40, (20.0, -2.5): 0.21, (20.0, 0.0): 0.27}
    with knee_figures.RunStore(tmp_path / "sweep.db") as store:
        exp_id = store.create_experiment("sweep", "uped-knee-sweep", {"axes": axes, "run": {}}, seed=1)
        for (k, rest), cost in costs.items():  # (20, 2.5) not run: shown as "-"
            store.save_result(exp_id, f"knee_stiffness={k},knee_rest_angle={rest}",
                              {"point": {"knee_stiffness": k, "knee_rest_angle": rest}, "mean_cost": cost,
                               "invalid_blocks": int(k == 10.0 and rest == 2.5), "mean_velocity_m_s": 0.3 + cost,
                               "blocks": 20, "cost_std": 0.01})
        text = knee_figures.sweep_table(store, exp_id, marked={"knee_stiffness": 11.1, "knee_rest_angle": 0.3})
    lines = text.splitlines()
    assert lines[0] == "| knee_stiffness \\ knee_rest_angle | -2.5 | 0 | 2.5 |"
    assert lines[2] == "| 10 | 0.300 | _0.250_ | 0.400 fell |"  # (10, 0) is the grid point nearest the default
    assert lines[3] == "| 20 | **0.210** | 0.270 | - |"
    assert lines[-1] == ("5 of 6 points, 1 with an invalid block; minimum 0.2100 at knee_stiffness 20, "
                         "knee_rest_angle -2.5; velocity 0.51-0.70 m/s")
