"""The per-step work of ``UPedPlant._walk`` compiled with numba (issue #3, section 6).

numba (a well-kept JIT compiler for numerical Python, LLVM-based) compiles ``step``
below to machine code once per machine (``cache=True`` keeps the compiled code in
``__pycache__``, so spawned worker processes load it instead of compiling again). It
is the scalar loop of ``UPedPlant._walk_python`` line for line, in the same order of
operations, so both give the same numbers: per physics step it does everything that
does not call DART (valves and the hip PID at the start of a controller sample, the
closed-form foot kinematics, the ground lookup, the contact law, the piston, rod-side
and end-stop forces, and, at the end of a sample, the fall checks and the recording).
Python is left with ``getPositions``/``getVelocities``, one call of ``step``,
``setForces`` and ``world.step()``, plus the rare ``GroundProfile.extend()`` and
piston damping switches that ``step`` asks for in its return code.

State lives in preallocated arrays (columns below), updated in place: no allocation
per step.
"""

from __future__ import annotations

import math

try:
    from numba import njit
except ImportError as exc:  # a project dependency; without it only kernel = "python" works
    NUMBA_MISSING = f"the UPed numba kernel needs numba ({exc}); pip install numba, or set kernel = 'python'"

    def njit(**options):
        def decorate(function):
            def unavailable(*args, **kwargs):
                raise ImportError(NUMBA_MISSING)

            return unavailable

        return decorate
else:
    NUMBA_MISSING = ""

# float state, one row per leg
F_ANCHOR_X, F_ANCHOR_Z, F_VALVE_REF, F_ROD_P, F_ROD_X, F_NORMAL, F_TAU, F_AMPS, F_INTEGRAL = range(9)
N_FSTATE = 9
# int state, one row per leg
I_CONTACT, I_MODE, I_LIMITING, I_DAMPING = range(4)  # I_DAMPING: 0 keep, 1 set c_base + c_lim, 2 set c_base
N_ISTATE = 4
# scalar parameters
(P_KP, P_KI, P_KD, P_ILIM, P_TS, P_ILIMIT, P_TPA, P_PTD, P_AREA, P_CHAMBER, P_PATM, P_KLIN, P_OPEN,
 P_ROD_AREA, P_SUPPLY, P_DEAD, P_KEEP, P_VFAST, P_VCUSH, P_CUSHION, P_CLIM, P_MU, P_PENALTY, P_STOPK,
 P_STOPC, P_STROKE, P_PITCH, P_CLEAR, P_GX0, P_INVCELL, P_MAXCOMP) = range(31)
N_PARAMS = 31
# ground table rows (as GroundProfile.as_lists)
G_Z, G_TAN, G_X, G_COS, G_SIN, G_K, G_C = range(7)
# leg geometry columns; leg dof columns
L_OX, L_OZ, L_P0, L_K0, L_L1, L_L2 = range(6)
D_HIP, D_KNEE, D_PISTON = range(3)
# recorded columns (float); contacts are recorded separately
R_AMPS, R_HIPV, R_NORMAL, R_STROKE, R_PITCH = 0, 4, 8, 12, 16
N_REC = 17

# return codes
NEED_GROUND = 1  # extend the ground and call again (nothing changed)
DAMPING = 2  # piston damping switches in column I_DAMPING
FALL_SHIFT = 3  # code >> FALL_SHIFT: 1 diverged, 2 pitch, 3 trunk on the ground
FALL_DIVERGED, FALL_PITCH, FALL_TRUNK = 1, 2, 3

VALVE_CLOSED, VALVE_SUPPLY, VALVE_VENT, VALVE_RETRACT = 0, 1, 2, 3


@njit(cache=True)
def _end_of_sample(j, q, v, fs, ist, dofs, gnd, par, rec, rec_contact, record):
    """Largest stance compression, fall checks and the recorded row of sample j (post-step q, v)."""
    ncells = gnd.shape[1]
    for i in range(4):
        if ist[i, I_MODE] == VALVE_CLOSED and q[dofs[i, D_PISTON]] > par[P_MAXCOMP]:
            par[P_MAXCOMP] = q[dofs[i, D_PISTON]]
    sq = 0.0
    for x in q:
        sq += x
    sv = 0.0
    for x in v:
        sv += x
    fall = 0
    if not (math.isfinite(sq) and math.isfinite(sv)) or abs(v[0]) + abs(v[1]) + abs(v[2]) > 1e3:
        fall = FALL_DIVERGED
    elif abs(q[2]) > par[P_PITCH]:
        fall = FALL_PITCH
    else:
        cell = min(max(int((q[0] - par[P_GX0]) * par[P_INVCELL]), 0), ncells - 1)
        if q[1] - (gnd[G_Z, cell] + gnd[G_TAN, cell] * (q[0] - gnd[G_X, cell])) < par[P_CLEAR]:
            fall = FALL_TRUNK
    if record:
        for i in range(4):
            rec[j, R_AMPS + i] = fs[i, F_AMPS]
            rec[j, R_HIPV + i] = v[dofs[i, D_HIP]]
            rec[j, R_NORMAL + i] = fs[i, F_NORMAL]
            rec[j, R_STROKE + i] = q[dofs[i, D_PISTON]]
            rec_contact[j, i] = ist[i, I_CONTACT]
        rec[j, R_PITCH] = q[2]
    return fall


@njit(cache=True)
def end_of_sample(j, q, v, fs, ist, dofs, gnd, par, rec, rec_contact, record):
    """``_end_of_sample`` on its own (after the last physics step of a walk); returns a fall code."""
    return _end_of_sample(j, q, v, fs, ist, dofs, gnd, par, rec, rec_contact, record) << FALL_SHIFT


@njit(cache=True)
def step(j, sub, q, v, f, fs, ist, dofs, geo, gnd, par, targets, target_velocities, modes,
         rec, rec_contact, record):
    """One physics step of sample j (substep ``sub``): returns 0, or the codes above.

    At ``sub == 0`` and j > 0 it first closes sample j - 1 (fall checks, recording), then
    sets the valves and runs the hip PID of sample j. Writes the generalized forces to f.
    """
    ncells = gnd.shape[1]
    gx0, inv_cell = par[P_GX0], par[P_INVCELL]
    b = -q[2]  # trunk angle about +y (DART's pitch is about -y)
    cb, sb = math.cos(b), math.sin(b)
    x, z = q[0], q[1]
    # the ground table must reach past every foot (GroundProfile.extend() is Python): check first
    for i in range(4):
        h, kn, pi = dofs[i, D_HIP], dofs[i, D_KNEE], dofs[i, D_PISTON]
        hx = x + cb * geo[i, L_OX] + sb * geo[i, L_OZ]
        b1 = b + geo[i, L_P0] + q[h]
        b2 = b1 + geo[i, L_K0] + q[kn]
        fx = hx - geo[i, L_L1] * math.sin(b1) - (geo[i, L_L2] - q[pi]) * math.sin(b2)
        if int((fx - gx0) * inv_cell) >= ncells - 2:
            return NEED_GROUND
    if sub == 0:
        if j > 0:
            fall = _end_of_sample(j - 1, q, v, fs, ist, dofs, gnd, par, rec, rec_contact, record)
            if fall:
                return fall << FALL_SHIFT
        # -- valves, commanded by gait phase: closing traps the gas at P_td and the current stroke
        for i in range(4):
            m = modes[j, i]
            if m == VALVE_CLOSED and ist[i, I_MODE] != VALVE_CLOSED:
                fs[i, F_VALVE_REF] = q[dofs[i, D_PISTON]]
            ist[i, I_MODE] = m
        # -- hip PID at the controller period (current command, anti-windup, limits)
        ki, ts, ilim, ilimit = par[P_KI], par[P_TS], par[P_ILIM], par[P_ILIMIT]
        for i in range(4):
            h = dofs[i, D_HIP]
            error = targets[j, i] - q[h]
            integ = fs[i, F_INTEGRAL] + ki * error * ts
            integ = ilim if integ > ilim else (-ilim if integ < -ilim else integ)
            fs[i, F_INTEGRAL] = integ
            cmd = par[P_KP] * error + integ + par[P_KD] * (target_velocities[j, i] - v[h])
            cmd = ilimit if cmd > ilimit else (-ilimit if cmd < -ilimit else cmd)
            fs[i, F_AMPS] = cmd
            fs[i, F_TAU] = cmd * par[P_TPA]
    code = 0
    mu = par[P_MU]
    penalty_stop = par[P_PENALTY] != 0.0
    stop_k, stop_c, stroke = par[P_STOPK], par[P_STOPC], par[P_STROKE]
    p_atm, k_lin, dead, keep = par[P_PATM], par[P_KLIN], par[P_DEAD], par[P_KEEP]
    bd = -v[2]
    fx_sum = fz_sum = moment = 0.0
    for i in range(4):
        h, kn, pi = dofs[i, D_HIP], dofs[i, D_KNEE], dofs[i, D_PISTON]
        oxi, ozi, l1, l2 = geo[i, L_OX], geo[i, L_OZ], geo[i, L_L1], geo[i, L_L2]
        hx = x + cb * oxi + sb * ozi
        hz = z - sb * oxi + cb * ozi
        b1 = b + geo[i, L_P0] + q[h]
        b2 = b1 + geo[i, L_K0] + q[kn]
        s = q[pi]
        ls1, lc1 = l1 * math.sin(b1), l1 * math.cos(b1)
        s2, c2 = math.sin(b2), math.cos(b2)
        ell = l2 - s
        kx = hx - ls1
        kz = hz - lc1
        fx = kx - ell * s2
        fz = kz - ell * c2
        cell = int((fx - gx0) * inv_cell)
        if cell < 0:
            cell = 0
        ca, sa = gnd[G_COS, cell], gnd[G_SIN, cell]
        depth = (gnd[G_Z, cell] + gnd[G_TAN, cell] * (fx - gnd[G_X, cell]) - fz) * ca
        if depth > 0.0:
            b1d = bd + v[h]
            b2d = b1d + v[kn]
            sd = v[pi]
            fxd = v[0] + bd * (hz - z) - lc1 * b1d - ell * c2 * b2d + sd * s2
            fzd = v[1] - bd * (hx - x) + ls1 * b1d + ell * s2 * b2d + sd * c2
            if ist[i, I_CONTACT] == 0:  # touchdown: anchor the tangential spring
                ist[i, I_CONTACT] = 1
                fs[i, F_ANCHOR_X] = fx
                fs[i, F_ANCHOR_Z] = fz
            k = gnd[G_K, cell]
            c = gnd[G_C, cell]
            stretch = (fx - fs[i, F_ANCHOR_X]) * ca + (fz - fs[i, F_ANCHOR_Z]) * sa
            # physics.foot_contact_force
            fn = k * depth - c * (-fxd * sa + fzd * ca)
            if fn < 0.0:
                fn = 0.0
            ft = -k * stretch - c * (fxd * ca + fzd * sa)
            cap = mu * fn
            sliding = False
            if ft > cap:
                ft = cap
                sliding = True
            elif ft < -cap:
                ft = -cap
                sliding = True
            if sliding:  # the tangential spring slips so that it carries the Coulomb force
                shift = stretch + ft / k
                fs[i, F_ANCHOR_X] += shift * ca
                fs[i, F_ANCHOR_Z] += shift * sa
            fs[i, F_NORMAL] = fn
            wx = ft * ca - fn * sa
            wz = fn * ca + ft * sa
            fx_sum += wx
            fz_sum += wz
            moment += wx * (fz - z) - wz * (fx - x)
            f[h] = wx * (fz - hz) - wz * (fx - hx) + fs[i, F_TAU]
            f[kn] = wx * (fz - kz) - wz * (fx - kx)
            fp = wx * s2 + wz * c2
        else:
            ist[i, I_CONTACT] = 0
            fs[i, F_NORMAL] = 0.0
            f[h] = fs[i, F_TAU]
            f[kn] = 0.0
            fp = 0.0
        if penalty_stop:  # hard stops as stiff one-sided spring-dampers
            if s < 0.0:
                fp -= stop_k * s + stop_c * v[pi]
            elif s > stroke:
                fp -= stop_k * (s - stroke) + stop_c * v[pi]
        m = ist[i, I_MODE]
        # rod-side chamber of the double-acting piston (absolute pressure, isothermal):
        # the volume change since the last step, then the flow through its port
        pr = fs[i, F_ROD_P] * (fs[i, F_ROD_X] + dead) / ((s if s > 0.0 else 0.0) + dead)
        fs[i, F_ROD_X] = s if s > 0.0 else 0.0
        port = par[P_SUPPLY] if m == VALVE_RETRACT else p_atm
        pr = port + (pr - port) * keep
        fs[i, F_ROD_P] = pr
        fp += (pr - p_atm) * par[P_ROD_AREA]  # pushes the piston in (retracts the leg)
        v_lim = par[P_VFAST] if s > par[P_CUSHION] else par[P_VCUSH]
        ist[i, I_DAMPING] = 0
        if ist[i, I_LIMITING] != 0:
            if v[pi] > -v_lim:
                ist[i, I_LIMITING] = 0
                ist[i, I_DAMPING] = 2
                code |= DAMPING
            else:
                fp -= par[P_CLIM] * v_lim  # with the implicit -c v: -c (v + v_lim)
        elif v[pi] < -v_lim:
            ist[i, I_LIMITING] = 1
            ist[i, I_DAMPING] = 1
            code |= DAMPING
            fp -= par[P_CLIM] * v_lim
        if m == VALVE_CLOSED:
            # physics.valve_piston_force_n
            x_td = fs[i, F_VALVE_REF]
            gas_length = par[P_CHAMBER] - x_td
            area = par[P_AREA]
            fp -= par[P_PTD] * area * gas_length / (gas_length - (s - x_td)) - p_atm * area + k_lin * s
        elif m == VALVE_SUPPLY:
            fp -= par[P_OPEN] + k_lin * s
        else:  # vented (also while retracting): the gas is at P_atm, only the linear spring acts
            fp -= k_lin * s
        f[pi] = fp
    f[0] = fx_sum
    f[1] = fz_sum
    f[2] = -moment
    return code
