#pragma once
/// @file
/// A timed joint trajectory: a cubic spline through joint waypoints, at rest at both ends, with a time
/// parameterisation that respects per-joint velocity and acceleration limits. One sampler serves the
/// planner, the simulator, Python and the embedded controller, so they all follow the same motion.

#include <Eigen/Core>

namespace d2f::spline {

/// q(t): a C² cubic spline through waypoints q_k at times t_k with zero velocity at t_0 and t_{K−1}.
/// Sampling is allocation-free; before t_0 and after t_{K−1} it holds the end points at rest.
class JointTrajectory {
 public:
  /// Shortest segment accepted [s]: shorter steps make the spline's coefficients overflow.
  static constexpr double kMinTimeStep = 1e-6;
  /// Largest |time| accepted [s] (about 115 days).
  static constexpr double kMaxTime = 1e7;
  /// Largest |waypoint| accepted [rad or m]; with kMinTimeStep it keeps every coefficient finite.
  static constexpr double kMaxPosition = 1e6;

  JointTrajectory() = default;
  /// @param times (K) strictly increasing [s], |t| ≤ kMaxTime, steps ≥ kMinTimeStep;
  /// @param waypoints (K×N) [rad], |q| ≤ kMaxPosition.
  /// @throws std::invalid_argument on K = 0, mismatched sizes, NaN/inf, a time step below
  ///   kMinTimeStep, values beyond the bounds above, or a spline whose coefficients are not finite
  ///   (checked once here, so that `sample` never returns a non-finite value).
  JointTrajectory(const Eigen::Ref<const Eigen::VectorXd>& times, const Eigen::Ref<const Eigen::MatrixXd>& waypoints);

  /// Times rest to rest so that |q̇_j| ≤ v_max_j and |q̈_j| ≤ a_max_j everywhere: segment durations
  /// start from the slowest joint's travel at full speed and are stretched where the spline exceeds a
  /// limit; then one uniform time scaling makes the tightest limit hold with equality.
  /// Note: a cubic at rest at its ends has q̈ ≠ 0 there; `sample` returns q̈ = 0 once held.
  /// @param waypoints (K×N); @param velocity_limits, acceleration_limits (N), > 0.
  /// @throws std::invalid_argument on bad sizes, NaN, waypoints beyond kMaxPosition, limits that are
  ///   not positive, or limits so small that the motion would last longer than kMaxTime.
  static JointTrajectory time_parameterize(const Eigen::Ref<const Eigen::MatrixXd>& waypoints,
                                           const Eigen::Ref<const Eigen::VectorXd>& velocity_limits,
                                           const Eigen::Ref<const Eigen::VectorXd>& acceleration_limits);

  int dof() const { return static_cast<int>(q_.cols()); }
  int waypoints() const { return static_cast<int>(q_.rows()); }
  double duration() const { return t_.size() ? t_[t_.size() - 1] - t_[0] : 0.0; }
  const Eigen::VectorXd& times() const { return t_; }
  const Eigen::MatrixXd& positions() const { return q_; }

  /// q, q̇, q̈ at time t (outputs of size N; any may be null). Allocation-free, no throw.
  /// @return false (outputs untouched) if t is NaN, the trajectory is empty, or a value would not be
  ///   finite (which the constructor's checks rule out).
  bool sample(double t, double* q, double* qd, double* qdd) const noexcept;

  /// max over t and j of |q̇_j(t)| / v_j and |q̈_j(t)| / a_j (exact, per-segment extrema).
  /// @param velocity_limits, acceleration_limits (N), finite and > 0.
  /// @throws std::invalid_argument on other sizes or limits that are not finite and positive.
  void limit_ratios(const Eigen::Ref<const Eigen::VectorXd>& velocity_limits,
                    const Eigen::Ref<const Eigen::VectorXd>& acceleration_limits, double* velocity_ratio,
                    double* acceleration_ratio) const;

 private:
  void solve();  // second derivatives m_ of the clamped spline
  Eigen::VectorXd t_;
  Eigen::MatrixXd q_;  // K×N
  Eigen::MatrixXd m_;  // K×N second derivatives at the knots
};

}  // namespace d2f::spline
