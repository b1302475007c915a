"""trend-spsa: the trend test's hold, invariance to the cost's units, resume and pickling,
bounds in 8 parameters, and its targets on the suite's drifting surfaces (seeded runs on
the landscape plants: numbers, not timing)."""

import json
import pickle

import numpy as np
import pytest

import adaptix
from adaptix.adapters.trend import TrendSPSA
from adaptix.landscape_suite import SUITE_OPTIMA, DriftingLandscapePlant, Valley8Plant
from adaptix.parameters import ParameterSpace


def drive(adapter, plant, blocks, scale=1.0, offset=0.0, seed=0):
    """Run ``adapter`` on ``plant``'s noiseless cost plus Gaussian noise, the cost told as
    ``scale x cost + offset``; the asked values and the noiseless costs."""
    rng = np.random.default_rng(seed)
    asked, costs = [], []
    for b in range(blocks):
        v = adapter.ask()
        f = plant.working_cost(v, b)
        asked.append(v)
        costs.append(f)
        adapter.tell(scale * (f + rng.normal(0.0, 0.005)) + offset)
    return asked, costs


def make(plant, seed=3, **options):
    return TrendSPSA(ParameterSpace(plant.parameters()), options, seed=seed)


def test_a_drifting_optimum_starts_a_hold_that_keeps_the_centre_up_with_it():
    plant = DriftingLandscapePlant()
    holds, tails, plain_tails = 0, [], []
    for seed in range(8):
        a = make(plant, seed=seed)
        _, costs = drive(a, plant, 300)
        holds += a.trends >= 1  # the slope stayed significant: the centre lagged the moving optimum
        if a._hold:
            assert a._rho == [a.options.trend_radius] * 2
        tails.append(np.mean(costs[-100:]))
        # tracking-spsa on the same noise, without the hold
        _, plain_costs = drive(adaptix.make_adapter("tracking-spsa", plant.parameters(), seed=seed), plant, 300)
        plain_tails.append(np.mean(plain_costs[-100:]))
    assert holds >= 5
    # it keeps up: over the last 100 blocks within 2.5 % of the moving optimum's cost, on average over
    # the seeds (measured 2.0 %), and closer than tracking-spsa (3.6 %)
    assert np.mean(tails) < 1.025 * SUITE_OPTIMA["landscape-drift"]
    assert np.mean(tails) < np.mean(plain_tails) - 0.01 * SUITE_OPTIMA["landscape-drift"]


def test_pure_noise_seldom_starts_a_hold():
    # no slope at all: the chi-square test at N + 3 sqrt(2 N) seldom fires
    plant = DriftingLandscapePlant()
    a = make(plant, seed=4)
    rng = np.random.default_rng(1)
    for _ in range(600):
        a.ask()
        a.tell(float(rng.normal(0.25, 0.005)))
    assert a.trends <= 2


def test_invariant_to_an_affine_change_of_the_cost():
    plant = DriftingLandscapePlant()
    plain, _ = drive(make(plant, seed=5), plant, 300)
    # x 40 + 5 (the suite's units surface) and x 37 - 50 (negative costs): the same proposals
    for scale, offset in ((40.0, 5.0), (37.0, -50.0)):
        changed, _ = drive(make(plant, seed=5), plant, 300, scale=scale, offset=offset)
        for p, c in zip(plain, changed):
            for name in p:
                assert c[name] == pytest.approx(p[name], rel=1e-9, abs=1e-9)


def test_resumes_bit_for_bit_through_json_and_pickle():
    plant = DriftingLandscapePlant()
    whole = make(plant, seed=6)
    drive(whole, plant, 151)  # odd: stopped between the two blocks of an iteration, during a hold
    assert whole._hold > 0
    state = json.loads(json.dumps(whole.state_dict()))
    resumed = make(plant, seed=6)
    resumed.load_state_dict(state)
    pickled = pickle.loads(pickle.dumps(whole))
    rest = [drive(x, plant, 120, seed=9)[0] for x in (whole, resumed, pickled)]
    assert rest[0] == rest[1] == rest[2]


def test_eight_parameters_inside_the_bounds_and_down_the_valley():
    plant = Valley8Plant()
    space = ParameterSpace(plant.parameters())
    a = make(plant, seed=7)
    asked, costs = drive(a, plant, 600)
    for v in asked:
        space.check(v)
    start = plant.working_cost(space.initial(), 0)
    assert start == pytest.approx(2 * SUITE_OPTIMA["valley-8"])  # the valley's start: 100 % above f*
    assert np.mean(costs[-100:]) < 1.1 * SUITE_OPTIMA["valley-8"]


def test_defaults_and_bad_options():
    a = make(DriftingLandscapePlant())
    assert a.options.z_max == 1.5 and a.options.trend_hold == 100
    with pytest.raises(ValueError):
        make(DriftingLandscapePlant(), trend_rate=1.0)
    with pytest.raises(ValueError):
        make(DriftingLandscapePlant(), trend_radius=0.0)
    assert adaptix.make_adapter("trend-spsa", DriftingLandscapePlant().parameters()).describe()["trends"] == 0
