"""``adaptix sweep``: a grid over a plant's adaptable parameters (Sec. 4.1.2, Figure 3)."""

from __future__ import annotations

import argparse

from .common import add_execution_options, add_run_options, err, experiment_context, fail, out_dir, run_overrides

QUICK_DURATION_S = 15.0


def add_parser(sub) -> None:
    from .numbers import DURATION_S, REPEATS, WARMUP_BLOCKS

    p = sub.add_parser(
        "sweep", help="mean CoT over a parameter grid, its minima and a heat map",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Simulate every point of a grid over adaptable parameters with the parameters held "
        "fixed, and report the mean CoT per point, the global and every local minimum, and a heat map.",
        epilog="examples:\n"
        "  adaptix sweep --quick                                  # coarse look, about a minute\n"
        "  adaptix sweep --grid stride_angle=10:25:0.25 --grid touchdown_pressure=2:10:0.25 --duration 180\n"
        "  adaptix sweep run.toml --resume                        # continue an interrupted sweep\n"
        "  adaptix sweep --plant landscape --overlay adaptix-runs/<run-dir>   # Figure 7-style overlay",
    )
    add_run_options(p, adapter=False)  # a sweep adapts nothing: --adapt only picks the default axes
    p.add_argument("--grid", action="append", metavar="NAME=LO:HI:STEP",
                   help="a swept parameter in its working unit (repeat for each); default: the adapted "
                   "parameters over their bounds")
    p.add_argument("--duration", type=DURATION_S, help="simulated seconds per point and repeat (default 180, the "
                   f"paper's 3 minutes; {QUICK_DURATION_S:g} with --quick)")
    p.add_argument("--repeats", type=REPEATS, default=1,
                   help="restarts with different seeds per point, averaged (default: 1)")
    p.add_argument("--warmup-blocks", type=WARMUP_BLOCKS, default=1, help="blocks walked before counting (default: 1)")
    p.add_argument("--quick", action="store_true", help="a coarse grid of short simulations")
    p.add_argument("--noise", action="store_true", help="keep the plant's CoT measurement noise "
                   "(default: a clean sweep, cost_noise_std = 0)")
    p.add_argument("--overlay", nargs="*", default=[], metavar="RUN_DIR",
                   help="online runs (folders with blocks.csv) to draw on the heat map")
    p.add_argument("--name", help="experiment name in the store")
    add_execution_options(p)
    p.set_defaults(func=main)


def main(args) -> int:
    from ..experiments.runner import check_sweep, run_sweep
    from ..experiments.sweep import resolve_axes
    from ..runs.config import ConfigError, load_config
    from ..runs.runio import atomic_write_text, read_blocks_csv, write_json
    from ..runs.signals import exit_code_of_signal
    from ..runs.store import StoreError

    try:
        config = load_config(args.config, run_overrides(args))
        if config.schedule:
            raise ValueError("a sweep holds every parameter and setting fixed, so the config's [[schedule]] "
                             "would be ignored: remove it (schedules are for run and montecarlo)")
        if not args.noise:
            config = config.model_copy(update={"plant_settings": {**config.plant_settings, "cost_noise_std": 0.0}})
        config = type(config).model_validate(config.model_dump())
        axes = resolve_axes(config, args.grid, args.quick)
        duration = args.duration if args.duration is not None else (QUICK_DURATION_S if args.quick else 180.0)
        check_sweep(axes, duration, args.repeats, args.warmup_blocks)
        out = out_dir(args, "sweep")
    except (ConfigError, ValueError) as exc:
        fail("sweep", exc)
        return 2
    trajectories = []
    for run_dir in args.overlay:
        try:
            rows = [r for r in read_blocks_csv(f"{run_dir}/blocks.csv") if r["told_cost"]]
            trajectories.append({a.name: [float(r[a.name]) for r in rows] for a in axes})
        except (OSError, KeyError) as exc:
            fail("sweep", f"cannot overlay {run_dir}: {exc}")
            return 2
    points = 1
    for a in axes:
        points *= len(a.values)
    err.print(f"sweep: {points} points ({' x '.join(f'{a.name} {len(a.values)}' for a in axes)}), "
              f"{duration:g} s simulated each; results -> {out}")
    try:
        with experiment_context(args) as ctx:
            result = run_sweep(ctx, config, axes, duration_s=duration, repeats=args.repeats,
                               warmup_blocks=args.warmup_blocks, name=args.name)
    except StoreError as exc:
        fail("sweep", exc)
        return 2
    except KeyboardInterrupt as exc:
        err.print(f"interrupted; finished points are in {args.store}: run the same command with --resume")
        return exit_code_of_signal(exc)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "grid.csv", result.to_csv())
    write_json(out / "minima.json", {"experiment_id": result.experiment_id, "minima": result.minima,
                                      "axes": {a.name: {"unit": a.unit, "values": list(a.values)} for a in axes}})
    if len(axes) == 2:
        from ..experiments.plots import heatmap

        heatmap(result, out / "heatmap.png", trajectories=trajectories,
                title=f"{config.plant}: mean CoT, {duration:g} s per point")
    from ..parameters import format_quantity

    print(f"{'cost':>8}  " + "  ".join(f"{a.name:>16}" for a in axes))
    for k, m in enumerate(result.minima):
        tag = "global" if k == 0 else "local"
        print(f"{m['cost']:8.4f}  " + "  ".join(f"{format_quantity(m[a.name], a.unit):>16}" for a in axes)
              + f"  {tag}")
    print(f"results: {out} (experiment {result.experiment_id} in {args.store})")
    fell = len(result.points) - result.valid_points
    if fell:
        err.print(f"sweep: {fell} of {len(result.points)} points had invalid blocks (falls) and are no "
                  "candidates for a minimum")
    if not result.minima:
        fail("sweep", f"no valid point: every one of the {len(result.points)} points had invalid blocks or "
             "did not walk, so there is no minimum")
        return 1
    return 0
