"""Solo-12's control loop: per control sample, the compiled kernel's physics steps and DART's integration.

The hot loop of the plant, apart from what the plant decides (targets, gains, recording), so
that its cost and its state are in one place: the arrays the kernel reads (kernel.P_* parameters,
kernel.C_* control samples) are packed once per walk, and the loop itself only steps.
"""

from __future__ import annotations

import math

import numpy as np

from . import kernel
from .attitude import trunk_attitude
from .description import ActuatorConstants
from .settings import Solo12Settings


def kernel_parameters(settings: Solo12Settings, actuator: ActuatorConstants, ground, current_limit_a: float,
                      kp: np.ndarray, kd: np.ndarray) -> np.ndarray:
    """The kernel's parameter vector (kernel.P_* entries, SI) for a walk with PD gains ``kp``, ``kd`` (12)."""
    par = np.zeros(kernel.N_PARAMS)
    par[kernel.P_TPA] = actuator.torque_per_amp_nm
    par[kernel.P_ILIMIT] = current_limit_a
    par[kernel.P_MU] = settings.friction_coefficient
    par[kernel.P_GX0] = ground.start_x_m
    par[kernel.P_INVCELL] = 1.0 / ground.cell_length_m
    par[kernel.P_TILT_COS] = math.cos(math.radians(settings.tilt_limit_deg))
    par[kernel.P_CLEAR] = settings.min_trunk_clearance_m
    par[kernel.P_STEER] = settings.heading_gain_per_rad
    par[kernel.P_STEER_MAX] = settings.heading_max_fraction
    par[kernel.P_KP:kernel.P_KP + 12] = kp
    par[kernel.P_KD:kernel.P_KD + 12] = kd
    par[kernel.P_RES] = actuator.resistance_ohm
    par[[kernel.P_ETA_DRIVE, kernel.P_ETA_BACK, kernel.P_COULOMB, kernel.P_VISCOUS, kernel.P_VBUS]] = (
        settings.kernel_figures())
    return par


def control_samples(targets: np.ndarray, target_velocities: np.ndarray, sweep: np.ndarray | None,
                    sweep_velocity: np.ndarray | None) -> np.ndarray:
    """The kernel's control rows (kernel.C_* columns): joint targets and rates (n x 12), the gait's hip
    sweeps and rates (n x 4) for the heading loop, zero when None (standing has nothing to steer)."""
    ctl = np.zeros((len(targets), kernel.N_CTL))
    ctl[:, kernel.C_TARGET:kernel.C_TARGET + 12] = targets
    ctl[:, kernel.C_RATE:kernel.C_RATE + 12] = target_velocities
    if sweep is not None:
        ctl[:, kernel.C_SWEEP:kernel.C_SWEEP + 4] = sweep
        ctl[:, kernel.C_SWEEP_RATE:kernel.C_SWEEP_RATE + 4] = sweep_velocity
    return ctl


def step_samples(skeleton, ground, geometry: np.ndarray, par: np.ndarray, ctl: np.ndarray, state: np.ndarray,
                 forces: np.ndarray, substeps: int, dt_s: float, record: bool, attitude=None
                 ) -> tuple[np.ndarray, int, int]:
    """Walk the control samples ``ctl``; return the recorded rows (kernel.R_* columns; none unless
    ``record``), the number of samples walked and the fall code (kernel.FALL_*, 0: no fall).

    ``state`` (kernel.S_*) and ``forces`` carry over between calls; ``ground`` is extended when a
    foot reaches its end. ``attitude`` (the gait's trunk-attitude PD, plugins/gaits/attitude.py; None:
    open loop) adds its offsets to every leg's abduction and hip targets at each control sample, from
    the trunk's roll, pitch and rates at the sample's start (``trunk_attitude``): a stance leg's torques
    the trunk, a swing leg's places its foot (applied to the scheduled stance legs only, the pace at
    105 deg/s rolled +-14 deg and kept 35% of its stance contact; on all four, +-4 deg and 85%). A PD
    that ``steers`` adds its yaw offset to the front abductions and takes it from the hind ones, and
    the kernel's heading loop is off for the walk (``par``'s steering gain set to 0).
    """
    sk = skeleton
    n = len(ctl)
    gnd = np.array(ground.as_lists())
    geo = geometry
    rec = np.zeros((n if record else 0, kernel.N_REC))
    st = state
    scratch = np.zeros((10, 3))
    step, need_ground, shift = kernel.step, kernel.NEED_GROUND, kernel.FALL_SHIFT
    set_forces, get_q, get_v = sk.setForces, sk.getPositions, sk.getVelocities
    # World.step() without its collision and constraint passes (no DART contacts, no enforced limits:
    # the same semi-implicit Euler step, bit for bit, ~6 us cheaper)
    dynamics, integrate_v, integrate_q = sk.computeForwardDynamics, sk.integrateVelocities, sk.integratePositions
    dt = dt_s
    q = get_q()
    v = get_v()
    done = n
    fall = 0
    rot = np.empty((3, 3))
    steers = attitude is not None and getattr(attitude, "steers", False)
    if steers:
        par[kernel.P_STEER] = 0.0
    front_hind = np.array([1.0, 1.0, -1.0, -1.0])  # leg order FL, FR, HL, HR
    for j in range(n):
        if attitude is not None:  # the IMU's attitude at the sample, into every leg's targets
            kernel.rotation_matrix(q, rot)
            abduction, hip = attitude.stance_offsets(*trunk_attitude(rot, v))
            if steers:  # yaw from the walking direction x and its rate (the angular velocity's z, world)
                abduction = abduction + front_hind * attitude.yaw_offset(math.atan2(rot[1, 0], rot[0, 0]), v[2])
            ctl[j, kernel.C_TARGET:kernel.C_TARGET + 12:3] += abduction
            ctl[j, kernel.C_TARGET + 1:kernel.C_TARGET + 12:3] += hip
        for sub in range(substeps):
            code = step(j, sub, q, v, forces, st, geo, gnd, par, ctl, scratch, rec, record)
            if code:
                while code == need_ground:
                    ground.extend()
                    gnd = np.array(ground.as_lists())
                    code = step(j, sub, q, v, forces, st, geo, gnd, par, ctl, scratch, rec, record)
                if code >> shift:  # sample j - 1 ended in a fall
                    fall = code >> shift
                    done = j
                    break
            set_forces(forces)
            dynamics()
            integrate_v(dt)
            integrate_q(dt)
            q = get_q()
            v = get_v()
        if fall:
            break
    if not fall and n:
        fall = kernel.end_of_sample(n - 1, q, v, st, gnd, par, rec, record) >> shift
        if fall:
            done = n - 1
    return rec[:done], done, fall


def fall_reason(fall: int, tilt_limit_deg: float) -> str:
    """Why the robot is down, from a fall code of ``step_samples``."""
    return {kernel.FALL_DIVERGED: "simulation diverged (non-finite or runaway state)",
            kernel.FALL_TILT: f"trunk tilted beyond {tilt_limit_deg} deg",
            kernel.FALL_TRUNK: "trunk on the ground"}[fall]
