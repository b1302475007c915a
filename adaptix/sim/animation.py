"""Animations of a recorded block, for any robot that draws itself as line segments.

A plant that can record (:meth:`adaptix.plant.Plant.start_recording` /
:meth:`~adaptix.plant.Plant.stop_recording`) returns a *trajectory*: a dict of arrays

* ``t_s`` (n,): simulated time of each frame (s);
* ``segments`` (n, k, 2, 3): the two world end points (x forward, y left, z up; m)
  of k line segments per frame;
* ``segment_kinds`` (k,): what each segment is (trunk, thigh, shank, foot, piston, ...),
  which sets its colour;
* optional ``ground_x``, ``ground_z`` (m,): the ground profile under the path (m);
* optional ``contacts`` (n, legs) bool: foot on the ground; the j-th segment of kind
  ``foot`` is leg j's foot, drawn dark while in contact;
* optional ``leg_names`` (legs,).

A run saves it as ``RUN/trajectories/block_NNNN.npz`` (:func:`save_trajectory`).
:func:`animate` draws it with matplotlib: a side view (x-z) following the trunk, and a
top view (x-y) beside it when the segments move in y (a 3D robot). GIF needs nothing
beyond matplotlib (its Pillow writer); MP4 needs an ``ffmpeg`` on the PATH.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

REQUIRED = ("t_s", "segments", "segment_kinds")
OPTIONAL = ("ground_x", "ground_z", "contacts", "leg_names")

#: colour and line width (points) per segment kind; other kinds are grey
KIND_STYLE = {
    "trunk": ("#222222", 2.5),
    "thigh": ("#1f77b4", 3.0),
    "shank": ("#ff7f0e", 4.0),
    "piston": ("#7f7f7f", 2.0),
    "foot": ("#9ecf9e", 4.0),
}
CONTACT_COLOUR = "#d62728"


class TrajectoryError(ValueError):
    """A recording that does not have the documented keys and shapes."""


def check_trajectory(trajectory: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The trajectory as plain arrays with the documented shapes; raise TrajectoryError."""
    missing = [k for k in REQUIRED if k not in trajectory]
    if missing:
        raise TrajectoryError(f"trajectory lacks {', '.join(missing)} (has {', '.join(sorted(trajectory))})")
    out = {k: np.asarray(trajectory[k]) for k in (*REQUIRED, *OPTIONAL) if k in trajectory}
    t, seg, kinds = out["t_s"].astype(float), out["segments"].astype(float), out["segment_kinds"].astype(str)
    if t.ndim != 1 or t.size == 0:
        raise TrajectoryError(f"t_s must be a non-empty 1-D array, got shape {t.shape}")
    if seg.shape[:1] != t.shape or seg.ndim != 4 or seg.shape[2:] != (2, 3):
        raise TrajectoryError(f"segments must have shape ({t.size}, k, 2, 3), got {seg.shape}")
    if kinds.shape != (seg.shape[1],):
        raise TrajectoryError(f"segment_kinds must have shape ({seg.shape[1]},), got {kinds.shape}")
    out.update(t_s=t, segments=seg, segment_kinds=kinds)
    if ("ground_x" in out) != ("ground_z" in out):
        raise TrajectoryError("ground_x and ground_z come together")
    if "ground_x" in out:
        gx, gz = out["ground_x"].astype(float), out["ground_z"].astype(float)
        if gx.ndim != 1 or gx.shape != gz.shape:
            raise TrajectoryError(f"ground_x and ground_z must be 1-D of one length, got {gx.shape}, {gz.shape}")
        out.update(ground_x=gx, ground_z=gz)
    if "contacts" in out:
        contacts = out["contacts"].astype(bool)
        feet = int((kinds == "foot").sum())
        if contacts.ndim != 2 or contacts.shape[0] != t.size or (feet and contacts.shape[1] != feet):
            raise TrajectoryError(f"contacts must have shape ({t.size}, legs) with one column per foot segment "
                                  f"({feet}), got {contacts.shape}")
        out["contacts"] = contacts
    if not np.isfinite(seg).all():
        raise TrajectoryError("segments hold non-finite coordinates")
    return out


def save_trajectory(path: str | Path, trajectory: Mapping[str, np.ndarray]) -> Path:
    """Write a checked trajectory as a compressed ``.npz``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, **check_trajectory(trajectory))
    return path


def load_trajectory(path: str | Path) -> dict[str, np.ndarray]:
    with np.load(Path(path), allow_pickle=False) as data:
        return check_trajectory({k: data[k] for k in data.files})


def trajectory_path(run_dir: str | Path, block: int) -> Path:
    """Where a run keeps block ``block``'s recording."""
    return Path(run_dir) / "trajectories" / f"block_{block:04d}.npz"


def moves_in_y(trajectory: Mapping[str, np.ndarray], tolerance_m: float = 1e-3) -> bool:
    """True if any segment end moves sideways by more than ``tolerance_m`` (a 3D motion)."""
    y = np.asarray(trajectory["segments"])[..., 1]
    return bool((y.max(axis=0) - y.min(axis=0)).max() > tolerance_m)


class _Scene:
    """The matplotlib figure of a trajectory, redrawn per frame."""

    def __init__(self, trajectory: Mapping[str, np.ndarray], view: str = "auto", title: str = "",
                 window_m: float | None = None, dpi: int = 80):
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib.collections import LineCollection

        self.tr = check_trajectory(trajectory)
        if view not in ("auto", "side", "both"):
            raise ValueError(f"view must be auto, side or both, got {view!r}")
        both = view == "both" or (view == "auto" and moves_in_y(self.tr))
        seg = self.tr["segments"]
        kinds = self.tr["segment_kinds"]
        self.title = title
        xs, zs = seg[..., 0], seg[..., 2]
        span = float((xs.max(axis=(1, 2)) - xs.min(axis=(1, 2))).max())
        self.window_m = window_m or max(1.0, 1.6 * span)
        self.fig, axes = plt.subplots(1, 2 if both else 1, figsize=(10 if both else 7, 3.6), dpi=dpi,
                                      squeeze=False, gridspec_kw={"width_ratios": [3, 2]} if both else None)
        self.side, self.top = axes[0][0], (axes[0][1] if both else None)
        z_low = min(float(zs.min()), float(self.tr["ground_z"].min()) if "ground_z" in self.tr else float(zs.min()))
        self.z_limits = (z_low - 0.05, float(zs.max()) + 0.08)
        colours = [KIND_STYLE.get(k, ("#999999", 2.0))[0] for k in kinds]
        widths = [KIND_STYLE.get(k, ("#999999", 2.0))[1] for k in kinds]
        # side view from the robot's right (-y): the right legs are near, the left ones behind, faded
        far = seg[0, :, :, 1].mean(axis=1) > 1e-9
        alphas = np.where(far, 0.45, 1.0)
        order = np.argsort(~far, kind="stable")  # far segments first, so near ones are drawn over them
        self.order = order
        self.base_rgba = np.array([matplotlib.colors.to_rgba(c, a) for c, a in zip(colours, alphas)])[order]
        self.foot_index = np.flatnonzero(kinds[order] == "foot")  # positions (in draw order) of the feet
        self.foot_leg = np.argsort(np.argsort(order[self.foot_index]))  # leg of each, by its place among feet
        self.side_lines = LineCollection([], linewidths=np.array(widths)[order], capstyle="round")
        self.side.add_collection(self.side_lines)
        if "ground_x" in self.tr:
            gx, gz = self.tr["ground_x"], self.tr["ground_z"]
            self.side.fill_between(gx, gz, self.z_limits[0] - 1.0, color="#d9c9a8", zorder=0)
            self.side.plot(gx, gz, color="#8c6d3f", lw=1.2, zorder=1)
        self.side.set_aspect("equal")
        self.side.set_xlabel("x (m)")
        self.side.set_ylabel("z (m)")
        self.label = self.side.text(0.01, 0.97, "", transform=self.side.transAxes, va="top", fontsize=9)
        if self.top is not None:
            self.top_lines = LineCollection([], linewidths=np.array(widths)[order], capstyle="round")
            self.top.add_collection(self.top_lines)
            ys = seg[..., 1]
            pad = 0.1
            self.top.set_ylim(float(ys.min()) - pad, float(ys.max()) + pad)
            self.top.set_aspect("equal")
            self.top.set_xlabel("x (m)")
            self.top.set_ylabel("y (m)")
            self.top.set_title("top view", fontsize=9)
        self.fig.tight_layout()

    def draw(self, k: int):
        seg = self.tr["segments"][k][self.order]
        rgba = self.base_rgba.copy()
        if "contacts" in self.tr and self.foot_index.size:
            down = self.tr["contacts"][k][self.foot_leg]
            rgba[self.foot_index[down], :3] = np.array([0.84, 0.15, 0.16])
        centre = float(seg[self.order.argsort()][self.tr["segment_kinds"] == "trunk"][..., 0].mean()) \
            if (self.tr["segment_kinds"] == "trunk").any() else float(seg[..., 0].mean())
        self.side_lines.set_segments(seg[:, :, [0, 2]])
        self.side_lines.set_color(rgba)
        half = 0.5 * self.window_m
        self.side.set_xlim(centre - half, centre + half)
        self.side.set_ylim(*self.z_limits)
        self.label.set_text(f"{self.title}  t = {self.tr['t_s'][k]:.2f} s".strip())
        artists = [self.side_lines, self.label]
        if self.top is not None:
            self.top_lines.set_segments(seg[:, :, [0, 1]])
            self.top_lines.set_color(rgba)
            self.top.set_xlim(centre - 0.6 * half, centre + 0.6 * half)
            artists.append(self.top_lines)
        return artists

    def close(self) -> None:
        import matplotlib.pyplot as plt

        plt.close(self.fig)


def frame_png(trajectory: Mapping[str, np.ndarray], path: str | Path, index: int | None = None, *,
              view: str = "auto", title: str = "", dpi: int = 100) -> Path:
    """One frame (default: the middle one) as a PNG."""
    scene = _Scene(trajectory, view=view, title=title, dpi=dpi)
    try:
        n = scene.tr["t_s"].size
        scene.draw(n // 2 if index is None else int(index) % n)
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        scene.fig.savefig(path)
        return path
    finally:
        scene.close()


def animate(trajectory: Mapping[str, np.ndarray], path: str | Path, *, speed: float = 1.0, view: str = "auto",
            title: str = "", dpi: int = 80) -> Path:
    """Write the trajectory as a GIF (``.gif``) or MP4 (``.mp4``, needs ffmpeg), played at ``speed``
    times real time."""
    import shutil

    from matplotlib.animation import FFMpegWriter, FuncAnimation, PillowWriter

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"animation file must end in .gif or .mp4, got {path.name!r}")
    if suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise RuntimeError("writing .mp4 needs ffmpeg on the PATH; write a .gif instead (no extra dependency)")
    if not speed > 0:
        raise ValueError(f"speed must be positive, got {speed}")
    scene = _Scene(trajectory, view=view, title=title, dpi=dpi)
    try:
        t = scene.tr["t_s"]
        step = float(np.median(np.diff(t))) if t.size > 1 else 1.0 / 30
        fps = max(1.0, speed / step) if step > 0 else 30.0
        movie = FuncAnimation(scene.fig, scene.draw, frames=t.size, blit=False)
        writer = PillowWriter(fps=fps) if suffix == ".gif" else FFMpegWriter(fps=fps)
        path.parent.mkdir(parents=True, exist_ok=True)
        movie.save(str(path), writer=writer)
        return path
    finally:
        scene.close()


def can_record(plant) -> bool:
    """True if the plant overrides the base class's recording methods."""
    from ..plant import Plant

    return type(plant).start_recording is not Plant.start_recording


__all__ = ["CONTACT_COLOUR", "KIND_STYLE", "OPTIONAL", "REQUIRED", "TrajectoryError", "animate", "can_record",
           "check_trajectory", "frame_png", "load_trajectory", "moves_in_y", "save_trajectory", "trajectory_path"]
