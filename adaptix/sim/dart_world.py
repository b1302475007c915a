"""The DART setup that every plant simulating one robot (one skeleton) shares.

UPed and Solo-12 each compute their contacts in their own step kernel and let DART
integrate the multibody, several physics steps per control period; the world they
step and the check of that step are the same, and are here.
"""

from __future__ import annotations


def physics_substeps(control_period_s: float, dt_s: float) -> int:
    """Physics steps of ``dt_s`` per control period (s); a dt that does not divide the period
    is an error (the controller's command is held over whole steps)."""
    ratio = control_period_s / dt_s
    if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
        raise ValueError(f"dt_s = {dt_s} s must divide the control period {control_period_s} s")
    return int(round(ratio))


def skeleton_world(skeleton, dt_s: float):
    """A DART world holding ``skeleton`` alone, under gravity (9.81 m/s^2 along -z), time step ``dt_s``
    (s), without self-collision checks (the plants' kernels compute the only contacts, the feet's)."""
    import dartpy as dart  # imported here: the core imports without DART

    world = dart.simulation.World()
    world.setGravity([0.0, 0.0, -9.81])
    world.setTimeStep(dt_s)
    world.addSkeleton(skeleton)
    skeleton.setSelfCollisionCheck(False)
    return world


__all__ = ["physics_substeps", "skeleton_world"]
