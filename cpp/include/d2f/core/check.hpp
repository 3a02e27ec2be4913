#pragma once
/// @file
/// Argument checks shared by every area: each throws `std::invalid_argument` with a message naming
/// the argument, what arrived and what was expected. They allocate only when they throw.

#include <Eigen/Core>
#include <cmath>
#include <string>

namespace d2f {

namespace detail {
[[noreturn]] void throw_size_mismatch(const char* name, Eigen::Index expected, Eigen::Index got);
[[noreturn]] void throw_not_finite(const char* name, Eigen::Index index, double value);
}  // namespace detail

/// Throws unless `v` has exactly `expected` entries, all finite.
/// @param name the argument's name, quoted in the message ("expected q with 7 values, got 6").
template <typename Derived>
void check_finite_vector(const Eigen::MatrixBase<Derived>& v, Eigen::Index expected, const char* name) {
  if (v.size() != expected) detail::throw_size_mismatch(name, expected, v.size());
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v.coeff(i))) detail::throw_not_finite(name, i, v.coeff(i));
  }
}

/// Throws unless every entry of `m` is finite.
/// The index in the message is the row-major flat index.
template <typename Derived>
void check_finite(const Eigen::MatrixBase<Derived>& m, const char* name) {
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    for (Eigen::Index c = 0; c < m.cols(); ++c) {
      if (!std::isfinite(m.coeff(r, c))) detail::throw_not_finite(name, r * m.cols() + c, m.coeff(r, c));
    }
  }
}

}  // namespace d2f
