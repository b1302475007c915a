"""The unit boundaries: ParameterSpace.to_si for parameters, Settings.to_si and renamed keys for settings."""

import math
import warnings

import pytest
from pydantic import Field

from adaptix.landscape import LandscapePlant
from adaptix.parameters import ParameterSpace
from adaptix.plant import Settings
from adaptix.runs.setup import Setup


class Demo(Settings):
    renamed = {"stiffness_n_m": ("stiffness_n_per_m", 1.0), "lead_s_per_bar": ("lead_pas", 1e5)}

    stiffness_n_per_m: float = 100e3
    lead_pas: float = Field(default=1200.0)
    slope_deg: float = 6.0
    speed_deg_s: float = 90.0
    ground_kn_per_m: float = 20.0
    uneven: bool = True
    cost_noise_std: float = 0.005


def test_settings_to_si_converts_only_the_non_si_suffixes():
    si = Demo().to_si()
    assert si["slope_rad"] == math.radians(6.0) and "slope_deg" not in si
    assert si["speed_rad_s"] == pytest.approx(math.pi / 2) and "speed_deg_s" not in si
    assert si["ground_n_per_m"] == 20e3
    assert (si["stiffness_n_per_m"], si["lead_pas"], si["uneven"], si["cost_noise_std"]) == (100e3, 1200.0, True, 0.005)


def test_renamed_settings_keys_are_accepted_converted_with_a_warning():
    with pytest.warns(FutureWarning, match="'stiffness_n_m' is now 'stiffness_n_per_m'"):
        assert Demo(stiffness_n_m=20e3).stiffness_n_per_m == 20e3
    with pytest.warns(FutureWarning, match=r"x 100000"):
        assert Demo.model_validate({"lead_s_per_bar": 0.02}).lead_pas == pytest.approx(2000.0)
    with pytest.raises(ValueError, match="give only 'stiffness_n_per_m'"):
        Demo(stiffness_n_m=1.0, stiffness_n_per_m=2.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Demo(stiffness_n_per_m=3.0)  # the new name: no warning


def test_setup_values_si_is_the_parameter_space_boundary():
    plant = LandscapePlant()
    specs = {s.name: s for s in plant.parameters()}
    space = ParameterSpace([specs["touchdown_pressure"]])
    setup = Setup(config=None, plant=plant, gait=None, metric=None, metric_name="", space=space,
                  fixed={"stride_angle": 15.0}, all_specs=specs, adapter=None)
    values = setup.values_si({"touchdown_pressure": 2.5})
    assert values == ParameterSpace(specs.values()).to_si({"stride_angle": 15.0, "touchdown_pressure": 2.5})
    assert values == {"stride_angle": 15.0 * math.pi / 180, "touchdown_pressure": 2.5e5}
    # and the landscape reads SI back through the same space
    record = plant.run_block(None, values)
    assert record.reported_cost == pytest.approx(plant.cost(15.0, 2.5))
