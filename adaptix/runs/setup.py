"""A run configuration resolved into live objects (:func:`adaptix.runs.resolve.resolve` builds it)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from ..adapters.base import Adapter
from ..metrics import CostMetric
from ..parameters import ParameterSpace, ParameterSpec
from ..plant import Gait, Plant
from .config import RunConfig


@dataclass
class Setup:
    """A configuration resolved into live objects, ready for the online loop."""

    config: RunConfig
    plant: Plant
    gait: Gait | None
    metric: CostMetric
    metric_name: str
    space: ParameterSpace  # the adapted parameters, in update order
    fixed: dict[str, float]  # every other parameter's value, working units
    all_specs: dict[str, ParameterSpec]
    adapter: Adapter
    #: ``{distribution: version}`` of the plugins whose plant, gait, adapter and metric take part.
    distributions: dict[str, str] = field(default_factory=dict)

    def values_si(self, adapted: Mapping[str, float]) -> dict[str, float]:
        """Every parameter's value in SI: the one unit boundary of a run."""
        values = {**self.fixed, **adapted}
        return ParameterSpace(self.all_specs[name] for name in values).to_si(values)

    def close(self) -> None:
        self.plant.close()
