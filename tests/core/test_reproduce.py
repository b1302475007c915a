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
    assert rows["optimum within 1 deg and 0.5e5 Pa of the paper's"]["measured"] == "1 of 1"
    fig3 = rows["Figure 3's three local minima each matched by one of ours within 2 deg and 1e5 Pa"]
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


def _bowl_condition(row, cost=None, r_deg=None, p_1e5pa=None, speed_m_s=0.4, excess_pct=None, extra_minima=()):
    """Table 2's condition ``row`` with a synthetic sweep on a 0.25 deg x 0.25e5 Pa grid, one bowl whose
    bottom (``cost`` at (``r_deg``, ``p_1e5pa``), the paper's by default) walks at ``speed_m_s`` and the
    points around it faster; ``extra_minima``: further (r, p, cost) valleys. No online run: the final
    window's statistics are the paper's steady state with ``excess_pct`` (the paper's by default)."""
    import numpy as np

    from adaptix.experiments.montecarlo import MonteCarloResult
    from adaptix.experiments.reproduce import ConditionResult
    from adaptix.experiments.sweep import GridAxis, SweepResult

    cost = row.opt_cost if cost is None else cost
    r0, p0 = (row.opt_r_deg if r_deg is None else r_deg), (row.opt_p_1e5pa if p_1e5pa is None else p_1e5pa)
    r_axis = GridAxis("stride_angle", tuple(np.arange(10.0, 25.01, 0.25)))
    p_axis = GridAxis("touchdown_pressure", tuple(np.arange(2.0, 7.01, 0.25)))
    points = []
    for r in r_axis.values:
        for p in p_axis.values:
            valleys = [(r0, p0, cost), *extra_minima]
            c = min(c0 + 0.01 * (r - rv) ** 2 + 0.05 * (p - pv) ** 2 for rv, pv, c0 in valleys)
            points.append({"point": {"stride_angle": r, "touchdown_pressure": p}, "mean_cost": c, "invalid_blocks": 0,
                           "mean_velocity_m_s": speed_m_s + 0.01 * abs(r - r0) + 0.01 * abs(p - p0)})
    excess = row.excess_pct if excess_pct is None else excess_pct
    final = {"first_block": 201, "last_block": 300, "excess_pct": excess,
             "cost": {"mean": cost * (1 + excess / 100), "std": row.ss_cost_std},
             "stride_angle": {"mean": row.ss_r_deg, "std": row.ss_r_std},
             "touchdown_pressure": {"mean": row.ss_p_1e5pa, "std": row.ss_p_std}}
    return ConditionResult(row, SweepResult([r_axis, p_axis], points), MonteCarloResult(RunConfig(blocks=300), {}),
                           {"runs": 10, "aborted_runs": 0, "windows": {"final": final}})


def _paper_row(slope, omega, k):
    return next(r for r in TABLE2 if (r.slope_deg, r.omega_deg_s, r.k_gnd_kn_m) == (slope, omega, k))


def _counted(results, changes=(), targets=None):
    from adaptix.experiments.reproduce import paper_conditions
    from adaptix.experiments.report import TARGETS, agreement

    rows = agreement(results, list(changes), paper_conditions("uped"), targets or TARGETS)
    return {row["target"].split(",")[0]: row for row in rows}


def test_table2_gains_the_forward_speed_at_the_optimum_and_the_papers_where_it_gives_one():
    import math

    from adaptix.experiments.reproduce import paper_conditions
    from adaptix.experiments.report import table2_rows

    flat, uphill = _paper_row(0, 105, 100), _paper_row(6, 140, 100)
    rows = table2_rows([_bowl_condition(flat, r_deg=14.0, speed_m_s=0.43), _bowl_condition(uphill, speed_m_s=0.61)],
                       paper_conditions("uped"))
    assert rows[0]["opt_speed_m_s"] == 0.43 and rows[0]["paper_speed_m_s"] == 0.44  # Sec. 4.1.3, flat 100 kN/m
    assert rows[1]["opt_speed_m_s"] == 0.61 and math.isnan(rows[1]["paper_speed_m_s"])  # none given on +6 deg
    slow = _counted([_bowl_condition(flat, speed_m_s=0.41), _bowl_condition(_paper_row(0, 70, 100), speed_m_s=0.30)])
    speed = slow["forward speed at the optimum within 5% of Sec. 4.1.3's at every speed (flat"]
    assert not speed["met"] and speed["measured"] == "70 deg/s: 0.300 vs 0.30 m/s (+0%), 105 deg/s: 0.410 vs 0.44 m/s (-7%)"
    assert speed["notes"] == ["At 105 deg/s (flat, 100 kN/m) our forward speed at the optimum, 0.410 m/s, is -7 % "
                              "from the paper's 0.44 m/s, beyond 5 %."]
    assert speed["data"] == "identification"


def test_the_counted_table_has_the_10_percent_level_the_flat_rise_and_the_uphill_increment():
    from adaptix.experiments.paper import FIGURE3_MINIMA, FORWARD_SPEEDS_M_S

    # optimum CoT: 5 conditions at the paper's, two 12 % above, the flat and +6 deg ones at 140 deg/s 20 % below
    # (the flat optimum falls below the 105's; the uphill increment 0.8x the paper's), and +6/105/100 14 % above,
    # since +6 deg raises it by 3x the paper's increment
    factors = {row.key: 1.0 for row in TABLE2}
    factors.update({"slope+0_omega70_k20": 1.12, "slope+0_omega105_k20": 1.12, "slope+0_omega140_k100": 0.8,
                    "slope+6_omega140_k100": 0.8})
    f105, p105 = _paper_row(0, 105, 100), _paper_row(6, 105, 100)
    uphill_105 = f105.opt_cost + 3 * (p105.opt_cost - f105.opt_cost)
    results = [_bowl_condition(row, cost=uphill_105 if row is p105 else row.opt_cost * factors[row.key]) for row in TABLE2]
    rows = _counted(results)
    assert rows["optimum CoT within 15% of the paper's"]["measured"].startswith("8 of 10")
    assert rows["optimum CoT within 15% of the paper's"]["met"]
    close = rows["optimum CoT within 10% of the paper's"]
    assert close["target"].endswith(">= 6 of 10") and close["measured"].startswith("5 of 10") and not close["met"]
    assert [n.split(":")[0] for n in close["notes"]] == ["+6/105/100", "+0/105/20", "+0/70/20"]  # 20 %: the 15 % row's
    assert close["notes"][0] == "+6/105/100: our optimum CoT 0.3089 is +14 % from the paper's 0.2705, beyond 10 % (within 15 %)."
    rise = rows["optimum CoT rises with omega (flat"]
    assert not rise["met"] and rise["measured"] == "0.210 / 0.251 / 0.235 at 70 / 105 / 140 deg/s (the paper: 0.210 / 0.251 / 0.293)"
    uphill = rows["+6 deg raises the optimum CoT by the paper's increment within a factor 2"]
    assert uphill["target"].endswith("at 105 and 140 deg/s") and not uphill["met"]
    assert uphill["measured"] == "105 deg/s: +0.058 vs +0.019 (x3.0), 140 deg/s: +0.033 vs +0.041 (x0.8)"
    assert len(uphill["notes"]) == 1 and uphill["notes"][0].startswith("At 105 deg/s, +6 deg raises our optimum CoT by +0.058")
    at_paper = _counted([_bowl_condition(row, speed_m_s=FORWARD_SPEEDS_M_S.get(row.omega_deg_s, 0.4),
                                         extra_minima=FIGURE3_MINIMA[1:] if row is f105 else ())
                         for row in TABLE2])  # the paper's own numbers meet every target on them
    assert len(at_paper) == 11 and all(row["met"] for row in at_paper.values()), [k for k, v in at_paper.items() if not v["met"]]


def test_soft_ground_counts_only_a_strictly_higher_p_opt():
    def soft_ground(p_soft):  # 20 kN/m optima at p_soft (1e5 Pa) per speed; 100 kN/m at 3e5 Pa
        return _counted([_bowl_condition(_paper_row(0, w, k), p_1e5pa=p_soft[w] if k == 20 else 3.0)
                         for w in (70.0, 105.0, 140.0) for k in (100.0, 20.0)])

    ties = soft_ground({70.0: 3.0, 105.0: 3.0, 140.0: 3.5})["P_opt on 20 kN/m strictly higher than on 100 kN/m"]
    assert ties["target"].endswith(">= 2 of 3 speeds")
    assert not ties["met"] and ties["measured"].startswith("1 of 3 (70 deg/s: 3 vs 3")  # ties are no passes
    assert ties["notes"][0] == ("At 70 deg/s our P_opt on 20 kN/m (3e5 Pa) is not higher than on 100 kN/m (3e5 Pa); "
                                "the paper's: 2.75 vs 2e5 Pa.")
    assert len(ties["notes"]) == 2
    higher = soft_ground({70.0: 3.25, 105.0: 3.0, 140.0: 3.5})["P_opt on 20 kN/m strictly higher than on 100 kN/m"]
    assert higher["met"] and higher["measured"].startswith("2 of 3")


def test_the_papers_printed_excess_is_checked_against_its_own_costs():
    from adaptix.experiments.reproduce import paper_conditions
    from adaptix.experiments.report import paper_excess_notes, table2_rows

    rows = table2_rows([_bowl_condition(row) for row in TABLE2], paper_conditions("uped"))
    notes = paper_excess_notes(rows)
    assert list(notes) == [(6, 140, 100)]  # the other nine agree within 0.5 points
    assert notes[(6, 140, 100)].startswith("+6/140/100: the paper prints an excess of 4.9 %, but its own SS and "
                                           "optimum CoT give 4.0 % ((0.3477 - 0.3344) / 0.3344)")
    assert abs(rows[0]["paper_excess_from_costs_pct"] - 3.977) < 1e-3


def test_disagreements_use_the_counted_tables_thresholds():
    import dataclasses

    from adaptix.experiments.reproduce import paper_conditions
    from adaptix.experiments.report import TARGETS, disagreements

    uped = paper_conditions("uped")
    off = [_bowl_condition(_paper_row(-6, 105, 100), r_deg=16.75)]  # 1.5 deg from the paper's 15.25 deg
    notes = disagreements(off, [], uped)
    assert notes == ["-6/105/100: our optimum at (16.75 deg, 3.25e5 Pa) is not within 1 deg and 0.5e5 Pa of the "
                     "paper's (15.25 deg, 3.25e5 Pa)."]
    assert not _counted(off)["optimum within 1 deg and 0.5e5 Pa of the paper's"]["met"]
    wider = dataclasses.replace(TARGETS, location_r_deg=2.0)
    assert disagreements(off, [], uped, wider) == []
    assert _counted(off, targets=wider)["optimum within 2 deg and 0.5e5 Pa of the paper's"]["met"]


def test_report_lists_figure3_and_table3_misses_with_the_disagreements_and_says_what_was_identified(tmp_path):
    import csv as _csv

    from adaptix.experiments.reproduce import Scale, SpeedChangeResult, paper_conditions
    from adaptix.experiments.report import write_report
    from adaptix.experiments.montecarlo import MonteCarloResult

    main = _bowl_condition(_paper_row(0, 105, 100), speed_m_s=0.43, extra_minima=[(20.75, 2.5, 0.2593)])
    results = [main, _bowl_condition(_paper_row(6, 140, 100))]

    def window(first, last, cost, excess):
        return {"first_block": first, "last_block": last, "cost": {"mean": cost, "std": 0.01}, "excess_pct": excess,
                "stride_angle": {"mean": 14.0, "std": 0.4}, "touchdown_pressure": {"mean": 2.6, "std": 0.3}}

    stats = {"windows": {"before block 301": window(201, 300, 0.26, 3.0), "final": window(501, 600, 0.228, 8.9)}}
    set1 = SpeedChangeResult("set 1", (105.0, 70.0), MonteCarloResult(RunConfig(blocks=600), {}), (0.2513, 0.2098), stats)
    report = write_report(tmp_path, Scale("t", 1, 300, 600, 0.25, 0.25, 1.0), results, [set1], {}, wall_s=1.0,
                          command="", paper=paper_conditions("uped"))
    text = report.read_text()
    table, disagreeing = text.split("## Where our simulation disagrees with the paper")
    assert "| speed (m/s) |" in table and "| **0.430** / 0.44 |" in table and "| **0.400** / - |" in table
    assert "| **4.9** / 4.9 (a) |" in table and "(a) +6/140/100: the paper prints an excess of 4.9 %, but its own SS" in table
    assert "Identification data (opt CoT, opt r, opt P_td, speed): the model's constants were fitted to them" in table
    assert "Held out (SS CoT, SS r, SS P_td, excess %): never used in fitting." in table
    assert "| Table 3 set 1 (105 -> 70 deg/s): final excess at most 6.67% | 8.9% | no | held out |" in table
    assert ("- Figure 3's local minimum at (16.5 deg, 6.25e5 Pa; CoT 0.3269) has none of ours within 2 deg and 1e5 Pa"
            in disagreeing)
    assert "(20.75 deg, 2.5e5 Pa" not in disagreeing  # that one is matched
    assert ("- Table 3 set 1 (105 -> 70 deg/s): the runs end 8.9 % above our optimum after the change, beyond the "
            "paper's 6.67 %.") in disagreeing
    assert "Nothing was tuned" not in text
    assert ("Identification data, which the model's constants were fitted to, so that their agreement measures the fit "
            "rather than a prediction: Table 2's optima (opt CoT, opt r, opt P_td), the forward speed at them, and "
            "Figure 3's minima. Held out, never used in fitting: Table 2's online steady states") in disagreeing
    rows = list(_csv.DictReader(open(tmp_path / "table2.csv")))
    assert [(r["opt_speed_m_s"], r["paper_speed_m_s"]) for r in rows] == [("0.43", "0.44"), ("0.4", "")]
    assert rows[0]["opt_r_deg"] == "15.0" and rows[1]["paper_excess_from_costs_pct"].startswith("3.977")


def test_t_quantile_and_the_mean_interval_match_scipy():
    import numpy as np
    import pytest
    from scipy import stats as sp

    from adaptix.experiments.stats import mean_ci95, t_quantile

    for dof in (1, 2, 3, 5, 9, 49, 200):
        assert t_quantile(0.975, dof) == pytest.approx(sp.t.ppf(0.975, dof), rel=1.3e-3 if dof == 3 else 1.1e-4)
    assert t_quantile(0.975, 49) == pytest.approx(sp.t.ppf(0.975, 49), rel=1e-8)
    x = np.random.default_rng(3).normal(0.26, 0.01, 50)
    mean, half = mean_ci95(x)
    lo, hi = sp.t.interval(0.95, 49, loc=x.mean(), scale=sp.sem(x))
    assert mean == pytest.approx(x.mean()) and half == pytest.approx((hi - lo) / 2, rel=1e-8)
    assert np.isnan(mean_ci95([0.3])[1])


def test_montecarlo_statistics_give_the_excess_with_its_95_percent_interval():
    import numpy as np
    import pytest

    from adaptix.experiments.montecarlo import MonteCarloResult

    rng = np.random.default_rng(0)
    level = rng.normal(0.26, 0.005, 20)  # each run settles at its own level
    runs = {f"run={i:04d}": {"costs": list(level[i] + rng.normal(0, 0.01, 300)), "values": {"r": [15.0] * 300}}
            for i in range(20)}
    stats = MonteCarloResult(RunConfig(blocks=300), runs).statistics({"final": 0.25})
    final = stats["windows"]["final"]
    means = np.array([np.mean(r["costs"][200:]) for r in runs.values()])
    half = 2.093024054408263 * means.std(ddof=1) / np.sqrt(20)  # t(0.975, 19)
    assert final["cost"]["ci95"] == pytest.approx(half, rel=1e-6)
    assert final["excess_ci95_pct"] == pytest.approx(half / 0.25 * 100, rel=1e-6)
    assert final["excess_pct"] == pytest.approx((means.mean() - 0.25) / 0.25 * 100)


def test_refinement_sweeps_the_papers_cells_around_the_coarse_optimum_and_recentres_off_an_inner_edge(monkeypatch):
    """The refined window is centred on the coarse optimum, at the paper's 0.25 x 0.25 cells and 180 s
    each; when its best cell is on an inner edge, it moves there until the best is inside (a bowl at
    (16.9, 3.35): the coarse grid's best is (16, 3), the first window's (17, 3.5) on its edge)."""
    from adaptix.experiments import reproduce as rp
    from adaptix.experiments.sweep import SweepResult, grid_points

    calls = []

    def fake_sweep(ctx, config, axes, *, duration_s, repeats=1, name=None, label=""):
        calls.append((name, duration_s, [(a.values[0], a.values[-1], len(a.values)) for a in axes]))
        pts = [{"point": p, "mean_cost": 0.25 + 0.01 * (p["stride_angle"] - 16.9) ** 2
                + 0.05 * (p["touchdown_pressure"] - 3.35) ** 2, "invalid_blocks": 0} for p in grid_points(axes)]
        return SweepResult(list(axes), pts)

    monkeypatch.setattr(rp, "run_sweep", fake_sweep)
    paper = rp.paper_conditions("uped")
    scale = rp.SCALES["paper"]
    coarse = fake_sweep(None, None, rp.condition_axes(scale, paper, 105), duration_s=30)
    calls.clear()
    assert (coarse.optimum["stride_angle"], coarse.optimum["touchdown_pressure"]) == (17.0, 3.5)
    refined = rp.refined_sweep(None, RunConfig(), scale, paper, 0.0, 105.0, 100.0, coarse)
    assert calls[0] == ("reproduce-paper-refine-slope+0_omega105_k100-0", 180.0, [(16.0, 18.0, 9), (3.0, 4.0, 5)])
    assert (refined.optimum["stride_angle"], refined.optimum["touchdown_pressure"]) == (17.0, 3.25)
    assert len(calls) == 1  # the best is inside the first window: no move

    # a coarse optimum two cells off: the window moves onto its best edge cell, then stops inside
    off = SweepResult(coarse.axes, [dict(p, mean_cost=0.25 + 0.01 * (p["point"]["stride_angle"] - 15) ** 2
                                         + 0.05 * (p["point"]["touchdown_pressure"] - 3.5) ** 2) for p in coarse.points])
    refined = rp.refined_sweep(None, RunConfig(), scale, paper, 0.0, 105.0, 100.0, off)
    assert [c[2][0][:2] for c in calls[1:]] == [(14.0, 16.0), (15.0, 17.0), (16.0, 18.0)]
    assert (refined.optimum["stride_angle"], refined.optimum["touchdown_pressure"]) == (17.0, 3.25)
