// PFEM_ASSERT (common/assert.hpp). In a Debug build a broken precondition stops the program with
// file:line, the condition and the message, and the engine's own preconditions are checked; in
// a Release build (NDEBUG) the condition is not even evaluated. The Debug half runs in the
// build-debug/ step of scripts/run_tests.sh: if the assertions were ever compiled out there,
// it fails instead of the step passing without checking anything.
#include "pfem/common/assert.hpp"
#include "pfem/solver/sparse_system.hpp"
#include "pfem/transfer/state_transfer.hpp"

#include <gtest/gtest.h>

#include <vector>

using namespace pfem;

namespace {

int evaluations = 0;
bool counted(bool value) {
  ++evaluations;
  return value;
}

}  // namespace

#ifndef NDEBUG

TEST(Assert, FiresWithTheConditionAndTheMessage) {
  // The engine runs OpenMP threads: re-execute the test binary for the death test.
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_DEATH(PFEM_ASSERT(1 + 1 == 3, "arithmetic is broken"),
               "assertion failed: 1 \\+ 1 == 3.*arithmetic is broken");
  evaluations = 0;
  PFEM_ASSERT(counted(true), "a condition that holds");
  EXPECT_EQ(evaluations, 1);
}

TEST(Assert, EnginePreconditionsAreChecked) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  DofMap dofs;
  dofs.eq = {0, 1, -1, 2};  // two particles
  dofs.n_free = 3;
  EXPECT_EQ(dofs.of(1, 1), 2);
  EXPECT_DEATH((void)dofs.of(2, 0), "DofMap::of");
  // A triangle that names a particle with no nodal state.
  const std::vector<Triangle> triangles = {{0, 1, 3}};
  const std::vector<StateVec> nodal(3, StateVec::Zero());
  std::vector<StateVec> gauss;
  EXPECT_DEATH(interpolate_to_gauss_points(triangles, nodal, gauss, {}),
               "interpolate_to_gauss_points");
}

#else

TEST(Assert, CompiledOutInRelease) {
  evaluations = 0;
  PFEM_ASSERT(counted(false), "never evaluated in Release");
  EXPECT_EQ(evaluations, 0);
}

#endif
