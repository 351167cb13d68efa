#include "pfem/config/solver_settings.hpp"

#include <algorithm>
#include <limits>

namespace pfem {

double TimeConfig::dt_at(double time) const {
  double d = dt;
  // A stage starts where its start time is reached (to round-off of the accumulated steps).
  for (const auto& [start, step] : dt_stages)
    if (time >= start - 1e-9 * step) d = step;
  return d;
}

double TimeConfig::next_stage_after(double time) const {
  for (const auto& [start, step] : dt_stages)
    if (start > time + 1e-9 * step) return start;
  return std::numeric_limits<double>::infinity();
}

double TimeConfig::min_stage_dt() const {
  double d = dt;
  for (const auto& [start, step] : dt_stages) d = std::min(d, step);
  return d;
}

}  // namespace pfem
