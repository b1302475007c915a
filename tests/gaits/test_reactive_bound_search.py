"""examples/reactive_bound_search.py: its loss, an evaluation as the reactive bound's test walks it, and
``--resume`` replaying a search from the run store."""

import csv
import importlib.util
from pathlib import Path

import pytest

_SPEC = importlib.util.spec_from_file_location(
    "reactive_bound_search", Path(__file__).resolve().parents[2] / "examples" / "reactive_bound_search.py")
search = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(search)


def test_the_loss_is_the_cot_penalised_for_an_invalid_block_or_a_walk_below_the_speed_target():
    walking = {"mean_cost": 0.4, "mean_velocity_m_s": 0.5, "invalid_blocks": 0}
    assert search.loss(walking) == 0.4
    assert search.loss({**walking, "mean_velocity_m_s": 0.29}) == pytest.approx(0.4 + search.FALL_LOSS)
    assert search.loss({**walking, "invalid_blocks": 1}) == pytest.approx(0.4 + search.FALL_LOSS)
    assert search.loss({"mean_cost": None, "mean_velocity_m_s": None, "invalid_blocks": 1}) == 2 * search.FALL_LOSS


def test_a_search_writes_its_evaluations_and_resume_replays_them_from_the_store(tmp_path):
    store, first, again = tmp_path / "s.db", tmp_path / "a.csv", tmp_path / "b.csv"
    # a small step around the gains tuned on stage 5's model (the defaults until stage 6's), which walk stage 6's
    # at ~0.5 m/s
    start = {"front_touchdown_angle": 14.8, "hind_touchdown_angle": 13.0, "stance_sweep_rate": 205.0,
             "sweep_limit_angle": 24.6, "swing_rate": 57.0}
    args = ["--store", str(store), "--budget", "2", "--popsize", "2", "--sigma", "0.01", "--seeds", "0",
            "--blocks", "1", "--start", ",".join(f"{k}={v}" for k, v in start.items())]
    assert search.main([*args, "--csv", str(first)]) == 0
    rows = list(csv.DictReader(first.open()))
    assert len(rows) == 2 and {r["generation"] for r in rows} == {"0"}
    for row in rows:  # each point near the start, walking, its loss the CoT of its one counted block
        for name, value in start.items():
            _, lower, upper, *_ = search.REACTIVE_GAINS[name]
            assert abs(float(row[name]) - value) <= 0.05 * (upper - lower)
        assert row["invalid_blocks"] == "0" and float(row["mean_velocity_m_s"]) >= search.MIN_VELOCITY_M_S
        assert float(row["loss"]) == float(row["mean_cost"]) and 0.6 < float(row["mean_cost"]) < 1.3
    assert search.main([*args, "--resume", "--csv", str(again)]) == 0
    assert again.read_text() == first.read_text()
