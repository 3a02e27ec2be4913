#include <d2f/core/check.hpp>
#include <d2f/core/error.hpp>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

namespace d2f::detail {

void demand_failed(const char* condition, const char* file, int line, const char* message) {
  std::fprintf(stderr, "d2f: internal invariant failed: %s (%s) at %s:%d\n", condition, message, file, line);
  std::abort();
}

namespace {
std::atomic<long> g_eigen_forbidden_mallocs{0};
}  // namespace

void eigen_malloc_forbidden() noexcept { g_eigen_forbidden_mallocs.fetch_add(1, std::memory_order_relaxed); }
long eigen_forbidden_mallocs() noexcept { return g_eigen_forbidden_mallocs.load(std::memory_order_relaxed); }

void throw_size_mismatch(const char* name, Eigen::Index expected, Eigen::Index got) {
  std::ostringstream os;
  os << "expected " << name << " with " << expected << " values, got " << got;
  throw std::invalid_argument(os.str());
}

void throw_not_finite(const char* name, Eigen::Index index, double value) {
  std::ostringstream os;
  os << name << " must be finite, but entry " << index << " is " << value;
  throw std::invalid_argument(os.str());
}

}  // namespace d2f::detail
