"""trend-spsa: drift mode under a drifting optimum and not on pure noise (a flat cost starts it in
under 5 % of runs), the sixth version's plateau search (off a plateau, undone at a minimum, resumable in
a search) and walls (a return first after a pair split by a probe over a wall; the best centre averaged), the fifth version's wider probes while a drift is suspected and renewal on the
centre's whole motion (a drift followed closer, drift mode kept on), outlier blocks kept out of the scale and the change detector, the probe floor per
dimension and a valley-8 run that reaches 5 %, invariance to the cost's units, resume and
pickling mid-iteration and in drift mode, bounds in 8 parameters (seeded runs on the
landscape plants: numbers, not timing)."""

import json
import pickle

import numpy as np
import pytest

import adaptix
from adaptix.adapters.trend import TrendSPSA
from adaptix.landscape import LandscapePlant
from adaptix.landscape_suite import (SUITE_OPTIMA, DriftingLandscapePlant, OutlierLandscapePlant, PlateauLandscapePlant,
                                     Valley8Plant, ValleyPlant)
from adaptix.parameters import ParameterSpace
from adaptix.runs.loop import derived_seed


def drive(adapter, plant, blocks, scale=1.0, offset=0.0, seed=0, start=0):
    """Run ``adapter`` on ``plant``'s noiseless cost plus Gaussian noise, the cost told as
    ``scale x cost + offset``; the asked values and the noiseless costs."""
    rng = np.random.default_rng(seed)
    asked, costs = [], []
    for b in range(start, start + blocks):
        v = adapter.ask()
        f = plant.working_cost(v, b)
        asked.append(v)
        costs.append(f)
        adapter.tell(scale * (f + rng.normal(0.0, 0.005)) + offset)
    return asked, costs


def on_plant(name, plant, blocks, seed, options=None):
    """A run as ``adaptix compare`` makes it: the plant's own noise, reset with the run's seed."""
    plant.reset(seed)
    adapter = adaptix.make_adapter(name, ParameterSpace(plant.parameters()), options, seed=seed)
    costs = []
    for b in range(blocks):
        v = adapter.ask()
        costs.append(plant.working_cost(v, b))
        adapter.tell(costs[-1] + plant.measurement_noise())
    return adapter, np.array(costs)


def on_plant_options(plant, blocks, seed, options):
    """``on_plant`` for trend-spsa with ``options``."""
    return on_plant("trend-spsa", plant, blocks, seed, options)


def make(plant, seed=3, **options):
    return TrendSPSA(ParameterSpace(plant.parameters()), options, seed=seed)


def test_a_drifting_optimum_starts_drift_mode_that_keeps_the_centre_up_with_it():
    optimum = SUITE_OPTIMA["landscape-drift"]
    tails, plain_tails, drifts = [], [], []
    for seed in range(8):
        a, costs = on_plant("trend-spsa", DriftingLandscapePlant(), 300, seed)
        drifts.append(a.drifts)
        tails.append(costs[-100:].mean() / optimum - 1)
        _, plain = on_plant("tracking-spsa", DriftingLandscapePlant(), 300, seed)
        plain_tails.append(plain[-100:].mean() / optimum - 1)
    assert sum(d >= 1 for d in drifts) >= 7  # drift mode in 7 runs of 8 (seed 1 never finds it)
    # over the last 100 blocks 1.28 % above the moving optimum on average (tracking-spsa: 3.5 %), no run above 3 %
    assert np.mean(tails) < 0.0135 and max(tails) < 0.03
    assert np.mean(tails) < np.mean(plain_tails) - 0.02


def test_in_drift_mode_the_radii_are_kept_between_their_bounds():
    plant = DriftingLandscapePlant()
    plant.reset(6)
    a = make(plant, seed=6)
    drifting = 0
    for b in range(300):
        v = a.ask()
        in_drift, jumps = a._y_plus is not None and a._drift_left >= 2, a.jumps
        a.tell(plant.working_cost(v, b) + plant.measurement_noise())
        if in_drift and a.jumps == jumps:  # an iteration run in drift mode (a jump widens the radii after it)
            drifting += 1
            assert all(a.options.drift_radius_min <= r <= a.options.drift_radius_max for r in a._rho)
            if a._settled >= a.options.drift_quiet:  # the level has stopped falling: wide probes
                assert a._probe_floor() == a.options.drift_perturbation
    assert drifting > 60  # of 150 iterations (67: drift mode from block 167 on)


def test_drift_mode_is_the_rule_under_a_drift_and_the_exception_where_the_optimum_stands_still():
    def share_in_drift_mode(plant, seed, **options):
        plant.reset(seed)
        a = make(plant, seed=seed, **options)
        held = []
        for b in range(300):
            v = a.ask()
            a.tell(plant.working_cost(v, b) + plant.measurement_noise())
            held.append(a._drift_left > 0)
        return np.mean(held[-100:])

    drifting = [share_in_drift_mode(DriftingLandscapePlant(), seed) for seed in range(8)]
    still = [share_in_drift_mode(LandscapePlant(), seed) for seed in range(8)]
    # found late (on for 76 % of the last 100 blocks on average), but in 7 runs of 8, and once on it stays
    assert sum(share > 0.2 for share in drifting) >= 7 and np.mean(drifting) > 0.5
    assert max(still) == 0.0  # standing still: never in drift mode over the last 100 blocks
    # hysteresis: renewed only by the trend test (never by the velocity test), drift mode lapses under the
    # drift (on for 44 % of the last 100 blocks on average over these seeds)
    lapsing = [share_in_drift_mode(DriftingLandscapePlant(), seed, velocity_renew=100.0) for seed in range(8)]
    assert np.mean(lapsing) < np.mean(drifting) - 0.05


class FlatPlant(LandscapePlant):
    """A cost that does not depend on the parameters: 0.25 plus the landscape's noise."""

    def working_cost(self, working, block):
        return 0.25


def test_a_flat_cost_starts_no_drift_mode_in_95_percent_of_runs():
    started = 0
    for seed in range(200):
        plant = FlatPlant()
        plant.reset(seed)
        a = make(plant, seed=seed)
        for b in range(300):
            a.ask()
            a.tell(0.25 + plant.measurement_noise())
        started += a.drifts > 0
    # 9 of 200 (the fourth version, its velocity test at one standard deviation: 8; the third, drift mode
    # started by a trend test at 3 standard deviations: 38 %)
    assert started <= 10


def test_one_outlier_block_neither_widens_the_scale_nor_trips_the_detector():
    def settled(**options):
        plant = LandscapePlant()
        plant.reset(3)
        a = make(plant, seed=3, **options)
        for b in range(150):
            v = a.ask()
            a.tell(plant.working_cost(v, b) + plant.measurement_noise())
        return a, plant

    for bound in (2.5, 0.0):
        a, plant = settled(outlier_bound=bound)
        scale, events = a._scale2 ** 0.5, a.returns + a.jumps
        a.tell(plant.working_cost(a.ask(), 150) + 0.1)  # a stumble: 20 noise scales on one block
        a.tell(plant.working_cost(a.ask(), 151) + plant.measurement_noise())
        widened = a._scale2 ** 0.5 / scale
        if bound:
            assert widened <= (1 + 0.1 * (bound ** 2 - 1)) ** 0.5 + 1e-12  # winsorised: at most 1.23-fold
            assert a.returns + a.jumps == events  # judged at the lower block: no alarm
        else:
            assert widened > 4  # unclipped: d^2 of the stumble dominates the average of d^2


def test_the_robust_scale_lowers_the_regret_under_heavy_tails_and_outliers():
    def regret(seed, **options):
        plant = OutlierLandscapePlant()
        plant.reset(seed)
        a = make(plant, seed=seed, **options)
        total = 0.0
        for b in range(300):
            v = a.ask()
            f = plant.working_cost(v, b)
            total += f - SUITE_OPTIMA["landscape-outliers"]
            a.tell(f + plant.measurement_noise())
        return total

    robust = np.array([regret(seed) for seed in range(10)])
    plain = np.array([regret(seed, outlier_bound=0.0) for seed in range(10)])
    # median 1.71 against 1.85, lower in 6 runs of 10 (the fifth version, before the plateau search and the
    # wall rules: 1.44 against 1.54, 8 of 10)
    assert np.median(robust) < np.median(plain) and np.sum(robust < plain) >= 6


def test_wider_probes_while_a_drift_is_suspected_and_renewal_on_the_whole_motion_follow_a_drift_closer():
    fourth = {"start_perturbation": 0.0, "renew_on_motion": False, "velocity_threshold": 1.0,
              "explore_start": 0, "wall_memory": 0, "return_to_average": False}
    a = make(DriftingLandscapePlant())
    a._start_left, a._settled = 5, 0  # drift mode may start (a strong trend test), the level still falling
    assert a._probe_floor() == 0.01  # a descent keeps the floor's probes
    a._settled = a.options.drift_quiet  # the level has stopped falling: wide probes before drift mode
    assert a._probe_floor() == a.options.start_perturbation == 0.025
    a._start_left = 0
    assert a._probe_floor() == pytest.approx(0.01 * 100 / 103)  # no drift suspected: the floor, settling

    def tracking(options):
        """Median excess over the last 100 blocks and mean share of them in drift mode, runs 0-29 of
        adaptix compare's default seed on the linear drift."""
        tails, held = [], []
        for k in range(30):
            seed = derived_seed(1, 7_000_003, k)
            plant = DriftingLandscapePlant()
            plant.reset(seed)
            a = make(plant, seed=seed, **options)
            costs, on = [], []
            for b in range(300):
                v = a.ask()
                costs.append(plant.working_cost(v, b))
                a.tell(costs[-1] + plant.measurement_noise())
                on.append(a._drift_left > 0)
            tails.append(np.mean(costs[-100:]) / SUITE_OPTIMA["landscape-drift"] - 1)
            held.append(np.mean(on[-100:]))
        return np.median(tails), np.mean(held)

    fifth, fifth_held = tracking({})
    old, _ = tracking(fourth)
    _, steps_held = tracking({"renew_on_motion": False})
    assert fifth < 0.0115 and old > 0.014  # 1.08 % against the fourth version's 1.45 %
    assert fifth_held > steps_held + 0.08  # on for 81 % of the last 100 blocks, renewed on the steps alone 69 %


def test_probe_floor_grows_with_the_number_of_parameters():
    floors = {n: make(plant)._probe_floor() for n, plant in ((2, DriftingLandscapePlant()), (4, ValleyPlant()),
                                                            (8, Valley8Plant()))}
    assert floors[2] == 0.01  # c_min, as tracking-spsa's
    assert floors[4] == pytest.approx(0.01 * 2 ** 0.6) and floors[8] == pytest.approx(0.01 * 4 ** 0.6)


def test_valley_8_reaches_five_percent():
    # seed 2 (a run of the benchmark's kind): within 5 % of f* from block 154, 2.0 % over the last 100 blocks
    a, costs = on_plant("trend-spsa", Valley8Plant(), 600, 2)
    window = np.convolve(costs, np.ones(10) / 10, mode="valid")
    assert np.argmax(window <= 1.05 * SUITE_OPTIMA["valley-8"]) < 200
    assert costs[-100:].mean() < 1.03 * SUITE_OPTIMA["valley-8"]


@pytest.mark.parametrize("plant", [DriftingLandscapePlant(), ValleyPlant()], ids=["drift", "valley-4"])
def test_invariant_to_an_affine_change_of_the_cost(plant):
    plain, _ = drive(make(plant, seed=5), plant, 300)
    # x 40 + 5 (the suite's units surface) and x 37 - 50 (negative costs): the same proposals
    for scale, offset in ((40.0, 5.0), (37.0, -50.0)):
        changed, _ = drive(make(plant, seed=5), plant, 300, scale=scale, offset=offset)
        for p, c in zip(plain, changed):
            for name in p:
                assert c[name] == pytest.approx(p[name], rel=1e-9, abs=1e-9)


def resumed_alike(whole, plant, seed, cut):
    """``whole``'s next 120 proposals, and those of its JSON-resumed and pickled copies, after block ``cut``."""
    state = json.loads(json.dumps(whole.state_dict()))
    resumed = make(plant, seed=seed)
    resumed.load_state_dict(state)
    pickled = pickle.loads(pickle.dumps(whole))
    rest = [drive(x, plant, 120, seed=9, start=cut)[0] for x in (whole, resumed, pickled)]
    assert rest[0] == rest[1] == rest[2]
    return resumed


@pytest.mark.parametrize("cut", [200, 201])
def test_resumes_bit_for_bit_through_json_and_pickle(cut):
    plant = DriftingLandscapePlant()
    whole = make(plant, seed=0)
    drive(whole, plant, cut)  # 201: stopped between the two blocks of an iteration; both in drift mode
    assert whole._drift_left > 0
    resumed = resumed_alike(whole, plant, 0, cut)
    assert whole.describe()["drifts"] == resumed.describe()["drifts"] >= 1


def test_resumes_bit_for_bit_in_a_plateau_search():
    plant = PlateauLandscapePlant()
    whole = make(plant, seed=1)
    for cut in range(1, 100):  # a search from block 27
        drive(whole, plant, 1, start=cut - 1, seed=cut)
        if whole._exploring and whole._y_plus is not None:
            break  # in a search, between the two blocks of an iteration
    assert whole._exploring
    resumed = resumed_alike(whole, plant, 1, cut)
    assert whole.describe()["explorations"] == resumed.describe()["explorations"] >= 1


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
    assert a.options.velocity_renew == 0.85 and a.options.start_perturbation == 0.025 and a.options.renew_on_motion
    assert a.options.z_max == 1.5 and a.options.watch_iterations == 40 and a.options.velocity_threshold == 0.5
    assert a.options.drift_threshold == 6.0 and a.options.outlier_bound == 2.5
    with pytest.raises(ValueError):
        make(DriftingLandscapePlant(), trend_rate=1.0)
    with pytest.raises(ValueError):
        make(DriftingLandscapePlant(), drift_radius_min=0.05, drift_radius_max=0.02)
    described = adaptix.make_adapter("trend-spsa", DriftingLandscapePlant().parameters()).describe()
    assert described["trends"] == described["drifts"] == 0


class AtOptimumPlant(LandscapePlant):
    """The smooth landscape started at its minimum (15 deg, 2.5e5 Pa): no slope and no progress to make."""

    def parameters(self):
        stride, pressure = super().parameters()
        return [stride.model_copy(update={"initial": 15.0}), pressure.model_copy(update={"initial": 2.5})]


def test_the_plateau_search_leaves_a_plateau_that_settled_radii_stay_on():
    optimum = SUITE_OPTIMA["landscape-plateau"]

    def left(**options):
        runs = [on_plant_options(PlateauLandscapePlant(), 300, seed, options) for seed in range(10)]
        return sum(costs[-100:].mean() < 1.05 * optimum for _, costs in runs), runs

    searched, runs = left()
    settled, _ = left(explore_start=0)
    assert searched >= 6 and settled <= 4  # 7 and 3 of 10 runs end within 5 % of the optimum
    assert sum(a.explorations > 0 for a, _ in runs) >= 5


def test_a_search_at_a_minimum_is_undone():
    optimum = SUITE_OPTIMA["landscape"]
    for seed in range(5):
        a, costs = on_plant_options(AtOptimumPlant(), 200, seed, {})
        # the cost rose around the centre: every search was undone, the centre put back where it started
        assert a.explorations >= 1 and a.reverts >= 1
        assert costs.mean() < 1.03 * optimum  # 1.0-2.1 % over 200 blocks (without a search: 0.4-1.3 %)


def test_an_alarm_at_a_wall_still_returns_after_a_trend_test():
    def alarm(**options):
        plant = LandscapePlant()
        plant.reset(4)
        a = make(plant, seed=4, **options)
        for b in range(120):
            a.tell(plant.working_cost(a.ask(), b) + plant.measurement_noise())
        a._since_trend, a._drift_left = 0, 0  # a trend test just now: an alarm would be a changed plant
        returns, jumps = a.returns, a.jumps
        for _ in range(40):
            # a probe over a wall: each pair's blocks differ by far more than the noise, the lower one
            # 4 noise scales above the level (the centre at the wall's foot)
            a.tell(plant.working_cost(a.ask(), 0) + 0.2)
            a.tell(plant.working_cost(a.ask(), 0) + 0.02)
            if a.returns + a.jumps != returns + jumps:
                break
        return a.returns - returns, a.jumps - jumps

    assert alarm() == (1, 0)  # the split pairs read as a wall: back to the best centre first
    assert alarm(wall_memory=0) == (0, 1)  # before: taken for a changed plant, the radii widened there


def test_the_best_centre_is_the_centre_averaged_as_the_level_is():
    plant = LandscapePlant()
    plant.reset(2)
    a = make(plant, seed=2)
    best = None
    for b in range(200):
        a.tell(plant.working_cost(a.ask(), b) + plant.measurement_noise())
        if a._best_level != best and a._y_plus is None:
            best = a._best_level
            assert a._best_x == a._x_average
    assert make(plant, return_to_average=False).options.return_to_average is False
