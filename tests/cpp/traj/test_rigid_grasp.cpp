// Rigid-grasp trajectory optimisation: analytic gradients against central finite differences for
// every cost term, recovery of a known trajectory from q_0 alone, and bad input as a status.
#include <d2f/traj/rigid_grasp.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "test_support.hpp"
#include "traj/traj_support.hpp"

namespace d2f {
namespace {

using traj::PointRows;
using traj::RigidGraspOptions;
using traj::VisibleMask;

using test::make_synthetic;
using test::Synthetic;

enum class Term { kFlow, kReach, kSmooth, kManipTrans, kManipFull };

class GradientTest : public ::testing::TestWithParam<Term> {};

TEST_P(GradientTest, EqualsCentralFiniteDifferences) {
  const kin::RobotModel m = test::panda();
  const Synthetic s = make_synthetic(m, 6, 30, 0.3, 3);
  RigidGraspOptions o;
  o.w_f = o.w_r = o.w_s = o.w_m = 0.0;
  switch (GetParam()) {
    case Term::kFlow: o.w_f = 10.0; break;
    case Term::kReach:
      o.w_r = 100.0;
      o.joint_limit_margin = 0.3;  // so random points sit in the hinge's active region
      o.workspace_lower = Eigen::Vector3d(0.2, -0.1, 0.3);
      o.workspace_upper = Eigen::Vector3d(0.4, 0.1, 0.5);
      break;
    case Term::kSmooth: o.w_s = 1.0; o.rotation_weight = 0.7; break;
    case Term::kManipTrans: o.w_m = 0.01; break;
    case Term::kManipFull: o.w_m = 0.01; o.manipulability = traj::ManipulabilityKind::kFull; break;
  }
  traj::RigidGraspObjective obj(m, s.q0, s.points_tcp, s.target, s.visible, o);
  std::mt19937 rng(11);
  for (int trial = 0; trial < 5; ++trial) {
    Eigen::VectorXd x(obj.variables());
    for (int t = 0; t < obj.steps(); ++t) {
      for (int j = 0; j < 7; ++j) {
        x[t * 7 + j] = std::uniform_real_distribution<double>(m.lower()[j], m.upper()[j])(rng);
      }
    }
    Eigen::VectorXd g(obj.variables());
    const double f = obj.evaluate(x.data(), g.data());
    ASSERT_TRUE(std::isfinite(f));
    ASSERT_GT(f, 0.0);
    Eigen::VectorXd fd(obj.variables());
    const double eps = 1e-6;
    for (int k = 0; k < obj.variables(); ++k) {
      Eigen::VectorXd xp = x, xm = x;
      xp[k] += eps;
      xm[k] -= eps;
      fd[k] = (obj.evaluate(xp.data(), nullptr) - obj.evaluate(xm.data(), nullptr)) / (2 * eps);
    }
    const double rel = (g - fd).norm() / std::max(1e-12, fd.norm());
    EXPECT_LE(rel, 1e-5) << "trial " << trial << " |g| " << g.norm() << " |fd| " << fd.norm();
  }
}

INSTANTIATE_TEST_SUITE_P(Terms, GradientTest,
                         ::testing::Values(Term::kFlow, Term::kReach, Term::kSmooth, Term::kManipTrans,
                                           Term::kManipFull));

// Acceptance: known smooth trajectory → flow of n = 200 points, 30 % hidden; from q_0 alone the
// optimiser recovers a trajectory with mean point error ≤ 5 mm, within joint limits.
class Recovery : public ::testing::TestWithParam<traj::Initialisation> {};

TEST_P(Recovery, KnownTrajectoryFromQ0Alone) {
  const kin::RobotModel m = test::panda();
  const Synthetic s = make_synthetic(m, 64, 200, 0.3, 5);
  RigidGraspOptions o;
  o.initialisation = GetParam();
  const traj::RigidGraspResult r = traj::optimize_rigid_grasp(m, s.q0, s.points_tcp, s.target, s.visible, o);
  ASSERT_NE(r.status, traj::RigidGraspStatus::kInvalidInput) << r.message;
  ASSERT_NE(r.status, traj::RigidGraspStatus::kFailed) << r.message;
  ASSERT_EQ(r.q.rows(), 64);
  ASSERT_EQ(r.tcp_poses.size(), 64u);
  double mean = 0.0;
  for (int t = 0; t < 64; ++t) mean += r.mean_point_error[t] / 64;
  EXPECT_LE(mean, 5e-3) << "status " << r.message << " evaluations " << r.iterations;
  for (int t = 0; t < 64; ++t) EXPECT_TRUE(m.within_limits(r.q.row(t).transpose())) << "step " << t;
  EXPECT_LE(r.cost.total(), r.initial_cost.total() + 1e-9);
  EXPECT_NEAR(r.cost.flow + r.cost.smoothness + r.cost.reachability + r.cost.manipulability, r.cost.total(), 1e-12);
}

INSTANTIATE_TEST_SUITE_P(Init, Recovery,
                         ::testing::Values(traj::Initialisation::kRigidIk, traj::Initialisation::kHold));

TEST(RigidGrasp, StepWithNoVisiblePointAddsNoTaskCost) {
  const kin::RobotModel m = test::panda();
  Synthetic s = make_synthetic(m, 4, 10, 0.0, 9);
  RigidGraspOptions o;
  o.w_r = o.w_s = o.w_m = 0.0;
  traj::RigidGraspObjective a(m, s.q0, s.points_tcp, s.target, s.visible, o);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(4 * 7);
  for (int t = 0; t < 4; ++t) x.segment(t * 7, 7) = s.q0;
  const double full = a.evaluate(x.data(), nullptr);
  s.visible.row(2).setConstant(false);
  s.target.block(2 * 10, 0, 10, 3).setConstant(std::nan(""));  // unused where invisible
  traj::RigidGraspObjective b(m, s.q0, s.points_tcp, s.target, s.visible, o);
  Eigen::VectorXd g(4 * 7);
  const double partial = b.evaluate(x.data(), g.data());
  EXPECT_LT(partial, full);
  EXPECT_TRUE(std::isfinite(partial));
  EXPECT_EQ(g.segment(2 * 7, 7).norm(), 0.0);
  EXPECT_TRUE(std::isnan(b.mean_point_error(x.data())[2]));
}

TEST(RigidGrasp, BadInputIsAStatus) {
  const kin::RobotModel m = test::panda();
  const Synthetic s = make_synthetic(m, 4, 10, 0.0, 1);
  auto status_of = [&](const Eigen::VectorXd& q0, const PointRows& p, const PointRows& tg, const VisibleMask& v,
                       const RigidGraspOptions& o = {}) {
    const auto r = traj::optimize_rigid_grasp(m, q0, p, tg, v, o);
    EXPECT_EQ(r.status, traj::RigidGraspStatus::kInvalidInput);
    return r.message;
  };
  EXPECT_NE(status_of(s.q0.head(6), s.points_tcp, s.target, s.visible).find("expected q0 with 7 values"),
            std::string::npos);
  EXPECT_NE(status_of(s.q0, PointRows(0, 3), PointRows(0, 3), VisibleMask(4, 0)).find("points_tcp is empty"),
            std::string::npos);
  EXPECT_NE(status_of(s.q0, s.points_tcp, s.target.topRows(10), s.visible.topRows(1)).find("H >= 2"),
            std::string::npos);
  EXPECT_NE(status_of(s.q0, s.points_tcp, s.target.topRows(30), s.visible).find("expected H*n"), std::string::npos);
  EXPECT_NE(status_of(s.q0, s.points_tcp.topRows(9), s.target, s.visible).find("columns but points_tcp has 9"),
            std::string::npos);
  VisibleMask none = VisibleMask::Constant(4, 10, false);
  EXPECT_NE(status_of(s.q0, s.points_tcp, s.target, none).find("no target point is visible"), std::string::npos);
  PointRows nan_target = s.target;
  nan_target(13, 1) = std::nan("");
  EXPECT_NE(status_of(s.q0, s.points_tcp, nan_target, s.visible).find("step 1 point 3"), std::string::npos);
  Eigen::VectorXd nan_q0 = s.q0;
  nan_q0[0] = std::nan("");
  EXPECT_NE(status_of(nan_q0, s.points_tcp, s.target, s.visible).find("q0 must be finite"), std::string::npos);
  RigidGraspOptions bad;
  bad.w_s = -1;
  EXPECT_NE(status_of(s.q0, s.points_tcp, s.target, s.visible, bad).find("w_s"), std::string::npos);
}

}  // namespace
}  // namespace d2f

namespace d2f {
namespace {

// Issue 14: an exception in the objective (fk_jacobian refusing a NaN iterate) unwound through
// NLopt's C code. Weights that overflow the cost or its gradient must end in a status, with the
// initial point returned, never in a throw, an abort or a NaN result.
TEST(RigidGraspHardening, AnObjectiveThatBlowsUpStopsTheSolveWithAStatus) {
  const kin::RobotModel m = test::panda();
  const Synthetic s = make_synthetic(m, 6, 12, 0.0, 3);
  int stopped_in_callback = 0;
  for (const double w : {1e150, 1e200, 1e250, 1e300, 1.7e308}) {
    for (const auto algorithm : {traj::Algorithm::kLbfgs, traj::Algorithm::kMma, traj::Algorithm::kSlsqp}) {
      for (const bool hard : {false, true}) {
        RigidGraspOptions o;
        o.w_f = w;
        o.w_s = w;
        o.algorithm = algorithm;
        o.hard_joint_limits = hard;
        o.max_evaluations = 200;
        traj::RigidGraspResult r;
        ASSERT_NO_THROW(r = traj::optimize_rigid_grasp(m, s.q0, s.points_tcp, s.target, s.visible, o));
        EXPECT_TRUE(r.q.allFinite()) << w;
        for (const auto& p : r.tcp_poses) EXPECT_TRUE(p.allFinite());
        if (r.status == traj::RigidGraspStatus::kFailed) EXPECT_FALSE(r.message.empty());
        if (r.message.find("at an iterate") != std::string::npos) {
          ++stopped_in_callback;
          EXPECT_EQ(r.status, traj::RigidGraspStatus::kFailed) << r.message;
        }
      }
    }
  }
  EXPECT_GT(stopped_in_callback, 0) << "no case reached the callback's stop: the test proves nothing";
}

}  // namespace
}  // namespace d2f
