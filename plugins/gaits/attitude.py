"""Trunk-attitude feedback: a roll, pitch and yaw PD into the legs' abduction and hip targets.

An open-loop hip sweep cannot hold a 3-D trunk level with two feet down on one side
(pace) or at one end (bound, gallop): gravity tips the trunk toward the swinging pair,
whose feet then land in their swing. The first remedy of legged controllers is a PD on
the trunk's attitude acting through the stance legs: a stance foot is fixed on the
ground, so a torque of the leg's joint on the leg is a torque of the opposite sign on
the trunk.

Angles (the plant's trunk frame, DART's world axes x forward, y left, z up): roll phi
about x, positive = left side up; pitch theta about y, positive = nose down (Z-Y-X
Euler angles of the trunk, yaw removed); their rates in the heading frame (rad/s).

Joint conventions (plugins/gaits, Solo-12's description): the hip (HFE, about y)
positive swings the foot backward; the abduction (HAA, about x) positive swings the
foot to the left. With the foot on the ground, a positive HFE torque pitches the trunk
nose-up and a positive HAA torque rolls it right side up, so the corrective offsets
are

    Delta q_HAA = k_phi phi + d_phi phi_dot          (rad)
    Delta q_HFE = k_theta theta + d_theta theta_dot  (rad)

(a trunk pitched nose-down, theta > 0, gives Delta q_HFE > 0: the stance feet push
backward and the trunk's nose comes up). Solo12Plant adds them to all four legs: on a
stance leg the offset torques the trunk, on a swing leg it places the landing foot (on
the stance legs alone the pace at 105 deg/s still rolled +-14 deg, docs/solo12.md). The joint PD turns an offset into a torque
kp Delta q (Solo-12: kp = 8 N m/rad), so k is rad of joint per rad of trunk and d is
s (rad of joint per rad/s of trunk rate). All gains 0 is no feedback: the targets are
the open-loop ones, bit for bit.

Yaw psi (about z, positive = turned left from the walking direction x) is held through the
abductions too, front and hind in opposition:

    Delta q_HAA += +(k_psi psi + d_psi psi_dot) on the front legs, -(...) on the hind legs  (rad)

(psi clipped at +-YAW_ERROR_LIMIT_RAD). A stance foot pushed left by its HAA pushes its hip right,
so front feet pushed left and hind feet pushed right move the front hips right and the hind hips
left: both turn a trunk that turned left back to the right. Every stance pair of a footfall gait
has a front and a hind foot (pace, trot) or sits off the centre of mass (bound), so the torque acts
in every phase. The plant's own heading loop, which lengthens one side's hip sweeps, pumps the
pace's yaw at 105 deg/s and does not hold it at 210 deg/s (docs/solo12.md, "Why the online runs
abort"); a PD whose yaw gains are not both 0 ``steers``, and Solo12Plant then turns that loop off.

The gaits' initial gains (two_beat.py) are measured choices, not derived ones: on Solo-12's
datasheet drive the bound's come from a seeded CMA-ES at 210 deg/s (examples/solo_balance_search.py);
at 105 deg/s the pace and the bound walk only with a duty factor above 0.5 and gains of their own; the
pace's yaw gains were picked among a few measured by hand, from a standing start and online
(docs/solo12.md, "Gaits that balance").
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import astuple, dataclass

from adaptix.parameters import ParameterSpec

#: name -> (working unit, SI per working unit, upper bound, SPSA step c, what), lower bound 0 for all
ATTITUDE_GAINS: dict[str, tuple[str, float, float, float, str]] = {
    "roll_feedback_gain": ("deg/deg", 1.0, 8.0, 0.1,
                           "k_phi: legs' abduction (HAA) offset per trunk roll"),
    "roll_rate_feedback_gain": ("ms", 1e-3, 300.0, 5.0,
                                "d_phi: legs' abduction (HAA) offset per trunk roll rate "
                                "(deg per deg/s = s; working unit ms)"),
    "pitch_feedback_gain": ("deg/deg", 1.0, 8.0, 0.1,
                            "k_theta: legs' hip (HFE) offset per trunk pitch (nose down positive)"),
    "pitch_rate_feedback_gain": ("ms", 1e-3, 300.0, 5.0,
                                 "d_theta: legs' hip (HFE) offset per trunk pitch rate "
                                 "(deg per deg/s = s; working unit ms)"),
    "yaw_feedback_gain": ("deg/deg", 1.0, 2.0, 0.05,
                          "k_psi: front legs' abduction (HAA) offset per trunk yaw from the walking direction, "
                          "the hind legs' the opposite; non-zero replaces the plant's heading loop"),
    "yaw_rate_feedback_gain": ("ms", 1e-3, 150.0, 2.0,
                               "d_psi: front legs' abduction (HAA) offset per trunk yaw rate, the hind legs' the "
                               "opposite (deg per deg/s = s; working unit ms); non-zero replaces the plant's "
                               "heading loop"),
}


#: the yaw error the yaw PD acts on is clipped here (rad): at the pace's 0.3 deg/deg a 3 deg abduction offset, about
#: what the plant's heading loop gives at most (0.3 of a 12 deg sweep). On Solo-12 at 210 deg/s a clip at 5 deg let
#: the pace turn by 20-25 deg a block online; at 105 deg/s a smaller clip restarts it better (docs/solo12.md)
YAW_ERROR_LIMIT_RAD = math.radians(10.0)


def attitude_parameters(initial: Mapping[str, float]) -> list[ParameterSpec]:
    """The gains as declared parameters, at ``initial`` (working units; a missing name is 0)."""
    return [
        ParameterSpec(name=name, initial=float(initial.get(name, 0.0)), lower=0.0, upper=upper, unit=unit,
                      si_per_unit=si, step=step, saturation=25.0,
                      description=f"{what}; trunk-attitude PD (plugins/gaits/attitude.py), 0 = open loop")
        for name, (unit, si, upper, step, what) in ATTITUDE_GAINS.items()
    ]


@dataclass(frozen=True)
class AttitudeFeedback:
    """The trunk-attitude PD's gains, SI: k (rad/rad) and d (s) for roll, pitch and yaw."""

    roll_gain: float
    roll_rate_gain: float
    pitch_gain: float
    pitch_rate_gain: float
    yaw_gain: float = 0.0
    yaw_rate_gain: float = 0.0

    @classmethod
    def from_values(cls, values_si: Mapping[str, float]) -> AttitudeFeedback | None:
        """The gains among a block's parameter values (SI); None when all are 0 (or absent): no feedback."""
        gains = cls(*(float(values_si.get(name, 0.0)) for name in ATTITUDE_GAINS))
        return gains if any(astuple(gains)) else None

    @property
    def steers(self) -> bool:
        """The PD holds the heading itself (a yaw gain is not 0): the plant's heading loop is then off."""
        return bool(self.yaw_gain or self.yaw_rate_gain)

    def stance_offsets(self, roll_rad: float, pitch_rad: float, roll_rate_rad_s: float,
                       pitch_rate_rad_s: float) -> tuple[float, float]:
        """(Delta q_HAA, Delta q_HFE) (rad) added to the legs' abduction and hip targets."""
        return (self.roll_gain * roll_rad + self.roll_rate_gain * roll_rate_rad_s,
                self.pitch_gain * pitch_rad + self.pitch_rate_gain * pitch_rate_rad_s)

    def yaw_offset(self, yaw_rad: float, yaw_rate_rad_s: float) -> float:
        """Delta q_HAA (rad) added to the front legs' abduction targets and taken from the hind legs'; the yaw
        error is clipped at +-YAW_ERROR_LIMIT_RAD."""
        yaw = min(max(yaw_rad, -YAW_ERROR_LIMIT_RAD), YAW_ERROR_LIMIT_RAD)
        return self.yaw_gain * yaw + self.yaw_rate_gain * yaw_rate_rad_s


__all__ = ["ATTITUDE_GAINS", "AttitudeFeedback", "attitude_parameters"]
