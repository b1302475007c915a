"""Work units: pure, picklable functions of a plain spec, run in any worker.

A unit's result depends only on its spec (which carries its seeds), never on
the executor, the worker or the order units finish in.
"""

from __future__ import annotations

import math
import functools
from typing import Any

import numpy as np

from ..runs.config import RunConfig
from ..runs.execution import UnitResult
from ..runs.loop import BlockRow, RunAborted, derived_seed, run_online, told_rows, walk_block
from ..runs.resolve import resolve
from ..runs.store import block_row_to_dict


def online_run_unit(spec: dict[str, Any]) -> UnitResult:
    """One online run: ``spec = {"config": RunConfig as JSON}``.

    Result: ``{"aborted": reason or None, "costs": told cost per block,
    "values": {name: value per block}}``; every block attempt goes to the
    store's block table.
    """
    config = RunConfig.model_validate(spec["config"])
    setup = resolve(config)
    rows: list[BlockRow] = []
    aborted = None
    with setup.plant:
        try:
            run_online(setup, on_row=rows.append)
        except RunAborted as exc:  # the robot kept falling: keep the run, flagged
            aborted = str(exc)
    told = told_rows(rows)
    result = {
        "aborted": aborted,
        "costs": [r.told_cost for r in told],
        "values": {name: [r.values[name] for r in told] for name in setup.space.names},
    }
    return UnitResult(result, [block_row_to_dict(r) for r in rows])


@functools.lru_cache(maxsize=2)
def _sweep_setup(config_json: str):
    """One resolved plant per sweep config and worker process.

    Every point of a sweep shares its config, and building a plant (a DART
    world, a pinocchio model) can cost more than simulating a short point; each
    repeat starts with ``plant.reset(seed)``, which restores the whole initial
    state, so a reused plant gives the numbers a fresh one gives
    (tests/core/test_experiments.py checks this on UPed).
    """
    return resolve(RunConfig.model_validate_json(config_json), build_adapter=False)


def sweep_point_unit(spec: dict[str, Any]) -> dict[str, Any]:
    """The mean CoT at one grid point with the parameters held fixed.

    ``spec = {"config": RunConfig JSON, "point": {name: working value},
    "duration_s": simulated time per repeat, "repeats": int, "warmup_blocks": int}``.
    Each repeat restarts the plant with seed ``derived_seed(config.seed, repeat)``
    (the same seeds at every point: common random numbers make neighbouring
    points comparable), walks ``warmup_blocks`` uncounted blocks, then blocks
    until ``duration_s`` of counted walking. A fall restarts the repeat's walk
    with the next derived seed and is counted in ``invalid_blocks``.
    """
    config = RunConfig.model_validate(spec["config"])
    point = {k: float(v) for k, v in spec["point"].items()}
    setup = _sweep_setup(config.model_dump_json())
    unknown = sorted(set(point) - set(setup.all_specs))
    if unknown:
        raise ValueError(f"sweep point names unknown parameters {unknown}; declared: {sorted(setup.all_specs)}")
    # A sweep may visit points outside the adaptation bounds: no adapter checks them here.
    values_si = setup.values_si({**setup.space.initial(), **point})
    duration_s = float(spec.get("duration_s", 180.0))
    costs: list[float] = []
    velocities: list[float] = []
    invalid = 0
    # the plant stays open in this worker's cache (_sweep_setup)
    for repeat in range(int(spec.get("repeats", 1))):
        setup.plant.reset(derived_seed(config.seed, repeat))
        walked_s, warmup = 0.0, int(spec.get("warmup_blocks", 1))
        restarts = 0
        while walked_s < duration_s:
            walked = walk_block(setup.plant, setup.gait, setup.metric, values_si, config.strides_per_block)
            if walked.fault is not None:  # a plant that cannot go on: this point fails
                raise walked.fault
            record, cost = walked.record, walked.cost
            if not walked.valid:
                invalid += 1
                restarts += 1
                if restarts > 3:  # this point does not walk: no cost
                    break
                setup.plant.reset(derived_seed(config.seed, repeat, restarts))
                warmup = int(spec.get("warmup_blocks", 1))
                continue
            if warmup > 0:
                warmup -= 1
                continue
            costs.append(cost)
            velocities.append(record.mean_forward_velocity_m_s)
            walked_s += record.duration_s if math.isfinite(record.duration_s) else 1.0
    return {
        "point": point,
        "mean_cost": float(np.mean(costs)) if costs else None,
        "cost_std": float(np.std(costs, ddof=1)) if len(costs) > 1 else None,
        "blocks": len(costs),
        "invalid_blocks": invalid,
        "mean_velocity_m_s": float(np.nanmean(velocities)) if velocities and np.isfinite(velocities).any() else None,
    }
