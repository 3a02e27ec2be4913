"""d2f.plan — from 3D object flow to robot motion (paper Sec. III-C).

Time alignment of the video flow to plan steps, the rigid-grasp flow-tracking optimiser (C++,
NLopt), B-spline resampling and the timed joint plan. Import explicitly: ``from d2f import plan``.
"""

from d2f._core import (
    Algorithm,
    CostTerms,
    Initialisation,
    JointPlanStatus,
    JointTrajectory,
    ManipulabilityKind,
    PoseSpline,
    ResampleOptions,
    RigidGraspOptions,
    RigidGraspResult,
    RigidGraspStatus,
    resample_poses,
)
from d2f.plan.align import nearest_frame, time_align
from d2f.plan.plan import FORMAT_VERSION, Plan
from d2f.plan.rigid import make_joint_plan, optimize_rigid_grasp, plan_rigid_grasp

__all__ = [
    "Algorithm",
    "CostTerms",
    "FORMAT_VERSION",
    "Initialisation",
    "JointPlanStatus",
    "JointTrajectory",
    "ManipulabilityKind",
    "Plan",
    "PoseSpline",
    "ResampleOptions",
    "RigidGraspOptions",
    "RigidGraspResult",
    "RigidGraspStatus",
    "make_joint_plan",
    "nearest_frame",
    "optimize_rigid_grasp",
    "plan_rigid_grasp",
    "resample_poses",
    "time_align",
]
