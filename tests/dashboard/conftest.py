"""Stores for the dashboard's tests: one run written by the real command line, and a
sweep, a Monte-Carlo batch and a comparison written through the store's API as the
experiment runners write them (create, one ``save_result`` per unit, statistics, status)."""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import pytest

from adaptix.cli import main as adaptix_main
from adaptix.runs.loop import BlockRow
from adaptix.runs.store import RunStore

RUN_BLOCKS = 12  # the command-line run's blocks
BATCH_RUNS, BATCH_BLOCKS = 3, 15


def power(joule_w: float) -> dict[str, float]:
    """A block's Eq. 5 extras as adaptix records them: a part summed over the motors and per motor."""
    return {"eq5_joule_w": joule_w, "eq5_joule_w_0": joule_w / 2, "eq5_joule_w_1": joule_w / 2, "pitch_range_deg": 3.0}


def synthetic_rows(blocks: int, seed: int, first_invalid: int | None = None) -> list[BlockRow]:
    """Block attempts of a made-up run on a bowl: cost falls towards 0.25, one retried block if asked."""
    rows = []
    for b in range(1, blocks + 1):
        angle = 12.0 + 0.1 * b + 0.01 * seed
        cost = 0.25 + 0.05 * math.exp(-b / 5) + 0.001 * ((b * 7 + seed) % 5)
        values = {"stride_angle": angle, "touchdown_pressure": 4.0 - 0.02 * b}
        if b == first_invalid:
            rows.append(BlockRow(b, 0, values, math.nan, False, "fell", extras=power(30.0 + b)))
            rows.append(BlockRow(b, 1, values, cost, True, told_cost=cost, extras=power(31.0 + b)))
        else:
            rows.append(BlockRow(b, 0, values, cost, True, told_cost=cost, extras=power(30.0 + b)))
    return rows


def run_result(rows: list[BlockRow]) -> dict:
    told = [r for r in rows if math.isfinite(r.told_cost)]
    return {"aborted": None, "costs": [r.told_cost for r in told],
            "values": {n: [r.values[n] for r in told] for n in told[0].values}}


def write_batch(store: RunStore, runs: int = BATCH_RUNS, blocks: int = BATCH_BLOCKS, status: str = "complete") -> int:
    config = {"run": {"plant": "landscape", "gait": "trot", "adapter": "sgd-tanh", "plant_settings": {},
                      "gait_settings": {}, "blocks": blocks, "schedule": []}, "runs": runs}
    exp_id = store.create_experiment("montecarlo", "batch", config, seed=1)
    for k in range(runs):
        rows = synthetic_rows(blocks, seed=k, first_invalid=3 if k == 0 else None)
        store.save_result(exp_id, f"run={k:04d}", run_result(rows), rows)
    store.set_status(exp_id, status)
    return exp_id


def write_sweep(store: RunStore) -> int:
    axes = {"stride_angle": [10.0, 12.5, 15.0, 17.5], "touchdown_pressure": [2.0, 4.0, 6.0]}
    config = {"axes": axes, "duration_s": 15.0, "repeats": 1, "warmup_blocks": 1,
              "run": {"plant": "landscape", "gait": "trot", "plant_settings": {"cost_noise_std": 0.0},
                      "gait_settings": {}, "schedule": []}}
    exp_id = store.create_experiment("sweep", "grid", config, seed=1)
    for a in axes["stride_angle"]:
        for p in axes["touchdown_pressure"]:
            # two valleys: the lowest at (15, 4), another at (10, 6)
            cost = min((a - 15.0) ** 2 / 20 + (p - 4.0) ** 2 / 10 + 0.25, (a - 10.0) ** 2 / 20 + (p - 6.0) ** 2 / 10 + 0.3)
            store.save_result(exp_id, f"stride_angle={a!r},touchdown_pressure={p!r}",
                              {"point": {"stride_angle": a, "touchdown_pressure": p}, "mean_cost": cost,
                               "cost_std": 0.0, "blocks": 5, "invalid_blocks": 0, "mean_velocity_m_s": None})
    store.set_status(exp_id, "complete")
    return exp_id


def start_live_run(path: Path, folder: Path, seed: int):
    """What `adaptix run --store` leaves while it walks: an experiment of kind "run" named by its
    folder, no blocks in the store yet, and the folder's blocks.csv that it appends block by block."""
    from adaptix.runs.runio import BlocksWriter

    folder.mkdir()
    with RunStore(path) as store:
        exp_id = store.create_experiment("run", str(folder), {"plant": "landscape", "gait": "trot",
                                                               "adapter": "sgd-tanh"}, seed=seed)
    return exp_id, BlocksWriter(folder / "blocks.csv", ["stride_angle", "touchdown_pressure"])


def write_recorded_run(path: Path, folder: Path, blocks: int = 4, recorded: int = 2) -> int:
    """A finished run whose folder holds a recording of block ``recorded`` (as ``--record-blocks``
    leaves it): a stick robot of a trunk and two legs walking 0.2 m in 1 s, feet down in turn."""
    import numpy as np

    from adaptix.sim.animation import save_trajectory, trajectory_path

    t = np.linspace(0.0, 1.0, 21)
    segments = np.zeros((t.size, 5, 2, 3))
    for i, ti in enumerate(t):
        x = 0.2 * ti
        hips = [(x + 0.1, 0.3), (x - 0.1, 0.3)]
        segments[i, 0] = [[x - 0.15, 0, 0.3], [x + 0.15, 0, 0.3]]  # trunk
        for leg, (hx, hz) in enumerate(hips):
            swing = 0.05 * np.sin(2 * np.pi * ti + np.pi * leg)
            knee, foot = [hx + swing / 2, 0, 0.15], [hx + swing, 0, 0.0]
            segments[i, 1 + 2 * leg] = [[hx, 0, hz], knee]  # thigh
            segments[i, 2 + 2 * leg] = [knee, foot]  # shank
    contacts = np.array([[np.sin(2 * np.pi * ti) <= 0, np.sin(2 * np.pi * ti) > 0] for ti in t])
    trajectory = {"t_s": t, "segments": segments, "segment_kinds": np.array(["trunk", "thigh", "foot", "thigh", "foot"]),
                  "contacts": contacts, "ground_x": np.array([-0.5, 1.0]), "ground_z": np.array([0.0, 0.0])}
    rows = synthetic_rows(blocks, seed=9)
    with RunStore(path) as store:
        exp_id = store.create_experiment("run", str(folder), {"plant": "landscape", "gait": "trot",
                                                               "adapter": "sgd-tanh"}, seed=9)
        save_trajectory(trajectory_path(folder, recorded), trajectory)
        store.save_result(exp_id, "run", run_result(rows), rows)
        store.set_status(exp_id, "complete")
    return exp_id


def file_digest(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@pytest.fixture(scope="session")
def store_path(tmp_path_factory) -> Path:
    """experiment 1: `adaptix run --plant landscape` (12 blocks, the real command in this process);
    2: a sweep; 3: a Monte-Carlo batch."""
    folder = tmp_path_factory.mktemp("dashboard-store")
    path = folder / "runs.db"
    assert adaptix_main(["run", "--plant", "landscape", "--blocks", str(RUN_BLOCKS), "--store", str(path),
                         "--out", str(folder / "run1"), "--no-plots"]) == 0
    with RunStore(path) as store:
        write_sweep(store)
        write_batch(store)
    return path
