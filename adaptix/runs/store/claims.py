"""Claims on work units and their leases: which process computes a unit, so that two processes
resuming one experiment never compute it twice, and a claim of a dead process is taken over."""

from __future__ import annotations

import datetime as _dt
import os
import socket
import sqlite3
import uuid
from collections.abc import Callable, Iterable
from contextlib import AbstractContextManager
from pathlib import Path

from .codecs import _now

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


class UnitClaims:
    """The claim methods of :class:`adaptix.runs.store.RunStore` (which supplies ``_conn`` and ``_write``)."""

    _conn: sqlite3.Connection
    _write: Callable[[], AbstractContextManager[sqlite3.Connection]]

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
