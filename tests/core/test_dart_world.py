"""The DART setup the simulated plants share (adaptix/sim/dart_world.py)."""

import pytest

from adaptix.sim.dart_world import physics_substeps, skeleton_world


def test_physics_substeps_per_control_period():
    assert physics_substeps(0.001, 1.0 / 3000.0) == 3
    assert physics_substeps(0.001, 0.001) == 1
    assert physics_substeps(0.002, 0.0005) == 4
    for dt in (0.0004, 0.002):  # does not divide the period; longer than it
        with pytest.raises(ValueError, match="must divide the control period"):
            physics_substeps(0.001, dt)


def test_the_world_holds_the_skeleton_alone_under_gravity():
    dart = pytest.importorskip("dartpy")
    skeleton = dart.dynamics.Skeleton("robot")
    skeleton.setSelfCollisionCheck(True)
    world = skeleton_world(skeleton, 0.00025)
    assert world.getNumSkeletons() == 1 and world.getSkeleton(0).getName() == "robot"
    assert world.getTimeStep() == 0.00025
    assert list(world.getGravity()) == [0.0, 0.0, -9.81]
    assert not skeleton.getSelfCollisionCheck()
