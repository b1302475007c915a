"""The peer adapters with their real libraries: bounds, seeds, bit-for-bit resume,
progress on a noisy problem, and the message when a library is missing."""

import json
import math
import pickle
import sys

import numpy as np
import pytest

import adaptix
from adaptix.adapters.common import MissingLibraryError, UnitBox, pack, unpack
from adaptix.parameters import ParameterSpace, ParameterSpec
from adaptix.registry import UnknownNameError, default_registry

PEERS = ["spsa", "esc", "cma", "bo", "nevergrad:OnePlusOne", "nevergrad:TBPSA"]
SPECS = [dict(name="angle_deg", initial=12.0, lower=10.0, upper=25.0, step=0.3),
         dict(name="pressure_1e5pa", initial=4.0, lower=2.0, upper=10.0, step=0.15),
         dict(name="gain", initial=0.5, lower=0.0, upper=1.0, step=0.05)]
OPTIMUM = {"angle_deg": 15.0, "pressure_1e5pa": 2.5, "gain": 0.8}


def cost(values, rng):
    """A noisy bowl, minimum 0.2 at OPTIMUM, in each parameter's range."""
    spans = {"angle_deg": 15.0, "pressure_1e5pa": 8.0, "gain": 1.0}
    return 0.2 + sum(((values[k] - OPTIMUM[k]) / spans[k]) ** 2 for k in values) + rng.normal(0, 0.002)


def drive(adapter, blocks, seed=0, start=0):
    rng = np.random.default_rng([seed, start])
    asked = []
    for _ in range(blocks):
        values = adapter.ask()
        asked.append(values)
        adapter.tell(cost(values, rng))
    return asked


@pytest.mark.parametrize("name", PEERS)
def test_peer_stays_in_bounds_and_is_seeded(name):
    a = adaptix.make_adapter(name, SPECS, seed=5)
    asked = drive(a, 40)
    space = ParameterSpace(ParameterSpec(**s) for s in SPECS)
    for values in asked:
        space.check(values)  # raises outside the bounds
    again = drive(adaptix.make_adapter(name, SPECS, seed=5), 40)
    assert asked == again
    if name != "esc":  # Scheinker's dither is deterministic: its seed changes nothing
        assert drive(adaptix.make_adapter(name, SPECS, seed=6), 40) != asked


@pytest.mark.parametrize("name", PEERS)
def test_peer_resumes_bit_for_bit_from_json_state(name):
    whole = adaptix.make_adapter(name, SPECS, seed=2)
    first = drive(whole, 13)
    state = json.loads(json.dumps(whole.state_dict()))  # through JSON, as a checkpoint file
    resumed = adaptix.make_adapter(name, SPECS, seed=2)
    resumed.load_state_dict(state)
    assert resumed.ask() == whole.ask()  # the pending proposal survives too
    assert drive(resumed, 17, start=1) == drive(whole, 17, start=1)
    assert len(first) == 13
    pickle.loads(pickle.dumps(whole))  # an adapter pickles


@pytest.mark.parametrize("name", ["spsa", "esc", "cma", "bo", "nevergrad:OnePlusOne"])
def test_peer_makes_progress_on_a_noisy_bowl(name):
    a = adaptix.make_adapter(name, SPECS, seed=1)
    rng = np.random.default_rng(0)
    costs = []
    for _ in range(120):
        values = a.ask()
        costs.append(cost(values, rng))
        a.tell(costs[-1])
    # the start costs 0.2 + 0.04 + 0.0352 + 0.09; every peer ends well below it
    assert costs[0] > 0.36
    assert np.mean(costs[-20:]) < 0.30, np.mean(costs[-20:])


def test_cma_one_candidate_per_block_in_pycma_order():
    a = adaptix.make_adapter("cma", SPECS, {"popsize": 4}, seed=0)
    first = [a.ask()]
    a.tell(1.0)
    for _ in range(3):
        first.append(a.ask())
        a.tell(1.0)
    # a generation of 4 distinct candidates, then pycma has been told and samples anew
    assert len({tuple(v.values()) for v in first}) == 4
    assert a._candidates == [] and a._es.countiter == 1


def test_cma_one_parameter():
    a = adaptix.make_adapter("cma", SPECS[:1], seed=0)
    asked = drive(a, 12)
    assert all(10.0 <= v["angle_deg"] <= 25.0 for v in asked) and set(asked[0]) == {"angle_deg"}


def test_cma_leaves_the_global_numpy_generator_alone():
    np.random.seed(123)
    expected = np.random.rand()
    np.random.seed(123)
    drive(adaptix.make_adapter("cma", SPECS, seed=0), 20)
    assert np.random.rand() == expected


def test_bo_starts_at_the_initial_values_and_gp_needs_torch():
    a = adaptix.make_adapter("bo", SPECS, seed=0)
    assert a.ask() == pytest.approx({s["name"]: s["initial"] for s in SPECS})
    try:
        import torch  # noqa: F401
    except ImportError:
        with pytest.raises(MissingLibraryError, match="torch"):
            adaptix.make_adapter("bo", SPECS, {"sampler": "gp"})


def test_spsa_gains_follow_spall():
    a = adaptix.make_adapter("spsa", SPECS, {"a": 0.01, "c": 0.1, "A": 5}, seed=0)
    x0 = list(a._x)
    plus = a.ask()
    a.tell(0.5)
    minus = a.ask()
    a.tell(0.3)
    box = a.box
    xp, xm = box.to_unit(plus), box.to_unit(minus)
    # c_0 = c / 1^gamma = 0.1: the two probes are x0 +- 0.1 Delta
    for i in range(3):
        assert xp[i] - x0[i] == pytest.approx(-(xm[i] - x0[i])) and abs(xp[i] - x0[i]) == pytest.approx(0.1)
    # g = (0.5 - 0.3) / (2 * 0.1) * Delta = Delta; a_0 = 0.01 / (0 + 1 + 5)^0.602
    a_0 = 0.01 / 6 ** 0.602
    delta = [round((p - x) / 0.1) for p, x in zip(xp, x0)]
    assert a._x == pytest.approx([x - a_0 * d for x, d in zip(x0, delta)])
    # the next perturbation is c_1 = 0.1 / 2^0.101
    plus = a.ask()
    assert max(abs(p - x) for p, x in zip(box.to_unit(plus), a._x)) == pytest.approx(0.1 / 2 ** 0.101)


def test_spsa_projects_probes_onto_the_bounds():
    specs = [dict(SPECS[0], initial=25.0), dict(SPECS[1], initial=2.0)]
    a = adaptix.make_adapter("spsa", specs, {"c": 0.3}, seed=0)
    asked = drive(a, 30)
    assert all(10.0 <= v["angle_deg"] <= 25.0 and 2.0 <= v["pressure_1e5pa"] <= 10.0 for v in asked)
    assert any(v["angle_deg"] == 25.0 for v in asked)


def test_esc_follows_a_drifting_optimum():
    spec = [dict(name="x", initial=0.3, lower=0.0, upper=1.0, step=0.1),
            dict(name="y", initial=0.5, lower=0.0, upper=1.0, step=0.1)]
    a = adaptix.make_adapter("esc", spec, {"oscillation_size": 0.05, "gain": 40.0})
    xs = []
    for k in range(600):
        target = 0.3 + 0.4 * k / 600  # the optimum drifts from 0.3 to 0.7
        v = a.ask()
        xs.append(v["x"])
        a.tell(0.2 + (v["x"] - target) ** 2 + (v["y"] - 0.5) ** 2)
    assert np.mean(xs[-50:]) > 0.55  # it followed the drift (it started at 0.3)


def test_nevergrad_by_name_through_the_registry():
    registry = default_registry()
    assert "nevergrad:*" in registry.names("adapters")
    a = registry.factory("adapters", "nevergrad:DE")(ParameterSpace(ParameterSpec(**s) for s in SPECS), {}, 0)
    assert a.options.optimizer == "DE"
    with pytest.raises(ValueError, match="no optimizer 'NoSuchOptimiser'"):
        adaptix.make_adapter("nevergrad:NoSuchOptimiser", SPECS)
    with pytest.raises(UnknownNameError):
        adaptix.make_adapter("nosuchfamily:X", SPECS)


@pytest.mark.parametrize("name, module", [("cma", "cma"), ("bo", "optuna"), ("nevergrad:NGOpt", "nevergrad"),
                                          ("esc", "cernml.extremum_seeking")])
def test_missing_library_fails_only_when_used_and_says_how_to_install(monkeypatch, name, module):
    monkeypatch.setitem(sys.modules, module, None)  # import of it now raises ImportError
    assert name.split(":")[0] in " ".join(default_registry().names("adapters"))
    with pytest.raises(MissingLibraryError, match=r"pip install 'adaptix\[peers\]'"):
        adaptix.make_adapter(name, SPECS)


def test_unit_box_round_trip_and_pack():
    space = ParameterSpace(ParameterSpec(**s) for s in SPECS)
    box = UnitBox(space)
    assert box.initial() == pytest.approx([2 / 15, 0.25, 0.5])
    assert box.from_unit([1.0, 0.0, 1.0 + 1e-12]) == {"angle_deg": 25.0, "pressure_1e5pa": 2.0, "gain": 1.0}
    assert unpack(pack({"a": [1.5, math.pi]}), "cma") == {"a": [1.5, math.pi]}
