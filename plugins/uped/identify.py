"""Identify the simulated UPed's unknown constants from the paper's sweep results (issue 9 section 2).

    python -m adaptix_uped.identify                       # CMA-ES on the run store, resumable
    python -m adaptix_uped.identify --generations 2 --popsize 4 --workers 1
    python -m adaptix_uped.identify --executor dask --scheduler tcp://head:8786
    python -m adaptix_uped.identify --report              # the best candidate so far, per condition

The paper gives the model's structure, not its constants. This is the one place where the
paper's numbers meet the plant: the objective below compares a candidate's sweep results
with the paper's *sweep* results only (identification data), never with its online results
(Table 2's steady states and excess, Table 3: held out for validation).

Identification data
    Table 2: the optimum CoT and its location (r, P_td) in all 10 conditions; Figure 3: the
    CoT at its three local minima at 105 deg/s on flat 100 kN/m ground; Sec. 4.1.3: the forward
    speeds 0.30 / 0.44 / 0.65 m/s at 70 / 105 / 140 deg/s (taken at the paper's flat optima).

Candidate
    A point ``theta`` of ``UNKNOWNS`` (constants of robots/uped/uped.toml and the recharge lead,
    each in its plausible physical range, on the ``STRUCTURE`` of the held charge; docs/uped.md, "Identification"), passed to
    the plant as ``description_overrides`` and settings: no file is written, so any worker
    (a Dask one included) builds the same plant from the run config alone.

Measurement (reduced grid, so that this 2-core machine can finish)
    Per Table 2 condition, a sweep (``adaptix.experiments.runner.run_sweep``: the run store,
    the injected executor, resumable) over r in {r_p - 2.5, r_p, r_p + 2.5} deg and P_td in
    {lowest, P_p, P_p + 1.5, 6} x 1e5 Pa around the paper's optimum (r_p, P_p); and the 105 deg/s
    flat condition at Figure 3's three minima. Each point: reset, one 5-stride block to walk in,
    one counted block (``--duration``), noiseless CoT, the same seeds at every point.

Objective (explicit; smaller is better, 1 per term where a target of section 3 is just met)
    J = mean over the 10 conditions of [((CoT_min / CoT_p - 1) / 0.15)^2
                                         + ((r_min - r_p) / 2 deg)^2 + ((P_min - P_p) / 1e5 Pa)^2]
      + mean over Figure 3's minima of ((CoT(r, P) / CoT_fig - 1) / 0.15)^2
      + mean over the three speeds of ((V / V_p - 1) / 0.10)^2
    where (r_min, P_min) is the grid's lowest valid point; a condition with no valid point
    scores 25 in each of its terms.

Stage 2 (``--stage 2``)
    Eleven unknowns (``UNKNOWNS_STAGE2``: stage 1's eight, the lead per inverse gauge pressure,
    the piston rod's cross-section, so that the rod-side annulus follows the bore, and a trunk
    mass factor), from stage 1's best. Its Figure 3 sweep is a 5 x 6 grid through the three
    minima, and J adds two terms on it (``shape_terms``): each of Figure 3's minima should be a
    local minimum, ((CoT / lowest neighbour - 1) / 0.05)^2 when above it, and no cliffs that
    Figure 3 does not show, ((jump - 0.25) / 0.25)^2 per neighbouring pair whose relative jump
    exceeds 0.25 (mean over pairs). Stage 1 compared the CoT at the three points only, and its
    best still has the soft/rigid cliff at ~4e5 Pa.

Stage 3 (``--stage 3``)
    Stage 2's unknowns and the legs' mass factor, from stage 2's best; the cliff term counts the
    largest jump alone.

Stage 4 (``--stage 4``, the default)
    Stage 1's eight and the two mass factors, from the shipped robot (stage 1's best); the reduced
    grids are the targets' windows (r within 2 deg in 1 deg steps, P_td within 1e5 Pa in 0.5e5 Pa
    steps), and the uphill rows' levels leave J (their locations stay): docs/uped.md, "Stage 4".

Optimiser
    CMA-ES (the ``cma`` package) in coordinates scaled to [0, 1] over each unknown's range
    (log-scaled where the range spans a factor), seeded: a rerun asks for the same candidates,
    whose sweeps are already in the store, so an interrupted identification resumes where it
    stopped. The candidates and their objective go to the store as an "identify" experiment.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from adaptix.experiments.paper import FIGURE3_MINIMA, FORWARD_SPEEDS_M_S, TABLE2, Table2Row, lowest_pressure_1e5pa
from adaptix.experiments.reproduce import condition_config
from adaptix.experiments.runner import ExperimentContext, run_sweep
from adaptix.experiments.sweep import GridAxis, SweepResult
from adaptix.runs.config import RunConfig

from .settings import LEGS
from .plugin import UPedPaperConditions

R, P = "stride_angle", "touchdown_pressure"
#: every link of the four legs (uped.urdf), for the stage-3 leg mass factor
LEG_LINKS = tuple(f"{leg}_{part}" for leg in LEGS.legs for part in ("proximal", "cylinder", "rod"))


@dataclass(frozen=True)
class Unknown:
    """One constant to identify: where it lives, its plausible physical range, and why that range."""

    name: str
    section: str  # uped.toml section, or "settings" for a plant setting
    key: str
    lower: float
    upper: float
    log: bool
    why: str

    def value(self, u: float) -> float:
        """The constant at scaled coordinate u in [0, 1]."""
        u = min(max(float(u), 0.0), 1.0)
        if self.log:
            return float(math.exp(math.log(self.lower) + u * (math.log(self.upper) - math.log(self.lower))))
        return float(self.lower + u * (self.upper - self.lower))

    def coordinate(self, value: float) -> float:
        if self.log:
            return (math.log(value) - math.log(self.lower)) / (math.log(self.upper) - math.log(self.lower))
        return (value - self.lower) / (self.upper - self.lower)


UNKNOWNS = (
    Unknown("bore area", "piston", "area_m2", 0.8e-4, 3.2e-4, True,
            "10-20 mm bore: the preload (P_td - P_atm) A against a stance leg's ~54 N load decides where the legs "
            "stop being compliant"),
    Unknown("gas column L0", "piston", "chamber_length_m", 0.05, 0.20, True,
            "the 40 mm stroke plus 10-160 mm of cap, port and tubing volume as bore length"),
    Unknown("K_lin", "piston", "linear_spring_n_per_m", 100.0, 3000.0, True,
            "a return spring of 4-120 N over the 40 mm stroke"),
    Unknown("winding resistance R", "motor", "resistance_ohm", 0.3, 2.0, True,
            "24 V DC motors of 60-150 W (Maxon RE 25-40 class): the Joule share of Eq. 5"),
    Unknown("hip kp", "controller", "kp_a_per_rad", 20.0, 80.0, True,
            "26-106 N m/rad at the hip with k_t R_G = 1.32 N m/A: a stiff to a soft position loop"),
    Unknown("knee spring", "knee", "stiffness_nm_per_rad", 15.0, 120.0, True,
            "a stance leg's knee flexing 0.03-0.3 rad"),
    Unknown("recharge lead", "settings", "recharge_lead_s", 0.010, 0.060, False,
            "the cap side charged 10-60 ms before the planned touchdown (the 40 mm extension takes ~20 ms)"),
    Unknown("retraction supply", "retraction", "supply_pressure_pa", 3.0e5, 7.0e5, False,
            "a regulator on a 6-8 bar shop supply; with the held charge it sets up to which P_td a leg lands short"),
)

#: The structure the identification fits (docs/uped.md, "Who lifts the robot uphill"): the charge is
#: held retracted until the planned touchdown, so that the legs' air can do work in stance.
STRUCTURE = {"swing_valve": "retract_held"}

#: The values chosen before the identification (uped.toml and UPedSettings at commit 8b0c9b2, each line of
#: uped.toml says why): the optimiser's fixed start, so that the documented command asks for the same
#: candidates (and resumes the same stored experiment) whatever values ship now.
PRIOR = {("piston", "area_m2"): 1.5e-4, ("piston", "chamber_length_m"): 0.10,
         ("piston", "linear_spring_n_per_m"): 800.0, ("motor", "resistance_ohm"): 0.611,
         ("controller", "kp_a_per_rad"): 40.0, ("knee", "stiffness_nm_per_rad"): 40.0,
         ("settings", "recharge_lead_s"): 0.030, ("retraction", "supply_pressure_pa"): 5.0e5}


def candidate_settings(theta: Sequence[float], unknowns: Sequence[Unknown] = UNKNOWNS) -> dict:
    """The plant settings of candidate ``theta`` (scaled coordinates)."""
    overrides: dict[str, dict[str, float]] = {}
    settings: dict = {}
    rod_area_m2 = None
    for unknown, u in zip(unknowns, theta, strict=True):
        value = unknown.value(u)
        if unknown.section == "settings":
            settings[unknown.key] = value
        elif unknown.section == "mass_scale":
            settings.setdefault("mass_scale", {})[unknown.key] = value
        elif unknown.section == "mass_scale_legs":  # one factor for every link of the four legs
            settings.setdefault("mass_scale", {}).update({link: value for link in LEG_LINKS})
        elif unknown.section == "derived":
            rod_area_m2 = value  # the annulus follows the bore: set below, once the bore is known
        else:
            overrides.setdefault(unknown.section, {})[unknown.key] = value
    if rod_area_m2 is not None:
        overrides.setdefault("retraction", {})["rod_side_area_m2"] = overrides["piston"]["area_m2"] - rod_area_m2
    settings["description_overrides"] = overrides
    return {**STRUCTURE, **settings}


def condition_axes(row: Table2Row, r_offsets_deg: Sequence[float] = (-2.5, 0.0, 2.5),
                   p_offsets_1e5pa: Sequence[float] | None = None) -> list[GridAxis]:
    """The reduced grid around the paper's optimum of one condition (working units): stride angles at
    ``r_offsets_deg`` from the paper's; touchdown pressures at ``p_offsets_1e5pa`` from the paper's (none
    below the lowest of Sec. 4.1.2), or (stages 1-3) the lowest, the paper's, 1.5e5 Pa above it and 6e5 Pa."""
    rs = tuple(row.opt_r_deg + d for d in r_offsets_deg)
    lowest = lowest_pressure_1e5pa(row.omega_deg_s)
    if p_offsets_1e5pa is None:
        ps = tuple(sorted({lowest, row.opt_p_1e5pa, row.opt_p_1e5pa + 1.5, 6.0}))
    else:
        ps = tuple(sorted({max(row.opt_p_1e5pa + d, lowest) for d in p_offsets_1e5pa}))
    return [GridAxis(R, rs, "deg"), GridAxis(P, ps, "1e5 Pa")]


FIGURE3_AXES = [GridAxis(R, (15.0, 16.5, 20.75), "deg"), GridAxis(P, (2.5, 6.25), "1e5 Pa")]

#: Stage 2 (docs/uped.md, "Stage 2"): three more unknowns, and the shape of Figure 3's surface in the objective.
UNKNOWNS_STAGE2 = UNKNOWNS + (
    Unknown("lead per inverse gauge pressure", "settings", "recharge_lead_pressure_pas", 0.0, 3000.0, False,
            "0-30 ms more lead at 1e5 Pa gauge: the charge fired earlier where its net force is small"),
    Unknown("rod cross-section", "derived", "rod_area_m2", 1.3e-5, 7.9e-5, True,
            "4-10 mm piston rods (ISO 6432: 4-10 mm for 10-25 mm bores); the rod-side annulus is the bore area "
            "minus it, so the hold's force follows the bore (stage 1 kept the annulus at 1.2e-4 m^2, which with "
            "its 17.6 mm bore meant a 12.6 mm rod)"),
    Unknown("trunk mass factor", "mass_scale", "trunk", 0.8, 1.25, False,
            "the trunk's 6.4 kg (chosen: frame, valves, tubing, the tether) +-20-25%; the legs keep theirs"),
)

#: Stage 2's start: stage 1's best (what uped.toml ships since its adoption), the lead and the trunk at the
#: values chosen before, the rod at the range's 10 mm, the nearest to stage 1's annulus (1.2e-4 m^2 with its
#: bore, a 12.6 mm rod; the 6 mm rod of uped.toml's retraction comment started at J = 12.7 instead).
STAGE1_BEST = {("piston", "area_m2"): 0.000244083, ("piston", "chamber_length_m"): 0.0923417,
               ("piston", "linear_spring_n_per_m"): 456.478, ("motor", "resistance_ohm"): 0.470609,
               ("controller", "kp_a_per_rad"): 30.9599, ("knee", "stiffness_nm_per_rad"): 28.9195,
               ("settings", "recharge_lead_s"): 0.020367, ("retraction", "supply_pressure_pa"): 515647.0}
STAGE2_START = {**STAGE1_BEST, ("settings", "recharge_lead_pressure_pas"): 1200.0,
                ("derived", "rod_area_m2"): 7.9e-5, ("mass_scale", "trunk"): 1.0}

#: Stage 2's Figure 3 sweep: a 5 x 6 grid through the three minima, for the shape terms.
FIGURE3_SHAPE_AXES = [GridAxis(R, (13.0, 15.0, 16.5, 18.5, 20.75), "deg"),
                      GridAxis(P, (2.5, 3.5, 4.5, 5.25, 6.25, 7.25), "1e5 Pa")]
#: a Figure 3 minimum may sit this much above its lowest grid neighbour before it costs 1 (relative)
MINIMUM_SLACK = 0.05
#: a jump between neighbouring cells of that grid up to this (relative to the lower) is free; twice it costs 1
CLIFF_FREE = 0.25


@dataclass(frozen=True)
class Stage:
    """One identification set-up: its unknowns, its start, and whether Figure 3's shape is in the objective."""

    number: int
    unknowns: tuple[Unknown, ...]
    start: Mapping[tuple[str, str], float]
    figure3_axes: list[GridAxis]
    shape_terms: bool
    cliff: str = "mean"  # the cliff term over the grid's neighbour pairs: "mean" (stage 2) or "largest"
    r_offsets_deg: tuple[float, ...] = (-2.5, 0.0, 2.5)  # the reduced grids' stride angles about the paper's
    p_offsets_1e5pa: tuple[float, ...] | None = None  # and touchdown pressures (None: stages 1-3's four)
    uphill_levels: bool = True  # whether the +6 deg rows' optimum CoT is in the objective (their locations always)


#: Stage 3 (docs/uped.md, "Stage 3"): one more unknown, the legs' mass, and the largest cliff in the objective.
UNKNOWNS_STAGE3 = UNKNOWNS_STAGE2 + (
    Unknown("leg mass factor", "mass_scale_legs", "legs", 0.7, 1.6, False,
            "the legs' 1.15 kg each (chosen: 0.25 proximal bar, 0.45 cylinder, 0.45 rod and foot) -30 to +60%: "
            "the swing legs' inertia sets what each hip reversal costs, so where the stride angle's optimum lies"),
)

#: Stage 3's start: stage 2's best after its 12 generations (docs/identify/stage2), legs as chosen.
STAGE2_BEST = {("piston", "area_m2"): 0.00030094, ("piston", "chamber_length_m"): 0.106543,
               ("piston", "linear_spring_n_per_m"): 243.058, ("motor", "resistance_ohm"): 0.301496,
               ("controller", "kp_a_per_rad"): 21.0491, ("knee", "stiffness_nm_per_rad"): 27.5953,
               ("settings", "recharge_lead_s"): 0.0115953, ("retraction", "supply_pressure_pa"): 575151.0,
               ("settings", "recharge_lead_pressure_pas"): 532.108, ("derived", "rod_area_m2"): 4.95476e-05,
               ("mass_scale", "trunk"): 0.819569}
STAGE3_START = {**STAGE2_BEST, ("mass_scale_legs", "legs"): 1.0}

#: Stage 4 (docs/uped.md, "Stage 4"): stage 1's eight and the two mass factors, from stage 1's best (the
#: shipped robot); the uphill levels, out of this structure's reach ("Why no variant of this structure
#: climbs like the paper's robot"), leave the objective, and the reduced grids are the target's window
#: itself, r within 2 deg of the paper's in 1 deg steps and P_td within 1e5 Pa in 0.5e5 Pa steps: stages
#: 1-3's coarser grids missed the model's minima between their points (the shipped robot's 105 deg/s
#: flat minimum, 0.2070 at (14, 3.5) on the medium grid, lies between them, and the reduced grid's lowest
#: point was 9% dearer), so the fit saw levels and locations that the medium scale does not.
UNKNOWNS_STAGE4 = UNKNOWNS + (UNKNOWNS_STAGE2[-1], UNKNOWNS_STAGE3[-1])
STAGE4_START = {**STAGE1_BEST, ("mass_scale", "trunk"): 1.0, ("mass_scale_legs", "legs"): 1.0}

STAGES = {1: Stage(1, UNKNOWNS, PRIOR, FIGURE3_AXES, False),
          2: Stage(2, UNKNOWNS_STAGE2, STAGE2_START, FIGURE3_SHAPE_AXES, True),
          3: Stage(3, UNKNOWNS_STAGE3, STAGE3_START, FIGURE3_SHAPE_AXES, True, cliff="largest"),
          4: Stage(4, UNKNOWNS_STAGE4, STAGE4_START, FIGURE3_SHAPE_AXES, True, cliff="largest",
                   r_offsets_deg=(-2.0, -1.0, 0.0, 1.0, 2.0), p_offsets_1e5pa=(-1.0, -0.5, 0.0, 0.5, 1.0),
                   uphill_levels=False)}


def shape_terms(sweep: SweepResult, cliff: str = "mean") -> dict:
    """Stage 2's two terms on the Figure 3 grid: (a) each of Figure 3's minima is a local minimum,
    ((CoT / lowest 4-neighbour - 1) / MINIMUM_SLACK)^2 when above it, mean over the three; (b) no cliffs:
    mean over neighbouring cell pairs of ((|a - b| / min(a, b) - CLIFF_FREE) / CLIFF_FREE)^2 when above
    CLIFF_FREE, or (``cliff="largest"``, stage 3) that of the largest jump alone: the mean over 49 pairs
    dilutes one cliff to almost nothing (0.03 for the adopted model's 0.215 -> 0.327 step). Cells where
    the robot fell are left out (the condition terms count falls)."""
    rs, ps = sweep.axes[0].values, sweep.axes[1].values
    cost = {}
    for q in sweep.points:
        if q["mean_cost"] is not None and not q["invalid_blocks"]:
            cost[(rs.index(q["point"][R]), ps.index(q["point"][P]))] = q["mean_cost"]
    minima = []
    for r, p, _ in FIGURE3_MINIMA:
        i, j = rs.index(r), ps.index(p)
        neighbours = [cost[n] for n in ((i - 1, j), (i + 1, j), (i, j - 1), (i, j + 1)) if n in cost]
        if (i, j) not in cost or not neighbours:
            minima.append({R: r, P: p, "excess": None, "term": 25.0})
            continue
        excess = cost[(i, j)] / min(neighbours) - 1
        minima.append({R: r, P: p, "excess": excess, "term": (max(excess, 0.0) / MINIMUM_SLACK) ** 2})
    jumps = [abs(cost[a] - cost[b]) / min(cost[a], cost[b])
             for a in cost for b in ((a[0] + 1, a[1]), (a[0], a[1] + 1)) if b in cost]
    penalties = [(max(j - CLIFF_FREE, 0.0) / CLIFF_FREE) ** 2 for j in jumps]
    if not penalties:
        cliff_term = 25.0
    else:
        cliff_term = float(max(penalties) if cliff == "largest" else np.mean(penalties))
    return {"minima": minima, "minimum_term": float(np.mean([m["term"] for m in minima])),
            "largest_jump": max(jumps) if jumps else None, "cliff_term": cliff_term}



def _base_config(seed: int) -> RunConfig:
    return RunConfig.model_validate({"plant": "uped", "gait": "trot", "seed": seed, "adapt": [R, P],
                                     "plant_settings": {"cost_noise_std": 0.0}})


def _config(row: Table2Row, settings: Mapping, seed: int) -> RunConfig:
    cfg = condition_config(_base_config(seed), UPedPaperConditions(), row.slope_deg, row.omega_deg_s,
                           row.k_gnd_kn_m, blocks=1)
    return cfg.model_copy(update={"plant_settings": {**cfg.plant_settings, **settings}})


def _candidate_name(theta: Sequence[float]) -> str:
    return "identify-" + hashlib.sha256(json.dumps([repr(float(u)) for u in theta]).encode()).hexdigest()[:12]


def _grid_minimum(sweep: SweepResult) -> dict | None:
    """The lowest valid point of a sweep (no blocks that fell), or None."""
    valid = [p for p in sweep.points if p["mean_cost"] is not None and not p["invalid_blocks"]]
    if not valid:
        return None
    best = min(valid, key=lambda p: p["mean_cost"])
    return {"cost": best["mean_cost"], R: best["point"][R], P: best["point"][P],
            "velocity": best["mean_velocity_m_s"]}


def _point(sweep: SweepResult, r: float, p: float) -> dict | None:
    for q in sweep.points:
        if math.isclose(q["point"][R], r) and math.isclose(q["point"][P], p):
            return q
    return None


def measure(ctx: ExperimentContext, theta: Sequence[float], *, seed: int = 1, duration_s: float = 2.0,
            rows: Sequence[Table2Row] = TABLE2, stage: Stage | None = None) -> dict:
    """The candidate's sweeps (through ``ctx``: stored, resumable) and its residuals and objective."""
    stage = stage or STAGES[1]
    settings = candidate_settings(theta, stage.unknowns)
    name = _candidate_name(theta)
    if stage.p_offsets_1e5pa is not None:  # stage 4 on: the grid in the sweeps' names, so another grid is another sweep
        grid = json.dumps([list(stage.r_offsets_deg), list(stage.p_offsets_1e5pa)])
        name += "-g" + hashlib.sha256(grid.encode()).hexdigest()[:6]
    conditions, terms = [], []
    flat105 = None
    for row in rows:
        sweep = run_sweep(ctx, _config(row, settings, seed),
                          condition_axes(row, stage.r_offsets_deg, stage.p_offsets_1e5pa),
                          duration_s=duration_s,
                          name=f"{name}-{row.key}", label=row.key)
        best = _grid_minimum(sweep)
        at_paper = _point(sweep, row.opt_r_deg, row.opt_p_1e5pa)
        entry = {"condition": row.key, "paper": {"cost": row.opt_cost, R: row.opt_r_deg, P: row.opt_p_1e5pa},
                 "model": best, "velocity_at_paper_optimum": at_paper and at_paper["mean_velocity_m_s"]}
        if best is None:
            entry["terms"] = [25.0, 25.0, 25.0]
        else:
            level = ((best["cost"] / row.opt_cost - 1) / 0.15) ** 2 if stage.uphill_levels or row.slope_deg <= 0 else 0.0
            entry["terms"] = [level, ((best[R] - row.opt_r_deg) / 2.0) ** 2, ((best[P] - row.opt_p_1e5pa) / 1.0) ** 2]
        conditions.append(entry)
        terms.append(sum(entry["terms"]))
        if (row.slope_deg, row.omega_deg_s, row.k_gnd_kn_m) == (0, 105, 100):
            flat105 = row
    figure3, shape = [], None
    if flat105 is not None:
        sweep = run_sweep(ctx, _config(flat105, settings, seed), stage.figure3_axes, duration_s=duration_s,
                          name=f"{name}-figure3", label="figure3")
        if stage.shape_terms:
            shape = shape_terms(sweep, stage.cliff)
        for r, p, cot in FIGURE3_MINIMA:
            q = _point(sweep, r, p)
            cost = q["mean_cost"] if q and q["mean_cost"] is not None else None
            figure3.append({R: r, P: p, "paper": cot, "model": cost,
                            "term": 25.0 if cost is None else ((cost / cot - 1) / 0.15) ** 2})
    speeds = []
    for entry, row in zip(conditions, rows):
        if row.slope_deg == 0 and row.k_gnd_kn_m == 100 and row.omega_deg_s in FORWARD_SPEEDS_M_S:
            v, target = entry["velocity_at_paper_optimum"], FORWARD_SPEEDS_M_S[row.omega_deg_s]
            speeds.append({"omega_deg_s": row.omega_deg_s, "paper": target, "model": v,
                           "term": 25.0 if v is None else ((v / target - 1) / 0.10) ** 2})
    objective = float(np.mean(terms))
    if figure3:
        objective += float(np.mean([f["term"] for f in figure3]))
    if speeds:
        objective += float(np.mean([s["term"] for s in speeds]))
    if shape is not None:
        objective += shape["minimum_term"] + shape["cliff_term"]
    return {"name": name, "stage": stage.number, "theta": [float(u) for u in theta], "settings": settings,
            "objective": objective, "conditions": conditions, "figure3": figure3, "speeds": speeds,
            "shape": shape}


def _theta(values: Mapping[tuple[str, str], float], unknowns: Sequence[Unknown]) -> list[float]:
    return [min(max(u.coordinate(values[(u.section, u.key)]), 0.0), 1.0) for u in unknowns]


def prior_theta(unknowns: Sequence[Unknown] = UNKNOWNS) -> list[float]:
    """The scaled coordinates of ``PRIOR``: the optimiser's start."""
    return _theta(PRIOR, unknowns)


def current_theta(unknowns: Sequence[Unknown] = UNKNOWNS) -> list[float]:
    """The scaled coordinates of the shipped uped.toml and settings (the identified values, once adopted)."""
    from .description import load_description
    from .settings import UPedSettings

    description = load_description().model_dump()
    settings = UPedSettings().model_dump()
    values = {(u.section, u.key): settings[u.key] if u.section == "settings" else description[u.section][u.key]
              for u in unknowns}
    return _theta(values, unknowns)


def identify(ctx: ExperimentContext, *, generations: int, popsize: int, sigma: float = 0.2, seed: int = 1,
             duration_s: float = 2.0, stage: int = 1, log=print) -> dict:
    """CMA-ES over the stage's unknowns from its start (stage 1: ``UNKNOWNS`` from ``PRIOR``); returns the
    best candidate measured."""
    try:
        import cma
    except ImportError as exc:
        raise SystemExit(f"the identification needs the cma package ({exc}): pip install 'adaptix[identify]'") from None

    setup = STAGES[stage]
    x0 = _theta(setup.start, setup.unknowns)
    identity = {"unknowns": [u.__dict__ for u in setup.unknowns], "structure": STRUCTURE, "x0": x0, "sigma": sigma,
                "popsize": popsize, "duration_s": duration_s}
    if stage > 1:  # stage 1's identity is the one its stored experiment was made with
        identity.update(stage=stage, figure3_axes=[list(a.values) for a in setup.figure3_axes],
                        minimum_slack=MINIMUM_SLACK, cliff_free=CLIFF_FREE)
    if stage > 2:
        identity.update(cliff=setup.cliff)
    if stage > 3:
        identity.update(r_offsets_deg=list(setup.r_offsets_deg), uphill_levels=setup.uphill_levels,
                        p_offsets_1e5pa=list(setup.p_offsets_1e5pa or ()))
    # one experiment per set-up: a changed set of unknowns or structure starts its own, the same one resumes
    tag = hashlib.sha256(json.dumps(identity, sort_keys=True).encode()).hexdigest()[:8]
    exp_id, resumed = ctx.store.open_experiment("identify", f"uped-{tag}", identity, seed, resume=True)
    log(f"identify stage {stage}: experiment {exp_id} ({'resumed' if resumed else 'new'}), "
        f"{len(setup.unknowns)} unknowns, "
        f"popsize {popsize}, {generations} generation(s)")
    es = cma.CMAEvolutionStrategy(x0, sigma, {"popsize": popsize, "seed": seed, "bounds": [0.0, 1.0],
                                             "verbose": -9})
    history = []
    best = measure(ctx, x0, seed=seed, duration_s=duration_s, stage=setup)
    history.append({"generation": 0, "name": best["name"], "theta": best["theta"], "objective": best["objective"]})
    log(f"start: J = {best['objective']:.3f}")
    for generation in range(1, generations + 1):
        asked = es.ask()
        results = [measure(ctx, theta, seed=seed, duration_s=duration_s, stage=setup) for theta in asked]
        es.tell(asked, [r["objective"] for r in results])
        for r in results:
            history.append({"generation": generation, "name": r["name"], "theta": r["theta"],
                            "objective": r["objective"]})
            if r["objective"] < best["objective"]:
                best = r
        log(f"generation {generation}: best J this generation {min(r['objective'] for r in results):.3f}, "
            f"best so far {best['objective']:.3f}")
        ctx.store.set_statistics(exp_id, {"history": history, "best": best})
    ctx.store.set_statistics(exp_id, {"history": history, "best": best})
    ctx.store.set_status(exp_id, "complete" if generations else "running")
    return best


def targets(best: dict) -> list[str]:
    """Section 3's targets that the identification's reduced grids can measure, met or not."""
    stage = STAGES[best.get("stage", 1)]
    offsets = stage.r_offsets_deg
    pressures = ("at " + ", ".join(f"{d:+g}" for d in stage.p_offsets_1e5pa) + "e5 Pa") if stage.p_offsets_1e5pa \
        else "0.5-1.5e5 Pa apart"
    conds = [c for c in best["conditions"]]
    models = [c["model"] for c in conds]
    level = sum(1 for c, m in zip(conds, models) if m and abs(m["cost"] / c["paper"]["cost"] - 1) <= 0.15)
    where = sum(1 for c, m in zip(conds, models)
                if m and abs(m[R] - c["paper"][R]) <= 2.0 and abs(m[P] - c["paper"][P]) <= 1.0)
    speeds = sum(1 for s in best["speeds"] if s["model"] and abs(s["model"] / s["paper"] - 1) <= 0.10)
    key = {c["condition"]: m for c, m in zip(conds, models)}
    lines = [f"- optimum CoT within 15% of the paper's: {level} of {len(conds)} conditions (target: 8 of 10)",
             f"- optimum within 2 deg and 1e5 Pa of the paper's: {where} of {len(conds)} (target: 8 of 10)",
             f"- forward speed within 10% at the paper's optima: {speeds} of {len(best['speeds'])} (target: 3 of 3)"]
    by_omega = {}
    for c, m in zip(conds, models):
        if c["condition"].startswith("slope+0") and c["condition"].endswith("k100") and m:
            by_omega[float(c["condition"].split("omega")[1].split("_")[0])] = m[R]
    if len(by_omega) == 3:
        rising = by_omega[70.0] <= by_omega[105.0] <= by_omega[140.0]
        lines.append(f"- r_opt rises with omega (flat, 100 kN/m): {'yes' if rising else 'no'} "
                     f"({by_omega[70.0]:g} / {by_omega[105.0]:g} / {by_omega[140.0]:g} deg)")
    pairs = [(f"slope+0_omega{w}_k20", f"slope+0_omega{w}_k100") for w in (70, 105, 140)]
    soft = [(key.get(a), key.get(b)) for a, b in pairs]
    if all(a and b for a, b in soft):
        ok = sum(1 for a, b in soft if a[P] >= b[P])
        lines.append(f"- P_opt on 20 kN/m at least that on 100 kN/m: {ok} of 3 hip speeds")
    lines.append("- on the identification's reduced grids (r at " + ", ".join(f"{d:+g}" for d in offsets)
                 + f" deg and P_td {pressures} around the paper's optima, one counted block per point), "
                 "not the medium scale of `adaptix reproduce`")
    return lines


def report(best: dict) -> str:
    """Markdown: the identified values with their ranges, and the residual per condition."""
    lines = [f"Objective J = {best['objective']:.3f} (candidate {best['name']})", "", *targets(best), "",
             "| constant | where | identified | range |", "| --- | --- | --- | --- |"]
    for unknown, u in zip(STAGES[best.get("stage", 1)].unknowns, best["theta"], strict=True):
        lines.append(f"| {unknown.name} | `{unknown.section}.{unknown.key}` | {unknown.value(u):.4g} | "
                     f"{unknown.lower:g}-{unknown.upper:g} |")
    lines += ["", "| condition | paper CoT / r / P_td | model grid minimum CoT / r / P_td | CoT error | terms |",
              "| --- | --- | --- | --- | --- |"]
    for c in best["conditions"]:
        p, m = c["paper"], c["model"]
        model = "no valid point" if m is None else f"{m['cost']:.4f} / {m[R]:g} / {m[P]:g}"
        error = "" if m is None else f"{100 * (m['cost'] / p['cost'] - 1):+.1f}%"
        lines.append(f"| {c['condition']} | {p['cost']:.4f} / {p[R]:g} / {p[P]:g} | {model} | {error} | "
                     + " + ".join(f"{t:.2f}" for t in c["terms"]) + " |")
    lines += ["", "| Figure 3 minimum (r, P_td) | paper CoT | model CoT |", "| --- | --- | --- |"]
    for f in best["figure3"]:
        lines.append(f"| ({f[R]:g}, {f[P]:g}) | {f['paper']:.4f} | "
                     + ("fell" if f["model"] is None else f"{f['model']:.4f}") + " |")
    if best.get("shape"):
        shape = best["shape"]
        lines += ["", "Figure 3's shape (the 5 x 6 grid of stages 2-3): largest relative jump between neighbouring "
                  f"cells "
                  f"{shape['largest_jump']:.2f} (free up to {CLIFF_FREE:g}; term {shape['cliff_term']:.2f}); "
                  f"each minimum against its lowest neighbour (term {shape['minimum_term']:.2f}):", ""]
        lines += [f"- ({m[R]:g}, {m[P]:g}): " + ("fell" if m["excess"] is None else f"{100 * m['excess']:+.1f}%")
                  for m in shape["minima"]]
    lines += ["", "| omega (deg/s) | paper V (m/s) | model V at the paper's optimum |", "| --- | --- | --- |"]
    for s in best["speeds"]:
        lines.append(f"| {s['omega_deg_s']:g} | {s['paper']:.2f} | "
                     + ("fell" if s["model"] is None else f"{s['model']:.3f}") + " |")
    lines += ["", "As uped.toml / plant settings:", "", "```toml"]
    for section, values in best["settings"]["description_overrides"].items():
        lines.append(f"[{section}]")
        lines += [f"{k} = {v:.6g}" for k, v in values.items()]
    lines += [f"# plant setting: {k} = {v:.6g}" if isinstance(v, float) else f"# plant setting: {k} = {v!r}"
              for k, v in best["settings"].items() if k != "description_overrides"]
    lines.append("```")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    from adaptix.runs.execution import EXECUTOR_KINDS
    from adaptix.runs.store import DEFAULT_STORE_PATH, RunStore

    parser = argparse.ArgumentParser(prog="python -m adaptix_uped.identify", description=__doc__.splitlines()[0])
    parser.add_argument("--store", type=Path, default=DEFAULT_STORE_PATH, help="run store (SQLite file)")
    parser.add_argument("--executor", choices=EXECUTOR_KINDS, default="local")
    parser.add_argument("--workers", type=int, default=1, help="worker processes (local / local Dask)")
    parser.add_argument("--scheduler", default=None, help="Dask scheduler address")
    parser.add_argument("--generations", type=int, default=6)
    parser.add_argument("--popsize", type=int, default=6)
    parser.add_argument("--sigma", type=float, default=0.2, help="CMA step size in scaled coordinates")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--stage", type=int, choices=sorted(STAGES), default=max(STAGES),
                        help="1: the eight constants from the values chosen before (done, shipped); 2: eleven, from "
                        "stage 1's best, with Figure 3's shape in the objective; 3: twelve (the legs' mass), from "
                        "stage 2's best, with the largest cliff in the objective; 4: stage 1's eight and the two mass factors from "
                        "stage 1's best, without the uphill levels, on reduced grids that are the targets' windows "
                        "(docs/uped.md)")
    parser.add_argument("--duration", type=float, default=2.0, help="counted simulated seconds per grid point")
    parser.add_argument("--report", action="store_true", help="print the best candidate in the store and stop")
    parser.add_argument("--out", type=Path, default=None, help="also write the report (Markdown) and best (JSON) here")
    args = parser.parse_args(argv)
    if args.report and not Path(args.store).is_file():  # a report reads a store; it must not create one
        raise SystemExit(f"no run store at {args.store}")
    if args.report:
        best = None
        for e in RunStore(args.store).list_experiments():
            of_stage = e["kind"] == "identify" and e["config"].get("stage", 1) == args.stage
            stats = e["statistics"] if of_stage else None
            if stats and stats.get("best") and (best is None or stats["best"]["objective"] < best["objective"]):
                best = stats["best"]
        if best is None:
            raise SystemExit(f"no stage-{args.stage} identification in this store yet")
    else:
        from adaptix.experiments.runner import open_context
        from adaptix.runs.signals import exit_code_of_signal

        # the commands' own store + executor context: SIGTERM/SIGHUP end it like Ctrl-C, and a second
        # signal cannot cut the executor's shutdown short; the identification always resumes, and logs
        # one line per generation instead of a progress bar per sweep
        if args.executor == "serial" or (args.executor == "dask" and args.scheduler):
            args.workers = None  # serial runs in this process; a cluster has its own workers
        try:
            with open_context(args.store, args.executor, workers=args.workers, scheduler=args.scheduler,
                              resume=True) as ctx:
                best = identify(ctx, generations=args.generations, popsize=args.popsize, sigma=args.sigma,
                                seed=args.seed, duration_s=args.duration, stage=args.stage)
        except KeyboardInterrupt as exc:
            print(f"identification interrupted; every finished grid point is in {args.store}: run the same "
                  "command again to resume", file=sys.stderr)
            raise SystemExit(exit_code_of_signal(exc)) from None
    text = report(best)
    print(text)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "identify.md").write_text(text + "\n")
        (args.out / "identify-best.json").write_text(json.dumps(best, indent=1) + "\n")


if __name__ == "__main__":
    import sys

    main(sys.argv[1:])
