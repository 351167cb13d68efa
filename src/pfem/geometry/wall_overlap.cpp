#include "pfem/geometry/wall_overlap.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace pfem {

double segment_depth_in_triangle(const Vec2& p0, const Vec2& p1, const Vec2& p2, const Vec2& a,
                                 const Vec2& b) {
  // Signed distance to edge line i at the segment ends: d_i(s) = da[i] + s (db[i] - da[i]).
  // f(s) = min_i d_i(s) is concave and piecewise linear, so its maximum over s in [0, 1] is at
  // an end or where two of the lines cross.
  const Vec2 v[3] = {p0, p1, p2};
  double da[3], db[3];
  for (int i = 0; i < 3; ++i) {
    const Vec2 e = v[(i + 1) % 3] - v[i];
    const double len = e.norm();
    if (!(len > 0)) return -std::numeric_limits<double>::infinity();
    const Vec2 inward(-e.y() / len, e.x() / len);  // left of the edge (counter-clockwise)
    da[i] = (a - v[i]).dot(inward);
    db[i] = (b - v[i]).dot(inward);
  }
  auto f = [&](double s) {
    double m = std::numeric_limits<double>::infinity();
    for (int i = 0; i < 3; ++i) m = std::min(m, da[i] + s * (db[i] - da[i]));
    return m;
  };
  double best = std::max(f(0.0), f(1.0));
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j) {
      const double slope = (db[i] - da[i]) - (db[j] - da[j]);
      if (slope == 0) continue;
      const double s = (da[j] - da[i]) / slope;
      if (s > 0 && s < 1) best = std::max(best, f(s));
    }
  return best;
}

std::vector<uint8_t> triangles_covering_walls(const std::vector<Vec2>& points,
                                              const std::vector<Triangle>& triangles,
                                              const std::vector<double>& nodal_h,
                                              const std::vector<WallSegment>& walls,
                                              double depth_ratio) {
  std::vector<uint8_t> covers(triangles.size(), 0);
  if (walls.empty() || triangles.empty()) return covers;
  // Uniform grid of the wall segments' boxes; cell = mean nodal spacing (a triangle spans a
  // few cells, a wall segment about one).
  double h_mean = 0;
  std::size_t h_count = 0;
  for (double h : nodal_h)
    if (h > 0) h_mean += h, ++h_count;
  Vec2 lo(std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity());
  Vec2 hi = -lo;
  for (const WallSegment& w : walls) {
    lo = lo.cwiseMin(w.a).cwiseMin(w.b);
    hi = hi.cwiseMax(w.a).cwiseMax(w.b);
  }
  const Vec2 span = hi - lo;
  double cell = h_count > 0 ? h_mean / double(h_count) : std::max(span.x(), span.y());
  // Keep the grid to a few million cells whatever the spacing.
  cell = std::max({cell, span.x() / 2048.0, span.y() / 2048.0, 1e-12});
  const int64_t nx = int64_t(span.x() / cell) + 1, ny = int64_t(span.y() / cell) + 1;
  auto cx = [&](double x) { return std::clamp<int64_t>(int64_t((x - lo.x()) / cell), 0, nx - 1); };
  auto cy = [&](double y) { return std::clamp<int64_t>(int64_t((y - lo.y()) / cell), 0, ny - 1); };
  std::vector<int32_t> start(std::size_t(nx * ny) + 1, 0), items;
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<int32_t> fill;
    if (pass == 1) {
      for (std::size_t c = 1; c < start.size(); ++c) start[c] += start[c - 1];
      items.resize(std::size_t(start.back()));
      fill.assign(start.begin(), start.end() - 1);
    }
    for (std::size_t k = 0; k < walls.size(); ++k) {
      const WallSegment& w = walls[k];
      for (int64_t j = cy(std::min(w.a.y(), w.b.y())); j <= cy(std::max(w.a.y(), w.b.y())); ++j)
        for (int64_t i = cx(std::min(w.a.x(), w.b.x())); i <= cx(std::max(w.a.x(), w.b.x()));
             ++i) {
          const std::size_t c = std::size_t(j * nx + i);
          if (pass == 0)
            ++start[c + 1];
          else
            items[std::size_t(fill[c]++)] = int32_t(k);
        }
    }
  }
  std::vector<uint32_t> seen(walls.size(), 0);
  uint32_t stamp = 0;
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    const Vec2& p0 = points[triangles[t][0]];
    const Vec2& p1 = points[triangles[t][1]];
    const Vec2& p2 = points[triangles[t][2]];
    const Vec2 tlo = p0.cwiseMin(p1).cwiseMin(p2), thi = p0.cwiseMax(p1).cwiseMax(p2);
    if (tlo.x() > hi.x() || tlo.y() > hi.y() || thi.x() < lo.x() || thi.y() < lo.y()) continue;
    const double h_tri =
        (nodal_h[triangles[t][0]] + nodal_h[triangles[t][1]] + nodal_h[triangles[t][2]]) / 3.0;
    const double limit = depth_ratio * h_tri;
    ++stamp;
    bool hit = false;
    for (int64_t j = cy(tlo.y()); j <= cy(thi.y()) && !hit; ++j)
      for (int64_t i = cx(tlo.x()); i <= cx(thi.x()) && !hit; ++i) {
        const std::size_t c = std::size_t(j * nx + i);
        for (int32_t q = start[c]; q < start[c + 1] && !hit; ++q) {
          const int32_t k = items[std::size_t(q)];
          if (seen[std::size_t(k)] == stamp) continue;
          seen[std::size_t(k)] = stamp;
          hit = segment_depth_in_triangle(p0, p1, p2, walls[std::size_t(k)].a,
                                          walls[std::size_t(k)].b) > limit;
        }
      }
    covers[t] = hit;
  }
  return covers;
}

}  // namespace pfem
