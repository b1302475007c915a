"""Options and plumbing shared by the experiment commands."""

from __future__ import annotations

import argparse
import contextlib
import datetime as _dt
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

err = Console(stderr=True, highlight=False)


def add_run_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("config", nargs="?", type=Path, help="TOML run config (docs/config.md)")
    p.add_argument("--plant", help="plant name (adaptix plugins lists them)")
    p.add_argument("--gait", help="gait name")
    p.add_argument("--adapter", help="adapter name")
    p.add_argument("--seed", type=int, help="random seed of the experiment")


def add_execution_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("execution and storage")
    g.add_argument("--executor", choices=["local", "dask", "serial"], default="local",
                   help="local: a process pool over all cores; dask: a Dask cluster; serial: this process")
    g.add_argument("--workers", type=int, help="local pool size (default: all cores)")
    g.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://10.0.0.5:8786 "
                   "(default with --executor dask: a local cluster)")
    g.add_argument("--store", type=Path, default=Path("adaptix-runs") / "adaptix.db", help="run store (SQLite)")
    g.add_argument("--resume", action="store_true",
                   help="continue the interrupted experiment with the same config: finished units are kept")
    g.add_argument("--out", type=Path, help="output folder (default: a new folder under ./adaptix-runs/)")
    g.add_argument("-q", "--quiet", action="store_true", help="no progress bars")


def run_overrides(args, **extra) -> dict:
    keys = ("plant", "gait", "adapter", "seed")
    return {**{k: getattr(args, k, None) for k in keys}, **extra}


def out_dir(args, kind: str) -> Path:
    if args.out is not None:
        return args.out
    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    path, k = Path("adaptix-runs") / f"{kind}-{stamp}", 1
    while path.exists():
        k += 1
        path = Path("adaptix-runs") / f"{kind}-{stamp}-{k}"
    return path


@contextlib.contextmanager
def progress_bars(quiet: bool):
    """Yields ``update(label, done, total)`` driving one bar per label, with ETA."""
    progress = Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                        TimeElapsedColumn(), TextColumn("eta"), TimeRemainingColumn(), console=err,
                        disable=quiet)
    tasks: dict[str, int] = {}

    def update(label: str, done: int, total: int) -> None:
        if label not in tasks:
            tasks[label] = progress.add_task(label, total=total)
        progress.update(tasks[label], completed=done, total=total)

    with progress:
        yield update


@contextlib.contextmanager
def experiment_context(args):
    """Store + executor for a command; both closed on the way out."""
    from ..execution import make_executor
    from ..experiments.runner import ExperimentContext
    from ..store import RunStore

    args.store.parent.mkdir(parents=True, exist_ok=True)
    store = RunStore(args.store)
    executor = None
    try:
        executor = make_executor(args.executor, workers=args.workers, scheduler=args.scheduler)
        with progress_bars(args.quiet) as update:
            yield ExperimentContext(store, executor, resume=args.resume, progress=update)
    finally:
        if executor is not None:
            executor.shutdown(wait=True, cancel_futures=True)
        store.close()
