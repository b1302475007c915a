"""The paper's adapter, rule by rule (Eqs. 6-11, Table 1 and the start/edge rules)."""

import json
import math
import pickle

import pytest

from adaptix.adapters.base import AdapterError
from adaptix.adapters.sgd import CyclicSGD, SignSGD
from adaptix.parameters import ParameterSpace, ParameterSpec

R = dict(name="stride_angle", initial=12.0, lower=10.0, upper=25.0, unit="deg", step=0.3, saturation=25.0)
P = dict(name="touchdown_pressure", initial=4.0, lower=2.0, upper=10.0, unit="1e5 Pa", step=0.15, saturation=25.0)


def space(*specs):
    return ParameterSpace(ParameterSpec(**s) for s in specs)


def drive(adapter, costs):
    asked = []
    for c in costs:
        asked.append(adapter.ask())
        adapter.tell(c)
    return asked


def test_table1_hand_worked_example():
    a = CyclicSGD(space(R, P))
    # block 1: theta(0); block 2 probes P_td (i(2) = 1); block 3 probes r (i(3) = 0)
    assert a.ask() == {"stride_angle": 12.0, "touchdown_pressure": 4.0}
    a.tell(0.40)
    assert a.ask() == {"stride_angle": 12.0, "touchdown_pressure": 4.15}
    a.tell(0.38)
    assert a.ask() == {"stride_angle": 12.3, "touchdown_pressure": 4.15}
    a.tell(0.39)
    # block 4 (even, P_td): g = (0.38 - 0.40) / (4.15 - 4.0) = -0.1333;
    # P(4) = P(2) - (0.15 / 0.40) * 0.38 * tanh(25 * g) = 4.15 + 0.14214 = 4.29214
    b4 = a.ask()
    assert b4["stride_angle"] == 12.3
    assert b4["touchdown_pressure"] == pytest.approx(4.29214, abs=1e-5)
    assert b4["touchdown_pressure"] == 4.15 - (0.15 / 0.40) * 0.38 * math.tanh(25 * (0.38 - 0.40) / (4.15 - 4.0))
    a.tell(0.37)
    # block 5 (odd, r): g = (0.39 - 0.38) / (12.3 - 12.0) = 0.0333;
    # r(5) = r(3) - (0.3 / 0.40) * 0.39 * tanh(25 * g) = 12.3 - 0.2925 * 0.68226 = 12.10044
    b5 = a.ask()
    assert b5["touchdown_pressure"] == b4["touchdown_pressure"]
    assert b5["stride_angle"] == pytest.approx(12.10044, abs=1e-5)
    a.tell(0.36)
    # block 6 (even, P_td) uses blocks 4 and 3, which differ only in P_td
    b6 = a.ask()
    g = (0.37 - 0.39) / (b4["touchdown_pressure"] - 4.15)
    assert b6["touchdown_pressure"] == b4["touchdown_pressure"] - (0.15 / 0.40) * 0.37 * math.tanh(25 * g)
    assert b6["stride_angle"] == b5["stride_angle"]


def test_d_is_configurable_and_eta_normalises_by_first_cost():
    a = CyclicSGD(space(R), {"d": 3})
    drive(a, [0.5, 0.4])
    # N = 1: block 3 uses blocks 2 and 1; eta = c / CoT(1)^2, step = eta CoT(2)^2 tanh(S g)
    g = (0.4 - 0.5) / 0.3
    assert a.ask()["stride_angle"] == 12.3 - (0.3 / 0.5 ** 2) * 0.4 ** 2 * math.tanh(25 * g)


def test_n1_updates_every_block():
    a = CyclicSGD(space(R))
    asked = drive(a, [0.30, 0.31, 0.29])
    assert [v["stride_angle"] for v in asked] == [12.0, 12.3, asked[2]["stride_angle"]]
    g = (0.31 - 0.30) / 0.3
    assert asked[2]["stride_angle"] == 12.3 - (0.3 / 0.30) * 0.31 * math.tanh(25 * g)


def test_n3_cycles_in_declared_order():
    K = dict(name="knee_stiffness", initial=5.0, lower=1.0, upper=10.0, step=0.5)
    a = CyclicSGD(space(R, P, K))
    asked = drive(a, [0.5, 0.49, 0.48, 0.47, 0.46, 0.45, 0.44])
    changed = []
    for prev, cur in zip(asked, asked[1:]):
        diff = [k for k in cur if cur[k] != prev[k]]
        assert len(diff) <= 1  # one parameter per block
        changed.append(diff[0] if diff else None)
    # blocks 2..4 probe i(m) = (m-1) mod 3 -> P, K, r; then regular updates continue the cycle
    assert changed[:3] == ["touchdown_pressure", "knee_stiffness", "stride_angle"]
    assert changed[3:6] == ["touchdown_pressure", "knee_stiffness", "stride_angle"]
    assert asked[3]["knee_stiffness"] == 5.5
    # block 5 updates P from blocks 2 and 1
    g = (0.49 - 0.5) / 0.15
    assert asked[4]["touchdown_pressure"] == 4.15 - (0.15 / 0.5) * 0.49 * math.tanh(25 * g)


def test_sign_variant_steps_are_exactly_c():
    a = SignSGD(space(R, P))
    asked = drive(a, [0.40, 0.38, 0.39, 0.37, 0.36])
    b4, b5 = asked[3], asked[4]
    assert b4["touchdown_pressure"] == 4.15 + 0.15  # cost fell when P rose: keep going up by c
    assert b5["stride_angle"] == 12.3 - 0.3  # cost rose when r rose: step back by c
    assert a.describe()["coordinates"][0]["f"] == "sign" and a.describe()["coordinates"][0]["d"] == 1.0


def test_zero_denominator_at_upper_bound_probes_toward_interior():
    a = CyclicSGD(space(dict(R, initial=25.0)))
    asked = drive(a, [0.3, 0.3, 0.3])
    assert [v["stride_angle"] for v in asked] == [25.0, 25.0, 24.7]  # probe clipped, then downward


def test_zero_denominator_inside_probes_upward():
    a = SignSGD(space(R))
    # equal costs -> sign(0) = 0 -> no move -> next denominator is zero -> probe up by delta
    asked = drive(a, [0.3, 0.3, 0.3, 0.3])
    assert [v["stride_angle"] for v in asked] == [12.0, 12.0 + 0.3, 12.0 + 0.3, 12.0 + 0.3 + 0.3]


def test_updates_are_projected_onto_bounds():
    a = SignSGD(space(dict(R, initial=10.1)), {"parameters": {"stride_angle": {"c": 5.0, "delta": 0.2}}})
    asked = drive(a, [0.3, 0.2, 0.1])
    assert asked[1]["stride_angle"] == pytest.approx(10.3)
    assert asked[2]["stride_angle"] == 10.1 + 0.2 + 5.0  # up by c = 5 (cost fell)
    a2 = SignSGD(space(dict(R, initial=10.1)), {"parameters": {"stride_angle": {"c": 5.0, "delta": 0.2}}})
    asked2 = drive(a2, [0.1, 0.2, 0.3])
    assert asked2[2]["stride_angle"] == 10.0  # down by 5, projected onto the lower bound


def test_per_parameter_overrides_resolve():
    a = CyclicSGD(space(R, P), {"f": "sign", "d": 1, "parameters": {"stride_angle": {"c": 0.6, "S": 10, "f": "tanh", "d": 2}}})
    coords = {c["name"]: c for c in a.describe()["coordinates"]}
    assert coords["stride_angle"] == {"name": "stride_angle", "c": 0.6, "S": 10.0, "delta": 0.6, "d": 2.0, "f": "tanh"}
    assert coords["touchdown_pressure"]["f"] == "sign" and coords["touchdown_pressure"]["delta"] == 0.15
    with pytest.raises(ValueError, match="unknown parameters"):
        CyclicSGD(space(R), {"parameters": {"nope": {"c": 1}}})


@pytest.mark.parametrize("bad", [math.nan, math.inf, -0.1])
def test_bad_costs_raise_and_leave_adapter_unchanged(bad):
    a = CyclicSGD(space(R, P))
    drive(a, [0.4, 0.38])
    a.ask()
    before = json.dumps(a.state_dict())
    with pytest.raises(ValueError):
        a.tell(bad)
    assert json.dumps(a.state_dict()) == before


def test_tell_before_ask_raises():
    a = CyclicSGD(space(R))
    with pytest.raises(AdapterError, match="before ask"):
        a.tell(0.3)
    a.ask()
    a.tell(0.3)
    with pytest.raises(AdapterError):
        a.tell(0.3)


def test_ask_is_idempotent_until_tell():
    a = CyclicSGD(space(R, P))
    drive(a, [0.4, 0.38, 0.39])
    assert a.ask() == a.ask()


def test_state_dict_resume_is_bit_for_bit_and_pickles():
    costs = [0.3 + 0.01 * math.sin(k * 1.7) + 0.002 * (k % 5) for k in range(60)]
    full = CyclicSGD(space(R, P))
    reference = drive(full, costs)
    first = CyclicSGD(space(R, P))
    drive(first, costs[:23])
    first.ask()  # a pending ask survives the checkpoint too
    state = json.loads(json.dumps(first.state_dict()))
    resumed = CyclicSGD(space(R, P))
    resumed.load_state_dict(state)
    assert drive(resumed, costs[23:]) == reference[23:]
    clone = pickle.loads(pickle.dumps(first))
    assert drive(clone, costs[23:]) == reference[23:]
