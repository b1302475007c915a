"""The reproduction's report (``adaptix reproduce``): Tables 2-3 side by side with the paper's, as CSV
and Markdown, Figures 3-6, the agreement with the paper counted against issue 17's targets, and where
the simulation disagrees by the same thresholds."""

from __future__ import annotations

import csv
import datetime as _dt
import io
import math
import os
import platform
from dataclasses import asdict, dataclass
from fractions import Fraction
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..hooks import PaperConditions
from ..runs.loop import steady_state_window
from ..runs.provenance import package_versions
from ..runs.runio import atomic_write_text
from .paper import FIGURE3_MINIMA, FORWARD_SPEEDS_M_S, SPEED_CHANGE_EXCESS_PCT, TABLE2, TABLE3
from .stats import descend, excess_pct

if TYPE_CHECKING:  # the results are reproduce's, which writes its report with this module
    from .reproduce import ConditionResult, Scale, SpeedChangeResult
    from .sweep import SweepResult


def _f(x, fmt=".4f") -> str:
    return "-" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, fmt)


def _pm(half_width: float) -> str:
    """`` ± h`` for a finite interval half-width, else nothing."""
    return f" ± {half_width:.1f}" if half_width is not None and math.isfinite(half_width) else ""


@dataclass(frozen=True)
class Targets:
    """Issue 17's targets on the final model ("Targets, on the final model"): the one set of thresholds
    that both the counted table (:func:`agreement`) and the notes on disagreements (:func:`disagreements`)
    use. A share is of the conditions (or speeds) that were run: 8 of 10 is ``Fraction(8, 10)``."""

    cost_pct: float = 15.0  # optimum CoT within this many % of the paper's ...
    cost_share: Fraction = Fraction(8, 10)  # ... in at least this share of the conditions
    close_cost_pct: float = 10.0  # and within this many % ...
    close_cost_share: Fraction = Fraction(6, 10)  # ... in at least this share
    location_r_deg: float = 1.0  # the optimum's stride angle within this many deg of the paper's
    location_p_1e5pa: float = 0.5  # and its P_td within this (the paper's P_opt spans only 2-3.5e5 Pa) ...
    location_share: Fraction = Fraction(8, 10)  # ... in at least this share
    uphill_factor: float = 2.0  # +6 deg raises the optimum CoT by the paper's increment within this factor ...
    uphill_omegas_deg_s: tuple[float, ...] = (105.0, 140.0)  # ... at these hip speeds
    soft_share: Fraction = Fraction(2, 3)  # P_opt on 20 kN/m strictly above that on 100 kN/m at this share of speeds
    figure3_r_deg: float = 2.0  # each of Figure 3's minima matched by one of ours within this many deg
    figure3_p_1e5pa: float = 1.0  # and this many 1e5 Pa
    speed_pct: float = 5.0  # forward speed at the optimum within this many % of Sec. 4.1.3's, at every speed
    excess_share: Fraction = Fraction(8, 10)  # online excess at most the paper's in at least this share ...
    largest_excess_pct: float = max(row.excess_pct for row in TABLE2)  # ... and at most this (8.7 %) in all
    speed_change_excess_pct: tuple[tuple[str, float], ...] = tuple(SPEED_CHANGE_EXCESS_PCT.items())  # Table 3

    def needed(self, share: Fraction, n: int) -> int:
        """How many of ``n`` a share asks for (8 of 10; 2 of 3)."""
        return math.ceil(share * n)


TARGETS = Targets()

#: the paper's printed excess (Table 2's last column) is checked against the one its own SS and optimum
#: CoT give; a difference larger than this (percentage points) is noted beside it
PAPER_EXCESS_CHECK_POINTS = 0.5

#: which results a model of the paper's robot is fitted to (issue 17 section 2) and which stay held out
IDENTIFICATION_DATA = "Table 2's optima (opt CoT, opt r, opt P_td), the forward speed at them, and Figure 3's minima"
HELD_OUT_DATA = "Table 2's online steady states (SS CoT, SS r, SS P_td) and excess, and Table 3"

STIFF_KN_M, SOFT_KN_M, UPHILL_DEG = 100.0, 20.0, 6.0  # Table 2: its stiff and soft ground (kN/m), its incline (deg)


def optimum_speed_m_s(sweep: SweepResult) -> float:
    """Mean forward speed (m/s) of the sweep point at the sweep's optimum (NaN if unknown)."""
    opt = sweep.optimum
    if opt is None:
        return math.nan
    for point in sweep.points:
        if all(point["point"][a.name] == opt[a.name] for a in sweep.axes):
            v = point.get("mean_velocity_m_s")
            return math.nan if v is None else float(v)
    return math.nan


def paper_speed_m_s(slope_deg: float, omega_deg_s: float, k_gnd_kn_m: float) -> float:
    """Sec. 4.1.3's forward speed (m/s), given for flat 100 kN/m ground only (NaN elsewhere)."""
    return FORWARD_SPEEDS_M_S.get(omega_deg_s, math.nan) if (slope_deg, k_gnd_kn_m) == (0, STIFF_KN_M) else math.nan


def table2_rows(results: list[ConditionResult], paper: PaperConditions) -> list[dict]:
    """Table 2 ours beside the paper's, one dict per condition; ``paper_excess_from_costs_pct`` is the
    excess that the paper's own SS and optimum CoT give (against its printed ``paper_excess_pct``)."""
    R, P = paper.stride_angle, paper.touchdown_pressure
    out = []
    for res in results:
        p, opt = res.paper, res.optimum
        final = res.stats.get("windows", {}).get("final", {})
        get = lambda k, s="mean": final.get(k, {}).get(s, math.nan)  # noqa: E731
        out.append({
            "slope_deg": p.slope_deg, "omega_deg_s": p.omega_deg_s, "k_gnd_kn_m": p.k_gnd_kn_m,
            "opt_cost": opt["cost"], "opt_r_deg": opt[R], "opt_p_1e5pa": opt[P],
            "opt_speed_m_s": optimum_speed_m_s(res.optimum_sweep),
            "ss_cost": get("cost"), "ss_cost_std": get("cost", "std"),
            "ss_r_deg": get(R), "ss_r_std": get(R, "std"), "ss_p_1e5pa": get(P), "ss_p_std": get(P, "std"),
            "excess_pct": final.get("excess_pct", math.nan),
            "excess_ci95_pct": final.get("excess_ci95_pct", math.nan),
            "optimum_from": "refined" if res.optimum_sweep is not res.sweep else "grid",
            "runs": res.stats.get("runs", 0), "aborted_runs": res.stats.get("aborted_runs", 0),
            **{f"paper_{k}": v for k, v in asdict(p).items() if k not in ("slope_deg", "omega_deg_s", "k_gnd_kn_m")},
            "paper_speed_m_s": paper_speed_m_s(p.slope_deg, p.omega_deg_s, p.k_gnd_kn_m),
            "paper_excess_from_costs_pct": excess_pct(p.ss_cost, p.opt_cost),
        })
    return out


def paper_excess_notes(t2: list[dict]) -> dict[tuple, str]:
    """{(slope, omega, K_gnd): note} where the paper's printed excess differs by more than
    PAPER_EXCESS_CHECK_POINTS from the one its own SS and optimum CoT give (+6/140/100: 4.9 vs 4.0 %)."""
    notes = {}
    for r in t2:
        own = r["paper_excess_from_costs_pct"]
        if abs(own - r["paper_excess_pct"]) > PAPER_EXCESS_CHECK_POINTS:
            notes[(r["slope_deg"], r["omega_deg_s"], r["k_gnd_kn_m"])] = (
                f"{condition_label(r['slope_deg'], r['omega_deg_s'], r['k_gnd_kn_m'])}: the paper prints an excess of "
                f"{r['paper_excess_pct']:g} %, but its own SS and optimum CoT give {own:.1f} % "
                f"(({r['paper_ss_cost']:g} - {r['paper_opt_cost']:g}) / {r['paper_opt_cost']:g}); "
                "the counted table compares with the printed value.")
    return notes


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
                "excess_pct": w.get("excess_pct", math.nan), "excess_ci95_pct": w.get("excess_ci95_pct", math.nan),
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
        # repr of a plain float: numpy scalars (the grid's values) would print as np.float64(...)
        w.writerow({k: (repr(float(v)) if math.isfinite(v) else "") if isinstance(v, float) else v
                    for k, v in r.items()})
    return buf.getvalue()


def condition_label(slope_deg: float, omega_deg_s: float, k_gnd_kn_m: float) -> str:
    """A condition in short, slope (deg) / omega (deg/s) / K_gnd (kN/m), e.g. "+6/105/100"."""
    return f"{slope_deg:+g}/{omega_deg_s:g}/{k_gnd_kn_m:g}"


def main_condition(results: list[ConditionResult]) -> ConditionResult | None:
    """Figure 3's condition (flat, 105 deg/s, 100 kN/m) among ``results``, if it was run."""
    return next((r for r in results
                 if (r.paper.slope_deg, r.paper.omega_deg_s, r.paper.k_gnd_kn_m) == (0, 105, STIFF_KN_M)), None)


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


def _label(r: dict) -> str:
    return condition_label(r["slope_deg"], r["omega_deg_s"], r["k_gnd_kn_m"])


def _misses(items: list[str]) -> str:
    return f" (misses: {', '.join(items)})" if items else ""


def agreement(results: list[ConditionResult], changes: list[SpeedChangeResult], paper: PaperConditions,
              targets: Targets = TARGETS) -> list[dict]:
    """Issue 17's targets on the final model counted on this reproduction: one row per target with what
    was measured, whether it is met, whether it is on identification or held-out data (``data``), and
    ``notes``, a plain statement of each departure beyond the target's thresholds (what
    :func:`disagreements` lists). Rows whose conditions were not run are left out."""
    R, P = paper.stride_angle, paper.touchdown_pressure
    t = targets
    t2 = [r for r in table2_rows(results, paper) if math.isfinite(r["opt_cost"])]
    rows = []

    def add(target: str, measured: str, met: bool, notes: list[str], data: str = "identification"):
        rows.append({"target": target, "measured": measured, "met": met, "data": data, "notes": notes})

    if t2:
        n = len(t2)
        rel = {_label(r): (r["opt_cost"] / r["paper_opt_cost"] - 1) * 100 for r in t2}
        what = {_label(r): f"our optimum CoT {r['opt_cost']:.4f} is {rel[_label(r)]:+.0f} % from the paper's "
                           f"{r['paper_opt_cost']:.4f}" for r in t2}
        far = [k for k, v in rel.items() if abs(v) > t.cost_pct]
        need = t.needed(t.cost_share, n)
        add(f"optimum CoT within {t.cost_pct:g}% of the paper's, >= {need} of {n}",
            f"{n - len(far)} of {n}" + _misses([f"{k} {rel[k]:+.0f}%" for k in far]), n - len(far) >= need,
            [f"{k}: {what[k]}, beyond {t.cost_pct:g} %." for k in far])
        off = [k for k, v in rel.items() if abs(v) > t.close_cost_pct]
        need = t.needed(t.close_cost_share, n)
        add(f"optimum CoT within {t.close_cost_pct:g}% of the paper's, >= {need} of {n}",
            f"{n - len(off)} of {n}" + _misses([f"{k} {rel[k]:+.0f}%" for k in off]), n - len(off) >= need,
            [f"{k}: {what[k]}, beyond {t.close_cost_pct:g} % (within {t.cost_pct:g} %)." for k in off if k not in far])
        away = [r for r in t2 if abs(r["opt_r_deg"] - r["paper_opt_r_deg"]) > t.location_r_deg
                or abs(r["opt_p_1e5pa"] - r["paper_opt_p_1e5pa"]) > t.location_p_1e5pa]
        need = t.needed(t.location_share, n)
        add(f"optimum within {t.location_r_deg:g} deg and {t.location_p_1e5pa:g}e5 Pa of the paper's, >= {need} of {n}",
            f"{n - len(away)} of {n}"
            + _misses([f"{_label(r)} ({r['opt_r_deg']:g}, {r['opt_p_1e5pa']:g})" for r in away]),
            n - len(away) >= need,
            [f"{_label(r)}: our optimum at ({r['opt_r_deg']:g} deg, {r['opt_p_1e5pa']:g}e5 Pa) is not within "
             f"{t.location_r_deg:g} deg and {t.location_p_1e5pa:g}e5 Pa of the paper's ({r['paper_opt_r_deg']:g} deg, "
             f"{r['paper_opt_p_1e5pa']:g}e5 Pa)." for r in away])
    flat = {r["omega_deg_s"]: r for r in t2 if r["slope_deg"] == 0 and r["k_gnd_kn_m"] == STIFF_KN_M}
    omegas = sorted(flat)
    at_omegas = f" at {' / '.join(f'{w:g}' for w in omegas)} deg/s"
    if len(flat) > 1:
        cost = [flat[w]["opt_cost"] for w in omegas]
        rises = all(a < b for a, b in zip(cost, cost[1:]))
        measured = " / ".join(f"{c:.3f}" for c in cost) + at_omegas
        theirs = " / ".join(f"{flat[w]['paper_opt_cost']:.3f}" for w in omegas)
        add("optimum CoT rises with omega (flat, 100 kN/m)", f"{measured} (the paper: {theirs})", rises,
            [] if rises else [f"The flat (100 kN/m) optimum CoT does not rise with the hip speed: {measured} "
                              f"(the paper's: {theirs})."])
        r_opt = [flat[w]["opt_r_deg"] for w in omegas]
        rises = all(a < b for a, b in zip(r_opt, r_opt[1:]))
        measured = " / ".join(f"{r:g}" for r in r_opt) + " deg" + at_omegas
        add("r_opt rises with omega (flat, 100 kN/m)", measured, rises,
            [] if rises else [f"The flat (100 kN/m) optimal stride angle does not rise with the hip speed: "
                              f"{measured}."])
    uphill = {r["omega_deg_s"]: r for r in t2 if r["slope_deg"] == UPHILL_DEG and r["k_gnd_kn_m"] == STIFF_KN_M}
    pairs = [(w, uphill[w]["opt_cost"] - flat[w]["opt_cost"], uphill[w]["paper_opt_cost"] - flat[w]["paper_opt_cost"])
             for w in t.uphill_omegas_deg_s if w in uphill and w in flat]
    if pairs:
        ratio = {w: ours / theirs for w, ours, theirs in pairs}
        within = [w for w, _, _ in pairs if 1 / t.uphill_factor <= ratio[w] <= t.uphill_factor]
        add(f"+{UPHILL_DEG:g} deg raises the optimum CoT by the paper's increment within a factor {t.uphill_factor:g}, "
            f"at {' and '.join(f'{w:g}' for w, _, _ in pairs)} deg/s",
            ", ".join(f"{w:g} deg/s: {ours:+.3f} vs {theirs:+.3f} (x{ratio[w]:.1f})" for w, ours, theirs in pairs),
            len(within) == len(pairs),
            [f"At {w:g} deg/s, +{UPHILL_DEG:g} deg raises our optimum CoT by {ours:+.3f}, {ratio[w]:.1f} times the "
             f"paper's {theirs:+.3f} (not within a factor {t.uphill_factor:g})." for w, ours, theirs in pairs
             if w not in within])
    soft = {r["omega_deg_s"]: r for r in t2 if r["slope_deg"] == 0 and r["k_gnd_kn_m"] == SOFT_KN_M}
    pairs = [(w, soft[w]["opt_p_1e5pa"], flat[w]["opt_p_1e5pa"], soft[w]["paper_opt_p_1e5pa"],
              flat[w]["paper_opt_p_1e5pa"]) for w in sorted(soft) if w in flat]
    if pairs:
        higher = [w for w, s, h, _, _ in pairs if s > h]  # strictly: a tie is no pass
        need = t.needed(t.soft_share, len(pairs))
        add(f"P_opt on {SOFT_KN_M:g} kN/m strictly higher than on {STIFF_KN_M:g} kN/m, "
            f">= {need} of {len(pairs)} speeds",
            f"{len(higher)} of {len(pairs)} ("
            + ", ".join(f"{w:g} deg/s: {s:g} vs {h:g}" for w, s, h, _, _ in pairs) + ")",
            len(higher) >= need,
            [f"At {w:g} deg/s our P_opt on {SOFT_KN_M:g} kN/m ({s:g}e5 Pa) is not higher than on {STIFF_KN_M:g} kN/m "
             f"({h:g}e5 Pa); the paper's: {ps:g} vs {ph:g}e5 Pa." for w, s, h, ps, ph in pairs if w not in higher])
    main = main_condition(results)
    if main is not None and main.sweep.minima:
        found, notes = [], []

        def distance(m, r_deg, p_1e5pa):  # in units of the tolerances
            return max(abs(m[R] - r_deg) / t.figure3_r_deg, abs(m[P] - p_1e5pa) / t.figure3_p_1e5pa)

        for r_deg, p_1e5pa, cost in FIGURE3_MINIMA:
            nearest = min(main.sweep.minima, key=lambda m: distance(m, r_deg, p_1e5pa))
            if distance(nearest, r_deg, p_1e5pa) <= 1:
                found.append(f"({r_deg:g}, {p_1e5pa:g}): ours at ({nearest[R]:g}, {nearest[P]:g})")
            else:
                found.append(f"({r_deg:g}, {p_1e5pa:g}): none")
                notes.append(f"Figure 3's local minimum at ({r_deg:g} deg, {p_1e5pa:g}e5 Pa; CoT {cost:.4f}) has "
                             f"none of ours within {t.figure3_r_deg:g} deg and {t.figure3_p_1e5pa:g}e5 Pa; our "
                             f"nearest is at ({nearest[R]:g} deg, {nearest[P]:g}e5 Pa; CoT {nearest['cost']:.4f}).")
        add(f"Figure 3's three local minima each matched by one of ours within {t.figure3_r_deg:g} deg and "
            f"{t.figure3_p_1e5pa:g}e5 Pa", "; ".join(found), not notes, notes)
    speeds = sorted((r for r in t2 if math.isfinite(r["paper_speed_m_s"]) and math.isfinite(r["opt_speed_m_s"])),
                    key=lambda r: r["omega_deg_s"])
    if speeds:
        rel = {r["omega_deg_s"]: (r["opt_speed_m_s"] / r["paper_speed_m_s"] - 1) * 100 for r in speeds}
        off = [r for r in speeds if abs(rel[r["omega_deg_s"]]) > t.speed_pct]
        add(f"forward speed at the optimum within {t.speed_pct:g}% of Sec. 4.1.3's at every speed (flat, 100 kN/m)",
            ", ".join(f"{r['omega_deg_s']:g} deg/s: {r['opt_speed_m_s']:.3f} vs {r['paper_speed_m_s']:.2f} m/s "
                      f"({rel[r['omega_deg_s']]:+.0f}%)" for r in speeds), not off,
            [f"At {r['omega_deg_s']:g} deg/s (flat, 100 kN/m) our forward speed at the optimum, "
             f"{r['opt_speed_m_s']:.3f} m/s, is {rel[r['omega_deg_s']]:+.0f} % from the paper's "
             f"{r['paper_speed_m_s']:.2f} m/s, beyond {t.speed_pct:g} %."
             for r in off])
    online = [r for r in t2 if math.isfinite(r["excess_pct"])]
    if online:
        n, need = len(online), t.needed(t.excess_share, len(online))
        above = [r for r in online if r["excess_pct"] > r["paper_excess_pct"]]
        add(f"online steady-state excess at most the paper's, >= {need} of {n}", f"{n - len(above)} of {n}"
            + _misses([f"{_label(r)} {r['excess_pct']:.1f}% vs {r['paper_excess_pct']:g}%" for r in above]),
            n - len(above) >= need,
            [f"{_label(r)}: the online runs end {r['excess_pct']:.1f} % above our optimum, more than the paper's "
             f"{r['paper_excess_pct']:g} %" + (f" and beyond {t.largest_excess_pct:g} %" if r["excess_pct"] >
                                                t.largest_excess_pct else "") + "." for r in above], "held out")
        worst = max(online, key=lambda r: r["excess_pct"])
        add(f"online excess at most {t.largest_excess_pct:g}% in every condition",
            f"largest {worst['excess_pct']:.1f}% ({_label(worst)}); "
            f"{sum(r['excess_pct'] <= t.largest_excess_pct for r in online)} of {n} within",
            worst["excess_pct"] <= t.largest_excess_pct, [], "held out")
        counted = [(res, *runs_in_optimum_valley(res)) for res in results if res.montecarlo.complete_runs]
        inside, total = sum(c[1] for c in counted), sum(c[2] for c in counted)
        outside = [(condition_label(res.paper.slope_deg, res.paper.omega_deg_s, res.paper.k_gnd_kn_m), i, n_runs)
                   for res, i, n_runs in counted if i < n_runs]
        if total:
            add("no online run ending outside the optimum's valley",
                f"{inside} of {total} runs inside"
                + (f" (outside: {', '.join(f'{k}: {n_runs - i}' for k, i, n_runs in outside)})" if outside else ""),
                inside == total,
                [f"{k}: {n_runs - i} of {n_runs} online runs end outside our optimum's valley."
                 for k, i, n_runs in outside],
                "held out")
    limits = dict(t.speed_change_excess_pct)
    for ch in changes:
        final = ch.stats.get("windows", {}).get("final", {})
        if ch.name in limits and "excess_pct" in final:
            limit, what = limits[ch.name], f"Table 3 {ch.name} ({ch.omegas[0]:g} -> {ch.omegas[1]:g} deg/s)"
            met = final["excess_pct"] <= limit
            add(f"{what}: final excess at most {limit:g}%", f"{final['excess_pct']:.1f}%", met,
                [] if met else [f"{what}: the runs end {final['excess_pct']:.1f} % above our optimum after the change, "
                                f"beyond the paper's {limit:g} %."], "held out")
    return rows


def disagreements(results: list[ConditionResult], changes: list[SpeedChangeResult], paper: PaperConditions,
                  targets: Targets = TARGETS) -> list[str]:
    """Plain statements of where our numbers depart from the paper's: every departure beyond the thresholds
    of :func:`agreement`'s targets (the same ``targets``), then the online runs that aborted."""
    notes = [note for row in agreement(results, changes, paper, targets) for note in row["notes"]]
    for r in table2_rows(results, paper):
        if r["aborted_runs"]:
            notes.append(f"{_label(r)}: {r['aborted_runs']} online run(s) aborted after repeated falls.")
    return notes


def _fitted(paper: PaperConditions) -> str:
    return "the model's constants were fitted to them" + (f" ({paper.model_notes})" if paper.model_notes else "")


def write_report(out: Path, scale: Scale, results: list[ConditionResult], changes: list[SpeedChangeResult],
                 sweeps: dict, *, wall_s: float, command: str, report: Path | None = None,
                 paper: PaperConditions, refined: dict | None = None) -> Path:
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
        f"{scale.p_step_1e5pa:g}e5 Pa, {scale.duration_s:g} s simulated per point"
        + (f", each optimum refined on {scale.refine.r_step_deg:g} deg x {scale.refine.p_step_1e5pa:g}e5 Pa cells of "
           f"{scale.refine.duration_s:g} s within {scale.refine.half_r_deg:g} deg and {scale.refine.half_p_1e5pa:g}e5 Pa "
           "of it (recentred while its best cell lay on an inner edge)" if scale.refine else "")
        + ". The paper: 50 runs of 300 blocks, a 0.25 deg x 0.25e5 Pa grid of 3-minute simulations.",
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
        "Each cell: **ours** / paper. Pressures in 1e5 Pa; speed: the mean forward speed at the optimum (the "
        "paper's from Sec. 4.1.3, given for flat 100 kN/m ground only).",
        "",
        "| slope (deg) | omega (deg/s) | K_gnd (kN/m) | opt CoT | opt r (deg) | opt P_td | speed (m/s) | SS CoT "
        "| SS r (deg) | SS P_td | excess % (95% interval) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    paper_notes = paper_excess_notes(t2)
    marks = {key: f" ({chr(ord('a') + i)})" for i, key in enumerate(paper_notes)}
    for r in t2:
        mark = marks.get((r["slope_deg"], r["omega_deg_s"], r["k_gnd_kn_m"]), "")
        lines.append(
            f"| {r['slope_deg']:+g} | {r['omega_deg_s']:g} | {r['k_gnd_kn_m']:g} "
            f"| **{_f(r['opt_cost'])}** / {r['paper_opt_cost']:.4f} "
            f"| **{_f(r['opt_r_deg'], 'g')}** / {r['paper_opt_r_deg']:g} "
            f"| **{_f(r['opt_p_1e5pa'], 'g')}** / {r['paper_opt_p_1e5pa']:g} "
            f"| **{_f(r['opt_speed_m_s'], '.3f')}** / {_f(r['paper_speed_m_s'], '.2f')} "
            f"| **{_f(r['ss_cost'])} ± {_f(r['ss_cost_std'])}** / {r['paper_ss_cost']:.4f} ± {r['paper_ss_cost_std']:.4f} "
            f"| **{_f(r['ss_r_deg'], '.2f')} ± {_f(r['ss_r_std'], '.2f')}** / {r['paper_ss_r_deg']:.2f} ± {r['paper_ss_r_std']:.2f} "
            f"| **{_f(r['ss_p_1e5pa'], '.2f')} ± {_f(r['ss_p_std'], '.2f')}** / {r['paper_ss_p_1e5pa']:.2f} ± {r['paper_ss_p_std']:.2f} "
            f"| **{_f(r['excess_pct'], '.1f')}**{_pm(r['excess_ci95_pct'])} / {r['paper_excess_pct']:.1f}{mark} |")
    lines += ["", f"Identification data (opt CoT, opt r, opt P_td, speed): {_fitted(paper)}. Held out (SS CoT, "
              "SS r, SS P_td, excess %): never used in fitting."]
    lines += [""] + [f"{marks[key].strip()} {note}" for key, note in paper_notes.items()]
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
                f"| {_f(r['excess_pct'], '.1f')}{_pm(r['excess_ci95_pct'])} |")
    lines += ["", "## Figures", ""]
    for title, fname in figures:
        lines += [f"### {title}", "", f"![{title}]({rel}{fname})", ""]
    for key, sweep in sorted((refined or {}).items()):
        if sweep.optimum:
            o = sweep.optimum
            lines.append(f"- refined optimum at slope {key[0]:+g}, omega {key[1]:g}, K_gnd {key[2]:g}: "
                         f"{o['cost']:.4f} at ({o[R]:g} deg, {o[P]:g}e5 Pa), over {sweep.valid_points} cells")
    for key, sweep in sorted(sweeps.items()):
        if sweep.minima:
            lines.append(f"- minima of the sweep at slope {key[0]:+g}, omega {key[1]:g}, K_gnd {key[2]:g}: "
                         + "; ".join(f"{m['cost']:.4f} at ({m[R]:g} deg, {m[P]:g}e5 Pa)" for m in sweep.minima[:4]))
    counted = agreement(results, changes, paper)
    if counted:
        lines += ["", "## Agreement with the paper, counted", "",
                  "Issue 17's targets on the final model. Conditions as slope (deg) / omega (deg/s) / K_gnd (kN/m); "
                  "locations as (r deg, P_td 1e5 Pa); data: whether the target is on identification or held-out data.",
                  "", "| target | measured | met | data |", "| --- | --- | --- | --- |"]
        lines += [f"| {row['target']} | {row['measured']} | {'yes' if row['met'] else 'no'} | {row['data']} |"
                  for row in counted]
    notes = disagreements(results, changes, paper)
    lines += ["", "## Where our simulation disagrees with the paper", ""]
    lines += [f"- {n}" for n in notes] or ["- no departure beyond the thresholds of the targets above."]
    explained = f"; {paper.model_notes} explains the model choices behind the differences" if paper.model_notes else ""
    lines += ["", "The thresholds above are issue 17's targets, the same for the counted table and these "
              f"notes{explained}. Identification data, which the model's constants were fitted to, so that their "
              f"agreement measures the fit rather than a prediction: {IDENTIFICATION_DATA}. Held out, never used in "
              f"fitting: {HELD_OUT_DATA}.", ""]
    atomic_write_text(report, "\n".join(line for line in lines if line is not None) + "\n")
    return report
