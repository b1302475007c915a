"""A four-beat gallop: every foot touches down at its own time.

The transverse gallop's footfall sequence (Hildebrand 1977): hind_left,
hind_right, front_left, front_right. The two feet of a pair land
``pair_lag`` of a stride apart and the front pair ``fore_hind_lag`` after the
hind pair; with ``pair_lag = 0`` it is the bound (two beats). On a planar
plant the rotary gallop (front_right before front_left) is the same gait with
the front legs relabelled, so only the transverse one is offered.
"""

from __future__ import annotations

from collections.abc import Mapping

from pydantic import Field

from .hip_sweep import HipSweepGait, HipSweepSettings


class GallopSettings(HipSweepSettings):
    """Hip-sweep settings plus the footfall lags (fractions of a stride).

    Attributes:
        pair_lag: time from the first to the second foot of a pair (trailing to leading leg).
        fore_hind_lag: time from the first hind footfall to the first front footfall.
        duty_factor: 0.7 by default: on the planar UPed the gallop walks forward over most of
            the (r, P_td) region at 0.7 and backward over most of it at 0.5 (docs/gaits.md).
    """

    pair_lag: float = Field(default=0.1, ge=0.0, lt=0.5)
    fore_hind_lag: float = Field(default=0.5, gt=0.0, lt=1.0)
    duty_factor: float = Field(default=0.7, ge=0.2, le=0.8)


class GallopGait(HipSweepGait):
    """Transverse gallop: hind_left, hind_right, front_left, front_right touch down in turn."""

    Settings = GallopSettings
    #: initial stride angle (deg): on UPed the gallop walks forward from r = 15 deg on, at
    #: every P_td from 17.5 deg on (docs/gaits.md); the trot's 12 deg walks it backward
    initial_stride_angle_deg = 20.0

    def stride_angle_parameter(self):
        return super().stride_angle_parameter().with_overrides(initial=self.initial_stride_angle_deg)

    def footfall(self) -> Mapping[str, float]:
        s = self.settings
        return {
            "hind_left": 0.0,
            "hind_right": s.pair_lag,
            "front_left": s.fore_hind_lag % 1.0,
            "front_right": (s.fore_hind_lag + s.pair_lag) % 1.0,
        }
