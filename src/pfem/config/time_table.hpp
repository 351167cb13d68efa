// A piecewise-linear function of time given as (t, value...) rows; constant outside the table.
// Tools' motion, prescribed displacements and load ramps are such tables.
#pragma once
#include <vector>

namespace pfem {

struct TimeTable {
  std::vector<double> t;
  std::vector<std::vector<double>> values;  // values[k] has one entry per component
  bool empty() const { return t.empty(); }
  // The components at `time` (linear between rows; the first/last row outside the table).
  std::vector<double> at(double time) const;
};

}  // namespace pfem
