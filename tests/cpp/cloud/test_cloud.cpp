// Point-cloud processing and grasp candidates, on clouds with known geometry.
#include <d2f/cloud/grasp.hpp>
#include <d2f/cloud/points.hpp>

#include <gtest/gtest.h>

#include <Eigen/LU>

#include <cmath>
#include <random>
#include <set>
#include <tuple>

namespace d2f {
namespace {

using cloud::Points;

Points random_cube(int n, double side, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, side);
  Points p(n, 3);
  for (int i = 0; i < p.size(); ++i) p(i) = u(rng);
  return p;
}

std::tuple<long, long, long> voxel_of(const Points& p, int i, double v) {
  return {static_cast<long>(std::floor(p(i, 0) / v)), static_cast<long>(std::floor(p(i, 1) / v)),
          static_cast<long>(std::floor(p(i, 2) / v))};
}

TEST(Cloud, VoxelDownsampleKeepsOneRandomPointPerOccupiedCube) {
  const Points p = random_cube(5000, 0.1, 1);
  const double v = 0.015;  // paper: 1.5 cm
  const auto kept = cloud::voxel_downsample(p, v, 7);
  std::set<std::tuple<long, long, long>> occupied, seen;
  for (int i = 0; i < p.rows(); ++i) occupied.insert(voxel_of(p, i, v));
  for (int i : kept) EXPECT_TRUE(seen.insert(voxel_of(p, i, v)).second) << "two points kept in one voxel";
  EXPECT_EQ(seen, occupied);
  EXPECT_EQ(kept, cloud::voxel_downsample(p, v, 7));  // seeded: deterministic
  EXPECT_NE(kept, cloud::voxel_downsample(p, v, 8));  // random pick, not a fixed rule
  EXPECT_THROW(cloud::voxel_downsample(p, 0.0, 0), std::invalid_argument);
}

TEST(Cloud, CropAndKnn) {
  const Points p = random_cube(800, 1.0, 2);
  const auto in = cloud::crop_box(p, Eigen::Vector3d(0.2, 0.2, 0.2), Eigen::Vector3d(0.5, 0.6, 0.9));
  int expected = 0;
  for (int i = 0; i < p.rows(); ++i) {
    expected += p(i, 0) >= 0.2 && p(i, 0) <= 0.5 && p(i, 1) >= 0.2 && p(i, 1) <= 0.6 && p(i, 2) >= 0.2 && p(i, 2) <= 0.9;
  }
  EXPECT_EQ(static_cast<int>(in.size()), expected);
  const Points q = random_cube(50, 1.0, 3);
  Eigen::MatrixXi idx;
  Eigen::MatrixXd dist;
  cloud::knn(p, q, 5, idx, dist);
  for (int k = 0; k < q.rows(); ++k) {  // brute force
    std::vector<std::pair<double, int>> all;
    for (int i = 0; i < p.rows(); ++i) all.emplace_back((p.row(i) - q.row(k)).norm(), i);
    std::sort(all.begin(), all.end());
    for (int j = 0; j < 5; ++j) {
      EXPECT_EQ(idx(k, j), all[j].second);
      EXPECT_NEAR(dist(k, j), all[j].first, 1e-12);
    }
  }
  EXPECT_THROW(cloud::knn(p, q, 0, idx, dist), std::invalid_argument);
}

TEST(Cloud, OutliersAreRemoved) {
  Points p = random_cube(1000, 0.1, 4);
  p.row(10) << 5.0, 5.0, 5.0;
  p.row(20) << -3.0, 0.0, 1.0;
  const auto kept = cloud::remove_outliers(p, 10, 2.0);
  EXPECT_EQ(std::count(kept.begin(), kept.end(), 10), 0);
  EXPECT_EQ(std::count(kept.begin(), kept.end(), 20), 0);
  EXPECT_GT(kept.size(), 950u);
}

TEST(Cloud, NormalsOfAPlaneFaceTheViewpoint) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  Points p(400, 3);
  for (int i = 0; i < 400; ++i) p.row(i) << u(rng), u(rng), 0.3 + 0.5 * u(rng) * 0.0;
  const Points n = cloud::estimate_normals(p, 12, Eigen::Vector3d(0.3, 0.0, 1.0));
  for (int i = 0; i < 400; ++i) EXPECT_GT(n(i, 2), 0.999);
  const Points m = cloud::estimate_normals(p, 12, Eigen::Vector3d(0.0, 0.0, -1.0));
  for (int i = 0; i < 400; ++i) EXPECT_LT(m(i, 2), -0.999);
}

// Points on the visible faces (top, and the face towards the camera at -x) of a box on a table (z = 0).
Points box_surface(double sx, double sy, double sz, Eigen::Vector3d center, double step = 0.004) {
  std::vector<Eigen::Vector3d> pts;
  for (double x = -sx / 2; x <= sx / 2 + 1e-9; x += step)
    for (double y = -sy / 2; y <= sy / 2 + 1e-9; y += step) pts.emplace_back(center + Eigen::Vector3d(x, y, sz));
  for (double y = -sy / 2; y <= sy / 2 + 1e-9; y += step)
    for (double z = step; z < sz; z += step) pts.emplace_back(center + Eigen::Vector3d(-sx / 2, y, z));
  Points p(pts.size(), 3);
  for (size_t i = 0; i < pts.size(); ++i) p.row(i) = pts[i].transpose();
  return p;
}

TEST(Grasp, BoxOnATableGetsCollisionFreeGraspsAcrossItsNarrowSide) {
  const Eigen::Vector3d center(0.5, 0.0, 0.0), camera(0.0, 0.0, 0.6);
  const Points p = box_surface(0.12, 0.05, 0.06, center);
  const Points n = cloud::estimate_normals(p, 12, camera);
  cloud::GraspOptions o;
  o.table_height = 0.0;
  const auto grasps = cloud::grasp_candidates(p, n, camera, Points(0, 3), o);
  int top_down = 0, camera_view = 0;
  for (const auto& g : grasps) {
    const Eigen::Vector3d y = g.pose.block<3, 1>(0, 1), z = g.pose.block<3, 1>(0, 2), c = g.pose.block<3, 1>(0, 3);
    EXPECT_NEAR((g.pose.block<3, 3>(0, 0).determinant()), 1.0, 1e-9);
    EXPECT_LE(g.width, o.max_width);
    EXPECT_GE(g.width, 0.05);                      // at least the box's narrow side
    EXPECT_GT(std::abs(y.y()), std::cos(35.0 * M_PI / 180)) << "closing across the 5 cm side, not the 12 cm one";
    EXPECT_LT(std::abs(c.x() - center.x()), 0.07);  // on the box
    EXPECT_GT(c.z(), 0.0);
    if (g.view == cloud::GraspView::kTopDown) {
      ++top_down;
      EXPECT_LT(z.z(), -0.99);
    } else {
      ++camera_view;
    }
  }
  EXPECT_GT(top_down, 5);
  EXPECT_GT(camera_view, 0);
  EXPECT_LE(top_down, o.per_view);
  EXPECT_LE(camera_view, o.per_view);
}

TEST(Grasp, TooWideObjectHasNoGrasp) {
  const Eigen::Vector3d camera(0.0, 0.0, 0.8);
  const Points p = box_surface(0.15, 0.15, 0.05, Eigen::Vector3d(0.5, 0.0, 0.0));
  const Points n = cloud::estimate_normals(p, 12, camera);
  cloud::GraspOptions o;
  o.table_height = 0.0;
  EXPECT_TRUE(cloud::grasp_candidates(p, n, camera, Points(0, 3), o).empty());
}

TEST(Grasp, HandleInFrontOfABodyIsGraspedWithoutTouchingTheBody) {
  // A horizontal bar (the handle, 1.6 cm thick) 5 cm in front of a large wall (the oven's front).
  const Eigen::Vector3d camera(0.0, 0.0, 0.5);
  std::vector<Eigen::Vector3d> bar, wall;
  for (double y = -0.08; y <= 0.08; y += 0.004)
    for (double a = 0; a < 2 * M_PI; a += M_PI / 8)
      bar.emplace_back(0.45 + 0.008 * std::cos(a), y, 0.25 + 0.008 * std::sin(a));
  for (double y = -0.2; y <= 0.2; y += 0.01)
    for (double z = 0.02; z <= 0.4; z += 0.01) wall.emplace_back(0.50, y, z);
  Points p(bar.size(), 3), w(wall.size(), 3);
  for (size_t i = 0; i < bar.size(); ++i) p.row(i) = bar[i].transpose();
  for (size_t i = 0; i < wall.size(); ++i) w.row(i) = wall[i].transpose();
  const Points n = cloud::estimate_normals(p, 10, camera);
  cloud::GraspOptions o;
  o.table_height = 0.0;
  o.solid_below_surface = false;  // a handle: free space beneath it
  const auto grasps = cloud::grasp_candidates(p, n, camera, w, o);
  ASSERT_FALSE(grasps.empty());
  for (const auto& g : grasps) {
    const Eigen::Vector3d c = g.pose.block<3, 1>(0, 3);
    // The TCP sits 1.5 cm past the surface it approached: within radius + depth of the bar axis.
    EXPECT_LT(std::hypot(c.x() - 0.45, c.z() - 0.25), 0.008 + 0.015 + 0.0025) << "on the bar";
    EXPECT_LE(g.width, o.max_width);
    // Independently of the planner's own check: no corner of the fingers reaches the wall.
    for (double sy : {-1.0, 1.0}) {
      for (int k = 0; k < 8; ++k) {
        const Eigen::Vector3d corner((k & 1) ? 0.01 : -0.01, sy * (g.width / 2 + ((k & 2) ? o.finger_thickness : 0.0)),
                                     (k & 4) ? 0.0074 : 0.0074 - o.finger_length);
        EXPECT_LT((g.pose.block<3, 3>(0, 0) * corner + c).x(), 0.50);
      }
    }
  }
}

TEST(Grasp, RejectsBadInput) {
  const Points p = box_surface(0.05, 0.05, 0.05, Eigen::Vector3d(0.5, 0, 0));
  EXPECT_THROW(cloud::grasp_candidates(p, p.topRows(3), Eigen::Vector3d::Zero(), Points(0, 3), {}), std::invalid_argument);
  EXPECT_THROW(cloud::grasp_candidates(Points(0, 3), Points(0, 3), Eigen::Vector3d::Zero(), Points(0, 3), {}),
               std::invalid_argument);
}

}  // namespace
}  // namespace d2f
