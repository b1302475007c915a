"""The Monte Carlo tables and figures of docs/knee.md, from a run store or from the committed CSVs.

    python examples/knee_figures.py                    # section 6's Solo-12 convergence tables, from docs/knee/
    python examples/knee_figures.py --export docs/knee/solo-knee-windows.csv adaptix-runs/knee/solo-knee.db \\
        solo-knee-4-cma solo-knee-5-cma solo-knee-4-trend solo-knee-4-peers   # names or ids: what the CSV holds
    python examples/knee_figures.py adaptix-runs/knee/uped-knee-stage7.db mc2-600 mc3-600 mc4-600  # or ids (adaptix runs)
    python examples/knee_figures.py --basins adaptix-runs/knee/uped-knee-stage7.db mc2-600 mc3-600 mc4-600  # valley/plateau
    python examples/knee_figures.py --sweep-table uped-knee-sweep adaptix-runs/knee/uped-knee-stage7.db  # section 1
    python examples/knee_figures.py --minimum 2.77 solo-knee.db 2 3 4   # another robot's sweep minimum
    python examples/knee_figures.py --steady --minimum 2.0153 --figure docs/images/solo12-knee-mc.png knee.db 1 3 6

The first experiment is the reference (the 2-parameter runs): the others are compared with it
seed by seed (the runs of two experiments with the same config seed have the same run seeds),
over the last 100 blocks of a run as long as the reference's, else over blocks 201-300.
``--steady`` prints the steady-state table instead (section 6): per experiment the mean +- std
over runs of each run's last-100-block CoT, the paired difference to the reference with its
standard error, the blocks each run needs to come within 5% of its own final level, and the
convergence check (the change of the runs' mean last-100-block CoT over the last 200 blocks).
``--figure`` draws the runs' mean CoT and the knee parameters against the block. ``--basins`` splits UPed's
runs by where they end, the valley or the plateau above 3.5e5 Pa (section 2); ``--sweep-table`` pivots a knee
sweep into section 1's table.

Without a store it prints section 6's convergence tables of the Solo-12 knee study (issue 21.4) from
the CSVs committed under docs/knee/: ``solo-knee-windows.csv`` (every run's 50-block means of the CoT
and of the parameters, written from the run store by ``--export``) and the ``solo-knee-offline-4*.csv``
(examples/solo_knee_offline.py's searches: the offline table, and their lowest confirmed best point,
which the runs are measured against).
docs/knee.md gives the commands that rebuild the store those CSVs come from.
"""

from __future__ import annotations

import argparse
import csv
from collections import defaultdict
from pathlib import Path

import numpy as np

from adaptix.experiments.stats import mean_ci95
from adaptix.runs.loop import told_rows
from adaptix.runs.store import RunStore

KNEE_DIR = Path(__file__).resolve().parents[1] / "docs" / "knee"
#: Solo-12's parameters the knee study adapts (4, then the fore/hind splits); the windows CSV has a column each
SOLO_PARAMETERS = ("stride_angle", "step_height", "knee_stiffness", "knee_rest_angle", "knee_stiffness_asymmetry",
                   "knee_rest_angle_asymmetry")
WINDOW = 50  # blocks per row of the windows CSV; two of them make the convergence check's 100-block means

#: UPed's knee sweep minimum on stage 7's model, at its 2-parameter optimum (16 deg, 2.5e5 Pa): 30 N m/rad,
#: rest 2.5 deg (docs/knee.md, section 1; the model before the identification had 0.157 at 15 deg, 3e5 Pa)
SWEEP_MINIMUM = 0.2218


def reach_block(costs: np.ndarray, level: float, window: int = 50) -> int | None:
    """The first block at which the mean of the last ``window`` blocks is at most ``level``."""
    means = np.convolve(costs, np.ones(window) / window, mode="valid")
    hit = np.flatnonzero(means <= level)
    return int(hit[0]) + window if hit.size else None


def table(store: RunStore, experiment_ids: list[int], minimum: float = SWEEP_MINIMUM) -> str:
    lines = ["| experiment | runs x blocks | blocks 201-300 | last 100: mean | median | min-max | paired vs first (s.e.) "
             f"| blocks to a 50-block mean <= 1.1 x {minimum:g} (median; runs) "
             "| last 100 blocks' values (mean +- std over runs) |",
             "|---|---|---|---|---|---|---|---|---|"]
    reference: dict[int, dict[str, float]] = {}
    for exp_id in experiment_ids:
        results = store.results(exp_id)
        keys = sorted(k for k in results if not results[k]["aborted"])
        costs = [np.array(results[k]["costs"]) for k in keys]
        n = len(costs[0])
        mid = {k: float(c[200:300].mean()) for k, c in zip(keys, costs)}
        last = {k: float(c[-100:].mean()) for k, c in zip(keys, costs)}
        tail = np.array(list(last.values()))
        if not reference:
            reference = {300: mid, n: last}
            paired = "-"
        else:
            mine, ref = (last, reference[n]) if n in reference else (mid, reference[300])
            d = np.array([mine[k] - ref[k] for k in keys if k in ref])
            paired = f"{d.mean():+.4f} ({d.std(ddof=1) / np.sqrt(d.size):.4f})"
        reached = [b for b in (reach_block(c, 1.1 * minimum) for c in costs) if b is not None]
        adapted = store.experiment(exp_id)["config"]["run"]["adapt"]  # the update order (the store sorts names)
        values = {name: np.array([np.mean(results[k]["values"][name][-100:]) for k in keys]) for name in adapted}
        shown = ", ".join(f"{name} {values[name].mean():.2f} +- {values[name].std(ddof=1):.2f}" for name in values)
        lines.append(f"| {store.experiment(exp_id)['name']} | {len(keys)} x {n} | {np.mean(list(mid.values())):.4f} "
                     f"| {tail.mean():.4f} | {np.median(tail):.4f} | {tail.min():.3f}-{tail.max():.3f} | {paired} "
                     f"| {int(np.median(reached)) if reached else '-'} ({len(reached)}/{len(keys)}) | {shown} |")
    return "\n".join(lines)


def basin_table(store: RunStore, experiment_ids: list[int], parameter: str = "touchdown_pressure",
                threshold: float = 3.2, reach: float = 3.0) -> str:
    """Section 2's split of the runs by where they end: a run whose ``parameter`` (working unit) averages at
    most ``threshold`` over its last 100 blocks is in the valley (UPed: P_td 2.5-2.8e5 Pa), the others on the
    plateau above it. Per experiment and basin: the runs and their last-100-block CoT (mean; range); for the
    valley, the paired difference to the first experiment over the seeds in the valley in both, and the block
    at which each valley run's 50-block mean of ``parameter`` first comes down to ``reach``."""
    lines = [f"| experiment | runs in the valley ({parameter} <= {threshold:g}) | their last-100 CoT (mean; range) "
             "| paired vs the first, seeds in the valley in both (mean +- s.e.; seeds) | runs on the plateau "
             f"| their last-100 CoT (mean; range) | blocks to a 50-block mean {parameter} <= {reach:g} "
             "(the valley's runs) |", "|---|---|---|---|---|---|---|"]
    first: dict[str, float] = {}
    for exp_id in experiment_ids:
        keys, costs, values = _runs(store, exp_id)
        last = dict(zip(keys, costs[:, -100:].mean(axis=1)))
        setting = dict(zip(keys, values[parameter][:, -100:].mean(axis=1)))
        valley = [k for k in keys if setting[k] <= threshold]
        plateau = [k for k in keys if k not in valley]
        reached = sorted(b for k in valley if (b := reach_block(values[parameter][keys.index(k)], reach)) is not None)

        def cot(group: list[str]) -> str:
            return f"{np.mean([last[k] for k in group]):.3f}; {min(last[k] for k in group):.3f}-" \
                   f"{max(last[k] for k in group):.3f}" if group else "-"

        if not first:
            first = {k: last[k] for k in valley}
            paired = "-"
        else:
            common = [k for k in valley if k in first]
            d = np.array([last[k] - first[k] for k in common])
            paired = (f"{d.mean():+.4f} +- {d.std(ddof=1) / np.sqrt(d.size):.4f}; "
                      f"{', '.join(k.rsplit('=', 1)[-1].lstrip('0') or '0' for k in common)}") if d.size > 1 else "-"
        lines.append(f"| {store.experiment(exp_id)['name']} | {len(valley)}/{len(keys)} | {cot(valley)} | {paired} "
                     f"| {len(plateau)}/{len(keys)} | {cot(plateau)} | {', '.join(map(str, reached)) or '-'} |")
    return "\n".join(lines)


def sweep_table(store: RunStore, exp_id: int, rows: str = "knee_stiffness", columns: str = "knee_rest_angle",
                marked: dict[str, float] | None = None) -> str:
    """A 2-parameter sweep's mean CoT as a Markdown table (section 1): ``rows`` x ``columns`` (working units),
    the minimum in bold and the grid point nearest to ``marked`` (the declared default) in italic; a point with
    an invalid block is flagged "fell", a point not (yet) in the store is "-". Below it, one line: how many
    points, how many with an invalid block, and the range of the points' mean forward velocity."""
    results = list(store.results(exp_id).values())
    axes = store.experiment(exp_id)["config"]["axes"]
    cost = {(r["point"][rows], r["point"][columns]): r["mean_cost"] for r in results if r["mean_cost"] is not None}
    fell = {(r["point"][rows], r["point"][columns]) for r in results if r["invalid_blocks"]}
    lowest = min(cost, key=cost.get)
    nearest = (None if marked is None else
               tuple(min(axes[name], key=lambda x: abs(x - marked[name])) for name in (rows, columns)))

    def cell(key: tuple[float, float]) -> str:
        if key not in cost:
            return "fell" if key in fell else "-"
        text = f"{cost[key]:.3f}"
        text = f"**{text}**" if key == lowest else f"_{text}_" if key == nearest else text
        return text + (" fell" if key in fell else "")

    lines = [f"| {rows} \\ {columns} | " + " | ".join(f"{c:g}" for c in axes[columns]) + " |",
             "|---" * (len(axes[columns]) + 1) + "|"]
    lines += [f"| {r:g} | " + " | ".join(cell((r, c)) for c in axes[columns]) + " |" for r in axes[rows]]
    velocities = [r["mean_velocity_m_s"] for r in results if r["mean_velocity_m_s"] is not None]
    lines += ["", f"{len(results)} of {len(axes[rows]) * len(axes[columns])} points, "
              f"{len(fell)} with an invalid block; minimum {cost[lowest]:.4f} "
              f"at {rows} {lowest[0]:g}, {columns} {lowest[1]:g}; velocity {min(velocities):.2f}-{max(velocities):.2f} m/s"]
    return "\n".join(lines)


def declared_initial(store: RunStore, exp_id: int) -> dict[str, float]:
    """The initial values (working units) the experiment's run config resolves to: the plant's and gait's declared
    defaults unless the config sets others."""
    from adaptix.runs.config import RunConfig
    from adaptix.runs.resolve import resolve

    setup = resolve(RunConfig.model_validate(store.experiment(exp_id)["config"]["run"]), build_adapter=False)
    return dict(setup.space.initial())


def _runs(store: RunStore, exp_id: int) -> tuple[list[str], np.ndarray, dict[str, np.ndarray]]:
    """The finished runs of an experiment: keys, costs (runs x blocks), values per parameter (runs x blocks)."""
    results = store.results(exp_id)
    keys = sorted(k for k in results if not results[k]["aborted"])
    costs = np.array([results[k]["costs"] for k in keys], dtype=float)
    values = {name: np.array([results[k]["values"][name] for k in keys], dtype=float)
              for name in results[keys[0]]["values"]}
    return keys, costs, values


def settle_block(costs: np.ndarray, within: float = 0.05, window: int = 50) -> int | None:
    """The first block from which the ``window``-block mean stays within ``within`` of the run's final
    level (the mean of its last 100 blocks), i.e. never leaves that band again."""
    final = float(np.mean(costs[-100:]))
    means = np.convolve(costs, np.ones(window) / window, mode="valid")
    outside = np.flatnonzero(np.abs(means - final) > within * final)
    if outside.size == 0:
        return window
    first_inside = int(outside[-1]) + 1
    return first_inside + window if first_inside < means.size else None


def steady_table(store: RunStore, experiment_ids: list[int], minimum: float | None = None) -> str:
    """The steady-state table: per experiment, over its runs' last 100 blocks."""
    head = ("| experiment | runs x blocks | steady-state CoT (last 100 blocks: mean +- std over runs) "
            "| paired difference to the first (mean +- s.e.) | blocks to within 5% of the final level "
            "(median, range) | change of the mean last-100 CoT over the last 200 blocks "
            + (f"| excess over the sweep minimum {minimum:g} " if minimum else "")
            + "| parameters, last 100 blocks (mean +- std over runs) |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    reference: dict[str, float] = {}
    for exp_id in experiment_ids:
        keys, costs, values = _runs(store, exp_id)
        last = costs[:, -100:].mean(axis=1)
        if not reference:
            reference = dict(zip(keys, last))
            paired = "-"
        else:
            d = np.array([x - reference[k] for k, x in zip(keys, last) if k in reference])
            paired = f"{d.mean():+.3f} +- {d.std(ddof=1) / np.sqrt(d.size):.3f} ({100 * d.mean() / np.mean(list(reference.values())):+.0f}%)"
        settled = [settle_block(c) for c in costs]
        ok = [b for b in settled if b is not None]
        mean_curve = costs.mean(axis=0)
        n = costs.shape[1]
        change = (mean_curve[n - 100:].mean() / mean_curve[n - 300:n - 200].mean() - 1.0) if n >= 300 else float("nan")
        shown = ", ".join(f"{name} {v[:, -100:].mean(axis=1).mean():.2f} +- {v[:, -100:].mean(axis=1).std(ddof=1):.2f}"
                          for name, v in values.items())
        excess = f"| {100 * (last.mean() / minimum - 1):+.0f}% " if minimum else ""
        lines.append(f"| {store.experiment(exp_id)['name']} | {len(keys)} x {n} | {last.mean():.3f} +- {last.std(ddof=1):.3f} "
                     f"| {paired} | {int(np.median(ok)) if ok else '-'} ({min(ok) if ok else '-'}-{max(ok) if ok else '-'}; "
                     f"{len(ok)}/{len(keys)}) | {100 * change:+.1f}% {excess}| {shown} |")
    return "\n".join(lines)


def figure(store: RunStore, experiment_ids: list[int], path: str, minimum: float | None = None) -> None:
    """Mean CoT over the runs (50-block running mean) and the knee parameters' means against the block."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_cost, ax_rest, ax_k) = plt.subplots(3, 1, figsize=(7.5, 8.5), sharex=True)
    window = 50
    for n, exp_id in enumerate(experiment_ids):
        name, color = store.experiment(exp_id)["name"], f"C{n}"  # one colour per experiment in every panel
        _, costs, values = _runs(store, exp_id)
        curve = np.convolve(costs.mean(axis=0), np.ones(window) / window, mode="valid")
        ax_cost.plot(np.arange(window, costs.shape[1] + 1), curve, color=color, label=name)
        for ax, param in ((ax_rest, "knee_rest_angle"), (ax_k, "knee_stiffness")):
            if param in values:
                v = values[param]
                blocks = np.arange(1, v.shape[1] + 1)
                ax.plot(blocks, v.mean(axis=0), color=color, label=name)
                ax.fill_between(blocks, v.min(axis=0), v.max(axis=0), color=color, alpha=0.15)
    if minimum:
        ax_cost.axhline(minimum, color="k", lw=0.8, ls="--", label=f"knee sweep minimum {minimum:g}")
    ax_cost.set_ylabel(f"CoT, mean over runs\n({window}-block running mean)")
    ax_rest.set_ylabel("knee rest angle (deg)\nmean, min-max over runs")
    ax_k.set_ylabel("knee stiffness (N m/rad)\nmean, min-max over runs")
    ax_k.set_xlabel("block")
    for ax in (ax_cost, ax_rest, ax_k):
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def export_windows(store: RunStore, experiment_ids: list[int], path: Path) -> None:
    """Every finished run's WINDOW-block means (told and noiseless CoT, parameter values) as CSV rows; an
    aborted run (the robot kept falling) as one row over the blocks it walked, with the reason in ``aborted``."""
    rows = []
    for exp_id in experiment_ids:
        experiment = store.experiment(exp_id)
        config = experiment["config"]["run"]
        for key, result in store.results(exp_id).items():
            told = told_rows(store.block_rows(exp_id, key))
            # a compare's unit key names its adapter, a Monte Carlo's is one adapter's
            adapter = key.split("/")[0].removeprefix("adapter=") if key.startswith("adapter=") else config["adapter"]
            run = int(key.rsplit("run=", 1)[1])
            size = len(told) if result["aborted"] else WINDOW
            for first in range(0, len(told) - size + 1, size):
                window = told[first:first + size]
                row = {"experiment": experiment["name"], "adapter": adapter, "parameters": len(config["adapt"]),
                       "run": run, "first_block": first + 1, "last_block": first + size,
                       "cot": np.mean([r.told_cost for r in window]),
                       "noiseless_cot": np.mean([r.noiseless_cost for r in window])}
                row.update({name: (np.mean([r.values[name] for r in window]) if name in window[0].values else "")
                            for name in SOLO_PARAMETERS})
                row["aborted"] = result["aborted"] or ""
                rows.append(row)
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()} for row in rows)


def offline_best(path: Path) -> dict[str, str]:
    """The confirmed best point of examples/solo_knee_offline.py's search (its CSV's ``best`` row)."""
    with open(path) as f:
        return next(row for row in csv.DictReader(f) if row["generation"] == "best")


def offline_table(offline_csvs: list[Path]) -> str:
    """examples/solo_knee_offline.py's searches: their evaluations, the lowest loss among them (on the one
    ground the search ran on) and the best point measured again over 5 grounds; bold the lowest of those."""
    lines = ["| search (docs/knee/) | evaluations | best on its ground | best over 5 grounds "
             "| at r (deg), step (cm), k (N m/rad), rest (deg) |", "|---|---|---|---|---|"]
    searches = {}
    for path in offline_csvs:
        with open(path) as f:
            searches[path.stem] = list(csv.DictReader(f))
    bests = {name: next(r for r in rows if r["generation"] == "best") for name, rows in searches.items()}
    lowest = min(float(best["mean_cost"]) for best in bests.values())
    for name, rows in searches.items():
        best, loss = bests[name], min(float(r["loss"]) for r in rows if r["generation"] != "best")
        figure = f"{float(best['mean_cost']):.3f}"
        lines.append(f"| {name} | {len(rows) - 1} | {loss:.3f} "
                     f"| {f'**{figure}**' if float(best['mean_cost']) == lowest else figure} "
                     f"| {', '.join(f'{float(best[n]):#.3g}' for n in SOLO_PARAMETERS if n in best)} |")
    return "\n".join(lines)


def solo_tables(windows_csv: Path, offline_csvs: list[Path]) -> str:
    """Section 6's convergence table per (experiment, adapter) and the paired 4- vs 5-parameter differences,
    against the lowest confirmed best of the offline searches ``offline_csvs``."""
    searches = {path.stem: offline_best(path) for path in offline_csvs}
    optimum = min(float(best["mean_cost"]) for best in searches.values())
    runs: dict[tuple, dict[int, list[dict]]] = defaultdict(lambda: defaultdict(list))
    aborted: dict[tuple, list[str]] = defaultdict(list)
    with open(windows_csv) as f:
        for row in csv.DictReader(f):
            group = (row["experiment"], row["adapter"], int(row["parameters"]))
            if row.get("aborted"):
                aborted[group].append(f"run {row['run']} at block {int(row['last_block']) + 1}")
            else:
                runs[group][int(row["run"])].append(row)

    def tail(rows: list[dict], blocks: int, end: int | None = None, column: str = "noiseless_cot") -> float:
        """The mean of ``column`` over the ``blocks`` blocks that end ``end`` blocks into the run (default: last)."""
        end = int(rows[-1]["last_block"]) if end is None else end
        return float(np.mean([float(r[column]) for r in rows
                              if end - blocks < int(r["first_block"]) and int(r["last_block"]) <= end]))

    lines = [offline_table(offline_csvs), "", f"The tables' offline best: {optimum:.4f}", "",
             "| experiment | adapter | parameters | runs x blocks | last-100-block CoT (mean +- std over runs) "
             "| change of the runs' mean last-100 CoT over the last 200 blocks | excess over the offline best "
             "| runs within 5% of it | parameters, last 100 blocks (mean over runs) | aborted runs |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    last: dict[tuple, dict[int, float]] = {}
    for group, by_run in runs.items():
        blocks = min(int(rows[-1]["last_block"]) for rows in by_run.values())
        final = {run: tail(rows, 100, blocks) for run, rows in by_run.items()}
        last[group] = final
        x = np.array(list(final.values()))
        before = np.mean([tail(rows, 100, blocks - 200) for rows in by_run.values()])
        shown = ", ".join(f"{n} {np.mean([tail(rows, 100, blocks, n) for rows in by_run.values()]):.3g}"
                          for n in SOLO_PARAMETERS if next(iter(by_run.values()))[0][n] != "")
        lines.append(f"| {group[0]} | {group[1]} | {group[2]} | {len(x)} x {blocks} "
                     f"| {x.mean():.3f} +- {(x.std(ddof=1) if x.size > 1 else 0):.3f} "
                     f"| {100 * (x.mean() / before - 1):+.1f}% | {100 * (x.mean() / optimum - 1):+.1f}% "
                     f"| {int(np.sum(x <= 1.05 * optimum))}/{x.size} | {shown} "
                     f"| {', '.join(aborted[group]) if aborted[group] else 'none'} |")
    # the 4- and 5-parameter experiments of one adapter, named alike (solo-knee-4-cma, solo-knee-5-cma)
    pairs = [(a, b) for a in last for b in last
             if a[1] == b[1] and a[2] == 4 and b[2] == 5 and a[0].replace("-4-", "-5-") == b[0]]
    if pairs:
        lines += ["", "| adapter | 5 parameters minus 4, last-100-block CoT, paired over runs (mean, 95% t interval) "
                  "| runs | 5 lower in |", "|---|---|---|---|"]
        for a, b in pairs:
            common = sorted(set(last[a]) & set(last[b]))
            d = np.array([last[b][k] - last[a][k] for k in common])
            mean, half = mean_ci95(d)
            lines.append(f"| {a[1]} | {mean:+.3f} ({mean - half:+.3f} to {mean + half:+.3f}) "
                         f"| {len(common)} (runs {', '.join(map(str, common))}) | {int(np.sum(d < 0))}/{d.size} |")
    return "\n".join(lines)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description="The Monte Carlo tables and figures of docs/knee.md, from a run store "
                                     "or (no store given) section 6's Solo-12 tables from the CSVs in docs/knee/.")
    parser.add_argument("store", nargs="?", help="a run store; none: the committed CSVs of docs/knee/")
    parser.add_argument("experiments", nargs="*", help="experiment ids or names (a name: its newest experiment); "
                        "the first is the reference")
    parser.add_argument("--minimum", type=float, default=None,
                        help=f"the sweep minimum the tables measure against (default: UPed's {SWEEP_MINIMUM}; "
                        "with --steady none)")
    parser.add_argument("--basins", action="store_true", help="the runs split by where they end, UPed's valley "
                        "or plateau (docs/knee.md section 2)")
    parser.add_argument("--steady", action="store_true", help="the steady-state table (docs/knee.md section 6)")
    parser.add_argument("--figure", help="also draw the mean CoT and the knee parameters against the block (PNG)")
    parser.add_argument("--sweep-table", metavar="EXPERIMENT", help="print this knee sweep's (id or name) mean CoT "
                        "as section 1's table, knee stiffness x rest angle, italic next to the declared default knee")
    parser.add_argument("--export", type=Path, help="write the experiments' runs as the windows CSV here, then print "
                        "section 6's Solo-12 tables from it")
    args = parser.parse_args()
    if args.store is None:
        windows = KNEE_DIR / "solo-knee-windows.csv"
        if not windows.is_file():
            parser.error(f"no {windows}: rebuild the store with docs/knee.md's commands, then --export")
        print(solo_tables(windows, sorted(KNEE_DIR.glob("solo-knee-offline-4*.csv"))))
        raise SystemExit(0)
    if not args.experiments and not args.sweep_table:
        parser.error("give the store's experiment ids (adaptix runs --store STORE lists them)")
    with RunStore(args.store) as store:
        newest = {e["name"]: e["id"] for e in store.list_experiments()}  # oldest first: the newest id wins
        try:
            args.experiments = [int(e) if e.isdigit() else newest[e] for e in args.experiments]
            sweep_id = None if args.sweep_table is None else (
                int(args.sweep_table) if args.sweep_table.isdigit() else newest[args.sweep_table])
        except KeyError as missing:
            parser.error(f"no experiment named {missing} in {args.store}")
        if sweep_id is not None:
            print(sweep_table(store, sweep_id, marked=declared_initial(store, sweep_id)))
            if not args.experiments:
                raise SystemExit(0)
            print()
        if args.export:
            export_windows(store, args.experiments, args.export)
            # the searches beside the exported CSV, else the committed ones
            offline = (sorted(args.export.parent.glob("solo-knee-offline-4*.csv"))
                       or sorted(KNEE_DIR.glob("solo-knee-offline-4*.csv")))
            print(solo_tables(args.export, offline))
        elif args.basins:
            print(basin_table(store, args.experiments))
        elif args.steady:
            print(steady_table(store, args.experiments, args.minimum))
        else:
            print(table(store, args.experiments, SWEEP_MINIMUM if args.minimum is None else args.minimum))
        if args.figure:
            figure(store, args.experiments, args.figure, args.minimum)
