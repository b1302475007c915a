"""The Monte Carlo tables and figures of docs/knee.md, from a run store.

    python examples/knee_figures.py knee.db 2 3 4      # experiment ids (``adaptix runs`` lists them)
    python examples/knee_figures.py --minimum 2.77 solo-knee.db 2 3 4   # another robot's sweep minimum
    python examples/knee_figures.py --steady --figure docs/images/solo12-knee-mc.png knee.db 1 3 5

The first experiment is the reference (the 2-parameter runs): the others are compared with it
seed by seed (the runs of two experiments with the same config seed have the same run seeds),
over the last 100 blocks of a run as long as the reference's, else over blocks 201-300.
``--steady`` prints the steady-state table instead (section 6): per experiment the mean +- std
over runs of each run's last-100-block CoT, the paired difference to the reference with its
standard error, the blocks each run needs to come within 5% of its own final level, and the
convergence check (the change of the runs' mean last-100-block CoT over the last 200 blocks).
``--figure`` draws the runs' mean CoT and the knee parameters against the block.
"""

from __future__ import annotations

import argparse

import numpy as np

from adaptix.runs.store import RunStore

#: the knee sweep's minimum at (15 deg, 3e5 Pa): 50 N m/rad, rest 0 deg (docs/knee.md, section 1)
SWEEP_MINIMUM = 0.157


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
        values = {name: np.array([np.mean(results[k]["values"][name][-100:]) for k in keys])
                  for name in results[keys[0]]["values"]}
        shown = ", ".join(f"{name} {values[name].mean():.2f} +- {values[name].std(ddof=1):.2f}"
                          for name in values)  # in the experiment's update order
        lines.append(f"| {store.experiment(exp_id)['name']} | {len(keys)} x {n} | {np.mean(list(mid.values())):.4f} "
                     f"| {tail.mean():.4f} | {np.median(tail):.4f} | {tail.min():.3f}-{tail.max():.3f} | {paired} "
                     f"| {int(np.median(reached)) if reached else '-'} ({len(reached)}/{len(keys)}) | {shown} |")
    return "\n".join(lines)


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


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description="The Monte Carlo tables and figures of docs/knee.md, from a run store.")
    parser.add_argument("store")
    parser.add_argument("experiments", nargs="+", type=int, help="experiment ids; the first is the reference")
    parser.add_argument("--minimum", type=float, default=None,
                        help=f"the sweep minimum the tables measure against (default: UPed's {SWEEP_MINIMUM}; "
                        "with --steady none)")
    parser.add_argument("--steady", action="store_true", help="the steady-state table (docs/knee.md section 6)")
    parser.add_argument("--figure", help="also draw the mean CoT and the knee parameters against the block (PNG)")
    args = parser.parse_args()
    with RunStore(args.store) as store:
        if args.steady:
            print(steady_table(store, args.experiments, args.minimum))
        else:
            print(table(store, args.experiments, SWEEP_MINIMUM if args.minimum is None else args.minimum))
        if args.figure:
            figure(store, args.experiments, args.figure, args.minimum)
