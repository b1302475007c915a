"""Plugin hook specifications.

A plugin is a module (or object) with functions marked ``@hookimpl`` and named
after the specs below. Each returns a mapping from a registry name to a
factory. Built-ins and third-party plugins register the same way; a third
party declares its module in the ``adaptix`` entry-point group::

    [project.entry-points.adaptix]
    myrobot = "myrobot.adaptix_plugin"

Factories:
    plants:   ``factory(settings: Mapping | None) -> Plant`` (a Plant subclass works)
    gaits:    ``factory(settings: Mapping | None) -> Gait``
    metrics:  ``factory(**options) -> CostMetric``
    adapters: ``factory(space: ParameterSpace, options: Mapping | None, seed: int) -> Adapter``
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import pluggy

PROJECT = "adaptix"

hookspec = pluggy.HookspecMarker(PROJECT)
#: Mark a plugin's hook implementations with this.
hookimpl = pluggy.HookimplMarker(PROJECT)


@hookspec
def adaptix_plants() -> Mapping[str, Callable]:
    """Plants this plugin provides, by name."""


@hookspec
def adaptix_gaits() -> Mapping[str, Callable]:
    """Gaits this plugin provides, by name."""


@hookspec
def adaptix_metrics() -> Mapping[str, Callable]:
    """Cost metrics this plugin provides, by name."""


@hookspec
def adaptix_adapters() -> Mapping[str, Callable]:
    """Adapters this plugin provides, by name."""
