"""The reactive bound (plugins/gaits/reactive.py): its declared gains, how `bound` resolves to it on a
plant that senses contact, the kernel's contact program phase by phase, and UPed bounding with it."""

import math

import numpy as np
import pytest

from adaptix.plant import ContactProgram, GaitMismatchError
from adaptix.runs.config import RunConfig
from adaptix.runs.resolve import resolve
from adaptix_gaits.reactive import REACTIVE_GAINS, ReactiveBoundGait
from adaptix_gaits.two_beat import BoundGait, OpenLoopBoundGait
from adaptix_uped import kernel
from adaptix_uped.valves import VALVE_CLOSED, VALVE_RETRACT, VALVE_SUPPLY

DEG = math.pi / 180.0


def test_the_gains_are_declared_in_deg_and_deg_per_s():
    specs = {p.name: p for p in ReactiveBoundGait().parameters()}
    assert set(specs) == set(REACTIVE_GAINS) == {"front_touchdown_angle", "hind_touchdown_angle", "stance_sweep_rate",
                                                 "sweep_limit_angle", "swing_rate"}
    assert specs["front_touchdown_angle"].unit == "deg" and specs["stance_sweep_rate"].unit == "deg/s"
    for spec in specs.values():
        assert spec.si_per_unit == DEG and spec.lower <= spec.initial <= spec.upper


def _program(gait, values=None):
    values = values or {p.name: p.initial * p.si_per_unit for p in gait.parameters()}
    return gait.contact_program(values)


def test_bound_is_the_reactive_bound_on_uped_only():
    setup = resolve(RunConfig(plant="uped", gait="bound", blocks=1), build_adapter=False)
    try:
        assert isinstance(setup.gait, ReactiveBoundGait)
        assert "hind_touchdown_angle" in setup.space.names and "stride_angle" not in setup.space.names
    finally:
        setup.close()
    setup = resolve(RunConfig(plant="uped", gait="open-loop-bound", blocks=1), build_adapter=False)
    try:
        assert type(setup.gait) is OpenLoopBoundGait and _program(setup.gait) is None
    finally:
        setup.close()
    # the open-loop gaits have no contact program: Solo-12's bound (no contact sensing) stays as it was
    assert BoundGait.contact_variant == "reactive-bound" and _program(BoundGait()) is None


def test_contact_program_groups_every_leg():
    program = _program(ReactiveBoundGait())
    assert program.group_of_leg(("hind_left", "front_left", "hind_right", "front_right")) == (1, 0, 1, 0)
    with pytest.raises(GaitMismatchError, match="leave out"):
        ContactProgram((("front_left",),), (True,), (0,), (1,), (0,), (1,), 0.01).group_of_leg(("front_left", "hind_left"))


def _machine(td=-10.0, sweep=100.0, limit=10.0, swing=200.0, lead_s=0.02, debounce=3, in_flight=(1.0, 0.0),
             wait_for_support=False):
    """A contact program in the kernel's C_* slots (two groups: legs 0, 1 and legs 2, 3) and its state."""
    prog = np.zeros(kernel.N_PROGRAM)
    for g in range(2):
        gains = kernel.C_GAINS + kernel.N_GAINS * g
        prog[gains:gains + kernel.N_GAINS] = np.array([td, sweep, limit, swing]) * DEG  # G_TD, G_SWEEP, G_LIMIT, G_SWING
    prog[[kernel.C_LEAD, kernel.C_TS, kernel.C_DEBOUNCE]] = lead_s, 0.001, debounce
    prog[[kernel.C_EARLY, kernel.C_CHARGE, kernel.C_NGROUPS, kernel.C_WAIT]] = (VALVE_RETRACT, VALVE_SUPPLY, 2,
                                                                           float(wait_for_support))
    prog[kernel.C_GROUP:kernel.C_GROUP + 4] = 0, 0, 1, 1
    state = np.zeros((2, kernel.N_PROGRAM_STATE))
    state[:, kernel.S_FLIGHT] = in_flight
    return prog, state


def _run(prog, state, contacts):
    """The contact program (interpreted) over rows of contact flags (n x 4); the commands it writes."""
    n = len(contacts)
    targets, rates, modes = np.zeros((n, 4)), np.zeros((n, 4)), np.full((n, 4), -1, dtype=np.int64)
    ist = np.zeros((4, kernel.N_ISTATE), dtype=np.int64)
    for j, row in enumerate(contacts):
        ist[:, kernel.I_CONTACT] = row
        kernel.contact_phases.py_func(j, ist, prog, state, targets, rates, modes)
    return targets, rates, modes


def test_flight_swings_forward_charges_before_arrival_and_lands_only_when_charged():
    prog, state = _machine()
    # group 0 in flight from 0 deg: swings forward at 200 deg/s, reaching -10 deg after 50 ms
    contacts = np.zeros((80, 4), dtype=np.int64)
    contacts[:, 2:] = 1  # the hind pair stands
    contacts[5:8, 0] = 1  # a scuff while retracting: no touchdown
    contacts[70:, 0] = 1  # the touchdown
    targets, rates, modes = _run(prog, state, contacts)
    assert targets[1, 0] == pytest.approx(-0.2 * DEG) and rates[1, 0] == pytest.approx(-200 * DEG)
    assert (modes[:8, 0] == VALVE_RETRACT).all()  # the scuff did not land it
    # the charge fires when the hips are lead * swing (4 deg) from the touchdown angle: at -6 deg, 30 ms
    charged = np.flatnonzero(modes[:, 0] == VALVE_SUPPLY)
    assert charged[0] == 30 and targets[30, 0] == pytest.approx(-6.0 * DEG)
    assert targets[60, 0] == pytest.approx(-10 * DEG) and rates[60, 0] == 0.0  # held at theta_td
    # touchdown at 70: stance, valve closed, sweeping back from -10 deg at 100 deg/s
    assert modes[69, 0] == VALVE_SUPPLY and modes[70, 0] == VALVE_CLOSED
    assert targets[79, 0] == pytest.approx((-10 + 0.9) * DEG) and rates[79, 0] == pytest.approx(100 * DEG)
    assert (targets[:, 1] == targets[:, 0]).all()  # a pair shares its phase


def test_stance_ends_at_a_sensed_liftoff_after_the_debounce_or_at_the_sweep_limit():
    prog, state = _machine(in_flight=(0.0, 0.0))
    contacts = np.ones((300, 4), dtype=np.int64)
    contacts[20:22, 0:2] = 0  # a 2 ms bounce: shorter than the 3-sample debounce, still stance
    contacts[50:, 0:2] = 0  # lift-off of the front pair
    targets, rates, modes = _run(prog, state, contacts)
    front = modes[:, 0]
    assert (front[:52] == VALVE_CLOSED).all() and front[52] == VALVE_RETRACT  # 3rd sample off the ground
    assert targets[51, 0] == pytest.approx(5.1 * DEG)  # it swept from 0 at 100 deg/s
    # the hind pair never lifts: its stance ends when the sweep reaches the 10 deg limit (100 ms)
    hind = modes[:, 2]
    assert (hind[:101] == VALVE_CLOSED).all() and hind[101] == VALVE_RETRACT
    assert targets[100, 2] == pytest.approx(10 * DEG) and rates[100, 2] == 0.0


def test_uped_bounds_forward_with_the_default_gains_and_its_pairs_switch_on_contact():
    """Seed 0, noiseless: a block of walking in, then two 5-stride blocks (docs/gaits.md, "The reactive bound").
    The default gains, examples/reactive_bound_search.py's best on the final model (stage 7's), walk it at
    0.610 and 0.628 m/s and CoT 0.497 and 0.503 (measured), within issue 21's targets (>= 0.3 m/s, CoT at most
    twice the trot's best, 2 x 0.2682 = 0.536)."""
    from adaptix.metrics import ElectricalCoT
    from adaptix_uped.plant import UPedPlant

    plant = UPedPlant({"cost_noise_std": 0.0})
    gait = ReactiveBoundGait()
    values = {p.name: p.initial * p.si_per_unit for p in [*gait.parameters(), *plant.parameters()]}
    walked = []
    counted = plant._walk_counted
    plant._walk_counted = lambda *args: walked.append(counted(*args)) or walked[-1]
    records = [plant.run_block(gait, values, 5) for _ in range(3)]
    assert all(r.valid for r in records), [r.invalid_reason for r in records]
    for record in records[1:]:
        assert 0.55 < record.mean_forward_velocity_m_s < 0.7
        assert 0.46 < ElectricalCoT().compute(record) < 2 * 0.2682
    swing, (_, _, contact, *_) = walked[-1]
    front, hind = swing[:, 0], swing[:, 2]
    assert (swing[:, 1] == front).all() and (swing[:, 3] == hind).all()  # a pair shares its phase
    touchdowns = np.flatnonzero(front[:-1] & ~front[1:]) + 1
    liftoffs = np.flatnonzero(~front[:-1] & front[1:]) + 1
    assert len(touchdowns) >= 4 and len(liftoffs) >= 4  # it bounds: the phases switch every stride
    # each stance began on a sensed contact (the sample before: the contact the loop read)
    assert contact[touchdowns - 1, 0].all() or contact[touchdowns - 1, 1].all()
    # the sweep reaches theta_lim (theta_lim - theta_td) / omega_s = 7.6 deg / 346 deg/s = 22 ms after touchdown;
    # the hind pair is then in the air, so the front pair holds the limit (the waiting rule) until its feet leave
    # the ground: every flight began on a sensed lift-off (the pair 10 ms out of contact) with the hind pair in
    # the air, after stances of 91-93 ms (measured), the trunk then airborne
    stances = [int(liftoffs[liftoffs > k][0] - k) for k in touchdowns if (liftoffs > k).any()]
    full_sweep = (values["sweep_limit_angle"] - values["front_touchdown_angle"]) / values["stance_sweep_rate"] / 1e-3
    assert stances and all(full_sweep + 60 <= n <= full_sweep + 80 for n in stances), (stances, full_sweep)
    sensed = np.array([not contact[k - 10:k, 0:2].any() for k in liftoffs])  # the contacts the loop read
    assert sensed.all() and hind[liftoffs].all()


def test_waiting_for_support_the_last_pair_standing_holds_its_sweep_limit_until_the_other_lands():
    prog, state = _machine(in_flight=(1.0, 0.0), wait_for_support=True)
    contacts = np.zeros((200, 4), dtype=np.int64)
    contacts[:, 2:] = 1  # the hind pair stands from 0 deg; its sweep reaches the 10 deg limit at 100 ms
    contacts[150:, 0:2] = 1  # the front pair (charged since 30 ms) lands at 150 ms
    targets, rates, modes = _run(prog, state, contacts)
    hind = modes[:, 2]
    assert (hind[:150] == VALVE_CLOSED).all()  # held at the limit while the front pair was in the air
    assert targets[140, 2] == pytest.approx(10 * DEG) and rates[140, 2] == 0.0
    assert modes[150, 0] == VALVE_CLOSED and hind[150] == VALVE_RETRACT  # the front pair lands, the hind one lifts
    # without the rule the hind pair leaves at its limit, with the front pair still in the air
    prog, state = _machine(in_flight=(1.0, 0.0))
    _, _, modes = _run(prog, state, contacts)
    assert modes[101, 2] == VALVE_RETRACT and modes[101, 0] == VALVE_SUPPLY


def test_the_compiled_contact_program_gives_the_interpreted_numbers():
    """kernel = "numba" and "python" walk the reactive bound bit for bit (two short blocks, no warm-up)."""
    from adaptix_uped.plant import UPedPlant

    out = []
    for kernel_name in ("python", "numba"):
        plant = UPedPlant({"cost_noise_std": 0.0, "warmup_strides": 0, "kernel": kernel_name})
        gait = ReactiveBoundGait()
        values = {p.name: p.initial * p.si_per_unit for p in [*gait.parameters(), *plant.parameters()]}
        records = [plant.run_block(gait, values, 1) for _ in range(2)]
        assert all(r.valid for r in records)
        out.append([(r.mean_forward_velocity_m_s, r.motor_current_a.tobytes()) for r in records]
                   + [plant.skeleton.getPositions().tolist(), plant._program_state.tolist()])
    assert out[0] == out[1]
