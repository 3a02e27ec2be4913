// The rigid-grasp flow-tracking cost (paper appendix "Real World Planning Details") as a nonlinear
// least-squares problem, and a structured Levenberg–Marquardt solver for it (issue 19).
//
// Residuals, per step t (cost = Σ r²; each term's weight enters as its square root):
//   flow            √w_f (R_t p_i + p_t − y_i)                 per visible point i (3 each)
//   workspace hinge √w_r (p_t,k − bound_k)                      per axis k outside the TCP box
//   smoothness      √w_s [p_t − p_{t−1}; √ρ φ_t], φ_t = log(R_t R_{t−1}ᵀ)
//   joint hinge     √w_r (q_t,j − bound_j)                      per joint outside [lower+margin, upper−margin]
//   manipulability  √(w_m / (m(q_t) + ε))
// In the TCP twist δ = (δp, δω) (base-aligned, as the geometric Jacobian's rows), the flow residual
// moves by √w_f (δp − [a_i]× δω), a_i = R_t p_i; its Gauss–Newton block Σ_i A_iᵀA_i =
// [[m I, −[s]×], [[s]×, (Σ‖p_i‖²) I − R (Σ p_i p_iᵀ) Rᵀ]], s = R Σ p_i, comes from per-step moments
// in O(1) — the same normal equations as stacking the 3·m point residuals, without forming them. The
// smoothness residual moves by √ρ (J_l⁻¹(φ) δω_t − J_r⁻¹(φ) δω_{t−1}) (the SO(3) inverse left/right
// Jacobians), so it couples step t to t−1 only: JᵀJ is block-tridiagonal with N×N blocks.
//
// The solver: Levenberg–Marquardt with Moré's scaling (the damping is μ·D, D the running maximum of
// diag(JᵀJ) — MINPACK's lmder) and Nielsen's update of μ from the gain ratio (Madsen, Nielsen &
// Tingleff, "Methods for non-linear least squares problems", 2004, §3.2); each step solves the
// damped normal equations with the block Cholesky of BlockTridiagonal. Joint limits are kept by
// projection: a variable at a bound whose descent direction points outward is held fixed for the step
// (its row and column leave the system), the step is clipped into the box, and the gain ratio is
// measured on the clipped step.

#include <d2f/core/check.hpp>
#include <d2f/traj/block_tridiagonal.hpp>
#include <d2f/traj/rigid_grasp.hpp>

#include "rigid_grasp_problem.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace d2f::traj {
namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return s;
}

// J_l⁻¹(φ) of SO(3): I − ½Φ + (1/θ² − (1 + cos θ)/(2θ sin θ)) Φ², Φ = [φ]× (Barfoot, "State
// Estimation for Robotics", eq. 7.45); the series 1/12 + θ²/720 near 0. J_r⁻¹(φ) = J_l⁻¹(−φ).
Eigen::Matrix3d inverse_left_jacobian(const Eigen::Vector3d& phi) {
  const double theta = phi.norm();
  const Eigen::Matrix3d p = skew(phi);
  const double c = theta < 1e-4 ? 1.0 / 12.0 + theta * theta / 720.0
                                 : 1.0 / (theta * theta) - (1.0 + std::cos(theta)) / (2.0 * theta * std::sin(theta));
  return Eigen::Matrix3d::Identity() - 0.5 * p + c * p * p;
}

// The rotation log of R_t R_{t−1}ᵀ as an axis-angle vector.
Eigen::Vector3d log_relative(const kin::Pose& a, const kin::Pose& b) {
  const Eigen::Matrix3d r = a.block<3, 3>(0, 0) * b.block<3, 3>(0, 0).transpose();
  const Eigen::AngleAxisd aa(r);
  return aa.axis() * aa.angle();
}

constexpr int kMaxDof = RigidGraspObjective::Impl::kin_max_dof;

}  // namespace

double linearize(RigidGraspObjective::Impl& w, const double* x, BlockTridiagonal& hess, double* g, CostTerms* terms) {
  const RigidGraspOptions& o = w.opt;
  const int h = w.h, dof = w.dof;
  CostTerms c;
  for (int t = 0; t < h; ++t) w.robot.fk_jacobian(Eigen::Map<const Eigen::VectorXd>(x + t * dof, dof), w.poses[t], w.jacs[t]);
  hess.set_zero();
  Eigen::Map<Eigen::VectorXd> grad(g, h * dof);
  grad.setZero();

  Matrix6d wt, coupling;
  Vector6d gt;
  Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::ColMajor, 6, kMaxDof> wj(6, dof);
  const double sw_s = std::sqrt(o.w_s), sqrt_rho = std::sqrt(o.rotation_weight);
  // W and the twist gradient of step t collect the flow, the workspace hinge, and the smoothness
  // residuals of both pairs the step is in; the pair (t, t−1) also gives the coupling block.
  std::vector<Matrix6d>& w_twist = w.lm_w;
  std::vector<Vector6d>& g_twist = w.twist_grad;
  for (int t = 0; t < h; ++t) {
    w_twist[t].setZero();
    g_twist[t].setZero();
  }
  for (int t = 0; t < h; ++t) {
    const Eigen::Matrix3d r = w.poses[t].block<3, 3>(0, 0);
    const Eigen::Vector3d p = w.poses[t].block<3, 1>(0, 3);
    wt = w_twist[t];
    gt = g_twist[t];
    const Moments& mo = w.moments[t];
    if (o.w_f > 0.0 && mo.count > 0) {
      const Eigen::Vector3d rsp = r * mo.sum_p;
      const Eigen::Matrix3d mm = r * mo.m.transpose();
      c.flow += o.w_f * (mo.c + mo.count * p.squaredNorm() + 2.0 * p.dot(rsp) - 2.0 * mm.trace() - 2.0 * p.dot(mo.sum_y));
      gt.head<3>() += o.w_f * (mo.count * p + rsp - mo.sum_y);
      const Eigen::Vector3d vee(mm(1, 2) - mm(2, 1), mm(2, 0) - mm(0, 2), mm(0, 1) - mm(1, 0));
      gt.tail<3>() += o.w_f * (rsp.cross(p) - vee);
      const Eigen::Matrix3d s = skew(rsp);
      wt.topLeftCorner<3, 3>().diagonal().array() += o.w_f * mo.count;
      wt.topRightCorner<3, 3>() -= o.w_f * s;
      wt.bottomLeftCorner<3, 3>() += o.w_f * s;
      wt.bottomRightCorner<3, 3>() +=
          o.w_f * (mo.pp.trace() * Eigen::Matrix3d::Identity() - r * mo.pp * r.transpose());
    }
    if (o.w_r > 0.0) {
      for (int k = 0; k < 3; ++k) {
        const double bound = p[k] < o.workspace_lower[k] ? o.workspace_lower[k]
                             : p[k] > o.workspace_upper[k] ? o.workspace_upper[k]
                                                           : p[k];
        if (bound == p[k]) continue;
        const double d = p[k] - bound;
        c.reachability += o.w_r * d * d;
        gt[k] += o.w_r * d;
        wt(k, k) += o.w_r;
      }
    }
    if (o.w_s > 0.0) {
      const kin::Pose& prev = t == 0 ? w.pose0 : w.poses[t - 1];
      const Eigen::Vector3d dp = p - prev.block<3, 1>(0, 3);
      const Eigen::Vector3d phi = log_relative(w.poses[t], prev);
      c.smoothness += o.w_s * (dp.squaredNorm() + o.rotation_weight * phi.squaredNorm());
      // r_s = √w_s [dp; √ρ φ]; ∂r_s/∂δ_t = √w_s A, ∂r_s/∂δ_{t−1} = −√w_s B, A = diag(I, √ρ J_l⁻¹),
      // B = diag(I, √ρ J_r⁻¹).
      Matrix6d a = Matrix6d::Identity(), b = Matrix6d::Identity();
      const Eigen::Matrix3d jl = inverse_left_jacobian(phi);
      a.bottomRightCorner<3, 3>() = sqrt_rho * jl;
      b.bottomRightCorner<3, 3>() = sqrt_rho * jl.transpose();  // J_r⁻¹(φ) = J_l⁻¹(−φ) = J_l⁻¹(φ)ᵀ
      Vector6d rs;
      rs.head<3>() = sw_s * dp;
      rs.tail<3>() = sw_s * sqrt_rho * phi;
      wt.noalias() += o.w_s * a.transpose() * a;
      gt.noalias() += sw_s * a.transpose() * rs;
      if (t > 0) {
        w_twist[t - 1].noalias() += o.w_s * b.transpose() * b;
        g_twist[t - 1].noalias() -= sw_s * b.transpose() * rs;
        coupling.noalias() = -o.w_s * a.transpose() * b;
        // H_{t,t−1} = J_tᵀ C J_{t−1}.
        wj.noalias() = coupling * w.jacs[t - 1];
        hess.lower(t).noalias() = w.jacs[t].transpose() * wj;
      }
    }
    w_twist[t] = wt;
    g_twist[t] = gt;
  }
  // The step's own blocks, now that the smoothness pair (t+1, t) has added to step t as well.
  for (int t = 0; t < h; ++t) {
    wj.noalias() = w_twist[t] * w.jacs[t];
    hess.diagonal(t).noalias() = w.jacs[t].transpose() * wj;
    grad.segment(t * dof, dof).noalias() = w.jacs[t].transpose() * g_twist[t];
  }
  if (o.w_r > 0.0) {
    for (int t = 0; t < h; ++t) {
      for (int j = 0; j < dof; ++j) {
        const double q = x[t * dof + j];
        double d = 0.0;
        if (q < w.hinge_lower[j]) d = q - w.hinge_lower[j];
        if (q > w.hinge_upper[j]) d = q - w.hinge_upper[j];
        if (d == 0.0) continue;
        c.reachability += o.w_r * d * d;
        grad[t * dof + j] += o.w_r * d;
        hess.diagonal(t)(j, j) += o.w_r;
      }
    }
  }
  if (o.w_m > 0.0) {
    double dm[kMaxDof];
    BlockTridiagonal::Segment dr(dof);
    for (int t = 0; t < h; ++t) {
      const double m = o.manipulability == ManipulabilityKind::kTranslational ? w.manipulability<3>(w.jacs[t], dm)
                                                                             : w.manipulability<6>(w.jacs[t], dm);
      const double inv = 1.0 / (m + o.manipulability_epsilon);
      const double rm = std::sqrt(o.w_m * inv);
      c.manipulability += o.w_m * inv;
      // ∂r_m/∂q = −½ √w_m (m + ε)^(−3/2) ∂m/∂q.
      const double scale = -0.5 * rm * inv;
      for (int k = 0; k < dof; ++k) dr[k] = scale * dm[k];
      hess.diagonal(t).noalias() += dr * dr.transpose();
      grad.segment(t * dof, dof) += rm * dr;
    }
  }
  if (terms != nullptr) *terms = c;
  return c.total();
}

int RigidGraspObjective::residual_count() const {
  const Impl& w = *impl_;
  int visible = 0;
  for (const Moments& mo : w.moments) visible += mo.count;
  return 3 * visible + w.h * (3 + 6 + w.dof + 1);
}

void RigidGraspObjective::residuals(const double* x, Eigen::VectorXd& r, Eigen::MatrixXd* jacobian) {
  Impl& w = *impl_;
  const RigidGraspOptions& o = w.opt;
  const int h = w.h, dof = w.dof, nv = h * dof;
  r.setZero(residual_count());
  if (jacobian != nullptr) jacobian->setZero(r.size(), nv);
  for (int t = 0; t < h; ++t) w.robot.fk_jacobian(Eigen::Map<const Eigen::VectorXd>(x + t * dof, dof), w.poses[t], w.jacs[t]);
  const double sw_f = std::sqrt(o.w_f), sw_r = std::sqrt(o.w_r), sw_s = std::sqrt(o.w_s), sqrt_rho = std::sqrt(o.rotation_weight);
  int row = 0;
  Eigen::Matrix<double, 3, 6> a;
  for (int t = 0; t < h; ++t) {
    const Eigen::Matrix3d rot = w.poses[t].block<3, 3>(0, 0);
    const Eigen::Vector3d p = w.poses[t].block<3, 1>(0, 3);
    const auto cols = [&](int step) { return Eigen::seqN(step * dof, dof); };
    for (int i = 0; i < w.n; ++i) {  // flow
      if (!w.visible(t, i)) continue;
      const Eigen::Vector3d ai = rot * w.points.row(i).transpose();
      r.segment<3>(row) = sw_f * (ai + p - w.target.row(t * w.n + i).transpose());
      if (jacobian != nullptr) {
        a << Eigen::Matrix3d::Identity(), -skew(ai);
        (*jacobian)(Eigen::seqN(row, 3), cols(t)) = sw_f * a * w.jacs[t];
      }
      row += 3;
    }
    for (int k = 0; k < 3; ++k, ++row) {  // workspace hinge
      const double bound = p[k] < o.workspace_lower[k] ? o.workspace_lower[k]
                           : p[k] > o.workspace_upper[k] ? o.workspace_upper[k]
                                                         : p[k];
      r[row] = sw_r * (p[k] - bound);
      if (jacobian != nullptr && bound != p[k]) (*jacobian)(row, cols(t)) = sw_r * w.jacs[t].row(k);
    }
    {  // smoothness
      const kin::Pose& prev = t == 0 ? w.pose0 : w.poses[t - 1];
      const Eigen::Vector3d phi = log_relative(w.poses[t], prev);
      r.segment<3>(row) = sw_s * (p - prev.block<3, 1>(0, 3));
      r.segment<3>(row + 3) = sw_s * sqrt_rho * phi;
      if (jacobian != nullptr) {
        const Eigen::Matrix3d jl = inverse_left_jacobian(phi);
        (*jacobian)(Eigen::seqN(row, 3), cols(t)) = sw_s * w.jacs[t].topRows<3>();
        (*jacobian)(Eigen::seqN(row + 3, 3), cols(t)) = sw_s * sqrt_rho * jl * w.jacs[t].bottomRows<3>();
        if (t > 0) {
          (*jacobian)(Eigen::seqN(row, 3), cols(t - 1)) = -sw_s * w.jacs[t - 1].topRows<3>();
          (*jacobian)(Eigen::seqN(row + 3, 3), cols(t - 1)) = -sw_s * sqrt_rho * jl.transpose() * w.jacs[t - 1].bottomRows<3>();
        }
      }
      row += 6;
    }
    for (int j = 0; j < dof; ++j, ++row) {  // joint hinge
      const double q = x[t * dof + j];
      double d = 0.0;
      if (q < w.hinge_lower[j]) d = q - w.hinge_lower[j];
      if (q > w.hinge_upper[j]) d = q - w.hinge_upper[j];
      r[row] = sw_r * d;
      if (jacobian != nullptr && d != 0.0) (*jacobian)(row, t * dof + j) = sw_r;
    }
    {  // manipulability
      double dm[kMaxDof];
      const double m = o.manipulability == ManipulabilityKind::kTranslational ? w.manipulability<3>(w.jacs[t], dm)
                                                                             : w.manipulability<6>(w.jacs[t], dm);
      const double inv = 1.0 / (m + o.manipulability_epsilon);
      r[row] = std::sqrt(o.w_m * inv);
      if (jacobian != nullptr) {
        for (int k = 0; k < dof; ++k) (*jacobian)(row, t * dof + k) = -0.5 * r[row] * inv * dm[k];
      }
      ++row;
    }
  }
}

double RigidGraspObjective::normal_equations(const double* x, BlockTridiagonal& hessian, Eigen::VectorXd& gradient,
                                             CostTerms* terms) {
  Impl& w = *impl_;
  if (hessian.blocks() != w.h || hessian.block_size() != w.dof) {
    throw std::invalid_argument("normal_equations: the BlockTridiagonal must have H blocks of size N");
  }
  if (gradient.size() != w.h * w.dof) gradient.resize(w.h * w.dof);
  return linearize(w, x, hessian, gradient.data(), terms);
}

namespace {

// Variables at a bound whose descent direction (−g) points out of the box are held for the step:
// their row and column leave the system (unit diagonal, zero gradient), so the solve gives them δ = 0.
int hold_binding(BlockTridiagonal& hess, Eigen::VectorXd& g, const Eigen::VectorXd& x, const Eigen::VectorXd& lb,
                 const Eigen::VectorXd& ub) {
  const int h = hess.blocks(), n = hess.block_size();
  int held = 0;
  for (int t = 0; t < h; ++t) {
    for (int k = 0; k < n; ++k) {
      const int i = t * n + k;
      const bool out = (x[i] <= lb[i] && g[i] > 0.0) || (x[i] >= ub[i] && g[i] < 0.0);
      if (!out) continue;
      ++held;
      g[i] = 0.0;
      hess.diagonal(t).row(k).setZero();
      hess.diagonal(t).col(k).setZero();
      hess.diagonal(t)(k, k) = 1.0;
      if (t > 0) hess.lower(t).row(k).setZero();
      if (t + 1 < h) hess.lower(t + 1).col(k).setZero();
    }
  }
  return held;
}

}  // namespace

void solve_levenberg_marquardt(RigidGraspObjective::Impl& w, Eigen::VectorXd& x, const Eigen::VectorXd& lb,
                               const Eigen::VectorXd& ub, bool bounded, RigidGraspResult& result) {
  const RigidGraspOptions& o = w.opt;
  const auto t0 = std::chrono::steady_clock::now();
  const int h = w.h, dof = w.dof, nv = h * dof;
  // Workspace: everything the iterations touch is sized here.
  BlockTridiagonal hess(h, dof), hess_trial(h, dof);
  Eigen::VectorXd g(nv), g_trial(nv), step(nv), x_trial(nv), damping(nv), scale = Eigen::VectorXd::Zero(nv), hs(nv);
  CostTerms terms;

  double cost = linearize(w, x.data(), hess, g.data(), &terms);
  int evaluations = 1;
  double mu = o.lm_initial_damping, nu = 2.0;
  result.status = RigidGraspStatus::kIterationLimit;
  result.message = "max_evaluations reached";
  if (!std::isfinite(cost)) {
    result.status = RigidGraspStatus::kFailed;
    result.message = "the cost is not finite at the initial point";
    result.iterations = evaluations;
    return;
  }
  while (true) {
    if (bounded) hold_binding(hess, g, x, lb, ub);
    if (g.lpNorm<Eigen::Infinity>() <= 1e-14 * (1.0 + cost)) {
      result.status = RigidGraspStatus::kConverged;
      result.message = "gradient vanished";
      break;
    }
    for (int t = 0; t < h; ++t) {
      for (int k = 0; k < dof; ++k) scale[t * dof + k] = std::max(scale[t * dof + k], hess.diagonal(t)(k, k));
    }
    const double floor = 1e-12 * std::max(1.0, scale.maxCoeff());
    if (evaluations >= o.max_evaluations) break;
    if (o.max_time > 0.0 && std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > o.max_time) {
      result.message = "max_time reached";
      break;
    }
    damping = mu * scale.cwiseMax(floor);
    if (!hess.factorize(damping.data())) {  // not positive definite at this damping: raise it
      mu *= nu;
      nu *= 2.0;
      if (mu > 1e20) {
        result.status = RigidGraspStatus::kFailed;
        result.message = "the damped normal equations stay indefinite";
        break;
      }
      continue;
    }
    hess.solve(g.data(), step.data());
    step = -step;
    x_trial = x + step;
    if (bounded) x_trial = x_trial.cwiseMax(lb).cwiseMin(ub);
    step = x_trial - x;
    if (step.norm() <= o.xtol_rel * (x.norm() + o.xtol_rel)) {
      result.status = RigidGraspStatus::kConverged;
      result.message = "xtol_rel reached";
      break;
    }
    // Predicted decrease of the Gauss–Newton model ‖r + Jδ‖² on the (clipped) step: −(2gᵀδ + δᵀHδ).
    hess.multiply(step.data(), hs.data());
    const double predicted = -(2.0 * g.dot(step) + step.dot(hs));
    const double cost_trial = linearize(w, x_trial.data(), hess_trial, g_trial.data(), &terms);
    ++evaluations;
    const double actual = cost - cost_trial;
    const double rho = predicted > 0.0 ? actual / predicted : -1.0;
    if (std::isfinite(cost_trial) && rho > 1e-4) {
      x.swap(x_trial);
      g.swap(g_trial);
      std::swap(hess, hess_trial);
      const double previous = cost;
      cost = cost_trial;
      mu *= std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * rho - 1.0, 3));
      nu = 2.0;
      if (actual <= o.ftol_rel * previous) {
        result.status = RigidGraspStatus::kConverged;
        result.message = "ftol_rel reached";
        break;
      }
    } else {
      // Rejected: the accepted point's linearisation is still in hess/g (hold_binding changed only
      // rows already at a bound, which it will set the same way again).
      mu *= nu;
      nu *= 2.0;
      if (mu > 1e20) {
        result.status = RigidGraspStatus::kConverged;
        result.message = "no further decrease (damping at its limit)";
        break;
      }
    }
  }
  result.iterations = evaluations;
}

}  // namespace d2f::traj
