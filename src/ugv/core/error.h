#pragma once
// Error policy: bad user input throws InputError with a message
// naming what and where; a broken internal invariant aborts via UGV_DEMAND.

#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace ugv {

/// A file, configuration value, flag or packet supplied by the user is wrong.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Throws InputError(what); where exceptions are off (the microcontroller build)
/// bad input cannot reach the code, so it is an invariant failure there.
[[noreturn]] inline void RaiseInputError(const std::string& what) {
#if defined(__cpp_exceptions)
  throw InputError(what);
#else
  std::fprintf(stderr, "ugv: input error: %s\n", what.c_str());
  std::abort();
#endif
}

[[noreturn]] inline void DemandFailed(const char* cond, const char* file, int line) {
  std::fprintf(stderr, "ugv: internal invariant failed: %s at %s:%d\n", cond, file, line);
  std::abort();
}

}  // namespace ugv

/// Aborts when an internal invariant does not hold (a bug, not bad input).
#define UGV_DEMAND(cond) \
  ((cond) ? static_cast<void>(0) : ::ugv::DemandFailed(#cond, __FILE__, __LINE__))
