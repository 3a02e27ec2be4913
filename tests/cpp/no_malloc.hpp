#pragma once
// Allocation tests that see Eigen: Eigen allocates through malloc, which a counting operator new
// cannot see. The engine is built with EIGEN_RUNTIME_NO_MALLOC and Eigen's check live in Release
// (cpp/src/core/eigen_checks.hpp, force-included everywhere): inside a NoEigenMalloc scope every
// Eigen heap allocation — in the test or in d2f_core — is counted.
#include <Eigen/Core>

namespace d2f::test {

/// Forbids Eigen heap allocations while alive; `count()` is how many were made regardless.
class NoEigenMalloc {
 public:
  NoEigenMalloc() : start_(d2f::detail::eigen_forbidden_mallocs()) { Eigen::internal::set_is_malloc_allowed(false); }
  ~NoEigenMalloc() { Eigen::internal::set_is_malloc_allowed(true); }
  NoEigenMalloc(const NoEigenMalloc&) = delete;
  NoEigenMalloc& operator=(const NoEigenMalloc&) = delete;
  long count() const { return d2f::detail::eigen_forbidden_mallocs() - start_; }

 private:
  long start_;
};

}  // namespace d2f::test
