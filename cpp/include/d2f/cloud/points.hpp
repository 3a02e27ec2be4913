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

/// Indices of one randomly chosen point per occupied cube of side `voxel` (paper appendix "Particle
/// Dynamics Model": "randomly keeping only 1 particle per each 1.5cm sided cube"), ascending.
/// @throws std::invalid_argument if voxel ≤ 0 or a point is not finite.
std::vector<int> voxel_downsample(const Eigen::Ref<const Points>& points, double voxel, std::uint64_t seed);

/// Indices of the points inside the axis-aligned box [lower, upper] (inclusive), ascending.
std::vector<int> crop_box(const Eigen::Ref<const Points>& points, const Eigen::Vector3d& lower,
                          const Eigen::Vector3d& upper);

/// The k nearest points of `points` to each query: indices (Q×k) and distances (Q×k) [m], nearest first.
/// @throws std::invalid_argument if k < 1, k > N, or an input is not finite.
void knn(const Eigen::Ref<const Points>& points, const Eigen::Ref<const Points>& queries, int k,
         Eigen::MatrixXi& indices, Eigen::MatrixXd& distances);

/// Indices of the points kept by statistical outlier removal: a point is an outlier when its mean
/// distance to its k neighbours exceeds the global mean by more than `std_ratio` standard deviations.
std::vector<int> remove_outliers(const Eigen::Ref<const Points>& points, int k, double std_ratio);

/// Unit normals (N×3) by PCA over the k nearest neighbours, each flipped to face `viewpoint` [m]
/// (e.g. the camera centre). @throws std::invalid_argument if k < 3 or N < k.
Points estimate_normals(const Eigen::Ref<const Points>& points, int k, const Eigen::Vector3d& viewpoint);

}  // namespace d2f::cloud
