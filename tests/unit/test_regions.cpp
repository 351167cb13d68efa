// Unit tests of the region and group metrics (analysis/regions.hpp) and of their case-file
// sections (io/regions_config.hpp): exact clipping, revolved volumes, mass bookkeeping that
// follows material, mean density of a compressed block, parser errors, layers, and the output of
// a small run.
#include "pfem/analysis/regions.hpp"
#include "pfem/driver/run_driver.hpp"
#include "pfem/io/case.hpp"
#include "pfem/io/regions_config.hpp"
#include "pfem/model/model.hpp"
#include "pfem/solver/simulation.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <unistd.h>

using namespace pfem;
using nlohmann::json;

namespace {

// A block of linear elastic material, regular lattice (its mesh covers the rectangle exactly).
json block_case(const std::string& analysis, const std::array<double, 4>& rect, double spacing) {
  json j = json::parse(R"({
    "title": "regions",
    "time": {"scheme": "newmark", "dt": 0.25, "end_time": 1.0},
    "materials": {"m": {"type": "linear_elastic", "E": 100.0, "nu": 0.0, "density": 2.0}},
    "bodies": [{"name": "b", "material": "m", "geometry": {"spacing": 1.0}}],
    "output": {"progress": false}
  })");
  j["analysis"] = {{"type", analysis}, {"thickness", 2.0}};
  j["bodies"][0]["geometry"]["rectangle"] = rect;
  j["bodies"][0]["geometry"]["spacing"] = spacing;
  return j;
}

struct RegionCase {
  CaseConfig config;
  std::unique_ptr<Simulation> sim;
  RegionSet set;
  explicit RegionCase(const json& j) : config(parse_case(j)) {
    sim = std::make_unique<Simulation>(config, build_model(config));
    std::vector<std::string> names;
    for (const auto& b : config.bodies) names.push_back(b.name);
    set = build_region_set(*config.regions, sim->model(), names);
  }
  std::vector<RegionValues> metrics() const {
    return compute_region_metrics(set, sim->model(), sim->triangles(), sim->gauss_state());
  }
};

std::string input_error(const json& j) {
  try {
    const CaseConfig c = parse_case(j);
    Simulation sim(c, build_model(c));
    RegionMonitor monitor(c, sim.model());
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

bool starts_with(const std::string& s, const std::string& prefix) {
  return s.compare(0, prefix.size(), prefix) == 0;
}

}  // namespace

// ---------------------------------------------------------------- geometry

// The clipped moments of random triangles against an L-shaped (non-convex) polygon sum, over a
// set of triangles tiling a square, to the moments of square ∩ L computed by hand: the
// Sutherland-Hodgman bridges of a non-convex polygon carry no area.
TEST(RegionGeometry, ClippingANonConvexPolygonIsExact) {
  // L = [0,2]x[0,2] minus its upper right quarter [1,2]x[1,2].
  const std::vector<Vec2> L = {{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};
  // Square S = [0.3, 1.7] x [0.4, 1.9] tiled by a fan of triangles around an interior point.
  const std::vector<Vec2> S = {{0.3, 0.4}, {1.7, 0.4}, {1.7, 1.9}, {0.3, 1.9}};
  const Vec2 c(0.77, 1.31);
  AreaMoments sum;
  for (std::size_t k = 0; k < 4; ++k) {
    const AreaMoments m = clip_moments({c, S[k], S[(k + 1) % 4]}, L);
    sum.area += m.area;
    sum.first_x += m.first_x;
  }
  // S ∩ L = [0.3,1.7]x[0.4,1] ∪ [0.3,1]x[1,1.9] (rectangles): A = 1.4*0.6 + 0.7*0.9.
  const double A1 = 1.4 * 0.6, A2 = 0.7 * 0.9;
  const double area = A1 + A2, first_x = A1 * 1.0 + A2 * 0.65;
  EXPECT_NEAR(sum.area, area, 1e-14);
  EXPECT_NEAR(sum.first_x, first_x, 1e-14);
  // A triangle wholly inside, wholly outside, and a clockwise one (orientation is irrelevant).
  EXPECT_NEAR(clip_moments({Vec2(0.1, 0.1), Vec2(0.9, 0.1), Vec2(0.1, 0.9)}, L).area, 0.32, 1e-15);
  EXPECT_EQ(clip_moments({Vec2(1.2, 1.2), Vec2(1.9, 1.2), Vec2(1.2, 1.9)}, L).area, 0.0);
  EXPECT_NEAR(clip_moments({Vec2(0.1, 0.1), Vec2(0.1, 0.9), Vec2(0.9, 0.1)}, L).area, 0.32, 1e-15);
}

// A body covering exactly half of a rectangular region whose edges cut through the triangles:
// fill ratio 0.5 (straight cuts are exact) and a mean density equal to the body's. Also a tilted
// square (diamond) region partly outside the body.
TEST(RegionGeometry, BodyCoveringHalfARegionFillsHalfOfIt) {
  json j = block_case("plane_strain", {0, 0, 10, 5}, 1.0);
  // Region y in [2.5, 7.5]: the body (top at y = 5) covers exactly its lower half. Its x edges
  // 2.3 and 7.7 and its bottom 2.5 cut through lattice triangles.
  j["regions"] = json::parse(R"([{"name": "R", "rectangle": [2.3, 2.5, 7.7, 7.5]},
                                 {"name": "tilted", "polygon": [[5, 1.2], [8.8, 3.7], [5, 6.2], [1.2, 3.7]]}])");
  RegionCase s(j);
  const auto v = s.metrics();
  EXPECT_NEAR(v[0].fill_ratio, 0.5, 1e-12);
  EXPECT_NEAR(v[0].mesh_volume, 5.4 * 2.5 * 2.0, 1e-11);  // area x thickness 2
  EXPECT_NEAR(v[0].volume, 5.4 * 5.0 * 2.0, 1e-11);
  EXPECT_NEAR(v[0].mean_density, 2.0, 1e-12);
  // Tilted square (diamond) with half-diagonals 3.8 and 2.5 centred at (5, 3.7): the part above
  // y = 5 is a small diamond tip of height 1.2 (similar triangle, scale 1.2/2.5).
  const double diamond = 2 * 3.8 * 2.5, tip = diamond / 2 * (1.2 / 2.5) * (1.2 / 2.5);
  EXPECT_NEAR(v[1].fill_ratio, (diamond - tip) / diamond, 1e-12);
}

// Axisymmetric: volumes are revolved (2 pi r_c A, Pappus), and only r >= 0 counts.
TEST(RegionGeometry, AxisymmetricFillUsesRevolvedVolumes) {
  json j = block_case("axisymmetric", {1, 0, 5, 3}, 0.5);
  j["regions"] = json::parse(R"([{"name": "inner", "rectangle": [2, 1, 4, 2]},
                                 {"name": "edge", "rectangle": [3.5, 1.25, 6.5, 2.25]},
                                 {"name": "axis", "rectangle": [-1, 0, 2, 3]}])");
  RegionCase s(j);
  const auto v = s.metrics();
  // inner: wholly inside the body; mesh volume = own volume = 2 pi * 3 * 2.
  EXPECT_NEAR(v[0].volume, 2 * M_PI * 3.0 * 2.0, 1e-11);
  EXPECT_NEAR(v[0].mesh_volume, 2 * M_PI * 3.0 * 2.0, 1e-11);
  EXPECT_NEAR(v[0].fill_ratio, 1.0, 1e-12);
  // edge: mesh part [3.5, 5] x [1.25, 2.25] (r_c 4.25, A 1.5); region r_c 5, A 3. Not the area
  // ratio 0.5: the revolved ratio is 4.25 * 1.5 / (5 * 3) = 0.425.
  EXPECT_NEAR(v[1].mesh_volume, 2 * M_PI * 4.25 * 1.5, 1e-11);
  EXPECT_NEAR(v[1].fill_ratio, 0.425, 1e-12);
  // axis: the region's own volume counts r in [0, 2] only; mesh part r in [1, 2].
  EXPECT_NEAR(v[2].volume, 2 * M_PI * 1.0 * 6.0, 1e-11);
  EXPECT_NEAR(v[2].fill_ratio, (1.5 * 3.0) / (1.0 * 6.0), 1e-12);
  // Particle masses: some inside `inner`; all of them add up to the body's mass.
  const double M = s.sim->energies().mass;
  EXPECT_GT(v[0].mass, 0.0);
  EXPECT_NEAR(s.set.body_mass, M, 1e-15 * M);
}

// ---------------------------------------------------------------- mass bookkeeping

// A free block flying out of a fixed region (Newmark, no forces: an exact rigid translation):
// R_mass goes from M to 0 and G_in_R from 1 to 0, never increasing.
TEST(RegionMass, BlockTranslatedOutOfARegion) {
  json j = block_case("plane_strain", {0, 0, 4, 2}, 0.5);
  j["bodies"][0]["initial_velocity"] = {1.0, 0.0};
  j["time"]["end_time"] = 5.0;
  j["regions"] = json::parse(R"([{"name": "box", "rectangle": [0, 0, 4, 2]}])");
  j["groups"] = json::parse(R"([{"name": "all", "select": {"body": "b"}, "track": ["box"]}])");
  const CaseConfig cfg = parse_case(j);
  std::vector<double> mass, in, fill;
  double M = 0;
  RunResult r = run_simulation(cfg, RunOptions{"", false, true}, [&](const Simulation& sim, const StepReport&) {
    RegionSet set = build_region_set(*cfg.regions, sim.model(), {"b"});
    M = set.body_mass;
    const auto v = compute_region_metrics(set, sim.model(), sim.triangles(), sim.gauss_state());
    mass.push_back(v[0].mass);
    in.push_back(v[0].group_in[0]);
    fill.push_back(v[0].fill_ratio);
  });
  ASSERT_TRUE(r.completed) << r.message;
  ASSERT_EQ(mass.size(), 20u);
  for (std::size_t k = 1; k < mass.size(); ++k) {
    EXPECT_LE(mass[k], mass[k - 1] + 1e-18) << k;
    EXPECT_LE(in[k], in[k - 1] + 1e-15) << k;
  }
  // After 0.25 s the block has moved 0.25 mm: still mostly inside; fill = (4 - 0.25) / 4 exactly.
  EXPECT_NEAR(fill.front(), 3.75 / 4.0, 1e-12);
  EXPECT_GT(in.front(), 0.9);
  // At t = 4 s the left column sits on the region's right edge (inside, boundary included);
  // at 5 s everything is out.
  EXPECT_GT(in[15], 0.0);
  EXPECT_EQ(mass.back(), 0.0);
  EXPECT_EQ(in.back(), 0.0);
  EXPECT_NEAR(fill.back(), 0.0, 1e-15);
  // After 0.25 mm only the right column has left: half a strip of the block's 8 (lumped masses).
  EXPECT_NEAR(mass.front(), (1 - 0.5 / 8) * M, 1e-12 * M);
}

// A region moving with a tool follows a block moved with the same velocity: G_in_R stays 1.
TEST(RegionMass, RegionMovingWithAToolKeepsItsBlock) {
  json j = block_case("plane_strain", {0, 0, 4, 2}, 0.5);
  j["bodies"][0]["initial_velocity"] = {0.0, -2.0};
  j["tools"] = json::parse(R"([{"name": "punch", "outline": [[0, -1], [4, -1], [4, 0], [0, 0]],
      "spacing": 1.0, "motion": {"type": "velocity", "table": [[0, 0, -2]]}}])");
  j["regions"] = json::parse(R"([{"name": "fixed", "rectangle": [0, 0, 4, 2]},
                                 {"name": "chamber", "rectangle": [0, 0, 4, 2], "moves_with": "punch"}])");
  j["groups"] = json::parse(R"([{"name": "all", "select": {"body": "b"}, "track": ["fixed", "chamber"]}])");
  const CaseConfig cfg = parse_case(j);
  std::vector<double> in_fixed, in_chamber, fill_chamber;
  RunResult r = run_simulation(cfg, RunOptions{"", false, true}, [&](const Simulation& sim, const StepReport&) {
    RegionSet set = build_region_set(*cfg.regions, sim.model(), {"b"});
    const auto v = compute_region_metrics(set, sim.model(), sim.triangles(), sim.gauss_state());
    in_fixed.push_back(v[0].group_in[0]);
    in_chamber.push_back(v[1].group_in[0]);
    fill_chamber.push_back(v[1].fill_ratio);
  });
  ASSERT_TRUE(r.completed) << r.message;
  ASSERT_EQ(in_chamber.size(), 4u);
  for (std::size_t k = 0; k < in_chamber.size(); ++k) {
    EXPECT_EQ(in_chamber[k], 1.0) << k;
    EXPECT_NEAR(fill_chamber[k], 1.0, 1e-12) << k;
  }
  // The fixed region loses it row by row (0.5 mm per increment). Lumped masses give each
  // lattice row half of each adjacent strip, so of the 4 strips of the block 3.5, 2.5, 1.5 and
  // 0.5 stay inside (at 2 mm the top row sits on the region's bottom edge: boundary included).
  const double expected[4] = {3.5 / 4, 2.5 / 4, 1.5 / 4, 0.5 / 4};
  for (std::size_t k = 0; k < 4; ++k) EXPECT_NEAR(in_fixed[k], expected[k], 1e-12) << k;
}

// A region moving with a rotating tool turns with it (rigid motion from two tool nodes).
TEST(RegionMass, RegionTurnsWithARotatingTool) {
  json j = block_case("plane_strain", {0, 0, 4, 2}, 0.5);
  j["tools"] = json::parse(R"([{"name": "arm", "outline": [[10, 0], [12, 0], [12, 1], [10, 1]],
      "spacing": 0.5, "motion": {"type": "displacement", "table": [[0, 0, 0]],
                                 "rotation": {"center": [10, 0], "table": [[0, 0]]}}}])");
  j["regions"] = json::parse(R"([{"name": "r", "polygon": [[10, 0], [13, 0], [13, 2]], "moves_with": "arm"}])");
  RegionCase s(j);
  // Turn and shift the tool by hand: theta = 0.7 about (10, 0), then (+1, -2).
  Model& M = s.sim->model();
  const double theta = 0.7;
  const Eigen::Rotation2D<double> R(theta);
  const Vec2 c(10, 0), u(1, -2);
  for (int32_t i : M.tools[0].nodes) M.particles.x[i] = c + R * (M.particles.x0[i] - c) + u;
  const auto poly = current_polygon(s.set.regions[0], M);
  const std::vector<Vec2> p0 = {{10, 0}, {13, 0}, {13, 2}};
  for (std::size_t k = 0; k < 3; ++k)
    EXPECT_NEAR((poly[k] - (c + R * (p0[k] - c) + u)).norm(), 0.0, 1e-12) << k;
}

// ---------------------------------------------------------------- mean density

// A block compressed uniformly (bottom held in y, left in x, top displaced down, nu = 0: the
// uniaxial-strain state is exact for linear triangles) has rho = rho0 / J in every element, so
// the mean density over any region inside it is rho0 / J, and its fill of its t = 0 box is J.
TEST(RegionDensity, UniformlyCompressedBlock) {
  json j = block_case("plane_strain", {0, 0, 4, 2}, 0.5);
  j["time"] = {{"scheme", "quasi_static"}, {"dt", 0.25}, {"end_time", 1.0}};
  j["boundary_conditions"] = json::parse(R"([
      {"select": {"segment": [0, 0, 4, 0]}, "type": "fixed", "components": ["y"]},
      {"select": {"segment": [0, 0, 0, 2]}, "type": "fixed", "components": ["x"]},
      {"select": {"segment": [0, 2, 4, 2]}, "type": "displacement", "components": ["y"],
       "table": [[0, 0], [1, -0.5]]}])");
  j["regions"] = json::parse(R"([{"name": "box0", "rectangle": [0, 0, 4, 2]},
                                 {"name": "inner", "polygon": [[0.37, 0.21], [3.1, 0.4], [2.2, 1.13]]}])");
  const CaseConfig cfg = parse_case(j);
  std::vector<std::array<double, 3>> rows;  // J, box0 density, inner density, box0 fill
  std::vector<double> fill;
  RunResult r = run_simulation(cfg, RunOptions{"", false, true}, [&](const Simulation& sim, const StepReport&) {
    RegionSet set = build_region_set(*cfg.regions, sim.model(), {"b"});
    const auto v = compute_region_metrics(set, sim.model(), sim.triangles(), sim.gauss_state());
    const double J = 1.0 - 0.5 * sim.time() / 2.0;  // height 2 -> 2 - 0.5 t
    rows.push_back({J, v[0].mean_density, v[1].mean_density});
    fill.push_back(v[0].fill_ratio);
  });
  ASSERT_TRUE(r.completed) << r.message;
  ASSERT_EQ(rows.size(), 4u);
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const double J = rows[k][0];
    EXPECT_NEAR(rows[k][1], 2.0 / J, 1e-10 * 2.0 / J) << k;
    EXPECT_NEAR(rows[k][2], 2.0 / J, 1e-10 * 2.0 / J) << k;
    EXPECT_NEAR(fill[k], J, 1e-10) << k;
  }
}

// ---------------------------------------------------------------- parser

// bulk_density where a region overlaps a body only by a thin strip: the bottom particle row of
// the block lies inside a region 0.1 mm high, so the particle mass inside is a whole row
// while the mesh inside is the 0.1 mm strip. The mesh-consistent bulk density stays the body's
// 2.0 g/cm3 (mass inside / meshed volume inside would read about 2.5 times that).
TEST(RegionMass, BulkDensityOfAThinOverlapIsTheBodyDensity) {
  json j = block_case("plane_strain", {0, 0, 4, 2}, 0.5);
  j["regions"] = json::parse(R"([{"name": "strip", "rectangle": [-1, -1, 5, 0.1]}])");
  const RegionCase c(j);
  const auto v = c.metrics();
  EXPECT_NEAR(v[0].mesh_volume, 4 * 0.1 * 2.0, 1e-9);
  const double naive = v[0].mass / v[0].mesh_volume / units::g_per_cm3;
  EXPECT_GT(naive, 2.0 * 2.0);  // the row's mass over the strip's volume
  EXPECT_NEAR(v[0].bulk_density, 2.0, 1e-9);
}

// `bodies`: a region over two blocks of different densities counts only the listed one (its
// particles, its triangles, and mass_fraction relative to its own mass); an unknown name is an
// input error naming regions[k].bodies[i].
TEST(RegionMass, BodiesFilterCountsOnlyTheListedBodies) {
  json j = block_case("plane_strain", {0, 0, 4, 2}, 0.5);
  j["materials"]["heavy"] = {{"type", "linear_elastic"}, {"E", 100.0}, {"nu", 0.0}, {"density", 6.0}};
  j["bodies"].push_back(json::parse(R"({"name": "tool", "material": "heavy",
      "geometry": {"rectangle": [0, 3, 4, 4], "spacing": 0.5}})"));
  j["regions"] = json::parse(R"([{"name": "all", "rectangle": [-1, -1, 5, 5]},
                                 {"name": "powder", "rectangle": [-1, -1, 5, 5], "bodies": ["b"]}])");
  const RegionCase c(j);
  const auto v = c.metrics();
  const Model& m = c.sim->model();
  double mb = 0, mt = 0;
  for (int32_t i : m.bodies[0].particles) mb += m.particles.mass[i];
  for (int32_t i : m.bodies[1].particles) mt += m.particles.mass[i];
  EXPECT_NEAR(v[0].mass, mb + mt, 1e-12 * (mb + mt));
  EXPECT_NEAR(v[1].mass, mb, 1e-12 * mb);
  EXPECT_NEAR(v[1].mass_fraction, 1.0, 1e-12);
  EXPECT_NEAR(v[0].mass_fraction, 1.0, 1e-12);
  // Mesh volume: 4 x 2 of the block (plane strain, thickness 2) against 4 x 2 + 4 x 1.
  EXPECT_NEAR(v[1].mesh_volume, 4 * 2 * 2.0, 1e-9);
  EXPECT_NEAR(v[0].mesh_volume, (8 + 4) * 2.0, 1e-9);
  EXPECT_NEAR(v[1].mean_density, 2.0, 1e-9);                  // the block alone
  EXPECT_NEAR(v[0].mean_density, (2.0 * 8 + 6.0 * 4) / 12, 1e-9);  // volume-weighted mix
  // Bulk density: the particle masses spread over their lumped volumes. At t = 0 those masses
  // are the lumped body masses, so each body's own density comes back.
  EXPECT_NEAR(v[1].bulk_density, 2.0, 1e-9);
  EXPECT_NEAR(v[0].bulk_density, (2.0 * 8 + 6.0 * 4) / 12, 1e-9);
  j["regions"][1]["bodies"] = json::parse(R"(["b", "tol"])");
  const std::string msg = input_error(j);
  EXPECT_NE(msg.find("regions[1].bodies[1]: no body named 'tol'"), std::string::npos) << msg;
}

TEST(RegionsConfig, ParsesAndResolves) {
  json j = block_case("plane_strain", {0, 0, 10, 5}, 1.0);
  j["tools"] = json::parse(R"([{"name": "punch", "outline": [[0, 5], [10, 5], [10, 6], [0, 6]], "spacing": 1}])");
  j["regions"] = json::parse(R"([{"name": "die", "rectangle": [0, 0, 10, 2], "volume": 40},
      {"name": "cw", "polygon": [[0, 0], [0, 3], [3, 3]], "moves_with": "punch"}])");
  j["groups"] = json::parse(R"([{"name": "low", "select": {"box": [0, 0, 10, 1]}, "track": ["die"]},
      {"name": "both", "select": {"groups": ["low"], "box": [0, 0, 5, 5]}}])");
  const CaseConfig c = parse_case(j);
  ASSERT_TRUE(c.regions);
  const RegionsConfig& r = *c.regions;
  ASSERT_EQ(r.regions.size(), 2u);
  EXPECT_EQ(r.regions[0].polygon.size(), 4u);
  EXPECT_EQ(*r.regions[0].volume, 40.0);
  EXPECT_EQ(r.regions[1].tool, 0);
  // A clockwise polygon is stored counter-clockwise.
  EXPECT_GT(polygon_moments(r.regions[1].polygon).area, 0.0);
  ASSERT_EQ(r.groups.size(), 2u);
  EXPECT_EQ(r.groups[0].track, std::vector<int>{0});
  EXPECT_EQ(r.groups[1].of_groups, std::vector<int>{0});
  ASSERT_TRUE(r.groups[1].select);
  EXPECT_TRUE(r.groups[1].select->box);
  // Resolved: defaults filled in, and it parses back to the same resolved case.
  EXPECT_EQ(resolved_case(c)["groups"][1]["track"], json::array());
  EXPECT_EQ(resolved_case(c)["groups"][1]["select"]["groups"], json::array({"low"}));
  EXPECT_EQ(resolved_case(parse_case(resolved_case(c))), resolved_case(c));
  // No sections: no regions config and nothing added to the resolved case.
  const CaseConfig plain = parse_case(block_case("plane_strain", {0, 0, 10, 5}, 1.0));
  EXPECT_FALSE(plain.regions);
  EXPECT_FALSE(resolved_case(plain).contains("regions"));
}

TEST(RegionsConfig, ErrorsNameTheJsonPath) {
  const json base = [] {
    json j = block_case("plane_strain", {0, 0, 10, 5}, 1.0);
    j["tools"] = json::parse(R"([{"name": "punch", "outline": [[0, 5], [10, 5], [10, 6], [0, 6]], "spacing": 1}])");
    j["regions"] = json::parse(R"([{"name": "die", "rectangle": [0, 0, 10, 2]}])");
    return j;
  }();
  auto with = [&](const char* key, const char* text) {
    json j = base;
    j[key] = json::parse(text);
    return input_error(j);
  };
  struct Case {
    const char* key;
    const char* text;
    const char* expected_prefix;
  };
  const Case cases[] = {
      {"regions", R"([{"name": "c", "rectangle": [0, 0, 1, 1], "moves_with": "puch"}])",
       "regions[0].moves_with: no tool named 'puch' (tools: punch) (did you mean 'punch'?)"},
      {"regions", R"([{"name": "c", "polygon": [[0, 0], [1, 0]]}])",
       "regions[0].polygon: a polygon needs at least 3 points, got 2"},
      {"regions", R"([{"name": "c", "polygon": [[0, 0], [1, 1], [1, 0], [0, 1]]}])",
       "regions[0].polygon: polygon intersects itself: edge 0-1 meets edge 2-3"},
      {"regions", R"([{"name": "2c", "rectangle": [0, 0, 1, 1]}])", "regions[0].name: '2c' is not a valid name"},
      {"regions", R"([{"name": "c", "rectangle": [0, 0, 1, 1]}, {"name": "c", "rectangle": [0, 0, 1, 1]}])",
       "regions[1].name: duplicate region name 'c'"},
      {"regions", R"([{"name": "c", "rectangle": [0, 0, 1, 1], "polygon": [[0, 0], [1, 0], [1, 1]]}])",
       "regions[0]: give exactly one of 'rectangle' or 'polygon'"},
      {"regions", R"([{"name": "c", "rectangle": [0, 0, 1, 1], "volume": 0}])", "regions[0].volume: must be > 0"},
      {"regions", R"([{"name": "total", "rectangle": [0, 0, 1, 1]}])",
       "regions[0].name: its history column 'total_mass' would repeat another column"},
      {"groups", R"([{"name": "g", "select": {"box": [20, 20, 30, 30]}}])",
       "groups[0].select: the selection matches no particle"},
      {"groups", R"([{"name": "g", "select": {"box": [0, 0, 1, 1]}}, {"name": "h", "select": {"groups": ["g"], "box": [5, 3, 9, 5]}}])",
       "groups[1].select: the group has no particle"},
      {"groups", R"([{"name": "g", "select": {"body": "b"}, "track": ["dye"]}])",
       "groups[0].track[0]: no region named 'dye' (regions: die) (did you mean 'die'?)"},
      {"groups", R"([{"name": "g", "select": {"groups": ["h"]}}])", "groups[0].select.groups[0]: no earlier group named 'h'"},
      {"groups", R"([{"name": "g", "select": {"bdy": "b"}}])", "groups[0].select: unknown key 'bdy'"},
      {"groups", R"([{"name": "g", "select": {}}])", "groups[0].select: select nothing"},
      {"groups", R"([{"name": "others", "select": {"body": "b"}}])", "groups[0].name: 'others' is reserved"},
      {"layers", R"({"body": "b", "count": 2, "thickness": 1})", "layers: give exactly one of 'count' or 'thickness'"},
      {"layers", R"({"body": "bb", "count": 2})", "layers.body: no body named 'bb'"},
      {"layers", R"({"body": "b", "count": 20})", "layers: layer2 (band 0.25 to 0.5 mm in y) has no particle"},
  };
  for (const Case& k : cases) {
    const std::string msg = with(k.key, k.text);
    EXPECT_TRUE(starts_with(msg, k.expected_prefix)) << k.text << "\n  got: " << msg;
  }
  // A layer group name taken by a later group.
  json j = base;
  j["layers"] = json::parse(R"({"body": "b", "count": 5})");
  j["groups"] = json::parse(R"([{"name": "layer3", "select": {"body": "b"}}])");
  EXPECT_TRUE(starts_with(input_error(j), "groups[0].name: duplicate group name 'layer3' (also made by layers)"))
      << input_error(j);
}

// Layers of a regular block: band limits fall on particle rows (a row on a limit goes to the
// upper band), and lumped masses give each row half of each adjacent lattice strip. So every
// layer carries rho * W * (H/N) * t, except the first (half a row less: its bottom row has only
// the strip above it) and the last (half a row more: its top row).
TEST(RegionsConfig, LayersAreEqualBands) {
  const double W = 10, H = 5, s = 0.5, t = 2.0, rho = 2.0 * units::g_per_cm3;
  for (const char* spec : {R"({"body": "b", "count": 5, "track": ["all"]})",
                           R"({"body": "b", "direction": "y", "thickness": 1.0})"}) {
    json j = block_case("plane_strain", {0, 0, W, H}, s);
    j["regions"] = json::parse(R"([{"name": "all", "rectangle": [0, 0, 10, 5]}])");
    j["layers"] = json::parse(spec);
    RegionCase st(j);
    ASSERT_EQ(st.set.groups.size(), 5u) << spec;
    const double band = rho * W * (H / 5) * t, half_row = rho * W * (s / 2) * t;
    for (std::size_t k = 0; k < 5; ++k) {
      EXPECT_EQ(st.set.groups[k].name, "layer" + std::to_string(k + 1));
      const double expected = band + (k == 0 ? -half_row : (k == 4 ? half_row : 0.0));
      EXPECT_NEAR(st.set.groups[k].initial_mass, expected, 1e-12 * band) << spec << " layer " << k;
    }
    // The VTU field `group`: layer index of every particle (all belong to one).
    for (int32_t i : st.sim->model().bodies[0].particles) {
      const int g = st.set.first_group[i];
      ASSERT_GE(g, 0);
      EXPECT_EQ(g, std::clamp(int(std::floor(st.sim->model().particles.x0[i].y() / 1.0 + 1e-9)), 0, 4));
    }
  }
  // Layers along x (4 bands of 2.5 mm, limits on lattice columns): an inner layer holds
  // rho * 2.5 * H * t, and all of them add up to the body.
  json j = block_case("plane_strain", {0, 0, W, H}, s);
  j["layers"] = json::parse(R"({"body": "b", "direction": "x", "count": 4})");
  RegionCase st(j);
  double sum = 0;
  for (const auto& g : st.set.groups) sum += g.initial_mass;
  EXPECT_NEAR(sum, rho * W * H * t, 1e-12 * rho * W * H * t);
  EXPECT_NEAR(st.set.groups[1].initial_mass, rho * 2.5 * H * t, 1e-12 * rho * W * H * t);
}

// Transfer bookkeeping with two disjoint zones and one outside: G_in_R and others_in_R.
TEST(RegionMass, ZonesAndOthersInARegion) {
  json j = block_case("plane_strain", {0, 0, 10, 5}, 1.0);
  // Chamber [3, 7] x [0, 5] at t = 0, zones = its lower and upper halves' particles.
  j["regions"] = json::parse(R"([{"name": "chamber", "rectangle": [2.5, -1, 7.5, 6]}])");
  j["groups"] = json::parse(R"([{"name": "z1", "select": {"box": [3, 0, 7, 2]}, "track": ["chamber"]},
      {"name": "z2", "select": {"box": [3, 3, 7, 5]}, "track": ["chamber"]},
      {"name": "zall", "select": {"groups": ["z1", "z2"]}, "track": ["chamber"]}])");
  RegionCase s(j);
  auto v = s.metrics();
  EXPECT_EQ(v[0].group_in, (std::vector<double>{1.0, 1.0, 1.0}));
  EXPECT_EQ(v[0].others_in, 0.0);
  // Shift every particle by +2 in x (by hand): z1, z2 columns x = 3..7 -> 5..9, of which 5, 6, 7
  // stay; the columns x = 1, 2 (others) come in at 3, 4.
  Model& M = s.sim->model();
  for (int32_t i : M.bodies[0].particles) M.particles.x[i] = M.particles.x0[i] + Vec2(2, 0);
  v = s.metrics();
  double m_in[2] = {0, 0}, m0[2] = {0, 0}, others = 0;
  const Particles& P = M.particles;
  for (int32_t i : M.bodies[0].particles) {
    const Vec2& x0 = P.x0[i];
    const bool z1 = x0.x() >= 3 && x0.x() <= 7 && x0.y() <= 2, z2 = x0.x() >= 3 && x0.x() <= 7 && x0.y() >= 3;
    const bool inside = P.x[i].x() >= 2.5 && P.x[i].x() <= 7.5;
    if (z1) m0[0] += P.mass[i], m_in[0] += inside ? P.mass[i] : 0;
    if (z2) m0[1] += P.mass[i], m_in[1] += inside ? P.mass[i] : 0;
    if (!z1 && !z2 && inside) others += P.mass[i];
  }
  EXPECT_NEAR(v[0].group_in[0], m_in[0] / m0[0], 1e-14);
  EXPECT_NEAR(v[0].group_in[1], m_in[1] / m0[1], 1e-14);
  EXPECT_NEAR(v[0].group_in[2], (m_in[0] + m_in[1]) / (m0[0] + m0[1]), 1e-14);
  EXPECT_NEAR(v[0].others_in, others / (m0[0] + m0[1]), 1e-14);
  EXPECT_GT(v[0].others_in, 0.0);
}

// ---------------------------------------------------------------- end to end

TEST(RegionOutput, RunWritesColumnsSummaryAndGroupField) {
  json j = block_case("plane_strain", {0, 0, 4, 2}, 0.5);
  j["bodies"][0]["initial_velocity"] = {1.0, 0.0};
  j["regions"] = json::parse(R"([{"name": "box", "rectangle": [0, 0, 4, 2]}])");
  j["layers"] = json::parse(R"({"body": "b", "count": 2, "track": ["box"]})");
  j["groups"] = json::parse(R"([{"name": "left", "select": {"box": [0, 0, 1, 2]}, "track": ["box"]}])");
  const CaseConfig cfg = parse_case(j);
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("pfem_test_regions_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  const RunResult r = run_simulation(cfg, RunOptions{dir.string(), false, true});
  ASSERT_TRUE(r.completed) << r.message;

  std::ifstream h(dir / "history.csv");
  std::string header, row, last;
  std::getline(h, header);
  while (std::getline(h, row)) last = row;
  const std::string cols =
      ",box_mass,box_mass_fraction,box_fill_ratio,box_mean_density,box_bulk_density,"
      "layer1_in_box,layer2_in_box,"
      "left_in_box,others_in_box";
  ASSERT_GE(header.size(), cols.size());
  EXPECT_EQ(header.substr(header.size() - cols.size()), cols);
  // Last row, t = 1 s: moved 1 mm right; the fill of the box is 3/4 exactly.
  std::vector<std::string> cells;
  std::stringstream ss(last);
  for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
  const std::size_t n = cells.size();
  EXPECT_NEAR(std::stod(cells[n - 7]), 0.75, 1e-10);   // box_fill_ratio
  EXPECT_NEAR(std::stod(cells[n - 6]), 2.0, 1e-10);    // box_mean_density
  EXPECT_EQ(std::stod(cells[n - 2]), 1.0);             // left_in_box: x 1..2 after the move
  EXPECT_EQ(std::stod(cells[n - 1]), 0.0);             // nothing else in the body

  std::ifstream sf(dir / "summary.json");
  const json summary = json::parse(sf);
  EXPECT_EQ(summary["status"], "completed");
  ASSERT_TRUE(summary.contains("regions"));
  EXPECT_NEAR(summary["regions"]["box"]["fill_ratio"].get<double>(), 0.75, 1e-10);
  EXPECT_EQ(summary["regions"]["box"]["groups_in"]["left"].get<double>(), 1.0);
  EXPECT_EQ(summary["groups"]["layer1"]["index"], 0);
  EXPECT_EQ(summary["groups"]["left"]["index"], 2);
  const double M = summary["initial_mass"].get<double>();
  EXPECT_NEAR(summary["groups"]["layer1"]["initial_mass"].get<double>() +
                  summary["groups"]["layer2"]["initial_mass"].get<double>(), M, 1e-14 * M);

  std::ifstream vtu(dir / "vtu" / "step_000000.vtu");
  std::stringstream text;
  text << vtu.rdbuf();
  EXPECT_NE(text.str().find("Name=\"group\""), std::string::npos);
  std::filesystem::remove_all(dir);
}
