"""examples/knee_figures.py's Solo-12 convergence tables (docs/knee.md section 6), read from CSVs:
the committed ones (what a clean checkout prints) and a small made-up one whose numbers are known."""

import csv
import importlib.util
from pathlib import Path

import pytest

from doc_tables import markdown_tables

ROOT = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("knee_figures", ROOT / "examples" / "knee_figures.py")
knee_figures = importlib.util.module_from_spec(spec)
spec.loader.exec_module(knee_figures)


def write_windows(path: Path, runs: dict[tuple[str, int], list[list[float]]], aborted: int | None = None) -> None:
    """Windows CSV rows: per (adapter, parameters) a list of runs, each its 50-block noiseless means; and an
    aborted run of the 5-parameter experiment after ``aborted`` blocks."""
    names = knee_figures.SOLO_PARAMETERS
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=["experiment", "adapter", "parameters", "run", "first_block",
                                               "last_block", "cot", "noiseless_cot", *names, "aborted"])
        writer.writeheader()
        for (adapter, n), by_run in runs.items():
            for run, means in enumerate(by_run):
                for w, cot in enumerate(means):
                    writer.writerow({"experiment": f"solo-knee-{n}-x", "adapter": adapter, "parameters": n, "run": run,
                                     "first_block": 50 * w + 1, "last_block": 50 * w + 50, "cot": cot,
                                     "noiseless_cot": cot, **{p: (1.0 if i < n else "") for i, p in enumerate(names)}})
        if aborted:
            writer.writerow({"experiment": "solo-knee-5-x", "adapter": "trend-spsa", "parameters": 5, "run": 3, "first_block": 1,
                             "last_block": aborted, "cot": 8.0, "noiseless_cot": 8.0, "aborted": "fell"})


def test_the_tables_give_the_convergence_check_the_excess_and_the_paired_interval(tmp_path):
    offline = tmp_path / "offline.csv"
    # two evaluations, one of them penalised for an invalid block (its loss the CoT + 20), and the best re-measured
    offline.write_text("generation,stride_angle,mean_cost,loss\n0,10,1.9,21.9\n0,10,2.1,2.1\nbest,10,2.0,2.0\n")
    flat = [3.0] * 6 + [2.2, 2.2, 2.1, 2.1, 2.0, 2.0]  # blocks 301-400: 2.2, 501-600: 2.0
    write_windows(tmp_path / "w.csv", {("trend-spsa", 4): [flat, flat, flat],
                                       ("trend-spsa", 5): [[c - d for c in flat] for d in (0.1, 0.2, 0.3)]},
                   aborted=40)
    weaker = tmp_path / "offline-weaker.csv"
    weaker.write_text("generation,stride_angle,mean_cost,loss\n0,12,2.2,2.2\nbest,12,2.3,2.3\n")
    text = knee_figures.solo_tables(tmp_path / "w.csv", [weaker, offline])  # the lower best counts
    assert "| offline | 2 | 2.100 | **2.000** | 10.0 |" in text and "| offline-weaker | 1 | 2.200 | 2.300 | 12.0 |" in text
    four = next(line for line in text.splitlines() if line.startswith("| solo-knee-4-x |"))
    # 2.0 against 2.2 two hundred blocks earlier: -9.1%; 2.0 is the offline best: +0.0%, 3 of 3 within 5%
    assert "| 3 x 600 | 2.000 +- 0.000 | -9.1% | +0.0% | 3/3 |" in four and four.endswith("| none |")
    five = next(line for line in text.splitlines() if line.startswith("| solo-knee-5-x |"))
    assert "| 3 x 600 |" in five and five.endswith("| run 3 at block 41 |")  # counted apart, not in the means
    # 5 minus 4 per run: -0.1, -0.2, -0.3; mean -0.2, 95% t half-width 4.303 x 0.1 / sqrt(3) = 0.248
    paired = next(line for line in text.splitlines() if line.startswith("| trend-spsa | -0.200"))
    assert "(-0.448 to +0.048) | 3 (runs 0, 1, 2) | 3/3 |" in paired


def test_a_clean_checkout_prints_the_committed_tables():
    windows = knee_figures.KNEE_DIR / "solo-knee-windows.csv"
    if not windows.is_file():
        pytest.skip("no committed windows CSV")
    text = knee_figures.solo_tables(windows, sorted(knee_figures.KNEE_DIR.glob("solo-knee-offline-4*.csv")))
    assert "| solo-knee-4-cma | cma | 4 |" in text and "| solo-knee-5-cma | cma | 5 |" in text
    assert "5 parameters minus 4" in text


def test_docs_knee_shows_the_tables_as_a_clean_checkout_prints_them():
    text = knee_figures.solo_tables(knee_figures.KNEE_DIR / "solo-knee-windows.csv",
                                    sorted(knee_figures.KNEE_DIR.glob("solo-knee-offline-4*.csv")))
    printed = markdown_tables(text)
    assert len(printed) == 3  # the offline searches, the adapters' runs, the paired 5 - 4 parameters
    doc = markdown_tables((ROOT / "docs" / "knee.md").read_text())
    missing = [table for table in printed if table not in doc]
    assert not missing, "docs/knee.md no longer shows these tables as examples/knee_figures.py prints them"
