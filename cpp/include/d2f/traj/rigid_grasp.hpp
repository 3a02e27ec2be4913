#pragma once
/// @file
/// Flow-tracking trajectory optimisation under the rigid-grasp dynamics model (paper Sec. III-C
/// "Real-World Domain" and appendix "Real World Planning Details").
///
/// Once the robot holds the object, its n points are fixed in the TCP frame: x̂_t[i] = T_tcp(q_t)·p_i.
/// Variables q_1..q_H (q_0 given). The cost is
///   Σ_t  w_f Σ_{i visible at t} ‖x̂_t[i] − P̃_t[i]‖²  +  w_r C_r(q_t)  +  w_s C_s(q_t, q_{t−1})  +  w_m C_m(q_t)
/// with, as in the paper, w_f = 10, w_r = 100, w_s = 1, w_m = 0.01:
/// - C_r: squared hinge on the joint limits (shrunk by `joint_limit_margin`) and on an optional TCP
///   workspace box;
/// - C_s: ‖p_t − p_{t−1}‖² + ρ·θ(R_t R_{t−1}ᵀ)², the distance between consecutive TCP poses;
/// - C_m: 1 / (m(q_t) + ε), m the Yoshikawa manipulability of the tip (translational by default).
/// A step with no visible point adds no task cost. Gradients are analytic (KDL Jacobians and the
/// kinematic Hessian of the geometric Jacobian). Two solvers: a gradient-based local NLopt algorithm
/// (general purpose), and a Levenberg–Marquardt solver on the cost written as residuals, whose
/// Gauss–Newton normal equations are block-tridiagonal (each step couples only to its neighbours
/// through C_s) and are solved by a block Cholesky in O(H·N³) (issue 19; rigid_grasp_lm.cpp).

#include <d2f/kin/robot_model.hpp>
#include <d2f/traj/block_tridiagonal.hpp>

#include <Eigen/Core>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace d2f::traj {

/// Point sets stacked by step: row t·n + i is point i at step t, (H·n)×3 [m].
using PointRows = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
/// Visibility by step: (H×n), true where the target point is known.
using VisibleMask = Eigen::Matrix<bool, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// The solvers: local NLopt algorithms that use our gradients, and our structured Levenberg–Marquardt
/// (joint limits by projection; needs N ≤ BlockTridiagonal::kMaxBlock).
enum class Algorithm { kLbfgs, kSlsqp, kMma, kTruncatedNewton, kVariableMetric, kLevenbergMarquardt };

/// How the variables start before the solve.
enum class Initialisation {
  kRigidIk,  ///< per step: Kabsch fit of the TCP pose to the visible targets, then IK seeded by the step before
  kHold,     ///< every q_t = q_0
};

/// Which Jacobian rows the manipulability cost measures.
enum class ManipulabilityKind { kTranslational, kFull };

/// Settings of `optimize_rigid_grasp`; defaults are the paper's.
struct RigidGraspOptions {
  double w_f = 10.0;    ///< flow-following weight (paper appendix: w_f = 10)
  double w_r = 100.0;   ///< reachability weight (paper: w_r = 100)
  double w_s = 1.0;     ///< pose-smoothness weight (paper: w_s = 1)
  double w_m = 0.01;    ///< manipulability weight (paper: w_m = 0.01)
  double rotation_weight = 1.0;          ///< ρ in C_s: [m²/rad²] weight of the squared angle
  double joint_limit_margin = 0.0;       ///< [rad] C_r's hinge starts this far inside the limits, ≥ 0
  Eigen::Vector3d workspace_lower = Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity());  ///< [m]
  Eigen::Vector3d workspace_upper = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());   ///< [m]
  ManipulabilityKind manipulability = ManipulabilityKind::kTranslational;
  double manipulability_epsilon = 1e-3;  ///< ε in C_m, > 0
  bool hard_joint_limits = true;         ///< also keep the iterates within the joint limits (NLopt bounds; LM projection)
  Algorithm algorithm = Algorithm::kLevenbergMarquardt;  ///< the default since issue 19 (bench/trajopt.py)
  Initialisation initialisation = Initialisation::kRigidIk;
  int max_evaluations = 2000;  ///< objective evaluations (LM: linearisations), ≥ 1
  int lbfgs_memory = 10;       ///< corrections stored by L-BFGS / variable-metric (NLopt "vector storage"), ≥ 1
  double ftol_rel = 1e-7;      ///< relative cost tolerance, ≥ 0
  double xtol_rel = 1e-7;      ///< relative variable tolerance, ≥ 0
  double max_time = 0.0;       ///< [s], 0 = no limit
  double lm_initial_damping = 1.0;  ///< LM: μ of the first step, relative to diag(JᵀJ), > 0 (bench/trajopt.py)
};

/// How an optimisation ended.
enum class RigidGraspStatus {
  kConverged,       ///< a tolerance was met (NLopt success, ftol, xtol or round-off limited)
  kIterationLimit,  ///< max_evaluations or max_time reached; the best point so far is returned
  kFailed,          ///< NLopt failed (the initial point is returned)
  kInvalidInput,    ///< the problem was rejected before solving; `message` says why
};

/// The cost split into its terms (weighted, summed over steps).
struct CostTerms {
  double flow = 0.0;
  double reachability = 0.0;
  double smoothness = 0.0;
  double manipulability = 0.0;
  double total() const { return flow + reachability + smoothness + manipulability; }
};

/// Result of `optimize_rigid_grasp`.
struct RigidGraspResult {
  RigidGraspStatus status = RigidGraspStatus::kInvalidInput;
  std::string message;                 ///< NLopt's code, or why the input was rejected
  Eigen::MatrixXd q;                   ///< (H×N) optimised q_1..q_H
  std::vector<kin::Pose> tcp_poses;    ///< H TCP poses, T_tcp(q_t)
  int iterations = 0;                  ///< objective evaluations
  CostTerms initial_cost;              ///< at the initialisation
  CostTerms cost;                      ///< at the result
  Eigen::VectorXd mean_point_error;    ///< (H) [m] mean ‖x̂_t[i] − P̃_t[i]‖ over visible i; NaN where none
  double solve_time = 0.0;             ///< [s] initialisation and solve
  bool success() const { return status == RigidGraspStatus::kConverged; }
};

/// The objective alone (for tests and for callers that run their own solver). Holds a copy of the
/// robot and a workspace sized at construction; `evaluate` does not allocate.
class RigidGraspObjective {
 public:
  /// @param robot the arm; the tip is the TCP. @param q0 (N) start configuration.
  /// @param points_tcp (n×3) [m] object points in the TCP frame. @param target (H·n×3) [m], see PointRows.
  /// @param visible (H×n). @throws std::invalid_argument on mismatched shapes, NaN, n = 0, H < 2,
  ///   no visible entry at all, or bad options; the message names the argument.
  RigidGraspObjective(const kin::RobotModel& robot, const Eigen::Ref<const Eigen::VectorXd>& q0,
                      const Eigen::Ref<const PointRows>& points_tcp, const Eigen::Ref<const PointRows>& target,
                      const Eigen::Ref<const VisibleMask>& visible, const RigidGraspOptions& options);
  RigidGraspObjective(RigidGraspObjective&&) noexcept;
  RigidGraspObjective& operator=(RigidGraspObjective&&) noexcept;
  ~RigidGraspObjective();

  int steps() const;      ///< H
  int dof() const;        ///< N
  int variables() const;  ///< H·N
  /// Cost at x = [q_1; …; q_H] (H·N); writes the gradient into `grad` when it is not null (H·N).
  double evaluate(const double* x, double* grad, CostTerms* terms = nullptr);
  /// The initial guess chosen by `options.initialisation`, (H·N).
  Eigen::VectorXd initial_guess();
  /// (H) mean point error per step at x [m]; NaN where no point is visible.
  Eigen::VectorXd mean_point_error(const double* x);

  /// Number of residuals M: 3 per visible target entry, then per step 3 workspace hinges, 6
  /// smoothness, N joint hinges and 1 manipulability residual (inactive hinges are zero).
  int residual_count() const;
  /// The cost as residuals: r (M) with ‖r‖² = evaluate(x), and their Jacobian (M × H·N) when
  /// `jacobian` is not null. Stacks every residual (for tests and for other least-squares solvers); allocates.
  void residuals(const double* x, Eigen::VectorXd& r, Eigen::MatrixXd* jacobian = nullptr);
  /// The Gauss–Newton normal equations at x without forming the residuals: `hessian` ← JᵀJ (H blocks
  /// of N; resized never — it must be H×N already), `gradient` ← Jᵀr. Returns the cost. Allocation-free
  /// when `gradient` has H·N entries. @throws std::invalid_argument if `hessian` has the wrong shape.
  double normal_equations(const double* x, BlockTridiagonal& hessian, Eigen::VectorXd& gradient,
                          CostTerms* terms = nullptr);

  struct Impl;

 private:
  friend struct ObjectiveAccess;  // the solvers in cpp/src/traj
  std::unique_ptr<Impl> impl_;
};

/// Optimises q_1..q_H so that the grasped points follow the target flow. Expected failures are a
/// status (an invalid problem gives `kInvalidInput` with a message), never an exception.
RigidGraspResult optimize_rigid_grasp(const kin::RobotModel& robot, const Eigen::Ref<const Eigen::VectorXd>& q0,
                                      const Eigen::Ref<const PointRows>& points_tcp,
                                      const Eigen::Ref<const PointRows>& target,
                                      const Eigen::Ref<const VisibleMask>& visible,
                                      const RigidGraspOptions& options = RigidGraspOptions{});

}  // namespace d2f::traj
