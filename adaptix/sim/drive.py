"""A geared DC drive at a joint: the core's motor model beyond the ideal torque source.

Eq. 5 of the paper costs a hip by its current I, its speed omega and the constants R, k_t, R_G
(:class:`adaptix.records.MotorConstants`). The ideal drive turns I into the joint torque
R_G k_t I with nothing in between. A real one (a maxon RE 30 with a GP 32 51:1 gearhead on
UPed's hips; docs/uped.md, "Hip drive: where the energy goes") has, at the joint:

* the rotor's reflected inertia J_rotor R_G^2 (MuJoCo's joint ``armature``). dartpy 6.20 binds no
  armature, so a plant adds it to the driven body's inertia about the joint axis
  (:func:`add_reflected_inertia`). The added inertia then turns with the body in the world,
  so it also loads the parent's rotation (J more on it, and J between the two), where a real
  rotor, turning at R_G times the joint's speed, adds there only J / R_G^2 and J / R_G
  (tests/uped/test_hip_drive.py measures that approximation against the exact armature);
* gear losses in the form of Modelica's LossyGear: efficiency eta_1 while the motor drives the
  load (omega tau >= 0), eta_2 while the load back-drives the motor;
* Coulomb and viscous friction at the joint;
* the bus voltage: the winding's voltage R I + k_t R_G omega (back-EMF) cannot exceed the supply's.

The current I is the drive's input (the PID commands it through the amplifier's current loop); the
joint torque follows from the torque balance at the gear (adaptix.sim.drive_torque.joint_torque_nm),
so friction and gear losses cost current: to give the load a torque, the motor must also make the losses'.
Every default is the ideal drive (efficiencies 1, no friction, no inertia, no voltage limit),
with which the torque balance returns R_G k_t I exactly.

The settings live here, importable without numba (a hardware plant's settings may share them);
the torque balance and the voltage limit, compiled for the step kernels, in
:mod:`adaptix.sim.drive_torque`. SI inside.
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import Field

from ..plant import Settings


class DriveSettings(Settings):
    """The plant settings of a geared DC drive (every actuated joint alike, as Eq. 5 assumes).

    Defaults: today's ideal drive. The datasheet values of UPed's hip drive are in
    :data:`HIP_DRIVE_DATASHEET` (sources in its comments).
    """

    drive_rotor_inertia_kg_m2: float = Field(
        default=0.0, ge=0,
        description="motor-side inertia J_rotor (rotor and gearhead input, kg m^2); the joint sees J_rotor R_G^2. "
        "Datasheet: maxon RE 30 rotor 34.7 g cm^2 + GP 32 input 0.7 g cm^2 = 3.54e-6 kg m^2; to identify")
    drive_gear_efficiency_driving: float = Field(
        default=1.0, gt=0, le=1,
        description="gear efficiency eta_1 while the motor drives the load (omega tau >= 0). Datasheet: maxon GP 32, "
        "3 stages, at most 0.70; to identify")
    drive_gear_efficiency_backdriven: float = Field(
        default=1.0, gt=0, le=1,
        description="gear efficiency eta_2 while the load back-drives the motor (braking). Estimate 2 - 1/eta_1 = 0.57 "
        "(textbook; maxon gives none); to identify")
    drive_coulomb_friction_nm: float = Field(
        default=0.0, ge=0,
        description="dry friction at the joint (N m). Estimate: the RE 30's no-load friction k_t I_0 ~ 4.2 mN m "
        "x 51 ~ 0.2 N m; to identify")
    drive_viscous_friction_nms_per_rad: float = Field(
        default=0.0, ge=0, description="viscous friction at the joint (N m s/rad); to identify")
    drive_bus_voltage_v: float | None = Field(
        default=None, gt=0,
        description="supply voltage of the amplifier (V): |R I + k_t R_G omega| <= it; none: unlimited. "
        "Datasheet: the RE 30's 24 V winding")

    def reflected_inertia_kg_m2(self, gear_ratio: float) -> float:
        """J_rotor R_G^2: the rotor's inertia seen at the joint (kg m^2)."""
        return self.drive_rotor_inertia_kg_m2 * gear_ratio**2

    def kernel_figures(self) -> tuple[float, float, float, float, float]:
        """(eta_1, eta_2, Coulomb N m, viscous N m s/rad, bus voltage V, inf when unlimited): the
        figures of adaptix.sim.drive_torque's joint_torque_nm and voltage_limited_current_a."""
        return (self.drive_gear_efficiency_driving, self.drive_gear_efficiency_backdriven,
                self.drive_coulomb_friction_nm, self.drive_viscous_friction_nms_per_rad,
                math.inf if self.drive_bus_voltage_v is None else self.drive_bus_voltage_v)


def add_reflected_inertia(joint, inertia_kg_m2: float) -> np.ndarray:
    """Add ``inertia_kg_m2`` about a DART revolute ``joint``'s axis to the body it drives: how a rotor's
    reflected inertia J_rotor R_G^2 enters the dynamics, as dartpy 6.20 binds no joint armature. A moment
    about the axis through the joint adds the same about the parallel axis through the body's centre of
    mass. The child body's frame must be the joint's (as DART loads a URDF). Returns the added
    moment (3 x 3, body frame), for a second model of the same robot (pinocchio)."""
    if not np.allclose(joint.getTransformFromChildBodyNode().rotation(), np.eye(3)):
        raise RuntimeError(f"{joint.getName()}: the driven body's frame must be the joint's (URDF)")
    axis = np.asarray(joint.getAxis(), dtype=float)
    added = inertia_kg_m2 * np.outer(axis, axis)
    body = joint.getChildBodyNode()
    inertia = body.getInertia()
    inertia.setMoment(inertia.getMoment() + added)
    body.setInertia(inertia)
    return added


#: UPed's hip drive at the datasheet values (docs/uped.md, "Hip drive: where the energy goes"):
#: maxon RE 30 (24 V winding) with a GP 32 3-stage 51:1 gearhead
HIP_DRIVE_DATASHEET = {
    "drive_rotor_inertia_kg_m2": 3.54e-6,  # 34.7 g cm^2 rotor (read) + 0.7 g cm^2 gearhead input (read)
    "drive_gear_efficiency_driving": 0.70,  # GP 32, 3 stages, max efficiency (read)
    "drive_gear_efficiency_backdriven": 0.57,  # 2 - 1/0.70 (estimate)
    "drive_coulomb_friction_nm": 0.2,  # k_t I_0 ~ 4.2 mN m at the motor x 51 (estimate)
    "drive_viscous_friction_nms_per_rad": 0.0,  # no datasheet figure: to identify
    "drive_bus_voltage_v": 24.0,  # the winding's nominal voltage (read)
}


#: the paper's Eq. 5 torque source tau = R_G k_t I: no rotor, a lossless gear, no friction, no voltage limit
#: (DriveSettings' own defaults, as plant settings for a plant whose defaults are another drive)
IDEAL_DRIVE = {
    "drive_rotor_inertia_kg_m2": 0.0,
    "drive_gear_efficiency_driving": 1.0,
    "drive_gear_efficiency_backdriven": 1.0,
    "drive_coulomb_friction_nm": 0.0,
    "drive_viscous_friction_nms_per_rad": 0.0,
    "drive_bus_voltage_v": None,
}


__all__ = ["DriveSettings", "HIP_DRIVE_DATASHEET", "IDEAL_DRIVE", "add_reflected_inertia"]
