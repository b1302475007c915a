"""The valve schedule of the simulated UPed: which state each leg's valve is in at each controller sample.

Our reading of Sec. 3.1, commanded by gait phase as the dSpace controller would, for the
double-acting piston (``swing_valve = "retract"``, default): in stance the valve is
closed. At the start of the swing the cap side is vented and the rod-side chamber
connected to the retraction supply, so the piston retracts to its stroke end and the
swing foot clears the ground. ``recharge_lead_time_s`` before the planned touchdown
(earlier at low P_td) the rod side is vented (through a meter-out flow control that
limits the extension speed, with an end cushion) and the cap side connected to the P_td
supply, which extends the piston to its full-extension hard stop with the preload
(P_td - P_atm) A: the piston is charged to P_td before each touchdown. When the stance
phase begins the valve closes, trapping the gas at P_td with column length
L_td = L0 - x_td (x_td the stroke at closing, normally 0), and during stance Eq. 1 holds
about that state (physics.valve_piston_force_n). ``swing_valve = "vent"`` (cap side
vented, no retraction, charged over the last ``recharge_fraction`` of the swing) and
``"supply"`` (cap side on P_td all swing) are kept for comparison; docs/uped.md explains
both. ``"retract_held"`` (the shipped default from stage 1 of the identification until stage 5): the cap side
is charged to P_td while the rod side still holds the leg retracted, and the rod side vents only
when the valve closes at the planned touchdown, so a leg whose charge does not beat the hold lands
short with its gas at P_td and is pushed longer by it during stance, with the supply's energy. It
was added for an uphill argument since withdrawn (docs/identify/history.md); whether it and the
other structures not in the paper earn their place is measured by the identification's one
objective (docs/identify/README.md): the retraction does (without it the swing foot drags), the
held charge does not, so ``"retract"`` is the default again.

Pure numpy: no DART, no numba (the swing intervals are the core's, adaptix.sim.gait_sampling).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from adaptix.sim.gait_sampling import swing_intervals

if TYPE_CHECKING:
    from .settings import UPedSettings

#: valve states, per leg: closed (gas trapped), cap side on the P_td supply, cap side vented,
#: retracting (cap side vented, rod side on the retraction supply), charged while held retracted
#: (cap side on the P_td supply, rod side still on the retraction supply)
VALVE_CLOSED, VALVE_SUPPLY, VALVE_VENT, VALVE_RETRACT, VALVE_HELD = 0, 1, 2, 3, 4


def recharge_lead_time_s(settings: UPedSettings, touchdown_pressure_pa: float, atmospheric_pressure_pa: float) -> float:
    """Time (s) before the planned touchdown at which the cap side is charged to P_td
    ("retract" swing): recharge_lead_s + recharge_lead_pressure_pas / (P_td - P_atm).

    The controller fires the charge earlier at low P_td because the rod's net extension
    force, (P_td - P_atm) A, is smaller there (docs/uped.md, "Timing").
    """
    gauge_pa = max(touchdown_pressure_pa - atmospheric_pressure_pa, 1e4)
    return settings.recharge_lead_s + settings.recharge_lead_pressure_pas / gauge_pa


def swing_valve_states(settings: UPedSettings) -> tuple[int, int]:
    """The valve states of a swing under ``swing_valve``: (before the charge, while charged to P_td)."""
    early = {"retract": VALVE_RETRACT, "retract_held": VALVE_RETRACT, "vent": VALVE_VENT,
             "supply": VALVE_SUPPLY}[settings.swing_valve]
    return early, VALVE_HELD if settings.swing_valve == "retract_held" else VALVE_SUPPLY


def valve_schedule(swing: np.ndarray, settings: UPedSettings, lead_samples: int) -> np.ndarray:
    """Valve command per sample and leg from the swing flags: closed in stance; in swing
    retracting, vented, or open to the supply, as ``swing_valve`` says, and over the last
    ``lead_samples`` of each swing ("retract") or its last ``recharge_fraction`` ("vent",
    "supply") cap side open to the P_td supply (rod side vented); closing at the end of the
    swing traps P_td."""
    early, charge = swing_valve_states(settings)
    modes = np.full(swing.shape, VALVE_CLOSED, dtype=np.int64)
    for leg in range(swing.shape[1]):
        for start, stop in swing_intervals(swing, leg):
            if early == VALVE_RETRACT:
                charge_from = max(stop - lead_samples, start)
            else:
                charge_from = stop - int(round(settings.recharge_fraction * (stop - start)))
            modes[start:charge_from, leg] = early
            modes[charge_from:stop, leg] = charge
    return modes
