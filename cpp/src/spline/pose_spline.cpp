// PoseSpline (Eigen's B-spline interpolation over position + quaternion) and distance/angle resampling.
#include <d2f/core/check.hpp>
#include <d2f/spline/pose_spline.hpp>

#include <Eigen/Geometry>
#include <unsupported/Eigen/Splines>

#include <algorithm>
#include <stdexcept>
#include <string>

namespace d2f::spline {

using Spline7 = Eigen::Spline<double, 7>;

struct PoseSpline::Impl {
  int keyframes = 0;
  kin::Pose single;  // K = 1
  Spline7 spline;
};

PoseSpline::PoseSpline(const std::vector<kin::Pose>& poses) : impl_(std::make_unique<Impl>()) {
  const int k = static_cast<int>(poses.size());
  if (k == 0) throw std::invalid_argument("PoseSpline needs at least one pose, got none");
  Eigen::Matrix<double, 7, Eigen::Dynamic> pts(7, k);
  Eigen::Quaterniond prev = Eigen::Quaterniond::Identity();
  for (int i = 0; i < k; ++i) {
    const kin::Pose& p = poses[i];
    check_finite(p, "pose");
    const Eigen::Matrix3d r = p.block<3, 3>(0, 0);
    if ((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 || r.determinant() < 0) {
      throw std::invalid_argument("pose " + std::to_string(i) + " is not a rigid transform");
    }
    Eigen::Quaterniond q(r);
    q.normalize();
    if (i > 0 && q.dot(prev) < 0.0) q.coeffs() = -q.coeffs();  // same hemisphere: a continuous curve
    prev = q;
    pts.col(i).head<3>() = p.block<3, 1>(0, 3);
    pts.col(i).tail<4>() = q.coeffs();  // (x, y, z, w)
  }
  impl_->keyframes = k;
  if (k == 1) {
    impl_->single = poses[0];
    return;
  }
  Eigen::RowVectorXd u(k);
  for (int i = 0; i < k; ++i) u[i] = double(i) / (k - 1);
  const int degree = std::min(3, k - 1);
  impl_->spline = Eigen::SplineFitting<Spline7>::Interpolate(pts, degree, u);
}

PoseSpline::PoseSpline(const PoseSpline& o) : impl_(std::make_unique<Impl>(*o.impl_)) {}
PoseSpline& PoseSpline::operator=(const PoseSpline& o) {
  if (this != &o) impl_ = std::make_unique<Impl>(*o.impl_);
  return *this;
}
PoseSpline::PoseSpline(PoseSpline&&) noexcept = default;
PoseSpline& PoseSpline::operator=(PoseSpline&&) noexcept = default;
PoseSpline::~PoseSpline() = default;

int PoseSpline::keyframes() const { return impl_->keyframes; }

kin::Pose PoseSpline::evaluate(double u) const {
  if (impl_->keyframes == 1) return impl_->single;
  const Spline7::PointType v = impl_->spline(std::clamp(u, 0.0, 1.0));
  Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);  // (w, x, y, z)
  q.normalize();
  kin::Pose pose = kin::Pose::Identity();
  pose.block<3, 3>(0, 0) = q.toRotationMatrix();
  pose.block<3, 1>(0, 3) = v.head<3>();
  return pose;
}

std::vector<double> resample_parameters(const PoseSpline& spline, const ResampleOptions& options) {
  if (!(options.min_distance > 0.0) || !(options.min_angle > 0.0) || options.samples_per_segment < 1) {
    throw std::invalid_argument("ResampleOptions: min_distance and min_angle must be > 0, samples_per_segment >= 1");
  }
  auto far_enough = [&](const kin::Pose& a, const kin::Pose& b) {
    const kin::PoseDistance d = kin::pose_distance(a, b);
    return d.position >= options.min_distance || d.angle >= options.min_angle;
  };
  std::vector<double> u{0.0};
  kin::Pose last_kept = spline.evaluate(0.0);
  const int k = spline.keyframes();
  if (k == 1) return u;
  const int dense = (k - 1) * options.samples_per_segment;
  for (int s = 1; s < dense; ++s) {
    const double us = double(s) / dense;
    const kin::Pose p = spline.evaluate(us);
    if (far_enough(p, last_kept)) {
      u.push_back(us);
      last_kept = p;
    }
  }
  // Always keep the final pose; drop trailing samples that would sit too close to it.
  const kin::Pose last = spline.evaluate(1.0);
  while (u.size() > 1 && !far_enough(last, spline.evaluate(u.back()))) u.pop_back();
  const kin::PoseDistance still = kin::pose_distance(last, spline.evaluate(0.0));
  if (u.size() == 1 && still.position == 0.0 && still.angle == 0.0) return u;  // the spline does not move
  u.push_back(1.0);
  return u;
}

std::vector<kin::Pose> resample_poses(const PoseSpline& spline, const ResampleOptions& options) {
  std::vector<kin::Pose> out;
  for (const double u : resample_parameters(spline, options)) out.push_back(spline.evaluate(u));
  return out;
}

}  // namespace d2f::spline
