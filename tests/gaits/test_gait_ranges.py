"""A gait's ranges of the plant's parameters (Gait.plant_parameter_overrides), applied when a run is resolved."""

import pytest

pytest.importorskip("adaptix_solo")

from adaptix.runs.config import RunConfig  # noqa: E402
from adaptix.runs.resolve import resolve  # noqa: E402
from adaptix_gaits.two_beat import PaceGait, TrotGait  # noqa: E402


def test_the_pace_keeps_the_knee_where_it_restarts_under_a_run_configs_own_override():
    config = RunConfig(plant="solo12", gait="pace", parameters={"knee_rest_angle": {"lower": 40.0}})
    setup = resolve(config, build_adapter=False)
    try:
        spec = setup.all_specs["knee_rest_angle"]
        # the pace's upper end (100 deg, the plant's is 120), the config's lower end over the pace's 55 deg
        assert (spec.lower, spec.initial, spec.upper) == (40.0, 90.0, 100.0)
    finally:
        setup.close()
    assert PaceGait.plant_parameter_overrides == {"solo12": {"knee_rest_angle": {"lower": 55.0, "upper": 100.0}}}
    assert TrotGait.plant_parameter_overrides == {}  # the trot walks in the plant's own ranges
