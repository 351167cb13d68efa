// Debug assertions for programmer errors, kept apart from input errors (the split of deal.II's
// Assert and AssertThrow):
//  - PFEM_ASSERT(cond, msg) states a precondition that correct calling code always meets (sizes
//    that match, node indices in range, a committed state that is finite). It is checked unless
//    NDEBUG is defined (Debug builds, the build-debug/ unit tests); a failure prints file:line,
//    the condition and the message, then aborts. Release builds compile it out: the condition
//    and the message are never evaluated, so it costs nothing there.
//  - InputError (common/types.hpp) reports a problem in the user's case file or command line:
//    always checked, exit code 2. Numerical failures (a step that does not converge) are neither:
//    they are reported and cut back at run time, so no PFEM_ASSERT may fire on them.
#pragma once
#include "pfem/common/types.hpp"

#include <cstdio>
#include <cstdlib>
#include <string>

namespace pfem::detail {

[[noreturn]] inline void assert_fail(const char* file, int line, const char* condition,
                                     const std::string& message) {
  std::fprintf(stderr, "%s:%d: assertion failed: %s\n  %s\n", file, line, condition,
               message.c_str());
  std::fflush(stderr);
  std::abort();
}

}  // namespace pfem::detail

#ifdef NDEBUG
// Never run, but compiled: the names in the condition stay used (no unused-variable warnings)
// and a condition that no longer compiles is noticed in Release too.
#define PFEM_ASSERT(cond, msg) \
  do {                         \
    if (false && (cond)) {     \
    }                          \
  } while (false)
#else
#define PFEM_ASSERT(cond, msg)                                                  \
  do {                                                                          \
    if (!(cond)) ::pfem::detail::assert_fail(__FILE__, __LINE__, #cond, (msg)); \
  } while (false)
#endif

namespace pfem {

// Conditions for PFEM_ASSERT that take a loop.

// Every node index of the triangles is in [0, n).
inline bool nodes_in_range(const std::vector<Triangle>& triangles, std::size_t n) {
  for (const Triangle& t : triangles)
    for (int32_t i : t)
      if (i < 0 || static_cast<std::size_t>(i) >= n) return false;
  return true;
}

// Every entry of every vector (Eigen) of the range is finite.
template <class Range>
bool all_finite(const Range& vectors) {
  for (const auto& v : vectors)
    if (!v.allFinite()) return false;
  return true;
}

}  // namespace pfem
