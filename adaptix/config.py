"""Run configuration (pydantic), TOML loading and resolution into live objects."""

from __future__ import annotations

import inspect
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from .adapters.base import Adapter
from .metrics import CostMetric
from .parameters import ParameterSpace, ParameterSpec
from .plant import Gait, GaitMismatchError, Plant, fit_gait
from .registry import Registry, default_registry


class ConfigError(ValueError):
    """A configuration that cannot be run; the message says which field and why."""


class ParameterOverride(BaseModel):
    """Run-config overrides of a declared parameter's spec (working units)."""

    model_config = ConfigDict(extra="forbid")

    initial: float | None = None
    lower: float | None = None
    upper: float | None = None
    step: float | None = None
    saturation: float | None = None
    probe: float | None = None


class InvalidBlockPolicy(BaseModel):
    """What the online loop does with a block that ended early (a fall).

    ``retry``: the adapter is not told; the robot is restarted (plant reset
    with a seed derived from the run seed, block and attempt) and the block
    is run again with the same parameters, at most ``max_retries`` times,
    after which the run stops with an error.
    ``penalty``: the adapter is told ``penalty_factor`` times the highest
    valid cost seen so far (retrying instead while there is none), and the
    robot is restarted for the next block.
    """

    model_config = ConfigDict(extra="forbid")

    policy: Literal["retry", "penalty"] = "retry"
    max_retries: int = Field(default=3, ge=0)
    penalty_factor: float = Field(default=1.5, ge=1)


class ScheduleStep(BaseModel):
    """Settings that change at the start of block ``block`` (1-based), e.g. a
    change of hip angular velocity (Sec. 4.1.4)."""

    model_config = ConfigDict(extra="forbid")

    block: int = Field(ge=1)
    plant_settings: dict[str, Any] = Field(default_factory=dict)
    gait_settings: dict[str, Any] = Field(default_factory=dict)


#: Size limits, stated once: larger values are refused when a config is
#: validated rather than eating memory or time (docs/reliability.md).
MAX_BLOCKS = 100_000
MAX_STRIDES_PER_BLOCK = 10_000
MAX_SCHEDULE_STEPS = 10_000
MAX_RUNS = 10_000  # Monte Carlo runs of one experiment
MAX_SWEEP_POINTS = 100_000  # grid points of one sweep (the paper's finest grid: 61 x 33 = 2013)
MAX_SWEEP_DURATION_S = 86_400.0  # simulated seconds per point and repeat
MAX_SWEEP_REPEATS = 1_000


class RunConfig(BaseModel):
    """One online-adaptation run: what walks, what adapts, for how long."""

    model_config = ConfigDict(extra="forbid")

    plant: str = "uped"
    gait: str | None = "trot"
    adapter: str = "sgd-tanh"
    metric: str | None = Field(default=None, description="default: the plant's own default metric")
    blocks: int = Field(default=300, ge=1, le=MAX_BLOCKS)
    strides_per_block: int = Field(default=5, ge=1, le=MAX_STRIDES_PER_BLOCK, description="N_b of Sec. 3.2")
    seed: int = Field(default=1, ge=0)
    adapt: list[str] | None = Field(default=None, description="update order; default: gait's then plant's defaults")
    plant_settings: dict[str, Any] = Field(default_factory=dict)
    gait_settings: dict[str, Any] = Field(default_factory=dict)
    adapter_options: dict[str, Any] = Field(default_factory=dict)
    metric_options: dict[str, Any] = Field(default_factory=dict)
    parameters: dict[str, ParameterOverride] = Field(default_factory=dict)
    invalid_blocks: InvalidBlockPolicy = Field(default_factory=InvalidBlockPolicy)
    schedule: list[ScheduleStep] = Field(default_factory=list, max_length=MAX_SCHEDULE_STEPS)

    @model_validator(mode="after")
    def _unique_adapt(self) -> RunConfig:
        if self.adapt is not None:
            if not self.adapt:
                raise ValueError("adapt must name at least one parameter")
            if len(set(self.adapt)) != len(self.adapt):
                raise ValueError("adapt names a parameter twice")
        return self

    @model_validator(mode="after")
    def _schedule_within_run(self) -> RunConfig:
        seen: dict[int, int] = {}
        for i, step in enumerate(self.schedule):
            if step.block > self.blocks:
                raise ValueError(f"schedule[{i}].block: block {step.block} is past the run's last block "
                                 f"({self.blocks}); the step would never apply")
            if step.block in seen:
                raise ValueError(f"schedule[{i}].block: schedule[{seen[step.block]}] already changes block "
                                 f"{step.block}; put both changes in one step")
            seen[step.block] = i
        return self


def format_validation_error(exc: ValidationError, prefix: str = "") -> str:
    lines = []
    for err in exc.errors():
        path = ".".join(str(p) for p in (prefix, *err["loc"]) if p != "")
        lines.append(f"  {path or '(config)'}: {err['msg']}")
    return "invalid configuration:\n" + "\n".join(lines)


def _set_dotted(data: dict[str, Any], key: str, value: Any) -> None:
    """``data["plant_settings"]["slope_deg"] = value`` for key "plant_settings.slope_deg"."""
    *tables, last = key.split(".")
    for table in tables:
        inner = data.get(table)
        if inner is None:
            inner = data[table] = {}
        elif not isinstance(inner, dict):
            raise ConfigError(f"{key}: {table!r} is not a table")
        data = inner
    data[last] = value


def load_config(path: str | Path | None = None, overrides: Mapping[str, Any] | None = None) -> RunConfig:
    """Read a TOML file (optional) and apply flag overrides; raise ConfigError.

    An override key may be dotted ("plant_settings.slope_deg") to set one key of a table
    and keep the file's others; a None value leaves the file's value."""
    data: dict[str, Any] = {}
    if path is not None:
        try:
            data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise ConfigError(f"config file not found: {path}") from None
        except IsADirectoryError:
            raise ConfigError(f"config file {path} is a directory; give a TOML file") from None
        except UnicodeDecodeError as exc:
            raise ConfigError(f"config file {path} is not UTF-8 text (byte {exc.start}): is it a TOML file?") from None
        except OSError as exc:
            raise ConfigError(f"cannot read config file {path}: {exc.strerror or exc}") from None
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(f"config file {path} is not valid TOML: {exc}") from None
    for key, value in (overrides or {}).items():
        if value is not None:
            _set_dotted(data, key, value)
    return validate_config(data)


def validate_config(data: Mapping[str, Any]) -> RunConfig:
    """A RunConfig from plain data; raise ConfigError naming every bad field."""
    try:
        return RunConfig.model_validate(dict(data))
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc)) from None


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


def resolve(config: RunConfig, registry: Registry | None = None, *, build_adapter: bool = True) -> Setup:
    """Build plant, gait, metric, parameter space and adapter; raise ConfigError."""
    registry = registry or default_registry()
    from .registry import UnknownNameError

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
                gait_factory = registry.factory("gaits", config.gait)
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
        from .runio import distributions_of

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
    plant_data = plant.settings.model_dump()
    gait_data = gait.settings.model_dump() if gait is not None else {}
    for i, step in sorted(enumerate(config.schedule), key=lambda item: item[1].block):
        if step.gait_settings and gait is None:
            raise ConfigError(f"schedule[{i}].gait_settings: plant {config.plant!r} walks without a gait; "
                              "there are no gait settings to change")
        for kind, component, data, changes in (("plant", plant, plant_data, step.plant_settings),
                                               ("gait", gait, gait_data, step.gait_settings)):
            if not changes:
                continue
            where = f"schedule[{i}].{kind}_settings"
            try:
                data.update(component.Settings.current_keys(changes))  # as update_settings will apply them
                component.Settings.model_validate(data)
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
                f"{where}: {value:g} {spec.unit} widens the safe set of plant {config.plant!r} "
                f"[{lower:g}, {upper:g}] {spec.unit}; a range may only narrow it"
            )


def plugin_distributions(config: RunConfig, registry: Registry | None = None) -> dict[str, str]:
    """``{distribution: version}`` of the plugins that provide the config's
    plant, gait, adapter and metric, looked up without building anything."""
    from .runio import distributions_of

    registry = registry or default_registry()
    factories = []
    for kind, name in (("plants", config.plant), ("gaits", config.gait), ("adapters", config.adapter),
                       ("metrics", config.metric)):
        if name and name in registry.names(kind):
            factories.append(registry.factory(kind, name))
    return distributions_of(factories)
