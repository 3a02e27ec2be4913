// Issue 14 reproducers for the kinematic model: each malformed URDF that hung, crashed or loaded a
// NaN-producing chain now throws std::invalid_argument with a one-line message naming the problem.
#include <gtest/gtest.h>

#include "expect_refused.hpp"

#include <d2f/spline/joint_trajectory.hpp>

#include <cmath>
#include <string>

#include "test_support.hpp"

namespace d2f {
namespace {

using kin::RobotModel;

std::string joint(const std::string& name, const std::string& parent, const std::string& child,
                  const std::string& extra = "<axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"10\" velocity=\"1\"/>") {
  return "<joint name=\"" + name + "\" type=\"revolute\"><parent link=\"" + parent + "\"/><child link=\"" + child +
         "\"/><origin xyz=\"0 0 0.1\"/>" + extra + "</joint>";
}

std::string robot(const std::string& body) { return "<robot name=\"r\">" + body + "</robot>"; }

std::string links(std::initializer_list<const char*> names) {
  std::string out;
  for (const char* n : names) out += std::string("<link name=\"") + n + "\"/>";
  return out;
}

TEST(UrdfHardening, AValidTwoJointChainLoads) {
  const std::string xml = robot(links({"r", "a", "b"}) + joint("j1", "r", "a") + joint("j2", "a", "b"));
  const RobotModel m = RobotModel::from_urdf_string(xml, "r", "b");
  EXPECT_EQ(m.dof(), 2);
  EXPECT_TRUE(m.fk(Eigen::Vector2d(0.3, -0.2)).allFinite());
}

TEST(UrdfHardening, AJointWhoseParentIsItsOwnChildIsRefused) {  // hung forever
  const std::string xml = robot(links({"r", "a"}) + joint("j1", "r", "a") + joint("j2", "a", "a"));
  EXPECT_REFUSED(RobotModel::from_urdf_string(xml, "r", "a"), "both parent and child");
}

TEST(UrdfHardening, AThreeLinkLoopIsRefused) {  // r→a, a→b, b→a hung forever
  const std::string xml = robot(links({"r", "a", "b"}) + joint("j1", "r", "a") + joint("j2", "a", "b") + joint("j3", "b", "a"));
  EXPECT_REFUSED(RobotModel::from_urdf_string(xml, "r", "b"), "child of two joints");
  EXPECT_REFUSED(RobotModel::from_urdf_string(xml, "a", "b"), "child of two joints");
}

TEST(UrdfHardening, DeeplyNestedXmlIsRefusedBeforeParsing) {  // segfaulted at 100,000 levels
  std::string xml = "<robot name=\"r\">";
  for (int i = 0; i < 100000; ++i) xml += "<a>";
  for (int i = 0; i < 100000; ++i) xml += "</a>";
  xml += "</robot>";
  EXPECT_REFUSED(RobotModel::from_urdf_string(xml, "r", "a"), "nested more than 100 levels");
  // Comments, CDATA, quoted '>' and self-closing elements do not count as nesting.
  std::string flat = "<?xml version=\"1.0\"?><!-- <<<< --><robot name=\"r\"><![CDATA[<<<<]]>";
  for (int i = 0; i < 500; ++i) flat += "<material name=\"m" + std::to_string(i) + "\"><color rgba=\"1 0 0 1\"/></material>";
  flat += "<link name=\"l0\"/><link name=\"l1\"><visual><geometry><box size=\"1 1 1\"/></geometry></visual></link>";
  flat += "<material name=\"x>y\"/>" + joint("j", "l0", "l1") + "</robot>";
  EXPECT_EQ(RobotModel::from_urdf_string(flat, "l0", "l1").dof(), 1);
}

TEST(UrdfHardening, AZeroAxisIsRefused) {  // loaded, and FK returned NaN
  const std::string xml = robot(links({"r", "a"}) +
                                joint("j1", "r", "a", "<axis xyz=\"0 0 0\"/><limit lower=\"-1\" upper=\"1\" effort=\"10\" velocity=\"1\"/>"));
  EXPECT_REFUSED(RobotModel::from_urdf_string(xml, "r", "a"), "non-zero, finite axis");
}

TEST(UrdfHardening, VelocityAndEffortLimitsMustBePositive) {  // 0 and -1 became "unlimited"
  for (const char* v : {"0", "-1"}) {
    const std::string xml = robot(links({"r", "a"}) + joint("j1", "r", "a",
                                                            std::string("<axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"10\" velocity=\"") +
                                                                v + "\"/>"));
    EXPECT_REFUSED(RobotModel::from_urdf_string(xml, "r", "a"), "velocity limit");
    const std::string xml_e = robot(links({"r", "a"}) + joint("j1", "r", "a",
                                                              std::string("<axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" velocity=\"1\" effort=\"") +
                                                                  v + "\"/>"));
    EXPECT_REFUSED(RobotModel::from_urdf_string(xml_e, "r", "a"), "effort limit");
  }
}

TEST(UrdfHardening, HugeOriginsAndLimitsAreRefused) {  // 1e308 origins loaded; FK summed them to inf
  const std::string big = "<origin xyz=\"1e308 0 0\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"10\" velocity=\"1\"/>";
  std::string xml = robot(links({"r", "a", "b"}) +
                          "<joint name=\"j1\" type=\"revolute\"><parent link=\"r\"/><child link=\"a\"/>" + big + "</joint>" +
                          "<joint name=\"j2\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/>" + big + "</joint>");
  EXPECT_REFUSED(RobotModel::from_urdf_string(xml, "r", "b"), "beyond the bound |x| <= 1000 m");
  const std::string limits = robot(links({"r", "a"}) +
                                   joint("j1", "r", "a", "<axis xyz=\"0 0 1\"/><limit lower=\"-1e308\" upper=\"1\" effort=\"10\" velocity=\"1\"/>"));
  EXPECT_REFUSED(RobotModel::from_urdf_string(limits, "r", "a"), "position limits");
}

TEST(SplineHardening, LimitRatiosChecksItsArgumentsInTheCore) {  // read out of range for C++ callers
  const auto traj = spline::JointTrajectory::time_parameterize(Eigen::MatrixXd::Random(4, 3), Eigen::VectorXd::Ones(3),
                                                               Eigen::VectorXd::Ones(3));
  double rv, ra;
  EXPECT_REFUSED(traj.limit_ratios(Eigen::VectorXd::Ones(2), Eigen::VectorXd::Ones(3), &rv, &ra),
                 "expected velocity_limits with 3 values, got 2");
  EXPECT_REFUSED(traj.limit_ratios(Eigen::VectorXd::Ones(3), Eigen::VectorXd::Zero(3), &rv, &ra),
                 "acceleration_limits must be > 0");
  traj.limit_ratios(Eigen::VectorXd::Ones(3), Eigen::VectorXd::Ones(3), &rv, &ra);
  EXPECT_NEAR(std::max(rv, std::sqrt(ra)), 1.0, 1e-6);
}

}  // namespace
}  // namespace d2f
