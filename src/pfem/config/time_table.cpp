#include "pfem/config/time_table.hpp"

#include <algorithm>

namespace pfem {

std::vector<double> TimeTable::at(double time) const {
  if (t.empty()) return {};
  if (time <= t.front()) return values.front();
  if (time >= t.back()) return values.back();
  const size_t k = static_cast<size_t>(std::upper_bound(t.begin(), t.end(), time) - t.begin());
  // t[k-1] <= time < t[k]
  const double w = (time - t[k - 1]) / (t[k] - t[k - 1]);
  std::vector<double> out(values[k].size());
  for (size_t c = 0; c < out.size(); ++c) out[c] = (1 - w) * values[k - 1][c] + w * values[k][c];
  return out;
}

}  // namespace pfem
