"""How fast the dashboard shows a big store (issue 19.3 target: under 1 s each).

Run: python bench/bench_dashboard.py [--runs 1000] [--blocks 300] [--store PATH] [--repeats 3]

Writes (or reuses, with --store) a store of RUNS single runs of BLOCKS blocks each, as
`adaptix run --store` records them (one experiment of kind "run", one unit with every
block attempt), serves it on 127.0.0.1 and drives headless Chromium (Debian's chromium
and chromium-driver) to time, from the navigation to the drawn element:

- the runs table: from the navigation to all RUNS rows in its table;
- plotly.js (4.8 MB) loaded and parsed, which the page does in the background once the
  table is drawn;
- one run's page: from the table (plotly.js loaded) to its cost plot holding BLOCKS points;

timed by the page's own clock (performance marks the page sets when it has drawn them), so
the polling of this script does not count; and, without the browser, the two API answers
behind them. Each figure is the median of --repeats timings; the first (cold) is printed beside it.
"""

from __future__ import annotations

import argparse
import math
import statistics
import tempfile
import time
import urllib.request
from pathlib import Path

from adaptix.dashboard import serving
from adaptix.runs.loop import BlockRow
from adaptix.runs.store import RunStore


def write_store(path: Path, runs: int, blocks: int) -> None:
    """RUNS landscape-like runs of BLOCKS blocks: cost falling towards 0.25, two parameters."""
    with RunStore(path) as store:
        for k in range(runs):
            config = {"plant": "landscape", "gait": "trot", "adapter": "sgd-tanh", "blocks": blocks, "seed": k,
                      "plant_settings": {"slope_deg": float(k % 5)}, "gait_settings": {}, "schedule": []}
            exp_id = store.create_experiment("run", f"/runs/run-{k:04d}", config, seed=k)
            rows = []
            for b in range(1, blocks + 1):
                cost = 0.25 + 0.05 * math.exp(-b / 40) + 0.002 * math.sin(b * 0.7 + k)
                rows.append(BlockRow(b, 0, {"stride_angle": 12 + 0.01 * b, "touchdown_pressure": 4 - 0.002 * b},
                                     cost, True, told_cost=cost, noiseless_cost=cost, duration_s=2.85))
            store.save_result(exp_id, "run", {"status": "complete", "costs": [r.told_cost for r in rows]}, rows)
            store.set_status(exp_id, "complete")


def timed(fn, repeats: int) -> tuple[float, float]:
    """(first, median of the rest or the first) of the wall seconds ``fn()`` returns."""
    times = [fn() for _ in range(repeats)]
    return times[0], statistics.median(times[1:] or times)


def stopwatch(fn):
    def timed_call() -> float:
        start = time.perf_counter()
        fn()
        return time.perf_counter() - start
    return timed_call


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=1000)
    parser.add_argument("--blocks", type=int, default=300)
    parser.add_argument("--store", type=Path, help="store to reuse (written first if it does not exist)")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()

    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait

    with tempfile.TemporaryDirectory() as tmp:
        path = args.store or Path(tmp) / "big.db"
        if not path.exists():
            start = time.perf_counter()
            write_store(path, args.runs, args.blocks)
            print(f"wrote {args.runs} runs x {args.blocks} blocks in {time.perf_counter() - start:.1f} s "
                  f"({path.stat().st_size / 1e6:.0f} MB)")
        options = webdriver.ChromeOptions()
        for arg in ("--headless=new", "--no-sandbox", "--enable-unsafe-swiftshader", "--window-size=1400,1000"):
            options.add_argument(arg)
        driver = webdriver.Chrome(options=options, service=Service("/usr/bin/chromedriver"))
        try:
            with serving(path) as url:
                with RunStore(path) as store:
                    ids = [e["id"] for e in store.list_experiments()]
                middle = ids[len(ids) // 2]

                def api(route: str) -> None:
                    with urllib.request.urlopen(url + route) as response:
                        response.read()

                def mark(d, name: str) -> float | None:
                    """The page's last performance mark ``name`` (ms since the page's navigation)."""
                    return d.execute_script(f"const m = performance.getEntriesByName('{name}');"
                                            "return m.length ? m[m.length - 1].startTime : null")

                def table_drawn(d) -> bool:
                    return d.execute_script("return document.querySelectorAll('tr.run-row').length") == len(ids)

                def table() -> float:
                    """Navigation start to the table's rows in the page (the page's own clock)."""
                    driver.get("about:blank")
                    driver.get(url)
                    WebDriverWait(driver, 60, poll_frequency=0.1).until(table_drawn)
                    return mark(driver, "runs-table-drawn") / 1000

                def plotly_load() -> float:
                    """The table drawn to plotly.js loaded (the page fetches it then, in the background)."""
                    table()
                    WebDriverWait(driver, 60, poll_frequency=0.1).until(lambda d: mark(d, "plotly-loaded"))
                    return (mark(driver, "plotly-loaded") - mark(driver, "runs-table-drawn")) / 1000

                def run_page() -> float:
                    """From the table, as a user clicks a row, to the run's cost plot drawn with every block."""
                    plotly_load()
                    driver.execute_script(f"location.hash = '#/exp/{middle}'")
                    WebDriverWait(driver, 60, poll_frequency=0.1).until(lambda d: d.execute_script(
                        "const p = document.getElementById('cost-plot');"
                        f"return p && p.data && p.data[0].x.length === {args.blocks}"))
                    return (mark(driver, "cost-plot-drawn") - mark(driver, "route")) / 1000

                for label, fn in [("API: runs table (/api/experiments)", stopwatch(lambda: api("api/experiments"))),
                                  (f"API: one run's blocks (/api/experiments/{middle}/blocks)",
                                   stopwatch(lambda: api(f"api/experiments/{middle}/blocks?unit=run"))),
                                  (f"browser: runs table, {len(ids)} rows drawn", table),
                                  ("browser: plotly.js loaded in the background after the table", plotly_load),
                                  (f"browser: one run's page, cost plot of {args.blocks} points", run_page)]:
                    first, median = timed(fn, args.repeats)
                    print(f"{label}: {median:.3f} s (first {first:.3f} s)")
        finally:
            driver.quit()


if __name__ == "__main__":
    main()
