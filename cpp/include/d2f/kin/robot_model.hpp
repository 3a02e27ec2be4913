#pragma once
/// @file
/// The kinematic model of a serial robot arm, loaded from URDF (urdfdom → kdl_parser → KDL chain):
/// joint names and limits, forward kinematics of any link on the chain, the geometric Jacobian of the
/// tip, Yoshikawa manipulability and a joint-limit-respecting inverse kinematics.
///
/// Conventions (docs/design.rst): SI units; poses are 4×4 homogeneous transforms of a link frame expressed
/// in the base-link frame; the Jacobian's rows are [v; ω] of the tip origin in base-aligned axes, its
/// columns follow `joint_names()`.

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace d2f::kin {

/// A 4×4 homogeneous transform (rotation and translation [m]).
using Pose = Eigen::Matrix4d;
/// A 6×N geometric Jacobian, rows [v; ω].
using Jacobian = Eigen::Matrix<double, 6, Eigen::Dynamic>;

/// The most moving joints a chain may have (FK and Jacobian keep their per-joint state on the stack).
inline constexpr int kMaxDof = 64;

class RobotModel;

/// How an IK solve ended. A failure is a value, not an exception (docs/style.rst 10).
enum class IkStatus {
  kConverged,     ///< position and orientation within tolerance, joints within limits
  kNotConverged,  ///< every attempt (seeded, then random restarts) ran out of iterations or stalled
  kUnreachable,   ///< the target position lies outside the arm's reach sphere: no attempt was made
};

/// Settings of `RobotModel::ik`.
struct IkOptions {
  int max_iterations = 100;             ///< Levenberg–Marquardt iterations per attempt, ≥ 1
  int max_restarts = 20;                ///< random in-limit restarts after the seeded attempt, ≥ 0
  double position_tolerance = 1e-6;     ///< [m], > 0
  double orientation_tolerance = 1e-6;  ///< [rad], > 0
  std::uint64_t seed = 0;               ///< seed of the restart sampler: equal inputs, equal results
};

/// Result of `RobotModel::ik`: the best configuration found (always within limits) and its residual.
struct IkResult {
  IkStatus status = IkStatus::kNotConverged;
  Eigen::VectorXd q;               ///< (N) [rad or m], the best configuration found
  double position_error = 0.0;     ///< ‖p_target − p(q)‖ [m]
  double orientation_error = 0.0;  ///< angle of R_target·R(q)ᵀ [rad]
  int iterations = 0;              ///< iterations over all attempts
  int restarts = 0;                ///< random restarts used
  /// True when `status == IkStatus::kConverged`.
  bool success() const { return status == IkStatus::kConverged; }
};

/// The caller-owned workspace of the queries that need one (IK), after Pinocchio's Model/Data split:
/// a `RobotModel` is immutable and may be shared by any number of threads; each thread brings its own
/// `RobotData`. Sized for one model's joint count at construction; reusing it makes `ik` allocation-free.
class RobotData {
 public:
  /// A workspace sized for `model`.
  explicit RobotData(const RobotModel& model);
  /// The joint count N it is sized for.
  int dof() const { return static_cast<int>(q_trial.size()); }

 private:
  friend class RobotModel;
  Jacobian jac;
  Eigen::VectorXd q_trial, dq, q_iter;
};

/// A serial chain from a base link to a tip link of a URDF robot.
///
/// The model is immutable after construction and every method is `const` without hidden state, so
/// one instance may be queried from many threads at once. `fk`, `fk_link` (by index), `jacobian` (into
/// a sized output), `fk_jacobian` and `manipulability` keep their per-joint state on the stack and do
/// not allocate; `ik` is allocation-free with a caller-owned `RobotData` and a sized `IkResult`.
class RobotModel {
 public:
  /// Loads the chain `base` → `tip` from a URDF file.
  /// @throws std::invalid_argument if the file is missing or unreadable, the URDF is malformed (also:
  ///   nested deeper than 100 elements, a joint whose parent is its child, a link with two parent
  ///   joints, a cycle, a moving joint with a zero or non-finite axis, a velocity or effort limit
  ///   that is not > 0), a link is unknown, or `base` is not an ancestor of `tip`; the message names
  ///   the problem.
  static RobotModel from_urdf_file(const std::string& path, const std::string& base, const std::string& tip);

  /// Loads the chain `base` → `tip` from URDF text. @throws as `from_urdf_file`.
  static RobotModel from_urdf_string(const std::string& xml, const std::string& base, const std::string& tip);

  RobotModel(const RobotModel& other);
  RobotModel& operator=(const RobotModel& other);
  RobotModel(RobotModel&& other) noexcept;
  RobotModel& operator=(RobotModel&& other) noexcept;
  ~RobotModel();

  /// Number of moving joints N on the chain.
  int dof() const;
  /// The URDF robot name.
  const std::string& name() const;
  /// The base link; poses are expressed in its frame.
  const std::string& base() const;
  /// The tip link; `fk`, `jacobian` and `ik` refer to its frame.
  const std::string& tip() const;
  /// Names of the N moving joints, base to tip.
  const std::vector<std::string>& joint_names() const;
  /// Names of the links on the chain, `base` first and `tip` last.
  const std::vector<std::string>& link_names() const;
  /// (N) lower position limits [rad or m]; −∞ for continuous joints.
  const Eigen::VectorXd& lower() const;
  /// (N) upper position limits [rad or m]; +∞ for continuous joints.
  const Eigen::VectorXd& upper() const;
  /// (N) velocity limits [rad/s or m/s] from the URDF; +inf for a continuous joint without <limit>.
  const Eigen::VectorXd& velocity_limits() const;
  /// (N) effort limits [N·m or N] from the URDF; +inf for a continuous joint without <limit>.
  const Eigen::VectorXd& effort_limits() const;
  /// True when moving joint `joint` (0-based) is prismatic, false when revolute or continuous.
  /// @throws std::invalid_argument if `joint` is out of range.
  bool joint_is_prismatic(int joint) const;
  /// True when every q_i lies within [lower_i − tolerance, upper_i + tolerance].
  /// @throws std::invalid_argument if q has the wrong size or is not finite.
  bool within_limits(const Eigen::Ref<const Eigen::VectorXd>& q, double tolerance = 0.0) const;

  /// Index of a link on the chain (0 = base), for the allocation-free `fk_link` overload.
  /// @throws std::invalid_argument if the link is not on the chain; the message lists those that are.
  int link_index(const std::string& link) const;

  /// Pose of the tip in the base frame. @param q (N). @throws std::invalid_argument on a bad q.
  Pose fk(const Eigen::Ref<const Eigen::VectorXd>& q) const;
  /// Pose of a named link of the chain in the base frame. @throws std::invalid_argument on a bad q or link.
  Pose fk_link(const Eigen::Ref<const Eigen::VectorXd>& q, const std::string& link) const;
  /// Pose of the link with index `link_index` (see `link_index`), written into `pose`. Allocation-free.
  void fk_link(const Eigen::Ref<const Eigen::VectorXd>& q, int link_index, Pose& pose) const;

  /// The 6×N geometric Jacobian of the tip origin, rows [v; ω], base-aligned axes.
  Jacobian jacobian(const Eigen::Ref<const Eigen::VectorXd>& q) const;
  /// As above, written into `jacobian`; allocation-free when it is already 6×N.
  void jacobian(const Eigen::Ref<const Eigen::VectorXd>& q, Jacobian& jacobian) const;
  /// Tip pose and Jacobian in one call; allocation-free when `jacobian` is already 6×N.
  void fk_jacobian(const Eigen::Ref<const Eigen::VectorXd>& q, Pose& pose, Jacobian& jacobian) const;

  /// Yoshikawa manipulability √det(J Jᵀ) of the full 6×N Jacobian.
  double manipulability(const Eigen::Ref<const Eigen::VectorXd>& q) const;
  /// Yoshikawa manipulability √det(J_v J_vᵀ) of the translational 3×N rows.
  double manipulability_translational(const Eigen::Ref<const Eigen::VectorXd>& q) const;

  /// Inverse kinematics of the tip: a damped least-squares (Levenberg–Marquardt) solve from `q_seed`
  /// projected onto the joint limits at every step, then seeded random restarts within the limits.
  /// @param target 4×4 pose of the tip in the base frame (rotation orthonormal to 1e-6).
  /// @param q_seed (N) start configuration; clamped into the limits.
  /// @return the status, the best configuration (within limits) and its residual.
  /// @throws std::invalid_argument on a non-finite or non-rigid target, a bad seed or bad options.
  IkResult ik(const Pose& target, const Eigen::Ref<const Eigen::VectorXd>& q_seed,
              const IkOptions& options = IkOptions{}) const;

  /// The same solve in a caller-owned workspace, written into `out` (`out.q` is resized only when it
  /// is not N already): allocation-free when `data` was made for this model and `out.q` has N entries.
  /// Safe to call from several threads on one model, each with its own `data` and `out`.
  /// @return `out.status`. @throws as above, and std::invalid_argument if `data` is sized for another N.
  IkStatus ik(const Pose& target, const Eigen::Ref<const Eigen::VectorXd>& q_seed, const IkOptions& options,
              RobotData& data, IkResult& out) const;

 /// Opaque model (KDL types stay in cpp/src).
  struct Impl;

 private:
  explicit RobotModel(std::shared_ptr<const Impl> impl);
  std::shared_ptr<const Impl> impl_;  // immutable, so copies share it
};

/// Position and rotation-angle distance between two poses, as used by IK and by the tests:
/// {‖p_a − p_b‖ [m], angle of R_a R_bᵀ [rad]}.
struct PoseDistance {
  double position = 0.0;
  double angle = 0.0;
};
/// Distance between two 4×4 poses (no validation; allocation-free).
PoseDistance pose_distance(const Pose& a, const Pose& b);

}  // namespace d2f::kin
