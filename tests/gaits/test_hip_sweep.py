"""The duty factor of the hip sweep, and the survey of speed and CoT over a grid."""

from __future__ import annotations

import math

import numpy as np
import pytest

from adaptix.parameters import ParameterSpec
from adaptix.plant import LegLayout, Plant
from adaptix.records import BlockRecord, MotorConstants
from adaptix.registry import Entry, Registry, default_registry
from adaptix.runs.config import RunConfig
from adaptix_gaits import survey as survey_module
from adaptix_gaits.footfall import QUADRUPED_LEGS
from adaptix_gaits.two_beat import BoundGait, TrotGait

R = math.radians(15.0)
VALUES = {"stride_angle": R}


@pytest.mark.parametrize("beta", [0.6, 0.8])
def test_duty_factor_stretches_stance_and_keeps_the_mean_hip_speed(beta):
    gait = BoundGait({"duty_factor": beta, "hip_angular_velocity_deg_s": 105.0})
    gait.fit(LegLayout(QUADRUPED_LEGS))
    period = gait.stride_period_s(VALUES)
    assert period == pytest.approx(4 * R / math.radians(105.0))  # unchanged by the duty factor
    t = np.linspace(0.0, period, 20001)[:, None]
    q = gait.targets(t, VALUES)
    swing = gait.swing_mask(t, VALUES)
    assert swing[:, 0].mean() == pytest.approx(1 - beta, abs=1e-3)
    # stance sweeps -r -> +r over beta of the stride, swing returns in the rest
    assert q[0, 0] == pytest.approx(-R)
    k = int(round(beta * 20000))
    assert q[k, 0] == pytest.approx(R, rel=1e-6)
    assert np.abs(np.diff(q[:, 0])).sum() == pytest.approx(4 * R, rel=1e-4)
    # analytic velocities match the targets' finite differences
    dt = float(t[1, 0] - t[0, 0])
    numeric = np.gradient(q[:, 0], dt)
    np.testing.assert_allclose(gait.target_velocities(t, VALUES)[5:-5, 0], numeric[5:-5], atol=2e-3 * np.abs(numeric).max())


def test_duty_factor_half_is_the_plain_triangle_bit_for_bit():
    plain, explicit = TrotGait(), TrotGait({"duty_factor": 0.5})
    for g in (plain, explicit):
        g.fit(LegLayout(QUADRUPED_LEGS))
    t = np.linspace(0.0, 1.0, 101)[:, None]
    phases = plain.leg_phases(t, VALUES)
    a = 1 - plain.settings.turnaround_rounding
    np.testing.assert_array_equal(explicit.targets(t, VALUES), R * (-np.arcsin(a * np.cos(2 * np.pi * phases)) / math.asin(a)))


class Backward(Plant):
    """Walks backward at stride angles up to 15 deg and forward above, at ``gain`` x 0.1 m/s."""

    legs = LegLayout(QUADRUPED_LEGS)

    def parameters(self):
        return [ParameterSpec(name="gain", initial=1.0, lower=0.5, upper=2.0, unit="1", step=0.1)]

    def reset(self, seed):
        pass

    def run_block(self, gait, values_si, n_strides=5):
        speed = values_si["gain"] * (0.1 if values_si["stride_angle"] > math.radians(15) else -0.1)
        n = 100
        return BlockRecord(time_s=np.arange(1, n + 1) * 0.01, sample_period_s=np.full(n, 0.01),
                           motor_current_a=np.ones((n, 4)), joint_velocity_rad_s=np.ones((n, 4)),
                           forward_distance_m=speed, mean_forward_velocity_m_s=speed,
                           stride_start_s=np.zeros(1), total_mass_kg=10.0,
                           motor=MotorConstants(resistance_ohm=1.0, torque_constant_nm_per_a=0.1, gear_ratio=10.0))


def test_survey_reports_backward_walking_as_velocity_and_no_cot(monkeypatch):
    reg = Registry()
    for kind in ("gaits", "metrics", "adapters"):
        for entry in default_registry().entries[kind].values():
            reg.add(entry)
    reg.add(Entry("plants", "backward", Backward, "test", "test"))
    real_resolve = survey_module.resolve
    monkeypatch.setattr(survey_module, "resolve", lambda config, **kw: real_resolve(config, reg, **kw))
    rows, columns = ("stride_angle", [10.0, 20.0]), ("gain", [1.0, 2.0])
    config = RunConfig(plant="backward", gait="trot", adapt=["stride_angle", "gain"])
    results = survey_module.survey(config, rows, columns, seeds=(0,), blocks=1)
    assert results[(10.0, 2.0)]["velocity_m_s"] == pytest.approx(-0.2)
    assert math.isnan(results[(10.0, 2.0)]["cot"])
    assert results[(20.0, 1.0)]["velocity_m_s"] == pytest.approx(0.1)
    assert results[(20.0, 1.0)]["cot"] == pytest.approx(2 * results[(20.0, 2.0)]["cot"])  # CoT ~ 1 / speed
    table = survey_module.markdown(results, rows, columns, "cot").splitlines()
    assert table[2] == "| 10 | - | - |" and table[3].startswith("| 20 | ")


def test_survey_settings_use_the_run_commands_key_value_grammar():
    assert survey_module._pairs(["duty_factor=0.8", "uneven=false", "swing_valve=vent"], "--gait-set") == {
        "duty_factor": 0.8, "uneven": False, "swing_valve": "vent"}
    with pytest.raises(SystemExit, match=r"--plant-set 'slope_deg': expected KEY=VALUE"):
        survey_module._pairs(["slope_deg"], "--plant-set")
