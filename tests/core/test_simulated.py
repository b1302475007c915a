"""adaptix.sim.simulated.SimulatedPlant: the block skeleton UPed and Solo-12 share, on a stand-in robot."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from adaptix.sim.ground import GroundSettings
from adaptix.plant import Gait
from adaptix.records import MotorConstants
from adaptix.sim.simulated import SimulatedPlant


class Settings(GroundSettings):
    warmup_strides: int = 2
    cost_noise_std: float = 0.0


class HalfSecondStrideGait(Gait):
    def parameters(self):
        return []

    def stride_period_s(self, values_si):
        return 0.5

    def targets(self, t_s, values_si):
        return np.zeros(1)


class Walker(SimulatedPlant):
    """Walks 0.3 m/s along x; sinks (falls) when told to, or stands still."""

    Settings = Settings

    def __init__(self, settings=None, speed_m_s=0.3, fall_in=None):
        super().__init__(settings)
        self.model = SimpleNamespace(total_mass_kg=2.0)
        self.speed_m_s, self.fall_in, self.walks = speed_m_s, fall_in, []

    controller_period_s = 0.01

    def parameters(self):
        return []

    def reset(self, seed):
        self._noise_rng = np.random.default_rng(seed)
        self._fallen, self._needs_warmup, self.time_s, self.x_m = "", True, 0.0, 0.0

    def motor_constants(self):
        return MotorConstants(1.0, 0.01, 10.0)

    def forward_position_m(self):
        return self.x_m

    def _advance(self, n, kind):
        self.walks.append((kind, n))
        if self.fall_in == kind:
            self._fallen = "sank"
        self.time_s += n * self.controller_period_s
        self.x_m += self.speed_m_s * n * self.controller_period_s

    def _walk_warmup(self, gait, values_si, n_samples, ramp, block):
        self.ramp = ramp
        self._advance(n_samples, "warmup")

    def _walk_counted(self, gait, values_si, n_samples, block):
        self._advance(n_samples, "counted")
        return n_samples

    def _block_signals(self, walked, stride_period_s):
        return np.ones((walked, 1)), np.full((walked, 1), 2.0), {"samples": walked}

    def _not_walking(self, distance_m, duration_s):
        return "stood still" if distance_m / duration_s < 0.1 else ""


def test_the_first_block_walks_the_ramped_warm_up_then_the_counted_strides():
    plant = Walker({"slope_deg": 6.0})
    plant.reset(0)
    first = plant.run_block(HalfSecondStrideGait(), {}, n_strides=3)
    assert plant.walks == [("warmup", 100), ("counted", 150)]  # 2 and 3 strides of 0.5 s at 10 ms
    assert plant.ramp[0, 0] == 0.0 and plant.ramp[25, 0] == pytest.approx(0.5) and plant.ramp[60:].min() == 1.0
    assert first.valid and first.extras == {"samples": 150}
    # the distance is along the mean slope
    assert first.forward_distance_m == pytest.approx(0.3 * 1.5 / math.cos(math.radians(6.0)))
    plant.run_block(HalfSecondStrideGait(), {}, n_strides=1)
    assert plant.walks[-1] == ("counted", 50)  # no second warm-up


def test_falls_stillness_and_a_robot_that_is_down_give_invalid_blocks():
    fell = Walker(fall_in="warmup")
    fell.reset(0)
    assert fell.run_block(HalfSecondStrideGait(), {}).invalid_reason == "fell during warm-up: sank"
    assert fell.run_block(HalfSecondStrideGait(), {}).invalid_reason == "robot is down (sank); reset it"
    still = Walker(speed_m_s=0.0)
    still.reset(0)
    assert still.run_block(HalfSecondStrideGait(), {}).invalid_reason == "stood still"
    with pytest.raises(ValueError, match="Walker needs a gait"):
        still.run_block(None, {})


def test_the_noise_is_drawn_once_per_block_from_the_plants_generator():
    plant = Walker({"cost_noise_std": 0.005})
    plant.reset(3)
    noises = [plant.run_block(HalfSecondStrideGait(), {}).cost_noise for _ in range(3)]
    assert noises == list(np.random.default_rng(3).normal(0.0, 0.005, size=3))
