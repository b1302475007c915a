"""Sweep minima come from points that walked every block; the sweep command's refusals;
--set/--adapt, help defaults and unmangled error text on the run commands."""

import json

import numpy as np
import pytest

from adaptix.cli import build_parser, main
from adaptix.experiments.sweep import GridAxis, SweepResult

AXES = [GridAxis("a", (1.0, 2.0, 3.0)), GridAxis("b", (1.0, 2.0))]
COSTS = {(1.0, 1.0): 0.50, (1.0, 2.0): 0.40, (2.0, 1.0): 0.10, (2.0, 2.0): 0.30, (3.0, 1.0): 0.35, (3.0, 2.0): 0.45}


def points(falls):
    return [{"point": {"a": a, "b": b}, "mean_cost": c, "invalid_blocks": falls.get((a, b), 0)}
            for (a, b), c in COSTS.items()]


def test_sweep_minima_skip_points_with_falls():
    # the lowest mean, (2, 1), came from 1 valid block and 4 falls: it is no optimum
    result = SweepResult(AXES, points({(2.0, 1.0): 4}))
    assert result.valid_points == 5
    assert result.find_minima() == [{"cost": 0.30, "a": 2.0, "b": 2.0}]
    assert np.isnan(result.valid_grid[1, 0]) and result.grid[1, 0] == 0.10  # the heat map still shows it
    assert SweepResult(AXES, points({k: 1 for k in COSTS})).find_minima() == []
    # a lone valid point is the global minimum although it has no valid neighbour to be lower than
    lone = {k: 2 for k in COSTS if k != (3.0, 2.0)}
    assert SweepResult(AXES, points(lone)).find_minima() == [{"cost": 0.45, "a": 3.0, "b": 2.0}]


def test_all_invalid_sweep_says_so_and_exits_nonzero(tmp_path, monkeypatch, capsys):
    import adaptix.experiments.runner as runner

    def every_point_fell(ctx, config, axes, **kwargs):
        grid = [GridAxis(a.name, a.values[:2], a.unit) for a in axes]
        result = SweepResult(grid, [{"point": {grid[0].name: x, grid[1].name: y}, "mean_cost": 0.3,
                                     "invalid_blocks": 3} for x in grid[0].values for y in grid[1].values])
        result.find_minima()
        return result

    monkeypatch.setattr(runner, "run_sweep", every_point_fell)
    out = tmp_path / "sweep"
    assert main(["sweep", "--plant", "landscape", "--quick", "--store", str(tmp_path / "s.db"), "--out", str(out),
                 "--executor", "serial", "-q"]) == 1
    err = capsys.readouterr().err
    assert "4 of 4 points had invalid blocks" in err and "there is no minimum" in err
    assert json.loads((out / "minima.json").read_text())["minima"] == []


def test_sweep_refuses_a_schedule_and_has_no_adapter_flag(tmp_path, capsys):
    config = tmp_path / "run.toml"
    config.write_text('plant = "landscape"\n[[schedule]]\nblock = 5\nplant_settings = {cost_noise_std = 0.0}\n')
    assert main(["sweep", str(config), "--quick", "--store", str(tmp_path / "s.db"), "-q"]) == 2
    assert "[[schedule]] would be ignored" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["sweep", "--adapter", "sgd-sign", "--quick"])
    assert "unrecognized arguments: --adapter" in capsys.readouterr().err


def test_set_and_adapt_reach_the_run(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "--plant", "landscape", "--blocks", "6", "--out", str(out), "-q",
                 "--set", "plant_settings.cost_noise_std=0.0", "--set", "parameters.stride_angle.initial=14",
                 "--adapt", "stride_angle"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert [(p["name"], p["initial"]) for p in summary["parameters"]] == [("stride_angle", 14.0)]
    assert summary["config"]["plant_settings"]["cost_noise_std"] == 0.0


def test_set_keeps_the_config_files_other_keys(tmp_path):
    from adaptix.cli.common import run_overrides
    from adaptix.runs.config import load_config

    config = tmp_path / "run.toml"
    config.write_text('plant = "landscape"\nseed = 3\n[plant_settings]\ncost_noise_std = 0.0\n')
    args = build_parser().parse_args(["run", str(config), "--set", "plant_settings.stride_period_s=0.6",
                                      "--set", "seed=9", "--seed", "5", "--adapt", "touchdown_pressure, stride_angle"])
    loaded = load_config(args.config, run_overrides(args))
    assert loaded.plant_settings == {"cost_noise_std": 0.0, "stride_period_s": 0.6}
    assert loaded.seed == 5  # a named flag wins over --set
    assert loaded.adapt == ["touchdown_pressure", "stride_angle"]
    bad = build_parser().parse_args(["run", "--set", "plant_settings"])
    with pytest.raises(ValueError, match="expected KEY=VALUE"):
        run_overrides(bad)


def test_error_text_keeps_its_brackets(tmp_path, capsys):
    assert main(["run", "--plant", "landscape", "--set", "parameters.stride_angle.initial=30",
                 "--out", str(tmp_path / "r"), "-q"]) == 2
    assert "initial (30.0) must lie within [lower, upper] = [10.0, 25.0]" in capsys.readouterr().err


@pytest.mark.parametrize("command", ["run", "sweep", "montecarlo", "reproduce", "plugins", "bench", "runs"])
def test_help_shows_real_defaults(command, capsys):
    with pytest.raises(SystemExit):
        main([command, "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "default: None" not in text
    if command in ("run", "sweep", "montecarlo"):
        assert "(default: uped;" in text and "(default: trot)" in text and "(default: 1)" in text
    if command == "run":
        assert "(default: sgd-tanh)" in text and "(default: 300)" in text


def test_montecarlo_and_sweep_take_set_and_adapt(tmp_path, capsys):
    out = tmp_path / "mc"
    assert main(["montecarlo", "--plant", "landscape", "--runs", "2", "--blocks", "9", "--adapt", "stride_angle",
                 "--set", "plant_settings.cost_noise_std=0.0", "--store", str(tmp_path / "s.db"), "--out", str(out),
                 "--executor", "serial", "-q"]) == 0
    stats = json.loads((out / "statistics.json").read_text())
    assert set(stats["windows"]["final"]) >= {"cost", "stride_angle"} and "touchdown_pressure" not in \
        stats["windows"]["final"]
    # noise off: the two seeded runs walk the same costs
    per_block = (out / "per_block.csv").read_text().splitlines()
    assert all(float(v) == 0.0 for v in [row.split(",")[2] for row in per_block[1:]])
    sweep = tmp_path / "sweep"
    assert main(["sweep", "--plant", "landscape", "--quick", "--adapt", "touchdown_pressure", "--store",
                 str(tmp_path / "s.db"), "--out", str(sweep), "--executor", "serial", "-q"]) == 0
    axes = json.loads((sweep / "minima.json").read_text())["axes"]
    assert list(axes) == ["touchdown_pressure"]
