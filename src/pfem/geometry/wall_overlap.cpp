#include "pfem/geometry/wall_overlap.hpp"

#include "pfem/geometry/segment_grid.hpp"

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
                                              const std::vector<Vec2>& wall_x,
                                              const std::vector<std::array<int32_t, 2>>& walls,
                                              double depth_ratio) {
  std::vector<uint8_t> covers(triangles.size(), 0);
  if (walls.empty() || triangles.empty()) return covers;
  // Grid cell: the mean nodal spacing (a triangle spans a few cells, a wall segment about one).
  double h_mean = 0;
  std::size_t h_count = 0;
  for (double h : nodal_h)
    if (h > 0) h_mean += h, ++h_count;
  if (h_count == 0) return covers;
  SegmentGrid grid(wall_x, walls, h_mean / double(h_count));
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    const Vec2& p0 = points[triangles[t][0]];
    const Vec2& p1 = points[triangles[t][1]];
    const Vec2& p2 = points[triangles[t][2]];
    const double limit =
        depth_ratio *
        (nodal_h[triangles[t][0]] + nodal_h[triangles[t][1]] + nodal_h[triangles[t][2]]) / 3.0;
    // Every segment that reaches into the triangle comes within its circumscribing disc about
    // the centroid.
    const Vec2 c = (p0 + p1 + p2) / 3.0;
    const double r = std::max({(p0 - c).norm(), (p1 - c).norm(), (p2 - c).norm()});
    bool hit = false;
    grid.near(c, r, [&](int32_t k) {
      if (hit) return;
      const auto& e = walls[std::size_t(k)];
      hit = segment_depth_in_triangle(p0, p1, p2, wall_x[e[0]], wall_x[e[1]]) > limit;
    });
    covers[t] = hit;
  }
  return covers;
}

}  // namespace pfem
