"""An offline CMA-ES search over a run's parameters, every evaluation a work unit on the run store.

What an online run is measured against when no sweep can cover its parameters (four or five of
them): examples/solo_knee_offline.py (Solo-12's knee study) and examples/reactive_bound_search.py
(UPed's reactive bound gains). The search runs in the unit box of the parameters' declared bounds;
pycma (the ``cma`` package) is seeded and told the stored losses, so a resumed search proposes the
same points again and the store computes only the missing ones, and a larger budget extends a
finished search. The budget is therefore not part of a search's identity.
"""

from __future__ import annotations

import csv
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..runs.config import RunConfig
from ..runs.execution import run_units
from .sweep import point_key


@dataclass(frozen=True)
class SearchBox:
    """The searched parameters in their working units: ``lower + u * span`` for ``u`` in the unit box."""

    names: tuple[str, ...]
    lower: np.ndarray
    span: np.ndarray
    initial: np.ndarray
    decimals: int = 4  # the working values are rounded so that the store's unit keys read

    @classmethod
    def of(cls, config: RunConfig, names: Sequence[str], decimals: int = 4) -> SearchBox:
        """The box of ``names``' declared bounds on the plant and gait of ``config``."""
        from ..runs.resolve import resolve

        setup = resolve(config, build_adapter=False)
        try:
            specs = [setup.all_specs[n] for n in names]
        finally:
            setup.close()
        return cls(tuple(names), np.array([s.lower for s in specs]), np.array([s.upper - s.lower for s in specs]),
                   np.array([s.initial for s in specs]), decimals)

    def unit(self, working: Mapping[str, float] | None = None) -> np.ndarray:
        """The unit-box point of ``working`` values (the declared initial values where not given)."""
        working = working or {}
        unknown = sorted(set(working) - set(self.names))
        if unknown:
            raise ValueError(f"{unknown} are not searched: {list(self.names)}")
        values = np.array([float(working.get(n, x)) for n, x in zip(self.names, self.initial)])
        return (values - self.lower) / self.span

    def point(self, u: np.ndarray) -> dict[str, float]:
        """The working values of unit-box point ``u`` (clipped to the box)."""
        values = self.lower + np.clip(u, 0.0, 1.0) * self.span
        return {n: round(float(v), self.decimals) for n, v in zip(self.names, values)}


def parse_point(text: str | None) -> dict[str, float]:
    """``NAME=VALUE,...`` as {name: value} (empty for None)."""
    return {k: float(v) for k, v in (item.split("=") for item in text.split(","))} if text else {}


def cma_search(store, exp_id: int, executor, box: SearchBox, start: np.ndarray, *, sigma: float, popsize: int,
               seed: int, budget: int, unit_spec: Callable[[dict[str, float]], dict], unit_fn: Callable,
               loss: Callable[[dict], float], log=None) -> list[dict]:
    """Seeded CMA-ES from ``start`` (unit box) for whole generations until ``budget`` evaluations: each
    candidate's ``unit_spec(values)`` run by ``unit_fn`` as a unit of experiment ``exp_id``. Returns one row per
    evaluation: generation, the working values, the unit's mean_cost, mean_velocity_m_s, invalid_blocks and
    the loss."""
    import cma

    log = log or (lambda text: print(text, file=sys.stderr, flush=True))
    es = cma.CMAEvolutionStrategy(start, sigma, {"bounds": [0.0, 1.0], "popsize": popsize, "seed": seed,
                                                 "verbose": -9})
    rows: list[dict] = []
    generation = 0
    while len(rows) < budget:
        candidates = es.ask()
        values = [box.point(u) for u in candidates]
        units = {f"g{generation:03d}/{i}/{point_key(v)}": unit_spec(v) for i, v in enumerate(values)}
        results = run_units(units, unit_fn, executor, store, exp_id)
        losses = [loss(results[k]) for k in units]
        es.tell(candidates, losses)
        for key, v, value in zip(units, values, losses):
            r = results[key]
            rows.append({"generation": generation, **v, "mean_cost": r["mean_cost"],
                         "mean_velocity_m_s": r["mean_velocity_m_s"], "invalid_blocks": r["invalid_blocks"],
                         "loss": value})
        best = min(rows, key=lambda row: row["loss"])
        log(f"generation {generation}: {len(rows)} evaluations, best loss {best['loss']:.4f} at "
            + ", ".join(f"{n} {best[n]:g}" for n in box.names))
        generation += 1
    return rows


def write_rows(path: str | Path, rows: Sequence[Mapping]) -> None:
    """The search's rows as CSV (the columns of the first row)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


__all__ = ["SearchBox", "cma_search", "parse_point", "write_rows"]
