"""``adaptix montecarlo``: K independent seeded online runs (Sec. 4.1.3-4.1.4)."""

from __future__ import annotations

import argparse


def add_parser(sub) -> None:
    from .common import add_execution_options, add_run_options
    from .numbers import BLOCKS, COST, RUNS

    p = sub.add_parser(
        "montecarlo", help="K seeded online runs: per-block mean/std, steady-state statistics, Figure 5/6 plot",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Run one online configuration K times with independent seeds. Reports the per-block "
        "mean and standard deviation across runs and the steady-state statistics of Sec. 4.1.3 (mean over "
        "the last 100 blocks and all runs; std = sqrt of the mean per-run variance) for the cost and every "
        "parameter, per window: the 100 blocks before each schedule change, and the last 100 blocks (the last "
        "third of a stretch shorter than 300 blocks).",
        epilog="examples:\n"
        "  adaptix montecarlo --runs 50 --blocks 300\n"
        "  adaptix montecarlo --runs 50 --blocks 600 --change 301:gait.hip_angular_velocity_deg_s=70\n"
        "  adaptix montecarlo --plant landscape --runs 20 --optimum 0.2513",
    )
    add_run_options(p)
    p.add_argument("--runs", type=RUNS, default=50, help="independent runs (the paper: 50)")
    p.add_argument("--blocks", type=BLOCKS, help="blocks per run (default: the config's, 300)")
    p.add_argument("--change", action="append", default=[], metavar="BLOCK:(plant|gait).SETTING=VALUE",
                   help="a schedule step: change a setting at the start of BLOCK (repeatable)")
    p.add_argument("--optimum", type=COST, help="optimum CoT for the final window (e.g. a sweep's minimum): "
                   "gives the excess in percent")
    p.add_argument("--optimum-before", type=COST, help="optimum CoT for the window before the first change")
    p.add_argument("--name", help="experiment name in the store")
    add_execution_options(p)
    p.set_defaults(func=main)


def parse_change(text: str) -> dict:
    """``301:gait.hip_angular_velocity_deg_s=70`` -> a schedule step; VALUE is read as ``--set`` reads it
    (:func:`adaptix.runs.config.parse_set`: a TOML value, else a bare string)."""
    from ..runs.config import parse_set

    usage = (f"--change {text!r}: expected BLOCK:(plant|gait).SETTING=VALUE, "
             "e.g. 301:gait.hip_angular_velocity_deg_s=70")
    block, _, assignment = text.partition(":")
    try:
        key, value = parse_set(assignment)
        block_number = int(block)
    except ValueError:
        raise ValueError(usage) from None
    where, _, setting = key.partition(".")
    if where not in ("plant", "gait") or not setting:
        raise ValueError(usage)
    return {"block": block_number, f"{where}_settings": {setting: value}}


def main(args) -> int:
    from ..experiments.runner import run_montecarlo
    from ..runs.config import ConfigError, load_config, validate_config
    from ..runs.resolve import resolve
    from ..runs.signals import exit_code_of_signal
    from ..runs.store import StoreError
    from .common import EXIT_FAILED, EXIT_OUTPUT, EXIT_USAGE, err, experiment_context, out_dir, run_overrides

    try:
        steps = [parse_change(c) for c in args.change]
        config = load_config(args.config, run_overrides(args, blocks=args.blocks))
        if steps:
            # the --change steps are validated with the config: a step past the last block, or a
            # setting the plant or gait does not have, is refused here with its field path
            config = validate_config({**config.model_dump(), "schedule": [
                *[s.model_dump() for s in config.schedule], *steps]})
        resolve(config).close()  # names and settings are checked before any work starts
        out = out_dir(args, "montecarlo")
    except (ConfigError, ValueError) as exc:
        err.print(f"adaptix montecarlo: {exc}", markup=False, style="red")
        return EXIT_USAGE
    from ..experiments.montecarlo import MonteCarloResult

    windows = MonteCarloResult(config, {}).windows()
    optima = {}
    if args.optimum is not None:
        optima["final"] = args.optimum
    if args.optimum_before is not None and len(windows) > 1:
        optima[windows[0].label] = args.optimum_before
    err.print(f"montecarlo: {args.runs} runs x {config.blocks} blocks of {config.plant}/{config.adapter}; "
              f"results -> {out}")
    try:
        with experiment_context(args) as ctx:
            result = run_montecarlo(ctx, config, args.runs, name=args.name, optima=optima)
    except (StoreError, ConfigError) as exc:
        err.print(f"adaptix montecarlo: {exc}", markup=False, style="red")
        return EXIT_USAGE
    except KeyboardInterrupt as exc:
        err.print(f"interrupted; finished runs are in {args.store}: run the same command with --resume")
        return exit_code_of_signal(exc)
    stats = result.statistics(optima)
    try:
        if not _write_outputs(out, result, stats, config, windows, optima):
            err.print("adaptix montecarlo: every run was aborted (the robot kept falling)", style="red",
                      markup=False)
            return EXIT_FAILED
    except OSError as exc:  # a full disk, say: the runs themselves are safe in the store
        err.print(f"adaptix montecarlo: cannot write the results to {out}: {exc.strerror or exc}; the runs are "
                  f"in {args.store} (experiment {result.experiment_id}): rerun with --resume to write them",
                  style="red", markup=False)
        return EXIT_OUTPUT
    names = result.parameter_names
    print(f"{'window':<20} {'cost':>17}  " + "  ".join(f"{n:>20}" for n in names) + "  excess")
    for label, w in stats["windows"].items():
        cells = [f"{w['cost']['mean']:.4f} +- {w['cost']['std']:.4f}"]
        cells += [f"{w[n]['mean']:9.3f} +- {w[n]['std']:6.3f}" for n in names]
        excess = f"{w['excess_pct']:.1f} %" if "excess_pct" in w else "-"
        print(f"{label + ' ' + str(w['first_block']) + '-' + str(w['last_block']):<20} {cells[0]:>17}  "
              + "  ".join(f"{c:>20}" for c in cells[1:]) + f"  {excess}")
    if stats["aborted_runs"]:
        print(f"{stats['aborted_runs']} aborted run(s) left out of the statistics")
    print(f"results: {out} (experiment {result.experiment_id} in {args.store})")
    return 0


def _write_outputs(out, result, stats, config, windows, optima) -> bool:
    """per_block.csv, statistics.json and cost.png; False (statistics only) when every run was aborted."""
    from ..experiments.plots import cost_bands
    from ..runs.runio import atomic_write_text, write_json

    out.mkdir(parents=True, exist_ok=True)
    if not result.complete_runs:
        write_json(out / "statistics.json", stats)
        return False
    atomic_write_text(out / "per_block.csv", result.per_block_csv())
    write_json(out / "statistics.json", {"experiment_id": result.experiment_id, **stats})
    change = windows[0].last + 1 if len(windows) > 1 else None
    cost_bands({config.plant: result.costs()}, out / "cost.png", change_block=change,
               optima={config.plant: optima["final"]} if "final" in optima and not change else
               ({config.plant: optima[windows[0].label]} if change and windows[0].label in optima else None),
               optima_after={config.plant: optima["final"]} if change and "final" in optima else None,
               title=f"{config.plant}/{config.adapter}: mean CoT of {stats['runs']} runs, +-1 std")
    return True
