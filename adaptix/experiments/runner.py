"""Experiments on a run store through an injected executor.

Every experiment is a set of work units (one grid point, one online run).
Finished units live in the store, so an interrupted experiment continues
with ``resume=True``, computes no finished unit again, and ends with exactly
the numbers of an uninterrupted run.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import math

from ..runs.config import MAX_RUNS, MAX_SWEEP_DURATION_S, MAX_SWEEP_POINTS, MAX_SWEEP_REPEATS, ConfigError, RunConfig
from ..runs.execution import make_executor, run_units
from ..runs.provenance import run_versions
from ..runs.signals import signals_deferred, terminate_like_ctrl_c
from ..runs.store import RunStore
from .montecarlo import MonteCarloResult, montecarlo_units
from .sweep import GridAxis, SweepResult, sweep_units
from .units import online_run_unit, sweep_point_unit

Progress = Callable[[str, int, int], None]  # (label, done, total)


@dataclass
class ExperimentContext:
    """Where an experiment's units run and where their results go."""

    store: RunStore
    executor: cf.Executor
    resume: bool = False
    progress: Progress | None = None
    allow_version_change: bool = False  # let a resume continue units of other versions

    def _progress(self, label: str):
        if self.progress is None:
            return None
        return lambda done, total: self.progress(label, done, total)


@contextlib.contextmanager
def open_context(store_path: Path, executor: str = "local", *, workers: int | None = None,
                    scheduler: str | None = None, resume: bool = False, progress: Progress | None = None,
                    allow_version_change: bool = False) -> Iterator[ExperimentContext]:
    """The run store at ``store_path`` and an executor of kind ``executor``
    (:func:`adaptix.runs.execution.make_executor`) for experiments; both closed on the way out.

    SIGTERM and SIGHUP end the work like Ctrl-C (the experiment is marked
    "interrupted"); a second signal while the executor stops waits until it
    has stopped, so nothing the first kept is lost.
    """
    store = RunStore(store_path)
    pool = None
    try:
        with terminate_like_ctrl_c():
            pool = make_executor(executor, workers=workers, scheduler=scheduler)
            yield ExperimentContext(store, pool, resume=resume, progress=progress,
                                    allow_version_change=allow_version_change)
    finally:
        with signals_deferred():
            if pool is not None:
                pool.shutdown(wait=True, cancel_futures=True)
            store.close()


def check_sweep(axes: Sequence[GridAxis], duration_s: float, repeats: int, warmup_blocks: int = 1) -> None:
    """Refuse a sweep that cannot mean anything or would not fit (ConfigError)."""
    points = math.prod(len(a.values) for a in axes)
    if points > MAX_SWEEP_POINTS:
        raise ConfigError(f"the grid has {points} points; a sweep has at most {MAX_SWEEP_POINTS}")
    if not (math.isfinite(duration_s) and 0 < duration_s <= MAX_SWEEP_DURATION_S):
        raise ConfigError(f"--duration must be a number of seconds in (0, {MAX_SWEEP_DURATION_S:g}], "
                          f"not {duration_s!r}")
    if not 1 <= repeats <= MAX_SWEEP_REPEATS:
        raise ConfigError(f"--repeats must be 1 to {MAX_SWEEP_REPEATS}, not {repeats}")
    if warmup_blocks < 0:
        raise ConfigError(f"--warmup-blocks must be 0 or more, not {warmup_blocks}")


def open_stored(store, kind: str, name: str, identity: dict, config: RunConfig, *, resume: bool,
                allow_version_change: bool = False) -> tuple[int, bool]:
    """``store.open_experiment`` for an experiment of ``config``'s runs, recording the versions of adaptix and
    of the plugins they use (``--resume`` refuses another version unless allowed): ``(id, resumed)``."""
    from ..runs.resolve import plugin_distributions

    return store.open_experiment(kind, name, identity, config.seed, resume=resume,
                                 versions=run_versions(plugin_distributions(config)),
                                 allow_version_change=allow_version_change)


def _open(ctx: ExperimentContext, kind: str, name: str, identity: dict, config: RunConfig) -> int:
    exp_id, _ = open_stored(ctx.store, kind, name, identity, config, resume=ctx.resume,
                            allow_version_change=ctx.allow_version_change)
    return exp_id


def run_sweep(ctx: ExperimentContext, config: RunConfig, axes: Sequence[GridAxis], *, duration_s: float,
              repeats: int = 1, warmup_blocks: int = 1, name: str | None = None,
              label: str = "sweep") -> SweepResult:
    """Mean CoT at every grid point, its minima recorded in the store."""
    check_sweep(axes, duration_s, repeats, warmup_blocks)
    units = sweep_units(config, axes, duration_s, repeats, warmup_blocks)
    identity = {"run": config.model_dump(mode="json"), "axes": {a.name: list(a.values) for a in axes},
                "duration_s": duration_s, "repeats": repeats, "warmup_blocks": warmup_blocks}
    exp_id = _open(ctx, "sweep", name or f"sweep-{config.plant}", identity, config)
    results = run_units(units, sweep_point_unit, ctx.executor, ctx.store, exp_id, ctx._progress(label))
    result = SweepResult(list(axes), [results[k] for k in units], exp_id)  # grid order
    ctx.store.set_statistics(exp_id, {"minima": result.find_minima()})
    ctx.store.set_status(exp_id, "complete")
    return result


def run_montecarlo(ctx: ExperimentContext, config: RunConfig, runs: int, *, name: str | None = None,
                   optima: dict[str, float] | None = None, label: str = "montecarlo") -> MonteCarloResult:
    """``runs`` independent seeded online runs; Sec. 4.1.3 statistics in the store."""
    if not 1 <= runs <= MAX_RUNS:
        raise ConfigError(f"--runs must be 1 to {MAX_RUNS}, not {runs}")
    units = montecarlo_units(config, runs)
    identity = {"run": config.model_dump(mode="json"), "runs": runs}
    exp_id = _open(ctx, "montecarlo", name or f"montecarlo-{config.plant}", identity, config)
    results = run_units(units, online_run_unit, ctx.executor, ctx.store, exp_id, ctx._progress(label))
    result = MonteCarloResult(config, results, exp_id)
    ctx.store.set_statistics(exp_id, result.statistics(optima))
    ctx.store.set_status(exp_id, "complete")
    return result
