// geometry/polygon: the shared 2D predicates on shapes whose answers are known exactly.
#include "pfem/geometry/polygon.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace {

using pfem::Vec2;

std::vector<Vec2> unit_square() { return {{0, 0}, {1, 0}, {1, 1}, {0, 1}}; }

// Counter-clockwise L: the 10 x 10 square without its top-right 5 x 5 quarter (area 75).
std::vector<Vec2> l_shape() { return {{0, 0}, {10, 0}, {10, 5}, {5, 5}, {5, 10}, {0, 10}}; }

TEST(Polygon, CrossAndOrientation) {
  EXPECT_DOUBLE_EQ(pfem::cross(Vec2(1, 0), Vec2(0, 1)), 1.0);
  EXPECT_DOUBLE_EQ(pfem::cross(Vec2(0, 1), Vec2(1, 0)), -1.0);
  EXPECT_DOUBLE_EQ(pfem::cross(Vec2(2, 3), Vec2(4, 6)), 0.0);  // parallel
  EXPECT_DOUBLE_EQ(pfem::cross(Vec2(3, 1), Vec2(1, 2)), 5.0);
  const Vec2 a(0, 0), b(2, 0);
  EXPECT_EQ(pfem::orientation(a, b, Vec2(1, 1), 0.0), 1);
  EXPECT_EQ(pfem::orientation(a, b, Vec2(1, -1), 0.0), -1);
  EXPECT_EQ(pfem::orientation(a, b, Vec2(5, 0), 0.0), 0);
  // |cross| = 2 * 1e-3 lies inside a tolerance of 1e-2 only.
  EXPECT_EQ(pfem::orientation(a, b, Vec2(1, 1e-3), 1e-2), 0);
  EXPECT_EQ(pfem::orientation(a, b, Vec2(1, 1e-3), 1e-4), 1);
}

TEST(Polygon, PointSegmentDistanceAndProjection) {
  const Vec2 a(0, 0), b(4, 0);
  EXPECT_DOUBLE_EQ(pfem::point_segment_distance(Vec2(1, 3), a, b), 3.0);  // over the inside
  EXPECT_DOUBLE_EQ(pfem::point_segment_distance(Vec2(7, 4), a, b), 5.0);  // past b: 3-4-5
  EXPECT_DOUBLE_EQ(pfem::point_segment_distance(Vec2(-3, -4), a, b), 5.0);  // before a
  EXPECT_DOUBLE_EQ(pfem::point_segment_distance(Vec2(2, 0), a, b), 0.0);
  EXPECT_DOUBLE_EQ(pfem::point_segment_distance(Vec2(3, 4), a, a), 5.0);  // zero length
  EXPECT_DOUBLE_EQ(pfem::segment_parameter(Vec2(1, 3), a, b), 0.25);
  EXPECT_DOUBLE_EQ(pfem::segment_parameter(Vec2(9, 1), a, b), 1.0);
  EXPECT_DOUBLE_EQ(pfem::segment_parameter(Vec2(-9, 1), a, b), 0.0);
  // The projection keeps the parameter on the line unclamped, the point on the segment.
  const pfem::SegmentProjection q = pfem::project_on_segment(Vec2(6, -1), a, b);
  EXPECT_DOUBLE_EQ(q.t, 1.5);
  EXPECT_EQ(q.at, b);
  EXPECT_DOUBLE_EQ(q.distance, std::sqrt(5.0));
  // A diagonal segment: the foot of (0, 2) on y = x is (1, 1).
  const pfem::SegmentProjection d = pfem::project_on_segment(Vec2(0, 2), Vec2(0, 0), Vec2(2, 2));
  EXPECT_DOUBLE_EQ(d.t, 0.5);
  EXPECT_DOUBLE_EQ(d.at.x(), 1.0);
  EXPECT_DOUBLE_EQ(d.at.y(), 1.0);
  EXPECT_DOUBLE_EQ(d.distance, std::sqrt(2.0));
}

TEST(Polygon, SegmentIntersection) {
  const double eps = 1e-12, tol = 1e-12;
  // An X crossing, and the same segments moved apart.
  EXPECT_TRUE(pfem::segments_intersect(Vec2(0, 0), Vec2(2, 2), Vec2(0, 2), Vec2(2, 0), eps, tol));
  EXPECT_FALSE(pfem::segments_intersect(Vec2(0, 0), Vec2(1, 1), Vec2(3, 2), Vec2(4, 0), eps, tol));
  // A T: the end point (1, 0) lies on the other segment.
  EXPECT_TRUE(pfem::segments_intersect(Vec2(1, 0), Vec2(1, 1), Vec2(0, 0), Vec2(2, 0), eps, tol));
  // Collinear: overlapping, then disjoint with a gap of 1.
  EXPECT_TRUE(pfem::segments_intersect(Vec2(0, 0), Vec2(2, 0), Vec2(1, 0), Vec2(3, 0), eps, tol));
  EXPECT_FALSE(pfem::segments_intersect(Vec2(0, 0), Vec2(1, 0), Vec2(2, 0), Vec2(3, 0), eps, tol));
  // Parallel at distance 1.
  EXPECT_FALSE(pfem::segments_intersect(Vec2(0, 0), Vec2(2, 0), Vec2(0, 1), Vec2(2, 1), eps, tol));
}

TEST(Polygon, SegmentsTouchWithinDistance) {
  // (1, 0.01) is 0.01 from the segment y = 0: touching for tol = 0.02, not for tol = 0.005.
  const Vec2 a(0, 0), b(2, 0), c(1, 0.01), d(1, 1);
  EXPECT_TRUE(pfem::segments_touch(a, b, c, d, 1e-12, 0.02));
  EXPECT_FALSE(pfem::segments_touch(a, b, c, d, 1e-12, 0.005));
  EXPECT_TRUE(pfem::segments_touch(Vec2(0, 0), Vec2(2, 2), Vec2(0, 2), Vec2(2, 0), 1e-12, 0.0));
}

TEST(Polygon, SignedAreas) {
  EXPECT_DOUBLE_EQ(pfem::twice_signed_area(unit_square()), 2.0);
  EXPECT_DOUBLE_EQ(pfem::polygon_signed_area(unit_square()), 1.0);
  std::vector<Vec2> cw = l_shape();
  std::reverse(cw.begin(), cw.end());
  EXPECT_DOUBLE_EQ(pfem::polygon_signed_area(l_shape()), 75.0);
  EXPECT_DOUBLE_EQ(pfem::polygon_signed_area(cw), -75.0);
  EXPECT_DOUBLE_EQ(pfem::twice_signed_area(cw), -150.0);
  // A 3 x 2 rectangle far from the origin: the fan from the first vertex stays exact.
  const std::vector<Vec2> far = {{1e6, 1e6}, {1e6 + 3, 1e6}, {1e6 + 3, 1e6 + 2}, {1e6, 1e6 + 2}};
  EXPECT_DOUBLE_EQ(pfem::polygon_signed_area(far), 6.0);
  EXPECT_DOUBLE_EQ(pfem::polygon_signed_area(std::vector<Vec2>{Vec2(0, 0), Vec2(1, 0)}), 0.0);
}

TEST(Polygon, SimplePolygonHasNoDefect) {
  EXPECT_FALSE(pfem::find_polygon_defect(unit_square(), 1e-12, 1e-12, true));
  EXPECT_FALSE(pfem::find_polygon_defect(l_shape(), 1e-12, 1e-12, true));
}

TEST(Polygon, BowTieCrossing) {
  // Edges 0 (0,0)-(1,1) and 2 (1,0)-(0,1) cross at (0.5, 0.5).
  const std::vector<Vec2> bow = {{0, 0}, {1, 1}, {1, 0}, {0, 1}};
  const pfem::PolygonDefect d = pfem::find_polygon_defect(bow, 1e-12, 1e-12, false);
  ASSERT_EQ(d.kind, pfem::PolygonDefect::Crossing);
  EXPECT_EQ(d.i, 0u);
  EXPECT_EQ(d.j, 2u);
  EXPECT_EQ(pfem::defect_message(d, bow.size(), "polygon"),
            "polygon intersects itself: edge 0-1 meets edge 2-3 (points are numbered from 0)");
}

TEST(Polygon, FoldBackAndZeroEdge) {
  // (2, 0) -> (1, 0) runs back along (0, 0) -> (2, 0): edge 1 folds back onto edge 0.
  const std::vector<Vec2> spike = {{0, 0}, {2, 0}, {1, 0}, {1, 1}};
  const pfem::PolygonDefect f = pfem::find_polygon_defect(spike, 1e-12, 1e-12, false);
  ASSERT_EQ(f.kind, pfem::PolygonDefect::FoldBack);
  EXPECT_EQ(pfem::defect_message(f, spike.size(), "outline"),
            "outline intersects itself: edge 1-2 folds back onto edge 0-1");
  const std::vector<Vec2> repeated = {{0, 0}, {0, 0}, {1, 0}, {0, 1}};
  const pfem::PolygonDefect z = pfem::find_polygon_defect(repeated, 1e-12, 1e-12, true);
  ASSERT_EQ(z.kind, pfem::PolygonDefect::ZeroEdge);
  EXPECT_EQ(z.i, 0u);
  // Without the zero-length check, edges 1 and 3 meet in the repeated point instead.
  const pfem::PolygonDefect m = pfem::find_polygon_defect(repeated, 1e-12, 1e-12, false);
  EXPECT_EQ(m.kind, pfem::PolygonDefect::Crossing);
  EXPECT_EQ(m.i, 1u);
  EXPECT_EQ(m.j, 3u);
}

TEST(Polygon, PointInPolygonWithTolerance) {
  const std::vector<Vec2> l = l_shape();
  EXPECT_TRUE(pfem::point_in_polygon(Vec2(2, 8), l, 1e-9));
  EXPECT_TRUE(pfem::point_in_polygon(Vec2(8, 2), l, 1e-9));
  EXPECT_FALSE(pfem::point_in_polygon(Vec2(7, 7), l, 1e-9));  // the missing quarter
  EXPECT_FALSE(pfem::point_in_polygon(Vec2(-1, 5), l, 1e-9));
  // On an edge and on the reflex vertex: boundary counts as inside.
  EXPECT_TRUE(pfem::point_in_polygon(Vec2(10, 2), l, 1e-9));
  EXPECT_TRUE(pfem::point_in_polygon(Vec2(5, 5), l, 1e-9));
  // 0.05 outside the edge x = 10: inside only with a tolerance beyond 0.05.
  EXPECT_FALSE(pfem::point_in_polygon(Vec2(10.05, 2), l, 0.01));
  EXPECT_TRUE(pfem::point_in_polygon(Vec2(10.05, 2), l, 0.1));
}

TEST(Polygon, PointInPolygonRelativeTolerance) {
  const std::vector<Vec2> sq = unit_square();
  EXPECT_TRUE(pfem::point_in_polygon(Vec2(0.5, 0.5), sq));
  EXPECT_TRUE(pfem::point_in_polygon(Vec2(1.0, 0.5), sq));    // on an edge
  EXPECT_TRUE(pfem::point_in_polygon(Vec2(0.0, 0.0), sq));    // on a vertex
  EXPECT_FALSE(pfem::point_in_polygon(Vec2(1.001, 0.5), sq));
  EXPECT_FALSE(pfem::point_in_polygon(Vec2(2.0, 0.0), sq));   // on an edge's extension
  const std::vector<Vec2> two = {Vec2(0, 0), Vec2(1, 1)};
  EXPECT_FALSE(pfem::point_in_polygon(Vec2(0.5, 0.5), two));  // not a polygon
  // Level with the horizontal edge y = 5 of the L, right of it: outside.
  EXPECT_FALSE(pfem::point_in_polygon(Vec2(11, 5), l_shape()));
  EXPECT_TRUE(pfem::point_in_polygon(Vec2(3, 5), l_shape()));
}

TEST(Polygon, PointInTriangleEitherOrientation) {
  const Vec2 a(0, 0), b(4, 0), c(0, 4);
  EXPECT_TRUE(pfem::point_in_triangle(Vec2(1, 1), a, b, c));
  EXPECT_TRUE(pfem::point_in_triangle(Vec2(1, 1), a, c, b));  // clockwise
  EXPECT_TRUE(pfem::point_in_triangle(Vec2(2, 2), a, b, c));  // on the hypotenuse
  EXPECT_TRUE(pfem::point_in_triangle(b, a, b, c));
  EXPECT_FALSE(pfem::point_in_triangle(Vec2(3, 3), a, b, c));
  EXPECT_FALSE(pfem::point_in_triangle(Vec2(-0.1, 1), a, c, b));
}

TEST(Polygon, ClipSquareToHalfPlane) {
  // Keep the left of the upward line x = 0.25: a 0.25 x 1 strip of area 0.25.
  std::vector<Vec2> out;
  pfem::clip_to_half_plane(unit_square(), Vec2(0.25, 0), Vec2(0.25, 1), out);
  ASSERT_EQ(out.size(), 4u);
  EXPECT_DOUBLE_EQ(pfem::polygon_signed_area(out), 0.25);
  for (const Vec2& p : out) EXPECT_LE(p.x(), 0.25);
  // The diagonal cut y <= x (keeping the left of (1,1) -> (0,0)) leaves half the square.
  pfem::clip_to_half_plane(unit_square(), Vec2(1, 1), Vec2(0, 0), out);
  EXPECT_DOUBLE_EQ(pfem::polygon_signed_area(out), 0.5);
  // An upward line at x = -1 has the whole square on its right: nothing is left.
  pfem::clip_to_half_plane(unit_square(), Vec2(-1, 0), Vec2(-1, 1), out);
  EXPECT_TRUE(out.empty());
}

TEST(Polygon, ConvexityAndConvexContainment) {
  EXPECT_TRUE(pfem::is_convex(unit_square()));
  EXPECT_FALSE(pfem::is_convex(l_shape()));
  EXPECT_TRUE(pfem::convex_contains(unit_square(), Vec2(0.5, 0.5)));
  EXPECT_TRUE(pfem::convex_contains(unit_square(), Vec2(1.0, 0.5)));  // boundary
  EXPECT_FALSE(pfem::convex_contains(unit_square(), Vec2(1.5, 0.5)));
}

TEST(Polygon, RayCrossingIsHalfOpenInY) {
  // The ray from (0, 1) along +x passes through the shared vertex (2, 1) of two edges of a
  // diamond: exactly one of them counts, so the point is inside.
  const Vec2 p(0, 1);
  const int n = int(pfem::ray_crosses(p, Vec2(1, 0), Vec2(2, 1))) +
                int(pfem::ray_crosses(p, Vec2(2, 1), Vec2(1, 2)));
  EXPECT_EQ(n, 1);
  EXPECT_FALSE(pfem::ray_crosses(Vec2(3, 1), Vec2(2, 0), Vec2(2, 2)));  // edge left of p
  EXPECT_TRUE(pfem::ray_crosses(Vec2(1, 1), Vec2(2, 0), Vec2(2, 2)));
}

}  // namespace
