// RobotModel against the independent oracle (Pinocchio's kinematics of Bullet's Panda URDF,
// ../shared/fixtures/franka_panda) and against its own finite differences.
#include <gtest/gtest.h>

#include <random>

#include "test_support.hpp"

namespace d2f {
namespace {

using kin::Pose;
using kin::RobotModel;

double max_abs(const Eigen::MatrixXd& a) { return a.cwiseAbs().maxCoeff(); }

class FixtureFk : public ::testing::Test {
 protected:
  void SetUp() override {
    D2F_SKIP_WITHOUT_FIXTURES();
    cases_ = test::load_json(test::fixture("franka_panda/fk_cases.json"));
  }
  nlohmann::json cases_;
};

TEST_F(FixtureFk, AllCasesMatchPinocchio) {
  const RobotModel model =
      RobotModel::from_urdf_file(test::fixture("franka_panda/panda.urdf"), "panda_link0", "panda_grasptarget");
  ASSERT_EQ(model.dof(), 7);
  const auto& cases = cases_.at("cases");
  ASSERT_EQ(cases.size(), 200u);
  for (size_t k = 0; k < cases.size(); ++k) {
    const auto& c = cases[k];
    const Eigen::VectorXd q = test::to_vector(c.at("q"));
    for (const char* link : {"panda_link8", "panda_hand", "panda_grasptarget"}) {
      const Pose expected = test::to_matrix<Pose>(c.at("poses").at(link), 4, 4);
      const Pose got = model.fk_link(q, link);
      const auto d = kin::pose_distance(got, expected);
      EXPECT_LE(d.position, 1e-6) << "case " << k << " link " << link;
      EXPECT_LE(d.angle, 1e-6) << "case " << k << " link " << link;
    }
    EXPECT_LE(kin::pose_distance(model.fk(q), model.fk_link(q, "panda_grasptarget")).position, 0.0);
    const Eigen::MatrixXd jexp = test::to_matrix<Eigen::MatrixXd>(c.at("jacobian_grasptarget_world_aligned"), 6, 7);
    EXPECT_LE(max_abs(model.jacobian(q) - jexp), 1e-6) << "case " << k;
    const double mt = c.at("manipulability_translational").get<double>();
    const double mf = c.at("manipulability_full").get<double>();
    EXPECT_LE(std::abs(model.manipulability_translational(q) - mt), 1e-6 * std::abs(mt) + 1e-15) << "case " << k;
    EXPECT_LE(std::abs(model.manipulability(q) - mf), 1e-6 * std::abs(mf) + 1e-15) << "case " << k;
  }
}

TEST_F(FixtureFk, OwnUrdfGivesTheSamePoses) {
  const RobotModel ours = test::panda();
  const auto& cases = cases_.at("cases");
  for (size_t k = 0; k < cases.size(); ++k) {
    const Eigen::VectorXd q = test::to_vector(cases[k].at("q"));
    for (const char* link : {"panda_link8", "panda_hand", "panda_grasptarget"}) {
      const Pose expected = test::to_matrix<Pose>(cases[k].at("poses").at(link), 4, 4);
      const auto d = kin::pose_distance(ours.fk_link(q, link), expected);
      EXPECT_LE(d.position, 1e-6) << "case " << k << " link " << link;
      EXPECT_LE(d.angle, 1e-6) << "case " << k << " link " << link;
    }
  }
}

TEST_F(FixtureFk, OwnUrdfHasDatasheetLimits) {
  const RobotModel ours = test::panda();
  const auto& lim = cases_.at("joint_limits_datasheet");
  EXPECT_LE(max_abs(ours.lower() - test::to_vector(lim.at("lower"))), 1e-12);
  EXPECT_LE(max_abs(ours.upper() - test::to_vector(lim.at("upper"))), 1e-12);
}

TEST(RobotModel, GraspTargetIs105mmAlongHandZ) {
  const RobotModel ours = test::panda();
  std::mt19937 rng(3);
  for (int k = 0; k < 20; ++k) {
    Eigen::VectorXd q(7);
    for (int i = 0; i < 7; ++i) q[i] = std::uniform_real_distribution<double>(ours.lower()[i], ours.upper()[i])(rng);
    const Pose hand = ours.fk_link(q, "panda_hand");
    const Pose tcp = ours.fk(q);
    const Eigen::Vector3d expected = hand.block<3, 1>(0, 3) + 0.105 * hand.block<3, 1>(0, 2);
    EXPECT_LE((tcp.block<3, 1>(0, 3) - expected).norm(), 1e-12);
    EXPECT_LE(max_abs(tcp.block<3, 3>(0, 0) - hand.block<3, 3>(0, 0)), 1e-12);
  }
}

TEST(RobotModel, DescribesThePanda) {
  const RobotModel ours = test::panda();
  EXPECT_EQ(ours.name(), "franka_panda");
  EXPECT_EQ(ours.base(), "panda_link0");
  EXPECT_EQ(ours.tip(), "panda_grasptarget");
  ASSERT_EQ(ours.joint_names().size(), 7u);
  EXPECT_EQ(ours.joint_names().front(), "panda_joint1");
  EXPECT_EQ(ours.joint_names().back(), "panda_joint7");
  EXPECT_EQ(ours.link_names().front(), "panda_link0");
  EXPECT_EQ(ours.link_names().back(), "panda_grasptarget");
  EXPECT_DOUBLE_EQ(ours.velocity_limits()[0], 2.175);
  EXPECT_DOUBLE_EQ(ours.velocity_limits()[6], 2.61);
  EXPECT_DOUBLE_EQ(ours.effort_limits()[3], 87.0);
  EXPECT_DOUBLE_EQ(ours.effort_limits()[4], 12.0);
  // The flange sits 0.107 m along joint 7's axis.
  const Eigen::VectorXd q = (ours.lower() + ours.upper()) / 2;
  const Pose l7 = ours.fk_link(q, "panda_link7");
  const Pose l8 = ours.fk_link(q, "panda_link8");
  EXPECT_NEAR((l8.block<3, 1>(0, 3) - l7.block<3, 1>(0, 3) - 0.107 * l7.block<3, 1>(0, 2)).norm(), 0.0, 1e-12);
  EXPECT_TRUE(ours.fk_link(q, "panda_link0").isIdentity(0.0));
}

// The Jacobian equals central finite differences of FK (v: position; ω: rotation increments).
// Also on the chain to a fingertip, which ends in a prismatic joint (8 joints).
class JacobianFd : public ::testing::TestWithParam<const char*> {};

TEST_P(JacobianFd, EqualsFiniteDifferences) {
  const RobotModel m = test::panda(GetParam());
  const int n = m.dof();
  std::mt19937 rng(7);
  const double h = 1e-6;
  for (int k = 0; k < 50; ++k) {
    Eigen::VectorXd q(n);
    for (int i = 0; i < n; ++i) q[i] = std::uniform_real_distribution<double>(m.lower()[i], m.upper()[i])(rng);
    const kin::Jacobian j = m.jacobian(q);
    for (int c = 0; c < n; ++c) {
      Eigen::VectorXd qp = q, qm = q;
      qp[c] += h;
      qm[c] -= h;
      const Pose tp = m.fk(qp), tm = m.fk(qm);
      const Eigen::Vector3d v = (tp.block<3, 1>(0, 3) - tm.block<3, 1>(0, 3)) / (2 * h);
      const Eigen::Matrix3d dr = (tp.block<3, 3>(0, 0) - tm.block<3, 3>(0, 0)) / (2 * h);
      const Eigen::Matrix3d w_hat = dr * m.fk(q).block<3, 3>(0, 0).transpose();
      const Eigen::Vector3d w(w_hat(2, 1), w_hat(0, 2), w_hat(1, 0));
      EXPECT_LE((j.block<3, 1>(0, c) - v).norm(), 1e-7) << "column " << c;
      EXPECT_LE((j.block<3, 1>(3, c) - w).norm(), 1e-7) << "column " << c;
    }
    Pose pose;
    kin::Jacobian j2;  // wrong size: resized
    m.fk_jacobian(q, pose, j2);
    EXPECT_LE(max_abs(pose - m.fk(q)), 1e-14);
    EXPECT_EQ(j2, j);
  }
}

INSTANTIATE_TEST_SUITE_P(Chains, JacobianFd, ::testing::Values("panda_grasptarget", "panda_leftfinger"));

TEST(RobotModel, FingerChainHasThePrismaticJoint) {
  const RobotModel m = test::panda("panda_leftfinger");
  ASSERT_EQ(m.dof(), 8);
  EXPECT_EQ(m.joint_names().back(), "panda_finger_joint1");
  EXPECT_DOUBLE_EQ(m.upper()[7], 0.04);
}

TEST(RobotModel, CopiesAreIndependentAndEqual) {
  const RobotModel a = test::panda();
  RobotModel b = a;
  RobotModel c = test::panda("panda_hand");
  c = b;
  const Eigen::VectorXd q = Eigen::VectorXd::Constant(7, -0.3);
  EXPECT_EQ(a.fk(q), b.fk(q));
  EXPECT_EQ(a.fk(q), c.fk(q));
  RobotModel moved = std::move(b);
  EXPECT_EQ(a.jacobian(q), moved.jacobian(q));
}

TEST(RobotModel, WithinLimits) {
  const RobotModel m = test::panda();
  Eigen::VectorXd q = (m.lower() + m.upper()) / 2;
  EXPECT_TRUE(m.within_limits(q));
  q[3] = 0.0;  // joint 4 upper limit is -0.0698
  EXPECT_FALSE(m.within_limits(q));
  EXPECT_TRUE(m.within_limits(q, 0.1));
}

}  // namespace
}  // namespace d2f
