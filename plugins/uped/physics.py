"""UPed physics in closed form: Eq. 1 and 2 (piston), the foot contact law, the leg kinematics
(the Eq. 12 uneven ground and the contact law are the core's, adaptix.sim).

The scalar functions marked "step kernel" are the force laws and the kinematics that
kernel.step calls once per leg and physics step: compiled with numba (compiled.njit),
callable from Python as well, and tested here. They are the only copy: the plant's
Python reference runs the same functions interpreted (compiled.interpreted). The
numpy functions (``piston_force_n``, ``contact_forces``) are the same laws over arrays,
for analysis and plots.
"""

from __future__ import annotations

import math

import numpy as np

from adaptix.sim.contact import contact_force
from adaptix.sim.ground import AR1Sequence, GroundProfile  # noqa: F401  (moved to the core; kept importable from here)

from .compiled import njit


def piston_force_n(
    compression_m,
    touchdown_pressure_pa,
    area_m2: float,
    chamber_length_m: float,
    atmospheric_pressure_pa: float,
    linear_spring_n_per_m: float,
):
    """Eq. 1: F = P_td A L0 / (L0 - x) - P_atm A + K_lin x  (N, pushing the leg longer).

    ``compression_m`` is x, the piston's displacement from L0, the gas column
    length at touchdown (m); ``touchdown_pressure_pa`` is P_td (Pa, absolute).
    Works on floats and on numpy arrays.
    """
    x = compression_m
    return (
        touchdown_pressure_pa * area_m2 * chamber_length_m / (chamber_length_m - x)
        - atmospheric_pressure_pa * area_m2
        + linear_spring_n_per_m * x
    )


@njit
def valve_piston_force_n(
    compression_m: float,
    touchdown_compression_m: float,
    touchdown_pressure_pa: float,
    area_m2: float,
    full_extension_chamber_length_m: float,
    atmospheric_pressure_pa: float,
    linear_spring_n_per_m: float,
) -> float:
    """Eq. 1 with the valve logic, closed valve (step kernel; N, pushing the leg longer).

    The valve closed at touchdown with the gas at P_td and the piston at compression
    x_td, so the gas column then was L_td = L0 - x_td and Eq. 1 holds with x - x_td:
    F = P_td A L_td / (L_td - (x - x_td)) - P_atm A + K_lin x, the linear spring
    acting on the absolute compression x. With x_td = 0 this is exactly Eq. 1. While
    the valve is open (swing) the caller passes x_td = x: the gas stays at P_td.
    """
    gas_length = full_extension_chamber_length_m - touchdown_compression_m
    return (
        touchdown_pressure_pa * area_m2 * gas_length / (gas_length - (compression_m - touchdown_compression_m))
        - atmospheric_pressure_pa * area_m2
        + linear_spring_n_per_m * compression_m
    )


def piston_stiffness_n_per_m(
    compression_m, touchdown_pressure_pa, area_m2: float, chamber_length_m: float, linear_spring_n_per_m: float
):
    """Eq. 2: K = dF/dx = P_td A L0 / (L0 - x)^2 + K_lin  (N/m)."""
    x = compression_m
    return touchdown_pressure_pa * area_m2 * chamber_length_m / (chamber_length_m - x) ** 2 + linear_spring_n_per_m


@njit
def foot_contact_force(
    penetration_m: float,
    normal_velocity_m_s: float,
    tangential_stretch_m: float,
    tangential_velocity_m_s: float,
    stiffness_n_per_m: float,
    damping_ns_per_m: float,
    friction_coefficient: float,
) -> tuple[float, float, bool]:
    """One foot in contact (penetration > 0), scalar form (step kernel): the planar case of the
    core's 3-D law (adaptix.sim.contact.contact_force, no stretch or velocity across the plane).

    F_n = max(0, K d - c v_n) (v_n positive away from the ground);
    F_t = -K u - c v_t capped at |F_t| <= mu F_n (Coulomb).
    Returns (F_n, F_t, sliding).
    """
    f_n, f_t, _, sliding = contact_force(penetration_m, normal_velocity_m_s, tangential_stretch_m, 0.0,
                                         tangential_velocity_m_s, 0.0, stiffness_n_per_m, damping_ns_per_m,
                                         friction_coefficient)
    return f_n, f_t, sliding


def contact_forces(
    penetration_m,
    normal_velocity_m_s,
    tangential_stretch_m,
    tangential_velocity_m_s,
    stiffness_n_per_m,
    damping_ns_per_m,
    friction_coefficient: float,
):
    """Point-foot contact: a spring-damper in the normal and in the tangential direction.

    Normal: F_n = max(0, K d - c v_n) while the foot penetrates (d > 0), else 0;
    ``normal_velocity_m_s`` is positive away from the ground.
    Tangential: F_t = -K u - c v_t, capped at |F_t| <= mu F_n (Coulomb); u is the
    stretch of the tangential spring from the point where the foot touched down.
    Returns (F_n, F_t, sliding) with sliding True where the cap acts.
    """
    d = np.asarray(penetration_m, dtype=float)
    in_contact = d > 0
    f_n = np.where(in_contact, np.maximum(stiffness_n_per_m * d - damping_ns_per_m * normal_velocity_m_s, 0.0), 0.0)
    f_t = np.where(in_contact, -stiffness_n_per_m * tangential_stretch_m - damping_ns_per_m * tangential_velocity_m_s, 0.0)
    cap = friction_coefficient * f_n
    sliding = np.abs(f_t) > cap
    f_t = np.clip(f_t, -cap, cap)
    return f_n, f_t, sliding


@njit
def supplied_piston_force_n(compression_m: float, touchdown_pressure_pa: float, area_m2: float,
                            atmospheric_pressure_pa: float, linear_spring_n_per_m: float) -> float:
    """Cap side open to the P_td supply (step kernel; N, pushing the leg longer): the gas stays at
    P_td whatever the stroke, F = (P_td - P_atm) A + K_lin x."""
    return (touchdown_pressure_pa - atmospheric_pressure_pa) * area_m2 + linear_spring_n_per_m * compression_m


@njit
def end_stop_force_n(compression_m: float, compression_velocity_m_s: float, stroke_m: float,
                     stiffness_n_per_m: float, damping_ns_per_m: float) -> float:
    """The piston's end stops as stiff one-sided spring-dampers (step kernel; N, pushing the leg
    longer): past full extension (x < 0) and past the end of the stroke (x > stroke)."""
    if compression_m < 0.0:
        return -(stiffness_n_per_m * compression_m + damping_ns_per_m * compression_velocity_m_s)
    if compression_m > stroke_m:
        return -(stiffness_n_per_m * (compression_m - stroke_m) + damping_ns_per_m * compression_velocity_m_s)
    return 0.0


@njit
def rod_chamber_pressure_pa(pressure_pa: float, last_compression_m: float, compression_m: float,
                            dead_length_m: float, port_pressure_pa: float, keep: float) -> float:
    """Rod-side chamber of the double-acting piston over one step (step kernel; absolute Pa).

    Isothermal gas of column length x + dead length (x >= 0 the compression: the rod
    side grows as the leg shortens), compressed from ``last_compression_m`` to
    ``compression_m``, then relaxing toward its port's pressure by the factor
    ``keep = exp(-dt / tau_valve)``, exact over one step for a fixed port pressure.
    """
    x = compression_m if compression_m > 0.0 else 0.0
    p = pressure_pa * (last_compression_m + dead_length_m) / (x + dead_length_m)
    return port_pressure_pa + (p - port_pressure_pa) * keep


@njit
def leg_points(x_m: float, z_m: float, cos_pitch: float, sin_pitch: float, pitch_rad: float,
               hip_offset_x_m: float, hip_offset_z_m: float, proximal_offset_rad: float, knee_offset_rad: float,
               proximal_length_m: float, distal_length_m: float, hip_rad: float, knee_rad: float,
               compression_m: float):
    """Planar kinematics of one leg in closed form (step kernel; the model's foot_positions too).

    Trunk at (x, z) with pitch beta about +y (``pitch_rad``, DART's -q[2]; its cos and sin
    passed in, shared by the four legs); the hip in the trunk frame at (ox, oz); proximal
    segment at beta + p0 + q_hip, distal at that + k0 + q_knee, of length l2 - x at
    piston compression x. A body pointing straight down rotated by beta points along
    (-sin beta, -cos beta). Returns (hip x, hip z, knee x, knee z, foot x, foot z,
    sin and cos of the distal angle, l1 sin and l1 cos of the proximal angle), m.
    """
    hx = x_m + cos_pitch * hip_offset_x_m + sin_pitch * hip_offset_z_m
    hz = z_m - sin_pitch * hip_offset_x_m + cos_pitch * hip_offset_z_m
    b1 = pitch_rad + proximal_offset_rad + hip_rad
    b2 = b1 + knee_offset_rad + knee_rad
    ls1, lc1 = proximal_length_m * math.sin(b1), proximal_length_m * math.cos(b1)
    s2, c2 = math.sin(b2), math.cos(b2)
    ell = distal_length_m - compression_m
    kx = hx - ls1
    kz = hz - lc1
    return hx, hz, kx, kz, kx - ell * s2, kz - ell * c2, s2, c2, ls1, lc1


@njit
def foot_velocity(vx_m_s: float, vz_m_s: float, pitch_rate_rad_s: float, hip_rel_x_m: float, hip_rel_z_m: float,
                  ls1: float, lc1: float, distal_m: float, s2: float, c2: float,
                  proximal_rate_rad_s: float, distal_rate_rad_s: float, compression_rate_m_s: float):
    """Foot velocity (m/s) from the time derivative of ``leg_points`` (step kernel): trunk velocity,
    pitch rate times the hip's offset from the trunk centre, the proximal and distal segments'
    absolute angular rates and the piston's compression rate. Returns (x rate, z rate)."""
    fxd = (vx_m_s + pitch_rate_rad_s * hip_rel_z_m - lc1 * proximal_rate_rad_s - distal_m * c2 * distal_rate_rad_s
           + compression_rate_m_s * s2)
    fzd = (vz_m_s - pitch_rate_rad_s * hip_rel_x_m + ls1 * proximal_rate_rad_s + distal_m * s2 * distal_rate_rad_s
           + compression_rate_m_s * c2)
    return fxd, fzd
