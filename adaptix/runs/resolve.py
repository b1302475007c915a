"""Resolution of a run configuration into live objects: plant, gait, metric, parameter space and adapter,
each built by its plugin's factory and checked against the others before the first block."""

from __future__ import annotations

import inspect
from collections.abc import Mapping

from pydantic import ValidationError

from ..parameters import ParameterSpace, ParameterSpec, format_quantity
from ..plant import Gait, GaitMismatchError, Plant, fit_gait
from ..registry import Registry, UnknownNameError, default_registry
from .config import ConfigError, RunConfig, format_validation_error
from .provenance import distributions_of
from .setup import Setup


def _accepted_settings(factory) -> list[str] | None:
    """The setting names a plugin factory accepts, where it declares them (a ``Settings`` or
    ``Options`` pydantic model on the class); None when it does not say."""
    for attribute in ("Settings", "Options"):
        model = getattr(factory, attribute, None)
        if isinstance(model, type) and hasattr(model, "model_fields"):
            return sorted(model.model_fields)
    return None


def _takes_no_settings(factory) -> bool:
    """True for a factory whose signature has no parameter at all (``__init__(self)``): a plugin of
    the first release's kind, which is built with no argument rather than with an empty mapping."""
    try:
        parameters = inspect.signature(factory).parameters.values()
    except (TypeError, ValueError):  # a builtin or C callable: assume the documented contract
        return False
    return not any(p.kind is not p.KEYWORD_ONLY for p in parameters)


def _build(kind: str, name: str, factory, settings: Mapping, where: str, registry: Registry):
    """``factory(settings)``, with every way a plugin cannot take the config's settings turned into a
    one-line ConfigError that names the plugin, its distribution, what it was given and what it accepts."""
    entry = registry.get(f"{kind}s", name)
    who = f"{kind} {name!r} (plugin {entry.plugin!r}, {entry.distribution})"
    accepted = _accepted_settings(factory)
    accepts = ("" if accepted is None else
               f"; it accepts: {', '.join(accepted)}" if accepted else "; it accepts no settings")
    given = ", ".join(sorted(settings)) or "no settings"
    if _takes_no_settings(factory):
        if settings:
            raise ConfigError(f"{who} takes no settings, but {where} gives {given}")
        factory_call = factory
    else:
        def factory_call():
            return factory(dict(settings))
    try:
        return factory_call()
    except ValidationError as exc:
        raise ConfigError(f"{format_validation_error(exc, where)}\n  {who}{accepts}") from None
    except TypeError as exc:  # a factory whose signature does not match what adaptix calls it with
        raise ConfigError(f"{who} cannot be built from {where} (given: {given}{accepts}): {exc}") from None
    except (OSError, ValueError) as exc:
        # a plugin that cannot be built from these settings (a missing or malformed data file, say):
        # report it as a config error rather than a traceback
        raise ConfigError(f"{kind} {name!r} could not be built from {where}: {exc}") from None


def gait_factory_for(registry, gait: str, senses_contact: bool):
    """The factory of gait ``gait`` on a plant that does (or does not) sense its feet's contacts: a gait
    that is another on such a plant (the bound: the reactive bound, ``Gait.contact_variant``) resolves to it."""
    factory = registry.factory("gaits", gait)
    if senses_contact and getattr(factory, "contact_variant", None):
        factory = registry.factory("gaits", factory.contact_variant)
    return factory


def resolve(config: RunConfig, registry: Registry | None = None, *, build_adapter: bool = True) -> Setup:
    """Build plant, gait, metric, parameter space and adapter; raise ConfigError."""
    registry = registry or default_registry()

    try:
        plant_factory = registry.factory("plants", config.plant)
        adapter_factory = registry.factory("adapters", config.adapter)
    except UnknownNameError as exc:
        raise ConfigError(str(exc)) from None

    plant = _build("plant", config.plant, plant_factory, config.plant_settings, "plant_settings", registry)
    try:
        gait = None
        if plant.requires_gait:
            if not config.gait:
                raise ConfigError(
                    f"plant {config.plant!r} needs a gait; available: {', '.join(registry.names('gaits'))}"
                )
            try:
                gait_factory = gait_factory_for(registry, config.gait, plant.senses_contact)
            except UnknownNameError as exc:
                raise ConfigError(str(exc)) from None
            gait = _build("gait", config.gait, gait_factory, config.gait_settings, "gait_settings", registry)
        elif config.gait_settings:
            raise ConfigError(f"gait_settings given but plant {config.plant!r} uses no gait")

        _check_schedule(config, plant, gait)
        metric_name = config.metric or plant.default_metric
        try:
            metric_factory = registry.factory("metrics", metric_name)
        except UnknownNameError as exc:
            raise ConfigError(str(exc)) from None
        metric = _build("metric", metric_name, metric_factory, config.metric_options, "metric_options", registry)

        declared: list[ParameterSpec] = (gait.parameters() if gait else []) + plant.parameters()
        specs: dict[str, ParameterSpec] = {}
        for spec in declared:
            if spec.name in specs:
                raise ConfigError(f"parameter {spec.name!r} is declared by both the gait and the plant")
            specs[spec.name] = spec
        gait_ranges = gait.plant_parameter_overrides.get(config.plant, {}) if gait else {}
        for name, override in gait_ranges.items():
            if name in specs:  # the ranges this gait walks in on this plant (Gait.plant_parameter_overrides)
                specs[name] = specs[name].with_overrides(**override)
        unknown = sorted(set(config.parameters) - set(specs))
        if unknown:
            raise ConfigError(f"parameters: unknown parameter(s) {unknown}; declared: {sorted(specs)}")
        for name, override in config.parameters.items():
            try:
                specs[name] = specs[name].with_overrides(**override.model_dump())
            except ValidationError as exc:
                raise ConfigError(format_validation_error(exc, f"parameters.{name}")) from None
        if gait is not None:  # a gait that does not fit the plant is an error before the first block
            try:
                everything = ParameterSpace(specs.values())
                fit_gait(plant, gait, everything.to_si(everything.initial()))
            except GaitMismatchError as exc:
                raise ConfigError(f"gait {config.gait!r} does not fit plant {config.plant!r}: {exc}") from None

        _check_safe_bounds(config, plant, specs)

        if config.adapt is not None:
            adapted = list(config.adapt)
        else:
            adapted = [*_default_adapted(gait), *_default_adapted(plant)]
        missing = [n for n in adapted if n not in specs]
        if missing:
            raise ConfigError(f"adapt: unknown parameter(s) {missing}; declared: {sorted(specs)}")
        if not adapted:
            raise ConfigError("nothing to adapt: set 'adapt' to a list of parameter names")
        space = ParameterSpace(specs[n] for n in adapted)
        fixed = {n: s.initial for n, s in specs.items() if n not in space}
        adapter = None
        if build_adapter:
            try:
                adapter = adapter_factory(space, config.adapter_options, config.seed)
            except ValidationError as exc:
                raise ConfigError(format_validation_error(exc, "adapter_options")) from None
            except ValueError as exc:
                raise ConfigError(f"adapter_options: {exc}") from None
        distributions = distributions_of([plant, gait, metric, adapter_factory] if gait else
                                         [plant, metric, adapter_factory])
        return Setup(config, plant, gait, metric, metric_name, space, fixed, specs, adapter, distributions)
    except BaseException:
        plant.close()
        raise


def _default_adapted(component: Plant | Gait | None) -> list[str]:
    if component is None:
        return []
    if component.default_adapted is None:
        return [s.name for s in component.parameters()]
    return list(component.default_adapted)


def _check_schedule(config: RunConfig, plant: Plant, gait: Gait | None) -> None:
    """Every schedule step's settings, applied in block order as the run will,
    must validate against the plant's and gait's settings models."""
    current = {"plant": plant.settings, "gait": gait.settings if gait is not None else None}
    for i, step in sorted(enumerate(config.schedule), key=lambda item: item[1].block):
        if step.gait_settings and gait is None:
            raise ConfigError(f"schedule[{i}].gait_settings: plant {config.plant!r} walks without a gait; "
                              "there are no gait settings to change")
        for kind, changes in (("plant", step.plant_settings), ("gait", step.gait_settings)):
            if not changes:
                continue
            where = f"schedule[{i}].{kind}_settings"
            try:
                current[kind] = current[kind].updated(changes)  # as update_settings will apply them
            except ValidationError as exc:
                raise ConfigError(format_validation_error(exc, where)) from None
            except ValueError as exc:
                raise ConfigError(f"{where}: {exc}") from None


def _check_safe_bounds(config: RunConfig, plant: Plant, specs: Mapping[str, ParameterSpec]) -> None:
    """No parameter's range may leave the plant's safe set (a robot's safety envelope)."""
    for name, (lower, upper) in plant.safe_bounds().items():
        spec = specs.get(name)
        if spec is None:
            continue
        for side, value, ok in (("lower", spec.lower, spec.lower >= lower), ("upper", spec.upper, spec.upper <= upper)):
            if ok:
                continue
            override = config.parameters.get(name)
            if override is not None and getattr(override, side) is not None:
                where = f"parameters.{name}.{side}"
            elif name in (config.plant_settings.get("bounds") or {}):
                where = f"plant_settings.bounds.{name}"
            else:
                where = f"parameters.{name}"
            raise ConfigError(
                f"{where}: {format_quantity(value, spec.unit)} widens the safe set of plant {config.plant!r} "
                f"[{format_quantity(lower, spec.unit)}, {format_quantity(upper, spec.unit)}]; a range may only narrow it"
            )


def plugin_distributions(config: RunConfig, registry: Registry | None = None) -> dict[str, str]:
    """``{distribution: version}`` of the plugins that provide the config's
    plant, gait, adapter and metric, looked up without building anything."""
    registry = registry or default_registry()
    factories = []
    for kind, name in (("plants", config.plant), ("gaits", config.gait), ("adapters", config.adapter),
                       ("metrics", config.metric)):
        if name and name in registry.names(kind):
            factories.append(registry.factory(kind, name))
    return distributions_of(factories)
