"""The offline search behind the reactive bound's default gains on UPed (docs/gaits.md, "The reactive bound").

    nice -n 10 python examples/reactive_bound_search.py --csv docs/gaits/reactive-bound-search.csv
    nice -n 10 python examples/reactive_bound_search.py --resume      # after an interruption

CMA-ES (pycma), seeded, with a fixed budget of evaluations (``--budget``, whole generations of
``--popsize``) over the reactive bound's declared gains (plugins/gaits/reactive.py: theta_td front and
hind, omega_s, theta_lim, omega_sw), searched in the unit box of their declared bounds from
``START`` (the gains tuned on stage 1's model, which this search on stage 5's model started from) or
``--start`` (stage 6's search started from stage 5's result; the declared defaults are stage 6's result,
docs/gaits.md); every other parameter (UPed's touchdown pressure P_td among them) at its
plant's default. One evaluation is what tests/gaits/test_reactive.py and ``python -m
adaptix_gaits.survey --gait bound`` measure, on fewer seeds: per seed of ``--seeds`` (default 0-3)
``plant.reset(seed)``, one 5-stride block to walk in, then ``--blocks`` counted 5-stride blocks (default
2: blocks 2-3), noiseless (the plant's ``cost_noise_std`` off); the loss is their mean CoT (Eqs. 4-5),
plus ``FALL_LOSS`` if any block was invalid (a fall, no forward progress) or the mean forward velocity
is below issue 21's 0.3 m/s, so that the best point also meets the speed target.

The approach is examples/solo_knee_offline.py's: every evaluation is a work unit of one experiment (kind
"search") on the run store, so ``--resume`` continues an interrupted search, and a larger ``--budget``
extends a finished one (pycma is seeded and told the stored losses, so it proposes the same points again
and only the missing ones are computed). ``--csv`` writes every evaluation.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from adaptix.experiments.offline import SearchBox, cma_search, parse_point, write_rows
from adaptix.experiments.runner import open_stored
from adaptix.experiments.units import _sweep_setup
from adaptix.runs.config import RunConfig
from adaptix.runs.execution import make_executor
from adaptix.runs.loop import walk_block
from adaptix.runs.store import RunStore
from adaptix_gaits.reactive import REACTIVE_GAINS

#: added to the loss of a point that does not walk every block forward at >= MIN_VELOCITY_M_S: larger than
#: any walking point's CoT (the open-loop bound's duty-0.8 gait walks at ~10x the trot's 0.23)
FALL_LOSS = 10.0
#: issue 21's speed target for the reactive bound (m/s)
MIN_VELOCITY_M_S = 0.3
#: where the search starts (working units): the reactive bound's defaults before stage 5's model was adopted
#: (the search on stage 6's model starts from stage 5's result with --start, docs/gaits.md)
START = {"front_touchdown_angle": 6.1, "hind_touchdown_angle": 8.2, "stance_sweep_rate": 256.0,
         "sweep_limit_angle": 19.8, "swing_rate": 126.0}


def bound_point_unit(spec: dict[str, Any]) -> dict[str, Any]:
    """The mean CoT and forward velocity of the counted blocks at one point, seed by seed as the survey walks.

    ``spec = {"config": RunConfig JSON, "point": {name: working value}, "seeds": [int], "blocks": int}``:
    per seed ``plant.reset(seed)``, one uncounted block, then ``blocks`` counted ones; a seed stops at its
    first invalid block, which is counted in ``invalid_blocks``."""
    config = RunConfig.model_validate(spec["config"])
    setup = _sweep_setup(config.model_dump_json())
    values_si = setup.values_si({**setup.space.initial(), **{k: float(v) for k, v in spec["point"].items()}})
    costs, velocities, invalid = [], [], 0
    for seed in spec["seeds"]:
        setup.plant.reset(int(seed))
        for block in range(int(spec["blocks"]) + 1):
            walked = walk_block(setup.plant, setup.gait, setup.metric, values_si, config.strides_per_block)
            if not walked.valid:
                invalid += 1
                break
            if block > 0:
                costs.append(walked.noiseless_cost)
                velocities.append(walked.record.mean_forward_velocity_m_s)
    return {"point": spec["point"], "mean_cost": float(np.mean(costs)) if costs else None,
            "mean_velocity_m_s": float(np.mean(velocities)) if velocities else None,
            "blocks": len(costs), "invalid_blocks": invalid}


def loss(result: dict) -> float:
    """What CMA-ES minimises: the point's mean CoT, plus FALL_LOSS if a block was invalid or it walked slower
    than MIN_VELOCITY_M_S."""
    if result["mean_cost"] is None:
        return 2.0 * FALL_LOSS
    slow = result["invalid_blocks"] or result["mean_velocity_m_s"] < MIN_VELOCITY_M_S
    return float(result["mean_cost"]) + (FALL_LOSS if slow else 0.0)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--store", default="adaptix-runs/gaits/reactive-bound.db")
    p.add_argument("--budget", type=int, default=320, help="evaluations of the search (whole generations)")
    p.add_argument("--popsize", type=int, default=16, help="CMA-ES population (pycma's default in 5-D is 8)")
    p.add_argument("--sigma", type=float, default=0.3, help="initial step, as a fraction of each gain's range")
    p.add_argument("--seeds", default="0,1,2,3", help="the grounds every evaluation walks (comma-separated)")
    p.add_argument("--blocks", type=int, default=2, help="counted 5-stride blocks per seed after the walk-in")
    p.add_argument("--seed", type=int, default=1, help="pycma's seed")
    p.add_argument("--start", help="working values to start from, NAME=VALUE,... (default: START)")
    p.add_argument("--name", default=None, help="experiment name (default: reactive-bound-search-pop<popsize>)")
    p.add_argument("--resume", action="store_true", help="continue the interrupted search of the same identity")
    p.add_argument("--csv", help="write every evaluation here")
    args = p.parse_args(argv)

    names = list(REACTIVE_GAINS)
    seeds = [int(s) for s in args.seeds.split(",")]
    config = RunConfig(plant="uped", gait="bound", adapt=names, seed=args.seed,
                       plant_settings={"cost_noise_std": 0.0})
    box = SearchBox.of(config, names, decimals=3)  # 1e-3 of a working unit in the store's keys
    try:
        start = box.unit({**START, **parse_point(args.start)})
    except ValueError as exc:
        p.error(f"--start: {exc}")

    # no budget in the identity: pycma's proposals do not depend on it, so ``--resume --budget`` extends a search
    identity = {"run": config.model_dump(mode="json"), "search": "cma", "popsize": args.popsize,
                "sigma": args.sigma, "seeds": seeds, "blocks": args.blocks, "start": dict(zip(names, start.tolist()))}
    name = args.name or f"reactive-bound-search-pop{args.popsize}"
    Path(args.store).parent.mkdir(parents=True, exist_ok=True)
    with RunStore(Path(args.store)) as store:
        exp_id, resumed = open_stored(store, "search", name, identity, config, resume=args.resume)
        print(f"{'resuming' if resumed else 'new'} experiment {exp_id} ({name}) in {args.store}", file=sys.stderr)
        executor = make_executor("serial")
        rows = cma_search(store, exp_id, executor, box, start, sigma=args.sigma, popsize=args.popsize,
                          seed=args.seed, budget=args.budget, unit_fn=bound_point_unit, loss=loss,
                          unit_spec=lambda v: {"config": config.model_dump(mode="json"), "point": v,
                                               "seeds": seeds, "blocks": args.blocks})
        executor.shutdown()
        best = min(rows, key=lambda row: row["loss"])
        store.set_statistics(exp_id, {"best": {n: best[n] for n in names}, "search_cost": best["mean_cost"],
                                      "search_velocity_m_s": best["mean_velocity_m_s"]})
        store.set_status(exp_id, "complete")
    cost, velocity = (math.nan if best[k] is None else best[k] for k in ("mean_cost", "mean_velocity_m_s"))
    print(f"best of {len(rows)} evaluations: CoT {cost:.4f} at {velocity:.3f} m/s "
          f"(seeds {args.seeds}, blocks 2-{args.blocks + 1}) at "
          + ", ".join(f"{n} {best[n]:g}" for n in names))
    if args.csv:
        write_rows(args.csv, rows)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
