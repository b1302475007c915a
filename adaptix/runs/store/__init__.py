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

The package: the schema and its upgrades (:mod:`.schema`), how values are stored (:mod:`.codecs`), claims
on work units (:mod:`.claims`), the CSV export (:mod:`.export`), the errors (:mod:`.errors`) and the
store (:mod:`.store`). Its public names are importable from here.
"""

from __future__ import annotations

from ..provenance import version_differences
from .claims import CLAIM_LEASE_S, this_process_owner
from .codecs import block_row_from_dict, block_row_to_dict, config_differences, to_json
from .errors import ConfigMismatchError, StoreDamagedError, StoreError, VersionMismatchError
from .schema import EXPERIMENT_STATUSES, SCHEMA_VERSION, UNIT_STATUSES
from .store import DEFAULT_STORE_PATH, RunStore, default_store_path

__all__ = [
    "CLAIM_LEASE_S",
    "DEFAULT_STORE_PATH",
    "EXPERIMENT_STATUSES",
    "SCHEMA_VERSION",
    "UNIT_STATUSES",
    "ConfigMismatchError",
    "RunStore",
    "StoreDamagedError",
    "StoreError",
    "VersionMismatchError",
    "block_row_from_dict",
    "block_row_to_dict",
    "config_differences",
    "default_store_path",
    "this_process_owner",
    "to_json",
    "version_differences",
]
