#include "pfem/transfer/state_transfer.hpp"

#include "pfem/common/assert.hpp"

#include <algorithm>
#include <numeric>

namespace pfem {

void interpolate_to_gauss_points(const std::vector<Triangle>& triangles,
                                 const std::vector<StateVec>& nodal,
                                 std::vector<StateVec>& gauss,
                                 const CategoricalMasks& categorical) {
  PFEM_ASSERT(nodes_in_range(triangles, nodal.size()),
              "interpolate_to_gauss_points: a triangle node has no nodal state");
  PFEM_ASSERT(categorical.empty() || categorical.size() == triangles.size(),
              "interpolate_to_gauss_points: one categorical mask per triangle");
  PFEM_ASSERT(all_finite(nodal), "interpolate_to_gauss_points: nodal states must be finite");
  gauss.resize(triangles.size());
#pragma omp parallel for schedule(static) if (triangles.size() > kParallelMinItems)
  for (std::size_t e = 0; e < triangles.size(); ++e) {
    const Triangle& t = triangles[e];
    gauss[e] = (nodal[t[0]] + nodal[t[1]] + nodal[t[2]]) / 3.0;
    if (categorical.empty() || categorical[e] == 0) continue;
    for (int k = 0; k < StateVec::SizeAtCompileTime; ++k) {
      if (!(categorical[e] >> k & 1)) continue;
      const double a = nodal[t[0]][k], b = nodal[t[1]][k], c = nodal[t[2]][k];
      gauss[e][k] = (a == b || a == c) ? a : (b == c ? b : std::min({a, b, c}));
    }
  }
}

std::size_t keep_surviving_states(const std::vector<Triangle>& old_triangles,
                                  const std::vector<StateVec>& old_states,
                                  const std::vector<Triangle>& triangles,
                                  std::vector<StateVec>& gauss) {
  PFEM_ASSERT(old_states.size() == old_triangles.size(),
              "keep_surviving_states: one old state per old triangle");
  PFEM_ASSERT(gauss.size() == triangles.size(),
              "keep_surviving_states: one Gauss state per new triangle");
  std::vector<std::size_t> order(old_triangles.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return old_triangles[a] < old_triangles[b];
  });
  std::size_t kept = 0;
  for (std::size_t e = 0; e < triangles.size(); ++e) {
    const auto it = std::lower_bound(
        order.begin(), order.end(), triangles[e],
        [&](std::size_t k, const Triangle& t) { return old_triangles[k] < t; });
    if (it == order.end() || old_triangles[*it] != triangles[e]) continue;
    gauss[e] = old_states[*it];
    ++kept;
  }
  return kept;
}

void smooth_to_nodes(const std::vector<Triangle>& triangles, const std::vector<double>& weights,
                     const std::vector<StateVec>& gauss_new, const std::vector<StateVec>& gauss_old,
                     SmoothingMode mode, std::vector<StateVec>& nodal,
                     const CategoricalMasks& categorical) {
  const std::size_t n = nodal.size();
  const std::size_t ne = triangles.size();
  PFEM_ASSERT(nodes_in_range(triangles, n), "smooth_to_nodes: a triangle node has no nodal state");
  PFEM_ASSERT(weights.size() == ne && gauss_new.size() == ne,
              "smooth_to_nodes: one weight and one new Gauss state per triangle");
  PFEM_ASSERT(mode == SmoothingMode::Total || gauss_old.size() == ne,
              "smooth_to_nodes: the incremental mode needs one old Gauss state per triangle");
  PFEM_ASSERT(categorical.empty() || categorical.size() == ne,
              "smooth_to_nodes: one categorical mask per triangle");
  // Rejected increments never reach the smoothing: a non-finite state here is a caller's bug.
  PFEM_ASSERT(all_finite(gauss_new), "smooth_to_nodes: new Gauss states must be finite");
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
  // Categorical components: the value of the largest adjacent element (ties: the first).
  std::vector<double> dominant_w;
  std::vector<int32_t> dominant_e;
  if (!categorical.empty()) {
    dominant_w.assign(n, -1.0);
    dominant_e.assign(n, -1);
    for (std::size_t e = 0; e < triangles.size(); ++e)
      for (int a = 0; a < 3; ++a) {
        const int32_t i = triangles[e][a];
        if (weights[e] > dominant_w[i]) dominant_w[i] = weights[e], dominant_e[i] = int32_t(e);
      }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (lumped[i] <= 0) continue;
    const StateVec value = projected[i] / lumped[i];
    if (mode == SmoothingMode::Incremental)
      nodal[i] += value;
    else
      nodal[i] = value;
    if (categorical.empty() || dominant_e[i] < 0) continue;
    const int32_t e = dominant_e[i];
    for (int k = 0; k < StateVec::SizeAtCompileTime; ++k)
      if (categorical[e] >> k & 1) nodal[i][k] = gauss_new[e][k];
  }
}

}  // namespace pfem
