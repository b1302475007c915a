"""adaptix.experiments.offline: the unit box of declared bounds, and a seeded CMA-ES whose evaluations are work
units on the run store, so that a second call replays the first without computing anything."""

import numpy as np
import pytest

from adaptix.experiments.offline import SearchBox, cma_search, parse_point, write_rows
from adaptix.runs.config import RunConfig
from adaptix.runs.execution import make_executor
from adaptix.runs.store import RunStore

CALLS = []


def bowl_unit(spec):
    """A noiseless bowl with its minimum at (15 deg, 2.5e5 Pa), in the shape of a sweep point's result."""
    CALLS.append(spec["point"])
    r, p = spec["point"]["stride_angle"], spec["point"]["touchdown_pressure"]
    return {"point": spec["point"], "mean_cost": 0.25 + 0.001 * (r - 15) ** 2 + 0.01 * (p - 2.5) ** 2,
            "mean_velocity_m_s": 0.4, "invalid_blocks": 0}


def test_the_box_maps_working_values_to_the_unit_box_and_back():
    box = SearchBox.of(RunConfig(plant="landscape"), ["stride_angle", "touchdown_pressure"])
    assert box.point(box.unit({"stride_angle": 15.0, "touchdown_pressure": 2.5})) == {
        "stride_angle": 15.0, "touchdown_pressure": 2.5}
    assert box.point(box.unit()) == {"stride_angle": 12.0, "touchdown_pressure": 4.0}  # the declared initial values
    assert box.point(np.array([-1.0, 2.0])) == {"stride_angle": box.lower[0], "touchdown_pressure":
                                                box.lower[1] + box.span[1]}  # clipped to the box
    with pytest.raises(ValueError, match="not searched"):
        box.unit({"knee_stiffness": 3.0})
    assert parse_point("stride_angle=14,touchdown_pressure=2.75") == {"stride_angle": 14.0, "touchdown_pressure": 2.75}
    assert parse_point(None) == {}


def test_a_search_finds_the_bowl_and_resumes_from_the_store_without_computing(tmp_path):
    pytest.importorskip("cma")
    box = SearchBox.of(RunConfig(plant="landscape"), ["stride_angle", "touchdown_pressure"])

    def search(budget):
        with RunStore(tmp_path / "s.db") as store:
            exp_id, _ = store.open_experiment("search", "bowl", {"search": "cma"}, 1, resume=True)
            executor = make_executor("serial")
            try:
                return cma_search(store, exp_id, executor, box, box.unit(), sigma=0.3, popsize=8, seed=3,
                                  budget=budget, unit_spec=lambda v: {"point": v}, unit_fn=bowl_unit,
                                  loss=lambda r: r["mean_cost"], log=lambda text: None)
            finally:
                executor.shutdown()

    rows = search(96)
    best = min(rows, key=lambda row: row["loss"])
    assert len(rows) == 96 and len(CALLS) == 96
    assert best["stride_angle"] == pytest.approx(15.0, abs=1.0) and best["touchdown_pressure"] == pytest.approx(2.5, abs=0.2)
    CALLS.clear()
    assert search(96) == rows and CALLS == []  # every proposal replayed from the store
    longer = search(104)  # a larger budget extends it by one generation
    assert longer[:96] == rows and len(CALLS) == 8
    write_rows(tmp_path / "out" / "rows.csv", rows)
    assert (tmp_path / "out" / "rows.csv").read_text().splitlines()[0] == (
        "generation,stride_angle,touchdown_pressure,mean_cost,mean_velocity_m_s,invalid_blocks,loss")
