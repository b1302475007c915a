"""The online loop and `adaptix run` on the benchmark landscape."""

import csv
import json
import math

import numpy as np
import pytest

from adaptix.cli import main
from adaptix.landscape import LandscapePlant
from adaptix.records import BlockRecord
from adaptix.runs.config import RunConfig
from adaptix.runs.loop import RunAborted, run_online
from adaptix.runs.resolve import resolve


def read_csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def table1_replay(costs, r0=12.0, p0=4.0, c=(0.3, 0.15), S=(25.0, 25.0), lo=(10.0, 2.0), hi=(25.0, 10.0)):
    """Table 1 written out independently of adaptix (1-based block lists)."""
    clip = lambda v, k: min(max(v, lo[k]), hi[k])  # noqa: E731
    C = [None, *costs]  # C[m] = CoT(m)
    th = [None, [r0, p0]]
    for m in range(2, len(costs) + 1):
        k = 0 if m % 2 == 1 else 1  # odd blocks move r, even blocks P_td
        new = list(th[m - 1])
        if m <= 3:
            new[k] = clip(new[k] + c[k], k)
        else:
            den = th[m - 2][k] - th[m - 3][k]
            if den == 0:
                new[k] = clip(th[m - 2][k] + (-c[k] if th[m - 2][k] >= hi[k] else c[k]), k)
            else:
                g = (C[m - 2] - C[m - 3]) / den
                new[k] = clip(th[m - 2][k] - c[k] / C[1] * C[m - 2] * math.tanh(S[k] * g), k)
        th.append(new)
    return th[1:]


def test_landscape_main_case_converges_and_replays(tmp_path):
    out = tmp_path / "run"
    assert main(["run", "--plant", "landscape", "--adapter", "sgd-tanh", "--blocks", "300", "--seed", "1",
                 "--out", str(out), "--quiet"]) == 0
    rows = read_csv(out / "blocks.csv")
    assert len(rows) == 300 and [int(r["block"]) for r in rows] == list(range(1, 301))
    costs = [float(r["cost"]) for r in rows]
    summary = json.loads((out / "summary.json").read_text())
    tail = float(np.mean(costs[-100:]))
    assert summary["steady_state_mean_cost"] == pytest.approx(tail, rel=1e-12)
    assert tail <= 1.05 * 0.2513
    assert summary["initial_cost"] == costs[0]
    expected = table1_replay(costs)
    got = [[float(r["stride_angle"]), float(r["touchdown_pressure"])] for r in rows]
    assert got == expected  # exact: round-trip precision in the CSV
    assert summary["final_parameters"] == {"stride_angle": got[-1][0], "touchdown_pressure": got[-1][1]}
    params = {p["name"]: p for p in summary["parameters"]}
    assert params["stride_angle"]["update_order"] == 0 and params["touchdown_pressure"]["update_order"] == 1
    for key, value in {"unit": "1e5 Pa", "c": 0.15, "S": 25.0, "delta": 0.15, "d": 2.0, "lower": 2.0,
                       "upper": 10.0, "initial": 4.0}.items():
        assert params["touchdown_pressure"][key] == value
    assert summary["seed"] == 1 and summary["config"]["plant"] == "landscape"
    assert summary["config"]["plant_settings"]["cost_noise_std"] == 0.005
    assert "numpy" in summary["versions"] and summary["status"] == "complete"


def test_same_seed_same_numbers_other_seed_other_numbers(tmp_path):
    texts = []
    for k, seed in enumerate([7, 7, 8]):
        out = tmp_path / f"r{k}"
        assert main(["run", "--plant", "landscape", "--blocks", "40", "--seed", str(seed), "--out", str(out), "-q"]) == 0
        texts.append((out / "blocks.csv").read_text())
    assert texts[0] == texts[1] != texts[2]


def test_config_file_and_flags(tmp_path):
    cfg = tmp_path / "run.toml"
    cfg.write_text(
        'plant = "landscape"\nadapter = "sgd-sign"\nblocks = 20\n'
        '[plant_settings]\ncost_noise_std = 0.0\n'
        '[parameters.stride_angle]\ninitial = 20.0\nstep = 0.5\n'
    )
    out = tmp_path / "out"
    assert main(["run", str(cfg), "--blocks", "10", "--out", str(out), "-q"]) == 0
    rows = read_csv(out / "blocks.csv")
    assert len(rows) == 10 and float(rows[0]["stride_angle"]) == 20.0
    assert float(rows[2]["stride_angle"]) == 20.5
    summary = json.loads((out / "summary.json").read_text())
    assert summary["config"]["adapter"] == "sgd-sign" and summary["config"]["blocks"] == 10


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--plant", "nope"], "unknown plant 'nope'; available: landscape"),
        (["--plant", "landscape", "--adapter", "sgd-tahn"],
         "available: bo, cma, cyclic-sgd, esc, nevergrad:*, sgd-sign, sgd-tanh, spsa"),
        # (--blocks 0 is the parser's to refuse: tests/core/test_cli_numbers.py; a config's blocks = 0 is the schema's)
        (["--plant", "landscape", "--set", "blocks=0"], "blocks: Input should be greater than or equal to 1"),
    ],
)
def test_wrong_input_exits_nonzero_and_writes_nothing(tmp_path, capsys, args, needle):
    out = tmp_path / "out"
    assert main(["run", *args, "--out", str(out), "-q"]) == 2
    assert needle in " ".join(capsys.readouterr().err.split())
    assert not out.exists()


def test_bad_config_file_shows_field_path(tmp_path, capsys):
    cfg = tmp_path / "bad.toml"
    cfg.write_text('plant = "landscape"\n[parameters.stride_angle]\ninitial = 40.0\n'
                   '[plant_settings]\ncost_noise_std = -1\n')
    assert main(["run", str(cfg), "--out", str(tmp_path / "o"), "-q"]) == 2
    err = " ".join(capsys.readouterr().err.split())
    assert "plant_settings.cost_noise_std: Input should be greater than or equal to 0" in err
    assert not (tmp_path / "o").exists()
    cfg.write_text('plant = "landscape"\n[parameters.stride_angle]\ninitial = 40.0\n')
    assert main(["run", str(cfg), "--out", str(tmp_path / "o"), "-q"]) == 2
    err = " ".join(capsys.readouterr().err.split())
    assert "parameters.stride_angle" in err and "initial (40.0) must lie within" in err
    cfg.write_text('plant = "landscape"\nblokcs = 3\n')
    assert main(["run", str(cfg), "-q"]) == 2
    assert "blokcs: Extra inputs are not permitted" in " ".join(capsys.readouterr().err.split())


class FallingPlant(LandscapePlant):
    """Falls whenever the stride angle exceeds 12.2 deg on the first attempt after a restart."""

    def reset(self, seed):
        super().reset(seed)
        self.resets = getattr(self, "resets", 0) + 1

    def run_block(self, gait, values_si, n_strides=5):
        if math.degrees(values_si["stride_angle"]) > 12.2 and self.resets % 2 == 1:
            return BlockRecord(valid=False, invalid_reason="pitch beyond 45 deg")
        return super().run_block(gait, values_si, n_strides)


def test_invalid_blocks_retry_then_continue(monkeypatch):
    setup = resolve(RunConfig(plant="landscape", blocks=6, seed=3))
    plant = FallingPlant(setup.plant.settings)
    setup.plant = plant
    rows = run_online(setup)
    bad = [r for r in rows if not r.valid]
    assert bad and all(r.invalid_reason == "pitch beyond 45 deg" and math.isnan(r.told_cost) for r in bad)
    retried = [r for r in rows if r.attempt > 0]
    assert retried and all(r.valid for r in retried)
    assert sorted({r.block for r in rows}) == list(range(1, 7))
    assert setup.adapter.blocks_told == 6


def test_invalid_blocks_penalty_and_abort():
    setup = resolve(RunConfig(plant="landscape", blocks=6, seed=3,
                              invalid_blocks={"policy": "penalty", "penalty_factor": 2.0}))
    setup.plant = FallingPlant(setup.plant.settings)
    rows = run_online(setup)
    penalised = [r for r in rows if not r.valid and not math.isnan(r.told_cost)]
    assert penalised
    worst = max(r.cost for r in rows if r.valid and r.block < penalised[0].block)
    assert penalised[0].told_cost == 2.0 * worst

    class AlwaysFalls(LandscapePlant):
        def run_block(self, gait, values_si, n_strides=5):
            return BlockRecord(valid=False, invalid_reason="trunk on the ground")

    setup = resolve(RunConfig(plant="landscape", blocks=3, invalid_blocks={"max_retries": 2}))
    setup.plant = AlwaysFalls()
    with pytest.raises(RunAborted, match="block 1 was invalid 3 times in a row \\(trunk on the ground\\)"):
        run_online(setup)


def test_ctrl_c_writes_complete_files_of_finished_blocks(tmp_path):
    from adaptix.runs.run import RunInterrupted, run_to_dir

    class Interrupting(LandscapePlant):
        def run_block(self, gait, values_si, n_strides=5):
            if self._block == 17:
                raise KeyboardInterrupt
            return super().run_block(gait, values_si, n_strides)

    cfg = RunConfig(plant="landscape", blocks=50)
    setup = resolve(cfg)
    setup.plant = Interrupting()
    with pytest.raises(RunInterrupted):
        run_to_dir(cfg, tmp_path / "o", setup=setup)
    rows = read_csv(tmp_path / "o" / "blocks.csv")
    assert len(rows) == 17
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["blocks_completed"] == 17
    assert not list((tmp_path / "o").glob(".*"))  # no temp files left behind


def test_schedule_changes_settings_at_its_block():
    seen = []

    class Recording(LandscapePlant):
        def run_block(self, gait, values_si, n_strides=5):
            seen.append(self.settings.cost_noise_std)
            return super().run_block(gait, values_si, n_strides)

    cfg = RunConfig(plant="landscape", blocks=6, schedule=[{"block": 4, "plant_settings": {"cost_noise_std": 0.0}}])
    setup = resolve(cfg)
    setup.plant = Recording()
    run_online(setup)
    assert seen == [0.005] * 3 + [0.0] * 3


def test_bench_adapter_prints_its_figure(capsys):
    from adaptix.experiments.bench import bench_ask_tell

    assert main(["bench", "adapter", "--quick"]) == 0  # the figure itself is docs/benchmarks.md's, not a test's
    out = capsys.readouterr().out
    assert "sgd-tanh ask/tell pair:" in out and " us " in out
    assert bench_ask_tell(pairs=1000, repeats=1) > 0
