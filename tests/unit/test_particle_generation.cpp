// Particle generation: lattices inside polygons with holes, boundary particles, jitter, input
// validation, the graded (spacing_field) fill, and the gmsh ASCII (2.2 / 4.1) node reader.
#include "pfem/model/particle_generation.hpp"

#include "pfem/geometry/alpha_shape_mesh.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <unistd.h>
#include <vector>

using pfem::GeometryConfig;
using pfem::InputError;
using pfem::Vec2;

namespace {

const std::string kPath = "bodies[0].geometry";

std::vector<Vec2> rect(double x0, double y0, double x1, double y1) {
  return {Vec2(x0, y0), Vec2(x1, y0), Vec2(x1, y1), Vec2(x0, y1)};
}

// L-shape given clockwise: [0,10]^2 minus the upper-right quarter (5,10]x(5,10].
std::vector<Vec2> l_shape_cw() {
  return {Vec2(0, 0), Vec2(0, 10), Vec2(5, 10), Vec2(5, 5), Vec2(10, 5), Vec2(10, 0)};
}

std::vector<Vec2> circle(double r, int n) {
  std::vector<Vec2> c;
  for (int k = 0; k < n; ++k) {
    const double t = 2 * M_PI * k / n;
    c.emplace_back(r * std::cos(t), r * std::sin(t));
  }
  return c;
}

GeometryConfig config(std::vector<Vec2> outline, double s, const std::string& fill = "regular",
                      bool boundary_nodes = true) {
  GeometryConfig g;
  g.outline = std::move(outline);
  g.spacing = s;
  for (const auto& entry : pfem::enum_table(pfem::FillPattern{}))
    if (fill == entry.name) g.fill = entry.value;
  g.boundary_nodes = boundary_nodes;
  return g;
}

double segment_distance(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (p - (a + t * ab)).norm();
}

double boundary_distance(const Vec2& p, const std::vector<Vec2>& poly) {
  double d = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < poly.size(); ++i)
    d = std::min(d, segment_distance(p, poly[i], poly[(i + 1) % poly.size()]));
  return d;
}

size_t count_on_boundary(const std::vector<Vec2>& pts, const std::vector<Vec2>& poly,
                         double tol = 1e-9) {
  return static_cast<size_t>(std::count_if(pts.begin(), pts.end(), [&](const Vec2& p) {
    return boundary_distance(p, poly) <= tol;
  }));
}

std::vector<double> nearest_distances(const std::vector<Vec2>& pts) {
  std::vector<double> d(pts.size(), std::numeric_limits<double>::infinity());
  for (size_t i = 0; i < pts.size(); ++i)
    for (size_t j = 0; j < pts.size(); ++j)
      if (i != j) d[i] = std::min(d[i], (pts[i] - pts[j]).norm());
  return d;
}

double min_nearest(const std::vector<Vec2>& pts) {
  const auto d = nearest_distances(pts);
  return *std::min_element(d.begin(), d.end());
}

// Runs f, expects an InputError whose message contains every given fragment.
void expect_input_error(const std::function<void()>& f, const std::vector<std::string>& parts) {
  try {
    f();
    ADD_FAILURE() << "no InputError thrown";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    for (const auto& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' not in: " << msg;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type: " << e.what();
  }
}

std::string tmp_file(const std::string& name, const std::string& content) {
  const std::string path = "/tmp/pfem_test_pg_" + std::to_string(getpid()) + "_" + name;
  std::ofstream(path) << content;
  return path;
}

bool lex_less(const Vec2& a, const Vec2& b) {
  return a.y() < b.y() || (a.y() == b.y() && a.x() < b.x());
}

}  // namespace

// ------------------------------------------------------------------------------------------------
// Polygon primitives
// ------------------------------------------------------------------------------------------------

TEST(PolygonPrimitives, SignedAreaOrientation) {
  const auto sq = rect(0, 0, 1, 1);
  EXPECT_DOUBLE_EQ(pfem::polygon_signed_area(sq), 1.0);
  const std::vector<Vec2> cw(sq.rbegin(), sq.rend());
  EXPECT_DOUBLE_EQ(pfem::polygon_signed_area(cw), -1.0);
  EXPECT_DOUBLE_EQ(pfem::polygon_signed_area(l_shape_cw()), -75.0);
  EXPECT_DOUBLE_EQ(pfem::polygon_signed_area(rect(1000, 1000, 1003, 1002)), 6.0);
}

TEST(PolygonPrimitives, PointInPolygon) {
  const auto sq = rect(0, 0, 1, 1);
  const std::vector<Vec2> cw(sq.rbegin(), sq.rend());
  for (const auto* poly : {&sq, &cw}) {
    EXPECT_TRUE(pfem::point_in_polygon(Vec2(0.5, 0.5), *poly));
    EXPECT_TRUE(pfem::point_in_polygon(Vec2(0.999, 0.001), *poly));
    EXPECT_FALSE(pfem::point_in_polygon(Vec2(1.5, 0.5), *poly));
    EXPECT_FALSE(pfem::point_in_polygon(Vec2(-1e-3, 0.5), *poly));
    EXPECT_FALSE(pfem::point_in_polygon(Vec2(0.5, 1.0001), *poly));
    EXPECT_FALSE(pfem::point_in_polygon(Vec2(2.0, 0.0), *poly));  // on an edge's extension
    // The boundary counts as inside.
    EXPECT_TRUE(pfem::point_in_polygon(Vec2(1.0, 0.5), *poly));
    EXPECT_TRUE(pfem::point_in_polygon(Vec2(0.0, 0.0), *poly));
  }
  const auto l = l_shape_cw();
  EXPECT_FALSE(pfem::point_in_polygon(Vec2(7, 7), l));  // the notch
  EXPECT_TRUE(pfem::point_in_polygon(Vec2(2, 8), l));
  EXPECT_TRUE(pfem::point_in_polygon(Vec2(8, 2), l));
  EXPECT_TRUE(pfem::point_in_polygon(Vec2(5, 5), l));   // reflex vertex
  EXPECT_FALSE(pfem::point_in_polygon(Vec2(11, 5), l)); // level with a horizontal edge
}

// ------------------------------------------------------------------------------------------------
// Lattices
// ------------------------------------------------------------------------------------------------

TEST(ParticleGeneration, RegularRectangleIsExactGrid) {
  for (bool bn : {true, false}) {
    SCOPED_TRACE(bn ? "boundary_nodes" : "lattice only");
    auto pts = pfem::generate_particles(config(rect(0, 0, 20, 10), 1.0, "regular", bn), kPath);
    ASSERT_EQ(pts.size(), 21u * 11u);
    if (bn) {
      // Boundary particles first, in outline order from vertex 0.
      for (int k = 0; k <= 20; ++k) EXPECT_EQ(pts[k], Vec2(k, 0)) << k;
      for (int k = 1; k <= 10; ++k) EXPECT_EQ(pts[20 + k], Vec2(20, k)) << k;
      for (int k = 1; k <= 20; ++k) EXPECT_EQ(pts[30 + k], Vec2(20 - k, 10)) << k;
      for (int k = 1; k <= 9; ++k) EXPECT_EQ(pts[50 + k], Vec2(0, 10 - k)) << k;
      // Then the interior lattice row by row.
      EXPECT_EQ(pts[60], Vec2(1, 1));
      EXPECT_EQ(pts[61], Vec2(2, 1));
      EXPECT_EQ(pts.back(), Vec2(19, 9));
    } else {
      for (int j = 0; j <= 10; ++j)
        for (int i = 0; i <= 20; ++i) EXPECT_EQ(pts[j * 21 + i], Vec2(i, j));
    }
    std::sort(pts.begin(), pts.end(), lex_less);
    for (int j = 0; j <= 10; ++j)
      for (int i = 0; i <= 20; ++i) EXPECT_EQ(pts[j * 21 + i], Vec2(i, j)) << i << "," << j;
  }
}

TEST(ParticleGeneration, RegularLatticeStartsAtBoundingBoxCorner) {
  // Spacing not dividing the sides: lattice at x0 + i*s, y0 + j*s.
  const auto pts =
      pfem::generate_particles(config(rect(-3, 2, 0.5, 4), 0.75, "regular", false), kPath);
  ASSERT_EQ(pts.size(), 5u * 3u);
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 5; ++i) {
      EXPECT_NEAR(pts[j * 5 + i].x(), -3 + 0.75 * i, 1e-12);
      EXPECT_NEAR(pts[j * 5 + i].y(), 2 + 0.75 * j, 1e-12);
    }
}

TEST(ParticleGeneration, ExplicitlyClosedOutlineIsAccepted) {
  auto closed = rect(0, 0, 20, 10);
  closed.push_back(closed.front());
  const auto a = pfem::generate_particles(config(rect(0, 0, 20, 10), 1.0), kPath);
  const auto b = pfem::generate_particles(config(closed, 1.0), kPath);
  EXPECT_EQ(a, b);
}

TEST(ParticleGeneration, TriangularLatticeSpacing) {
  const double s = 1.0, dy = s * std::sqrt(3.0) / 2.0;
  const auto outline = rect(0, 0, 20, 10);
  const auto pts = pfem::generate_particles(config(outline, s, "triangular", false), kPath);
  // 12 rows (floor(10 / dy) = 11): even rows 21 points, odd rows (shifted by s/2) 20 points.
  ASSERT_EQ(pts.size(), 6u * 21u + 6u * 20u);
  EXPECT_EQ(pts[0], Vec2(0, 0));
  EXPECT_NEAR(pts[21].x(), 0.5, 1e-12);
  EXPECT_NEAR(pts[21].y(), dy, 1e-12);
  for (size_t k = 0; k < pts.size(); ++k) {
    const long row = std::lround(pts[k].y() / dy);
    EXPECT_NEAR(pts[k].y(), row * dy, 1e-12);
    const double shift = (row % 2) ? 0.5 : 0.0;
    EXPECT_NEAR(pts[k].x() - shift, std::round(pts[k].x() - shift), 1e-12);
  }
  for (double d : nearest_distances(pts)) EXPECT_NEAR(d, s, 1e-9);

  // With boundary particles: interior points away from the outline keep the lattice spacing.
  const auto with_bn = pfem::generate_particles(config(outline, s, "triangular", true), kPath);
  const auto nn = nearest_distances(with_bn);
  int interior = 0;
  for (size_t k = 0; k < with_bn.size(); ++k) {
    EXPECT_GE(nn[k], 0.5 * s - 1e-12);
    if (boundary_distance(with_bn[k], outline) > 2 * s) {
      ++interior;
      EXPECT_NEAR(nn[k], s, 1e-9) << with_bn[k].transpose();
    }
  }
  EXPECT_GT(interior, 100);
  EXPECT_EQ(count_on_boundary(with_bn, outline), 60u);
}

TEST(ParticleGeneration, JitteredIsDeterministicAndInside) {
  const auto outline = rect(0, 0, 20, 10);
  auto g = config(outline, 1.0, "jittered", true);
  g.jitter = 0.3;
  g.seed = 7;
  const auto a = pfem::generate_particles(g, kPath);
  const auto b = pfem::generate_particles(g, kPath);
  EXPECT_EQ(a, b);
  g.seed = 8;
  const auto c = pfem::generate_particles(g, kPath);
  ASSERT_EQ(a.size(), c.size());
  EXPECT_NE(a, c);

  // Same count as the regular lattice (points whose jitter would leave the body stay on the
  // lattice); boundary particles are not moved; each point moves by at most jitter*s per axis.
  const auto reg = pfem::generate_particles(config(outline, 1.0, "regular", true), kPath);
  ASSERT_EQ(a.size(), reg.size());
  int moved = 0;
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_TRUE(pfem::point_in_polygon(a[k], outline)) << a[k].transpose();
    if (k < 60) EXPECT_EQ(a[k], reg[k]);
    EXPECT_LE((a[k] - reg[k]).cwiseAbs().maxCoeff(), 0.3 + 1e-12);
    if ((a[k] - reg[k]).norm() > 1e-6) ++moved;
  }
  EXPECT_GT(moved, 100);
  // Two neighbours moving towards each other by jitter*s each.
  EXPECT_GE(min_nearest(a), (1.0 - 2 * 0.3) * 1.0 - 1e-12);

  // Without boundary particles, points at the outline would leave it if jittered: all stay in.
  auto h = config(outline, 1.0, "jittered", false);
  h.jitter = 0.45;
  h.seed = 3;
  const auto d = pfem::generate_particles(h, kPath);
  EXPECT_EQ(d.size(), 231u);
  for (const auto& p : d) {
    EXPECT_GE(p.x(), 0.0);
    EXPECT_LE(p.x(), 20.0);
    EXPECT_GE(p.y(), 0.0);
    EXPECT_LE(p.y(), 10.0);
  }
}

TEST(ParticleGeneration, JitterOnlyPerturbsTheRegularPointSet) {
  // Non-aligned spacing: lattice points near the outline are dropped exactly as for "regular".
  for (double jitter : {0.2, 0.5}) {
    SCOPED_TRACE(jitter);
    auto g = config(l_shape_cw(), 0.7, "jittered", true);
    g.jitter = jitter;
    const auto jit = pfem::generate_particles(g, kPath);
    const auto reg = pfem::generate_particles(config(l_shape_cw(), 0.7, "regular", true), kPath);
    EXPECT_LE(jit.size(), reg.size());
    if (jitter < 0.5) EXPECT_EQ(jit.size(), reg.size());
    for (const auto& p : jit) EXPECT_TRUE(pfem::point_in_polygon(p, l_shape_cw()));
    EXPECT_GT(min_nearest(jit), 1e-9 * 0.7);  // nothing coincident survives
  }
}

TEST(ParticleGeneration, LShapeClockwise) {
  const auto l = l_shape_cw();
  {
    const auto pts = pfem::generate_particles(config(l, 1.0), kPath);
    // 11x11 lattice minus the 5x5 notch; the 40 boundary particles coincide with lattice points.
    EXPECT_EQ(pts.size(), 121u - 25u);
    EXPECT_EQ(count_on_boundary(pts, l), 40u);
    EXPECT_EQ(pts[0], Vec2(0, 0));
    EXPECT_EQ(pts[1], Vec2(0, 1));  // outline order, clockwise as given
    for (const auto& p : pts) EXPECT_TRUE(pfem::point_in_polygon(p, l)) << p.transpose();
  }
  {
    const double s = 0.7;
    const auto pts = pfem::generate_particles(config(l, s), kPath);
    // Edges of 10 -> ceil(10/0.7) = 15 parts, edges of 5 -> 8 parts.
    EXPECT_EQ(count_on_boundary(pts, l), 15u + 8u + 8u + 8u + 8u + 15u);
    for (const auto& p : pts) EXPECT_TRUE(pfem::point_in_polygon(p, l)) << p.transpose();
    EXPECT_GE(min_nearest(pts), 0.5 * s - 1e-12);
  }
}

TEST(ParticleGeneration, SquareHoleIsEmpty) {
  const auto outline = rect(0, 0, 10, 10);
  const std::vector<Vec2> hole_cw{Vec2(3, 3), Vec2(3, 7), Vec2(7, 7), Vec2(7, 3)};
  auto strictly_in_hole = [](const Vec2& p) {
    return p.x() > 3 + 1e-12 && p.x() < 7 - 1e-12 && p.y() > 3 + 1e-12 && p.y() < 7 - 1e-12;
  };
  {
    auto g = config(outline, 1.0);
    g.holes = {hole_cw};
    const auto pts = pfem::generate_particles(g, kPath);
    EXPECT_EQ(pts.size(), 121u - 9u);
    for (const auto& p : pts) EXPECT_FALSE(strictly_in_hole(p)) << p.transpose();
    EXPECT_EQ(count_on_boundary(pts, hole_cw), 16u);
    EXPECT_EQ(count_on_boundary(pts, outline), 40u);
  }
  for (const std::string fill : {"regular", "triangular", "jittered"}) {
    SCOPED_TRACE(fill);
    const double s = 0.7;
    auto g = config(outline, s, fill);
    g.holes = {std::vector<Vec2>(hole_cw.rbegin(), hole_cw.rend())};  // counter-clockwise
    const auto pts = pfem::generate_particles(g, kPath);
    for (const auto& p : pts) EXPECT_FALSE(strictly_in_hole(p)) << p.transpose();
    for (const auto& p : pts) EXPECT_TRUE(pfem::point_in_polygon(p, outline));
    EXPECT_EQ(count_on_boundary(pts, hole_cw), 4u * 6u);  // ceil(4 / 0.7) = 6 per edge
    EXPECT_GE(min_nearest(pts), 0.5 * s - 1e-12);
  }
  {
    // Without boundary particles the hole is still empty.
    auto g = config(outline, 0.7, "regular", false);
    g.holes = {hole_cw};
    for (const auto& p : pfem::generate_particles(g, kPath)) EXPECT_FALSE(strictly_in_hole(p));
  }
}

TEST(ParticleGeneration, NoPointsCloserThanHalfSpacing) {
  struct Case {
    std::vector<Vec2> outline;
    double s;
    std::string fill;
  };
  const std::vector<Case> cases{
      {rect(0, 0, 20, 10), 0.7, "regular"},   {rect(0, 0, 20, 10), 0.7, "triangular"},
      {l_shape_cw(), 0.43, "regular"},        {l_shape_cw(), 0.43, "triangular"},
      {circle(5, 64), 0.37, "regular"},       {circle(5, 64), 0.37, "triangular"},
      {circle(5, 7), 0.61, "jittered"},
      {{Vec2(0, 0), Vec2(8, 1), Vec2(3, 6)}, 0.29, "triangular"},
  };
  for (const auto& c : cases) {
    for (bool bn : {true, false}) {
      SCOPED_TRACE(c.fill + (bn ? " boundary" : " lattice") + " s=" + std::to_string(c.s));
      const auto pts = pfem::generate_particles(config(c.outline, c.s, c.fill, bn), kPath);
      ASSERT_GT(pts.size(), 10u);
      EXPECT_GE(min_nearest(pts), 0.5 * c.s - 1e-12);
      for (const auto& p : pts) EXPECT_TRUE(pfem::point_in_polygon(p, c.outline));
      if (bn) {
        // Every vertex is a particle, so the outline is sharp.
        for (const auto& v : c.outline) {
          double d = std::numeric_limits<double>::infinity();
          for (const auto& p : pts) d = std::min(d, (p - v).norm());
          EXPECT_LT(d, 1e-12) << v.transpose();
        }
      }
    }
  }
}

// ------------------------------------------------------------------------------------------------
// Input validation
// ------------------------------------------------------------------------------------------------

TEST(ParticleGeneration, SelfIntersectingOutlineThrows) {
  const std::vector<Vec2> bowtie{Vec2(0, 0), Vec2(1, 1), Vec2(1, 0), Vec2(0, 1)};
  expect_input_error([&] { pfem::generate_particles(config(bowtie, 0.1), kPath); },
                     {kPath + ".polygon", "intersects itself", "edges 0 and 2"});
  // An outline folding back along itself.
  const std::vector<Vec2> spike{Vec2(0, 0), Vec2(4, 0), Vec2(4, 2), Vec2(4, 1)};
  expect_input_error([&] { pfem::generate_particles(config(spike, 0.1), kPath); },
                     {"intersects itself"});
  // A self-intersecting hole.
  auto g = config(rect(-5, -5, 5, 5), 0.5);
  g.holes = {bowtie};
  expect_input_error([&] { pfem::generate_particles(g, kPath); },
                     {kPath + ".holes[0]", "intersects itself"});
}

TEST(ParticleGeneration, DegenerateInputThrows) {
  for (double s : {0.0, -1.0, std::nan("")})
    expect_input_error([&] { pfem::generate_particles(config(rect(0, 0, 1, 1), s), kPath); },
                       {kPath + ".spacing"});
  expect_input_error(
      [&] { pfem::generate_particles(config({Vec2(0, 0), Vec2(1, 0)}, 0.1), kPath); },
      {kPath + ".polygon", "3"});
  expect_input_error(
      [&] { pfem::generate_particles(config({Vec2(0, 0), Vec2(1, 0), Vec2(2, 0)}, 0.1), kPath); },
      {kPath + ".polygon"});
  // A hole sticking out of the body.
  auto g = config(rect(0, 0, 1, 1), 0.1);
  g.holes = {rect(0.5, 0.5, 2, 2)};
  expect_input_error([&] { pfem::generate_particles(g, kPath); }, {kPath + ".holes[0]"});
  // Nothing generated: lattice-only fill of a sliver between lattice rows.
  const std::vector<Vec2> sliver{Vec2(0.5, 0.1), Vec2(0.9, 0.3), Vec2(0.2, 0.4)};
  expect_input_error(
      [&] { pfem::generate_particles(config(sliver, 1.0, "regular", false), kPath); },
      {kPath, "no particle"});
}

// ------------------------------------------------------------------------------------------------
// Graded fill (spacing_field)
// ------------------------------------------------------------------------------------------------

namespace {

pfem::SpacingField point_field(const Vec2& p, double s_min, double growth, double s_max) {
  pfem::SpacingField f;
  f.a = f.b = p;
  f.min = s_min;
  f.growth = growth;
  f.max = s_max;
  return f;
}

GeometryConfig graded(std::vector<Vec2> outline, const pfem::SpacingField& f,
                      std::vector<std::vector<Vec2>> holes = {}) {
  GeometryConfig g;
  g.outline = std::move(outline);
  g.holes = std::move(holes);
  g.spacing_field = f;
  g.spacing = f.max;
  return g;
}

// The mesh the engine would build at t = 0: Delaunay + alpha shape with alpha = 1.2.
struct AlphaCheck {
  int components = 0;
  size_t loops = 0, free = 0;
  double area = 0;
  pfem::BodyMesh mesh;
};

double triangle_area(const std::vector<Vec2>& pts, const pfem::Triangle& t) {
  const Vec2 u = pts[t[1]] - pts[t[0]], v = pts[t[2]] - pts[t[0]];
  return 0.5 * (u.x() * v.y() - u.y() * v.x());
}

AlphaCheck alpha_check(const std::vector<Vec2>& pts) {
  pfem::AlphaShapeParams params;
  params.alpha = 1.2;
  AlphaCheck r;
  r.mesh = pfem::build_alpha_shape_mesh(pts, params);
  r.components = r.mesh.n_components;
  r.loops = r.mesh.boundary_loops.size();
  r.free = static_cast<size_t>(std::count(r.mesh.is_free.begin(), r.mesh.is_free.end(), 1));
  for (const auto& t : r.mesh.triangles) r.area += triangle_area(pts, t);
  return r;
}

double loops_distance(const Vec2& p, const std::vector<Vec2>& outline,
                      const std::vector<std::vector<Vec2>>& holes) {
  double d = boundary_distance(p, outline);
  for (const auto& h : holes) d = std::min(d, boundary_distance(p, h));
  return d;
}

}  // namespace

TEST(GradedGeneration, SquareSpacingFollowsTheField) {
  const auto outline = rect(0, 0, 40, 40);
  const Vec2 centre(10, 10);
  const double s_min = 0.25, growth = 0.15, s_max = 2.0;
  const auto f = point_field(centre, s_min, growth, s_max);
  // The field written out independently of SpacingField::at.
  auto s_of = [&](const Vec2& x) { return std::min(s_max, s_min + growth * (x - centre).norm()); };
  const auto pts = pfem::generate_particles(graded(outline, f), kPath);
  ASSERT_GT(pts.size(), 300u);
  EXPECT_EQ(pfem::generate_particles(graded(outline, f), kPath), pts);  // deterministic

  const auto nn = nearest_distances(pts);
  std::vector<std::pair<double, double>> by_distance;  // (distance to the centre, nn)
  double far_sum = 0, worst_lo = 1e9, worst_hi = 0;
  int far_n = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    EXPECT_TRUE(pfem::point_in_polygon(pts[i], outline)) << pts[i].transpose();
    EXPECT_GE(nn[i], 0.5 * s_min) << pts[i].transpose();
    const double d = (pts[i] - centre).norm();
    by_distance.emplace_back(d, nn[i]);
    // Far enough that the whole neighbourhood sits at the cap.
    if (d >= (s_max - s_min) / growth + 2 * s_max) far_sum += nn[i], ++far_n;
    worst_lo = std::min(worst_lo, nn[i] / s_of(pts[i]));
    worst_hi = std::max(worst_hi, nn[i] / s_of(pts[i]));
  }
  std::sort(by_distance.begin(), by_distance.end());
  // The five particles nearest to the point: they sit within 2 s_min of it, where the field is
  // at most 1.3 s_min, and their neighbours are one local spacing away (0.9 of it where two
  // fronts meet), so the mean nearest distance is s_min to within the field's own rise: 10-30 %.
  double near = 0, near_field = 0;
  for (int k = 0; k < 5; ++k) {
    EXPECT_LE(by_distance[k].first, 2 * s_min);
    near += by_distance[k].second / 5;
    near_field += (s_min + growth * by_distance[k].first) / 5;
  }
  EXPECT_GE(near / s_min, 0.9);
  EXPECT_LE(near / s_min, 1.3);
  EXPECT_NEAR(near / near_field, 1.0, 0.15);  // and it follows the field there
  // Far away the spacing is s_max; 10 %: hexagonal patches, 0.9 s at the seams.
  ASSERT_GE(far_n, 50);
  EXPECT_NEAR(far_sum / far_n / s_max, 1.0, 0.1);
  // Everywhere the nearest neighbour is within 25 % of the field's spacing.
  EXPECT_GE(worst_lo, 0.75);
  EXPECT_LE(worst_hi, 1.25);

  // The alpha shape recovers the square exactly: one piece, one outline, nothing left out.
  const AlphaCheck m = alpha_check(pts);
  EXPECT_EQ(m.components, 1);
  EXPECT_EQ(m.loops, 1u);
  EXPECT_EQ(m.free, 0u);
  EXPECT_NEAR(m.area, 1600.0, 1e-9 * 1600.0);
}

TEST(GradedGeneration, UniformFieldGivesAnEvenCloud) {
  // growth 0: every point is one spacing from the point that spawned it, and no two points are
  // closer than 0.9 s (the acceptance distance); the 20 x 10 edges are whole multiples of s.
  const double s = 0.5;
  const auto pts =
      pfem::generate_particles(graded(rect(0, 0, 20, 10), point_field(Vec2(0, 0), s, 0, s)), kPath);
  const auto nn = nearest_distances(pts);
  for (size_t i = 0; i < pts.size(); ++i) {
    EXPECT_GE(nn[i], 0.9 * s * (1 - 1e-9)) << pts[i].transpose();
    EXPECT_LE(nn[i], s * (1 + 1e-9)) << pts[i].transpose();
  }
  // About one particle per hexagonal cell of area (sqrt(3)/2) s^2.
  EXPECT_NEAR(double(pts.size()), 200.0 / (std::sqrt(3.0) / 2 * s * s), 0.1 * 924);
  const AlphaCheck m = alpha_check(pts);
  EXPECT_EQ(m.components, 1);
  EXPECT_EQ(m.loops, 1u);
  EXPECT_NEAR(m.area, 200.0, 1e-9 * 200.0);
}

TEST(GradedGeneration, BoundaryParticlesFollowTheLocalSpacing) {
  const auto outline = rect(0, 0, 30, 12);
  const auto f = point_field(Vec2(0, 0), 0.2, 0.25, 3.0);
  const auto pts = pfem::generate_particles(graded(outline, f), kPath);
  for (const Vec2& v : outline)
    EXPECT_TRUE(
        std::any_of(pts.begin(), pts.end(), [&](const Vec2& p) { return (p - v).norm() < 1e-12; }))
        << "corner " << v.transpose();
  for (size_t e = 0; e < outline.size(); ++e) {
    const Vec2 a = outline[e], b = outline[(e + 1) % outline.size()];
    std::vector<double> t;
    for (const Vec2& p : pts)
      if (segment_distance(p, a, b) < 1e-9) t.push_back((p - a).dot(b - a) / (b - a).norm());
    std::sort(t.begin(), t.end());
    ASSERT_GE(t.size(), 2u);
    EXPECT_NEAR(t.front(), 0.0, 1e-9);
    EXPECT_NEAR(t.back(), (b - a).norm(), 1e-9);
    for (size_t k = 0; k + 1 < t.size(); ++k) {
      // Each gap spans at most one local spacing (integral of dt/s <= 1) and at least half of
      // one; s varies by at most g * gap / 2 from the gap's midpoint value.
      const double gap = t[k + 1] - t[k];
      const double s_mid = f.at(a + (b - a).normalized() * (0.5 * (t[k] + t[k + 1])));
      EXPECT_LE(gap, s_mid + 0.5 * f.growth * gap + 1e-9) << "edge " << e << " at " << t[k];
      EXPECT_GE(gap, 0.5 * (s_mid - 0.5 * f.growth * gap) - 1e-9) << "edge " << e << " at " << t[k];
    }
  }
}

TEST(GradedGeneration, ShapesAreRecoveredByTheAlphaShape) {
  struct Case {
    std::string name;
    std::vector<Vec2> outline;
    std::vector<std::vector<Vec2>> holes;
    pfem::SpacingField field;
    bool straight;                // only straight edges between corners
    std::vector<Vec2> reentrant;  // re-entrant corners of the body (hole corners included)
  };
  pfem::SpacingField top = point_field(Vec2(0, 0), 0.3, 0.2, 3.0);
  top.segment = true;
  top.a = Vec2(5, 20);
  top.b = Vec2(25, 20);
  // Right half of a disc of radius 50 touching y = 0 at the origin (a contact benchmark body):
  // 360 straight pieces, no corner except at the axis ends.
  std::vector<Vec2> half_disc;
  for (int k = 0; k <= 360; ++k) {
    const double t = -M_PI / 2 + M_PI * k / 360;
    half_disc.emplace_back(k == 0 || k == 360 ? 0.0 : 50 * std::cos(t), 50 + 50 * std::sin(t));
  }
  const std::vector<Case> cases{
      {"L with a hole",
       l_shape_cw(),
       {rect(1, 1, 3, 3)},
       point_field(Vec2(2, 2), 0.1, 0.2, 1.0),
       true,
       {Vec2(5, 5), Vec2(1, 1), Vec2(3, 1), Vec2(3, 3), Vec2(1, 3)}},
      {"rectangle, segment field", rect(0, 0, 30, 20), {}, top, true, {}},
      {"triangle",
       {Vec2(0, 0), Vec2(8, 1), Vec2(3, 6)},
       {},
       point_field(Vec2(8, 1), 0.05, 0.3, 0.6),
       true,
       {}},
      {"half disc", half_disc, {}, point_field(Vec2(0, 0), 0.5, 0.2, 8.0), false, {}},
      {"polygonal circle", circle(5, 720), {}, point_field(Vec2(5, 0), 0.1, 0.1, 0.6), false, {}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const auto pts = pfem::generate_particles(graded(c.outline, c.field, c.holes), kPath);
    ASSERT_GT(pts.size(), 50u);
    EXPECT_GE(min_nearest(pts), 0.5 * c.field.min);
    auto in_body = [&](const Vec2& p) {
      if (!pfem::point_in_polygon(p, c.outline)) return false;
      for (const auto& h : c.holes)
        if (pfem::point_in_polygon(p, h) && boundary_distance(p, h) > 1e-9) return false;
      return true;
    };
    for (const Vec2& p : pts) EXPECT_TRUE(in_body(p)) << p.transpose();
    // Within two local spacings of a re-entrant corner the alpha shape itself bridges the notch
    // (the corner and its two boundary neighbours form a triangle with r ~ 0.7 s, kept with any
    // cloud, lattices included); elsewhere nothing may be added or removed.
    auto near_reentrant = [&](const Vec2& p) {
      for (const Vec2& v : c.reentrant)
        if ((p - v).norm() < 2 * c.field.at(v)) return true;
      return false;
    };
    const AlphaCheck m = alpha_check(pts);
    EXPECT_EQ(m.components, 1);
    EXPECT_EQ(m.loops, 1 + c.holes.size());
    EXPECT_EQ(m.free, 0u);
    double body_area = 0;
    for (const auto& t : m.mesh.triangles) {
      const Vec2 g = (pts[t[0]] + pts[t[1]] + pts[t[2]]) / 3.0;
      if (in_body(g))
        body_area += triangle_area(pts, t);
      else
        EXPECT_TRUE(near_reentrant(g)) << "triangle outside the body at " << g.transpose();
    }
    // The mesh boundary is exactly the set of particles on the outline and hole edges.
    for (size_t i = 0; i < pts.size(); ++i)
      if (!near_reentrant(pts[i]))
        EXPECT_EQ(bool(m.mesh.on_boundary[i]), loops_distance(pts[i], c.outline, c.holes) < 1e-9)
            << pts[i].transpose();
    double area = std::abs(pfem::polygon_signed_area(c.outline));
    for (const auto& h : c.holes) area -= std::abs(pfem::polygon_signed_area(h));
    if (c.straight)  // no hole anywhere: the triangles inside the body tile it
      EXPECT_NEAR(body_area, area, 1e-9 * area);
    else  // arcs: the chords between boundary particles cut off about s^3 / (12 R) each
      EXPECT_NEAR(body_area, area, 5e-3 * area);
  }
}

TEST(GradedGeneration, InvalidFieldThrowsWithPath) {
  const auto sq = rect(0, 0, 10, 10);
  const std::string p = kPath + ".spacing_field";
  auto with = [&](const std::function<void(pfem::SpacingField&)>& edit) {
    auto f = point_field(Vec2(0, 0), 0.5, 0.1, 2.0);
    edit(f);
    return graded(sq, f);
  };
  const std::vector<std::pair<GeometryConfig, std::string>> cases{
      {with([](auto& f) { f.min = 0; }), p + ".min: must be > 0"},
      {with([](auto& f) { f.growth = -0.1; }), p + ".growth: must be in [0, 1]"},
      {with([](auto& f) { f.growth = 1.5; }), p + ".growth: must be in [0, 1]"},
      {with([](auto& f) { f.max = 0.4; }), p + ".max: must be >= min (0.5)"},
      {with([](auto& f) { f.a = f.b = Vec2(std::nan(""), 0); }), p + ".point: is not finite"},
      {with([](auto& f) { f.segment = true; }), p + ".segment: has zero length"},
      {with([](auto& f) { f.min = 1e-4, f.max = 1e-4; }), p + ": would give about"},
  };
  for (const auto& [g, msg] : cases) {
    SCOPED_TRACE(msg);
    expect_input_error([&] { pfem::generate_particles(g, kPath); }, {msg});
  }
  auto g = graded(sq, point_field(Vec2(0, 0), 0.5, 0.1, 2.0));
  g.boundary_nodes = false;
  expect_input_error([&] { pfem::generate_particles(g, kPath); }, {kPath + ".boundary_nodes"});
  // The outline checks still apply.
  g = graded({Vec2(0, 0), Vec2(1, 1), Vec2(1, 0), Vec2(0, 1)},
             point_field(Vec2(0, 0), 0.1, 0.1, 0.2));
  expect_input_error([&] { pfem::generate_particles(g, kPath); },
                     {kPath + ".polygon", "intersects itself"});
}

// ------------------------------------------------------------------------------------------------
// gmsh reader
// ------------------------------------------------------------------------------------------------

TEST(GmshReader, Format22) {
  const std::string msh =
      "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n"
      "$PhysicalNames\n1\n2 1 \"body\"\n$EndPhysicalNames\n"
      "$Nodes\n6\n"
      "1 0 0 0\n2 2 0 0\n3 2 1 0\n4 0 1 0\n5 1 0.5 0\n6 9 9 0\n"
      "$EndNodes\n"
      "$Elements\n6\n"
      "1 15 2 0 1 6\n"      // point element: node 6 is not used by any 2D element
      "2 1 2 0 1 1 2\n"     // line element
      "3 2 2 1 1 1 2 5\n"
      "4 2 2 1 1 2 3 5\n"
      "5 2 2 1 1 3 4 5\n"
      "6 2 2 1 1 4 1 5\n"
      "$EndElements\n";
  const std::string path = tmp_file("v22.msh", msh);
  const auto pts = pfem::read_gmsh_nodes(path, kPath + ".msh");
  const std::vector<Vec2> expected{Vec2(0, 0), Vec2(2, 0), Vec2(2, 1), Vec2(0, 1), Vec2(1, 0.5)};
  EXPECT_EQ(pts, expected);

  // generate_particles delegates to the reader when msh_file is set.
  GeometryConfig g;
  g.msh_file = path;
  EXPECT_EQ(pfem::generate_particles(g, kPath), expected);
  std::remove(path.c_str());
}

TEST(GmshReader, Format41) {
  const std::string msh =
      "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n"
      "$Entities\n1 1 1 0\n1 5 5 0 0\n1 0 0 0 1 0 0 0\n1 0 0 0 2 1 0 0 0\n$EndEntities\n"
      "$Nodes\n3 7 1 7\n"
      "0 1 0 1\n7\n5 5 0\n"              // point entity: node 7, used by no 2D element
      "1 1 1 2\n1\n2\n0 0 0 0\n1 0 0 0.5\n"  // curve entity with parametric coordinates
      "2 1 0 4\n3\n4\n5\n6\n2 0 0\n2 1 0\n1 1 0\n0 1 0\n"
      "$EndNodes\n"
      "$Elements\n3 4 1 4\n"
      "0 1 15 1\n1 7\n"
      "1 1 1 1\n2 1 2\n"
      "2 1 3 2\n3 1 2 5 6\n4 2 3 4 5\n"
      "$EndElements\n";
  const std::string path = tmp_file("v41.msh", msh);
  const auto pts = pfem::read_gmsh_nodes(path, kPath + ".msh");
  const std::vector<Vec2> expected{Vec2(0, 0), Vec2(1, 0), Vec2(2, 0),
                                   Vec2(2, 1), Vec2(1, 1), Vec2(0, 1)};
  EXPECT_EQ(pts, expected);
  std::remove(path.c_str());
}

TEST(GmshReader, MalformedFilesReportLine) {
  const std::string head = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n";
  const std::string tris = "$Elements\n1\n1 2 2 0 1 1 2 3\n$EndElements\n";
  struct Case {
    std::string name, content;
    std::vector<std::string> expect;
  };
  const std::vector<Case> cases{
      {"badnum.msh", head + "$Nodes\n3\n1 0 0 0\n2 1 0 0\n3 1 abc 0\n$EndNodes\n" + tris,
       {":8:", "abc"}},
      {"short.msh", head + "$Nodes\n3\n1 0 0 0\n2 1 0\n3 1 1 0\n$EndNodes\n" + tris, {":7:"}},
      {"undef.msh",
       head + "$Nodes\n3\n1 0 0 0\n2 1 0 0\n3 1 1 0\n$EndNodes\n$Elements\n2\n"
              "1 2 2 0 1 1 2 3\n2 2 2 0 1 1 3 9\n$EndElements\n",
       {":13:", "undefined node 9"}},
      {"count.msh",
       head + "$Nodes\n3\n1 0 0 0\n2 1 0 0\n3 1 1 0\n$EndNodes\n$Elements\n1\n"
              "1 2 2 0 1 1 2\n$EndElements\n",
       {":12:", "needs 3 nodes"}},
      {"noend.msh", head + "$Nodes\n3\n1 0 0 0\n2 1 0 0\n3 1 1 0\n", {"end of file"}},
      {"binary.msh", "$MeshFormat\n4.1 1 8\n", {":2:", "binary .msh not supported, save as ASCII"}},
      {"v40.msh", "$MeshFormat\n4 0 8\n$EndMeshFormat\n", {":2:", "version"}},
      {"no2d.msh",
       head + "$Nodes\n2\n1 0 0 0\n2 1 0 0\n$EndNodes\n$Elements\n1\n1 1 2 0 1 1 2\n$EndElements\n",
       {"no 2D elements"}},
      {"v41count.msh",
       "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 3 1 3\n2 1 0 3\n1\n2\n3\n0 0 0\n1 0 0\n"
       "$EndNodes\n",
       {":12:", "3 coordinates"}},
      {"garbage.msh", "hello world\n", {":1:"}},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = tmp_file(c.name, c.content);
    auto expect = c.expect;
    expect.push_back(kPath + ".msh");
    expect.push_back(path);
    expect_input_error([&] { pfem::read_gmsh_nodes(path, kPath + ".msh"); }, expect);
    std::remove(path.c_str());
  }
  expect_input_error(
      [&] { pfem::read_gmsh_nodes("/tmp/pfem_no_such_file_.msh", kPath + ".msh"); },
      {"cannot open"});
}
