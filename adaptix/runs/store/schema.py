"""The run store's SQLite schema, derived from :class:`adaptix.runs.loop.BlockRow`, and its upgrades
from older stores."""

from __future__ import annotations

import dataclasses
import sqlite3
from pathlib import Path

from ..loop import BlockRow
from .errors import StoreError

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


#: Statements that upgrade a store from the previous schema version to each version.
_MIGRATIONS: dict[int, list[str]] = {
    2: [
        "ALTER TABLE blocks ADD COLUMN noiseless_cost REAL",
        "ALTER TABLE work_units ADD COLUMN owner TEXT",
        "ALTER TABLE work_units ADD COLUMN heartbeat_at TEXT",
    ],
}


def create_or_upgrade(conn: sqlite3.Connection, path: Path) -> None:
    """Inside a write transaction: the tables of a new store, or an older store upgraded in place
    (:data:`_MIGRATIONS`); a store of a newer schema is refused (:class:`StoreError`)."""
    found = conn.execute("PRAGMA user_version").fetchone()[0]
    if found > SCHEMA_VERSION:
        raise StoreError(f"{path} has schema version {found}, newer than this adaptix's "
                         f"{SCHEMA_VERSION}; upgrade adaptix to use it")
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


def check_tables(conn: sqlite3.Connection, path: Path) -> None:
    """Read every table's first page and the schema: a file cut short or overwritten fails here, at
    open, rather than in the middle of a run."""
    names = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
    missing = {"experiments", "work_units", "blocks"} - names
    if missing:
        raise StoreError(f"run store {path} lacks the table(s) {', '.join(sorted(missing))}: "
                         "it is not an adaptix run store")
    for table in ("experiments", "work_units", "blocks"):
        conn.execute(f"SELECT COUNT(*) FROM {table}").fetchone()
