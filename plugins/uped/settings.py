"""Settings and adaptable parameters of the UPed (Aboufazeli et al. 2023, Sec. 3.1 and 4.1).

Importable without DART or numba: the hardware plant (hardware.py) takes its parameter
specs from here, the simulated plant (plant.py) its settings and the same specs.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from pathlib import Path
from typing import Literal

from pydantic import Field, field_validator

from adaptix.sim.drive import DriveSettings
from adaptix.sim.ground import GroundSettings
from adaptix.parameters import ParameterSpace, ParameterSpec
from adaptix.plant import LegLayout

from .description import UPedDescription


#: UPed's legs in the order of the gait's target columns (the one declaration of that order; model.py's
#: LEG_NAMES is it); planar: the left and right leg of a pair move in one plane
LEGS = LegLayout(("front_left", "front_right", "hind_left", "hind_right"), ("hip",), planar=True)
#: the URDF links of the four legs (each leg's proximal bar, cylinder and rod with its foot)
LEG_LINKS = tuple(f"{leg}_{part}" for leg in LEGS.legs for part in ("proximal", "cylinder", "rod"))

# Identified by stage 7 (docs/identify/README.md; stage 6's: 1.03495 and 1.32389; stage 5's: 1.02836 and 1.24801): the
# trunk's and every leg link's mass factor on uped.urdf's chosen masses (6.4 kg trunk, 1.15 kg a leg): 6.54 kg and
# 1.49 kg, 12.5 kg in all (chosen: 11.0 kg)
IDENTIFIED_MASS_SCALE = {"trunk": 1.02165, **{link: 1.29748 for link in LEG_LINKS}}


class UPedSettings(GroundSettings, DriveSettings):
    """Operating conditions and numerics of the simulated UPed.

    The ground settings are the core's (adaptix.sim.ground.GroundSettings: the paper's Sec. 4.1.1
    uneven ground, 100 kN/m tile or 20 kN/m mulch), and so are the hip drive's
    (adaptix.sim.drive.DriveSettings: rotor inertia, gear losses, friction, bus voltage). UPed's
    defaults are the identified model's (stage 7, docs/identify/README.md): its hip drive within
    the datasheet ranges of HIP_DRIVE_DATASHEET, the slope in the contact, the swing retraction
    without the held charge. ``ideal_drive``-like settings (efficiencies 1, no inertia or friction,
    ``drive_bus_voltage_v = inf``) give the paper's Eq. 5 torque source.
    """

    # the identified hip drive (stage 7; ranges and sources in plugins/uped/identify/stages.toml)
    drive_rotor_inertia_kg_m2: float = Field(
        default=3.49885e-6, ge=0,
        description="motor-side inertia J_rotor (kg m^2); the joint sees J_rotor R_G^2. Identified (stage 7) in "
        "0 to the datasheet's 3.54e-6 (RE 30 rotor 34.7 g cm^2 + GP 32 input 0.7 g cm^2)")
    drive_gear_efficiency_driving: float = Field(
        default=0.814984, gt=0, le=1,
        description="gear efficiency eta_1 while the motor drives the load. Identified (stage 7) in 0.70 (the GP 32's "
        "datasheet maximum for 3 stages) to 1")
    drive_gear_efficiency_backdriven: float = Field(
        default=0.617287, gt=0, le=1,
        description="gear efficiency eta_2 while the load back-drives the motor (braking). Identified (stage 7) in "
        "0.5 to 1 (textbook estimate 2 - 1/eta_1)")
    drive_coulomb_friction_nm: float = Field(
        default=0.223863, ge=0,
        description="dry friction at the joint (N m). Identified (stage 7) in 0 to 0.5 (the RE 30's no-load "
        "friction x 51 ~ 0.2 N m, with the gearhead's)")
    drive_viscous_friction_nms_per_rad: float = Field(
        default=0.016668, ge=0, description="viscous friction at the joint (N m s/rad). Identified (stage 7) in 0-0.4")
    drive_bus_voltage_v: float | None = Field(
        default=24.0, gt=0,
        description="supply voltage of the amplifier (V): |R I + k_t R_G omega| <= it; none or inf: unlimited. "
        "The RE 30's 24 V winding")
    slope_mode: Literal["incline", "contact"] = Field(
        default="contact",
        description="how the slope acts (takes effect at the next reset): 'contact' (UPed's default since stage 5: "
        "the uphill rows of Table 2 come within the paper's order only so), the ground's height stays level and each "
        "foot's contact normal is tilted by its cell's slope; 'incline', the ground rises along it and the robot climbs")

    dt_s: float = Field(default=0.001, gt=0, description="physics time step (s); must divide the controller period")
    renamed = {
        "ground_stiffness_n_m": ("ground_stiffness_n_per_m", 1.0),
        "ground_damping_n_s_m": ("ground_damping_ns_per_m", 1.0),
        "recharge_lead_pressure_s": ("recharge_lead_pressure_pas", 1e5),  # s per 1/(1e5 Pa) -> Pa s
    }

    cost_noise_std: float = Field(default=0.005, ge=0, description="std of the CoT measurement noise (Sec. 4.1.1)")
    pitch_limit_deg: float = Field(default=35.0, gt=0, description="|pitch| beyond this is a fall")
    min_trunk_clearance_m: float = Field(
        default=0.07, description="trunk centre closer than this to the ground is 'trunk on the ground' (half height 0.05 m)"
    )
    # "retract" again since stage 5 (docs/identify/README.md: without the held charge the one objective's J
    # went 16.03 -> 14.46); "retract_held" from stage 1 until then, for a premise that was withdrawn
    swing_valve: Literal["retract", "retract_held", "vent", "supply"] = Field(
        default="retract",
        description="valve state in swing before the recharge: rod side to the retraction supply and cap side "
        "vented (the double-acting piston retracts the leg; with 'retract_held' the rod side also holds it retracted "
        "while the cap side is charged, until the planned touchdown), cap side vented only, or cap side on the P_td supply",
    )
    valve_closing: Literal["planned", "touchdown"] = Field(
        default="planned",
        description="swing_valve 'retract_held': the valve closes (rod side vented, gas trapped at P_td) at the gait's "
        "planned touchdown, or at the first controller sample the foot is in contact, early or late (the controller "
        "detecting touchdown), so that a leg still in the air stays held short with its gas at P_td",
    )
    recharge_fraction: float = Field(
        default=0.08, gt=0, le=1,
        description="swing_valve 'vent' or 'supply': last share of each swing during which the piston is charged to P_td"
    )
    recharge_lead_s: float = Field(
        default=0.0367125, gt=0,  # identified by stage 7 (stage 6's: 0.0337328; 5's: 0.0376384; 1's: 0.020367; chosen: 0.030)
        description="swing_valve 'retract': the cap side is charged to P_td (rod side vented) this long before the "
        "planned touchdown (at most the whole swing), plus recharge_lead_pressure_s, extending the retracted leg "
        "to its full-extension stop",
    )
    recharge_lead_pressure_pas: float = Field(
        default=1200.0, ge=0,
        description="swing_valve 'retract': extra lead per 1/(P_td - P_atm) (Pa s): the charge is fired "
        "earlier at low P_td, where the net extension force (P_td - P_atm) A is smaller and the rod extends slower "
        "(lead = recharge_lead_s + recharge_lead_pressure_pas / (P_td - P_atm); 1200 Pa s = 12 ms at 1e5 Pa gauge)",
    )
    piston_hard_stop: Literal["joint_limit", "penalty"] = Field(
        default="penalty",
        description="piston end stops as DART joint limits (LCP, exact) or as the stiff spring-dampers of uped.toml",
    )
    kernel: Literal["numba", "python"] = Field(
        default="numba",
        description="per-step force computation: compiled with numba (kernel.py) or the reference scalar Python "
        "loop; both give the same numbers",
    )
    warmup_strides: int = Field(default=3, ge=0, description="strides walked (not recorded) after a reset")
    settle_time_s: float = Field(default=0.4, ge=0, description="standing time after a reset before walking")
    description_path: str | None = Field(default=None, description="alternative uped.toml")
    mass_scale: dict[str, float] = Field(
        default_factory=lambda: dict(IDENTIFIED_MASS_SCALE),
        description="{URDF link: factor} scaling that link's mass and rotational inertia (DART and pinocchio "
        "alike), e.g. {trunk = 0.9}: how mass distributions are tried without a new URDF. A given mapping replaces "
        "the default, the identified factors (trunk 1.02165, every leg link 1.29748), whole; {} is the URDF's masses",
    )
    description_overrides: dict[str, dict[str, float]] = Field(
        default_factory=dict,
        description="values replacing the description's, {section: {key: value}} in its units, e.g. "
        "{piston = {area_m2 = 1.2e-4}}: how the identification (python -m adaptix_uped.identify) tries constants",
    )
    urdf_path: str | None = Field(default=None, description="alternative URDF")

    @field_validator("description_path", "urdf_path")
    @classmethod
    def _file_exists(cls, path: str | None) -> str | None:
        if path is not None and not Path(path).is_file():
            raise ValueError(f"no such file: {path}")
        return path


def robot_parameters(description: UPedDescription) -> list[ParameterSpec]:
    """The UPed's adaptable robot parameters (the gait's come from the gait), initial values
    from ``description``; the simulated and the hardware plant both declare these."""
    knee = description.knee
    return [
        ParameterSpec(
            name="touchdown_pressure",
            initial=4.0,
            lower=2.0,
            upper=10.0,
            unit="1e5 Pa",
            si_per_unit=1e5,
            step=0.15,
            saturation=25.0,
            description="P_td of Eq. 1, absolute piston pressure at touchdown (Sec. 3.1); "
            "initial 4e5 Pa and range 2e5-10e5 Pa from Sec. 4.1.1-4.1.2",
        ),
        ParameterSpec(
            name="knee_stiffness",
            initial=knee.stiffness_nm_per_rad,
            lower=10.0,
            upper=150.0,
            unit="N m/rad",
            si_per_unit=1.0,
            step=2.0,
            saturation=25.0,
            description="knee/elbow torsional spring stiffness (Sec. 3.1; Sec. 5 names it as a further parameter)",
        ),
        ParameterSpec(
            name="knee_rest_angle",
            initial=math.degrees(knee.rest_flexion_rad),
            lower=-10.0,
            upper=20.0,
            unit="deg",
            si_per_unit=math.pi / 180.0,
            step=0.5,
            saturation=25.0,
            description="knee/elbow spring rest angle as flexion from the URDF stance pose, + more flexed",
        ),
    ]


def values_si(specs: Iterable[ParameterSpec], **working: float) -> dict[str, float]:
    """Every parameter of ``specs`` in SI for one block: ``working`` values (working units, e.g.
    ``stride_angle=15`` deg, ``touchdown_pressure=2.5`` x 1e5 Pa), the others at their initial
    value; converted at the one boundary, ``ParameterSpace.to_si``."""
    space = ParameterSpace(specs)
    unknown = sorted(set(working) - set(space.names))
    if unknown:
        raise ValueError(f"no such parameters: {', '.join(unknown)}")
    return space.to_si({**space.initial(), **working})
