"""Sweep and Monte-Carlo building blocks on the landscape plant."""

import math

import numpy as np
import pytest

from adaptix.experiments.montecarlo import MonteCarloResult, montecarlo_units
from adaptix.experiments.sweep import GridAxis, SweepResult, default_axes, nice_step, resolve_axes, sweep_units
from adaptix.experiments.units import online_run_unit, sweep_point_unit
from adaptix.runs.config import RunConfig
from adaptix.runs.resolve import resolve

CLEAN = RunConfig(plant="landscape", plant_settings={"cost_noise_std": 0.0})


def test_grid_axis_parsing_and_defaults():
    axis = GridAxis.parse("stride_angle=10:25:0.25")
    assert len(axis.values) == 61 and axis.values[0] == 10.0 and axis.values[-1] == 25.0 and axis.values[20] == 15.0
    with pytest.raises(ValueError, match="NAME=LOWER:UPPER:STEP"):
        GridAxis.parse("stride_angle=10-25")
    axes = resolve_axes(CLEAN, None, quick=True)
    assert [a.name for a in axes] == ["stride_angle", "touchdown_pressure"]
    assert axes[0].values == (10.0, 12.5, 15.0, 17.5, 20.0, 22.5, 25.0)
    assert axes[1].values == (2.0, 4.0, 6.0, 8.0, 10.0)
    with pytest.raises(ValueError, match="unknown parameter"):
        resolve_axes(CLEAN, ["knee=1:2:0.5"], quick=False)


def test_nice_steps_round_up_to_1_2_2p5_5():
    assert nice_step(15.0, 30) == 0.5
    assert nice_step(8.0, 30) == 0.5  # 0.267 -> 0.5
    assert nice_step(15.0, 6) == 2.5
    assert nice_step(8.0, 6) == 2.0  # 1.33 -> 2
    assert nice_step(0.9, 3) == 0.5
    axes = default_axes(resolve(CLEAN, build_adapter=False).space)
    assert [len(a.values) for a in axes] == [31, 17]


def test_landscape_sweep_finds_figure3_minima():
    axes = [GridAxis.parse("stride_angle=10:25:0.25"), GridAxis.parse("touchdown_pressure=2:10:0.25")]
    units = sweep_units(CLEAN, axes, duration_s=5.0, warmup_blocks=0)
    points = [sweep_point_unit(units[k]) for k in units]
    result = SweepResult(axes, points)
    minima = result.find_minima()
    got = [(round(m["cost"], 4), m["stride_angle"], m["touchdown_pressure"]) for m in minima]
    assert got == [(0.2513, 15.0, 2.5), (0.2593, 20.75, 2.5), (0.3269, 16.5, 6.25)]
    csv_text = result.to_csv()
    assert csv_text.splitlines()[0].startswith("stride_angle,touchdown_pressure,mean_cost")
    assert len(csv_text.splitlines()) == 1 + 61 * 33


def test_sweep_point_outside_bounds_and_noise_averaging():
    cfg = RunConfig(plant="landscape")  # noise 0.005
    spec = {"config": cfg.model_dump(mode="json"), "point": {"stride_angle": 15.0, "touchdown_pressure": 2.5},
            "duration_s": 300.0, "repeats": 2, "warmup_blocks": 1}
    res = sweep_point_unit(spec)
    assert res["blocks"] == 2 * math.ceil(300.0 / 2.85)
    assert res["mean_cost"] == pytest.approx(0.2513, abs=0.0015)  # 210 noisy blocks average out
    assert sweep_point_unit(spec) == res  # seeded
    outside = dict(spec, point={"stride_angle": 30.0, "touchdown_pressure": 2.5}, repeats=1)
    assert sweep_point_unit(outside)["mean_cost"] > 0.3


def test_montecarlo_units_are_seeded_and_statistics_follow_the_paper():
    cfg = RunConfig(plant="landscape", blocks=120, seed=5)
    units = montecarlo_units(cfg, 4)
    assert len({u["config"]["seed"] for u in units.values()}) == 4
    assert montecarlo_units(cfg, 4) == units
    results = {k: online_run_unit(u).result for k, u in units.items()}
    assert results["run=0000"] == online_run_unit(units["run=0000"]).result
    assert len(online_run_unit(units["run=0000"]).blocks) == 120
    mc = MonteCarloResult(cfg, results)
    costs = mc.costs()
    assert costs.shape == (4, 120)
    stats = mc.statistics(optima={"final": 0.2513})
    final = stats["windows"]["final"]
    assert (final["first_block"], final["last_block"]) == (81, 120)  # a run under 300 blocks: its last third
    assert final["cost"]["mean"] == pytest.approx(costs[:, 80:].mean())
    assert final["cost"]["std"] == pytest.approx(np.sqrt(costs[:, 80:].var(axis=1, ddof=1).mean()))
    assert final["excess_pct"] == pytest.approx((final["cost"]["mean"] - 0.2513) / 0.2513 * 100)
    assert set(final) >= {"stride_angle", "touchdown_pressure"}
    lines = mc.per_block_csv().splitlines()
    assert lines[0] == "block,cost_mean,cost_std,stride_angle_mean,stride_angle_std,touchdown_pressure_mean,touchdown_pressure_std"
    assert len(lines) == 121


def test_schedule_windows_are_table3s():
    cfg = RunConfig(plant="landscape", blocks=600, schedule=[{"block": 301, "plant_settings": {"cost_noise_std": 0.0}}])
    mc = MonteCarloResult(cfg, {})
    assert [(w.label, w.first, w.last) for w in mc.windows()] == [("before block 301", 201, 300), ("final", 501, 600)]
    short = RunConfig(plant="landscape", blocks=40, schedule=[{"block": 21, "plant_settings": {}}])
    assert [(w.first, w.last) for w in MonteCarloResult(short, {}).windows()] == [(15, 20), (35, 40)]
    assert [(w.first, w.last) for w in MonteCarloResult(RunConfig(blocks=300), {}).windows()] == [(201, 300)]


def test_reused_sweep_plant_gives_a_fresh_plants_numbers():
    from adaptix.experiments import units

    cfg = RunConfig(plant_settings={"cost_noise_std": 0.0}).model_dump(mode="json")  # UPed trot
    spec = lambda r, p: {"config": cfg, "point": {"stride_angle": r, "touchdown_pressure": p},  # noqa: E731
                         "duration_s": 3.0, "repeats": 1, "warmup_blocks": 1}
    units._sweep_setup.cache_clear()
    fresh = sweep_point_unit(spec(15.0, 3.0))
    sweep_point_unit(spec(22.5, 8.0))  # the cached plant walks another point in between
    assert sweep_point_unit(spec(15.0, 3.0)) == fresh
    assert units._sweep_setup.cache_info().hits == 2
