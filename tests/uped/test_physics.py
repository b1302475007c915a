"""Eq. 1 and 2 (piston), the contact law and the step kernel's laws (the Eq. 12 ground: tests/core/test_ground.py)."""

import math

import numpy as np
import pytest

from adaptix_uped import kernel
from adaptix_uped.compiled import interpreted
from adaptix_uped.physics import (
    AR1Sequence,
    GroundProfile,
    contact_forces,
    end_stop_force_n,
    foot_contact_force,
    foot_velocity,
    leg_points,
    piston_force_n,
    piston_stiffness_n_per_m,
    rod_chamber_pressure_pa,
    supplied_piston_force_n,
    valve_piston_force_n,
)

A, L0, PATM, KLIN = 2e-4, 0.05, 101325.0, 500.0


def test_eq1_piston_force_values():
    # at x = 0 only the preload (P_td - P_atm) A remains
    assert piston_force_n(0.0, 4e5, A, L0, PATM, KLIN) == pytest.approx((4e5 - PATM) * A)
    # half the gas column: pressure doubles (ideal gas, closed valve)
    x = L0 / 2
    assert piston_force_n(x, 4e5, A, L0, PATM, KLIN) == pytest.approx(2 * 4e5 * A - PATM * A + KLIN * x)
    # hand-computed point: 6e5 Pa, x = 10 mm
    expected = 6e5 * 2e-4 * 0.05 / 0.04 - 101325.0 * 2e-4 + 500.0 * 0.01
    assert piston_force_n(0.01, 6e5, A, L0, PATM, KLIN) == pytest.approx(expected)
    assert expected == pytest.approx(134.735)
    # numpy arrays work too
    xs = np.array([0.0, 0.01, 0.02])
    np.testing.assert_allclose(piston_force_n(xs, 6e5, A, L0, PATM, KLIN),
                               [piston_force_n(float(v), 6e5, A, L0, PATM, KLIN) for v in xs])


def test_eq2_is_the_derivative_of_eq1():
    for p_td in (2e5, 5e5, 1e6):
        for x in (0.0, 0.01, 0.03):
            h = 1e-7
            numeric = (piston_force_n(x + h, p_td, A, L0, PATM, KLIN) - piston_force_n(x - h, p_td, A, L0, PATM, KLIN)) / (2 * h)
            assert piston_stiffness_n_per_m(x, p_td, A, L0, KLIN) == pytest.approx(numeric, rel=1e-6)
    assert piston_stiffness_n_per_m(0.0, 4e5, A, L0, KLIN) == pytest.approx(4e5 * A / L0 + KLIN)


def test_valve_force_reduces_to_eq1_and_is_continuous_at_touchdown():
    for x in (0.0, 0.005, 0.02):
        assert valve_piston_force_n(x, 0.0, 4e5, A, L0, PATM, KLIN) == pytest.approx(piston_force_n(x, 4e5, A, L0, PATM, KLIN))
    # valve closes at x_td = 8 mm: the force there is the open-valve force, and it stiffens as Eq. 1 with L_td
    x_td = 0.008
    assert valve_piston_force_n(x_td, x_td, 4e5, A, L0, PATM, KLIN) == pytest.approx((4e5 - PATM) * A + KLIN * x_td)
    l_td = L0 - x_td
    x = 0.02
    expected = 4e5 * A * l_td / (l_td - (x - x_td)) - PATM * A + KLIN * x
    assert valve_piston_force_n(x, x_td, 4e5, A, L0, PATM, KLIN) == pytest.approx(expected)


def test_the_ground_is_the_core_s_and_still_importable_from_here():
    # the Eq. 12 ground moved to adaptix.ground (tests/core/test_ground.py); old imports keep working
    import adaptix.ground

    assert GroundProfile is adaptix.ground.GroundProfile and AR1Sequence is adaptix.ground.AR1Sequence


def test_contact_normal_force_and_damping():
    fn, ft, sliding = foot_contact_force(0.001, 0.0, 0.0, 0.0, 100e3, 100.0, 0.5)
    assert (fn, ft, sliding) == (pytest.approx(100.0), 0.0, False)
    # moving into the ground (v_n < 0) adds damping force, moving out removes it
    assert foot_contact_force(0.001, -0.2, 0.0, 0.0, 100e3, 100.0, 0.5)[0] == pytest.approx(120.0)
    assert foot_contact_force(0.001, 0.2, 0.0, 0.0, 100e3, 100.0, 0.5)[0] == pytest.approx(80.0)
    # the ground never pulls
    assert foot_contact_force(0.0001, 0.5, 0.0, 0.0, 100e3, 100.0, 0.5)[0] == 0.0


def test_contact_tangential_spring_damper_and_coulomb_cap():
    # small stretch: spring-damper
    fn, ft, sliding = foot_contact_force(0.002, 0.0, 0.0001, 0.01, 100e3, 100.0, 0.5)
    assert ft == pytest.approx(-100e3 * 0.0001 - 100.0 * 0.01) and not sliding
    # large stretch: capped at mu F_n, opposing the stretch
    fn, ft, sliding = foot_contact_force(0.002, 0.0, 0.01, 0.0, 100e3, 100.0, 0.5)
    assert sliding and ft == pytest.approx(-0.5 * fn) and fn == pytest.approx(200.0)
    fn, ft, sliding = foot_contact_force(0.002, 0.0, -0.01, 0.0, 100e3, 100.0, 0.5)
    assert sliding and ft == pytest.approx(0.5 * fn)


def test_vectorised_contact_law_matches_scalar_one():
    rng = np.random.default_rng(0)
    d = rng.uniform(-0.002, 0.003, 200)
    vn, u, vt = rng.normal(0, 0.3, 200), rng.normal(0, 0.002, 200), rng.normal(0, 0.3, 200)
    fn, ft, sl = contact_forces(d, vn, u, vt, 100e3, 100.0, 0.5)
    for i in range(200):
        if d[i] > 0:
            assert (fn[i], ft[i], sl[i]) == pytest.approx(foot_contact_force(d[i], vn[i], u[i], vt[i], 100e3, 100.0, 0.5))
        else:
            assert fn[i] == 0.0 and ft[i] == 0.0


# -- the step kernel's laws (compiled; the same functions interpreted give the same numbers) ------------
def test_supplied_piston_force_is_the_preload_plus_the_linear_spring():
    assert supplied_piston_force_n(0.01, 4e5, A, PATM, KLIN) == pytest.approx((4e5 - PATM) * A + KLIN * 0.01)
    # at the closing stroke the closed-valve law starts from the same force: no jump at touchdown
    assert valve_piston_force_n(0.01, 0.01, 4e5, A, L0, PATM, KLIN) == pytest.approx(
        supplied_piston_force_n(0.01, 4e5, A, PATM, KLIN))


def test_end_stops_push_back_only_outside_the_stroke():
    k, c, stroke = 1e6, 500.0, 0.05
    assert end_stop_force_n(0.02, -1.0, stroke, k, c) == 0.0
    assert end_stop_force_n(-0.001, 0.0, stroke, k, c) == pytest.approx(1000.0)  # past full extension: pushes in
    assert end_stop_force_n(stroke + 0.002, 0.0, stroke, k, c) == pytest.approx(-2000.0)  # past the stroke end
    assert end_stop_force_n(stroke + 0.002, 1.0, stroke, k, c) == pytest.approx(-2500.0)  # damping opposes motion


def test_rod_chamber_is_isothermal_then_relaxes_toward_its_port():
    dead = 0.01
    # no flow (keep = 1): p V constant, V ~ x + dead
    assert rod_chamber_pressure_pa(2e5, 0.0, 0.01, dead, PATM, 1.0) == pytest.approx(1e5)
    # negative compression (past the stop) counts as 0
    assert rod_chamber_pressure_pa(2e5, 0.0, -0.001, dead, PATM, 1.0) == pytest.approx(2e5)
    # full flow (keep = 0): the port's pressure
    assert rod_chamber_pressure_pa(2e5, 0.0, 0.01, dead, 6e5, 0.0) == 6e5
    keep = math.exp(-0.001 / 0.01)
    assert rod_chamber_pressure_pa(PATM, 0.0, 0.0, dead, 6e5, keep) == pytest.approx(6e5 + (PATM - 6e5) * keep)


GEOMETRY = (0.2, -0.02, math.radians(30), math.radians(-50), 0.12, 0.14)


def test_leg_points_by_hand_and_foot_velocity_is_their_derivative():
    ox, oz, p0, k0, l1, l2 = GEOMETRY
    # trunk level, joints at zero, piston extended: hip at the offset, segments at p0 and p0 + k0
    hx, hz, kx, kz, fx, fz, s2, c2, ls1, lc1 = leg_points(1.0, 0.3, 1.0, 0.0, 0.0, ox, oz, p0, k0, l1, l2, 0.0, 0.0, 0.0)
    assert (hx, hz) == pytest.approx((1.2, 0.28))
    assert (kx, kz) == pytest.approx((1.2 - l1 * math.sin(p0), 0.28 - l1 * math.cos(p0)))
    assert (fx, fz) == pytest.approx((kx - l2 * math.sin(p0 + k0), kz - l2 * math.cos(p0 + k0)))
    # the foot velocity against a central difference of the foot position along a trajectory
    rng = np.random.default_rng(3)
    q0, qd = rng.normal(0, 0.2, 6), rng.normal(0, 1.0, 6)  # x, z, pitch, hip, knee, compression and their rates
    q0[5], qd[5] = 0.01, 0.3

    def foot(t):
        x, z, b, h, k, s = q0 + t * qd
        return np.array(leg_points(x, z, math.cos(b), math.sin(b), b, ox, oz, p0, k0, l1, l2, h, k, s)[4:6])

    hx, hz, kx, kz, fx, fz, s2, c2, ls1, lc1 = leg_points(
        q0[0], q0[1], math.cos(q0[2]), math.sin(q0[2]), q0[2], ox, oz, p0, k0, l1, l2, q0[3], q0[4], q0[5])
    b1d = qd[2] + qd[3]
    velocity = foot_velocity(qd[0], qd[1], qd[2], hx - q0[0], hz - q0[1], ls1, lc1, l2 - q0[5], s2, c2,
                             b1d, b1d + qd[4], qd[5])
    h = 1e-6
    np.testing.assert_allclose(velocity, (foot(h) - foot(-h)) / (2 * h), rtol=1e-6, atol=1e-9)


def test_the_interpreted_kernel_calls_no_compiled_code():
    """kernel = "python" is the same code run by the interpreter all the way down."""
    for function in (kernel.interpreted_step, kernel.interpreted_end_of_sample):
        called = [function.__globals__[n] for n in function.__code__.co_names if n in function.__globals__]
        assert not [f for f in called if hasattr(f, "py_func")], called
    step_globals = kernel.interpreted_step.__globals__
    assert not hasattr(step_globals["foot_contact_force"], "py_func")
    assert step_globals["foot_contact_force"].__code__ is foot_contact_force.py_func.__code__
    # and an interpreted law gives the compiled one's numbers
    law = interpreted(valve_piston_force_n)
    assert law(0.02, 0.008, 4e5, A, L0, PATM, KLIN) == valve_piston_force_n(0.02, 0.008, 4e5, A, L0, PATM, KLIN)
