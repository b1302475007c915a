"""Settings and adaptable robot parameters of the simulated Solo-12.

Pure declarations (pydantic and the parameter specs, no DART, no numba), kept apart from the
plant so that what a run may set and adapt is read in one place.
"""

from __future__ import annotations

import math
from pathlib import Path

from pydantic import Field, field_validator

from adaptix.parameters import ParameterSpec
from adaptix.sim.drive import DriveSettings
from adaptix.sim.ground import GroundSettings

from .description import SOLO12_ACTUATOR, SOLO12_DRIVE_DATASHEET

_DATASHEET = SOLO12_DRIVE_DATASHEET
#: the ideal torque source R_G k_t I: DriveSettings' own defaults (Solo-12's drive before issue 21)
IDEAL_DRIVE = DriveSettings()


class Solo12Settings(GroundSettings, DriveSettings):
    """Operating conditions, controller gains and numerics of the simulated Solo-12.

    The ground settings are the core's, the same as UPed's (adaptix.sim.ground.GroundSettings:
    the paper's Sec. 4.1.1 uneven ground, 100 kN/m), and so are the drive's of every joint
    (adaptix.sim.drive.DriveSettings), here defaulting to Solo-12's actuator module
    (description.SOLO12_DRIVE_DATASHEET, sources there); ``ideal_drive`` gives the ideal torque
    source R_G k_t I instead, as do the six ``drive_*`` settings at DriveSettings' defaults.
    """

    ideal_drive: bool = Field(
        default=False, description="the ideal torque source R_G k_t I whatever the drive_* figures say (no rotor "
        "inertia, lossless belts, no friction, no voltage limit): Solo-12's drive before issue 21")

    drive_rotor_inertia_kg_m2: float = Field(
        default=_DATASHEET["drive_rotor_inertia_kg_m2"], ge=0,
        description="motor-side inertia J_rotor (kg m^2); the joint sees J_rotor R_G^2 (3.6e-4 at 9:1). "
        "ODRI robot_properties_solo: 4.5e-6; ideal drive: 0")
    drive_gear_efficiency_driving: float = Field(
        default=_DATASHEET["drive_gear_efficiency_driving"], gt=0, le=1,
        description="belt efficiency eta_1 while the motor drives the load: 2.5 N m at 12 A (ODRI) / 2.7; ideal: 1")
    drive_gear_efficiency_backdriven: float = Field(
        default=_DATASHEET["drive_gear_efficiency_backdriven"], gt=0, le=1,
        description="belt efficiency eta_2 while the load back-drives the motor: 2 - 1/eta_1 (estimate); ideal: 1")
    drive_coulomb_friction_nm: float = Field(
        default=_DATASHEET["drive_coulomb_friction_nm"], ge=0,
        description="dry friction at the joint (N m): no published figure, bearings ~1e-3 (estimate): 0")
    drive_viscous_friction_nms_per_rad: float = Field(
        default=_DATASHEET["drive_viscous_friction_nms_per_rad"], ge=0,
        description="viscous friction at the joint (N m s/rad): ODRI's motor identification x 81; ideal: 0")
    drive_bus_voltage_v: float | None = Field(
        default=_DATASHEET["drive_bus_voltage_v"], gt=0,
        description="supply voltage (V), |R I + k_t R_G omega| <= it: ODRI runs its robots at 24 V; ideal: none")

    dt_s: float = Field(default=1.0 / 3000.0, gt=0,
                        description="physics time step (s), must divide the 1 ms control period; the default, three "
                        "steps per period, passes the dt check of docs/solo12.md (0.5 ms does not)")
    friction_coefficient: float = Field(default=0.8, gt=0, description="Coulomb mu between foot and ground")
    cost_noise_std: float = Field(default=0.005, ge=0, description="std of the CoT measurement noise (Sec. 4.1.1)")
    hip_kp_nm_per_rad: float = Field(default=8.0, gt=0, description="HFE PD stiffness (N m/rad)")
    hip_kd_nms_per_rad: float = Field(default=0.15, ge=0, description="HFE PD damping (N m s/rad)")
    abduction_kp_nm_per_rad: float = Field(default=8.0, gt=0, description="HAA PD stiffness (N m/rad)")
    abduction_kd_nms_per_rad: float = Field(default=0.15, ge=0, description="HAA PD damping (N m s/rad)")
    knee_kd_nms_per_rad: float = Field(default=0.15, ge=0, description="KFE PD damping (N m s/rad)")
    current_limit_a: float = Field(default=SOLO12_ACTUATOR.current_limit_a, gt=0,
                                   description="motor current limit (A); 12 A gives 2.7 N m at the joint")
    heading_gain_per_rad: float = Field(default=4.0, ge=0,
                                        description="heading loop: sweep change per rad of yaw (left/right)")
    heading_max_fraction: float = Field(default=0.3, ge=0, lt=1,
                                        description="heading loop: largest sweep change (fraction of the sweep)")
    tilt_limit_deg: float = Field(default=40.0, gt=0, le=90, description="trunk tilt (roll/pitch) beyond this is a fall")
    min_trunk_clearance_m: float = Field(default=0.06, description="base origin closer than this to the ground is a fall")
    min_forward_velocity_m_s: float | None = Field(
        default=0.05,
        description="a block slower than this did not walk (a trot in place): invalid, like a fall, since Eq. 4's "
        "CoT divides by V and would be tens of times the walking one; None: no check")
    warmup_strides: int = Field(default=3, ge=0, description="strides walked (not recorded) after a reset")
    settle_time_s: float = Field(default=0.5, ge=0, description="standing time after a reset before walking")
    urdf_path: str | None = Field(default=None, description="alternative solo12.urdf")

    def reflected_inertia_kg_m2(self, gear_ratio: float) -> float:
        return IDEAL_DRIVE.reflected_inertia_kg_m2(gear_ratio) if self.ideal_drive else super().reflected_inertia_kg_m2(
            gear_ratio)

    def kernel_figures(self) -> tuple[float, float, float, float, float]:
        return IDEAL_DRIVE.kernel_figures() if self.ideal_drive else super().kernel_figures()

    @field_validator("urdf_path")
    @classmethod
    def _file_exists(cls, path: str | None) -> str | None:
        if path is not None and not Path(path).is_file():
            raise ValueError(f"no such file: {path}")
        return path


def robot_parameters() -> list[ParameterSpec]:
    """Solo-12's adaptable robot parameters (the gait's come from the gait)."""
    return [
        ParameterSpec(
            name="knee_stiffness", initial=8.0, lower=3.0, upper=20.0, unit="N m/rad", si_per_unit=1.0,
            step=0.4, saturation=25.0,
            description="knee (KFE) PD stiffness: the knee's virtual stiffness at touchdown and in stance "
            "(the paper's leg stiffness, Sec. 3.1, as a joint gain); 12 A limits the torque to 2.7 N m",
        ),
        # lower bound 5 deg: the knee must stay flexed the way it stands (0 deg, the straight leg, is the
        # singular pose through which it would fold the other way; the URDF's +-10 rad is no limit). It was
        # 50 deg, not a limit of the robot, and the knee sweep's minimum sat on it; with 5 the minimum,
        # near 20 deg, is interior and the sweep's 5 deg column has a fall and a higher CoT (docs/knee.md).
        ParameterSpec(
            name="knee_rest_angle", initial=90.0, lower=5.0, upper=120.0, unit="deg",
            # c = 4 deg (was 1.5): from the 90 deg start to the optimum near 20 deg is 70 deg, and with
            # d = 2 the step shrinks with the CoT; at 1.5 the rest angle covered 20-30 deg in 300 blocks
            # (4 parameters: 75 updates) and was still falling (docs/knee.md section 6)
            si_per_unit=math.pi / 180.0, step=4.0, saturation=25.0,
            description="nominal knee flexion in stance (0 = straight leg; the robot stands at ~92 deg)",
        ),
        ParameterSpec(
            name="step_height", initial=4.0, lower=2.0, upper=8.0, unit="cm", si_per_unit=0.01,
            step=0.2, saturation=25.0,
            description="foot lift at mid-swing above its stance height: the knee flexes by a further Delta, the hip "
            "by Delta/2 (docs/solo12.md)",
        ),
        ParameterSpec(
            name="knee_stiffness_asymmetry", initial=0.0, lower=-0.5, upper=0.5, unit="1",
            si_per_unit=1.0, step=0.03, saturation=25.0,
            description="fore/hind split a of the knee stiffness: k (1 - a) on the front knees, k (1 + a) on "
            "the hind knees",
        ),
        # multiplicative like the stiffness's split, so that neither pair's rest angle leaves (0.5, 1.5) x the
        # declared one: an additive split could fold a front knee through the straight leg at a 5 deg rest angle
        ParameterSpec(
            name="knee_rest_angle_asymmetry", initial=0.0, lower=-0.5, upper=0.5, unit="1",
            si_per_unit=1.0, step=0.03, saturation=25.0,
            description="fore/hind split b of the knee rest angle kappa: kappa (1 - b) on the front knees, "
            "kappa (1 + b) on the hind knees (0: symmetric)",
        ),
    ]
