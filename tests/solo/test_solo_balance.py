"""Solo-12 with the trunk-attitude PD (plugins/gaits/attitude.py): the plant's attitude and a pace that balances."""

import math

import numpy as np
import pytest

pytest.importorskip("adaptix_solo")

from adaptix_gaits.two_beat import BoundGait, PaceGait  # noqa: E402
from adaptix_solo.plant import Solo12Plant, trunk_attitude  # noqa: E402


def _rotation_y(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rotation_z(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def test_trunk_attitude_pitch_nose_down_and_rates_in_the_heading_frame():
    # a trunk turned 90 deg left, then pitched 0.1 rad about its own y axis (nose down)
    rotation = _rotation_z(math.pi / 2) @ _rotation_y(0.1)
    roll, pitch, roll_rate, pitch_rate = trunk_attitude(rotation, np.array([0.0, 0.3, 0.0]))
    assert pitch == pytest.approx(0.1) and roll == pytest.approx(0.0, abs=1e-12)
    # the world's +y is the heading's +x when facing +y: a roll rate
    assert roll_rate == pytest.approx(0.3) and pitch_rate == pytest.approx(0.0, abs=1e-12)


def _pace_velocity(values_si):
    # the ideal drive, on which docs/solo12.md's "Gaits that balance" was measured (with the datasheet
    # drive, the default since, the open-loop pace of seed 0 walks forward at 0.12 m/s)
    plant = Solo12Plant({"cost_noise_std": 0.0, "min_forward_velocity_m_s": None, "ideal_drive": True})
    plant.reset(0)
    gait = PaceGait({"hip_angular_velocity_deg_s": 210.0, "duty_factor": 0.5})  # the pace before its double support
    record = plant.run_block(gait, values_si, 5)
    assert record.valid
    return record.mean_forward_velocity_m_s


def test_pace_at_210_deg_s_walks_forward_with_its_attitude_feedback():
    plant = Solo12Plant()
    values = {p.name: p.initial * p.si_per_unit for p in plant.parameters() + PaceGait().parameters()}
    values.update(roll_feedback_gain=4.0, roll_rate_feedback_gain=0.2, pitch_feedback_gain=3.0,
                  pitch_rate_feedback_gain=0.06)  # its gains then (SI)
    open_loop = dict(values, roll_feedback_gain=0.0, roll_rate_feedback_gain=0.0, pitch_feedback_gain=0.0,
                     pitch_rate_feedback_gain=0.0)
    balanced = _pace_velocity(values)
    assert balanced > 0.15  # measured 0.49 m/s
    assert _pace_velocity(open_loop) < 0.0  # open loop it walks backward (measured -0.2 m/s)


def _datasheet_drive_velocity(omega_deg_s, gait_settings, gains, gait_class=BoundGait):
    """The gait's forward speed (m/s) on the datasheet drive, seed 1, the block after one to walk in
    (gains in working units over the declared ones)."""
    plant = Solo12Plant({"cost_noise_std": 0.0, "min_forward_velocity_m_s": None})
    gait = gait_class({"hip_angular_velocity_deg_s": omega_deg_s, **gait_settings})
    specs = plant.parameters() + gait.parameters()
    values = {p.name: gains.get(p.name, p.initial) * p.si_per_unit for p in specs}
    plant.reset(1)
    records = [plant.run_block(gait, values, 5) for _ in range(2)]
    assert all(r.valid for r in records)
    return records[-1].mean_forward_velocity_m_s


IDEAL_DRIVE_BOUND = {"roll_feedback_gain": 0.0, "roll_rate_feedback_gain": 0.0, "pitch_feedback_gain": 0.7,
                     "pitch_rate_feedback_gain": 30.0}


def test_bound_at_210_deg_s_walks_forward_with_its_datasheet_drive_gains():
    # docs/solo12.md "Gaits that balance": the default walks forward in 10 of 10 seeds, the ideal drive's
    # pitch PD in 2 of 10
    default = _datasheet_drive_velocity(210.0, {}, {})
    assert default > 0.2  # measured 0.30 m/s
    assert _datasheet_drive_velocity(210.0, {}, IDEAL_DRIVE_BOUND) < default - 0.1  # measured 0.14 m/s


def test_bound_at_105_deg_s_walks_forward_with_double_support():
    # duty factor 0.68: all four feet down for 0.18 of a stride at each pair's touchdown; at duty 0.5 it
    # walks backward
    double_support = {"roll_feedback_gain": 3.9, "roll_rate_feedback_gain": 190.0, "pitch_feedback_gain": 0.0,
                      "pitch_rate_feedback_gain": 50.0}
    assert _datasheet_drive_velocity(105.0, {"duty_factor": 0.68}, double_support) > 0.2  # measured 0.27 m/s
    assert _datasheet_drive_velocity(105.0, {}, double_support) < 0.1  # measured -0.27 m/s


def test_pace_at_105_deg_s_walks_forward_with_double_support():
    # docs/solo12.md: duty factor 0.567 and the pace's roll and pitch gains walk forward in 10 of 10 seeds at
    # 105 deg/s, steered by the plant's heading loop (the pace's yaw PD off)
    no_yaw = {"yaw_feedback_gain": 0.0, "yaw_rate_feedback_gain": 0.0}
    double_support = _datasheet_drive_velocity(105.0, {}, no_yaw, PaceGait)
    assert double_support > 0.15  # measured 0.20 m/s
    assert _datasheet_drive_velocity(105.0, {"duty_factor": 0.5}, no_yaw, PaceGait) < double_support - 0.05  # 0.10


def test_the_paces_yaw_pd_walks_it_where_the_plants_heading_loop_does_not():
    # at duty 0.5 and 105 deg/s the heading loop's sweep changes leave the pace at 0.10 m/s (the test above);
    # the yaw PD through the abductions (the pace's default, which turns the heading loop off) walks it at 0.20
    assert _datasheet_drive_velocity(105.0, {"duty_factor": 0.5}, {}, PaceGait) > 0.15
