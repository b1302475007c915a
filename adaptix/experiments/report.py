"""The reproduction's report (``adaptix reproduce``): Tables 2-3 side by side with the paper's, as CSV
and Markdown, Figures 3-6, the agreement with the paper counted against stated tolerances, and where
the simulation disagrees."""

from __future__ import annotations

import csv
import datetime as _dt
import io
import math
import os
import platform
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..hooks import PaperConditions
from ..runs.loop import steady_state_window
from ..runs.provenance import package_versions
from ..runs.runio import atomic_write_text
from .paper import FIGURE3_MINIMA, SPEED_CHANGE_EXCESS_PCT, TABLE2, TABLE3
from .stats import descend

if TYPE_CHECKING:  # the results are reproduce's, which writes its report with this module
    from .reproduce import ConditionResult, Scale, SpeedChangeResult


def _f(x, fmt=".4f") -> str:
    return "-" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, fmt)


def table2_rows(results: list[ConditionResult], paper: PaperConditions) -> list[dict]:
    R, P = paper.stride_angle, paper.touchdown_pressure
    out = []
    for res in results:
        p, opt = res.paper, res.optimum
        final = res.stats.get("windows", {}).get("final", {})
        get = lambda k, s="mean": final.get(k, {}).get(s, math.nan)  # noqa: E731
        out.append({
            "slope_deg": p.slope_deg, "omega_deg_s": p.omega_deg_s, "k_gnd_kn_m": p.k_gnd_kn_m,
            "opt_cost": opt["cost"], "opt_r_deg": opt[R], "opt_p_1e5pa": opt[P],
            "ss_cost": get("cost"), "ss_cost_std": get("cost", "std"),
            "ss_r_deg": get(R), "ss_r_std": get(R, "std"), "ss_p_1e5pa": get(P), "ss_p_std": get(P, "std"),
            "excess_pct": final.get("excess_pct", math.nan),
            "runs": res.stats.get("runs", 0), "aborted_runs": res.stats.get("aborted_runs", 0),
            **{f"paper_{k}": v for k, v in asdict(p).items() if k not in ("slope_deg", "omega_deg_s", "k_gnd_kn_m")},
        })
    return out


def table3_rows(changes: list[SpeedChangeResult], paper: PaperConditions) -> list[dict]:
    R, P = paper.stride_angle, paper.touchdown_pressure
    out = []
    for ch in changes:
        for (label, w), omega, opt in zip(ch.stats.get("windows", {}).items(), ch.omegas, ch.optima):
            paper = next(r for r in TABLE3 if r.set_name == ch.name and r.omega_deg_s == omega)
            out.append({
                "set": ch.name, "omega_deg_s": omega, "window": f"{w['first_block']}-{w['last_block']}",
                "cost": w["cost"]["mean"], "cost_std": w["cost"]["std"], "r_deg": w[R]["mean"], "r_std": w[R]["std"],
                "p_1e5pa": w[P]["mean"], "p_std": w[P]["std"], "optimum_cost": opt,
                "excess_pct": w.get("excess_pct", math.nan),
                **{f"paper_{k}": v for k, v in asdict(paper).items() if k not in ("set_name", "omega_deg_s")},
            })
    return out


def _csv(rows: list[dict]) -> str:
    if not rows:
        return ""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: (repr(v) if isinstance(v, float) and math.isfinite(v) else ("" if isinstance(v, float) else v))
                    for k, v in r.items()})
    return buf.getvalue()


#: how near counts as agreeing with the paper (issue 9 section 3): optimum CoT within 15 %, its
#: location within 2 deg and 1e5 Pa; the online runs at most the paper's excess, never over its 8.7 %
COST_TOLERANCE_PCT = 15.0
R_TOLERANCE_DEG = 2.0
P_TOLERANCE_1E5PA = 1.0
LARGEST_PAPER_EXCESS_PCT = max(row.excess_pct for row in TABLE2)


def condition_label(slope_deg: float, omega_deg_s: float, k_gnd_kn_m: float) -> str:
    """A condition in short, slope (deg) / omega (deg/s) / K_gnd (kN/m), e.g. "+6/105/100"."""
    return f"{slope_deg:+g}/{omega_deg_s:g}/{k_gnd_kn_m:g}"


def main_condition(results: list[ConditionResult]) -> ConditionResult | None:
    """Figure 3's condition (flat, 105 deg/s, 100 kN/m) among ``results``, if it was run."""
    return next((r for r in results if (r.paper.slope_deg, r.paper.omega_deg_s, r.paper.k_gnd_kn_m) == (0, 105, 100)),
                None)


def disagreements(t2: list[dict], t3: list[dict]) -> list[str]:
    """Plain statements of where our numbers depart from the paper's."""
    notes = []
    for r in t2:
        cond = f"slope {r['slope_deg']:+g} deg, omega {r['omega_deg_s']:g} deg/s, K_gnd {r['k_gnd_kn_m']:g} kN/m"
        if math.isfinite(r["opt_cost"]):
            rel = (r["opt_cost"] - r["paper_opt_cost"]) / r["paper_opt_cost"] * 100
            if abs(rel) > COST_TOLERANCE_PCT:
                notes.append(f"{cond}: our optimum CoT {r['opt_cost']:.4f} is {rel:+.0f} % from the paper's "
                             f"{r['paper_opt_cost']:.4f}.")
            if abs(r["opt_r_deg"] - r["paper_opt_r_deg"]) > R_TOLERANCE_DEG:
                notes.append(f"{cond}: our optimal stride angle {r['opt_r_deg']:g} deg differs from the paper's "
                             f"{r['paper_opt_r_deg']:g} deg by more than {R_TOLERANCE_DEG:g} deg.")
            if abs(r["opt_p_1e5pa"] - r["paper_opt_p_1e5pa"]) > P_TOLERANCE_1E5PA:
                notes.append(f"{cond}: our optimal touchdown pressure {r['opt_p_1e5pa']:g}e5 Pa differs from the "
                             f"paper's {r['paper_opt_p_1e5pa']:g}e5 Pa by more than {P_TOLERANCE_1E5PA:g}e5 Pa.")
        if math.isfinite(r["excess_pct"]) and r["excess_pct"] > max(10.0, 2 * r["paper_excess_pct"]):
            notes.append(f"{cond}: the online runs end {r['excess_pct']:.1f} % above our optimum "
                         f"(the paper: {r['paper_excess_pct']:.1f} %).")
        if r["aborted_runs"]:
            notes.append(f"{cond}: {r['aborted_runs']} online run(s) aborted after repeated falls.")
    for r in t3:
        if math.isfinite(r["excess_pct"]) and r["excess_pct"] > 10:
            notes.append(f"Table 3 {r['set']} at {r['omega_deg_s']:g} deg/s: {r['excess_pct']:.1f} % above our optimum.")
    return notes


def runs_in_optimum_valley(result: ConditionResult) -> tuple[int, int]:
    """(runs, of all complete runs) whose steady state (mean parameters over the last window)
    lies in the sweep optimum's valley: the nearest grid point descends (stats.descend) to the
    grid's optimum, not to another local minimum."""
    sweep, mc = result.sweep, result.montecarlo
    grid = sweep.valid_grid
    if not mc.complete_runs or not np.isfinite(grid).any():
        return 0, len(mc.complete_runs)
    optimum = np.unravel_index(np.nanargmin(grid), grid.shape)
    window = mc.windows()[-1]
    inside = 0
    for run in mc.complete_runs:
        start = []
        for axis in sweep.axes:
            final = float(np.mean(run["values"][axis.name][window.first - 1:window.last]))
            start.append(int(np.argmin(np.abs(np.asarray(axis.values, dtype=float) - final))))
        inside += descend(grid, tuple(start)) == tuple(int(i) for i in optimum)
    return inside, len(mc.complete_runs)


def agreement(results: list[ConditionResult], changes: list[SpeedChangeResult], paper: PaperConditions) -> list[dict]:
    """Issue 9's section 3 counted on this reproduction: one row per target with what was measured
    and whether it is met (rows whose conditions were not run are left out)."""
    R, P = paper.stride_angle, paper.touchdown_pressure
    t2 = [r for r in table2_rows(results, paper) if math.isfinite(r["opt_cost"])]
    rows = []

    def add(target: str, measured: str, met: bool):
        rows.append({"target": target, "measured": measured, "met": met})

    def cond(r):
        return condition_label(r["slope_deg"], r["omega_deg_s"], r["k_gnd_kn_m"])

    if t2:
        n, need = len(t2), math.ceil(0.8 * len(t2))
        rel = {cond(r): (r["opt_cost"] / r["paper_opt_cost"] - 1) * 100 for r in t2}
        miss = [f"{k} {v:+.0f}%" for k, v in rel.items() if abs(v) > COST_TOLERANCE_PCT]
        add(f"optimum CoT within {COST_TOLERANCE_PCT:g}% of the paper's, >= {need} of {n}",
            f"{n - len(miss)} of {n}" + (f" (misses: {', '.join(miss)})" if miss else ""), n - len(miss) >= need)
        near = [r for r in t2 if abs(r["opt_r_deg"] - r["paper_opt_r_deg"]) <= R_TOLERANCE_DEG
                and abs(r["opt_p_1e5pa"] - r["paper_opt_p_1e5pa"]) <= P_TOLERANCE_1E5PA]
        far = [f"{cond(r)} ({r['opt_r_deg']:g}, {r['opt_p_1e5pa']:g})" for r in t2 if r not in near]
        add(f"optimum within {R_TOLERANCE_DEG:g} deg and {P_TOLERANCE_1E5PA:g}e5 Pa of the paper's, >= {need} of {n}",
            f"{len(near)} of {n}" + (f" (misses: {', '.join(far)})" if far else ""), len(near) >= need)
    main = main_condition(results)
    if main is not None and main.sweep.minima:
        found = []
        for r_deg, p_1e5pa, _ in FIGURE3_MINIMA:
            hit = [m for m in main.sweep.minima if abs(m[R] - r_deg) <= R_TOLERANCE_DEG
                   and abs(m[P] - p_1e5pa) <= P_TOLERANCE_1E5PA]
            found.append(f"({r_deg:g}, {p_1e5pa:g}): " + (f"ours at ({hit[0][R]:g}, {hit[0][P]:g})" if hit else "none"))
        add("Figure 3's three local minima each matched by one of ours within the tolerances",
            "; ".join(found), all(not f.endswith("none") for f in found))
    flat = {r["omega_deg_s"]: r for r in t2 if r["slope_deg"] == 0 and r["k_gnd_kn_m"] == 100}
    if len(flat) > 1:
        r_opt = [flat[w]["opt_r_deg"] for w in sorted(flat)]
        add("r_opt rises with omega (flat, 100 kN/m)",
            " / ".join(f"{r:g}" for r in r_opt) + f" deg at {' / '.join(f'{w:g}' for w in sorted(flat))} deg/s",
            all(a < b for a, b in zip(r_opt, r_opt[1:])))
    soft = {r["omega_deg_s"]: r for r in t2 if r["slope_deg"] == 0 and r["k_gnd_kn_m"] == 20}
    pairs = [(w, soft[w]["opt_p_1e5pa"], flat[w]["opt_p_1e5pa"]) for w in sorted(soft) if w in flat]
    if pairs:
        add("P_opt on 20 kN/m at least that on 100 kN/m",
            f"{sum(s >= h for _, s, h in pairs)} of {len(pairs)} ("
            + ", ".join(f"{w:g} deg/s: {s:g} vs {h:g}" for w, s, h in pairs) + ")",
            all(s >= h for _, s, h in pairs))
    online = [r for r in t2 if math.isfinite(r["excess_pct"])]
    if online:
        n, need = len(online), math.ceil(0.8 * len(online))
        within = [r for r in online if r["excess_pct"] <= r["paper_excess_pct"]]
        add(f"online steady-state excess at most the paper's, >= {need} of {n}", f"{len(within)} of {n}",
            len(within) >= need)
        worst = max(online, key=lambda r: r["excess_pct"])
        add(f"online excess at most {LARGEST_PAPER_EXCESS_PCT:g}% in every condition",
            f"largest {worst['excess_pct']:.1f}% ({cond(worst)}); "
            f"{sum(r['excess_pct'] <= LARGEST_PAPER_EXCESS_PCT for r in online)} of {n} within",
            worst["excess_pct"] <= LARGEST_PAPER_EXCESS_PCT)
        counted = [(res, *runs_in_optimum_valley(res)) for res in results if res.montecarlo.complete_runs]
        inside, total = sum(c[1] for c in counted), sum(c[2] for c in counted)
        outside = [f"{condition_label(res.paper.slope_deg, res.paper.omega_deg_s, res.paper.k_gnd_kn_m)}: {t - i}"
                   for res, i, t in counted if i < t]
        add("no online run ending outside the optimum's valley",
            f"{inside} of {total} runs inside" + (f" (outside: {', '.join(outside)})" if outside else ""),
            inside == total)
    for ch in changes:
        final = ch.stats.get("windows", {}).get("final", {})
        if ch.name in SPEED_CHANGE_EXCESS_PCT and "excess_pct" in final:
            limit = SPEED_CHANGE_EXCESS_PCT[ch.name]
            add(f"Table 3 {ch.name} ({ch.omegas[0]:g} -> {ch.omegas[1]:g} deg/s): final excess at most {limit:g}%",
                f"{final['excess_pct']:.1f}%", final["excess_pct"] <= limit)
    return rows


def write_report(out: Path, scale: Scale, results: list[ConditionResult], changes: list[SpeedChangeResult],
                 sweeps: dict, *, wall_s: float, command: str, report: Path | None = None,
                 paper: PaperConditions) -> Path:
    from .plots import cost_bands, heatmap, optimum_trends

    R, P = paper.stride_angle, paper.touchdown_pressure

    report = Path(report) if report is not None else out / "report.md"
    report.parent.mkdir(parents=True, exist_ok=True)
    # links from the report to the figures and tables in ``out``
    rel = os.path.relpath(out.resolve(), report.parent.resolve())
    rel = "" if rel == "." else rel.replace(os.sep, "/") + "/"
    t2, t3 = table2_rows(results, paper), table3_rows(changes, paper)
    atomic_write_text(out / "table2.csv", _csv(t2))
    if t3:
        atomic_write_text(out / "table3.csv", _csv(t3))
    figures = []
    main = main_condition(results)
    if main is not None:
        trajectories = [{R: r["values"][R], P: r["values"][P]} for r in main.montecarlo.complete_runs[:10]]
        heatmap(main.sweep, out / "figure3_heatmap.png", trajectories=trajectories,
                title="Figure 3: CoT at 105 deg/s, flat 100 kN/m (online runs overlaid)")
        figures.append(("Figure 3 (with Figure 7-style online trajectories)", "figure3_heatmap.png"))
    flat = {r.paper.omega_deg_s: r for r in results if r.paper.slope_deg == 0 and r.paper.k_gnd_kn_m == 100}
    if flat:
        optimum_trends(t2, out / "figure4_optima.png")
        figures.append(("Figure 4: optimum values vs speed and ground stiffness", "figure4_optima.png"))
        series = {f"{w:g} deg/s": flat[w].montecarlo.costs() for w in sorted(flat) if flat[w].montecarlo.complete_runs}
        optima = {f"{w:g} deg/s": flat[w].optimum["cost"] for w in sorted(flat)}
        if series:
            cost_bands(series, out / "figure5_cost.png", optima=optima,
                       title="Figure 5: mean CoT of the online runs, flat 100 kN/m, +-1 std")
            figures.append(("Figure 5", "figure5_cost.png"))
    for ch in changes:
        if not ch.montecarlo.complete_runs:
            continue
        fname = f"figure6_{ch.name.replace(' ', '')}.png"
        half = ch.montecarlo.windows()[0].last + 1
        label = f"{ch.omegas[0]:g} -> {ch.omegas[1]:g} deg/s"
        cost_bands({label: ch.montecarlo.costs()}, out / fname, optima={label: ch.optima[0]},
                   optima_after={label: ch.optima[1]}, change_block=half,
                   title=f"Figure 6 ({ch.name}): speed change at block {half}")
        figures.append((f"Figure 6, {ch.name}", fname))

    lines = [
        "# Reproduction of Aboufazeli et al. (2023), Tables 2-3 and Figures 3-6",
        "",
        f"On {paper.description}, scale **{scale.name}**: {scale.runs} online runs per condition of "
        f"{scale.blocks} blocks ({scale.change_blocks} for the speed changes); sweep grid {scale.r_step_deg:g} deg x "
        f"{scale.p_step_1e5pa:g}e5 Pa, {scale.duration_s:g} s simulated per point. The paper: 50 runs of 300 "
        "blocks, a 0.25 deg x 0.25e5 Pa grid of 3-minute simulations.",
        "",
        f"- command: `{command}`" if command else "",
        f"- date: {_dt.date.today().isoformat()}; wall time {wall_s / 60:.1f} min on {platform.machine()} "
        f"({platform.python_version()}); versions: "
        + ", ".join(f"{k} {v}" for k, v in package_versions().items()),
        f"- tables as CSV: `{rel}table2.csv`, `{rel}table3.csv`",
        "",
        "## Table 2: optimum (sweep) and steady state of online learning",
        "",
        f"Steady state: the last {steady_state_window(scale.blocks)} blocks of every run"
        + (" (the last third of these short runs)" if scale.blocks < 300 else "") + ", over all runs.",
        "",
        "Each cell: **ours** / paper. Pressures in 1e5 Pa.",
        "",
        "| slope (deg) | omega (deg/s) | K_gnd (kN/m) | opt CoT | opt r (deg) | opt P_td | SS CoT | SS r (deg) "
        "| SS P_td | excess % |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in t2:
        lines.append(
            f"| {r['slope_deg']:+g} | {r['omega_deg_s']:g} | {r['k_gnd_kn_m']:g} "
            f"| **{_f(r['opt_cost'])}** / {r['paper_opt_cost']:.4f} "
            f"| **{_f(r['opt_r_deg'], 'g')}** / {r['paper_opt_r_deg']:g} "
            f"| **{_f(r['opt_p_1e5pa'], 'g')}** / {r['paper_opt_p_1e5pa']:g} "
            f"| **{_f(r['ss_cost'])} ± {_f(r['ss_cost_std'])}** / {r['paper_ss_cost']:.4f} ± {r['paper_ss_cost_std']:.4f} "
            f"| **{_f(r['ss_r_deg'], '.2f')} ± {_f(r['ss_r_std'], '.2f')}** / {r['paper_ss_r_deg']:.2f} ± {r['paper_ss_r_std']:.2f} "
            f"| **{_f(r['ss_p_1e5pa'], '.2f')} ± {_f(r['ss_p_std'], '.2f')}** / {r['paper_ss_p_1e5pa']:.2f} ± {r['paper_ss_p_std']:.2f} "
            f"| **{_f(r['excess_pct'], '.1f')}** / {r['paper_excess_pct']:.1f} |")
    if t3:
        lines += ["", "## Table 3: speed changes after half the run (the blocks before the change; the last blocks)",
                  "", "| set | omega (deg/s) | blocks | CoT | r (deg) | P_td (1e5 Pa) | excess % over our optimum |",
                  "| --- | --- | --- | --- | --- | --- | --- |"]
        for r in t3:
            lines.append(
                f"| {r['set']} | {r['omega_deg_s']:g} | {r['window']} "
                f"| **{_f(r['cost'])} ± {_f(r['cost_std'])}** / {r['paper_cost']:.4f} ± {r['paper_cost_std']:.4f} "
                f"| **{_f(r['r_deg'], '.2f')} ± {_f(r['r_std'], '.2f')}** / {r['paper_r_deg']:.2f} ± {r['paper_r_std']:.2f} "
                f"| **{_f(r['p_1e5pa'], '.2f')} ± {_f(r['p_std'], '.2f')}** / {r['paper_p_1e5pa']:.2f} ± {r['paper_p_std']:.2f} "
                f"| {_f(r['excess_pct'], '.1f')} |")
    lines += ["", "## Figures", ""]
    for title, fname in figures:
        lines += [f"### {title}", "", f"![{title}]({rel}{fname})", ""]
    for key, sweep in sorted(sweeps.items()):
        if sweep.minima:
            lines.append(f"- minima of the sweep at slope {key[0]:+g}, omega {key[1]:g}, K_gnd {key[2]:g}: "
                         + "; ".join(f"{m['cost']:.4f} at ({m[R]:g} deg, {m[P]:g}e5 Pa)" for m in sweep.minima[:4]))
    counted = agreement(results, changes, paper)
    if counted:
        lines += ["", "## Agreement with the paper, counted", "",
                  "Conditions as slope (deg) / omega (deg/s) / K_gnd (kN/m); locations as (r deg, P_td 1e5 Pa).", "",
                  "| target | measured | met |", "| --- | --- | --- |"]
        lines += [f"| {row['target']} | {row['measured']} | {'yes' if row['met'] else 'no'} |" for row in counted]
    notes = disagreements(t2, t3)
    lines += ["", "## Where our simulation disagrees with the paper", ""]
    lines += [f"- {n}" for n in notes] or [f"- no departure beyond the thresholds ({COST_TOLERANCE_PCT:g} % in optimum CoT, "
                                            f"{R_TOLERANCE_DEG:g} deg, {P_TOLERANCE_1E5PA:g}e5 Pa)."]
    explained = f"; {paper.model_notes} explains the model choices behind the differences" if paper.model_notes else ""
    lines += ["", f"The thresholds above are this report's{explained}. Nothing was tuned to make these numbers "
              "look like the paper's.", ""]
    atomic_write_text(report, "\n".join(line for line in lines if line is not None) + "\n")
    return report
