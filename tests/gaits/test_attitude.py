"""The trunk-attitude PD of plugins/gaits/attitude.py: its signs, its off state, its declared gains."""

import math

import pytest

from adaptix_gaits.attitude import ATTITUDE_GAINS, AttitudeFeedback
from adaptix_gaits.gallop import GallopGait
from adaptix_gaits.trot import TrotGait
from adaptix_gaits.two_beat import BoundGait, PaceGait


def _values(gait):
    return {p.name: p.initial * p.si_per_unit for p in gait.parameters()}


def test_nose_down_pitch_pushes_the_feet_backward():
    feedback = AttitudeFeedback(roll_gain=0.0, roll_rate_gain=0.0, pitch_gain=1.5, pitch_rate_gain=0.02)
    abduction, hip = feedback.stance_offsets(0.0, math.radians(5.0), 0.0, 0.0)
    # positive pitch = nose down; positive HFE = foot backward, whose reaction lifts the nose
    assert abduction == 0.0
    assert hip == pytest.approx(1.5 * math.radians(5.0))
    _, hip_rising = feedback.stance_offsets(0.0, 0.0, 0.0, -1.0)  # nose coming up: damped
    assert hip_rising == pytest.approx(-0.02)


def test_left_side_up_roll_swings_the_feet_left():
    feedback = AttitudeFeedback(roll_gain=3.0, roll_rate_gain=0.08, pitch_gain=0.0, pitch_rate_gain=0.0)
    abduction, hip = feedback.stance_offsets(math.radians(2.0), 0.0, 0.5, 0.0)
    assert hip == 0.0
    assert abduction == pytest.approx(3.0 * math.radians(2.0) + 0.08 * 0.5)


def test_gains_zero_is_no_feedback():
    trot = TrotGait({"attitude_feedback": True})
    assert trot.attitude_feedback(_values(trot)) is None  # declared at 0: the plant leaves the targets alone
    assert AttitudeFeedback.from_values({"stride_angle": 0.2}) is None
    pace = PaceGait({"attitude_feedback": False})
    assert [p.name for p in pace.parameters()] == ["stride_angle"]
    assert pace.attitude_feedback({**_values(PaceGait()), **_values(pace)}) is None  # off: gains ignored


def test_the_trot_and_the_gallop_declare_no_gains_unless_asked():
    assert [p.name for p in TrotGait().parameters()] == ["stride_angle"]
    assert [p.name for p in GallopGait().parameters()] == ["stride_angle"]
    assert GallopGait().parameters()[0].initial == GallopGait.initial_stride_angle_deg


def test_the_gains_are_declared_with_units():
    gaits = (TrotGait({"attitude_feedback": True}), PaceGait(), BoundGait(), GallopGait({"attitude_feedback": True}))
    for gait in gaits:
        specs = {p.name: p for p in gait.parameters()}
        for name, (unit, si_per_unit, upper, _, _) in ATTITUDE_GAINS.items():
            assert specs[name].unit == unit and specs[name].si_per_unit == si_per_unit
            assert specs[name].lower == 0.0 and specs[name].upper == upper
            assert specs[name].description
    assert all(p.initial == 0.0 for p in gaits[0].parameters() if p.name in ATTITUDE_GAINS)
    pace = PaceGait().attitude_feedback(_values(PaceGait()))
    assert (pace.roll_gain, pace.pitch_gain) == (4.11, 0.66)
    assert (pace.roll_rate_gain, pace.pitch_rate_gain) == pytest.approx((0.1822, 0.0515))  # ms in the working unit
    assert PaceGait().duty_factor == 0.567 and BoundGait().duty_factor == 0.5  # the pace's double support
    bound = BoundGait().attitude_feedback(_values(BoundGait()))
    assert (bound.roll_gain, bound.pitch_gain) == (0.38, 0.28)
    assert (bound.roll_rate_gain, bound.pitch_rate_gain) == pytest.approx((0.0035, 0.0563))
