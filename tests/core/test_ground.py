"""The Eq. 12 uneven ground (adaptix/ground.py): the AR(1) sequences, the profile along the path,
and the ground settings every plant that walks on it shares."""

import math

import numpy as np
import pytest
from pydantic import ValidationError

from adaptix.sim.ground import AR1Sequence, GroundProfile, GroundSettings


def test_eq12_statistics_on_a_long_sequence():
    alpha, sigma, n = 0.95, 3.0, 400_000
    seq = AR1Sequence(alpha, sigma, np.random.default_rng(7))
    x = np.concatenate([seq.take(n // 4) for _ in range(4)])  # continued across calls
    # effective sample size of an AR(1) for the mean: n (1 - alpha) / (1 + alpha)
    n_eff = n * (1 - alpha) / (1 + alpha)
    assert abs(x.mean()) < 4 * sigma / math.sqrt(n_eff)
    assert x.var() == pytest.approx(sigma**2, rel=0.04)
    lag1 = np.corrcoef(x[:-1], x[1:])[0, 1]
    assert lag1 == pytest.approx(alpha, abs=0.005)
    lag2 = np.corrcoef(x[:-2], x[2:])[0, 1]
    assert lag2 == pytest.approx(alpha**2, abs=0.01)


def test_eq12_first_value_has_the_stationary_spread_and_is_seeded():
    firsts = np.array([AR1Sequence(0.95, 2.0, np.random.default_rng(s)).take(1)[0] for s in range(4000)])
    assert firsts.std() == pytest.approx(2.0, rel=0.05)
    a = AR1Sequence(0.95, 2.0, np.random.default_rng(3)).take(50)
    b = AR1Sequence(0.95, 2.0, np.random.default_rng(3)).take(50)
    np.testing.assert_array_equal(a, b)
    with pytest.raises(ValueError):
        AR1Sequence(1.5, 1.0, np.random.default_rng(0))


def make_ground(uneven, slope_deg=0.0, seed=1):
    return GroundProfile(100e3, 100.0, math.radians(slope_deg), uneven=uneven, alpha=0.95, stiffness_std=10e3,
                         damping_std=10.0, slope_std_rad=math.radians(0.5), cell_length_m=0.1,
                         rng=np.random.default_rng(seed), chunk_cells=500)


def test_flat_even_ground_is_nominal_and_sloped_ground_rises():
    g = make_ground(False)
    assert np.all(g.stiffness == 100e3) and np.all(g.damping == 100.0)
    assert g.height_m(np.array([0.0, 12.3, 40.0])) == pytest.approx([0.0, 0.0, 0.0])
    up = make_ground(False, slope_deg=6.0)
    assert up.height_m(10.0) - up.height_m(0.0) == pytest.approx(10.0 * math.tan(math.radians(6.0)))


def test_uneven_ground_statistics_continuity_and_growth():
    g = make_ground(True)
    g.cell_index(np.array([400.0]))  # grows the path on demand
    assert g.end_x_m > 400.0
    k = g.stiffness
    assert k.mean() == pytest.approx(100e3, rel=0.05)
    assert k.std() == pytest.approx(10e3, rel=0.2)
    assert np.corrcoef(k[:-1], k[1:])[0, 1] == pytest.approx(0.95, abs=0.03)
    # height is continuous across cell boundaries
    edges = g.cell_start_x[1:200]
    np.testing.assert_allclose(g.height_m(edges - 1e-9), g.height_m(edges + 1e-9), atol=1e-9)
    # same seed, same ground
    np.testing.assert_array_equal(make_ground(True, seed=5).stiffness, make_ground(True, seed=5).stiffness)


def test_changing_the_ground_ahead_keeps_it_continuous():
    g = make_ground(True)
    before = g.height_m(np.array([0.0, 3.0, 4.95]))
    k_before = g.stiffness[:50].copy()
    g.change_ahead(5.0, 20e3, 100.0, math.radians(6.0), 2e3, 10.0, math.radians(0.5))
    np.testing.assert_allclose(g.height_m(np.array([0.0, 3.0, 4.95])), before)
    np.testing.assert_array_equal(g.stiffness[:50], k_before)  # cells behind 5 m (x from -2 m) kept
    ahead = g.cell_index(np.array([30.0]))[0]
    assert g.stiffness[ahead:].mean() == pytest.approx(20e3, rel=0.15)
    edges = g.cell_start_x[60:80]
    np.testing.assert_allclose(g.height_m(edges - 1e-9), g.height_m(edges + 1e-9), atol=1e-9)
    assert g.height_m(40.0) - g.height_m(20.0) == pytest.approx(20.0 * math.tan(math.radians(6.0)), rel=0.1)


def test_ground_settings_give_the_si_figures_and_the_profile_of_those_figures():
    s = GroundSettings(ground_stiffness_n_per_m=20e3, ground_damping_ns_per_m=50.0, slope_deg=6.0,
                       stiffness_std_fraction=0.2, damping_std_fraction=0.3, slope_std_deg=1.0, ground_cell_length_m=0.05)
    figures = s.ground_figures()
    assert figures == {
        "stiffness_n_per_m": 20e3, "damping_ns_per_m": 50.0, "slope_rad": math.radians(6.0),
        "stiffness_std": 0.2 * 20e3, "damping_std": 0.3 * 50.0, "slope_std_rad": math.radians(1.0),
    }
    g = s.ground_profile(np.random.default_rng(4))
    direct = GroundProfile(20e3, 50.0, math.radians(6.0), uneven=True, alpha=0.95, stiffness_std=4e3, damping_std=15.0,
                           slope_std_rad=math.radians(1.0), cell_length_m=0.05, rng=np.random.default_rng(4))
    for name in ("stiffness", "damping", "tan_slope", "height_at_cell_start", "cell_start_x"):
        np.testing.assert_array_equal(getattr(g, name), getattr(direct, name))  # bit for bit
    assert g.cell_length_m == 0.05
    flat = GroundSettings(uneven=False).ground_profile(np.random.default_rng(0))
    assert np.all(flat.stiffness == 100e3) and np.all(flat.tan_slope == 0.0)


def test_ground_settings_defaults_bounds_and_the_keys_that_change_the_ground_ahead():
    s = GroundSettings()
    assert (s.ground_stiffness_n_per_m, s.ground_damping_ns_per_m, s.slope_deg, s.uneven, s.ar_alpha) == (
        100e3, 100.0, 0.0, True, 0.95)
    assert (s.stiffness_std_fraction, s.damping_std_fraction, s.slope_std_deg, s.ground_cell_length_m) == (
        0.10, 0.10, 0.5, 0.1)
    assert GroundSettings.AHEAD_KEYS < set(GroundSettings.model_fields)
    assert not {"uneven", "ar_alpha", "ground_cell_length_m"} & GroundSettings.AHEAD_KEYS  # need a new profile
    for bad in ({"ground_cell_length_m": 1e-4}, {"ar_alpha": 1.5}, {"slope_deg": 25.0}, {"ground_stiffness_n_per_m": 0.0},
                {"friction": 0.8}):  # the last: unknown keys are errors, as in every Settings
        with pytest.raises(ValidationError):
            GroundSettings(**bad)
