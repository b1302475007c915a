"""The uneven compliant ground of the paper (Sec. 4.1.1, Eq. 12), for any legged plant.

Along the walking direction the ground is a sequence of cells; in each, the stiffness,
the damping and the slope are their nominal values plus an AR(1) perturbation (Eq. 12).
``GroundProfile`` generates the cells, seeded, as a robot walks on; ``GroundSettings``
is the block of plant settings that describes such a ground, the same keys for every
plant that walks on it (UPed, Solo-12), with ``ground_profile`` and ``ground_figures``
turning them into a profile and its SI figures. A plant's step kernel reads the arrays of
``as_lists`` as one table, looks a foot up in it and applies the contact law of
:mod:`adaptix.sim.contact` (whose ``G_*`` constants name the table's rows).
"""

from __future__ import annotations

import math
from typing import ClassVar, Literal

import numpy as np
from pydantic import Field

from ..plant import Settings


class AR1Sequence:
    """Eq. 12, in its correct form: x(n+1) = alpha x(n) + sqrt(1 - alpha^2) zeta(n).

    zeta(n) and x(1) are i.i.d. N(0, sigma^2), so the sequence is stationary
    with variance sigma^2 and lag-1 autocorrelation alpha (paper Sec. 4.1.1).
    """

    def __init__(self, alpha: float, sigma: float, rng: np.random.Generator):
        if not 0.0 <= alpha <= 1.0:
            raise ValueError(f"alpha must lie in [0, 1], got {alpha}")
        if sigma < 0:
            raise ValueError(f"sigma must be non-negative, got {sigma}")
        self.alpha = float(alpha)
        self.sigma = float(sigma)
        self._rng = rng
        self._last: float | None = None

    def take(self, n: int) -> np.ndarray:
        """The next ``n`` values of the sequence (continues where the last call stopped)."""
        zeta = self._rng.normal(0.0, self.sigma, size=n) if self.sigma > 0 else np.zeros(n)
        out = np.empty(n)
        gain = math.sqrt(1.0 - self.alpha**2)
        x = self._last
        for i in range(n):
            # x(1) is drawn like zeta: N(0, sigma^2)
            x = zeta[i] if x is None else self.alpha * x + gain * zeta[i]
            out[i] = x
        self._last = x
        return out


class GroundProfile:
    """Uneven ground along the path (paper Sec. 4.1.1), in cells of ``cell_length_m``.

    In cell n the ground has stiffness K_gnd + x_K(n), damping c + x_c(n) and slope
    slope + x_s(n), each perturbation an AR(1) sequence of Eq. 12. The height is the
    integral of the slope, continuous across cells; with ``slope_in_height=False`` (the setting
    ``slope_mode = "contact"``) the height stays level and the slope only tilts each cell's
    contact normal and tangent (the cos and sin rows; ``tan_slope`` is then 0). Cells are generated on demand as the
    robot walks on, from the same seeded generators, so the ground is fixed by the seed.
    """

    def __init__(
        self,
        stiffness_n_per_m: float,
        damping_ns_per_m: float,
        slope_rad: float,
        *,
        uneven: bool,
        alpha: float,
        stiffness_std: float,
        damping_std: float,
        slope_std_rad: float,
        cell_length_m: float,
        rng: np.random.Generator,
        start_x_m: float = -2.0,
        chunk_cells: int = 2000,
        slope_in_height: bool = True,
    ):
        self.cell_length_m = float(cell_length_m)
        self.slope_in_height = bool(slope_in_height)
        self.start_x_m = float(start_x_m)
        self.nominal = (float(stiffness_n_per_m), float(damping_ns_per_m), float(slope_rad))
        self.uneven = uneven
        seeds = rng.spawn(3)
        self._sequences = [
            AR1Sequence(alpha, stiffness_std if uneven else 0.0, seeds[0]),
            AR1Sequence(alpha, damping_std if uneven else 0.0, seeds[1]),
            AR1Sequence(alpha, slope_std_rad if uneven else 0.0, seeds[2]),
        ]
        self._chunk = chunk_cells
        self.stiffness = np.zeros(0)
        self.damping = np.zeros(0)
        self.tan_slope = np.zeros(0)
        self.cos_slope = np.zeros(0)
        self.sin_slope = np.zeros(0)
        self.height_at_cell_start = np.zeros(0)
        self.cell_start_x = np.zeros(0)
        self.extend()

    @property
    def end_x_m(self) -> float:
        return self.start_x_m + self.stiffness.size * self.cell_length_m

    def extend(self) -> None:
        """Append one chunk of cells."""
        n = self._chunk
        k0, c0, s0 = self.nominal
        # physical floor: a perturbation never makes the ground pull or lose all stiffness
        k = np.maximum(k0 + self._sequences[0].take(n), 0.05 * k0)
        c = np.maximum(c0 + self._sequences[1].take(n), 0.0)
        s = s0 + self._sequences[2].take(n)
        # the slope contact only ("contact"): the ground stays level, its normals tilted by the slope
        tan_s = np.tan(s) if self.slope_in_height else np.zeros(n)
        z_prev = self.height_at_cell_start[-1] + self.tan_slope[-1] * self.cell_length_m if self.stiffness.size else 0.0
        z = z_prev + np.concatenate(([0.0], np.cumsum(tan_s[:-1]) * self.cell_length_m))
        x = self.end_x_m + np.arange(n) * self.cell_length_m
        self.stiffness = np.concatenate((self.stiffness, k))
        self.damping = np.concatenate((self.damping, c))
        self.tan_slope = np.concatenate((self.tan_slope, tan_s))
        self.cos_slope = np.concatenate((self.cos_slope, np.cos(s)))
        self.sin_slope = np.concatenate((self.sin_slope, np.sin(s)))
        self.height_at_cell_start = np.concatenate((self.height_at_cell_start, z))
        self.cell_start_x = np.concatenate((self.cell_start_x, x))

    def change_ahead(
        self,
        from_x_m: float,
        stiffness_n_per_m: float,
        damping_ns_per_m: float,
        slope_rad: float,
        stiffness_std: float,
        damping_std: float,
        slope_std_rad: float,
    ) -> None:
        """New nominal values and spreads for the ground beyond ``from_x_m``.

        Cells up to ``from_x_m`` stay as they are (the robot stands on them); the path
        after them is regenerated with the new figures, the AR(1) sequences and the
        height continuing from where they are, so the ground stays continuous.
        """
        keep = int(np.clip((from_x_m - self.start_x_m) / self.cell_length_m, 1, self.stiffness.size))
        for name in ("stiffness", "damping", "tan_slope", "cos_slope", "sin_slope", "height_at_cell_start", "cell_start_x"):
            setattr(self, name, getattr(self, name)[:keep])
        self.nominal = (float(stiffness_n_per_m), float(damping_ns_per_m), float(slope_rad))
        for seq, std in zip(self._sequences, (stiffness_std, damping_std, slope_std_rad)):
            seq.sigma = float(std) if self.uneven else 0.0
        self.extend()

    def as_lists(self) -> tuple[list[float], ...]:
        """The cell arrays as Python lists for the step kernels' ground table (rows
        adaptix.sim.contact.G_*): (height at cell start, tan slope, cell start x, cos slope,
        sin slope, stiffness, damping)."""
        return (
            self.height_at_cell_start.tolist(),
            self.tan_slope.tolist(),
            self.cell_start_x.tolist(),
            self.cos_slope.tolist(),
            self.sin_slope.tolist(),
            self.stiffness.tolist(),
            self.damping.tolist(),
        )

    def cell_index(self, x_m):
        """Index of the cell under each x (extends the ground if needed)."""
        x = np.asarray(x_m, dtype=float)
        while np.max(x) >= self.end_x_m - self.cell_length_m:
            self.extend()
        idx = ((x - self.start_x_m) / self.cell_length_m).astype(np.intp)
        return np.clip(idx, 0, self.stiffness.size - 1)

    def height_m(self, x_m):
        """Ground height z(x) (m)."""
        i = self.cell_index(x_m)
        return self.height_at_cell_start[i] + self.tan_slope[i] * (np.asarray(x_m) - self.cell_start_x[i])


class GroundSettings(Settings):
    """The plant settings of the uneven compliant ground (paper Sec. 4.1.1, Eq. 12).

    A plant's settings model that walks on ``GroundProfile`` derives from this one, so every
    such plant has the same ground keys, defaults, bounds and meanings: 100 kN/m (tile; 20 kN/m
    is the paper's mulch) and 100 N s/m nominal; AR(1) perturbations with alpha 0.95,
    10% standard deviation on stiffness and damping, 0.5 deg on slope.
    """

    #: the settings that change the ground ahead of a walking robot at once (``GroundProfile.change_ahead``);
    #: ``uneven``, ``ar_alpha`` and the cell length need a new profile (the next reset)
    AHEAD_KEYS: ClassVar[frozenset[str]] = frozenset({
        "ground_stiffness_n_per_m", "ground_damping_ns_per_m", "slope_deg",
        "stiffness_std_fraction", "damping_std_fraction", "slope_std_deg",
    })

    ground_stiffness_n_per_m: float = Field(default=100e3, gt=0, description="nominal K_gnd (N/m)")
    ground_damping_ns_per_m: float = Field(default=100.0, ge=0, description="nominal ground damping (N s/m)")
    slope_deg: float = Field(default=0.0, ge=-20, le=20, description="mean longitudinal slope, + uphill (deg)")
    slope_mode: Literal["incline", "contact"] = Field(
        default="incline",
        description="how the slope acts (takes effect at the next reset): 'incline', the ground rises along it and "
        "the robot climbs; 'contact', the ground's height stays level and each foot's contact normal is tilted by "
        "its cell's slope, the slope a parameter of the point contact beside its stiffness and damping, as Sec. "
        "4.1.1 lists them (issue 17: the paper may never have made the robot climb)")
    uneven: bool = Field(default=True, description="perturb stiffness, damping, slope along the path (Eq. 12)")
    ar_alpha: float = Field(default=0.95, ge=0, le=1, description="alpha of Eq. 12")
    stiffness_std_fraction: float = Field(default=0.10, ge=0, description="std of K_gnd / nominal")
    damping_std_fraction: float = Field(default=0.10, ge=0, description="std of damping / nominal")
    slope_std_deg: float = Field(default=0.5, ge=0, description="std of the slope (deg)")
    # at least 1 mm (a foot's contact patch is larger): the ground is generated cell by cell as the
    # robot walks, so a vanishing cell would make a block's memory grow without bound
    ground_cell_length_m: float = Field(
        default=0.1, ge=1e-3, le=100.0,
        description="path length per AR(1) sample (m), 1 mm to 100 m: correlation length 0.1/(1-0.95) = 2 m",
    )

    def ground_figures(self) -> dict[str, float]:
        """The nominal ground and its spreads, SI: the keywords that ``GroundProfile`` and
        ``GroundProfile.change_ahead`` take (N/m, N s/m, rad)."""
        si = self.to_si()
        return dict(
            stiffness_n_per_m=si["ground_stiffness_n_per_m"],
            damping_ns_per_m=si["ground_damping_ns_per_m"],
            slope_rad=si["slope_rad"],
            stiffness_std=si["stiffness_std_fraction"] * si["ground_stiffness_n_per_m"],
            damping_std=si["damping_std_fraction"] * si["ground_damping_ns_per_m"],
            slope_std_rad=si["slope_std_rad"],
        )

    def ground_profile(self, rng: np.random.Generator) -> GroundProfile:
        """A new ground of these settings, its cells drawn from ``rng``."""
        return GroundProfile(**self.ground_figures(), uneven=self.uneven, alpha=self.ar_alpha,
                             cell_length_m=self.ground_cell_length_m, rng=rng,
                             slope_in_height=self.slope_mode == "incline")


__all__ = ["AR1Sequence", "GroundProfile", "GroundSettings"]
