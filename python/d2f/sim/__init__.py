"""d2f.sim — the Bullet simulation: task scenes, the Franka as a multibody, grasping and pushing,
RGB-D cameras and the paper's success tests. Import it explicitly (``import d2f.sim``).

    import d2f.sim
    world = d2f.sim.World.from_scene("push_t", seed=3)     # a shipped scene's name, or a YAML path
    world.push(c_x=0.4, c_y=0.0, dir_x=1.0, dir_y=0.0, distance=0.1)
    view = world.render("front")                         # .rgb (H,W,3) uint8, .depth (H,W) m, .seg (H,W)
    print(world.success())

The engine is C++ (``d2f._core.sim``); this module adds the scene resolver and point-cloud helpers.
Conventions: SI units, 4x4 poses in the world (= robot base frame in the shipped scenes), cameras in
OpenCV convention placed by ``T_robot_cam``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from d2f import robots as _robots
from d2f._core import sim as _sim

ActionStatus = _sim.ActionStatus
Camera = _sim.Camera
GripperResult = _sim.GripperResult
PushResult = _sim.PushResult
RgbdImage = _sim.RgbdImage
TaskResult = _sim.TaskResult
TrajectoryResult = _sim.TrajectoryResult
WorldState = _sim.WorldState
look_at = _sim.look_at

__all__ = [
    "ActionStatus",
    "Camera",
    "GripperResult",
    "PushResult",
    "RgbdImage",
    "TaskResult",
    "TrajectoryResult",
    "World",
    "WorldState",
    "available_scenes",
    "backproject",
    "fused_point_cloud",
    "look_at",
    "scene_path",
]


def _scene_roots() -> list[Path]:
    here = Path(__file__).resolve().parent
    return [here.parent / "_scenes", here.parents[2] / "scenes"]


def available_scenes() -> list[str]:
    """Names of the scenes shipped with d2f (``push_t``, ``bread_in_bowl``, ...)."""
    names: set[str] = set()
    for root in _scene_roots():
        if root.is_dir():
            names.update(p.stem for p in root.glob("*.yaml"))
    return sorted(names)


def scene_path(scene: str | Path) -> Path:
    """A scene file: ``scene`` itself if it is an existing file, else a shipped scene's name.

    Raises ValueError naming the known scenes when neither fits.
    """
    p = Path(scene)
    if p.is_file():
        return p.resolve()
    for root in _scene_roots():
        candidate = root / f"{scene}.yaml"
        if candidate.is_file():
            return candidate
    raise ValueError(f"no scene file or shipped scene {str(scene)!r}; shipped scenes: {', '.join(available_scenes()) or 'none'}")


class World(_sim.World):
    """The Bullet world of a scene (see ``d2f/sim/world.hpp`` for every contract).

    Build it with ``World.from_scene(path_or_name, seed)``. Long calls release the GIL; one World
    must not be used from two threads at once.
    """

    @classmethod
    def from_scene(cls, scene: str | Path, seed: int = 0) -> "World":
        """Load, check and sample a scene (a YAML path or a shipped scene's name) with ``seed``.

        Raises ValueError naming the bad field of a malformed scene.
        """
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"expected seed to be a non-negative integer, got {seed!r}")
        return cls(str(scene_path(scene)), int(seed), str(_robots.directory("franka_panda").parent))

    def execute(self, plan, *, settle_time: float = 0.25) -> TrajectoryResult:
        """Executes a ``d2f.plan.Plan`` (its ``trajectory`` sampler, from now) on the simulated Franka.

        Raises ValueError for a plan whose status is not ``"ok"`` or that is not for 7 arm joints.
        """
        if not getattr(plan, "success", False):
            raise ValueError(f"refusing to execute a plan with status {getattr(plan, 'status', '?')!r}: {getattr(plan, 'message', '')}")
        return self.follow_joint_trajectory(plan.trajectory, settle_time=settle_time)


def backproject(depth: np.ndarray, camera: Camera, stride: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Points (N,3) [m] in the robot frame from a depth image, and their (N,2) pixel coordinates (u, v).

    Pixels with depth 0 are skipped. ``stride`` subsamples rows and columns.
    """
    depth = np.asarray(depth)
    if depth.shape != (camera.height, camera.width):
        raise ValueError(f"expected depth of shape ({camera.height}, {camera.width}), got {depth.shape}")
    v, u = np.mgrid[0:camera.height:stride, 0:camera.width:stride]
    z = depth[::stride, ::stride].astype(np.float64)
    ok = z > 0
    u, v, z = u[ok], v[ok], z[ok]
    K = np.asarray(camera.K)
    y = (v - K[1, 2]) / K[1, 1]
    x = (u - K[0, 2] - K[0, 1] * y) / K[0, 0]
    pc = np.stack([x * z, y * z, z], axis=1)
    T = np.asarray(camera.T_robot_cam)
    points = np.ascontiguousarray(pc @ T[:3, :3].T + T[:3, 3])
    return points, np.stack([u, v], axis=1)


def fused_point_cloud(world: World, cameras: list[str] | None = None, stride: int = 2, *,
                      segmentation: bool = False) -> dict[str, np.ndarray]:
    """Renders several cameras and fuses their points in the robot frame (paper appendix, Push-T:
    four virtual cameras combined into one cloud). Returns ``points`` (N,3) and ``colors`` (N,3)
    uint8 — what the cameras give — and, with ``segmentation``, ``seg`` (N,) segmentation ids:
    simulator truth, for the dreamer, the judge and data collection only (`d2f.sim.oracle`).
    """
    names = [c.name for c in world.cameras] if cameras is None else list(cameras)
    if not names:
        raise ValueError("the scene has no cameras to fuse")
    pts, cols, segs = [], [], []
    for name in names:
        cam = world.camera(name)
        view = world.render(cam)
        p, uv = backproject(view.depth, cam, stride)
        pts.append(p)
        cols.append(view.rgb[uv[:, 1], uv[:, 0]])
        if segmentation:
            segs.append(view.seg[uv[:, 1], uv[:, 0]])
    out = {"points": np.concatenate(pts), "colors": np.concatenate(cols)}
    if segmentation:
        out["seg"] = np.concatenate(segs)
    return out
