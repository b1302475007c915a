"""`adaptix reproduce` end to end at a tiny scale on the UPed simulation."""

import csv

from adaptix.experiments.paper import TABLE2
from adaptix.experiments.reproduce import Scale, reproduce
from adaptix.experiments.runner import ExperimentContext
from adaptix.runs.config import RunConfig
from adaptix.runs.execution import make_executor
from adaptix.runs.store import RunStore


def test_tiny_reproduction_writes_report_tables_and_figures(tmp_path):
    scale = Scale("tiny", runs=2, blocks=6, change_blocks=8, r_step_deg=7.5, p_step_1e5pa=4.0, duration_s=3.0)
    with RunStore(tmp_path / "s.db") as store:
        executor = make_executor("local", workers=2)
        try:
            report = reproduce(ExperimentContext(store, executor), RunConfig(), scale, tmp_path / "out",
                               conditions=[4], command="adaptix reproduce (test)",
                               report=tmp_path / "reproduction.md")
        finally:
            executor.shutdown()
        kinds = sorted(e["kind"] for e in store.list_experiments())
    # one condition: its sweep and Monte Carlo; the two speed changes need the 70 deg/s sweep too
    assert kinds == ["montecarlo", "montecarlo", "montecarlo", "sweep", "sweep"]
    text = report.read_text()
    assert "| +0 | 105 | 100 |" in text and "/ 0.2513" in text  # ours beside the paper's
    assert "## Where our simulation disagrees with the paper" in text
    assert "![Figure 5](out/figure5_cost.png)" in text and "`out/table2.csv`" in text
    rows = list(csv.DictReader(open(tmp_path / "out" / "table2.csv")))
    assert len(rows) == 1 and float(rows[0]["paper_opt_cost"]) == TABLE2[4].opt_cost
    assert rows[0]["excess_pct"] and float(rows[0]["opt_cost"]) > 0
    t3 = list(csv.DictReader(open(tmp_path / "out" / "table3.csv")))
    assert [(r["set"], r["omega_deg_s"], r["window"]) for r in t3] == [
        ("set 1", "105.0", "4-4"), ("set 1", "70.0", "8-8"), ("set 2", "70.0", "4-4"), ("set 2", "105.0", "8-8")]
    for name in ("figure3_heatmap.png", "figure4_optima.png", "figure5_cost.png", "figure6_set1.png"):
        assert (tmp_path / "out" / name).stat().st_size > 5_000


def test_paper_conditions_come_from_the_plants_plugin():
    import pytest

    from adaptix import PaperConditions, SettingsChange
    from adaptix.experiments.reproduce import condition_axes, condition_config, paper_conditions
    from adaptix.runs.config import ConfigError

    uped = paper_conditions("uped")
    assert uped.condition(6, 140, 20) == SettingsChange({"slope_deg": 6, "ground_stiffness_n_per_m": 20e3},
                                                        {"hip_angular_velocity_deg_s": 140})
    with pytest.raises(ConfigError, match="plant 'landscape' cannot reproduce the paper.*that can: uped"):
        paper_conditions("landscape")

    class Elsewhere(PaperConditions):
        # another robot: its own parameter and setting names, nothing of UPed's
        stride_angle, touchdown_pressure = "sweep_angle", "foot_pressure"

        def condition(self, slope_deg, omega_deg_s, k_gnd_kn_m):
            return SettingsChange({"incline": slope_deg}, {"speed": omega_deg_s})

        def speed(self, omega_deg_s):
            return SettingsChange(gait_settings={"speed": omega_deg_s})

    base = RunConfig(plant="elsewhere", plant_settings={"noise": 0.1})
    cfg = condition_config(base, Elsewhere(), -6, 140, 100, blocks=50)
    assert cfg.plant_settings == {"noise": 0.1, "incline": -6} and cfg.gait_settings == {"speed": 140}
    assert cfg.adapt == ["sweep_angle", "foot_pressure"] and cfg.parameters["sweep_angle"].step == 0.6
    assert cfg.parameters["foot_pressure"].lower == 2.5  # Sec. 4.1.2's stable region at 140 deg/s
    axes = condition_axes(Scale("t", 1, 1, 2, 5.0, 2.5, 1.0), Elsewhere(), 105)
    assert [(a.name, a.values[0], a.values[-1]) for a in axes] == [("sweep_angle", 10.0, 25.0),
                                                                    ("foot_pressure", 2.0, 9.5)]


def test_benchmarks_come_from_plugins(capsys):
    from adaptix.cli import main
    from adaptix.registry import default_registry

    assert {"adapter", "uped"} <= set(default_registry().names("benchmarks"))
    assert main(["bench", "nope"]) == 2
    assert "unknown benchmark(s) ['nope']; choose from adapter, solo12, uped" in capsys.readouterr().out


def _two_valley_condition(final_points):
    """Table 2's flat 105 deg/s condition with a synthetic sweep (valleys at (15, 2.5) and (17, 6)) and
    online runs whose last blocks sit at ``final_points``."""
    import numpy as np

    from adaptix.experiments.montecarlo import MonteCarloResult
    from adaptix.experiments.reproduce import ConditionResult
    from adaptix.experiments.sweep import GridAxis, SweepResult

    r_axis, p_axis = GridAxis("stride_angle", tuple(np.arange(10.0, 21.0))), GridAxis(
        "touchdown_pressure", tuple(np.arange(2.0, 7.5, 0.5)))
    points = []
    for r in r_axis.values:
        for p in p_axis.values:
            cost = min(0.25 + 0.01 * (r - 15) ** 2 + 0.05 * (p - 2.5) ** 2, 0.33 + 0.01 * (r - 17) ** 2 + 0.05 * (p - 6) ** 2)
            points.append({"point": {"stride_angle": r, "touchdown_pressure": p}, "mean_cost": cost, "invalid_blocks": 0})
    sweep = SweepResult([r_axis, p_axis], points)
    config = RunConfig(blocks=9)
    runs = {f"run{i}": {"costs": [0.3] * 6 + [0.255] * 3,
                        "values": {"stride_angle": [12.0] * 6 + [r] * 3, "touchdown_pressure": [4.0] * 6 + [p] * 3}}
            for i, (r, p) in enumerate(final_points)}
    mc = MonteCarloResult(config, runs)
    optimum = sweep.optimum["cost"]
    return ConditionResult(TABLE2[4], sweep, mc, mc.statistics({"final": optimum}))


def test_agreement_counts_the_targets_and_the_runs_outside_the_optimum_valley():
    from adaptix.experiments.reproduce import paper_conditions
    from adaptix.experiments.report import agreement

    result = _two_valley_condition([(15.2, 2.6), (14.0, 3.0), (16.8, 5.9)])
    rows = {row["target"].split(",")[0]: row for row in agreement([result], [], paper_conditions("uped"))}
    assert result.optimum["cost"] == 0.25 and (result.optimum["stride_angle"], result.optimum["touchdown_pressure"]) == (15, 2.5)
    assert rows["optimum CoT within 15% of the paper's"]["met"]  # 0.25 against 0.2513
    assert rows["optimum within 2 deg and 1e5 Pa of the paper's"]["measured"] == "1 of 1"
    fig3 = rows["Figure 3's three local minima each matched by one of ours within the tolerances"]
    assert not fig3["met"] and "(20.75, 2.5): none" in fig3["measured"] and "(16.5, 6.25): ours at (17, 6)" in fig3["measured"]
    assert rows["online steady-state excess at most the paper's"]["met"]  # 2.0% against 2.7%
    valley = rows["no online run ending outside the optimum's valley"]
    assert not valley["met"] and valley["measured"] == "2 of 3 runs inside (outside: +0/105/100: 1)"
    inside = _two_valley_condition([(15.0, 2.5), (13.0, 4.0)])
    rows = {row["target"]: row for row in agreement([inside], [], paper_conditions("uped"))}
    assert rows["no online run ending outside the optimum's valley"]["met"]


def test_descend_follows_the_steepest_neighbour_to_a_local_minimum():
    import numpy as np

    from adaptix.experiments.stats import descend

    v = np.array([[3.0, 2.0, 5.0, 1.5], [4.0, 1.0, 6.0, 0.5], [np.nan, 2.5, 7.0, 2.0]])
    assert descend(v, (0, 0)) == (1, 1) and descend(v, (2, 1)) == (1, 1)
    assert descend(v, (0, 2)) == (1, 3)  # the lower of its neighbours, (1, 3) at 0.5 against (1, 1) at 1.0
    assert descend(v, (1, 3)) == (1, 3)


def test_sweeps_only_runs_no_online_run_and_a_later_full_run_resumes_its_sweep(tmp_path):
    scale = Scale("tiny", runs=1, blocks=3, change_blocks=4, r_step_deg=7.5, p_step_1e5pa=8.0, duration_s=2.0)
    with RunStore(tmp_path / "s.db") as store:
        executor = make_executor("serial")
        try:
            report = reproduce(ExperimentContext(store, executor), RunConfig(), scale, tmp_path / "out",
                               conditions=[4], speed_changes=False, online=False)
            assert sorted(e["kind"] for e in store.list_experiments()) == ["sweep"]
            text = report.read_text()
            assert "| +0 | 105 | 100 |" in text and "figure5" not in text
            assert "online steady-state excess" not in text  # nothing counted that was not run
            sweep_id = store.list_experiments()[0]["id"]
            reproduce(ExperimentContext(store, executor, resume=True), RunConfig(), scale, tmp_path / "out",
                      conditions=[4], speed_changes=False)
        finally:
            executor.shutdown()
        experiments = store.list_experiments()
    assert sorted(e["kind"] for e in experiments) == ["montecarlo", "sweep"]  # the sweep was reused
    assert [e["id"] for e in experiments if e["kind"] == "sweep"] == [sweep_id]
