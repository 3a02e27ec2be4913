// make_joint_plan: spline + resample the TCP poses, chain IK, time-parameterise.
#include <d2f/core/check.hpp>
#include <d2f/traj/joint_plan.hpp>

#include <algorithm>
#include <stdexcept>
#include <string>

namespace d2f::traj {

JointPlan make_joint_plan(const kin::RobotModel& robot, const Eigen::Ref<const Eigen::VectorXd>& q0,
                          const std::vector<kin::Pose>& tcp_poses, const JointPlanOptions& options,
                          const Eigen::Ref<const Eigen::MatrixXd>& path) {
  JointPlan plan;
  const int n = robot.dof();
  std::vector<kin::Pose> samples;
  std::vector<double> u;
  try {
    check_finite_vector(q0, n, "q0");
    check_finite_vector(options.acceleration_limits, n, "acceleration_limits");
    if (!(options.velocity_scale > 0.0 && options.velocity_scale <= 1.0) ||
        !(options.acceleration_scale > 0.0 && options.acceleration_scale <= 1.0)) {
      throw std::invalid_argument("velocity_scale and acceleration_scale must lie in (0, 1]");
    }
    if (!(options.max_joint_step > 0.0)) throw std::invalid_argument("max_joint_step must be > 0");
    if (tcp_poses.empty()) throw std::invalid_argument("tcp_poses is empty: nothing to plan");
    if (path.size() != 0) {
      if (path.rows() != static_cast<Eigen::Index>(tcp_poses.size()) || path.cols() != n) {
        throw std::invalid_argument("path must be (" + std::to_string(tcp_poses.size()) + ", " + std::to_string(n) +
                                    "), one configuration per TCP pose, got (" + std::to_string(path.rows()) + ", " +
                                    std::to_string(path.cols()) + ")");
      }
      check_finite(path, "path");
    }
    std::vector<kin::Pose> keyframes{robot.fk(q0)};
    keyframes.insert(keyframes.end(), tcp_poses.begin(), tcp_poses.end());
    const spline::PoseSpline spline(keyframes);
    u = spline::resample_parameters(spline, options.resample);
    for (const double ui : u) samples.push_back(spline.evaluate(ui));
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
  const int keys = static_cast<int>(tcp_poses.size()) + 1;  // keyframe 0 is fk(q0)
  auto path_at = [&](double ui) {  // the path (q0, then `path`) interpolated at spline parameter ui
    const double s = ui * (keys - 1);
    const int k0 = std::min(static_cast<int>(s), keys - 2);
    const double a = s - k0;
    const Eigen::VectorXd qa = k0 == 0 ? Eigen::VectorXd(q0) : Eigen::VectorXd(path.row(k0 - 1).transpose());
    const Eigen::VectorXd qb = path.row(k0).transpose();
    return Eigen::VectorXd((1.0 - a) * qa + a * qb);
  };
  for (int i = 1; i < k; ++i) {
    kin::IkResult r;
    bool done = false;
    if (path.size() != 0) {  // seed from the optimised path: stays on its branch
      r = robot.ik(samples[i], path_at(u[i]), options.ik);
      done = r.success() && (r.q - q_prev).cwiseAbs().maxCoeff() <= options.max_joint_step;
    }
    if (!done) r = robot.ik(samples[i], q_prev, options.ik);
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
