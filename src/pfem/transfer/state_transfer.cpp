#include "pfem/transfer/state_transfer.hpp"

namespace pfem {

void interpolate_to_gauss_points(const std::vector<Triangle>& triangles,
                                 const std::vector<StateVec>& nodal,
                                 std::vector<StateVec>& gauss) {
  gauss.resize(triangles.size());
#pragma omp parallel for schedule(static) if (triangles.size() > kParallelMinItems)
  for (std::size_t e = 0; e < triangles.size(); ++e) {
    const Triangle& t = triangles[e];
    gauss[e] = (nodal[t[0]] + nodal[t[1]] + nodal[t[2]]) / 3.0;
  }
}

void smooth_to_nodes(const std::vector<Triangle>& triangles, const std::vector<double>& weights,
                     const std::vector<StateVec>& gauss_new, const std::vector<StateVec>& gauss_old,
                     SmoothingMode mode, std::vector<StateVec>& nodal) {
  const std::size_t n = nodal.size();
  std::vector<double> lumped(n, 0.0);
  std::vector<StateVec> projected(n, StateVec::Zero());
  // Serial scatter: it is a small fraction of an increment and keeps the sum order (and so the
  // result) independent of the thread count.
  for (std::size_t e = 0; e < triangles.size(); ++e) {
    const double w = weights[e] / 3.0;
    const StateVec q = mode == SmoothingMode::Incremental ? StateVec(gauss_new[e] - gauss_old[e])
                                                          : gauss_new[e];
    for (int a = 0; a < 3; ++a) {
      lumped[triangles[e][a]] += w;
      projected[triangles[e][a]] += w * q;
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (lumped[i] <= 0) continue;
    const StateVec value = projected[i] / lumped[i];
    if (mode == SmoothingMode::Incremental)
      nodal[i] += value;
    else
      nodal[i] = value;
  }
}

}  // namespace pfem
