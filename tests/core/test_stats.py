"""Statistics definitions of Sec. 4.1.3 and grid minima (Figure 3)."""

import numpy as np
import pytest

from adaptix.experiments.stats import excess_pct, last_window, local_minima, per_block_band, steady_state


def test_steady_state_is_mean_over_blocks_and_runs_and_root_mean_variance():
    runs = np.array([[9.0, 1.0, 2.0, 3.0], [9.0, 5.0, 7.0, 9.0]])
    ss = steady_state(runs, 2, 4)
    assert ss.mean == pytest.approx((1 + 2 + 3 + 5 + 7 + 9) / 6)
    # per-run sample variances (N - 1): 1.0 and 4.0 -> sqrt(mean) = sqrt(2.5)
    assert ss.std == pytest.approx(np.sqrt(2.5))
    assert ss.window == (2, 4) and ss.runs == 2
    # not the pooled standard deviation of all window values
    assert ss.std != pytest.approx(np.std(runs[:, 1:], ddof=1))


def test_last_window_uses_last_100_blocks():
    rng = np.random.default_rng(1)
    runs = rng.normal(size=(5, 300))
    ss = last_window(runs)
    assert ss.window == (201, 300)
    assert ss.mean == pytest.approx(runs[:, 200:].mean())


def test_per_block_band_and_excess():
    mean, std = per_block_band(np.array([[1.0, 2.0], [3.0, 6.0]]))
    assert mean.tolist() == [2.0, 4.0]
    assert std == pytest.approx([np.sqrt(2.0), np.sqrt(8.0)])
    assert excess_pct(0.2580, 0.2513) == pytest.approx(2.666, abs=1e-3)  # Table 2: 2.7 %


def test_window_outside_run_is_an_error():
    with pytest.raises(ValueError, match="outside"):
        steady_state(np.zeros((2, 10)), 5, 11)


def test_local_minima_on_a_grid():
    x, y = np.meshgrid(np.linspace(-2, 2, 41), np.linspace(-2, 2, 41), indexing="ij")
    v = np.minimum((x + 1) ** 2 + y**2, 0.5 + (x - 1) ** 2 + (y - 1) ** 2)
    v[0, 0] = np.nan
    found = local_minima(v)
    assert found == [(10, 20), (30, 30)]  # global first
    flat = np.ones((3, 3))
    assert local_minima(flat) == []  # a plateau is no minimum
    assert local_minima(np.array([3.0, 1.0, 2.0, 0.5, 4.0])) == [(3,), (1,)]
