"""The figures of one online run: cost and every parameter per block (paper Figures 5-6 style)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only: no display on robots' control PCs or CI
import matplotlib.pyplot as plt  # noqa: E402
from ..parameters import unit_label  # noqa: E402
from ..records import EQ5_PART_LABELS  # noqa: E402


def run_traces(blocks: Sequence[int], costs: Sequence[float],
               parameters: Mapping[str, tuple[Sequence[float], str]], out_dir: Path, *,
               title: str = "", power_parts: Mapping[str, Sequence[float]] | None = None) -> list[Path]:
    """Write ``cost.png`` (the told cost per block) and ``parameters.png``
    (one panel per adapted parameter, ``{name: (values per block, unit)}``); with ``power_parts``
    (``{part: W per block}``, Eq. 5's parts summed over the motors) also ``power.png``."""
    out_dir = Path(out_dir)
    fig, ax = plt.subplots(figsize=(6.4, 3.6), dpi=120)
    ax.plot(blocks, costs, lw=0.8, color="C0")
    ax.set_xlabel("block")
    ax.set_ylabel("cost (told to the adapter)")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    cost_png = out_dir / "cost.png"
    fig.savefig(cost_png)
    plt.close(fig)

    n = max(1, len(parameters))
    fig, axes = plt.subplots(n, 1, figsize=(6.4, 2.2 * n + 0.6), dpi=120, sharex=True, squeeze=False)
    for ax, (name, (values, unit)) in zip(axes[:, 0], parameters.items()):
        ax.plot(blocks, values, lw=0.8, color="C1")
        ax.set_ylabel(f"{name.replace('_', ' ')}\n({unit_label(unit)})" if unit else name.replace("_", " "), fontsize=8)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("block")
    axes[0, 0].set_title(title, fontsize=9)
    fig.tight_layout()
    params_png = out_dir / "parameters.png"
    fig.savefig(params_png)
    plt.close(fig)
    if not power_parts:
        return [cost_png, params_png]
    fig, ax = plt.subplots(figsize=(6.4, 3.6), dpi=120)
    for part, watts in power_parts.items():
        ax.plot(blocks, watts, lw=0.8, label=EQ5_PART_LABELS.get(part, part.replace("_", " ")))
    ax.set_xlabel("block")
    ax.set_ylabel("Eq. 5 part, all motors (W)")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    power_png = out_dir / "power.png"
    fig.savefig(power_png)
    plt.close(fig)
    return [cost_png, params_png, power_png]
