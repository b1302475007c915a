"""An experiment's units or block records as CSV, numbers at round-trip precision."""

from __future__ import annotations

import csv
import dataclasses
import io
import math
from collections.abc import Mapping
from pathlib import Path
from typing import IO, Any

from ..loop import BlockRow
from ..runio import atomic_write_text
from .codecs import to_json


class CsvExport:
    """The CSV export of :class:`adaptix.runs.store.RunStore` (which supplies ``experiment``, ``units``,
    ``results`` and ``blocks``)."""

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
