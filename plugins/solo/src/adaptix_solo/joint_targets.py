"""What Solo-12's joint PD is asked to track: a quadruped gait's hip sweeps mapped onto twelve joints.

A gait of plugins/gaits sweeps one hip angle per leg (leg order front_left, front_right,
hind_left, hind_right; 0 = foot below the hip, positive = foot backward; a stance leg sweeps
-r -> +r) and says which legs swing (``swing_mask``; else a leg whose sweep decreases is
swinging). The sweep drives each leg's HFE joint about its stance pose; this module adds what a
point-foot 3D leg needs, in closed form and apart from the simulation, so that it is read and
tested alone:

* stance pose: knee flexion kappa (``knee_rest_angle``) with the hip at -kappa/2 of it,
  which puts the foot straight below the HFE axis (equal 0.16 m segments); the front
  knees point backward and the hind knees forward, as the robot stands; the flexion is
  split between the front and the hind knees by ``knee_rest_angle_asymmetry``:
  kappa (1 - b) front, kappa (1 + b) hind (b = 0, the default, is the symmetric stance);
* swing: the knee flexes by a further Delta * sin(pi s) over the swing (s from 0 to 1),
  the hip by Delta/2, so the foot rises straight up by ``step_height`` at mid-swing:
  Delta = 2 acos(cos(kappa/2) - h/(2 l)) - kappa for segment length l;
* the PD gains: the knee's is its virtual stiffness (``knee_stiffness``), split between
  the front and the hind knees by ``knee_stiffness_asymmetry``: k (1 - a) front,
  k (1 + a) hind.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from adaptix.plant import Gait, LegLayout
from adaptix.sim.gait_sampling import sample_gait, swing_intervals

from .settings import Solo12Settings

#: Which legs (in the gait's order) are front legs: their knees point backward, the hind ones' forward.
FRONT = np.array([True, True, False, False])


def stance_pose(knee_flexion_rad: float | np.ndarray) -> np.ndarray:
    """Joint angles (12, rad; leg order, HAA/HFE/KFE) with the feet straight below the HFE axes at
    knee flexion kappa (rad: one for every leg, or one per leg in leg order)."""
    flexion = np.broadcast_to(np.asarray(knee_flexion_rad, dtype=float), (4,))
    pose = np.zeros(12)
    for leg in range(4):
        sign = 1.0 if FRONT[leg] else -1.0  # front knees point backward, hind knees forward
        pose[3 * leg + 1] = sign * flexion[leg] / 2.0
        pose[3 * leg + 2] = -sign * flexion[leg]
    return pose


def knee_flexions_rad(values_si: Mapping[str, float]) -> np.ndarray:
    """Each leg's stance knee flexion (4, rad; leg order): ``knee_rest_angle`` kappa split by
    ``knee_rest_angle_asymmetry`` b, kappa (1 - b) front and kappa (1 + b) hind."""
    kappa = float(values_si["knee_rest_angle"])
    b = float(values_si.get("knee_rest_angle_asymmetry", 0.0))
    return kappa * np.where(FRONT, 1.0 - b, 1.0 + b)


def swing_knee_flexion_rad(knee_flexion_rad: float, step_height_m: float, segment_length_m: float) -> float:
    """Delta (rad): the extra knee flexion that lifts the foot by ``step_height_m`` (hip following by
    Delta/2), for thigh and shank of ``segment_length_m`` each."""
    c = math.cos(knee_flexion_rad / 2.0) - step_height_m / (2.0 * segment_length_m)
    c = min(max(c, math.cos(math.radians(160.0) / 2.0)), 1.0)  # at most 160 deg of flexion
    return max(2.0 * math.acos(c) - knee_flexion_rad, 0.0)


def swing_progress(swing: np.ndarray, period_samples: int) -> tuple[np.ndarray, np.ndarray]:
    """Progress s in [0, 1) through each swing and the swing's length (samples).

    ``swing`` is the (m, legs) mask of a window that starts and ends ``period_samples``
    beyond the block, so every swing inside the block is seen whole.
    """
    progress = np.zeros(swing.shape)
    length = np.ones(swing.shape)
    for leg in range(swing.shape[1]):
        for start, stop in swing_intervals(swing, leg):
            progress[start:stop, leg] = (np.arange(stop - start) + 0.5) / (stop - start)
            length[start:stop, leg] = stop - start
    return progress[period_samples:-period_samples], length[period_samples:-period_samples]


def joint_targets(gait: Gait, values_si: Mapping[str, float], n: int, legs: LegLayout, controller_period_s: float,
                  segment_length_m: float):
    """Joint position and velocity targets (n x 12, rad and rad/s), the swing flags (n x 4) and the
    gait's hip sweeps and their rates (n x 4, for the heading loop) of a block of ``n`` control
    samples of ``controller_period_s``."""
    gait.fit(legs)
    ts = controller_period_s
    period = gait.stride_period_s(values_si)
    margin = int(math.ceil(period / ts)) + 1
    t = ts * np.arange(-margin, n + margin)
    gait_samples = sample_gait(gait, values_si, t)  # without a swing mask: a leg whose sweep decreases swings
    sweep, sweep_velocity, swing = gait_samples.targets, gait_samples.velocities, gait_samples.swing
    if sweep.shape != (t.size, 4):
        raise ValueError(
            f"gait {type(gait).__name__} gives {sweep.shape[1:]} targets per sample; solo12 needs the 4 hip "
            f"sweeps of a quadruped gait, leg order front_left, front_right, hind_left, hind_right")
    progress, length = swing_progress(swing, margin)
    inner = slice(margin, margin + n)
    sweep, sweep_velocity, swing = sweep[inner], sweep_velocity[inner], swing[inner]
    kappa = knee_flexions_rad(values_si)
    step_height_m = float(values_si["step_height"])
    delta = np.array([swing_knee_flexion_rad(float(k), step_height_m, segment_length_m) for k in kappa])
    bump = np.where(swing, np.sin(np.pi * progress), 0.0)
    bump_rate = np.where(swing, np.pi * np.cos(np.pi * progress) / (length * ts), 0.0)
    flexion = kappa + delta * bump
    flexion_rate = delta * bump_rate
    sign = np.where(FRONT, 1.0, -1.0)
    targets = np.zeros((n, 12))
    velocities = np.zeros((n, 12))
    targets[:, 1::3] = sign * flexion / 2.0 + sweep
    targets[:, 2::3] = -sign * flexion
    velocities[:, 1::3] = sign * flexion_rate / 2.0 + sweep_velocity
    velocities[:, 2::3] = -sign * flexion_rate
    return targets, velocities, swing, sweep, sweep_velocity


def pd_gains(settings: Solo12Settings, values_si: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
    """PD stiffness (N m/rad) and damping (N m s/rad) per joint (leg order, HAA/HFE/KFE): the knee's
    stiffness from the parameters, the rest from ``settings``."""
    s = settings
    k = float(values_si.get("knee_stiffness", 8.0))
    a = float(values_si.get("knee_stiffness_asymmetry", 0.0))
    kp = np.empty(12)
    kd = np.empty(12)
    for leg in range(4):
        kp[3 * leg:3 * leg + 3] = (s.abduction_kp_nm_per_rad, s.hip_kp_nm_per_rad, k * (1.0 - a if FRONT[leg] else 1.0 + a))
        kd[3 * leg:3 * leg + 3] = (s.abduction_kd_nms_per_rad, s.hip_kd_nms_per_rad, s.knee_kd_nms_per_rad)
    return kp, kd
