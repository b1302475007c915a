"""Solo-12's fore/hind knee rest-angle split (``knee_rest_angle_asymmetry``): kappa (1 - b) on the
front knees, kappa (1 + b) on the hind knees, each pair's swing still lifting its foot by the step
height; b = 0 is the symmetric stance, to the bit."""

import math

import numpy as np
import pytest

pytest.importorskip("adaptix_solo")

from adaptix_gaits.two_beat import TrotGait  # noqa: E402
from adaptix_solo.joint_targets import knee_flexions_rad, stance_pose  # noqa: E402
from adaptix_solo.plant import Solo12Plant  # noqa: E402


@pytest.fixture(scope="module")
def plant():
    p = Solo12Plant({"cost_noise_std": 0.0, "settle_time_s": 0.05})
    yield p
    p.close()


def values_of(plant, gait, **working):
    specs = {s.name: s for s in [*plant.parameters(), *gait.parameters()]}
    values = {name: s.initial * s.si_per_unit for name, s in specs.items()}
    values.update({name: v * specs[name].si_per_unit for name, v in working.items()})
    return values


def test_the_declared_split_is_symmetric_by_default(plant):
    spec = {s.name: s for s in plant.parameters()}["knee_rest_angle_asymmetry"]
    assert (spec.initial, spec.lower, spec.upper, spec.unit) == (0.0, -0.5, 0.5, "1")
    kappa = math.radians(40.0)
    np.testing.assert_array_equal(knee_flexions_rad({"knee_rest_angle": kappa}), [kappa] * 4)
    np.testing.assert_array_equal(stance_pose(kappa), stance_pose(np.full(4, kappa)))


def test_zero_split_gives_the_symmetric_targets_bit_for_bit(plant):
    gait = TrotGait()
    values = values_of(plant, gait, knee_rest_angle=40.0)
    without = {k: v for k, v in values.items() if k != "knee_rest_angle_asymmetry"}
    for a, b in zip(plant.joint_targets(gait, values, 600), plant.joint_targets(gait, without, 600)):
        np.testing.assert_array_equal(a, b)


def test_front_and_hind_knees_rest_at_their_split_and_lift_by_the_step_height(plant):
    gait = TrotGait()
    values = values_of(plant, gait, knee_rest_angle=40.0, knee_rest_angle_asymmetry=0.2, step_height=4.0)
    targets, _, swing, sweep, _ = plant.joint_targets(gait, values, 1500)
    knee = np.abs(targets[:, 2::3])
    expected = np.radians([32.0, 32.0, 48.0, 48.0])  # 40 deg x (1 -+ 0.2): front_left/right, hind_left/right
    for leg in range(4):
        stance = ~swing[:, leg]
        assert stance.any() and swing[:, leg].any()
        np.testing.assert_allclose(knee[stance, leg], expected[leg], rtol=0, atol=1e-12)
        # the hip holds the foot below the HFE axis: -kappa/2 of the leg's own flexion, plus the sweep
        hip = targets[stance, 3 * leg + 1] - sweep[stance, leg]
        np.testing.assert_allclose(np.abs(hip), expected[leg] / 2.0, rtol=0, atol=1e-12)
        # equal segments l: the foot sits 2 l cos(kappa/2) below the hip, so the peak swing flexion lifts it by h
        l = plant.segment_length_m
        lift = 2.0 * l * (math.cos(expected[leg] / 2.0) - np.cos(knee[swing[:, leg], leg] / 2.0))
        assert lift.max() == pytest.approx(0.04, abs=2e-4)  # the sampled sine's peak, 1 ms from mid-swing
