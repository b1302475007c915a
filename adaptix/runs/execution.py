"""Executors for work units, and the runner that feeds them and fills the run store.

A work unit (one online run, one grid point) is a pure function of
``(fn, spec)`` carrying its own seed, so its numbers do not depend on which
executor runs it, on how many workers there are, or on the order in which
units finish. Executors are plain :class:`concurrent.futures.Executor`
objects:

``local``
    a process pool over all cores (``spawn`` start method: DART and
    pinocchio do not survive ``fork`` after import, and every worker starts
    clean); rebuilt when a worker dies.
``dask``
    a ``dask.distributed`` cluster (optional extra ``adaptix[dask]``).
``serial``
    the units run one after another in the calling process, for debugging.

:func:`run_units` submits the units a store does not hold yet, saves each
result the moment it arrives (so ``kill -9`` loses only the units in
flight), retries units whose worker died, and returns every result sorted by
key.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import multiprocessing
import os
import signal
import threading
import time
import traceback
from collections import deque
from collections.abc import Callable, Mapping
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from typing import Any

from .store import RunStore, block_row_to_dict, to_json

EXECUTOR_KINDS = ("local", "dask", "serial")

#: How often run_units renews its claims on the units it computes (s); see adaptix.runs.store.CLAIM_LEASE_S.
HEARTBEAT_S = 60.0


@dataclass
class UnitResult:
    """What a unit function may return: its result (JSON-able dict) and,
    for an online run, its block records (:class:`adaptix.runs.loop.BlockRow`
    objects or :func:`adaptix.runs.store.block_row_to_dict` dicts). A unit
    function may also return the result dict alone."""

    result: dict[str, Any]
    blocks: list[dict[str, Any]] | None = field(default=None)


class UnitsFailed(RuntimeError):
    """Some units raised (or their workers kept dying); ``failures`` maps
    each such unit key to its error text. Every other unit's result is saved."""

    def __init__(self, failures: Mapping[str, str]):
        self.failures = dict(sorted(failures.items()))
        first = "\n".join(f"  {k}: {v.strip().splitlines()[-1] if v.strip() else v}"
                          for k, v in list(self.failures.items())[:5])
        more = f"\n  ... and {len(self.failures) - 5} more" if len(self.failures) > 5 else ""
        super().__init__(f"{len(self.failures)} work unit(s) failed:\n{first}{more}")


# -- executors -------------------------------------------------------------------


class Executor(cf.Executor):
    """A ``concurrent.futures.Executor`` that also says how many units to keep in
    flight (``slots``), can be rebuilt after a worker died (``restart``) and stopped
    without waiting for running units (``terminate``). :func:`run_units` takes any
    ``concurrent.futures.Executor``; these defaults are what a plain one gets."""

    #: Units to keep in flight; None: no limit.
    slots: int | None = None

    def restart(self) -> None:
        """Rebuild after a worker died; this one cannot."""
        raise BrokenProcessPool(
            f"a worker of the {type(self).__name__} died and it cannot be rebuilt; "
            "use adaptix.runs.execution.make_executor('local') for a pool that can"
        )

    def terminate(self) -> None:
        """Stop now; by default: shut down, cancelling what has not started."""
        self.shutdown(wait=False, cancel_futures=True)


class InProcessExecutor(Executor):
    """Runs each submitted call at once, in the calling thread.

    Hand-written rather than ``ThreadPoolExecutor(1)`` because a thread is not
    the calling process's main thread: Ctrl-C would not reach a running unit,
    breakpoints and profilers would have to follow another thread, and
    libraries that want the main thread (GUI viewers of a simulation) would
    refuse. KeyboardInterrupt and SystemExit propagate from :meth:`submit`;
    any other exception is held by the returned future, as with a pool.
    """

    slots = 1

    def __init__(self) -> None:
        self._shutdown = False

    def submit(self, fn, /, *args, **kwargs) -> cf.Future:
        if self._shutdown:
            raise RuntimeError("cannot schedule new futures after shutdown")
        future: cf.Future = cf.Future()
        future.set_running_or_notify_cancel()
        try:
            value = fn(*args, **kwargs)
        except Exception as exc:
            future.set_exception(exc)
        else:
            future.set_result(value)
        return future

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        self._shutdown = True


def usable_cores() -> int:
    """Cores this process may run on (its CPU affinity where the OS has one)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0)) or 1
    return os.cpu_count() or 1


def _worker_init() -> None:
    """Runs first in every local pool worker."""
    # Ctrl-C goes to the whole process group; the parent handles it and
    # terminates the workers, rather than each worker printing a traceback.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # A parent killed with SIGKILL cannot stop its workers, and a spawned
    # worker blocked on the task queue would then wait forever: exit as soon
    # as the parent is gone.
    parent = multiprocessing.parent_process()
    if parent is not None:
        threading.Thread(target=_exit_when_gone, args=(parent,), name="adaptix-parent-watch", daemon=True).start()


def _exit_when_gone(parent) -> None:
    parent.join()  # returns when the parent's sentinel closes, i.e. the parent died
    os._exit(1)


class LocalPoolExecutor(Executor):
    """A process pool of ``workers`` processes (``spawn`` start method) that
    can be rebuilt after a worker dies (:meth:`restart`) and stopped without
    waiting for running units (:meth:`terminate`)."""

    def __init__(self, workers: int | None = None):
        self.workers = workers or usable_cores()
        if self.workers < 1:
            raise ValueError(f"workers must be at least 1, not {workers}")
        self._context = multiprocessing.get_context("spawn")
        self._lock = threading.Lock()
        self._shutdown = False
        self._pool = self._new_pool()

    @property
    def slots(self) -> int:
        return self.workers

    def _new_pool(self) -> cf.ProcessPoolExecutor:
        return cf.ProcessPoolExecutor(self.workers, mp_context=self._context, initializer=_worker_init)

    def submit(self, fn, /, *args, **kwargs) -> cf.Future:
        with self._lock:
            if self._shutdown:
                raise RuntimeError("cannot schedule new futures after shutdown")
            return self._pool.submit(fn, *args, **kwargs)

    def restart(self) -> None:
        """Replace a broken pool (a worker died) by a fresh one."""
        with self._lock:
            if self._shutdown:
                raise RuntimeError("cannot restart a pool after shutdown")
            old, self._pool = self._pool, self._new_pool()
        _kill_pool(old)

    def terminate(self) -> None:
        """Stop now: cancel queued calls and kill running workers."""
        with self._lock:
            self._shutdown = True
            _kill_pool(self._pool)

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        with self._lock:
            self._shutdown = True
            self._pool.shutdown(wait=wait, cancel_futures=cancel_futures)


def _kill_pool(pool: cf.ProcessPoolExecutor) -> None:
    # ProcessPoolExecutor has no public way to stop running calls; its
    # worker processes are in the private ``_processes`` mapping.
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        if process.is_alive():
            process.terminate()
    for process in processes:
        process.join(timeout=5)
        if process.is_alive():
            process.kill()
            process.join(timeout=5)


class DaskExecutor(Executor):
    """Runs units on a ``dask.distributed`` cluster through the client's
    :class:`concurrent.futures.Executor` (``Client.get_executor``).

    Shutting it down closes the client, and the local cluster when this
    executor started one. Tasks are submitted with ``pure=False``: a unit
    resubmitted after its worker died must be a new task, not the failed
    one looked up by key.
    """

    def __init__(self, client, cluster=None):
        self.client = client
        self._cluster = cluster
        self._executor = client.get_executor(pure=False)

    @property
    def slots(self) -> int:
        # Twice the worker threads: the scheduler always has the next unit at
        # hand while results travel back, yet only a few units are in flight.
        threads = sum(self.client.nthreads().values())
        return 2 * max(1, threads)

    def submit(self, fn, /, *args, **kwargs) -> cf.Future:
        return self._executor.submit(fn, *args, **kwargs)

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        try:
            self._executor.shutdown(wait=wait and not cancel_futures)
        finally:
            self.client.close()
            if self._cluster is not None:
                self._cluster.close()

    def terminate(self) -> None:
        self.shutdown(wait=False, cancel_futures=True)


def make_executor(kind: str = "local", workers: int | None = None, scheduler: str | None = None) -> cf.Executor:
    """The executor for ``--executor KIND``.

    ``local``: a process pool of ``workers`` processes (default: every core).
    ``dask``: the Dask cluster whose scheduler listens at ``scheduler``
    (e.g. ``tcp://10.0.0.5:8786``); without an address, a local Dask cluster
    of ``workers`` single-threaded worker processes. ``serial``: in this
    process, one unit after another.
    """
    if kind == "local":
        if scheduler is not None:
            raise ValueError("a scheduler address applies to the dask executor only")
        return LocalPoolExecutor(workers)
    if kind == "serial":
        if scheduler is not None or workers not in (None, 1):
            raise ValueError("the serial executor runs one unit at a time in this process: no workers or scheduler")
        return InProcessExecutor()
    if kind == "dask":
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError as exc:
            raise RuntimeError(
                f"the dask executor needs dask.distributed ({exc}); install it with: pip install 'adaptix[dask]'"
            ) from None
        if scheduler is not None:
            if workers is not None:
                raise ValueError("with a scheduler address the cluster decides its workers; drop the worker count")
            return DaskExecutor(Client(scheduler))
        # Loopback only: a cluster for this machine needs no open network port.
        cluster = LocalCluster(n_workers=workers or usable_cores(), threads_per_worker=1, processes=True,
                               host="127.0.0.1", dashboard_address=None)
        try:
            return DaskExecutor(Client(cluster), cluster)
        except BaseException:
            cluster.close()
            raise
    raise ValueError(f"unknown executor {kind!r}; one of {', '.join(EXECUTOR_KINDS)}")


def executor_slots(executor: cf.Executor) -> int | None:
    """How many units to keep in flight on ``executor`` (None: no limit)."""
    if isinstance(executor, Executor):
        return executor.slots
    return getattr(executor, "_max_workers", None)  # a plain Process/ThreadPoolExecutor


# -- the unit runner ---------------------------------------------------------------


def call_unit(fn: Callable[[Any], Any] | None, spec: Any) -> UnitResult:
    """Run one unit (in a worker): ``fn(spec)``, or ``spec()`` when ``fn`` is None."""
    out = spec() if fn is None else fn(spec)
    if isinstance(out, UnitResult):
        result, blocks = out.result, out.blocks
    else:
        result, blocks = out, None
    if not isinstance(result, Mapping):
        raise TypeError(f"a unit must return a dict or a UnitResult, not {type(result).__name__}")
    # Checked here, so a result the store cannot hold fails its unit, not the whole run.
    try:
        to_json(dict(result))
    except (TypeError, ValueError) as exc:
        raise TypeError(f"a unit's result must be JSON-serialisable: {exc}") from None
    # Plain dicts travel back: smaller pickles than BlockRow objects, same fields.
    return UnitResult(dict(result), None if blocks is None else [block_row_to_dict(b) for b in blocks])


def _is_lost_worker(exc: BaseException) -> bool:
    """Did the unit fail because its worker process died (not because it raised)?"""
    # distributed.scheduler.KilledWorker, named rather than imported: dask is optional.
    return isinstance(exc, cf.BrokenExecutor) or type(exc).__name__ == "KilledWorker"


def run_units(
    units: Mapping[str, Any],
    fn: Callable[[Any], Any] | None,
    executor: cf.Executor,
    store: RunStore,
    exp_id: int,
    progress: Callable[[int, int], None] | None = None,
    max_retries: int = 2,
    poll_s: float = 1.0,
) -> dict[str, dict[str, Any]]:
    """Run every unit of ``units`` (key -> spec) that ``store`` has not
    completed for experiment ``exp_id``, and return all their results
    (key -> result dict, sorted by key, as read back from the store).

    Each unit is ``fn(spec)`` (or ``spec()`` when ``fn`` is None) and returns
    a dict or a :class:`UnitResult`; fn and spec must pickle for process and
    Dask executors. A result is saved, with its block records, in one
    transaction as soon as it arrives. ``progress(done, total)`` is called
    at the start and after each saved unit, counting units completed by an
    earlier, interrupted run.

    Each unit is claimed in the store before it is submitted
    (:meth:`adaptix.runs.store.RunStore.claim_unit`): a unit another live
    process is computing (two processes resuming one experiment) is not
    computed here; its result is awaited, polling every ``poll_s`` seconds,
    and the unit is taken over if that process dies. Claims are kept alive
    every :data:`HEARTBEAT_S` seconds.

    A unit whose worker died is run again, at most ``max_retries`` more
    times. When a local pool breaks with several units in flight it cannot
    tell whose worker died, so it rebuilds the pool and runs those units one
    at a time: only the unit that kills its worker is charged a retry. A
    unit that raises is not retried (units are deterministic); the others
    still run, then :class:`UnitsFailed` is raised and the experiment is
    marked "failed".

    On KeyboardInterrupt (or any error of the runner itself) pending units
    are cancelled, the executor is shut down without waiting for running
    units, the experiment is marked "interrupted" ("failed" for an error),
    and the exception propagates. Finished units stay saved; run again to
    resume. On success the experiment's status is left to the caller, which
    marks it "complete" once its statistics are saved.
    """
    if max_retries < 0:
        raise ValueError(f"max_retries must be >= 0, not {max_retries}")
    keys = sorted(units)
    total = len(keys)
    completed = store.completed_keys(exp_id)
    done = sum(1 for k in keys if k in completed)
    todo = deque(k for k in keys if k not in completed)
    elsewhere: set[str] = set()  # claimed by another live process: its result is awaited, not computed
    last_beat = time.monotonic()
    suspects: deque[str] = deque()  # lost in a pool break with others in flight: run alone
    deaths: dict[str, int] = {}  # worker deaths charged to each unit
    failures: dict[str, str] = {}
    in_flight: dict[cf.Future, str] = {}
    slots = executor_slots(executor) or max(1, len(todo))

    def submit(key: str) -> None:
        if not store.claim_unit(exp_id, key):
            elsewhere.add(key)
            return
        try:
            future = executor.submit(call_unit, fn, units[key])
        except cf.BrokenExecutor:
            _restart(executor)
            future = executor.submit(call_unit, fn, units[key])
        in_flight[future] = key

    def worker_died(key: str, exc: BaseException, run_alone: bool) -> None:
        deaths[key] = deaths.get(key, 0) + 1
        if deaths[key] > max_retries:
            message = f"its worker died {deaths[key]} times running it (last: {type(exc).__name__}: {exc})"
            failures[key] = message
            store.save_failure(exp_id, key, message)
        elif run_alone:
            suspects.appendleft(key)
        else:
            todo.appendleft(key)

    def await_others() -> None:
        """Wait for units another process computes; take over those it abandoned."""
        nonlocal done
        time.sleep(poll_s)
        now_complete = store.completed_keys(exp_id) & elsewhere
        held = store.claimed_elsewhere(exp_id, elsewhere)
        for key in sorted(elsewhere - now_complete - held):
            todo.append(key)  # its process died: claim and compute it here
        elsewhere.intersection_update(held - now_complete)
        done += len(now_complete)
        if progress and now_complete:
            progress(done, total)

    if progress:
        progress(done, total)
    try:
        while todo or suspects or in_flight or elsewhere:
            if suspects:
                if not in_flight:
                    submit(suspects.popleft())
            else:
                while todo and len(in_flight) < slots:
                    submit(todo.popleft())
            if not in_flight:
                if elsewhere and not todo and not suspects:
                    await_others()
                continue
            finished, _ = cf.wait(in_flight, timeout=HEARTBEAT_S, return_when=cf.FIRST_COMPLETED)
            if time.monotonic() - last_beat >= HEARTBEAT_S:
                store.heartbeat(exp_id)
                last_beat = time.monotonic()
            outcomes = {}
            for future in finished:
                outcomes[in_flight.pop(future)] = future
            if any(isinstance(_exception(f), cf.BrokenExecutor) for f in outcomes.values()):
                # A broken pool fails every call in flight; collect them all
                # before rebuilding it.
                rest, _ = cf.wait(in_flight)
                for future in rest:
                    outcomes[in_flight.pop(future)] = future
                _restart(executor)
            lost = []
            for key in sorted(outcomes):
                future = outcomes[key]
                exc = _exception(future)
                if exc is None:
                    out = future.result()
                    store.save_result(exp_id, key, out.result, out.blocks)
                    done += 1
                    if progress:
                        progress(done, total)
                elif _is_lost_worker(exc):
                    lost.append((key, exc))
                else:
                    message = "".join(traceback.format_exception(exc))
                    failures[key] = message
                    store.save_failure(exp_id, key, message)
            broken_pool = any(isinstance(exc, cf.BrokenExecutor) for _, exc in lost)
            if broken_pool and len(lost) > 1:
                # Whose worker died is unknown: no one is charged, all rerun alone.
                suspects.extend(key for key, _ in lost)
            else:
                for key, exc in lost:
                    worker_died(key, exc, run_alone=broken_pool)
    except BaseException as exc:
        for future in in_flight:
            future.cancel()
        _stop(executor)
        with contextlib.suppress(Exception):  # the original exception is the one to report
            store.release_claims(exp_id)
            store.set_status(exp_id, "interrupted" if isinstance(exc, KeyboardInterrupt) else "failed")
        raise
    if failures:
        store.set_status(exp_id, "failed")
        raise UnitsFailed(failures)
    results = store.results(exp_id)
    return {k: results[k] for k in keys}


def _exception(future: cf.Future) -> BaseException | None:
    """The future's exception, None for a result; a cancelled future (e.g. a
    Dask cluster that lost the task) counts as failed with CancelledError."""
    if future.cancelled():
        return cf.CancelledError("the executor cancelled this unit")
    return future.exception()


def _restart(executor: cf.Executor) -> None:
    if isinstance(executor, Executor):
        executor.restart()
        return
    Executor.restart(executor)  # a plain executor cannot be rebuilt: the same error


def _stop(executor: cf.Executor) -> None:
    """Shut ``executor`` down without waiting for running units."""
    if isinstance(executor, Executor):
        executor.terminate()
        return
    try:
        executor.shutdown(wait=False, cancel_futures=True)
    except TypeError:  # an Executor without cancel_futures
        executor.shutdown(wait=False)
