#pragma once
/// @file
/// A symmetric block-tridiagonal matrix and its block Cholesky factorisation — the normal equations
/// of a trajectory problem in which each step couples only to its neighbours (issue 19: the
/// flow-tracking cost's smoothness term couples q_t to q_{t−1} and q_{t+1}, nothing else does).
///
/// A = [D_0 B_1ᵀ; B_1 D_1 B_2ᵀ; …; B_{H−1} D_{H−1}], H square blocks of size N ≤ kMaxBlock. The
/// factorisation is the block Thomas algorithm in Cholesky form (Golub & Van Loan, "Matrix
/// Computations", 4th ed., §4.5.4): L_t L_tᵀ = D_t + Λ_t − C_t C_tᵀ, C_t = B_t L_{t−1}⁻ᵀ, at
/// O(H·N³) instead of O((H·N)³). Blocks have a fixed maximum size, so factorising and solving do not
/// allocate after construction.

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <vector>

namespace d2f::traj {

class BlockTridiagonal {
 public:
  /// The largest block size (joint count) supported.
  static constexpr int kMaxBlock = 16;
  /// One N×N block, stored inline (no heap).
  using Block = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kMaxBlock, kMaxBlock>;
  /// One N-vector, stored inline.
  using Segment = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxBlock, 1>;

  /// An all-zero matrix of `blocks` (H ≥ 1) blocks of size `block_size` (1 ≤ N ≤ kMaxBlock).
  /// @throws std::invalid_argument on sizes out of range.
  BlockTridiagonal(int blocks, int block_size);

  int blocks() const { return h_; }
  int block_size() const { return n_; }
  int size() const { return h_ * n_; }

  /// Diagonal block D_t, 0 ≤ t < H.
  Block& diagonal(int t) { return diag_[t]; }
  const Block& diagonal(int t) const { return diag_[t]; }
  /// Sub-diagonal block B_t = A_{t,t−1}, 1 ≤ t < H (the super-diagonal is its transpose).
  Block& lower(int t) { return low_[t]; }
  const Block& lower(int t) const { return low_[t]; }

  /// Sets every block to zero.
  void set_zero();
  /// y = A·x, both of size H·N. Allocation-free.
  void multiply(const double* x, double* y) const;
  /// The dense (H·N)² matrix (tests, small problems). Allocates.
  Eigen::MatrixXd dense() const;

  /// Factorises A + diag(damping) (damping: H·N entries, or null for none) in place of an earlier
  /// factorisation; A itself is kept. Allocation-free.
  /// @return false when a pivot block is not positive definite (the factorisation is then unusable).
  bool factorize(const double* damping = nullptr);
  /// Solves (A + diag(damping))·x = b with the last successful `factorize`; x and b (H·N) may alias.
  /// Allocation-free. @pre `factorize` returned true.
  void solve(const double* b, double* x) const;

 private:
  int h_ = 0, n_ = 0;
  std::vector<Block> diag_, low_;
  std::vector<Eigen::LLT<Block>> chol_;  // L_t of each pivot block
  std::vector<Block> coupling_;           // C_t = B_t L_{t−1}⁻ᵀ
};

}  // namespace d2f::traj
