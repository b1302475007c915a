"""``adaptix reproduce``: Tables 2-3 and Figures 3-6 of the paper on our simulator."""

from __future__ import annotations

import argparse
from pathlib import Path
import shlex
import sys


def add_parser(sub) -> None:
    from ..experiments.reproduce import SCALES
    from .common import add_execution_options
    from .numbers import BLOCKS, DURATION_S, RUNS, SEED, Number

    table2_row = Number(int, 0, 9)  # Table 2 has ten rows

    p = sub.add_parser(
        "reproduce", help="the paper's Tables 2-3 and Figures 3-6 on a simulated robot (default: UPed), as a report",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="For each of Table 2's ten conditions, sweep the (stride angle, touchdown pressure) grid "
        "for the optimum and run Monte-Carlo online learning for the steady state; run Table 3's two speed "
        "changes; write report.md (ours beside the paper's, column by column), PNG figures and CSV tables.",
        epilog="scales: quick = 3 runs, 2.5 deg x 2e5 Pa grid of 15 s points (a look, under half an hour here); "
        "medium = 10 runs, 1 deg x 0.5e5 Pa, 30 s; paper = 50 runs, medium's grid, then each optimum refined on the "
        "paper's 0.25 deg x 0.25e5 Pa cells of 180 s within 1 deg and 0.5e5 Pa of it; identify = "
        "medium's grid to 7e5 Pa, 5 s (the sweeps UPed's identification scores a model on).\n"
        "examples:\n"
        "  adaptix reproduce --quick --out docs/reproduction\n"
        "  adaptix reproduce --scale paper --executor dask --scheduler tcp://head:8786\n"
        "  adaptix reproduce --quick --conditions 4 --runs 2     # one condition (0-based row of Table 2)",
    )
    p.add_argument("config", nargs="?", help="TOML base run config (plant, gait, adapter, settings)")
    p.add_argument("--quick", action="store_true", help="same as --scale quick")
    p.add_argument("--scale", choices=list(SCALES), default="paper")
    p.add_argument("--runs", type=RUNS, help="override the scale's runs per condition")
    p.add_argument("--blocks", type=BLOCKS, help="override the scale's blocks per online run")
    p.add_argument("--duration", type=DURATION_S, help="override the scale's simulated seconds per grid point")
    p.add_argument("--conditions", type=table2_row, nargs="*", help="rows of Table 2 to run (0-9; default all)")
    p.add_argument("--no-speed-changes", action="store_true", help="skip Table 3")
    p.add_argument("--sweeps-only", action="store_true",
                   help="the grid sweeps alone (optima, Figures 3-4), no online runs: what a model is fitted to "
                   "without seeing the online results it is validated on; a later run with --resume reuses them")
    p.add_argument("--seed", type=SEED, help="base seed")
    p.add_argument("--report", type=Path, help="where the Markdown report goes (default: OUT/report.md); "
                   "figures and CSV tables stay in OUT")
    add_execution_options(p)
    p.set_defaults(func=main)


def main(args) -> int:
    import dataclasses

    from ..experiments.paper import TABLE2
    from ..experiments.reproduce import SCALES, paper_conditions, reproduce
    from ..runs.config import ConfigError, load_config
    from ..runs.resolve import resolve
    from ..runs.signals import exit_code_of_signal
    from ..runs.store import StoreError
    from .common import EXIT_OUTPUT, EXIT_USAGE, err, experiment_context, out_dir

    scale = SCALES["quick" if args.quick else args.scale]
    changes = {k: v for k, v in {"runs": args.runs, "blocks": args.blocks, "duration_s": args.duration}.items()
               if v is not None}
    if args.blocks is not None:
        changes["change_blocks"] = 2 * args.blocks
    scale = dataclasses.replace(scale, **changes)
    try:
        base = load_config(args.config, {"seed": args.seed})
        bad = [c for c in (args.conditions or []) if not 0 <= c < len(TABLE2)]
        if bad:
            raise ValueError(f"--conditions: rows {bad} do not exist; Table 2 has rows 0-{len(TABLE2) - 1}")
        resolve(base).close()
        paper_conditions(base.plant)  # the plant's plugin must map the paper's conditions onto it
        out = out_dir(args, "reproduce")
    except (ConfigError, ValueError) as exc:
        err.print(f"adaptix reproduce: {exc}", markup=False, style="red")
        return EXIT_USAGE
    command = "adaptix " + " ".join(shlex.quote(a) for a in sys.argv[1:]) if sys.argv[0].endswith("adaptix") else ""
    err.print(f"reproduce: scale {scale.name}; report -> {args.report or out / 'report.md'}")
    try:
        with experiment_context(args) as ctx:
            report = reproduce(ctx, base, scale, out, conditions=args.conditions,
                               speed_changes=not (args.no_speed_changes or args.sweeps_only),
                               online=not args.sweeps_only, command=command,
                               report=args.report)
    except (StoreError, ConfigError) as exc:
        err.print(f"adaptix reproduce: {exc}", markup=False, style="red")
        return EXIT_USAGE
    except OSError as exc:  # a full disk, say: the finished work is safe in the store
        err.print(f"adaptix reproduce: cannot write the report to {out}: {exc.strerror or exc}; finished work "
                  f"is in {args.store}: rerun with --resume", markup=False, style="red")
        return EXIT_OUTPUT
    except KeyboardInterrupt as exc:
        err.print(f"interrupted; finished work is in {args.store}: run the same command with --resume")
        return exit_code_of_signal(exc)
    print(f"report: {report}")
    return 0
