// Force-included (`-include`) before every C++ source of d2f_core, d2f_control, the bindings and the
// C++ tests, ahead of any Eigen header: it turns on EIGEN_RUNTIME_NO_MALLOC and keeps Eigen's "heap
// allocation is forbidden" assertion live in Release builds, so an allocation test that calls
// Eigen::internal::set_is_malloc_allowed(false) sees every Eigen heap allocation — Eigen allocates
// through malloc, which a counting operator new cannot see.
//
// Only that one assertion is kept: every other eigen_assert stays as Eigen has it (off under NDEBUG),
// chosen at compile time from the assertion's text, so the hot paths pay nothing. A forbidden
// allocation is counted (d2f::detail::eigen_forbidden_mallocs), not aborted on, and goes ahead.
#pragma once
#ifdef __cplusplus

#define EIGEN_RUNTIME_NO_MALLOC 1

namespace d2f::detail {
/// Counts one Eigen heap allocation made while Eigen::internal::is_malloc_allowed() was false.
void eigen_malloc_forbidden() noexcept;
/// Eigen heap allocations made while forbidden, since the start of the process.
long eigen_forbidden_mallocs() noexcept;

/// True for the text of Eigen's check_that_malloc_is_allowed() assertion.
constexpr bool is_malloc_assertion(const char* text) {
  constexpr const char kPrefix[] = "is_malloc_allowed()";
  for (int i = 0; i + 1 < static_cast<int>(sizeof(kPrefix)); ++i) {
    if (text[i] != kPrefix[i]) return false;
  }
  return true;
}
}  // namespace d2f::detail

#ifndef NDEBUG
#include <cassert>
#define D2F_EIGEN_OTHER_ASSERT(x) assert(x)
#else
#define D2F_EIGEN_OTHER_ASSERT(x) static_cast<void>(0)
#endif

#define eigen_assert(x)                                                        \
  do {                                                                         \
    if constexpr (::d2f::detail::is_malloc_assertion(#x)) {                    \
      if (!(x)) ::d2f::detail::eigen_malloc_forbidden();                       \
    } else {                                                                   \
      D2F_EIGEN_OTHER_ASSERT(x);                                               \
    }                                                                          \
  } while (false)

#endif  // __cplusplus
