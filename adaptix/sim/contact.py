"""The ground under a foot and the force it feels: the core's part of every robot's step kernel.

The uneven compliant ground of the paper (Sec. 4.1.1, Eq. 12; :class:`adaptix.sim.ground.GroundProfile`)
reaches a kernel as one table, ``gnd`` (7 x cells, the rows of ``GroundProfile.as_lists``,
named by the ``G_*`` constants): the ground varies along the walking direction x in cells of
their own stiffness, damping and slope, and is level across y. ``ground_cell``,
``ground_height_m`` and ``penetration_m`` look a foot up in it; ``near_table_end`` says when the
table must grow first.

The contact law (``contact_force``) is a spring-damper in the normal and in the tangential
directions of the local ground, the tangential spring anchored where the foot touched down and
capped by Coulomb friction (the circle |F_t| <= mu F_n), the anchor slipping so that the spring
carries the capped force. Its planar case, no displacement or velocity along the second
tangent (y), is UPed's law; Solo-12's feet use all of it.

Scalar functions compiled with numba (``adaptix.sim.compiled.njit``), callable from Python
and run interpreted in a kernel's reference (``compiled.interpreted``). SI units throughout.
"""

from __future__ import annotations

import math

from .compiled import njit

# ground table rows (as GroundProfile.as_lists): height at the cell start (m), tan of the slope,
# cell start x (m), cos and sin of the slope, stiffness (N/m), damping (N s/m)
G_Z, G_TAN, G_X, G_COS, G_SIN, G_K, G_C = range(7)


@njit
def ground_cell(gnd, x_m, start_x_m, inverse_cell_length_per_m):
    """Index of the ground cell under ``x_m`` (the table's first or last cell beyond its ends)."""
    cell = int((x_m - start_x_m) * inverse_cell_length_per_m)
    last = gnd.shape[1] - 1
    return 0 if cell < 0 else (last if cell > last else cell)


@njit
def near_table_end(gnd, x_m, start_x_m, inverse_cell_length_per_m):
    """True when ``x_m`` lies in the table's last two cells or beyond: the plant extends the ground
    (``GroundProfile.extend``, Python) and hands the kernel the longer table before it steps."""
    return int((x_m - start_x_m) * inverse_cell_length_per_m) >= gnd.shape[1] - 2


@njit
def ground_height_m(gnd, cell, x_m):
    """Height of the ground (m) at ``x_m`` in ``cell``: the cell's start height along its slope."""
    return gnd[G_Z, cell] + gnd[G_TAN, cell] * (x_m - gnd[G_X, cell])


@njit
def penetration_m(gnd, cell, x_m, z_m):
    """Depth (m) of a foot at (``x_m``, ``z_m``) below the ground of ``cell``, normal to the slope
    (positive in the ground). On a ground whose slope acts in the contact only (``slope_mode =
    "contact"``: the table's tan row 0, its cos and sin rows the slope) it is the vertical depth
    below the level ground times cos(slope), the depth below a plane of the slope through the
    ground under the foot."""
    return (gnd[G_Z, cell] + gnd[G_TAN, cell] * (x_m - gnd[G_X, cell]) - z_m) * gnd[G_COS, cell]


@njit
def contact_force(depth_m, normal_velocity_m_s, stretch_1_m, stretch_2_m, velocity_1_m_s, velocity_2_m_s,
                  stiffness_n_per_m, damping_ns_per_m, friction_coefficient):
    """One foot in contact (``depth_m`` > 0): the ground's force in the surface frame (paper Eq. 12's
    stiffness K and damping c of the cell).

    Normal: F_n = max(0, K d - c v_n), ``normal_velocity_m_s`` positive away from the ground.
    Tangential, along the slope (1) and across it (2): F_t = -K u - c v_t, u the foot's
    displacement from the spring's anchor; capped at |F_t| <= mu F_n (Coulomb circle).
    Returns (F_n, F_t1, F_t2, sliding), N. When sliding the caller moves the anchor by
    u + F_t / K along each tangent, so that the spring carries the capped force.

    With u_2 = v_2 = 0 (a planar robot) the cap is exactly +-mu F_n along the slope, the 1-D
    Coulomb law, without the rounding of the circle's scaling.
    """
    f_n = stiffness_n_per_m * depth_m - damping_ns_per_m * normal_velocity_m_s
    if f_n < 0.0:
        f_n = 0.0
    f_1 = -stiffness_n_per_m * stretch_1_m - damping_ns_per_m * velocity_1_m_s
    f_2 = -stiffness_n_per_m * stretch_2_m - damping_ns_per_m * velocity_2_m_s
    cap = friction_coefficient * f_n
    if f_2 == 0.0:  # planar
        if f_1 > cap:
            return f_n, cap, f_2, True
        if f_1 < -cap:
            return f_n, -cap, f_2, True
        return f_n, f_1, f_2, False
    magnitude = math.sqrt(f_1 * f_1 + f_2 * f_2)
    if magnitude > cap:
        scale = cap / magnitude
        return f_n, f_1 * scale, f_2 * scale, True
    return f_n, f_1, f_2, False


__all__ = ["G_C", "G_COS", "G_K", "G_SIN", "G_TAN", "G_X", "G_Z", "contact_force", "ground_cell", "ground_height_m",
           "near_table_end", "penetration_m"]
