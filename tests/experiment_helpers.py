"""Work units and a tiny experiment command for the run-store and execution tests.

Importable by spawned workers (tests/ is on their sys.path), and runnable as
a script: ``python experiment_helpers.py --store S --units N ...`` runs N
landscape online runs as one experiment, the way ``adaptix montecarlo``
does, so a test can kill it with SIGKILL and resume it.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

from adaptix.runs.config import RunConfig
from adaptix.runs.execution import UnitResult, make_executor, run_units
from adaptix.runs.loop import run_online
from adaptix.runs.resolve import resolve
from adaptix.runs.store import RunStore

EXPERIMENT_NAME = "kill-test"


def landscape_unit(spec: dict) -> UnitResult:
    """One seeded landscape online run of ``spec["blocks"]`` blocks.

    Side effects for the tests, none of which touch the numbers: a file per
    execution in ``exec_dir`` (``<key>.<pid>.<ns>``), a pause of
    ``sleep_s`` seconds, and, when ``die_marker`` names a file that does
    not exist yet, creating it and killing this worker process.
    """
    if spec.get("exec_dir"):
        Path(spec["exec_dir"], f"{spec['key']}.{os.getpid()}.{time.monotonic_ns()}").touch()
    marker = spec.get("die_marker")
    if marker and (spec.get("die_always") or not os.path.exists(marker)):
        Path(marker).touch()
        os._exit(1)
    if spec.get("interrupt"):
        raise KeyboardInterrupt  # what Ctrl-C does to a unit running in the calling process
    if spec.get("raise_error"):
        raise ValueError(f"unit {spec['key']} was told to fail")
    time.sleep(spec.get("sleep_s", 0.0))
    setup = resolve(RunConfig(plant="landscape", blocks=spec["blocks"], seed=spec["seed"]))
    with setup.plant:
        rows = run_online(setup)
    costs = [r.told_cost for r in rows]
    return UnitResult(
        {"seed": spec["seed"], "final_values": rows[-1].values, "final_cost": costs[-1],
         "mean_cost": sum(costs) / len(costs)},
        rows,
    )


def same(a, b) -> bool:
    """Exact equality of nested results that takes NaN as equal to NaN and
    tells -0.0 from 0.0 (``==`` does neither reliably in containers)."""
    if isinstance(a, float) and isinstance(b, float):
        return (math.isnan(a) and math.isnan(b)) or (a == b and math.copysign(1, a) == math.copysign(1, b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    return type(a) is type(b) and a == b


def make_units(n: int, blocks: int = 20, **extra) -> dict[str, dict]:
    """``n`` units keyed ``seed-0000`` ...; ``extra`` goes into every spec."""
    return {f"seed-{k:04d}": {"key": f"seed-{k:04d}", "seed": k, "blocks": blocks, **extra} for k in range(n)}


def executions(exec_dir: Path) -> dict[str, int]:
    """How many times each unit key ran, from the files ``landscape_unit`` leaves."""
    counts: dict[str, int] = {}
    for path in Path(exec_dir).iterdir():
        key = path.name.split(".")[0]
        counts[key] = counts.get(key, 0) + 1
    return counts


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser()
    p.add_argument("--store", required=True)
    p.add_argument("--units", type=int, default=40)
    p.add_argument("--blocks", type=int, default=20)
    p.add_argument("--executor", default="local")
    p.add_argument("--workers", type=int)
    p.add_argument("--sleep", type=float, default=0.0, help="seconds each unit pauses")
    p.add_argument("--exec-dir")
    p.add_argument("--resume", action="store_true")
    args = p.parse_args(argv)
    config = {"units": args.units, "blocks": args.blocks}  # what the numbers depend on
    units = make_units(args.units, args.blocks, sleep_s=args.sleep, exec_dir=args.exec_dir)
    with RunStore(args.store) as store, make_executor(args.executor, args.workers) as executor:
        exp_id, _ = store.open_experiment("montecarlo", EXPERIMENT_NAME, config, seed=0, resume=args.resume)
        results = run_units(units, landscape_unit, executor, store, exp_id)
        store.set_statistics(exp_id, {"mean_final_cost": sum(r["final_cost"] for r in results.values()) / len(results)})
        store.set_status(exp_id, "complete")
    print(f"experiment {exp_id}: {len(results)} units complete")
    return 0


def store_writer(path: str, writer: int, transactions: int, start) -> None:
    """One of several processes writing ``transactions`` units (each with
    two block records) to one store at once; ``start`` is an Event that
    lines the writers up."""
    start.wait()
    with RunStore(path) as store:
        exp_id = store.create_experiment("sweep", f"writer-{writer}", {"writer": writer}, seed=writer)
        for i in range(transactions):
            blocks = [{"block": b, "attempt": 0, "values": {"r": writer + i / 7}, "cost": i / 3, "valid": True}
                      for b in (1, 2)]
            store.save_result(exp_id, f"u{i:04d}", {"writer": writer, "i": i, "x": i / 7}, blocks)
        store.set_status(exp_id, "complete")


if __name__ == "__main__":
    # Import this file as the module ``experiment_helpers`` (not __main__), so
    # spawned workers unpickle ``experiment_helpers.landscape_unit``.
    import experiment_helpers

    sys.exit(experiment_helpers.main())
