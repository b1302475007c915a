"""The trot tables of docs/solo12.md, "What it does", and its gaits' online runs on the datasheet drive
("Gaits that balance"), from the CSVs committed under docs/solo12/.

    python examples/solo12_figures.py                  # the tables, from docs/solo12/*.csv (no store needed)
    python examples/solo12_figures.py --export run-datasheet=runs.db:1 montecarlo-datasheet=mc.db:1 \\
        sweep-datasheet=runs.db:2 ...                  # write those CSVs from run stores (NAME=STORE:ID)

The tables are those of one ``adaptix run --plant solo12 --seed 1`` per drive, one ``adaptix montecarlo
--plant solo12 --runs 4`` per drive and one ``adaptix sweep --plant solo12 --grid knee_rest_angle=60:100:20
--grid step_height=3:7:2 --duration 8`` per drive (docs/solo12.md gives each command). ``--export`` writes,
from the stores those commands filled, one CSV per experiment, ``NAME.csv``: a run's or a Monte Carlo's
told blocks (the cost the adapter was told, speed, swing-contact share, the parameters, the invalid attempts
before the block's valid one and, for a single run, Eq. 5's three powers summed over the twelve motors), a
sweep's points as ``adaptix sweep`` stores them, an online gait run's every attempt (the invalid ones with
their reason). An experiment's name says its kind: ``run-``, ``montecarlo-`` or ``sweep-`` and then its
drive, ``datasheet`` or ``ideal``; or ``online-`` and then the gait and its settings (``online-bound-210``).
"""

from __future__ import annotations

import argparse
import csv
from collections import defaultdict
from pathlib import Path

import numpy as np

from adaptix.experiments.offline import write_rows
from adaptix.experiments.stats import steady_state
from adaptix.runs.store import RunStore

SOLO12_DIR = Path(__file__).resolve().parents[1] / "docs" / "solo12"
#: the trot's adapted parameters in `adaptix run --plant solo12`'s update order, with their working units
PARAMETERS = {"stride_angle": "deg", "knee_stiffness": "N m/rad", "knee_rest_angle": "deg", "step_height": "cm"}
#: Eq. 5's three powers of a block record, each summed over the twelve motors (W): the single runs' table shows them
EQ5 = ("eq5_joule_w", "eq5_positive_mechanical_w", "eq5_negative_mechanical_w")
SWEEP_COLUMNS = ("mean_cost", "cost_std", "blocks", "invalid_blocks", "mean_velocity_m_s")
#: decimals a parameter is shown with: 0.1 deg and 0.1 N m/rad are below one step c, 0.01 cm a twentieth of one
DECIMALS = {"stride_angle": 1, "knee_stiffness": 1, "knee_rest_angle": 1, "step_height": 2}
#: the same in the Monte Carlo table's one column of four final values: the rest angle in whole deg
FINAL_DECIMALS = {"stride_angle": 1, "knee_stiffness": 1, "knee_rest_angle": 0, "step_height": 1}
LAST = 100  # the blocks a run's final level is the mean of
STEADY = (201, 300)  # the Monte Carlo's steady-state window (Sec. 4.1.3), 1-based and inclusive


def _cell(value) -> str:
    return f"{value:.5g}" if isinstance(value, float) else str(value)  # 5 digits: the tables show 3


def _rows(store: RunStore, name: str, exp_id: int) -> list[dict]:
    """One experiment's rows for its CSV: a sweep's points, an online gait run's every attempt, or every run's
    told blocks in order."""
    rows = []
    for key, result in sorted(store.results(exp_id).items()):
        if name.startswith("sweep-"):
            rows.append({**result["point"], **{c: result[c] for c in SWEEP_COLUMNS}})
            continue
        run = int(key.rsplit("=", 1)[1]) if "=" in key else 0  # a single run's one unit has no run index
        if name.startswith("online-"):  # every attempt, the invalid ones with their reason
            rows += [{"block": r.block, "attempt": r.attempt, "valid": int(r.valid), "invalid_reason": r.invalid_reason,
                      "cost": r.told_cost, "mean_velocity_m_s": r.mean_velocity_m_s, **r.values}
                     for r in store.block_rows(exp_id, key)]
            continue
        invalid = 0
        for row in store.block_rows(exp_id, key):
            if not row.valid:
                invalid += 1  # the retry policy walks the block again: counted on the block's valid attempt
                continue
            rows.append({"run": run, "block": row.block, "invalid_attempts": invalid, "cost": row.told_cost,
                         "mean_velocity_m_s": row.mean_velocity_m_s,
                         "swing_contact_share": row.extras["swing_contact_share"],
                         **({e: row.extras[e] for e in EQ5} if name.startswith("run-") else {}),
                         **{p: row.values[p] for p in PARAMETERS}})
            invalid = 0
    return rows


def export(sources: dict[str, tuple[str, int]], directory: Path) -> None:
    """Write ``NAME.csv`` in ``directory`` for each experiment of ``sources`` (name -> (store path, id))."""
    for name, (path, exp_id) in sources.items():
        with RunStore(path) as store:
            rows = _rows(store, name, exp_id)
        write_rows(directory / f"{name}.csv", [{k: _cell(v) for k, v in row.items()} for row in rows])


def _read_runs(path: Path) -> dict[int, list[dict[str, float]]]:
    """A run's or a Monte Carlo's CSV as run -> its blocks in order, every figure a float."""
    runs: dict[int, list[dict[str, float]]] = defaultdict(list)
    with open(path) as f:
        for row in csv.DictReader(f):
            runs[int(row["run"])].append({k: float(v) for k, v in row.items()})
    return runs


def _mean(blocks: list[dict[str, float]], column: str) -> float:
    return float(np.mean([b[column] for b in blocks]))


def _drive(name: str) -> str:
    drive = name.split("-", 1)[1]
    return f"{drive} (default)" if drive == "datasheet" else drive


def run_table(runs: dict[str, list[dict[str, float]]]) -> str:
    """The single runs' start (block 1) and end (the last block's parameters, the last 100 blocks' figures)."""
    head = ("| drive | | " + " | ".join(p.replace("_", " ") for p in PARAMETERS)
            + " | CoT | speed (m/s) | Eq. 5: Joule, driving, braking (W) |")
    lines = [head, "|---" * (head.count("|") - 1) + "|"]
    for name, blocks in runs.items():
        for label, shown, cost, params in (("start", blocks[:1], f"{blocks[0]['cost']:.2f} (block 1)", blocks[0]),
                                           (f"after {len(blocks)} blocks", blocks[-LAST:],
                                            f"{_mean(blocks[-LAST:], 'cost'):.2f} (mean of the last {LAST} blocks)",
                                            blocks[-1])):
            values = " | ".join(f"{params[p]:.{DECIMALS[p]}f} {unit}" for p, unit in PARAMETERS.items())
            power = ", ".join(f"{_mean(shown, c):#.3g}" for c in EQ5)
            lines.append(f"| {_drive(name)} | {label} | {values} | {cost} | {_mean(shown, 'mean_velocity_m_s'):.2f} "
                         f"| {power} |")
    return "\n".join(lines)


def montecarlo_table(by_run: dict[int, list[dict[str, float]]]) -> str:
    """One Monte Carlo's runs, and its steady state as `adaptix montecarlo` reports it (Sec. 4.1.3)."""
    lines = [f"| run | CoT block 1 | CoT, mean of the last {LAST} | speed (m/s) | swing-contact share "
             "| invalid attempts | final r, k, kappa, h |", "|---|---|---|---|---|---|---|"]
    for run, blocks in sorted(by_run.items()):
        last = blocks[-LAST:]
        invalid = int(sum(b["invalid_attempts"] for b in blocks))
        final = ", ".join(f"{blocks[-1][p]:.{FINAL_DECIMALS[p]}f} {unit}" for p, unit in PARAMETERS.items())
        lines.append(f"| {run} | {blocks[0]['cost']:.2f} | {_mean(last, 'cost'):.2f} "
                     f"| {blocks[0]['mean_velocity_m_s']:.2f} -> {_mean(last, 'mean_velocity_m_s'):.2f} "
                     f"| {blocks[0]['swing_contact_share']:.2f} -> {_mean(last, 'swing_contact_share'):.2f} "
                     f"| {invalid} | {final} |")
    series = {c: np.array([[b[c] for b in blocks] for _, blocks in sorted(by_run.items())])
              for c in ("cost", *PARAMETERS)}
    steady = {c: steady_state(s, *STEADY) for c, s in series.items()}
    lines.append("")
    lines.append(f"Steady state (Sec. 4.1.3 statistics, blocks {STEADY[0]}-{STEADY[1]}): "
                 + ", ".join(f"{'CoT' if c == 'cost' else c.replace('_', ' ')} {s.mean:.{2 if c == 'cost' else 1}f} +- "
                             f"{s.std:.{2 if c == 'cost' else 1}f}{' ' + PARAMETERS[c] if c in PARAMETERS else ''}"
                             for c, s in steady.items()))
    return "\n".join(lines)


def sweep_table(paths: list[Path]) -> str:
    """The knee rest angle x step height sweeps, one cell per point: each drive's CoT (mean speed, m/s),
    its lowest point without an invalid block in bold."""
    points: dict[str, dict[tuple[float, float], dict[str, str]]] = defaultdict(dict)
    for path in paths:
        with open(path) as f:
            for row in csv.DictReader(f):
                points[path.stem][(float(row["knee_rest_angle"]), float(row["step_height"]))] = row
    cells: dict[tuple[float, float], list[str]] = defaultdict(list)
    for by_point in points.values():
        valid = [p for p, row in by_point.items() if int(row["invalid_blocks"]) == 0]
        best = min(valid, key=lambda p: float(by_point[p]["mean_cost"])) if valid else None
        for point, row in by_point.items():
            cost = f"{float(row['mean_cost']):#.3g}"
            invalid = int(row["invalid_blocks"])
            note = f"; {invalid} invalid block{'s' if invalid > 1 else ''}" if invalid else ""
            cells[point].append(f"{f'**{cost}**' if point == best else cost} "
                                f"({float(row['mean_velocity_m_s']):.2f}{note})")
    rests = sorted({k for k, _ in cells})
    steps = sorted({h for _, h in cells})
    lines = ["CoT (mean speed, m/s), " + " / ".join(_drive(d) for d in points) + ":", "",
             "| knee rest angle \\ step height | " + " | ".join(f"{h:g} cm" for h in steps) + " |",
             "|---" * (1 + len(steps)) + "|"]
    lines += [f"| {k:g} deg | " + " | ".join(" / ".join(cells[(k, h)]) for h in steps) + " |" for k in rests]
    return "\n".join(lines)


def online_table(paths: list[Path]) -> str:
    """The gaits' online runs: where a run aborted (its last block never walked: the retry policy gave up),
    its invalid attempts by reason in the order they first came, the CoT's fall and the speed at the end."""
    lines = ["| run | aborted at block | invalid attempts | CoT, first 20 blocks -> last 100 | speed, last 50 (m/s) |",
             "|---|---|---|---|---|"]
    for path in paths:
        with open(path) as f:
            attempts = list(csv.DictReader(f))
        told = [a for a in attempts if a["valid"] == "1"]
        reasons: dict[str, int] = {}
        for a in attempts:
            if a["valid"] != "1":
                # the kind only: "did not walk: -0.21 m/s, below ...", "trunk tilted beyond 40.0 deg"
                reason = a["invalid_reason"].split(":")[0].split(" beyond")[0]
                reasons[reason] = reasons.get(reason, 0) + 1
        invalid = sum(reasons.values())
        aborted = attempts[-1]["valid"] != "1"
        shown = ", ".join(f"{reason} {n}" for reason, n in reasons.items())
        if aborted:
            shown += f"; the abort at a knee rest angle of {float(attempts[-1]['knee_rest_angle']):.0f} deg"
        costs = [float(a["cost"]) for a in told]
        first, last = np.mean(costs[:20]), np.mean(costs[-LAST:])
        if len(told) <= 20:
            cot = f"{first:.2f} over its {len(told)} blocks"
        elif len(told) < 20 + LAST:  # the two windows overlap
            cot = f"{first:.2f} -> {last:.2f} over its {len(told)} blocks"
        else:
            cot = f"{first:.2f} -> {last:.2f} ({100 * (last / first - 1):+.0f}%)"
        speed = np.mean([float(a["mean_velocity_m_s"]) for a in told[-50:]])
        lines.append(f"| {path.stem} | {int(attempts[-1]['block']) if aborted else f'- ({len(told)} blocks)'} "
                     f"| {invalid} of {len(attempts)}{f' ({shown})' if shown else ''} | {cot} | {speed:.2f} |")
    return "\n".join(lines)


def tables(directory: Path) -> str:
    """Every table of the CSVs in ``directory``: the single runs', each Monte Carlo's, the sweeps', the online
    gait runs'. The datasheet drive, the default, comes first in each."""
    def csvs(kind: str) -> list[Path]:
        return sorted(directory.glob(f"{kind}-*.csv"), key=lambda p: (not p.stem.endswith("-datasheet"), p.stem))

    parts = [run_table({p.stem: _read_runs(p)[0] for p in csvs("run")})]
    parts += [f"{p.stem}:\n\n{montecarlo_table(_read_runs(p))}" for p in csvs("montecarlo")]
    parts.append(sweep_table(csvs("sweep")))
    if csvs("online"):
        parts.append(online_table(csvs("online")))
    return "\n\n".join(parts)


def _source(text: str) -> tuple[str, tuple[str, int]]:
    name, _, where = text.partition("=")
    path, _, exp_id = where.rpartition(":")
    if not (name and path and exp_id.isdigit()):
        raise argparse.ArgumentTypeError(f"{text!r}: give NAME=STORE:ID, e.g. run-datasheet=runs.db:1")
    return name, (path, int(exp_id))


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description="docs/solo12.md's trot tables from the CSVs in docs/solo12/, "
                                     "or (--export) those CSVs from run stores.")
    parser.add_argument("--export", nargs="+", type=_source, metavar="NAME=STORE:ID",
                        help="write NAME.csv in --dir for each of these experiments, then print the tables")
    parser.add_argument("--dir", type=Path, default=SOLO12_DIR, help="where the CSVs are (default: docs/solo12/)")
    args = parser.parse_args()
    if args.export:
        args.dir.mkdir(parents=True, exist_ok=True)
        export(dict(args.export), args.dir)
    print(tables(args.dir))
