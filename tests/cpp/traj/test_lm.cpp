// The flow-tracking cost as residuals and the structured Levenberg–Marquardt solver (issue 19):
// residual Jacobians against central finite differences, ‖r‖² and Jᵀr against the cost and its
// gradient, the block-tridiagonal normal equations against the dense JᵀJ, the block solver against a
// dense solve, the LM solution against L-BFGS on the same problem, and planning on one RobotModel
// shared by two threads against the serial results.
#include <d2f/traj/block_tridiagonal.hpp>
#include <d2f/traj/rigid_grasp.hpp>

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <random>
#include <thread>

#include "test_support.hpp"
#include "traj/traj_support.hpp"

namespace d2f {
namespace {

using test::make_synthetic;
using test::Synthetic;
using traj::BlockTridiagonal;
using traj::RigidGraspOptions;

// Every term on, with the hinges active somewhere: the margin puts random configurations past the
// shrunk joint limits, the box puts TCP positions outside it.
RigidGraspOptions all_terms(traj::ManipulabilityKind kind) {
  RigidGraspOptions o;
  o.joint_limit_margin = 0.3;
  o.workspace_lower = Eigen::Vector3d(0.2, -0.1, 0.3);
  o.workspace_upper = Eigen::Vector3d(0.4, 0.1, 0.5);
  o.rotation_weight = 0.7;
  o.manipulability = kind;
  return o;
}

Eigen::VectorXd random_x(const kin::RobotModel& m, int h, std::mt19937& rng) {
  Eigen::VectorXd x(h * m.dof());
  for (int t = 0; t < h; ++t) {
    for (int j = 0; j < m.dof(); ++j) x[t * m.dof() + j] = std::uniform_real_distribution<double>(m.lower()[j], m.upper()[j])(rng);
  }
  return x;
}

class Residuals : public ::testing::TestWithParam<traj::ManipulabilityKind> {};

TEST_P(Residuals, JacobianEqualsCentralFiniteDifferences) {
  const kin::RobotModel m = test::panda();
  const Synthetic s = make_synthetic(m, 5, 20, 0.3, 3);
  traj::RigidGraspObjective obj(m, s.q0, s.points_tcp, s.target, s.visible, all_terms(GetParam()));
  std::mt19937 rng(7);
  for (int trial = 0; trial < 4; ++trial) {
    const Eigen::VectorXd x = random_x(m, obj.steps(), rng);
    Eigen::VectorXd r, rp, rm;
    Eigen::MatrixXd jac;
    obj.residuals(x.data(), r, &jac);
    ASSERT_EQ(r.size(), obj.residual_count());
    ASSERT_EQ(jac.rows(), obj.residual_count());
    ASSERT_EQ(jac.cols(), obj.variables());
    Eigen::MatrixXd fd(r.size(), obj.variables());
    const double eps = 1e-6;
    for (int k = 0; k < obj.variables(); ++k) {
      Eigen::VectorXd xp = x, xm = x;
      xp[k] += eps;
      xm[k] -= eps;
      obj.residuals(xp.data(), rp);
      obj.residuals(xm.data(), rm);
      fd.col(k) = (rp - rm) / (2 * eps);
    }
    // Hinges are not differentiable at their kinks; random points sit there with probability 0.
    const double rel = (jac - fd).norm() / fd.norm();
    EXPECT_LE(rel, 1e-6) << "trial " << trial;
  }
}

TEST_P(Residuals, SquaredNormIsTheCostAndJtrHalfItsGradient) {
  const kin::RobotModel m = test::panda();
  const Synthetic s = make_synthetic(m, 6, 25, 0.3, 4);
  traj::RigidGraspObjective obj(m, s.q0, s.points_tcp, s.target, s.visible, all_terms(GetParam()));
  std::mt19937 rng(9);
  for (int trial = 0; trial < 3; ++trial) {
    const Eigen::VectorXd x = random_x(m, obj.steps(), rng);
    Eigen::VectorXd r, grad(obj.variables());
    Eigen::MatrixXd jac;
    obj.residuals(x.data(), r, &jac);
    traj::CostTerms terms;
    const double f = obj.evaluate(x.data(), grad.data(), &terms);
    EXPECT_NEAR(r.squaredNorm(), f, 1e-9 * f);
    EXPECT_LE((2.0 * jac.transpose() * r - grad).norm(), 1e-8 * grad.norm());
    ASSERT_GT(terms.reachability, 0.0);  // the hinges are in the test
  }
}

TEST_P(Residuals, NormalEquationsAreTheDenseGaussNewtonSystem) {
  const kin::RobotModel m = test::panda();
  const Synthetic s = make_synthetic(m, 6, 25, 0.3, 5);
  traj::RigidGraspObjective obj(m, s.q0, s.points_tcp, s.target, s.visible, all_terms(GetParam()));
  std::mt19937 rng(13);
  const Eigen::VectorXd x = random_x(m, obj.steps(), rng);
  Eigen::VectorXd r, g;
  Eigen::MatrixXd jac;
  obj.residuals(x.data(), r, &jac);
  BlockTridiagonal hess(obj.steps(), obj.dof());
  traj::CostTerms terms;
  const double f = obj.normal_equations(x.data(), hess, g, &terms);
  EXPECT_NEAR(f, r.squaredNorm(), 1e-9 * f);
  const Eigen::MatrixXd jtj = jac.transpose() * jac;
  EXPECT_LE((hess.dense() - jtj).norm(), 1e-9 * jtj.norm());
  EXPECT_LE((g - jac.transpose() * r).norm(), 1e-9 * g.norm());
  // Only neighbouring steps couple: the dense JᵀJ is block-tridiagonal itself.
  const int n = obj.dof();
  EXPECT_EQ(jtj.block(2 * n, 0, n, n).norm(), 0.0);
  BlockTridiagonal wrong(obj.steps() + 1, obj.dof());
  EXPECT_THROW(obj.normal_equations(x.data(), wrong, g), std::invalid_argument);
}

INSTANTIATE_TEST_SUITE_P(Manipulability, Residuals,
                         ::testing::Values(traj::ManipulabilityKind::kTranslational, traj::ManipulabilityKind::kFull));

TEST(BlockTridiagonal, SolveEqualsADenseSolve) {
  std::mt19937 rng(3);
  std::normal_distribution<double> z;
  for (const auto& [h, n] : {std::pair{1, 1}, std::pair{5, 7}, std::pair{40, 7}, std::pair{3, 16}}) {
    // A = JᵀJ of a random banded J (each block row touches steps t−1 and t): SPD and block-tridiagonal.
    const int size = h * n;
    Eigen::MatrixXd j = Eigen::MatrixXd::Zero(2 * size, size);
    for (int t = 0; t < h; ++t) {
      for (int a = 0; a < 2 * n; ++a) {
        for (int b = 0; b < n; ++b) {
          j(2 * t * n + a, t * n + b) = z(rng);
          if (t > 0) j(2 * t * n + a, (t - 1) * n + b) = z(rng);
        }
      }
    }
    const Eigen::MatrixXd a = j.transpose() * j;
    BlockTridiagonal bt(h, n);
    for (int t = 0; t < h; ++t) {
      bt.diagonal(t) = a.block(t * n, t * n, n, n);
      if (t > 0) bt.lower(t) = a.block(t * n, (t - 1) * n, n, n);
    }
    ASSERT_LE((bt.dense() - a).norm(), 1e-12 * a.norm());
    Eigen::VectorXd damping(size), b(size), x(size), y(size);
    for (int i = 0; i < size; ++i) {
      damping[i] = 0.1 * std::abs(z(rng));
      b[i] = z(rng);
    }
    bt.multiply(b.data(), y.data());
    EXPECT_LE((y - a * b).norm(), 1e-10 * (a * b).norm());
    ASSERT_TRUE(bt.factorize(damping.data()));
    bt.solve(b.data(), x.data());
    const Eigen::MatrixXd ad = a + Eigen::MatrixXd(damping.asDiagonal());
    const Eigen::VectorXd ref = ad.llt().solve(b);
    EXPECT_LE((x - ref).norm(), 1e-9 * ref.norm()) << "H = " << h << ", N = " << n;
    bt.solve(b.data(), b.data());  // in place
    EXPECT_LE((b - ref).norm(), 1e-9 * ref.norm());
  }
}

TEST(BlockTridiagonal, IndefiniteIsReportedAndSizesAreChecked) {
  BlockTridiagonal bt(3, 2);
  for (int t = 0; t < 3; ++t) bt.diagonal(t) = Eigen::Matrix2d::Identity();
  bt.diagonal(1)(1, 1) = -1.0;
  EXPECT_FALSE(bt.factorize());
  EXPECT_THROW(BlockTridiagonal(0, 7), std::invalid_argument);
  EXPECT_THROW(BlockTridiagonal(4, BlockTridiagonal::kMaxBlock + 1), std::invalid_argument);
}

// LM reaches at least L-BFGS's cost on the same problem, in far fewer evaluations, within limits.
class LmAgainstLbfgs : public ::testing::TestWithParam<traj::Initialisation> {};

TEST_P(LmAgainstLbfgs, ReachesTheSameOptimum) {
  const kin::RobotModel m = test::panda();
  for (unsigned seed : {5u, 6u, 7u}) {
    const Synthetic s = make_synthetic(m, 64, 200, 0.3, seed);
    RigidGraspOptions o;
    o.initialisation = GetParam();
    o.algorithm = traj::Algorithm::kLbfgs;
    const auto lbfgs = traj::optimize_rigid_grasp(m, s.q0, s.points_tcp, s.target, s.visible, o);
    o.algorithm = traj::Algorithm::kLevenbergMarquardt;
    const auto lm = traj::optimize_rigid_grasp(m, s.q0, s.points_tcp, s.target, s.visible, o);
    ASSERT_EQ(lm.status, traj::RigidGraspStatus::kConverged) << lm.message;
    EXPECT_LE(lm.cost.total(), lbfgs.cost.total() * (1.0 + 1e-4)) << "seed " << seed;
    EXPECT_LT(lm.iterations, lbfgs.iterations / 5) << lm.iterations << " vs " << lbfgs.iterations;
    double mean = 0.0;
    for (int t = 0; t < 64; ++t) mean += lm.mean_point_error[t] / 64;
    EXPECT_LE(mean, 1e-4) << "seed " << seed;  // ≤ 0.1 mm
    for (int t = 0; t < 64; ++t) EXPECT_TRUE(m.within_limits(lm.q.row(t).transpose())) << "step " << t;
    EXPECT_LE(lm.cost.total(), lm.initial_cost.total());
  }
}

INSTANTIATE_TEST_SUITE_P(Init, LmAgainstLbfgs,
                         ::testing::Values(traj::Initialisation::kRigidIk, traj::Initialisation::kHold));

// The joint limits bind: with a start at a limit and a flow that pulls past it, LM stays in the box.
TEST(LevenbergMarquardt, KeepsTheIteratesWithinTheJointLimits) {
  const kin::RobotModel m = test::panda();
  Synthetic s = make_synthetic(m, 16, 40, 0.0, 8);
  // The targets of a trajectory that runs joint 3 (0-based) past its upper limit.
  Eigen::VectorXd q = s.q0;
  for (int t = 0; t < 16; ++t) {
    q[3] = m.upper()[3] - 0.3 + 0.05 * (t + 1);
    const kin::Pose pose = m.fk(q);
    for (int i = 0; i < 40; ++i) {
      s.target.row(t * 40 + i) =
          (pose.block<3, 3>(0, 0) * s.points_tcp.row(i).transpose() + pose.block<3, 1>(0, 3)).transpose();
    }
  }
  s.q0[3] = m.upper()[3] - 0.3;
  RigidGraspOptions o;
  o.algorithm = traj::Algorithm::kLevenbergMarquardt;
  o.initialisation = traj::Initialisation::kHold;
  const auto r = traj::optimize_rigid_grasp(m, s.q0, s.points_tcp, s.target, s.visible, o);
  ASSERT_NE(r.status, traj::RigidGraspStatus::kFailed) << r.message;
  for (int t = 0; t < 16; ++t) EXPECT_TRUE(m.within_limits(r.q.row(t).transpose())) << "step " << t;
  EXPECT_LT(r.cost.total(), r.initial_cost.total());
}

TEST(LevenbergMarquardt, BadInputIsAStatus) {
  const kin::RobotModel m = test::panda();
  const Synthetic s = make_synthetic(m, 4, 10, 0.0, 9);
  RigidGraspOptions o;
  o.algorithm = traj::Algorithm::kLevenbergMarquardt;
  o.max_evaluations = 0;
  const auto r = traj::optimize_rigid_grasp(m, s.q0, s.points_tcp, s.target, s.visible, o);
  EXPECT_EQ(r.status, traj::RigidGraspStatus::kInvalidInput);
  EXPECT_NE(r.message.find("max_evaluations"), std::string::npos) << r.message;
}

// Issue 19: two threads planning on one shared RobotModel give the serial results, bit for bit.
TEST(SharedRobotModel, TwoThreadsPlanAsSerial) {
  const kin::RobotModel m = test::panda();
  std::vector<Synthetic> problems;
  for (unsigned seed : {21u, 22u}) problems.push_back(make_synthetic(m, 32, 100, 0.3, seed));
  for (auto algorithm : {traj::Algorithm::kLevenbergMarquardt, traj::Algorithm::kLbfgs}) {
    RigidGraspOptions o;
    o.algorithm = algorithm;
    std::vector<Eigen::MatrixXd> serial, parallel(2);
    for (const auto& s : problems) serial.push_back(traj::optimize_rigid_grasp(m, s.q0, s.points_tcp, s.target, s.visible, o).q);
    std::vector<std::thread> threads;
    for (int k = 0; k < 2; ++k) {
      threads.emplace_back([&, k] {
        const Synthetic& s = problems[k];
        for (int rep = 0; rep < 3; ++rep) parallel[k] = traj::optimize_rigid_grasp(m, s.q0, s.points_tcp, s.target, s.visible, o).q;
      });
    }
    for (auto& t : threads) t.join();
    for (int k = 0; k < 2; ++k) EXPECT_EQ(parallel[k], serial[k]) << "problem " << k;
  }
}

TEST(SharedRobotModel, TwoThreadsIkAndJacobiansAsSerial) {
  const kin::RobotModel m = test::panda();
  std::mt19937 rng(4);
  std::vector<Eigen::VectorXd> qs;
  for (int k = 0; k < 200; ++k) qs.push_back(random_x(m, 1, rng));
  auto work = [&](int offset, std::vector<Eigen::VectorXd>& out) {
    kin::RobotData data(m);
    kin::IkResult ik;
    kin::Jacobian jac(6, m.dof());
    kin::Pose pose;
    for (int k = 0; k < 200; ++k) {
      const Eigen::VectorXd& q = qs[(k + offset) % 200];
      m.fk_jacobian(q, pose, jac);
      m.ik(pose, qs[(k + offset + 1) % 200], kin::IkOptions{}, data, ik);
      Eigen::VectorXd row(7 + 42 + 1);
      row << ik.q, Eigen::Map<const Eigen::VectorXd>(jac.data(), 42), m.manipulability(q);
      out.push_back(row);
    }
  };
  std::vector<Eigen::VectorXd> serial0, serial1, par0, par1;
  work(0, serial0);
  work(100, serial1);
  std::thread a(work, 0, std::ref(par0)), b(work, 100, std::ref(par1));
  a.join();
  b.join();
  ASSERT_EQ(par0.size(), 200u);
  for (int k = 0; k < 200; ++k) {
    EXPECT_EQ(par0[k], serial0[k]) << k;
    EXPECT_EQ(par1[k], serial1[k]) << k;
  }
}

}  // namespace
}  // namespace d2f
