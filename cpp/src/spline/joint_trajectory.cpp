// JointTrajectory: clamped cubic spline through joint waypoints, and its limit-respecting timing.
#include <d2f/core/check.hpp>
#include <d2f/spline/joint_trajectory.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace d2f::spline {
namespace {

// Largest |q̇| and |q̈| of one joint on one segment [0, h] with knot values y0, y1 and second
// derivatives m0, m1: q̈ is linear (extremes at the ends); q̇ is quadratic (ends, or where q̈ = 0).
void segment_extrema(double h, double y0, double y1, double m0, double m1, double* vmax, double* amax) {
  const double c = (y1 - y0) / h - (m1 - m0) * h / 6.0;
  auto qd = [&](double tau) { return -m0 * (h - tau) * (h - tau) / (2 * h) + m1 * tau * tau / (2 * h) + c; };
  double v = std::max(std::abs(qd(0.0)), std::abs(qd(h)));
  if (m0 != m1) {
    const double tau = m0 * h / (m0 - m1);
    if (tau > 0.0 && tau < h) v = std::max(v, std::abs(qd(tau)));
  }
  *vmax = v;
  *amax = std::max(std::abs(m0), std::abs(m1));
}

[[noreturn]] void invalid(const std::string& message) { throw std::invalid_argument(message); }

std::string num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

void check_limits(const Eigen::Ref<const Eigen::VectorXd>& limits, Eigen::Index n, const char* name) {
  check_finite_vector(limits, n, name);
  for (Eigen::Index j = 0; j < n; ++j) {
    if (!(limits[j] > 0.0)) invalid(std::string(name) + " must be > 0, but entry " + std::to_string(j) + " is " + num(limits[j]));
  }
}

}  // namespace

JointTrajectory::JointTrajectory(const Eigen::Ref<const Eigen::VectorXd>& times,
                                 const Eigen::Ref<const Eigen::MatrixXd>& waypoints)
    : t_(times), q_(waypoints) {
  if (t_.size() == 0) throw std::invalid_argument("JointTrajectory needs at least one waypoint, got none");
  if (q_.rows() != t_.size()) {
    throw std::invalid_argument("JointTrajectory: " + std::to_string(t_.size()) + " times but " +
                                std::to_string(q_.rows()) + " waypoints");
  }
  if (q_.cols() == 0) throw std::invalid_argument("JointTrajectory: waypoints have no joints");
  check_finite(t_, "times");
  check_finite(q_, "waypoints");
  for (Eigen::Index k = 0; k < t_.size(); ++k) {
    if (std::abs(t_[k]) > kMaxTime) {
      invalid("JointTrajectory: times[" + std::to_string(k) + "] is " + num(t_[k]) + ", beyond the bound |t| <= " + num(kMaxTime) + " s");
    }
  }
  for (Eigen::Index k = 1; k < t_.size(); ++k) {
    if (!(t_[k] > t_[k - 1])) {
      invalid("JointTrajectory: times must increase strictly, but times[" + std::to_string(k) + "] <= times[" +
              std::to_string(k - 1) + "]");
    }
    if (t_[k] - t_[k - 1] < kMinTimeStep) {
      invalid("JointTrajectory: time step " + std::to_string(k - 1) + " is " + num(t_[k] - t_[k - 1]) +
              " s, below the minimum " + num(kMinTimeStep) + " s");
    }
  }
  for (Eigen::Index r = 0; r < q_.rows(); ++r) {
    for (Eigen::Index c = 0; c < q_.cols(); ++c) {
      if (std::abs(q_(r, c)) > kMaxPosition) {
        invalid("JointTrajectory: waypoint " + std::to_string(r) + ", joint " + std::to_string(c) + " is " + num(q_(r, c)) +
                ", beyond the bound |q| <= " + num(kMaxPosition));
      }
    }
  }
  solve();
  // The coefficients, once: every segment's largest |q̇| and |q̈| must be finite, so that sampling
  // can never produce a non-finite value.
  for (Eigen::Index i = 0; i + 1 < t_.size(); ++i) {
    for (Eigen::Index j = 0; j < q_.cols(); ++j) {
      double v, a;
      segment_extrema(t_[i + 1] - t_[i], q_(i, j), q_(i + 1, j), m_(i, j), m_(i + 1, j), &v, &a);
      if (!std::isfinite(v) || !std::isfinite(a)) {
        invalid("JointTrajectory: the spline through these waypoints is not finite on segment " + std::to_string(i) +
                ", joint " + std::to_string(j));
      }
    }
  }
}

void JointTrajectory::solve() {
  // Clamped cubic spline (zero end slopes): tridiagonal system for the knot second derivatives, the
  // same matrix for every joint, solved by the Thomas algorithm.
  const Eigen::Index k = t_.size(), n = q_.cols();
  m_ = Eigen::MatrixXd::Zero(k, n);
  if (k < 2) return;
  Eigen::VectorXd sub(k), diag(k), sup(k);
  Eigen::MatrixXd rhs(k, n);
  for (Eigen::Index i = 0; i < k; ++i) {
    const double h_prev = i > 0 ? t_[i] - t_[i - 1] : 0.0;
    const double h_next = i + 1 < k ? t_[i + 1] - t_[i] : 0.0;
    sub[i] = h_prev;
    sup[i] = h_next;
    diag[i] = 2.0 * (h_prev + h_next);
    for (Eigen::Index j = 0; j < n; ++j) {
      const double s_prev = i > 0 ? (q_(i, j) - q_(i - 1, j)) / h_prev : 0.0;  // end slope 0
      const double s_next = i + 1 < k ? (q_(i + 1, j) - q_(i, j)) / h_next : 0.0;
      rhs(i, j) = 6.0 * (s_next - s_prev);
    }
  }
  for (Eigen::Index i = 1; i < k; ++i) {
    const double w = sub[i] / diag[i - 1];
    diag[i] -= w * sup[i - 1];
    rhs.row(i) -= w * rhs.row(i - 1);
  }
  m_.row(k - 1) = rhs.row(k - 1) / diag[k - 1];
  for (Eigen::Index i = k - 2; i >= 0; --i) m_.row(i) = (rhs.row(i) - sup[i] * m_.row(i + 1)) / diag[i];
}

bool JointTrajectory::sample(double t, double* q, double* qd, double* qdd) const noexcept {
  const Eigen::Index k = t_.size();
  if (k == 0 || std::isnan(t)) return false;
  const int n = dof();
  if (k == 1 || t <= t_[0] || t >= t_[k - 1]) {
    const Eigen::Index end = (k == 1 || t <= t_[0]) ? 0 : k - 1;  // hold the end point, at rest
    for (int j = 0; j < n; ++j) {
      if (q) q[j] = q_(end, j);
      if (qd) qd[j] = 0.0;
      if (qdd) qdd[j] = 0.0;
    }
    return true;
  }
  const Eigen::Index i = std::upper_bound(t_.data(), t_.data() + k, t) - t_.data() - 1;
  const double h = t_[i + 1] - t_[i], tau = t - t_[i], r = h - tau;
  // Evaluate every joint first; write nothing unless all values are finite.
  for (int pass = 0; pass < 2; ++pass) {
    for (int j = 0; j < n; ++j) {
      const double m0 = m_(i, j), m1 = m_(i + 1, j), y0 = q_(i, j), y1 = q_(i + 1, j);
      const double a = y0 / h - m0 * h / 6.0, b = y1 / h - m1 * h / 6.0;
      const double vq = m0 * r * r * r / (6 * h) + m1 * tau * tau * tau / (6 * h) + a * r + b * tau;
      const double vqd = -m0 * r * r / (2 * h) + m1 * tau * tau / (2 * h) - a + b;
      const double vqdd = m0 * r / h + m1 * tau / h;
      if (pass == 0) {
        if (!std::isfinite(vq) || !std::isfinite(vqd) || !std::isfinite(vqdd)) return false;
        continue;
      }
      if (q) q[j] = vq;
      if (qd) qd[j] = vqd;
      if (qdd) qdd[j] = vqdd;
    }
  }
  return true;
}

void JointTrajectory::limit_ratios(const Eigen::Ref<const Eigen::VectorXd>& velocity_limits,
                                   const Eigen::Ref<const Eigen::VectorXd>& acceleration_limits,
                                   double* velocity_ratio, double* acceleration_ratio) const {
  check_limits(velocity_limits, dof(), "velocity_limits");
  check_limits(acceleration_limits, dof(), "acceleration_limits");
  double rv = 0.0, ra = 0.0;
  for (Eigen::Index i = 0; i + 1 < t_.size(); ++i) {
    for (int j = 0; j < dof(); ++j) {
      double v, a;
      segment_extrema(t_[i + 1] - t_[i], q_(i, j), q_(i + 1, j), m_(i, j), m_(i + 1, j), &v, &a);
      rv = std::max(rv, v / velocity_limits[j]);
      ra = std::max(ra, a / acceleration_limits[j]);
    }
  }
  *velocity_ratio = rv;
  *acceleration_ratio = ra;
}

JointTrajectory JointTrajectory::time_parameterize(const Eigen::Ref<const Eigen::MatrixXd>& waypoints,
                                                   const Eigen::Ref<const Eigen::VectorXd>& velocity_limits,
                                                   const Eigen::Ref<const Eigen::VectorXd>& acceleration_limits) {
  const Eigen::Index k = waypoints.rows(), n = waypoints.cols();
  if (k == 0 || n == 0) throw std::invalid_argument("time_parameterize needs at least one waypoint with joints");
  check_limits(velocity_limits, n, "velocity_limits");
  check_limits(acceleration_limits, n, "acceleration_limits");
  check_finite(waypoints, "waypoints");
  if (waypoints.cwiseAbs().maxCoeff() > kMaxPosition) {
    invalid("time_parameterize: a waypoint is beyond the bound |q| <= " + num(kMaxPosition));
  }
  if (k == 1) return JointTrajectory(Eigen::VectorXd::Zero(1), waypoints);

  // Start from the slowest joint's travel at full speed (and a minimum, so no segment is empty).
  Eigen::VectorXd d(k - 1);
  for (Eigen::Index i = 0; i + 1 < k; ++i) {
    double di = 1e-3;
    for (Eigen::Index j = 0; j < n; ++j) di = std::max(di, std::abs(waypoints(i + 1, j) - waypoints(i, j)) / velocity_limits[j]);
    d[i] = di;
  }
  if (d.sum() > kMaxTime) {
    invalid("time_parameterize: the motion would last " + num(d.sum()) + " s at these velocity limits, beyond " +
            num(kMaxTime) + " s");
  }
  auto build = [&](const Eigen::VectorXd& durations) {
    Eigen::VectorXd t(k);
    t[0] = 0.0;
    for (Eigen::Index i = 1; i < k; ++i) t[i] = t[i - 1] + durations[i - 1];
    return JointTrajectory(t, waypoints);
  };
  JointTrajectory traj = build(d);
  // Stretch segments that exceed a limit (the spline couples neighbours, so iterate).
  for (int iteration = 0; iteration < 60; ++iteration) {
    bool stretched = false;
    for (Eigen::Index i = 0; i + 1 < k; ++i) {
      double worst = 0.0;
      for (Eigen::Index j = 0; j < n; ++j) {
        double v, a;
        segment_extrema(d[i], waypoints(i, j), waypoints(i + 1, j), traj.m_(i, j), traj.m_(i + 1, j), &v, &a);
        worst = std::max({worst, v / velocity_limits[j], std::sqrt(a / acceleration_limits[j])});
      }
      if (worst > 1.0) {
        d[i] *= std::min(worst, 1.5);
        stretched = true;
      }
    }
    if (!stretched) break;
    traj = build(d);
  }
  // Then one uniform scaling: durations × s scale q̇ by 1/s and q̈ by 1/s² (rest-to-rest end
  // conditions are scale-invariant), so s = max(ratio_v, √ratio_a) makes every limit hold with the
  // tightest one met — removing any excess, or any slack the stretching left.
  double rv, ra;
  traj.limit_ratios(velocity_limits, acceleration_limits, &rv, &ra);
  const double s = std::max(rv, std::sqrt(ra));
  if (s > 0.0) traj = build(d * (s * (1.0 + 1e-9)));
  return traj;
}

}  // namespace d2f::spline
