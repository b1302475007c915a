"""Trot (and bound/pace) hip targets: antiphase pairs, amplitude r, period 4 r / omega."""

import math

import numpy as np
import pytest

from adaptix.plant import LegLayout
from adaptix_gaits.footfall import QUADRUPED_LEGS
from adaptix_gaits.gallop import GallopGait
from adaptix_gaits.plugin import adaptix_gaits
from adaptix_gaits.trot import TrotGait as _TrotGait
from adaptix_gaits.two_beat import BoundGait as _BoundGait, PaceGait as _PaceGait

R = math.radians(15.0)
VALUES = {"stride_angle": R}
LEGS = LegLayout(QUADRUPED_LEGS, ("hip",))  # a 3D quadruped's legs: every gait fits


def fitted(cls):
    """The gait class, fitted at construction to a plant with LEGS (leg order FL, FR, HL, HR)."""
    def build(settings=None):
        gait = cls(settings)
        gait.fit(LEGS)
        return gait
    return build


TrotGait, BoundGait, PaceGait = fitted(_TrotGait), fitted(_BoundGait), fitted(_PaceGait)


def sampled(gait, values=VALUES, n=4001):
    period = gait.stride_period_s(values)
    t = np.linspace(0.0, period, n)
    return t, np.array([gait.targets(ti, values) for ti in t])


def test_period_follows_from_r_and_omega():
    gait = TrotGait({"hip_angular_velocity_deg_s": 105.0})
    assert gait.stride_period_s(VALUES) == pytest.approx(4 * R / math.radians(105.0))
    gait.update_settings(hip_angular_velocity_deg_s=140.0)
    assert gait.stride_period_s(VALUES) == pytest.approx(4 * R / math.radians(140.0))


def test_amplitude_is_the_stride_angle_and_mean_speed_is_omega():
    gait = TrotGait({"hip_angular_velocity_deg_s": 105.0})
    t, q = sampled(gait)
    assert np.abs(q).max() == pytest.approx(R, rel=1e-6)
    assert q.max(axis=0) == pytest.approx([R] * 4, rel=1e-4)
    assert q.min(axis=0) == pytest.approx([-R] * 4, rel=1e-4)
    # mean |d theta/dt| over a stride is omega: 4 r swept per period
    swept = np.abs(np.diff(q, axis=0)).sum(axis=0)
    assert swept == pytest.approx([4 * R] * 4, rel=1e-4)


def test_trot_diagonals_in_antiphase():
    gait = TrotGait()
    _, q = sampled(gait)
    fl, fr, hl, hr = q.T
    np.testing.assert_allclose(fl, hr, atol=1e-12)  # diagonal pair 1
    np.testing.assert_allclose(fr, hl, atol=1e-12)  # diagonal pair 2
    np.testing.assert_allclose(fl, -fr, atol=1e-9)  # pairs half a period apart
    period = gait.stride_period_s(VALUES)
    np.testing.assert_allclose(gait.targets(0.3 * period, VALUES)[0], gait.targets(0.8 * period, VALUES)[1], atol=1e-12)


def test_stance_sweeps_backward_from_minus_r():
    gait = TrotGait()
    period = gait.stride_period_s(VALUES)
    assert gait.targets(0.0, VALUES)[0] == pytest.approx(-R)
    assert gait.targets(0.5 * period, VALUES)[0] == pytest.approx(R)
    assert gait.target_velocities(0.25 * period, VALUES)[0] > 0  # stance: foot moves back
    assert not gait.swing_mask(0.25 * period, VALUES)[0]
    assert gait.swing_mask(0.75 * period, VALUES)[0]


def test_analytic_velocities_match_finite_differences():
    gait = TrotGait()
    period = gait.stride_period_s(VALUES)
    for t in np.linspace(0.01, 0.99, 23) * period:
        h = 1e-6
        numeric = (gait.targets(t + h, VALUES) - gait.targets(t - h, VALUES)) / (2 * h)
        np.testing.assert_allclose(gait.target_velocities(t, VALUES), numeric, rtol=1e-4, atol=1e-6)


def test_sharp_triangle_without_rounding():
    gait = TrotGait({"turnaround_rounding": 0.0, "hip_angular_velocity_deg_s": 105.0})
    period = gait.stride_period_s(VALUES)
    speed = np.abs(gait.target_velocities(0.1 * period, VALUES))
    np.testing.assert_allclose(speed, math.radians(105.0), rtol=1e-9)
    assert gait.targets(0.25 * period, VALUES)[0] == pytest.approx(0.0, abs=1e-12)


def test_stride_angle_spec_and_registration():
    gait = TrotGait()
    (spec,) = gait.parameters()
    assert (spec.name, spec.initial, spec.lower, spec.upper, spec.step, spec.saturation) == (
        "stride_angle", 12.0, 10.0, 25.0, 0.3, 25.0)
    assert spec.si_per_unit == pytest.approx(math.pi / 180)
    assert _TrotGait.default_adapted == ("stride_angle",)
    registry = adaptix_gaits()
    assert registry["trot"] is _TrotGait and registry["bound"] is _BoundGait and registry["pace"] is _PaceGait
    assert registry["gallop"] is GallopGait


@pytest.mark.parametrize("cls, same, opposite", [(BoundGait, (0, 1), (0, 2)), (PaceGait, (0, 2), (0, 1))])
def test_other_two_beat_gaits_pair_legs(cls, same, opposite):
    _, q = sampled(cls({"duty_factor": 0.5}))  # the pace's default double support (0.567) is not antisymmetric
    np.testing.assert_allclose(q[:, same[0]], q[:, same[1]], atol=1e-12)
    np.testing.assert_allclose(q[:, opposite[0]], -q[:, opposite[1]], atol=1e-9)


def test_unknown_setting_is_rejected():
    with pytest.raises(Exception):
        TrotGait({"hip_speed": 3})
