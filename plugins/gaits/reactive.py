"""The reactive bound: the fore and the hind pair switched by their own touchdown and lift-off.

After Scout II (Poulakakis, Smith and Buehler, "Modeling and experiments of untethered
quadrupedal running with a bounding gait: the Scout II robot", IJRR 24(4), 2005), a
quadruped with one hip motor per leg and passive compliant legs, like UPed: no clock
and no stride period, each pair of legs has two phases switched by the pair's sensed
contacts (:class:`adaptix.plant.ContactProgram`, run by the plant at every controller
sample):

* at the pair's **touchdown** its hips sweep back through the stance at the commanded
  rate omega_s (``stance_sweep_rate``), the leg's spring closed, until the pair lifts off
  or the hips reach the sweep limit theta_lim (``sweep_limit_angle``);
* at the pair's **lift-off** (or the sweep limit) the leg is shortened and the hips swing
  forward at omega_sw (``swing_rate``) to the touchdown angle theta_td (``touchdown_angle``)
  and hold it, the leg readied for landing, until the next touchdown.

The two pairs alternate because each waits for its own contact: the pair that lifts off
falls back onto the ground when the other's stance tips the trunk, and lands when its foot
meets it, early or late. The four gains are declared parameters (working units deg and
deg/s), so an adapter tunes them online. Hip angles as everywhere in plugins/gaits: 0 is
the foot below the hip, positive is the foot backward (theta_td < 0: the foot lands ahead
of the hip).

``bound`` is this gait on a plant that senses contact (``BoundGait.contact_variant``,
resolved by adaptix.runs.resolve): UPed; Solo-12 keeps the open-loop bound with its
trunk-attitude PD (docs/gaits.md, "The reactive bound").
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Literal

import numpy as np
from pydantic import Field

from adaptix.parameters import ParameterSpec
from adaptix.plant import ContactProgram, Gait, Settings

from .footfall import QUADRUPED_LEGS

FRONT_PAIR = ("front_left", "front_right")
HIND_PAIR = ("hind_left", "hind_right")
DEG = math.pi / 180.0

#: name -> (initial, lower, upper, working unit, SPSA step c, what); SI per unit: rad per deg. The initial values
#: are examples/reactive_bound_search.py's best on UPed's final model (stage 7; docs/gaits.md, "The reactive bound")
REACTIVE_GAINS: dict[str, tuple[float, float, float, str, float, str]] = {
    "front_touchdown_angle": (11.538, -30.0, 15.0, "deg", 0.3,
                              "theta_td,f: front hips' angle held in flight and at touchdown (negative: foot ahead "
                              "of the hip)"),
    "hind_touchdown_angle": (9.734, -30.0, 15.0, "deg", 0.3,
                             "theta_td,h: hind hips' angle held in flight and at touchdown (negative: foot ahead "
                             "of the hip)"),
    "stance_sweep_rate": (345.716, 30.0, 600.0, "deg/s", 3.0,
                          "omega_s: commanded backward hip rate through the stance, from touchdown"),
    "sweep_limit_angle": (19.125, 0.0, 35.0, "deg", 0.3,
                          "theta_lim: hip angle at which the stance sweep ends if the pair has not lifted off"),
    "swing_rate": (40.104, 40.0, 600.0, "deg/s", 5.0,
                   "omega_sw: commanded forward hip rate of the swing in flight, to the touchdown angle"),
}


class ReactiveBoundSettings(Settings):
    """Settings of the reactive bound.

    Attributes:
        liftoff_debounce_s: time a pair's feet must be off the ground to count as its lift-off (s): a
            touchdown's bounce does not end the stance.
        first_pair: the pair that lifts off first after a reset ("front" or "hind"); the other starts
            in stance.
        liftoff_waits_for_support: a pair whose stance sweep reaches theta_lim while the other pair is in
            flight holds theta_lim until the other pair lands, then lifts off (off: it lifts off at once, and
            both pairs may be in the air). A sensed lift-off ends the stance either way.
    """

    liftoff_debounce_s: float = Field(default=0.01, gt=0, le=0.1,
                                      description="time a pair's feet must be off the ground to count as its lift-off")
    first_pair: Literal["front", "hind"] = Field(default="front",
                                                 description="the pair that lifts off first after a reset")
    liftoff_waits_for_support: bool = Field(
        default=True, description="a pair at its sweep limit holds it until the other pair stands, then lifts off")


class ReactiveBoundGait(Gait):
    """Bound switched by each pair's sensed touchdown and lift-off (after Scout II), no clock.

    A :class:`ContactProgram` that the plant runs (module docstring); no timed targets."""

    Settings = ReactiveBoundSettings
    required_legs = QUADRUPED_LEGS
    required_joints = ("hip",)
    default_adapted = ("front_touchdown_angle", "hind_touchdown_angle", "stance_sweep_rate")

    def parameters(self) -> list[ParameterSpec]:
        return [ParameterSpec(name=name, initial=initial, lower=lower, upper=upper, unit=unit, si_per_unit=DEG,
                              step=step, saturation=25.0, description=f"{what}; reactive bound after Scout II "
                              "(Poulakakis et al. 2005; plugins/gaits/reactive.py)")
                for name, (initial, lower, upper, unit, step, what) in REACTIVE_GAINS.items()]

    def contact_program(self, values_si: Mapping[str, float]) -> ContactProgram:
        first = self.settings.first_pair == "front"
        both = (lambda name: (float(values_si[name]),) * 2)  # a gain both pairs share
        return ContactProgram(
            groups=(FRONT_PAIR, HIND_PAIR), starts_in_flight=(first, not first),
            touchdown_angle_rad=(float(values_si["front_touchdown_angle"]), float(values_si["hind_touchdown_angle"])),
            stance_sweep_rate_rad_s=both("stance_sweep_rate"), sweep_limit_rad=both("sweep_limit_angle"),
            swing_rate_rad_s=both("swing_rate"), liftoff_debounce_s=self.settings.liftoff_debounce_s,
            liftoff_waits_for_support=self.settings.liftoff_waits_for_support)

    def stride_period_s(self, values_si: Mapping[str, float]) -> float:
        """A nominal stride (s), the length unit of a block: the full stance sweep from the pairs' mean theta_td
        to theta_lim at omega_s plus the swing back at omega_sw. The walked strides are as long as the contacts
        make them."""
        touchdown = 0.5 * (float(values_si["front_touchdown_angle"]) + float(values_si["hind_touchdown_angle"]))
        sweep = float(values_si["sweep_limit_angle"]) - touchdown
        return max(sweep, DEG) * (1.0 / float(values_si["stance_sweep_rate"]) + 1.0 / float(values_si["swing_rate"]))

    def targets(self, t_s: float, values_si: Mapping[str, float]) -> np.ndarray:
        """The touchdown pose, each pair's theta_td (rad), plant leg order: a reactive gait's commands come
        from its contact program, not from the time."""
        return np.array([float(values_si["front_touchdown_angle" if leg in FRONT_PAIR else "hind_touchdown_angle"])
                         for leg in self.layout.legs])

    def target_velocities(self, t_s: float, values_si: Mapping[str, float]) -> np.ndarray:
        return np.zeros(len(self.layout.legs))


__all__ = ["REACTIVE_GAINS", "ReactiveBoundGait", "ReactiveBoundSettings"]
