#pragma once
/// @file
/// RANSAC plane fit on an (N×3) point set in metres, e.g. the table (the supporting plane) in a depth
/// image (PCL's SACSegmentation inside).

#include <d2f/cloud/points.hpp>

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace d2f::cloud {

/// A plane normal·p + offset = 0 and the points that support it.
struct PlaneFit {
  /// Unit normal (3). Oriented so normal·axis > 0 when fit with an axis; otherwise towards +z, ties
  /// (|normal.z| < 1e-6, float rounding) broken towards +x, then +y. Zero when no plane was found.
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  /// Signed offset [m]: the plane's signed distance from the origin is -offset. 0 when no plane was found.
  double offset = 0.0;
  /// Indices of the inliers (points within distance_threshold of the refit plane), ascending; empty when
  /// no plane was found.
  std::vector<int> inliers;
  /// RMS distance of the inliers to the plane [m]; 0 when no plane was found.
  double rms = 0.0;
};

/// The plane with the most points within `distance_threshold`, by RANSAC, then refit by least squares on
/// its inliers (PCL's optimised coefficients) and its inliers reselected, until they stop changing (at
/// most 10 refits): the plane returned is then the least-squares plane of the inliers returned.
///
/// With a non-zero `axis`, only planes whose normal lies within `max_angle` of ±axis are accepted (PCL's
/// perpendicular-plane model: a plane perpendicular to the axis, e.g. the table for axis = +z even when a
/// larger wall is in view). Deterministic for a given `seed` (it seeds PCL's sampler).
///
/// @param points (N×3) [m], N ≥ 3, all finite.
/// @param distance_threshold inlier distance [m], > 0.
/// @param max_iterations most RANSAC samples, ≥ 1 (RANSAC stops earlier once a plane is found with 99 %
///        confidence).
/// @param seed seeds the random sampling.
/// @param axis (3) direction the normal must be near, any length; zero means any plane.
/// @param max_angle largest angle between normal and ±axis [rad], in (0, π/2] when axis is non-zero
///        (ignored, but still checked to lie in [0, π/2], when axis is zero).
/// @throws std::invalid_argument if N < 3, a point fails check_points (finite, within kMaxCoordinate)
///         or the axis is not finite, distance_threshold ≤ 0,
///         max_iterations < 1, or max_angle lies outside its range.
/// @return the fit; no plane found (fewer than 3 inliers, or none within max_angle) is an expected
///         outcome, returned as a PlaneFit with empty inliers, zero normal, offset and rms.
PlaneFit fit_plane(const Eigen::Ref<const Points>& points, double distance_threshold, int max_iterations,
                   std::uint64_t seed, const Eigen::Vector3d& axis = Eigen::Vector3d::Zero(), double max_angle = 0.0);

}  // namespace d2f::cloud
