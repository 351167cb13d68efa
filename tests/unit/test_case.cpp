// Unit tests of the case-file parser (src/pfem/io/case.cpp).
#include "pfem/io/case.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include <filesystem>
#include <fstream>
#include <functional>

using nlohmann::json;
using namespace pfem;
namespace fs = std::filesystem;

namespace {

// The smallest valid case: one material, one body, time step and end time.
json minimal() {
  return json::parse(R"({
    "time": {"dt": 0.1, "end_time": 1.0},
    "materials": {"steel": {"E": 210000, "nu": 0.3, "density": 7.85}},
    "bodies": [{"name": "block", "material": "steel",
                "geometry": {"rectangle": [0, 0, 20, 10], "spacing": 1}}]
  })");
}

// minimal() with a closed punch above the block, moved down by a displacement table, and an open
// floor along y = 0 drawn right to left (so its material, on the left, is below the line).
json with_tools() {
  json j = minimal();
  j["tools"] = json::parse(R"([
    {"name": "punch", "outline": [[2, 10.5], [18, 10.5], [18, 15], [2, 15]], "spacing": 0.5,
     "motion": {"type": "displacement", "table": [[0, 0, 0], [1, 0, -2]]}},
    {"name": "floor", "closed": false, "outline": [[25, 0], [-5, 0]], "spacing": 1}
  ])");
  return j;
}

std::string error_of(const json& j) {
  try {
    parse_case(j);
  } catch (const InputError& e) {
    return e.what();
  }
  return "<no error>";
}

fs::path source_root() { return fs::path(__FILE__).parent_path().parent_path().parent_path(); }

fs::path scratch_dir(const std::string& name) {
  fs::path d = fs::path(testing::TempDir()) / ("pfem_test_case_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void write_file(const fs::path& p, const std::string& text) {
  std::ofstream out(p);
  out << text;
}

}  // namespace

// ------------------------------------------------------------------ TimeTable

TEST(TimeTable, InterpolatesLinearlyAndHoldsEndValues) {
  TimeTable tab;
  tab.t = {0.0, 1.0, 3.0};
  tab.values = {{0.0, 10.0}, {2.0, 10.0}, {6.0, -10.0}};
  EXPECT_DOUBLE_EQ(tab.at(0.5)[0], 1.0);
  EXPECT_DOUBLE_EQ(tab.at(0.5)[1], 10.0);
  EXPECT_DOUBLE_EQ(tab.at(2.0)[0], 4.0);
  EXPECT_DOUBLE_EQ(tab.at(2.0)[1], 0.0);
  EXPECT_DOUBLE_EQ(tab.at(1.0)[0], 2.0);  // exactly on a knot
  // constant extrapolation on both sides
  EXPECT_DOUBLE_EQ(tab.at(-5.0)[0], 0.0);
  EXPECT_DOUBLE_EQ(tab.at(-5.0)[1], 10.0);
  EXPECT_DOUBLE_EQ(tab.at(100.0)[0], 6.0);
  EXPECT_DOUBLE_EQ(tab.at(100.0)[1], -10.0);
}

TEST(TimeTable, SingleRowIsConstantAndEmptyGivesNothing) {
  TimeTable one;
  one.t = {2.0};
  one.values = {{7.0}};
  EXPECT_DOUBLE_EQ(one.at(0.0)[0], 7.0);
  EXPECT_DOUBLE_EQ(one.at(9.0)[0], 7.0);
  EXPECT_TRUE(TimeTable{}.at(1.0).empty());
}

// ------------------------------------------------------------------ valid cases

TEST(CaseParser, BundledExampleParses) {
  const fs::path file = source_root() / "examples" / "elastic_block" / "case.json";
  const CaseConfig c = load_case_file(file.string());
  EXPECT_EQ(c.source_path, file.string());
  EXPECT_EQ(c.analysis, AnalysisType::PlaneStrain);
  EXPECT_EQ(c.time.scheme, TimeScheme::QuasiStatic);
  EXPECT_DOUBLE_EQ(c.time.dt, 0.1);
  EXPECT_DOUBLE_EQ(c.time.end_time, 1.0);
  ASSERT_EQ(c.materials.size(), 1u);
  EXPECT_DOUBLE_EQ(c.materials[0].E, 210000.0);
  EXPECT_DOUBLE_EQ(c.materials[0].nu, 0.3);
  EXPECT_DOUBLE_EQ(c.materials[0].density, 7.85e-9);
  ASSERT_EQ(c.bodies.size(), 1u);
  EXPECT_EQ(c.bodies[0].material_index, 0);
  EXPECT_EQ(c.bodies[0].geometry.outline.size(), 4u);
  EXPECT_DOUBLE_EQ(c.bodies[0].geometry.spacing, 1.0);
  ASSERT_EQ(c.bcs.size(), 1u);
  EXPECT_EQ(c.bcs[0].type, BcType::Fixed);
  EXPECT_EQ(c.bcs[0].value, (std::vector<double>{0.0, 0.0}));
  ASSERT_EQ(c.loads.size(), 1u);
  EXPECT_EQ(c.loads[0].type, LoadType::Pressure);
  EXPECT_EQ(c.loads[0].value, std::vector<double>{10.0});
  EXPECT_DOUBLE_EQ(c.loads[0].table.at(0.5)[0], 0.5);
  EXPECT_TRUE(c.output.png);
  EXPECT_EQ(c.output.png_options.field, "von_mises");
  ASSERT_EQ(c.output.probes.size(), 1u);
  EXPECT_EQ(c.output.probes[0].quantity, "uy");
  ASSERT_TRUE(c.output.probes[0].select.nearest.has_value());
  EXPECT_DOUBLE_EQ((*c.output.probes[0].select.nearest)[0], 10.0);
  EXPECT_DOUBLE_EQ((*c.output.probes[0].select.nearest)[1], 10.0);
  EXPECT_TRUE(c.warnings.empty());
}

TEST(CaseParser, MinimalCaseGetsEveryDefault) {
  const CaseConfig c = parse_case(minimal());
  EXPECT_EQ(c.title, "");
  EXPECT_EQ(c.analysis, AnalysisType::PlaneStrain);
  EXPECT_DOUBLE_EQ(c.thickness, 1.0);
  EXPECT_EQ(c.gravity, Vec2::Zero());

  const TimeConfig t0;
  EXPECT_EQ(c.time.scheme, t0.scheme);
  EXPECT_DOUBLE_EQ(c.time.newmark_beta, t0.newmark_beta);
  EXPECT_DOUBLE_EQ(c.time.newmark_gamma, t0.newmark_gamma);
  EXPECT_DOUBLE_EQ(c.time.bossak_alpha, t0.bossak_alpha);
  EXPECT_EQ(c.time.predictor, t0.predictor);
  EXPECT_DOUBLE_EQ(c.time.rayleigh_mass, 0.0);
  EXPECT_DOUBLE_EQ(c.time.rayleigh_stiffness, 0.0);
  EXPECT_EQ(c.time.max_cutbacks, t0.max_cutbacks);
  EXPECT_DOUBLE_EQ(c.time.min_dt, t0.min_dt);

  const NewtonConfig n0;
  EXPECT_EQ(c.newton.max_iterations, n0.max_iterations);
  EXPECT_DOUBLE_EQ(c.newton.residual_tolerance, n0.residual_tolerance);
  EXPECT_DOUBLE_EQ(c.newton.displacement_tolerance, n0.displacement_tolerance);
  EXPECT_DOUBLE_EQ(c.newton.penetration_tolerance, n0.penetration_tolerance);
  EXPECT_EQ(c.newton.linear_solver, n0.linear_solver);

  EXPECT_DOUBLE_EQ(c.remesh.alpha, 1.2);
  EXPECT_EQ(c.remesh.every, 1);
  EXPECT_EQ(c.remesh.smoothing, SmoothingMode::Incremental);

  ASSERT_EQ(c.materials.size(), 1u);
  EXPECT_EQ(c.materials[0].name, "steel");
  EXPECT_EQ(c.materials[0].type, "linear_elastic");
  EXPECT_EQ(c.materials[0].json_path, "materials.steel");

  ASSERT_EQ(c.bodies.size(), 1u);
  const GeometryConfig g0;
  const GeometryConfig& g = c.bodies[0].geometry;
  EXPECT_EQ(c.bodies[0].json_path, "bodies[0]");
  EXPECT_EQ(g.fill, g0.fill);
  EXPECT_DOUBLE_EQ(g.jitter, g0.jitter);
  EXPECT_EQ(g.seed, g0.seed);
  EXPECT_EQ(g.boundary_nodes, g0.boundary_nodes);
  EXPECT_TRUE(g.holes.empty());
  EXPECT_TRUE(g.msh_file.empty());
  EXPECT_EQ(c.bodies[0].initial_velocity, Vec2::Zero());

  EXPECT_TRUE(c.bcs.empty());
  EXPECT_TRUE(c.loads.empty());
  EXPECT_TRUE(c.initial_conditions.empty());

  const OutputConfig o0;
  EXPECT_EQ(c.output.every, o0.every);
  EXPECT_EQ(c.output.vtu, o0.vtu);
  EXPECT_EQ(c.output.png, o0.png);
  EXPECT_EQ(c.output.progress, o0.progress);
  EXPECT_EQ(c.output.png_options.field, o0.png_options.field);
  EXPECT_TRUE(c.output.probes.empty());
  EXPECT_TRUE(c.warnings.empty());

  EXPECT_TRUE(c.tools.empty());
  EXPECT_TRUE(c.contacts.empty());
}

TEST(CaseParser, DensityIsConvertedFromGramsPerCubicCentimetre) {
  json j = minimal();
  j["initial_conditions"] = json::parse(R"([{"select": {"body": "block"}, "density": 2.5}])");
  const CaseConfig c = parse_case(j);
  EXPECT_DOUBLE_EQ(c.materials[0].density, 7.85e-9);
  EXPECT_DOUBLE_EQ(c.materials[0].density, 7.85 * units::g_per_cm3);
  ASSERT_TRUE(c.initial_conditions[0].density.has_value());
  EXPECT_DOUBLE_EQ(*c.initial_conditions[0].density, 2.5e-9);
  // echoed in the input unit
  EXPECT_DOUBLE_EQ(resolved_case(c)["materials"]["steel"]["density"].get<double>(), 7.85);
}

TEST(CaseParser, ResolvedJsonHasDefaultsAndParsesToTheSameCase) {
  const CaseConfig c = parse_case(minimal());
  const json& r = resolved_case(c);
  EXPECT_DOUBLE_EQ(r["remeshing"]["alpha"].get<double>(), 1.2);
  EXPECT_EQ(r["remeshing"]["every"].get<int>(), 1);
  EXPECT_DOUBLE_EQ(r["remeshing"]["merge_distance"].get<double>(), 0.0);  // off
  EXPECT_DOUBLE_EQ(r["remeshing"]["tool_overlap_depth"].get<double>(), 0.05);
  EXPECT_DOUBLE_EQ(r["newton"]["accept_residual"].get<double>(), 0.0);  // off
  EXPECT_EQ(r["time"]["scheme"], "quasi_static");
  EXPECT_DOUBLE_EQ(r["time"]["newmark"]["beta"].get<double>(), 0.25);
  EXPECT_EQ(r["newton"]["max_iterations"].get<int>(), 25);
  EXPECT_EQ(r["newton"]["linear_solver"], "auto");
  EXPECT_EQ(r["analysis"]["type"], "plane_strain");
  EXPECT_EQ(r["units"], "mm-N-s-MPa");
  EXPECT_EQ(r["bodies"][0]["geometry"]["fill"], "regular");
  EXPECT_EQ(r["bodies"][0]["geometry"]["boundary_nodes"], true);
  EXPECT_EQ(r["output"]["vtu"], true);
  EXPECT_EQ(r["output"]["png"], false);
  EXPECT_EQ(r["materials"]["steel"]["type"], "linear_elastic");
  EXPECT_EQ(r["tools"], json::array());
  EXPECT_EQ(r["contact"]["pairs"], json::array());
  const json& d = r["contact"]["defaults"];
  EXPECT_DOUBLE_EQ(d["normal_penalty"].get<double>(), 1e6);
  EXPECT_DOUBLE_EQ(d["tangent_penalty"].get<double>(), 1e3);
  EXPECT_DOUBLE_EQ(d["shrink_factor"].get<double>(), 0.1);
  EXPECT_DOUBLE_EQ(d["reach_alpha"].get<double>(), 1.4);
  EXPECT_DOUBLE_EQ(d["reference_gap"].get<double>(), 0.0);
  EXPECT_EQ(d["friction"], json({{"law", "frictionless"}}));

  // The resolved tree is itself a valid case describing the same run.
  const CaseConfig again = parse_case(r);
  EXPECT_EQ(resolved_case(again), r);
}

TEST(CaseParser, FullCaseRoundTripsThroughResolved) {
  const fs::path file = source_root() / "examples" / "elastic_block" / "case.json";
  const CaseConfig c = load_case_file(file.string());
  EXPECT_EQ(resolved_case(c)["output"]["png"]["width"].get<int>(), 900);
  EXPECT_EQ(resolved_case(parse_case(resolved_case(c))), resolved_case(c));
}

TEST(CaseParser, BossakDerivesNewmarkParameters) {
  json j = minimal();
  j["time"]["scheme"] = "bossak";
  j["time"]["bossak"] = {{"alpha", -0.1}};
  const CaseConfig c = parse_case(j);
  EXPECT_DOUBLE_EQ(c.time.bossak_alpha, -0.1);
  EXPECT_DOUBLE_EQ(c.time.newmark_gamma, 0.6);
  EXPECT_DOUBLE_EQ(c.time.newmark_beta, 0.25 * 1.1 * 1.1);
  j["time"]["newmark"] = {{"beta", 0.3}, {"gamma", 0.55}};
  const CaseConfig d = parse_case(j);
  EXPECT_DOUBLE_EQ(d.time.newmark_beta, 0.3);
  EXPECT_DOUBLE_EQ(d.time.newmark_gamma, 0.55);
}

TEST(CaseParser, BoundaryConditionsLoadsAndSelections) {
  json j = minimal();
  j["bodies"].push_back(json::parse(R"({"name": "disc", "material": "steel",
      "geometry": {"polygon": [[30,0],[40,0],[40,10],[30,10]], "holes": [[[34,4],[36,4],[35,6]]],
                   "spacing": 0.5, "fill": "jittered", "jitter": 0.1, "seed": 7,
                   "boundary_nodes": false},
      "initial_velocity": [1, -2]})"));
  j["boundary_conditions"] = json::parse(R"([
    {"select": {"segment": [0, 0, 20, 0], "tolerance": 0.01}, "components": ["y"]},
    {"select": {"box": [-1, -1, 0.5, 11]}, "type": "velocity", "components": ["x"], "value": -0.5},
    {"select": {"body": "disc", "circle": [35, 5, 10]}, "type": "displacement",
     "table": [[0, 0, 0], [1, 0.1, -0.2]]},
    {"select": {"body": "disc"}, "type": "displacement",
     "rotation": {"center": [35, 5], "angle": 0.5}},
    {"select": {"body": "block"}, "type": "displacement",
     "rotation": {"center": [0, 0], "table": [[0, 0], [0.5, 0.1], [1, 0.3]]}}
  ])");
  j["loads"] = json::parse(R"([
    {"type": "traction", "select": {"segment": [0, 10, 20, 10]}, "value": [0, -5]},
    {"type": "point_force", "select": {"nearest": [40, 10], "body": "disc"}, "value": [3, 4],
     "ramp": [[0, 0], [0.5, 1]]}
  ])");
  j["initial_conditions"] = json::parse(R"([
    {"select": {"body": "disc"}, "angular_velocity": 2, "rotation_center": [35, 5],
     "stress": [-1, -2, -3, 0.5]}
  ])");
  const CaseConfig c = parse_case(j);

  const GeometryConfig& g = c.bodies[1].geometry;
  EXPECT_EQ(g.outline.size(), 4u);
  ASSERT_EQ(g.holes.size(), 1u);
  EXPECT_EQ(g.holes[0].size(), 3u);
  EXPECT_EQ(g.fill, FillPattern::Jittered);
  EXPECT_EQ(g.seed, 7u);
  EXPECT_FALSE(g.boundary_nodes);
  EXPECT_EQ(c.bodies[1].initial_velocity, Vec2(1, -2));

  ASSERT_EQ(c.bcs.size(), 5u);
  EXPECT_EQ(c.bcs[0].json_path, "boundary_conditions[0]");
  EXPECT_EQ(c.bcs[0].select.json_path, "boundary_conditions[0].select");
  EXPECT_DOUBLE_EQ(c.bcs[0].select.tolerance, 0.01);
  EXPECT_EQ(c.bcs[0].components, (std::array<bool, 2>{false, true}));
  EXPECT_EQ(c.bcs[0].value, std::vector<double>{0.0});
  EXPECT_DOUBLE_EQ(c.bcs[1].select.tolerance, -1.0);  // automatic
  EXPECT_EQ(c.bcs[1].value, std::vector<double>{-0.5});
  EXPECT_EQ(c.bcs[2].select.body, std::optional<std::string>("disc"));
  EXPECT_TRUE(c.bcs[2].select.circle.has_value());
  EXPECT_TRUE(c.bcs[2].value.empty());
  EXPECT_DOUBLE_EQ(c.bcs[2].table.at(0.5)[1], -0.1);
  ASSERT_TRUE(c.bcs[3].rotation_center.has_value());
  EXPECT_EQ(*c.bcs[3].rotation_center, Vec2(35, 5));
  EXPECT_DOUBLE_EQ(c.bcs[3].table.at(0.5)[0], 0.25);  // linear ramp to the final angle
  EXPECT_DOUBLE_EQ(c.bcs[3].table.at(1.0)[0], 0.5);
  EXPECT_DOUBLE_EQ(c.bcs[4].table.at(0.75)[0], 0.2);

  EXPECT_EQ(c.loads[0].value, (std::vector<double>{0, -5}));
  EXPECT_TRUE(c.loads[0].table.empty());
  EXPECT_EQ(c.loads[1].type, LoadType::PointForce);
  EXPECT_DOUBLE_EQ(c.loads[1].table.at(0.25)[0], 0.5);

  const InitialConditionConfig& ic = c.initial_conditions[0];
  EXPECT_FALSE(ic.velocity.has_value());
  EXPECT_DOUBLE_EQ(*ic.angular_velocity, 2.0);
  EXPECT_EQ(*ic.rotation_center, Vec2(35, 5));
  EXPECT_DOUBLE_EQ((*ic.stress)[2], -3.0);
  EXPECT_EQ(resolved_case(parse_case(resolved_case(c))), resolved_case(c));
}

TEST(CaseParser, LowRemeshAlphaIsAcceptedWithAWarning) {
  json j = minimal();
  j["remeshing"] = {{"alpha", 0.9}};
  const CaseConfig c = parse_case(j);
  EXPECT_DOUBLE_EQ(c.remesh.alpha, 0.9);
  ASSERT_EQ(c.warnings.size(), 1u);
  EXPECT_EQ(c.warnings[0].rfind("remeshing.alpha:", 0), 0u);
}

TEST(CaseParser, ToolsAndContactPairs) {
  json j = with_tools();
  j["bodies"].push_back(json::parse(R"({"name": "billet", "material": "steel",
      "geometry": {"rectangle": [30, 0, 40, 10], "spacing": 1}})"));
  j["tools"][0]["motion"]["rotation"] =
      json::parse(R"({"center": [10, 12], "table": [[0, 0], [1, 0.1]]})");
  j["contact"] = json::parse(R"({
    "defaults": {"normal_penalty": 2e6, "friction": {"law": "coulomb", "mu": 0.2}},
    "pairs": [
      {"bodies": ["punch", "block"], "shrink_factor": 0.2, "friction": {"mu": 0.3}},
      {"bodies": ["block", "billet"], "reach_alpha": 1.6, "reference_gap": 0.01,
       "friction": {"law": "norton_hoff", "mu_static": 0.3, "mu_dynamic": 0.1,
                    "velocity_scale": 2, "exponent": 0.5, "velocity_regularisation": 1e-4,
                    "density_sensitivity": 0.5, "reference_relative_density": 0.6}},
      {"bodies": ["billet", "billet"], "tangent_penalty": 500, "friction": {"law": "frictionless"}}
    ]})");
  const CaseConfig c = parse_case(j);

  ASSERT_EQ(c.tools.size(), 2u);
  const ToolConfig& punch = c.tools[0];
  EXPECT_EQ(punch.name, "punch");
  EXPECT_EQ(punch.json_path, "tools[0]");
  EXPECT_TRUE(punch.closed);
  ASSERT_EQ(punch.outline.size(), 4u);
  EXPECT_EQ(punch.outline[0], Vec2(2, 10.5));
  EXPECT_EQ(punch.outline[2], Vec2(18, 15));
  EXPECT_DOUBLE_EQ(punch.spacing, 0.5);
  EXPECT_EQ(punch.motion, ToolMotion::Displacement);
  EXPECT_EQ(punch.table.t, (std::vector<double>{0, 1}));
  EXPECT_EQ(punch.table.values[1], (std::vector<double>{0, -2}));
  EXPECT_DOUBLE_EQ(punch.table.at(0.25)[1], -0.5);
  ASSERT_TRUE(punch.rotation_center.has_value());
  EXPECT_EQ(*punch.rotation_center, Vec2(10, 12));
  EXPECT_EQ(punch.rotation.t, (std::vector<double>{0, 1}));
  EXPECT_DOUBLE_EQ(punch.rotation.at(0.5)[0], 0.05);

  const ToolConfig& floor = c.tools[1];
  EXPECT_EQ(floor.name, "floor");
  EXPECT_EQ(floor.json_path, "tools[1]");
  EXPECT_FALSE(floor.closed);
  ASSERT_EQ(floor.outline.size(), 2u);
  EXPECT_EQ(floor.outline[0], Vec2(25, 0));
  EXPECT_EQ(floor.outline[1], Vec2(-5, 0));
  EXPECT_DOUBLE_EQ(floor.spacing, 1.0);
  EXPECT_EQ(floor.motion, ToolMotion::Fixed);
  EXPECT_TRUE(floor.table.empty());
  EXPECT_FALSE(floor.rotation_center.has_value());
  EXPECT_TRUE(floor.rotation.empty());

  ASSERT_EQ(c.contacts.size(), 3u);
  // Body-tool: the body becomes `a` and the tool `b`; entity indices are bodies then tools.
  const ContactPairConfig& p0 = c.contacts[0];
  EXPECT_EQ(p0.json_path, "contact.pairs[0]");
  EXPECT_EQ(p0.a, "block");
  EXPECT_EQ(p0.b, "punch");
  EXPECT_EQ(p0.a_index, 0);
  EXPECT_EQ(p0.b_index, 2);
  EXPECT_DOUBLE_EQ(p0.normal_penalty, 2e6);  // from the defaults
  EXPECT_DOUBLE_EQ(p0.tangent_penalty, 1e3);
  EXPECT_DOUBLE_EQ(p0.shrink_factor, 0.2);
  EXPECT_DOUBLE_EQ(p0.reach_alpha, 1.4);
  EXPECT_DOUBLE_EQ(p0.reference_gap, 0.0);
  EXPECT_EQ(p0.friction.law, "coulomb");  // the law of the defaults, mu overridden
  EXPECT_DOUBLE_EQ(p0.friction.parameters.number("mu"), 0.3);

  const ContactPairConfig& p1 = c.contacts[1];
  EXPECT_EQ(p1.json_path, "contact.pairs[1]");
  EXPECT_EQ(p1.a, "block");
  EXPECT_EQ(p1.b, "billet");
  EXPECT_EQ(p1.a_index, 0);
  EXPECT_EQ(p1.b_index, 1);
  EXPECT_DOUBLE_EQ(p1.normal_penalty, 2e6);
  EXPECT_DOUBLE_EQ(p1.tangent_penalty, 1e3);
  EXPECT_DOUBLE_EQ(p1.shrink_factor, 0.1);
  EXPECT_DOUBLE_EQ(p1.reach_alpha, 1.6);
  EXPECT_DOUBLE_EQ(p1.reference_gap, 0.01);
  const FrictionConfig& nh = p1.friction;
  EXPECT_EQ(nh.law, "norton_hoff");
  EXPECT_EQ(nh.parameters.numbers.count("mu"), 0u);  // another law starts from its own defaults
  EXPECT_DOUBLE_EQ(nh.parameters.number("mu_static"), 0.3);
  EXPECT_DOUBLE_EQ(nh.parameters.number("mu_dynamic"), 0.1);
  EXPECT_DOUBLE_EQ(nh.parameters.number("velocity_scale"), 2.0);
  EXPECT_DOUBLE_EQ(nh.parameters.number("exponent"), 0.5);
  EXPECT_DOUBLE_EQ(nh.parameters.number("velocity_regularisation"), 1e-4);
  EXPECT_DOUBLE_EQ(nh.parameters.number("density_sensitivity"), 0.5);
  EXPECT_DOUBLE_EQ(nh.parameters.number("reference_relative_density"), 0.6);

  const ContactPairConfig& p2 = c.contacts[2];  // self-contact
  EXPECT_EQ(p2.a, "billet");
  EXPECT_EQ(p2.b, "billet");
  EXPECT_EQ(p2.a_index, 1);
  EXPECT_EQ(p2.b_index, 1);
  EXPECT_DOUBLE_EQ(p2.normal_penalty, 2e6);
  EXPECT_DOUBLE_EQ(p2.tangent_penalty, 500.0);
  EXPECT_DOUBLE_EQ(p2.shrink_factor, 0.1);
  EXPECT_DOUBLE_EQ(p2.reach_alpha, 1.4);
  EXPECT_DOUBLE_EQ(p2.reference_gap, 0.0);
  EXPECT_EQ(p2.friction.law, "frictionless");
  EXPECT_TRUE(p2.friction.parameters.numbers.empty());

  // The floor is in no pair: accepted, with a warning.
  ASSERT_EQ(c.warnings.size(), 1u);
  EXPECT_EQ(c.warnings[0], "tools[1]: tool 'floor' is in no contact pair, so nothing touches it");

  // The resolved case spells out every pair option and parses back to the same case.
  const json& r = resolved_case(c);
  EXPECT_EQ(r["tools"][1]["motion"], json({{"type", "fixed"}}));
  EXPECT_EQ(r["tools"][1]["closed"], false);
  EXPECT_EQ(r["tools"][0]["closed"], true);
  EXPECT_EQ(r["contact"]["pairs"][0]["bodies"], json({"block", "punch"}));
  EXPECT_DOUBLE_EQ(r["contact"]["pairs"][2]["normal_penalty"].get<double>(), 2e6);
  EXPECT_DOUBLE_EQ(r["contact"]["pairs"][1]["shrink_factor"].get<double>(), 0.1);
  EXPECT_EQ(r["contact"]["pairs"][0]["friction"], json({{"law", "coulomb"}, {"mu", 0.3}}));
  EXPECT_EQ(r["contact"]["pairs"][2]["friction"], json({{"law", "frictionless"}}));
  EXPECT_DOUBLE_EQ(r["contact"]["pairs"][1]["friction"]["velocity_scale"].get<double>(), 2.0);
  const CaseConfig again = parse_case(r);
  EXPECT_EQ(resolved_case(again), r);
  ASSERT_EQ(again.contacts.size(), 3u);
  EXPECT_EQ(again.contacts[0].friction.law, "coulomb");
  EXPECT_DOUBLE_EQ(again.contacts[0].friction.parameters.number("mu"), 0.3);
  EXPECT_EQ(again.contacts[1].friction.law, "norton_hoff");
  EXPECT_DOUBLE_EQ(again.contacts[1].friction.parameters.number("reference_relative_density"), 0.6);
  EXPECT_EQ(again.contacts[2].a_index, 1);
  EXPECT_EQ(again.tools[0].rotation.values, punch.rotation.values);
}

TEST(CaseParser, PairsInheritTheContactDefaults) {
  json j = with_tools();
  j["contact"] = json::parse(R"({
    "defaults": {"friction": {"law": "norton_hoff", "mu_static": 0.4, "mu_dynamic": 0.2,
                              "exponent": 0.2}},
    "pairs": [{"bodies": ["block", "floor"]},
              {"bodies": ["block", "punch"], "friction": {"exponent": 0.7}},
              {"bodies": ["block", "block"], "friction": {"law": "coulomb", "mu": 0.1}}]})");
  const CaseConfig c = parse_case(j);
  ASSERT_EQ(c.contacts.size(), 3u);
  EXPECT_EQ(c.contacts[0].b_index, 2);  // floor is tools[1]: entity 1 + 1
  EXPECT_EQ(c.contacts[0].friction.law, "norton_hoff");
  EXPECT_DOUBLE_EQ(c.contacts[0].friction.parameters.number("mu_static"), 0.4);
  EXPECT_DOUBLE_EQ(c.contacts[0].friction.parameters.number("exponent"), 0.2);
  EXPECT_DOUBLE_EQ(c.contacts[0].friction.parameters.number("velocity_scale"), 1.0);
  EXPECT_DOUBLE_EQ(c.contacts[1].friction.parameters.number("mu_dynamic"), 0.2);
  EXPECT_DOUBLE_EQ(c.contacts[1].friction.parameters.number("exponent"), 0.7);
  EXPECT_EQ(c.contacts[1].b_index, 1);
  EXPECT_EQ(c.contacts[2].friction.law, "coulomb");
  EXPECT_DOUBLE_EQ(c.contacts[2].friction.parameters.number("mu"), 0.1);
  EXPECT_EQ(c.contacts[2].friction.parameters.numbers.count("mu_static"), 0u);
  EXPECT_TRUE(c.warnings.empty());  // both tools are used, the floor faces the block correctly
  EXPECT_EQ(resolved_case(parse_case(resolved_case(c))), resolved_case(c));
}

TEST(CaseParser, OpenToolDrawnTheWrongWayRoundGivesAWarning) {
  json j = with_tools();
  j["tools"][1]["outline"] = json::parse("[[-5, 0], [25, 0]]");  // material above: in the block
  j["contact"] = json::parse(R"({"pairs": [{"bodies": ["block", "floor"]},
                                           {"bodies": ["block", "punch"]}]})");
  const CaseConfig c = parse_case(j);
  ASSERT_EQ(c.warnings.size(), 1u);
  EXPECT_EQ(c.warnings[0].rfind("tools[1].outline: body 'block' lies on the tool's material side", 0),
            0u)
      << c.warnings[0];

  // A die drawn around the block with its material outside: no warning.
  j["tools"][1]["outline"] = json::parse("[[21, 12], [21, -1], [-1, -1], [-1, 12]]");
  EXPECT_TRUE(parse_case(j).warnings.empty());
  // The same die drawn the other way has the block inside its material.
  j["tools"][1]["outline"] = json::parse("[[-1, 12], [-1, -1], [21, -1], [21, 12]]");
  EXPECT_EQ(parse_case(j).warnings.size(), 1u);
}

// ------------------------------------------------------------------ rejected cases

struct BadCase {
  const char* name;
  std::function<void(json&)> edit;
  std::string message_start;  // the message must start with this (path + text)
};

TEST(CaseParser, RejectsBadInputWithThePathInTheMessage) {
  const std::vector<BadCase> cases = {
      {"negative E", [](json& j) { j["materials"]["steel"]["E"] = -3; },
       "materials.steel.E: must be > 0, got -3"},
      {"nu at the limit", [](json& j) { j["materials"]["steel"]["nu"] = 0.5; },
       "materials.steel.nu: must be in (-1, 0.5), got 0.5"},
      {"zero density", [](json& j) { j["materials"]["steel"]["density"] = 0; },
       "materials.steel.density: must be > 0, got 0"},
      {"unknown key with suggestion", [](json& j) { j["time"]["dtt"] = 0.1; },
       "time: unknown key 'dtt' (did you mean 'dt'?)"},
      {"unknown top-level key", [](json& j) { j["tittle"] = "x"; },
       "(top level): unknown key 'tittle' (did you mean 'title'?)"},
      {"unknown key without suggestion",
       [](json& j) { j["bodies"][0]["geometry"]["colour"] = "red"; },
       "bodies[0].geometry: unknown key 'colour'"},
      {"unknown key in linear_elastic", [](json& j) { j["materials"]["steel"]["yield"] = 250; },
       "materials.steel: unknown key 'yield'"},
      {"wrong type", [](json& j) { j["time"]["dt"] = "0.1"; },
       "time.dt: expected a number, got string"},
      {"wrong section type", [](json& j) { j["newton"] = 3; },
       "newton: expected an object, got number"},
      {"non-integer", [](json& j) { j["newton"]["max_iterations"] = 2.5; },
       "newton.max_iterations: expected an integer, got 2.5"},
      {"bad enum value", [](json& j) { j["time"]["scheme"] = "newmak"; },
       "time.scheme: must be one of quasi_static, newmark, bossak; got 'newmak' (did you mean "
       "'newmark'?)"},
      {"bad analysis type", [](json& j) { j["analysis"] = {{"type", "3d"}}; },
       "analysis.type: must be one of plane_strain, axisymmetric; got '3d'"},
      {"bad units", [](json& j) { j["units"] = "m-kg-s"; }, "units: must be one of mm-N-s-MPa"},
      {"missing dt", [](json& j) { j["time"].erase("dt"); }, "time.dt: required value is missing"},
      {"misspelled required key", [](json& j) { j["time"]["end_tme"] = j["time"]["end_time"]; j["time"].erase("end_time"); },
       "time.end_time: required value is missing (is 'end_tme' a misspelling?)"},
      {"missing time", [](json& j) { j.erase("time"); }, "time: required value is missing"},
      {"end before dt", [](json& j) { j["time"]["end_time"] = 0.05; },
       "time.end_time: must be >= time.dt (0.1), got 0.05"},
      {"bossak alpha", [](json& j) { j["time"]["bossak"] = {{"alpha", -0.5}}; },
       "time.bossak.alpha: must be in [-1/3, 0], got -0.5"},
      {"negative rayleigh", [](json& j) { j["time"]["rayleigh"] = {{"mass", -1}}; },
       "time.rayleigh.mass: must be >= 0, got -1"},
      {"remesh alpha too small", [](json& j) { j["remeshing"] = {{"alpha", 0.5}}; },
       "remeshing.alpha: must be > 0.5, got 0.5"},
      {"negative merge distance", [](json& j) { j["remeshing"] = {{"merge_distance", -0.1}}; },
       "remeshing.merge_distance: must be >= 0, got -0.1"},
      {"merge distance of a lattice",
       [](json& j) { j["remeshing"] = {{"merge_distance", 0.6}}; },
       "remeshing.merge_distance: 0.6 would merge particles of an undistorted lattice"},
      {"merging without remeshing",
       [](json& j) { j["remeshing"] = {{"merge_distance", 0.1}, {"every", 0}}; },
       "remeshing.merge_distance: needs remeshing (every > 0)"},
      {"negative tool overlap depth",
       [](json& j) { j["remeshing"] = {{"tool_overlap_depth", -0.01}}; },
       "remeshing.tool_overlap_depth: must be >= 0, got -0.01"},
      {"tool overlap depth too large",
       [](json& j) { j["remeshing"] = {{"tool_overlap_depth", 5}}; },
       "remeshing.tool_overlap_depth: 5 would keep triangles that a tool passes through"},
      {"negative accept residual",
       [](json& j) { j["newton"] = {{"accept_residual", -1e-4}}; },
       "newton.accept_residual: must be >= 0, got -0.0001"},
      {"accept residual below the tolerance",
       [](json& j) { j["newton"] = {{"accept_residual", 1e-9}}; },
       "newton.accept_residual: must be 0 (off) or >= residual_tolerance (1e-08), got 1e-09"},
      {"accept residual of one",
       [](json& j) { j["newton"] = {{"accept_residual", 1}}; },
       "newton.accept_residual: must be < 1 (a relative residual), got 1"},
      {"no materials", [](json& j) { j["materials"] = json::object(); },
       "materials: define at least one material"},
      {"unknown material type", [](json& j) { j["materials"]["steel"]["type"] = "drucker_prager"; },
       "materials.steel.type: unknown material type 'drucker_prager'"},
      {"no bodies", [](json& j) { j["bodies"] = json::array(); }, "bodies: needs at least one entry"},
      {"undefined material", [](json& j) { j["bodies"][0]["material"] = "stel"; },
       "bodies[0].material: no material named 'stel' (defined: steel)"},
      {"duplicate body", [](json& j) { j["bodies"].push_back(j["bodies"][0]); },
       "bodies[1].name: duplicate body name 'block' (also bodies[0])"},
      {"no geometry", [](json& j) { j["bodies"][0].erase("geometry"); },
       "bodies[0].geometry: required value is missing"},
      {"two geometries",
       [](json& j) { j["bodies"][0]["geometry"]["polygon"] = {{0, 0}, {1, 0}, {0, 1}}; },
       "bodies[0].geometry: give exactly one of 'polygon', 'rectangle' or 'msh'"},
      {"missing spacing", [](json& j) { j["bodies"][0]["geometry"].erase("spacing"); },
       "bodies[0].geometry.spacing: required value is missing"},
      {"negative spacing", [](json& j) { j["bodies"][0]["geometry"]["spacing"] = -1; },
       "bodies[0].geometry.spacing: must be > 0, got -1"},
      {"short polygon",
       [](json& j) {
         j["bodies"][0]["geometry"].erase("rectangle");
         j["bodies"][0]["geometry"]["polygon"] = {{0, 0}, {1, 0}};
       },
       "bodies[0].geometry.polygon: a polygon needs at least 3 points, got 2"},
      {"bad point",
       [](json& j) {
         j["bodies"][0]["geometry"].erase("rectangle");
         j["bodies"][0]["geometry"]["polygon"] = {{0, 0}, {1, 0, 3}, {0, 1}};
       },
       "bodies[0].geometry.polygon[1]: expected an array of 2 numbers [x, y], got 3"},
      {"inverted rectangle", [](json& j) { j["bodies"][0]["geometry"]["rectangle"] = {5, 0, 1, 1}; },
       "bodies[0].geometry.rectangle: needs xmin < xmax and ymin < ymax"},
      {"unknown fill", [](json& j) { j["bodies"][0]["geometry"]["fill"] = "hexagonal"; },
       "bodies[0].geometry.fill: must be one of regular, triangular, jittered; got 'hexagonal'"},
      {"jitter too large", [](json& j) { j["bodies"][0]["geometry"]["jitter"] = 0.5; },
       "bodies[0].geometry.jitter: must be in [0, 0.5), got 0.5"},
      {"missing msh file",
       [](json& j) {
         j["bodies"][0]["geometry"].erase("rectangle");
         j["bodies"][0]["geometry"]["msh"] = "/nonexistent/dir/part.msh";
       },
       "bodies[0].geometry.msh: file not found: '/nonexistent/dir/part.msh'"},
      {"empty selection",
       [](json& j) { j["boundary_conditions"] = {{{"select", json::object()}}}; },
       "boundary_conditions[0].select: select nothing"},
      {"nearest with box",
       [](json& j) {
         j["boundary_conditions"] = {{{"select", {{"nearest", {0, 0}}, {"box", {0, 0, 1, 1}}}}}};
       },
       "boundary_conditions[0].select: 'nearest' cannot be combined with box, segment or circle"},
      {"selection arity",
       [](json& j) { j["boundary_conditions"] = {{{"select", {{"box", {0, 0, 1}}}}}}; },
       "boundary_conditions[0].select.box: expected an array of 4 numbers [xmin, ymin, xmax, ymax], got 3"},
      {"undefined body in selection",
       [](json& j) {
         j["loads"] = json::parse(R"([{"select": {"body": "blok"}, "value": 1}])");
       },
       "loads[0].select.body: no body named 'blok' (defined: block)"},
      {"value arity",
       [](json& j) {
         j["boundary_conditions"] = json::parse(
             R"([{"select": {"body": "block"}, "type": "displacement", "value": [1]}])");
       },
       "boundary_conditions[0].value: expected 2 values (one per prescribed component), got 1"},
      {"single number for two components",
       [](json& j) {
         j["boundary_conditions"] = json::parse(
             R"([{"select": {"body": "block"}, "type": "velocity", "value": 1}])");
       },
       "boundary_conditions[0].value: expected 2 values (one per prescribed component), got a "
       "single number"},
      {"fixed with value",
       [](json& j) {
         j["boundary_conditions"] = json::parse(R"([{"select": {"body": "block"}, "value": [0, 0]}])");
       },
       "boundary_conditions[0].value: type 'fixed' takes no value"},
      {"displacement without value",
       [](json& j) {
         j["boundary_conditions"] =
             json::parse(R"([{"select": {"body": "block"}, "type": "displacement"}])");
       },
       "boundary_conditions[0]: type 'displacement' needs exactly one of 'value' or 'table'"},
      {"bad component",
       [](json& j) {
         j["boundary_conditions"] =
             json::parse(R"([{"select": {"body": "block"}, "components": ["z"]}])");
       },
       "boundary_conditions[0].components[0]: must be \"x\" or \"y\", got 'z'"},
      {"table columns",
       [](json& j) {
         j["boundary_conditions"] = json::parse(R"([{"select": {"body": "block"},
             "type": "displacement", "table": [[0, 0, 0], [1, 0.1]]}])");
       },
       "boundary_conditions[0].table[1]: expected 3 numbers [t, vx, vy], got 2"},
      {"non-increasing table",
       [](json& j) {
         j["loads"] = json::parse(R"([{"select": {"body": "block"}, "value": 1,
             "ramp": [[0, 0], [1, 1], [1, 2]]}])");
       },
       "loads[0].ramp[2]: time must increase from row to row: t = 1 follows t = 1"},
      {"rotation with velocity",
       [](json& j) {
         j["boundary_conditions"] = json::parse(R"([{"select": {"body": "block"},
             "type": "velocity", "rotation": {"center": [0, 0], "angle": 1}}])");
       },
       "boundary_conditions[0].rotation: only allowed with type 'displacement'"},
      {"rotation without center",
       [](json& j) {
         j["boundary_conditions"] = json::parse(R"([{"select": {"body": "block"},
             "type": "displacement", "rotation": {"angle": 1}}])");
       },
       "boundary_conditions[0].rotation.center: required value is missing"},
      {"traction arity",
       [](json& j) {
         j["loads"] = json::parse(R"([{"type": "traction", "select": {"body": "block"}, "value": 1}])");
       },
       "loads[0].value: expected an array of 2 numbers [x, y] for traction, got number"},
      {"pressure as array",
       [](json& j) { j["loads"] = json::parse(R"([{"select": {"body": "block"}, "value": [1]}])"); },
       "loads[0].value: expected a number, got array"},
      {"load type",
       [](json& j) {
         j["loads"] = json::parse(R"([{"type": "presure", "select": {"body": "block"}, "value": 1}])");
       },
       "loads[0].type: must be one of pressure, traction, point_force; got 'presure' (did you mean "
       "'pressure'?)"},
      {"angular velocity without centre",
       [](json& j) {
         j["initial_conditions"] =
             json::parse(R"([{"select": {"body": "block"}, "angular_velocity": 1}])");
       },
       "initial_conditions[0].rotation_center: required with 'angular_velocity'"},
      {"empty initial condition",
       [](json& j) { j["initial_conditions"] = json::parse(R"([{"select": {"body": "block"}}])"); },
       "initial_conditions[0]: sets nothing"},
      {"output every zero", [](json& j) { j["output"] = {{"every", 0}}; },
       "output.every: must be >= 1, got 0"},
      {"png wrong type", [](json& j) { j["output"] = {{"png", "yes"}}; },
       "output.png: expected true, false or an object of png options, got string"},
      {"png range", [](json& j) { j["output"] = {{"png", {{"range", {5, 1}}}}}; },
       "output.png.range: needs lo < hi"},
      {"probe quantity",
       [](json& j) {
         j["output"] = json::parse(
             R"({"probes": [{"name": "p", "quantity": "uz", "select": {"nearest": [0, 0]}}]})");
       },
       "output.probes[0].quantity: must be one of ux, uy"},
      {"duplicate probe",
       [](json& j) {
         j["output"] = json::parse(R"({"probes": [
             {"name": "p", "quantity": "ux", "select": {"nearest": [0, 0]}},
             {"name": "p", "quantity": "uy", "select": {"nearest": [0, 0]}}]})");
       },
       "output.probes[1].name: duplicate probe name 'p'"},
  };
  for (const BadCase& bc : cases) {
    SCOPED_TRACE(bc.name);
    json j = minimal();
    bc.edit(j);
    const std::string& expected = bc.message_start;
    const std::string msg = error_of(j);
    EXPECT_EQ(msg.rfind(expected, 0), 0u) << "message: " << msg << "\nexpected start: " << expected;
  }
}

TEST(CaseParser, RejectsBadToolsAndContactWithThePathInTheMessage) {
  auto pairs = [](const char* text) {
    return [p = std::string(text)](json& j) { j["contact"] = {{"pairs", json::parse(p)}}; };
  };
  const std::vector<BadCase> cases = {
      {"unknown pair name with suggestion", pairs(R"([{"bodies": ["block", "pnch"]}])"),
       "contact.pairs[0].bodies[1]: no body or tool named 'pnch' (bodies: block; tools: punch, "
       "floor) (did you mean 'punch'?)"},
      {"tool-tool pair", pairs(R"([{"bodies": ["punch", "floor"]}])"),
       "contact.pairs[0].bodies: 'punch' and 'floor' are both tools; two rigid tools cannot form "
       "a contact pair"},
      {"tool self-contact", pairs(R"([{"bodies": ["floor", "floor"]}])"),
       "contact.pairs[0].bodies: tool 'floor' cannot be in contact with itself"},
      {"duplicate pair", pairs(R"([{"bodies": ["block", "punch"]}, {"bodies": ["punch", "block"]}])"),
       "contact.pairs[1].bodies: the pair (block, punch) is already defined in contact.pairs[0]"},
      {"duplicate self-contact", pairs(R"([{"bodies": ["block", "block"]}, {"bodies": ["block", "block"]}])"),
       "contact.pairs[1].bodies: the pair (block, block) is already defined in contact.pairs[0]"},
      {"pair of one name", pairs(R"([{"bodies": ["block"]}])"),
       "contact.pairs[0].bodies: expected two names [a, b]"},
      {"pair without bodies", pairs(R"([{"normal_penalty": 1}])"),
       "contact.pairs[0].bodies: required value is missing"},
      {"clockwise closed tool",
       [](json& j) { j["tools"][0]["outline"] = json::parse("[[2, 10.5], [2, 15], [18, 15], [18, 10.5]]"); },
       "tools[0].outline: closed outline is clockwise; list the vertices counter-clockwise (tool "
       "material on the left)"},
      {"self-intersecting closed tool",
       [](json& j) { j["tools"][0]["outline"] = json::parse("[[0, 20], [10, 30], [10, 20], [0, 30]]"); },
       "tools[0].outline: closed outline intersects itself: edge 0-1 meets edge 2-3"},
      {"closed tool touching itself",
       [](json& j) {
         j["tools"][0]["outline"] = json::parse("[[0, 20], [10, 20], [10, 30], [5, 20], [0, 30]]");
       },
       "tools[0].outline: closed outline intersects itself: edge 0-1 meets edge 2-3"},
      {"closed tool folding back",
       [](json& j) { j["tools"][0]["outline"] = json::parse("[[0, 20], [10, 20], [5, 20]]"); },
       "tools[0].outline: closed outline intersects itself: edge 1-2 folds back onto edge 0-1"},
      {"closed tool of two points",
       [](json& j) { j["tools"][0]["outline"] = json::parse("[[0, 20], [10, 20]]"); },
       "tools[0].outline: a closed outline needs at least 3 points, got 2 (set \"closed\": false "
       "for a single segment)"},
      {"open tool of one point", [](json& j) { j["tools"][1]["outline"] = json::parse("[[0, 0]]"); },
       "tools[1].outline: an open outline needs at least 2 points, got 1"},
      {"repeated first point",
       [](json& j) { j["tools"][0]["outline"].push_back(j["tools"][0]["outline"][0]); },
       "tools[0].outline[4]: repeats the first point; a closed outline is closed implicitly"},
      {"zero-length edge",
       [](json& j) { j["tools"][1]["outline"] = json::parse("[[25, 0], [25, 0], [-5, 0]]"); },
       "tools[1].outline[1]: same point as outline[0] (zero-length edge)"},
      {"missing tool spacing", [](json& j) { j["tools"][1].erase("spacing"); },
       "tools[1].spacing: required value is missing"},
      {"zero tool spacing", [](json& j) { j["tools"][1]["spacing"] = 0; },
       "tools[1].spacing: must be > 0, got 0"},
      {"bad friction law", pairs(R"([{"bodies": ["block", "punch"], "friction": {"law": "colomb"}}])"),
       "contact.pairs[0].friction.law: must be one of frictionless, coulomb, norton_hoff; got "
       "'colomb' (did you mean 'coulomb'?)"},
      {"coulomb with negative mu",
       pairs(R"([{"bodies": ["block", "punch"], "friction": {"law": "coulomb", "mu": -0.1}}])"),
       "contact.pairs[0].friction.mu: must be >= 0, got -0.1"},
      {"coulomb without mu",
       pairs(R"([{"bodies": ["block", "punch"], "friction": {"law": "coulomb"}}])"),
       "contact.pairs[0].friction.mu: required value is missing"},
      {"norton_hoff exponent 2",
       pairs(R"([{"bodies": ["block", "punch"], "friction": {"law": "norton_hoff",
                 "mu_static": 0.2, "mu_dynamic": 0.1, "exponent": 2}}])"),
       "contact.pairs[0].friction.exponent: must be in [0, 1], got 2"},
      {"norton_hoff zero velocity scale",
       pairs(R"([{"bodies": ["block", "punch"], "friction": {"law": "norton_hoff",
                 "mu_static": 0.2, "mu_dynamic": 0.1, "velocity_scale": 0}}])"),
       "contact.pairs[0].friction.velocity_scale: must be > 0, got 0"},
      {"key of another law",
       pairs(R"([{"bodies": ["block", "punch"], "friction": {"law": "norton_hoff", "mu": 0.2}}])"),
       "contact.pairs[0].friction: key 'mu' belongs to law 'coulomb' (the law here is "
       "'norton_hoff')"},
      {"parameter of a frictionless pair",
       [](json& j) { j["contact"] = {{"defaults", {{"friction", {{"mu_static", 0.2}}}}}}; },
       "contact.defaults.friction: key 'mu_static' belongs to law 'norton_hoff' (the law here is "
       "'frictionless')"},
      {"unknown friction key",
       pairs(R"([{"bodies": ["block", "punch"], "friction": {"law": "coulomb", "mu": 0.1, "muu": 0}}])"),
       "contact.pairs[0].friction: unknown key 'muu' (did you mean 'mu'?)"},
      {"shrink_factor 0.7", pairs(R"([{"bodies": ["block", "punch"], "shrink_factor": 0.7}])"),
       "contact.pairs[0].shrink_factor: must be in (0, 0.5], got 0.7"},
      {"reach_alpha 1", [](json& j) { j["contact"] = {{"defaults", {{"reach_alpha", 1}}}}; },
       "contact.defaults.reach_alpha: must be > 1, got 1"},
      {"negative reference gap", pairs(R"([{"bodies": ["block", "punch"], "reference_gap": -1}])"),
       "contact.pairs[0].reference_gap: must be >= 0, got -1"},
      {"zero normal penalty", [](json& j) { j["contact"] = {{"defaults", {{"normal_penalty", 0}}}}; },
       "contact.defaults.normal_penalty: must be > 0, got 0"},
      {"unknown key in defaults",
       [](json& j) { j["contact"] = {{"defaults", {{"normal_penalt", 1e5}}}}; },
       "contact.defaults: unknown key 'normal_penalt' (did you mean 'normal_penalty'?)"},
      {"unknown key in contact", [](json& j) { j["contact"] = {{"pair", json::array()}}; },
       "contact: unknown key 'pair' (did you mean 'pairs'?)"},
      {"tool name clashing with a body", [](json& j) { j["tools"][1]["name"] = "block"; },
       "tools[1].name: 'block' is already the name of bodies[0]; body and tool names must all be "
       "different"},
      {"duplicate tool name", [](json& j) { j["tools"][1]["name"] = "punch"; },
       "tools[1].name: duplicate tool name 'punch' (also tools[0])"},
      {"motion displacement without table", [](json& j) { j["tools"][0]["motion"].erase("table"); },
       "tools[0].motion.table: required for motion type 'displacement' (rows [t, ux, uy])"},
      {"motion velocity without table", [](json& j) { j["tools"][1]["motion"] = {{"type", "velocity"}}; },
       "tools[1].motion.table: required for motion type 'velocity' (rows [t, vx, vy])"},
      {"table with 2 columns",
       [](json& j) { j["tools"][0]["motion"]["table"] = json::parse("[[0, 0], [1, -2]]"); },
       "tools[0].motion.table[0]: expected 3 numbers [t, ux, uy], got 2"},
      {"table time not increasing",
       [](json& j) { j["tools"][0]["motion"]["table"] = json::parse("[[1, 0, 0], [0.5, 0, -2]]"); },
       "tools[0].motion.table[1]: time must increase from row to row: t = 0.5 follows t = 1"},
      {"fixed tool with a table",
       [](json& j) { j["tools"][1]["motion"] = json::parse(R"({"table": [[0, 0, 0]]})"); },
       "tools[1].motion.table: motion type 'fixed' takes no table"},
      {"fixed tool with a rotation",
       [](json& j) {
         j["tools"][1]["motion"] = json::parse(R"({"rotation": {"center": [0, 0], "table": [[0, 0]]}})");
       },
       "tools[1].motion.rotation: a 'fixed' tool does not move"},
      {"bad motion type", [](json& j) { j["tools"][0]["motion"]["type"] = "displacment"; },
       "tools[0].motion.type: must be one of fixed, displacement, velocity; got 'displacment' (did "
       "you mean 'displacement'?)"},
      {"rotation without table",
       [](json& j) { j["tools"][0]["motion"]["rotation"] = {{"center", {10, 12}}}; },
       "tools[0].motion.rotation.table: required value is missing"},
      {"rotation table with 2 columns",
       [](json& j) {
         j["tools"][0]["motion"]["rotation"] =
             json::parse(R"({"center": [10, 12], "table": [[0, 0, 0]]})");
       },
       "tools[0].motion.rotation.table[0]: expected 2 numbers [t, angle], got 3"},
      {"unknown tool key", [](json& j) { j["tools"][0]["outlines"] = json::array(); },
       "tools[0]: unknown key 'outlines' (did you mean 'outline'?)"},
      {"selection of a tool",
       [](json& j) {
         j["boundary_conditions"] = json::parse(R"([{"select": {"body": "punch"}}])");
       },
       "boundary_conditions[0].select.body: no body named 'punch' (defined: block); 'punch' is a "
       "tool, and selections pick particles of bodies only"},
  };
  for (const BadCase& bc : cases) {
    SCOPED_TRACE(bc.name);
    json j = with_tools();
    bc.edit(j);
    const std::string& expected = bc.message_start;
    const std::string msg = error_of(j);
    EXPECT_EQ(msg.rfind(expected, 0), 0u) << "message: " << msg << "\nexpected start: " << expected;
  }
}

// ------------------------------------------------------------------ files

TEST(CaseFile, MissingFileAndInvalidJsonAreInputErrors) {
  EXPECT_THROW(load_case_file("/nonexistent/case.json"), InputError);
  try {
    load_case_file("/nonexistent/case.json");
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/case.json"), std::string::npos);
  }

  const fs::path dir = scratch_dir("invalid");
  write_file(dir / "case.json", "{\n  \"time\": {\"dt\": 0.1,,}\n}\n");
  try {
    load_case_file((dir / "case.json").string());
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("not valid JSON"), std::string::npos) << msg;
    EXPECT_NE(msg.find("line 2"), std::string::npos) << msg;  // nlohmann's position
  }
}

TEST(CaseFile, DuplicateKeysAreRejected) {
  const fs::path dir = scratch_dir("duplicate");
  json j = minimal();
  std::string text = j.dump(2);
  const std::string needle = "\"dt\": 0.1";
  text.replace(text.find(needle), needle.size(), "\"dt\": 0.1, \"dt\": 0.2");
  write_file(dir / "case.json", text);
  try {
    load_case_file((dir / "case.json").string());
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("time.dt: duplicate key 'dt'"), std::string::npos)
        << e.what();
  }
}

TEST(CaseFile, RelativeMshPathIsResolvedAgainstTheCaseFolderAndCommentsAreAllowed) {
  const fs::path dir = scratch_dir("msh");
  fs::create_directories(dir / "meshes");
  write_file(dir / "meshes" / "part.msh", "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n");
  write_file(dir / "case.json", R"({
    // a comment
    "time": {"dt": 0.1, "end_time": 1.0},
    "materials": {"steel": {"E": 210000, "nu": 0.3, "density": 7.85}},
    "bodies": [{"name": "part", "material": "steel", "geometry": {"msh": "meshes/part.msh"}}]
  })");
  const CaseConfig c = load_case_file((dir / "case.json").string());
  EXPECT_EQ(fs::path(c.bodies[0].geometry.msh_file), (dir / "meshes" / "part.msh").lexically_normal());
  EXPECT_DOUBLE_EQ(c.bodies[0].geometry.spacing, 0.0);
  EXPECT_FALSE(resolved_case(c)["bodies"][0]["geometry"].contains("spacing"));
  fs::remove_all(dir);
}

// ------------------------------------------------------------------ graded spacing (spacing_field)

TEST(CaseParser, SpacingFieldPointAndSegment) {
  json j = minimal();
  json& g = j["bodies"][0]["geometry"];
  g.erase("spacing");
  g["spacing_field"] = json::parse(R"({"point": [10, 0], "min": 0.25, "growth": 0.2, "max": 2})");
  CaseConfig c = parse_case(j);
  const GeometryConfig& geo = c.bodies[0].geometry;
  ASSERT_TRUE(geo.spacing_field.has_value());
  const SpacingField& f = *geo.spacing_field;
  EXPECT_FALSE(f.segment);
  EXPECT_EQ(f.a, Vec2(10, 0));
  EXPECT_EQ(f.b, Vec2(10, 0));
  EXPECT_DOUBLE_EQ(f.min, 0.25);
  EXPECT_DOUBLE_EQ(f.growth, 0.2);
  EXPECT_DOUBLE_EQ(f.max, 2.0);
  EXPECT_DOUBLE_EQ(geo.spacing, 2.0);  // "spacing" defaults to the field's max
  EXPECT_TRUE(geo.boundary_nodes);
  // s(x) = min(max, min + growth * distance)
  EXPECT_DOUBLE_EQ(f.at(Vec2(10, 0)), 0.25);
  EXPECT_DOUBLE_EQ(f.at(Vec2(13, 4)), 0.25 + 0.2 * 5);
  EXPECT_DOUBLE_EQ(f.at(Vec2(30, 0)), 2.0);
  EXPECT_TRUE(c.warnings.empty());
  const json& r = resolved_case(c)["bodies"][0]["geometry"];
  EXPECT_DOUBLE_EQ(r["spacing"].get<double>(), 2.0);
  EXPECT_EQ(r["spacing_field"]["point"], json({10.0, 0.0}));
  EXPECT_FALSE(r.contains("fill"));  // the lattice options do not apply
  EXPECT_EQ(resolved_case(parse_case(resolved_case(c))), resolved_case(c));

  // A segment source, an explicit nominal spacing, and a quick growth (accepted with a warning).
  g["spacing_field"] =
      json::parse(R"({"segment": [0, 10, 8, 10], "min": 0.5, "growth": 0.5, "max": 4})");
  g["spacing"] = 1.5;
  c = parse_case(j);
  const SpacingField& s = *c.bodies[0].geometry.spacing_field;
  EXPECT_TRUE(s.segment);
  EXPECT_EQ(s.a, Vec2(0, 10));
  EXPECT_EQ(s.b, Vec2(8, 10));
  EXPECT_DOUBLE_EQ(c.bodies[0].geometry.spacing, 1.5);
  EXPECT_DOUBLE_EQ(s.at(Vec2(4, 9)), 0.5 + 0.5 * 1);    // distance to the segment's interior
  EXPECT_DOUBLE_EQ(s.at(Vec2(11, 14)), 0.5 + 0.5 * 5);  // distance to its end (8, 10)
  ASSERT_EQ(c.warnings.size(), 1u);
  EXPECT_EQ(c.warnings[0].rfind("bodies[0].geometry.spacing_field.growth: 0.5 > 0.3", 0), 0u)
      << c.warnings[0];
  EXPECT_EQ(resolved_case(parse_case(resolved_case(c))), resolved_case(c));

  // Several segments (both sides of a punch): the distance is to the nearest one.
  g["spacing_field"] = json::parse(
      R"({"segments": [[2, 0, 2, 10], [-2, 0, -2, 10]], "min": 0.4, "growth": 0.1, "max": 3})");
  c = parse_case(j);
  const SpacingField& m = *c.bodies[0].geometry.spacing_field;
  EXPECT_TRUE(m.segment);
  ASSERT_EQ(m.more.size(), 1u);
  EXPECT_DOUBLE_EQ(m.at(Vec2(5, 4)), 0.4 + 0.1 * 3);    // nearest: the first segment
  EXPECT_DOUBLE_EQ(m.at(Vec2(-6, 4)), 0.4 + 0.1 * 4);   // nearest: the second one
  EXPECT_DOUBLE_EQ(m.at(Vec2(0, 4)), 0.4 + 0.1 * 2);    // halfway between them
  EXPECT_EQ(resolved_case(c)["bodies"][0]["geometry"]["spacing_field"]["segments"],
            json::parse("[[2, 0, 2, 10], [-2, 0, -2, 10]]"));
  EXPECT_EQ(resolved_case(parse_case(resolved_case(c))), resolved_case(c));
}

TEST(CaseParser, RejectsBadSpacingFieldWithThePathInTheMessage) {
  auto field = [](const char* text) {
    return [text](json& j) {
      j["bodies"][0]["geometry"].erase("spacing");
      j["bodies"][0]["geometry"]["spacing_field"] = json::parse(text);
    };
  };
  const std::string p = "bodies[0].geometry.spacing_field";
  const std::vector<BadCase> cases = {
      {"no source", field(R"({"min": 0.2, "growth": 0.1, "max": 1})"),
       p + ": give exactly one of 'point', 'segment' or 'segments'"},
      {"two sources",
       field(R"({"point": [0, 0], "segment": [0, 0, 1, 0], "min": 0.2, "growth": 0.1, "max": 1})"),
       p + ": give exactly one of 'point', 'segment' or 'segments'"},
      {"empty segments", field(R"({"segments": [], "min": 0.2, "growth": 0.1, "max": 1})"),
       p + ".segments: must be a non-empty list of segments [x0, y0, x1, y1]"},
      {"zero-length second segment",
       field(R"({"segments": [[0, 0, 1, 0], [2, 2, 2, 2]], "min": 0.2, "growth": 0.1, "max": 1})"),
       p + ".segments[1]: has zero length"},
      {"short second segment",
       field(R"({"segments": [[0, 0, 1, 0], [2, 2, 3]], "min": 0.2, "growth": 0.1, "max": 1})"),
       p + ".segments[1]: expected"},
      {"zero-length segment",
       field(R"({"segment": [1, 1, 1, 1], "min": 0.2, "growth": 0.1, "max": 1})"),
       p + ".segment: has zero length"},
      {"short segment", field(R"({"segment": [1, 1, 1], "min": 0.2, "growth": 0.1, "max": 1})"),
       p + ".segment: expected"},
      {"missing min", field(R"({"point": [0, 0], "growth": 0.1, "max": 1})"),
       p + ".min: required value is missing"},
      {"zero min", field(R"({"point": [0, 0], "min": 0, "growth": 0.1, "max": 1})"),
       p + ".min: must be > 0, got 0"},
      {"negative growth", field(R"({"point": [0, 0], "min": 0.2, "growth": -0.1, "max": 1})"),
       p + ".growth: must be in [0, 1], got -0.1"},
      {"growth too large", field(R"({"point": [0, 0], "min": 0.2, "growth": 1.5, "max": 1})"),
       p + ".growth: must be in [0, 1], got 1.5"},
      {"max below min", field(R"({"point": [0, 0], "min": 0.2, "growth": 0.1, "max": 0.1})"),
       p + ".max: must be >= " + p + ".min (0.2), got 0.1"},
      {"unknown key", field(R"({"point": [0, 0], "min": 0.2, "growth": 0.1, "max": 1, "rate": 2})"),
       p + ": unknown key 'rate'"},
      {"not an object", [](json& j) { j["bodies"][0]["geometry"]["spacing_field"] = 0.5; },
       p + ": expected an object"},
      {"with a lattice fill",
       [&](json& j) {
         field(R"({"point": [0, 0], "min": 0.2, "growth": 0.1, "max": 1})")(j);
         j["bodies"][0]["geometry"]["fill"] = "triangular";
       },
       "bodies[0].geometry.fill: not used with 'spacing_field'"},
      {"without boundary nodes",
       [&](json& j) {
         field(R"({"point": [0, 0], "min": 0.2, "growth": 0.1, "max": 1})")(j);
         j["bodies"][0]["geometry"]["boundary_nodes"] = false;
       },
       "bodies[0].geometry.boundary_nodes: must be true with 'spacing_field'"},
      {"bad explicit spacing",
       [&](json& j) {
         field(R"({"point": [0, 0], "min": 0.2, "growth": 0.1, "max": 1})")(j);
         j["bodies"][0]["geometry"]["spacing"] = -1;
       },
       "bodies[0].geometry.spacing: must be > 0, got -1"},
  };
  for (const BadCase& bc : cases) {
    SCOPED_TRACE(bc.name);
    json j = minimal();
    bc.edit(j);
    const std::string msg = error_of(j);
    EXPECT_EQ(msg.rfind(bc.message_start, 0), 0u)
        << "message: " << msg << "\nexpected start: " << bc.message_start;
  }
}

TEST(CaseFile, SpacingFieldCannotBeCombinedWithMsh) {
  const fs::path dir = scratch_dir("msh_field");
  write_file(dir / "part.msh", "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n");
  write_file(dir / "case.json", R"({
    "time": {"dt": 0.1, "end_time": 1.0},
    "materials": {"steel": {"E": 210000, "nu": 0.3, "density": 7.85}},
    "bodies": [{"name": "part", "material": "steel",
                "geometry": {"msh": "part.msh",
                             "spacing_field": {"point": [0, 0], "min": 1, "growth": 0, "max": 1}}}]
  })");
  try {
    load_case_file((dir / "case.json").string());
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(
                  "bodies[0].geometry.spacing_field: cannot be combined with 'msh'", 0),
              0u)
        << e.what();
  }
  fs::remove_all(dir);
}

TEST(CaseFile, UnknownPngFieldIsAnErrorNamingItsPath) {
  json j = minimal();
  j["output"] = json::parse(R"({"png": {"field": "displacement"}})");
  const std::string msg = error_of(j);
  EXPECT_NE(msg.find("output.png.field"), std::string::npos) << msg;
  EXPECT_NE(msg.find("displacement"), std::string::npos) << msg;
  j["output"]["png"]["field"] = "contact_pressure";
  EXPECT_EQ(error_of(j), "<no error>");
}

TEST(CaseFile, NewtonLineSearchIsOptInAndTypeChecked) {
  json j = minimal();
  EXPECT_FALSE(parse_case(j).newton.line_search);
  j["newton"] = json::parse(R"({"line_search": true})");
  EXPECT_TRUE(parse_case(j).newton.line_search);
  j["newton"]["line_search"] = "yes";
  const std::string msg = error_of(j);
  EXPECT_NE(msg.find("newton.line_search"), std::string::npos) << msg;
}

// time.dt as a table of stages [[t_start, dt], ...] (Cuadro 4.9 gives the industrial part three
// stages with their own steps): the nominal step per time, and the input errors.
TEST(CaseFile, TimeStepStages) {
  json j = minimal();
  j["time"]["dt"] = json::parse("[[0, 0.1], [0.3, 0.05], [0.6, 0.2]]");
  const CaseConfig c = parse_case(j);
  EXPECT_EQ(c.time.dt, 0.1);
  ASSERT_EQ(c.time.dt_stages.size(), 3u);
  EXPECT_EQ(c.time.dt_at(0.0), 0.1);
  EXPECT_EQ(c.time.dt_at(0.2999999999999), 0.05);  // the start is reached to round-off
  EXPECT_EQ(c.time.dt_at(0.45), 0.05);
  EXPECT_EQ(c.time.dt_at(0.9), 0.2);
  EXPECT_EQ(c.time.next_stage_after(0.0), 0.3);
  EXPECT_EQ(c.time.next_stage_after(0.3), 0.6);
  EXPECT_TRUE(std::isinf(c.time.next_stage_after(0.7)));
  EXPECT_EQ(c.time.min_stage_dt(), 0.05);
  EXPECT_EQ(parse_case(minimal()).time.dt_at(0.5), 0.1);  // a plain number: one stage
  const std::pair<const char*, const char*> bad[] = {
      {"[[0.1, 0.1]]", "time.dt[0]: the first stage must start at t = 0"},
      {"[[0, 0.1], [0, 0.2]]", "time.dt[1]: time must increase"},
      {"[[0, 0.1], [0.5, 0]]", "time.dt[1]: dt must be > 0"},
      {"[[0, 0.1], [1.0, 0.2]]", "time.dt[1]: a stage must start before end_time"},
      {"[[0, 0.1, 3]]", "time.dt[0]: expected 2 numbers"}};
  for (const auto& [table, fragment] : bad) {
    j["time"]["dt"] = json::parse(table);
    const std::string msg = error_of(j);
    EXPECT_NE(msg.find(fragment), std::string::npos) << table << ": " << msg;
  }
}

TEST(CaseFile, BodyFormulationDefaultsToStandardAndIsChecked) {
  json j = minimal();
  EXPECT_EQ(parse_case(j).bodies[0].formulation, ElementFormulation::Standard);
  EXPECT_EQ(resolved_case(parse_case(j))["bodies"][0]["formulation"], "standard");
  j["bodies"][0]["formulation"] = "fbar";
  EXPECT_EQ(parse_case(j).bodies[0].formulation, ElementFormulation::Fbar);
  j["bodies"][0]["formulation"] = "f-bar";
  std::string msg = error_of(j);
  EXPECT_NE(msg.find("bodies[0].formulation"), std::string::npos) << msg;
  EXPECT_NE(msg.find("fbar"), std::string::npos) << msg;
  j["bodies"][0]["formulation"] = 1;
  msg = error_of(j);
  EXPECT_NE(msg.find("bodies[0].formulation"), std::string::npos) << msg;
}
