"""BlockRecord.uniformly_sampled: the time axis the simulated plants derive from their sample period."""

import numpy as np
import pytest

from adaptix.records import BlockRecord


def test_a_uniformly_sampled_block_derives_its_time_axis_speed_and_stride_starts():
    current = np.ones((4, 2))
    rec = BlockRecord.uniformly_sampled(start_time_s=1.0, sample_period_s=0.5, motor_current_a=current,
                                        joint_velocity_rad_s=2 * current, forward_distance_m=3.0,
                                        stride_period_s=0.8, n_strides=3, total_mass_kg=11.0)
    np.testing.assert_array_equal(rec.time_s, [1.5, 2.0, 2.5, 3.0])  # each sample ends its period
    np.testing.assert_array_equal(rec.sample_period_s, [0.5] * 4)
    assert rec.duration_s == 2.0 and rec.mean_forward_velocity_m_s == pytest.approx(1.5)
    np.testing.assert_allclose(rec.stride_start_s, [1.0, 1.8, 2.6])
    assert rec.total_mass_kg == 11.0 and rec.valid and rec.joint_velocity_rad_s is not None


def test_motor_constants_of_a_description_or_a_message():
    from adaptix.records import MotorConstants
    from adaptix.rt.protocol import MotorConstantsMessage
    from adaptix_uped.description import load_description

    motor = load_description().motor
    constants = MotorConstants.of(motor)
    assert constants == MotorConstants(motor.resistance_ohm, motor.torque_constant_nm_per_a, motor.gear_ratio)
    message = MotorConstantsMessage.model_validate(constants, from_attributes=True)  # what a target sends
    assert MotorConstants.of(message) == constants
