"""One online run from a config to files on disk (what ``adaptix run`` does).

A run's folder holds ``blocks.csv`` (one row per block attempt, appended as
each block is told: :class:`adaptix.runs.runio.BlocksWriter`), ``summary.json``
(rewritten atomically: status ``running`` while it runs, then ``complete``,
``interrupted`` or ``failed`` with the reason), and ``cost.png`` and
``parameters.png`` (the cost and every adapted parameter per block, as the
paper's Figures 5-6). The run is also recorded in the run store, so
``adaptix runs`` lists it. docs/reliability.md states what is promised.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import fcntl
import json
import math
import os
import signal
import sqlite3
import time
from collections import deque
from collections.abc import Callable, Collection
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..sim.animation import can_record, save_trajectory, trajectory_path
from .config import ConfigError, RunConfig
from .loop import BlockRow, run_online, steady_state_window
from .provenance import run_versions, version_differences
from .resolve import resolve
from .runio import BlocksWriter, json_safe, output_error, read_block_rows, write_json
from .setup import Setup
from .signals import signal_number, signals_deferred
from .store import RunStore, StoreError, config_differences, default_store_path, to_json

#: The files of a run's folder; a folder holding any of them holds a run.
RUN_FILES = ("blocks.csv", "summary.json", "cost.png", "parameters.png")


class OutputRefused(ConfigError):
    """The output folder (or store) cannot take this run; nothing was run."""


class NothingToResume(OutputRefused):
    """``--resume`` of a run that is complete, with the run's own config: nothing to do, and not
    an error (a script that resumes every folder of a batch after a crash passes over the finished
    ones)."""


class RunInterrupted(KeyboardInterrupt):
    """Ctrl-C, SIGTERM or SIGHUP during a run; ``result`` holds what was written."""

    def __init__(self, result: RunResult, signum: int = signal.SIGINT):
        super().__init__("interrupted")
        self.result = result
        self.signum = signum


@dataclass
class RunResult:
    out_dir: Path
    rows: list[BlockRow]
    summary: dict
    interrupted: bool = False
    warnings: list[str] = field(default_factory=list)  # e.g. the store could not record the run


#: Where runs and experiments write when no --out is given.
OUT_ROOT = Path("adaptix-runs")


def new_out_dir(name: str, root: Path = OUT_ROOT) -> Path:
    """A new, empty folder ``root/NAME`` (``root/NAME-k``, k = 2, 3, ..., when that exists), created
    here: two runs or commands started in the same second get two folders (mkdir is the claim).
    ``{stamp}`` in ``name`` is the local time, ``YYYYmmdd-HHMMSS``."""
    name = name.replace("{stamp}", _dt.datetime.now().strftime("%Y%m%d-%H%M%S"))
    root.mkdir(parents=True, exist_ok=True)
    k = 1
    while True:
        out = root / (name if k == 1 else f"{name}-{k}")
        try:
            out.mkdir()
            return out
        except FileExistsError:
            k += 1


def default_out_dir(config: RunConfig, root: Path = OUT_ROOT) -> Path:
    """A new, empty folder for one run: ``root/STAMP-plant-adapter-seedN[-k]`` (:func:`new_out_dir`)."""
    return new_out_dir("{stamp}" + f"-{config.plant}-{config.adapter}-seed{config.seed}", root)


def check_out_dir(out: Path, *, resume: bool = False, overwrite: bool = False, run_files=RUN_FILES,
                  what: str = "run") -> None:
    """Refuse, before any work, an output folder that is a file, cannot be
    written, or already holds a run (unless ``resume`` or ``overwrite``)."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise OutputRefused(f"--out {out}: is a file, not a folder")
    probe = out
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise OutputRefused(f"--out {out}: {probe} is a file, not a folder")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise OutputRefused(f"--out {out}: {probe} is not writable by this user")
    held = [name for name in run_files if (out / name).exists()]
    if resume:
        if not held:
            raise OutputRefused(f"--resume {out}: holds no {what} to resume")
    elif held and not overwrite:
        raise OutputRefused(f"--out {out}: already holds a {what} ({', '.join(held)}); "
                            "pass --resume to continue it or --overwrite to replace it")


def resolved_config(setup: Setup) -> dict:
    """The config as run: the given one with the metric and every setting resolved."""
    cfg = setup.config
    return {
        **cfg.model_dump(mode="json"),
        "metric": setup.metric_name,
        "plant_settings": setup.plant.settings.model_dump(mode="json"),
        "gait_settings": setup.gait.settings.model_dump(mode="json") if setup.gait else {},
    }


@dataclass
class Tally:
    """What summary.json says about the blocks so far, kept in constant memory."""

    told: int = 0
    invalid_attempts: int = 0
    initial_cost: float | None = None
    last_values: dict[str, float] | None = None
    tail: deque = field(default_factory=lambda: deque(maxlen=100))  # told costs of the last 100 blocks

    def add(self, row: BlockRow) -> None:
        if not row.valid:
            self.invalid_attempts += 1
        if math.isfinite(row.told_cost):
            self.told += 1
            self.tail.append(row.told_cost)
            self.last_values = dict(row.values)
            if self.initial_cost is None and row.valid:
                self.initial_cost = row.cost


def summarize(setup: Setup, tally: Tally, *, wall_time_s: float, status: str = "complete",
              reason: str | None = None, extra: dict | None = None) -> dict:
    window = steady_state_window(tally.told) if tally.told else 0
    costs = np.array(list(tally.tail)[-window:]) if window else np.zeros(0)
    cfg = setup.config
    adapter_info = setup.adapter.describe()
    coords = {c["name"]: c for c in adapter_info.get("coordinates", [])}
    parameters = []
    for i, spec in enumerate(setup.space):
        entry = {"name": spec.name, "initial": spec.initial, "lower": spec.lower, "upper": spec.upper,
                 "unit": spec.unit, "si_per_unit": spec.si_per_unit, "update_order": i}
        entry.update({k: v for k, v in coords.get(spec.name, {}).items() if k != "name"})
        parameters.append(entry)
    return json_safe({
        "status": status,
        "reason": reason,
        "config": resolved_config(setup),
        "seed": cfg.seed,
        "adapter": {"name": cfg.adapter, **adapter_info},
        "parameters": parameters,
        "fixed_parameters": setup.fixed,
        "versions": run_versions(setup.distributions),
        "blocks_completed": tally.told,
        "invalid_attempts": tally.invalid_attempts,
        "initial_cost": tally.initial_cost,
        "steady_state_blocks": window,
        "steady_state_mean_cost": float(costs.mean()) if window else None,
        "final_parameters": tally.last_values or setup.space.initial(),
        "wall_time_s": wall_time_s,
        **(extra or {}),
    })


def _lock(out_dir: Path) -> int:
    """Hold ``out_dir/.lock`` for the run: a second process on the same folder is refused."""
    fd = os.open(out_dir / ".lock", os.O_WRONLY | os.O_CREAT, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise OutputRefused(f"{out_dir}: another adaptix process is running in this folder") from None
    return fd


def _previous(out_dir: Path, setup: Setup, allow_version_change: bool) -> tuple[dict, list[BlockRow]]:
    """The summary and rows of the run to resume, after checking it is this config's."""
    try:
        summary = json.loads((out_dir / "summary.json").read_text())
    except (OSError, ValueError) as exc:
        raise OutputRefused(f"--resume {out_dir}: cannot read its summary.json ({exc})") from None
    differences = config_differences(json.loads(to_json(summary.get("config", {}))),
                                     json.loads(to_json(json_safe(resolved_config(setup)))))
    if differences:
        raise OutputRefused(f"--resume {out_dir}: the config differs from the run's:\n  "
                            + "\n  ".join(differences[:20])
                            + "\nresume with the run's own config (its summary.json) or start a new run")
    if summary.get("status") == "complete":  # checked after the config: another config is still refused
        raise NothingToResume(f"--resume {out_dir}: the run is complete; nothing to resume")
    versions = version_differences(summary.get("versions", {}), run_versions(setup.distributions))
    if versions and not allow_version_change:
        raise OutputRefused(f"--resume {out_dir}: the run was made by other versions:\n  " + "\n  ".join(versions)
                            + "\npass --allow-version-change to resume it anyway")
    try:
        rows = read_block_rows(out_dir / "blocks.csv", setup.space.names)
    except (OSError, ValueError, KeyError) as exc:
        raise OutputRefused(f"--resume {out_dir}: cannot read its blocks.csv ({exc})") from None
    return summary, rows


def run_to_dir(
    config: RunConfig,
    out_dir: Path | None = None,
    *,
    on_row: Callable[[BlockRow], None] | None = None,
    setup: Setup | None = None,
    resume: bool = False,
    overwrite: bool = False,
    store_path: Path | None | str = "default",
    allow_version_change: bool = False,
    plots: bool = True,
    summary_interval_s: float = 1.0,
    record_blocks: Collection[int] = (),
    record_fps: float = 20.0,
) -> RunResult:
    """Resolve ``config``, run it, and write its folder (see the module docstring).

    Before block 1: the folder is checked (:func:`check_out_dir`; the default
    is a new folder under ./adaptix-runs/), and with ``resume`` its recorded
    blocks are read and replayed (:func:`adaptix.runs.loop.run_online`) so the
    run continues bit for bit. ``store_path`` (default:
    :func:`adaptix.runs.store.default_store_path`; None: no store) records the run
    as an experiment of kind "run".

    Ctrl-C (and SIGTERM/SIGHUP, under :func:`terminate_like_ctrl_c`) ends the
    run with status "interrupted" and raises :class:`RunInterrupted`; an error
    (the robot kept falling: :class:`adaptix.runs.loop.RunAborted`; a plant fault;
    a full disk: :class:`adaptix.runs.runio.OutputError`) ends it with status
    "failed" and the reason, and is raised again with the :class:`RunResult`
    as its ``run_result`` attribute. Either way every told block is in
    blocks.csv.

    Blocks in ``record_blocks`` are recorded into ``trajectories/block_NNNN.npz``
    (:mod:`adaptix.sim.animation`); a plant that cannot record is refused before block 1.
    """
    own_setup = setup is None
    setup = setup or resolve(config)
    if record_blocks and not can_record(setup.plant):
        if own_setup:
            setup.close()
        raise ConfigError(f"--record-blocks: plant {config.plant!r} cannot record")
    recording = {"record_blocks": set(record_blocks), "record_fps": record_fps}
    try:
        return _run(config, out_dir, setup, on_row, resume, overwrite, store_path, allow_version_change,
                    plots, summary_interval_s, recording)
    except OutputRefused:
        if own_setup:  # refused before the walk, which closes the plant when it ends
            setup.close()
        raise


def _run(config, out_dir, setup, on_row, resume, overwrite, store_path, allow_version_change, plots,
         summary_interval_s, recording) -> RunResult:
    created = out_dir is None  # a folder this call makes is removed again when the run is refused
    if out_dir is None:
        if resume:
            raise OutputRefused("--resume needs the folder of the run to continue")
        out_dir = default_out_dir(config)
    out_dir = Path(out_dir)
    check_out_dir(out_dir, resume=resume, overwrite=overwrite)
    created = created or not out_dir.exists()
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputRefused(f"--out {out_dir}: cannot create it ({exc.strerror or exc})") from None
    lock = _lock(out_dir)
    refused = False
    try:
        try:
            previous, replay = _previous(out_dir, setup, allow_version_change) if resume else ({}, [])
            store, exp_id = _open_store(store_path, out_dir, setup, previous)
        except OutputRefused:
            refused = True
            raise
        if overwrite and not resume:  # only now that nothing can refuse the run any more
            for name in RUN_FILES:
                (out_dir / name).unlink(missing_ok=True)
        try:
            return _walk(out_dir, setup, on_row, replay, previous, store, exp_id, plots, summary_interval_s,
                         recording)
        finally:
            if store is not None:
                store.close()
    finally:
        # unlinked while still held: the folder is left with the run's files only
        (out_dir / ".lock").unlink(missing_ok=True)
        os.close(lock)
        if refused and created:
            with contextlib.suppress(OSError):
                out_dir.rmdir()  # only if empty


def _open_store(store_path, out_dir: Path, setup: Setup, previous: dict) -> tuple[RunStore | None, int | None]:
    if store_path is None:
        return None, None
    if store_path == "default":
        store_path = default_store_path()
    try:
        store = RunStore(store_path)
    except (StoreError, OSError) as exc:
        raise OutputRefused(f"--store {store_path}: {exc}") from None
    try:
        exp_id = (previous.get("store") or {}).get("experiment_id")
        if exp_id is not None and previous["store"].get("path") == str(Path(store_path).resolve()):
            try:
                store.set_status(exp_id, "running")
                return store, exp_id
            except StoreError:
                pass  # the experiment was deleted from the store: record the run afresh
        exp_id = store.create_experiment("run", str(out_dir.resolve()), resolved_config(setup),
                                         setup.config.seed, versions=run_versions(setup.distributions))
        return store, exp_id
    except BaseException:
        store.close()
        raise


def _walk(out_dir, setup, on_row, replay, previous, store, exp_id, plots, summary_interval_s,
          recording) -> RunResult:
    tally = Tally()
    for row in replay:
        tally.add(row)
    earlier_s = float(previous.get("wall_time_s") or 0.0)
    extra = {"store": {"path": str(Path(store.path).resolve()), "experiment_id": exp_id}} if store else {}
    start = time.perf_counter()

    def summary(status: str, reason: str | None = None) -> dict:
        return summarize(setup, tally, wall_time_s=earlier_s + time.perf_counter() - start, status=status,
                         reason=reason, extra=extra)

    try:
        write_json(out_dir / "summary.json", summary("running"))
        writer = BlocksWriter(out_dir / "blocks.csv", setup.space.names, append=bool(previous))
    except OSError as exc:
        raise OutputRefused(f"--out {out_dir}: cannot write ({exc.strerror or exc})") from None
    last_summary = time.monotonic()

    def told(row: BlockRow) -> None:
        nonlocal last_summary
        writer.append(row)
        tally.add(row)
        if time.monotonic() - last_summary >= summary_interval_s:
            try:
                write_json(out_dir / "summary.json", summary("running"))
            except OSError as exc:
                raise output_error(out_dir / "summary.json", exc) from None
            last_summary = time.monotonic()
        if on_row:
            on_row(row)

    status, reason, error = "complete", None, None
    try:
        with setup.plant:
            run_online(setup, on_row=told, replay=replay, keep_rows=False, **recording,
                       on_recording=lambda block, trajectory: save_trajectory(trajectory_path(out_dir, block), trajectory))
    except KeyboardInterrupt as exc:
        status, error = "interrupted", exc
        reason = f"interrupted by {signal.Signals(signal_number(exc)).name}"
    except Exception as exc:  # RunAborted, OutputError, ReplayMismatch, a plant's error: recorded, then raised
        status, reason, error = "failed", f"{type(exc).__name__}: {exc}", exc
    with signals_deferred():  # a signal now waits: the run already ends, and its record must be whole
        final = summary(status, reason)
        rows: list[BlockRow] = []
        try:
            writer.close()
        except OSError as exc:
            if status != "failed":
                status, reason, error = "failed", f"OutputError: {exc}", exc
                final = summary(status, reason)
        with contextlib.suppress(OSError):  # a full disk keeps the last summary written
            write_json(out_dir / "summary.json", final)
        with contextlib.suppress(OSError, ValueError):
            rows = read_block_rows(out_dir / "blocks.csv", setup.space.names)
        warnings = [] if store is None else _record(store, exp_id, status, rows, final)
        if plots and rows and not isinstance(error, OSError):
            with contextlib.suppress(OSError):
                plot_run(rows, setup, out_dir)
    result = RunResult(out_dir, rows, final, status == "interrupted", warnings)
    if isinstance(error, KeyboardInterrupt):
        raise RunInterrupted(result, signal_number(error)) from error
    if error is not None:
        error.run_result = result
        raise error
    return result


def _record(store: RunStore, exp_id: int, status: str, rows: list[BlockRow], summary: dict) -> list[str]:
    """The run as one experiment of the store: one unit "run" with every block attempt.
    Returns a warning when the store could not take it (the run's folder has it all)."""
    told = [r for r in rows if math.isfinite(r.told_cost)]
    names = [p["name"] for p in summary["parameters"]]
    result = {"status": status, "reason": summary["reason"], "costs": [r.told_cost for r in told],
              "values": {n: [r.values[n] for r in told] for n in names},
              "steady_state_mean_cost": summary["steady_state_mean_cost"]}
    try:
        store.save_result(exp_id, "run", result, rows)
        store.set_statistics(exp_id, {k: summary[k] for k in ("blocks_completed", "invalid_attempts", "initial_cost",
                                                              "steady_state_blocks", "steady_state_mean_cost",
                                                              "final_parameters")})
        store.set_status(exp_id, status)
    except (StoreError, sqlite3.Error, OSError) as exc:
        return [f"the run store {store.path} could not record this run ({exc}); its folder holds every block"]
    return []


def plot_run(rows: list[BlockRow], setup: Setup, out_dir: Path) -> list[Path]:
    """``cost.png`` (told cost per block) and ``parameters.png`` (every adapted
    parameter per block, working units), in the style of the paper's Figures 5-6."""
    from ..records import EQ5_PARTS
    from .runplots import run_traces

    told = [r for r in rows if math.isfinite(r.told_cost)]
    blocks = [r.block for r in told]
    return run_traces(blocks, [r.told_cost for r in told],
                      {spec.name: ([r.values[spec.name] for r in told], spec.unit) for spec in setup.space},
                      out_dir, title=f"{setup.config.plant}/{setup.config.adapter}, seed {setup.config.seed}",
                      power_parts={part: [r.extras.get(f"eq5_{part}_w", math.nan) for r in told] for part in EQ5_PARTS}
                      if told and "eq5_joule_w" in told[-1].extras else None)
