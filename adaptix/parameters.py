"""Adaptable parameters: declaration, validation and unit conversion.

Physics runs in SI units; adapters work in each parameter's *working unit*
(the paper's deg and 1e5 Pa), in which gradients, step sizes ``c`` and
saturation scales ``S`` are expressed. The conversion happens at exactly one
boundary, :meth:`ParameterSpace.to_si`, called by the online loop before the
values reach a plant.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Iterator, Mapping

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator


#: Significant digits of every value printed with its unit (summaries, tables, plot labels).
SIGNIFICANT_DIGITS = 4

# a working unit that is a multiple of an SI unit, as the paper writes pressures: "1e5 Pa", "1e-3 m"
_SCALED_UNIT = re.compile(r"^\s*(?P<scale>[0-9.]+e[+-]?[0-9]+)\s+(?P<base>\S.*)$")


def _significant(x: float, digits: int) -> str:
    """``x`` to ``digits`` significant digits, trailing zeros dropped, the exponent as people write
    it (``2.763e5``, not ``2.763e+05``)."""
    text = f"{x:.{digits}g}"
    mantissa, e, exponent = text.partition("e")
    return f"{mantissa}e{int(exponent)}" if e else text


def format_quantity(value: float, unit: str, digits: int = SIGNIFICANT_DIGITS) -> str:
    """A value in its working unit, written as a person reads it: ``12.36 deg``, and a value in a
    scaled unit with the scale folded in (``2.763`` in ``1e5 Pa`` is ``2.763e5 Pa``), never a
    value followed by a unit that is itself a number. The working units adapters see are unchanged;
    this is only how they are printed."""
    if not math.isfinite(value):
        return f"{value} {unit}".strip()
    scaled = _SCALED_UNIT.match(unit)
    if scaled:
        return f"{_significant(value * float(scaled['scale']), digits)} {scaled['base']}"
    if unit in ("", "1"):
        return _significant(value, digits)
    return f"{_significant(value, digits)} {unit}"


def unit_label(unit: str) -> str:
    """A working unit as an axis or column label: ``deg``, and ``x1e5 Pa`` for a scaled unit (the
    paper's "x10^5 Pa": the numbers on the axis are multiples of 1e5 Pa)."""
    return f"x{unit.strip()}" if _SCALED_UNIT.match(unit) else unit


class ParameterSpec(BaseModel):
    """One adaptable parameter.

    Attributes:
        name: identifier used everywhere (config, CSV column, plant input).
        initial: start value, working unit.
        lower, upper: bounds of the stable subset adaptation is restricted to
            (paper Sec. 4.1.2), working unit.
        unit: label of the working unit, e.g. ``"deg"`` or ``"1e5 Pa"``.
        si_per_unit: SI value of one working unit (deg -> rad: pi/180;
            1e5 Pa -> Pa: 1e5).
        step: step scale ``c_i`` of the paper's update (Sec. 4.1.3), working unit.
        saturation: saturation scale ``S_i`` of Eqs. 10-11, 1/(cost per working unit).
        probe: probe step ``delta_i``, working unit; ``None`` means ``step``.
        description: free text with units and the paper's reference.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: str = Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]*$")
    initial: float
    lower: float
    upper: float
    unit: str = ""
    si_per_unit: float = 1.0
    step: float = Field(gt=0)
    saturation: float = Field(default=25.0, gt=0)
    probe: float | None = Field(default=None, gt=0)
    description: str = ""

    @field_validator("initial", "lower", "upper", "si_per_unit", "step", "saturation", "probe")
    @classmethod
    def _finite(cls, value: float | None) -> float | None:
        if value is not None and not math.isfinite(value):
            raise ValueError("must be finite")
        return value

    @model_validator(mode="after")
    def _ordered(self) -> ParameterSpec:
        if not self.lower < self.upper:
            raise ValueError(f"parameter {self.name!r}: lower ({self.lower}) must be below upper ({self.upper})")
        if not self.lower <= self.initial <= self.upper:
            raise ValueError(
                f"parameter {self.name!r}: initial ({self.initial}) must lie within "
                f"[lower, upper] = [{self.lower}, {self.upper}]"
            )
        if self.si_per_unit == 0:
            raise ValueError(f"parameter {self.name!r}: si_per_unit must be non-zero")
        return self

    @property
    def probe_step(self) -> float:
        """``delta_i``: the probe step, working unit."""
        return self.step if self.probe is None else self.probe

    def clip(self, value: float) -> float:
        """Project ``value`` onto ``[lower, upper]``."""
        return min(max(value, self.lower), self.upper)

    def with_overrides(self, **overrides: object) -> ParameterSpec:
        """A validated copy with some fields replaced (e.g. from a run config)."""
        data = self.model_dump()
        data.update({k: v for k, v in overrides.items() if v is not None})
        return ParameterSpec.model_validate(data)


class ParameterSpace:
    """An ordered set of adaptable parameters; the order is the update order."""

    def __init__(self, specs: Iterable[ParameterSpec]):
        self._specs: tuple[ParameterSpec, ...] = tuple(specs)
        names = [s.name for s in self._specs]
        duplicated = sorted({n for n in names if names.count(n) > 1})
        if duplicated:
            raise ValueError(f"parameter names declared twice: {', '.join(duplicated)}")
        if not self._specs:
            raise ValueError("a parameter space needs at least one parameter")
        self._index = {s.name: i for i, s in enumerate(self._specs)}

    def __len__(self) -> int:
        return len(self._specs)

    def __iter__(self) -> Iterator[ParameterSpec]:
        return iter(self._specs)

    def __getitem__(self, name: str) -> ParameterSpec:
        return self._specs[self._index[name]]

    def __contains__(self, name: object) -> bool:
        return name in self._index

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self._specs)

    @property
    def specs(self) -> tuple[ParameterSpec, ...]:
        return self._specs

    def initial(self) -> dict[str, float]:
        return {s.name: s.initial for s in self._specs}

    def to_si(self, values: Mapping[str, float]) -> dict[str, float]:
        """Working units -> SI, the one conversion boundary."""
        return {name: float(values[name]) * self[name].si_per_unit for name in self.names}

    def from_si(self, values_si: Mapping[str, float]) -> dict[str, float]:
        """SI -> working units."""
        return {name: float(values_si[name]) / self[name].si_per_unit for name in self.names}

    def check(self, values: Mapping[str, float]) -> None:
        """Raise ``ValueError`` unless ``values`` names every parameter, all inside bounds."""
        missing = [n for n in self.names if n not in values]
        if missing:
            raise ValueError(f"missing parameter values: {', '.join(missing)}")
        for spec in self._specs:
            v = float(values[spec.name])
            if not (math.isfinite(v) and spec.lower <= v <= spec.upper):
                raise ValueError(
                    f"parameter {spec.name!r} = {format_quantity(v, spec.unit)} is outside "
                    f"[{format_quantity(spec.lower, spec.unit)}, {format_quantity(spec.upper, spec.unit)}]"
                )

    def to_dicts(self) -> list[dict]:
        return [s.model_dump() for s in self._specs]
