"""How values go into the run store and come back exactly: JSON with round-trip floats, REAL columns
with NaN as NULL, block rows as plain dicts, and the dotted differences of two configs."""

from __future__ import annotations

import dataclasses
import datetime as _dt
import json
import math
from collections.abc import Mapping
from typing import Any

from ..loop import BlockRow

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
