"""A simulated robot's block, the part every simulated plant shares: ``SimulatedPlant.run_block``.

UPed and Solo-12 walk their blocks the same way around different physics: a robot that is
down stays down until reset; after a reset the first block walks ``warmup_strides`` strides
first (not recorded), the gait ramped in over the first stride so that the robot starts from
standing; then the counted strides; the forward distance along the mean slope; a plant's own
check that the robot really walked; the CoT measurement noise (Sec. 4.1.1) drawn once per
block from the plant's noise generator. A subclass supplies the walking (``_walk_warmup``,
``_walk_counted``) and what it records (``_block_signals``), as pink's tasks supply an error
and a Jacobian to a concrete objective.
"""

from __future__ import annotations

import math
from abc import abstractmethod
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..plant import Gait, Plant
from ..records import BlockRecord, MotorConstants


class SimulatedPlant(Plant):
    """A simulated plant whose blocks ``run_block`` walks; see the module docstring.

    Subclasses keep, from ``reset``: ``_fallen`` (why the robot is down, "" when it stands),
    ``_needs_warmup``, ``_noise_rng`` (numpy Generator of the measurement noise) and ``time_s``;
    their settings derive from :class:`adaptix.sim.ground.GroundSettings` and have
    ``warmup_strides`` and ``cost_noise_std``.
    """

    @property
    @abstractmethod
    def controller_period_s(self) -> float:
        """The period of the recorded samples and of the gait's targets (s)."""

    @abstractmethod
    def motor_constants(self) -> MotorConstants:
        """The motors' R, k_t and R_G for Eq. 5."""

    @abstractmethod
    def forward_position_m(self) -> float:
        """The trunk's forward coordinate in the world (m)."""

    def _start_block(self, gait: Gait, values_si: Mapping[str, float]) -> Any:
        """Apply a block's parameters before it walks; returns what the walks need (default None)."""
        return None

    @abstractmethod
    def _walk_warmup(self, gait: Gait, values_si: Mapping[str, float], n_samples: int, ramp: np.ndarray,
                     block: Any) -> None:
        """Walk ``n_samples`` unrecorded samples, the gait scaled by ``ramp`` (n_samples x 1, 0 -> 1 over the
        first stride); set ``_fallen`` on a fall."""

    @abstractmethod
    def _walk_counted(self, gait: Gait, values_si: Mapping[str, float], n_samples: int, block: Any) -> Any:
        """Walk ``n_samples`` recorded samples and return what was recorded; set ``_fallen`` on a fall."""

    @abstractmethod
    def _block_signals(self, walked: Any, stride_period_s: float) -> tuple[np.ndarray, np.ndarray, dict]:
        """From what ``_walk_counted`` recorded: (motor currents (n x motors, A), the motors' joint
        velocities (n x motors, rad/s), the record's extras)."""

    def _not_walking(self, distance_m: float, duration_s: float) -> str:
        """Why a block that did not fall still does not count (default: it counts, "")."""
        return ""

    def _invalid(self, constants: MotorConstants, mass_kg: float, reason: str) -> BlockRecord:
        return BlockRecord(valid=False, invalid_reason=reason, motor=constants, total_mass_kg=mass_kg)

    def run_block(self, gait: Gait | None, values_si: Mapping[str, float], n_strides: int = 5) -> BlockRecord:
        if gait is None:
            raise ValueError(f"{type(self).__name__} needs a gait")
        if n_strides < 1:
            raise ValueError("n_strides must be at least 1")
        constants = self.motor_constants()
        mass = self.model.total_mass_kg
        if self._fallen:
            return self._invalid(constants, mass, f"robot is down ({self._fallen}); reset it")
        block = self._start_block(gait, values_si)
        ts = self.controller_period_s
        period = gait.stride_period_s(values_si)
        if self._needs_warmup and self.settings.warmup_strides:
            n_warm = int(round(self.settings.warmup_strides * period / ts))
            # ramp the gait in over the first stride so the robot starts walking from standing
            ramp = np.minimum(np.arange(n_warm) * ts / period, 1.0)[:, None]
            self._walk_warmup(gait, values_si, n_warm, ramp, block)
            if self._fallen:
                return self._invalid(constants, mass, f"fell during warm-up: {self._fallen}")
        self._needs_warmup = False

        n = int(round(n_strides * period / ts))
        t0 = self.time_s
        x0 = self.forward_position_m()
        walked = self._walk_counted(gait, values_si, n, block)
        if self._fallen:
            return self._invalid(constants, mass, self._fallen)
        # along-path distance on the mean slope
        distance = (self.forward_position_m() - x0) / math.cos(math.radians(self.settings.slope_deg))
        reason = self._not_walking(distance, n * ts)
        if reason:
            self._fallen = reason
            return self._invalid(constants, mass, reason)
        std = self.settings.cost_noise_std
        noise = float(self._noise_rng.normal(0.0, std)) if std > 0 else 0.0
        current, joint_velocity, extras = self._block_signals(walked, period)
        return BlockRecord.uniformly_sampled(
            start_time_s=t0, sample_period_s=ts, motor_current_a=current, joint_velocity_rad_s=joint_velocity,
            forward_distance_m=distance, stride_period_s=period, n_strides=n_strides, total_mass_kg=mass,
            motor=constants, valid=True, cost_noise=noise, extras=extras)


__all__ = ["SimulatedPlant"]
