"""The benchmark suite's surfaces of other kinds (issue 20): where their optima are, the
drift, the cliff, the cost's units, the outliers' share and the valleys' conditioning."""

import numpy as np
import pytest

from adaptix.landscape import LandscapePlant
from adaptix.landscape_suite import (SUITE_OPTIMA, CliffLandscapePlant, CyclingLandscapePlant, DriftingLandscapePlant,
                                     OutlierLandscapePlant, PlateauLandscapePlant, UnitsLandscapePlant, Valley8Plant,
                                     ValleyPlant, valley)
from adaptix.parameters import ParameterSpace
from adaptix.registry import default_registry


def test_suite_surfaces_of_other_kinds():
    # drifting: (15, 2.5) at block 0, (21, 4) at block 300, linearly or on the cycle's half-period
    drift = DriftingLandscapePlant()
    assert drift.cost(15.0, 2.5, 0) == drift.cost(21.0, 4.0, 300) == pytest.approx(SUITE_OPTIMA["landscape-drift"])
    assert drift.cost(15.0, 2.5, 300) > 1.1 * SUITE_OPTIMA["landscape-drift"]
    cycle = CyclingLandscapePlant()
    assert cycle.cost(21.0, 4.0, 150) == pytest.approx(0.2513) and cycle.cost(15.0, 2.5, 300) == pytest.approx(0.2513)
    assert cycle.cost(18.0, 3.25, 75) == pytest.approx(0.2513)  # a quarter period: halfway
    # other units: 40 CoT + 5 everywhere
    assert UnitsLandscapePlant().cost(15.0, 2.5) == SUITE_OPTIMA["landscape-units"] == pytest.approx(15.052)
    assert UnitsLandscapePlant().cost(17.0, 4.0) == pytest.approx(40 * LandscapePlant().cost(17.0, 4.0) + 5)
    # the cliff: +60 % of the optimum beyond 15.75 deg, the start on its plateau
    cliff, smooth = CliffLandscapePlant(), LandscapePlant()
    assert cliff.cost(15.0, 2.5) == 0.2513 and cliff.cost(15.7, 2.5) == smooth.cost(15.7, 2.5)
    assert cliff.cost(15.8, 2.5) - smooth.cost(15.8, 2.5) == pytest.approx(0.6 * 0.2513)
    assert ParameterSpace(cliff.parameters()).initial() == {"stride_angle": 17.0, "touchdown_pressure": 4.0}
    # the plateau: flat (1.5 x the optimum) wherever P_td > 3.25e5 Pa, the start on it 1.5e5 Pa from the edge
    plateau = PlateauLandscapePlant()
    assert plateau.cost(15.0, 2.5) == 0.2513 and plateau.cost(12.0, 3.25) == smooth.cost(12.0, 3.25) < 0.377
    assert {plateau.cost(r, p) for r in (10.0, 15.0, 25.0) for p in (3.26, 4.75, 10.0)} == {1.5 * 0.2513}
    assert ParameterSpace(plateau.parameters()).initial() == {"stride_angle": 12.0, "touchdown_pressure": 4.75}
    # outliers: Student-t (nu = 2, scale 0.005), 3 % of blocks 0.05-0.15 higher
    plant = OutlierLandscapePlant()
    plant.reset(3)
    noise = np.array([plant.measurement_noise() for _ in range(20000)])
    assert 0.03 < np.mean(noise > 0.045) < 0.042  # the outliers and t's own tail (P(t_2 > 9) = 0.6 %)
    # median |noise|: the 0.5 / 0.97 quantile of |t_2| (its CDF x / sqrt(2 + x^2)), the outliers being above it
    q = 0.5 / 0.97
    assert np.median(np.abs(noise)) == pytest.approx(0.005 * q * np.sqrt(2 / (1 - q * q)), rel=0.03)
    # the valleys: condition number 100, rotated, f* = 0.25 at their floor, the start 100 % above it
    for cls, n in ((ValleyPlant, 4), (Valley8Plant, 8)):
        z_opt, h, eig = valley(n)
        assert np.linalg.cond(h) == pytest.approx(100.0) and eig.max() / eig.min() == pytest.approx(100.0)
        assert np.abs(h - np.diag(np.diag(h))).max() > 0.1 * np.diag(h).max()  # not axis-aligned
        p = cls()
        assert len(p.parameters()) == n
        assert p.working_cost(p.valley_optimum(), 0) == pytest.approx(SUITE_OPTIMA[f"valley-{n}"])
        assert p.working_cost(ParameterSpace(p.parameters()).initial(), 0) == pytest.approx(0.5)
    names = set(default_registry().names("plants"))
    assert {"landscape-drift", "landscape-sine", "landscape-outliers", "landscape-units", "landscape-cliff",
            "landscape-plateau", "valley-4", "valley-8"} <= names and set(SUITE_OPTIMA) <= names
