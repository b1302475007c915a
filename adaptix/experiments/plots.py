"""Figures in the style of the paper's Figures 3, 5, 6 and 7 (matplotlib, files only)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only: no display on robots' control PCs or CI
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..parameters import unit_label  # noqa: E402
from .stats import per_block_band  # noqa: E402
from .sweep import SweepResult  # noqa: E402


def _label(axis) -> str:
    name = axis.name.replace("_", " ")
    return f"{name} ({unit_label(axis.unit)})" if axis.unit else name


def heatmap(result: SweepResult, path: Path, *, title: str = "",
            trajectories: Sequence[dict[str, Sequence[float]]] = ()) -> Path:
    """Figure 3-style CoT heat map over two swept parameters, local minima marked;
    optional online-run trajectories with their end points (Figure 7)."""
    if len(result.axes) != 2:
        raise ValueError("a heat map needs exactly two swept parameters")
    x_axis, y_axis = result.axes
    grid = result.grid  # x by y
    fig, ax = plt.subplots(figsize=(6.4, 4.8), dpi=120)
    mesh = ax.pcolormesh(x_axis.values, y_axis.values, grid.T, shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label="CoT")
    # points where the robot fell: their mean is over the blocks that stayed up, so no minimum is taken there
    fell = np.argwhere(np.isfinite(grid) & ~np.isfinite(result.valid_grid))
    if fell.size:
        ax.plot([x_axis.values[i] for i, _ in fell], [y_axis.values[j] for _, j in fell], marker="x", color="white",
                ms=5, ls="none", label="fell (not a candidate)")
        ax.legend(loc="upper right", fontsize=7)
    minima = result.minima or result.find_minima()
    for k, m in enumerate(minima):
        ax.plot(m[x_axis.name], m[y_axis.name], marker="*" if k == 0 else "o", ms=14 if k == 0 else 8,
                mec="white", mfc="red" if k == 0 else "orange", ls="none")
        ax.annotate(f"{m['cost']:.4f}", (m[x_axis.name], m[y_axis.name]), textcoords="offset points",
                    xytext=(6, 6), color="white", fontsize=8)
    for k, traj in enumerate(trajectories):
        xs, ys = np.asarray(traj[x_axis.name]), np.asarray(traj[y_axis.name])
        color = plt.cm.tab10(k % 10)
        ax.plot(xs, ys, lw=0.8, color=color, alpha=0.8)
        ax.plot(xs[0], ys[0], marker="^", color="black", ms=7, ls="none")
        ax.plot(xs[-1], ys[-1], marker="s", color=color, mec="black", ms=7, ls="none")
    ax.set_xlabel(_label(x_axis))
    ax.set_ylabel(_label(y_axis))
    ax.set_title(title or "mean CoT per grid point (minima marked)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return Path(path)


def cost_bands(series: dict[str, np.ndarray], path: Path, *, optima: dict[str, float] | None = None,
               title: str = "", change_block: int | None = None,
               optima_after: dict[str, float] | None = None) -> Path:
    """Figure 5/6-style per-block mean CoT across runs with a +-1 std band and
    dotted optimum lines; ``change_block`` marks a schedule change, after which
    ``optima_after`` applies (Figure 6)."""
    fig, ax = plt.subplots(figsize=(7.0, 4.2), dpi=120)
    for k, (label, runs) in enumerate(series.items()):
        mean, std = per_block_band(runs)
        blocks = np.arange(1, mean.size + 1)
        color = plt.cm.tab10(k % 10)
        ax.plot(blocks, mean, color=color, lw=1.2, label=label)
        ax.fill_between(blocks, mean - std, mean + std, color=color, alpha=0.2, lw=0)
        if optima and label in optima:
            end = change_block if change_block else mean.size
            ax.hlines(optima[label], 1, end, colors=[color], linestyles="dotted")
        if change_block and optima_after and label in optima_after:
            ax.hlines(optima_after[label], change_block, mean.size, colors=[color], linestyles="dashed")
    if change_block:
        ax.axvline(change_block, color="grey", lw=0.8)
    ax.set_xlabel("block")
    ax.set_ylabel("CoT")
    ax.set_title(title)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return Path(path)


def optimum_trends(table2: Sequence[dict], path: Path) -> Path:
    """Figure 4-style: optimum r, P_td and CoT vs hip angular velocity (flat,
    100 kN/m) and vs ground stiffness (flat, 70 deg/s); ours solid, the paper's dashed."""
    fig, axes = plt.subplots(2, 3, figsize=(10, 5.6), dpi=110)
    quantities = (("opt_r_deg", "r (deg)"), ("opt_p_1e5pa", "P_td (1e5 Pa)"), ("opt_cost", "CoT"))
    speed = sorted((r for r in table2 if r["slope_deg"] == 0 and r["k_gnd_kn_m"] == 100), key=lambda r: r["omega_deg_s"])
    ground = sorted((r for r in table2 if r["slope_deg"] == 0 and r["omega_deg_s"] == 70), key=lambda r: r["k_gnd_kn_m"])
    for col, (key, label) in enumerate(quantities):
        for row, (rows, xkey, xlabel) in enumerate(((speed, "omega_deg_s", "omega (deg/s)"),
                                                    (ground, "k_gnd_kn_m", "K_gnd (kN/m)"))):
            ax = axes[row][col]
            if rows:
                xs = [r[xkey] for r in rows]
                ax.plot(xs, [r[key] for r in rows], "o-", label="adaptix")
                ax.plot(xs, [r[f"paper_{key}"] for r in rows], "s--", label="paper")
            ax.set_xlabel(xlabel)
            ax.set_ylabel(label)
    axes[0][0].legend(fontsize=8)
    fig.suptitle("Figure 4: optimum parameters and CoT")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return Path(path)
