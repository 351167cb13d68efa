// Unit tests of the Delaunay + alpha-shape mesher (src/pfem/geometry).
#include "pfem/geometry/alpha_shape_mesh.hpp"
#include "pfem/geometry/wall_overlap.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <set>

namespace pfem {
namespace {

// ---- helpers --------------------------------------------------------------------------------

double cross(const Vec2& u, const Vec2& v) { return u.x() * v.y() - u.y() * v.x(); }

double signed_area(const std::vector<Vec2>& pts, const Triangle& t) {
  return 0.5 * cross(pts[t[1]] - pts[t[0]], pts[t[2]] - pts[t[0]]);
}

double total_area(const std::vector<Vec2>& pts, const BodyMesh& mesh) {
  double a = 0.0;
  for (const Triangle& t : mesh.triangles) a += signed_area(pts, t);
  return a;
}

double loop_signed_area(const std::vector<Vec2>& pts, const std::vector<int32_t>& loop) {
  double a = 0.0;
  for (std::size_t k = 0; k < loop.size(); ++k)
    a += cross(pts[loop[k]], pts[loop[(k + 1) % loop.size()]]);
  return 0.5 * a;
}

Vec2 centroid(const std::vector<Vec2>& pts, const Triangle& t) {
  return (pts[t[0]] + pts[t[1]] + pts[t[2]]) / 3.0;
}

bool covered(const std::vector<Vec2>& pts, const BodyMesh& mesh, const Vec2& p) {
  for (const Triangle& t : mesh.triangles) {
    const Vec2 &a = pts[t[0]], &b = pts[t[1]], &c = pts[t[2]];
    if (cross(b - a, p - a) >= 0 && cross(c - b, p - b) >= 0 && cross(a - c, p - c) >= 0)
      return true;
  }
  return false;
}

// Grid points (x0 + i*h, y0 + j*h), i < nx, j < ny, optionally filtered by `keep`.
std::vector<Vec2> grid(int nx, int ny, double h = 1.0, double x0 = 0.0, double y0 = 0.0,
                       const std::function<bool(const Vec2&)>& keep = nullptr) {
  std::vector<Vec2> pts;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const Vec2 p(x0 + i * h, y0 + j * h);
      if (!keep || keep(p)) pts.push_back(p);
    }
  return pts;
}

// [0,10]^2 minus the open notch (5,10] x (5,10].
std::vector<Vec2> l_shape() {
  return grid(11, 11, 1.0, 0.0, 0.0, [](const Vec2& p) { return !(p.x() > 5 && p.y() > 5); });
}

// Convex hull by Andrew's monotone chain, counter-clockwise, KEEPING collinear boundary points
// (pop only on strict right turns). Adequate for the grid-like clouds used here.
std::vector<int32_t> convex_hull_with_collinear(const std::vector<Vec2>& pts) {
  std::vector<int32_t> idx(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) idx[i] = static_cast<int32_t>(i);
  std::sort(idx.begin(), idx.end(), [&](int32_t a, int32_t b) {
    return pts[a].x() < pts[b].x() || (pts[a].x() == pts[b].x() && pts[a].y() < pts[b].y());
  });
  auto chain = [&](const std::vector<int32_t>& order) {
    std::vector<int32_t> h;
    for (int32_t i : order) {
      while (h.size() >= 2 &&
             cross(pts[h[h.size() - 1]] - pts[h[h.size() - 2]], pts[i] - pts[h[h.size() - 2]]) < 0)
        h.pop_back();
      h.push_back(i);
    }
    h.pop_back();  // the last point starts the other chain
    return h;
  };
  std::vector<int32_t> lower = chain(idx);
  std::reverse(idx.begin(), idx.end());
  std::vector<int32_t> upper = chain(idx);
  lower.insert(lower.end(), upper.begin(), upper.end());
  return lower;
}

// Structural invariants every mesh must satisfy.
void expect_consistent(const std::vector<Vec2>& pts, const BodyMesh& mesh) {
  const std::size_t n = pts.size();
  ASSERT_EQ(mesh.on_boundary.size(), n);
  ASSERT_EQ(mesh.is_free.size(), n);
  ASSERT_EQ(mesh.normals.size(), n);
  ASSERT_EQ(mesh.triangle_component.size(), mesh.triangles.size());
  for (const Triangle& t : mesh.triangles) EXPECT_GT(signed_area(pts, t), 0.0);  // CCW
  // Every boundary edge appears in exactly one loop, and every loop is simple.
  std::multiset<std::pair<int32_t, int32_t>> from_edges, from_loops;
  for (const auto& e : mesh.boundary_edges) from_edges.insert({e[0], e[1]});
  for (const auto& loop : mesh.boundary_loops) {
    std::set<int32_t> seen(loop.begin(), loop.end());
    EXPECT_EQ(seen.size(), loop.size()) << "loop visits a vertex twice";
    for (std::size_t k = 0; k < loop.size(); ++k)
      from_loops.insert({loop[k], loop[(k + 1) % loop.size()]});
  }
  EXPECT_EQ(from_edges, from_loops);
  for (std::size_t i = 0; i < n; ++i) {
    if (mesh.on_boundary[i])
      EXPECT_NEAR(mesh.normals[i].norm(), 1.0, 1e-12);
    else
      EXPECT_EQ(mesh.normals[i].norm(), 0.0);
  }
}

// ---- tests ----------------------------------------------------------------------------------

TEST(Circumradius, RightTriangleWithUnitLegs) {
  EXPECT_NEAR(circumradius(Vec2(0, 0), Vec2(1, 0), Vec2(0, 1)), std::sqrt(2.0) / 2.0, 1e-15);
  EXPECT_TRUE(std::isinf(circumradius(Vec2(0, 0), Vec2(1, 0), Vec2(2, 0))));
}

TEST(AlphaShape, SquareGrid) {
  const auto pts = grid(11, 11);
  const BodyMesh mesh = build_alpha_shape_mesh(pts, AlphaShapeParams{});
  expect_consistent(pts, mesh);
  EXPECT_EQ(mesh.triangles.size(), 200u);
  EXPECT_NEAR(total_area(pts, mesh), 100.0, 1e-12);
  EXPECT_EQ(mesh.n_components, 1);
  ASSERT_EQ(mesh.boundary_loops.size(), 1u);
  EXPECT_EQ(mesh.boundary_loops[0].size(), 40u);
  EXPECT_EQ(std::count(mesh.on_boundary.begin(), mesh.on_boundary.end(), 1), 40);
  EXPECT_EQ(std::count(mesh.is_free.begin(), mesh.is_free.end(), 1), 0);
  EXPECT_NEAR(loop_signed_area(pts, mesh.boundary_loops[0]), 100.0, 1e-12);  // CCW outer loop

  auto id = [](int i, int j) { return j * 11 + i; };
  EXPECT_TRUE(mesh.normals[id(5, 0)].isApprox(Vec2(0, -1)));   // bottom
  EXPECT_TRUE(mesh.normals[id(10, 5)].isApprox(Vec2(1, 0)));   // right
  EXPECT_TRUE(mesh.normals[id(5, 10)].isApprox(Vec2(0, 1)));   // top
  EXPECT_TRUE(mesh.normals[id(0, 5)].isApprox(Vec2(-1, 0)));   // left
  EXPECT_TRUE(mesh.normals[id(0, 0)].isApprox(Vec2(-1, -1).normalized()));  // corner
  EXPECT_FALSE(mesh.on_boundary[id(5, 5)]);
  // Regular grid: every interior particle has h between 1 and sqrt(2).
  EXPECT_GE(mesh.nodal_h[id(5, 5)], 1.0);
  EXPECT_LE(mesh.nodal_h[id(5, 5)], std::sqrt(2.0));
}

TEST(AlphaShape, LShapeRecoversReentrantCorner) {
  const auto pts = l_shape();
  AlphaShapeParams params;
  params.alpha = 1.2;
  const BodyMesh mesh = build_alpha_shape_mesh(pts, params);
  expect_consistent(pts, mesh);
  EXPECT_NEAR(total_area(pts, mesh), 75.0, 0.5);
  for (const Triangle& t : mesh.triangles) {
    const Vec2 c = centroid(pts, t);
    const bool deep_in_notch = c.x() > 6.0 && c.y() > 6.0;
    EXPECT_FALSE(deep_in_notch) << "triangle centroid (" << c.x() << ", " << c.y() << ")";
  }
  EXPECT_FALSE(covered(pts, mesh, Vec2(7.5, 7.5)));
  EXPECT_TRUE(covered(pts, mesh, Vec2(2.5, 7.5)));
  EXPECT_EQ(mesh.n_components, 1);
  ASSERT_EQ(mesh.boundary_loops.size(), 1u);
  EXPECT_GT(loop_signed_area(pts, mesh.boundary_loops[0]), 0.0);
  // Both notch sides are boundary, with normals pointing into the notch.
  auto at = [&](double x, double y) {
    return std::find(pts.begin(), pts.end(), Vec2(x, y)) - pts.begin();
  };
  // The hull edge (5,10)-(10,5) spanning the notch (length 7.07) is an outlier for h at its ends.
  EXPECT_LE(mesh.nodal_h[at(5, 10)], std::sqrt(2.0));
  EXPECT_LE(mesh.nodal_h[at(10, 5)], std::sqrt(2.0));
  EXPECT_GE(mesh.nodal_h[at(5, 10)], 1.0);
  EXPECT_TRUE(mesh.normals[at(5, 8)].isApprox(Vec2(1, 0)));
  EXPECT_TRUE(mesh.normals[at(8, 5)].isApprox(Vec2(0, 1)));
}

TEST(AlphaShape, HugeAlphaGivesConvexHull) {
  const auto pts = l_shape();
  AlphaShapeParams params;
  params.alpha = 1e9;
  const BodyMesh mesh = build_alpha_shape_mesh(pts, params);
  expect_consistent(pts, mesh);

  const std::vector<int32_t> hull = convex_hull_with_collinear(pts);
  std::vector<Vec2> hull_pts;
  for (int32_t i : hull) hull_pts.push_back(pts[i]);
  double hull_area = 0.0;
  for (std::size_t k = 0; k < hull_pts.size(); ++k)
    hull_area += 0.5 * cross(hull_pts[k], hull_pts[(k + 1) % hull_pts.size()]);
  EXPECT_NEAR(hull_area, 100.0 - 12.5, 1e-12);  // the notch corner triangle is cut off
  EXPECT_NEAR(total_area(pts, mesh), hull_area, 1e-9);

  ASSERT_EQ(mesh.boundary_loops.size(), 1u);
  std::vector<int32_t> loop = mesh.boundary_loops[0];
  ASSERT_EQ(loop.size(), hull.size());
  // Same cyclic sequence: rotate the loop to start where the hull starts.
  const auto first = std::find(loop.begin(), loop.end(), hull[0]);
  ASSERT_NE(first, loop.end());
  std::rotate(loop.begin(), first, loop.end());
  EXPECT_EQ(loop, hull);
}

TEST(AlphaShape, TwoSeparatedClusters) {
  std::vector<Vec2> pts = grid(5, 5, 1.0, 0.0, 0.0);
  const std::size_t n_first = pts.size();
  const std::vector<Vec2> second = grid(5, 5, 1.0, 14.0, 0.0);  // gap of 10 between clusters
  pts.insert(pts.end(), second.begin(), second.end());

  const BodyMesh mesh = build_alpha_shape_mesh(pts, AlphaShapeParams{});
  expect_consistent(pts, mesh);
  EXPECT_EQ(mesh.n_components, 2);
  EXPECT_EQ(mesh.boundary_loops.size(), 2u);
  EXPECT_NEAR(total_area(pts, mesh), 32.0, 1e-12);
  for (std::size_t k = 0; k < mesh.triangles.size(); ++k) {
    const Triangle& t = mesh.triangles[k];
    const int in_first = (t[0] < static_cast<int32_t>(n_first)) +
                         (t[1] < static_cast<int32_t>(n_first)) +
                         (t[2] < static_cast<int32_t>(n_first));
    EXPECT_TRUE(in_first == 0 || in_first == 3) << "triangle links the clusters";
  }
  // Component ids separate the clusters too.
  std::set<int32_t> comps_first, comps_second;
  for (std::size_t k = 0; k < mesh.triangles.size(); ++k)
    (mesh.triangles[k][0] < static_cast<int32_t>(n_first) ? comps_first : comps_second)
        .insert(mesh.triangle_component[k]);
  EXPECT_EQ(comps_first.size(), 1u);
  EXPECT_EQ(comps_second.size(), 1u);
  EXPECT_NE(*comps_first.begin(), *comps_second.begin());
}

TEST(AlphaShape, SquareWithHole) {
  const Vec2 centre(9.5, 9.5);
  const auto pts = grid(20, 20, 1.0, 0.0, 0.0,
                        [&](const Vec2& p) { return (p - centre).norm() >= 3.0; });
  const BodyMesh mesh = build_alpha_shape_mesh(pts, AlphaShapeParams{});
  expect_consistent(pts, mesh);
  EXPECT_EQ(mesh.n_components, 1);
  ASSERT_EQ(mesh.boundary_loops.size(), 2u);
  int n_ccw = 0, n_cw = 0;
  for (const auto& loop : mesh.boundary_loops) {
    const double a = loop_signed_area(pts, loop);
    if (a > 0) {
      ++n_ccw;
      EXPECT_NEAR(a, 19.0 * 19.0, 1e-9);
    } else {
      ++n_cw;
      // The hole polygon runs through the first kept particles around the disc of radius 3.
      EXPECT_GT(-a, M_PI * 3.0 * 3.0 * 0.8);
      EXPECT_LT(-a, M_PI * 4.5 * 4.5);
    }
  }
  EXPECT_EQ(n_ccw, 1);
  EXPECT_EQ(n_cw, 1);
  EXPECT_FALSE(covered(pts, mesh, centre));
  // Normals on the hole boundary point towards the hole centre.
  for (const auto& loop : mesh.boundary_loops) {
    if (loop_signed_area(pts, loop) > 0) continue;
    for (int32_t v : loop) EXPECT_GT(mesh.normals[v].dot(centre - pts[v]), 0.0);
  }
}

TEST(AlphaShape, IsolatedParticleIsFree) {
  std::vector<Vec2> pts = grid(11, 11);
  pts.emplace_back(100.0, 100.0);
  const int32_t far = static_cast<int32_t>(pts.size() - 1);
  const BodyMesh mesh = build_alpha_shape_mesh(pts, AlphaShapeParams{});
  expect_consistent(pts, mesh);
  EXPECT_TRUE(mesh.is_free[far]);
  EXPECT_FALSE(mesh.on_boundary[far]);
  for (const Triangle& t : mesh.triangles)
    EXPECT_TRUE(t[0] != far && t[1] != far && t[2] != far);
  EXPECT_EQ(std::count(mesh.is_free.begin(), mesh.is_free.end(), 1), 1);
  EXPECT_NEAR(total_area(pts, mesh), 100.0, 1e-12);
}

TEST(AlphaShape, CollinearAndTinyClouds) {
  std::vector<Vec2> line;
  for (int i = 0; i < 10; ++i) line.emplace_back(i, 0.5 * i);
  for (const auto& pts : {line, std::vector<Vec2>{}, std::vector<Vec2>{Vec2(0, 0)},
                          std::vector<Vec2>{Vec2(0, 0), Vec2(1, 0)}}) {
    const BodyMesh mesh = build_alpha_shape_mesh(pts, AlphaShapeParams{});
    EXPECT_TRUE(mesh.triangles.empty());
    EXPECT_TRUE(mesh.boundary_edges.empty());
    EXPECT_TRUE(mesh.boundary_loops.empty());
    EXPECT_EQ(mesh.n_components, 0);
    ASSERT_EQ(mesh.is_free.size(), pts.size());
    for (uint8_t f : mesh.is_free) EXPECT_TRUE(f);
    EXPECT_EQ(mesh.nodal_h.size(), pts.size());
  }
  // The 1D triangulation still gives a spacing.
  const BodyMesh mesh = build_alpha_shape_mesh(line, AlphaShapeParams{});
  EXPECT_NEAR(mesh.nodal_h[4], std::sqrt(1.25), 1e-12);
}

TEST(AlphaShape, DuplicatePointsDoNotCrash) {
  const auto base = grid(11, 11);
  std::vector<Vec2> pts = base;
  pts.insert(pts.end(), base.begin(), base.end());  // every particle twice
  const BodyMesh mesh = build_alpha_shape_mesh(pts, AlphaShapeParams{});
  expect_consistent(pts, mesh);
  EXPECT_EQ(mesh.triangles.size(), 200u);
  EXPECT_NEAR(total_area(pts, mesh), 100.0, 1e-12);
  // Exactly one particle of each coincident pair carries the merged vertex; the other is free.
  EXPECT_EQ(std::count(mesh.is_free.begin(), mesh.is_free.end(), 1),
            static_cast<long>(base.size()));
  for (std::size_t i = 0; i < base.size(); ++i)
    EXPECT_NE(mesh.is_free[i], mesh.is_free[i + base.size()]);
  // All-coincident cloud.
  const BodyMesh same = build_alpha_shape_mesh(std::vector<Vec2>(5, Vec2(1, 2)), {});
  EXPECT_TRUE(same.triangles.empty());
  EXPECT_EQ(std::count(same.is_free.begin(), same.is_free.end(), 1), 5);
}

TEST(ExtractBoundary, TwoTriangleSquare) {
  const std::vector<Vec2> pts = {Vec2(0, 0), Vec2(1, 0), Vec2(1, 1), Vec2(0, 1)};
  BodyMesh mesh;
  mesh.triangles = {Triangle{0, 1, 2}, Triangle{0, 2, 3}};
  extract_boundary(pts, mesh);
  expect_consistent(pts, mesh);
  std::vector<std::array<int32_t, 2>> edges = mesh.boundary_edges;
  std::sort(edges.begin(), edges.end());
  const std::vector<std::array<int32_t, 2>> expected = {{0, 1}, {1, 2}, {2, 3}, {3, 0}};
  EXPECT_EQ(edges, expected);
  ASSERT_EQ(mesh.boundary_loops.size(), 1u);
  EXPECT_NEAR(loop_signed_area(pts, mesh.boundary_loops[0]), 1.0, 1e-15);
  EXPECT_EQ(mesh.n_components, 1);
  for (int i = 0; i < 4; ++i) {
    EXPECT_TRUE(mesh.on_boundary[i]);
    EXPECT_FALSE(mesh.is_free[i]);
  }
  EXPECT_TRUE(mesh.normals[0].isApprox(Vec2(-1, -1).normalized()));
}

TEST(ExtractBoundary, TrianglesTouchingAtOneVertexGiveTwoLoops) {
  // Bow tie: body sectors in the third and first quadrants around the shared vertex 0 (sizes
  // differ so that the nodal normal at the shared vertex does not cancel out).
  const std::vector<Vec2> pts = {Vec2(0, 0), Vec2(-1, 0), Vec2(0, -1), Vec2(2, 0), Vec2(0, 2)};
  BodyMesh mesh;
  mesh.triangles = {Triangle{0, 1, 2}, Triangle{0, 3, 4}};
  extract_boundary(pts, mesh);
  expect_consistent(pts, mesh);
  EXPECT_EQ(mesh.n_components, 2);  // touching at a vertex is not edge-connected
  ASSERT_EQ(mesh.boundary_loops.size(), 2u);
  double area_sum = 0.0;
  for (const auto& loop : mesh.boundary_loops) {
    EXPECT_EQ(loop.size(), 3u);
    EXPECT_NE(std::find(loop.begin(), loop.end(), 0), loop.end());
    area_sum += loop_signed_area(pts, loop);
  }
  EXPECT_NEAR(area_sum, 2.5, 1e-15);  // each loop is its own triangle: 0.5 + 2
}

TEST(ExtractBoundary, PinchedRingSplitsIntoOuterAndHoleLoops) {
  // Unit cells around the hole [1,2]^2 on a 4x4 point grid, open on the left except for one
  // triangle (0,1)-(1,1)-(1,2) whose top vertex touches the cell [1,2]x[2,3] only at (1,2).
  // The outer loop and the hole loop both pass once through that pinch vertex.
  std::vector<Vec2> pts;
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i) pts.emplace_back(i, j);
  auto id = [](int i, int j) { return j * 4 + i; };
  BodyMesh mesh;
  for (auto [i, j] : std::vector<std::pair<int, int>>{{0, 0}, {1, 0}, {2, 0}, {2, 1}, {2, 2}, {1, 2}}) {
    mesh.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
    mesh.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
  }
  mesh.triangles.push_back({id(0, 1), id(1, 1), id(1, 2)});
  extract_boundary(pts, mesh);
  expect_consistent(pts, mesh);
  EXPECT_EQ(mesh.n_components, 1);
  ASSERT_EQ(mesh.boundary_loops.size(), 2u);
  double area_sum = 0.0;
  for (const auto& loop : mesh.boundary_loops) {
    const double a = loop_signed_area(pts, loop);
    area_sum += a;
    EXPECT_TRUE(std::abs(a - 7.5) < 1e-12 || std::abs(a + 1.0) < 1e-12) << a;
    EXPECT_NE(std::find(loop.begin(), loop.end(), id(1, 2)), loop.end());
  }
  EXPECT_NEAR(area_sum, 6.5, 1e-12);  // outer polygon minus hole = body area
  EXPECT_EQ(std::count(mesh.is_free.begin(), mesh.is_free.end(), 1), 2);  // (0,2) and (0,3)
}

TEST(ExtractBoundary, RecomputingFromTrianglesMatchesTheBuild) {
  // Jittered cloud with a hole: build_alpha_shape_mesh gets adjacency from CGAL, extract_boundary
  // re-derives it from the triangle list; both must agree.
  std::vector<Vec2> pts;
  uint32_t state = 12345;
  auto jitter = [&] {
    state = state * 1664525u + 1013904223u;
    return 0.2 * (state / 4294967296.0 - 0.5);  // +-0.1
  };
  for (int j = 0; j < 30; ++j)
    for (int i = 0; i < 40; ++i) {
      const Vec2 p(i + jitter(), j + jitter());
      if ((p - Vec2(20, 15)).norm() > 6.0) pts.push_back(p);
    }
  const BodyMesh built = build_alpha_shape_mesh(pts, AlphaShapeParams{});
  expect_consistent(pts, built);
  EXPECT_EQ(built.n_components, 1);
  EXPECT_EQ(built.boundary_loops.size(), 2u);

  BodyMesh again;
  again.triangles = built.triangles;
  extract_boundary(pts, again);
  expect_consistent(pts, again);
  auto sorted = [](std::vector<std::array<int32_t, 2>> e) {
    std::sort(e.begin(), e.end());
    return e;
  };
  EXPECT_EQ(sorted(again.boundary_edges), sorted(built.boundary_edges));
  EXPECT_EQ(again.on_boundary, built.on_boundary);
  EXPECT_EQ(again.is_free, built.is_free);
  EXPECT_EQ(again.n_components, built.n_components);
  EXPECT_EQ(again.boundary_loops.size(), built.boundary_loops.size());
  for (std::size_t i = 0; i < pts.size(); ++i)
    EXPECT_NEAR((again.normals[i] - built.normals[i]).norm(), 0.0, 1e-12);
}

TEST(AlphaShape, RepeatedCallsOfDifferentSizesAgree) {
  // The builder reuses per-thread scratch; a small cloud after a large one must not see stale data.
  const auto small = l_shape();
  const BodyMesh first = build_alpha_shape_mesh(small, AlphaShapeParams{});
  (void)build_alpha_shape_mesh(grid(60, 60), AlphaShapeParams{});
  const BodyMesh again = build_alpha_shape_mesh(small, AlphaShapeParams{});
  EXPECT_EQ(again.triangles, first.triangles);
  EXPECT_EQ(again.nodal_h, first.nodal_h);
  EXPECT_EQ(again.boundary_edges, first.boundary_edges);
  EXPECT_EQ(again.boundary_loops, first.boundary_loops);
  EXPECT_EQ(again.triangle_component, first.triangle_component);
}

TEST(AlphaShape, StronglyJitteredCloudHasNoSpuriousHoles) {
  // A lattice jittered by up to 0.3 spacing (the irregularity of a flowing powder) must stay one
  // solid body at alpha = 1.2: one component, one boundary loop, area close to the square's.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-0.3, 0.3);
  std::vector<Vec2> pts;
  const int n = 60;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const bool edge = i == 0 || j == 0 || i == n || j == n;
      pts.emplace_back(i + (edge ? 0.0 : U(rng)), j + (edge ? 0.0 : U(rng)));
    }
  const BodyMesh mesh = build_alpha_shape_mesh(pts, AlphaShapeParams{});
  EXPECT_EQ(mesh.n_components, 1);
  EXPECT_EQ(mesh.boundary_loops.size(), 1u);
  double area = 0;
  for (const Triangle& t : mesh.triangles) {
    const Vec2 e1 = pts[t[1]] - pts[t[0]], e2 = pts[t[2]] - pts[t[0]];
    area += 0.5 * (e1.x() * e2.y() - e1.y() * e2.x());
  }
  EXPECT_NEAR(area, double(n) * n, 1e-9 * n * n);
}

}  // namespace
// segment_depth_in_triangle: the largest over the segment of the smallest distance to the three
// edge lines. Right triangle (0,0), (2,0), (0,2): inradius r = 2 / (2 + sqrt 2).
TEST(WallOverlap, SegmentDepthInATriangle) {
  const Vec2 a(0, 0), b(2, 0), c(0, 2);
  const double r = 2.0 / (2.0 + std::sqrt(2.0));
  // Through the incentre (r, r), parallel to the x axis: deepest at the incentre.
  EXPECT_NEAR(segment_depth_in_triangle(a, b, c, Vec2(-1, r), Vec2(3, r)), r, 1e-12);
  // Ending inside: the deepest point is the end (0.5, 0.25), 0.25 above the bottom edge.
  EXPECT_NEAR(segment_depth_in_triangle(a, b, c, Vec2(0.5, -1), Vec2(0.5, 0.25)), 0.25, 1e-12);
  // Along the bottom edge: depth 0; below it: negative (misses).
  EXPECT_NEAR(segment_depth_in_triangle(a, b, c, Vec2(-1, 0), Vec2(3, 0)), 0.0, 1e-12);
  EXPECT_LT(segment_depth_in_triangle(a, b, c, Vec2(-1, -0.1), Vec2(3, -0.1)), 0.0);
  // Beyond the hypotenuse.
  EXPECT_LT(segment_depth_in_triangle(a, b, c, Vec2(3, 0), Vec2(0, 3)), 0.0);
}

// A tool occupying the quadrant x < 0, y < 0 (its corner at the origin, boundary (-3, 0) ->
// (0, 0) -> (0, -3)) and particles around the corner: on its top face, on its side and outside.
// The triangle that joins the top-face particle (-1, 0.01) to the side particle (0.01, -1)
// across the corner covers it (the corner alone is 0.45 deep, h = 1) and is flagged; the
// triangles that rest on a face (particles 0.01 off it) are not, at the 0.05 h threshold.
TEST(WallOverlap, TriangleAcrossAConvexToolCornerIsFlagged) {
  const std::vector<Vec2> pts = {{-1, 0.01}, {0.01, -1}, {1, 1}, {-2, 0.01}, {-1.5, 1}};
  const std::vector<double> h(pts.size(), 1.0);
  const std::vector<Triangle> tris = {{0, 1, 2}, {3, 0, 4}, {0, 2, 4}};
  const std::vector<Vec2> wall_x = {{-3, 0}, {0, 0}, {0, -3}};
  const std::vector<std::array<int32_t, 2>> walls = {{0, 1}, {1, 2}};
  const auto flags = triangles_covering_walls(pts, tris, h, wall_x, walls, 0.05);
  ASSERT_EQ(flags.size(), 3u);
  EXPECT_EQ(flags[0], 1);  // across the corner
  EXPECT_EQ(flags[1], 0);  // resting on the top face
  EXPECT_EQ(flags[2], 0);  // above the corner, away from the tool
  // No point is deeper than the triangle's inradius (0.51): a threshold of 0.8 keeps it.
  EXPECT_EQ(triangles_covering_walls(pts, tris, h, wall_x, walls, 0.8)[0], 0);
}

}  // namespace pfem
