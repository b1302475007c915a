"""``adaptix animate``: a GIF/MP4 of one block of a run (or of a saved recording)."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_parser(sub) -> None:
    from .numbers import BLOCK_NUMBER, POSITIVE

    p = sub.add_parser(
        "animate", help="animate one block of a run (GIF or MP4): the robot's legs, pistons, ground",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Draw one block of a run as an animation: a side view (x-z) following the robot, and a "
        "top view beside it for a robot whose segments move sideways. The block's recording is "
        "RUN/trajectories/block_NNNN.npz (adaptix run --record-blocks N); if the run did not record it, the "
        "run is replayed from its summary.json up to block N (same seed, same numbers) with that block "
        "recorded, and the recording is kept.",
        epilog="examples:\n"
        "  adaptix animate adaptix-runs/<run-dir> --block 300\n"
        "  adaptix animate adaptix-runs/<run-dir> --block 1 --out first.gif --frame-png first.png\n"
        "  adaptix animate adaptix-runs/<run-dir>/trajectories/block_0300.npz --speed 0.5",
    )
    p.add_argument("run", type=Path, help="a run folder (with summary.json) or a recording (.npz)")
    p.add_argument("--block", type=BLOCK_NUMBER, help="block number (1-based); needed with a run folder")
    p.add_argument("--out", type=Path, help="animation file, .gif or .mp4 (default: RUN/animations/block_NNNN.gif)")
    p.add_argument("--speed", type=POSITIVE, default=1.0, help="playback speed, times real time (default 1)")
    p.add_argument("--view", choices=["auto", "side", "both"], default="auto",
                   help="side view only, or side and top; auto: top too when the robot moves sideways")
    p.add_argument("--fps", type=POSITIVE, default=20.0, help="frames per simulated second when replaying (default 20)")
    p.add_argument("--frame-png", type=Path, help="also write the middle frame as a PNG")
    p.set_defaults(func=main)


def replay_block(run_dir: Path, block: int, fps: float) -> tuple[dict, float, float | None]:
    """Re-run ``run_dir``'s config up to ``block`` with that block recorded.

    Returns the recording, the replayed block's told cost and blocks.csv's (None if the
    csv lacks the block), so the caller can say whether the replay matched.
    """
    import json
    import math

    from ..runs.config import RunConfig
    from ..runs.loop import run_online
    from ..runs.resolve import resolve
    from ..runs.runio import read_blocks_csv

    summary = json.loads((run_dir / "summary.json").read_text())
    _check_block(summary, run_dir, block)
    config = RunConfig.model_validate({**summary["config"], "blocks": block})
    recordings: dict[int, dict] = {}
    setup = resolve(config)
    with setup.plant:
        rows = run_online(setup, record_blocks={block}, on_recording=recordings.__setitem__, record_fps=fps)
    replayed = next(r.told_cost for r in reversed(rows) if r.block == block)
    logged = None
    csv = run_dir / "blocks.csv"
    if csv.is_file():
        told = [r for r in read_blocks_csv(csv) if int(r["block"]) == block and r["told_cost"] not in ("", "nan")]
        logged = float(told[-1]["told_cost"]) if told else None
    return recordings[block], replayed, (None if logged is None or math.isnan(logged) else logged)


def _check_block(summary: dict, run_dir: Path, block: int) -> None:
    done = int(summary.get("blocks_completed", 0))
    if block > done:
        raise ValueError(f"the run in {run_dir} has {done} blocks; there is no block {block}")


def main(args) -> int:
    import json

    from ..sim.animation import TrajectoryError, animate, frame_png, load_trajectory, save_trajectory, trajectory_path
    from ..runs.config import ConfigError
    from .common import err, fail

    run: Path = args.run
    try:
        if run.suffix == ".npz":
            trajectory = load_trajectory(run)
            default_out = run.with_suffix(".gif")
            title = run.stem
        else:
            if args.block is None:
                fail("animate", "--block N (1-based) is needed with a run folder")
                return 2
            if not (run / "summary.json").is_file():
                fail("animate", f"{run} is neither a recording (.npz) nor a run folder with summary.json")
                return 2
            _check_block(json.loads((run / "summary.json").read_text()), run, args.block)
            saved = trajectory_path(run, args.block)
            if saved.is_file():
                trajectory = load_trajectory(saved)
            else:
                err.print(f"block {args.block} was not recorded; replaying the run up to it ...", soft_wrap=True)
                trajectory, replayed, logged = replay_block(run, args.block, args.fps)
                if logged is not None and replayed != logged:
                    err.print(f"[yellow]warning:[/] the replayed block {args.block} cost {replayed:.6g}, blocks.csv "
                              f"says {logged:.6g}: the run is not reproduced exactly (another code version?)", soft_wrap=True)
                else:
                    err.print(f"replayed block {args.block}: cost {replayed:.6g} (as in blocks.csv)"
                              if logged is not None else f"replayed block {args.block}: cost {replayed:.6g}",
                              soft_wrap=True)
                save_trajectory(saved, trajectory)
            default_out = run / "animations" / f"block_{args.block:04d}.gif"
            title = f"block {args.block}"
        out = args.out or default_out
        animate(trajectory, out, speed=args.speed, view=args.view, title=title)
        if args.frame_png:
            frame_png(trajectory, args.frame_png, view=args.view, title=title)
    except (ConfigError, TrajectoryError, ValueError, RuntimeError, NotImplementedError, OSError) as exc:
        fail("animate", exc)
        return 2
    print(f"animation: {out}" + (f"; frame: {args.frame_png}" if args.frame_png else ""))
    return 0
