"""Statistics exactly as the paper defines them (Sec. 4.1.3).

Steady state: the last 100 blocks of each run. Reported mean: over those
blocks and all runs. Reported standard deviation: the square root of the mean
of the per-run variances (each run's variance over its own window). Variances
and the per-block spread across runs use the N - 1 normalisation, as MATLAB's
``var``/``std`` (the paper's tool) do by default.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from statistics import NormalDist

import numpy as np


@dataclass(frozen=True)
class SteadyState:
    mean: float
    std: float
    runs: int
    window: tuple[int, int]  # 1-based first and last block, inclusive

    def as_dict(self) -> dict:
        return {"mean": self.mean, "std": self.std, "runs": self.runs, "window": list(self.window)}


def steady_state(series: np.ndarray, first_block: int, last_block: int) -> SteadyState:
    """Steady-state statistics of ``series`` (runs x blocks, block 1 in column 0)
    over blocks ``first_block`` .. ``last_block`` (1-based, inclusive)."""
    series = np.asarray(series, dtype=float)
    if series.ndim != 2:
        raise ValueError("series must be runs x blocks")
    if not 1 <= first_block <= last_block <= series.shape[1]:
        raise ValueError(f"window {first_block}-{last_block} is outside blocks 1-{series.shape[1]}")
    window = series[:, first_block - 1:last_block]
    per_run_var = window.var(axis=1, ddof=1) if window.shape[1] > 1 else np.zeros(window.shape[0])
    return SteadyState(float(window.mean()), float(np.sqrt(per_run_var.mean())), series.shape[0],
                       (first_block, last_block))


def last_window(series: np.ndarray, blocks: int = 100) -> SteadyState:
    """The paper's steady state: the last ``blocks`` blocks."""
    n = np.asarray(series).shape[1]
    return steady_state(series, max(1, n - blocks + 1), n)


def per_block_band(series: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean and standard deviation across runs at every block (Figure 5's line and band)."""
    series = np.asarray(series, dtype=float)
    std = series.std(axis=0, ddof=1) if series.shape[0] > 1 else np.zeros(series.shape[1])
    return series.mean(axis=0), std


def excess_pct(steady_cost: float, optimum_cost: float) -> float:
    """Table 2's last column: (SS(CoT) - opt(CoT)) / opt(CoT) x 100 %."""
    return (steady_cost - optimum_cost) / optimum_cost * 100.0


def t_quantile(p: float, dof: int) -> float:
    """Student's t quantile: exact for 1 and 2 degrees of freedom, else the Cornish-Fisher expansion of
    Abramowitz and Stegun 26.7.5 about the normal quantile (relative error 1.2e-3 at 3 degrees of freedom,
    1e-4 at 5, 2e-8 at 29). Written out because scipy is no dependency of the core for one quantile."""
    if not 0 < p < 1 or dof < 1:
        raise ValueError(f"t_quantile needs 0 < p < 1 and dof >= 1, got p={p}, dof={dof}")
    if dof == 1:
        return math.tan(math.pi * (p - 0.5))
    if dof == 2:
        return 2 * (p - 0.5) * math.sqrt(2 / (4 * p * (1 - p)))
    z = NormalDist().inv_cdf(p)
    g = ((z**3 + z) / 4, (5 * z**5 + 16 * z**3 + 3 * z) / 96, (3 * z**7 + 19 * z**5 + 17 * z**3 - 15 * z) / 384,
         (79 * z**9 + 776 * z**7 + 1482 * z**5 - 1920 * z**3 - 945 * z) / 92160)
    return z + sum(gk / dof ** (k + 1) for k, gk in enumerate(g))


def mean_ci95(values: Sequence[float]) -> tuple[float, float]:
    """Mean of independent ``values`` and the half-width of its 95% t interval (NaN for fewer than two)."""
    x = np.asarray(values, dtype=float)
    if x.size < 2:
        return (float(x.mean()) if x.size else math.nan), math.nan
    return float(x.mean()), float(t_quantile(0.975, x.size - 1) * x.std(ddof=1) / math.sqrt(x.size))


def local_minima(values: np.ndarray) -> list[tuple[int, ...]]:
    """Indices of the grid's local minima: points no higher than any neighbour
    (all 3^n - 1 offsets) and lower than at least one; NaN points never qualify.
    The global minimum is among them."""
    v = np.asarray(values, dtype=float)
    # Padding and NaN points are absent neighbours: they neither block nor make a minimum.
    padded = np.pad(v, 1, mode="constant", constant_values=np.nan)
    no_higher = np.isfinite(v)
    lower_somewhere = np.zeros(v.shape, dtype=bool)
    for offset in np.ndindex(*(3,) * v.ndim):
        if all(o == 1 for o in offset):
            continue
        shifted = padded[tuple(slice(o, o + s) for o, s in zip(offset, v.shape))]
        present = np.isfinite(shifted)
        no_higher &= ~present | (v <= shifted)
        lower_somewhere |= present & (v < shifted)
    found = np.argwhere(no_higher & lower_somewhere)
    order = np.argsort([v[tuple(i)] for i in found], kind="stable")
    return [tuple(int(k) for k in found[j]) for j in order]


def descend(values: np.ndarray, start: tuple[int, ...]) -> tuple[int, ...]:
    """The grid point that steepest descent from ``start`` ends at: each move goes to the
    lowest of the (3^n - 1) neighbours while it is lower, NaN points never entered. Two
    points lie in one valley of the grid when they descend to the same local minimum."""
    v = np.asarray(values, dtype=float)
    here = tuple(int(i) for i in start)
    while True:
        best, best_value = here, v[here] if np.isfinite(v[here]) else np.inf
        for offset in np.ndindex(*(3,) * v.ndim):
            nb = tuple(h + o - 1 for h, o in zip(here, offset))
            if nb == here or any(i < 0 or i >= n for i, n in zip(nb, v.shape)):
                continue
            if np.isfinite(v[nb]) and v[nb] < best_value:
                best, best_value = nb, v[nb]
        if best == here:
            return here
        here = best


def stack_runs(runs: Sequence[Sequence[float]]) -> np.ndarray:
    """Runs of equal length as a runs x blocks array."""
    lengths = {len(r) for r in runs}
    if len(lengths) != 1:
        raise ValueError(f"runs have different lengths: {sorted(lengths)}")
    return np.asarray(runs, dtype=float)
