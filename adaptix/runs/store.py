"""The run store: an embedded SQLite database of experiments and their work units.

One file (default ``./adaptix-runs/adaptix.db``) holds every experiment's
resolved config, seed, package versions, status and derived statistics, the
result of each of its work units (one online run, one grid point) and, for
online runs, one record per block attempt.

Every write is one transaction, so a reader (or a process resuming after
``kill -9``) sees a unit either fully saved, with all its block records, or
not at all. The database runs in WAL mode with a busy timeout, so two
processes writing to one store at once wait for each other instead of
failing with "database is locked".

Numbers round-trip exactly: REAL columns are IEEE doubles, and JSON is
written with ``repr`` floats (NaN and infinities as Python's ``json``
spells them). A NaN in a REAL column is stored as NULL (SQLite has no NaN)
and read back as NaN; a -0.0 in a REAL column comes back as 0.0 (SQLite
drops the sign of a zero), which compares equal.
"""

from __future__ import annotations

import csv
import dataclasses
import datetime as _dt
import io
import json
import math
import os
import socket
import sqlite3
import time
import uuid
from collections.abc import Iterable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

from .loop import BlockRow
from .provenance import package_versions, version_differences

DEFAULT_STORE_PATH = Path("adaptix-runs") / "adaptix.db"


def default_store_path() -> Path:
    """The store every command and :func:`adaptix.runs.run.run_to_dir` use unless told
    otherwise: ``$ADAPTIX_STORE`` when set, else ``./adaptix-runs/adaptix.db``."""
    return Path(os.environ.get("ADAPTIX_STORE") or DEFAULT_STORE_PATH)

#: Bumped when the schema changes; a store written by a newer adaptix is refused,
#: an older one is upgraded in place (see _MIGRATIONS).
SCHEMA_VERSION = 2


def _block_columns() -> list[tuple[str, str, str]]:
    """(BlockRow field, column, SQL type) for every BlockRow field, in field order:
    the store's block table is derived from :class:`adaptix.runs.loop.BlockRow`."""
    out = []
    for f in dataclasses.fields(BlockRow):
        if f.name in ("values", "extras"):
            out.append((f.name, f"{f.name}_json", "TEXT NOT NULL DEFAULT '{}'"))
        elif f.type == "float":
            out.append((f.name, f.name, "REAL"))
        elif f.type in ("int", "bool"):
            out.append((f.name, f.name, "INTEGER NOT NULL"))
        else:
            out.append((f.name, f.name, "TEXT NOT NULL DEFAULT ''"))
    return out


def _block_column_sql() -> str:
    return ",\n    ".join(f"{column} {sql_type}" for _, column, sql_type in _block_columns())

EXPERIMENT_STATUSES = ("running", "complete", "interrupted", "failed")
UNIT_STATUSES = ("running", "complete", "failed")

_SCHEMA = f"""
CREATE TABLE IF NOT EXISTS experiments (
    id INTEGER PRIMARY KEY,
    kind TEXT NOT NULL,
    name TEXT NOT NULL,
    config_json TEXT NOT NULL,
    seed INTEGER NOT NULL,
    versions_json TEXT NOT NULL,
    created_at TEXT NOT NULL,
    updated_at TEXT NOT NULL,
    status TEXT NOT NULL CHECK (status IN ({", ".join(repr(s) for s in EXPERIMENT_STATUSES)})),
    statistics_json TEXT
);
CREATE INDEX IF NOT EXISTS experiments_kind_name ON experiments (kind, name);

CREATE TABLE IF NOT EXISTS work_units (
    experiment_id INTEGER NOT NULL REFERENCES experiments (id) ON DELETE CASCADE,
    unit_key TEXT NOT NULL,
    status TEXT NOT NULL CHECK (status IN ({", ".join(repr(s) for s in UNIT_STATUSES)})),
    result_json TEXT,
    error TEXT,
    attempts INTEGER NOT NULL DEFAULT 0,
    started_at TEXT,
    finished_at TEXT,
    owner TEXT,
    heartbeat_at TEXT,
    PRIMARY KEY (experiment_id, unit_key)
);

CREATE TABLE IF NOT EXISTS blocks (
    experiment_id INTEGER NOT NULL,
    unit_key TEXT NOT NULL,
    {_block_column_sql()},
    PRIMARY KEY (experiment_id, unit_key, block, attempt),
    FOREIGN KEY (experiment_id, unit_key) REFERENCES work_units (experiment_id, unit_key) ON DELETE CASCADE
);
"""


class StoreError(RuntimeError):
    """The store cannot do what was asked; the message says why."""


#: Statements that upgrade a store from the previous schema version to each version.
_MIGRATIONS: dict[int, list[str]] = {
    2: [
        "ALTER TABLE blocks ADD COLUMN noiseless_cost REAL",
        "ALTER TABLE work_units ADD COLUMN owner TEXT",
        "ALTER TABLE work_units ADD COLUMN heartbeat_at TEXT",
    ],
}


class ConfigMismatchError(StoreError):
    """A resume whose config differs from the stored experiment's.

    ``differences`` lists one line per differing setting (dotted path,
    stored value, given value).
    """

    def __init__(self, kind: str, name: str, exp_id: int, differences: list[str]):
        self.differences = differences
        shown = differences[:20]
        more = f"\n  ... and {len(differences) - len(shown)} more" if len(differences) > len(shown) else ""
        super().__init__(
            f"cannot resume {kind} {name!r} (experiment {exp_id}): the config differs from the stored one:\n  "
            + "\n  ".join(shown) + more
            + "\nrun without --resume to start a new experiment, or use the stored config"
        )


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="milliseconds")


def _json_default(obj: Any) -> Any:
    # numpy scalars and arrays (not imported here): .item() / .tolist() give plain Python numbers.
    for method in ("item", "tolist"):
        if hasattr(obj, method):
            return getattr(obj, method)()
    raise TypeError(f"{type(obj).__name__} is not JSON serialisable")


def to_json(obj: Any) -> str:
    """Canonical JSON: sorted keys, ``repr`` floats (exact round trip), no spaces."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), default=_json_default)


def _canonical(config: Mapping[str, Any]) -> Any:
    # Through JSON and back, so tuples compare equal to lists and numpy scalars to floats.
    return json.loads(to_json(dict(config)))


def config_differences(stored: Any, given: Any, path: str = "") -> list[str]:
    """Lines ``path: stored X, given Y`` for every leaf where two configs differ."""
    where = path or "(config)"
    if isinstance(stored, dict) and isinstance(given, dict):
        out = []
        for key in sorted(set(stored) | set(given), key=str):
            sub = f"{path}.{key}" if path else str(key)
            if key not in stored:
                out.append(f"{sub}: not in the stored config, given {given[key]!r}")
            elif key not in given:
                out.append(f"{sub}: stored {stored[key]!r}, not in the given config")
            else:
                out.extend(config_differences(stored[key], given[key], sub))
        return out
    if isinstance(stored, list) and isinstance(given, list) and len(stored) == len(given):
        out = []
        for i, (a, b) in enumerate(zip(stored, given)):
            out.extend(config_differences(a, b, f"{path}[{i}]"))
        return out
    if type(stored) is not type(given) or stored != given:
        # NaN != NaN, but an identical NaN setting is no difference.
        if isinstance(stored, float) and isinstance(given, float) and math.isnan(stored) and math.isnan(given):
            return []
        return [f"{where}: stored {stored!r}, given {given!r}"]
    return []


def _real_in(x: float | None) -> float | None:
    if x is None:
        return None
    x = float(x)
    return None if math.isnan(x) else x


def _real_out(x: float | None) -> float:
    return math.nan if x is None else x


def _column_in(name: str, value: Any) -> Any:
    """A block_row_to_dict value as the store holds it."""
    if name in ("values", "extras"):
        return to_json(value)
    if isinstance(value, bool):
        return int(value)
    if isinstance(value, float):
        return _real_in(value)
    return value


def _column_out(name: str, value: Any) -> Any:
    if name in ("values", "extras"):
        return json.loads(value)
    kind = _BLOCK_FIELD_TYPES[name]
    if kind == "float":
        return _real_out(value)
    if kind == "bool":
        return bool(value)
    return value


_BLOCK_FIELD_TYPES = {f.name: f.type for f in dataclasses.fields(BlockRow)}


def block_row_to_dict(row: BlockRow | Mapping[str, Any]) -> dict[str, Any]:
    """A :class:`BlockRow` as a plain dict (picklable, JSON-able): its fields by name."""
    if isinstance(row, Mapping):
        return block_row_to_dict(block_row_from_dict(row))
    return {f.name: _FIELD_TYPES[f.type](getattr(row, f.name)) for f in dataclasses.fields(BlockRow)}


def block_row_from_dict(data: Mapping[str, Any]) -> BlockRow:
    """Inverse of :func:`block_row_to_dict`; absent optional fields take BlockRow's defaults."""
    return BlockRow(**{f.name: _FIELD_TYPES[f.type](data[f.name]) for f in dataclasses.fields(BlockRow)
                       if f.name in data})


def _float_dict(d: Mapping[str, Any]) -> dict[str, float]:
    return {str(k): float(v) for k, v in d.items()}


#: How each BlockRow field type is made plain (the annotations are strings: ``from __future__``).
_FIELD_TYPES = {"int": int, "float": float, "bool": bool, "str": str,
                "dict[str, float]": _float_dict}


class VersionMismatchError(StoreError):
    """A resume of an experiment whose units were computed by other package versions."""

    def __init__(self, kind: str, name: str, exp_id: int, differences: list[str]):
        self.differences = differences
        super().__init__(
            f"cannot resume {kind} {name!r} (experiment {exp_id}): its units were computed by other versions:\n  "
            + "\n  ".join(differences)
            + "\nmixing them could mix numbers of two codes; pass --allow-version-change to resume anyway, "
            "or run without --resume to start a new experiment"
        )


def _proc_state(pid: int) -> tuple[str, str] | None:
    """(state, start time) of process ``pid`` from /proc, or None where there is no /proc entry."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = text[text.rfind(")") + 2:].split()  # after "pid (comm) "
    return fields[0], fields[19]


def this_process_owner() -> str:
    """The claim tag of this process: ``host:pid:start:random``; the start time
    (from /proc, where there is one) tells a reused pid from the claimer."""
    global _OWNER
    pid = os.getpid()
    if _OWNER is None or _OWNER.split(":")[1] != str(pid):
        state = _proc_state(pid)
        _OWNER = f"{socket.gethostname()}:{pid}:{state[1] if state else '-'}:{uuid.uuid4().hex[:8]}"
    return _OWNER


_OWNER: str | None = None

#: A claim by a process on another host whose heartbeat is older than this is taken over (s).
CLAIM_LEASE_S = 600.0


def _owner_alive(owner: str, heartbeat_at: str | None) -> bool:
    host, pid, start, _ = (owner.split(":", 3) + ["", "", ""])[:4]
    if host == socket.gethostname():
        state = _proc_state(int(pid))
        if state is not None:  # gone, a zombie (killed, not yet reaped), or a reused pid: dead
            return state[0] != "Z" and start in (state[1], "-")
        if Path("/proc/self/stat").exists():
            return False  # /proc works here and has no such process
        try:
            os.kill(int(pid), 0)
        except ProcessLookupError:
            return False
        except PermissionError:  # another user's live process
            return True
        return True
    if heartbeat_at is None:
        return False
    age = _dt.datetime.now(_dt.timezone.utc) - _dt.datetime.fromisoformat(heartbeat_at)
    return age.total_seconds() < CLAIM_LEASE_S


class RunStore:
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
                found = conn.execute("PRAGMA user_version").fetchone()[0]
                if found > SCHEMA_VERSION:
                    raise StoreError(
                        f"{self.path} has schema version {found}, newer than this adaptix's "
                        f"{SCHEMA_VERSION}; upgrade adaptix to use it"
                    )
                if found == 0:
                    # One statement at a time: executescript() would commit the open transaction.
                    for statement in _SCHEMA.split(";"):
                        if statement.strip():
                            conn.execute(statement)
                else:
                    for version in range(found + 1, SCHEMA_VERSION + 1):
                        for statement in _MIGRATIONS[version]:
                            conn.execute(statement)
                if found != SCHEMA_VERSION:
                    conn.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
            self._check_tables()
        except sqlite3.DatabaseError as exc:
            self._conn.close()
            raise StoreError(f"run store {self.path} is damaged or not an adaptix run store ({exc}); "
                             "move it aside and start a new store (or restore a copy)") from None
        except BaseException:
            self._conn.close()
            raise

    def _check_tables(self) -> None:
        # Reads every table's first page and the schema: a file cut short or
        # overwritten fails here, at open, rather than in the middle of a run.
        names = {r[0] for r in self._conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
        missing = {"experiments", "work_units", "blocks"} - names
        if missing:
            raise StoreError(f"run store {self.path} lacks the table(s) {', '.join(sorted(missing))}: "
                             "it is not an adaptix run store")
        for table in ("experiments", "work_units", "blocks"):
            self._conn.execute(f"SELECT COUNT(*) FROM {table}").fetchone()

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

    def experiment(self, exp_id: int) -> dict[str, Any]:
        """One experiment as a dict (see :meth:`list_experiments`)."""
        found = self._experiments("e.id = ?", (exp_id,))
        if not found:
            raise StoreError(f"no experiment {exp_id} in {self.path}")
        return found[0]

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

    def claim_unit(self, exp_id: int, key: str, owner: str | None = None) -> bool:
        """Claim unit ``key`` for ``owner`` (default: this process) before computing it.

        True when the unit is now this owner's to compute: it is not
        complete, and no other live process holds it (a claim by a process
        that died, e.g. to ``kill -9``, is taken over; on another host a
        claim lapses when its heartbeat is older than :data:`CLAIM_LEASE_S`).
        False when it is complete or another live process computes it, so
        two processes resuming one experiment never compute a unit twice.
        """
        owner = owner or this_process_owner()
        now = _now()
        with self._write() as conn:
            found = conn.execute("SELECT status, owner, heartbeat_at FROM work_units"
                                 " WHERE experiment_id = ? AND unit_key = ?", (exp_id, key)).fetchone()
            if found is not None:
                status, holder, heartbeat = found
                if status == "complete":
                    return False
                if status == "running" and holder and holder != owner and _owner_alive(holder, heartbeat):
                    return False
            conn.execute(
                "INSERT INTO work_units (experiment_id, unit_key, status, attempts, started_at, owner, heartbeat_at)"
                " VALUES (?, ?, 'running', 1, ?, ?, ?)"
                " ON CONFLICT (experiment_id, unit_key) DO UPDATE SET attempts = attempts + 1,"
                " started_at = excluded.started_at, status = 'running', owner = excluded.owner,"
                " heartbeat_at = excluded.heartbeat_at",
                (exp_id, key, now, owner, now),
            )
            return True

    def heartbeat(self, exp_id: int, owner: str | None = None) -> None:
        """Keep this owner's claims on running units alive (see :meth:`claim_unit`)."""
        with self._write() as conn:
            conn.execute("UPDATE work_units SET heartbeat_at = ? WHERE experiment_id = ? AND owner = ?"
                         " AND status = 'running'", (_now(), exp_id, owner or this_process_owner()))

    def release_claims(self, exp_id: int, owner: str | None = None) -> None:
        """Give up this owner's claims on units it did not finish (an interrupt)."""
        with self._write() as conn:
            conn.execute("UPDATE work_units SET owner = NULL WHERE experiment_id = ? AND owner = ?"
                         " AND status = 'running'", (exp_id, owner or this_process_owner()))

    def claimed_elsewhere(self, exp_id: int, keys: Iterable[str], owner: str | None = None) -> set[str]:
        """Those of ``keys`` that another live process holds right now."""
        owner = owner or this_process_owner()
        wanted = set(keys)
        out = set()
        for key, holder, heartbeat in self._conn.execute(
                "SELECT unit_key, owner, heartbeat_at FROM work_units WHERE experiment_id = ?"
                " AND status = 'running' AND owner IS NOT NULL", (exp_id,)):
            if key in wanted and holder != owner and _owner_alive(holder, heartbeat):
                out.add(key)
        return out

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

    def completed_keys(self, exp_id: int) -> set[str]:
        return {r[0] for r in self._conn.execute(
            "SELECT unit_key FROM work_units WHERE experiment_id = ? AND status = 'complete'", (exp_id,))}

    def results(self, exp_id: int) -> dict[str, dict[str, Any]]:
        """Every completed unit's result, sorted by key."""
        return {k: json.loads(v) for k, v in self._conn.execute(
            "SELECT unit_key, result_json FROM work_units WHERE experiment_id = ? AND status = 'complete'"
            " ORDER BY unit_key", (exp_id,))}

    def units(self, exp_id: int) -> list[dict[str, Any]]:
        """Every unit's bookkeeping, sorted by key: unit_key, status, attempts
        (times submitted), error, started_at, finished_at."""
        cur = self._conn.execute(
            "SELECT unit_key, status, attempts, error, started_at, finished_at FROM work_units"
            " WHERE experiment_id = ? ORDER BY unit_key", (exp_id,))
        names = [c[0] for c in cur.description]
        return [dict(zip(names, r)) for r in cur]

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

    def block_rows(self, exp_id: int, key: str) -> list[BlockRow]:
        """One unit's block records as :class:`adaptix.runs.loop.BlockRow` objects."""
        return [block_row_from_dict(d) for d in self.blocks(exp_id, key)]

    # -- export ---------------------------------------------------------------------

    def export_csv(self, exp_id: int, path_or_file: str | Path | IO[str], what: str = "units") -> None:
        """Write an experiment's units or blocks as CSV, numbers at round-trip precision.

        ``what="units"``: one row per unit: unit_key, status, attempts,
        finished_at, then the result's fields (nested dicts flattened as
        ``a.b``, lists as JSON). ``what="blocks"``: one row per block
        attempt: unit_key, block, attempt, one column per parameter
        (working units), the other :class:`adaptix.runs.loop.BlockRow` fields
        (cost, valid, invalid_reason, told_cost, noiseless_cost, duration_s,
        distance_m, mean_velocity_m_s), then extras. Empty cell = NaN/absent.
        Raises :class:`StoreError` when there is no experiment ``exp_id``.
        """
        self.experiment(exp_id)  # a missing experiment is an error, not an empty CSV
        if what == "units":
            header, rows = self._unit_table(exp_id)
        elif what == "blocks":
            header, rows = self._block_table(exp_id)
        else:
            raise ValueError(f"what must be 'units' or 'blocks', not {what!r}")
        if isinstance(path_or_file, (str, Path)):
            from .runio import atomic_write_text

            buf = io.StringIO()
            _write_csv(buf, header, rows)
            atomic_write_text(Path(path_or_file), buf.getvalue())
        else:
            _write_csv(path_or_file, header, rows)

    def _unit_table(self, exp_id: int) -> tuple[list[str], list[list[Any]]]:
        units = self.units(exp_id)
        results = self.results(exp_id)
        flat = {k: _flatten(v) for k, v in results.items()}
        fields: list[str] = []
        for row in flat.values():
            fields.extend(f for f in row if f not in fields)
        header = ["unit_key", "status", "attempts", "finished_at", *fields]
        rows = [[u["unit_key"], u["status"], u["attempts"], u["finished_at"] or "",
                 *(flat.get(u["unit_key"], {}).get(f) for f in fields)] for u in units]
        return header, rows

    def _block_table(self, exp_id: int) -> tuple[list[str], list[list[Any]]]:
        records = self.blocks(exp_id)
        params: list[str] = []
        extras: list[str] = []
        for r in records:
            params.extend(p for p in r["values"] if p not in params)
            extras.extend(e for e in r["extras"] if e not in extras)
        scalars = [f.name for f in dataclasses.fields(BlockRow)
                   if f.name not in ("block", "attempt", "values", "extras")]
        header = ["unit_key", "block", "attempt", *params, *scalars, *extras]
        rows = [[r["unit_key"], r["block"], r["attempt"], *(r["values"].get(p) for p in params),
                 *(r[name] for name in scalars), *(r["extras"].get(e) for e in extras)] for r in records]
        return header, rows


def _flatten(obj: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in obj.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(_flatten(value, f"{name}."))
        elif isinstance(value, (list, tuple)):
            out[name] = to_json(value)
        else:
            out[name] = value
    return out


def _csv_cell(x: Any) -> Any:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return ""
    if isinstance(x, bool):
        return int(x)
    if isinstance(x, float):
        return repr(x)  # shortest string that reads back to the same float
    return x


def _write_csv(fh: IO[str], header: list[str], rows: list[list[Any]]) -> None:
    writer = csv.writer(fh, lineterminator="\n")
    writer.writerow(header)
    for row in rows:
        writer.writerow([_csv_cell(x) for x in row])
