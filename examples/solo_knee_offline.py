"""The offline search the Solo-12 knee study is measured against (docs/knee.md section 6, issue 21).

    python examples/solo_knee_offline.py --store adaptix-runs/knee/solo-knee.db --csv docs/knee/solo-knee-offline-4-pop16.csv
    python examples/solo_knee_offline.py --store adaptix-runs/knee/solo-knee.db --resume      # after an interruption

CMA-ES (pycma) with a fixed budget of evaluations (default 160, 10 generations of 16) over the online
runs' parameters (``--adapt``, by default the 4-parameter knee study's stride angle, step height, knee
stiffness and knee rest angle), searched in the unit box of their declared bounds from their declared
initial values, the online runs' start (``--start`` another point, with a smaller ``--sigma`` a local
search). One evaluation is one point of ``adaptix sweep``: the sweep's own work unit
(``adaptix.experiments.units.sweep_point_unit``), the parameters held fixed, one block to walk in,
then ``--duration`` simulated seconds of 5-stride blocks, on noiseless blocks (the plant's CoT noise
``cost_noise_std`` off) over the ground of one seed (the same ground at every point: common random
numbers). A point with an invalid block (a fall, a trot in place) scores ``FALL_LOSS`` plus its CoT:
the online runs' best must also walk.

The search's best point is then measured again over ``--confirm-repeats`` grounds (``repeats`` of the
same unit), which the search did not select on; that mean is the figure the online runs are compared
with (the search's own best value is biased low: it is the minimum of many draws over one ground).

Every evaluation is a work unit of one experiment (kind "search") on the run store, so ``--resume``
continues an interrupted search, and with a larger ``--budget`` extends a finished one: pycma is seeded
and is told the stored costs, so it proposes the same points again and computes only the missing ones.
``--csv`` writes every evaluation and the confirmed best point.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from adaptix.experiments.offline import SearchBox, cma_search, parse_point, write_rows
from adaptix.experiments.runner import open_stored
from adaptix.experiments.sweep import point_key
from adaptix.experiments.units import sweep_point_unit
from adaptix.runs.config import RunConfig
from adaptix.runs.execution import make_executor, run_units
from adaptix.runs.store import RunStore

KNEE_STUDY = ["stride_angle", "step_height", "knee_stiffness", "knee_rest_angle"]
#: added to the CoT of a point with an invalid block: larger than any walking point's CoT on the knee sweep (17)
FALL_LOSS = 20.0


def loss(result: dict) -> float:
    """What CMA-ES minimises: the point's mean CoT, plus FALL_LOSS if it did not walk every block."""
    cost = result["mean_cost"]
    if cost is None:
        return 2.0 * FALL_LOSS
    return float(cost) + (FALL_LOSS if result["invalid_blocks"] else 0.0)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--store", default="adaptix-runs/knee/solo-knee.db")
    p.add_argument("--adapt", default=",".join(KNEE_STUDY), help="the searched parameters (comma-separated)")
    # 16 x 10 generations: the first search (8 x 8, sigma 0.25) settled at a stiff knee (14 N m/rad, 2.10)
    # that the online runs beat (docs/knee.md section 6); a larger population sees more of a rugged landscape
    p.add_argument("--budget", type=int, default=160, help="evaluations of the search (whole generations)")
    p.add_argument("--popsize", type=int, default=16, help="CMA-ES population (pycma's default in 4-D is 8)")
    p.add_argument("--sigma", type=float, default=0.3, help="initial step, as a fraction of each parameter's range")
    p.add_argument("--duration", type=float, default=20.0, help="simulated seconds of walking per evaluation")
    p.add_argument("--confirm-repeats", type=int, default=5, help="grounds the best point is measured again over")
    p.add_argument("--seed", type=int, default=1, help="the experiment's seed (the ground's and pycma's)")
    p.add_argument("--start", help="working values to start from, NAME=VALUE,... (default: the declared initial "
                   "values); a local search from a point found otherwise, e.g. an online run's end")
    p.add_argument("--name", default=None, help="experiment name (default: solo-knee-offline-<N parameters>-pop<popsize>)")
    p.add_argument("--resume", action="store_true", help="continue the interrupted search of the same identity")
    p.add_argument("--csv", help="write every evaluation and the confirmed best point here")
    args = p.parse_args(argv)

    names = args.adapt.split(",")
    config = RunConfig(plant="solo12", adapt=names, seed=args.seed, plant_settings={"cost_noise_std": 0.0})
    box = SearchBox.of(config, names)  # 1e-4 of a working unit in the store's keys
    given = parse_point(args.start)
    try:
        start = box.unit(given)
    except ValueError as exc:
        p.error(f"--start: {exc}")

    def unit(values: dict[str, float], repeats: int) -> dict:
        return {"config": config.model_dump(mode="json"), "point": values, "duration_s": args.duration,
                "repeats": repeats, "warmup_blocks": 1}

    # no budget in the identity: pycma's proposals do not depend on it, so ``--resume --budget`` with a larger
    # budget extends a finished search (the confirmation is a unit of its own point and repeats)
    identity = {"run": config.model_dump(mode="json"), "search": "cma", "popsize": args.popsize,
                "sigma": args.sigma, "duration_s": args.duration}
    if given:
        identity["start"] = given
    name = args.name or f"solo-knee-offline-{len(names)}-pop{args.popsize}"
    with RunStore(Path(args.store)) as store:
        exp_id, resumed = open_stored(store, "search", name, identity, config, resume=args.resume)
        print(f"{'resuming' if resumed else 'new'} experiment {exp_id} ({name}) in {args.store}", file=sys.stderr)
        executor = make_executor("serial")
        rows = cma_search(store, exp_id, executor, box, start, sigma=args.sigma, popsize=args.popsize,
                          seed=args.seed, budget=args.budget, unit_spec=lambda v: unit(v, 1),
                          unit_fn=sweep_point_unit, loss=loss)
        best = min(rows, key=lambda row: row["loss"])
        best_point = {n: best[n] for n in names}
        confirm = run_units({f"best/{point_key(best_point)}": unit(best_point, args.confirm_repeats)},
                            sweep_point_unit, executor, store, exp_id)
        confirmed = next(iter(confirm.values()))
        executor.shutdown()
        store.set_statistics(exp_id, {"best": best_point, "search_cost": best["mean_cost"],
                                      "confirmed_cost": confirmed["mean_cost"],
                                      "confirmed_cost_std": confirmed["cost_std"],
                                      "confirmed_blocks": confirmed["blocks"],
                                      "confirmed_invalid_blocks": confirmed["invalid_blocks"]})
        store.set_status(exp_id, "complete")
    rows.append({"generation": "best", **best_point, "mean_cost": confirmed["mean_cost"],
                 "mean_velocity_m_s": confirmed["mean_velocity_m_s"], "invalid_blocks": confirmed["invalid_blocks"],
                 "loss": loss(confirmed)})
    print(f"best of {len(rows) - 1} evaluations: CoT {best['mean_cost']:.4f} over the search's ground; "
          f"over {args.confirm_repeats} grounds {confirmed['mean_cost']:.4f} +- {confirmed['cost_std']:.4f} "
          f"(block std, {confirmed['blocks']} blocks, {confirmed['invalid_blocks']} invalid) at "
          + ", ".join(f"{n} {best_point[n]:g}" for n in names))
    if args.csv:
        write_rows(args.csv, rows)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
