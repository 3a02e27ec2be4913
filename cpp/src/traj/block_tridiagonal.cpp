// Block Cholesky (block Thomas) factorisation of a symmetric block-tridiagonal matrix.

#include <d2f/traj/block_tridiagonal.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace d2f::traj {

BlockTridiagonal::BlockTridiagonal(int blocks, int block_size) : h_(blocks), n_(block_size) {
  if (blocks < 1) throw std::invalid_argument("BlockTridiagonal needs at least one block, got " + std::to_string(blocks));
  if (block_size < 1 || block_size > kMaxBlock) {
    throw std::invalid_argument("BlockTridiagonal block size must be in [1, " + std::to_string(kMaxBlock) + "], got " +
                                std::to_string(block_size));
  }
  const std::size_t values = static_cast<std::size_t>(h_) * n_ * n_;
  diag_.assign(values, 0.0);
  low_.assign(values, 0.0);
  factor_.assign(values, 0.0);
  coupling_.assign(values, 0.0);
}

void BlockTridiagonal::set_zero() {
  std::fill(diag_.begin(), diag_.end(), 0.0);
  std::fill(low_.begin(), low_.end(), 0.0);
}

void BlockTridiagonal::multiply(const double* x, double* y) const {
  using Map = Eigen::Map<const Eigen::VectorXd>;
  using MapOut = Eigen::Map<Eigen::VectorXd>;
  for (int t = 0; t < h_; ++t) {
    MapOut yt(y + t * n_, n_);
    yt.noalias() = diagonal(t) * Map(x + t * n_, n_);
    if (t > 0) yt.noalias() += lower(t) * Map(x + (t - 1) * n_, n_);
    if (t + 1 < h_) yt.noalias() += lower(t + 1).transpose() * Map(x + (t + 1) * n_, n_);
  }
}

Eigen::MatrixXd BlockTridiagonal::dense() const {
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(size(), size());
  for (int t = 0; t < h_; ++t) {
    a.block(t * n_, t * n_, n_, n_) = diagonal(t);
    if (t > 0) {
      a.block(t * n_, (t - 1) * n_, n_, n_) = lower(t);
      a.block((t - 1) * n_, t * n_, n_, n_) = lower(t).transpose();
    }
  }
  return a;
}

namespace {

// In-place Cholesky of the lower triangle of `a` (the upper one is left as it was): a = L Lᵀ. False
// when a pivot is not positive (as Eigen::LLT's NumericalIssue).
bool cholesky_lower(BlockTridiagonal::BlockMap a) {
  const int n = static_cast<int>(a.rows());
  for (int j = 0; j < n; ++j) {
    double d = a(j, j);
    for (int k = 0; k < j; ++k) d -= a(j, k) * a(j, k);
    if (!(d > 0.0)) return false;
    const double l = std::sqrt(d);
    a(j, j) = l;
    for (int i = j + 1; i < n; ++i) {
      double s = a(i, j);
      for (int k = 0; k < j; ++k) s -= a(i, k) * a(j, k);
      a(i, j) = s / l;
    }
  }
  return true;
}

}  // namespace

bool BlockTridiagonal::factorize(const double* damping) {
  Block ct(n_, n_);
  for (int t = 0; t < h_; ++t) {
    BlockMap l = factor(t);
    l = diagonal(t);
    if (damping != nullptr) {
      for (int k = 0; k < n_; ++k) l(k, k) += damping[t * n_ + k];
    }
    if (t > 0) {
      // C_t = B_t L_{t−1}⁻ᵀ, i.e. L_{t−1} C_tᵀ = B_tᵀ.
      ct = lower(t).transpose();
      factor(t - 1).triangularView<Eigen::Lower>().solveInPlace(ct);
      BlockMap c = coupling(t);
      c = ct.transpose();
      l.noalias() -= c * c.transpose();
    }
    if (!cholesky_lower(l)) return false;
  }
  return true;
}

void BlockTridiagonal::solve(const double* b, double* x) const {
  using MapOut = Eigen::Map<Eigen::VectorXd>;
  if (x != b) std::copy(b, b + size(), x);
  // Forward: L_t z_t = b_t − C_t z_{t−1}.
  for (int t = 0; t < h_; ++t) {
    MapOut zt(x + t * n_, n_);
    if (t > 0) zt.noalias() -= coupling(t) * MapOut(x + (t - 1) * n_, n_);
    factor(t).triangularView<Eigen::Lower>().solveInPlace(zt);
  }
  // Backward: L_tᵀ x_t = z_t − C_{t+1}ᵀ x_{t+1}.
  for (int t = h_ - 1; t >= 0; --t) {
    MapOut xt(x + t * n_, n_);
    if (t + 1 < h_) xt.noalias() -= coupling(t + 1).transpose() * MapOut(x + (t + 1) * n_, n_);
    factor(t).transpose().triangularView<Eigen::Upper>().solveInPlace(xt);
  }
}

}  // namespace d2f::traj
