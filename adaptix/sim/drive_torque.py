"""The geared DC drive's torque balance and voltage limit (adaptix.sim.drive), compiled for the step kernels.

Scalar functions compiled with numba (``adaptix.sim.compiled.njit``), callable from Python and run
interpreted in a kernel's reference (``compiled.interpreted``). SI units throughout.
"""

from __future__ import annotations

from .compiled import njit

#: below this joint speed (rad/s) the Coulomb friction grows linearly from zero (a numerical
#: regularisation of sign(omega): an explicit step does not chatter around omega = 0)
COULOMB_REGULARISATION_RAD_S = 1e-3


@njit
def joint_torque_nm(current_a, joint_velocity_rad_s, torque_per_amp_nm_per_a, efficiency_driving,
                    efficiency_backdriven, coulomb_nm, viscous_nms_per_rad):
    """The torque the drive puts on its joint (N m) at motor current ``current_a`` (A).

    The motor's torque at the joint side of an ideal gear, tau_m = R_G k_t I (``torque_per_amp``),
    passes a LossyGear: eta_1 tau_m while it drives (omega tau_m >= 0), tau_m / eta_2 while the load
    back-drives it (the load then puts |tau_m| / eta_2 into the gear and the motor receives eta_2 of that
    power); then the joint's friction, Coulomb (regularised below COULOMB_REGULARISATION_RAD_S) and viscous,
    opposes the motion. With the ideal figures (1, 1, 0, 0) this is tau_m exactly.
    """
    w = joint_velocity_rad_s
    motor = torque_per_amp_nm_per_a * current_a
    out = efficiency_driving * motor if motor * w >= 0.0 else motor / efficiency_backdriven
    ratio = w / COULOMB_REGULARISATION_RAD_S
    ratio = 1.0 if ratio > 1.0 else (-1.0 if ratio < -1.0 else ratio)
    return out - (coulomb_nm * ratio + viscous_nms_per_rad * w)


@njit
def voltage_limited_current_a(current_a, joint_velocity_rad_s, resistance_ohm, torque_per_amp_nm_per_a,
                              bus_voltage_v):
    """``current_a`` clipped to what the supply can drive through the winding (A): the winding's voltage
    R I + k_t R_G omega (k_t R_G = ``torque_per_amp``, the back-EMF constant at the joint in SI) stays
    within +-``bus_voltage_v``. Beyond the speed where the back-EMF alone reaches the supply the
    current is pushed to brake (the amplifier's bridge cannot hold it off)."""
    back_emf_v = torque_per_amp_nm_per_a * joint_velocity_rad_s
    upper = (bus_voltage_v - back_emf_v) / resistance_ohm
    lower = (-bus_voltage_v - back_emf_v) / resistance_ohm
    return upper if current_a > upper else (lower if current_a < lower else current_a)


__all__ = ["COULOMB_REGULARISATION_RAD_S", "joint_torque_nm", "voltage_limited_current_a"]
