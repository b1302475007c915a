"""adaptix.sim.gait_sampling: a gait's targets, rates and swing flags at a plant's samples (one swing
fallback for every simulated plant), and the swing intervals in them."""

import numpy as np

from adaptix.plant import Gait
from adaptix.sim.gait_sampling import per_sample, sample_gait, swing_intervals

PERIOD_S = 0.5


class SineGait(Gait):
    """Two hips sweeping +-0.2 rad in antiphase; a leg swings while its target decreases."""

    def parameters(self):
        return []

    def stride_period_s(self, values_si):
        return PERIOD_S

    def targets(self, t_s, values_si):
        phase = 2.0 * np.pi * np.asarray(t_s) / PERIOD_S
        return 0.2 * np.sin(phase + np.array([0.0, np.pi]))

    def target_velocities(self, t_s, values_si):
        phase = 2.0 * np.pi * np.asarray(t_s) / PERIOD_S
        return 0.2 * 2.0 * np.pi / PERIOD_S * np.cos(phase + np.array([0.0, np.pi]))


class MaskedSineGait(SineGait):
    """The same, saying which legs swing: the first half of each leg's stride."""

    def swing_mask(self, t_s, values_si):
        phase = (np.asarray(t_s) / PERIOD_S + np.array([0.0, 0.5])) % 1.0
        return phase < 0.5


class ScalarSineGait(MaskedSineGait):
    """The masked gait one time at a time (a gait that does not broadcast over a column of times)."""

    def targets(self, t_s, values_si):
        return super().targets(float(t_s), values_si)

    def target_velocities(self, t_s, values_si):
        return super().target_velocities(float(t_s), values_si)

    def swing_mask(self, t_s, values_si):
        return super().swing_mask(float(t_s), values_si)


T = 0.001 * np.arange(1000)


def test_a_gait_without_a_swing_mask_swings_the_legs_whose_target_decreases():
    samples = sample_gait(SineGait(), {}, T)
    assert samples.targets.shape == samples.velocities.shape == samples.swing.shape == (1000, 2)
    assert samples.swing.dtype == bool
    np.testing.assert_array_equal(samples.swing, samples.velocities < 0)
    np.testing.assert_array_equal(samples.swing[:, 0], ~samples.swing[:, 1])


def test_a_gait_with_a_mask_is_taken_at_its_word():
    samples = sample_gait(MaskedSineGait(), {}, T)
    np.testing.assert_array_equal(samples.swing[:, 0], (T / PERIOD_S) % 1.0 < 0.5)
    assert not np.array_equal(samples.swing, samples.velocities < 0)


def test_a_gait_that_does_not_broadcast_is_asked_time_by_time():
    broadcast, one_by_one = sample_gait(MaskedSineGait(), {}, T), sample_gait(ScalarSineGait(), {}, T)
    for name in ("targets", "velocities", "swing"):
        np.testing.assert_array_equal(getattr(one_by_one, name), getattr(broadcast, name))
    assert per_sample(Gait.swing_mask.__get__(SineGait()), T, {}) is None


def test_swing_intervals_are_the_runs_of_swing_samples():
    swing = np.array([[0, 1], [1, 1], [1, 0], [0, 0], [1, 1]], dtype=bool)
    assert swing_intervals(swing, 0) == [(1, 3), (4, 5)]
    assert swing_intervals(swing, 1) == [(0, 2), (4, 5)]
    assert swing_intervals(np.zeros((3, 1), dtype=bool), 0) == []
