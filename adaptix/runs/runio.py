"""Run output: blocks.csv appended block by block, summary.json and other files written atomically.

Durability (docs/reliability.md): :class:`BlocksWriter` writes each told row
to the operating system with one ``write`` call the moment it is told, so
the row survives ``kill -9`` and any crash of Python or of the plant; it
calls ``fsync`` at most ``fsync_interval_s`` (1 s) after a row, and at
close, so an operating-system crash or power loss loses at most the last
second. A write that fails part-way (a full disk) is cut back to the last
whole row before the error is raised: the file never holds half a row.

Every file is created with mode 0666 filtered by the process's umask, as
``open()`` would create it.
"""

from __future__ import annotations

import csv
import dataclasses
import errno
import io
import json
import math
import os
import time
import uuid
from collections.abc import Sequence
from pathlib import Path

from .loop import BlockRow

#: The scalar BlockRow fields written as CSV columns, in order (after block,
#: attempt and the parameters; before the extras).
CSV_FIELDS = tuple(f.name for f in dataclasses.fields(BlockRow)
                   if f.name not in ("block", "attempt", "values", "extras"))


class OutputError(OSError):
    """A run's output could not be written (full disk, unwritable file); the message says which file."""


def _create(path: Path) -> int:
    """A new file, exclusive, mode 0666 & ~umask (mkstemp would make it 0600 whatever the umask)."""
    return os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view):]


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` so readers see the old file or the new one, never half."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex[:12]}.tmp")
    try:
        fd = _create(tmp)
        try:
            _write_all(fd, text.encode())
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def json_safe(obj):
    """NaN and infinities as None (JSON has no NaN), in nested dicts, lists and tuples; the rest as is."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    return obj


def write_json(path: Path, data: dict) -> None:
    atomic_write_text(path, json.dumps(data, indent=2, sort_keys=False, allow_nan=False) + "\n")


def _num(x: float) -> str:
    # repr() of a float is the shortest string that reads back to the same float.
    return "" if x is None or (isinstance(x, float) and math.isnan(x)) else repr(float(x))


def _cell(row: BlockRow, name: str) -> str:
    value = getattr(row, name)
    if isinstance(value, bool):
        return str(int(value))
    if isinstance(value, float):
        return _num(value)
    return str(value)


def blocks_header(parameter_names: Sequence[str], extras: Sequence[str] = ()) -> list[str]:
    """``blocks.csv`` columns: block, attempt, one per adapted parameter
    (working unit), the other BlockRow fields (:data:`CSV_FIELDS`), then
    the extras the plant reports, sorted."""
    return ["block", "attempt", *parameter_names, *CSV_FIELDS, *extras]


def _csv_line(cells: Sequence[str]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(cells)
    return buf.getvalue()


def _row_cells(row: BlockRow, parameter_names: Sequence[str], extras: Sequence[str]) -> list[str]:
    return [str(row.block), str(row.attempt), *(_num(row.values[n]) for n in parameter_names),
            *(_cell(row, name) for name in CSV_FIELDS), *(_num(row.extras.get(k, math.nan)) for k in extras)]


class BlocksWriter:
    """Appends rows to ``blocks.csv`` as they are told (see the module docstring).

    ``rows`` already in an existing file (a resumed run) are kept. A row
    with an extra the header lacks rewrites the file atomically with the
    wider header (rare: a plant reporting a new figure), then appending goes on.
    """

    def __init__(self, path: Path, parameter_names: Sequence[str], *, fsync_interval_s: float = 1.0,
                 append: bool = False):
        self.path = Path(path)
        self.parameter_names = list(parameter_names)
        self.fsync_interval_s = fsync_interval_s
        self._last_fsync = time.monotonic()
        self._dirty = False
        try:
            if append:
                with open(self.path, newline="") as fh:
                    header = next(csv.reader(fh))
                known = blocks_header(self.parameter_names)
                if header[:len(known)] != known:
                    raise OutputError(errno.EINVAL, f"{self.path} has columns {header}, not a run's {known}")
                self.extras = header[len(known):]
                self._fd = os.open(self.path, os.O_WRONLY | os.O_APPEND)
            else:
                self.extras = []
                self._fd = _create(self.path)
                self._write(_csv_line(blocks_header(self.parameter_names)))
                self.sync()
        except OutputError:
            raise
        except OSError as exc:
            raise output_error(self.path, exc) from None

    def _write(self, text: str) -> None:
        size = os.fstat(self._fd).st_size
        try:
            _write_all(self._fd, text.encode())
        except OSError:
            os.ftruncate(self._fd, size)  # no half row: back to the last whole one
            raise
        self._dirty = True

    def append(self, row: BlockRow) -> None:
        """Write one row now; fsync when the last fsync is ``fsync_interval_s`` old."""
        try:
            new = sorted(set(row.extras) - set(self.extras))
            if new:
                self._widen(new)
            self._write(_csv_line(_row_cells(row, self.parameter_names, self.extras)))
            if time.monotonic() - self._last_fsync >= self.fsync_interval_s:
                self.sync()
        except OSError as exc:
            raise output_error(self.path, exc) from None

    def _widen(self, new: list[str]) -> None:
        os.fsync(self._fd)
        with open(self.path, newline="") as fh:
            old = list(csv.reader(fh))
        width = len(old[0])
        self.extras = sorted({*self.extras, *new})
        header = blocks_header(self.parameter_names, self.extras)
        # the old extras keep their values, by name; the new ones are empty in the old rows
        old_names = old[0]
        lines = [_csv_line(header)]
        for cells in old[1:]:
            by_name = dict(zip(old_names, cells + [""] * (width - len(cells))))
            lines.append(_csv_line([by_name.get(name, "") for name in header]))
        os.close(self._fd)
        atomic_write_text(self.path, "".join(lines))
        self._fd = os.open(self.path, os.O_WRONLY | os.O_APPEND)

    def sync(self) -> None:
        if self._dirty:
            os.fsync(self._fd)
            self._dirty = False
        self._last_fsync = time.monotonic()

    def close(self) -> None:
        if self._fd < 0:
            return
        try:
            self.sync()
        except OSError as exc:
            raise output_error(self.path, exc) from None
        finally:
            os.close(self._fd)
            self._fd = -1


def output_error(path: Path, exc: OSError) -> OutputError:
    """``exc`` as an :class:`OutputError` naming ``path`` and, for ENOSPC, saying the disk is full."""
    reason = "the disk is full" if exc.errno in (errno.ENOSPC, errno.EDQUOT) else (exc.strerror or str(exc))
    return OutputError(exc.errno, f"cannot write {path}: {reason}")


def read_blocks_csv(path: Path) -> list[dict[str, str]]:
    """The rows of a ``blocks.csv`` as dicts of strings (column -> cell)."""
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def read_block_rows(path: Path, parameter_names: Sequence[str]) -> list[BlockRow]:
    """The rows of a ``blocks.csv`` as :class:`BlockRow` objects, numbers exact.

    A last line without its newline (only a power loss before the fsync can
    leave one) is not a row and is dropped.
    """
    text = Path(path).read_text()
    if text and not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]
    out = []
    types = {f.name: f.type for f in dataclasses.fields(BlockRow)}
    for cells in csv.DictReader(io.StringIO(text)):
        known = set(blocks_header(parameter_names))
        data = {"block": int(cells["block"]), "attempt": int(cells["attempt"]),
                "values": {n: float(cells[n]) for n in parameter_names},
                "extras": {k: float(v) for k, v in cells.items() if k not in known and v != ""}}
        for name in CSV_FIELDS:
            raw = cells[name]
            data[name] = (math.nan if raw == "" else float(raw)) if types[name] == "float" else \
                bool(int(raw)) if types[name] == "bool" else raw
        out.append(BlockRow(**data))
    return out
