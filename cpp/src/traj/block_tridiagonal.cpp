// Block Cholesky (block Thomas) factorisation of a symmetric block-tridiagonal matrix.

#include <d2f/traj/block_tridiagonal.hpp>

#include <algorithm>
#include <stdexcept>
#include <string>

namespace d2f::traj {

BlockTridiagonal::BlockTridiagonal(int blocks, int block_size) : h_(blocks), n_(block_size) {
  if (blocks < 1) throw std::invalid_argument("BlockTridiagonal needs at least one block, got " + std::to_string(blocks));
  if (block_size < 1 || block_size > kMaxBlock) {
    throw std::invalid_argument("BlockTridiagonal block size must be in [1, " + std::to_string(kMaxBlock) + "], got " +
                                std::to_string(block_size));
  }
  diag_.assign(h_, Block::Zero(n_, n_));
  low_.assign(h_, Block::Zero(n_, n_));  // low_[0] unused
  coupling_.assign(h_, Block::Zero(n_, n_));
  chol_.assign(h_, Eigen::LLT<Block>(n_));
}

void BlockTridiagonal::set_zero() {
  for (int t = 0; t < h_; ++t) {
    diag_[t].setZero();
    low_[t].setZero();
  }
}

void BlockTridiagonal::multiply(const double* x, double* y) const {
  using Map = Eigen::Map<const Eigen::VectorXd>;
  using MapOut = Eigen::Map<Eigen::VectorXd>;
  for (int t = 0; t < h_; ++t) {
    MapOut yt(y + t * n_, n_);
    yt.noalias() = diag_[t] * Map(x + t * n_, n_);
    if (t > 0) yt.noalias() += low_[t] * Map(x + (t - 1) * n_, n_);
    if (t + 1 < h_) yt.noalias() += low_[t + 1].transpose() * Map(x + (t + 1) * n_, n_);
  }
}

Eigen::MatrixXd BlockTridiagonal::dense() const {
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(size(), size());
  for (int t = 0; t < h_; ++t) {
    a.block(t * n_, t * n_, n_, n_) = diag_[t];
    if (t > 0) {
      a.block(t * n_, (t - 1) * n_, n_, n_) = low_[t];
      a.block((t - 1) * n_, t * n_, n_, n_) = low_[t].transpose();
    }
  }
  return a;
}

bool BlockTridiagonal::factorize(const double* damping) {
  Block s(n_, n_);
  for (int t = 0; t < h_; ++t) {
    s = diag_[t];
    if (damping != nullptr) {
      for (int k = 0; k < n_; ++k) s(k, k) += damping[t * n_ + k];
    }
    if (t > 0) {
      // C_t = B_t L_{t−1}⁻ᵀ, i.e. L_{t−1} C_tᵀ = B_tᵀ.
      Block ct = low_[t].transpose();
      chol_[t - 1].matrixL().solveInPlace(ct);
      coupling_[t] = ct.transpose();
      s.noalias() -= coupling_[t] * coupling_[t].transpose();
    }
    chol_[t].compute(s);
    if (chol_[t].info() != Eigen::Success) return false;
  }
  return true;
}

void BlockTridiagonal::solve(const double* b, double* x) const {
  using MapOut = Eigen::Map<Eigen::VectorXd>;
  if (x != b) std::copy(b, b + size(), x);
  // Forward: L_t z_t = b_t − C_t z_{t−1}.
  for (int t = 0; t < h_; ++t) {
    MapOut zt(x + t * n_, n_);
    if (t > 0) zt.noalias() -= coupling_[t] * MapOut(x + (t - 1) * n_, n_);
    chol_[t].matrixL().solveInPlace(zt);
  }
  // Backward: L_tᵀ x_t = z_t − C_{t+1}ᵀ x_{t+1}.
  for (int t = h_ - 1; t >= 0; --t) {
    MapOut xt(x + t * n_, n_);
    if (t + 1 < h_) xt.noalias() -= coupling_[t + 1].transpose() * MapOut(x + (t + 1) * n_, n_);
    chol_[t].matrixU().solveInPlace(xt);
  }
}

}  // namespace d2f::traj
