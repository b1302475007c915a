"""UPed's hip drive (adaptix.sim.drive) and the slope in the contact only, on the simulated robot."""

from __future__ import annotations

import math

import numpy as np
import pytest

from adaptix.metrics import ElectricalCoT
from adaptix.sim.drive import HIP_DRIVE_DATASHEET, DriveSettings
from adaptix.sim.ground import GroundSettings
from adaptix_gaits.trot import TrotGait
from adaptix_uped.description import load_description, urdf_path
from adaptix_uped.model import LEG_NAMES, UPedModel
from adaptix_uped.plant import UPedPlant
from adaptix_uped.settings import values_si

METRIC = ElectricalCoT()
REFLECTED = DriveSettings(**HIP_DRIVE_DATASHEET).reflected_inertia_kg_m2(51.0)  # 9.2e-3 kg m^2


def test_rotor_inertia_on_the_leg_against_the_exact_armature():
    """The rotor's reflected inertia J R_G^2 added to each leg about its hip axis: the hip's own entry of
    the mass matrix gains J, as an armature's would (exact); the approximation's error is that the
    leg's added inertia also turns with the trunk: +J per leg on the trunk pitch's diagonal and +-J
    between pitch and hip, where a rotor turning at R_G times the hip's speed adds only J/R_G^2 and
    J/R_G. Measured: 4 J = 0.037 kg m^2 on the pitch entry, a few per cent of it."""
    pose = np.zeros(0)
    models = []
    for inertia in (0.0, REFLECTED):
        model = UPedModel(urdf_path(), load_description())
        model.add_hip_inertia(inertia)
        if not pose.size:
            pose = np.zeros(model.n_dofs)
            pose[model.hip_dofs] = [0.2, -0.1, 0.3, -0.25]
        model.skeleton.setPositions(pose)
        models.append(model)
    m0, m1 = (m.skeleton.getMassMatrix() for m in models)
    diff = m1 - m0
    hips = models[0].hip_dofs
    exact = np.zeros_like(m0)
    exact[hips, hips] = REFLECTED  # MuJoCo's armature: the hip diagonal only
    error = diff - exact
    np.testing.assert_allclose(np.diag(diff)[hips], REFLECTED, rtol=1e-9)
    # the error: the pitch diagonal (DOF 2) and the pitch-hip couplings, nothing else
    assert error[2, 2] == pytest.approx(4 * REFLECTED, rel=1e-9)
    np.testing.assert_allclose(np.abs(error[2, hips]), REFLECTED, rtol=1e-9)
    rest = error.copy()
    rest[2, 2] = 0.0
    rest[2, hips] = rest[hips, 2] = 0.0
    assert np.abs(rest).max() < 1e-12
    share = error[2, 2] / m0[2, 2]
    assert 0.0 < share < 0.15, share  # the trunk pitch's inertia, about 10 per cent heavier
    # pinocchio's model gets the same inertia (the checks against pinocchio see the same robot)
    pin_joint = models[1].pin_model.getJointId(f"{LEG_NAMES[0]}_hip")
    assert (models[1].pin_model.inertias[pin_joint].inertia - models[0].pin_model.inertias[pin_joint].inertia
            ).max() == pytest.approx(REFLECTED)


def _walk(blocks=2, seed=0, **settings):
    plant = UPedPlant({"cost_noise_std": 0.0, **settings})
    plant.reset(seed)
    gait = TrotGait({"hip_angular_velocity_deg_s": 105.0})
    vals = values_si(plant.parameters() + gait.parameters(), stride_angle=15, touchdown_pressure=2.5)
    return plant, [plant.run_block(gait, vals, 3) for _ in range(blocks)]


def test_the_datasheet_drive_costs_more_and_brakes_at_a_cost():
    _, ideal = _walk(**{k: v for k, v in DriveSettings().model_dump().items()})
    plant, lossy = _walk(**HIP_DRIVE_DATASHEET)
    assert all(r.valid for r in ideal + lossy)
    cot_ideal = np.mean([METRIC.compute(r) for r in ideal])
    cot_lossy = np.mean([METRIC.compute(r) for r in lossy])
    assert cot_lossy > 1.05 * cot_ideal
    parts = lossy[-1].eq5_parts_w()
    assert parts.negative_mechanical_w.sum() > 0.0 and parts.joule_w.sum() > 0.0
    # the supply's limit holds at the samples the currents were commanded at (the recorded speed is the
    # sample's end: a sample's worth of acceleration apart)
    r = lossy[-1]
    tpa = r.motor.gear_ratio * r.motor.torque_constant_nm_per_a
    winding_v = r.motor.resistance_ohm * r.motor_current_a[1:] + tpa * r.joint_velocity_rad_s[:-1]
    assert np.abs(winding_v).max() <= HIP_DRIVE_DATASHEET["drive_bus_voltage_v"] + 1e-9


def test_slope_in_the_contact_only_keeps_the_ground_level():
    incline = GroundSettings(slope_deg=6.0, uneven=False).ground_profile(np.random.default_rng(0))
    contact = GroundSettings(slope_deg=6.0, uneven=False, slope_mode="contact").ground_profile(np.random.default_rng(0))
    x = np.array([0.0, 1.0, 5.0])
    np.testing.assert_allclose(incline.height_m(x) - incline.height_m(0.0), math.tan(math.radians(6.0)) * x)
    np.testing.assert_array_equal(contact.height_m(x), 0.0)
    np.testing.assert_array_equal(contact.sin_slope, incline.sin_slope)
    np.testing.assert_array_equal(contact.cos_slope, incline.cos_slope)
    # walking: on the incline the trunk climbs, with the slope in the contact it stays at its height
    heights = {}
    for mode in ("incline", "contact"):
        plant, records = _walk(blocks=1, slope_deg=6.0, slope_mode=mode)
        assert records[0].valid
        climbed = float(plant.ground.height_m(plant.skeleton.getPosition(0)))
        heights[mode] = float(plant.skeleton.getPosition(1)) - climbed
        assert (climbed > 0.05) == (mode == "incline")
    assert heights["contact"] == pytest.approx(heights["incline"], abs=0.03)
