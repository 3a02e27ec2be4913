#pragma once
/// @file
/// A symmetric block-tridiagonal matrix and its block Cholesky factorisation — the normal equations
/// of a trajectory problem in which each step couples only to its neighbours (issue 19: the
/// flow-tracking cost's smoothness term couples q_t to q_{t−1} and q_{t+1}, nothing else does).
///
/// A = [D_0 B_1ᵀ; B_1 D_1 B_2ᵀ; …; B_{H−1} D_{H−1}], H square blocks of size N ≤ kMaxBlock. The
/// factorisation is the block Thomas algorithm in Cholesky form (Golub & Van Loan, "Matrix
/// Computations", 4th ed., §4.5.4): L_t L_tᵀ = D_t + Λ_t − C_t C_tᵀ, C_t = B_t L_{t−1}⁻ᵀ, at
/// O(H·N³) instead of O((H·N)³). The blocks lie packed (N² values each) in storage sized at
/// construction, so factorising and solving do not allocate, and a 64-step, 7-joint matrix takes
/// 100 kB rather than the 640 kB of blocks stored at their maximum size (issue 33: those pages were
/// faulted in on every solve).

#include <Eigen/Core>
#include <vector>

namespace d2f::traj {

class BlockTridiagonal {
 public:
  /// The largest block size (joint count) supported.
  static constexpr int kMaxBlock = 16;
  /// One N×N matrix with inline storage (no heap): the type of temporaries.
  using Block = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kMaxBlock, kMaxBlock>;
  /// A view of one stored N×N block (column-major, packed).
  using BlockMap = Eigen::Map<Block>;
  using ConstBlockMap = Eigen::Map<const Block>;
  /// One N-vector, stored inline.
  using Segment = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxBlock, 1>;

  /// An all-zero matrix of `blocks` (H ≥ 1) blocks of size `block_size` (1 ≤ N ≤ kMaxBlock).
  /// @throws std::invalid_argument on sizes out of range.
  BlockTridiagonal(int blocks, int block_size);

  int blocks() const { return h_; }
  int block_size() const { return n_; }
  int size() const { return h_ * n_; }

  /// Diagonal block D_t, 0 ≤ t < H.
  BlockMap diagonal(int t) { return BlockMap(diag_.data() + t * n_ * n_, n_, n_); }
  ConstBlockMap diagonal(int t) const { return ConstBlockMap(diag_.data() + t * n_ * n_, n_, n_); }
  /// Sub-diagonal block B_t = A_{t,t−1}, 1 ≤ t < H (the super-diagonal is its transpose).
  BlockMap lower(int t) { return BlockMap(low_.data() + t * n_ * n_, n_, n_); }
  ConstBlockMap lower(int t) const { return ConstBlockMap(low_.data() + t * n_ * n_, n_, n_); }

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
  BlockMap factor(int t) { return BlockMap(factor_.data() + t * n_ * n_, n_, n_); }
  ConstBlockMap factor(int t) const { return ConstBlockMap(factor_.data() + t * n_ * n_, n_, n_); }
  BlockMap coupling(int t) { return BlockMap(coupling_.data() + t * n_ * n_, n_, n_); }
  ConstBlockMap coupling(int t) const { return ConstBlockMap(coupling_.data() + t * n_ * n_, n_, n_); }

  int h_ = 0, n_ = 0;
  std::vector<double> diag_, low_;  // H·N² each (low_'s block 0 unused)
  std::vector<double> factor_;      // L_t of each pivot block (lower triangle)
  std::vector<double> coupling_;    // C_t = B_t L_{t−1}⁻ᵀ
};

}  // namespace d2f::traj
