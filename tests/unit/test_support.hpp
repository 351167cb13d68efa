// Shared helpers of the unit tests: per-process scratch folders for tests that write files,
// removed when the test program ends (set PFEM_KEEP_TEST_OUTPUT to keep them), and the message
// of an expected InputError.
#pragma once
#include "pfem/common/types.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>

namespace pfem::test {

// Central-difference Jacobian of a force f(du) of a 3-node element: column k is
// (f(du + h e_k) - f(du - h e_k)) / 2h. The tangent tests compare it with the analytic one.
template <class Force>
Mat6 fd_jacobian(const Force& f, const Vec6& du, double h) {
  Mat6 J;
  for (int k = 0; k < 6; ++k) {
    Vec6 up = du, um = du;
    up[k] += h;
    um[k] -= h;
    J.col(k) = (f(up) - f(um)) / (2 * h);
  }
  return J;
}

// <tmp>/pfem_test_<tag>_<pid>, created on first use.
inline std::filesystem::path scratch_dir(const std::string& tag) {
  const std::filesystem::path d = std::filesystem::temp_directory_path() /
                                  ("pfem_test_" + tag + "_" + std::to_string(::getpid()));
  std::filesystem::create_directories(d);
  return d;
}

// Registers the removal of scratch_dir(tag) at the end of the test program. Use once per test
// program: [[maybe_unused]] auto* const kCleanup = pfem::test::remove_scratch_at_exit("io");
inline ::testing::Environment* remove_scratch_at_exit(const std::string& tag) {
  struct Cleanup : ::testing::Environment {
    explicit Cleanup(std::string t) : tag(std::move(t)) {}
    void TearDown() override {
      if (std::getenv("PFEM_KEEP_TEST_OUTPUT")) return;
      std::error_code ec;
      std::filesystem::remove_all(scratch_dir(tag), ec);
    }
    std::string tag;
  };
  return ::testing::AddGlobalTestEnvironment(new Cleanup(tag));
}

// The message of the InputError that `f` throws ("" if none).
template <class F>
std::string input_error(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace pfem::test
