// Particle generation: lattices inside polygons with holes, boundary particles, jitter, input
// validation, and the gmsh ASCII (2.2 / 4.1) node reader.
#include "pfem/model/particle_generation.hpp"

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
  g.fill = fill;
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
  expect_input_error(
      [&] { pfem::generate_particles(config(rect(0, 0, 1, 1), 0.1, "hexagonal"), kPath); },
      {kPath + ".fill", "hexagonal"});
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
