"""Solo-12's pace, bound and gallop at the trot's hip speeds, with and without the trunk-attitude PD.

    python examples/solo_balance.py                      # the table of docs/solo12.md "Gaits that balance"
    python examples/solo_balance.py --seeds 0,1 --blocks 1 --omega 210
    python examples/solo_balance.py --rows pace --omega 105 --values '{"knee_rest_angle": 72}' \
        --plant-settings '{"heading_gain_per_rad": 0}'    # every row at other parameters / plant settings

For each gait, hip speed and seed: ``plant.reset(seed)``, one block to walk in, then
``--blocks`` blocks of 5 strides, noiseless, at the initial parameters (a row's gains are the
gait's declared initial values unless it names others; "open loop" sets the gait setting
attitude_feedback = false; the pace's default is its double support, duty factor 0.567, and its
other rows set duty factor 0.5, the pace before that default; the gallop's PD row turns the PD on
with those rows' gains; a duty factor above 0.5 puts both pairs' feet down together for
2 (duty - 0.5) of a stride; the bound's and the gallop's duty-factor rows have the gains
examples/solo_balance_search.py found for them).
The plant is Solo-12's default, the datasheet drive. A seed walks forward when every measured block is valid and its
mean speed is >= 0.15 m/s (issue 21's target); the CoT (Eqs. 4-5, electrical-cot) is the
median over the blocks of the seeds that walk forward (a block at a few cm/s divides by its
small distance: one such block made a mean of 2870), beside the trot's at the same speed.
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np

from adaptix.runs.config import RunConfig
from adaptix.runs.resolve import resolve

FORWARD_M_S = 0.15
#: no yaw PD: the plant's heading loop steers (plugins/gaits/attitude.py)
NO_YAW = {"yaw_feedback_gain": 0.0, "yaw_rate_feedback_gain": 0.0}
PACE_GAINS = {"roll_feedback_gain": 4.0, "roll_rate_feedback_gain": 200.0,
              "pitch_feedback_gain": 3.0, "pitch_rate_feedback_gain": 60.0, **NO_YAW}
ROLL_ONLY = {"roll_feedback_gain": 3.0, "roll_rate_feedback_gain": 80.0,
             "pitch_feedback_gain": 0.0, "pitch_rate_feedback_gain": 0.0, **NO_YAW}
#: the pace without double support (duty factor 0.5), its setting before its default became the double support
#: (duty factor 0.567: all four feet down for 0.067 of a stride twice a stride, with the gains
#: examples/solo_balance_search.py found for it at 105 deg/s)
PACE_SINGLE_SUPPORT = {"duty_factor": 0.5}
#: the bound's gains chosen on the ideal drive (its default before the datasheet drive)
BOUND_IDEAL_DRIVE = {"roll_feedback_gain": 0.0, "roll_rate_feedback_gain": 0.0,
                     "pitch_feedback_gain": 0.7, "pitch_rate_feedback_gain": 30.0}
#: the bound with all four feet down for 0.18 of a stride twice a stride (duty factor 0.68), and the gains
#: examples/solo_balance_search.py found for it at 105 deg/s
DOUBLE_SUPPORT = {"duty_factor": 0.68}
DOUBLE_SUPPORT_GAINS = {"roll_feedback_gain": 3.9, "roll_rate_feedback_gain": 190.0,
                        "pitch_feedback_gain": 0.0, "pitch_rate_feedback_gain": 50.0}
#: the gallop with the PD on and a short double support (duty factor 0.544), and the gains
#: examples/solo_balance_search.py --attitude-feedback found for it at 210 deg/s
GALLOP_PD = {"attitude_feedback": True, "duty_factor": 0.544}
GALLOP_GAINS = {"roll_feedback_gain": 0.61, "roll_rate_feedback_gain": 25.05,
                "pitch_feedback_gain": 0.02, "pitch_rate_feedback_gain": 1.92}
#: (row label, gait, gait settings, parameter values in working units over the initial ones, plant settings)
ROWS = (
    ("trot", "trot", {}, {}, {}),
    ("pace open loop", "pace", {"attitude_feedback": False, **PACE_SINGLE_SUPPORT}, {}, {}),
    ("pace roll PD (3 deg/deg, 80 ms)", "pace", PACE_SINGLE_SUPPORT, ROLL_ONLY, {}),
    ("pace roll + pitch PD (4 deg/deg 200 ms, 3 deg/deg 60 ms)", "pace", PACE_SINGLE_SUPPORT, PACE_GAINS, {}),
    ("pace roll + pitch PD, heading loop capped at 0.1", "pace", PACE_SINGLE_SUPPORT, PACE_GAINS,
     {"heading_max_fraction": 0.1}),
    ("pace, duty factor 0.567, roll PD 4.11 deg/deg 182 ms, pitch PD 0.66 51.5 ms, the plant's heading loop", "pace",
     {}, NO_YAW, {}),
    ("pace, its default: the same with the yaw PD (0.3 deg/deg, 30 ms) for the heading loop", "pace", {}, {}, {}),
    ("bound open loop", "bound", {"attitude_feedback": False}, {}, {}),
    ("bound pitch PD, the ideal drive's (0.7 deg/deg, 30 ms)", "bound", {}, BOUND_IDEAL_DRIVE, {}),
    ("bound roll + pitch PD (its default)", "bound", {}, {}, {}),
    ("bound, duty factor 0.68, roll PD 3.9 deg/deg 190 ms, pitch PD 0 50 ms", "bound", DOUBLE_SUPPORT,
     DOUBLE_SUPPORT_GAINS, {}),
    ("gallop open loop", "gallop", {}, {}, {}),
    ("gallop roll + pitch PD", "gallop", {"attitude_feedback": True}, PACE_GAINS, {}),
    ("gallop, duty factor 0.544, roll PD 0.61 deg/deg 25 ms, pitch PD 0.02 deg/deg 1.9 ms", "gallop", GALLOP_PD,
     GALLOP_GAINS, {}),
)


def measure(gait: str, omega_deg_s: float, gait_settings: dict, values: dict, plant_settings: dict, seeds,
            blocks: int) -> dict:
    """Per seed: mean forward speed (m/s) over the measured blocks, or the reason a block was invalid;
    the CoT of every block of the seeds that walked forward."""
    config = RunConfig(plant="solo12", gait=gait, adapt=["stride_angle"],
                       plant_settings={"cost_noise_std": 0.0, "min_forward_velocity_m_s": None, **plant_settings},
                       gait_settings={"hip_angular_velocity_deg_s": omega_deg_s, **gait_settings})
    setup = resolve(config, build_adapter=False)
    try:
        declared = {name: value for name, value in values.items() if name in setup.all_specs}
        values_si = setup.values_si({**setup.space.initial(), **declared})
        speeds, invalid, costs = [], [], []
        for seed in seeds:
            setup.plant.reset(seed)
            seed_speeds, seed_costs = [], []
            for k in range(blocks + 1):
                record = setup.plant.run_block(setup.gait, values_si, setup.config.strides_per_block)
                if not record.valid:
                    invalid.append(record.invalid_reason)
                    seed_speeds = [math.nan]
                    break
                if k:
                    seed_speeds.append(record.mean_forward_velocity_m_s)
                    if record.mean_forward_velocity_m_s > 0:
                        seed_costs.append(setup.metric.compute(record))
            speeds.append(float(np.mean(seed_speeds)))
            if speeds[-1] >= FORWARD_M_S:
                costs.extend(seed_costs)
        return {"speeds": speeds, "invalid": invalid, "cot": float(np.median(costs)) if costs else math.nan}
    finally:
        setup.close()


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--omega", default="105,210", help="hip speeds (deg/s)")
    p.add_argument("--seeds", default="0,1,2,3,4,5,6,7,8,9")
    p.add_argument("--blocks", type=int, default=2, help="measured blocks per seed, after one to walk in")
    p.add_argument("--rows", default=None, help="rows to run: their gaits or their labels' beginnings, separated "
                                                "by ';' (default: all)")
    p.add_argument("--values", default="{}", help="parameter values (JSON, working units) over every row's; a "
                                                  "name the row's gait does not declare is skipped")
    p.add_argument("--plant-settings", default="{}", help="plant settings (JSON) over every row's")
    args = p.parse_args(argv)
    seeds = [int(s) for s in args.seeds.split(",")]
    wanted = args.rows.split(";") if args.rows is not None else None
    rows = [r for r in ROWS if wanted is None or any(r[1] == w or r[0].startswith(w) for w in wanted)]
    extra_values, extra_plant = json.loads(args.values), json.loads(args.plant_settings)
    print(f"| gait | hip speed (deg/s) | seeds >= {FORWARD_M_S} m/s | mean speed (m/s), min-max | "
          "seeds with an invalid block | "
          "median CoT (walking seeds) | CoT / trot's |")
    print("|---|---|---|---|---|---|---|")
    for omega in (float(w) for w in args.omega.split(",")):
        trot_cot = math.nan
        for label, gait, settings, values, plant_settings in rows:
            out = measure(gait, omega, settings, {**values, **extra_values}, {**plant_settings, **extra_plant}, seeds,
                          args.blocks)
            speeds = np.array(out["speeds"])
            if gait == "trot":
                trot_cot = out["cot"]
            valid = speeds[np.isfinite(speeds)]
            spread = f"{valid.mean():+.2f}, {valid.min():+.2f} to {valid.max():+.2f}" if valid.size else "-"
            ratio = out["cot"] / trot_cot if math.isfinite(out["cot"]) and math.isfinite(trot_cot) else math.nan
            reasons = "; ".join(sorted(set(r.split(":")[0] for r in out["invalid"])))
            print(f"| {label} | {omega:g} | {int((speeds >= FORWARD_M_S).sum())} of {len(seeds)} | {spread} | "
                  f"{len(out['invalid'])}{' (' + reasons + ')' if reasons else ''} | "
                  f"{out['cot']:.2f} | {ratio:.2f} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
