"""The run store itself (:class:`RunStore`): opening a store file, experiments, their work units' results
and block records; claims on units and the CSV export are its two mixins (:mod:`.claims`, :mod:`.export`)."""

from __future__ import annotations

import functools
import json
import os
import sqlite3
import time
from collections.abc import Iterable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from ..loop import BlockRow
from ..provenance import package_versions, version_differences
from .claims import UnitClaims
from .codecs import (_canonical, _column_in, _column_out, _now, block_row_from_dict,
                     block_row_to_dict, config_differences, to_json)
from .errors import ConfigMismatchError, StoreDamagedError, StoreError, VersionMismatchError
from .export import CsvExport
from .schema import EXPERIMENT_STATUSES, _block_columns, check_tables, create_or_upgrade

DEFAULT_STORE_PATH = Path("adaptix-runs") / "adaptix.db"

#: What a damaged store file raises while it is read: SQLite's own errors, and a stored JSON text,
#: number or name that no longer decodes (issue 22's fuzzing found each).
_DAMAGE = (sqlite3.DatabaseError, ValueError, TypeError, KeyError)


def _reads_stored_data(method):
    """A read of stored rows: a damaged file ends in a StoreError that says so, never in an
    exception from deep inside sqlite3 or json."""
    @functools.wraps(method)
    def reading(self, *args, **kwargs):
        try:
            return method(self, *args, **kwargs)
        except StoreError:
            raise
        except _DAMAGE as exc:
            raise StoreDamagedError(f"run store {self.path} is damaged ({type(exc).__name__}: {exc}); "
                             "move it aside and start a new store (or restore a copy)") from None
    return reading


def default_store_path() -> Path:
    """The store every command and :func:`adaptix.runs.run.run_to_dir` use unless told
    otherwise: ``$ADAPTIX_STORE`` when set, else ``./adaptix-runs/adaptix.db``."""
    return Path(os.environ.get("ADAPTIX_STORE") or DEFAULT_STORE_PATH)


class RunStore(UnitClaims, CsvExport):
    """An open run store. Use as a context manager, or call :meth:`close`.

    ``busy_timeout_s`` is how long a write waits for another process's
    write to finish before giving up (seconds). One ``RunStore`` belongs to
    one thread; other processes open their own.
    """

    def __init__(self, path: str | Path = DEFAULT_STORE_PATH, *, busy_timeout_s: float = 60.0):
        self.path = Path(path)
        if self.path.is_dir():
            raise StoreError(f"run store {self.path} is a directory; give the path of a store file, "
                             f"e.g. {self.path / 'adaptix.db'}")
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise StoreError(f"cannot create the folder of run store {self.path}: {exc.strerror or exc}") from None
        if self.path.exists() and not os.access(self.path, os.R_OK | os.W_OK):
            raise StoreError(f"run store {self.path} is not readable and writable by this user")
        try:
            # isolation_level=None: no implicit transactions; every write below
            # is an explicit BEGIN IMMEDIATE ... COMMIT.
            self._conn = sqlite3.connect(self.path, timeout=busy_timeout_s, isolation_level=None)
        except sqlite3.Error as exc:
            raise StoreError(f"cannot open run store {self.path}: {exc}") from None
        try:
            self._conn.execute(f"PRAGMA busy_timeout = {int(busy_timeout_s * 1000)}")
            self._enable_wal(busy_timeout_s)
            self._conn.execute("PRAGMA foreign_keys = ON")
            with self._write() as conn:
                create_or_upgrade(conn, self.path)
            check_tables(self._conn, self.path)
        except StoreError:
            self._conn.close()
            raise
        except _DAMAGE as exc:  # SQLite's errors, and a damaged header's text that no longer decodes
            self._conn.close()
            raise StoreDamagedError(f"run store {self.path} is damaged or not an adaptix run store ({exc}); "
                             "move it aside and start a new store (or restore a copy)") from None
        except BaseException:
            self._conn.close()
            raise

    # -- connection plumbing ------------------------------------------------

    def _enable_wal(self, timeout_s: float) -> None:
        # Switching to WAL needs a moment of exclusive access; when another
        # process opens the same new store at that moment SQLite may answer
        # "locked" without calling the busy handler, so retry until the timeout.
        deadline = time.monotonic() + timeout_s
        while True:
            try:
                mode = self._conn.execute("PRAGMA journal_mode = WAL").fetchone()[0]
                break
            except sqlite3.OperationalError as exc:
                if "locked" not in str(exc) or time.monotonic() > deadline:
                    raise
                time.sleep(0.05)
        if mode.lower() != "wal":
            raise StoreError(f"{self.path}: cannot use WAL journal mode (got {mode!r}); "
                             "is it on a network file system?")

    @contextmanager
    def _write(self) -> Iterator[sqlite3.Connection]:
        """One write transaction; IMMEDIATE takes the write lock up front, so
        two writers queue on busy_timeout instead of deadlocking on an upgrade."""
        self._conn.execute("BEGIN IMMEDIATE")
        try:
            yield self._conn
        except BaseException:
            self._conn.execute("ROLLBACK")
            raise
        self._conn.execute("COMMIT")

    def close(self) -> None:
        self._conn.close()

    def __enter__(self) -> RunStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def integrity_check(self) -> str:
        """SQLite's ``PRAGMA integrity_check``: ``"ok"`` for a sound database."""
        return "\n".join(r[0] for r in self._conn.execute("PRAGMA integrity_check"))

    # -- experiments ----------------------------------------------------------

    def create_experiment(self, kind: str, name: str, config: Mapping[str, Any], seed: int, *,
                          versions: Mapping[str, str] | None = None) -> int:
        """A new experiment with status "running"; returns its id.

        ``config`` is the resolved config (JSON-able); ``versions`` (default:
        :func:`adaptix.runs.provenance.package_versions`; pass
        :func:`adaptix.runs.provenance.run_versions` to include the plugin
        distributions that take part) are recorded with it.
        """
        now = _now()
        versions = dict(package_versions() if versions is None else versions)
        with self._write() as conn:
            cur = conn.execute(
                "INSERT INTO experiments (kind, name, config_json, seed, versions_json, created_at, updated_at, status)"
                " VALUES (?, ?, ?, ?, ?, ?, ?, 'running')",
                (kind, name, to_json(_canonical(config)), int(seed), to_json(versions), now, now),
            )
            return int(cur.lastrowid)

    @_reads_stored_data
    def find_experiment(self, kind: str, name: str, config: Mapping[str, Any], *,
                        seed: int | None = None) -> int | None:
        """The newest experiment of this kind and name with this config (and
        seed, when given), or None when there is no experiment of that kind
        and name.

        Raises :class:`ConfigMismatchError`, naming what differs from the
        newest one, when experiments of that kind and name exist but none
        has this config: resuming would mix results of two configs.
        """
        given = _canonical(config)
        given_json = to_json(given)
        rows = self._conn.execute(
            "SELECT id, config_json, seed FROM experiments WHERE kind = ? AND name = ? ORDER BY id DESC",
            (kind, name),
        ).fetchall()
        for exp_id, config_json, stored_seed in rows:
            if config_json == given_json and (seed is None or stored_seed == seed):
                return int(exp_id)
        if not rows:
            return None
        exp_id, config_json, stored_seed = rows[0]
        differences = config_differences(json.loads(config_json), given)
        if seed is not None and stored_seed != seed:
            differences.append(f"seed: stored {stored_seed!r}, given {seed!r}")
        raise ConfigMismatchError(kind, name, int(exp_id), differences or ["(config JSON differs)"])

    def open_experiment(self, kind: str, name: str, config: Mapping[str, Any], seed: int, *,
                        resume: bool = False, versions: Mapping[str, str] | None = None,
                        allow_version_change: bool = False) -> tuple[int, bool]:
        """What ``--resume`` does: ``(id, resumed)``.

        With ``resume`` the matching experiment (see :meth:`find_experiment`)
        is set back to "running" and reused; without it, or when there is
        none to resume, a new experiment is created. A matching experiment
        whose recorded versions differ from ``versions`` (default: the
        installed packages) raises :class:`VersionMismatchError` unless
        ``allow_version_change``; when allowed, the experiment's versions
        become the new ones.
        """
        versions = dict(package_versions() if versions is None else versions)
        if resume:
            exp_id = self.find_experiment(kind, name, config, seed=seed)
            if exp_id is not None:
                differences = version_differences(self.experiment(exp_id)["versions"], versions)
                if differences and not allow_version_change:
                    raise VersionMismatchError(kind, name, exp_id, differences)
                with self._write() as conn:
                    self._update_experiment(conn, exp_id, "status = 'running', versions_json = ?",
                                            (to_json(versions),))
                return exp_id, True
        return self.create_experiment(kind, name, config, seed, versions=versions), False

    def set_status(self, exp_id: int, status: str) -> None:
        if status not in EXPERIMENT_STATUSES:
            raise ValueError(f"unknown experiment status {status!r}; one of {EXPERIMENT_STATUSES}")
        with self._write() as conn:
            self._update_experiment(conn, exp_id, "status = ?", (status,))

    def set_statistics(self, exp_id: int, stats: Mapping[str, Any]) -> None:
        """Replace the experiment's derived statistics (JSON-able)."""
        with self._write() as conn:
            self._update_experiment(conn, exp_id, "statistics_json = ?", (to_json(dict(stats)),))

    def _update_experiment(self, conn: sqlite3.Connection, exp_id: int, assignment: str, params: tuple) -> None:
        cur = conn.execute(f"UPDATE experiments SET {assignment}, updated_at = ? WHERE id = ?",
                           (*params, _now(), exp_id))
        if cur.rowcount != 1:
            raise StoreError(f"no experiment {exp_id} in {self.path}")

    @_reads_stored_data
    def experiment(self, exp_id: int) -> dict[str, Any]:
        """One experiment as a dict (see :meth:`list_experiments`)."""
        found = self._experiments("e.id = ?", (exp_id,))
        if not found:
            raise StoreError(f"no experiment {exp_id} in {self.path}")
        return found[0]

    @_reads_stored_data
    def list_experiments(self) -> list[dict[str, Any]]:
        """Every experiment, oldest first: id, kind, name, config, seed,
        versions, created_at, updated_at, status, statistics (None until
        set), and counts of its units_complete, units_failed, units_running
        (started, not finished: in flight or lost to a kill) and block_rows."""
        return self._experiments("1", ())

    def _experiments(self, where: str, params: tuple) -> list[dict[str, Any]]:
        rows = self._conn.execute(
            f"""SELECT e.id, e.kind, e.name, e.config_json, e.seed, e.versions_json, e.created_at,
                       e.updated_at, e.status, e.statistics_json,
                       (SELECT COUNT(*) FROM work_units u WHERE u.experiment_id = e.id AND u.status = 'complete'),
                       (SELECT COUNT(*) FROM work_units u WHERE u.experiment_id = e.id AND u.status = 'failed'),
                       (SELECT COUNT(*) FROM work_units u WHERE u.experiment_id = e.id AND u.status = 'running'),
                       (SELECT COUNT(*) FROM blocks b WHERE b.experiment_id = e.id)
                FROM experiments e WHERE {where} ORDER BY e.id""",
            params,
        ).fetchall()
        return [
            {
                "id": r[0], "kind": r[1], "name": r[2], "config": json.loads(r[3]), "seed": r[4],
                "versions": json.loads(r[5]), "created_at": r[6], "updated_at": r[7], "status": r[8],
                "statistics": None if r[9] is None else json.loads(r[9]),
                "units_complete": r[10], "units_failed": r[11], "units_running": r[12], "block_rows": r[13],
            }
            for r in rows
        ]

    def delete_experiment(self, exp_id: int) -> None:
        """Remove an experiment with all its units and block records."""
        with self._write() as conn:
            if conn.execute("DELETE FROM experiments WHERE id = ?", (exp_id,)).rowcount != 1:
                raise StoreError(f"no experiment {exp_id} in {self.path}")

    # -- work units ---------------------------------------------------------------

    def start_unit(self, exp_id: int, key: str) -> int:
        """Record that unit ``key`` was submitted (again); returns its attempt count.

        A completed unit keeps its result until :meth:`save_result` replaces it.
        """
        with self._write() as conn:
            conn.execute(
                "INSERT INTO work_units (experiment_id, unit_key, status, attempts, started_at)"
                " VALUES (?, ?, 'running', 1, ?)"
                " ON CONFLICT (experiment_id, unit_key) DO UPDATE SET attempts = attempts + 1,"
                " started_at = excluded.started_at,"
                " status = CASE WHEN status = 'complete' THEN status ELSE 'running' END",
                (exp_id, key, _now()),
            )
            return int(conn.execute("SELECT attempts FROM work_units WHERE experiment_id = ? AND unit_key = ?",
                                    (exp_id, key)).fetchone()[0])

    def save_result(self, exp_id: int, key: str, result: Mapping[str, Any],
                    blocks: Iterable[Mapping[str, Any] | BlockRow] | None = None) -> None:
        """Save a finished unit's result and its block records in ONE transaction.

        ``blocks`` are :func:`block_row_to_dict` dicts (or BlockRows); they
        replace any block records the unit had.
        """
        result_json = to_json(dict(result))
        columns = _block_columns()
        block_params = []
        for b in blocks or ():
            d = block_row_to_dict(b)
            block_params.append((exp_id, key, *(_column_in(name, d[name]) for name, _, _ in columns)))
        now = _now()
        with self._write() as conn:
            conn.execute(
                "INSERT INTO work_units (experiment_id, unit_key, status, result_json, error, attempts, started_at,"
                " finished_at) VALUES (?, ?, 'complete', ?, NULL, 1, ?, ?)"
                " ON CONFLICT (experiment_id, unit_key) DO UPDATE SET status = 'complete',"
                " result_json = excluded.result_json, error = NULL, finished_at = excluded.finished_at,"
                " owner = NULL",
                (exp_id, key, result_json, now, now),
            )
            conn.execute("DELETE FROM blocks WHERE experiment_id = ? AND unit_key = ?", (exp_id, key))
            conn.executemany(
                f"INSERT INTO blocks (experiment_id, unit_key, {', '.join(c for _, c, _ in columns)})"
                f" VALUES (?, ?, {', '.join('?' for _ in columns)})",
                block_params,
            )

    def save_failure(self, exp_id: int, key: str, error: str) -> None:
        """Mark unit ``key`` failed with ``error`` (text); a resume runs it again."""
        now = _now()
        with self._write() as conn:
            conn.execute(
                "INSERT INTO work_units (experiment_id, unit_key, status, error, attempts, started_at, finished_at)"
                " VALUES (?, ?, 'failed', ?, 1, ?, ?)"
                " ON CONFLICT (experiment_id, unit_key) DO UPDATE SET status = 'failed', error = excluded.error,"
                " result_json = NULL, finished_at = excluded.finished_at, owner = NULL",
                (exp_id, key, error, now, now),
            )
            conn.execute("DELETE FROM blocks WHERE experiment_id = ? AND unit_key = ?", (exp_id, key))

    @_reads_stored_data
    def completed_keys(self, exp_id: int) -> set[str]:
        return {r[0] for r in self._conn.execute(
            "SELECT unit_key FROM work_units WHERE experiment_id = ? AND status = 'complete'", (exp_id,))}

    @_reads_stored_data
    def results(self, exp_id: int) -> dict[str, dict[str, Any]]:
        """Every completed unit's result, sorted by key."""
        return {k: json.loads(v) for k, v in self._conn.execute(
            "SELECT unit_key, result_json FROM work_units WHERE experiment_id = ? AND status = 'complete'"
            " ORDER BY unit_key", (exp_id,))}

    @_reads_stored_data
    def units(self, exp_id: int) -> list[dict[str, Any]]:
        """Every unit's bookkeeping, sorted by key: unit_key, status, attempts
        (times submitted), error, started_at, finished_at."""
        cur = self._conn.execute(
            "SELECT unit_key, status, attempts, error, started_at, finished_at FROM work_units"
            " WHERE experiment_id = ? ORDER BY unit_key", (exp_id,))
        names = [c[0] for c in cur.description]
        return [dict(zip(names, r)) for r in cur]

    @_reads_stored_data
    def blocks(self, exp_id: int, key: str | None = None) -> list[dict[str, Any]]:
        """Block records as :func:`block_row_to_dict` dicts plus ``unit_key``,
        sorted by unit, block, attempt; one unit's when ``key`` is given."""
        where, params = ("experiment_id = ?", (exp_id,)) if key is None else \
            ("experiment_id = ? AND unit_key = ?", (exp_id, key))
        columns = _block_columns()
        out = []
        for r in self._conn.execute(
            f"SELECT unit_key, {', '.join(c for _, c, _ in columns)} FROM blocks WHERE {where}"
            " ORDER BY unit_key, block, attempt", params,
        ):
            out.append({"unit_key": r[0], **{name: _column_out(name, v) for (name, _, _), v in zip(columns, r[1:])}})
        return out

    @_reads_stored_data
    def block_rows(self, exp_id: int, key: str) -> list[BlockRow]:
        """One unit's block records as :class:`adaptix.runs.loop.BlockRow` objects."""
        return [block_row_from_dict(d) for d in self.blocks(exp_id, key)]

