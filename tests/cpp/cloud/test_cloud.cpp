// Point-cloud processing and grasp candidates, on clouds with known geometry.
#include <d2f/cloud/grasp.hpp>
#include <d2f/cloud/plane.hpp>
#include <d2f/cloud/points.hpp>

#include <gtest/gtest.h>

#include "cloud/cloud_support.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <string>
#include <tuple>

namespace d2f {
namespace {

using cloud::Points;
using test::box_surface;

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

// A tilted plane normal·p + offset = 0 seen from 0.7 m: `inliers` points within ±noise [m] of it
// (uniform, so every one lies within any threshold above noise), then `outliers` points uniform in a
// box around it, shuffled in among them. `is_inlier` marks the plane's points.
struct PlaneScene {
  Points points;
  std::vector<bool> is_inlier;
  Eigen::Vector3d normal;
  double offset;
};

PlaneScene tilted_plane(int inliers, int outliers, double noise, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  PlaneScene s;
  s.normal = Eigen::Vector3d(0.25, -0.35, 1.0).normalized();  // about 23° from +z
  const Eigen::Vector3d on(0.05, -0.02, 0.7);
  s.offset = -s.normal.dot(on);
  const Eigen::Vector3d a = s.normal.unitOrthogonal(), b = s.normal.cross(a);
  std::vector<std::pair<Eigen::Vector3d, bool>> all;
  for (int i = 0; i < inliers; ++i) all.emplace_back(on + 0.3 * u(rng) * a + 0.3 * u(rng) * b + noise * u(rng) * s.normal, true);
  for (int i = 0; i < outliers; ++i) all.emplace_back(on + Eigen::Vector3d(0.4 * u(rng), 0.4 * u(rng), 0.4 * u(rng)), false);
  std::shuffle(all.begin(), all.end(), rng);
  s.points.resize(static_cast<Eigen::Index>(all.size()), 3);
  for (size_t i = 0; i < all.size(); ++i) {
    s.points.row(static_cast<Eigen::Index>(i)) = all[i].first.transpose();
    s.is_inlier.push_back(all[i].second);
  }
  return s;
}

double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

TEST(Plane, TiltedPlaneWithNoiseAndFortyPercentOutliers) {
  const double threshold = 0.005;
  const PlaneScene s = tilted_plane(600, 400, 0.0015, 11);
  const cloud::PlaneFit fit = cloud::fit_plane(s.points, threshold, 1000, 0);
  EXPECT_NEAR(fit.normal.norm(), 1.0, 1e-12);
  EXPECT_LT(angle_between(fit.normal, s.normal), 0.5 * M_PI / 180) << fit.normal.transpose();  // +z side: unflipped
  EXPECT_NEAR(fit.offset, s.offset, 0.001);
  EXPECT_TRUE(std::is_sorted(fit.inliers.begin(), fit.inliers.end()));
  const std::set<int> found(fit.inliers.begin(), fit.inliers.end());
  EXPECT_EQ(found.size(), fit.inliers.size());
  double sum = 0.0;
  for (int i = 0; i < s.points.rows(); ++i) {
    const double d = s.points.row(i).dot(fit.normal) + fit.offset;
    if (s.is_inlier[i]) EXPECT_EQ(found.count(i), 1u) << "true inlier " << i << " missed";
    // Exactly the points within the threshold of the returned plane (PCL decides in float: a rounding margin).
    if (std::abs(d) < threshold - 1e-6) EXPECT_EQ(found.count(i), 1u) << i;
    if (std::abs(d) > threshold + 1e-6) EXPECT_EQ(found.count(i), 0u) << i;
    if (found.count(i)) sum += d * d;
  }
  EXPECT_NEAR(fit.rms, std::sqrt(sum / static_cast<double>(found.size())), 1e-12);
  EXPECT_LT(fit.rms, 0.0015);
}

TEST(Plane, LeastSquaresRefitOnExactPointsIsExact) {
  const PlaneScene s = tilted_plane(300, 0, 0.0, 12);
  const cloud::PlaneFit fit = cloud::fit_plane(s.points, 0.001, 100, 3);
  EXPECT_EQ(fit.inliers.size(), 300u);
  EXPECT_LT(angle_between(fit.normal, s.normal), 1e-5);  // PCL refits in float
  EXPECT_NEAR(fit.offset, s.offset, 1e-6);
  EXPECT_LT(fit.rms, 1e-6);
}

TEST(Plane, AxisRejectsADominantWallAndFindsTheTable) {
  // A wall x = 0.5 (1500 points) and a smaller table z = 0.02 (500 points) that do not touch.
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Points p(2000, 3);
  for (int i = 0; i < 1500; ++i) p.row(i) << 0.5 + 0.001 * u(rng), 0.4 * u(rng), 0.45 + 0.35 * u(rng);
  for (int i = 1500; i < 2000; ++i) p.row(i) << 0.15 * u(rng), 0.3 * u(rng), 0.02 + 0.001 * u(rng);
  const double kMaxAngle = 15.0 * M_PI / 180;

  const cloud::PlaneFit wall = cloud::fit_plane(p, 0.005, 1000, 0);
  EXPECT_GT(std::abs(wall.normal.x()), std::cos(0.5 * M_PI / 180)) << "without an axis: the larger plane";
  EXPECT_EQ(wall.inliers.size(), 1500u);

  for (const double sign : {1.0, -1.0}) {
    const cloud::PlaneFit table = cloud::fit_plane(p, 0.005, 1000, 0, Eigen::Vector3d(0, 0, 2.0 * sign), kMaxAngle);
    EXPECT_GT(sign * table.normal.z(), std::cos(0.5 * M_PI / 180)) << "oriented along the axis";
    EXPECT_NEAR(sign * table.offset, -0.02, 0.001);
    ASSERT_EQ(table.inliers.size(), 500u);
    for (size_t k = 0; k < 500; ++k) EXPECT_EQ(table.inliers[k], static_cast<int>(1500 + k));
  }
  // A tilted axis still admits the table within its cone, and not outside it.
  const Eigen::Vector3d tilted(std::sin(10.0 * M_PI / 180), 0.0, std::cos(10.0 * M_PI / 180));
  EXPECT_EQ(cloud::fit_plane(p, 0.005, 1000, 0, tilted, kMaxAngle).inliers.size(), 500u);
  const cloud::PlaneFit none = cloud::fit_plane(p.topRows(1500), 0.005, 1000, 0, Eigen::Vector3d::UnitZ(), kMaxAngle);
  EXPECT_TRUE(none.inliers.empty()) << "a wall alone has no plane within 15° of +z";
  EXPECT_EQ(none.normal, Eigen::Vector3d::Zero());
  EXPECT_EQ(none.rms, 0.0);
}

TEST(Plane, OrientationWithoutAxisIsTowardsZThenX) {
  std::mt19937 rng(14);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Points floor(200, 3), wall(200, 3);
  for (int i = 0; i < 200; ++i) {
    floor.row(i) << 0.3 * u(rng), 0.3 * u(rng), -0.1;
    wall.row(i) << 0.2, 0.3 * u(rng), 0.3 * u(rng);
  }
  const cloud::PlaneFit f = cloud::fit_plane(floor, 0.002, 200, 0);
  EXPECT_GT(f.normal.z(), 0.999999);
  EXPECT_NEAR(f.offset, 0.1, 1e-6);
  const cloud::PlaneFit w = cloud::fit_plane(wall, 0.002, 200, 0);
  EXPECT_GT(w.normal.x(), 0.999999) << "a vertical plane's normal points to +x";
  EXPECT_NEAR(w.offset, -0.2, 1e-6);
}

TEST(Plane, SameSeedSameFitAndTheSeedReachesTheSampler) {
  const PlaneScene s = tilted_plane(500, 500, 0.0015, 15);
  const cloud::PlaneFit a = cloud::fit_plane(s.points, 0.005, 1000, 42), b = cloud::fit_plane(s.points, 0.005, 1000, 42);
  EXPECT_EQ(a.inliers, b.inliers);
  EXPECT_EQ(a.normal, b.normal);
  EXPECT_EQ(a.offset, b.offset);
  // One or two samples in a cube of scattered points: the plane depends on which points the seed drew.
  const Points cube = random_cube(1000, 0.5, 17);
  for (const int shift : {0, 40}) {  // the seed's low and high bits both count
    std::set<std::vector<int>> distinct;
    for (std::uint64_t k = 0; k < 16; ++k) {
      const auto first = cloud::fit_plane(cube, 0.005, 1, k << shift).inliers;
      EXPECT_EQ(first, cloud::fit_plane(cube, 0.005, 1, k << shift).inliers);
      distinct.insert(first);
    }
    EXPECT_GT(distinct.size(), 12u) << "shift " << shift;
  }
}

template <typename F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no std::invalid_argument)";
}

TEST(Plane, RejectsBadInput) {
  const PlaneScene s = tilted_plane(50, 0, 0.0, 16);
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  EXPECT_EQ(message_of([&] { cloud::fit_plane(s.points.topRows(2), 0.005, 10, 0); }),
            "expected points with at least 3 rows, got 2");
  Points bad = s.points;
  bad(4, 1) = std::nan("");
  EXPECT_EQ(message_of([&] { cloud::fit_plane(bad, 0.005, 10, 0); }), "points must be finite, but entry 13 is nan");
  EXPECT_EQ(message_of([&] { cloud::fit_plane(s.points, 0.0, 10, 0); }),
            "distance_threshold must be finite and > 0 [m], got 0");
  EXPECT_EQ(message_of([&] { cloud::fit_plane(s.points, -0.01, 10, 0); }),
            "distance_threshold must be finite and > 0 [m], got -0.01");
  EXPECT_THROW(cloud::fit_plane(s.points, std::nan(""), 10, 0), std::invalid_argument);
  EXPECT_EQ(message_of([&] { cloud::fit_plane(s.points, 0.005, 0, 0); }), "max_iterations must be >= 1, got 0");
  EXPECT_EQ(message_of([&] { cloud::fit_plane(s.points, 0.005, 10, 0, Eigen::Vector3d(0, std::nan(""), 1), 0.2); }),
            "axis must be finite, but entry 1 is nan");
  EXPECT_EQ(message_of([&] { cloud::fit_plane(s.points, 0.005, 10, 0, z, 0.0); }),
            "max_angle must be > 0 [rad] when an axis is given, got 0");
  EXPECT_EQ(message_of([&] { cloud::fit_plane(s.points, 0.005, 10, 0, z, 2.0); }),
            "max_angle must lie in [0, pi/2] [rad], got 2");
  EXPECT_THROW(cloud::fit_plane(s.points, 0.005, 10, 0, z, -0.1), std::invalid_argument);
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

// A horizontal bar along y (a handle, 1.6 cm thick) at x = 0.45, z = 0.25, sampled up to y_end, and
// `extra` (another body) beside it, as point clouds.
std::pair<Points, Points> bar_and(double y_end, const std::vector<Eigen::Vector3d>& extra) {
  std::vector<Eigen::Vector3d> bar;
  for (double y = -0.08; y <= y_end; y += 0.004)
    for (double a = 0; a < 2 * M_PI; a += M_PI / 8)
      bar.emplace_back(0.45 + 0.008 * std::cos(a), y, 0.25 + 0.008 * std::sin(a));
  Points p(bar.size(), 3), w(extra.size(), 3);
  for (size_t i = 0; i < bar.size(); ++i) p.row(i) = bar[i].transpose();
  for (size_t i = 0; i < extra.size(); ++i) w.row(i) = extra[i].transpose();
  return {p, w};
}

TEST(Grasp, HandleInFrontOfABodyIsGraspedWithoutTouchingTheBody) {
  // A horizontal bar (the handle, 1.6 cm thick) 5 cm in front of a large wall (the oven's front).
  const Eigen::Vector3d camera(0.0, 0.0, 0.5);
  std::vector<Eigen::Vector3d> wall;
  for (double y = -0.2; y <= 0.2; y += 0.01)
    for (double z = 0.02; z <= 0.4; z += 0.01) wall.emplace_back(0.50, y, z);
  const auto [p, w] = bar_and(0.08, wall);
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

TEST(Grasp, PalmCoversTheHandBodyBetweenTheFingerRoots) {
  // A bar (the oven's handle) with a strip beside it just above the fingers' roots of a top-down grasp
  // (the door's top edge under the palm). The URDF's hand collision box (hand frame z from -0.026 to
  // 0.066, TCP at 0.105) reaches 7.6 mm past the roots; with palm_reach = 0 (the default) the model
  // misses that band and keeps grasps whose real hand sits in the strip; with 0.0076 none does.
  const Eigen::Vector3d camera(0.0, 0.0, 0.5);
  std::vector<Eigen::Vector3d> strip;
  for (double x = 0.50; x < 0.54; x += 0.004)
    for (double y = -0.2; y < 0.2; y += 0.005) strip.emplace_back(x, y, 0.28);
  const auto bar = bar_and(0.0801, strip);  // named members, not a structured binding: the lambda captures w
  const Points& p = bar.first;
  const Points& w = bar.second;
  const Points n = cloud::estimate_normals(p, 10, camera);
  const auto in_urdf_hand = [&](const cloud::GraspCandidate& g) {
    int hits = 0;
    for (Eigen::Index i = 0; i < w.rows(); ++i) {
      const Eigen::Vector3d l = g.pose.block<3, 3>(0, 0).transpose() * (w.row(i).transpose() - g.pose.block<3, 1>(0, 3));
      hits += std::abs(l.x()) <= 0.032 && std::abs(l.y()) <= 0.1 && l.z() >= -0.131 && l.z() <= -0.039;
    }
    return hits;
  };
  cloud::GraspOptions o;
  o.table_height = 0.0;
  o.solid_below_surface = false;
  o.palm_reach = 0.0;
  int missed = 0;
  for (const auto& g : cloud::grasp_candidates(p, n, camera, w, o)) missed += in_urdf_hand(g) > 0;
  EXPECT_GT(missed, 0) << "the old palm model kept grasps inside the strip (the test can see the difference)";
  o.palm_reach = 0.0076;
  const auto grasps = cloud::grasp_candidates(p, n, camera, w, o);
  ASSERT_FALSE(grasps.empty());
  for (const auto& g : grasps) EXPECT_EQ(in_urdf_hand(g), 0) << "the hand's body in the strip";
  o.palm_reach = o.finger_length;
  EXPECT_THROW(cloud::grasp_candidates(p, n, camera, w, o), std::invalid_argument);
}

TEST(Grasp, RejectsBadInput) {
  const Points p = box_surface(0.05, 0.05, 0.05, Eigen::Vector3d(0.5, 0, 0));
  EXPECT_THROW(cloud::grasp_candidates(p, p.topRows(3), Eigen::Vector3d::Zero(), Points(0, 3), {}), std::invalid_argument);
  EXPECT_THROW(cloud::grasp_candidates(Points(0, 3), Points(0, 3), Eigen::Vector3d::Zero(), Points(0, 3), {}),
               std::invalid_argument);
}

}  // namespace
}  // namespace d2f
