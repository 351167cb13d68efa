// Segments of boundaries (edges between points of one array) bucketed on a uniform grid, for
// "which segments may come near this point" queries: the contact mesh's inside/outside probe and
// the remesh's check of triangles that cover a tool (geometry/wall_overlap.hpp).
#pragma once
#include "pfem/common/types.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

namespace pfem {

// Segments bucketed on a uniform grid (compressed rows).
class SegmentGrid {
 public:
  SegmentGrid(const std::vector<Vec2>& X, const std::vector<std::array<int32_t, 2>>& edges,
              double cell) {
    if (edges.empty() || !(cell > 0)) return;
    lo_ = hi_ = X[edges[0][0]];
    for (const auto& e : edges)
      for (int32_t i : e) lo_ = lo_.cwiseMin(X[i]), hi_ = hi_.cwiseMax(X[i]);
    // At most ~4e6 cells: a coarser cell for a large extent.
    const Vec2 ext = hi_ - lo_;
    cell_ = std::max(cell, std::sqrt((ext.x() + cell) * (ext.y() + cell) / 4e6));
    nx_ = int64_t(ext.x() / cell_) + 1, ny_ = int64_t(ext.y() / cell_) + 1;
    // Each segment goes into the 3 x 3 cells around samples 1/4 cell apart along it: a superset
    // of the cells it passes through.
    std::vector<std::pair<int64_t, int32_t>> entries;
    for (std::size_t k = 0; k < edges.size(); ++k) {
      const Vec2 a = X[edges[k][0]], b = X[edges[k][1]];
      const int n = 1 + int(std::ceil(4 * (b - a).norm() / cell_));
      int64_t last = -1;
      for (int s = 0; s <= n; ++s) {
        const Vec2 q = a + (b - a) * (double(s) / n);
        const int64_t ci = cell_x(q.x()), cj = cell_y(q.y());
        if (ci * ny_ + cj == last) continue;
        last = ci * ny_ + cj;
        for (int64_t i = std::max<int64_t>(ci - 1, 0); i <= std::min(ci + 1, nx_ - 1); ++i)
          for (int64_t j = std::max<int64_t>(cj - 1, 0); j <= std::min(cj + 1, ny_ - 1); ++j)
            entries.emplace_back(i * ny_ + j, int32_t(k));
      }
    }
    std::sort(entries.begin(), entries.end());
    entries.erase(std::unique(entries.begin(), entries.end()), entries.end());
    start_.assign(std::size_t(nx_ * ny_ + 1), 0);
    for (const auto& en : entries) ++start_[std::size_t(en.first + 1)];
    for (std::size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
    items_.reserve(entries.size());
    for (const auto& en : entries) items_.push_back(en.second);
    stamp_.assign(edges.size(), 0);
  }
  // Calls f(k) once for every segment k that may come within r of x.
  template <class F>
  void near(const Vec2& x, double r, F&& f) {
    if (start_.empty() || x.x() + r < lo_.x() || x.x() - r > hi_.x() || x.y() + r < lo_.y() ||
        x.y() - r > hi_.y())
      return;
    ++query_;
    const int64_t i0 = cell_x(x.x() - r), i1 = cell_x(x.x() + r);
    const int64_t j0 = cell_y(x.y() - r), j1 = cell_y(x.y() + r);
    for (int64_t i = i0; i <= i1; ++i)
      for (int64_t j = j0; j <= j1; ++j) {
        const std::size_t c = std::size_t(i * ny_ + j);
        for (int32_t m = start_[c]; m < start_[c + 1]; ++m) {
          const int32_t k = items_[std::size_t(m)];
          if (stamp_[std::size_t(k)] == query_) continue;
          stamp_[std::size_t(k)] = query_;
          f(k);
        }
      }
  }

 private:
  int64_t cell_x(double x) const {
    return std::clamp<int64_t>(int64_t(std::floor((x - lo_.x()) / cell_)), 0, nx_ - 1);
  }
  int64_t cell_y(double y) const {
    return std::clamp<int64_t>(int64_t(std::floor((y - lo_.y()) / cell_)), 0, ny_ - 1);
  }
  Vec2 lo_ = Vec2::Zero(), hi_ = Vec2::Zero();
  double cell_ = 1;
  int64_t nx_ = 0, ny_ = 0;
  std::vector<int32_t> start_, items_;
  std::vector<uint32_t> stamp_;
  uint32_t query_ = 0;
};

}  // namespace pfem
