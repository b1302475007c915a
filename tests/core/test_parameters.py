import math

import pytest
from pydantic import ValidationError

from adaptix.parameters import ParameterSpace, ParameterSpec


def spec(**kw):
    base = dict(name="stride_angle", initial=12.0, lower=10.0, upper=25.0, unit="deg",
                si_per_unit=math.pi / 180, step=0.3)
    base.update(kw)
    return ParameterSpec(**base)


def test_valid_spec_and_defaults():
    s = spec()
    assert s.saturation == 25.0
    assert s.probe_step == 0.3
    assert spec(probe=0.5).probe_step == 0.5


@pytest.mark.parametrize(
    "kw, needle",
    [
        (dict(lower=25.0, upper=10.0), "lower (25.0) must be below upper (10.0)"),
        (dict(initial=30.0), "initial (30.0) must lie within"),
        (dict(initial=math.inf), "initial"),
        (dict(step=0.0), "step"),
        (dict(upper=math.nan), "upper"),
    ],
)
def test_invalid_spec_names_parameter_and_field(kw, needle):
    with pytest.raises(ValidationError) as info:
        spec(**kw)
    text = str(info.value)
    assert needle in text
    if "must" in needle:
        assert "'stride_angle'" in text


def test_space_unit_boundary_round_trips():
    space = ParameterSpace([spec(), spec(name="touchdown_pressure", initial=4, lower=2, upper=10,
                                         unit="1e5 Pa", si_per_unit=1e5, step=0.15)])
    si = space.to_si({"stride_angle": 15.0, "touchdown_pressure": 2.5})
    assert si["touchdown_pressure"] == 2.5e5
    assert si["stride_angle"] == pytest.approx(math.radians(15.0))
    assert space.from_si(si)["touchdown_pressure"] == 2.5
    assert space.names == ("stride_angle", "touchdown_pressure")


def test_space_rejects_duplicates_and_checks_bounds():
    with pytest.raises(ValueError, match="declared twice: stride_angle"):
        ParameterSpace([spec(), spec()])
    space = ParameterSpace([spec()])
    with pytest.raises(ValueError, match="outside"):
        space.check({"stride_angle": 26.0})
    with pytest.raises(ValueError, match="missing"):
        space.check({})


def test_overrides_are_validated():
    assert spec().with_overrides(initial=20.0).initial == 20.0
    with pytest.raises(ValidationError):
        spec().with_overrides(initial=40.0)


def test_values_with_units_read_as_people_write_them():
    from adaptix.parameters import format_quantity, unit_label

    # a scaled working unit folds its scale in: never "4 1e5 Pa", which reads as two numbers
    assert format_quantity(4.0, "1e5 Pa") == "4e5 Pa"
    assert format_quantity(2.7634, "1e5 Pa") == "2.763e5 Pa"
    assert format_quantity(0.5, "1e5 Pa") == "5e4 Pa"
    # one rule everywhere: four significant digits, trailing zeros dropped
    assert format_quantity(12.3567, "deg") == "12.36 deg"
    assert format_quantity(12.0, "deg") == "12 deg"
    assert format_quantity(30.0, "N m/rad") == "30 N m/rad"
    assert format_quantity(0.123456, "1") == "0.1235"  # dimensionless: no unit
    assert format_quantity(1.5e-5, "m") == "1.5e-5 m"
    assert unit_label("1e5 Pa") == "x1e5 Pa" and unit_label("deg") == "deg"
