"""Run output: blocks.csv and summary.json, written atomically."""

from __future__ import annotations

import csv
import io
import json
import math
import os
import tempfile
from collections.abc import Iterable, Sequence
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from .loop import BlockRow

TRACKED_PACKAGES = ("adaptix", "numpy", "pydantic", "pluggy", "dartpy", "pin")


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` so readers see the old file or the new one, never half."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w", newline="") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def package_versions(names: Iterable[str] = TRACKED_PACKAGES) -> dict[str, str]:
    out = {}
    for name in names:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            continue
    return out


def _num(x: float) -> str:
    # repr() of a float is the shortest string that reads back to the same float.
    return "" if x is None or (isinstance(x, float) and math.isnan(x)) else repr(float(x))


def blocks_csv(rows: Sequence[BlockRow], parameter_names: Sequence[str]) -> str:
    """``blocks.csv`` text: one row per block attempt, numbers at round-trip precision.

    Columns: block, attempt, one per adapted parameter (working unit), cost,
    valid, invalid_reason, told_cost, and duration_s, distance_m,
    mean_velocity_m_s and extras where the plant reports them.
    """
    optional = [c for c in ("duration_s", "distance_m", "mean_velocity_m_s")
                if any(math.isfinite(getattr(r, c)) for r in rows)]
    extras = sorted({k for r in rows for k in r.extras})
    header = ["block", "attempt", *parameter_names, "cost", "valid", "invalid_reason", "told_cost",
              *optional, *extras]
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(header)
    for r in rows:
        writer.writerow([
            r.block, r.attempt, *(_num(r.values[n]) for n in parameter_names), _num(r.cost),
            int(r.valid), r.invalid_reason, _num(r.told_cost),
            *(_num(getattr(r, c)) for c in optional), *(_num(r.extras.get(k, math.nan)) for k in extras),
        ])
    return buf.getvalue()


def read_blocks_csv(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def write_json(path: Path, data: dict) -> None:
    atomic_write_text(path, json.dumps(data, indent=2, sort_keys=False, allow_nan=False) + "\n")
