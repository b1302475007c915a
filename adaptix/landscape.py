"""The benchmark landscape: a cheap CoT surface over (stride angle, touchdown pressure).

Its local minima are placed at the paper's Figure 3 values (omega = 105 deg/s,
flat 100 kN/m uneven ground):

=============  ===========  ===================
CoT            r (deg)      P_td (1e5 Pa)
=============  ===========  ===================
0.2513 global  15           2.5
0.2593         20.75        2.5
0.3269         16.5         6.25
=============  ===========  ===================

The surface is the lower envelope of three quadratic wells, one per minimum,
so each minimum sits exactly where the paper puts it (a smooth sum of wells
would shift them). Measured CoT gets zero-mean Gaussian noise (sigma 0.005,
Sec. 4.1.1). The optimum may drift during a run, for tracking benchmarks.

It serves tests, examples and adapter benchmarks; it never stands in for the
UPed simulation.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from pydantic import Field

from .parameters import ParameterSpace, ParameterSpec
from .plant import Gait, Plant, Settings
from .records import BlockRecord

DEG = math.pi / 180.0
BAR_1E5 = 1e5

#: (CoT, r in deg, P_td in 1e5 Pa) of Figure 3's three minima.
FIGURE3_MINIMA = ((0.2513, 15.0, 2.5), (0.2593, 20.75, 2.5), (0.3269, 16.5, 6.25))


class LandscapeSettings(Settings):
    cost_noise_std: float = Field(default=0.005, ge=0, description="sigma of the measured-CoT noise")
    curvature_stride_angle: float = Field(default=0.003, gt=0, description="CoT per deg^2 of each well")
    curvature_touchdown_pressure: float = Field(default=0.01, gt=0, description="CoT per (1e5 Pa)^2")
    drift_stride_angle_deg_per_block: float = Field(default=0.0, description="optimum drift in r")
    drift_touchdown_pressure_per_block: float = Field(default=0.0, description="drift in P_td, 1e5 Pa")
    stride_period_s: float = Field(default=0.57, gt=0, description="nominal stride duration for records")


class LandscapePlant(Plant):
    """Noisy CoT surface with the paper's Figure 3 minima; needs no gait."""

    Settings = LandscapeSettings
    default_metric = "reported"
    requires_gait = False

    def __init__(self, settings=None):
        super().__init__(settings)
        self._rng = np.random.default_rng(0)
        self._block = 0
        self._space = ParameterSpace(self.parameters())

    def parameters(self) -> list[ParameterSpec]:
        return [
            ParameterSpec(name="stride_angle", initial=12.0, lower=10.0, upper=25.0, unit="deg",
                          si_per_unit=DEG, step=0.3, saturation=25.0,
                          description="stride angle r (paper Sec. 3.1)"),
            ParameterSpec(name="touchdown_pressure", initial=4.0, lower=2.0, upper=10.0, unit="1e5 Pa",
                          si_per_unit=BAR_1E5, step=0.15, saturation=25.0,
                          description="piston pressure at touchdown P_td (Eq. 1)"),
        ]

    def reset(self, seed: int) -> None:
        self._rng = np.random.default_rng(seed)
        self._block = 0

    def cost(self, stride_angle_deg: float, touchdown_pressure_1e5pa: float, block: int = 0) -> float:
        """Noiseless CoT at (r, P_td) for block index ``block`` (drift)."""
        s = self.settings
        shift_r = s.drift_stride_angle_deg_per_block * block
        shift_p = s.drift_touchdown_pressure_per_block * block
        return min(
            value
            + s.curvature_stride_angle * (stride_angle_deg - r - shift_r) ** 2
            + s.curvature_touchdown_pressure * (touchdown_pressure_1e5pa - p - shift_p) ** 2
            for value, r, p in FIGURE3_MINIMA
        )

    def working_cost(self, working: Mapping[str, float], block: int) -> float:
        """Noiseless cost of block ``block`` at the parameter values ``working`` (working units)."""
        return self.cost(working["stride_angle"], working["touchdown_pressure"], block)

    def measurement_noise(self) -> float:
        """The measurement noise of one block's cost: one draw of the plant's generator."""
        return float(self._rng.normal(0.0, self.settings.cost_noise_std)) if self.settings.cost_noise_std else 0.0

    def run_block(self, gait: Gait | None, values_si: Mapping[str, float], n_strides: int = 5) -> BlockRecord:
        working = self._space.from_si(values_si)  # the surface is written in the working units (deg, 1e5 Pa)
        cost = self.working_cost(working, self._block)
        self._block += 1
        noise = self.measurement_noise()
        duration = n_strides * self.settings.stride_period_s
        return BlockRecord(
            time_s=np.array([0.0]),
            sample_period_s=np.array([duration]),
            stride_start_s=np.arange(n_strides) * self.settings.stride_period_s,
            reported_cost=cost,
            cost_noise=noise,
        )
