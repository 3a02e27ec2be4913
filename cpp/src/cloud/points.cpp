// Point-cloud processing. PCL (kd-tree, normal estimation, outlier removal) stays in this file: it
// compiles slowly.
#include <d2f/cloud/points.hpp>
#include <d2f/core/check.hpp>

#include <pcl/features/normal_3d.h>
#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <unordered_map>

namespace d2f::cloud {
namespace {

pcl::PointCloud<pcl::PointXYZ>::Ptr to_pcl(const Eigen::Ref<const Points>& points) {
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->resize(points.rows());
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    (*cloud)[i] = pcl::PointXYZ(static_cast<float>(points(i, 0)), static_cast<float>(points(i, 1)),
                                static_cast<float>(points(i, 2)));
  }
  return cloud;
}

// A voxel's integer coordinates, hashed as a whole (no bits dropped, so no two voxels share a key).
struct VoxelKey {
  std::int64_t x, y, z;
  bool operator==(const VoxelKey& o) const { return x == o.x && y == o.y && z == o.z; }
};
struct VoxelKeyHash {
  std::size_t operator()(const VoxelKey& k) const {
    std::uint64_t h = static_cast<std::uint64_t>(k.x) * 0x9E3779B97F4A7C15ull;
    h ^= static_cast<std::uint64_t>(k.y) + 0x7F4A7C159E3779B9ull + (h << 6) + (h >> 2);
    h ^= static_cast<std::uint64_t>(k.z) + 0x94D049BB133111EBull + (h << 6) + (h >> 2);
    return static_cast<std::size_t>(h);
  }
};

}  // namespace

void check_points(const Eigen::Ref<const Points>& points, const char* name) {
  check_finite(points, name);
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    for (int c = 0; c < 3; ++c) {
      if (std::abs(points(i, c)) > kMaxCoordinate) {
        std::ostringstream os;
        os << name << ": entry " << i * 3 + c << " is " << points(i, c) << ", beyond the bound |x| <= " << kMaxCoordinate
           << " m";
        throw std::invalid_argument(os.str());
      }
    }
  }
}

std::vector<int> voxel_downsample(const Eigen::Ref<const Points>& points, double voxel, std::uint64_t seed) {
  if (!(voxel > 0.0) || !std::isfinite(voxel)) throw std::invalid_argument("voxel size must be > 0, got " + std::to_string(voxel));
  check_points(points, "points");
  // Voxel indices must convert to int64 exactly (a float → int cast out of range is undefined).
  constexpr double kMaxIndex = 4.611686018427388e18;  // 2^62
  if (points.rows() > 0 && points.cwiseAbs().maxCoeff() / voxel >= kMaxIndex) {
    std::ostringstream os;
    os << "voxel size " << voxel << " is too small for points up to " << points.cwiseAbs().maxCoeff()
       << " m: voxel indices would exceed 2^62";
    throw std::invalid_argument(os.str());
  }
  // One reservoir sample per voxel: point i replaces the kept one with probability 1/count, which
  // keeps each point of a voxel with equal probability, in one pass, from a seeded generator.
  struct Cell {
    int kept;
    int count;
  };
  std::unordered_map<VoxelKey, Cell, VoxelKeyHash> cells;
  cells.reserve(static_cast<size_t>(points.rows()));
  std::mt19937_64 rng(seed);
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const auto key_of = [&](int c) { return static_cast<std::int64_t>(std::floor(points(i, c) / voxel)); };
    const VoxelKey key{key_of(0), key_of(1), key_of(2)};
    auto [it, fresh] = cells.try_emplace(key, Cell{static_cast<int>(i), 1});
    if (!fresh) {
      ++it->second.count;
      if (std::uniform_int_distribution<int>(0, it->second.count - 1)(rng) == 0) it->second.kept = static_cast<int>(i);
    }
  }
  std::vector<int> out;
  out.reserve(cells.size());
  for (const auto& kv : cells) out.push_back(kv.second.kept);
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<int> crop_box(const Eigen::Ref<const Points>& points, const Eigen::Vector3d& lower,
                          const Eigen::Vector3d& upper) {
  check_finite(points, "points");
  for (int c = 0; c < 3; ++c) {
    if (std::isnan(lower[c]) || std::isnan(upper[c])) throw std::invalid_argument("crop_box: lower and upper must not be NaN");
    if (lower[c] > upper[c]) {
      std::ostringstream os;
      os << "crop_box: the box is inverted on axis " << c << " (lower " << lower[c] << " > upper " << upper[c] << ")";
      throw std::invalid_argument(os.str());
    }
  }
  std::vector<int> out;
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const Eigen::Vector3d p = points.row(i).transpose();
    if ((p.array() >= lower.array()).all() && (p.array() <= upper.array()).all()) out.push_back(static_cast<int>(i));
  }
  return out;
}

void knn(const Eigen::Ref<const Points>& points, const Eigen::Ref<const Points>& queries, int k,
         Eigen::MatrixXi& indices, Eigen::MatrixXd& distances) {
  check_points(points, "points");
  check_points(queries, "queries");
  if (k < 1 || k > points.rows()) {
    throw std::invalid_argument("k must lie in [1, " + std::to_string(points.rows()) + "], got " + std::to_string(k));
  }
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(to_pcl(points));
  indices.resize(queries.rows(), k);
  distances.resize(queries.rows(), k);
  std::vector<int> idx(k);
  std::vector<float> sq(k);
  for (Eigen::Index q = 0; q < queries.rows(); ++q) {
    const pcl::PointXYZ p(static_cast<float>(queries(q, 0)), static_cast<float>(queries(q, 1)),
                          static_cast<float>(queries(q, 2)));
    tree.nearestKSearch(p, k, idx, sq);
    for (int j = 0; j < k; ++j) {
      indices(q, j) = idx[j];
      distances(q, j) = (points.row(idx[j]) - queries.row(q)).norm();  // exact, in double
    }
  }
}

std::vector<int> remove_outliers(const Eigen::Ref<const Points>& points, int k, double std_ratio) {
  check_points(points, "points");
  if (k < 1 || k >= points.rows()) throw std::invalid_argument("k must lie in [1, N), got " + std::to_string(k));
  if (!(std_ratio > 0.0) || !std::isfinite(std_ratio)) throw std::invalid_argument("std_ratio must be finite and > 0, got " + std::to_string(std_ratio));
  pcl::StatisticalOutlierRemoval<pcl::PointXYZ> sor;
  sor.setInputCloud(to_pcl(points));
  sor.setMeanK(k);
  sor.setStddevMulThresh(std_ratio);
  pcl::Indices kept;
  sor.filter(kept);
  std::vector<int> out(kept.begin(), kept.end());
  std::sort(out.begin(), out.end());
  return out;
}

Points estimate_normals(const Eigen::Ref<const Points>& points, int k, const Eigen::Vector3d& viewpoint) {
  check_points(points, "points");
  check_points(viewpoint.transpose(), "viewpoint");
  if (k < 3 || k > points.rows()) {
    throw std::invalid_argument("normals need 3 <= k <= N, got k = " + std::to_string(k) + ", N = " +
                                std::to_string(points.rows()));
  }
  const auto cloud = to_pcl(points);
  pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  ne.setInputCloud(cloud);
  ne.setSearchMethod(pcl::make_shared<pcl::search::KdTree<pcl::PointXYZ>>());
  ne.setKSearch(k);
  ne.setViewPoint(static_cast<float>(viewpoint.x()), static_cast<float>(viewpoint.y()), static_cast<float>(viewpoint.z()));
  pcl::PointCloud<pcl::Normal> normals;
  ne.compute(normals);
  Points out(points.rows(), 3);
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    Eigen::Vector3d n(normals[i].normal_x, normals[i].normal_y, normals[i].normal_z);
    if (!n.allFinite() || n.norm() < 1e-6) n = (viewpoint - points.row(i).transpose());  // degenerate neighbourhood
    n.normalize();
    if (n.dot(viewpoint - points.row(i).transpose()) < 0) n = -n;
    out.row(i) = n.transpose();
  }
  return out;
}

}  // namespace d2f::cloud
