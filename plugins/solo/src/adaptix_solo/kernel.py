"""Solo-12's per-step work, compiled with numba: leg kinematics, ground contact, joint PD.

dartpy binds no compliant contact (docs/notes: DART's own contact is rigid), so every
physics step computes each foot's ground reaction and hands DART one vector of
generalized forces. Asking DART for four foot poses, velocities and Jacobians costs
~10 us a foot from Python; the closed form below, compiled once per machine by numba
(``cache=True``), costs well under a microsecond. Python is left with
``getPositions``/``getVelocities``, one call of ``step``, ``setForces`` and
``world.step()``.

Conventions (checked against DART and pinocchio in tests/solo/test_model.py):

* DART's FreeJoint positions are (rotation vector, base origin in world); its
  velocities are (angular velocity, linear velocity of the base origin), both in the
  world frame, so the generalized force on them is (torque about the base origin,
  force), world frame.
* Each leg is HAA (about the base x axis) -> HFE (about y) -> KFE (about y) -> foot,
  with the joint origins of the URDF (no rotation in any origin).

Ground (paper Eq. 12 extended to 3D): the ground varies along the walking direction x
in cells (stiffness, damping, slope, from adaptix.sim.ground.GroundProfile) and is
level across y. A foot below the surface feels the same spring-damper law as UPed's
feet (the core's, adaptix.sim.contact.contact_force): normal F_n = max(0, K d - c v_n);
tangential, now a 2D spring anchored at touchdown, F_t = -K u - c v_t, capped at
|F_t| <= mu F_n (Coulomb circle), the anchor slipping so that the spring carries the
capped force. numba compiles it through the core's switch (adaptix.sim.compiled);
``interpreted_step`` is the same code run by the interpreter.
"""

from __future__ import annotations

import math
from pathlib import Path

from adaptix.sim.compiled import interpreted, kernel_compiler
# the ground table's rows and lookup and the contact law are the core's (G_X, G_Z: the rows a caller fills, as
# tests/solo/test_solo_model.py does, named here too)
from adaptix.sim.drive_torque import joint_torque_nm, voltage_limited_current_a
from adaptix.sim.contact import (G_C, G_COS, G_K, G_SIN, G_X, G_Z, contact_force, ground_cell,  # noqa: F401
                                 ground_height_m, near_table_end, penetration_m)

#: numba's njit, cached in a folder keyed on this file and the core's compiled modules
njit = kernel_compiler(Path(__file__))

# Few arguments: numba's dispatch costs ~0.15 us per argument on every call, so the state,
# parameters, per-sample commands and scratch space travel in one array each.
# state st: per leg (anchor x y z, normal force) at S_LEG + 4 leg, contact flags, currents, torques
F_ANCHOR_X, F_ANCHOR_Y, F_ANCHOR_Z, F_NORMAL = range(4)
S_LEG, S_CONTACT, S_AMPS, S_TAU = 0, 16, 20, 32
N_STATE = 44
# parameters par: scalars, then the twelve PD stiffnesses and dampings
P_TPA, P_ILIMIT, P_MU, P_GX0, P_INVCELL, P_TILT_COS, P_CLEAR, P_STEER, P_STEER_MAX = range(9)
P_KP, P_KD = 9, 21
# the drive (adaptix.sim.drive): coil resistance, gear efficiencies, joint friction, bus voltage
P_RES, P_ETA_DRIVE, P_ETA_BACK, P_COULOMB, P_VISCOUS, P_VBUS = range(33, 39)
N_PARAMS = 39
# per-sample commands ctl (n x 32): joint targets, their rates, the gait's hip sweeps, their rates
C_TARGET, C_RATE, C_SWEEP, C_SWEEP_RATE = 0, 12, 24, 28
N_CTL = 32
# scratch (10 x 3): base rotation (rows 0-2), a leg's joint points (3-6), its foot Jacobian (7-9)
# recorded columns: motor currents, joint velocities, foot normal forces, generalized positions
R_AMPS, R_JOINTV, R_NORMAL, R_Q = 0, 12, 24, 28
N_REC = 46

NEED_GROUND = 1  # extend the ground table and call again (nothing changed)
FALL_SHIFT = 2  # code >> FALL_SHIFT: a fall code below
FALL_DIVERGED, FALL_TILT, FALL_TRUNK = 1, 2, 3


@njit
def rotation_matrix(q, out):
    """Rodrigues: the base rotation from DART's rotation vector q[0:3] into ``out`` (3x3)."""
    rx, ry, rz = q[0], q[1], q[2]
    angle = math.sqrt(rx * rx + ry * ry + rz * rz)
    if angle < 1e-12:
        for a in range(3):
            for b in range(3):
                out[a, b] = 1.0 if a == b else 0.0
        return
    kx, ky, kz = rx / angle, ry / angle, rz / angle
    c, s = math.cos(angle), math.sin(angle)
    t = 1.0 - c
    out[0, 0] = c + kx * kx * t
    out[0, 1] = kx * ky * t - kz * s
    out[0, 2] = kx * kz * t + ky * s
    out[1, 0] = ky * kx * t + kz * s
    out[1, 1] = c + ky * ky * t
    out[1, 2] = ky * kz * t - kx * s
    out[2, 0] = kz * kx * t - ky * s
    out[2, 1] = kz * ky * t + kx * s
    out[2, 2] = c + kz * kz * t


@njit
def leg_kinematics(q, geo, leg, points, jac):
    """Leg ``leg``'s joint points and foot Jacobian in the base frame.

    ``geo[leg]`` holds the HAA origin in the base, the HFE origin in the shoulder, the
    KFE origin in the upper leg and the foot in the lower leg (12 numbers). Writes
    ``points`` (4x3: HAA, HFE, KFE, foot) and ``jac`` (3x3: d foot / d (HAA, HFE, KFE)).
    """
    base = 6 + 3 * leg
    c1, s1 = math.cos(q[base]), math.sin(q[base])
    c2, s2 = math.cos(q[base + 1]), math.sin(q[base + 1])
    c3, s3 = math.cos(q[base + 2]), math.sin(q[base + 2])
    g = geo[leg]
    # foot in the lower leg, rotated by KFE (about y): r3 = Ry(q3) o4
    r3x = c3 * g[9] + s3 * g[11]
    r3y = g[10]
    r3z = -s3 * g[9] + c3 * g[11]
    a3x, a3y, a3z = g[6] + r3x, g[7] + r3y, g[8] + r3z  # KFE origin + r3, upper-leg frame
    # into the shoulder frame by HFE (about y)
    kx, ky, kz = c2 * g[6] + s2 * g[8], g[7], -s2 * g[6] + c2 * g[8]  # knee relative to HFE
    fx, fy, fz = c2 * a3x + s2 * a3z, a3y, -s2 * a3x + c2 * a3z  # foot relative to HFE
    r3sx, r3sz = c2 * r3x + s2 * r3z, -s2 * r3x + c2 * r3z  # r3 in the shoulder frame
    # shoulder-frame points relative to HAA (HFE origin o2, knee o2 + k, foot o2 + f), into the base by HAA
    hx, hy, hz = g[3], g[4], g[5]
    points[0, 0], points[0, 1], points[0, 2] = g[0], g[1], g[2]
    points[1, 0], points[1, 1], points[1, 2] = g[0] + hx, g[1] + c1 * hy - s1 * hz, g[2] + s1 * hy + c1 * hz
    py, pz = hy + ky, hz + kz
    points[2, 0], points[2, 1], points[2, 2] = g[0] + hx + kx, g[1] + c1 * py - s1 * pz, g[2] + s1 * py + c1 * pz
    py, pz = hy + fy, hz + fz
    points[3, 0], points[3, 1], points[3, 2] = g[0] + hx + fx, g[1] + c1 * py - s1 * pz, g[2] + s1 * py + c1 * pz
    # d foot / d q1 = e_x x (foot - HAA)
    dy, dz = points[3, 1] - g[1], points[3, 2] - g[2]
    jac[0, 0], jac[1, 0], jac[2, 0] = 0.0, -dz, dy
    # d foot / d q2 = Rx(q1) (e_y x f); e_y x (x, y, z) = (z, 0, -x)
    ux, uy, uz = fz, 0.0, -fx
    jac[0, 1], jac[1, 1], jac[2, 1] = ux, c1 * uy - s1 * uz, s1 * uy + c1 * uz
    # d foot / d q3 = Rx(q1) Ry(q2) (e_y x r3) = Rx(q1) (e_y x r3 in the shoulder frame)
    ux, uy, uz = r3sz, 0.0, -r3sx
    jac[0, 2], jac[1, 2], jac[2, 2] = ux, c1 * uy - s1 * uz, s1 * uy + c1 * uz


@njit
def _end_of_sample(j, q, v, st, gnd, par, rec, record):
    """Fall checks and the recorded row of sample j (post-step q, v); returns a fall code."""
    total = 0.0
    for x in q:
        total += x
    for x in v:
        total += x
    if not math.isfinite(total) or abs(v[3]) + abs(v[4]) + abs(v[5]) > 1e2:
        return FALL_DIVERGED
    # tilt: the base's z axis against the world's vertical, R[2, 2] from the rotation vector
    rx, ry, rz = q[0], q[1], q[2]
    angle = math.sqrt(rx * rx + ry * ry + rz * rz)
    r22 = 1.0
    if angle > 1e-12:
        kz = rz / angle
        r22 = math.cos(angle) + kz * kz * (1.0 - math.cos(angle))
    if r22 < par[P_TILT_COS]:
        return FALL_TILT
    if q[5] - ground_height_m(gnd, ground_cell(gnd, q[3], par[P_GX0], par[P_INVCELL]), q[3]) < par[P_CLEAR]:
        return FALL_TRUNK
    if record:
        for k in range(12):
            rec[j, R_AMPS + k] = st[S_AMPS + k]
            rec[j, R_JOINTV + k] = v[6 + k]
        for i in range(4):
            rec[j, R_NORMAL + i] = st[S_LEG + 4 * i + F_NORMAL]
        for k in range(18):
            rec[j, R_Q + k] = q[k]
    return 0


@njit
def end_of_sample(j, q, v, st, gnd, par, rec, record):
    """``_end_of_sample`` on its own (after the last physics step of a walk), shifted like ``step``'s codes."""
    return _end_of_sample(j, q, v, st, gnd, par, rec, record) << FALL_SHIFT


@njit
def step(j, sub, q, v, f, st, geo, gnd, par, ctl, scratch, rec, record):
    """One physics step of controller sample j (substep ``sub``): returns 0 or a code above.

    At ``sub == 0`` (and j > 0) it first closes sample j - 1 (fall checks, recording),
    then runs the joint PD of sample j: I = clip((kp (q* - q) + kd (qd* - qd)) / (R_G k_t),
    +-I_max), torque R_G k_t I held for the substeps of the sample. Writes the
    generalized forces into ``f``.

    Heading: the gait has no steering and a trot's diagonal pairs leave a small yaw each
    stride, so a proportional heading loop (as the robot's IMU-based controller would)
    lengthens the sweeps of the legs on the side the robot turned to and shortens the
    other side's: HFE target += side c sweep, c = clip(P_STEER yaw, +-P_STEER_MAX),
    side +1 for the left legs (FL, HL), -1 for the right ones.
    """
    gx0, inv_cell = par[P_GX0], par[P_INVCELL]
    rot, points, jac = scratch[0:3], scratch[3:7], scratch[7:10]
    rotation_matrix(q, rot)
    # the ground table must reach past every foot (extending it is Python's job): check first
    for i in range(4):
        leg_kinematics(q, geo, i, points, jac)
        fx = q[3] + rot[0, 0] * points[3, 0] + rot[0, 1] * points[3, 1] + rot[0, 2] * points[3, 2]
        if near_table_end(gnd, fx, gx0, inv_cell):
            return NEED_GROUND
    if sub == 0:
        if j > 0:
            fall = _end_of_sample(j - 1, q, v, st, gnd, par, rec, record)
            if fall:
                return fall << FALL_SHIFT
        tpa, ilimit = par[P_TPA], par[P_ILIMIT]
        steer = par[P_STEER] * math.atan2(rot[1, 0], rot[0, 0])
        limit = par[P_STEER_MAX]
        steer = limit if steer > limit else (-limit if steer < -limit else steer)
        for k in range(12):
            target, target_velocity = ctl[j, C_TARGET + k], ctl[j, C_RATE + k]
            if k % 3 == 1:  # HFE: the heading loop
                leg = k // 3
                side = steer if leg % 2 == 0 else -steer
                target += side * ctl[j, C_SWEEP + leg]
                target_velocity += side * ctl[j, C_SWEEP_RATE + leg]
            cmd = (par[P_KP + k] * (target - q[6 + k]) + par[P_KD + k] * (target_velocity - v[6 + k])) / tpa
            cmd = ilimit if cmd > ilimit else (-ilimit if cmd < -ilimit else cmd)
            cmd = voltage_limited_current_a(cmd, v[6 + k], par[P_RES], tpa, par[P_VBUS])
            st[S_AMPS + k] = cmd
            st[S_TAU + k] = cmd * tpa
    for k in range(6):
        f[k] = 0.0
    for k in range(12):  # the current through the gear's losses and the joint's friction
        f[6 + k] = joint_torque_nm(st[S_AMPS + k], v[6 + k], par[P_TPA], par[P_ETA_DRIVE], par[P_ETA_BACK],
                                   par[P_COULOMB], par[P_VISCOUS])
    mu = par[P_MU]
    wx, wy, wz = v[0], v[1], v[2]
    for i in range(4):
        leg_kinematics(q, geo, i, points, jac)
        pbx, pby, pbz = points[3, 0], points[3, 1], points[3, 2]
        rx = rot[0, 0] * pbx + rot[0, 1] * pby + rot[0, 2] * pbz  # foot relative to the base origin, world
        ry = rot[1, 0] * pbx + rot[1, 1] * pby + rot[1, 2] * pbz
        rz = rot[2, 0] * pbx + rot[2, 1] * pby + rot[2, 2] * pbz
        px, py, pz = q[3] + rx, q[4] + ry, q[5] + rz
        cell = ground_cell(gnd, px, gx0, inv_cell)
        ca, sa = gnd[G_COS, cell], gnd[G_SIN, cell]
        depth = penetration_m(gnd, cell, px, pz)
        leg = S_LEG + 4 * i
        if depth <= 0.0:
            st[S_CONTACT + i] = 0.0
            st[leg + F_NORMAL] = 0.0
            continue
        # foot velocity, world: v_base + w x r + R J qd_leg
        base = 6 + 3 * i
        lx = jac[0, 0] * v[base] + jac[0, 1] * v[base + 1] + jac[0, 2] * v[base + 2]
        ly = jac[1, 0] * v[base] + jac[1, 1] * v[base + 1] + jac[1, 2] * v[base + 2]
        lz = jac[2, 0] * v[base] + jac[2, 1] * v[base + 1] + jac[2, 2] * v[base + 2]
        vx = v[3] + wy * rz - wz * ry + rot[0, 0] * lx + rot[0, 1] * ly + rot[0, 2] * lz
        vy = v[4] + wz * rx - wx * rz + rot[1, 0] * lx + rot[1, 1] * ly + rot[1, 2] * lz
        vz = v[5] + wx * ry - wy * rx + rot[2, 0] * lx + rot[2, 1] * ly + rot[2, 2] * lz
        if st[S_CONTACT + i] == 0.0:  # touchdown: anchor the tangential spring
            st[S_CONTACT + i] = 1.0
            st[leg + F_ANCHOR_X], st[leg + F_ANCHOR_Y], st[leg + F_ANCHOR_Z] = px, py, pz
        k = gnd[G_K, cell]
        c = gnd[G_C, cell]
        # surface frame: t1 along the slope (x-z plane), t2 = y, n = (-sin, 0, cos)
        ex, ey, ez = px - st[leg + F_ANCHOR_X], py - st[leg + F_ANCHOR_Y], pz - st[leg + F_ANCHOR_Z]
        u1 = ex * ca + ez * sa
        u2 = ey
        fn, t1, t2, sliding = contact_force(depth, -vx * sa + vz * ca, u1, u2, vx * ca + vz * sa, vy, k, c, mu)
        if sliding:  # Coulomb circle; the anchor slips so that the spring carries the capped force
            s1 = u1 + t1 / k
            s2 = u2 + t2 / k
            st[leg + F_ANCHOR_X] += s1 * ca
            st[leg + F_ANCHOR_Y] += s2
            st[leg + F_ANCHOR_Z] += s1 * sa
        st[leg + F_NORMAL] = fn
        gx = t1 * ca - fn * sa
        gy = t2
        gz = t1 * sa + fn * ca
        # generalized force: (r x F, F) on the free joint, J^T R^T F on the leg joints
        f[0] += ry * gz - rz * gy
        f[1] += rz * gx - rx * gz
        f[2] += rx * gy - ry * gx
        f[3] += gx
        f[4] += gy
        f[5] += gz
        bx = rot[0, 0] * gx + rot[1, 0] * gy + rot[2, 0] * gz
        by = rot[0, 1] * gx + rot[1, 1] * gy + rot[2, 1] * gz
        bz = rot[0, 2] * gx + rot[1, 2] * gy + rot[2, 2] * gz
        for col in range(3):
            f[base + col] += jac[0, col] * bx + jac[1, col] * by + jac[2, col] * bz
    return 0


#: the same step and end-of-sample check run by the interpreter, with the core's functions they call
interpreted_step = interpreted(step)
interpreted_end_of_sample = interpreted(end_of_sample)
