"""What a plant returns for one block: the sampled signals a cost metric needs."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np


@dataclass(frozen=True)
class MotorConstants:
    """DC motor constants used by Eq. 5 (same for every motor, as in the paper).

    Attributes:
        resistance_ohm: coil resistance R.
        torque_constant_nm_per_a: torque constant k_t (motor side).
        gear_ratio: gearbox ratio R_G (joint speed * R_G = motor speed).
    """

    resistance_ohm: float
    torque_constant_nm_per_a: float
    gear_ratio: float

    @classmethod
    def of(cls, source: object) -> MotorConstants:
        """The constants of anything that has them under these names (a robot description's motor
        section, a real-time target's motor message): one place that copies the three fields."""
        return cls(float(source.resistance_ohm), float(source.torque_constant_nm_per_a), float(source.gear_ratio))


@dataclass(frozen=True)
class RobotFigures:
    """What a host needs to know about a robot to cost its blocks (Eqs. 4-5).

    A real-time target sends these in its ``describe`` message; a simulated
    plant served as one declares them with :meth:`adaptix.plant.Plant.robot_figures`.

    Attributes:
        total_mass_kg: M of Eq. 4.
        motor: R, k_t and R_G of Eq. 5, shared by every actuated joint.
        n_motors: motors sampled per controller sample (columns of the
            current and velocity arrays).
        sample_period_s: the controller's nominal sample period.
    """

    total_mass_kg: float
    motor: MotorConstants
    n_motors: int
    sample_period_s: float


@dataclass
class BlockRecord:
    """One block of N_b strides (paper Sec. 3.2), sampled at the controller period.

    Arrays are indexed by sample n; ``motor_current_a`` and
    ``joint_velocity_rad_s`` have one column per motor.

    Attributes:
        time_s: sample times, shape (n,).
        sample_period_s: Delta t(n) of Eq. 5, shape (n,) (constant on UPed).
        motor_current_a: I_i(n), shape (n, motors).
        joint_velocity_rad_s: omega_i(n), hip/shoulder angular velocity after
            the gearbox, shape (n, motors).
        forward_distance_m: distance travelled forward during the block.
        mean_forward_velocity_m_s: V(m) of Eq. 4.
        stride_start_s: start time of each stride of the block.
        total_mass_kg: M of Eq. 4.
        motor: the motor constants of Eq. 5.
        valid: False when the block ended early (a fall is not a cost).
        invalid_reason: why the block is invalid.
        reported_cost: a plant's own cost measurement, for plants that have
            no electrical signals (the benchmark landscape).
        cost_noise: additive measurement noise on the cost, drawn by the
            plant from its seeded generator (paper Sec. 4.1.1: sigma 0.005);
            :meth:`adaptix.metrics.CostMetric.evaluate` adds it.
        extras: any further per-block figures a plant reports (pitch range,
            swing-contact share, ...), plain floats.
    """

    time_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    sample_period_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    motor_current_a: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    joint_velocity_rad_s: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    forward_distance_m: float = float("nan")
    mean_forward_velocity_m_s: float = float("nan")
    stride_start_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    total_mass_kg: float = float("nan")
    motor: MotorConstants | None = None
    valid: bool = True
    invalid_reason: str = ""
    reported_cost: float | None = None
    cost_noise: float = 0.0
    extras: dict[str, float] = field(default_factory=dict)

    @classmethod
    def uniformly_sampled(cls, *, start_time_s: float, sample_period_s: float, motor_current_a: np.ndarray,
                          joint_velocity_rad_s: np.ndarray, forward_distance_m: float, stride_period_s: float,
                          n_strides: int, **fields) -> BlockRecord:
        """A block sampled every ``sample_period_s`` (s) from ``start_time_s`` (s), one row per sample of
        ``motor_current_a``, as the simulated plants record it: the time axis (the sample times end each
        period), the periods, V(m) = distance / (n dt) of Eq. 4 and the stride starts follow from those.
        ``fields``: the rest of the record (mass, motor, noise, extras, ...)."""
        n = len(motor_current_a)
        return cls(time_s=start_time_s + sample_period_s * np.arange(1, n + 1),
                   sample_period_s=np.full(n, sample_period_s), motor_current_a=motor_current_a,
                   joint_velocity_rad_s=joint_velocity_rad_s, forward_distance_m=forward_distance_m,
                   mean_forward_velocity_m_s=forward_distance_m / (n * sample_period_s),
                   stride_start_s=start_time_s + stride_period_s * np.arange(n_strides), **fields)

    @property
    def duration_s(self) -> float:
        """Block duration: the sum of the sampling periods."""
        return float(np.sum(self.sample_period_s)) if self.sample_period_s.size else float("nan")

    def eq5_parts_w(self) -> Eq5Parts:
        """Eq. 5 split into its parts, each motor's block average (W), weighted by Delta t(n) like Eq. 5.

        The parts add up to :func:`adaptix.metrics.motor_average_power_w` (to rounding): Joule heat
        R I^2, and the electromechanical power omega R_G k_t I split by its sign, the motor driving
        (> 0) or braking (< 0, counted as its magnitude: Eq. 5 regenerates nothing).
        """
        if self.motor is None:
            raise ValueError("the block record carries no motor constants")
        current = np.asarray(self.motor_current_a, dtype=float)
        dt = np.asarray(self.sample_period_s, dtype=float)
        mechanical = (np.asarray(self.joint_velocity_rad_s, dtype=float) * self.motor.gear_ratio
                      * self.motor.torque_constant_nm_per_a * current)
        total = dt.sum()
        return Eq5Parts(joule_w=dt @ (self.motor.resistance_ohm * current**2) / total,
                        positive_mechanical_w=dt @ np.maximum(mechanical, 0.0) / total,
                        negative_mechanical_w=dt @ np.maximum(-mechanical, 0.0) / total)

    def eq5_extras(self) -> dict[str, float]:
        """The parts of :meth:`eq5_parts_w` as block figures: ``eq5_<part>_w`` summed over the motors
        and ``eq5_<part>_w_<i>`` for motor i (the columns' order: UPed's hips front left, front right,
        hind left, hind right). Empty for a record without motor signals (a plant that reports its cost)."""
        if self.motor is None or not self.motor_current_a.size or not self.valid:
            return {}
        out: dict[str, float] = {}
        for part, per_motor in zip(EQ5_PARTS, self.eq5_parts_w()):
            out[f"eq5_{part}_w"] = float(per_motor.sum())
            out.update({f"eq5_{part}_w_{i}": float(p) for i, p in enumerate(per_motor)})
        return out


#: the parts of Eq. 5 in :class:`Eq5Parts`' order, as named in the block figures (``eq5_<part>_w``)
EQ5_PARTS = ("joule", "positive_mechanical", "negative_mechanical")
#: how a summary or a plot names each part
EQ5_PART_LABELS = {"joule": "Joule R I^2", "positive_mechanical": "driving (omega tau > 0)",
                   "negative_mechanical": "braking |omega tau < 0|"}


def eq5_part_means_w(block_extras: Iterable[Mapping[str, float]]) -> dict[str, float]:
    """Each part of Eq. 5 summed over the motors, averaged over the blocks (W), from the blocks'
    figures (:meth:`BlockRecord.eq5_extras`, a block row's ``extras``), by part name (EQ5_PARTS);
    empty when no block carries them."""
    sums = [[e[f"eq5_{part}_w"] for part in EQ5_PARTS] for e in block_extras if f"eq5_{EQ5_PARTS[0]}_w" in e]
    return dict(zip(EQ5_PARTS, np.mean(sums, axis=0).tolist())) if sums else {}


class Eq5Parts(NamedTuple):
    """Eq. 5's parts per motor (W, arrays of one value a motor), block averages.

    Attributes:
        joule_w: R I^2, the coil's heat.
        positive_mechanical_w: omega R_G k_t I where it is positive (the motor driving the joint).
        negative_mechanical_w: |omega R_G k_t I| where it is negative (the joint back-driving the motor:
            braking, which Eq. 5 charges like driving).
    """

    joule_w: np.ndarray
    positive_mechanical_w: np.ndarray
    negative_mechanical_w: np.ndarray
