#pragma once
// The rigid-grasp flow-tracking problem shared by its two solvers (internal to cpp/src/traj): the
// NLopt driver (rigid_grasp.cpp) uses the cost and gradient, the Levenberg–Marquardt solver
// (rigid_grasp_lm.cpp) the residuals' Gauss–Newton normal equations built from the same workspace.

#include <d2f/kin/robot_model.hpp>
#include <d2f/traj/rigid_grasp.hpp>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <vector>

namespace d2f::traj {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

// Per-step sufficient statistics of the visible targets: the task cost and its gradient need nothing else.
struct Moments {
  int count = 0;
  Eigen::Vector3d sum_p = Eigen::Vector3d::Zero();  // Σ p_i (TCP frame)
  Eigen::Vector3d sum_y = Eigen::Vector3d::Zero();  // Σ y_i (targets)
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();      // Σ y_i p_iᵀ
  Eigen::Matrix3d pp = Eigen::Matrix3d::Zero();     // Σ p_i p_iᵀ (the Gauss–Newton matrix of the flow term)
  double c = 0.0;                                   // Σ ‖p_i‖² + ‖y_i‖²
};

struct RigidGraspObjective::Impl {
  kin::RobotModel robot;
  RigidGraspOptions opt;
  int h = 0, dof = 0, n = 0;
  Eigen::VectorXd q0;
  PointRows points;  // n×3, TCP frame
  PointRows target;  // (H·n)×3
  VisibleMask visible;
  Eigen::VectorXd hinge_lower, hinge_upper;  // joint limits shrunk by the margin
  kin::Pose pose0;
  std::vector<Moments> moments;  // per step
  // Workspace: sized here, reused by every evaluation.
  std::vector<kin::Pose> poses;
  std::vector<kin::Jacobian> jacs;
  std::vector<Vector6d> twist_grad;  // ∂cost/∂(δp, δω) of each step's TCP (LM: Jᵀr in twist space)
  std::vector<Matrix6d> lm_w;        // LM: the Gauss–Newton matrix of each step's TCP twist
  Eigen::Matrix<double, Eigen::Dynamic, 6> b;  // N×6 (or N×3 used): Jᵀ (J Jᵀ)⁻¹
  kin::RobotData robot_data;                   // the initial guess's IK workspace
  kin::IkResult ik_result;

  Impl(const kin::RobotModel& r, const RigidGraspOptions& o) : robot(r), opt(o), robot_data(r) {}

  // Yoshikawa manipulability m of rows [0, rows) of J, and optionally ∂m/∂q (N) through the kinematic
  // Hessian of the geometric Jacobian (revolute joints): for k ≤ j, ∂J_j/∂q_k = [a_k × v_j; a_k × a_j],
  // for k > j, ∂J_j/∂q_k = [a_j × v_k; 0], a_j = ω-column j. ∂m/∂q_k = m·tr(H_k Jᵀ A⁻¹), A = J Jᵀ.
  template <int Rows>
  double manipulability(const kin::Jacobian& j, double* dm) {
    using MatA = Eigen::Matrix<double, Rows, Rows>;
    MatA a;
    a.noalias() = j.topRows<Rows>() * j.topRows<Rows>().transpose();
    const double det = a.determinant();
    const double m = std::sqrt(std::max(0.0, det));
    if (dm == nullptr) return m;
    if (m < 1e-12) {
      for (int k = 0; k < dof; ++k) dm[k] = 0.0;
      return m;
    }
    const MatA a_inv = a.inverse();
    b.leftCols<Rows>().noalias() = j.topRows<Rows>().transpose() * a_inv;
    for (int k = 0; k < dof; ++k) {
      const Eigen::Vector3d ak = j.block<3, 1>(3, k);
      double s = 0.0;
      for (int c = 0; c < dof; ++c) {
        const Eigen::Vector3d ac = j.block<3, 1>(3, c);
        const Eigen::Vector3d dv = k <= c ? ak.cross(j.block<3, 1>(0, c)).eval() : ac.cross(j.block<3, 1>(0, k)).eval();
        s += dv.dot(b.block<1, 3>(c, 0));
        if (Rows == 6 && k < c) s += ak.cross(ac).dot(b.block<1, 3>(c, 3));
      }
      dm[k] = m * s;
    }
    return m;
  }

  double evaluate(const double* x, double* grad, CostTerms* terms) {
    CostTerms c;
    for (int t = 0; t < h; ++t) {
      robot.fk_jacobian(Eigen::Map<const Eigen::VectorXd>(x + t * dof, dof), poses[t], jacs[t]);
      twist_grad[t].setZero();
    }
    // Task: w_f Σ_visible ‖R p_i + p − y_i‖², from the per-step moments (exact, O(1) per step):
    //   Σ‖r_i‖² = c + m‖p‖² + 2 p·(R S_p) − 2 tr(Rᵀ M) − 2 p·S_y,
    //   ∂/∂δp = 2 Σ r_i = 2 (m p + R S_p − S_y),
    //   ∂/∂δω = 2 Σ (R p_i) × r_i = 2 ((R S_p) × p − vee(R Mᵀ)), vee(W) = Σ a_i × b_i for W = Σ a_i b_iᵀ.
    if (opt.w_f > 0.0) {
      for (int t = 0; t < h; ++t) {
        const Moments& mo = moments[t];
        if (mo.count == 0) continue;  // a step with no visible point adds no task cost
        const Eigen::Matrix3d r = poses[t].block<3, 3>(0, 0);
        const Eigen::Vector3d p = poses[t].block<3, 1>(0, 3);
        const Eigen::Vector3d rsp = r * mo.sum_p;
        const Eigen::Matrix3d w = r * mo.m.transpose();
        const double sum = mo.c + mo.count * p.squaredNorm() + 2.0 * p.dot(rsp) - 2.0 * w.trace() - 2.0 * p.dot(mo.sum_y);
        c.flow += opt.w_f * sum;
        twist_grad[t].head<3>() += 2.0 * opt.w_f * (mo.count * p + rsp - mo.sum_y);
        const Eigen::Vector3d vee(w(1, 2) - w(2, 1), w(2, 0) - w(0, 2), w(0, 1) - w(1, 0));
        twist_grad[t].tail<3>() += 2.0 * opt.w_f * (rsp.cross(p) - vee);
      }
    }
    // Reachability, workspace part: squared hinge on the TCP position.
    if (opt.w_r > 0.0) {
      for (int t = 0; t < h; ++t) {
        for (int k = 0; k < 3; ++k) {
          const double pk = poses[t](k, 3);
          if (pk < opt.workspace_lower[k]) {
            const double d = opt.workspace_lower[k] - pk;
            c.reachability += opt.w_r * d * d;
            twist_grad[t][k] -= 2.0 * opt.w_r * d;
          } else if (pk > opt.workspace_upper[k]) {
            const double d = pk - opt.workspace_upper[k];
            c.reachability += opt.w_r * d * d;
            twist_grad[t][k] += 2.0 * opt.w_r * d;
          }
        }
      }
    }
    // Smoothness: w_s (‖p_t − p_{t−1}‖² + ρ θ²), θ the angle of R_t R_{t−1}ᵀ. With φ = log(R_t R_{t−1}ᵀ),
    // ∂θ²/∂δω_t = 2φ and ∂θ²/∂δω_{t−1} = −2φ (φ is fixed by the left Jacobian of SO(3)).
    if (opt.w_s > 0.0) {
      for (int t = 0; t < h; ++t) {
        const kin::Pose& prev = t == 0 ? pose0 : poses[t - 1];
        const Eigen::Vector3d dp = poses[t].block<3, 1>(0, 3) - prev.block<3, 1>(0, 3);
        const Eigen::Matrix3d r_rel = poses[t].block<3, 3>(0, 0) * prev.block<3, 3>(0, 0).transpose();
        const Eigen::AngleAxisd aa(r_rel);
        const Eigen::Vector3d phi = aa.axis() * aa.angle();
        c.smoothness += opt.w_s * (dp.squaredNorm() + opt.rotation_weight * phi.squaredNorm());
        Vector6d g;
        g.head<3>() = 2.0 * opt.w_s * dp;
        g.tail<3>() = 2.0 * opt.w_s * opt.rotation_weight * phi;
        twist_grad[t] += g;
        if (t > 0) twist_grad[t - 1] -= g;
      }
    }
    if (grad != nullptr) {
      for (int t = 0; t < h; ++t) {
        Eigen::Map<Eigen::VectorXd>(grad + t * dof, dof).noalias() = jacs[t].transpose() * twist_grad[t];
      }
    }
    // Reachability, joint part: squared hinge outside [lower + margin, upper − margin].
    if (opt.w_r > 0.0) {
      for (int t = 0; t < h; ++t) {
        for (int j = 0; j < dof; ++j) {
          const double q = x[t * dof + j];
          double d = 0.0;
          if (q < hinge_lower[j]) d = q - hinge_lower[j];
          if (q > hinge_upper[j]) d = q - hinge_upper[j];
          if (d != 0.0) {
            c.reachability += opt.w_r * d * d;
            if (grad != nullptr) grad[t * dof + j] += 2.0 * opt.w_r * d;
          }
        }
      }
    }
    // Manipulability: w_m / (m + ε).
    if (opt.w_m > 0.0) {
      double dm[kin_max_dof];
      for (int t = 0; t < h; ++t) {
        double* dm_ptr = grad != nullptr ? dm : nullptr;
        const double m = opt.manipulability == ManipulabilityKind::kTranslational ? manipulability<3>(jacs[t], dm_ptr)
                                                                                 : manipulability<6>(jacs[t], dm_ptr);
        const double inv = 1.0 / (m + opt.manipulability_epsilon);
        c.manipulability += opt.w_m * inv;
        if (grad != nullptr) {
          for (int k = 0; k < dof; ++k) grad[t * dof + k] -= opt.w_m * inv * inv * dm[k];
        }
      }
    }
    if (terms != nullptr) *terms = c;
    return c.total();
  }

  static constexpr int kin_max_dof = 32;
};

// The solvers' way to the objective's workspace.
struct ObjectiveAccess {
  static RigidGraspObjective::Impl& impl(RigidGraspObjective& o) { return *o.impl_; }
};

// Gauss–Newton normal equations of the cost written as residuals r(x) (cost = ‖r‖²) at x: H = JᵀJ
// (block-tridiagonal, N×N blocks per step) and g = Jᵀr (half the cost gradient). Returns the cost,
// split into `terms` when not null. Allocation-free. Defined in rigid_grasp_lm.cpp.
double linearize(RigidGraspObjective::Impl& w, const double* x, class BlockTridiagonal& hess, double* g,
                 CostTerms* terms);

// Levenberg–Marquardt on the normal equations from x (in place); bounds lb/ub by projection when
// `bounded`. Sets the iterations, status and message of `result`. Defined in rigid_grasp_lm.cpp.
void solve_levenberg_marquardt(RigidGraspObjective::Impl& w, Eigen::VectorXd& x, const Eigen::VectorXd& lb,
                               const Eigen::VectorXd& ub, bool bounded, RigidGraspResult& result);

}  // namespace d2f::traj
