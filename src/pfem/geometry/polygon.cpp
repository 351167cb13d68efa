#include "pfem/geometry/polygon.hpp"

namespace pfem {

namespace {

// c, already known to be collinear with a-b, lies in the segment's bounding box (grown by tol).
bool in_box(const Vec2& a, const Vec2& b, const Vec2& c, double tol) {
  return c.x() >= std::min(a.x(), b.x()) - tol && c.x() <= std::max(a.x(), b.x()) + tol &&
         c.y() >= std::min(a.y(), b.y()) - tol && c.y() <= std::max(a.y(), b.y()) + tol;
}

}  // namespace

bool segments_intersect(const Vec2& p1, const Vec2& p2, const Vec2& q1, const Vec2& q2,
                        double eps, double tol) {
  const int d1 = orientation(q1, q2, p1, eps), d2 = orientation(q1, q2, p2, eps);
  const int d3 = orientation(p1, p2, q1, eps), d4 = orientation(p1, p2, q2, eps);
  if (d1 * d2 < 0 && d3 * d4 < 0) return true;  // proper crossing
  return (d1 == 0 && in_box(q1, q2, p1, tol)) || (d2 == 0 && in_box(q1, q2, p2, tol)) ||
         (d3 == 0 && in_box(p1, p2, q1, tol)) || (d4 == 0 && in_box(p1, p2, q2, tol));
}

bool segments_touch(const Vec2& p1, const Vec2& p2, const Vec2& q1, const Vec2& q2, double eps,
                    double tol) {
  const int o1 = orientation(p1, p2, q1, eps), o2 = orientation(p1, p2, q2, eps);
  const int o3 = orientation(q1, q2, p1, eps), o4 = orientation(q1, q2, p2, eps);
  if (o1 * o2 < 0 && o3 * o4 < 0) return true;
  return point_segment_distance(q1, p1, p2) <= tol || point_segment_distance(q2, p1, p2) <= tol ||
         point_segment_distance(p1, q1, q2) <= tol || point_segment_distance(p2, q1, q2) <= tol;
}

double twice_signed_area(const std::vector<Vec2>& poly) {
  const std::size_t n = poly.size();
  double a = 0;
  for (std::size_t i = 0; i < n; ++i) a += cross(poly[i], poly[(i + 1) % n]);
  return a;
}

double polygon_signed_area(const std::vector<Vec2>& poly) {
  const std::size_t n = poly.size();
  if (n < 3) return 0.0;
  double a = 0;
  for (std::size_t i = 1; i + 1 < n; ++i) a += cross(poly[i] - poly[0], poly[i + 1] - poly[0]);
  return 0.5 * a;
}

PolygonDefect find_polygon_defect(const std::vector<Vec2>& p, double eps, double tol,
                                  bool zero_edges) {
  const std::size_t n = p.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2 &a = p[i], &b = p[(i + 1) % n], &c = p[(i + 2) % n];
    if (zero_edges && (b - a).norm() <= tol) return {PolygonDefect::ZeroEdge, i, i};
    // Edge i+1 turning back along edge i: a zero-angle spike.
    if (orientation(a, b, c, eps) == 0 && (b - a).dot(c - b) < 0)
      return {PolygonDefect::FoldBack, i, (i + 1) % n};
    for (std::size_t j = i + 2; j < n; ++j) {
      if (i == 0 && j == n - 1) continue;  // adjacent through point 0
      if (segments_intersect(p[i], p[(i + 1) % n], p[j], p[(j + 1) % n], eps, tol))
        return {PolygonDefect::Crossing, i, j};
    }
  }
  return {};
}

std::string defect_message(const PolygonDefect& d, std::size_t n, const std::string& what) {
  auto edge = [&](std::size_t i) {
    return "edge " + std::to_string(i) + "-" + std::to_string((i + 1) % n);
  };
  switch (d.kind) {
    case PolygonDefect::ZeroEdge: return what + " has a zero-length " + edge(d.i);
    case PolygonDefect::FoldBack:
      return what + " intersects itself: " + edge(d.j) + " folds back onto " + edge(d.i);
    case PolygonDefect::Crossing:
      return what + " intersects itself: " + edge(d.i) + " meets " + edge(d.j) +
             " (points are numbered from 0)";
    case PolygonDefect::None: break;
  }
  return "";
}

bool point_in_polygon(const Vec2& p, const std::vector<Vec2>& poly, double tol) {
  const std::size_t n = poly.size();
  bool inside = false;
  for (std::size_t i = 0, j = n - 1; i < n; j = i++)
    if (ray_crosses(p, poly[i], poly[j])) inside = !inside;
  if (inside) return true;
  for (std::size_t i = 0; i < n; ++i)
    if (point_segment_distance(p, poly[i], poly[(i + 1) % n]) <= tol) return true;
  return false;
}

bool point_in_polygon(const Vec2& p, const std::vector<Vec2>& poly) {
  const std::size_t n = poly.size();
  if (n < 3) return false;
  Vec2 lo = poly[0], hi = poly[0];
  for (const Vec2& v : poly) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  const double tol = 1e-12 * (hi - lo).norm();
  bool inside = false;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2 &a = poly[i], &b = poly[(i + 1) % n];
    if (p.y() < std::min(a.y(), b.y()) - tol || p.y() > std::max(a.y(), b.y()) + tol) continue;
    if (point_segment_distance(p, a, b) <= tol) return true;  // on the boundary
    if (ray_crosses(p, a, b)) inside = !inside;
  }
  return inside;
}

void clip_to_half_plane(const std::vector<Vec2>& in, const Vec2& a, const Vec2& b,
                        std::vector<Vec2>& out) {
  out.clear();
  const std::size_t n = in.size();
  if (n == 0) return;
  const Vec2 d = b - a;
  Vec2 prev = in[n - 1];
  double s_prev = cross(d, prev - a);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2& cur = in[i];
    const double s_cur = cross(d, cur - a);
    // An edge crossing the line adds its crossing point (s = 0 there).
    if ((s_cur >= 0) != (s_prev >= 0))
      out.push_back(prev + (s_prev / (s_prev - s_cur)) * (cur - prev));
    if (s_cur >= 0) out.push_back(cur);
    prev = cur;
    s_prev = s_cur;
  }
}

bool is_convex(const std::vector<Vec2>& p) {
  const std::size_t n = p.size();
  for (std::size_t i = 0; i < n; ++i)
    if (cross(p[(i + 1) % n] - p[i], p[(i + 2) % n] - p[(i + 1) % n]) < 0) return false;
  return true;
}

bool convex_contains(const std::vector<Vec2>& p, const Vec2& x) {
  const std::size_t n = p.size();
  for (std::size_t i = 0; i < n; ++i)
    if (cross(p[(i + 1) % n] - p[i], x - p[i]) < 0) return false;
  return true;
}

}  // namespace pfem
