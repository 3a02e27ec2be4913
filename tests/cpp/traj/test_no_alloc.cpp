// The trajectory-optimisation objective (with gradient) and the joint-trajectory sampler do not touch
// the heap after construction (docs/style.rst 6): a counting global operator new proves it.
#include <d2f/spline/joint_trajectory.hpp>
#include <d2f/traj/rigid_grasp.hpp>

#include <gtest/gtest.h>

#include <random>

#include "alloc_counter.hpp"
#include "no_malloc.hpp"
#include "test_support.hpp"
#include "traj/traj_support.hpp"

namespace d2f {
namespace {

TEST(NoAlloc, RigidGraspObjectiveEvaluate) {
  const kin::RobotModel m = test::panda();
  const int h = 16, n = 50;
  const Eigen::VectorXd q0 = (m.lower() + m.upper()) / 2;
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  traj::PointRows pts(n, 3), target(h * n, 3);
  for (int i = 0; i < pts.size(); ++i) pts(i) = u(rng);
  for (int i = 0; i < target.size(); ++i) target(i) = 0.4 + u(rng);
  traj::VisibleMask vis = traj::VisibleMask::Constant(h, n, true);
  vis(3, 4) = false;
  for (auto kind : {traj::ManipulabilityKind::kTranslational, traj::ManipulabilityKind::kFull}) {
    traj::RigidGraspOptions o;
    o.manipulability = kind;
    o.workspace_lower = Eigen::Vector3d(0.3, -0.2, 0.2);
    traj::RigidGraspObjective obj(m, q0, pts, target, vis, o);
    Eigen::VectorXd x(obj.variables()), g(obj.variables());
    for (int t = 0; t < h; ++t) x.segment(t * 7, 7) = q0;
    traj::CostTerms terms;
    double sink = 0.0;
    const long before = g_allocations, mallocs_before = g_mallocs;
    test::NoEigenMalloc no_eigen_malloc;
    for (int k = 0; k < 200; ++k) {
      x[k % x.size()] += 1e-3;
      sink += obj.evaluate(x.data(), g.data(), &terms) + g[0];
    }
    EXPECT_EQ(g_allocations - before, 0);
    EXPECT_EQ(g_mallocs - mallocs_before, 0);  // every malloc, in any library
    EXPECT_EQ(no_eigen_malloc.count(), 0);
    EXPECT_TRUE(std::isfinite(sink));
  }
}

// The Levenberg–Marquardt normal equations, and its iterations: a solve of 12 linearisations makes
// exactly the allocations of a solve of 2 (the per-solve set-up and result), none per iteration.
TEST(NoAlloc, LevenbergMarquardtIterations) {
  const kin::RobotModel m = test::panda();
  const test::Synthetic s = test::make_synthetic(m, 32, 100, 0.3, 2);
  traj::RigidGraspOptions o;
  o.algorithm = traj::Algorithm::kLevenbergMarquardt;
  o.initialisation = traj::Initialisation::kHold;
  o.ftol_rel = 0.0;
  o.xtol_rel = 0.0;
  auto allocations = [&](int evaluations, int& done) {
    o.max_evaluations = evaluations;
    const long before = g_allocations;
    done = traj::optimize_rigid_grasp(m, s.q0, s.points_tcp, s.target, s.visible, o).iterations;
    return g_allocations - before;
  };
  int done_two = 0, done_twelve = 0;
  const long two = allocations(2, done_two), twelve = allocations(12, done_twelve);
  ASSERT_EQ(done_two, 2);
  ASSERT_EQ(done_twelve, 12);  // the solve really ran 10 iterations more
  EXPECT_GT(two, 0);           // the counter sees the set-up
  EXPECT_EQ(twelve, two);

  traj::RigidGraspObjective obj(m, s.q0, s.points_tcp, s.target, s.visible, o);
  traj::BlockTridiagonal hess(obj.steps(), obj.dof());
  Eigen::VectorXd x = obj.initial_guess(), g(obj.variables()), step(obj.variables());
  const Eigen::VectorXd damping = Eigen::VectorXd::Constant(obj.variables(), 1e-3);
  double sink = 0.0;
  const long before = g_allocations, mallocs_before = g_mallocs;
  test::NoEigenMalloc no_eigen_malloc;
  for (int k = 0; k < 50; ++k) {
    x[k % x.size()] += 1e-3;
    sink += obj.normal_equations(x.data(), hess, g);
    sink += hess.factorize(damping.data());
    hess.solve(g.data(), step.data());
    sink += step[0];
  }
  EXPECT_EQ(g_allocations - before, 0);
  EXPECT_EQ(g_mallocs - mallocs_before, 0);
  EXPECT_EQ(no_eigen_malloc.count(), 0);
  EXPECT_TRUE(std::isfinite(sink));
}

TEST(NoAlloc, JointTrajectorySample) {
  Eigen::MatrixXd w = Eigen::MatrixXd::Random(10, 7);
  const auto traj = spline::JointTrajectory::time_parameterize(w, Eigen::VectorXd::Ones(7), Eigen::VectorXd::Ones(7));
  double q[7], qd[7], qdd[7], sink = 0.0;
  const long before = g_allocations, mallocs_before = g_mallocs;
  test::NoEigenMalloc no_eigen_malloc;
  for (int k = 0; k < 10000; ++k) {
    traj.sample(-1.0 + k * (traj.duration() + 2.0) / 10000, q, qd, qdd);
    sink += q[0] + qd[3] + qdd[6];
  }
  EXPECT_EQ(g_allocations - before, 0);
  EXPECT_EQ(g_mallocs - mallocs_before, 0);  // every malloc, in any library
  EXPECT_EQ(no_eigen_malloc.count(), 0);
  EXPECT_TRUE(std::isfinite(sink));
}

}  // namespace
}  // namespace d2f
