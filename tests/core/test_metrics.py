import numpy as np
import pytest

from adaptix.metrics import ElectricalCoT, ReportedCost, motor_average_power_w
from adaptix.records import BlockRecord, MotorConstants

MOTOR = MotorConstants(resistance_ohm=2.0, torque_constant_nm_per_a=0.05, gear_ratio=10.0)


def record(current, omega, dt, velocity=0.5, mass=8.0, noise=0.0):
    return BlockRecord(time_s=np.cumsum(dt) - dt[0], sample_period_s=np.asarray(dt, float),
                       motor_current_a=np.asarray(current, float), joint_velocity_rad_s=np.asarray(omega, float),
                       mean_forward_velocity_m_s=velocity, total_mass_kg=mass, motor=MOTOR, cost_noise=noise)


def test_eq5_by_hand_two_samples_one_motor():
    # n=0: R I^2 = 2*1 = 2, |w R_G k_t I| = |3*10*0.05*1| = 1.5  -> 3.5 W for 0.1 s
    # n=1: R I^2 = 2*4 = 8, |-1*10*0.05*2| = 1.0             -> 9.0 W for 0.3 s
    rec = record([[1.0], [2.0]], [[3.0], [-1.0]], [0.1, 0.3])
    assert motor_average_power_w(rec) == pytest.approx([(3.5 * 0.1 + 9.0 * 0.3) / 0.4])


def test_eq4_generic_over_motor_count():
    rng = np.random.default_rng(0)
    for motors in (1, 4, 6):
        i = rng.normal(size=(50, motors))
        w = rng.normal(size=(50, motors))
        dt = np.full(50, 1e-3)
        rec = record(i, w, dt, velocity=0.44, mass=8.2)
        expected = sum(
            np.mean(2.0 * i[:, k] ** 2 + np.abs(w[:, k] * 10 * 0.05 * i[:, k])) for k in range(motors)
        ) / (8.2 * 9.80665 * 0.44)
        assert ElectricalCoT().compute(rec) == pytest.approx(expected, rel=1e-12)


def test_evaluate_adds_measurement_noise_and_rejects_invalid():
    rec = record([[1.0]], [[0.0]], [1.0], velocity=1.0, mass=1.0 / 9.80665, noise=0.01)
    assert ElectricalCoT().compute(rec) == pytest.approx(2.0)
    assert ElectricalCoT().evaluate(rec) == pytest.approx(2.01)
    rec.valid, rec.invalid_reason = False, "fell"
    with pytest.raises(ValueError, match="fell"):
        ElectricalCoT().evaluate(rec)


def test_non_positive_velocity_is_an_error():
    with pytest.raises(ValueError, match="velocity"):
        ElectricalCoT().compute(record([[1.0]], [[0.0]], [1.0], velocity=0.0))


def test_reported_cost():
    assert ReportedCost().evaluate(BlockRecord(reported_cost=0.25, cost_noise=-0.01)) == pytest.approx(0.24)
    with pytest.raises(ValueError, match="reported no cost"):
        ReportedCost().compute(BlockRecord())


def test_metric_options_are_a_validated_mapping_like_settings():
    rec = record([[1.0], [2.0]], [[3.0], [-1.0]], [0.1, 0.3], velocity=0.5, mass=8.0)
    power = float(motor_average_power_w(rec).sum())
    assert ElectricalCoT({"gravity_m_s2": 1.62}).compute(rec) == pytest.approx(power / (8.0 * 1.62 * 0.5))
    assert ElectricalCoT(None).gravity_m_s2 == 9.80665
    with pytest.raises(ValueError, match="gravity_m_s2"):
        ElectricalCoT({"gravity_m_s2": 0})

    from adaptix.runs.config import ConfigError, RunConfig
    from adaptix.runs.resolve import resolve

    with pytest.raises(ConfigError, match=r"metric_options.gravity: Extra inputs are not permitted"):
        resolve(RunConfig(plant="landscape", metric="electrical-cot", metric_options={"gravity": 1.62}))
    setup = resolve(RunConfig(plant="landscape", metric="electrical-cot", metric_options={"gravity_m_s2": 3.7}))
    assert setup.metric.gravity_m_s2 == 3.7
    setup.close()
