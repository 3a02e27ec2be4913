// IK: targets made by FK of random in-limit configurations, solved from perturbed seeds.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <chrono>
#include <random>

#include "test_support.hpp"

namespace d2f {
namespace {

using kin::IkStatus;
using kin::Pose;
using kin::RobotModel;

Eigen::VectorXd random_q(const RobotModel& m, std::mt19937& rng) {
  Eigen::VectorXd q(m.dof());
  for (int i = 0; i < m.dof(); ++i) q[i] = std::uniform_real_distribution<double>(m.lower()[i], m.upper()[i])(rng);
  return q;
}

// Acceptance: ≥ 99.5 % of 1000 succeed with ≤ 1e-4 m and ≤ 1e-3 rad, all within joint limits.
TEST(Ik, RandomReachableTargetsFromPerturbedSeeds) {
  const RobotModel m = test::panda();
  std::mt19937 rng(2024);
  std::normal_distribution<double> noise(0.0, 0.3);
  int ok = 0;
  const int n = 1000;
  for (int k = 0; k < n; ++k) {
    const Eigen::VectorXd q_true = random_q(m, rng);
    const Pose target = m.fk(q_true);
    Eigen::VectorXd seed = q_true;
    for (int i = 0; i < 7; ++i) seed[i] += noise(rng);
    const kin::IkResult r = m.ik(target, seed);
    ASSERT_TRUE(m.within_limits(r.q)) << "case " << k;
    const auto d = kin::pose_distance(m.fk(r.q), target);
    // The reported residual is the true residual of the returned configuration.
    EXPECT_NEAR(r.position_error, d.position, 1e-9);
    EXPECT_NEAR(r.orientation_error, d.angle, 1e-7);
    if (r.success()) {
      EXPECT_LE(d.position, 1e-4);
      EXPECT_LE(d.angle, 1e-3);
    }
    if (r.success() && d.position <= 1e-4 && d.angle <= 1e-3) ++ok;
  }
  EXPECT_GE(ok, 995) << ok << " of " << n << " succeeded";
}

TEST(Ik, ConvergesFromAFarSeedThroughRestarts) {
  const RobotModel m = test::panda();
  std::mt19937 rng(5);
  int ok = 0;
  for (int k = 0; k < 100; ++k) {
    const Pose target = m.fk(random_q(m, rng));
    const kin::IkResult r = m.ik(target, random_q(m, rng));
    ok += r.success();
  }
  EXPECT_GE(ok, 98);
}

TEST(Ik, UnreachableTargetFailsAtOnce) {
  const RobotModel m = test::panda();
  Pose far = Pose::Identity();
  far(0, 3) = 1.5;  // the Panda reaches about 0.86 m from its shoulder
  const Eigen::VectorXd seed = (m.lower() + m.upper()) / 2;
  const auto t0 = std::chrono::steady_clock::now();
  const kin::IkResult r = m.ik(far, seed);
  const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.status, IkStatus::kUnreachable);
  EXPECT_FALSE(r.success());
  EXPECT_EQ(r.iterations, 0);
  EXPECT_GT(r.position_error, 0.5);
  EXPECT_TRUE(m.within_limits(r.q));
  (void)us;  // timing is reported by bench/, not asserted here (docs/style.rst 16)
}

TEST(Ik, InfeasibleOrientationWithinReachReportsNotConverged) {
  // Pointing the TCP straight up at a point just above the base: inside the reach sphere, but the
  // hand would have to pass through the arm. Every attempt fails; the result says so.
  const RobotModel m = test::panda();
  Pose t = Pose::Identity();
  t.block<3, 1>(0, 3) = Eigen::Vector3d(0.0, 0.0, 0.05);
  kin::IkOptions o;
  o.max_restarts = 3;
  const kin::IkResult r = m.ik(t, (m.lower() + m.upper()) / 2, o);
  EXPECT_EQ(r.status, IkStatus::kNotConverged);
  EXPECT_EQ(r.restarts, 3);
  EXPECT_TRUE(m.within_limits(r.q));
  EXPECT_GT(r.position_error + r.orientation_error, 1e-3);
}

TEST(Ik, IsDeterministic) {
  const RobotModel m = test::panda();
  std::mt19937 rng(11);
  for (int k = 0; k < 20; ++k) {
    const Pose target = m.fk(random_q(m, rng));
    const Eigen::VectorXd seed = random_q(m, rng);
    const auto a = m.ik(target, seed);
    const auto b = m.ik(target, seed);
    EXPECT_EQ(a.q, b.q);
    EXPECT_EQ(a.iterations, b.iterations);
  }
}

TEST(Ik, SeedAtSolutionConvergesWithoutIterating) {
  const RobotModel m = test::panda();
  const Eigen::VectorXd q = (m.lower() + m.upper()) / 2;
  const auto r = m.ik(m.fk(q), q);
  EXPECT_TRUE(r.success());
  EXPECT_EQ(r.iterations, 0);
  EXPECT_EQ(r.q, q);
}

}  // namespace
}  // namespace d2f
