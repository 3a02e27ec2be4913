#pragma once
/// @file
/// Point-cloud processing on (N×3) point sets in metres: voxel downsampling by random pick, box
/// cropping, k-nearest neighbours, statistical outlier removal and normal estimation (PCL inside).

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace d2f::cloud {

/// An (N×3) point set [m], row-major (the layout of a numpy (N, 3) array).
using Points = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

/// Largest |coordinate| of a point the cloud functions accept [m]. PCL's kd-tree works in float:
/// beyond float's range (≈ 3.4e38) FLANN aborts the process, and far below it float rounding already
/// returns wrong neighbours; 1000 km is far beyond any scene and keeps float rounding under 0.1 m.
constexpr double kMaxCoordinate = 1e6;

/// Throws std::invalid_argument ("points must be finite ...", "points: entry 7 is 1e+30, beyond the
/// bound |x| <= 1e+06 m") unless every coordinate is finite and within kMaxCoordinate.
/// @param name the argument's name, quoted in the message.
void check_points(const Eigen::Ref<const Points>& points, const char* name);

/// Indices of one randomly chosen point per occupied cube of side `voxel` (paper appendix "Particle
/// Dynamics Model": "randomly keeping only 1 particle per each 1.5cm sided cube"), ascending.
/// @throws std::invalid_argument if voxel ≤ 0, a point fails check_points, or the voxel is so small
///   that a point's voxel index would exceed 2^62.
std::vector<int> voxel_downsample(const Eigen::Ref<const Points>& points, double voxel, std::uint64_t seed);

/// Indices of the points inside the axis-aligned box [lower, upper] (inclusive), ascending.
/// @param lower, upper (3) [m]; ±inf leaves a side open.
/// @throws std::invalid_argument if a point is not finite, a bound is NaN, or lower > upper on an axis.
std::vector<int> crop_box(const Eigen::Ref<const Points>& points, const Eigen::Vector3d& lower,
                          const Eigen::Vector3d& upper);

/// The k nearest points of `points` to each query: indices (Q×k) and distances (Q×k) [m], nearest first.
/// @throws std::invalid_argument if k < 1, k > N, or an input fails check_points.
void knn(const Eigen::Ref<const Points>& points, const Eigen::Ref<const Points>& queries, int k,
         Eigen::MatrixXi& indices, Eigen::MatrixXd& distances);

/// Indices of the points kept by statistical outlier removal: a point is an outlier when its mean
/// distance to its k neighbours exceeds the global mean by more than `std_ratio` standard deviations.
/// @throws std::invalid_argument if k < 1, k ≥ N, std_ratio is not finite and > 0, or a point fails
///   check_points.
std::vector<int> remove_outliers(const Eigen::Ref<const Points>& points, int k, double std_ratio);

/// Unit normals (N×3) by PCA over the k nearest neighbours, each flipped to face `viewpoint` [m]
/// (e.g. the camera centre). @throws std::invalid_argument if k < 3, N < k, or a point or the
/// viewpoint fails check_points.
Points estimate_normals(const Eigen::Ref<const Points>& points, int k, const Eigen::Vector3d& viewpoint);

}  // namespace d2f::cloud
