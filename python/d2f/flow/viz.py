"""Pictures of a flow: the 2D tracks drawn over the video, and the 3D trajectories in the robot frame."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from d2f.flow.inputs import write_video
from d2f.flow.objectflow import ObjectFlow


def overlay_frames(frames: np.ndarray, flow: ObjectFlow, tail: int = 8) -> np.ndarray:
    """Frames (T×H×W×3 uint8 RGB) with each visible track's last ``tail`` positions drawn (movable: green)."""
    out = frames.copy()
    T = min(len(frames), flow.num_frames)
    for t in range(T):
        img = out[t]
        for i in np.nonzero(flow.track_visible[t])[0]:
            colour = (40, 220, 40) if flow.movable[i] else (230, 60, 60)
            if not flow.visible[t, i]:
                colour = (160, 160, 160)
            t0 = max(0, t - tail)
            pts = flow.tracks_2d[t0:t + 1, i]
            ok = flow.track_visible[t0:t + 1, i]
            pts = pts[ok]
            if len(pts) > 1:
                cv2.polylines(img, [np.round(pts).astype(np.int32)], False, colour, 1, cv2.LINE_AA)
            cv2.circle(img, tuple(int(round(c)) for c in flow.tracks_2d[t, i]), 2, colour, -1, cv2.LINE_AA)
        if flow.thumb_2d is not None and np.all(np.isfinite(flow.thumb_2d[t])):
            cv2.circle(img, tuple(int(round(c)) for c in flow.thumb_2d[t]), 5, (255, 0, 255), 2, cv2.LINE_AA)
    return out


def write_overlay(path: str | Path, frames: np.ndarray, flow: ObjectFlow) -> None:
    write_video(path, overlay_frames(frames, flow), flow.fps)


def plot_flow_3d(path: str | Path, flow: ObjectFlow, max_points: int = 200) -> None:
    """A PNG of the visible 3D trajectories (robot frame), coloured by time; written atomically."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from d2f._atomic import atomic_path

    fig = plt.figure(figsize=(6, 5), dpi=100)
    ax = fig.add_subplot(projection="3d")
    n = flow.num_points
    idx = np.linspace(0, n - 1, min(n, max_points)).astype(int)
    cmap = plt.get_cmap("viridis")
    T = flow.num_frames
    seen = {}
    for i in idx:
        v = flow.visible[:, i]
        if v.sum() < 2:
            continue
        p = flow.points[v, i]
        label = "moving part" if flow.movable[i] else "static"
        ax.plot(p[:, 0], p[:, 1], p[:, 2], color=cmap(0.2 + 0.6 * float(flow.movable[i])), lw=0.6, alpha=0.7,
                label=None if label in seen else label)
        seen[label] = True
    if flow.visible[0].any():
        p0 = flow.points[0, flow.visible[0]]
        ax.scatter(p0[:, 0], p0[:, 1], p0[:, 2], s=2, c="k", label="frame 0")
    if flow.thumb is not None and np.isfinite(flow.thumb).any():
        th = flow.thumb[np.all(np.isfinite(flow.thumb), axis=1)]
        ax.plot(th[:, 0], th[:, 1], th[:, 2], color="m", lw=1.5, label="thumb")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(f"3D object flow: {T} frames, {n} points (robot frame)")
    # equal axes: a metre is a metre along x, y and z
    pts = flow.points[flow.visible]
    if len(pts):
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        c, r = 0.5 * (lo + hi), 0.5 * max(float((hi - lo).max()), 1e-3)
        ax.set_xlim(c[0] - r, c[0] + r)
        ax.set_ylim(c[1] - r, c[1] + r)
        ax.set_zlim(c[2] - r, c[2] + r)
        ax.set_box_aspect((1, 1, 1))
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, loc="upper left")
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, format="png")
    plt.close(fig)
