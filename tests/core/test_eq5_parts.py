"""Eq. 5 split into its parts (BlockRecord.eq5_parts_w): Joule heat, driving and braking power."""

from __future__ import annotations

import numpy as np
import pytest

from adaptix.metrics import motor_average_power_w
from adaptix.records import BlockRecord, MotorConstants, eq5_part_means_w

MOTOR = MotorConstants(resistance_ohm=0.5, torque_constant_nm_per_a=0.02, gear_ratio=50.0)  # k_t R_G = 1 N m/A


def record(current, omega, dt=None) -> BlockRecord:
    current = np.asarray(current, dtype=float)
    n = len(current)
    return BlockRecord(time_s=np.arange(n), sample_period_s=np.full(n, 0.01) if dt is None else np.asarray(dt),
                       motor_current_a=current, joint_velocity_rad_s=np.asarray(omega, dtype=float),
                       forward_distance_m=1.0, mean_forward_velocity_m_s=1.0, total_mass_kg=1.0, motor=MOTOR)


def test_parts_by_hand():
    # motor 0 drives at 2 A, 3 rad/s, then brakes (-2 A at 3 rad/s); motor 1 only brakes half the time
    rec = record([[2.0, 0.0], [-2.0, 1.0]], [[3.0, 0.0], [3.0, -4.0]], dt=[0.01, 0.03])
    parts = rec.eq5_parts_w()
    # Joule: 0.5 * 4 = 2 W both samples (motor 0); motor 1: 0.5 W over 3/4 of the time
    np.testing.assert_allclose(parts.joule_w, [2.0, 0.375])
    np.testing.assert_allclose(parts.positive_mechanical_w, [6.0 * 0.25, 0.0])
    np.testing.assert_allclose(parts.negative_mechanical_w, [6.0 * 0.75, 4.0 * 0.75])
    np.testing.assert_allclose(sum(parts), motor_average_power_w(rec), rtol=1e-15)


def test_parts_add_up_to_eq5_on_random_signals():
    rng = np.random.default_rng(3)
    rec = record(rng.normal(0, 3, (500, 4)), rng.normal(0, 2, (500, 4)), dt=rng.uniform(1e-3, 2e-3, 500))
    np.testing.assert_allclose(sum(rec.eq5_parts_w()), motor_average_power_w(rec), rtol=1e-12)


def test_block_figures_and_their_means():
    rec = record([[2.0, 0.0], [-2.0, 1.0]], [[3.0, 0.0], [3.0, -4.0]], dt=[0.01, 0.03])
    extras = rec.eq5_extras()
    assert extras["eq5_joule_w"] == pytest.approx(2.375)
    assert extras["eq5_negative_mechanical_w_1"] == pytest.approx(3.0)
    assert len(extras) == 3 * 3  # three parts, each summed and per motor
    means = eq5_part_means_w([extras, {k: 2 * v for k, v in extras.items()}, {"pitch_range_deg": 1.0}])
    assert means["positive_mechanical"] == pytest.approx(1.5 * 1.5)
    assert record(np.zeros((0, 2)), np.zeros((0, 2)), dt=np.zeros(0)).eq5_extras() == {}
    assert BlockRecord(reported_cost=1.0).eq5_extras() == {}
    assert eq5_part_means_w([{}]) == {}


def test_a_row_recorded_before_the_parts_replays_as_the_same_row():
    from adaptix.runs.loop import BlockRow, _same_row

    parts = record([[2.0, 0.0], [-2.0, 1.0]], [[3.0, 0.0], [3.0, -4.0]], dt=[0.01, 0.03]).eq5_extras()
    old = BlockRow(3, 0, {"stride_angle": 12.0}, 0.2, True, extras={"pitch_range_deg": 4.0})
    new = BlockRow(3, 0, {"stride_angle": 12.0}, 0.2, True, extras={"pitch_range_deg": 4.0, **parts})
    assert _same_row(new, old) and _same_row(old, new)
    other = BlockRow(3, 0, {"stride_angle": 12.0}, 0.2, True,
                     extras={"pitch_range_deg": 4.0, **parts, "eq5_joule_w": parts["eq5_joule_w"] + 1.0})
    assert not _same_row(new, other)  # recorded on both sides, the parts are compared
    assert not _same_row(BlockRow(3, 0, {"stride_angle": 12.0}, 0.2, True, extras={"pitch_range_deg": 5.0}), new)


def test_adaptix_run_shows_the_parts(tmp_path, capsys):
    pytest.importorskip("adaptix_uped")
    import csv

    from adaptix.cli import main

    out = tmp_path / "run"
    assert main(["run", "--blocks", "2", "--out", str(out), "--store", str(tmp_path / "s.db")]) == 0
    line = next(text for text in capsys.readouterr().out.splitlines() if text.startswith("Eq. 5:"))
    assert "Joule" in line and "driving" in line and "braking" in line and " W" in line
    assert (out / "power.png").stat().st_size > 0
    rows = list(csv.DictReader(open(out / "blocks.csv")))
    for row in rows:  # per hip and summed, in blocks.csv
        hips = sum(float(row[f"eq5_joule_w_{i}"]) for i in range(4))
        assert float(row["eq5_joule_w"]) == pytest.approx(hips, rel=1e-12) and hips > 0
