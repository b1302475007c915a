"""The run store: schema round trip, exact numbers, resume matching, atomic
unit saves, CSV export, and two processes writing at once."""

import csv
import io
import math
import multiprocessing
import os
import sqlite3

import pytest

from adaptix.runs.loop import BlockRow
from adaptix.runs.provenance import package_versions
from adaptix.runs.store import ConfigMismatchError, RunStore, StoreError, block_row_from_dict, block_row_to_dict
from experiment_helpers import same

# Floats that a lossy path (str() at limited digits, float32, text REAL) would change.
AWKWARD = [0.1 + 0.2, 1 / 3, 5e-324, 2.2250738585072014e-308, 1.7976931348623157e308, -1.5e-10,
           123456789.12345679, math.pi * 1e5]


def row(block, attempt=0, **kw):
    fields = dict(values={"stride_angle": AWKWARD[block % len(AWKWARD)], "touchdown_pressure": 1 / (block + 3)},
                  cost=AWKWARD[(block + 1) % len(AWKWARD)], valid=True, told_cost=1 / 7 + block,
                  duration_s=2.85, distance_m=0.1 + 0.2, mean_velocity_m_s=1 / 9, extras={"energy_j": 1 / 11})
    fields.update(kw)
    return BlockRow(block, attempt, **fields)


@pytest.fixture
def store(tmp_path):
    with RunStore(tmp_path / "runs" / "adaptix.db") as s:
        yield s


def test_schema_round_trip(store, tmp_path):
    config = {"plant": "landscape", "blocks": 300, "grid": {"r": [10.0, 25.0, 0.5]}, "adapt": ("a", "b")}
    exp_id = store.create_experiment("sweep", "fig3", config, seed=7)
    assert store.experiment(exp_id)["status"] == "running"
    store.set_statistics(exp_id, {"minimum": {"cost": AWKWARD[0], "r": 15.0}, "local_minima": [[1 / 3, 2.5]]})
    store.set_status(exp_id, "complete")
    with pytest.raises(ValueError, match="unknown experiment status"):
        store.set_status(exp_id, "done")
    with pytest.raises(StoreError, match="no experiment 999"):
        store.set_status(999, "complete")

    store.close()
    with RunStore(tmp_path / "runs" / "adaptix.db") as reopened:
        [exp] = reopened.list_experiments()
        assert exp["id"] == exp_id and exp["kind"] == "sweep" and exp["name"] == "fig3" and exp["seed"] == 7
        assert exp["config"] == {**config, "adapt": ["a", "b"]}  # JSON: tuples come back as lists
        assert exp["versions"] == package_versions() and "adaptix" in exp["versions"]
        assert exp["status"] == "complete"
        assert same(exp["statistics"], {"minimum": {"cost": AWKWARD[0], "r": 15.0}, "local_minima": [[1 / 3, 2.5]]})
        assert exp["created_at"] <= exp["updated_at"]
        assert (exp["units_complete"], exp["units_failed"], exp["units_running"], exp["block_rows"]) == (0, 0, 0, 0)
        journal = reopened._conn.execute("PRAGMA journal_mode").fetchone()[0]
        foreign_keys = reopened._conn.execute("PRAGMA foreign_keys").fetchone()[0]
        assert (journal, foreign_keys) == ("wal", 1)


def test_floats_round_trip_exactly_in_results_and_block_columns(store):
    exp_id = store.create_experiment("run", "floats", {"x": AWKWARD}, seed=1)
    result = {"values": AWKWARD, "nan": math.nan, "inf": math.inf, "neg_zero": -0.0, "nested": {"c": AWKWARD[1]}}
    rows = [row(b) for b in range(len(AWKWARD))]
    rows.append(row(len(AWKWARD), valid=False, cost=math.nan, invalid_reason="fell", told_cost=math.nan,
                    duration_s=-0.0, distance_m=math.inf))
    store.save_result(exp_id, "only", result, rows)
    assert same(store.results(exp_id), {"only": result})
    assert same(store.experiment(exp_id)["config"], {"x": AWKWARD})
    # SQLite keeps no sign on a REAL zero: -0.0 comes back from a REAL column as 0.0 (JSON keeps it).
    expected = [block_row_to_dict(r) for r in rows]
    expected[-1]["duration_s"] = 0.0
    assert same(store.blocks(exp_id, "only"), [{"unit_key": "only", **d} for d in expected])
    assert same([block_row_to_dict(r) for r in store.block_rows(exp_id, "only")], expected)


def test_block_row_dict_round_trip():
    r = row(3, attempt=1, invalid_reason="x", extras={})
    assert same(block_row_to_dict(block_row_from_dict(block_row_to_dict(r))), block_row_to_dict(r))
    # Optional fields absent from a dict take BlockRow's defaults.
    minimal = block_row_from_dict({"block": 1, "attempt": 0, "values": {"r": 1.0}, "cost": 0.5, "valid": True})
    assert minimal.invalid_reason == "" and math.isnan(minimal.told_cost) and minimal.extras == {}


def test_find_experiment_for_resume(store):
    config = {"plant": "landscape", "runs": 50, "plant_settings": {"omega": 105.0}}
    assert store.find_experiment("montecarlo", "t2", config) is None
    exp_id = store.create_experiment("montecarlo", "t2", config, seed=3)
    # Key order and tuple-vs-list do not matter; the JSON content does.
    assert store.find_experiment("montecarlo", "t2", {"runs": 50, "plant_settings": {"omega": 105.0},
                                                      "plant": "landscape"}) == exp_id
    assert store.find_experiment("montecarlo", "other-name", config) is None
    assert store.find_experiment("sweep", "t2", config) is None

    with pytest.raises(ConfigMismatchError, match="config differs") as info:
        store.find_experiment("montecarlo", "t2", {**config, "plant_settings": {"omega": 70.0}, "blocks": 300})
    assert info.value.differences == ["blocks: not in the stored config, given 300",
                                      "plant_settings.omega: stored 105.0, given 70.0"]
    with pytest.raises(ConfigMismatchError, match="seed: stored 3, given 4"):
        store.find_experiment("montecarlo", "t2", config, seed=4)

    store.set_status(exp_id, "interrupted")
    assert store.open_experiment("montecarlo", "t2", config, 3, resume=True) == (exp_id, True)
    assert store.experiment(exp_id)["status"] == "running"
    new_id, resumed = store.open_experiment("montecarlo", "t2", config, 3, resume=False)
    assert new_id != exp_id and not resumed
    # Two experiments of one name: resume picks the newest with a matching config.
    assert store.find_experiment("montecarlo", "t2", config) == new_id


def test_unit_lifecycle_and_atomic_save(store):
    exp_id = store.create_experiment("montecarlo", "units", {}, seed=1)
    assert store.start_unit(exp_id, "a") == 1
    assert store.start_unit(exp_id, "a") == 2  # resubmitted
    assert store.completed_keys(exp_id) == set()
    store.save_result(exp_id, "a", {"v": 1.0}, [row(1), row(2)])
    store.save_failure(exp_id, "b", "ValueError: boom")
    units = {u["unit_key"]: u for u in store.units(exp_id)}
    assert (units["a"]["status"], units["a"]["attempts"]) == ("complete", 2)
    assert (units["b"]["status"], units["b"]["error"]) == ("failed", "ValueError: boom")
    assert store.completed_keys(exp_id) == {"a"} and store.results(exp_id) == {"a": {"v": 1.0}}

    # The second block record repeats (block, attempt): the insert fails half way
    # and the whole save is rolled back, unit result and first block alike.
    with pytest.raises(sqlite3.IntegrityError):
        store.save_result(exp_id, "c", {"v": 3.0}, [row(1), row(1)])
    assert "c" not in store.completed_keys(exp_id)
    assert [b["unit_key"] for b in store.blocks(exp_id)] == ["a", "a"]

    # Saving a unit again replaces its result and its block records.
    store.save_result(exp_id, "a", {"v": 2.0}, [row(5)])
    assert store.results(exp_id) == {"a": {"v": 2.0}}
    assert [b["block"] for b in store.blocks(exp_id, "a")] == [5]

    store.delete_experiment(exp_id)
    assert store.list_experiments() == []
    assert store._conn.execute("SELECT COUNT(*) FROM blocks").fetchone()[0] == 0  # cascaded
    assert store._conn.execute("SELECT COUNT(*) FROM work_units").fetchone()[0] == 0


def test_export_csv_units_and_blocks(store, tmp_path):
    exp_id = store.create_experiment("sweep", "csv", {}, seed=1)
    store.save_result(exp_id, "r=15.000,p=2.500", {"cost": AWKWARD[0], "point": {"r": 15.0, "p": 2.5}}, [row(1)])
    store.save_result(exp_id, "r=10.000,p=2.500", {"cost": math.nan, "point": {"r": 10.0, "p": 2.5},
                                                   "costs": [1 / 3, 0.5]})
    store.start_unit(exp_id, "r=20.000,p=2.500")  # in flight: listed, no result
    path = tmp_path / "units.csv"
    store.export_csv(exp_id, path, what="units")
    with open(path, newline="") as fh:
        units = list(csv.DictReader(fh))
    assert [u["unit_key"] for u in units] == ["r=10.000,p=2.500", "r=15.000,p=2.500", "r=20.000,p=2.500"]
    assert float(units[1]["cost"]) == AWKWARD[0] and units[0]["cost"] == ""
    assert (units[1]["point.r"], units[1]["point.p"], units[0]["costs"]) == ("15.0", "2.5", "[0.3333333333333333,0.5]")
    assert units[2]["status"] == "running" and units[2]["cost"] == ""

    buf = io.StringIO()
    store.export_csv(exp_id, buf, what="blocks")
    [block] = list(csv.DictReader(io.StringIO(buf.getvalue())))
    expected = block_row_to_dict(row(1))
    assert block["unit_key"] == "r=15.000,p=2.500" and block["valid"] == "1"
    assert float(block["stride_angle"]) == expected["values"]["stride_angle"]
    assert float(block["cost"]) == expected["cost"] and float(block["energy_j"]) == expected["extras"]["energy_j"]
    with pytest.raises(ValueError, match="'units' or 'blocks'"):
        store.export_csv(exp_id, buf, what="points")


def test_newer_schema_is_refused(tmp_path):
    path = tmp_path / "adaptix.db"
    RunStore(path).close()
    with sqlite3.connect(path) as conn:
        conn.execute("PRAGMA user_version = 99")
    with pytest.raises(StoreError, match="schema version 99"):
        RunStore(path)


def test_two_processes_writing_at_once(tmp_path):
    from experiment_helpers import store_writer

    path = str(tmp_path / "shared.db")  # new: both writers also create the schema at once
    ctx = multiprocessing.get_context("spawn")
    start = ctx.Event()
    writers = [ctx.Process(target=store_writer, args=(path, w, 200, start)) for w in (1, 2)]
    for p in writers:
        p.start()
    start.set()
    for p in writers:
        p.join(timeout=120)
    try:
        assert [p.exitcode for p in writers] == [0, 0]
    finally:
        for p in writers:
            if p.is_alive():
                p.kill()
                p.join()
    with RunStore(path) as store:
        assert store.integrity_check() == "ok"
        experiments = {e["name"]: e for e in store.list_experiments()}
        assert set(experiments) == {"writer-1", "writer-2"}
        for w in (1, 2):
            exp = experiments[f"writer-{w}"]
            assert (exp["status"], exp["units_complete"], exp["block_rows"]) == ("complete", 200, 400)
            results = store.results(exp["id"])
            assert results == {f"u{i:04d}": {"writer": w, "i": i, "x": i / 7} for i in range(200)}


def test_claims_keep_two_processes_off_one_unit_and_lapse_when_the_holder_died(store):
    import socket

    from adaptix.runs.store import this_process_owner

    exp_id = store.create_experiment("montecarlo", "claims", {"n": 3}, seed=0)
    me = this_process_owner()
    assert store.claim_unit(exp_id, "a")
    assert store.claim_unit(exp_id, "a")  # the holder may claim its own unit again
    host = socket.gethostname()
    alive_elsewhere = f"{host}:1:-:other"  # pid 1 is alive: another process of this host
    assert not store.claim_unit(exp_id, "a", owner=alive_elsewhere)
    assert store.claimed_elsewhere(exp_id, ["a"], owner=alive_elsewhere) == {"a"}
    dead = f"{host}:{2 ** 22 + 12345}:-:gone"  # no such pid: its claim lapses at once
    assert store.claim_unit(exp_id, "b", owner=dead)
    assert store.claimed_elsewhere(exp_id, ["b"]) == set()
    assert store.claim_unit(exp_id, "b")
    reused = f"{host}:{os.getpid()}:1:old"  # this pid, but another start time: a reused pid, dead
    assert store.claim_unit(exp_id, "r", owner=reused) and store.claim_unit(exp_id, "r")
    import subprocess
    import sys
    import time

    from adaptix.runs.store.claims import _proc_state

    child = subprocess.Popen([sys.executable, "-c", "pass"])  # exits at once; not reaped yet: a zombie
    try:
        while (_proc_state(child.pid) or ("Z",))[0] != "Z":
            time.sleep(0.01)
        zombie = f"{host}:{child.pid}:{_proc_state(child.pid)[1]}:z"  # killed -9, say, and not yet waited for
        store._conn.execute("INSERT INTO work_units (experiment_id, unit_key, status, owner)"
                            " VALUES (?, 'z', 'running', ?)", (exp_id, zombie))
        assert store.claim_unit(exp_id, "z")
    finally:
        child.wait()
    far = "another-host:4242:-:x"  # another host: the claim holds while its heartbeat is fresh
    assert store.claim_unit(exp_id, "c", owner=far)
    assert not store.claim_unit(exp_id, "c")
    store._conn.execute("UPDATE work_units SET heartbeat_at = '2000-01-01T00:00:00.000+00:00' WHERE unit_key = 'c'")
    assert store.claim_unit(exp_id, "c")
    store.save_result(exp_id, "a", {"x": 1})
    assert not store.claim_unit(exp_id, "a")  # complete: nobody computes it again
    store.release_claims(exp_id)
    assert store.claimed_elsewhere(exp_id, ["b", "c"], owner=alive_elsewhere) == set()
    assert me == this_process_owner()


def test_resume_refuses_units_of_other_versions_unless_told(store):
    from adaptix.runs.store import VersionMismatchError

    config = {"runs": 4}
    exp_id = store.create_experiment("montecarlo", "mc", config, seed=1, versions={"adaptix": "0.0.1", "numpy": "1"})
    with pytest.raises(VersionMismatchError, match=r"adaptix: stored 0\.0\.1, installed 0\.2"):
        store.open_experiment("montecarlo", "mc", config, 1, resume=True, versions={"adaptix": "0.2", "numpy": "1"})
    assert store.open_experiment("montecarlo", "mc", config, 1, resume=True, versions={"adaptix": "0.2", "numpy": "1"},
                                 allow_version_change=True) == (exp_id, True)
    assert store.experiment(exp_id)["versions"] == {"adaptix": "0.2", "numpy": "1"}


def test_a_version_1_store_is_upgraded_in_place(tmp_path):
    path = tmp_path / "old.db"
    with RunStore(path) as s:
        exp_id = s.create_experiment("sweep", "old", {}, seed=0)
        s.save_result(exp_id, "u", {"x": 1}, [row(1)])
    with sqlite3.connect(path) as conn:  # what schema 1 had: no noiseless_cost, no claims
        conn.execute("ALTER TABLE blocks DROP COLUMN noiseless_cost")
        conn.execute("ALTER TABLE work_units DROP COLUMN owner")
        conn.execute("ALTER TABLE work_units DROP COLUMN heartbeat_at")
        conn.execute("PRAGMA user_version = 1")
    with RunStore(path) as s:
        [b] = s.blocks(exp_id)
        assert math.isnan(b["noiseless_cost"]) and b["cost"] == row(1).cost
        assert s.claim_unit(exp_id, "v")
        s.save_result(exp_id, "w", {"x": 2}, [row(2, noiseless_cost=0.25)])
        assert s.blocks(exp_id, "w")[0]["noiseless_cost"] == 0.25

