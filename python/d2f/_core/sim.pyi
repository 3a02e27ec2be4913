"""
Bullet simulation: scenes, the Franka, grasping, pushing, RGB-D cameras.
"""
from __future__ import annotations
import collections.abc
import d2f._core
import numpy
import numpy.typing
import typing
__all__: list[str] = ['ActionStatus', 'Camera', 'ClothDragResult', 'GripperResult', 'PushResult', 'RgbdImage', 'TaskResult', 'TrajectoryResult', 'World', 'WorldState', 'look_at']
class Camera:
    """
    A pinhole camera: OpenCV convention, K 3x3, T_robot_cam camera -> robot base.
    """
    name: str
    def __init__(self, *, width: typing.Any, height: typing.Any, K: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.f_contiguous"], T_robot_cam: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.f_contiguous"], name: str = 'camera', near: typing.SupportsFloat | typing.SupportsIndex = 0.01, far: typing.SupportsFloat | typing.SupportsIndex = 10.0) -> None:
        ...
    def __repr__(self) -> str:
        ...
    @property
    def K(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 3]"]:
        """
        3x3 intrinsics
        """
    @K.setter
    def K(self, arg1: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.f_contiguous"]) -> None:
        ...
    @property
    def T_robot_cam(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 4]"]:
        """
        4x4 camera -> robot base
        """
    @T_robot_cam.setter
    def T_robot_cam(self, arg1: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.f_contiguous"]) -> None:
        ...
    @property
    def far(self) -> float:
        """
        [m]
        """
    @far.setter
    def far(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def height(self) -> int:
        ...
    @height.setter
    def height(self, arg1: typing.Any) -> None:
        ...
    @property
    def near(self) -> float:
        """
        [m]
        """
    @near.setter
    def near(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def width(self) -> int:
        ...
    @width.setter
    def width(self, arg1: typing.Any) -> None:
        ...
class RgbdImage:
    """
    One rendered view: rgb (H,W,3) uint8, depth (H,W) float32 [m] (0 = no hit), seg (H,W) int32.
    """
    @property
    def depth(self) -> numpy.ndarray:
        ...
    @property
    def height(self) -> int:
        ...
    @property
    def rgb(self) -> numpy.ndarray:
        ...
    @property
    def seg(self) -> numpy.ndarray:
        ...
    @property
    def width(self) -> int:
        ...
class ActionStatus:
    """
    How a long action ended.
    
    Members:
    
      completed : ran to the end
    
      blocked : did not start: the pusher's start pose overlaps an object
    
      unstable : non-finite or exploding state; the world was restored
    
      unreachable : no IK solution along the robot's push path
    """
    __members__: typing.ClassVar[dict[str, ActionStatus]]
    blocked: typing.ClassVar[ActionStatus]
    completed: typing.ClassVar[ActionStatus]
    unreachable: typing.ClassVar[ActionStatus]
    unstable: typing.ClassVar[ActionStatus]
    @typing.overload
    def __eq__(self, other: ActionStatus) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: ActionStatus) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class TrajectoryResult:
    """
    Result of World.follow_trajectory.
    """
    @property
    def final_tracking_error(self) -> float:
        """
        [rad]
        """
    @property
    def max_tracking_error(self) -> float:
        """
        [rad]
        """
    @property
    def status(self) -> ActionStatus:
        ...
    @property
    def steps(self) -> int:
        ...
class PushResult:
    """
    Result of World.push.
    """
    @property
    def distance(self) -> float:
        """
        [m] travelled along the push
        """
    @property
    def status(self) -> ActionStatus:
        ...
    @property
    def steps(self) -> int:
        ...
class GripperResult:
    """
    Result of World.gripper_open / gripper_close.
    """
    @property
    def steps(self) -> int:
        ...
    @property
    def width(self) -> float:
        """
        [m] finger opening at the end
        """
class ClothDragResult:
    """
    Result of World.drag_cloth.
    """
    @property
    def status(self) -> ActionStatus:
        ...
    @property
    def steps(self) -> int:
        ...
class TaskResult:
    """
    Result of World.success: the paper's test and the measured quantities.
    """
    def __bool__(self) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    @property
    def message(self) -> str:
        ...
    @property
    def success(self) -> bool:
        ...
    @property
    def value(self) -> float:
        ...
    @property
    def value2(self) -> float:
        ...
class WorldState:
    """
    Full dynamic state of a World (opaque values) and its world's layout fingerprint (0: unknown, not checked); picklable.
    """
    def __getstate__(self) -> tuple[float, list[float], int]:
        ...
    def __init__(self, time: typing.SupportsFloat | typing.SupportsIndex, values: typing.Any, layout: typing.SupportsInt | typing.SupportsIndex = 0) -> None:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    @property
    def layout(self) -> int:
        ...
    @property
    def time(self) -> float:
        ...
    @property
    def values(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        ...
class World:
    """
    The Bullet world of a scene. Not thread-safe per instance.
    World(path, seed=0, robots_dir=''): load, check and sample a scene file and build it.
    """
    def __init__(self, path: str, seed: typing.SupportsInt | typing.SupportsIndex = 0, robots_dir: str = '') -> None:
        ...
    def apply_force(self, object: str, link: str, force: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], point: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]) -> None:
        """
        Apply a force [N] at a world point [m] during the next step (link '' for a rigid body or a base).
        """
    def body_pose(self, body: str) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 4]"]:
        """
        4x4 pose of a rigid body in the world.
        """
    def body_velocity(self, body: str) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[6, 1]"]:
        """
        (6) twist [v; w] of the body frame origin, world axes.
        """
    def camera(self, name: str) -> Camera:
        ...
    def cloth_anchored(self, cloth: str) -> int:
        """
        Nodes held by the robot's pinch.
        """
    def cloth_faces(self, cloth: str) -> typing.Annotated[numpy.typing.NDArray[numpy.int32], "[m, n]"]:
        """
        (F, 3) node indices of the cloth's triangles.
        """
    def cloth_nodes(self, cloth: str) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]:
        """
        (N, 3) node positions [m].
        """
    def cloth_pose(self, cloth: str) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 4]"]:
        """
        4x4 sampled placement pose of the cloth's rest patch.
        """
    def cloth_velocities(self, cloth: str) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]:
        """
        (N, 3) node velocities [m/s].
        """
    def drag_cloth(self, cloth: str, nodes: collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex], displacement: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"], duration: typing.SupportsFloat | typing.SupportsIndex) -> ClothDragResult:
        """
        Scripted hand: move `nodes` kinematically by `displacement` [m] over `duration` [s], simulating the rest;
        they stay held there until release_cloth.
        """
    def follow_joint_trajectory(self, trajectory: d2f._core.JointTrajectory, *, settle_time: typing.SupportsFloat | typing.SupportsIndex = 0.25, kp: typing.SupportsFloat | typing.SupportsIndex = 0.3, kd: typing.SupportsFloat | typing.SupportsIndex = 1.0) -> TrajectoryResult:
        """
        Follow a d2f JointTrajectory (e.g. a Plan's .trajectory) from now with effort-limited joint motors.
        """
    def follow_trajectory(self, times: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], q: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.f_contiguous"], *, settle_time: typing.SupportsFloat | typing.SupportsIndex = 0.25, kp: typing.SupportsFloat | typing.SupportsIndex = 0.3, kd: typing.SupportsFloat | typing.SupportsIndex = 1.0) -> TrajectoryResult:
        """
        Follow a timed joint trajectory (times (K,) [s] from now, q (K,7)) with effort-limited joint motors.
        """
    def gripper_close(self, force: typing.SupportsFloat | typing.SupportsIndex = 40.0, duration: typing.SupportsFloat | typing.SupportsIndex = 0.6) -> GripperResult:
        """
        Close with a force [N] per finger; grasping is by contact and friction.
        """
    def gripper_open(self, width: typing.SupportsFloat | typing.SupportsIndex = 0.08, duration: typing.SupportsFloat | typing.SupportsIndex = 0.5) -> GripperResult:
        ...
    def joint_names(self, articulation: str) -> list[str]:
        ...
    def joint_positions(self, articulation: str) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        ...
    def joint_velocities(self, articulation: str) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        ...
    def link_pose(self, articulation: str, link: str) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 4]"]:
        ...
    def pinch_cloths(self) -> int:
        """
        Anchor the cloth nodes between the closed fingers; returns the nodes held.
        """
    def push(self, c_x: typing.SupportsFloat | typing.SupportsIndex, c_y: typing.SupportsFloat | typing.SupportsIndex, dir_x: typing.SupportsFloat | typing.SupportsIndex, dir_y: typing.SupportsFloat | typing.SupportsIndex, distance: typing.SupportsFloat | typing.SupportsIndex, on_step: typing.Any = None, every: typing.SupportsInt | typing.SupportsIndex = 8) -> PushResult:
        """
        Push primitive (paper Sec. III-C): lower the pusher at (c_x, c_y), move it `distance` along (dir_x, dir_y), lift.
        on_step(): called every `every` steps while the pusher moves and once after it is parked (e.g. to render
        the push); it must not step or change the world.
        """
    def release_cloth(self, cloth: str) -> None:
        ...
    def render(self, camera: typing.Any) -> RgbdImage:
        """
        Render RGB, depth [m] and segmentation from a Camera or a scene camera's name.
        """
    def restore_state(self, state: WorldState) -> None:
        ...
    def robot_link_pose(self, link: str) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 4]"]:
        ...
    def save_state(self) -> WorldState:
        ...
    def segmentation_id(self, object: str, link: str = '') -> int:
        ...
    def set_body_pose(self, body: str, pose: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.f_contiguous"]) -> None:
        """
        Place a rigid body at rest (setup, not an action).
        """
    def set_cloth_nodes(self, cloth: str, positions: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.f_contiguous"]) -> None:
        """
        Place the nodes (N, 3) [m] at rest (setup, not an action).
        """
    def set_joint_positions(self, articulation: str, q: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]) -> None:
        ...
    def set_robot_q(self, q: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]) -> None:
        """
        Reset the arm at rest (setup, not an action).
        """
    def set_robot_targets(self, q: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], qd: typing.Any = None) -> None:
        """
        Set the arm's joint-motor targets (q (N) clamped into the limits, qd (N) or zeros), held by step().
        """
    def set_robot_torques(self, tau: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]) -> None:
        """
        Torque control of the arm: (N) joint torques [N m] on top of gravity compensation, held by every following step until set_robot_targets returns the arm to its motors.
        """
    def set_visible(self, object: str, visible: bool) -> None:
        """
        Show or hide an object in rendered images only: a label or a prefix ('robot' hides the robot).
        """
    def step(self, steps: typing.SupportsInt | typing.SupportsIndex = 1) -> None:
        """
        Advance by fixed steps.
        """
    def success(self) -> TaskResult:
        """
        The task's success test (paper thresholds).
        """
    @property
    def articulation_names(self) -> list[str]:
        ...
    @property
    def body_names(self) -> list[str]:
        ...
    @property
    def cameras(self) -> list[Camera]:
        ...
    @property
    def cloth_names(self) -> list[str]:
        ...
    @property
    def gripper_width(self) -> float:
        """
        [m]
        """
    @property
    def has_robot(self) -> bool:
        ...
    @property
    def robot_base_pose(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 4]"]:
        ...
    @property
    def robot_q(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        (N) arm joint positions [rad or m]
        """
    @property
    def robot_qd(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        (N) arm joint velocities
        """
    @property
    def robot_torque_control(self) -> bool:
        """
        Whether the arm is under torque control (set_robot_torques).
        """
    @property
    def scene_name(self) -> str:
        ...
    @property
    def segmentation_labels(self) -> list[str]:
        """
        segmentation id -> label ('' for 0)
        """
    @property
    def time(self) -> float:
        """
        [s]
        """
    @property
    def timestep(self) -> float:
        """
        [s]
        """
def look_at(eye: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], target: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], up: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"] = ...) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 4]"]:
    """
    T_robot_cam (OpenCV axes) of a camera at `eye` looking at `target`.
    """
