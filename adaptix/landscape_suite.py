"""Benchmark variants of the landscape plant, for ``adaptix compare`` (docs/adapters.md).

* ``landscape`` (adaptix.landscape): the smooth surface, three quadratic wells at
  the paper's Figure 3 minima; optimum 0.2513 at (15 deg, 2.5e5 Pa).
* ``landscape-rugged``: a surface interpolated (bilinearly) from a stored UPed sweep
  grid of this project (``adaptix/data/uped_cot_grid_105.csv``: 105 deg/s,
  flat 100 kN/m ground, 1 deg x 0.5e5 Pa, 30 s per point): a narrow diagonal valley
  with neighbouring cells up to 2x apart; optimum 0.1558 at (14 deg, 2.5e5 Pa).
* ``landscape-moving``: the smooth surface whose minima all shift by
  ``optimum_shift_stride_angle_deg`` and ``optimum_shift_touchdown_pressure``;
  a schedule step moves the optimum mid-run, e.g.
  ``--change 151:plant.optimum_shift_stride_angle_deg=3``.

Both variants keep the landscape's parameters, bounds and noise (sigma 0.005, Sec.
4.1.1), and both take the shift settings. The optimum CoT does not change when
the surface shifts (``--optimum`` stays valid after a ``--change``), as long as
the shifted optimum stays inside the bounds.

Surfaces of other kinds (issue 20), each a plant whose defaults are the benchmark:

* ``landscape-drift``: the smooth surface drifting *continuously*, every minimum
  moving (+0.02 deg, +0.005e5 Pa) per block: (15 deg, 2.5e5 Pa) at block 0,
  (21 deg, 4e5 Pa) at block 300;
* ``landscape-sine``: the smooth surface on a slow cycle, every minimum shifted by
  ``A (1 - cos(2 pi b / T))``, A = (3 deg, 0.75e5 Pa), T = 300 blocks: the optimum
  goes from (15 deg, 2.5e5 Pa) to (21 deg, 4e5 Pa) at block 150 and back;
* ``landscape-outliers``: the smooth surface under heavy-tailed noise (Student's t,
  2 degrees of freedom, scale 0.005) with outlier blocks (each block with
  probability 0.03 costs 0.05-0.15 more, as a stumble would);
* ``landscape-units``: the smooth surface in other units, cost ``40 CoT + 5``
  (noise 40 x 0.005); optimum 40 x 0.2513 + 5 = 15.052;
* ``landscape-cliff``: the smooth surface with a cliff just beyond the optimum:
  +60 % of the optimum (+0.1508) wherever r > 15.75 deg, the start (17 deg, 4e5 Pa)
  on that plateau; optimum 0.2513 at (15 deg, 2.5e5 Pa), 0.75 deg from the edge;
* ``landscape-plateau``: the smooth surface under a flat plateau (0.377) wherever P_td > 3.25e5 Pa,
  the start (12 deg, 4.75e5 Pa) on it, 1.5e5 Pa from the edge; optimum 0.2513 at (15 deg, 2.5e5 Pa);
* ``valley-4``, ``valley-8``: an ill-conditioned quadratic valley
  ``f* + 1/2 (z - z*)^T H (z - z*)`` in the unit box z of 4 or 8 parameters,
  ``H = Q diag(lambda) Q^T`` with a fixed random rotation Q and eigenvalues
  log-spaced over a factor 100 (condition number 100); f* = 0.25 at z*
  (:data:`VALLEY_OPTIMA`).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping
from functools import lru_cache
from importlib.resources import files

import numpy as np
from pydantic import Field

from .landscape import FIGURE3_MINIMA, LandscapePlant, LandscapeSettings
from .parameters import ParameterSpace, ParameterSpec

#: Optimum cost of each suite plant with its default settings (for ``adaptix compare --optimum``).
SUITE_OPTIMA = {"landscape": 0.2513, "landscape-moving": 0.2513, "landscape-rugged": 0.1558,
                "landscape-drift": 0.2513, "landscape-sine": 0.2513, "landscape-outliers": 0.2513,
                "landscape-units": 40 * 0.2513 + 5, "landscape-cliff": 0.2513, "landscape-plateau": 0.2513,
                "valley-4": 0.25, "valley-8": 0.25}

RUGGED_GRID_FILE = "uped_cot_grid_105.csv"


class ShiftedLandscapeSettings(LandscapeSettings):
    optimum_shift_stride_angle_deg: float = Field(default=0.0, description="shift of every minimum in r, deg")
    optimum_shift_touchdown_pressure: float = Field(default=0.0, description="shift in P_td, 1e5 Pa")


class MovingLandscapePlant(LandscapePlant):
    """The smooth landscape, shifted by its settings (a schedule moves it)."""

    Settings = ShiftedLandscapeSettings

    def cost(self, stride_angle_deg: float, touchdown_pressure_1e5pa: float, block: int = 0) -> float:
        s = self.settings
        return super().cost(stride_angle_deg - s.optimum_shift_stride_angle_deg,
                            touchdown_pressure_1e5pa - s.optimum_shift_touchdown_pressure, block)


@lru_cache(maxsize=1)
def rugged_grid() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(r values in deg, P_td values in 1e5 Pa, CoT[r, P_td]) of the stored UPed grid."""
    text = files("adaptix").joinpath("data", RUGGED_GRID_FILE).read_text()
    rows = list(csv.DictReader(line for line in text.splitlines() if not line.startswith("#")))
    r = np.array(sorted({float(row["stride_angle_deg"]) for row in rows}))
    p = np.array(sorted({float(row["touchdown_pressure_1e5pa"]) for row in rows}))
    cot = np.full((len(r), len(p)), np.nan)
    for row in rows:
        cot[np.searchsorted(r, float(row["stride_angle_deg"])),
            np.searchsorted(p, float(row["touchdown_pressure_1e5pa"]))] = float(row["cot"])
    if np.isnan(cot).any():
        raise ValueError(f"{RUGGED_GRID_FILE}: the grid has missing points")
    return r, p, cot


def bilinear(axis_x: np.ndarray, axis_y: np.ndarray, grid: np.ndarray, x: float, y: float) -> float:
    """Bilinear interpolation on a regular grid, clamped to its edges.

    By hand: numpy has no 2-D interpolator and scipy is not a core dependency;
    this is one cell lookup and four weights."""
    x = min(max(x, axis_x[0]), axis_x[-1])
    y = min(max(y, axis_y[0]), axis_y[-1])
    i = min(int(np.searchsorted(axis_x, x, side="right")) - 1, len(axis_x) - 2)
    j = min(int(np.searchsorted(axis_y, y, side="right")) - 1, len(axis_y) - 2)
    tx = (x - axis_x[i]) / (axis_x[i + 1] - axis_x[i])
    ty = (y - axis_y[j]) / (axis_y[j + 1] - axis_y[j])
    return float((1 - tx) * (1 - ty) * grid[i, j] + tx * (1 - ty) * grid[i + 1, j]
                 + (1 - tx) * ty * grid[i, j + 1] + tx * ty * grid[i + 1, j + 1])


class RuggedLandscapePlant(MovingLandscapePlant):
    """The UPed grid of the main case, interpolated; shifted by its settings.

    The landscape's curvature and drift settings do not apply to it (the grid is
    the surface)."""

    def cost(self, stride_angle_deg: float, touchdown_pressure_1e5pa: float, block: int = 0) -> float:
        s = self.settings
        r, p, cot = rugged_grid()
        return bilinear(r, p, cot, stride_angle_deg - s.optimum_shift_stride_angle_deg,
                        touchdown_pressure_1e5pa - s.optimum_shift_touchdown_pressure)


class DriftingLandscapeSettings(ShiftedLandscapeSettings):
    drift_stride_angle_deg_per_block: float = Field(default=0.02, description="optimum drift in r")
    drift_touchdown_pressure_per_block: float = Field(default=0.005, description="drift in P_td, 1e5 Pa")


class DriftingLandscapePlant(MovingLandscapePlant):
    """The smooth landscape whose optimum drifts at a constant rate (the landscape's drift settings,
    on by default): (15 deg, 2.5e5 Pa) at block 0, (21 deg, 4e5 Pa) at block 300."""

    Settings = DriftingLandscapeSettings


class CyclingLandscapeSettings(ShiftedLandscapeSettings):
    cycle_stride_angle_deg: float = Field(default=3.0, description="amplitude A of the cycle in r, deg")
    cycle_touchdown_pressure: float = Field(default=0.75, description="amplitude in P_td, 1e5 Pa")
    cycle_period_blocks: float = Field(default=300.0, gt=0, description="period T of the cycle, blocks")


class CyclingLandscapePlant(MovingLandscapePlant):
    """The smooth landscape on a slow cycle: every minimum shifted by A (1 - cos(2 pi b / T)) at block b."""

    Settings = CyclingLandscapeSettings

    def cost(self, stride_angle_deg: float, touchdown_pressure_1e5pa: float, block: int = 0) -> float:
        s = self.settings
        phase = 1.0 - math.cos(2.0 * math.pi * block / s.cycle_period_blocks)
        return super().cost(stride_angle_deg - s.cycle_stride_angle_deg * phase,
                            touchdown_pressure_1e5pa - s.cycle_touchdown_pressure * phase, block)


class OutlierLandscapeSettings(ShiftedLandscapeSettings):
    noise_degrees_of_freedom: float = Field(default=2.0, gt=0, description="nu of the Student-t noise "
                                            "(its scale is cost_noise_std; nu = 2: infinite variance)")
    outlier_probability: float = Field(default=0.03, ge=0, le=1, description="chance that a block is an outlier")
    outlier_low: float = Field(default=0.05, ge=0, description="least extra cost of an outlier block")
    outlier_high: float = Field(default=0.15, ge=0, description="largest extra cost of an outlier block")


class OutlierLandscapePlant(MovingLandscapePlant):
    """The smooth landscape, measured under heavy-tailed noise with outlier blocks (a stumble costs more)."""

    Settings = OutlierLandscapeSettings

    def measurement_noise(self) -> float:
        s = self.settings
        noise = s.cost_noise_std * float(self._rng.standard_t(s.noise_degrees_of_freedom))
        # both draws every block, so the noise stream does not depend on which blocks were outliers
        outlier, extra = float(self._rng.random()), float(self._rng.uniform(s.outlier_low, s.outlier_high))
        return noise + (extra if outlier < s.outlier_probability else 0.0)


class UnitsLandscapeSettings(ShiftedLandscapeSettings):
    cost_noise_std: float = Field(default=40 * 0.005, ge=0, description="sigma of the measured-cost noise")
    cost_scale: float = Field(default=40.0, gt=0, description="cost per unit of CoT")
    cost_offset: float = Field(default=5.0, description="cost at zero CoT")


class UnitsLandscapePlant(MovingLandscapePlant):
    """The smooth landscape in other units: cost = cost_scale x CoT + cost_offset, noise scaled alike."""

    Settings = UnitsLandscapeSettings

    def cost(self, stride_angle_deg: float, touchdown_pressure_1e5pa: float, block: int = 0) -> float:
        s = self.settings
        return s.cost_scale * super().cost(stride_angle_deg, touchdown_pressure_1e5pa, block) + s.cost_offset


class CliffLandscapeSettings(ShiftedLandscapeSettings):
    cliff_stride_angle_deg: float = Field(default=15.75, description="the cliff's edge: higher cost beyond this r")
    cliff_height: float = Field(default=0.6 * FIGURE3_MINIMA[0][0], ge=0, description="extra CoT beyond the edge "
                                "(60 % of the optimum)")


class CliffLandscapePlant(MovingLandscapePlant):
    """The smooth landscape with a cliff 0.75 deg beyond the optimum; the run starts on its plateau."""

    Settings = CliffLandscapeSettings

    def parameters(self) -> list[ParameterSpec]:
        stride, pressure = super().parameters()
        return [stride.model_copy(update={"initial": 17.0}), pressure]

    def cost(self, stride_angle_deg: float, touchdown_pressure_1e5pa: float, block: int = 0) -> float:
        s = self.settings
        beyond = stride_angle_deg - s.optimum_shift_stride_angle_deg > s.cliff_stride_angle_deg
        return super().cost(stride_angle_deg, touchdown_pressure_1e5pa, block) + (s.cliff_height if beyond else 0.0)


class PlateauLandscapeSettings(ShiftedLandscapeSettings):
    plateau_touchdown_pressure: float = Field(default=3.25, description="the plateau's edge: a flat cost above "
                                              "this P_td, 1e5 Pa")
    plateau_cost: float = Field(default=1.5 * FIGURE3_MINIMA[0][0], description="the plateau's CoT "
                                "(1.5 x the optimum)")


class PlateauLandscapePlant(MovingLandscapePlant):
    """The smooth landscape under a flat plateau, as UPed's final model has one (docs/reproduction.md):
    wherever P_td > 3.25e5 Pa the cost is 0.377 whatever the parameters, and the run starts on it at
    (12 deg, 4.75e5 Pa), 1.5e5 Pa from the edge (ten of the paper's P_td probes of 0.15e5 Pa), so only a
    learner that keeps moving where it measures no slope finds the valley."""

    Settings = PlateauLandscapeSettings

    def parameters(self) -> list[ParameterSpec]:
        stride, pressure = super().parameters()
        return [stride, pressure.model_copy(update={"initial": 4.75})]

    def cost(self, stride_angle_deg: float, touchdown_pressure_1e5pa: float, block: int = 0) -> float:
        s = self.settings
        if touchdown_pressure_1e5pa - s.optimum_shift_touchdown_pressure > s.plateau_touchdown_pressure:
            return s.plateau_cost
        return super().cost(stride_angle_deg, touchdown_pressure_1e5pa, block)


#: Parameters of the valleys: UPed's four gait parameters (docs/parameters.md) and their fore/hind
#: splits; the surface is synthetic, the names only give it working units and ranges.
VALLEY_PARAMETERS = (
    ParameterSpec(name="stride_angle", initial=12.0, lower=10.0, upper=25.0, unit="deg", si_per_unit=math.pi / 180,
                  step=0.3, saturation=25.0, description="stride angle r"),
    ParameterSpec(name="touchdown_pressure", initial=4.0, lower=2.0, upper=10.0, unit="1e5 Pa", si_per_unit=1e5,
                  step=0.15, saturation=25.0, description="piston pressure at touchdown P_td"),
    ParameterSpec(name="knee_stiffness", initial=30.0, lower=10.0, upper=150.0, unit="N m/rad", step=2.0,
                  saturation=25.0, description="knee spring stiffness"),
    ParameterSpec(name="knee_rest_angle", initial=0.0, lower=-10.0, upper=20.0, unit="deg",
                  si_per_unit=math.pi / 180, step=0.5, saturation=25.0, description="knee spring rest angle"),
    *(ParameterSpec(name=f"{name}_asymmetry", initial=0.0, lower=-0.5, upper=0.5, step=0.02, saturation=25.0,
                    description=f"fore/hind split a of the {name}: (1 - a) on the front legs, (1 + a) hind")
      for name in ("stride_angle", "touchdown_pressure", "knee_stiffness", "knee_rest_angle")),
)

VALLEY_OPTIMUM = 0.25  # f*
VALLEY_CONDITION = 100.0  # largest / smallest eigenvalue of H
VALLEY_START_EXCESS = 1.0  # f(start) - f* = this x f*: the eigenvalues' scale


@lru_cache(maxsize=None)
def valley(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(z* in the unit box, H, eigenvalues of H) of the n-parameter valley: a fixed rotation
    (QR of a Gaussian matrix, seed 20 + n), eigenvalues log-spaced over VALLEY_CONDITION and
    scaled so that the start costs VALLEY_START_EXCESS x f* above the optimum."""
    rng = np.random.default_rng(20 + n)
    q, r = np.linalg.qr(rng.normal(size=(n, n)))
    q = q * np.sign(np.diag(r))  # a unique rotation of the draw
    z_opt = rng.uniform(0.35, 0.65, size=n)
    eig = np.geomspace(1.0, VALLEY_CONDITION, n)
    space = ParameterSpace(VALLEY_PARAMETERS[:n])
    lo = np.array([s.lower for s in space])
    span = np.array([s.upper - s.lower for s in space])
    offset = (np.array([s.initial for s in space]) - lo) / span - z_opt
    h = q @ np.diag(eig) @ q.T
    eig = eig * VALLEY_START_EXCESS * VALLEY_OPTIMUM / (0.5 * offset @ h @ offset)
    h = q @ np.diag(eig) @ q.T
    return z_opt, h, eig


class ValleyPlant(LandscapePlant):
    """An ill-conditioned rotated quadratic valley over ``n_parameters`` (module docstring)."""

    n_parameters = 4

    def parameters(self) -> list[ParameterSpec]:
        return list(VALLEY_PARAMETERS[:self.n_parameters])

    def valley_optimum(self) -> dict[str, float]:
        """Where the valley's floor is (working units)."""
        z_opt, _, _ = valley(self.n_parameters)
        return {s.name: s.lower + float(z) * (s.upper - s.lower) for s, z in zip(self._space, z_opt)}

    def working_cost(self, working: Mapping[str, float], block: int) -> float:
        z_opt, h, _ = valley(self.n_parameters)
        e = np.array([(working[s.name] - s.lower) / (s.upper - s.lower) for s in self._space]) - z_opt
        return VALLEY_OPTIMUM + 0.5 * float(e @ h @ e)


class Valley8Plant(ValleyPlant):
    n_parameters = 8
