"""Plugin hook specifications and the factory types they return.

A plugin is a module (or object) with functions marked ``@hookimpl`` and named
after the specs below. Each returns a mapping from a registry name to a
factory. Built-ins and third-party plugins register the same way; a third
party declares its module in the ``adaptix`` entry-point group::

    [project.entry-points.adaptix]
    myrobot = "myrobot.adaptix_plugin"

One convention for every factory: its settings or options mapping comes first
(``None`` meaning "all defaults"); an adapter factory also takes the parameter
space it adapts and the run's seed. A class whose ``__init__`` has that shape
is a factory (``Plant``, ``Gait`` and ``CostMetric`` subclasses all do). The
``adaptix_reproductions`` hook returns :class:`PaperConditions` objects, defined
here beside it.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol, TypeVar, cast

import pluggy

if TYPE_CHECKING:  # the interfaces import nothing from here; the names are for type checkers
    from .adapters.base import Adapter
    from .metrics import CostMetric
    from .parameters import ParameterSpace
    from .plant import Gait, Plant

PROJECT = "adaptix"

_F = TypeVar("_F", bound=Callable[..., Any])

# Typed as tox types its markers: a decorated function keeps its own signature (and the
# hook spec's return type below) for a type checker; at run time these are pluggy's markers.
hookspec = cast("Callable[[_F], _F]", pluggy.HookspecMarker(PROJECT))
#: Mark a plugin's hook implementations with this.
hookimpl = cast("Callable[[_F], _F]", pluggy.HookimplMarker(PROJECT))


class PlantFactory(Protocol):
    def __call__(self, settings: Mapping[str, Any] | None = None, /) -> Plant: ...


class GaitFactory(Protocol):
    def __call__(self, settings: Mapping[str, Any] | None = None, /) -> Gait: ...


class MetricFactory(Protocol):
    def __call__(self, options: Mapping[str, Any] | None = None, /) -> CostMetric: ...


class AdapterFactory(Protocol):
    def __call__(self, space: ParameterSpace, options: Mapping[str, Any] | None, seed: int, /) -> Adapter: ...


@dataclass(frozen=True)
class SettingsChange:
    """Plant and gait settings to set (each plugin's own names and units)."""

    plant_settings: dict[str, Any] = field(default_factory=dict)
    gait_settings: dict[str, Any] = field(default_factory=dict)


class PaperConditions(ABC):
    """How the paper's experiments map onto one plant: which of its parameters
    are r and P_td, and which settings give an operating condition of Table 2.

    A plugin provides one per plant through the ``adaptix_reproductions``
    hook, so ``adaptix reproduce`` knows no robot by name.
    """

    #: The adapted parameter playing the stride angle r (working unit deg).
    stride_angle: str = "stride_angle"
    #: The adapted parameter playing the touchdown pressure P_td (working unit 1e5 Pa).
    touchdown_pressure: str = "touchdown_pressure"
    #: What the report says the numbers were measured on.
    description: str = "a simulation"
    #: Where the plant's model choices behind departures from the paper are explained (the report links it).
    model_notes: str = ""

    @abstractmethod
    def condition(self, slope_deg: float, omega_deg_s: float, k_gnd_kn_m: float) -> SettingsChange:
        """The settings of one Table 2 condition: ground slope (deg), hip angular
        velocity (deg/s) and ground stiffness (kN/m)."""

    @abstractmethod
    def speed(self, omega_deg_s: float) -> SettingsChange:
        """The settings that change the hip angular velocity alone (Table 3's schedule step)."""


#: A benchmark prints its figures; it takes no arguments (``adaptix bench NAME`` runs it).
Benchmark = Callable[[], object]


@hookspec
def adaptix_plants() -> Mapping[str, PlantFactory]:
    """Plants this plugin provides, by name."""


@hookspec
def adaptix_gaits() -> Mapping[str, GaitFactory]:
    """Gaits this plugin provides, by name."""


@hookspec
def adaptix_metrics() -> Mapping[str, MetricFactory]:
    """Cost metrics this plugin provides, by name."""


@hookspec
def adaptix_adapters() -> Mapping[str, AdapterFactory]:
    """Adapters this plugin provides, by name."""


@hookspec
def adaptix_benchmarks() -> Mapping[str, Benchmark]:
    """Speed benchmarks this plugin provides, by name (``adaptix bench`` lists and runs them).

    A benchmark is a callable that prints its figures; ``adaptix bench --quick`` calls it with
    ``quick=True`` where it takes that keyword: a look in seconds, not a figure for the record."""


@hookspec
def adaptix_reproductions() -> Mapping[str, PaperConditions]:
    """How the paper's experiments map onto a plant, keyed by the plant's name
    (``adaptix reproduce`` looks up the run's plant here)."""
