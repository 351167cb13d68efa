// Unit tests of the case-file parser (src/pfem/io/case.cpp).
#include "pfem/io/case.hpp"

#include <gtest/gtest.h>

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
  EXPECT_EQ(c.time.scheme, "quasi_static");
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
  EXPECT_EQ(c.bcs[0].type, "fixed");
  EXPECT_EQ(c.bcs[0].value, (std::vector<double>{0.0, 0.0}));
  ASSERT_EQ(c.loads.size(), 1u);
  EXPECT_EQ(c.loads[0].type, "pressure");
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
  EXPECT_EQ(c.remesh.smoothing, "incremental");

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
  EXPECT_DOUBLE_EQ(c.resolved["materials"]["steel"]["density"].get<double>(), 7.85);
}

TEST(CaseParser, ResolvedJsonHasDefaultsAndParsesToTheSameCase) {
  const CaseConfig c = parse_case(minimal());
  const json& r = c.resolved;
  EXPECT_DOUBLE_EQ(r["remeshing"]["alpha"].get<double>(), 1.2);
  EXPECT_EQ(r["remeshing"]["every"].get<int>(), 1);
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

  // The resolved tree is itself a valid case describing the same run.
  const CaseConfig again = parse_case(r);
  EXPECT_EQ(again.resolved, r);
}

TEST(CaseParser, FullCaseRoundTripsThroughResolved) {
  const fs::path file = source_root() / "examples" / "elastic_block" / "case.json";
  const CaseConfig c = load_case_file(file.string());
  EXPECT_EQ(c.resolved["output"]["png"]["width"].get<int>(), 900);
  EXPECT_EQ(parse_case(c.resolved).resolved, c.resolved);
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
  EXPECT_EQ(g.fill, "jittered");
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
  EXPECT_EQ(c.loads[1].type, "point_force");
  EXPECT_DOUBLE_EQ(c.loads[1].table.at(0.25)[0], 0.5);

  const InitialConditionConfig& ic = c.initial_conditions[0];
  EXPECT_FALSE(ic.velocity.has_value());
  EXPECT_DOUBLE_EQ(*ic.angular_velocity, 2.0);
  EXPECT_EQ(*ic.rotation_center, Vec2(35, 5));
  EXPECT_DOUBLE_EQ((*ic.stress)[2], -3.0);
  EXPECT_EQ(parse_case(c.resolved).resolved, c.resolved);
}

TEST(CaseParser, LowRemeshAlphaIsAcceptedWithAWarning) {
  json j = minimal();
  j["remeshing"] = {{"alpha", 0.9}};
  const CaseConfig c = parse_case(j);
  EXPECT_DOUBLE_EQ(c.remesh.alpha, 0.9);
  ASSERT_EQ(c.warnings.size(), 1u);
  EXPECT_EQ(c.warnings[0].rfind("remeshing.alpha:", 0), 0u);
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
  EXPECT_FALSE(c.resolved["bodies"][0]["geometry"].contains("spacing"));
  fs::remove_all(dir);
}
