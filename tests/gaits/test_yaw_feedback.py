"""The trunk-attitude PD's yaw terms (plugins/gaits/attitude.py): front and hind abductions in opposition."""

import math

import pytest

from adaptix_gaits.attitude import AttitudeFeedback


def test_a_trunk_turned_left_gets_its_front_feet_pushed_left_and_its_hind_feet_right():
    feedback = AttitudeFeedback(0.0, 0.0, 0.0, 0.0, yaw_gain=0.3, yaw_rate_gain=0.03)
    # positive yaw = turned left; the offset is the front legs' HAA (positive = foot left), the hind legs get -it
    assert feedback.yaw_offset(math.radians(10.0), 0.0) == pytest.approx(0.3 * math.radians(10.0))
    assert feedback.yaw_offset(0.0, -0.5) == pytest.approx(-0.015)  # turning right: damped the other way
    assert feedback.stance_offsets(0.0, 0.0, 0.0, 0.0) == (0.0, 0.0)  # yaw leaves roll and pitch alone


def test_only_a_yaw_gain_steers():
    assert not AttitudeFeedback(4.0, 0.2, 3.0, 0.06).steers  # the plant's heading loop stays on
    assert AttitudeFeedback(0.0, 0.0, 0.0, 0.0, yaw_rate_gain=0.03).steers
    only_yaw = AttitudeFeedback.from_values({"yaw_feedback_gain": 0.3})
    assert only_yaw is not None and only_yaw.steers and only_yaw.yaw_gain == 0.3
    assert AttitudeFeedback.from_values({"yaw_feedback_gain": 0.0, "roll_feedback_gain": 0.0}) is None
