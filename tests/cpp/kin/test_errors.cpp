// Bad input never crashes: each mistake throws std::invalid_argument naming the problem.
#include <gtest/gtest.h>

#include <limits>

#include "test_support.hpp"

namespace d2f {
namespace {

using kin::RobotModel;

// Expects `stmt` to throw std::invalid_argument whose message contains `needle`.
#define EXPECT_INVALID(stmt, needle)                                                   \
  do {                                                                                 \
    try {                                                                              \
      stmt;                                                                            \
      ADD_FAILURE() << "no exception from: " #stmt;                                    \
    } catch (const std::invalid_argument& e) {                                         \
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what(); \
    }                                                                                  \
  } while (false)

TEST(Errors, WrongQLength) {
  const RobotModel m = test::panda();
  const Eigen::VectorXd q6 = Eigen::VectorXd::Zero(6);
  EXPECT_INVALID(m.fk(q6), "expected q with 7 values, got 6");
  EXPECT_INVALID(m.jacobian(q6), "expected q with 7 values, got 6");
  EXPECT_INVALID(m.fk_link(q6, "panda_hand"), "expected q with 7 values, got 6");
  EXPECT_INVALID(m.manipulability(q6), "expected q with 7 values");
  EXPECT_INVALID(m.ik(kin::Pose::Identity(), q6), "expected q_seed with 7 values, got 6");
}

TEST(Errors, NonFiniteInput) {
  const RobotModel m = test::panda();
  Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
  q[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_INVALID(m.fk(q), "q must be finite, but entry 2 is nan");
  q[2] = std::numeric_limits<double>::infinity();
  EXPECT_INVALID(m.jacobian(q), "entry 2 is inf");
  kin::Pose t = m.fk(Eigen::VectorXd::Constant(7, -0.5));
  t(1, 3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_INVALID(m.ik(t, Eigen::VectorXd::Constant(7, -0.5)), "target must be finite");
}

TEST(Errors, NonRigidTargetAndBadOptions) {
  const RobotModel m = test::panda();
  const Eigen::VectorXd q = Eigen::VectorXd::Constant(7, -0.5);
  kin::Pose t = m.fk(q);
  t.block<3, 3>(0, 0) *= 2.0;
  EXPECT_INVALID(m.ik(t, q), "rigid");
  kin::IkOptions o;
  o.max_iterations = 0;
  EXPECT_INVALID(m.ik(m.fk(q), q, o), "max_iterations");
  o = kin::IkOptions{};
  o.position_tolerance = -1;
  EXPECT_INVALID(m.ik(m.fk(q), q, o), "tolerances");
}

TEST(Errors, UnknownLinks) {
  EXPECT_INVALID(RobotModel::from_urdf_file(test::robot_urdf("franka_panda"), "panda_link0", "no_such_link"),
                 "unknown link 'no_such_link'");
  EXPECT_INVALID(RobotModel::from_urdf_file(test::robot_urdf("franka_panda"), "world", "panda_hand"),
                 "unknown link 'world'");
  const RobotModel m = test::panda("panda_hand");
  EXPECT_INVALID(m.fk_link(Eigen::VectorXd::Zero(7), "panda_leftfinger"), "not on the chain");
  EXPECT_INVALID(m.link_index("nope"), "'nope' is not on the chain");
}

TEST(Errors, MalformedUrdf) {
  EXPECT_INVALID(RobotModel::from_urdf_string("<robot name='x'><link name='a'>", "a", "b"), "malformed URDF");
  EXPECT_INVALID(RobotModel::from_urdf_string("not xml at all", "a", "b"), "malformed URDF");
  EXPECT_INVALID(RobotModel::from_urdf_string("", "a", "b"), "malformed URDF");
  // A revolute joint without limits is rejected by urdfdom.
  const char* no_limit =
      "<robot name='r'><link name='a'/><link name='b'/>"
      "<joint name='j' type='revolute'><parent link='a'/><child link='b'/><axis xyz='0 0 1'/></joint></robot>";
  EXPECT_INVALID(RobotModel::from_urdf_string(no_limit, "a", "b"), "malformed URDF");
}

TEST(Errors, MissingFile) {
  EXPECT_INVALID(RobotModel::from_urdf_file("/nonexistent/robot.urdf", "a", "b"),
                 "cannot read URDF file '/nonexistent/robot.urdf'");
}

TEST(Errors, BaseAndTipNotConnected) {
  // Siblings: the two fingers hang off the hand; neither is an ancestor of the other.
  EXPECT_INVALID(RobotModel::from_urdf_file(test::robot_urdf("franka_panda"), "panda_leftfinger", "panda_rightfinger"),
                 "not connected");
  // Reversed: tip above base.
  EXPECT_INVALID(RobotModel::from_urdf_file(test::robot_urdf("franka_panda"), "panda_hand", "panda_link0"),
                 "not an ancestor");
  EXPECT_INVALID(RobotModel::from_urdf_file(test::robot_urdf("franka_panda"), "panda_hand", "panda_hand"),
                 "same link");
  // A chain of fixed joints only has nothing to move.
  EXPECT_INVALID(RobotModel::from_urdf_file(test::robot_urdf("franka_panda"), "panda_link7", "panda_hand"),
                 "no moving joints");
}

}  // namespace
}  // namespace d2f
