"""The run configuration's schema (pydantic), its TOML loading and the KEY=VALUE override grammar.

What a config resolves into is :class:`adaptix.runs.setup.Setup`, built by :func:`adaptix.runs.resolve.resolve`.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator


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


def parse_set(text: str, flag: str = "--set", example: str = "plant_settings.slope_deg=6") -> tuple[str, object]:
    """``plant_settings.slope_deg=6`` -> ("plant_settings.slope_deg", 6); the value is read as a TOML
    value (numbers, true/false, [lists], "strings"), else taken as a bare string (``gait=bound``).
    The one KEY=VALUE grammar of every command and script; ``flag`` and ``example`` word its error."""
    key, sep, value = text.partition("=")
    key = key.strip()
    if not sep or not key or any(not part for part in key.split(".")):
        raise ValueError(f"{flag} {text!r}: expected KEY=VALUE, e.g. {example}")
    try:
        return key, tomllib.loads(f"v = {value.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        return key, value.strip()
    except RecursionError:  # tomllib recurses once per nesting level
        raise ValueError(f"{flag} {key}=...: the value nests its arrays or tables too deeply") from None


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
        except RecursionError:  # tomllib recurses once per nesting level
            raise ConfigError(f"config file {path} nests its arrays or tables too deeply") from None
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
