"""A gait's commands at a simulated plant's controller samples, and the swing phases in them.

A plant walks a block as arrays: the gait's joint targets (rad), their rates (rad/s) and
which legs swing, one row per controller sample. ``sample_gait`` asks the gait for them
over a column of times at once (the built-in gaits broadcast), else time by time, and
when the gait does not say which legs swing (:meth:`adaptix.plant.Gait.swing_mask` returns
None) it infers it: a swing leg moves forward, its hip target decreasing (the convention
of plugins/gaits: positive = foot backward).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from ..plant import Gait


@dataclass(frozen=True)
class GaitSamples:
    """A gait at n sample times: ``targets`` (n x columns, rad), ``velocities`` (their rates, rad/s) and
    ``swing`` (n x columns, bool: the leg swings)."""

    targets: np.ndarray
    velocities: np.ndarray
    swing: np.ndarray


def per_sample(function: Callable, t_s: np.ndarray, values_si: Mapping[str, float]) -> np.ndarray | None:
    """``function(t, values_si)`` over the times ``t_s`` (n,): one call on the column of times when it
    broadcasts to n rows, else one call per time; None when the function answers None (a gait that
    does not say)."""
    try:
        out = function(t_s[:, None], values_si)
        if out is None:
            return None
        out = np.asarray(out)
        if out.ndim == 2 and out.shape[0] == t_s.size:
            return out
    except (ValueError, TypeError):
        pass
    rows = [function(float(t), values_si) for t in t_s]
    if any(row is None for row in rows):
        return None
    return np.array([np.asarray(row) for row in rows])


def sample_gait(gait: Gait, values_si: Mapping[str, float], t_s: np.ndarray) -> GaitSamples:
    """The gait's targets, target velocities and swing flags at the times ``t_s`` (s), for the
    parameter values ``values_si`` (SI); the swing inferred from the targets when the gait does not
    give it: ``swing = velocities < 0``."""
    targets = np.asarray(per_sample(gait.targets, t_s, values_si), dtype=float)
    velocities = np.asarray(per_sample(gait.target_velocities, t_s, values_si), dtype=float)
    swing = per_sample(gait.swing_mask, t_s, values_si)
    if swing is None:  # the gait does not say: a swing leg moves forward, hip target decreasing
        swing = velocities < 0
    return GaitSamples(targets, velocities, np.asarray(swing, dtype=bool))


def swing_intervals(swing: np.ndarray, leg: int) -> list[tuple[int, int]]:
    """(start, stop) sample indices of each run of swing samples of one leg (stop exclusive)."""
    s = swing[:, leg].astype(np.int8)
    edges = np.flatnonzero(np.diff(np.concatenate(([0], s, [0]))))
    return list(zip(edges[::2].tolist(), edges[1::2].tolist()))


__all__ = ["GaitSamples", "per_sample", "sample_gait", "swing_intervals"]
