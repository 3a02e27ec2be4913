#pragma once
/// @file
/// Errors of the d2f engine, in two tiers (docs/style.rst 9):
/// - a caller's mistake throws `std::invalid_argument` (Python `ValueError`) with a message that quotes
///   what arrived and what was expected;
/// - anything else that fails at run time throws `d2f::Error` (Python `d2f.Error`);
/// - a broken internal invariant aborts loudly through `D2F_DEMAND`.

#include <stdexcept>
#include <string>

namespace d2f {

/// Run-time failure that is not the caller's mistake (an I/O error, a library that refused).
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace detail {
/// Prints the failed invariant with its location and aborts. Never returns.
[[noreturn]] void demand_failed(const char* condition, const char* file, int line, const char* message);
}  // namespace detail

}  // namespace d2f

/// Aborts with a message when an internal invariant does not hold. Not for validating user input.
#define D2F_DEMAND(condition, message)                                             \
  do {                                                                             \
    if (!(condition)) ::d2f::detail::demand_failed(#condition, __FILE__, __LINE__, \
                                                   (message));                     \
  } while (false)
