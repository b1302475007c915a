"""adaptix.sim.animation and ``adaptix animate``/``adaptix run --record-blocks``: recordings in, GIF/PNG out."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from PIL import Image

from adaptix.sim.animation import (TrajectoryError, animate, can_record, check_trajectory, frame_png,
                                   load_trajectory, moves_in_y, save_trajectory, trajectory_path)
from adaptix.cli import main
from adaptix.plant import Plant


def walker(n=6, sideways=False):
    """A stick figure walking 0.1 m per frame: a trunk and two legs with feet."""
    t = np.arange(n) * 0.05
    segs = []
    for k in range(n):
        x = 0.1 * k
        y = 0.05 * math.sin(k) if sideways else 0.0
        segs.append([[(x - 0.2, y, 0.3), (x + 0.2, y, 0.3)],
                     [(x - 0.2, 0.1, 0.3), (x - 0.2, 0.1, 0.0)], [(x - 0.22, 0.1, 0.0), (x - 0.18, 0.1, 0.0)],
                     [(x + 0.2, -0.1, 0.3), (x + 0.2, -0.1, 0.0)], [(x + 0.18, -0.1, 0.0), (x + 0.22, -0.1, 0.0)]])
    return {"t_s": t, "segments": np.array(segs), "segment_kinds": np.array(["trunk", "thigh", "foot", "thigh", "foot"]),
            "ground_x": np.linspace(-1, 2, 31), "ground_z": np.zeros(31),
            "contacts": np.array([[k % 2 == 0, k % 2 == 1] for k in range(n)])}


@pytest.mark.parametrize("change, message", [
    (lambda d: d.pop("segments"), "trajectory lacks segments"),
    (lambda d: d.update(segments=d["segments"][:, :, :1]), "segments must have shape (6, k, 2, 3)"),
    (lambda d: d.update(segment_kinds=d["segment_kinds"][:2]), "segment_kinds must have shape (5,)"),
    (lambda d: d.pop("ground_z"), "ground_x and ground_z come together"),
    (lambda d: d.update(contacts=np.ones((6, 3), bool)), "one column per foot segment (2)"),
    (lambda d: d["segments"].__setitem__((0, 0, 0, 0), np.nan), "non-finite"),
])
def test_malformed_trajectories_are_refused(change, message):
    d = walker()
    change(d)
    with pytest.raises(TrajectoryError) as info:
        check_trajectory(d)
    assert message in str(info.value)


def test_save_load_round_trip_and_the_run_layout(tmp_path):
    path = save_trajectory(trajectory_path(tmp_path, 7), walker())
    assert path == tmp_path / "trajectories" / "block_0007.npz"
    back = load_trajectory(path)
    for key, value in check_trajectory(walker()).items():
        np.testing.assert_array_equal(back[key], value)


def test_gif_has_one_frame_per_recorded_frame_and_png_shows_a_frame(tmp_path):
    gif = animate(walker(), tmp_path / "walk.gif", title="walker", dpi=40)
    with Image.open(gif) as im:
        assert im.n_frames == 6
        assert im.info["duration"] == pytest.approx(50, abs=10)  # 0.05 s per frame, real time
    png = frame_png(walker(), tmp_path / "frame.png", index=2, dpi=40)
    with Image.open(png) as im:
        assert im.format == "PNG" and im.size[0] > 100
    slow = animate(walker(), tmp_path / "slow.gif", speed=0.5, dpi=40)
    with Image.open(slow) as im:
        assert im.info["duration"] == pytest.approx(100, abs=10)
    with pytest.raises(ValueError, match=".gif or .mp4"):
        animate(walker(), tmp_path / "walk.avi")


def test_a_top_view_is_added_when_the_robot_moves_sideways(tmp_path):
    assert not moves_in_y(walker()) and moves_in_y(walker(sideways=True))
    side = frame_png(walker(), tmp_path / "side.png", dpi=40)
    both = frame_png(walker(sideways=True), tmp_path / "both.png", dpi=40)
    with Image.open(side) as a, Image.open(both) as b:
        assert b.size[0] > a.size[0]  # a second panel


class Mute(Plant):
    def parameters(self):
        return []

    def reset(self, seed):
        pass

    def run_block(self, gait, values_si, n_strides=5):
        raise NotImplementedError


def test_a_plant_that_cannot_record_says_so():
    assert not can_record(Mute())
    with pytest.raises(NotImplementedError, match="plant Mute cannot record"):
        Mute().start_recording(20)
    with pytest.raises(NotImplementedError, match="plant Mute cannot record"):
        Mute().stop_recording()
    from adaptix_uped.plant import UPedPlant

    assert can_record(UPedPlant.__new__(UPedPlant))


def test_run_records_blocks_and_animate_replays_an_unrecorded_one(tmp_path, capsys):
    from adaptix.cli.animate import replay_block

    run = tmp_path / "run"
    assert main(["run", "--blocks", "2", "--record-blocks", "2", "--out", str(run), "-q"]) == 0
    recorded = load_trajectory(run / "trajectories" / "block_0002.npz")
    assert recorded["segments"].shape[1:] == (20, 2, 3)
    # replaying the run up to block 2 gives the recording the run made, and its cost
    again, replayed, logged = replay_block(run, 2, fps=20.0)
    np.testing.assert_array_equal(again["segments"], recorded["segments"])
    assert replayed == logged
    # an unrecorded block is replayed, kept and drawn
    assert main(["animate", str(run), "--block", "1", "--fps", "4", "--frame-png", str(tmp_path / "b1.png")]) == 0
    err = capsys.readouterr().err
    assert "replayed block 1" in err and "as in blocks.csv" in err
    assert (run / "trajectories" / "block_0001.npz").is_file() and (run / "animations" / "block_0001.gif").is_file()
    assert main(["animate", str(run), "--block", "3"]) == 2
    assert "has 2 blocks; there is no block 3" in capsys.readouterr().err
    assert main(["animate", str(run)]) == 2
    assert main(["run", "--plant", "landscape", "--blocks", "1", "--record-blocks", "1", "--out",
                 str(tmp_path / "l"), "-q"]) == 2
    assert "plant 'landscape' cannot record" in capsys.readouterr().err
