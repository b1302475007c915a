"""``adaptix run``: one online-adaptation run."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

from .common import add_run_options, config_default, fail, run_overrides


def add_parser(sub) -> None:
    from .numbers import BLOCKS

    p = sub.add_parser(
        "run",
        help="run the online adaptation loop (default: the paper's main case)",
        description="Run the online adaptation loop: ask the adapter for parameters, walk one block, "
        "cost it, tell the adapter; write blocks.csv and summary.json. Flags override the config file.",
    )
    add_run_options(p)
    p.add_argument("--metric", help="cost metric name (default: the plant's own)")
    p.add_argument("--blocks", type=BLOCKS, help=f"number of blocks (default: {config_default('blocks')})")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.add_argument("--record-blocks", type=_block_list, default=(), metavar="N[,M...]",
                   help="record these blocks into trajectories/block_NNNN.npz for adaptix animate")
    add_output_options(p)
    p.set_defaults(func=main)


def _block_list(text: str) -> tuple[int, ...]:
    try:
        blocks = tuple(int(b) for b in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected block numbers like 1,300, got {text!r}") from None
    if any(b < 1 for b in blocks):
        raise argparse.ArgumentTypeError("block numbers start at 1")
    return blocks


def add_output_options(p) -> None:
    """Where a run goes, and resuming it (docs/reliability.md)."""
    from .common import DEFAULT_STORE, add_store_options

    g = p.add_argument_group("output and resume")
    g.add_argument("--out", type=Path, help="output folder (default: a new folder under ./adaptix-runs/); "
                   "refused when it already holds a run, unless --resume or --overwrite")
    g.add_argument("--resume", metavar="OUT", type=Path,
                   help="continue the interrupted run in folder OUT from its last told block, bit for bit "
                   "(with no config or flags: with the run's own config)")
    g.add_argument("--overwrite", action="store_true", help="replace the run that --out holds")
    g.add_argument("--no-plots", action="store_true", help="skip cost.png and parameters.png")
    add_store_options(g, default=DEFAULT_STORE)


def main(args) -> int:
    from ..parameters import format_quantity
    from ..records import eq5_part_means_w
    from ..plant import PlantFault
    from ..runs.config import ConfigError, load_config, validate_config
    from ..runs.loop import ReplayMismatch, RunAborted
    from ..runs.resolve import resolve
    from ..runs.run import NothingToResume, RunInterrupted, run_to_dir
    from ..runs.runio import OutputError
    from ..runs.signals import terminate_like_ctrl_c, exit_code_of_signal
    from .common import EXIT_FAILED, EXIT_OUTPUT, EXIT_USAGE, store_path

    err = Console(stderr=True)
    out = args.resume if args.resume is not None else args.out
    try:
        overrides = run_overrides(args, metric=args.metric, blocks=args.blocks)  # only what was given
        if args.resume is not None and args.out is not None and args.out != args.resume:
            raise ConfigError("give the folder to continue once: --resume OUT (without --out)")
        if args.resume is not None and args.overwrite:
            raise ConfigError("--resume continues a run and --overwrite replaces it: give one")
        if args.resume is not None and args.config is None and not overrides:
            config = validate_config(_stored_config(args.resume))
        else:
            config = load_config(args.config, overrides)
        setup = resolve(config)
    except (ConfigError, ValueError) as exc:
        fail("run", exc)
        return EXIT_USAGE

    progress = Progress(
        TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
        TextColumn("cost {task.fields[cost]}"), TimeElapsedColumn(), TextColumn("eta"), TimeRemainingColumn(),
        console=err, disable=args.quiet, transient=False,
    )
    task = progress.add_task(f"{config.plant}/{config.adapter}", total=config.blocks, cost="-")

    def on_row(row) -> None:
        if row.valid or row.told_cost == row.told_cost:
            progress.update(task, completed=row.block, cost=f"{row.told_cost:.4f}")

    try:
        with terminate_like_ctrl_c(), progress:
            result = run_to_dir(config, out, on_row=on_row, setup=setup, resume=args.resume is not None,
                                overwrite=args.overwrite, store_path=store_path(args),
                                allow_version_change=args.allow_version_change, plots=not args.no_plots,
                                record_blocks=args.record_blocks)
    except NothingToResume as exc:
        err.print(f"adaptix run: {exc}", markup=False, highlight=False, soft_wrap=True)
        return 0
    except ConfigError as exc:  # the output folder or store was refused before block 1
        err.print(f"adaptix run: {exc}", style="red", markup=False, highlight=False, soft_wrap=True)
        return EXIT_USAGE
    except RunInterrupted as exc:
        err.print(f"interrupted after {exc.result.summary['blocks_completed']} blocks; partial results in "
                  f"{exc.result.out_dir}; continue with: adaptix run --resume {exc.result.out_dir}",
                  markup=False, highlight=False, soft_wrap=True)
        return exit_code_of_signal(exc.signum)
    except (RunAborted, PlantFault, ReplayMismatch, OutputError) as exc:
        # the run's record is on disk with status "failed" and this reason; anything else is a bug
        # and keeps its traceback (after the record was written all the same)
        err.print(f"adaptix run: failed: {exc}", style="red", markup=False, highlight=False, soft_wrap=True)
        result = getattr(exc, "run_result", None)
        if result is not None:
            err.print(f"the blocks told before are in {result.out_dir}", markup=False, highlight=False,
                      soft_wrap=True)
        return EXIT_OUTPUT if isinstance(exc, OutputError) else EXIT_FAILED
    for warning in result.warnings:
        err.print(f"adaptix run: warning: {warning}", style="yellow", markup=False, highlight=False, soft_wrap=True)
    s = result.summary
    out = Console(file=sys.stdout)
    units = {p["name"]: p["unit"] for p in s["parameters"]}
    start = ", ".join(f"{p['name']} {format_quantity(p['initial'], p['unit'])}" for p in s["parameters"])
    final = ", ".join(f"{k} {format_quantity(v, units[k])}" for k, v in s["final_parameters"].items())
    out.print(f"blocks: {s['blocks_completed']} ({s['invalid_attempts']} invalid attempts)", highlight=False)
    out.print(f"start:  {start}", highlight=False)
    out.print(f"final:  {final}", highlight=False)
    if s["initial_cost"] is not None:
        out.print(f"cost:   initial {s['initial_cost']:.4f} -> mean of last {s['steady_state_blocks']} blocks "
                  f"{s['steady_state_mean_cost']:.4f}", highlight=False)
        steady = [r.extras for r in result.rows if r.valid][-s["steady_state_blocks"]:]
        parts = eq5_part_means_w(steady)
        if parts:  # the motors' power by Eq. 5's parts (a plant with motor signals)
            out.print(f"Eq. 5:  Joule {format_quantity(parts['joule'], 'W')}, driving "
                      f"{format_quantity(parts['positive_mechanical'], 'W')}, braking "
                      f"{format_quantity(parts['negative_mechanical'], 'W')} (all motors, same blocks)",
                      highlight=False)
    out.print(f"results: {result.out_dir}", highlight=False)
    return 0


def _stored_config(out: Path) -> dict:
    """The config recorded in a run folder's summary.json."""
    import json

    from ..runs.config import ConfigError

    try:
        return json.loads((Path(out) / "summary.json").read_text())["config"]
    except (OSError, ValueError, KeyError) as exc:
        raise ConfigError(f"--resume {out}: cannot read the run's config from its summary.json ({exc})") from None
