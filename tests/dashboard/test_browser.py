"""The dashboard in a real browser: headless Chromium driven by selenium.

Skipped with the reason where there is no Chromium and chromedriver (a laptop running the
README's test command); `.ci/run` installs them and sets ADAPTIX_REQUIRE_BROWSER=1, which
makes a missing browser a failure. Every wait is on the page's elements, never a sleep;
any console error of the page fails the test; each view's screenshot is saved in the
test's tmp folder.
"""

from __future__ import annotations

import io
import math
import os
import shutil
from pathlib import Path

import pytest

pytest.importorskip("starlette")
webdriver = pytest.importorskip("selenium.webdriver")

from selenium.webdriver.common.by import By  # noqa: E402
from selenium.webdriver.support.ui import WebDriverWait  # noqa: E402

from adaptix.dashboard import serving  # noqa: E402
from adaptix.runs.store import RunStore  # noqa: E402

from conftest import (BATCH_BLOCKS, RUN_BLOCKS, run_result, start_live_run, synthetic_rows, write_batch,  # noqa: E402
                      write_recorded_run)

WAIT_S = 20.0


def _browser_paths() -> tuple[str | None, str | None]:
    browser = next((shutil.which(n) for n in ("chromium", "chromium-browser", "google-chrome") if shutil.which(n)), None)
    return browser, shutil.which("chromedriver")


@pytest.fixture(scope="module")
def downloads(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("downloads")


@pytest.fixture(scope="module")
def driver(downloads):
    browser, chromedriver = _browser_paths()
    if browser is None or chromedriver is None:
        reason = "no Chromium and chromedriver here (Debian: apt-get install chromium chromium-driver)"
        if os.environ.get("ADAPTIX_REQUIRE_BROWSER") == "1":
            pytest.fail(f"ADAPTIX_REQUIRE_BROWSER=1 but {reason}")
        pytest.skip(reason)
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = browser
    for arg in ("--headless=new", "--no-sandbox", "--enable-unsafe-swiftshader", "--window-size=1400,1000",
                "--disable-dev-shm-usage"):
        options.add_argument(arg)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    options.add_experimental_option("prefs", {"download.default_directory": str(downloads),
                                              "download.prompt_for_download": False})
    d = webdriver.Chrome(options=options, service=Service(chromedriver))
    yield d
    d.quit()


@pytest.fixture(scope="module")
def site(store_path, tmp_path_factory):
    """The dashboard over a copy of the test store (the live test adds experiments to it)."""
    copy = tmp_path_factory.mktemp("browser-store") / "runs.db"
    shutil.copy(store_path, copy)
    with serving(copy) as url:
        yield url, copy


@pytest.fixture
def page(driver, site, tmp_path):
    """The driver, with the console checked after the test and a screenshot helper."""
    driver.get_log("browser")  # start from an empty log

    def shot(name: str) -> None:
        driver.save_screenshot(str(tmp_path / f"{name}.png"))

    yield driver, site[0], site[1], shot
    errors = [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]
    assert not errors, errors


def wait(driver, condition, message: str):
    return WebDriverWait(driver, WAIT_S, poll_frequency=0.05).until(lambda d: condition(d), message)


def points(driver, div: str, trace: int = 0) -> int:
    return driver.execute_script(
        f"const d = document.getElementById('{div}'); return d && d.data ? d.data[{trace}].x.length : -1;")


def test_the_runs_table_lists_the_stores_runs(page):
    driver, url, path, shot = page
    driver.get(url)
    with RunStore(path) as store:
        expected = [(str(e["id"]), e["kind"]) for e in store.list_experiments()]
    rows = wait(driver, lambda d: d.find_elements(By.CSS_SELECTOR, "tr.run-row") if len(
        d.find_elements(By.CSS_SELECTOR, "tr.run-row")) >= len(expected) else None, "the table never filled")
    cells = [r.find_elements(By.TAG_NAME, "td") for r in rows]
    assert [(c[1].text, c[2].text) for c in cells][:len(expected)] == expected
    assert cells[0][9].text == str(RUN_BLOCKS) and cells[0][12].text == "complete"
    driver.find_element(By.ID, "filter").send_keys("sweep")
    wait(driver, lambda d: d.find_element(By.ID, "runs-count").text.startswith("1 of"), "the filter kept other rows")
    assert [r.get_attribute("data-id") for r in rows if r.is_displayed()] == ["2"]
    shot("runs-filtered")
    driver.find_element(By.ID, "filter").clear()


def test_a_runs_cost_plot_has_a_point_per_block_and_the_views_draw(page):
    driver, url, path, shot = page
    driver.get(url + "#/exp/1")
    wait(driver, lambda d: points(d, "cost-plot") == RUN_BLOCKS, "the cost plot never had a point per block")
    assert points(driver, "cost-plot", 1) == RUN_BLOCKS  # the moving mean
    assert driver.execute_script("return document.getElementById('param-plot-0').layout.title.text") == \
        "stride_angle (deg)"
    wait(driver, lambda d: points(d, "path-plot", 3) == RUN_BLOCKS, "the run's path never reached the sweep's map")
    shot("run")
    driver.find_element(By.ID, "log-cost").click()
    wait(driver, lambda d: d.execute_script("return document.getElementById('cost-plot').layout.yaxis.type")
         == "log", "the log-scale box left the cost axis linear")
    driver.find_element(By.ID, "log-cost").click()
    driver.get(url + "#/exp/2")
    wait(driver, lambda d: points(d, "sweep-plot", 1) == 1, "the sweep's heat map never marked its minimum")
    assert points(driver, "sweep-plot", 2) == 1  # the other local minimum
    shot("sweep")
    driver.get(url + "#/exp/3")
    wait(driver, lambda d: points(d, "band-plot", 2) == 15, "the batch's band never drew")
    shot("montecarlo")
    driver.get(url + "#/exp/3/unit/run%3D0000")  # one run of the batch, with its Eq. 5 parts recorded
    wait(driver, lambda d: points(d, "panel-power-plot") == BATCH_BLOCKS, "the power parts never drew")
    assert driver.execute_script("return document.getElementById('panel-power-plot').data"
                                 ".map(t => [t.name, t.visible])") == \
        [["eq5_joule_w", True], ["eq5_joule_w_0", "legendonly"], ["eq5_joule_w_1", "legendonly"]]
    assert driver.execute_script("return document.getElementById('panel-extras-plot').data[0].name") == \
        "pitch_range_deg"
    shot("batch-run")
    driver.get(url + "#/overlay/1,3")
    wait(driver, lambda d: points(d, "overlay-cost-plot", 1) == 15, "the overlay never drew both")
    assert points(driver, "overlay-cost-plot", 0) == RUN_BLOCKS
    shot("overlay")


def test_a_run_started_while_the_page_is_open_appears_and_grows(page, tmp_path):
    driver, url, path, shot = page
    driver.get(url)
    wait(driver, lambda d: len(d.find_elements(By.CSS_SELECTOR, "tr.run-row")) >= 3, "the table never filled")
    rows = synthetic_rows(5, seed=5)
    exp_id, writer = start_live_run(path, tmp_path / "live-run", seed=5)
    row = f"tr.run-row[data-id='{exp_id}']"
    wait(driver, lambda d: d.find_elements(By.CSS_SELECTOR, row), "the new run never appeared in the table")
    assert driver.find_element(By.CSS_SELECTOR, row + " .status-running").text == "running"
    driver.get(url + f"#/exp/{exp_id}")
    for n, r in enumerate(rows, start=1):  # a block at a time, each once the page drew the one before
        writer.append(r)
        writer.sync()
        wait(driver, lambda d: points(d, "cost-plot") == n, f"block {n} never reached the plot")
        if n == 2:  # the user zooms in: the zoom holds while the curve grows (plotly's uirevision)
            driver.execute_script("Plotly.relayout('cost-plot', {'xaxis.range': [1.5, 2.5]})")
    assert driver.execute_script("return document.getElementById('cost-plot').layout.xaxis.range") == [1.5, 2.5]
    writer.close()
    shot("live-run")
    with RunStore(path) as store:  # the run ends: its blocks move to the store, the page keeps them
        store.save_result(exp_id, "run", run_result(rows), rows)
        store.set_status(exp_id, "complete")
    wait(driver, lambda d: d.find_elements(By.CSS_SELECTOR, "#exp-title .status-complete"), "never saw it complete")
    assert points(driver, "cost-plot") == len(rows)
    drawn = driver.execute_script("return document.getElementById('cost-plot').data[0].y")
    assert drawn == [r.told_cost for r in rows if math.isfinite(r.told_cost)]


def test_the_csv_download_is_the_stores_export(page, downloads):
    driver, url, path, shot = page
    with RunStore(path) as store:
        exp_id = write_batch(store, runs=2, blocks=5)
        expected = io.StringIO()
        store.export_csv(exp_id, expected, what="blocks")
    driver.get(url + f"#/exp/{exp_id}")
    link = wait(driver, lambda d: d.find_element(By.ID, "csv-blocks"), "no CSV link")
    link.click()
    target = downloads / f"experiment-{exp_id}-blocks.csv"
    wait(driver, lambda d: target.exists() and target.stat().st_size > 0, "the download never arrived")
    assert target.read_text() == expected.getvalue()


def test_a_panel_that_cannot_be_read_shows_its_error_and_the_rest_works(page):
    import sqlite3

    driver, url, path, shot = page
    with RunStore(path) as store:
        exp_id = write_batch(store, runs=2, blocks=5)
    conn = sqlite3.connect(path)  # another process damages this batch's results while the page is open
    conn.execute("UPDATE work_units SET result_json = '{\"costs\": [' WHERE experiment_id = ?", (exp_id,))
    conn.commit()
    conn.close()
    driver.get(url + f"#/exp/{exp_id}")
    error = wait(driver, lambda d: d.find_element(By.CSS_SELECTOR, "#panel-band .panel-error").text,
                 "the band's panel showed no error")
    assert error.startswith("cannot show this: the store could not be read")
    assert driver.find_elements(By.CSS_SELECTOR, "#units-table tr")  # the units panel still works
    shot("damaged-panel")
    driver.get_log("browser")  # the failed request's 500 is this test's point, not a page error


def test_a_recorded_block_plays_back_in_3d(page, tmp_path):
    driver, url, path, shot = page
    exp_id = write_recorded_run(path, tmp_path / "recorded-run", recorded=2)
    driver.get(url + f"#/exp/{exp_id}")
    wait(driver, lambda d: d.execute_script("const p = document.getElementById('play-plot');"
                                            "return p && p.data && p.data[0].type === 'scatter3d'"), "no 3-D view")
    frames = set()
    for _ in range(3):  # the frames advance on their own: wait for three different ones
        wait(driver, lambda d: d.execute_script("return document.getElementById('play-plot').dataset.frame")
             not in frames | {None}, "the playback stands still")
        frames.add(driver.execute_script("return document.getElementById('play-plot').dataset.frame"))
    names = driver.execute_script("return document.getElementById('play-plot').data.map(t => t.name)")
    assert names == ["trunk", "thigh", "foot", "foot on the ground", "ground"]
    shot("playback")

