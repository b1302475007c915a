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


def _montecarlo(store, name, finals, adapt=("stride_angle", "touchdown_pressure")):
    """A fake 2-run Monte Carlo of 150 blocks: run i walks at CoT finals[i][0], its P_td going from 4 to finals[i][1]."""
    exp_id = store.create_experiment("montecarlo", name, {"run": {"adapt": list(adapt)}, "runs": len(finals)}, seed=1)
    for run, (cost, pressure) in enumerate(finals):
        path = np.concatenate((np.linspace(4.0, pressure, 60), np.full(90, pressure)))
        store.save_result(exp_id, f"run={run:04d}", {"aborted": None, "costs": [cost] * 150,
                          "values": {name: list(path) for name in adapt}})
    return exp_id


def test_basin_table_splits_the_runs_by_their_final_touchdown_pressure_and_pairs_the_valley_seeds(tmp_path):
    with knee_figures.RunStore(tmp_path / "mc.db") as store:
        ids = [_montecarlo(store, "mc2", [(0.25, 2.6), (0.26, 2.7), (0.38, 5.0)]),
               _montecarlo(store, "mc4", [(0.23, 2.6), (0.24, 2.7), (0.36, 2.8)])]
        lines = knee_figures.basin_table(store, ids).splitlines()
    # the first 50-block window of P_td at or below 3e5 Pa ends at block 69 (final 2.6), 73 (2.7), 79 (2.8)
    assert lines[2] == "| mc2 | 2/3 | 0.255; 0.250-0.260 | - | 1/3 | 0.380; 0.380-0.380 | 69, 73 |"
    # seed 2 is in the valley only in mc4: the pairing takes seeds 0 and 1, each 0.02 lower
    assert lines[3] == ("| mc4 | 3/3 | 0.277; 0.230-0.360 | -0.0200 +- 0.0000; 0, 1 | 0/3 | - "
                        "| 69, 73, 79 |")
