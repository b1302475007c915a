"""The real UPed behind a real-time link: the ``uped-hardware`` plant.

The plant itself is the robot-agnostic :class:`adaptix.rt.hardware.HardwarePlant`
(safety rules, link, fault handling: see there and docs/hardware.md); this
module only says which robot it drives: UPed's parameter specs, its four
hip/shoulder motors and their constants, and the simulated UPed that the
loopback link serves.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from adaptix.parameters import ParameterSpec
from adaptix.records import MotorConstants, RobotFigures
from adaptix.rt.hardware import HardwarePlant, HardwareRobot

from .description import load_description
from .settings import LEGS, robot_parameters as uped_robot_parameters

if TYPE_CHECKING:  # the simulator (DART, numba) is not needed to drive the robot
    from .plant import UPedPlant

#: The simulated UPed, served by the loopback link unless settings say otherwise.
UPED_LOOPBACK = {"plant": "adaptix_uped.plant:UPedPlant", "describer": "adaptix_uped.hardware:describe_uped_plant"}
#: UPed has one hip/shoulder motor per leg.
UPED_MOTORS = 4


def robot_parameters() -> list[ParameterSpec]:
    """The UPed's adaptable robot parameters, the same specs as the simulated
    :class:`~adaptix_uped.plant.UPedPlant` (gait parameters come from the gait).

    The real robot's knee springs are hardware: a target that cannot change
    them refuses values other than the installed ones (see docs/hardware.md).
    """
    # the simulated plant declares the same specs (settings.py): the two plants cannot disagree on one
    return uped_robot_parameters(load_description())


def uped_motor_constants() -> MotorConstants:
    """R, k_t and R_G of Eq. 5 for UPed's hip/shoulder motors (robots/uped)."""
    return MotorConstants.of(load_description().motor)


def describe_uped_plant(plant: UPedPlant) -> RobotFigures:
    """The describe figures of a simulated UPed, for serving it over the loopback link."""
    return RobotFigures(
        total_mass_kg=plant.model.total_mass_kg,
        motor=uped_motor_constants(),
        n_motors=UPED_MOTORS,
        sample_period_s=plant.controller_period_s,
    )


UPED = HardwareRobot(
    name="UPed",
    parameters=robot_parameters,
    n_motors=UPED_MOTORS,
    motor=uped_motor_constants(),
    loopback=UPED_LOOPBACK,
)


class UPedHardwarePlant(HardwarePlant):
    """The UPed robot behind a :class:`~adaptix.rt.link.RealTimeLink` (plant ``uped-hardware``)."""

    robot = UPED
    default_adapted = ("touchdown_pressure",)
    legs = LEGS  # the robot's legs, as the simulation declares them (settings.py)
