// Cameras (issue 4 acceptance): plane depth, back-projection onto true surfaces, segmentation,
// texture for corner tracking, determinism and speed-independent sanity.
#include <d2f/sim/world.hpp>

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cstring>

#include "sim/sim_support.hpp"

namespace d2f::sim {
namespace {

// Back-projects pixel (u, v) with depth z to the world: p = T_world_cam · z K⁻¹ [u, v, 1].
Eigen::Vector3d backproject(const Camera& c, const Pose& T_world_robot, int u, int v, double z) {
  const Eigen::Vector3d ray = c.K.inverse() * Eigen::Vector3d(u, v, 1.0);
  const Eigen::Vector4d pc(ray.x() * z, ray.y() * z, z, 1.0);
  return (T_world_robot * c.T_robot_cam * pc).head<3>();
}

// Distance from a point (in a box's frame) to the box surface.
double box_surface_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& half) {
  const Eigen::Vector3d q = p.cwiseAbs() - half;
  const double outside = q.cwiseMax(0.0).norm();
  const double inside = std::min(q.maxCoeff(), 0.0);
  return std::abs(outside + inside);
}

constexpr const char* kPlaneScene = R"(
name: plane
bodies:
  - name: floor
    static: true
    shapes: [{type: box, size: [20, 20, 0.1], pose: {xyz: [0, 0, -0.05]}}]
  - name: ball
    mass: 0.1
    shapes: [{type: sphere, radius: 0.05}]
    pose: {xyz: [0.1, 0.0, 0.05]}
  - name: can
    mass: 0.1
    shapes: [{type: cylinder, radius: 0.04, length: 0.12}]
    pose: {xyz: [-0.12, 0.05, 0.06]}
cameras:
  - {name: down, width: 320, height: 240, K: [[300, 0, 159.5], [0, 300, 119.5], [0, 0, 1]], look_at: {eye: [0, 0, 0.8], target: [0, 0, 0], up: [1, 0, 0]}}
  - {name: oblique, width: 320, height: 240, fov_y: 0.9, look_at: {eye: [0.7, -0.4, 0.5], target: [0, 0, 0.03]}}
)";

TEST(SimRender, DepthOfAPlaneMatchesToASubmillimetre) {
  World w = World::from_scene(parse_scene(kPlaneScene), 0);
  for (const Camera& c : w.cameras()) {
    const RgbdImage img = w.render(c);
    ASSERT_EQ(img.width, c.width);
    ASSERT_EQ(img.depth.size(), static_cast<std::size_t>(c.width * c.height));
    const int floor = w.segmentation_id("floor");
    // World z of the camera point z·ray is r3·(z ray) + t_z; the plane z = 0 gives z = −t_z / (r3·ray).
    const Eigen::Vector3d r3 = c.T_robot_cam.block<1, 3>(2, 0).transpose();
    const double tz = c.T_robot_cam(2, 3);
    int checked = 0;
    double worst = 0;
    for (int v = 0; v < c.height; ++v)
      for (int u = 0; u < c.width; ++u) {
        const std::size_t i = static_cast<std::size_t>(v) * c.width + u;
        if (img.seg[i] != floor) continue;
        const Eigen::Vector3d ray = c.K.inverse() * Eigen::Vector3d(u, v, 1.0);
        const double z = -tz / r3.dot(ray);
        worst = std::max(worst, std::abs(img.depth[i] - z));
        ++checked;
      }
    EXPECT_GT(checked, c.width * c.height / 2) << c.name;
    EXPECT_LT(worst, 1e-3) << c.name;
  }
  // Straight down from 0.8 m: every floor pixel at 0.8 m.
  const RgbdImage down = w.render(w.cameras()[0]);
  EXPECT_NEAR(down.depth[5], 0.8f, 1e-4);
}

TEST(SimRender, BackProjectedPointsLieOnTheTrueSurfaces) {
  World w = World::from_scene(parse_scene(kPlaneScene), 0);
  const Eigen::Vector3d ball = w.body_pose("ball").block<3, 1>(0, 3);
  const Pose can = w.body_pose("can");
  for (const Camera& c : w.cameras()) {
    const RgbdImage img = w.render(c);
    int n_ball = 0, n_can = 0;
    for (int v = 0; v < c.height; ++v)
      for (int u = 0; u < c.width; ++u) {
        const std::size_t i = static_cast<std::size_t>(v) * c.width + u;
        if (img.depth[i] == 0) continue;
        const Eigen::Vector3d p = backproject(c, Pose::Identity(), u, v, img.depth[i]);
        if (img.seg[i] == w.segmentation_id("ball")) {
          EXPECT_NEAR((p - ball).norm(), 0.05, 2e-3);
          ++n_ball;
        } else if (img.seg[i] == w.segmentation_id("can")) {
          const Eigen::Vector3d q = can.inverse().block<3, 4>(0, 0) * p.homogeneous();
          const double radial = std::hypot(q.x(), q.y()) - 0.04, axial = std::abs(q.z()) - 0.06;
          EXPECT_LT(std::min(std::abs(radial), std::abs(axial)), 2e-3);
          EXPECT_LT(std::max(radial, axial), 2e-3);
          ++n_can;
        } else {
          EXPECT_NEAR(p.z(), 0.0, 1e-3);  // the floor
        }
      }
    EXPECT_GT(n_ball, 100) << c.name;
    EXPECT_GT(n_can, 100) << c.name;
  }
}

TEST(SimRender, SegmentationMatchesTheBodiesOfPushT) {
  World w = test::load_world("push_t", 5);
  const Camera& c = w.cameras()[w.camera_index("front")];
  const RgbdImage img = w.render(c);
  const Pose T = w.body_pose("tblock");
  const Pose Ti = T.inverse();
  const int tid = w.segmentation_id("tblock"), pid = w.segmentation_id("platform");
  EXPECT_EQ(w.segmentation_labels()[tid], "tblock");
  int n_t = 0, n_p = 0;
  for (int v = 0; v < c.height; ++v)
    for (int u = 0; u < c.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * c.width + u;
      if (img.depth[i] == 0) {
        EXPECT_EQ(img.seg[i], 0);
        continue;
      }
      const Eigen::Vector3d p = backproject(c, Pose::Identity(), u, v, img.depth[i]);
      const Eigen::Vector3d q = (Ti * p.homogeneous()).head<3>();
      const double d = std::min(box_surface_distance(q - Eigen::Vector3d(0.025, 0, 0.015), Eigen::Vector3d(0.025, 0.1, 0.015)),
                                box_surface_distance(q - Eigen::Vector3d(-0.075, 0, 0.015), Eigen::Vector3d(0.075, 0.025, 0.015)));
      if (img.seg[i] == tid) {
        EXPECT_LT(d, 2e-3);
        ++n_t;
      } else if (img.seg[i] == pid) {
        EXPECT_LT(std::abs(p.z() - 0.02) * (std::abs(p.x() - 0.55) < 0.24 && std::abs(p.y()) < 0.24), 1e-3);
        ++n_p;
      }
    }
  EXPECT_GT(n_t, 1500);
  EXPECT_GT(n_p, 20000);
}

// Shi–Tomasi corners (minimum eigenvalue of the 5×5 structure tensor, 5 % of the strongest,
// 5-pixel non-maximum suppression) inside a mask: what cv::goodFeaturesToTrack would count.
int count_corners(const RgbdImage& img, const std::vector<bool>& mask) {
  const int W = img.width, H = img.height;
  std::vector<float> g(W * H), gx(W * H, 0), gy(W * H, 0), score(W * H, 0);
  for (int i = 0; i < W * H; ++i) g[i] = 0.299f * img.rgb[3 * i] + 0.587f * img.rgb[3 * i + 1] + 0.114f * img.rgb[3 * i + 2];
  for (int y = 1; y < H - 1; ++y)
    for (int x = 1; x < W - 1; ++x) {
      auto G = [&](int dx, int dy) { return g[(y + dy) * W + x + dx]; };
      gx[y * W + x] = (G(1, -1) + 2 * G(1, 0) + G(1, 1)) - (G(-1, -1) + 2 * G(-1, 0) + G(-1, 1));
      gy[y * W + x] = (G(-1, 1) + 2 * G(0, 1) + G(1, 1)) - (G(-1, -1) + 2 * G(0, -1) + G(1, -1));
    }
  float best = 0;
  for (int y = 3; y < H - 3; ++y)
    for (int x = 3; x < W - 3; ++x) {
      double a = 0, b = 0, c = 0;
      for (int dy = -2; dy <= 2; ++dy)
        for (int dx = -2; dx <= 2; ++dx) {
          const int i = (y + dy) * W + x + dx;
          a += gx[i] * gx[i];
          b += gx[i] * gy[i];
          c += gy[i] * gy[i];
        }
      score[y * W + x] = static_cast<float>(0.5 * (a + c) - std::sqrt(0.25 * (a - c) * (a - c) + b * b));
      if (mask[y * W + x]) best = std::max(best, score[y * W + x]);
    }
  int n = 0;
  for (int y = 5; y < H - 5; ++y)
    for (int x = 5; x < W - 5; ++x) {
      const float s = score[y * W + x];
      if (!mask[y * W + x] || s < 0.05f * best) continue;
      bool peak = true;
      for (int dy = -5; dy <= 5 && peak; ++dy)
        for (int dx = -5; dx <= 5 && peak; ++dx)
          if ((dx || dy) && score[(y + dy) * W + x + dx] >= s) peak = false;
      n += peak;
    }
  return n;
}

TEST(SimRender, TheTBlockHasEnoughTextureForCornerTracking) {
  World w = test::load_world("push_t", 5);
  for (const char* cam : {"front", "top"}) {
    const RgbdImage img = w.render(w.cameras()[w.camera_index(cam)]);
    std::vector<bool> mask(img.seg.size());
    const int tid = w.segmentation_id("tblock");
    for (std::size_t i = 0; i < mask.size(); ++i) mask[i] = img.seg[i] == tid;
    const int corners = count_corners(img, mask);
    EXPECT_GE(corners, 50) << cam;
    RecordProperty(std::string("corners_") + cam, corners);
  }
}

TEST(SimRender, ImagesAreDeterministicAndFollowTheScene) {
  World a = test::load_world("bread_in_bowl", 4), b = test::load_world("bread_in_bowl", 4);
  a.step(30);
  b.step(30);
  const RgbdImage ia = a.render(a.cameras()[0]), ib = b.render(b.cameras()[0]);
  EXPECT_EQ(ia.rgb, ib.rgb);
  EXPECT_EQ(0, std::memcmp(ia.depth.data(), ib.depth.data(), ia.depth.size() * sizeof(float)));
  EXPECT_EQ(ia.seg, ib.seg);
  // Rendering into a buffer gives the same image; a different seed gives a different one.
  RgbdImage reuse;
  a.render(a.cameras()[0], reuse);
  a.render(a.cameras()[0], reuse);
  EXPECT_EQ(reuse.rgb, ia.rgb);
  World c = test::load_world("bread_in_bowl", 5);
  EXPECT_NE(c.render(c.cameras()[0]).rgb, ia.rgb);
  // The robot, the bread and the bowl are all in view.
  for (const std::string& label : {std::string("bread"), std::string("bowl"), std::string("table")}) {
    const int id = a.segmentation_id(label);
    EXPECT_GT(std::count(ia.seg.begin(), ia.seg.end(), id), 200) << label;
  }
}

TEST(SimRender, BadCamerasAreRejected) {
  World w = World::from_scene(parse_scene(kPlaneScene), 0);
  Camera c = w.cameras()[0];
  c.width = 0;
  EXPECT_THROW(w.render(c), std::invalid_argument);
  c = w.cameras()[0];
  c.K(0, 0) = std::nan("");
  EXPECT_THROW(w.render(c), std::invalid_argument);
  c = w.cameras()[0];
  c.T_robot_cam(0, 0) = 2.0;
  EXPECT_THROW(w.render(c), std::invalid_argument);
  EXPECT_THROW(w.camera_index("nope"), std::invalid_argument);
}

}  // namespace
}  // namespace d2f::sim
