"""The identification (python -m adaptix_uped.identify): candidates, the objective, the report."""

import math

import pytest

from adaptix.experiments.paper import TABLE2
from adaptix.experiments.sweep import SweepResult, grid_points
from adaptix_uped import identify
from adaptix_uped.identify import FIGURE3_MINIMA, UNKNOWNS, candidate_settings, current_theta


def test_unknowns_map_their_range_and_build_plant_settings():
    for unknown in UNKNOWNS:
        assert unknown.lower < unknown.upper
        assert unknown.value(0.0) == pytest.approx(unknown.lower) and unknown.value(1.0) == pytest.approx(unknown.upper)
        assert unknown.coordinate(unknown.value(0.3)) == pytest.approx(0.3)
    theta = current_theta()
    settings = candidate_settings(theta)
    # the start is the shipped robot: a plant built from these settings is the default one
    from adaptix_uped.description import load_description
    from adaptix_uped.settings import UPedSettings

    described = load_description(overrides=settings["description_overrides"]).model_dump()
    shipped = load_description().model_dump()
    for section, values in settings["description_overrides"].items():
        for key, value in values.items():
            assert value == pytest.approx(shipped[section][key], rel=1e-12)
            assert described[section][key] == value
    assert UPedSettings(**settings).recharge_lead_s == pytest.approx(UPedSettings().recharge_lead_s)
    assert UPedSettings(**settings).swing_valve == identify.STRUCTURE["swing_valve"]


def _fake_sweep(paper_like: bool):
    """A stand-in for run_sweep: a bowl at the paper's optimum (or 2 deg off), 10% above its CoT."""
    calls = []

    def run_sweep(ctx, config, axes, *, duration_s, name, label):
        calls.append((name, config))
        omega = config.gait_settings["hip_angular_velocity_deg_s"]
        slope = config.plant_settings["slope_deg"]
        k = config.plant_settings["ground_stiffness_n_per_m"] / 1e3
        row = next(r for r in TABLE2 if (r.slope_deg, r.omega_deg_s, r.k_gnd_kn_m) == (slope, omega, k))
        r0 = row.opt_r_deg + (0.0 if paper_like else 2.5)
        points = []
        for p in grid_points(axes):
            cost = 1.1 * row.opt_cost * (1 + 0.01 * (p["stride_angle"] - r0) ** 2 + 0.01 * (p["touchdown_pressure"]
                                                                                            - row.opt_p_1e5pa) ** 2)
            if label == "figure3":
                cost = 1.1 * next((c for r, pp, c in FIGURE3_MINIMA
                                   if (r, pp) == (p["stride_angle"], p["touchdown_pressure"])), 1.0)
            points.append({"point": p, "mean_cost": cost, "invalid_blocks": 0, "mean_velocity_m_s": 0.5})
        return SweepResult(list(axes), points)

    return run_sweep, calls


def test_the_objective_is_the_documented_sum(monkeypatch):
    fake, calls = _fake_sweep(paper_like=True)
    monkeypatch.setattr(identify.reduced, "run_sweep", fake)
    m = identify.measure(None, current_theta())
    assert len(calls) == 11  # ten conditions and Figure 3
    # every condition: 10% above the paper's CoT at the paper's location; Figure 3: 10% above; V = 0.5 m/s
    expected = (0.1 / 0.15) ** 2 + (0.1 / 0.15) ** 2 + sum(((0.5 / v - 1) / 0.1) ** 2 for v in (0.65, 0.44, 0.30)) / 3
    assert m["objective"] == pytest.approx(expected)
    # a candidate's sweeps carry its constants in the run config, so any worker builds its plant
    assert all(c.plant_settings["description_overrides"] == m["settings"]["description_overrides"] for _, c in calls)
    text = identify.report(m)
    assert "slope+0_omega105_k100" in text and "+10.0%" in text and "[piston]" in text
    assert "within 15% of the paper's: 10 of 10" in text and "1e5 Pa of the paper's: 10 of 10" in text
    assert "forward speed within 10% at the paper's optima: 0 of 3" in text
    assert "r_opt rises with omega (flat, 100 kN/m): yes (13.5 / 15 / 18 deg)" in text
    assert "P_opt on 20 kN/m at least that on 100 kN/m: 3 of 3" in text

    off, _ = _fake_sweep(paper_like=False)
    monkeypatch.setattr(identify.reduced, "run_sweep", off)
    # 2.5 deg off in every condition: + (2.5 / 2)^2 each
    assert identify.measure(None, current_theta())["objective"] == pytest.approx(expected + (2.5 / 2) ** 2)


def test_a_condition_that_never_walks_scores_the_penalty(monkeypatch):
    fake, _ = _fake_sweep(paper_like=True)

    def falling(ctx, config, axes, **kw):
        result = fake(ctx, config, axes, **kw)
        for p in result.points:
            p.update(mean_cost=None, invalid_blocks=4, mean_velocity_m_s=None)
        return result

    monkeypatch.setattr(identify.reduced, "run_sweep", falling)
    m = identify.measure(None, current_theta(), rows=TABLE2[4:5])
    assert m["conditions"][0]["terms"] == [25.0, 25.0, 25.0] and m["conditions"][0]["model"] is None
    assert math.isclose(m["objective"], 75.0 + 25.0 + 25.0)


def test_the_shipped_robot_is_the_identified_candidate_and_the_start_is_the_prior():
    """uped.toml and the settings ship stage 7's best candidate (docs/identify/stage7), the final model; stage 1
    starts from PRIOR, and stage 2 from stage 1's best, written out in identify.STAGE1_BEST."""
    import json
    from pathlib import Path

    docs = Path(__file__).parents[2] / "docs" / "identify"
    best = json.loads((docs / "stage7" / "identify-best.json").read_text())
    stage = identify.STAGES[7]
    for unknown, shipped, identified in zip(stage.unknowns, current_theta(stage.unknowns), best["theta"], strict=True):
        # uped.toml and the settings hold 6 significant figures of the candidate
        assert unknown.value(shipped) == pytest.approx(unknown.value(identified), rel=1e-5), unknown.name
    from adaptix_uped.settings import UPedSettings

    shipped = UPedSettings()
    assert {k: getattr(shipped, k) for k in stage.settings} == stage.settings == {
        k: best["settings"][k] for k in stage.settings}  # the retraction without the hold, contact slope, 24 V
    stage1 = json.loads((docs / "identify-best.json").read_text())
    assert [identify.STAGE1_BEST[(u.section, u.key)] for u in UNKNOWNS] == pytest.approx(
        [u.value(x) for u, x in zip(UNKNOWNS, stage1["theta"])], rel=1e-5)
    prior = identify.prior_theta()
    assert prior != pytest.approx(current_theta())
    assert [u.value(x) for u, x in zip(UNKNOWNS, prior)] == pytest.approx(
        [identify.PRIOR[(u.section, u.key)] for u in UNKNOWNS])


def test_stages_1_to_4_state_the_model_they_ran_on():
    """An adoption changes the shipped defaults; stages 1-4's candidates state the ones they ran on (the ideal
    drive, the incline, the URDF's masses, stage 1's swing valve), so their commands measure what they did."""
    from adaptix_uped.settings import UPedSettings

    for n in (1, 2, 3, 4):
        settings = identify.STAGES[n].settings
        assert settings["slope_mode"] == "incline" and settings["swing_valve"] == "retract_held"
        assert settings["drive_gear_efficiency_driving"] == 1.0 and settings["mass_scale"] == {}
        model = UPedSettings(**settings)
        assert model.kernel_figures()[4] == float("inf") and model.reflected_inertia_kg_m2(51.0) == 0.0
    for n in (5, 6, 7):  # these state their whole model in their unknowns and structure
        assert identify.STAGES[n].ran_on == {}


def _shape_sweep(cost):
    axes = identify.FIGURE3_SHAPE_AXES
    return SweepResult(list(axes), [{"point": p, "mean_cost": cost(p["stride_angle"], p["touchdown_pressure"]),
                                     "invalid_blocks": 0, "mean_velocity_m_s": 0.4} for p in grid_points(axes)])


def test_stage2_shape_terms_reward_minima_where_figure3_has_them_and_punish_cliffs():
    minima = {(r, p): c for r, p, c in FIGURE3_MINIMA}
    # Figure 3-like: three cones, 10% up per 1.75 deg or 1e5 Pa from each minimum -> both terms vanish
    def cones(r, p):
        return min(c * (1 + 0.1 * (abs(r - rm) / 1.75 + abs(p - pm))) for rm, pm, c in FIGURE3_MINIMA)

    assert all(cones(r, p) == c for (r, p), c in minima.items())
    smooth = identify.shape_terms(_shape_sweep(cones))
    assert smooth["minimum_term"] == 0.0 and smooth["cliff_term"] == 0.0
    # a plateau from 4.5e5 Pa on (our cliff), the minima no lower than their neighbours
    cliff = identify.shape_terms(_shape_sweep(lambda r, p: 0.2 if p < 4.0 else 0.34))
    assert cliff["largest_jump"] == pytest.approx(0.7)
    # each pair across the step jumps 0.7: ((0.7 - 0.25) / 0.25)^2 = 3.24, 5 such pairs among 49
    assert cliff["cliff_term"] == pytest.approx(5 * 3.24 / 49)
    assert [m["excess"] for m in cliff["minima"]] == pytest.approx([0.0, 0.0, 0.0])
    # a minimum 10% above its lowest neighbour costs (0.10 / 0.05)^2 / 3 in the mean over the three
    dent = identify.shape_terms(_shape_sweep(lambda r, p: 0.33 if (r, p) == (15.0, 2.5) else 0.3))
    assert dent["minimum_term"] == pytest.approx((0.1 / 0.05) ** 2 / 3)


def test_stage2_candidates_carry_the_derived_annulus_and_the_trunk_mass(monkeypatch):
    stage = identify.STAGES[2]
    theta = identify.theta_of(stage.start, stage.unknowns)
    settings = candidate_settings(theta, stage.unknowns)
    area = settings["description_overrides"]["piston"]["area_m2"]
    assert area == pytest.approx(0.000244083)
    assert settings["description_overrides"]["retraction"]["rod_side_area_m2"] == pytest.approx(area - 7.9e-5)
    assert settings["mass_scale"] == {"trunk": pytest.approx(1.0)}
    assert settings["recharge_lead_pressure_pas"] == pytest.approx(1200.0)
    fake, calls = _fake_sweep(paper_like=True)
    monkeypatch.setattr(identify.reduced, "run_sweep", fake)
    m = identify.measure(None, theta, stage=stage)
    assert m["stage"] == 2 and m["shape"] is not None
    assert [c[0].endswith("figure3") for c in calls].count(True) == 1
    assert m["objective"] > identify.measure(None, current_theta())["objective"]  # the shape terms add
    assert "Figure 3's shape" in identify.report(m) and "trunk mass factor" in identify.report(m)


def test_stage3_scales_every_leg_link_and_counts_the_largest_cliff():
    stage = identify.STAGES[3]
    settings = candidate_settings(identify.theta_of(stage.start, stage.unknowns), stage.unknowns)
    legs = {k: v for k, v in settings["mass_scale"].items() if k != "trunk"}
    assert len(legs) == 12 and list(legs.values()) == pytest.approx([1.0] * 12)
    from adaptix_uped.plant import UPedPlant

    UPedPlant(settings)  # every scaled link exists in uped.urdf (the model refuses unknown links)
    # one 0.7 step among 49 pairs: the mean dilutes it, the largest does not
    step = _shape_sweep(lambda r, p: 0.2 if p < 4.0 else 0.34)
    assert identify.shape_terms(step, "largest")["cliff_term"] == pytest.approx(((0.7 - 0.25) / 0.25) ** 2)
    assert identify.shape_terms(step)["cliff_term"] < 0.4


def test_a_report_of_a_missing_store_says_so_and_creates_nothing(tmp_path):
    missing = tmp_path / "none.db"
    with pytest.raises(SystemExit, match="no run store at"):
        identify.main(["--report", "--store", str(missing)])
    assert not missing.exists()


def test_stage4_leaves_the_uphill_levels_out_and_sweeps_the_targets_window(monkeypatch):
    stage = identify.STAGES[4]
    theta = identify.theta_of(stage.start, stage.unknowns)
    settings = candidate_settings(theta, stage.unknowns)
    assert settings["description_overrides"]["piston"]["area_m2"] == pytest.approx(0.000244083)  # from the shipped robot
    assert len(settings["mass_scale"]) == 13 and list(settings["mass_scale"].values()) == pytest.approx([1.0] * 13)
    fake, calls = _fake_sweep(paper_like=True)
    monkeypatch.setattr(identify.reduced, "run_sweep", fake)
    m = identify.measure(None, theta, stage=stage)
    axes = [c for c in calls if not c[0].endswith("figure3")]
    assert len(axes) == 10
    by_slope = {c["condition"]: c["terms"] for c in m["conditions"]}
    # the fake bowl is 10% above the paper everywhere: level terms (0.1 / 0.15)^2, except uphill
    for row in TABLE2:
        level = by_slope[row.key][0]
        assert level == (0.0 if row.slope_deg > 0 else pytest.approx((0.1 / 0.15) ** 2))
    r_axis, p_axis = identify.condition_axes(TABLE2[4], stage.r_offsets_deg, stage.p_offsets_1e5pa)
    assert r_axis.values == (13.0, 14.0, 15.0, 16.0, 17.0)
    assert p_axis.values == (2.0, 2.5, 3.0, 3.5)  # 1.5e5 Pa is below the lowest pressure of 105 deg/s
    assert identify.condition_axes(TABLE2[1], stage.r_offsets_deg, stage.p_offsets_1e5pa)[1].values == (2.5, 2.75, 3.25, 3.75)
    assert "-2, -1, +0, +1, +2 deg and P_td at -1, -0.5, +0, +0.5, +1e5 Pa" in identify.report(m)


def test_stages_toml_keeps_every_stored_experiment_and_candidate_name():
    """stages.toml is the stage history as data: loaded, it must name the same stored experiments (a hash of
    each stage's set-up) and start candidates as the module constants it replaced, or a documented command
    would silently start a new search instead of resuming its store."""
    tags = {n: identify.stage_tag(identify.STAGES[n])[1] for n in identify.STAGES}
    # 5-7 also pin that an adoption (which changes the shipped defaults) leaves the stages that state their
    # whole model alone
    assert tags == {1: "704a1504", 2: "685c0acb", 3: "20d03110", 4: "a19e487b", 5: "ccd23e5c", 6: "f8c55a51",
                    7: "c305f468", 8: "ca2fd2f8"}
    starts = {n: identify.reduced._candidate_name(identify.theta_of(s.start, s.unknowns))
              for n, s in identify.STAGES.items() if n <= 4}
    assert starts == {1: "identify-b46db2a60e90", 2: "identify-82b5a2bb2b91", 3: "identify-715f9e014150",
                      4: "identify-6c948fa5c0df"}
    assert all(stage.date and stage.outcome for stage in identify.STAGES.values())


def test_the_command_helps_and_names_every_stage_of_stages_toml(capsys):
    with pytest.raises(SystemExit) as exit_:
        identify.main(["--help"])
    assert exit_.value.code == 0
    text = " ".join(capsys.readouterr().out.split())
    assert all(f"{n}: " in text for n in identify.STAGES) and "adopted (7e62ae6)" in text


def test_stage5_fits_the_drive_on_the_contact_slope_structure():
    stage = identify.STAGES[5]
    settings = candidate_settings(identify.theta_of(stage.start, stage.unknowns), stage.unknowns, stage.settings)
    assert settings["slope_mode"] == "contact" and settings["swing_valve"] == "retract"  # the held charge did not pay
    assert settings["drive_gear_efficiency_driving"] == pytest.approx(0.70)
    assert settings["drive_coulomb_friction_nm"] == pytest.approx(0.2)
    # the drive's unknowns reach down to the ideal drive
    ideal = [u for u in stage.unknowns if u.key.startswith("drive_")]
    assert {u.key: u.value(0.0 if "efficiency" not in u.key else 1.0) for u in ideal} == pytest.approx(
        {"drive_rotor_inertia_kg_m2": 0.0, "drive_gear_efficiency_driving": 1.0,
         "drive_gear_efficiency_backdriven": 1.0, "drive_coulomb_friction_nm": 0.0,
         "drive_viscous_friction_nms_per_rad": 0.0})
    from adaptix_uped.settings import UPedSettings

    UPedSettings(**settings)  # every key is a plant setting


def test_stage5_searches_the_one_objectives_formula_on_its_reduced_grids(monkeypatch):
    fake, calls = _fake_sweep(paper_like=True)
    monkeypatch.setattr(identify.reduced, "run_sweep", fake)
    stage = identify.STAGES[5]
    m = identify.measure(None, identify.theta_of(stage.start, stage.unknowns), stage=stage)
    assert m["objective"] == m["score"]["objective"]
    assert m["score"]["groups"]["level"] == pytest.approx(1.0 ** 2 * (0.10 / 0.10) ** 2)  # 10% above everywhere
    assert m["score"]["groups"]["location"] == pytest.approx(0.0)
    # the stage's own settings reach every sweep, and its sweeps are named apart from stage 4's
    assert all(config.plant_settings["slope_mode"] == "contact" for _, config in calls)
    assert all("-s" in name for name, _ in calls)
    assert identify.stage_tag(stage)[1] != identify.stage_tag(identify.STAGES[4])[1]


def test_the_best_is_written_as_a_candidate_run_config_that_loads_back(tmp_path):
    from adaptix.runs.config import load_config
    from adaptix_uped.identify.cli import write_candidate

    stage = identify.STAGES[5]
    settings = candidate_settings(identify.theta_of(stage.start, stage.unknowns), stage.unknowns, stage.settings)
    path = tmp_path / "c" / "best.toml"
    write_candidate(path, {"name": "identify-x", "stage": 5, "objective": 8.975, "settings": settings},
                    command="python -m adaptix_uped.identify --stage 5 --report --candidate best.toml")
    assert path.read_text().startswith("# stage 5's best, identify-x: objective 8.975 on its reduced grids\n"
                                       "# Written by: python -m adaptix_uped.identify --stage 5 --report")
    config = load_config(path)
    assert (config.plant, config.gait, config.adapt) == ("uped", "trot", ["stride_angle", "touchdown_pressure"])
    assert config.plant_settings == settings  # every float, string and nested table as it was


def test_a_stage_with_a_base_is_that_stages_set_up_with_its_own_number_date_start_and_outcome():
    tables = [{"number": 5, "date": "d5", "start": "a", "outcome": "o5", "unknowns": ["x"], "cliff": "largest"},
              {"number": 6, "base": 5, "start": "b"},
              {"number": 7, "base": 6, "start": "c", "cliff": "mean", "outcome": "o7"}]
    resolved = identify.space._stage_tables(tables)
    assert resolved[6] == {"number": 6, "start": "b", "unknowns": ["x"], "cliff": "largest"}  # no date, no outcome
    assert resolved[7] == {"number": 7, "start": "c", "unknowns": ["x"], "cliff": "mean", "outcome": "o7"}
    # stages.toml's restarts (6-8) are stage 5's set-up: the same unknowns, grids, structure and objective
    for n in (6, 7, 8):
        mine, five = identify.STAGES[n], identify.STAGES[5]
        assert (mine.unknowns, mine.structure, mine.objective, mine.p_offsets_1e5pa) == (
            five.unknowns, five.structure, five.objective, five.p_offsets_1e5pa)
        assert mine.start != five.start and mine.outcome != five.outcome
