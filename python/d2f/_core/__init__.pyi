"""
d2f C++ engine (private; use the d2f package).
"""
from __future__ import annotations
import numpy
import numpy.typing
import os
import typing
from . import sim
from . import rl
__all__: list[str] = ['Algorithm', 'CartesianImpedance', 'ControllerTrajectory', 'CostTerms', 'Error', 'GraspCandidate', 'GraspOptions', 'GraspView', 'IkOptions', 'IkResult', 'IkStatus', 'Initialisation', 'JointPlan', 'JointPlanOptions', 'JointPlanStatus', 'JointTrajectory', 'ManipulabilityKind', 'PlaneFit', 'PoseSpline', 'ResampleOptions', 'RigidGraspObjective', 'RigidGraspOptions', 'RigidGraspResult', 'RigidGraspStatus', 'RobotModel', 'crop_box', 'estimate_normals', 'fit_plane', 'grasp_candidates', 'knn', 'make_joint_plan', 'optimize_rigid_grasp', 'pose_distance', 'remove_outliers', 'resample_poses', 'rl', 'sim', 'voxel_downsample']
class Error(RuntimeError):
    pass
class IkStatus:
    """
    How an IK solve ended.
    
    Members:
    
      converged : within tolerance and joint limits
    
      not_converged : every attempt ran out of iterations or stalled
    
      unreachable : target position outside the reach sphere
    """
    __members__: typing.ClassVar[dict[str, IkStatus]]
    converged: typing.ClassVar[IkStatus]
    not_converged: typing.ClassVar[IkStatus]
    unreachable: typing.ClassVar[IkStatus]
    @typing.overload
    def __eq__(self, other: IkStatus) -> bool:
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
    def __ne__(self, other: IkStatus) -> bool:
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
class IkOptions:
    """
    Settings of RobotModel.ik.
    """
    def __init__(self, *, max_iterations: typing.SupportsInt | typing.SupportsIndex = 100, max_restarts: typing.SupportsInt | typing.SupportsIndex = 20, position_tolerance: typing.SupportsFloat | typing.SupportsIndex = 1e-06, orientation_tolerance: typing.SupportsFloat | typing.SupportsIndex = 1e-06, seed: typing.SupportsInt | typing.SupportsIndex = 0) -> None:
        ...
    @property
    def max_iterations(self) -> int:
        """
        Levenberg–Marquardt iterations per attempt
        """
    @max_iterations.setter
    def max_iterations(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def max_restarts(self) -> int:
        """
        random in-limit restarts after the seeded attempt
        """
    @max_restarts.setter
    def max_restarts(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def orientation_tolerance(self) -> float:
        """
        [rad]
        """
    @orientation_tolerance.setter
    def orientation_tolerance(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def position_tolerance(self) -> float:
        """
        [m]
        """
    @position_tolerance.setter
    def position_tolerance(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def seed(self) -> int:
        """
        seed of the restart sampler
        """
    @seed.setter
    def seed(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class IkResult:
    """
    Result of RobotModel.ik: best configuration found and its residual.
    """
    def __repr__(self) -> str:
        ...
    @property
    def iterations(self) -> int:
        ...
    @property
    def orientation_error(self) -> float:
        """
        [rad]
        """
    @property
    def position_error(self) -> float:
        """
        [m]
        """
    @property
    def q(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        (N) best configuration found, within limits
        """
    @property
    def restarts(self) -> int:
        ...
    @property
    def status(self) -> IkStatus:
        ...
    @property
    def success(self) -> bool:
        """
        status == IkStatus.converged
        """
class RobotModel:
    """
    A serial chain base → tip of a URDF robot: limits, FK, Jacobian, manipulability, IK.
    Immutable: one instance may be shared by threads (the GIL-released planners do); copies share it.
    """
    @staticmethod
    def from_urdf(path: os.PathLike | str | bytes, base: str, tip: str) -> RobotModel:
        """
        Load the chain base → tip from a URDF file. Raises ValueError naming the problem.
        """
    @staticmethod
    def from_urdf_string(xml: str, base: str, tip: str) -> RobotModel:
        """
        Load the chain base → tip from URDF text. Raises ValueError naming the problem.
        """
    def __copy__(self) -> RobotModel:
        ...
    def __deepcopy__(self, memo: dict) -> RobotModel:
        ...
    def fk(self, q: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 4]"]:
        """
        4x4 pose of the tip in the base frame.
        """
    def fk_jacobian(self, q: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 4]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[6, n]"]]:
        """
        (4x4 tip pose, 6xN Jacobian) in one pass.
        """
    def fk_link(self, q: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], link: str) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 4]"]:
        """
        4x4 pose of a link of the chain in the base frame.
        """
    def ik(self, target: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.f_contiguous"], q_seed: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], options: IkOptions = ...) -> IkResult:
        """
        IK of the tip for a 4x4 target from q_seed, within joint limits. Returns an IkResult; failure is a status, not an exception.
        """
    def jacobian(self, q: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[6, n]"]:
        """
        6xN geometric Jacobian of the tip origin, rows [v; w], base-aligned axes.
        """
    def manipulability(self, q: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]) -> float:
        """
        Yoshikawa sqrt(det(J J^T)), full 6xN J.
        """
    def manipulability_translational(self, q: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]) -> float:
        """
        Yoshikawa sqrt(det(Jv Jv^T)) of the 3 translational rows.
        """
    def within_limits(self, q: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], tolerance: typing.SupportsFloat | typing.SupportsIndex = 0.0) -> bool:
        ...
    @property
    def base(self) -> str:
        """
        base link; poses are in its frame
        """
    @property
    def dof(self) -> int:
        """
        number of moving joints N
        """
    @property
    def effort_limits(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        (N) effort limits
        """
    @property
    def joint_names(self) -> list[str]:
        """
        names of the N moving joints
        """
    @property
    def link_names(self) -> list[str]:
        """
        links of the chain, base first
        """
    @property
    def lower(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        (N) lower position limits
        """
    @property
    def name(self) -> str:
        """
        URDF robot name
        """
    @property
    def tip(self) -> str:
        """
        tip link
        """
    @property
    def upper(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        (N) upper position limits
        """
    @property
    def velocity_limits(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        (N) velocity limits
        """
class PoseSpline:
    """
    Interpolating cubic B-spline through K poses (positions + sign-aligned quaternions), u in [0, 1] uniform over the keyframes.
    """
    def __init__(self, poses: typing.Any) -> None:
        ...
    def evaluate(self, u: typing.SupportsFloat | typing.SupportsIndex) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 4]"]:
        """
        4x4 pose at u (clamped into [0, 1]).
        """
    @property
    def keyframes(self) -> int:
        ...
class ResampleOptions:
    """
    Settings of resample_poses (paper: 1 cm / 20 deg).
    """
    def __init__(self, *, min_distance: typing.SupportsFloat | typing.SupportsIndex = 0.01, min_angle: typing.SupportsFloat | typing.SupportsIndex = 0.3490658503988659, samples_per_segment: typing.SupportsInt | typing.SupportsIndex = 100) -> None:
        ...
    @property
    def min_angle(self) -> float:
        """
        [rad]
        """
    @min_angle.setter
    def min_angle(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def min_distance(self) -> float:
        """
        [m]
        """
    @min_distance.setter
    def min_distance(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def samples_per_segment(self) -> int:
        ...
    @samples_per_segment.setter
    def samples_per_segment(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class JointTrajectory:
    """
    C2 cubic spline through joint waypoints, at rest at both ends.
    """
    @staticmethod
    def time_parameterize(waypoints: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.f_contiguous"], velocity_limits: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], acceleration_limits: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]) -> JointTrajectory:
        """
        Times for rest-to-rest motion within the joint velocity and acceleration limits.
        """
    def __init__(self, times: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], waypoints: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.f_contiguous"]) -> None:
        ...
    def limit_ratios(self, velocity_limits: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], acceleration_limits: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]) -> tuple[float, float]:
        """
        (max |qd|/v, max |qdd|/a) over the whole trajectory; <= 1 means within limits.
        """
    def sample(self, times: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]]:
        """
        (q, qd, qdd), each (len(times), N), at the given times [s].
        """
    @property
    def dof(self) -> int:
        ...
    @property
    def duration(self) -> float:
        """
        [s]
        """
    @property
    def positions(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]:
        """
        (K, N) waypoints
        """
    @property
    def times(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        (K) [s]
        """
class Algorithm:
    """
    The solvers: gradient-based local NLopt algorithms, and lm (structured Levenberg-Marquardt).
    
    Members:
    
      lbfgs
    
      slsqp
    
      mma
    
      truncated_newton
    
      variable_metric
    
      lm
    """
    __members__: typing.ClassVar[dict[str, Algorithm]]
    lbfgs: typing.ClassVar[Algorithm]
    lm: typing.ClassVar[Algorithm]
    mma: typing.ClassVar[Algorithm]
    slsqp: typing.ClassVar[Algorithm]
    truncated_newton: typing.ClassVar[Algorithm]
    variable_metric: typing.ClassVar[Algorithm]
    @typing.overload
    def __eq__(self, other: Algorithm) -> bool:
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
    def __ne__(self, other: Algorithm) -> bool:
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
class Initialisation:
    """
    Members:
    
      rigid_ik : Kabsch fit per step, then IK seeded by the step before
    
      hold : every q_t = q_0
    """
    __members__: typing.ClassVar[dict[str, Initialisation]]
    hold: typing.ClassVar[Initialisation]
    rigid_ik: typing.ClassVar[Initialisation]
    @typing.overload
    def __eq__(self, other: Initialisation) -> bool:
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
    def __ne__(self, other: Initialisation) -> bool:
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
class ManipulabilityKind:
    """
    Members:
    
      translational
    
      full
    """
    __members__: typing.ClassVar[dict[str, ManipulabilityKind]]
    full: typing.ClassVar[ManipulabilityKind]
    translational: typing.ClassVar[ManipulabilityKind]
    @typing.overload
    def __eq__(self, other: ManipulabilityKind) -> bool:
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
    def __ne__(self, other: ManipulabilityKind) -> bool:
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
class RigidGraspStatus:
    """
    Members:
    
      converged
    
      iteration_limit
    
      failed
    
      invalid_input
    """
    __members__: typing.ClassVar[dict[str, RigidGraspStatus]]
    converged: typing.ClassVar[RigidGraspStatus]
    failed: typing.ClassVar[RigidGraspStatus]
    invalid_input: typing.ClassVar[RigidGraspStatus]
    iteration_limit: typing.ClassVar[RigidGraspStatus]
    @typing.overload
    def __eq__(self, other: RigidGraspStatus) -> bool:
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
    def __ne__(self, other: RigidGraspStatus) -> bool:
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
class RigidGraspOptions:
    """
    Settings of optimize_rigid_grasp; defaults are the paper's.
    """
    algorithm: Algorithm
    hard_joint_limits: bool
    initialisation: Initialisation
    manipulability: ManipulabilityKind
    def __init__(self) -> None:
        ...
    @property
    def ftol_rel(self) -> float:
        ...
    @ftol_rel.setter
    def ftol_rel(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def joint_limit_margin(self) -> float:
        """
        [rad]
        """
    @joint_limit_margin.setter
    def joint_limit_margin(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def lbfgs_memory(self) -> int:
        """
        L-BFGS corrections stored
        """
    @lbfgs_memory.setter
    def lbfgs_memory(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def lm_initial_damping(self) -> float:
        """
        lm: damping of the first step, relative to diag(J^T J)
        """
    @lm_initial_damping.setter
    def lm_initial_damping(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def manipulability_epsilon(self) -> float:
        ...
    @manipulability_epsilon.setter
    def manipulability_epsilon(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_evaluations(self) -> int:
        ...
    @max_evaluations.setter
    def max_evaluations(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def max_time(self) -> float:
        """
        [s], 0 = none
        """
    @max_time.setter
    def max_time(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def rotation_weight(self) -> float:
        """
        rho: weight of theta^2 in C_s
        """
    @rotation_weight.setter
    def rotation_weight(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def w_f(self) -> float:
        """
        flow-following weight (paper: 10)
        """
    @w_f.setter
    def w_f(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def w_m(self) -> float:
        """
        manipulability weight (paper: 0.01)
        """
    @w_m.setter
    def w_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def w_r(self) -> float:
        """
        reachability weight (paper: 100)
        """
    @w_r.setter
    def w_r(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def w_s(self) -> float:
        """
        pose-smoothness weight (paper: 1)
        """
    @w_s.setter
    def w_s(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def workspace_lower(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        (3) [m]
        """
    @workspace_lower.setter
    def workspace_lower(self, arg1: typing.Any) -> None:
        ...
    @property
    def workspace_upper(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        (3) [m]
        """
    @workspace_upper.setter
    def workspace_upper(self, arg1: typing.Any) -> None:
        ...
    @property
    def xtol_rel(self) -> float:
        ...
    @xtol_rel.setter
    def xtol_rel(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class CostTerms:
    """
    Weighted cost terms, summed over steps.
    """
    @property
    def flow(self) -> float:
        ...
    @property
    def manipulability(self) -> float:
        ...
    @property
    def reachability(self) -> float:
        ...
    @property
    def smoothness(self) -> float:
        ...
    @property
    def total(self) -> float:
        ...
class RigidGraspResult:
    @property
    def cost(self) -> CostTerms:
        ...
    @property
    def initial_cost(self) -> CostTerms:
        ...
    @property
    def iterations(self) -> int:
        """
        objective evaluations
        """
    @property
    def mean_point_error(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        (H) [m], NaN where none visible
        """
    @property
    def message(self) -> str:
        ...
    @property
    def q(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]:
        """
        (H, N) optimised q_1..q_H
        """
    @property
    def solve_time(self) -> float:
        """
        [s]
        """
    @property
    def status(self) -> RigidGraspStatus:
        ...
    @property
    def success(self) -> bool:
        ...
    @property
    def tcp_poses(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (H, 4, 4)
        """
class RigidGraspObjective:
    """
    The flow-tracking cost alone, for tests and for other solvers: cost and gradient, and the same cost as least-squares residuals with their Jacobian.
    """
    def __init__(self, robot: RobotModel, q0: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], points_tcp: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 3]", "flags.c_contiguous"], target: typing.Any, visible: typing.Any, options: RigidGraspOptions = ...) -> None:
        ...
    def evaluate(self, x: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]) -> tuple[float, typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]]:
        """
        (cost, gradient (H*N)) at x = [q_1; ...; q_H].
        """
    def initial_guess(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        (H*N) the options' initialisation
        """
    def residuals(self, x: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], jacobian: bool = False) -> typing.Any:
        """
        Residuals r (M) with |r|^2 = cost, and with jacobian=True also dr/dx (M, H*N).
        """
    @property
    def dof(self) -> int:
        """
        N
        """
    @property
    def residual_count(self) -> int:
        """
        M
        """
    @property
    def steps(self) -> int:
        """
        H
        """
    @property
    def variables(self) -> int:
        """
        H*N
        """
class JointPlanStatus:
    """
    Members:
    
      ok
    
      ik_failed
    
      invalid_input
    """
    __members__: typing.ClassVar[dict[str, JointPlanStatus]]
    ik_failed: typing.ClassVar[JointPlanStatus]
    invalid_input: typing.ClassVar[JointPlanStatus]
    ok: typing.ClassVar[JointPlanStatus]
    @typing.overload
    def __eq__(self, other: JointPlanStatus) -> bool:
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
    def __ne__(self, other: JointPlanStatus) -> bool:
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
class JointPlanOptions:
    """
    Settings of make_joint_plan.
    """
    ik: IkOptions
    resample: ResampleOptions
    def __init__(self) -> None:
        ...
    @property
    def acceleration_limits(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        (N) [rad/s^2]
        """
    @acceleration_limits.setter
    def acceleration_limits(self, arg1: typing.Any) -> None:
        ...
    @property
    def acceleration_scale(self) -> float:
        ...
    @acceleration_scale.setter
    def acceleration_scale(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_joint_step(self) -> float:
        """
        [rad]
        """
    @max_joint_step.setter
    def max_joint_step(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def velocity_scale(self) -> float:
        ...
    @velocity_scale.setter
    def velocity_scale(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class JointPlan:
    @property
    def ik_orientation_error(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        (K) [rad]
        """
    @property
    def ik_position_error(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        (K) [m]
        """
    @property
    def message(self) -> str:
        ...
    @property
    def status(self) -> JointPlanStatus:
        ...
    @property
    def success(self) -> bool:
        ...
    @property
    def tcp_poses(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (K, 4, 4)
        """
    @property
    def trajectory(self) -> JointTrajectory:
        ...
    @property
    def waypoints(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]:
        """
        (K, N)
        """
class ControllerTrajectory:
    """
    A trajectory file as the C controller API (d2f/control.h) reads and samples it.
    """
    @staticmethod
    def from_arrays(times: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], positions: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.c_contiguous"], lower: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], upper: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"]) -> ControllerTrajectory:
        """
        Through d2f_trajectory_from_arrays (±inf limits: none).
        """
    @staticmethod
    def load(path: os.PathLike | str | bytes) -> ControllerTrajectory:
        ...
    def pull_opening(self, tcp_position: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"]) -> float:
        """
        The part's opening measured from the TCP position, through d2f_pull_opening.
        """
    def pull_reference(self, opening: typing.SupportsFloat | typing.SupportsIndex) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 4]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 3]"], bool]:
        """
        (TCP pose (4, 4), task frame (3, 3), clamped) through d2f_pull_reference.
        """
    def sample(self, times: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]]:
        """
        (q, qd, qdd) at the given times, through d2f_trajectory_sample.
        """
    def save(self, path: os.PathLike | str | bytes) -> None:
        """
        Through d2f_trajectory_save (atomic; version 2 when it carries a pull).
        """
    def with_pull(self, kind: str, axis: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"], origin: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"], grasp: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[4, 4]"], q_start: typing.SupportsFloat | typing.SupportsIndex, q_goal: typing.SupportsFloat | typing.SupportsIndex, lead: typing.SupportsFloat | typing.SupportsIndex, gains: CartesianImpedance) -> ControllerTrajectory:
        """
        A copy carrying a d2f_pull (d2f_trajectory_with_pull; gains.frame is unused).
        """
    @property
    def dof(self) -> int:
        ...
    @property
    def duration(self) -> float:
        ...
    @property
    def pull(self) -> typing.Any:
        """
        The d2f_pull the file carries, as a dict (None: a version-1 file, no pull).
        """
class CartesianImpedance:
    """
    Gains of the C controller's Cartesian impedance law (d2f/control.h, d2f_cartesian_impedance): K and D diagonal in a task frame, a force and a moment limit, a null-space posture term, joint torque limits.
    """
    def __init__(self, frame: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 3]"], stiffness: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[6, 1]"], damping: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[6, 1]"], force_limit: typing.SupportsFloat | typing.SupportsIndex, moment_limit: typing.SupportsFloat | typing.SupportsIndex, nullspace_stiffness: typing.SupportsFloat | typing.SupportsIndex, nullspace_damping: typing.SupportsFloat | typing.SupportsIndex, torque_limit: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"]) -> None:
        ...
    def torque(self, jacobian: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[6, n]", "flags.c_contiguous"], pose_error: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[6, 1]"], twist_error: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[6, 1]"], q: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], qd: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], q_null: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"]) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], bool]:
        """
        (tau, clamped) through d2f_cartesian_impedance_torque.
        """
    @property
    def dof(self) -> int:
        ...
    @property
    def force_limit(self) -> float:
        ...
class PlaneFit:
    """
    A plane normal . p + offset = 0 and its inliers; no plane: inliers empty.
    """
    def __repr__(self) -> str:
        ...
    @property
    def inliers(self) -> typing.Annotated[numpy.typing.NDArray[numpy.int64], "[m, 1]"]:
        """
        (M,) indices of the inliers, ascending; empty when no plane was found
        """
    @property
    def normal(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        (3) unit normal; zero when no plane was found
        """
    @property
    def offset(self) -> float:
        """
        [m], normal . p + offset = 0
        """
    @property
    def rms(self) -> float:
        """
        [m] RMS distance of the inliers to the plane
        """
class GraspView:
    """
    Members:
    
      camera
    
      top_down
    """
    __members__: typing.ClassVar[dict[str, GraspView]]
    camera: typing.ClassVar[GraspView]
    top_down: typing.ClassVar[GraspView]
    @typing.overload
    def __eq__(self, other: GraspView) -> bool:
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
    def __ne__(self, other: GraspView) -> bool:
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
class GraspCandidate:
    """
    A parallel-jaw grasp: TCP pose (z approach, y closing).
    """
    @property
    def contact_a(self) -> int:
        ...
    @property
    def contact_b(self) -> int:
        ...
    @property
    def pose(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 4]"]:
        ...
    @property
    def score(self) -> float:
        ...
    @property
    def view(self) -> GraspView:
        ...
    @property
    def width(self) -> float:
        ...
class GraspOptions:
    """
    Hand model and search settings of grasp_candidates.
    """
    solid_below_surface: bool
    def __init__(self) -> None:
        ...
    @property
    def clearance(self) -> float:
        ...
    @clearance.setter
    def clearance(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def collision_tolerance(self) -> int:
        ...
    @collision_tolerance.setter
    def collision_tolerance(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def finger_breadth(self) -> float:
        ...
    @finger_breadth.setter
    def finger_breadth(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def finger_length(self) -> float:
        ...
    @finger_length.setter
    def finger_length(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def finger_thickness(self) -> float:
        ...
    @finger_thickness.setter
    def finger_thickness(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def friction_cone(self) -> float:
        ...
    @friction_cone.setter
    def friction_cone(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_width(self) -> float:
        ...
    @max_width.setter
    def max_width(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def min_separation(self) -> float:
        ...
    @min_separation.setter
    def min_separation(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def palm_breadth(self) -> float:
        ...
    @palm_breadth.setter
    def palm_breadth(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def palm_depth(self) -> float:
        ...
    @palm_depth.setter
    def palm_depth(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def palm_reach(self) -> float:
        ...
    @palm_reach.setter
    def palm_reach(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def palm_width(self) -> float:
        ...
    @palm_width.setter
    def palm_width(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def per_view(self) -> int:
        ...
    @per_view.setter
    def per_view(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def seed(self) -> int:
        ...
    @seed.setter
    def seed(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def seeds(self) -> int:
        ...
    @seeds.setter
    def seeds(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def table_clearance(self) -> float:
        ...
    @table_clearance.setter
    def table_clearance(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def table_height(self) -> float:
        ...
    @table_height.setter
    def table_height(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
def crop_box(points: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 3]", "flags.c_contiguous"], lower: typing.Any, upper: typing.Any) -> list[int]:
    """
    Indices of the points inside the box [lower, upper].
    """
def estimate_normals(points: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 3]", "flags.c_contiguous"], k: typing.SupportsInt | typing.SupportsIndex, viewpoint: typing.Any) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 3]"]:
    """
    (N, 3) unit normals by PCA over k neighbours, facing viewpoint.
    """
def fit_plane(points: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 3]", "flags.c_contiguous"], distance_threshold: typing.SupportsFloat | typing.SupportsIndex, max_iterations: typing.SupportsInt | typing.SupportsIndex, seed: typing.SupportsInt | typing.SupportsIndex, axis: typing.Any = ..., max_angle: typing.SupportsFloat | typing.SupportsIndex = 0.0) -> PlaneFit:
    """
    RANSAC plane (PCL), refit by least squares on its inliers; with a non-zero axis only normals within max_angle [rad] of +-axis. Deterministic for a seed.
    """
def grasp_candidates(points: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 3]", "flags.c_contiguous"], normals: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 3]", "flags.c_contiguous"], camera_position: typing.Any, obstacles: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 3]", "flags.c_contiguous"], options: GraspOptions) -> list[GraspCandidate]:
    """
    Parallel-jaw candidates, up to options.per_view from the camera's view and from straight down.
    """
def knn(points: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 3]", "flags.c_contiguous"], queries: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 3]", "flags.c_contiguous"], k: typing.SupportsInt | typing.SupportsIndex) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.int32], "[m, n]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]]:
    """
    (indices, distances), each (Q, k), nearest first.
    """
def make_joint_plan(robot: RobotModel, q0: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], tcp_poses: typing.Any, options: JointPlanOptions, path: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.f_contiguous"] = ...) -> JointPlan:
    """
    Spline + 1 cm / 20 deg resampling of the TCP poses from fk(q0), IK chain, timing within limits.
    """
def optimize_rigid_grasp(robot: RobotModel, q0: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], points_tcp: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 3]", "flags.c_contiguous"], target: typing.Any, visible: typing.Any, options: RigidGraspOptions = ...) -> RigidGraspResult:
    """
    Optimise q_1..q_H so grasped points (n, 3) in the TCP frame follow target (H, n, 3) where visible (H, n).
    """
def pose_distance(a: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.f_contiguous"], b: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]", "flags.f_contiguous"]) -> tuple[float, float]:
    """
    (position distance [m], rotation angle [rad]) between two 4x4 poses.
    """
def remove_outliers(points: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 3]", "flags.c_contiguous"], k: typing.SupportsInt | typing.SupportsIndex = 20, std_ratio: typing.SupportsFloat | typing.SupportsIndex = 2.0) -> list[int]:
    """
    Indices kept by statistical outlier removal.
    """
def resample_poses(spline: PoseSpline, options: ResampleOptions = ...) -> numpy.typing.NDArray[numpy.float64]:
    """
    (K, 4, 4) samples at least min_distance apart or turned min_angle; first and final pose kept.
    """
def voxel_downsample(points: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 3]", "flags.c_contiguous"], voxel: typing.SupportsFloat | typing.SupportsIndex, seed: typing.SupportsInt | typing.SupportsIndex = 0) -> list[int]:
    """
    Indices of one random point per occupied cube of side voxel [m] (paper: 1.5 cm), ascending.
    """
__version__: str = '0.1.0'
