"""Hip-sweep gaits: one actuated hip/shoulder per leg swept on a rounded triangle.

Hip/shoulder angle convention: 0 is the static stance angle (foot straight
below the hip); a positive angle swings the foot backward, so a stance leg
sweeps from -r to +r (propelling the trunk forward) and a swing leg returns
from +r to -r.

The sweep is a triangle wave of amplitude r (the paper's stride angle, Sec.
3.1: the maximum deviation of the hip from the static stance angle) whose
mean hip speed is omega, so the stride period is T = 4 r / omega. The
turnarounds are rounded: theta(phi) = -r asin(a cos(2 pi phi)) / asin(a) with
a = 1 - turnaround_rounding. It keeps the amplitude r and the period 4r/omega
exactly (the total angle swept per stride is still 4r); the peak hip speed is
a little above omega (+6% at the default rounding 0.005) and the hip
acceleration at the turnarounds stays finite. Stance and swing take half the
stride each at the default duty factor 0.5; with a duty factor beta the stance
half of the triangle is stretched over beta of the stride and the swing half
squeezed into the rest (the mean hip speed over a stride is still omega; the
stance sweep is slower, the swing faster). Which leg is where is the footfall
pattern (:mod:`adaptix_gaits.footfall`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from pydantic import Field

from adaptix.parameters import ParameterSpec
from adaptix.plant import Settings

from .attitude import AttitudeFeedback, attitude_parameters
from .footfall import FootfallGait


ATTITUDE_FEEDBACK_SETTING = ("declare the trunk-attitude PD's gains (plugins/gaits/attitude.py) as parameters; "
                             "a 3-D plant (solo12) applies them; off: only the stride angle, open loop")


class HipSweepSettings(Settings):
    """Operating conditions of a hip-sweep gait.

    Attributes:
        hip_angular_velocity_deg_s: omega, mean hip sweep speed (paper: 70, 105, 140 deg/s).
        turnaround_rounding: 1 - a of the rounded triangle (0 = sharp triangle).
        front_stance_offset_deg, hind_stance_offset_deg: static stance angle of the
            front/hind hips (legs named front_*/hind_*) relative to the description's zero
            (foot under hip).
        duty_factor: share of the stride each leg spends in stance (its hip sweeping from
            -r to +r); 0.5: stance and swing equally long.
        attitude_feedback: declare the trunk-attitude PD's four gains as parameters
            (plugins/gaits/attitude.py), which a 3-D plant (Solo12Plant) applies; off, the gait
            declares only the stride angle and its targets are open loop.
    """

    hip_angular_velocity_deg_s: float = Field(default=105.0, gt=0)
    turnaround_rounding: float = Field(default=0.005, ge=0.0, lt=0.5)
    front_stance_offset_deg: float = 0.0
    hind_stance_offset_deg: float = 0.0
    duty_factor: float = Field(default=0.5, ge=0.2, le=0.8)
    attitude_feedback: bool = Field(default=False, description=ATTITUDE_FEEDBACK_SETTING)


class HipSweepGait(FootfallGait):
    """Every hip on the same rounded triangle, each leg at its own footfall phase."""

    Settings = HipSweepSettings
    required_joints = ("hip",)
    default_adapted: tuple[str, ...] = ("stride_angle",)
    #: initial trunk-attitude gains (working units, plugins/gaits/attitude.py) when the settings'
    #: ``attitude_feedback`` declares them; a missing one is 0
    initial_attitude_gains: dict[str, float] = {}

    def parameters(self) -> list[ParameterSpec]:
        attitude = attitude_parameters(self.initial_attitude_gains) if self.settings.attitude_feedback else []
        return [self.stride_angle_parameter(), *attitude]

    def attitude_feedback(self, values_si: Mapping[str, float]) -> AttitudeFeedback | None:
        """The trunk-attitude PD a 3-D plant applies to the legs' targets (None: off, or all gains 0)."""
        return AttitudeFeedback.from_values(values_si) if self.settings.attitude_feedback else None

    def stride_angle_parameter(self) -> ParameterSpec:
        """r, the paper's stride angle (its initial value is what a subclass overrides)."""
        return ParameterSpec(
            name="stride_angle",
            initial=12.0,
            lower=10.0,
            upper=25.0,
            unit="deg",
            si_per_unit=math.pi / 180.0,
            step=0.3,
            saturation=25.0,
            description="r: maximum deviation of the hip/shoulder from its static stance angle "
            "(Aboufazeli et al. 2023, Sec. 3.1); initial 12 deg and range 10-25 deg from Sec. 4.1.1-4.1.2",
        )

    @property
    def hip_angular_velocity_rad_s(self) -> float:
        """omega (rad/s)."""
        return self.settings.to_si()["hip_angular_velocity_rad_s"]

    def _stance_offsets_rad(self) -> np.ndarray:
        si = self.settings.to_si()
        f, h = si["front_stance_offset_rad"], si["hind_stance_offset_rad"]
        return np.array([f if leg.startswith("front") else h if leg.startswith("hind") else 0.0
                         for leg in self.layout.legs])

    def stride_period_s(self, values_si: Mapping[str, float]) -> float:
        """T = 4 r / omega (s): the hip sweeps 4 r per stride at mean speed omega."""
        return 4.0 * float(values_si["stride_angle"]) / self.hip_angular_velocity_rad_s

    def _shape(self, phase: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rounded triangle of unit amplitude and its derivative d/dphase."""
        a = 1.0 - self.settings.turnaround_rounding
        c = np.cos(2.0 * np.pi * phase)
        if a >= 1.0:
            shape = -(2.0 / np.pi) * np.arcsin(np.clip(c, -1.0, 1.0))
            slope = 4.0 * np.sign(np.sin(2.0 * np.pi * phase))
            return shape, slope
        norm = math.asin(a)
        shape = -np.arcsin(a * c) / norm
        slope = a * 2.0 * np.pi * np.sin(2.0 * np.pi * phase) / (np.sqrt(1.0 - (a * c) ** 2) * norm)
        return shape, slope

    def _warped(self, t_s, values_si: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
        """The phase on the triangle (stance in [0, 0.5), swing in [0.5, 1)) and its rate
        d(triangle phase)/d(leg phase): the duty factor's time warp, none at 0.5."""
        phase = self.leg_phases(t_s, values_si)
        beta = self.duty_factor
        if beta == 0.5:  # the plain triangle (and bit for bit the numbers before duty factors existed)
            return phase, np.ones_like(phase)
        stance = phase < beta
        warped = np.where(stance, 0.5 * phase / beta, 0.5 + 0.5 * (phase - beta) / (1.0 - beta))
        return warped, np.where(stance, 0.5 / beta, 0.5 / (1.0 - beta))

    def targets(self, t_s: float, values_si: Mapping[str, float]) -> np.ndarray:
        """Hip/shoulder targets (rad), in the plant's leg order."""
        r = float(values_si["stride_angle"])
        shape, _ = self._shape(self._warped(t_s, values_si)[0])
        return r * shape + self._stance_offsets_rad()

    def target_velocities(self, t_s: float, values_si: Mapping[str, float]) -> np.ndarray:
        """Analytic d(targets)/dt (rad/s)."""
        r = float(values_si["stride_angle"])
        warped, rate = self._warped(t_s, values_si)
        _, slope = self._shape(warped)
        return r * slope * rate / self.stride_period_s(values_si)
