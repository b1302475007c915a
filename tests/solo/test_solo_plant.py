"""The simulated Solo-12: it trots forward in 3D, its CoT is Eqs. 4-5 over twelve motors,
falls are invalid blocks, gaits give their footfall patterns, and it records frames."""

import math

import numpy as np
import pytest

pytest.importorskip("adaptix_solo")

from adaptix.runs.config import ConfigError, RunConfig  # noqa: E402
from adaptix.runs.resolve import resolve
from adaptix.metrics import ElectricalCoT, motor_average_power_w  # noqa: E402
from adaptix.plant import Gait  # noqa: E402
from adaptix.registry import default_registry  # noqa: E402
from adaptix_gaits.two_beat import BoundGait, PaceGait, TrotGait  # noqa: E402
from adaptix_solo import bench, description  # noqa: E402
from adaptix_solo.plant import Solo12Plant  # noqa: E402


@pytest.fixture(scope="module")
def plant():
    p = Solo12Plant({"cost_noise_std": 0.0})
    yield p
    p.close()


def initial_values(plant, gait):
    values = {s.name: s.initial * s.si_per_unit for s in plant.parameters()}
    values.update({s.name: s.initial * s.si_per_unit for s in gait.parameters()})
    return values


def test_registered_through_the_entry_point_group_of_the_adaptix_distribution():
    entry = default_registry().get("plants", "solo12")
    assert entry.distribution.startswith("adaptix ")
    assert entry.plugin == "solo"
    assert default_registry().get("benchmarks", "solo12").distribution.startswith("adaptix ")


def test_parameters_have_units_and_bounds(plant):
    specs = {s.name: s for s in plant.parameters()}
    assert set(specs) == {"knee_stiffness", "knee_rest_angle", "step_height", "knee_stiffness_asymmetry",
                          "knee_rest_angle_asymmetry"}
    assert specs["knee_rest_angle"].unit == "deg" and specs["knee_rest_angle"].si_per_unit == pytest.approx(math.pi / 180)
    assert specs["step_height"].unit == "cm" and specs["step_height"].si_per_unit == 0.01
    assert specs["knee_stiffness"].unit == "N m/rad"
    for s in specs.values():
        assert s.lower < s.initial < s.upper or s.initial == 0.0


def test_trot_walks_forward_and_costs_twelve_motors(plant):
    gait = TrotGait()
    plant.reset(3)
    record = plant.run_block(gait, initial_values(plant, gait), 5)
    assert record.valid, record.invalid_reason
    assert record.motor_current_a.shape == record.joint_velocity_rad_s.shape == (len(record.time_s), 12)
    assert record.mean_forward_velocity_m_s > 0.15
    assert np.abs(record.motor_current_a).max() <= 12.0 + 1e-12
    assert record.total_mass_kg == pytest.approx(2.5, abs=1e-3)
    assert 0.15 < record.extras["trunk_height_mean_m"] < 0.25  # above the uneven ground (legs 2 x 0.16 m)
    cot = ElectricalCoT().compute(record)
    # Eq. 5 by hand: R I^2 + |omega R_G k_t I| with the actuator's constants
    a = description.SOLO12_ACTUATOR
    power = a.resistance_ohm * record.motor_current_a**2 + np.abs(
        record.joint_velocity_rad_s * a.gear_ratio * a.torque_constant_nm_per_a * record.motor_current_a)
    np.testing.assert_allclose(motor_average_power_w(record), power.mean(axis=0), rtol=1e-12)
    assert cot == pytest.approx(power.mean(axis=0).sum() / (2.5000028 * 9.80665 * record.mean_forward_velocity_m_s),
                                rel=1e-6)


def test_the_heading_loop_keeps_the_trot_walking_along_the_path():
    from adaptix_solo.plant import _heading

    gait = TrotGait()
    headings = {}
    # open loop (gain 0) it may turn away from x, where it would count as not walking: no speed check then
    runs = {"ideal, open loop": {"ideal_drive": True, "heading_gain_per_rad": 0.0, "min_forward_velocity_m_s": None},
            "datasheet, open loop": {"heading_gain_per_rad": 0.0, "min_forward_velocity_m_s": None},
            "datasheet, heading loop": {}}
    for name, settings in runs.items():
        p = Solo12Plant({"cost_noise_std": 0.0, **settings})
        p.reset(3)
        headings[name] = []
        for _ in range(3):
            assert p.run_block(gait, initial_values(p, gait), 5).valid
            headings[name].append(math.degrees(_heading(p.skeleton.getPositions())))
    # on the ideal drive an open-loop trot turns (its diagonal pairs leave a yaw each stride: -99 deg in 3
    # blocks); the datasheet drive's rotor inertia and belt losses take most of that yaw away (-4 deg)
    assert abs(headings["ideal, open loop"][-1]) > 45.0
    assert max(abs(h) for h in headings["datasheet, open loop"]) < 10.0
    assert max(abs(h) for h in headings["datasheet, heading loop"]) < 5.0


def test_same_seed_same_numbers():
    gait = TrotGait()
    costs = []
    for _ in range(2):
        p = Solo12Plant({"cost_noise_std": 0.005})
        p.reset(11)
        r = p.run_block(gait, initial_values(p, gait), 2)
        costs.append(ElectricalCoT().evaluate(r))
    assert costs[0] == costs[1]


def test_a_fall_is_an_invalid_block():
    gait = TrotGait()
    p = Solo12Plant({"cost_noise_std": 0.0, "tilt_limit_deg": 1.0})  # any trot tilts the trunk more than that
    p.reset(0)
    record = p.run_block(gait, initial_values(p, gait), 5)
    assert not record.valid
    assert "tilted" in record.invalid_reason
    with pytest.raises(ValueError, match="invalid block"):
        ElectricalCoT().evaluate(record)
    again = p.run_block(gait, initial_values(p, gait), 5)
    assert not again.valid and "down" in again.invalid_reason  # it stays down until reset


@pytest.mark.parametrize("gait_class, together", [(TrotGait, (0, 3)), (PaceGait, (0, 2)), (BoundGait, (0, 1))])
def test_each_gait_swings_its_own_pairs_of_legs(plant, gait_class, together):
    gait = gait_class({"duty_factor": 0.5})  # the pace's default (0.567) has all four feet down at times
    values = initial_values(plant, gait)
    targets, _, swing, _, _ = plant.joint_targets(gait, values, 1000)
    knee_flexion = np.abs(targets[:, 2::3])
    lifted = knee_flexion > values["knee_rest_angle"] + 1e-9
    np.testing.assert_array_equal(lifted, swing & lifted)  # the knee flexes further only in swing
    a, b = together
    np.testing.assert_array_equal(swing[:, a], swing[:, b])
    others = [i for i in range(4) if i not in together]
    np.testing.assert_array_equal(swing[:, others[0]], ~swing[:, a])


def test_step_height_lifts_the_foot_by_that_much(plant):
    kappa, height = math.radians(90.0), 0.05
    delta = plant.swing_knee_flexion_rad(kappa, height)
    q = np.zeros(18)
    q[6:] = plant._stance_pose(kappa)
    stance = plant.model.foot_positions(q)
    q[6:] = plant._stance_pose(kappa + delta)
    lifted = plant.model.foot_positions(q)
    np.testing.assert_allclose(lifted[:, 2] - stance[:, 2], height, atol=1e-12)
    np.testing.assert_allclose(lifted[:, 0], stance[:, 0], atol=1e-12)  # straight up


def test_halving_dt_moves_the_cot_by_less_than_2_percent():
    # seed 1, docs/solo12.md's dt check (0.05-0.24% with the datasheet drive). Seed 2's first two blocks
    # moved by 1.8% and 2.4%: there the datasheet drive's trot speeds up from 0.26 to 0.36 m/s over them,
    # and the transient's timing moves with dt; its third block agrees to 0.01%
    coarse = bench.block_costs(1.0 / 3000.0, blocks=2, seed=1)
    fine = bench.block_costs(1.0 / 6000.0, blocks=2, seed=1)
    for c, f in zip(coarse, fine):
        assert abs(f / c - 1.0) < 0.02


def test_recording_gives_segments_ground_and_contacts(plant):
    gait = TrotGait()
    plant.reset(4)
    plant.start_recording(50.0)
    record = plant.run_block(gait, initial_values(plant, gait), 2)
    frames = plant.stop_recording()
    n = len(frames["t_s"])
    walked = 3 + 2  # warm-up strides are recorded too
    assert n == pytest.approx(walked * gait.stride_period_s(initial_values(plant, gait)) * 50, abs=2)
    np.testing.assert_allclose(np.diff(frames["t_s"]), 0.02, atol=1e-9)
    assert frames["segments"].shape == (n, 16, 2, 3)
    kinds = list(frames["segment_kinds"])
    assert kinds.count("trunk") == 4 and kinds.count("thigh") == 4 and kinds.count("shank") == 4
    assert frames["contacts"].shape == (n, 4) and frames["contacts"].dtype == bool
    assert 0.2 < frames["contacts"].mean() < 0.95
    feet = frames["segments"][:, [k for k, kind in enumerate(kinds) if kind == "shank"], 1, :]
    ground = np.interp(feet[..., 0], frames["ground_x"], frames["ground_z"])
    # a foot in contact is in the ground by millimetres; none is far below it
    assert np.all(ground[frames["contacts"]] - feet[..., 2][frames["contacts"]] < 0.01)
    assert np.all(feet[..., 2] > ground - 0.01)
    assert frames["segments"][-1, 0, 0, 0] > frames["segments"][0, 0, 0, 0] + 0.2  # it walked
    assert record.valid
    with pytest.raises(RuntimeError):
        plant.stop_recording()


class TwoLegged(Gait):
    def parameters(self):
        return []

    def stride_period_s(self, values_si):
        return 0.5

    def targets(self, t_s, values_si):
        return np.zeros(np.shape(t_s)[:1] + (2,)) if np.ndim(t_s) else np.zeros(2)


def test_a_gait_for_other_legs_is_a_clear_error(plant):
    values = {s.name: s.initial * s.si_per_unit for s in plant.parameters()}
    with pytest.raises(ValueError, match="4 hip sweeps"):
        plant.run_block(TwoLegged(), values, 1)


def test_without_robot_data_only_solo12_fails_with_an_install_hint(monkeypatch):
    import importlib.metadata as md

    real = md.distribution

    def missing(name):
        if name == description.ROBOT_DATA_DISTRIBUTION:
            raise md.PackageNotFoundError(name)
        return real(name)

    monkeypatch.setattr(md, "distribution", missing)
    with pytest.raises(ConfigError) as err:
        resolve(RunConfig(plant="solo12", blocks=1))
    message = str(err.value)
    assert "pip install example-robot-data" in message and "\n" not in message
    assert "solo12" in default_registry().names("plants")  # registering it needs no robot data


def test_knee_stiffness_is_split_fore_and_hind(plant):
    kp, kd = plant._gains({"knee_stiffness": 10.0, "knee_stiffness_asymmetry": 0.2})
    np.testing.assert_allclose(kp[2::3], [8.0, 8.0, 12.0, 12.0])
    np.testing.assert_allclose(kp[1::3], plant.settings.hip_kp_nm_per_rad)
    assert np.all(kd > 0)


def test_adaptix_run_on_solo12_lowers_the_cot(tmp_path):
    """The defaults of ``adaptix run --plant solo12``: four parameters, cyclic SGD; 40 of the
    300 blocks already lower the CoT (docs/solo12.md has the 300-block figures)."""
    from adaptix.runs.config import load_config
    from adaptix.runs.run import run_to_dir

    result = run_to_dir(load_config(overrides={"plant": "solo12", "blocks": 40, "seed": 1}), tmp_path / "run")
    assert [p["name"] for p in result.summary["parameters"]] == [
        "stride_angle", "knee_stiffness", "knee_rest_angle", "step_height"]
    costs = [row.cost for row in result.rows if row.valid]
    assert len(costs) == 40
    assert np.mean(costs[-10:]) < 0.9 * costs[0]


def test_a_block_that_does_not_walk_is_invalid_not_a_huge_cot():
    gait = TrotGait()
    p = Solo12Plant({"cost_noise_std": 0.0, "min_forward_velocity_m_s": 2.0})  # no trot here is that fast
    p.reset(0)
    record = p.run_block(gait, initial_values(p, gait), 2)
    assert not record.valid and "did not walk" in record.invalid_reason
