"""Fidelity figures of the simulated UPed (issue #3, section 5), as printed in docs/uped.md.

    python -m adaptix_uped.fidelity speeds            # V and CoT at the paper's three omegas (the paper's
                                                      # optima, then our grids' minima)
    python -m adaptix_uped.fidelity grid --omega 105  # coarse CoT grid over (r, P_td)
    python -m adaptix_uped.fidelity dt                # CoT at dt and dt/2
    python -m adaptix_uped.fidelity dt --grid --p 2,2.5,3,3.5,4,5,6,8,10   # ... over a whole grid
    python -m adaptix_uped.fidelity energy            # CoT and Eq. 5's parts at Table 2's optima (flat, +-6 deg),
                                                      # ideal vs datasheet hip drive, slope incline vs contact

``--set KEY=VALUE`` (repeatable) passes plant settings, e.g. ``--set description_path=variant.toml
--set urdf_path=variant.urdf`` to measure a variant of the robot description (docs/identify/history.md, "Calibration").

Each point: reset(seed), one 5-stride block to walk in, then ``--blocks`` 5-stride blocks
whose noiseless CoT (Eqs. 4-5) and velocity are averaged, over ``--seeds`` seeds.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence

import numpy as np

from adaptix.metrics import STANDARD_GRAVITY_M_S2, ElectricalCoT
from adaptix.records import EQ5_PARTS, eq5_part_means_w
from adaptix.runs.config import parse_set
from adaptix.sim.drive import HIP_DRIVE_DATASHEET, IDEAL_DRIVE

# (omega deg/s, r deg, P_td 1e5 Pa, paper's V m/s): Table 2's flat 100 kN/m optima
PAPER_POINTS = ((70.0, 13.5, 2.0, 0.30), (105.0, 15.0, 2.5, 0.44), (140.0, 18.0, 2.75, 0.65))
# the minima of our own coarse grids (docs/identify/history.md, "CoT grids"), beside the paper's velocity
MODEL_OPTIMA = ((70.0, 12.5, 3.0, 0.30), (105.0, 15.0, 3.0, 0.44), (140.0, 17.5, 2.5, 0.65))


def evaluate(r_deg: float, p_1e5_pa: float, omega_deg_s: float = 105.0, blocks: int = 2,
             seeds: Sequence[int] = (0,), **settings) -> dict[str, float]:
    """Mean noiseless CoT, velocity, swing-contact share, pitch range and Eq. 5's parts (all hips, W:
    ``joule_w``, ``positive_mechanical_w``, ``negative_mechanical_w``) at one point (r in deg, P_td in
    1e5 Pa: the parameters' working units)."""
    from adaptix_gaits.trot import TrotGait

    from adaptix.runs.loop import walk_block

    from .plant import UPedPlant
    from .settings import values_si

    metric = ElectricalCoT()
    gait = TrotGait({"hip_angular_velocity_deg_s": omega_deg_s})
    plant = UPedPlant({"cost_noise_std": 0.0, **settings})
    values = values_si([*plant.parameters(), *gait.parameters()], stride_angle=r_deg, touchdown_pressure=p_1e5_pa)
    cots, speeds, shares, pitch, swing_force, parts = [], [], [], [], [], []
    invalid = ""
    for seed in seeds:
        plant.reset(seed)
        # the core's one walking rule; a block the metric cannot cost (no forward progress) keeps
        # its speed and pitch for the tables, with a NaN CoT; a fall voids the point
        walked = [walk_block(plant, gait, metric, values, 5) for _ in range(blocks + 1)][1:]
        for block in walked:
            rec = block.record
            if not rec.valid:
                invalid = rec.invalid_reason
                break
            cots.append(block.noiseless_cost)
            speeds.append(rec.mean_forward_velocity_m_s)
            shares.append(rec.extras["swing_contact_share"])
            pitch.append(rec.extras["pitch_range_deg"])
            swing_force.append(rec.extras["swing_mean_normal_force_n"])
            parts.append(rec.eq5_extras())
    if invalid:
        return {"cot": math.nan, "velocity": math.nan, "swing_contact_share": math.nan, "pitch_range_deg": math.nan,
                "swing_normal_force_n": math.nan, **{f"{part}_w": math.nan for part in EQ5_PARTS},
                "invalid": invalid}
    return {"cot": float(np.mean(cots)), "velocity": float(np.mean(speeds)),
            **{f"{part}_w": w for part, w in eq5_part_means_w(parts).items()},
            "mass_kg": float(plant.model.total_mass_kg),
            "swing_contact_share": float(np.mean(shares)), "pitch_range_deg": float(np.max(pitch)),
            "swing_normal_force_n": float(np.mean(swing_force)), "invalid": ""}


def _plant_settings(pairs: Sequence[str]) -> dict[str, object]:
    """``KEY=VALUE`` pairs as plant settings, in the grammar of ``adaptix run --set`` (VALUE a TOML
    value when it parses: numbers, true/false; else kept as a string: paths)."""
    try:
        return dict(parse_set(pair, example="dt_s=0.0005") for pair in pairs)
    except ValueError as exc:
        raise SystemExit(str(exc)) from None


def _speeds(args) -> None:
    print("| omega (deg/s) | r (deg) | P_td (1e5 Pa) | V (m/s) | paper V | CoT | swing contact | swing foot N | pitch range (deg) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for omega, r, p, paper in (*PAPER_POINTS, *MODEL_OPTIMA):
        e = evaluate(r, p, omega, args.blocks, args.seeds, **args.settings)
        print(f"| {omega:.0f} | {r} | {p:g} | {e['velocity']:.3f} | {paper} | {e['cot']:.3f} | "
              f"{e['swing_contact_share']:.2f} | {e['swing_normal_force_n']:.1f} | {e['pitch_range_deg']:.1f} |", flush=True)


def _axes(args) -> tuple[list[float], list[float]]:
    """The grid's stride angles (deg) and touchdown pressures (1e5 Pa) from --r and --p."""
    return [float(x) for x in args.r.split(",")], [float(x) for x in args.p.split(",")]


def _print_table(title: str, rs: Sequence[float], ps: Sequence[float], values: np.ndarray, fmt: str) -> None:
    """A Markdown table: rows r (deg), columns P_td (1e5 Pa)."""
    print(title)
    print("| r \\ P_td | " + " | ".join(f"{p:g}e5" for p in ps) + " |")
    print("|---" * (len(ps) + 1) + "|")
    for r, row in zip(rs, values):
        print(f"| {r:g} | " + " | ".join(format(c, fmt) for c in row) + " |")


def _grid(args) -> None:
    rs, ps = _axes(args)
    table = np.full((len(rs), len(ps)), np.nan)
    share = np.full_like(table, np.nan)
    for i, r in enumerate(rs):
        for j, p in enumerate(ps):
            e = evaluate(r, p, args.omega, args.blocks, args.seeds, **args.settings)
            table[i, j], share[i, j] = e["cot"], e["swing_contact_share"]
            if e["invalid"]:
                print(f"# r={r} P={p:g}e5: invalid ({e['invalid']})", flush=True)
    _print_table(f"CoT at omega = {args.omega:g} deg/s (rows r in deg, columns P_td in 1e5 Pa)", rs, ps, table, ".3f")
    _print_table(f"swing-contact share at omega = {args.omega:g} deg/s", rs, ps, share, ".2f")
    k = np.nanargmin(table)
    i, j = np.unravel_index(k, table.shape)
    print(f"minimum {table[i, j]:.3f} at r = {rs[i]:g} deg, P_td = {ps[j]:g}e5 Pa; "
          f"swing-contact share there {share[i, j]:.2f}")


def _grid_cot(job: tuple) -> float:
    """One cell of ``dt --grid`` (a top-level function so that a process pool can run it)."""
    r, p, omega, blocks, seeds, settings = job
    return evaluate(r, p, omega, blocks, seeds, **settings)["cot"]


def _dt_grid(args, settings: dict[str, object]) -> None:
    """The whole (r, P_td) grid at dt = 1 ms and 0.5 ms: the change per cell, in %."""
    from concurrent.futures import ProcessPoolExecutor
    from multiprocessing import get_context

    rs, ps = _axes(args)
    jobs = [(r, p, args.omega, args.blocks, args.seeds, {**settings, "dt_s": dt})
            for dt in (0.001, 0.0005) for r in rs for p in ps]
    # spawn, not fork: DART and numba state must not be copied into the workers
    with ProcessPoolExecutor(args.workers, mp_context=get_context("spawn")) as pool:
        cots = np.array(list(pool.map(_grid_cot, jobs))).reshape(2, len(rs), len(ps))
    change = 100 * (cots[1] - cots[0]) / cots[0]
    _print_table(f"CoT change (%) from dt = 1 ms to 0.5 ms at omega = {args.omega:g} deg/s", rs, ps, change, "+.1f")
    worst = np.unravel_index(np.nanargmax(np.abs(change)), change.shape)
    best = [np.unravel_index(np.nanargmin(c), c.shape) for c in cots]
    print(f"within 2%: {int((np.abs(change) <= 2).sum())} of {change.size} cells; median |change| "
          f"{np.nanmedian(np.abs(change)):.2f}%; worst {change[worst]:+.1f}% at r = {rs[worst[0]]:g} deg, "
          f"P_td = {ps[worst[1]]:g}e5 Pa")
    for dt, c, (i, j) in zip((1.0, 0.5), cots, best):
        print(f"minimum at dt = {dt:g} ms: {c[i, j]:.3f} at r = {rs[i]:g} deg, P_td = {ps[j]:g}e5 Pa")


def _dt(args) -> None:
    settings = {k: v for k, v in args.settings.items() if k != "dt_s"}  # dt is what this command varies
    if args.grid:
        _dt_grid(args, settings)
        return
    for r, p in ((15.0, 4.0), (10.0, 10.0), (25.0, 2.0), (15.0, 2.5), (15.0, 3.0)):
        coarse = evaluate(r, p, args.omega, args.blocks, args.seeds, dt_s=0.001, **settings)["cot"]
        fine = evaluate(r, p, args.omega, args.blocks, args.seeds, dt_s=0.0005, **settings)["cot"]
        print(f"r = {r:g} deg, P_td = {p:g}e5 Pa: CoT {coarse:.4f} at dt = 1 ms, {fine:.4f} at 0.5 ms "
              f"({100 * (fine - coarse) / coarse:+.2f}%)", flush=True)


#: Table 2's optima where docs/uped.md's "Hip drive: where the energy goes" measures Eq. 5's parts:
#: (slope deg, omega deg/s, r deg, P_td 1e5 Pa, paper's optimum CoT), 100 kN/m
ENERGY_POINTS = ((0.0, 70.0, 13.5, 2.0, 0.2098), (0.0, 105.0, 15.0, 2.5, 0.2513), (0.0, 140.0, 18.0, 2.75, 0.2932),
                 (6.0, 105.0, 14.75, 2.5, 0.2705), (-6.0, 105.0, 15.25, 3.25, 0.2460))
#: the hip drive and slope variants of that table: (label, plant settings), on the identified model (stages 5
#: and 6: its drive, the slope in the contact); the variants swap its drive or its slope mode
ENERGY_VARIANTS = (("identified drive, slope in the contact", {}),
                   ("ideal drive, slope in the contact", IDEAL_DRIVE),
                   ("datasheet drive, slope in the contact", HIP_DRIVE_DATASHEET),
                   ("identified drive, slope as an incline", {"slope_mode": "incline"}))


def _energy(args) -> None:
    """CoT and Eq. 5's parts, each as a share of M g V like the CoT (so that the three add up to it),
    at ENERGY_POINTS for each of ENERGY_VARIANTS (a flat ground has no slope to put in the contact)."""
    print("| drive, slope | slope (deg) | omega (deg/s) | r (deg) | P_td (1e5 Pa) | paper CoT | CoT | V (m/s) "
          "| Joule / MgV | driving / MgV | braking / MgV |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for label, variant in ENERGY_VARIANTS:
        for slope, omega, r, p, paper in ENERGY_POINTS:
            if slope == 0.0 and "slope_mode" in variant:
                continue
            e = evaluate(r, p, omega, args.blocks, args.seeds, **{**args.settings, **variant, "slope_deg": slope})
            if e["invalid"]:
                print(f"| {label} | {slope:+g} | {omega:g} | {r:g} | {p:g} | {paper} | invalid: {e['invalid']} |")
                continue
            mgv = e["mass_kg"] * STANDARD_GRAVITY_M_S2 * e["velocity"]
            print(f"| {label} | {slope:+g} | {omega:g} | {r:g} | {p:g} | {paper} | {e['cot']:.3f} | "
                  f"{e['velocity']:.3f} | "
                  + " | ".join(f"{e[f'{part}_w'] / mgv:.3f}" for part in EQ5_PARTS) + " |", flush=True)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="UPed fidelity figures")
    sub = parser.add_subparsers(dest="what", required=True)
    for name, func in (("speeds", _speeds), ("grid", _grid), ("dt", _dt), ("energy", _energy)):
        p = sub.add_parser(name)
        p.add_argument("--blocks", type=int, default=2)
        p.add_argument("--seeds", type=lambda s: [int(x) for x in s.split(",")], default=[0, 1])
        p.add_argument("--omega", type=float, default=105.0)
        p.add_argument("--r", default="10,12.5,15,17.5,20,22.5,25")
        p.add_argument("--p", default="2,3,4,5,6,8,10", help="P_td values in 1e5 Pa")
        p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                       help="plant setting, e.g. description_path=variant.toml (repeatable)")
        if name == "dt":
            p.add_argument("--grid", action="store_true",
                           help="compare the whole --r x --p grid instead of the five check points")
            p.add_argument("--workers", type=int, default=2, help="processes for --grid")
        p.set_defaults(func=func)
    args = parser.parse_args(argv)
    args.settings = _plant_settings(args.set)
    args.func(args)


if __name__ == "__main__":
    import sys

    main(sys.argv[1:])
