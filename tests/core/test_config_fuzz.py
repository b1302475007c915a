"""Random input to the config loader (issue 22, section 4): any TOML text, random values of
each field's type (and of the wrong types), any --set override. Every bad input must be a
``ConfigError`` (``ValueError`` for the KEY=VALUE grammar) with a message, never another
exception. Bounded in examples; ``deadline=None`` so that a loaded machine cannot fail it.
"""

from __future__ import annotations

import json
import math
import typing

from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from adaptix.runs.config import MAX_BLOCKS, ConfigError, RunConfig, load_config, parse_set

FUZZ = settings(max_examples=100, deadline=None, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
#: Deeper than Python's recursion limit: the parser must refuse it, not overflow its stack.
DEEP = 5000

scalars = (st.booleans() | st.integers(-(2**66), 2**66) | st.floats() | st.text(max_size=12)
           | st.sampled_from(["uped", "trot", "sgd-tanh", "landscape", "retry", "penalty"]))
values = st.recursive(scalars, lambda inner: st.lists(inner, max_size=3)
                      | st.dictionaries(st.text(max_size=8), inner, max_size=3), max_leaves=10)


def toml_value(value) -> str:
    """``value`` as a TOML value (inline tables and arrays)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf") if math.isinf(value) else repr(value)
    if isinstance(value, (int, str)):
        return json.dumps(value)  # a JSON string is a TOML basic string (a lone surrogate is not: also refused)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    return "{" + ", ".join(f"{json.dumps(k)} = {toml_value(v)}" for k, v in value.items()) + "}"


def field_values(annotation) -> st.SearchStrategy:
    """Values of a field's own type, and anything else."""
    origin = typing.get_origin(annotation)
    own = {int: st.integers(-(2**66), 2**66) | st.integers(-2, MAX_BLOCKS + 2), float: st.floats(),
           str: st.text(max_size=12), bool: st.booleans()}.get(annotation)
    if own is None and origin in (list,):
        own = st.lists(st.text(max_size=12) | scalars, max_size=4)
    if own is None and origin in (dict,):
        own = st.dictionaries(st.text(max_size=12), values, max_size=4)
    return values if own is None else st.one_of(own, own, own, values)


documents = st.fixed_dictionaries({}, optional={
    name: field_values(info.annotation) for name, info in RunConfig.model_fields.items()})


def load_text(tmp_path, text: str) -> RunConfig | None:
    path = tmp_path / "run.toml"
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    try:
        return load_config(path)
    except ConfigError as exc:
        assert str(exc)
        return None


@FUZZ
@given(text=st.text(max_size=200))
@example(text="blocks = " + "[" * DEEP + "]" * DEEP)
@example(text="plant_settings = " + "{a = " * DEEP + "1" + "}" * DEEP)
@example(text='blocks = 1\nblocks = 2')
def test_any_text_loads_or_is_a_config_error(tmp_path, text):
    load_text(tmp_path, text)


@FUZZ
@given(document=documents)
@example(document={"blocks": 0})
@example(document={"blocks": MAX_BLOCKS + 1, "seed": -1})
@example(document={"schedule": [{"block": 10**30}], "blocks": 3})
@example(document={"unknown_field": 1})
def test_random_values_of_each_fields_type_load_or_are_a_config_error(tmp_path, document):
    text = "\n".join(f"{json.dumps(key)} = {toml_value(value)}" for key, value in document.items())
    config = load_text(tmp_path, text)
    if config is not None:  # what loads is inside the documented limits
        assert 1 <= config.blocks <= MAX_BLOCKS and config.seed >= 0 and config.strides_per_block >= 1


@FUZZ
@given(key=st.text(max_size=20), value=st.text(max_size=40))
@example(key="plant_settings.slope_deg", value="[" * DEEP)
@example(key="plant_settings.slope_deg", value="[" * DEEP + "]" * DEEP)
@example(key="blocks.x", value="3")
def test_any_set_override_parses_or_is_refused_and_loads_or_is_a_config_error(key, value):
    try:
        parsed_key, parsed = parse_set(f"{key}={value}")
    except ValueError as exc:
        assert str(exc)
        return
    try:
        load_config(None, {parsed_key: parsed})
    except ConfigError as exc:
        assert str(exc)
