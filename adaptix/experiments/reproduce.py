"""``adaptix reproduce``: the paper's Tables 2-3 and Figures 3-6 on our simulator.

For each of Table 2's ten conditions: a grid sweep (the optimum) and a Monte
Carlo of online runs (the steady state and its excess over the optimum).
For Table 3: Monte Carlos of the two speed changes (105 -> 70 and 70 -> 105
deg/s after 300 of 600 blocks). Everything goes through the run store, so an
interrupted reproduction resumes where it stopped.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

from ..hooks import PaperConditions
from ..runs.config import RunConfig
from .montecarlo import MonteCarloResult
from .paper import SPEED_CHANGES, TABLE2, Table2Row, condition_key, learning_rates, lowest_pressure_1e5pa
from .report import write_report
from .runner import ExperimentContext, run_montecarlo, run_sweep
from .sweep import GridAxis, SweepResult


@dataclass(frozen=True)
class Refinement:
    """A finer sweep around each condition's coarse optimum (issue 17, section 4): the paper's
    0.25 deg x 0.25e5 Pa cells, each evaluated for as long as the paper's 3-minute simulations, so
    that the online excess is measured against an optimum no coarser than the paper's. The window
    spans ``half_r_deg`` and ``half_p_1e5pa`` either side of the coarse optimum (clipped to the
    parameters' bounds) and is recentred, at most ``max_moves`` times, while its best cell lies on
    an edge that is not a bound (the true optimum is then outside it)."""

    r_step_deg: float = 0.25
    p_step_1e5pa: float = 0.25
    half_r_deg: float = 1.0  # two coarse (1 deg) cells' worth: the coarse best is within half a cell
    half_p_1e5pa: float = 0.5
    duration_s: float = 180.0  # the paper's evaluation of a grid point
    max_moves: int = 3


@dataclass(frozen=True)
class Scale:
    """How big a reproduction is."""

    name: str
    runs: int  # Monte-Carlo runs per condition (the paper: 50)
    blocks: int  # blocks per online run (the paper: 300)
    change_blocks: int  # blocks per speed-change run (the paper: 600, change at the middle)
    r_step_deg: float  # sweep grid step in stride angle (the paper: 0.25)
    p_step_1e5pa: float  # sweep grid step in touchdown pressure (the paper: 0.25)
    duration_s: float  # simulated seconds per grid point (the paper: 180)
    repeats: int = 1  # restarts per grid point, averaged
    p_upper_1e5pa: float = 10.0  # the sweep grid's highest touchdown pressure (the parameter's upper bound)
    refine: Refinement | None = None  # a paper-resolution sweep around each coarse optimum


SCALES = {
    "quick": Scale("quick", runs=3, blocks=300, change_blocks=600, r_step_deg=2.5, p_step_1e5pa=2.0, duration_s=15.0),
    "medium": Scale("medium", runs=10, blocks=300, change_blocks=600, r_step_deg=1.0, p_step_1e5pa=0.5,
                    duration_s=30.0),
    # the identification's objective (python -m adaptix_uped.identify.score): medium's grid, short points, and
    # P_td to 7e5 Pa only, above every optimum and Figure 3 minimum of the paper (at most 6.25e5 Pa), so that
    # a candidate model's ten sweeps take about half an hour on two cores instead of two hours
    "identify": Scale("identify", runs=10, blocks=300, change_blocks=600, r_step_deg=1.0, p_step_1e5pa=0.5,
                      duration_s=5.0, p_upper_1e5pa=7.0),
    # the paper's Monte Carlo (50 runs) against optima at the paper's resolution: medium's coarse grid, then
    # the paper's 0.25 x 0.25 cells of 180 s around each coarse optimum. The paper's whole grid at 180 s a
    # cell would be ~1100 cells a condition, over two days on two cores; the window is 45 cells.
    "paper": Scale("paper", runs=50, blocks=300, change_blocks=600, r_step_deg=1.0, p_step_1e5pa=0.5,
                   duration_s=30.0, refine=Refinement()),
}


def paper_conditions(plant: str, registry=None) -> PaperConditions:
    """The paper-conditions mapping the plugin of ``plant`` provides (hook ``adaptix_reproductions``)."""
    from ..registry import UnknownNameError, default_registry
    from ..runs.config import ConfigError

    try:
        return (registry or default_registry()).factory("reproductions", plant)
    except UnknownNameError as exc:
        raise ConfigError(f"plant {plant!r} cannot reproduce the paper: its plugin maps no paper conditions "
                          f"onto it (hook adaptix_reproductions); plants that can: "
                          f"{', '.join(exc.available) or '(none)'}") from None


def condition_config(base: RunConfig, paper: PaperConditions, slope_deg: float, omega_deg_s: float,
                     k_gnd_kn_m: float, blocks: int) -> RunConfig:
    """The online-run config of one operating condition (learning rates of Sec. 4.1.3)."""
    c_r, c_p = learning_rates(omega_deg_s)
    r, p = paper.stride_angle, paper.touchdown_pressure
    change = paper.condition(slope_deg, omega_deg_s, k_gnd_kn_m)
    data = base.model_dump()
    data.update(
        blocks=blocks,
        plant_settings={**base.plant_settings, **change.plant_settings},
        gait_settings={**base.gait_settings, **change.gait_settings},
        parameters={**{k: v.model_dump() for k, v in base.parameters.items()},
                    r: {"initial": 12.0, "lower": 10.0, "upper": 25.0, "step": c_r},
                    p: {"initial": 4.0, "lower": lowest_pressure_1e5pa(omega_deg_s), "upper": 10.0, "step": c_p}},
        adapt=[r, p],
    )
    return RunConfig.model_validate(data)


def condition_axes(scale: Scale, paper: PaperConditions, omega_deg_s: float) -> list[GridAxis]:
    return [GridAxis.span(paper.stride_angle, 10.0, 25.0, scale.r_step_deg, "deg"),
            GridAxis.span(paper.touchdown_pressure, lowest_pressure_1e5pa(omega_deg_s), scale.p_upper_1e5pa,
                          scale.p_step_1e5pa, "1e5 Pa")]


def condition_sweep(ctx: ExperimentContext, base: RunConfig, scale: Scale, paper: PaperConditions,
                    slope_deg: float, omega_deg_s: float, k_gnd_kn_m: float, label: str | None = None) -> SweepResult:
    """One condition's grid sweep, noiseless, stored as ``reproduce-<scale>-sweep-<condition>``: the sweep
    the reproduction's optimum comes from, and (UPed's identification score) the one a model is fitted on."""
    cfg = condition_config(base, paper, slope_deg, omega_deg_s, k_gnd_kn_m, scale.blocks)
    cfg = cfg.model_copy(update={"plant_settings": {**cfg.plant_settings, "cost_noise_std": 0.0}})
    key = condition_key(slope_deg, omega_deg_s, k_gnd_kn_m)
    return run_sweep(ctx, cfg, condition_axes(scale, paper, omega_deg_s), duration_s=scale.duration_s,
                     repeats=scale.repeats, name=f"reproduce-{scale.name}-sweep-{key}", label=label or f"sweep {key}")


def refined_sweep(ctx: ExperimentContext, base: RunConfig, scale: Scale, paper: PaperConditions,
                  slope_deg: float, omega_deg_s: float, k_gnd_kn_m: float, coarse: SweepResult) -> SweepResult | None:
    """The condition's optimum at ``scale.refine``'s resolution: a window of fine cells around the coarse
    optimum, stored as ``reproduce-<scale>-refine-<condition>-<n>``; recentred on its best cell while that
    lies on an inner edge. None when the coarse sweep found no valid point."""
    refine = scale.refine
    if refine is None or coarse.optimum is None:
        return None
    cfg = condition_config(base, paper, slope_deg, omega_deg_s, k_gnd_kn_m, scale.blocks)
    cfg = cfg.model_copy(update={"plant_settings": {**cfg.plant_settings, "cost_noise_std": 0.0}})
    R, P = paper.stride_angle, paper.touchdown_pressure
    full = condition_axes(scale, paper, omega_deg_s)
    bounds = {R: (full[0].values[0], full[0].values[-1]), P: (full[1].values[0], full[1].values[-1])}
    steps = {R: (refine.half_r_deg, refine.r_step_deg), P: (refine.half_p_1e5pa, refine.p_step_1e5pa)}
    units = {R: "deg", P: "1e5 Pa"}
    centre = {R: coarse.optimum[R], P: coarse.optimum[P]}
    key = condition_key(slope_deg, omega_deg_s, k_gnd_kn_m)
    result = None
    for move in range(refine.max_moves + 1):
        axes = []
        for name in (R, P):
            half, step = steps[name]
            lo, hi = max(bounds[name][0], centre[name] - half), min(bounds[name][1], centre[name] + half)
            axes.append(GridAxis.span(name, lo, max(lo, hi), step, units[name]))
        result = run_sweep(ctx, cfg, axes, duration_s=refine.duration_s, repeats=scale.repeats,
                           name=f"reproduce-{scale.name}-refine-{key}-{move}", label=f"refine {key}")
        best = result.optimum
        if best is None:
            return None
        # recentre while the best cell is on an edge of the window that is not a bound of the grid
        outside = [a for a in axes if best[a.name] in (a.values[0], a.values[-1])
                   and best[a.name] not in bounds[a.name] and len(a.values) > 1]
        if not outside:
            break
        centre = {R: best[R], P: best[P]}
    return result


def optimum_sweep(coarse: SweepResult, refined: SweepResult | None) -> SweepResult:
    """The sweep a condition's optimum comes from: the refined window when there is one, else the coarse grid."""
    return refined if refined is not None and refined.optimum else coarse


@dataclass
class ConditionResult:
    paper: Table2Row
    sweep: SweepResult
    montecarlo: MonteCarloResult
    stats: dict = field(default_factory=dict)
    refined: SweepResult | None = None  # the paper-resolution window around the coarse optimum

    @property
    def optimum_sweep(self) -> SweepResult:
        """The sweep the optimum comes from (:func:`optimum_sweep`)."""
        return optimum_sweep(self.sweep, self.refined)

    @property
    def optimum(self) -> dict:
        sweep = self.optimum_sweep
        return sweep.optimum or {"cost": math.nan, **{a.name: math.nan for a in sweep.axes}}


@dataclass
class SpeedChangeResult:
    name: str
    omegas: tuple[float, float]
    montecarlo: MonteCarloResult
    optima: tuple[float, float]
    stats: dict = field(default_factory=dict)


def reproduce(ctx: ExperimentContext, base: RunConfig, scale: Scale, out: Path,
              conditions: list[int] | None = None, speed_changes: bool = True, command: str = "",
              report: Path | None = None, paper: PaperConditions | None = None, online: bool = True) -> Path:
    """Run the reproduction and write the report (default ``out/report.md``; figures
    and CSV tables always in ``out``). ``paper``: how the conditions map onto the
    plant (default: what the plant's plugin provides). ``online=False``: the sweeps
    alone (stored under the same names, so a later full run resumes them)."""
    paper = paper or paper_conditions(base.plant)
    start = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    rows = [TABLE2[i] for i in (conditions if conditions is not None else range(len(TABLE2)))]
    results: list[ConditionResult] = []
    sweeps: dict[tuple[float, float, float], SweepResult] = {}
    refined: dict[tuple[float, float, float], SweepResult | None] = {}
    for row in rows:
        cfg = condition_config(base, paper, row.slope_deg, row.omega_deg_s, row.k_gnd_kn_m, scale.blocks)
        cond = (row.slope_deg, row.omega_deg_s, row.k_gnd_kn_m)
        sweep = condition_sweep(ctx, base, scale, paper, *cond)
        sweeps[cond] = sweep
        refined[cond] = refined_sweep(ctx, base, scale, paper, *cond, sweep)
        result = ConditionResult(row, sweep, MonteCarloResult(cfg, {}), refined=refined[cond])
        if not online:
            results.append(result)
            continue
        optimum = result.optimum["cost"] if math.isfinite(result.optimum["cost"]) else None
        mc = run_montecarlo(ctx, cfg, scale.runs, name=f"reproduce-{scale.name}-mc-{row.key}",
                            optima={"final": optimum} if optimum else None, label=f"online {row.key}")
        results.append(ConditionResult(row, sweep, mc, mc.statistics({"final": optimum} if optimum else None),
                                       refined=refined[cond]))

    changes: list[SpeedChangeResult] = []
    if speed_changes:
        for name, (before, after) in SPEED_CHANGES.items():
            half = scale.change_blocks // 2
            cfg = condition_config(base, paper, 0.0, before, 100.0, scale.change_blocks)
            step = paper.speed(after)
            cfg = RunConfig.model_validate({**cfg.model_dump(), "schedule": [
                {"block": half + 1, "plant_settings": step.plant_settings, "gait_settings": step.gait_settings}]})
            optima = []
            for omega in (before, after):
                key = (0.0, omega, 100.0)
                if key not in sweeps:
                    sweeps[key] = condition_sweep(ctx, base, scale, paper, *key, label=f"sweep omega {omega:g}")
                    refined[key] = refined_sweep(ctx, base, scale, paper, *key, sweeps[key])
                best = optimum_sweep(sweeps[key], refined.get(key)).optimum
                optima.append(best["cost"] if best else math.nan)
            windows = MonteCarloResult(cfg, {}).windows()
            named = {windows[0].label: optima[0], "final": optima[1]}
            mc = run_montecarlo(ctx, cfg, scale.runs, name=f"reproduce-{scale.name}-speed-{name.replace(' ', '')}",
                                optima=named, label=f"speed change {name}")
            changes.append(SpeedChangeResult(name, (before, after), mc, tuple(optima), mc.statistics(named)))

    wall_s = time.perf_counter() - start
    return write_report(out, scale, results, changes, sweeps, wall_s=wall_s, command=command, report=report,
                        paper=paper, refined={k: v for k, v in refined.items() if v is not None})
