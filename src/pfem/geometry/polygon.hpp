// Small 2D predicates on points, segments and polygons, shared by the case checks, the particle
// generator, the region metrics, the contact search and the meshing code. No CGAL here, so any
// stage may include it. The small ones are inline because they run in inner loops (mesh, lattice
// fill, contact probes). Each keeps the exact floating-point operations its callers had, so
// moving a caller here does not change a result by a bit.
#pragma once
#include "pfem/common/types.hpp"

#include <algorithm>
#include <cstddef>
#include <string>
#include <vector>

namespace pfem {

// z component of (a, 0) x (b, 0): > 0 when b points to the left of a.
inline double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

// Side of c relative to the line a->b: +1 left, -1 right, 0 when |(b - a) x (c - a)| <= eps.
inline int orientation(const Vec2& a, const Vec2& b, const Vec2& c, double eps) {
  const double d = cross(b - a, c - a);
  return d > eps ? 1 : (d < -eps ? -1 : 0);
}

// p projected onto segment a-b: t is the parameter along a->b of the projection on the line
// (not clamped; 0 for a zero-length segment), `at` the nearest point of the segment and
// `distance` = |p - at|.
struct SegmentProjection {
  double t;
  Vec2 at;
  double distance;
};

inline SegmentProjection project_on_segment(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? (p - a).dot(ab) / len2 : 0.0;
  const Vec2 at = a + std::clamp(t, 0.0, 1.0) * ab;
  return {t, at, (p - at).norm()};
}

// Parameter in [0, 1] of the point of segment a-b nearest to p.
inline double segment_parameter(const Vec2& p, const Vec2& a, const Vec2& b) {
  return std::clamp(project_on_segment(p, a, b).t, 0.0, 1.0);
}

inline double point_segment_distance(const Vec2& p, const Vec2& a, const Vec2& b) {
  return project_on_segment(p, a, b).distance;
}

// Whether the ray from p towards +x crosses edge a-b, the crossing abscissa interpolated from a.
// Half-open in y, so a vertex on the ray is counted once over its two edges.
inline bool ray_crosses(const Vec2& p, const Vec2& a, const Vec2& b) {
  return (a.y() > p.y()) != (b.y() > p.y()) &&
         p.x() < a.x() + (p.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
}

// p in the closed triangle a, b, c of either orientation (no tolerance).
inline bool point_in_triangle(const Vec2& p, const Vec2& a, const Vec2& b, const Vec2& c) {
  const double s0 = cross(b - a, p - a), s1 = cross(c - b, p - b), s2 = cross(a - c, p - c);
  return (s0 >= 0 && s1 >= 0 && s2 >= 0) || (s0 <= 0 && s1 <= 0 && s2 <= 0);
}

// Whether closed segments p1-p2 and q1-q2 meet: they cross properly, or an end point of one is
// collinear with the other (orientation within eps) and inside its bounding box grown by tol.
bool segments_intersect(const Vec2& p1, const Vec2& p2, const Vec2& q1, const Vec2& q2,
                        double eps, double tol);

// Like segments_intersect, but an end point touches the other segment when it is within
// distance tol of it, whatever its orientation: the particle generator's check on outlines.
bool segments_touch(const Vec2& p1, const Vec2& p2, const Vec2& q1, const Vec2& q2, double eps,
                    double tol);

// Twice the signed area (> 0: counter-clockwise), shoelace sum of p_i x p_{i+1}.
double twice_signed_area(const std::vector<Vec2>& poly);

// Signed area (> 0: counter-clockwise) as a fan from the first vertex, which keeps round-off
// small for a polygon far from the origin. 0 for fewer than 3 vertices.
double polygon_signed_area(const std::vector<Vec2>& poly);

// What keeps a closed polygon from being simple, edge k running from p[k] to p[k+1 mod n].
struct PolygonDefect {
  enum Kind { None, ZeroEdge, FoldBack, Crossing };
  Kind kind = None;
  // ZeroEdge: edge i; FoldBack: edge j = i+1 runs back along edge i; Crossing: the
  // non-adjacent edges i < j meet (segments_intersect).
  std::size_t i = 0, j = 0;
  explicit operator bool() const { return kind != None; }
};

// The first defect, scanning edge i = 0, 1, ...: its zero length (<= tol, only when
// `zero_edges`), then edge i+1 folding back onto it, then its meeting a later non-adjacent edge.
// eps is the orientation tolerance, tol the coordinate one.
PolygonDefect find_polygon_defect(const std::vector<Vec2>& poly, double eps, double tol,
                                  bool zero_edges);

// "<what> intersects itself: edge 2-3 meets edge 5-0 (points are numbered from 0)" and the
// like, for an n-vertex polygon; "" for None.
std::string defect_message(const PolygonDefect& d, std::size_t n, const std::string& what);

// Point in a closed polygon, boundary included: inside by the crossing rule, or within tol of
// an edge. Edge (i-1, i) is interpolated from vertex i (the region metrics' arithmetic).
bool point_in_polygon(const Vec2& p, const std::vector<Vec2>& poly, double tol);

// The same test with tol = 1e-12 of the bounding-box diagonal; false for fewer than 3 vertices.
// Edge (i, i+1) is interpolated from vertex i and edges out of p's y band +- tol are skipped
// (the particle generator's arithmetic). The two forms may round an edge crossing differently
// in the last bit, so each caller keeps the one it always used.
bool point_in_polygon(const Vec2& p, const std::vector<Vec2>& poly);

// Sutherland-Hodgman step: `out` is the part of polygon `in` on the left of (or on) the line
// a->b.
void clip_to_half_plane(const std::vector<Vec2>& in, const Vec2& a, const Vec2& b,
                        std::vector<Vec2>& out);

// Whether every turn of the closed polygon is to the left or straight.
bool is_convex(const std::vector<Vec2>& poly);

// Closed convex counter-clockwise polygon contains p (no tolerance).
bool convex_contains(const std::vector<Vec2>& poly, const Vec2& p);

}  // namespace pfem
