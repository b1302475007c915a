"""adaptix.sim.contact: the ground table lookup and the 3-D spring-damper/Coulomb contact law that
UPed's and Solo-12's step kernels share (UPed's planar law is its y = 0 case), and the compile-or-
interpret switch they are built with (adaptix.sim.compiled)."""

import math

import numpy as np
import pytest

from adaptix.sim import compiled
from adaptix.sim.compiled import cache_dir, interpreted
from adaptix.sim.contact import (G_COS, G_K, G_X, contact_force, ground_cell, ground_height_m, near_table_end,
                                 penetration_m)
from adaptix.sim.ground import GroundSettings

K, C, MU = 100e3, 100.0, 0.5  # N/m, N s/m, 1


def test_normal_force_is_a_spring_damper_that_only_pushes():
    fn, f1, f2, sliding = contact_force(0.001, 0.0, 0.0, 0.0, 0.0, 0.0, K, C, MU)
    assert (fn, f1, f2, sliding) == (pytest.approx(100.0), 0.0, 0.0, False)
    assert contact_force(0.001, -0.2, 0.0, 0.0, 0.0, 0.0, K, C, MU)[0] == pytest.approx(120.0)  # moving in
    assert contact_force(0.001, 0.2, 0.0, 0.0, 0.0, 0.0, K, C, MU)[0] == pytest.approx(80.0)  # moving out
    assert contact_force(0.0001, 0.5, 0.0, 0.0, 0.0, 0.0, K, C, MU)[0] == 0.0  # no pull


def test_tangential_spring_sticks_inside_the_coulomb_circle_and_slides_on_it():
    # F_n = 200 N, cap 100 N: a 0.3 mm + 0.4 mm stretch pulls 30 N and 40 N back, inside the circle
    fn, f1, f2, sliding = contact_force(0.002, 0.0, 0.0003, 0.0004, 0.0, 0.0, K, C, MU)
    assert (fn, f1, f2, sliding) == (pytest.approx(200.0), pytest.approx(-30.0), pytest.approx(-40.0), False)
    # a 3 mm + 4 mm stretch would pull 500 N: capped at mu F_n = 100 N, in the spring's direction
    fn, f1, f2, sliding = contact_force(0.002, 0.0, 0.003, 0.004, 0.0, 0.0, K, C, MU)
    assert sliding and math.hypot(f1, f2) == pytest.approx(MU * fn)
    assert (f1, f2) == (pytest.approx(-60.0), pytest.approx(-80.0))
    # the tangential damper adds to the spring: -K u - c v
    assert contact_force(0.002, 0.0, 0.0001, 0.0, 0.1, -0.2, K, C, MU)[1:3] == (
        pytest.approx(-10.0 - 10.0), pytest.approx(20.0))


def test_the_slipped_anchor_leaves_a_spring_that_carries_the_capped_force():
    rng = np.random.default_rng(4)
    for _ in range(50):
        u1, u2, v1, v2 = rng.normal(0.0, 0.003, 2).tolist() + rng.normal(0.0, 0.3, 2).tolist()
        fn, f1, f2, sliding = contact_force(0.002, 0.0, u1, u2, v1, v2, K, C, MU)
        if sliding:  # the caller moves the anchor by u + F_t / K: the stretch left is -F_t / K
            w1, w2 = u1 - (u1 + f1 / K), u2 - (u2 + f2 / K)
            assert (-K * w1, -K * w2) == (pytest.approx(f1), pytest.approx(f2))
            assert math.hypot(f1, f2) == pytest.approx(MU * fn)


def test_the_law_turns_with_the_tangent_plane():
    rng = np.random.default_rng(5)
    for angle in np.linspace(0.0, 2.0 * math.pi, 7):
        c, s = math.cos(angle), math.sin(angle)
        u, v = rng.normal(0.0, 0.002, 2), rng.normal(0.0, 0.3, 2)
        fn, f1, f2, sliding = contact_force(0.002, 0.1, u[0], u[1], v[0], v[1], K, C, MU)
        turned = contact_force(0.002, 0.1, c * u[0] - s * u[1], s * u[0] + c * u[1], c * v[0] - s * v[1],
                               s * v[0] + c * v[1], K, C, MU)
        assert turned[0] == fn and turned[3] == sliding
        assert turned[1:3] == (pytest.approx(c * f1 - s * f2, abs=1e-9), pytest.approx(s * f1 + c * f2, abs=1e-9))


def test_the_planar_case_is_the_one_dimensional_coulomb_law_bit_for_bit():
    rng = np.random.default_rng(6)
    for _ in range(500):
        depth, vn, u, v = rng.uniform(0.0, 0.003), rng.normal(0, 0.3), rng.normal(0, 0.002), rng.normal(0, 0.3)
        fn, f1, f2, sliding = contact_force(depth, vn, u, 0.0, v, 0.0, K, C, MU)
        expected_n = max(K * depth - C * vn, 0.0)
        free = -K * u - C * v
        cap = MU * expected_n
        assert fn == expected_n and f2 == 0.0
        assert (f1, sliding) == ((cap, True) if free > cap else (-cap, True) if free < -cap else (free, False))


def test_the_interpreted_law_gives_the_compiled_numbers():
    law = interpreted(contact_force)
    assert not hasattr(law, "py_func")
    for args in ((0.002, 0.1, 0.003, 0.004, 0.2, -0.1), (0.001, -0.2, 0.0001, 0.0, 0.05, 0.0)):
        assert law(*args, K, C, MU) == contact_force(*args, K, C, MU)


@pytest.fixture
def table():
    # the paper's uneven ground (GroundSettings' defaults) on a 6 deg slope
    ground = GroundSettings(slope_deg=6.0).ground_profile(np.random.default_rng(1))
    return ground, np.array(ground.as_lists())


def test_the_ground_table_lookup_is_the_profiles_own(table):
    ground, gnd = table
    start, inverse = ground.start_x_m, 1.0 / ground.cell_length_m
    x = np.linspace(ground.start_x_m + 0.01, ground.end_x_m - 2.5 * ground.cell_length_m, 40)
    cells = [ground_cell(gnd, xi, start, inverse) for xi in x]
    assert cells == ground.cell_index(x).tolist()
    np.testing.assert_allclose([ground_height_m(gnd, c, xi) for c, xi in zip(cells, x)], ground.height_m(x),
                               rtol=0, atol=1e-12)
    assert gnd[G_K, cells[0]] == ground.stiffness[cells[0]] and gnd[G_X, cells[0]] <= x[0]
    # beyond the table's ends: its first and last cells
    assert ground_cell(gnd, start - 1.0, start, inverse) == 0
    assert ground_cell(gnd, ground.end_x_m + 1.0, start, inverse) == gnd.shape[1] - 1
    # the plant extends the table before a foot reaches its last two cells
    assert not near_table_end(gnd, ground.end_x_m - 2.5 * ground.cell_length_m, start, inverse)
    assert near_table_end(gnd, ground.end_x_m - 1.5 * ground.cell_length_m, start, inverse)


def test_penetration_is_the_depth_normal_to_the_cells_slope(table):
    ground, gnd = table
    x = ground.start_x_m + 10.3 * ground.cell_length_m
    cell = ground_cell(gnd, x, ground.start_x_m, 1.0 / ground.cell_length_m)
    surface = ground_height_m(gnd, cell, x)
    assert penetration_m(gnd, cell, x, surface - 0.01) == pytest.approx(0.01 * gnd[G_COS, cell])
    assert penetration_m(gnd, cell, x, surface + 0.01) == pytest.approx(-0.01 * gnd[G_COS, cell])


def test_the_cache_folder_follows_every_source(tmp_path):
    kernel, law = tmp_path / "kernel.py", tmp_path / "law.py"
    kernel.write_text("x = 1\n")
    law.write_text("y = 2\n")
    first = cache_dir((kernel, law))
    assert first == cache_dir((kernel, law)) and first != cache_dir((kernel,))
    law.write_text("y = 3\n")  # a callee changed: the kernel's cached machine code is stale
    assert cache_dir((kernel, law)) != first
    # the core's compiled modules are part of every kernel's key
    assert cache_dir((kernel,)) == cache_dir((kernel, *compiled.CORE_SOURCES))
