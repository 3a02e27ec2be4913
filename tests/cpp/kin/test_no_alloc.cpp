// FK, Jacobian, FK+Jacobian and manipulability do not touch the heap after construction
// (docs/style.rst 6). A counting global operator new proves it, and Eigen's EIGEN_RUNTIME_NO_MALLOC check
// (live in this build: no_malloc.hpp) sees the allocations Eigen makes through malloc.
#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "no_malloc.hpp"
#include "test_support.hpp"

namespace d2f {
namespace {

TEST(NoAlloc, CounterSeesAllocations) {
  const long before = g_allocations, mallocs_before = g_mallocs;
  auto* v = new std::vector<double>(100);
  delete v;
  EXPECT_GE(g_allocations - before, 2);  // the counter works, so a zero below means something
  if (kMallocCounted) {
    EXPECT_GE(g_mallocs - mallocs_before, 2);
  }
  test::NoEigenMalloc scope;
  Eigen::MatrixXd m(6, 7);  // Eigen's malloc: invisible to the counter above, seen here
  m.setZero();
  EXPECT_EQ(scope.count(), 1);
  // ... and inside d2f_core: jacobian(q) returns a new 6×N matrix, allocated in robot_model.cpp.
  const kin::RobotModel robot = test::panda();
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
  const long in_test = scope.count();
  const kin::Jacobian j = robot.jacobian(q);
  EXPECT_EQ(scope.count() - in_test, 1);  // the Jacobian, allocated in the library
  EXPECT_EQ(j.cols(), 7);
}

TEST(NoAlloc, FkJacobianManipulability) {
  const kin::RobotModel m = test::panda();
  const int hand = m.link_index("panda_hand");
  Eigen::VectorXd q = (m.lower() + m.upper()) / 2;
  kin::Pose pose;
  kin::Jacobian jac(6, m.dof());
  double sink = 0.0;

  const long before = g_allocations, mallocs_before = g_mallocs;
  test::NoEigenMalloc no_eigen_malloc;
  for (int k = 0; k < 1000; ++k) {
    q[0] = -1.0 + 0.002 * k;
    pose = m.fk(q);
    sink += pose(0, 3);
    m.fk_link(q, hand, pose);
    sink += pose(1, 3);
    m.jacobian(q, jac);
    sink += jac(0, 0);
    m.fk_jacobian(q, pose, jac);
    sink += jac(5, 6) + pose(2, 3);
    sink += m.manipulability(q) + m.manipulability_translational(q);
  }
  EXPECT_EQ(g_allocations - before, 0);
  EXPECT_EQ(g_mallocs - mallocs_before, 0);  // every malloc, in any library
  EXPECT_EQ(no_eigen_malloc.count(), 0);
  EXPECT_TRUE(std::isfinite(sink));
}

// IK in a caller-owned RobotData with a sized IkResult: the seeded solve and its random restarts.
TEST(NoAlloc, IkWithRobotData) {
  const kin::RobotModel m = test::panda();
  kin::RobotData data(m);
  kin::IkResult out;
  out.q.resize(m.dof());
  Eigen::VectorXd q = (m.lower() + m.upper()) / 2, seed = q;
  kin::IkOptions options;
  options.max_restarts = 3;
  double sink = 0.0;
  int converged = 0;
  const long before = g_allocations, mallocs_before = g_mallocs;
  test::NoEigenMalloc no_eigen_malloc;
  for (int k = 0; k < 100; ++k) {
    q[1] = -0.5 + 0.01 * k;
    const kin::Pose target = m.fk(q);
    converged += m.ik(target, seed, options, data, out) == kin::IkStatus::kConverged;
    sink += out.q[0] + out.position_error;
  }
  EXPECT_EQ(g_allocations - before, 0);
  EXPECT_EQ(g_mallocs - mallocs_before, 0);
  EXPECT_EQ(no_eigen_malloc.count(), 0);
  EXPECT_GE(converged, 95);
  EXPECT_TRUE(std::isfinite(sink));
}

}  // namespace
}  // namespace d2f
