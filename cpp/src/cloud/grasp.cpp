// Parallel-jaw grasp candidates from an object's (single-view) point cloud.
//
// For each view (the camera's, and straight down) and each seed point on a surface that faces the
// approach, the TCP is placed `depth` past the seed along the approach, and closing axes are tried in
// the plane perpendicular to it. The object's cross-section between the fingers (points in the
// finger slab) gives the contacts at its two extremes along the closing axis: the grasp is kept when
// that extent plus clearance fits the opening, the hand (fingers + palm boxes) hits no object point,
// obstacle point or the table, and does not enter the object's unseen volume — a single view sees
// only the surface, so the object is taken as solid below its observed surface (a 2.5D height map
// over the table, as for objects resting on it) — and it is scored by how antipodal the contact
// normals are.
#include <d2f/cloud/grasp.hpp>
#include <d2f/core/check.hpp>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <utility>

namespace d2f::cloud {
namespace {

struct Box {
  Eigen::Vector3d lo, hi;  // in the grasp frame
};

// The hand as three boxes in the grasp (TCP) frame for opening `width`.
std::array<Box, 3> hand_boxes(const GraspOptions& o, double width) {
  constexpr double kTip = 0.0074;  // Franka fingertips end 7.4 mm past the TCP
  const double z_finger_lo = kTip - o.finger_length, z_palm_lo = z_finger_lo - o.palm_depth;
  const double bx = o.finger_breadth / 2, h = width / 2;
  return {Box{{-bx, h, z_finger_lo}, {bx, h + o.finger_thickness, kTip}},
          Box{{-bx, -h - o.finger_thickness, z_finger_lo}, {bx, -h, kTip}},
          Box{{-o.palm_breadth / 2, -o.palm_width / 2, z_palm_lo},
              {o.palm_breadth / 2, o.palm_width / 2, z_finger_lo + o.palm_reach}}};
}

bool inside(const Box& b, const Eigen::Vector3d& l) {
  return (l.array() >= b.lo.array()).all() && (l.array() <= b.hi.array()).all();
}

int count_inside(const std::array<Box, 3>& boxes, const Eigen::Matrix3d& r, const Eigen::Vector3d& c,
                 const Eigen::Ref<const Points>& pts, int stop_after) {
  int n = 0;
  for (Eigen::Index i = 0; i < pts.rows(); ++i) {
    const Eigen::Vector3d l = r.transpose() * (pts.row(i).transpose() - c);
    for (const Box& b : boxes) {
      if (inside(b, l)) {
        if (++n > stop_after) return n;
        break;
      }
    }
  }
  return n;
}

bool above_table(const std::array<Box, 3>& boxes, const Eigen::Matrix3d& r, const Eigen::Vector3d& c, double z_min) {
  for (const Box& b : boxes) {
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d corner((k & 1) ? b.hi.x() : b.lo.x(), (k & 2) ? b.hi.y() : b.lo.y(),
                                   (k & 4) ? b.hi.z() : b.lo.z());
      if ((r * corner + c).z() < z_min) return false;
    }
  }
  return true;
}

// Max observed z of the object per (x, y) cell, each point splatted over a small disc so a sparse
// cloud leaves no holes: the object is solid between the table and it.
class HeightMap {
 public:
  HeightMap(const Eigen::Ref<const Points>& pts, double cell, double splat) : cell_(cell) {
    const int r = static_cast<int>(std::ceil(splat / cell));
    for (Eigen::Index i = 0; i < pts.rows(); ++i) {
      const std::int64_t cx = static_cast<std::int64_t>(std::floor(pts(i, 0) / cell_));
      const std::int64_t cy = static_cast<std::int64_t>(std::floor(pts(i, 1) / cell_));
      for (int dx = -r; dx <= r; ++dx)
        for (int dy = -r; dy <= r; ++dy) {
          if ((dx * dx + dy * dy) * cell * cell > splat * splat) continue;
          auto [it, fresh] = top_.try_emplace(pack(cx + dx, cy + dy), pts(i, 2));
          if (!fresh) it->second = std::max(it->second, pts(i, 2));
        }
    }
  }
  /// True when world point f lies inside the solid (below the surface of its cell, above the table).
  bool occupied(const Eigen::Vector3d& f, double table) const {
    const auto it = top_.find(pack(static_cast<std::int64_t>(std::floor(f.x() / cell_)),
                                   static_cast<std::int64_t>(std::floor(f.y() / cell_))));
    return it != top_.end() && f.z() < it->second && f.z() > table;
  }

 private:
  // Cell indices are bounded by kMaxCoordinate / cell (< 2^31), so 32 bits each hold them exactly;
  // shifted as unsigned (a left shift of a negative int64 is undefined in C++17).
  static std::uint64_t pack(std::int64_t x, std::int64_t y) {
    return (static_cast<std::uint64_t>(x) << 32) ^ (static_cast<std::uint64_t>(y) & 0xFFFFFFFFull);
  }
  double cell_;
  std::unordered_map<std::uint64_t, double> top_;
};

// The observed points as occupied voxels (each point splatted to its 3×3×3 neighbourhood): the
// object's shell, for parts whose inside and underside cannot be assumed solid.
class VoxelShell {
 public:
  VoxelShell(const Eigen::Ref<const Points>& pts, double cell) : cell_(cell) {
    for (Eigen::Index i = 0; i < pts.rows(); ++i) {
      const Eigen::Vector3d p = pts.row(i).transpose();
      const Cell c = cell_of(p);
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz) cells_.insert(pack(Cell{c.x + dx, c.y + dy, c.z + dz}));
    }
  }
  bool occupied(const Eigen::Vector3d& f) const { return cells_.count(pack(cell_of(f))) > 0; }

 private:
  struct Cell {
    std::int64_t x, y, z;
  };
  // Indices within ±2^31 (points within kMaxCoordinate, hand boxes within metres of them): 21 bits
  // each would alias cells 2^21 apart, so the key keeps 32 bits of x and y and hashes in z.
  Cell cell_of(const Eigen::Vector3d& f) const {
    return Cell{static_cast<std::int64_t>(std::floor(f.x() / cell_)), static_cast<std::int64_t>(std::floor(f.y() / cell_)),
                static_cast<std::int64_t>(std::floor(f.z() / cell_))};
  }
  static std::pair<std::uint64_t, std::int64_t> pack(const Cell& c) {
    return {(static_cast<std::uint64_t>(c.x) << 32) ^ (static_cast<std::uint64_t>(c.y) & 0xFFFFFFFFull), c.z};
  }
  struct PairHash {
    std::size_t operator()(const std::pair<std::uint64_t, std::int64_t>& k) const {
      return std::hash<std::uint64_t>()(k.first * 0x9E3779B97F4A7C15ull ^ static_cast<std::uint64_t>(k.second));
    }
  };
  double cell_;
  std::unordered_set<std::pair<std::uint64_t, std::int64_t>, PairHash> cells_;
};

bool enters_solid(const std::array<Box, 3>& boxes, const Eigen::Matrix3d& r, const Eigen::Vector3d& c,
                  const HeightMap& map, double table) {
  constexpr int kSteps[3] = {3, 3, 8};
  for (const Box& b : boxes) {
    for (int i = 0; i < kSteps[0]; ++i)
      for (int j = 0; j < kSteps[1]; ++j)
        for (int k = 0; k < kSteps[2]; ++k) {
          const Eigen::Vector3d f = b.lo + (b.hi - b.lo).cwiseProduct(
                                               Eigen::Vector3d(double(i) / (kSteps[0] - 1), double(j) / (kSteps[1] - 1),
                                                               double(k) / (kSteps[2] - 1)));
          if (map.occupied(r * f + c, table)) return true;
        }
  }
  return false;
}

int nearest(const Eigen::Ref<const Points>& pts, const Eigen::Vector3d& x) {
  Eigen::Index best;
  (pts.rowwise() - x.transpose()).rowwise().squaredNorm().minCoeff(&best);
  return static_cast<int>(best);
}

void validate(const Eigen::Ref<const Points>& points, const Eigen::Ref<const Points>& normals,
              const Eigen::Vector3d& camera, const Eigen::Ref<const Points>& obstacles, const GraspOptions& o) {
  if (points.rows() == 0) throw std::invalid_argument("grasp_candidates: the object cloud is empty");
  if (normals.rows() != points.rows()) {
    throw std::invalid_argument("grasp_candidates: " + std::to_string(normals.rows()) + " normals for " +
                                std::to_string(points.rows()) + " points");
  }
  check_points(points, "points");
  check_finite(normals, "normals");
  check_points(obstacles, "obstacles");
  check_points(camera.transpose(), "camera_position");
  if (o.per_view < 0 || o.seeds < 1 || o.collision_tolerance < 0) {
    throw std::invalid_argument("grasp_candidates: GraspOptions needs per_view >= 0, seeds >= 1, collision_tolerance >= 0");
  }
  // Every hand size and distance: finite, and > 0 (sizes) or >= 0 (margins). A hand size of 0 made
  // the contact slopes 0/0 and the scores NaN.
  const std::pair<const char*, double> positive[] = {
      {"max_width", o.max_width},         {"finger_length", o.finger_length}, {"finger_thickness", o.finger_thickness},
      {"finger_breadth", o.finger_breadth}, {"palm_depth", o.palm_depth},     {"palm_width", o.palm_width},
      {"palm_breadth", o.palm_breadth},   {"friction_cone", o.friction_cone}};
  for (const auto& [name, v] : positive) {
    if (!(v > 0.0) || !std::isfinite(v) || v > kMaxCoordinate) {
      throw std::invalid_argument(std::string("grasp_candidates: GraspOptions.") + name + " must be finite and > 0, got " +
                                  std::to_string(v));
    }
  }
  const std::pair<const char*, double> margins[] = {
      {"clearance", o.clearance}, {"table_clearance", o.table_clearance}, {"min_separation", o.min_separation},
      {"palm_reach", o.palm_reach}};
  for (const auto& [name, v] : margins) {
    if (!(v >= 0.0) || !std::isfinite(v) || v > kMaxCoordinate) {
      throw std::invalid_argument(std::string("grasp_candidates: GraspOptions.") + name + " must be finite and >= 0, got " +
                                  std::to_string(v));
    }
  }
  if (o.palm_reach >= o.finger_length) {
    throw std::invalid_argument("grasp_candidates: GraspOptions.palm_reach must be < finger_length, got " +
                                std::to_string(o.palm_reach));
  }
  if (!std::isfinite(o.table_height)) {
    throw std::invalid_argument("grasp_candidates: GraspOptions.table_height must be finite, got " + std::to_string(o.table_height));
  }
  if (o.friction_cone >= M_PI / 2) {
    throw std::invalid_argument("grasp_candidates: GraspOptions.friction_cone must lie in (0, pi/2), got " +
                                std::to_string(o.friction_cone));
  }
}

}  // namespace

std::vector<GraspCandidate> grasp_candidates(const Eigen::Ref<const Points>& points, const Eigen::Ref<const Points>& normals,
                                             const Eigen::Vector3d& camera_position,
                                             const Eigen::Ref<const Points>& obstacles, const GraspOptions& o) {
  validate(points, normals, camera_position, obstacles, o);
  const Eigen::Index n = points.rows();
  const Eigen::Vector3d centroid = points.colwise().mean().transpose();
  constexpr int kAxes = 12;      // closing axes tried per seed, over 180°
  constexpr double kDepth = 0.015;  // TCP this far past the seed surface along the approach [m]
  std::mt19937_64 rng(o.seed);
  std::vector<GraspCandidate> out;
  const HeightMap solid(points, 0.00125, 0.0025);
  const VoxelShell shell(points, 0.0025);

  for (const GraspView view : {GraspView::kCamera, GraspView::kTopDown}) {
    const Eigen::Vector3d view_dir =
        view == GraspView::kTopDown ? Eigen::Vector3d(0, 0, -1) : (centroid - camera_position).normalized();
    // Seeds: points on surfaces facing the approach (normal against it).
    std::vector<int> facing;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (normals.row(i).dot(view_dir) < -0.3) facing.push_back(static_cast<int>(i));
    }
    std::shuffle(facing.begin(), facing.end(), rng);
    if (static_cast<int>(facing.size()) > o.seeds) facing.resize(o.seeds);

    std::vector<GraspCandidate> found;
    for (const int s : facing) {
      const Eigen::Vector3d z = view_dir;
      const Eigen::Vector3d e1 = z.unitOrthogonal(), e2 = z.cross(e1);
      const Eigen::Vector3d tcp = points.row(s).transpose() + kDepth * z;
      for (int k = 0; k < kAxes; ++k) {
        const double phi = M_PI * k / kAxes;
        const Eigen::Vector3d y = std::cos(phi) * e1 + std::sin(phi) * e2;
        Eigen::Matrix3d r;
        r.col(0) = y.cross(z);
        r.col(1) = y;
        r.col(2) = z;
        // The solid's cross-section between the fingers: in 3 strips across the finger breadth and 8
        // depth bins along the finger length, the run of occupied space through the closing line. Its
        // ends are the contacts; how they shift across strips and with depth is the slope of the
        // contact surfaces, which must lie within the friction cone (antipodal contacts).
        constexpr int kStrips = 3, kBins = 8;
        constexpr double kStep = 0.001;
        const auto fingers = hand_boxes(o, 0.0);
        const double z_lo = fingers[0].lo.z(), z_hi = fingers[0].hi.z();
        auto occ = [&](double x, double yy, double zz) {
          const Eigen::Vector3d f = r * Eigen::Vector3d(x, yy, zz) + tcp;
          return o.solid_below_surface ? solid.occupied(f, o.table_height) : shell.occupied(f);
        };
        double lo[kStrips][kBins], hi[kStrips][kBins];
        bool used[kStrips][kBins];
        bool too_wide = false;
        int bins_used = 0;
        double y_min = 0.0, y_max = 0.0;
        for (int a = 0; a < kStrips && !too_wide; ++a) {
          const double x = (a - 1) * 0.4 * o.finger_breadth;
          for (int b = 0; b < kBins && !too_wide; ++b) {
            const double zz = z_lo + (b + 0.5) / kBins * (z_hi - z_lo);
            used[a][b] = occ(x, 0.0, zz);
            if (!used[a][b]) continue;
            double yl = 0.0, yh = 0.0;
            while (occ(x, yl - kStep, zz)) {
              yl -= kStep;
              if (-yl > o.max_width) break;
            }
            while (occ(x, yh + kStep, zz)) {
              yh += kStep;
              if (yh > o.max_width) break;
            }
            if (yh - yl + 2 * o.clearance > o.max_width) too_wide = true;
            lo[a][b] = yl, hi[a][b] = yh;
            y_min = std::min(y_min, yl), y_max = std::max(y_max, yh);
            ++bins_used;
          }
        }
        if (too_wide || bins_used < 3) continue;
        // Slope of a contact surface: across strips (per bin) and along depth (per strip), averaged.
        auto surface_angle = [&](double (*ext)[kBins]) {
          double sx = 0.0, sz = 0.0;
          int nx = 0, nz = 0;
          for (int b = 0; b < kBins; ++b) {
            if (used[0][b] && used[2][b]) sx += (ext[2][b] - ext[0][b]) / (0.8 * o.finger_breadth), ++nx;
          }
          const double dz = (z_hi - z_lo) / kBins;
          for (int a = 0; a < kStrips; ++a) {
            for (int b = 0; b + 1 < kBins; ++b) {
              if (used[a][b] && used[a][b + 1]) sz += (ext[a][b + 1] - ext[a][b]) / dz, ++nz;
            }
          }
          if (nx == 0) return M_PI / 2;  // touches at a single strip: a corner, not a face
          const double gx = sx / nx, gz = nz > 0 ? sz / nz : 0.0;
          return std::atan(std::sqrt(gx * gx + gz * gz));
        };
        const double angle_a = surface_angle(lo), angle_b = surface_angle(hi);
        if (angle_a > o.friction_cone || angle_b > o.friction_cone) continue;  // not antipodal: it would slip
        const double width = y_max - y_min + 2 * o.clearance;
        if (width > o.max_width || y_max - y_min < 0.005) continue;
        const Eigen::Vector3d center = tcp + y * 0.5 * (y_min + y_max);
        const auto boxes = hand_boxes(o, width);
        if (!above_table(boxes, r, center, o.table_height + o.table_clearance)) continue;
        if (count_inside(boxes, r, center, points, o.collision_tolerance) > o.collision_tolerance) continue;
        if (obstacles.rows() > 0 && count_inside(boxes, r, center, obstacles, o.collision_tolerance) > o.collision_tolerance) {
          continue;
        }
        if (o.solid_below_surface && enters_solid(boxes, r, center, solid, o.table_height)) continue;
        // Antipodal quality: 1 when both contact surfaces are perpendicular to the closing axis.
        const double antipodal = std::cos(angle_a) * std::cos(angle_b);
        GraspCandidate g;
        g.pose.setIdentity();
        g.pose.block<3, 3>(0, 0) = r;
        g.pose.block<3, 1>(0, 3) = center;
        g.width = width;
        g.score = antipodal;
        g.view = view;
        g.contact_a = nearest(points, center + y * (y_min - 0.5 * (y_min + y_max)));
        g.contact_b = nearest(points, center + y * (y_max - 0.5 * (y_min + y_max)));
        found.push_back(g);
      }
    }
    // Best first, then non-maximum suppression: distinct positions or orientations.
    std::stable_sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.score > b.score; });
    std::vector<GraspCandidate> kept;
    for (const auto& g : found) {
      if (static_cast<int>(kept.size()) >= o.per_view) break;
      bool distinct = true;
      for (const auto& h : kept) {
        const auto d = kin::pose_distance(g.pose, h.pose);
        // The hand is symmetric under a half turn about the approach: compare the closing axes up to sign.
        const double axis_angle = std::acos(std::min(1.0, std::abs(g.pose.block<3, 1>(0, 1).dot(h.pose.block<3, 1>(0, 1)))));
        if (d.position < o.min_separation && axis_angle < M_PI / 6) {
          distinct = false;
          break;
        }
      }
      if (distinct) kept.push_back(g);
    }
    out.insert(out.end(), kept.begin(), kept.end());
  }
  return out;
}

}  // namespace d2f::cloud
