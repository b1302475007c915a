"""Issue 20's UPed target: adapters side by side in the paper's ten conditions (Table 2), on the same seeds.

    python examples/adapters_in_paper_conditions.py --table2 docs/reproduction/table2.csv \
        --adapters sgd-tanh,trend-spsa --runs 20 --store adaptix-runs/adapters-paper-conditions.db

For each condition of Table 2 this runs one ``adaptix compare`` (adaptix.experiments.compare): every adapter
``--runs`` times on the condition's online-run config (adaptix.experiments.reproduce.condition_config: the
paper's start (12 deg, 4e5 Pa), Sec. 4.1.3's learning rates for its hip speed, the plant's measurement noise,
300 blocks), run k of every adapter on the same seed, so that the adapters see the same noise. The optimum
each run's excess is measured against is the reproduction's (``--table2``, its ``opt_cost`` column: the
refined sweep's at ``--scale paper``), so that these excesses and the reproduction's are over one optimum.
The steady-state excess is compare's: the mean noiseless cost of a run's last 100 blocks over the optimum
(%), its median over the runs. Each condition is an experiment ``<--name>-<condition>`` on the store, so an
interrupted run continues with ``--resume``.

Prints one Markdown row per condition: each adapter's median steady-state excess (IQR) and, for the first
adapter of ``--adapters`` against each other one, whether its median is at most the other's.
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

from adaptix.experiments.compare import run_compare
from adaptix.experiments.paper import TABLE2, condition_key
from adaptix.experiments.reproduce import condition_config, paper_conditions
from adaptix.experiments.runner import open_context
from adaptix.runs.config import RunConfig


def reproduction_optima(table2_csv: Path) -> dict[str, float]:
    """{condition key: optimum CoT} from a reproduction's table2.csv (``adaptix reproduce``)."""
    with table2_csv.open() as fh:
        return {condition_key(float(r["slope_deg"]), float(r["omega_deg_s"]), float(r["k_gnd_kn_m"])):
                float(r["opt_cost"]) for r in csv.DictReader(fh)}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--table2", type=Path, default=Path("docs/reproduction/table2.csv"),
                   help="the reproduction's Table 2 CSV, whose opt_cost is each condition's optimum")
    p.add_argument("--adapters", default="trend-spsa,sgd-tanh",
                   help="comma-separated; the first is compared against each of the others")
    p.add_argument("--runs", type=int, default=20, help="runs per adapter and condition (the same seeds)")
    p.add_argument("--blocks", type=int, default=300)
    p.add_argument("--conditions", default=None, help="rows of Table 2, e.g. 0,4 (default: all ten)")
    p.add_argument("--seed", type=int, default=1, help="the experiment's seed (run k's seed derives from it)")
    p.add_argument("--store", type=Path, default=Path("adaptix-runs/adapters-paper-conditions.db"))
    p.add_argument("--name", default="adapters-paper", help="experiment name prefix")
    p.add_argument("--workers", type=int, default=None, help="local processes (default: all cores)")
    p.add_argument("--resume", action="store_true")
    args = p.parse_args(argv)

    adapters = [a.strip() for a in args.adapters.split(",") if a.strip()]
    if len(adapters) < 2:
        p.error("--adapters: name at least two")
    rows = list(range(len(TABLE2))) if args.conditions is None else [int(k) for k in args.conditions.split(",")]
    try:
        optima = reproduction_optima(args.table2)
    except (OSError, KeyError, ValueError) as exc:
        p.error(f"--table2 {args.table2}: {exc}")
    paper = paper_conditions("uped")
    base = RunConfig(plant="uped", gait="trot", adapter=adapters[0], seed=args.seed)
    first, others = adapters[0], adapters[1:]
    print("| condition | optimum | " + " | ".join(f"{a}: excess % (IQR)" for a in adapters) + " | "
          + " | ".join(f"{first} <= {o}" for o in others) + " |")
    print("|---|---|" + "---|" * (len(adapters) + len(others)))
    wins = dict.fromkeys(others, 0)
    args.store.parent.mkdir(parents=True, exist_ok=True)
    with open_context(args.store, "local", workers=args.workers, resume=args.resume) as ctx:
        for k in rows:
            row = TABLE2[k]
            if row.key not in optima:
                p.error(f"--table2 {args.table2} has no row for {row.label}")
            config = condition_config(base, paper, row.slope_deg, row.omega_deg_s, row.k_gnd_kn_m, args.blocks)
            print(f"condition {k}: {row.label}", file=sys.stderr)
            result = run_compare(ctx, config, adapters, args.runs, optimum=optima[row.key],
                                 name=f"{args.name}-{row.key}", label=row.key)
            excess = {a: result.summary()[a]["steady_excess_pct"] for a in adapters}
            cells = ["-" if e is None else f"{e[0]:.1f} ({e[1]:.1f}-{e[2]:.1f})" for e in excess.values()]
            verdicts = []
            for o in others:
                ok = excess[first] is not None and excess[o] is not None and excess[first][0] <= excess[o][0]
                wins[o] += ok
                verdicts.append("yes" if ok else "no")
            print(f"| {row.label} | {optima[row.key]:.4f} | " + " | ".join(cells) + " | " + " | ".join(verdicts)
                  + " |", flush=True)
    for o in others:
        print(f"{first}'s median steady-state excess at most {o}'s in {wins[o]} of {len(rows)} conditions")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
