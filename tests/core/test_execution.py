"""Executors and the unit runner: resume after a real kill -9, the same numbers
on every executor, worker deaths, failing units and Ctrl-C."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import experiment_helpers
from adaptix.runs.execution import InProcessExecutor, LocalPoolExecutor, UnitsFailed, make_executor, run_units
from adaptix.runs.store import RunStore
from experiment_helpers import executions, landscape_unit, make_units, same

HELPER_SCRIPT = Path(experiment_helpers.__file__)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """Results and block records of 6 units run serially in this process."""
    with RunStore(tmp_path_factory.mktemp("ref") / "ref.db") as store:
        exp_id = store.create_experiment("montecarlo", "reference", {}, seed=0)
        results = run_units(make_units(6), landscape_unit, InProcessExecutor(), store, exp_id)
        return results, store.blocks(exp_id)


def run_on(executor, tmp_path, units=None, **kw):
    """Run ``units`` (default: 6 plain ones) into a fresh store: results,
    block records and each unit's attempt count."""
    with RunStore(tmp_path / f"{time.monotonic_ns()}.db") as store:
        exp_id = store.create_experiment("montecarlo", "t", {}, seed=0)
        results = run_units(units or make_units(6), landscape_unit, executor, store, exp_id, **kw)
        return results, store.blocks(exp_id), {u["unit_key"]: u["attempts"] for u in store.units(exp_id)}


def process_group_members(pgid):
    """Pids of live (non-zombie) processes in process group ``pgid`` (Linux /proc)."""
    members = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2:].split()  # after "pid (comm) "
        if fields[0] != "Z" and int(fields[2]) == pgid:
            members.append(int(entry.name))
    return members


def test_serial_and_local_pools_of_1_and_2_workers_give_identical_results(reference, tmp_path):
    ref_results, ref_blocks = reference
    assert len(ref_results) == 6 and len(ref_blocks) == 6 * 20
    assert len({r["final_cost"] for r in ref_results.values()}) == 6  # distinct seeds, distinct numbers
    for workers in (1, 2):
        with make_executor("local", workers) as executor:
            results, blocks, _ = run_on(executor, tmp_path)
        assert list(results) == sorted(results)
        assert same(results, ref_results), f"local pool of {workers} differs from serial"
        assert same(blocks, ref_blocks)


def test_dask_local_cluster_gives_identical_results(reference, tmp_path):
    distributed = pytest.importorskip("dask.distributed", reason="dask[distributed] not installed (adaptix[dask])")
    ref_results, ref_blocks = reference
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        with make_executor("dask", scheduler=cluster.scheduler_address) as executor:
            assert executor.slots == 4  # 2 workers x 1 thread, twice over
            results, blocks, _ = run_on(executor, tmp_path)
            assert same(results, ref_results) and same(blocks, ref_blocks)

            # A worker process that dies is replaced by its nanny and the unit rescheduled.
            units = make_units(3, die_marker=str(tmp_path / "dask-died"), exec_dir=str(tmp_path))
            units = {k: v if k == "seed-0001" else {**v, "die_marker": None} for k, v in units.items()}
            results, _, _ = run_on(executor, tmp_path, units)
    assert (tmp_path / "dask-died").exists() and executions(tmp_path)["seed-0001"] == 2
    assert same(results, {k: ref_results[k] for k in units})


def test_dask_executor_with_its_own_local_cluster_closes_it(reference, tmp_path):
    pytest.importorskip("dask.distributed", reason="dask[distributed] not installed (adaptix[dask])")
    ref_results, _ = reference
    executor = make_executor("dask", workers=1)
    with executor:
        results, _, _ = run_on(executor, tmp_path, make_units(2))
    assert same(results, {k: ref_results[k] for k in results})
    assert executor._cluster.status.name == "closed" and executor.client.status == "closed"


def test_dask_executor_without_dask_says_how_to_install_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "dask.distributed", None)  # makes the import fail
    with pytest.raises(RuntimeError, match=r"pip install 'adaptix\[dask\]'"):
        make_executor("dask", scheduler="tcp://127.0.0.1:1")


def test_worker_that_dies_is_retried_and_the_experiment_completes(reference, tmp_path):
    ref_results, ref_blocks = reference
    marker = tmp_path / "died-once"
    exec_dir = tmp_path / "exec"
    exec_dir.mkdir()
    units = make_units(6, exec_dir=str(exec_dir))
    units["seed-0002"]["die_marker"] = str(marker)  # os._exit(1) on its first attempt only
    seen = []
    with make_executor("local", 2) as executor:
        results, blocks, attempts = run_on(executor, tmp_path, units, progress=lambda d, t: seen.append((d, t)))
    assert marker.exists() and executions(exec_dir)["seed-0002"] == 2
    assert same(results, ref_results) and same(blocks, ref_blocks)
    assert attempts["seed-0002"] == 2
    assert seen[0] == (0, 6) and seen[-1] == (6, 6) and [d for d, _ in seen] == list(range(7))


def test_unit_that_always_kills_its_worker_fails_alone(reference, tmp_path):
    ref_results, _ = reference
    units = make_units(4)
    units["seed-0001"].update(die_marker=str(tmp_path / "dies"), die_always=True)
    with make_executor("local", 2) as executor:
        with RunStore(tmp_path / "s.db") as store:
            exp_id = store.create_experiment("montecarlo", "t", {}, seed=0)
            with pytest.raises(UnitsFailed, match="seed-0001: its worker died 2 times") as info:
                run_units(units, landscape_unit, executor, store, exp_id, max_retries=1)
            # Its neighbours in the pool were lost with it, but reran and were never charged.
            assert list(info.value.failures) == ["seed-0001"]
            assert same(store.results(exp_id), {k: ref_results[k] for k in units if k != "seed-0001"})
            assert store.experiment(exp_id)["status"] == "failed"


def test_unit_that_raises_is_not_retried_and_a_rerun_completes_it(reference, tmp_path):
    ref_results, _ = reference
    exec_dir = tmp_path / "exec"
    exec_dir.mkdir()
    units = make_units(4, exec_dir=str(exec_dir))
    units["seed-0003"]["raise_error"] = True
    with RunStore(tmp_path / "s.db") as store:
        exp_id = store.create_experiment("montecarlo", "t", {}, seed=0)
        with pytest.raises(UnitsFailed, match="seed-0003: ValueError: unit seed-0003 was told to fail"):
            run_units(units, landscape_unit, make_executor("serial"), store, exp_id)
        assert executions(exec_dir)["seed-0003"] == 1
        [failed] = [u for u in store.units(exp_id) if u["status"] == "failed"]
        assert failed["unit_key"] == "seed-0003" and "Traceback" in failed["error"]
        assert store.completed_keys(exp_id) == {"seed-0000", "seed-0001", "seed-0002"}

        units["seed-0003"]["raise_error"] = False
        results = run_units(units, landscape_unit, make_executor("serial"), store, exp_id)
        assert same(results, {k: ref_results[k] for k in units})
        assert executions(exec_dir) == {k: 1 for k in units} | {"seed-0003": 2}


def test_keyboard_interrupt_cancels_stops_the_pool_and_marks_interrupted(tmp_path):
    executor = LocalPoolExecutor(2)
    workers = []

    def progress(done, total):
        # Ctrl-C arrives while two units run and four wait (as a KeyboardInterrupt in the main thread).
        workers.extend(p for p in executor._pool._processes.values() if p not in workers)
        if done == 2:
            raise KeyboardInterrupt

    with RunStore(tmp_path / "s.db") as store:
        exp_id = store.create_experiment("montecarlo", "t", {}, seed=0)
        with pytest.raises(KeyboardInterrupt):
            run_units(make_units(8, sleep_s=0.3), landscape_unit, executor, store, exp_id, progress=progress)
        assert store.experiment(exp_id)["status"] == "interrupted"
        assert len(store.completed_keys(exp_id)) == 2
    assert workers and not any(p.is_alive() for p in workers)
    with pytest.raises(RuntimeError, match="after shutdown"):
        executor.submit(print)


def test_keyboard_interrupt_in_a_serial_unit_marks_interrupted_and_a_resume_finishes(reference, tmp_path):
    ref_results, _ = reference
    units = make_units(4)
    units["seed-0002"]["interrupt"] = True
    with RunStore(tmp_path / "s.db") as store:
        exp_id = store.create_experiment("montecarlo", "t", {}, seed=0)
        with pytest.raises(KeyboardInterrupt):
            run_units(units, landscape_unit, make_executor("serial"), store, exp_id)
        assert store.experiment(exp_id)["status"] == "interrupted"
        assert store.completed_keys(exp_id) == {"seed-0000", "seed-0001"}
        units["seed-0002"]["interrupt"] = False
        seen = []
        results = run_units(units, landscape_unit, make_executor("serial"), store, exp_id,
                            progress=lambda d, t: seen.append((d, t)))
    assert seen == [(2, 4), (3, 4), (4, 4)]  # the resume counts what was already done
    assert same(results, {k: ref_results[k] for k in units})


def test_a_result_the_store_cannot_hold_fails_its_unit_only(tmp_path):
    units = {"good": {"x": 1.5}, "bad": {"x": object()}}
    with RunStore(tmp_path / "s.db") as store:
        exp_id = store.create_experiment("sweep", "t", {}, seed=0)
        with pytest.raises(UnitsFailed, match="bad: TypeError: a unit's result must be JSON-serialisable"):
            run_units(units, dict, make_executor("serial"), store, exp_id)
        assert store.results(exp_id) == {"good": {"x": 1.5}}


def test_serial_executor_runs_in_this_process():
    executor = make_executor("serial")
    assert executor.submit(os.getpid).result() == os.getpid()
    failing = executor.submit(int, "x")
    assert isinstance(failing.exception(), ValueError)
    with pytest.raises(ValueError, match="unknown executor 'gpu'"):
        make_executor("gpu")


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="checks leftover processes through /proc")
def test_resume_after_kill_9_recomputes_nothing_and_matches_an_uninterrupted_run(tmp_path):
    n_units = 40
    # The uninterrupted run: the same command, serial, in this process.
    assert experiment_helpers.main(["--store", str(tmp_path / "ref.db"), "--units", str(n_units),
                                    "--executor", "serial"]) == 0
    with RunStore(tmp_path / "ref.db") as ref:
        [ref_exp] = ref.list_experiments()
        ref_results, ref_blocks = ref.results(ref_exp["id"]), ref.blocks(ref_exp["id"])

    store_path, exec_dir = tmp_path / "killed.db", tmp_path / "exec"
    exec_dir.mkdir()
    command = [sys.executable, str(HELPER_SCRIPT), "--store", str(store_path), "--units", str(n_units),
               "--workers", "2", "--sleep", "0.15", "--exec-dir", str(exec_dir)]
    # Its own session, so the test can find every process it started (workers,
    # multiprocessing's resource tracker) by process group.
    proc = subprocess.Popen(command, start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        saved_before_kill = set()
        while len(saved_before_kill) < 6:
            assert proc.poll() is None, f"the run ended before the kill: {proc.stdout.read().decode()}"
            time.sleep(0.05)
            if store_path.exists():
                with RunStore(store_path) as store:
                    exps = store.list_experiments()
                    if exps:
                        saved_before_kill = store.completed_keys(exps[0]["id"])
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        with RunStore(store_path) as store:
            [exp] = store.list_experiments()
            saved_before_kill = store.completed_keys(exp["id"])  # every unit saved before it died
            assert exp["status"] == "running"  # no chance to say otherwise
        assert 6 <= len(saved_before_kill) < n_units, "the kill did not land mid-run"

        # The orphaned pool workers notice their parent is gone and exit.
        deadline = time.monotonic() + 60
        while process_group_members(proc.pid) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert process_group_members(proc.pid) == [], "processes left behind by the killed run"
    finally:
        if proc.poll() is None:
            proc.kill()
        leftover = process_group_members(proc.pid)
        if leftover:
            os.killpg(proc.pid, signal.SIGKILL)

    resumed = subprocess.run([*command, "--resume"], capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    with RunStore(store_path) as store:
        [exp] = store.list_experiments()  # resumed, not a new experiment
        assert exp["status"] == "complete" and exp["units_complete"] == n_units
        attempts = {u["unit_key"]: u["attempts"] for u in store.units(exp["id"])}
        results, blocks = store.results(exp["id"]), store.blocks(exp["id"])
        assert store.integrity_check() == "ok"
    runs = executions(exec_dir)
    assert set(runs) == set(ref_results)
    assert {k: runs[k] for k in saved_before_kill} == {k: 1 for k in saved_before_kill}, "a finished unit ran again"
    assert {k: attempts[k] for k in saved_before_kill} == {k: 1 for k in saved_before_kill}
    assert any(runs[k] == 2 for k in runs if k not in saved_before_kill), "no unit was in flight at the kill"
    assert same(results, ref_results) and same(blocks, ref_blocks)


def test_two_processes_resuming_one_experiment_never_compute_a_unit_twice(tmp_path):
    import subprocess
    import sys

    from experiment_helpers import EXPERIMENT_NAME, executions

    store_path = tmp_path / "runs.db"
    exec_dir = tmp_path / "exec"
    exec_dir.mkdir()
    with RunStore(store_path) as store:  # the interrupted experiment both will resume
        store.create_experiment("montecarlo", EXPERIMENT_NAME, {"units": 12, "blocks": 10}, seed=0)
    helper = Path(__file__).resolve().parents[1] / "experiment_helpers.py"
    cmd = [sys.executable, str(helper), "--store", str(store_path), "--units", "12", "--blocks", "10",
           "--executor", "serial", "--sleep", "0.15", "--exec-dir", str(exec_dir), "--resume"]
    procs = [subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    outputs = [p.communicate(timeout=120) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], outputs
    counts = executions(exec_dir)
    assert sorted(counts) == [f"seed-{k:04d}" for k in range(12)]
    assert set(counts.values()) == {1}  # every unit computed once, by one of the two
    with RunStore(store_path) as store:
        [exp] = store.list_experiments()
        assert exp["units_complete"] == 12 and exp["status"] == "complete"
