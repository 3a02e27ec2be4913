#pragma once
/// @file
/// From optimised TCP poses to an executable joint plan (paper appendix "Real World Planning
/// Details"): B-spline fit and 1 cm / 20° resampling of the poses, IK of each sample seeded by the
/// previous solution, and a time parameterisation within the joint velocity and acceleration limits.

#include <d2f/kin/robot_model.hpp>
#include <d2f/spline/joint_trajectory.hpp>
#include <d2f/spline/pose_spline.hpp>

#include <string>
#include <vector>

namespace d2f::traj {

/// Settings of `make_joint_plan`.
struct JointPlanOptions {
  spline::ResampleOptions resample;  ///< paper: 1 cm / 20°
  Eigen::VectorXd acceleration_limits;  ///< (N) [rad/s²], required: URDF has none (robots/<name>/limits.json)
  double velocity_scale = 0.5;          ///< fraction of the URDF velocity limits used, in (0, 1]
  double acceleration_scale = 0.5;      ///< fraction of `acceleration_limits` used, in (0, 1]
  kin::IkOptions ik = [] {
    kin::IkOptions o;
    o.max_restarts = 0;  // stay on the branch of the previous waypoint; restarts only as a fallback
    return o;
  }();
  double max_joint_step = 0.5;  ///< [rad] a larger jump between consecutive IK waypoints is a failure
};

enum class JointPlanStatus {
  kOk,            ///< every waypoint solved; the trajectory is within limits
  kIkFailed,      ///< a sample had no IK solution (or only one far from the previous waypoint)
  kInvalidInput,  ///< rejected before planning; `message` says why
};

/// An executable plan: K waypoints from q0 and their timing.
struct JointPlan {
  JointPlanStatus status = JointPlanStatus::kInvalidInput;
  std::string message;
  std::vector<kin::Pose> tcp_poses;      ///< K resampled TCP poses, the first at q0
  Eigen::MatrixXd waypoints;             ///< (K×N) IK solutions, row 0 = q0
  Eigen::VectorXd ik_position_error;     ///< (K) [m]
  Eigen::VectorXd ik_orientation_error;  ///< (K) [rad]
  spline::JointTrajectory trajectory;    ///< timed, rest to rest
  bool success() const { return status == JointPlanStatus::kOk; }
};

/// Plans the joint motion that moves the TCP from its pose at q0 through `tcp_poses` (e.g. the
/// optimiser's). Expected failures are a status, never an exception.
/// @param path optional (H×N) joint configurations that reach `tcp_poses` (the optimiser's q): each
///   sample's IK then starts from the path interpolated at the sample, so the waypoints stay on the
///   optimised branch of the redundant arm; the previous waypoint is the fallback seed. Empty: none.
JointPlan make_joint_plan(const kin::RobotModel& robot, const Eigen::Ref<const Eigen::VectorXd>& q0,
                          const std::vector<kin::Pose>& tcp_poses, const JointPlanOptions& options,
                          const Eigen::Ref<const Eigen::MatrixXd>& path = Eigen::MatrixXd());

}  // namespace d2f::traj
