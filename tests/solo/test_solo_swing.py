"""Solo-12's gait sampling is the core's (adaptix.sim.gait_sampling): a gait without a swing mask
swings a leg whose hip sweep decreases; and its compiled kernel is the interpreted one, bit for bit."""

import numpy as np
import pytest

pytest.importorskip("adaptix_solo")

from adaptix.plant import Gait  # noqa: E402
from adaptix_gaits.two_beat import TrotGait  # noqa: E402
from adaptix_solo import kernel  # noqa: E402
from adaptix_solo.plant import Solo12Plant  # noqa: E402


class TrotWithoutMask(TrotGait):
    """The trot's sweeps, saying nothing of its swing phases (the base Gait's swing_mask: None)."""

    def swing_mask(self, t_s, values_si):
        return Gait.swing_mask(self, t_s, values_si)


def initial_values(plant, gait):
    return {s.name: s.initial * s.si_per_unit for s in [*plant.parameters(), *gait.parameters()]}


@pytest.fixture(scope="module")
def plant():
    p = Solo12Plant({"cost_noise_std": 0.0, "settle_time_s": 0.05})
    yield p
    p.close()


def test_a_gait_without_a_swing_mask_swings_the_legs_whose_sweep_decreases(plant):
    gait = TrotWithoutMask()
    values = initial_values(plant, gait)
    targets, _, swing, _, sweep_velocity = plant.joint_targets(gait, values, 1000)
    np.testing.assert_array_equal(swing, sweep_velocity < 0)
    assert 0.3 < swing.mean() < 0.7  # a trot swings each leg about half the stride
    # the swing legs lift their feet: the knee flexes beyond its stance flexion only in swing
    lifted = np.abs(targets[:, 2::3]) > values["knee_rest_angle"] + 1e-9
    assert lifted.any() and not (lifted & ~swing).any()
    # the trot's own mask says the same as the sweep's direction, up to the samples at the reversals
    _, _, masked, _, _ = plant.joint_targets(TrotGait(), values, 1000)
    assert np.mean(masked == swing) > 0.98


def test_the_compiled_kernel_gives_the_interpreted_kernels_numbers(monkeypatch):
    def walk():
        p = Solo12Plant({"cost_noise_std": 0.0, "settle_time_s": 0.02, "warmup_strides": 0})
        gait = TrotGait()
        record = p.run_block(gait, initial_values(p, gait), 1)
        q = p.skeleton.getPositions().copy()
        p.close()
        return record, q

    compiled, q_compiled = walk()
    monkeypatch.setattr(kernel, "step", kernel.interpreted_step)
    monkeypatch.setattr(kernel, "end_of_sample", kernel.interpreted_end_of_sample)
    python, q_python = walk()
    assert compiled.valid and python.valid
    np.testing.assert_array_equal(compiled.motor_current_a, python.motor_current_a)
    np.testing.assert_array_equal(compiled.joint_velocity_rad_s, python.joint_velocity_rad_s)
    np.testing.assert_array_equal(q_compiled, q_python)
    assert compiled.forward_distance_m == python.forward_distance_m
