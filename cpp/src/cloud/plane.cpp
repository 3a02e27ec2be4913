// RANSAC plane fit. PCL (SACSegmentation, the plane models) stays in this file: it compiles slowly.
#include <d2f/cloud/plane.hpp>
#include <d2f/core/check.hpp>

#include <pcl/ModelCoefficients.h>
#include <pcl/console/print.h>
#include <pcl/PointIndices.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/sample_consensus/sac_model_perpendicular_plane.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>
#include <stdexcept>

namespace d2f::cloud {
namespace {

using Point = pcl::PointXYZ;
using Cloud = pcl::PointCloud<Point>;
using PerpendicularPlane = pcl::SampleConsensusModelPerpendicularPlane<Point>;

// PCL seeds every sample-consensus model's sampler with the constant 12345 (or the clock) and offers
// no setter; this model reseeds that sampler (the one RANSAC draws from) with the caller's seed. With
// no axis (eps_angle 0) PCL's perpendicular-plane model is exactly the plane model.
class SeededPlaneModel : public PerpendicularPlane {
 public:
  SeededPlaneModel(const Cloud::ConstPtr& cloud, const pcl::Indices& indices, std::uint64_t seed)
      : PerpendicularPlane(cloud, indices, false) {
    std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32)};
    rng_alg_.seed(seq);
  }
};

// SACSegmentation that builds the seeded model for SACMODEL_PLANE and SACMODEL_PERPENDICULAR_PLANE.
class SeededPlaneSegmentation : public pcl::SACSegmentation<Point> {
 public:
  explicit SeededPlaneSegmentation(std::uint64_t seed) : seed_(seed) {}

 protected:
  bool initSACModel(const int model_type) override {
    if (model_type != pcl::SACMODEL_PLANE && model_type != pcl::SACMODEL_PERPENDICULAR_PLANE) return false;
    auto model = pcl::make_shared<SeededPlaneModel>(input_, *indices_, seed_);
    if (model_type == pcl::SACMODEL_PERPENDICULAR_PLANE) {
      model->setAxis(axis_);
      model->setEpsAngle(eps_angle_);
    }
    model_ = model;
    return true;
  }

 private:
  std::uint64_t seed_;
};

template <typename T>
[[noreturn]] void reject(const char* what, const T& got) {
  std::ostringstream os;
  os << what << ", got " << got;
  throw std::invalid_argument(os.str());
}

}  // namespace

PlaneFit fit_plane(const Eigen::Ref<const Points>& points, double distance_threshold, int max_iterations,
                   std::uint64_t seed, const Eigen::Vector3d& axis, double max_angle) {
  if (points.rows() < 3) reject("expected points with at least 3 rows", points.rows());
  check_points(points, "points");
  if (!(distance_threshold > 0.0) || !std::isfinite(distance_threshold)) {
    reject("distance_threshold must be finite and > 0 [m]", distance_threshold);
  }
  if (max_iterations < 1) reject("max_iterations must be >= 1", max_iterations);
  check_finite_vector(axis, 3, "axis");
  const bool constrained = !axis.isZero(0.0);
  if (!(max_angle >= 0.0 && max_angle <= M_PI / 2)) reject("max_angle must lie in [0, pi/2] [rad]", max_angle);
  if (constrained && max_angle == 0.0) reject("max_angle must be > 0 [rad] when an axis is given", max_angle);

  // PCL works in float: fit the points centred on their mean, so float rounding is relative to the
  // cloud's extent, not to its distance from the origin.
  const Eigen::RowVector3d centre = points.colwise().mean();
  auto cloud = pcl::make_shared<Cloud>();
  cloud->resize(points.rows());
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const Eigen::RowVector3d q = points.row(i) - centre;
    (*cloud)[i] = Point(static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z()));
  }

  SeededPlaneSegmentation seg(seed);
  seg.setOptimizeCoefficients(true);  // least-squares refit on the inliers, then inliers reselected
  seg.setMethodType(pcl::SAC_RANSAC);
  seg.setDistanceThreshold(distance_threshold);
  seg.setMaxIterations(max_iterations);
  Eigen::Vector3d unit_axis = Eigen::Vector3d::Zero();
  if (constrained) {
    unit_axis = axis.normalized();
    seg.setModelType(pcl::SACMODEL_PERPENDICULAR_PLANE);
    seg.setAxis(unit_axis.cast<float>());
    seg.setEpsAngle(max_angle);
  } else {
    seg.setModelType(pcl::SACMODEL_PLANE);
  }
  seg.setInputCloud(cloud);
  pcl::PointIndices inliers;
  pcl::ModelCoefficients coefficients;
  {
    // PCL reports each degenerate 3-point sample ("Sample points too similar or collinear!") on stderr;
    // RANSAC draws another: not the caller's business. Restored after the fit.
    const pcl::console::VERBOSITY_LEVEL level = pcl::console::getVerbosityLevel();
    pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
    seg.segment(inliers, coefficients);
    pcl::console::setVerbosityLevel(level);
  }

  PlaneFit fit;
  if (inliers.indices.size() < 3 || coefficients.values.size() != 4) return fit;  // no plane: a value

  // PCL refits once, on the inliers of the sampled plane, then reselects. Repeat refit and reselect
  // until the inliers stop changing, so the plane is the least-squares plane of the inliers returned.
  constexpr int kMaxRefits = 10;
  const auto model = seg.getModel();
  Eigen::VectorXf coeff = Eigen::Map<const Eigen::VectorXf>(coefficients.values.data(), 4);
  pcl::Indices kept = inliers.indices, next;
  for (int refit = 0; refit < kMaxRefits; ++refit) {
    Eigen::VectorXf refined(4);
    model->optimizeModelCoefficients(kept, coeff, refined);
    model->selectWithinDistance(refined, distance_threshold, next);
    if (next.size() < 3) break;  // the refit left the cone around the axis: keep the last plane
    coeff = refined;
    if (next == kept) break;
    kept.swap(next);
  }
  Eigen::Vector3d normal = coeff.head<3>().cast<double>();
  double offset = coeff[3];
  const double norm = normal.norm();
  if (!(norm > 0.0) || !std::isfinite(norm)) return fit;
  normal /= norm;
  offset /= norm;
  offset -= normal.dot(centre.transpose());  // back from the centred frame

  // Orientation: along the axis; without one (or at a right angle to it) towards +z, ties towards +x,
  // then +y. A component below kTie is a tie: PCL's float normal of an exactly vertical plane carries a
  // rounding-sized z.
  constexpr double kTie = 1e-6;
  double side = constrained ? normal.dot(unit_axis) : 0.0;
  for (int c : {2, 0, 1}) {
    if (std::abs(side) >= kTie) break;
    side = normal(c);
  }
  if (side < 0.0) {
    normal = -normal;
    offset = -offset;
  }

  fit.normal = normal;
  fit.offset = offset;
  fit.inliers.assign(kept.begin(), kept.end());
  std::sort(fit.inliers.begin(), fit.inliers.end());
  double sum = 0.0;
  for (int i : fit.inliers) {
    const double d = points.row(i).dot(normal) + offset;
    sum += d * d;
  }
  fit.rms = std::sqrt(sum / static_cast<double>(fit.inliers.size()));
  return fit;
}

}  // namespace d2f::cloud
