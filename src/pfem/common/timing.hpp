// Wall-clock timing of the loop's phases (PhaseTimes in every run's summary).
#pragma once
#include <chrono>

namespace pfem {

using Clock = std::chrono::steady_clock;

inline double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace pfem
