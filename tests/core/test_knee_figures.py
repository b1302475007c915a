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
