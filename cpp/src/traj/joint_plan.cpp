// make_joint_plan: spline + resample the TCP poses, chain IK, time-parameterise.
#include <d2f/core/check.hpp>
#include <d2f/traj/joint_plan.hpp>

#include <stdexcept>
#include <string>

namespace d2f::traj {

JointPlan make_joint_plan(const kin::RobotModel& robot, const Eigen::Ref<const Eigen::VectorXd>& q0,
                          const std::vector<kin::Pose>& tcp_poses, const JointPlanOptions& options) {
  JointPlan plan;
  const int n = robot.dof();
  std::vector<kin::Pose> samples;
  try {
    check_finite_vector(q0, n, "q0");
    check_finite_vector(options.acceleration_limits, n, "acceleration_limits");
    if (!(options.velocity_scale > 0.0 && options.velocity_scale <= 1.0) ||
        !(options.acceleration_scale > 0.0 && options.acceleration_scale <= 1.0)) {
      throw std::invalid_argument("velocity_scale and acceleration_scale must lie in (0, 1]");
    }
    if (!(options.max_joint_step > 0.0)) throw std::invalid_argument("max_joint_step must be > 0");
    if (tcp_poses.empty()) throw std::invalid_argument("tcp_poses is empty: nothing to plan");
    std::vector<kin::Pose> keyframes{robot.fk(q0)};
    keyframes.insert(keyframes.end(), tcp_poses.begin(), tcp_poses.end());
    samples = spline::resample_poses(spline::PoseSpline(keyframes), options.resample);
  } catch (const std::invalid_argument& e) {
    plan.status = JointPlanStatus::kInvalidInput;
    plan.message = e.what();
    return plan;
  }

  const int k = static_cast<int>(samples.size());
  plan.tcp_poses = samples;
  plan.waypoints.resize(k, n);
  plan.ik_position_error = Eigen::VectorXd::Zero(k);
  plan.ik_orientation_error = Eigen::VectorXd::Zero(k);
  plan.waypoints.row(0) = q0.transpose();
  plan.status = JointPlanStatus::kOk;
  Eigen::VectorXd q_prev = q0;
  for (int i = 1; i < k; ++i) {
    kin::IkResult r = robot.ik(samples[i], q_prev, options.ik);
    if (!r.success()) {  // fallback: random restarts, then the solution nearest the previous waypoint wins
      kin::IkOptions wide = options.ik;
      wide.max_restarts = std::max(20, options.ik.max_restarts);
      r = robot.ik(samples[i], q_prev, wide);
    }
    const double jump = (r.q - q_prev).cwiseAbs().maxCoeff();
    if ((!r.success() || jump > options.max_joint_step) && plan.status == JointPlanStatus::kOk) {
      plan.status = JointPlanStatus::kIkFailed;
      plan.message = !r.success() ? "no IK solution for resampled pose " + std::to_string(i) + " (residual " +
                                        std::to_string(r.position_error) + " m)"
                                  : "IK of resampled pose " + std::to_string(i) + " jumps " + std::to_string(jump) +
                                        " rad from the previous waypoint";
    }
    plan.waypoints.row(i) = r.q.transpose();
    plan.ik_position_error[i] = r.position_error;
    plan.ik_orientation_error[i] = r.orientation_error;
    q_prev = r.q;
  }
  plan.trajectory = spline::JointTrajectory::time_parameterize(
      plan.waypoints, robot.velocity_limits() * options.velocity_scale,
      options.acceleration_limits * options.acceleration_scale);
  return plan;
}

}  // namespace d2f::traj
