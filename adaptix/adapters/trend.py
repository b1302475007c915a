"""``trend-spsa``: ``tracking-spsa`` with a trend test, for an optimum that drifts
continuously, and a tighter clip of the normalised difference, for outliers.

Everything of ``tracking-spsa`` (adaptix/adapters/tracking.py: normalised differences
``z = clip(d / s, +-z_max)``, Hadamard rounds, Rprop trust radii, the acceptance test,
settling, the change detector) is kept; two things are added:

* **trend test**: per parameter, exponential averages (rate ``trend_rate`` = r) of
  ``u_i = z Delta_i`` and of ``u_i^2``. With no slope, the average m_i of u_i has mean 0 and
  variance ``r / (2 - r) E[u_i^2]``, so ``T = sum_i m_i^2 / (r / (2 - r) mean(u_i^2))`` is
  about chi-square with N degrees of freedom. ``T > N + trend_threshold sqrt(2 N)``
  (the chi-square's mean plus that many of its standard deviations) says the gradient
  estimate has stayed significant: the centre lags an optimum that keeps moving. For the
  next ``trend_hold`` iterations every trust radius is held at ``trend_radius`` (raised to
  it and capped at it) and every perturbation is at least ``trend_perturbation``. The
  Rprop rule and settling, built for an optimum that stands still, would otherwise
  shrink the radii and probes under a drift (the centre's sign flips are noise about a
  lagging centre), and the lag grows until the cost is well above the optimum; a gain
  that stays up while the gradient is significant keeps the lag short. Once the
  centre keeps up, the average slope falls back inside the noise, and after the hold
  the radii are free to shrink again. The hold is reset by every significant test.
* **clip**: ``z_max`` = 1.5 (``tracking-spsa``: 2.5), a Huber-like bound on how far one
  pair of blocks can move the centre, so that one outlier block (a stumble) moves it
  at most 1.5 radii.

As in ``tracking-spsa``, every quantity is in units of the difference scale s or of the
unit box, so an affine change of the cost (a x cost + b, a > 0) or of the parameters'
units changes no proposal.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from pydantic import Field

from ..parameters import ParameterSpace
from .common import options_model
from .tracking import TrackingOptions, TrackingSPSA


class TrendOptions(TrackingOptions):
    """``TrackingOptions`` with the trend test's; the defaults are the one set measured in docs/adapters.md."""

    z_max: float = Field(default=1.5, gt=0, description="clip of the normalised difference")
    trend_rate: float = Field(default=0.05, gt=0, lt=1, description="rate of the averages of u_i and u_i^2")
    trend_threshold: float = Field(default=3.0, gt=0, description="the test fires above N + this x sqrt(2 N)")
    trend_hold: int = Field(default=100, ge=1, description="iterations the radii are held after a significant test")
    trend_radius: float = Field(default=0.02, gt=0, le=1, description="trust radius held during a trend, unit box")
    trend_perturbation: float = Field(default=0.03, gt=0, le=0.5, description="smallest perturbation during a "
                                      "trend, unit box")


class TrendSPSA(TrackingSPSA):
    """``tracking-spsa`` with a trend test that holds the gains while the slope stays significant
    (module docstring)."""

    def __init__(self, space: ParameterSpace, options: Mapping | TrendOptions | None = None, seed: int = 0):
        super().__init__(space, options_model(TrendOptions, options), seed)
        n = len(space)
        self._slope = [0.0] * n  # exponential average of u_i
        self._slope2 = 0.0  # exponential average of u_i^2 = z^2 (the same for every i)
        self._hold = 0  # iterations left of the hold
        self.trends = 0  # holds started (a hold renewed before it ran out counts once)

    def _probe_floor(self) -> float:
        floor = super()._probe_floor()
        return floor if not self._hold or floor > self.options.trend_perturbation else self.options.trend_perturbation

    def _observe(self, values: Mapping[str, float], cost: float) -> None:
        if self._y_plus is None:  # the first block of an iteration: nothing to test yet
            super()._observe(values, cost)
            return
        events = self.rejects + self.returns + self.jumps  # counters: they only grow
        super()._observe(values, cost)
        if self._hold:
            self._hold -= 1
        if self.rejects + self.returns + self.jumps != events or not self._scale2:
            return  # no step was taken from this difference (undone, sent back, or no scale yet)
        o = self.options
        z_max, r = o.z_max, o.trend_rate
        z = (self._y_plus_told - cost) / math.sqrt(self._scale2)
        z = z_max if z > z_max else (-z_max if z < -z_max else z)
        # u_i^2 = z^2 for every i (Delta_i = +-1): one average of it serves every parameter
        self._slope2 += r * (z * z - self._slope2)
        slope = self._slope
        total = 0.0
        for i, di in enumerate(self._delta):
            m = slope[i] = slope[i] + r * (z * di - slope[i])
            total += m * m
        # with no slope each average has variance r / (2 - r) E[u_i^2]: T is about chi-square, N dof
        statistic = total * (2 - r) / (r * self._slope2) if self._slope2 > 0 else 0.0
        n = len(slope)
        if self._iterations > o.warmup and statistic > n + o.trend_threshold * math.sqrt(2 * n):
            if not self._hold:
                self.trends += 1
            self._hold = o.trend_hold
        if self._hold:
            self._rho = [o.trend_radius] * n

    def _state(self) -> dict[str, Any]:
        return {**super()._state(), "slope": list(self._slope), "slope2": self._slope2, "hold": self._hold,
                "trends": self.trends}

    def _load_state(self, state: Mapping[str, Any]) -> None:
        super()._load_state(state)
        self._slope = [float(v) for v in state["slope"]]
        self._slope2 = float(state["slope2"])
        self._hold = int(state["hold"])
        self.trends = int(state["trends"])

    def describe(self) -> dict[str, Any]:
        return {**super().describe(), "trends": self.trends}
