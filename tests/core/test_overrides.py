"""One KEY=VALUE grammar: --set, --change and the scripts' overrides all read VALUE as a TOML value."""

from __future__ import annotations

import pytest

from adaptix.cli.compare import parse_step
from adaptix.cli.montecarlo import parse_change
from adaptix.runs.config import parse_set

VALUES = [("70", 70), ("2.5e5", 2.5e5), ("1_000", 1000), ("true", True), ("[1, 2]", [1, 2]),
          ('"a b"', "a b"), ("bound", "bound"), ("-6", -6)]


@pytest.mark.parametrize("raw, value", VALUES)
def test_set_and_change_read_a_value_alike(raw, value):
    assert parse_set(f"gait_settings.x={raw}") == ("gait_settings.x", value)
    assert parse_change(f"301:gait.x={raw}") == {"block": 301, "gait_settings": {"x": value}}
    assert type(parse_change(f"301:plant.x={raw}")["plant_settings"]["x"]) is type(value)


def test_compare_steps_default_to_the_plant():
    assert parse_step("151:optimum_shift_stride_angle_deg=3") == {
        "block": 151, "plant_settings": {"optimum_shift_stride_angle_deg": 3}}


@pytest.mark.parametrize("text", ["301", "x:gait.a=1", "301:gait=1", "301:leg.a=1", "301:gait.=1", "301:=1",
                                  "301:gait.a"])
def test_a_malformed_change_says_the_expected_form(text):
    with pytest.raises(ValueError, match=r"expected BLOCK:\(plant\|gait\)\.SETTING=VALUE"):
        parse_change(text)


@pytest.mark.parametrize("text", ["slope_deg", "=6", "plant_settings..slope_deg=6"])
def test_a_malformed_set_says_the_expected_form(text):
    with pytest.raises(ValueError, match="expected KEY=VALUE"):
        parse_set(text)
