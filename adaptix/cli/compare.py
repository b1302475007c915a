"""``adaptix compare``: several adapters on one plant with common random numbers (docs/adapters.md)."""

from __future__ import annotations

import argparse


def add_parser(sub) -> None:
    from .common import add_execution_options, add_run_options
    from .numbers import BLOCKS, COST, RUNS

    p = sub.add_parser(
        "compare", help="several adapters, same seeds and noise: blocks to 5 %%, regret, steady state, recovery",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Run every adapter K times on one plant with the same seeds, so run k of every adapter "
        "sees the same noise (common random numbers). Reports per adapter, as median and IQR over runs: "
        "blocks until the mean noiseless cost of the next 10 blocks is within 5 %% of the optimum, the "
        "cumulative regret (sum of noiseless cost minus optimum), the steady-state excess (last 100 "
        "blocks), the share of runs reaching 5 %%, the blocks to recover after a --change, and the "
        "adapter's ask/tell time. Writes compare.md, compare.csv and cost.png.",
        epilog="examples:\n"
        "  adaptix compare --plant landscape --adapters tracking-spsa,sgd-tanh,spsa,cma --runs 20\n"
        "  adaptix compare --plant landscape-rugged --adapters tracking-spsa,bo --runs 20\n"
        "  adaptix compare --plant landscape-moving --adapters tracking-spsa,esc --runs 20 \\\n"
        "      --change 151:optimum_shift_stride_angle_deg=3 --change 151:optimum_shift_touchdown_pressure=1.5\n"
        "  adaptix compare --adapters tracking-spsa,sgd-tanh --runs 20 --workers 1   # UPed, optimum from a stored sweep",
    )
    add_run_options(p)
    p.add_argument("--adapters", required=True, help="comma-separated adapter names (adaptix plugins lists them)")
    p.add_argument("--runs", type=RUNS, default=20, help="runs per adapter (same seeds for every adapter)")
    p.add_argument("--blocks", type=BLOCKS, help="blocks per run (default: the config's, 300)")
    p.add_argument("--change", action="append", default=[], metavar="BLOCK:[plant.|gait.]SETTING=VALUE",
                   help="a schedule step at the start of BLOCK (repeatable; a bare SETTING is a plant setting); "
                   "recovery is counted from the first change")
    p.add_argument("--optimum", type=COST, help="optimum cost (default: the newest stored sweep of the same plant "
                   "and settings, or the benchmark landscape's known optimum)")
    p.add_argument("--optimum-after", type=COST, help="optimum after the change (default: --optimum)")
    p.add_argument("--name", help="experiment name in the store")
    add_execution_options(p)
    p.set_defaults(func=main)


def parse_step(text: str) -> dict:
    """``151:optimum_shift_stride_angle_deg=3`` (a plant setting) or ``301:gait.X=70``."""
    from .montecarlo import parse_change

    block, sep, rest = text.partition(":")
    if sep and not rest.startswith(("plant.", "gait.")):
        text = f"{block}:plant.{rest}"
    return parse_change(text)


def merge_steps(steps) -> list[dict]:
    """Several ``--change`` at one block as one schedule step (a schedule has one step per block)."""
    merged: dict[int, dict] = {}
    for step in steps:
        into = merged.setdefault(step["block"], {"block": step["block"]})
        for key in ("plant_settings", "gait_settings"):
            if key in step:
                into.setdefault(key, {}).update(step[key])
    return list(merged.values())


def main(args) -> int:
    from ..experiments.compare import run_compare, stored_optimum
    from ..landscape_suite import SUITE_OPTIMA
    from ..runs.config import ConfigError, RunConfig, load_config
    from ..runs.resolve import resolve
    from ..runs.runio import atomic_write_text, write_json
    from ..runs.store import RunStore, StoreError
    from .common import err, experiment_context, fail, out_dir, run_overrides, store_path

    adapters = [a.strip() for a in args.adapters.split(",") if a.strip()]
    try:
        if not adapters:
            raise ValueError("--adapters names no adapter")
        if len(set(adapters)) != len(adapters):
            raise ValueError("--adapters names an adapter twice")
        config = load_config(args.config, run_overrides(args, blocks=args.blocks))
        steps = merge_steps(parse_step(c) for c in args.change)
        if steps:
            config = RunConfig.model_validate({**config.model_dump(), "schedule": [
                *[s.model_dump() for s in config.schedule], *steps]})
        for name in adapters:  # every name and its options resolve before any work starts
            resolve(config.model_copy(update={"adapter": name})).close()
    except (ConfigError, ValueError) as exc:
        fail("compare", exc)
        return 2
    change = min((s.block for s in config.schedule), default=None)
    args.store = store_path(args)  # --store, else $ADAPTIX_STORE, else the default store
    optimum = args.optimum
    if optimum is None:
        with RunStore(args.store) as store:
            optimum = stored_optimum(store, config)
        if optimum is None and not config.plant_settings:
            optimum = SUITE_OPTIMA.get(config.plant)
        if optimum is None:
            fail("compare", f"no optimum: give --optimum, or run `adaptix sweep --plant {config.plant}` with the "
                            f"same settings into {args.store} first")
            return 2
        err.print(f"compare: optimum {optimum:.4g}")
    out = out_dir(args, "compare")
    err.print(f"compare: {', '.join(adapters)} x {args.runs} runs x {config.blocks} blocks of {config.plant}; "
              f"results -> {out}")
    try:
        with experiment_context(args) as ctx:
            result = run_compare(ctx, config, adapters, args.runs, optimum=optimum, change_block=change,
                                 optimum_after=args.optimum_after, name=args.name)
    except StoreError as exc:
        fail("compare", exc)
        return 2
    except KeyboardInterrupt:
        err.print(f"interrupted; finished runs are in {args.store}: run the same command with --resume")
        return 130
    out.mkdir(parents=True, exist_ok=True)
    table = result.markdown()
    atomic_write_text(out / "compare.md", table)
    atomic_write_text(out / "compare.csv", result.csv())
    write_json(out / "summary.json", {"experiment_id": result.experiment_id, "optimum": optimum,
                                      "change_block": change, "adapters": result.summary()})
    result.plot(out / "cost.png")
    print(table, end="")
    print(f"results: {out} (experiment {result.experiment_id} in {args.store})")
    return 0
