"""Sweep throughput on 2 local workers against 1 (issue target: at least 1.8x).

Run: python bench/bench_sweep.py [--points-r 4] [--points-p 3] [--duration 15] [--plant uped]

Both runs sweep the same grid into fresh stores; the figure is points per wall
second and the speed-up of 2 workers over 1. The numbers of both runs are
checked to be identical (same seeds, whatever the worker count).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from adaptix.experiments.runner import ExperimentContext, run_sweep
from adaptix.experiments.sweep import GridAxis
from adaptix.runs.config import RunConfig
from adaptix.runs.execution import make_executor
from adaptix.runs.store import RunStore


def _warm_worker(plant: str) -> int:
    """Import the plant's stack (DART, pinocchio, numba's cached kernel) in a worker."""
    import os

    from adaptix.registry import default_registry

    default_registry().factory("plants", plant)().close()
    time.sleep(0.5)  # hold this worker so the next warm-up task lands on another
    return os.getpid()


def timed_sweep(config, axes, duration_s, workers, store_path):
    with RunStore(store_path) as store:
        executor = make_executor("local", workers=workers)
        try:
            # warm every worker up first: the figure is sweep throughput, not start-up
            pids = {f.result() for f in [executor.submit(_warm_worker, config.plant) for _ in range(2 * workers)]}
            assert len(pids) == workers, f"warmed {len(pids)} of {workers} workers"
            start = time.perf_counter()
            result = run_sweep(ExperimentContext(store, executor), config, axes, duration_s=duration_s)
            return time.perf_counter() - start, result
        finally:
            executor.shutdown()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--plant", default="uped")
    ap.add_argument("--points-r", type=int, default=4)
    ap.add_argument("--points-p", type=int, default=3)
    ap.add_argument("--duration", type=float, default=15.0, help="simulated seconds per point")
    args = ap.parse_args()
    gait = "trot" if args.plant == "uped" else None
    config = RunConfig(plant=args.plant, gait=gait, plant_settings={"cost_noise_std": 0.0})
    axes = [GridAxis.span("stride_angle", 12.0, 12.0 + 2.0 * (args.points_r - 1), 2.0, "deg"),
            GridAxis.span("touchdown_pressure", 3.0, 3.0 + 2.0 * (args.points_p - 1), 2.0, "1e5 Pa")]
    points = args.points_r * args.points_p
    with tempfile.TemporaryDirectory() as tmp:
        t1, r1 = timed_sweep(config, axes, args.duration, 1, Path(tmp) / "one.db")
        t2, r2 = timed_sweep(config, axes, args.duration, 2, Path(tmp) / "two.db")
    assert r1.to_csv() == r2.to_csv(), "1 and 2 workers gave different numbers"
    print(f"sweep of {points} {args.plant} points, {args.duration:g} s simulated each")
    print(f"1 worker:  {t1:.1f} s wall, {points / t1:.2f} points/s")
    print(f"2 workers: {t2:.1f} s wall, {points / t2:.2f} points/s")
    print(f"speed-up: {t1 / t2:.2f}x")


if __name__ == "__main__":
    main()
