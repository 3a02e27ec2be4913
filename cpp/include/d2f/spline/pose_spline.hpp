#pragma once
/// @file
/// A B-spline through a sequence of TCP poses and the paper's distance/angle resampling of it
/// (paper appendix "Real World Planning Details": "fit with a B-spline and sampled such that each
/// sampled pose is at least 1cm away from the previous and next pose and/or has a rotation difference
/// of at least 20 degrees").

#include <d2f/kin/robot_model.hpp>

#include <memory>
#include <vector>

namespace d2f::spline {

/// Interpolating B-spline through K poses, parameter u ∈ [0, 1] uniform over the keyframes
/// (keyframe k at u = k / (K − 1)). Positions are a cubic B-spline (Eigen's SplineFitting); rotations
/// are the same B-spline over sign-aligned unit quaternions, renormalised — continuous, and exact at
/// the keyframes. The degree drops to K − 1 when K < 4.
class PoseSpline {
 public:
  /// @param poses K ≥ 1 rigid 4×4 poses. @throws std::invalid_argument on none, or a non-rigid or non-finite pose.
  explicit PoseSpline(const std::vector<kin::Pose>& poses);
  PoseSpline(const PoseSpline&);
  PoseSpline& operator=(const PoseSpline&);
  PoseSpline(PoseSpline&&) noexcept;
  PoseSpline& operator=(PoseSpline&&) noexcept;
  ~PoseSpline();

  /// Number of keyframes K.
  int keyframes() const;
  /// The pose at u, clamped into [0, 1].
  kin::Pose evaluate(double u) const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

/// Settings of `resample_poses`; defaults are the paper's.
struct ResampleOptions {
  double min_distance = 0.01;              ///< [m] (paper: 1 cm), > 0
  double min_angle = 20.0 * M_PI / 180.0;  ///< [rad] (paper: 20°), > 0
  int samples_per_segment = 100;           ///< dense evaluations per keyframe interval, ≥ 1
};

/// Samples a pose spline so that each sample is at least `min_distance` from the one before or turned
/// at least `min_angle` from it; the first and the final pose are always kept (the final replaces a
/// last sample that would be too close to it).
/// @return the samples, first pose first; a single pose when the spline does not move at all.
std::vector<kin::Pose> resample_poses(const PoseSpline& spline, const ResampleOptions& options = ResampleOptions{});

/// The spline parameters u ∈ [0, 1] of the samples `resample_poses` returns (same order).
std::vector<double> resample_parameters(const PoseSpline& spline, const ResampleOptions& options = ResampleOptions{});

}  // namespace d2f::spline
