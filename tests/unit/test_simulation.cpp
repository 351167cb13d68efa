// Unit tests of the increment loop: lumped masses, mass conservation through remeshing, and
// clean failure reporting (no crash) for an unconstrained quasi-static body.
#include "pfem/driver/run_driver.hpp"
#include "pfem/io/case.hpp"
#include "pfem/model/model.hpp"
#include "pfem/solver/simulation.hpp"

#include <gtest/gtest.h>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>

using namespace pfem;
using nlohmann::json;

namespace {

json block_case(const std::string& analysis, const std::string& scheme) {
  return json::parse(R"({
    "title": "block",
    "analysis": {"type": ")" + analysis + R"(", "thickness": 2.0},
    "time": {"scheme": ")" + scheme + R"(", "dt": 0.001, "end_time": 0.005},
    "materials": {"m": {"type": "linear_elastic", "E": 100.0, "nu": 0.3, "density": 2.0}},
    "bodies": [{"name": "b", "material": "m",
                "geometry": {"rectangle": [1.0, 0.0, 5.0, 3.0], "spacing": 0.5, "fill": "jittered"}}],
    "output": {"progress": false}
  })");
}

// The block on a fixed bottom, its top edge moved down by uy (quasi-static, regular particles).
json pushed_block(double uy) {
  json j = block_case("plane_strain", "quasi_static");
  j["bodies"][0]["geometry"]["fill"] = "regular";
  j["boundary_conditions"] = json::array(
      {{{"select", {{"segment", {1, 0, 5, 0}}}}, {"type", "fixed"}},
       {{"select", {{"segment", {1, 3, 5, 3}}}}, {"type", "displacement"},
        {"components", {"y"}}, {"value", {uy}}}});
  return j;
}

// The InputError message of building the case's Simulation; "<accepted>" when none is thrown.
std::string construction_error(const json& j) {
  const CaseConfig cfg = parse_case(j);
  try {
    Simulation sim(cfg, build_model(cfg));
  } catch (const InputError& e) {
    return e.what();
  }
  return "<accepted>";
}

}  // namespace

TEST(Simulation, LumpedMassesSumToBodyMass) {
  for (const char* analysis : {"plane_strain", "axisymmetric"}) {
    const CaseConfig cfg = parse_case(block_case(analysis, "newmark"));
    Simulation sim(cfg, build_model(cfg));
    const double rho = 2.0 * units::g_per_cm3;
    // Rectangle [1,5] x [0,3]: area 12; axisymmetric volume 2 pi * integral r dA = 2 pi * 3 * 12.
    const double expected = std::string(analysis) == "plane_strain" ? rho * 12.0 * 2.0
                                                                     : rho * 2 * M_PI * 3.0 * 12.0;
    EXPECT_NEAR(sim.energies().mass, expected, 1e-12 * expected) << analysis;
    EXPECT_NEAR(sim.energies().mesh_mass, expected, 1e-12 * expected) << analysis;
  }
}

TEST(Simulation, MassIsConservedThroughRemeshingOfAFallingSpinningBody) {
  json j = block_case("plane_strain", "newmark");
  j["gravity"] = {0.0, -9810.0};
  j["initial_conditions"] = json::parse(
      R"([{"select": {"body": "b"}, "angular_velocity": 20.0, "rotation_center": [3.0, 1.5]}])");
  j["time"]["end_time"] = 0.02;
  const CaseConfig cfg = parse_case(j);
  Simulation sim(cfg, build_model(cfg));
  const double m0 = sim.energies().mass;
  for (int k = 0; k < 20; ++k) ASSERT_TRUE(sim.advance(0.001).converged) << k;
  // Sum of particle masses: constant to round-off whatever the remeshing does (SPEC §2).
  EXPECT_NEAR(sim.energies().mass, m0, 1e-14 * m0);
  // The body fell: centre of mass follows free fall 0.5 g t^2 (no supports).
  double yc = 0, yc0 = 0;
  const Particles& P = sim.model().particles;
  for (std::size_t i = 0; i < P.size(); ++i) {
    yc += P.mass[i] * P.x[i].y();
    yc0 += P.mass[i] * P.x0[i].y();
  }
  EXPECT_NEAR((yc - yc0) / m0, -0.5 * 9810.0 * 0.02 * 0.02, 1e-6 * 0.5 * 9810.0 * 0.0004 + 1e-9);
}

TEST(Simulation, UnconstrainedQuasiStaticBodyFailsCleanly) {
  json j = block_case("plane_strain", "quasi_static");
  j["loads"] = json::parse(R"([{"type": "traction", "select": {"segment": [1,3,5,3]}, "value": [0, 1]}])");
  j["time"]["max_cutbacks"] = 1;
  const CaseConfig cfg = parse_case(j);
  const RunResult r = run_simulation(cfg, RunOptions{"", false, true});
  EXPECT_FALSE(r.completed);
  EXPECT_NE(r.message.find("singular"), std::string::npos) << r.message;
}

// A singular tangent names the equation without stiffness. The pushed block is supported; a
// second body 3 mm to its right has a material a billion times softer and no support, and a
// small traction on top, so its equations carry almost nothing. The failure message points at a particle of that body, gives
// its diagonal against the median (below 1e-6: the two materials differ by 1e9) and says that it
// is held by triangles only (no interface elements: there are no contact pairs).
TEST(Simulation, SingularTangentNamesTheWeakestEquation) {
  json j = pushed_block(-0.01);
  j["materials"]["soft"] = {{"type", "linear_elastic"}, {"E", 1e-7}, {"nu", 0.3}, {"density", 2.0}};
  j["bodies"].push_back({{"name", "loose"}, {"material", "soft"},
                         {"geometry", {{"rectangle", {8.0, 0.0, 9.0, 1.0}}, {"spacing", 0.5},
                                       {"fill", "regular"}}}});
  j["loads"] = json::parse(
      R"([{"type": "traction", "select": {"segment": [8, 1, 9, 1]}, "value": [0, 1e-3]}])");
  j["time"]["max_cutbacks"] = 0;
  const CaseConfig cfg = parse_case(j);
  Simulation sim(cfg, build_model(cfg));
  const StepReport r = sim.advance(0.001);
  ASSERT_FALSE(r.converged);
  EXPECT_NE(r.message.find("singular"), std::string::npos) << r.message;
  const auto at = r.message.find("weakest equation: particle ");
  ASSERT_NE(at, std::string::npos) << r.message;
  EXPECT_NE(r.message.find("of body 'loose' at (", at), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("0 interface element(s)", at), std::string::npos) << r.message;
  const auto x = r.message.find(" x the median", at);
  ASSERT_NE(x, std::string::npos) << r.message;
  const auto eq = r.message.rfind("= ", x);
  const double ratio = std::stod(r.message.substr(eq + 2, x - eq - 2));
  EXPECT_LT(ratio, 1e-6) << r.message;
}

// An edge load whose selection contains no boundary edge would apply nothing: an input error
// naming the load; the same load on the top edge is accepted.
TEST(Simulation, EdgeLoadOnNoBoundaryEdgeIsAnInputError) {
  json j = block_case("plane_strain", "quasi_static");
  j["boundary_conditions"] = json::parse(R"([{"select": {"segment": [1, 0, 5, 0]}, "type": "fixed"}])");
  // Interior line y = 1.5 (no boundary edge), with the right end's corner particle only.
  j["loads"] = json::parse(R"([{"type": "pressure", "select": {"box": [1.2, 1.2, 5.2, 1.8]},
                                "value": 1.0}])");
  j["bodies"][0]["geometry"]["fill"] = "regular";
  const std::string msg = construction_error(j);
  EXPECT_NE(msg.find("loads[0].select"), std::string::npos) << msg;
  EXPECT_NE(msg.find("no such edge"), std::string::npos) << msg;
  j["loads"][0]["select"] = json::parse(R"({"segment": [1, 3, 5, 3]})");
  const CaseConfig ok = parse_case(j);
  EXPECT_NO_THROW(Simulation(ok, build_model(ok)));
}

TEST(Simulation, ContactPartnersOverlappingAtStartAreAnInputError) {
  json j = block_case("plane_strain", "quasi_static");
  j["bodies"].push_back(json::parse(R"({"name": "top", "material": "m",
      "geometry": {"rectangle": [2.0, 2.0, 4.0, 4.0], "spacing": 0.5}})"));
  j["contact"] = json::parse(R"({"pairs": [{"bodies": ["b", "top"]}]})");
  const std::string msg = construction_error(j);
  EXPECT_NE(msg.find("contact.pairs[0]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("overlap"), std::string::npos) << msg;
  // Moved up to touch (bottom of "top" on the top of "b" at y = 3): accepted.
  j["bodies"][1]["geometry"]["rectangle"] = json::parse("[2.0, 3.0, 4.0, 5.0]");
  const CaseConfig ok = parse_case(j);
  EXPECT_NO_THROW(Simulation(ok, build_model(ok)));
}

TEST(Simulation, SummaryListsCaseFileWarnings) {
  json j = block_case("plane_strain", "quasi_static");
  j["remeshing"] = json::parse(R"({"alpha": 0.9})");  // accepted, but warned about
  const CaseConfig cfg = parse_case(j);
  ASSERT_FALSE(cfg.warnings.empty());
  const std::filesystem::path dir =
      std::filesystem::path(testing::TempDir()) / "pfem_summary_warnings";
  std::filesystem::remove_all(dir);
  run_simulation(cfg, RunOptions{dir.string(), false, true});
  std::ifstream in(dir / "summary.json");
  const json summary = json::parse(in);
  ASSERT_TRUE(summary.contains("warnings"));
  ASSERT_GE(summary["warnings"].size(), cfg.warnings.size());
  EXPECT_EQ(summary["warnings"][0].get<std::string>(), cfg.warnings[0]);
}

// summary.json follows a run: "running" with the figures of the last snapshot while it goes
// on, "completed" at the end.
TEST(Simulation, SummaryIsRefreshedWhileRunning) {
  json j = block_case("plane_strain", "quasi_static");
  j["boundary_conditions"] = json::parse(R"([{"select": {"segment": [1, 0, 5, 0]}, "type": "fixed"}])");
  j["output"]["every"] = 1;
  const CaseConfig cfg = parse_case(j);
  const std::filesystem::path dir =
      std::filesystem::path(testing::TempDir()) / "pfem_summary_running";
  std::filesystem::remove_all(dir);
  std::vector<std::pair<std::size_t, json>> seen;  // (increment, summary.json then)
  run_simulation(cfg, RunOptions{dir.string(), false, true},
                 [&](const Simulation& sim, const StepReport&) {
                   std::ifstream in(dir / "summary.json");
                   seen.emplace_back(sim.increment(), json::parse(in));
                 });
  ASSERT_EQ(seen.size(), 5u);
  for (std::size_t k = 1; k < seen.size(); ++k) {
    // The observer runs before the increment's own snapshot: the summary is one behind.
    EXPECT_EQ(seen[k].second["status"], "running") << k;
    EXPECT_EQ(seen[k].second["increments"].get<std::size_t>(), seen[k].first - 1) << k;
    EXPECT_GT(seen[k].second["final_time"].get<double>(), 0.0) << k;
  }
  std::ifstream in(dir / "summary.json");
  const json end = json::parse(in);
  EXPECT_EQ(end["status"], "completed");
  EXPECT_EQ(end["increments"].get<std::size_t>(), 5u);
}

// The run driver follows time.dt stages: every step of a stage has its nominal dt, and no step
// crosses a stage start (history.csv time and dt columns).
TEST(Simulation, RunFollowsTheTimeStepStages) {
  json j = block_case("plane_strain", "quasi_static");
  j["boundary_conditions"] = json::parse(R"([{"select": {"segment": [1, 0, 5, 0]}, "type": "fixed"}])");
  j["time"]["dt"] = json::parse("[[0, 0.001], [0.0025, 0.0005], [0.004, 0.002]]");
  j["time"]["end_time"] = 0.007;
  const CaseConfig cfg = parse_case(j);
  std::vector<std::pair<double, double>> steps;  // (time reached, dt)
  double last = 0;
  const RunResult r = run_simulation(cfg, RunOptions{"", false, true},
                                     [&](const Simulation& sim, const StepReport&) {
                                       steps.emplace_back(sim.time(), sim.time() - last);
                                       last = sim.time();
                                     });
  ASSERT_TRUE(r.completed) << r.message;
  // 0.001, 0.002, 0.0025 (clipped at the stage start), then 0.0005 x 3, then 0.002 x 1 + 0.001.
  const double expect_t[] = {0.001, 0.002, 0.0025, 0.003, 0.0035, 0.004, 0.006, 0.007};
  ASSERT_EQ(steps.size(), 8u);
  for (std::size_t k = 0; k < 8; ++k) EXPECT_NEAR(steps[k].first, expect_t[k], 1e-12) << k;
}

// Contract of Simulation::advance: a step that does not converge changes nothing (time,
// increment count, positions), whatever ended the Newton loop, including a line-search cut in
// its last iteration (that path once fell through and accepted an unconverged step).
TEST(Simulation, FailedStepWithLineSearchChangesNothing) {
  json j = block_case("plane_strain", "quasi_static");
  j["materials"]["m"] = json::parse(R"({"type": "powder_cap", "E": 20000, "nu": 0.3,
      "density": 3.4, "reference_density": 7.85, "b1": 2.2, "b2": 1e-5,
      "s1_coefficient": 0.0075, "s1_exponent": 5.2, "s2": 1, "gamma": 0.9, "xi": 0.9})");
  j["boundary_conditions"] = json::parse(R"([
    {"select": {"segment": [1, 0, 5, 0]}, "type": "fixed", "components": ["x", "y"]},
    {"select": {"segment": [1, 3, 5, 3]}, "type": "displacement", "components": ["y"],
     "value": [-0.6]}])");
  j["time"] = json::parse(R"({"scheme": "quasi_static", "dt": 0.2, "end_time": 1.0})");
  j["newton"] = json::parse(R"({"line_search": true, "max_iterations": 2,
                                "residual_tolerance": 1e-14})");
  const CaseConfig cfg = parse_case(j);
  Simulation sim(cfg, build_model(cfg));
  int failures = 0;
  for (int k = 0; k < 5; ++k) {
    const double t0 = sim.time();
    const std::size_t inc0 = sim.increment();
    const std::vector<Vec2> x0 = sim.model().particles.x;
    const StepReport r = sim.advance(0.2);
    if (r.converged) {
      EXPECT_GT(sim.time(), t0);
      continue;
    }
    ++failures;
    EXPECT_FALSE(r.message.empty());
    EXPECT_EQ(sim.time(), t0) << r.message;
    EXPECT_EQ(sim.increment(), inc0) << r.message;
    EXPECT_EQ(sim.model().particles.x, x0) << r.message;
  }
  // Two iterations to 1e-14 on a yielding powder cannot all converge: the contract is exercised.
  EXPECT_GT(failures, 0);
}

// A powder pressed past its full density (relative density > 1) has left the admissible domain
// of the density laws: the run warns once, naming the body, the count and the largest value.
TEST(Simulation, PowderDenserThanFullDensityIsWarnedAbout) {
  json j = block_case("plane_strain", "quasi_static");
  j["materials"]["m"] = json::parse(R"({"type": "powder_cap", "E": 20000, "nu": 0.3,
      "density": 7.75, "reference_density": 7.85, "b1": 2.2, "b2": 1e-5,
      "s1_coefficient": 0.0075, "s1_exponent": 5.2, "s2": 1})");
  // Uniaxial strain: bottom fixed, sides on rollers, top pressed down 2 % in 2 increments.
  j["time"]["end_time"] = 0.002;
  j["boundary_conditions"] = json::parse(R"([
      {"type": "fixed", "select": {"segment": [1, 0, 5, 0]}},
      {"type": "fixed", "components": ["x"], "select": {"segment": [1, 0, 1, 3]}},
      {"type": "fixed", "components": ["x"], "select": {"segment": [5, 0, 5, 3]}},
      {"type": "displacement", "components": ["y"], "select": {"segment": [1, 3, 5, 3]},
       "table": [[0, 0], [0.002, -0.06]]}])");
  const CaseConfig cfg = parse_case(j);
  Simulation sim(cfg, build_model(cfg));
  ASSERT_TRUE(sim.advance(0.001).converged);
  EXPECT_TRUE(sim.warnings().empty());  // 1 %: 7.75 / 0.99 = 7.828 < 7.85, still admissible
  ASSERT_TRUE(sim.advance(0.001).converged);
  ASSERT_EQ(sim.warnings().size(), 1u);  // 2 %: 7.75 / 0.98 = 7.908 > 7.85
  const std::string& w = sim.warnings()[0];
  EXPECT_NE(w.find("body 'b' (powder_cap)"), std::string::npos) << w;
  EXPECT_NE(w.find("relative density exceeds 1"), std::string::npos) << w;
  // It says where the densest Gauss point is: an element inside the pressed block.
  const auto at = w.find(" at (", w.find("(element "));
  ASSERT_NE(at, std::string::npos) << w;
  double x = 0, y = 0;
  ASSERT_EQ(std::sscanf(w.c_str() + at, " at (%lf, %lf)", &x, &y), 2) << w;
  EXPECT_TRUE(x > 1 && x < 5 && y > 0 && y < 3) << w;
  // The same compression of an elastic body is no warning: its reference density is its own.
  json e = j;
  e["materials"]["m"] = json::parse(R"({"type": "linear_elastic", "E": 20000, "nu": 0.3,
      "density": 7.75})");
  const CaseConfig ecfg = parse_case(e);
  Simulation esim(ecfg, build_model(ecfg));
  ASSERT_TRUE(esim.advance(0.001).converged);
  ASSERT_TRUE(esim.advance(0.001).converged);
  EXPECT_TRUE(esim.warnings().empty()) << esim.warnings().front();
}

// remeshing.keep_element_state. A punch presses half of the top of an elastic block, so the
// Gauss-point stresses differ from element to element; then the load is held. Interpolating the
// remeshed elements' states from the particles smooths that field, which is then out of
// balance: the held step moves the particles. With the option, every element that the
// remeshing did not change keeps its own state, and the held step starts in equilibrium
// wherever the connectivity is unchanged.
TEST(Simulation, KeptElementStatesAvoidTheRemeshingJump) {
  auto held_step_motion = [](bool keep, std::size_t* kept, std::size_t* elements) {
    json j = block_case("plane_strain", "quasi_static");
    j["boundary_conditions"] = json::parse(R"([
      {"select": {"segment": [1, 0, 5, 0]}, "type": "fixed"},
      {"select": {"segment": [1, 3, 3, 3]}, "type": "displacement", "components": ["y"],
       "table": [[0, 0], [0.001, -0.02], [0.002, -0.02]]}])");
    j["time"]["end_time"] = 0.002;
    j["newton"] = {{"line_search", true}};
    j["remeshing"] = {{"keep_element_state", keep}};
    const CaseConfig cfg = parse_case(j);
    Simulation sim(cfg, build_model(cfg));
    StepReport r = sim.advance(0.001);
    EXPECT_TRUE(r.converged) << r.message;
    const std::vector<Vec2> x1 = sim.model().particles.x;
    r = sim.advance(0.001);
    EXPECT_TRUE(r.converged) << r.message;
    *kept = sim.kept_elements();
    *elements = sim.triangles().size();
    double motion = 0;
    for (std::size_t i = 0; i < x1.size(); ++i)
      motion = std::max(motion, (sim.model().particles.x[i] - x1[i]).norm());
    return motion;
  };
  std::size_t kept = 0, elements = 0, kept_off = 0, elements_off = 0;
  const double with_keep = held_step_motion(true, &kept, &elements);
  const double without = held_step_motion(false, &kept_off, &elements_off);
  // Measured: 96 of 96 elements kept; held-step motion 0 with the option, 3.0e-3 mm without.
  EXPECT_EQ(kept_off, 0u);
  // The punch moves particles by up to 0.02 mm; remeshing the jittered block keeps most elements.
  EXPECT_GT(kept, elements / 2) << kept << " of " << elements;
  // The held step: the interpolated field relaxes by a visible amount, the kept one (all or
  // nearly all elements) by far less.
  EXPECT_GT(without, 1e-5) << without;
  EXPECT_LT(with_keep, 1e-2 * without) << with_keep << " vs " << without;
}

// A step that inverts an element says which one and how it compares with the particle spacing:
// a crushed (tiny) element and a normal one hit by a large correction call for different fixes.
TEST(Simulation, InvertedElementIsLocatedInTheMessage) {
  // The top edge is pushed through the bottom one in a single step.
  json j = pushed_block(-4.0);
  const CaseConfig cfg = parse_case(j);
  Simulation sim(cfg, build_model(cfg));
  const StepReport r = sim.advance(0.001);
  ASSERT_FALSE(r.converged);
  EXPECT_NE(r.message.find("inverted element in Newton iteration"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("of body 'b' at ("), std::string::npos) << r.message;
  EXPECT_NE(r.message.find(" h^2, largest node increment "), std::string::npos) << r.message;
}

// newton.max_increment_over_h: a converged increment that moves a particle by more than the limit
// times its spacing is rejected (the driver then cuts the step back), and the particles stay where
// they were. The block's top is pushed down 0.3 mm (0.6 h) in one quasi-static step; the largest
// increment / h of that step, measured without a limit, must be rejected by a limit 1 % below it
// and accepted by one 1 % above it.
TEST(Simulation, IncrementAboveTheSpacingLimitIsRejected) {
  json j = pushed_block(-0.3);
  double largest = 0;
  {
    const CaseConfig cfg = parse_case(j);
    Simulation sim(cfg, build_model(cfg));
    const std::vector<Vec2> x0 = sim.model().particles.x;
    const std::vector<double> h = sim.model().particles.h;
    ASSERT_TRUE(sim.advance(0.001).converged);
    for (std::size_t i = 0; i < x0.size(); ++i)
      if (h[i] > 0) largest = std::max(largest, (sim.model().particles.x[i] - x0[i]).norm() / h[i]);
  }
  ASSERT_GT(largest, 0.3);  // the top row moves 0.3 mm at h = 0.5 mm
  for (const double factor : {0.99, 1.01}) {
    j["newton"]["max_increment_over_h"] = factor * largest;
    const CaseConfig cfg = parse_case(j);
    Simulation sim(cfg, build_model(cfg));
    const std::vector<Vec2> x0 = sim.model().particles.x;
    const StepReport r = sim.advance(0.001);
    if (factor < 1) {
      EXPECT_FALSE(r.converged);
      EXPECT_NE(r.message.find("above newton.max_increment_over_h"), std::string::npos) << r.message;
      for (std::size_t i = 0; i < x0.size(); ++i)
        EXPECT_EQ(sim.model().particles.x[i], x0[i]) << "particle " << i << " moved";
    } else {
      EXPECT_TRUE(r.converged) << r.message;
    }
  }
}

// newton.accept_residual. The elastic block's top is pushed down 0.3 mm (10 % strain) in one
// quasi-static step with only two Newton iterations, which leave the residual above the 1e-8
// tolerance (geometric nonlinearity). Without the option the step fails. With it, the step is
// accepted exactly when the best iterate's residual is within the limit: the limit 1 % above
// that residual accepts (flagged as stalled, the residual reported is the best one), 1 % below
// rejects and leaves the particles where they were. Through the run driver, summary.json counts
// the stalled increments and their largest residual.
TEST(Simulation, StalledNewtonIsAcceptedOnlyWithinAcceptResidual) {
  json j = pushed_block(-0.3);
  j["newton"] = {{"max_iterations", 2}};
  std::vector<std::unique_ptr<Simulation>> sims;
  auto step = [&](double accept, std::vector<Vec2>* x0 = nullptr, Simulation** keep = nullptr) {
    j["newton"]["accept_residual"] = accept;
    const CaseConfig cfg = parse_case(j);
    sims.push_back(std::make_unique<Simulation>(cfg, build_model(cfg)));
    Simulation& sim = *sims.back();
    if (x0) *x0 = sim.model().particles.x;
    const StepReport r = sim.advance(0.001);
    if (keep) *keep = &sim;
    return r;
  };
  const StepReport off = step(0.0);
  ASSERT_FALSE(off.converged) << "two iterations must not reach 1e-8 here";
  EXPECT_FALSE(off.stalled);
  const StepReport loose = step(0.5);
  ASSERT_TRUE(loose.converged) << loose.message;
  EXPECT_TRUE(loose.stalled);
  const double best = loose.residual;
  ASSERT_GT(best, 1e-8);
  const StepReport above = step(1.01 * best);
  EXPECT_TRUE(above.converged) << above.message;
  EXPECT_TRUE(above.stalled);
  EXPECT_DOUBLE_EQ(above.residual, best);
  std::vector<Vec2> x0;
  Simulation* sim = nullptr;
  const StepReport below = step(0.99 * best, &x0, &sim);
  EXPECT_FALSE(below.converged);
  EXPECT_FALSE(below.stalled);
  EXPECT_NE(below.message.find("above accept_residual"), std::string::npos) << below.message;
  EXPECT_EQ(sim->model().particles.x, x0);
  EXPECT_EQ(sim->time(), 0.0);

  // The driver: one step of the run stalls and is counted.
  const auto dir = std::filesystem::temp_directory_path() / "pfem_test_accept_residual";
  std::filesystem::remove_all(dir);
  j["newton"]["accept_residual"] = 0.5;
  j["time"]["end_time"] = 0.001;
  j["output"]["vtu"] = false;
  RunOptions opt;
  opt.out_dir = dir.string();
  opt.progress = false;
  const RunResult rr = run_simulation(parse_case(j), opt);
  ASSERT_TRUE(rr.completed) << rr.message;
  EXPECT_EQ(rr.stalled_increments, 1u);
  EXPECT_DOUBLE_EQ(rr.largest_stalled_residual, best);
  std::ifstream in(dir / "summary.json");
  const json summary = json::parse(in);
  EXPECT_EQ(summary["stalled_increments"].get<int>(), 1);
  EXPECT_DOUBLE_EQ(summary["largest_stalled_residual"].get<double>(), best);
  std::filesystem::remove_all(dir);
}

// remeshing.merge_distance. In a nearly stress-free block (E = 1e-6 MPa) one interior particle is
// thrown at its left neighbour (0.5 mm away) at 400 mm/s. After the first step they are 0.1 mm
// apart. Without the option the second step carries it through its neighbour and inverts an
// element. With merge_distance 0.3 the next remeshing merges the pair (0.1 mm is below 0.3 of
// their spacing): the one with the larger index is in no triangle, sits on its partner, and the
// pair moves with the summed mass and the common momentum, so the step converges and the total
// mass and momentum are unchanged.
TEST(Simulation, CrowdedParticlesMergeAndKeepMassAndMomentum) {
  for (const double merge : {0.0, 0.3}) {
    SCOPED_TRACE(merge);
    json j = block_case("plane_strain", "newmark");
    j["bodies"][0]["geometry"]["fill"] = "regular";
    j["materials"]["m"]["E"] = 1e-6;
    j["initial_conditions"] =
        json::array({{{"select", {{"nearest", {3.0, 1.5}}}}, {"velocity", {-400.0, 0.0}}}});
    if (merge > 0) j["remeshing"]["merge_distance"] = merge;
    const CaseConfig cfg = parse_case(j);
    Simulation sim(cfg, build_model(cfg));
    const Particles& P = sim.model().particles;
    auto momentum = [&] {
      Vec2 m = Vec2::Zero();
      for (std::size_t i = 0; i < P.size(); ++i) m += P.mass[i] * P.v[i];
      return m;
    };
    double mass0 = 0;
    for (double m : P.mass) mass0 += m;
    const Vec2 p0 = momentum();
    ASSERT_TRUE(sim.advance(0.001).converged);
    const StepReport second = sim.advance(0.001);  // remeshes (and merges) first
    if (merge == 0) {
      EXPECT_FALSE(second.converged);
      EXPECT_NE(second.message.find("inverted element"), std::string::npos) << second.message;
      EXPECT_EQ(sim.merged_particle_count(), 0u);
      continue;
    }
    ASSERT_TRUE(second.converged) << second.message;
    std::vector<int> in_triangles(P.size(), 0);
    for (const Triangle& t : sim.triangles())
      for (int32_t i : t) ++in_triangles[i];
    double mass = 0;
    for (double m : P.mass) mass += m;
    EXPECT_NEAR(mass, mass0, 1e-15 * mass0);
    EXPECT_LT((momentum() - p0).norm(), 1e-6 * p0.norm()) << "momentum changed";
    ASSERT_EQ(sim.merged_particle_count(), 1u);
    int follower = -1;
    for (std::size_t i = 0; i < P.size(); ++i)
      if (in_triangles[i] == 0) follower = static_cast<int>(i);
    ASSERT_GE(follower, 0) << "no particle left the mesh";
    int partner = -1;
    for (std::size_t i = 0; i < P.size(); ++i)
      if (int(i) != follower && (P.x[i] - P.x[follower]).norm() < 1e-12) partner = int(i);
    ASSERT_GE(partner, 0) << "the merged particle does not sit on a partner";
    EXPECT_LT(partner, follower);
    EXPECT_EQ(P.v[partner], P.v[follower]);
  }
}

// analysis.stress_rate. Simple shear of a block under a hydrostatic pre-stress -p, every
// particle prescribed to the affine field u = (gamma y, 0) in one increment (no equations left).
// "jaumann" (Jaumann rate of the Kirchhoff stress, fem/triangle_kernel.hpp): the pressure is only
// rotated, so every Gauss point gets sigma_xy = mu gamma and keeps sigma_xx = sigma_yy = -p, up
// to O((p + mu) gamma^2); the tolerance 3 (p + mu) gamma^2 is 0.9 % of mu gamma at gamma = 1e-3.
// The default "truesdell" (sigma_n + C:E pushed forward with F) gives (mu - p) gamma: with p = 2 mu
// the shear stress has the wrong sign, which is how the soft powder under a punch (E = 0.1 MPa,
// 0.04-0.07 MPa under the face) loses its shear stiffness.
TEST(Simulation, SimpleShearUnderPressureFollowsTheChosenStressRate) {
  for (const char* rate : {"jaumann", "truesdell"}) {
    json j = block_case("plane_strain", "quasi_static");
    j["analysis"]["stress_rate"] = rate;
    j["bodies"][0]["geometry"]["fill"] = "regular";
    const double E = 100.0, nu = 0.3, mu = E / (2 * (1 + nu)), p = 2 * mu, gamma = 1e-3;
    j["time"]["end_time"] = 0.001;
    j["initial_conditions"] =
        json::array({{{"select", {{"body", "b"}}}, {"stress", {-p, -p, -p, 0.0}}}});
    json bcs = json::array();
    for (int row = 0; row <= 6; ++row) {
      const double y = 0.5 * row;
      bcs.push_back({{"type", "displacement"},
                     {"select", {{"segment", {1.0, y, 5.0, y}}}},
                     {"table", {{0.0, 0.0, 0.0}, {0.001, gamma * y, 0.0}}}});
    }
    j["boundary_conditions"] = bcs;
    const CaseConfig cfg = parse_case(j);
    Simulation sim(cfg, build_model(cfg));
    std::size_t prescribed = 0;
    for (const auto& d : sim.model().dirichlet) prescribed += d.particles.size();
    ASSERT_EQ(prescribed, sim.model().particles.size());  // the field is affine everywhere
    ASSERT_TRUE(sim.advance(0.001).converged);
    const double tol = 3 * (p + mu) * gamma * gamma;
    const double shear = std::string(rate) == "jaumann" ? mu * gamma : (mu - p) * gamma;
    ASSERT_FALSE(sim.gauss_state().empty());
    for (const StateVec& s : sim.gauss_state()) {
      EXPECT_NEAR(s[3], shear, tol) << rate;
      EXPECT_NEAR(s[0], -p, tol) << rate;
      EXPECT_NEAR(s[1], -p, tol) << rate;
    }
  }
}

// Stiffness-proportional Rayleigh damping, C = b K. An elastic block in uniaxial strain (bottom
// fixed, sides on rollers) is stretched at a constant rate: top speed V, every particle starting
// on the affine velocity field V y / H, so the motion stays affine with no acceleration. The
// damping force on the top is then b k V with k = M A / H (M = E (1 - nu) / ((1 + nu)(1 - 2 nu)),
// A = width x thickness): the top reaction with b minus the one without is b M A V / H. The
// tolerance 0.5 % covers the geometric nonlinearity (strains up to 0.2 %).
TEST(Simulation, StiffnessDampingForceIsBTimesTheStiffnessTimesTheVelocity) {
  const double E = 100.0, nu = 0.3, H = 3.0, A = 4.0 * 2.0, V = 1.0, b = 1e-4;
  auto top_reaction = [&](double damping) {
    json j = block_case("plane_strain", "newmark");
    j["bodies"][0]["geometry"]["fill"] = "regular";
    j["time"]["rayleigh"] = {{"stiffness", damping}};
    j["boundary_conditions"] = json::parse(R"([
      {"select": {"segment": [1, 0, 5, 0]}, "type": "fixed"},
      {"select": {"segment": [1, 0, 1, 3]}, "type": "fixed", "components": ["x"]},
      {"select": {"segment": [5, 0, 5, 3]}, "type": "fixed", "components": ["x"]},
      {"select": {"segment": [1, 3, 5, 3]}, "type": "velocity", "components": ["y"],
       "value": [1.0]}])");
    json ics = json::array();
    for (int row = 0; row <= 6; ++row) {
      const double y = 0.5 * row;
      ics.push_back({{"select", {{"box", {0.9, y - 0.1, 5.1, y + 0.1}}}},
                     {"velocity", {0.0, V * y / H}}});
    }
    j["initial_conditions"] = ics;
    const CaseConfig cfg = parse_case(j);
    Simulation sim(cfg, build_model(cfg));
    for (int k = 0; k < 5; ++k) {
      const StepReport r = sim.advance(0.001);
      EXPECT_TRUE(r.converged) << r.message;
    }
    return sim.reactions()[3].y();
  };
  const double M = E * (1 - nu) / ((1 + nu) * (1 - 2 * nu));
  const double expected = b * M * A * V / H;
  const double damped = top_reaction(b), undamped = top_reaction(0.0);
  EXPECT_NEAR(damped - undamped, expected, 5e-3 * expected)
      << "damped " << damped << ", undamped " << undamped;
  // The elastic part, for scale: M A (V t) / H at t = 5 ms.
  EXPECT_NEAR(undamped, M * A * V * 0.005 / H, 5e-3 * M * A * V * 0.005 / H);
}
