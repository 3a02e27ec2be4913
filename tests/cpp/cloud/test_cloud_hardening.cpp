// Issue 14 reproducers for the cloud functions: coordinates beyond float's range aborted the process
// (a FLANN assertion) and gave wrong neighbours beyond ~1e19; crop_box took NaN and inverted boxes;
// voxel_downsample merged points 2^21 voxels apart; a hand size of 0 gave NaN scores; a far point
// made the grasp height map left-shift a negative int64.
#include <d2f/cloud/grasp.hpp>
#include <d2f/cloud/plane.hpp>
#include <d2f/cloud/points.hpp>

#include <gtest/gtest.h>

#include "cloud/cloud_support.hpp"
#include "expect_refused.hpp"

#include <cmath>
#include <limits>
#include <random>
#include <string>

namespace d2f {
namespace {

using cloud::Points;
using test::box_surface;

Points cube(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 0.1);
  Points p(n, 3);
  for (int i = 0; i < p.size(); ++i) p(i) = u(rng);
  return p;
}

TEST(CloudHardening, CoordinatesBeyondTheBoundAreRefusedByEveryPclEntry) {
  for (const double far : {1e7, 1e19, 1e39, 1.7e308}) {
    Points p = cube(40, 1);
    p(7, 1) = far;
    Eigen::MatrixXi idx;
    Eigen::MatrixXd dist;
    EXPECT_REFUSED(cloud::knn(p, cube(3, 2), 2, idx, dist), "beyond the bound |x| <= 1e+06 m");
    EXPECT_REFUSED(cloud::knn(cube(40, 1), p, 2, idx, dist), "queries: entry 22");
    EXPECT_REFUSED(cloud::estimate_normals(p, 8, Eigen::Vector3d::Zero()), "points: entry 22");
    EXPECT_REFUSED(cloud::estimate_normals(cube(40, 1), 8, Eigen::Vector3d(0, 0, -far)), "viewpoint");
    EXPECT_REFUSED(cloud::remove_outliers(p, 8, 2.0), "beyond the bound");
    EXPECT_REFUSED(cloud::fit_plane(p, 0.01, 100, 0), "beyond the bound");
    EXPECT_REFUSED(cloud::voxel_downsample(p, 0.01, 0), "beyond the bound");
    const Points n = Points::Constant(40, 3, 0.0);
    EXPECT_REFUSED(cloud::grasp_candidates(p, n, Eigen::Vector3d(0, 0, 1), Points(0, 3), cloud::GraspOptions{}),
                   "beyond the bound");
    EXPECT_REFUSED(cloud::grasp_candidates(cube(40, 1), n, Eigen::Vector3d(0, 0, 1), p, cloud::GraspOptions{}),
                   "obstacles");
  }
  // At the bound, neighbours are still exact: two clusters 2 m apart at x = -1e6 + 1 and 1e6 - 1.
  Points p(4, 3);
  p << -999999.0, 0, 0, -999999.0, 0.5, 0, 999999.0, 0, 0, 999999.0, 0.5, 0;
  Eigen::MatrixXi idx;
  Eigen::MatrixXd dist;
  cloud::knn(p, Points(p.row(2)), 2, idx, dist);
  EXPECT_EQ(idx(0, 0), 2);
  EXPECT_EQ(idx(0, 1), 3);
  EXPECT_NEAR(dist(0, 1), 0.5, 1e-9);
}

TEST(CloudHardening, CropBoxRefusesNanAndInvertedBoxes) {
  const Points p = cube(20, 3);
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  EXPECT_REFUSED(cloud::crop_box(p, Eigen::Vector3d(nan, 0, 0), Eigen::Vector3d::Ones()), "must not be NaN");
  EXPECT_REFUSED(cloud::crop_box(p, Eigen::Vector3d::Zero(), Eigen::Vector3d(1, nan, 1)), "must not be NaN");
  EXPECT_REFUSED(cloud::crop_box(p, Eigen::Vector3d(0, 0.5, 0), Eigen::Vector3d(1, 0.4, 1)), "inverted on axis 1");
  Points q = p;
  q(3, 2) = nan;
  EXPECT_REFUSED(cloud::crop_box(q, Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones()), "points must be finite");
  // Open sides (±inf) stay allowed.
  EXPECT_EQ(cloud::crop_box(p, Eigen::Vector3d::Constant(-inf), Eigen::Vector3d::Constant(inf)).size(), 20u);
}

TEST(CloudHardening, VoxelDownsampleKeepsPointsTwoToThe21VoxelsApart) {
  const double v = 0.01;
  Points p(3, 3);
  p << 0.005, 0.005, 0.005, 0.005 + v * (1 << 21), 0.005, 0.005, 0.005, 0.005, 0.005 - v * (1 << 21);
  EXPECT_EQ(cloud::voxel_downsample(p, v, 0).size(), 3u);  // was 1: the keys kept 21 bits per axis
  // A voxel so small that indices overflow int64 is refused, not cast (undefined behaviour).
  EXPECT_REFUSED(cloud::voxel_downsample(cube(10, 4), 1e-300, 0), "too small");
  EXPECT_EQ(cloud::voxel_downsample(cube(10, 4), 1e-12, 0).size(), 10u);
}

TEST(CloudHardening, HandSizesMustBePositiveAndFinite) {
  const Eigen::Vector3d camera(0.0, 0.0, 0.6);
  const Points p = box_surface(0.12, 0.05, 0.06, Eigen::Vector3d(0.5, 0.0, 0.0));
  const Points n = cloud::estimate_normals(p, 12, camera);
  double cloud::GraspOptions::*sizes[] = {&cloud::GraspOptions::finger_breadth, &cloud::GraspOptions::finger_thickness,
                                          &cloud::GraspOptions::finger_length,  &cloud::GraspOptions::palm_depth,
                                          &cloud::GraspOptions::palm_width,     &cloud::GraspOptions::palm_breadth,
                                          &cloud::GraspOptions::max_width,      &cloud::GraspOptions::friction_cone};
  for (auto size : sizes) {
    for (const double bad : {0.0, -0.01, std::numeric_limits<double>::infinity(), std::nan("")}) {
      cloud::GraspOptions o;
      o.table_height = 0.0;
      o.*size = bad;
      EXPECT_REFUSED(cloud::grasp_candidates(p, n, camera, Points(0, 3), o), "must be finite and > 0");
    }
  }
  for (const double bad : {-0.001, std::numeric_limits<double>::infinity(), std::nan("")}) {
    cloud::GraspOptions o;
    o.table_height = 0.0;
    o.palm_reach = bad;
    EXPECT_REFUSED(cloud::grasp_candidates(p, n, camera, Points(0, 3), o), "palm_reach must be finite and >= 0");
  }
  cloud::GraspOptions o;
  o.table_height = std::nan("");
  EXPECT_REFUSED(cloud::grasp_candidates(p, n, camera, Points(0, 3), o), "table_height");
  o = cloud::GraspOptions{};
  o.table_height = 0.0;
  const auto grasps = cloud::grasp_candidates(p, n, camera, Points(0, 3), o);
  ASSERT_FALSE(grasps.empty());
  for (const auto& g : grasps) EXPECT_TRUE(std::isfinite(g.score) && g.pose.allFinite());
}

TEST(CloudHardening, GraspsOfAnObjectAtNegativeCoordinatesLieOnIt) {
  // The height map packs negative cell indices (once a negative int64 shifted left: UB in C++17); the
  // voxel shell kept 21 bits per axis, so cells 2^21 apart aliased. The same box far in the negative
  // quadrant, with either model of its volume, gets grasps on the box.
  const Eigen::Vector3d center(0.5 - 6000.0, -7000.0, 0.0), camera(-6000.5, -7000.0, 0.6);
  const Points p = box_surface(0.12, 0.05, 0.06, center);
  const Points n = cloud::estimate_normals(p, 12, camera);
  for (const bool solid : {true, false}) {
    cloud::GraspOptions o;
    o.table_height = 0.0;
    o.solid_below_surface = solid;
    const auto grasps = cloud::grasp_candidates(p, n, camera, Points(0, 3), o);
    ASSERT_FALSE(grasps.empty()) << solid;
    for (const auto& g : grasps) {
      EXPECT_TRUE(std::isfinite(g.score) && g.pose.allFinite());
      EXPECT_LT((g.pose.block<3, 1>(0, 3) - center).head<2>().norm(), 0.08);
    }
  }
}

}  // namespace
}  // namespace d2f
