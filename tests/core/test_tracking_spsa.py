"""tracking-spsa: bounds, N parameters, resume, invariances, and its targets on the
benchmark suite (seeded runs on the landscape plants: numbers, not timing)."""

import json
import math

import numpy as np
import pytest

import adaptix
from adaptix.adapters.tracking import TrackingSPSA
from adaptix.experiments.compare import run_compare
from adaptix.experiments.runner import ExperimentContext
from adaptix.landscape_suite import SUITE_OPTIMA
from adaptix.parameters import ParameterSpace, ParameterSpec
from adaptix.runs.config import RunConfig
from adaptix.runs.execution import InProcessExecutor
from adaptix.runs.store import RunStore

SPECS = [dict(name="angle_deg", initial=12.0, lower=10.0, upper=25.0, step=0.3),
         dict(name="pressure_1e5pa", initial=4.0, lower=2.0, upper=10.0, step=0.15),
         dict(name="gain", initial=0.5, lower=0.0, upper=1.0, step=0.05)]


def bowl(values, rng, scale=1.0, offset=0.0, units=(1.0, 1.0, 1.0)):
    centre, spans = (15.0, 2.5, 0.8), (15.0, 8.0, 1.0)
    x = [values[s["name"]] / u for s, u in zip(SPECS, units)]
    f = 0.2 + sum(((xi - c) / w) ** 2 for xi, c, w in zip(x, centre, spans)) + rng.normal(0, 0.003)
    return scale * f + offset


def drive(adapter, blocks, **bowl_args):
    rng = np.random.default_rng(0)
    asked = []
    for _ in range(blocks):
        v = adapter.ask()
        asked.append(v)
        adapter.tell(bowl(v, rng, **bowl_args))
    return asked


def test_converges_on_a_noisy_bowl_in_three_parameters():
    a = adaptix.make_adapter("tracking-spsa", SPECS, seed=0)
    asked = drive(a, 200)
    centre = a.centre
    assert centre["angle_deg"] == pytest.approx(15.0, abs=0.8)
    assert centre["pressure_1e5pa"] == pytest.approx(2.5, abs=0.5)
    assert centre["gain"] == pytest.approx(0.8, abs=0.06)
    assert len(asked) == 200


def test_never_proposes_outside_the_bounds():
    # the cost falls without end toward a corner: the adapter pushes against the bounds
    a = adaptix.make_adapter("tracking-spsa", SPECS, {"rho0": 0.25, "rho_max": 1.0, "c_max": 0.5}, seed=3)
    space = ParameterSpace(ParameterSpec(**s) for s in SPECS)
    for k in range(300):
        v = a.ask()
        space.check(v)
        a.tell(-sum(v.values()) + 0.01 * math.sin(k))
    assert a.centre["gain"] == 1.0 and a.centre["angle_deg"] == 25.0  # it got to the corner


def test_resumes_bit_for_bit_mid_iteration():
    whole = adaptix.make_adapter("tracking-spsa", SPECS, seed=4)
    drive(whole, 37)  # an odd count: stopped between the two blocks of an iteration
    state = json.loads(json.dumps(whole.state_dict()))
    resumed = adaptix.make_adapter("tracking-spsa", SPECS, seed=4)
    resumed.load_state_dict(state)
    assert drive(resumed, 80) == drive(whole, 80)


def test_seeded():
    assert drive(adaptix.make_adapter("tracking-spsa", SPECS, seed=1), 30) == \
        drive(adaptix.make_adapter("tracking-spsa", SPECS, seed=1), 30)
    assert drive(adaptix.make_adapter("tracking-spsa", SPECS, seed=2), 30) != \
        drive(adaptix.make_adapter("tracking-spsa", SPECS, seed=1), 30)


def test_invariant_to_an_affine_change_of_the_cost():
    plain = drive(adaptix.make_adapter("tracking-spsa", SPECS, seed=5), 120)
    # x 37 and - 50: the costs are now negative, which this adapter accepts
    changed = drive(adaptix.make_adapter("tracking-spsa", SPECS, seed=5), 120, scale=37.0, offset=-50.0)
    for p, c in zip(plain, changed):
        assert c == pytest.approx(p, rel=1e-9, abs=1e-9)


def test_invariant_to_the_parameters_units():
    plain = drive(adaptix.make_adapter("tracking-spsa", SPECS, seed=6), 120)
    # the angle in rad and the pressure in Pa: same problem, other working units
    units = (math.pi / 180, 1e5, 1.0)
    specs = [dict(s, initial=s["initial"] * u, lower=s["lower"] * u, upper=s["upper"] * u) for s, u in zip(SPECS, units)]
    a = TrackingSPSA(ParameterSpace(ParameterSpec(**s) for s in specs), seed=6)
    rng = np.random.default_rng(0)
    for p in plain:
        v = a.ask()
        for s, u in zip(SPECS, units):
            assert v[s["name"]] / u == pytest.approx(p[s["name"]], rel=1e-9)
        a.tell(bowl(v, rng, units=units))


def test_rejects_bad_options():
    with pytest.raises(ValueError, match="rho_min <= rho0"):
        adaptix.make_adapter("tracking-spsa", SPECS, {"rho0": 0.001})
    with pytest.raises(ValueError):
        adaptix.make_adapter("tracking-spsa", SPECS, {"no_such_option": 1})


def test_a_long_step_that_makes_the_cost_much_worse_is_undone():
    # one parameter; a wide first radius so the first step is long (> reject_step, 6 % of the range)
    a = TrackingSPSA(ParameterSpace([ParameterSpec(name="x", initial=0.5, lower=0.0, upper=1.0, step=0.1)]),
                     {"rho0": 0.1}, seed=0)
    start = a.centre["x"]
    a.ask(); a.tell(1.0)
    a.ask(); a.tell(0.0)  # a clear slope: the centre takes a long step
    stepped = a.centre["x"]
    assert abs(stepped - start) > 0.06
    a.ask(); a.tell(10.0)
    a.ask(); a.tell(10.0)  # the pair mean there is far above the last one (0.5): over a wall
    assert a.rejects == 1
    assert a.centre["x"] == start  # back where the last good pair was measured
    assert a._rho == [pytest.approx(0.1 * 0.6)]  # and a narrower radius


def test_small_steps_are_not_tested():
    # a small step (rho0 = 0.02, so at most 0.05 of the range) followed by a rise: no undo,
    # the change detector deals with a cost that stays high
    a = TrackingSPSA(ParameterSpace([ParameterSpec(name="x", initial=0.5, lower=0.0, upper=1.0, step=0.1)]),
                     {"rho0": 0.02}, seed=0)
    for cost in (1.0, 0.0, 10.0, 10.0):
        a.ask(); a.tell(cost)
    assert a.rejects == 0


def test_settling_shrinks_the_probes_when_nothing_improves():
    # after k iterations without progress the probe floor is c_min T / (T + k), at least settle_min c_min
    opts = {"settle_iterations": 10, "settle_gain": 0.0, "settle_min": 0.4}
    a = TrackingSPSA(ParameterSpace([ParameterSpec(name="x", initial=0.5, lower=0.0, upper=1.0, step=0.1)]), opts, seed=0)
    rng = np.random.default_rng(0)
    for _ in range(2 * 60):  # pure noise: the radius falls to its floor, nothing improves
        a.ask(); a.tell(float(rng.normal()))
    assert _probe_half_spacing(a) == pytest.approx(0.01 * 0.4)
    plain = TrackingSPSA(ParameterSpace([ParameterSpec(name="x", initial=0.5, lower=0.0, upper=1.0, step=0.1)]),
                         {"settle_iterations": 0}, seed=0)
    for _ in range(2 * 60):
        plain.ask(); plain.tell(float(rng.normal()))
    assert _probe_half_spacing(plain) >= 0.01  # without settling the floor stays c_min


def _probe_half_spacing(adapter):
    plus = adapter.ask()["x"]; adapter.tell(0.0)
    minus = adapter.ask()["x"]; adapter.tell(0.0)
    return abs(plus - minus) / 2


def _suite(tmp_path, plant, runs, change=None):
    store = RunStore(tmp_path / f"{plant}.db")
    schedule = [] if change is None else [{"block": 151, "plant_settings": change}]
    cfg = RunConfig(plant=plant, gait=None, blocks=300, seed=1, schedule=schedule)
    ctx = ExperimentContext(store, InProcessExecutor())
    result = run_compare(ctx, cfg, ["tracking-spsa"], runs, optimum=SUITE_OPTIMA[plant],
                         change_block=None if change is None else 151)
    store.close()
    return result.summary()["tracking-spsa"]


def test_targets_on_the_smooth_landscape(tmp_path):
    s = _suite(tmp_path, "landscape", 20)
    assert s["blocks_to_5pct"][0] <= 23
    assert s["regret"][0] <= 1.3
    assert s["reached_5pct_share"] == 1.0


def test_targets_after_the_optimum_moves(tmp_path):
    s = _suite(tmp_path, "landscape-moving", 20,
               {"optimum_shift_stride_angle_deg": 3.0, "optimum_shift_touchdown_pressure": 1.5})
    assert s["recovered_share"] == 1.0
    assert s["max_recovery_blocks"] <= 25


def test_targets_on_the_rugged_landscape(tmp_path):
    s = _suite(tmp_path, "landscape-rugged", 20)
    assert s["reached_5pct_share"] == 1.0
    # the target, met by 0.1 % on these seeds (docs/adapters.md: 3.9 %); 4.6 % without settling
    assert s["steady_excess_pct"][0] <= 4.0


def test_example_shop_pricing_runs_outside_robots():
    import subprocess
    import sys
    from pathlib import Path

    example = Path(__file__).resolve().parents[2] / "examples" / "shop_pricing.py"
    done = subprocess.run([sys.executable, str(example), "--days", "300", "--seed", "1"], capture_output=True,
                          text=True, timeout=120, check=True)
    out = json.loads(done.stdout.strip().splitlines()[-1])
    assert out["resumed_identical"] is True  # save/restore through JSON changed nothing
    # from 20 EUR with almost no ads (~625 EUR/day expected) to within 5 % of the best expected profit
    assert out["first_week_mean_profit_eur"] < 900
    assert out["last_month_expected_profit_eur"] > 0.95 * out["best_expected_profit_eur"]
