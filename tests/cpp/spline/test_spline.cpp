// Pose spline + resampling properties, the joint trajectory's spline and timing, and the joint plan.
#include <d2f/spline/joint_trajectory.hpp>
#include <d2f/spline/pose_spline.hpp>
#include <d2f/traj/joint_plan.hpp>

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "test_support.hpp"

namespace d2f {
namespace {

using kin::Pose;

std::vector<Pose> wavy_poses(int k, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double a = u(rng), b = u(rng), c = u(rng);
  std::vector<Pose> poses;
  for (int i = 0; i < k; ++i) {
    const double s = double(i) / (k - 1);
    Pose p = Pose::Identity();
    p.block<3, 1>(0, 3) << 0.4 + 0.2 * std::sin(3 * s + a), 0.3 * s, 0.3 + 0.1 * std::cos(4 * s + b);
    p.block<3, 3>(0, 0) = (Eigen::AngleAxisd(2.0 * s + c, Eigen::Vector3d::UnitZ()) *
                           Eigen::AngleAxisd(M_PI - 0.8 * s, Eigen::Vector3d::UnitX()))
                              .toRotationMatrix();
    poses.push_back(p);
  }
  return poses;
}

TEST(PoseSpline, PassesThroughItsKeyframes) {
  for (int k : {2, 3, 4, 17, 65}) {
    const auto poses = wavy_poses(k, k);
    const spline::PoseSpline s(poses);
    for (int i = 0; i < k; ++i) {
      const auto d = kin::pose_distance(s.evaluate(double(i) / (k - 1)), poses[i]);
      EXPECT_LE(d.position, 1e-3) << "k " << k << " i " << i;
      EXPECT_LE(d.angle, 0.5 * M_PI / 180) << "k " << k << " i " << i;
      EXPECT_LE(d.position, 1e-9);
      EXPECT_LE(d.angle, 1e-7);
    }
  }
}

TEST(PoseSpline, IsContinuous) {
  const spline::PoseSpline s(wavy_poses(20, 4));
  for (int i = 0; i < 2000; ++i) {
    const auto d = kin::pose_distance(s.evaluate(i / 2000.0), s.evaluate((i + 1) / 2000.0));
    EXPECT_LT(d.position, 2e-3);
    EXPECT_LT(d.angle, 0.01);
  }
}

TEST(PoseSpline, RejectsBadPoses) {
  EXPECT_THROW(spline::PoseSpline(std::vector<Pose>{}), std::invalid_argument);
  Pose bad = Pose::Identity();
  bad(0, 0) = 2.0;
  EXPECT_THROW(spline::PoseSpline(std::vector<Pose>{Pose::Identity(), bad}), std::invalid_argument);
}

TEST(Resample, RespectsThePapersRuleAndKeepsTheEnds) {
  for (unsigned seed = 0; seed < 10; ++seed) {
    const auto poses = wavy_poses(30, seed);
    const spline::PoseSpline s(poses);
    const spline::ResampleOptions o;  // 1 cm / 20°
    const auto samples = spline::resample_poses(s, o);
    ASSERT_GE(samples.size(), 3u);
    EXPECT_LE(kin::pose_distance(samples.front(), poses.front()).position, 1e-12);
    EXPECT_LE(kin::pose_distance(samples.back(), poses.back()).position, 1e-9);
    for (size_t i = 1; i < samples.size(); ++i) {
      const auto d = kin::pose_distance(samples[i], samples[i - 1]);
      EXPECT_TRUE(d.position >= o.min_distance || d.angle >= o.min_angle) << "sample " << i;
      // Dense sampling: the greedy pick crosses a threshold by little.
      EXPECT_LT(d.position, 2 * o.min_distance) << "sample " << i;
    }
  }
}

TEST(Resample, StillPathIsOnePose) {
  const std::vector<Pose> still(5, Pose::Identity());
  EXPECT_EQ(spline::resample_poses(spline::PoseSpline(still)).size(), 1u);
}

TEST(JointTrajectory, InterpolatesAtRestAndIsC2) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::MatrixXd w(6, 3);
  for (int i = 0; i < w.size(); ++i) w(i) = u(rng);
  Eigen::VectorXd t(6);
  t << 0.0, 0.4, 1.0, 1.3, 2.2, 3.0;
  const spline::JointTrajectory traj(t, w);
  double q[3], qd[3], qdd[3], q2[3], qd2[3], qdd2[3];
  for (int k = 0; k < 6; ++k) {
    ASSERT_TRUE(traj.sample(t[k], q, qd, qdd));
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(q[j], w(k, j), 1e-12);
  }
  traj.sample(0.0, q, qd, qdd);
  for (int j = 0; j < 3; ++j) EXPECT_EQ(qd[j], 0.0);
  traj.sample(1e-9, q, qd, qdd);
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(qd[j], 0.0, 1e-6);
  traj.sample(3.0 - 1e-9, q, qd, qdd);
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(qd[j], 0.0, 1e-6);
  for (int k = 1; k < 5; ++k) {  // continuity of q̇ and q̈ across interior knots
    traj.sample(t[k] - 1e-9, q, qd, qdd);
    traj.sample(t[k] + 1e-9, q2, qd2, qdd2);
    for (int j = 0; j < 3; ++j) {
      EXPECT_NEAR(qd[j], qd2[j], 1e-6);
      EXPECT_NEAR(qdd[j], qdd2[j], 1e-5);
    }
  }
  // Velocity is the derivative of position.
  for (double s = 0.05; s < 3.0; s += 0.17) {
    traj.sample(s, q, qd, qdd);
    traj.sample(s + 1e-6, q2, qd2, qdd2);
    double qm[3], qdm[3];
    traj.sample(s - 1e-6, qm, qdm, nullptr);
    for (int j = 0; j < 3; ++j) {
      EXPECT_NEAR(qd[j], (q2[j] - qm[j]) / 2e-6, 1e-6);
      EXPECT_NEAR(qdd[j], (qd2[j] - qdm[j]) / 2e-6, 1e-5);
    }
  }
  // Outside the time range it holds the end points at rest; NaN is refused.
  traj.sample(-5.0, q, qd, qdd);
  EXPECT_EQ(q[1], w(0, 1));
  traj.sample(99.0, q, qd, qdd);
  EXPECT_EQ(q[2], w(5, 2));
  EXPECT_EQ(qd[2], 0.0);
  EXPECT_FALSE(traj.sample(std::nan(""), q, qd, qdd));
  EXPECT_FALSE(spline::JointTrajectory().sample(0.0, q, qd, qdd));
}

TEST(JointTrajectory, TimingRespectsLimitsEverywhere) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  for (int trial = 0; trial < 20; ++trial) {
    const int k = 2 + trial, n = 7;
    Eigen::MatrixXd w(k, n);
    for (int i = 0; i < w.size(); ++i) w(i) = u(rng);
    Eigen::VectorXd v(n), a(n);
    v << 2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61;
    a << 15, 7.5, 10, 12.5, 15, 20, 20;
    v *= 0.5;
    a *= 0.5;
    const auto traj = spline::JointTrajectory::time_parameterize(w, v, a);
    ASSERT_EQ(traj.waypoints(), k);
    double rv, ra;
    traj.limit_ratios(v, a, &rv, &ra);
    EXPECT_LE(rv, 1.0);
    EXPECT_LE(ra, 1.0);
    EXPECT_GT(std::max(rv, ra), 0.999) << "the tightest limit is met: no needless slack";
    // Independent check by dense sampling.
    double q[7], qd[7], qdd[7];
    for (int s = 0; s <= 4000; ++s) {
      traj.sample(traj.duration() * s / 4000.0, q, qd, qdd);
      for (int j = 0; j < n; ++j) {
        EXPECT_LE(std::abs(qd[j]), v[j] * (1 + 1e-9));
        EXPECT_LE(std::abs(qdd[j]), a[j] * (1 + 1e-9));
      }
    }
  }
}

TEST(JointTrajectory, RejectsBadInput) {
  Eigen::VectorXd t(3);
  t << 0.0, 1.0, 1.0;
  EXPECT_THROW(spline::JointTrajectory(t, Eigen::MatrixXd::Zero(3, 2)), std::invalid_argument);
  t << 0.0, 1.0, 2.0;
  EXPECT_THROW(spline::JointTrajectory(t, Eigen::MatrixXd::Zero(2, 2)), std::invalid_argument);
  Eigen::MatrixXd w = Eigen::MatrixXd::Zero(3, 2);
  w(1, 1) = std::nan("");
  EXPECT_THROW(spline::JointTrajectory(t, w), std::invalid_argument);
  EXPECT_THROW(spline::JointTrajectory::time_parameterize(Eigen::MatrixXd::Zero(3, 2), Eigen::Vector2d(1, 0),
                                                          Eigen::Vector2d(1, 1)),
               std::invalid_argument);
}

TEST(JointPlan, WaypointsReproduceTheSampledPosesWithinLimits) {
  const kin::RobotModel m = test::panda();
  Eigen::VectorXd q0(7);
  q0 << 0.0, -0.6, 0.0, -2.2, 0.0, 1.6, 0.785;
  // A smooth joint path → its TCP poses play the optimiser's output.
  std::vector<Pose> poses;
  for (int t = 1; t <= 40; ++t) {
    Eigen::VectorXd q = q0;
    q[0] += 0.6 * t / 40.0;
    q[3] += 0.4 * std::sin(t / 40.0 * M_PI);
    q[5] -= 0.3 * t / 40.0;
    poses.push_back(m.fk(q));
  }
  traj::JointPlanOptions o;
  o.acceleration_limits.resize(7);
  o.acceleration_limits << 15, 7.5, 10, 12.5, 15, 20, 20;
  const traj::JointPlan plan = traj::make_joint_plan(m, q0, poses, o);
  ASSERT_EQ(plan.status, traj::JointPlanStatus::kOk) << plan.message;
  ASSERT_GE(plan.waypoints.rows(), 5);
  EXPECT_EQ(plan.waypoints.row(0), q0.transpose());
  for (int i = 0; i < plan.waypoints.rows(); ++i) {
    const auto d = kin::pose_distance(m.fk(plan.waypoints.row(i).transpose()), plan.tcp_poses[i]);
    EXPECT_LE(d.position, 1e-3);
    EXPECT_LE(d.angle, 0.5 * M_PI / 180);
    EXPECT_TRUE(m.within_limits(plan.waypoints.row(i).transpose()));
  }
  EXPECT_LE(kin::pose_distance(plan.tcp_poses.back(), poses.back()).position, 1e-9);
  double rv, ra;
  plan.trajectory.limit_ratios(m.velocity_limits() * 0.5, o.acceleration_limits * 0.5, &rv, &ra);
  EXPECT_LE(rv, 1.0);
  EXPECT_LE(ra, 1.0);
}

TEST(JointPlan, PathSeedsKeepTheWaypointsOnTheOptimisedBranch) {
  const kin::RobotModel m = test::panda();
  Eigen::VectorXd q0(7);
  q0 << 0.2, -0.4, 0.3, -2.0, 0.4, 1.7, 0.5;
  Eigen::MatrixXd path(30, 7);
  std::vector<Pose> poses;
  for (int t = 0; t < 30; ++t) {
    Eigen::VectorXd q = q0;
    q[0] -= 0.5 * (t + 1) / 30.0;
    q[2] += 0.6 * (t + 1) / 30.0;  // the elbow swings in the arm's null space as well
    q[4] -= 0.4 * (t + 1) / 30.0;
    path.row(t) = q.transpose();
    poses.push_back(m.fk(q));
  }
  traj::JointPlanOptions o;
  o.acceleration_limits = Eigen::VectorXd::Constant(7, 10.0);
  const traj::JointPlan plan = traj::make_joint_plan(m, q0, poses, o, path);
  ASSERT_EQ(plan.status, traj::JointPlanStatus::kOk) << plan.message;
  for (int i = 0; i < plan.waypoints.rows(); ++i) {
    double nearest = (plan.waypoints.row(i) - q0.transpose()).cwiseAbs().maxCoeff();
    for (int t = 0; t < 30; ++t) nearest = std::min(nearest, (plan.waypoints.row(i) - path.row(t)).cwiseAbs().maxCoeff());
    EXPECT_LT(nearest, 0.03) << "waypoint " << i << " left the optimised branch";
    const auto d = kin::pose_distance(m.fk(plan.waypoints.row(i).transpose()), plan.tcp_poses[i]);
    EXPECT_LE(d.position, 1e-3);
  }
  EXPECT_EQ(traj::make_joint_plan(m, q0, poses, o, path.topRows(5)).status, traj::JointPlanStatus::kInvalidInput);
}

TEST(JointPlan, BadInputIsAStatus) {
  const kin::RobotModel m = test::panda();
  traj::JointPlanOptions o;  // no acceleration limits
  const auto plan = traj::make_joint_plan(m, Eigen::VectorXd::Zero(7), {Pose::Identity()}, o);
  EXPECT_EQ(plan.status, traj::JointPlanStatus::kInvalidInput);
  EXPECT_NE(plan.message.find("acceleration_limits"), std::string::npos);
  o.acceleration_limits = Eigen::VectorXd::Ones(7);
  EXPECT_EQ(traj::make_joint_plan(m, Eigen::VectorXd::Zero(7), {}, o).status, traj::JointPlanStatus::kInvalidInput);
}

}  // namespace
}  // namespace d2f
