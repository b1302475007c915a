"""Statistics of one walked block of the simulated UPed, from its recorded signals (pure numpy).

The swing flags are the gait's plan; contacts, normal forces, pitch and piston
compressions are what the plant recorded at the controller period.
"""

from __future__ import annotations

import math

import numpy as np

from adaptix.sim.gait_sampling import swing_intervals


def swing_after_liftoff(swing: np.ndarray, in_contact: np.ndarray) -> tuple[np.ndarray, float]:
    """Swing samples counted for the swing-contact share, and the lift-off delay.

    A swing interval (planned by the gait) is counted from the foot's first sample off
    the ground: a stance foot still rolling off after the hip reverses is a late lift-off,
    not a swing foot touching the ground. Every later contact in the interval (scuffing,
    or an early touchdown) counts. Returns the mask of counted samples and the share of
    planned swing time spent before lift-off.
    """
    counted = np.zeros_like(swing)
    delayed = 0
    for leg in range(swing.shape[1]):
        for start, stop in swing_intervals(swing, leg):
            off = np.flatnonzero(~in_contact[start:stop, leg])
            first = start + (int(off[0]) if off.size else stop - start)
            delayed += first - start
            counted[first:stop, leg] = True
    total = int(swing.sum())
    return counted, (float(delayed / total) if total else float("nan"))


def swing_stroke(swing: np.ndarray, compression: np.ndarray) -> tuple[float, float]:
    """Mean over the swing intervals of the largest piston compression (the retraction) and of
    the compression at the interval's last sample (just before the planned touchdown), in m."""
    peaks, ends = [], []
    for leg in range(swing.shape[1]):
        for start, stop in swing_intervals(swing, leg):
            if stop == swing.shape[0]:  # the block ends inside this swing
                continue
            peaks.append(compression[start:stop, leg].max())
            ends.append(compression[stop - 1, leg])
    if not peaks:
        return float("nan"), float("nan")
    return float(np.mean(peaks)), float(np.mean(ends))


def block_extras(swing: np.ndarray, in_contact: np.ndarray, pitch_rad: np.ndarray, normal_force_n: np.ndarray,
                 compression_m: np.ndarray, stride_period_s: float, max_stance_compression_m: float) -> dict[str, float]:
    """The ``extras`` of a UPed block record: pitch, swing and stance contact, piston strokes."""
    airborne_swing, liftoff_delay = swing_after_liftoff(swing, in_contact)
    swing_samples = int(airborne_swing.sum())
    share = float((airborne_swing & in_contact).sum()) / swing_samples if swing_samples else math.nan
    swing_peak, swing_end = swing_stroke(swing, compression_m)
    return {
        "pitch_range_deg": float(np.degrees(pitch_rad.max() - pitch_rad.min())),
        "pitch_max_abs_deg": float(np.degrees(np.abs(pitch_rad).max())),
        "swing_contact_share": share,
        "liftoff_delay_share": liftoff_delay,
        # how hard a grazing swing foot presses, against the stance feet (N)
        "swing_mean_normal_force_n": float(normal_force_n[airborne_swing].mean()) if swing_samples else math.nan,
        "stance_mean_normal_force_n": float(normal_force_n[~swing].mean()) if (~swing).any() else math.nan,
        "stance_contact_share": float((~swing & in_contact).sum()) / max(int((~swing).sum()), 1),
        "stride_period_s": stride_period_s,
        "max_piston_compression_m": float(max_stance_compression_m),
        # retraction: the piston's largest compression in each swing, and its compression at the
        # end of the swing (0 = extended against the full-extension stop before touchdown), m
        "swing_peak_compression_m": swing_peak,
        "swing_end_compression_m": swing_end,
    }
