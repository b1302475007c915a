"""Recording UPed for animations: the recorded block is the unrecorded one, bit for bit, and the
frames draw the model's own kinematics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from adaptix.sim.animation import check_trajectory
from adaptix.metrics import ElectricalCoT
from adaptix_gaits.trot import TrotGait
from adaptix_uped.plant import UPedPlant


@pytest.fixture(scope="module")
def plant():
    with UPedPlant() as p:
        yield p


def _values(plant):
    values = {s.name: s.initial * s.si_per_unit for s in plant.parameters()}
    values.update(stride_angle=math.radians(15.0), touchdown_pressure=3e5)
    return values


def test_a_recorded_block_is_the_unrecorded_block_and_draws_the_model(plant):
    gait, values = TrotGait(), _values(plant)
    outcomes = []
    for recorded in (False, True):
        plant.reset(5)
        plant.run_block(gait, values, 2)
        if recorded:
            plant.start_recording(fps=25.0)
        record = plant.run_block(gait, values, 2)
        trajectory = plant.stop_recording() if recorded else None
        after = plant.run_block(gait, values, 1)  # the walk goes on from the same state
        outcomes.append((ElectricalCoT().compute(record), record.motor_current_a, record.mean_forward_velocity_m_s,
                         ElectricalCoT().compute(after), plant.skeleton.getPositions().copy(), trajectory))
    (c0, i0, v0, a0, q0, _), (c1, i1, v1, a1, q1, trajectory) = outcomes
    assert c1 == c0 and v1 == v0 and a1 == a0
    np.testing.assert_array_equal(i1, i0)
    np.testing.assert_array_equal(q1, q0)

    tr = check_trajectory(trajectory)
    period = gait.stride_period_s(values)
    frames = 1 + int(np.ceil(round(2 * period / plant.controller_period_s) / 40))  # 25 fps = every 40 samples
    assert tr["t_s"].shape == (frames,)
    np.testing.assert_allclose(np.diff(tr["t_s"])[:-1], 0.04, atol=1e-9)
    kinds = list(tr["segment_kinds"])
    assert kinds[:4] == ["trunk"] * 4 and kinds[4:] == ["thigh", "shank", "piston", "foot"] * 4
    assert tr["contacts"].shape == (frames, 4) and tr["contacts"].any()
    # every leg's chain is connected: hip -> knee -> cylinder end -> foot
    seg = tr["segments"]
    for leg in range(4):
        thigh, shank, piston, foot = (seg[:, 4 + 4 * leg + j] for j in range(4))
        np.testing.assert_allclose(thigh[:, 1], shank[:, 0], atol=1e-12)
        np.testing.assert_allclose(shank[:, 1], piston[:, 0], atol=1e-12)
        np.testing.assert_allclose(piston[:, 1], foot.mean(axis=1), atol=1e-12)
    # the feet are where the model's closed-form kinematics put them (the frame before the last block)
    plant.reset(5)
    plant.run_block(gait, values, 2)
    plant.run_block(gait, values, 2)
    feet = plant.model.foot_positions(plant.skeleton.getPositions())
    np.testing.assert_allclose(seg[-1, [7, 11, 15, 19]].mean(axis=1)[:, [0, 2]], feet, atol=1e-12)
    # stance feet are on the ground profile (within the contact's few mm of penetration)
    gz = np.interp(seg[:, [7, 11, 15, 19]].mean(axis=2)[..., 0], tr["ground_x"], tr["ground_z"])
    depth = gz - seg[:, [7, 11, 15, 19]].mean(axis=2)[..., 2]
    assert np.all(np.abs(depth[tr["contacts"]]) < 0.01)


def test_recording_twice_or_stopping_unstarted_is_an_error(plant):
    with pytest.raises(RuntimeError, match="not recording"):
        plant.stop_recording()
    plant.start_recording()
    with pytest.raises(RuntimeError, match="already recording"):
        plant.start_recording()
    plant.stop_recording()
    with pytest.raises(ValueError, match="fps must be positive"):
        plant.start_recording(0.0)
