"""adaptix compare: the metrics on hand-made series, common random numbers, the
store (resume, stored sweep optimum), the executors and the files it writes."""

import csv
import io
import json
import numpy as np
import pytest

from adaptix.cli import main
from adaptix.experiments.compare import CompareResult, compare_units, first_within, run_metrics, unit_key
from adaptix.runs.config import RunConfig
from adaptix.runs.store import RunStore


def test_first_within_exact():
    f = np.array([2.0] * 10 + [1.0] * 10)
    # window starting at b (1-based) = blocks b..b+9; mean <= 1.05 needs at most 0.5 block's worth of 2.0
    assert first_within(f, 1.0) == 11
    assert first_within(np.full(20, 1.2), 1.0) is None
    assert first_within(f, 1.0, start=15) == 15


def test_run_metrics_numbers():
    f = [0.4] * 10 + [0.2] * 290
    m = run_metrics(f, 0.2)
    assert m.blocks_to_5pct == 11  # the window from block 10 still averages 0.22 > 0.21
    assert m.regret == pytest.approx(2.0)
    assert m.steady_excess_pct == pytest.approx(0.0)
    assert m.recovery_blocks is None
    # a change at block 151 to an optimum of 0.1 that the run reaches 20 blocks later
    g = [0.2] * 150 + [0.2] * 20 + [0.1] * 130
    m = run_metrics(g, 0.2, change_block=151, optimum_after=0.1)
    assert m.blocks_to_5pct == 1
    assert m.recovery_blocks == 21
    assert m.regret == pytest.approx(20 * 0.1)
    # invalid blocks (None) count no regret and are left out of the windows
    m = run_metrics([None, 0.3, 0.2, 0.2], 0.2)
    assert m.regret == pytest.approx(0.1)


def test_first_within_mixed_window():
    f = np.array([1.2] * 5 + [1.0] + [1.2] * 4 + [1.01] * 20)
    assert first_within(f, 1.0) == 9  # window 9..18: 2 x 1.2 + 8 x 1.01 = 10.48 / 10 = 1.048


def test_common_random_numbers():
    cfg = RunConfig(plant="landscape", gait=None, blocks=10, seed=3)
    units = compare_units(cfg, ["sgd-tanh", "tracking-spsa"], 3)
    for k in range(3):
        a = units[unit_key("sgd-tanh", k)]["config"]
        b = units[unit_key("tracking-spsa", k)]["config"]
        assert a["seed"] == b["seed"] and a["adapter"] == "sgd-tanh" and b["adapter"] == "tracking-spsa"
    assert len({units[unit_key("sgd-tanh", k)]["config"]["seed"] for k in range(3)}) == 3


def _compare(tmp_path, *extra, store=None, out="out"):
    store = store or tmp_path / "s.db"
    return main(["compare", "--plant", "landscape", "--adapters", "sgd-tanh,tracking-spsa", "--runs", "2",
                 "--blocks", "60", "--executor", "serial", "--store", str(store), "--out", str(tmp_path / out),
                 "-q", *extra])


def test_cli_writes_tables_and_plot_and_resumes(tmp_path, capsys):
    assert _compare(tmp_path, "--optimum", "0.2513") == 0
    printed = capsys.readouterr().out
    assert "| tracking-spsa |" in printed and "| sgd-tanh |" in printed
    rows = list(csv.DictReader(io.StringIO((tmp_path / "out" / "compare.csv").read_text())))
    assert [r["adapter"] for r in rows] == ["sgd-tanh", "tracking-spsa"]
    assert float(rows[0]["regret_median"]) > 0 and rows[0]["runs"] == "2"
    assert (tmp_path / "out" / "cost.png").stat().st_size > 10_000
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    # the noise is the same for both adapters: the first block (initial values for both) has the same cost
    with RunStore(tmp_path / "s.db") as store:
        exp = store.list_experiments()[-1]
        results = store.results(exp["id"])
        a, b = results[unit_key("sgd-tanh", 0)], results[unit_key("tracking-spsa", 0)]
        assert a["costs"][0] - a["noiseless"][0] != 0
        assert (a["costs"][0] - a["noiseless"][0]) == pytest.approx(
            (b["costs"][0] - b["noiseless"][0]))  # common random numbers: the same noise draw
        assert len(a["noiseless"]) == 60 and summary["optimum"] == 0.2513
        n_experiments = len(store.list_experiments())
    # --resume: the same experiment, nothing run again, the same table
    assert _compare(tmp_path, "--optimum", "0.2513", "--resume", out="again") == 0
    assert (tmp_path / "again" / "compare.csv").read_text() == (tmp_path / "out" / "compare.csv").read_text()
    with RunStore(tmp_path / "s.db") as store:
        assert len(store.list_experiments()) == n_experiments


def test_optimum_from_a_stored_sweep(tmp_path, capsys):
    store = tmp_path / "s.db"
    assert main(["sweep", "--plant", "landscape", "--quick", "--executor", "serial", "--store", str(store),
                 "--out", str(tmp_path / "sweep"), "-q"]) == 0
    minimum = json.loads((tmp_path / "sweep" / "minima.json").read_text())["minima"][0]["cost"]
    assert _compare(tmp_path, store=store) == 0
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["optimum"] == minimum
    assert f"optimum {minimum:.4g}" in capsys.readouterr().err.replace("\n", " ")


def test_change_and_recovery_columns(tmp_path, capsys):
    assert main(["compare", "--plant", "landscape-moving", "--adapters", "tracking-spsa", "--runs", "2",
                 "--blocks", "120", "--change", "61:optimum_shift_stride_angle_deg=3", "--executor", "serial",
                 "--store", str(tmp_path / "s.db"), "--out", str(tmp_path / "out"), "-q"]) == 0
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["change_block"] == 61
    assert summary["adapters"]["tracking-spsa"]["recovered_share"] == 1.0
    assert "blocks to recover" in capsys.readouterr().out


def test_bad_arguments(tmp_path, capsys):
    assert main(["compare", "--plant", "landscape", "--adapters", "nosuch", "--store", str(tmp_path / "s.db"),
                 "--executor", "serial"]) == 2
    assert "unknown adapter 'nosuch'" in capsys.readouterr().err
    assert main(["compare", "--plant", "landscape", "--adapters", "spsa,spsa", "--executor", "serial",
                 "--store", str(tmp_path / "s.db")]) == 2
    with pytest.raises(SystemExit) as exit_:  # refused by the parser (adaptix/cli/numbers.py), before any store
        main(["compare", "--plant", "landscape", "--adapters", "spsa", "--runs", "0", "--executor", "serial",
              "--store", str(tmp_path / "s2.db")])
    assert exit_.value.code == 2 and not (tmp_path / "s2.db").exists()


def test_on_a_dask_cluster_the_same_numbers(tmp_path):
    assert _compare(tmp_path, "--optimum", "0.2513") == 0
    serial = (tmp_path / "out" / "compare.csv").read_text()
    assert main(["compare", "--plant", "landscape", "--adapters", "sgd-tanh,tracking-spsa", "--runs", "2",
                 "--blocks", "60", "--executor", "dask", "--workers", "1", "--store", str(tmp_path / "d.db"),
                 "--out", str(tmp_path / "dask"), "-q", "--optimum", "0.2513"]) == 0
    dask = (tmp_path / "dask" / "compare.csv").read_text()

    def without_timing(text):
        return [{k: v for k, v in r.items() if not k.startswith("ask_tell")} for r in csv.DictReader(io.StringIO(text))]

    assert without_timing(dask) == without_timing(serial)


def test_result_tables_without_runs():
    cfg = RunConfig(plant="landscape", gait=None, blocks=10)
    r = CompareResult(cfg, ["x"], 1, {unit_key("x", 0): {"aborted": "fell", "noiseless": []}}, 0.2)
    assert "| x | - |" in r.markdown()
    assert r.summary()["x"]["runs"] == 0 and r.summary()["x"]["aborted_runs"] == 1


def test_suite_plants():
    from adaptix.landscape_suite import SUITE_OPTIMA, MovingLandscapePlant, RuggedLandscapePlant, bilinear, rugged_grid

    r, p, cot = rugged_grid()
    assert cot.shape == (16, 17) and cot.min() == SUITE_OPTIMA["landscape-rugged"]
    i, j = np.unravel_index(cot.argmin(), cot.shape)
    assert (r[i], p[j]) == (14.0, 2.5)
    rugged = RuggedLandscapePlant()
    assert rugged.cost(14.0, 2.5) == 0.1558 and rugged.cost(13.0, 3.0) == cot[3, 2]
    # halfway between two nodes: their mean; outside the grid: clamped to its edge
    assert rugged.cost(14.0, 2.75) == pytest.approx((cot[4, 1] + cot[4, 2]) / 2)
    assert rugged.cost(14.0, 2.5) == bilinear(r, p, cot, 14.0, 2.5)
    moving = MovingLandscapePlant({"optimum_shift_stride_angle_deg": 3.0, "optimum_shift_touchdown_pressure": 1.5})
    assert moving.cost(18.0, 4.0) == pytest.approx(0.2513)
    shifted = RuggedLandscapePlant({"optimum_shift_stride_angle_deg": 1.0})
    assert shifted.cost(15.0, 2.5) == 0.1558
    from adaptix.registry import default_registry

    assert {"landscape-rugged", "landscape-moving"} <= set(default_registry().names("plants"))


def test_two_changes_at_one_block_are_one_schedule_step():
    # the docs' moving-optimum command: both shifts at block 151 (a schedule takes one step per block)
    from adaptix.cli.compare import merge_steps, parse_step

    steps = merge_steps(parse_step(c) for c in ["151:optimum_shift_stride_angle_deg=3",
                                                "151:optimum_shift_touchdown_pressure=1.5", "201:gait.x=2"])
    assert steps == [{"block": 151, "plant_settings": {"optimum_shift_stride_angle_deg": 3,
                                                       "optimum_shift_touchdown_pressure": 1.5}},
                     {"block": 201, "gait_settings": {"x": 2}}]


def test_an_error_naming_an_extra_prints_it_whole(tmp_path, monkeypatch, capsys):
    """A missing peer library's message names "pip install 'adaptix[peers]'": rich must not eat "[peers]"."""
    from adaptix.adapters.common import MissingLibraryError
    import adaptix.runs.resolve

    def missing(config):
        raise MissingLibraryError("the 'cma' adapter needs the 'cma' package; install the peers with: "
                                  "pip install 'adaptix[peers]'")

    monkeypatch.setattr(adaptix.runs.resolve, "resolve", missing)
    assert main(["compare", "--plant", "landscape", "--adapters", "cma", "--store", str(tmp_path / "s.db")]) == 2
    assert "pip install 'adaptix[peers]'" in capsys.readouterr().err
