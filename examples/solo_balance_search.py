"""A small seeded CMA-ES search of a footfall gait's trunk-attitude gains (and duty factor) on Solo-12.

    python examples/solo_balance_search.py --gait bound --omega 210 --seeds 0,1,2,3 --budget 36
    python examples/solo_balance_search.py --gait bound --omega 105 --duty-factor 0.65 --search-duty-factor
    python examples/solo_balance_search.py --gait gallop --omega 210 --seeds 0,1,2 --budget 30 --duty-factor 0.6 \
        --search-duty-factor --attitude-feedback      # the gallop declares its PD's gains only with the PD on

How docs/solo12.md's "Gaits that balance" chose the pace's and the bound's default gains on the
datasheet drive. Each evaluation is examples/solo_balance.py's measurement (``plant.reset(seed)``, one
block to walk in, then ``--blocks`` noiseless blocks of 5 strides) at every hip speed and seed; the loss
is what issue 21 asks of it, as one number:

    loss = 5 * mean over (speed, seed) of max(0, 0.2 - v) + mean over speeds of CoT / trot's CoT

with v the seed's mean forward speed (m/s; -0.3 for a seed with an invalid block, so a fall costs 2.5)
and the CoT (Eqs. 4-5) the median over the seeds that walk forward (5, i.e. 5 times the trot's, when none
does). 0.2 m/s keeps a margin over the target's 0.15 m/s. The gains are searched in [0, 1] of the ranges
of ``--ranges`` (working units), from the gait's declared initial values.
"""

from __future__ import annotations

import argparse
import json
import math

import cma
import numpy as np

from adaptix.runs.config import RunConfig
from adaptix.runs.resolve import resolve
from solo_balance import measure

RANGES = {"roll_feedback_gain": 8.0, "roll_rate_feedback_gain": 300.0, "pitch_feedback_gain": 2.0,
          "pitch_rate_feedback_gain": 80.0}
DUTY = (0.5, 0.8)
MARGIN_M_S = 0.2
FALL_M_S = -0.3
NOT_WALKING_COT_RATIO = 5.0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--gait", default="bound")
    p.add_argument("--omega", default="210", help="hip speeds (deg/s)")
    p.add_argument("--seeds", default="0,1,2,3")
    p.add_argument("--blocks", type=int, default=1)
    p.add_argument("--budget", type=int, default=36, help="evaluations (CMA-ES, population 6)")
    p.add_argument("--ranges", default=json.dumps(RANGES), help="gain -> upper end of its search range")
    p.add_argument("--start", default=None, help="gains to start from (JSON, working units; default: declared)")
    p.add_argument("--duty-factor", type=float, default=0.5)
    p.add_argument("--search-duty-factor", action="store_true", help=f"search it too, in {DUTY}")
    p.add_argument("--sigma", type=float, default=0.15, help="initial step, in [0, 1] of the ranges")
    p.add_argument("--attitude-feedback", action="store_true",
                   help="switch the gait's trunk-attitude PD on (gait setting attitude_feedback; the pace and the "
                   "bound have it on by default, the trot and the gallop off, and then declare no gains to search)")
    args = p.parse_args(argv)
    omegas = [float(w) for w in args.omega.split(",")]
    seeds = [int(s) for s in args.seeds.split(",")]
    ranges = json.loads(args.ranges)
    trot_cot = {w: measure("trot", w, {}, {}, {}, seeds[:1], args.blocks)["cot"] for w in omegas}
    start = json.loads(args.start) if args.start else None

    def gait_settings(duty: float) -> dict:
        return {"duty_factor": duty, **({"attitude_feedback": True} if args.attitude_feedback else {})}

    def decode(u):
        u = np.clip(u, 0.0, 1.0)
        gains = {name: float(ui) * top for (name, top), ui in zip(ranges.items(), u)}
        duty = DUTY[0] + float(u[-1]) * (DUTY[1] - DUTY[0]) if args.search_duty_factor else args.duty_factor
        return gains, duty

    def loss(u):
        gains, duty = decode(u)
        shortfall, ratios = [], []
        for w in omegas:
            out = measure(args.gait, w, gait_settings(duty), gains, {}, seeds, args.blocks)
            shortfall += [max(0.0, MARGIN_M_S - (v if math.isfinite(v) else FALL_M_S)) for v in out["speeds"]]
            ratios.append(out["cot"] / trot_cot[w] if math.isfinite(out["cot"]) else NOT_WALKING_COT_RATIO)
        value = 5.0 * float(np.mean(shortfall)) + float(np.mean(ratios))
        print(json.dumps({"loss": round(value, 3), "gains": {k: round(v, 2) for k, v in gains.items()},
                          "duty_factor": round(duty, 3), "cot_ratio": [round(r, 2) for r in ratios],
                          "shortfall": round(float(np.mean(shortfall)), 3)}), flush=True)
        return value

    if start is None:  # the gait's declared initial gains
        gait = resolve(RunConfig(plant="solo12", gait=args.gait, adapt=["stride_angle"],
                                 gait_settings=gait_settings(args.duty_factor)), build_adapter=False)
        start = {spec.name: spec.initial for spec in gait.gait.parameters()}
        gait.close()
    x0 = [min(float(start.get(name, 0.0)) / top, 1.0) for name, top in ranges.items()]
    if args.search_duty_factor:
        x0.append((args.duty_factor - DUTY[0]) / (DUTY[1] - DUTY[0]))
    es = cma.CMAEvolutionStrategy(x0, args.sigma, {"bounds": [0, 1], "seed": 1, "popsize": 6,
                                                    "maxfevals": args.budget, "verbose": -9})
    while not es.stop():
        xs = es.ask()
        es.tell(xs, [loss(x) for x in xs])
    gains, duty = decode(es.result.xbest)
    print("best", json.dumps({"loss": round(float(es.result.fbest), 3), "gains": {k: round(v, 2) for k, v in gains.items()},
                              "duty_factor": round(duty, 3)}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
