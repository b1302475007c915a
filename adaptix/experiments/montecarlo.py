"""Monte-Carlo online runs (paper Sec. 4.1.3-4.1.4, Table 2's right half, Table 3,
Figures 5-6): K independent seeded runs of one online configuration."""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass

import numpy as np

from ..runs.config import RunConfig
from ..runs.loop import derived_seed, steady_state_window
from .stats import excess_pct, last_window, mean_ci95, per_block_band, stack_runs, steady_state


def run_seed(config: RunConfig, run: int) -> int:
    """Seed of run ``run`` of a Monte Carlo: derived from the config's seed."""
    return derived_seed(config.seed, 7_000_003, run)


def montecarlo_units(config: RunConfig, runs: int) -> dict[str, dict]:
    return {
        f"run={k:04d}": {"config": config.model_copy(update={"seed": run_seed(config, k)}).model_dump(mode="json")}
        for k in range(runs)
    }


@dataclass
class Window:
    label: str
    first: int  # 1-based, inclusive
    last: int


@dataclass
class MonteCarloResult:
    config: RunConfig
    results: dict[str, dict]  # unit key -> online_run_unit result
    experiment_id: int | None = None

    @property
    def complete_runs(self) -> list[dict]:
        return [self.results[k] for k in sorted(self.results) if not self.results[k].get("aborted")]

    @property
    def aborted_runs(self) -> int:
        return sum(1 for r in self.results.values() if r.get("aborted"))

    @property
    def parameter_names(self) -> list[str]:
        runs = self.complete_runs
        return list(runs[0]["values"]) if runs else []

    def costs(self) -> np.ndarray:
        return stack_runs([r["costs"] for r in self.complete_runs])

    def values(self, name: str) -> np.ndarray:
        return stack_runs([r["values"][name] for r in self.complete_runs])

    def windows(self) -> list[Window]:
        """The steady-state windows: the last 100 blocks before each schedule change
        (Table 3's first rows) and the last 100 blocks of the run (Sec. 4.1.3). A
        stretch shorter than 300 blocks uses its last third, as ``adaptix run`` does;
        no window reaches back across a change."""
        out, start = [], 1
        for step in sorted(self.config.schedule, key=lambda s: s.block):
            if step.block > start:
                length = steady_state_window(step.block - start)
                out.append(Window(f"before block {step.block}", step.block - length, step.block - 1))
                start = step.block
        n = self.config.blocks
        out.append(Window("final", n - steady_state_window(n - start + 1) + 1, n))
        return out

    def statistics(self, optima: dict[str, float] | None = None) -> dict:
        """Steady-state mean and std (Sec. 4.1.3 definitions) of the cost and every
        parameter per window, the cost's 95% interval over the runs' window means (``cost.ci95``, a
        half-width); ``excess_pct`` and its interval's half-width ``excess_ci95_pct`` where ``optima``
        gives the window's optimum CoT."""
        if not self.complete_runs:
            return {"runs": 0, "aborted_runs": self.aborted_runs, "windows": {}}
        costs = self.costs()
        stats = {"runs": costs.shape[0], "aborted_runs": self.aborted_runs, "windows": {}}
        for w in self.windows():
            entry = {"first_block": w.first, "last_block": w.last,
                     "cost": steady_state(costs, w.first, w.last).as_dict()}
            # the runs are independent: each run's window mean is one sample of the steady state
            _, half = mean_ci95(costs[:, w.first - 1:w.last].mean(axis=1))
            entry["cost"]["ci95"] = half
            for name in self.parameter_names:
                entry[name] = steady_state(self.values(name), w.first, w.last).as_dict()
            if optima and w.label in optima:
                entry["optimum_cost"] = optima[w.label]
                entry["excess_pct"] = excess_pct(entry["cost"]["mean"], optima[w.label])
                entry["excess_ci95_pct"] = half / optima[w.label] * 100.0  # the optimum taken as exact
            stats["windows"][w.label] = entry
        return stats

    def per_block_csv(self) -> str:
        """Per-block mean and std across runs of the cost and every parameter."""
        columns = {"cost": self.costs(), **{n: self.values(n) for n in self.parameter_names}}
        bands = {k: per_block_band(v) for k, v in columns.items()}
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["block", *(f"{k}_{s}" for k in columns for s in ("mean", "std"))])
        for b in range(columns["cost"].shape[1]):
            w.writerow([b + 1, *(repr(float(bands[k][j][b])) for k in columns for j in (0, 1))])
        return buf.getvalue()

    def final_stats(self):
        return last_window(self.costs())
