"""Two-beat gaits: two pairs of legs in antiphase (trot, bound, pace)."""

from __future__ import annotations

from collections.abc import Mapping

from pydantic import Field

from .hip_sweep import ATTITUDE_FEEDBACK_SETTING, HipSweepGait, HipSweepSettings

TwoBeatSettings = HipSweepSettings  # the settings' former name


class BalancingSettings(HipSweepSettings):
    """Hip-sweep settings with the trunk-attitude PD on: the pace's and the bound's (two feet down on
    one side or at one end tip a 3-D trunk, docs/solo12.md "Gaits that balance")."""

    attitude_feedback: bool = Field(default=True, description=ATTITUDE_FEEDBACK_SETTING)


class PaceSettings(BalancingSettings):
    """The pace's settings: the balancing ones with double support by default.

    Attributes:
        duty_factor: 0.567: both pairs' feet down together for 2 (0.567 - 0.5) = 0.13 of each stride, in two
            spells at the pairs' touchdowns (the landing pair takes the load before the other lifts off). On
            Solo-12's datasheet drive, with the pace's gains, forward in 10 of 10 seeds at 105 and at 210 deg/s
            (at 1.45 and 1.43 times the trot's CoT); at 0.5 in 3 of 10 at 105 deg/s (docs/solo12.md).
    """

    duty_factor: float = Field(default=0.567, ge=0.2, le=0.8)


class TwoBeatGait(HipSweepGait):
    """Two pairs of legs in antiphase; subclasses name the pair that touches down first."""

    first_pair: tuple[str, str] = ("front_left", "hind_right")

    def footfall(self) -> Mapping[str, float]:
        return {leg: 0.0 if leg in self.first_pair else 0.5 for leg in self.legs_used}


class TrotGait(TwoBeatGait):
    """Trot: diagonal pairs (front_left + hind_right, front_right + hind_left) in antiphase."""

    first_pair = ("front_left", "hind_right")


class BoundGait(TwoBeatGait):
    """Bound: the front pair and the hind pair in antiphase."""

    first_pair = ("front_left", "front_right")
    Settings = BalancingSettings
    #: roll and pitch PD (deg/deg, ms), from a CMA-ES search on Solo-12's datasheet drive at 210 deg/s
    #: (examples/solo_balance_search.py): forward in 10 of 10 seeds there; the ideal drive's 0.7 deg/deg,
    #: 30 ms pitch PD walks in 2 of 10 on this drive (docs/solo12.md, "Gaits that balance")
    initial_attitude_gains = {"roll_feedback_gain": 0.38, "roll_rate_feedback_gain": 3.5,
                              "pitch_feedback_gain": 0.28, "pitch_rate_feedback_gain": 56.3}
    #: on a plant that senses its feet's contacts (UPed) the bound is the reactive bound (reactive.py): the
    #: open-loop bound walks backward there (docs/gaits.md, "Why a planar UPed cannot bound efficiently")
    contact_variant = "reactive-bound"


class OpenLoopBoundGait(BoundGait):
    """Open-loop bound (hip sweep and trunk-attitude PD) also on a plant that senses contact.

    There ``bound`` is the reactive bound (reactive.py); this is the bound of docs/gaits.md's UPed tables."""

    contact_variant = None


class PaceGait(TwoBeatGait):
    """Pace: the left pair and the right pair in antiphase.

    On a planar plant, where the left and right leg of each pair are the same leg, the
    pace is the trot with the front legs relabelled (and half a stride later), so it
    refuses to fit one (``planar_equivalent``) instead of repeating the trot's numbers.
    """

    first_pair = ("front_left", "hind_left")
    Settings = PaceSettings
    #: roll and pitch PD (deg/deg, ms) for the double support of PaceSettings, from a seeded CMA-ES at 105 deg/s
    #: on Solo-12's datasheet drive (examples/solo_balance_search.py); the roll PD keeps the trunk level over
    #: the swinging side, the pitch PD turns walking in place into walking forward (docs/solo12.md). The pace's
    #: gains at duty 0.5 were 4 deg/deg, 200 ms and 3 deg/deg, 60 ms
    initial_attitude_gains = {"roll_feedback_gain": 4.11, "roll_rate_feedback_gain": 182.2,
                              "pitch_feedback_gain": 0.66, "pitch_rate_feedback_gain": 51.5,
                              # the yaw PD (deg/deg, ms) instead of the plant's heading loop, which pumps the
                              # pace's yaw at 105 deg/s and cannot hold it at 210 (docs/solo12.md)
                              "yaw_feedback_gain": 0.3, "yaw_rate_feedback_gain": 30.0}
    #: the knee rest angles (deg) it restarts from after an invalid block: online, at 40-45 deg the restarts fall
    #: or walk backward at 105 deg/s, at 110-114 deg they stay in place at 210 (docs/solo12.md)
    plant_parameter_overrides = {"solo12": {"knee_rest_angle": {"lower": 55.0, "upper": 100.0}}}
    planar_equivalent = "trot"
