"""``adaptix compare``: several adapters on one plant, with common random numbers.

Every adapter runs the same K runs: run k of every adapter has the same seed,
so the plant's noise and ground streams are the same for all of them (common
random numbers: differences between adapters are the adapters', not the
noise's). Each run is one work unit on the store (resumable, any executor).

Per run, from the noiseless cost ``f_b`` of each block b (``BlockRow.noiseless_cost``:
``metric.compute(record)``, the cost without the plant's measurement noise) and
the optimum ``f*``:

* **blocks to 5 %**: the first block b from which the mean of ``f`` over blocks
  b .. b+9 is within 5 % of the optimum (``f - f* <= 0.05 |f*|``); the window
  keeps one lucky probe from counting as arrival. None when never;
* **regret**: ``sum_b (f_b - f*)``, the cost spent learning (CoT x blocks);
* **steady-state excess**: ``(mean f over the last 100 blocks - f*) / |f*|`` in %
  (the last third for runs shorter than 300 blocks, as ``adaptix run``);
* **recovery** after a ``--change`` at block C: the first b >= C by the same
  5 % rule against the optimum after the change, counted as ``b - C + 1``;
* **ask/tell**: the adapter's own time per ask/tell pair (the run's median pair), microseconds.

Per adapter the table gives the median and the interquartile range over runs,
and the share of runs that reach 5 % (and that recover).
"""

from __future__ import annotations

import csv
import io
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..runs.config import RunConfig
from ..runs.execution import UnitResult, run_units
from ..runs.loop import BlockRow, RunAborted, run_online, steady_state_window, told_rows
from ..runs.resolve import resolve
from ..runs.store import RunStore, block_row_to_dict
from .montecarlo import run_seed

WITHIN = 0.05  # "within 5 % of the optimum"
ARRIVAL_WINDOW = 10  # blocks averaged by the 5 % rule


def unit_key(adapter: str, run: int) -> str:
    return f"adapter={adapter}/run={run:04d}"


def compare_units(config: RunConfig, adapters: Sequence[str], runs: int) -> dict[str, dict]:
    """One unit per (adapter, run); run k has the same seed for every adapter."""
    units = {}
    for name in adapters:
        for k in range(runs):
            cfg = config.model_copy(update={"adapter": name, "seed": run_seed(config, k)})
            units[unit_key(name, k)] = {"config": cfg.model_dump(mode="json")}
    return units


def compare_run_unit(spec: dict[str, Any]) -> UnitResult:
    """One online run, timing the adapter's ask/tell. Result: told costs,
    noiseless costs and values per block, ``ask_tell_us`` (mean per pair)."""
    config = RunConfig.model_validate(spec["config"])
    setup = resolve(config)
    adapter = setup.adapter
    pairs: list[float] = []  # seconds per ask/tell pair
    pending = [0.0]
    ask, tell = adapter.ask, adapter.tell

    def timed_ask():
        start = time.perf_counter()
        values = ask()
        pending[0] += time.perf_counter() - start
        return values

    def timed_tell(cost):
        start = time.perf_counter()
        tell(cost)
        pairs.append(pending[0] + time.perf_counter() - start)
        pending[0] = 0.0

    adapter.ask, adapter.tell = timed_ask, timed_tell  # instance attributes: this run only
    rows: list[BlockRow] = []
    aborted = None
    with setup.plant:
        try:
            run_online(setup, on_row=rows.append)
        except RunAborted as exc:
            aborted = str(exc)
    told = told_rows(rows)
    result = {
        "aborted": aborted,
        "costs": [r.told_cost for r in told],
        "noiseless": [r.noiseless_cost if r.valid else None for r in told],
        "values": {name: [r.values[name] for r in told] for name in setup.space.names},
        # the median pair: on a shared machine the mean is the scheduler's, not the adapter's
        "ask_tell_us": float(np.median(pairs)) * 1e6 if pairs else None,
    }
    return UnitResult(result, [block_row_to_dict(r) for r in rows])


def first_within(noiseless: np.ndarray, optimum: float, start: int = 1) -> int | None:
    """1-based first block b >= start whose window b..b+9 has a mean within 5 % of ``optimum``."""
    f = np.asarray(noiseless, dtype=float)
    threshold = optimum + WITHIN * abs(optimum)
    for b in range(start, len(f) + 1):
        window = f[b - 1:b - 1 + ARRIVAL_WINDOW]
        window = window[np.isfinite(window)]
        if window.size and window.mean() <= threshold:
            return b
    return None


@dataclass
class RunMetrics:
    blocks_to_5pct: int | None
    regret: float
    steady_excess_pct: float
    recovery_blocks: int | None
    ask_tell_us: float | None


def run_metrics(noiseless: Sequence[float | None], optimum: float, *, change_block: int | None = None,
                optimum_after: float | None = None, ask_tell_us: float | None = None) -> RunMetrics:
    """The metrics of one run (module docstring). Invalid blocks (None/NaN) count
    no regret and are left out of the means."""
    f = np.array([math.nan if v is None else v for v in noiseless], dtype=float)
    n = len(f)
    opt_after = optimum if optimum_after is None else optimum_after
    optima = np.full(n, optimum)
    if change_block is not None:
        optima[change_block - 1:] = opt_after
    valid = np.isfinite(f)
    regret = float((f[valid] - optima[valid]).sum())
    window = steady_state_window(n)
    tail = f[n - window:][valid[n - window:]]
    final_opt = opt_after if change_block is not None else optimum
    excess = float((tail.mean() - final_opt) / abs(final_opt) * 100) if tail.size else math.nan
    reached = first_within(f if change_block is None else f[:change_block - 1], optimum)
    recovery = None
    if change_block is not None:
        b = first_within(f, opt_after, change_block)
        recovery = None if b is None else b - change_block + 1
    return RunMetrics(reached, regret, excess, recovery, ask_tell_us)


def _median_iqr(values: Sequence[float | None]) -> tuple[float, float, float] | None:
    xs = np.array([v for v in values if v is not None and math.isfinite(v)], dtype=float)
    if not xs.size:
        return None
    q1, med, q3 = np.percentile(xs, [25, 50, 75])
    return float(med), float(q1), float(q3)


@dataclass
class CompareResult:
    config: RunConfig
    adapters: list[str]
    runs: int
    results: dict[str, dict]  # unit key -> compare_run_unit result
    optimum: float
    change_block: int | None = None
    optimum_after: float | None = None
    experiment_id: int | None = None

    def complete(self, adapter: str) -> list[dict]:
        return [self.results[unit_key(adapter, k)] for k in range(self.runs)
                if not self.results[unit_key(adapter, k)].get("aborted")]

    def noiseless(self, adapter: str) -> np.ndarray:
        """Runs x blocks of noiseless cost (NaN for invalid blocks) of the complete runs."""
        rows = [[math.nan if v is None else v for v in r["noiseless"]] for r in self.complete(adapter)]
        return np.array(rows, dtype=float).reshape(len(rows), -1)

    def metrics(self, adapter: str) -> list[RunMetrics]:
        return [run_metrics(r["noiseless"], self.optimum, change_block=self.change_block,
                            optimum_after=self.optimum_after, ask_tell_us=r.get("ask_tell_us"))
                for r in self.complete(adapter)]

    def summary(self) -> dict[str, dict]:
        """Per adapter: median and IQR of every metric, shares reaching 5 % and recovering."""
        out = {}
        for name in self.adapters:
            ms = self.metrics(name)
            entry = {
                "runs": len(ms),
                "aborted_runs": self.runs - len(ms),
                "blocks_to_5pct": _median_iqr([m.blocks_to_5pct for m in ms]),
                "regret": _median_iqr([m.regret for m in ms]),
                "steady_excess_pct": _median_iqr([m.steady_excess_pct for m in ms]),
                "max_steady_excess_pct": max((m.steady_excess_pct for m in ms), default=None),
                "reached_5pct_share": (sum(m.blocks_to_5pct is not None for m in ms) / len(ms)) if ms else None,
                "ask_tell_us": _median_iqr([m.ask_tell_us for m in ms]),
            }
            if self.change_block is not None:
                entry["recovery_blocks"] = _median_iqr([m.recovery_blocks for m in ms])
                entry["recovered_share"] = (sum(m.recovery_blocks is not None for m in ms) / len(ms)) if ms else None
                entry["max_recovery_blocks"] = max((m.recovery_blocks for m in ms if m.recovery_blocks is not None),
                                                   default=None)
            out[name] = entry
        return out

    # -- tables -------------------------------------------------------------------

    def _columns(self) -> list[tuple[str, str, str]]:
        """(key, header, format) of the table's metric columns."""
        cols = [("blocks_to_5pct", "blocks to 5 %", ".0f"), ("reached_5pct_share", "runs reaching 5 %", "share"),
                ("regret", "regret (CoT x blocks)", ".2f"), ("steady_excess_pct", "steady-state excess %", ".1f"),
                ("max_steady_excess_pct", "worst run's excess %", ".1f")]
        if self.change_block is not None:
            cols += [("recovery_blocks", "blocks to recover", ".0f"), ("recovered_share", "runs recovering", "share"),
                     ("max_recovery_blocks", "slowest recovery", ".0f")]
        cols.append(("ask_tell_us", "ask/tell (us)", ".1f"))
        return cols

    def markdown(self) -> str:
        summary = self.summary()
        cols = self._columns()
        lines = ["| adapter | " + " | ".join(h for _, h, _ in cols) + " |",
                 "|---|" + "---|" * len(cols)]
        for name in self.adapters:
            cells = []
            for key, _, fmt in cols:
                v = summary[name].get(key)
                if v is None:
                    cells.append("-")
                elif fmt == "share":
                    cells.append(f"{v * 100:.0f} %")
                elif isinstance(v, tuple):
                    med, q1, q3 = v
                    cells.append(f"{med:{fmt}} ({q1:{fmt}}-{q3:{fmt}})")
                else:
                    cells.append(f"{v:{fmt}}")
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
        return "\n".join(lines) + "\n"

    def csv(self) -> str:
        """One row per adapter: each metric's median, q1 and q3 (round-trip floats)."""
        summary = self.summary()
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        header = ["adapter", "runs", "aborted_runs"]
        for key, _, fmt in self._columns():
            header += [f"{key}_median", f"{key}_q1", f"{key}_q3"] if fmt != "share" and not key.startswith("max") \
                else [key]
        w.writerow(header)
        for name in self.adapters:
            s = summary[name]
            row: list[Any] = [name, s["runs"], s["aborted_runs"]]
            for key, _, fmt in self._columns():
                v = s.get(key)
                if fmt != "share" and not key.startswith("max"):
                    row += ["", "", ""] if v is None else [repr(x) for x in v]
                else:
                    row.append("" if v is None else repr(v))
            w.writerow(row)
        return buf.getvalue()

    def plot(self, path: Path, title: str = "") -> Path:
        """Median noiseless cost per block with its IQR band, one line per adapter."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(7.5, 4.5), dpi=120)
        tops = []
        for name in self.adapters:
            f = self.noiseless(name)
            if not f.size:
                continue
            q1, med, q3 = np.nanpercentile(f, [25, 50, 75], axis=0)
            blocks = np.arange(1, f.shape[1] + 1)
            (line,) = ax.plot(blocks, med, lw=1.2, label=name)
            ax.fill_between(blocks, q1, q3, color=line.get_color(), alpha=0.2, lw=0)
            tops.append(np.nanpercentile(q3, 98))
        if tops:  # a few wild probes would otherwise squash every line onto the optimum
            low = min(self.optimum, self.optimum_after or self.optimum)
            ax.set_ylim(low - 0.02 * abs(low), max(tops) + 0.05 * (max(tops) - low))
        ax.axhline(self.optimum, color="k", ls=":", lw=1, label=f"optimum {self.optimum:.4g}")
        if self.change_block is not None:
            ax.axvline(self.change_block, color="grey", ls="--", lw=1)
            if self.optimum_after is not None and self.optimum_after != self.optimum:
                ax.axhline(self.optimum_after, color="grey", ls=":", lw=1)
        ax.set_xlabel("block")
        ax.set_ylabel("noiseless cost")
        ax.set_title(title or f"{self.config.plant}: median over {self.runs} runs, IQR band")
        ax.legend(fontsize=8)
        fig.tight_layout()
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path)
        plt.close(fig)
        return path


def stored_optimum(store: RunStore, config: RunConfig) -> float | None:
    """The global minimum of the newest complete sweep of the same plant, plant
    settings (measurement noise aside) and gait settings in ``store``; None if none."""
    def key(cfg: dict) -> tuple:
        settings = {k: v for k, v in cfg.get("plant_settings", {}).items() if k != "cost_noise_std"}
        return cfg.get("plant"), cfg.get("gait"), repr(sorted(settings.items())), \
            repr(sorted(cfg.get("gait_settings", {}).items()))

    want = key(config.model_dump(mode="json"))
    for exp in reversed(store.list_experiments()):
        if exp.get("kind") != "sweep" or exp.get("status") != "complete":
            continue
        stats = exp.get("statistics") or {}
        cfg = (exp.get("config") or {}).get("run", {})
        if key(cfg) == want and stats.get("minima"):
            return float(stats["minima"][0]["cost"])
    return None


def run_compare(ctx, config: RunConfig, adapters: Sequence[str], runs: int, *, optimum: float,
                change_block: int | None = None, optimum_after: float | None = None,
                name: str | None = None, label: str = "compare") -> CompareResult:
    """Run every adapter ``runs`` times on ``config`` (an ExperimentContext's store and executor)."""
    units = compare_units(config, adapters, runs)
    identity = {"run": config.model_dump(mode="json"), "adapters": list(adapters), "runs": runs}
    exp_id, _ = ctx.store.open_experiment("compare", name or f"compare-{config.plant}", identity, config.seed,
                                          resume=ctx.resume)
    results = run_units(units, compare_run_unit, ctx.executor, ctx.store, exp_id, ctx._progress(label))
    result = CompareResult(config, list(adapters), runs, results, optimum, change_block, optimum_after, exp_id)
    ctx.store.set_statistics(exp_id, {"optimum": optimum, "change_block": change_block,
                                      "optimum_after": optimum_after, "adapters": result.summary()})
    ctx.store.set_status(exp_id, "complete")
    return result
