// Unit tests of the step controller (driver/step_controller.hpp): cut-back of a failed step,
// growth after 3 successes, stage starts and interval ends never crossed, failure below min_dt.
// A stub stands in for the Simulation, so that each attempted step can be made to fail or
// converge at will.
#include "pfem/driver/step_controller.hpp"
#include "pfem/model/model.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <functional>
#include <vector>

using namespace pfem;

namespace {

// time(), increment() and advance(dt) like a Simulation; `converges(t, dt)` decides each attempt.
struct StubSimulation {
  double t = 0;
  std::size_t n = 0;
  std::vector<double> tried;  // every attempted step, in order
  std::function<bool(double t, double dt)> converges = [](double, double) { return true; };

  double time() const { return t; }
  std::size_t increment() const { return n; }
  StepReport advance(double dt) {
    tried.push_back(dt);
    StepReport r;
    r.converged = converges(t, dt);
    if (r.converged) {
      t += dt;
      ++n;
    } else {
      r.message = fmt::format("Newton did not converge in 25 iterations (residual {:.1e})", dt);
    }
    return r;
  }
};

TimeConfig time_config(double dt, double end_time) {
  TimeConfig t;
  t.dt = dt;
  t.end_time = end_time;
  return t;
}

}  // namespace

TEST(StepController, HalvesAFailedStepAndGrowsBackAfterThreeSuccesses) {
  StepController control(time_config(1.0, 100.0));
  StubSimulation sim;
  sim.converges = [](double t, double dt) { return t > 0 || dt <= 0.3; };  // only at t = 0
  StepReport r;
  for (int k = 0; k < 7; ++k) ASSERT_TRUE(control.step(sim, 100.0, r));
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(sim.tried, (std::vector<double>{1, 0.5, 0.25, 0.25, 0.25, 0.5, 0.5, 0.5, 1}));
  EXPECT_DOUBLE_EQ(control.last_step(), 1.0);
  EXPECT_EQ(control.dt(), 1.0);  // back at the nominal step: no further growth
  EXPECT_EQ(control.cutbacks(), 2u);
  ASSERT_EQ(control.cutback_reasons().size(), 1u);
  EXPECT_EQ(control.cutback_reasons().begin()->first,
            "Newton did not converge in # iterations (residual #)");
  EXPECT_EQ(control.cutback_reasons().begin()->second, 2u);
  EXPECT_TRUE(control.failure().empty());
}

TEST(StepController, FailureBelowMinDtStopsWithTheDriversMessage) {
  TimeConfig tc = time_config(1.0, 10.0);
  tc.max_cutbacks = 2;  // min_dt = 1 / 2^2
  StepController control(tc);
  EXPECT_DOUBLE_EQ(control.min_dt(), 0.25);
  StubSimulation sim;
  sim.converges = [](double, double) { return false; };
  StepReport r;
  EXPECT_FALSE(control.step(sim, 10.0, r));
  EXPECT_EQ(sim.tried, (std::vector<double>{1, 0.5, 0.25}));  // 0.125 is below min_dt
  EXPECT_EQ(control.cutbacks(), 3u);
  EXPECT_EQ(control.failure(),
            "increment 1 at t = 0 s failed at dt = 0.25 s after 3 consecutive cut-backs (min_dt "
            "0.25 s): Newton did not converge in 25 iterations (residual 2.5e-01)");
  // An explicit time.min_dt replaces dt / 2^max_cutbacks.
  tc.min_dt = 0.5;
  EXPECT_DOUBLE_EQ(StepController(tc).min_dt(), 0.5);
}

TEST(StepController, StageStartsAreNotCrossedAndRestartAtTheirNominalStep) {
  TimeConfig tc = time_config(0.3, 2.0);
  tc.dt_stages = {{0.0, 0.3}, {1.0, 0.1}};
  StepController control(tc);
  StubSimulation sim;
  // The first attempt in the second stage fails: it is halved, and the stage's step is 0.1.
  sim.converges = [](double t, double dt) { return t < 1.0 - 1e-9 || t > 1.0 + 1e-9 || dt < 0.1; };
  StepReport r;
  for (int k = 0; k < 4; ++k) ASSERT_TRUE(control.step(sim, 2.0, r));
  ASSERT_EQ(sim.tried.size(), 4u);
  EXPECT_NEAR(sim.tried[3], 0.1, 1e-12);  // the rest up to the stage start, not 0.3
  EXPECT_DOUBLE_EQ(sim.t, 1.0);
  ASSERT_TRUE(control.step(sim, 2.0, r));
  EXPECT_EQ(control.nominal_dt(), 0.1);
  EXPECT_DOUBLE_EQ(sim.tried[4], 0.1);
  EXPECT_DOUBLE_EQ(sim.tried[5], 0.05);
  EXPECT_EQ(control.cutbacks(), 1u);
  // A stage with another step starts at that step, whatever cut-back state the last one left.
  TimeConfig tc2 = time_config(1.0, 10.0);
  tc2.dt_stages = {{0.0, 1.0}, {1.0, 2.0}};
  StepController c2(tc2);
  StubSimulation s2;
  s2.converges = [](double t, double dt) { return t > 0 || dt <= 0.5; };
  ASSERT_TRUE(c2.advance_by(s2, 1.0));
  EXPECT_EQ(s2.tried, (std::vector<double>{1, 0.5, 0.5}));
  EXPECT_EQ(c2.dt(), 0.5);  // two successes since the cut: not grown yet
  ASSERT_TRUE(c2.step(s2, 10.0, r));
  EXPECT_EQ(s2.tried.back(), 2.0);
  EXPECT_EQ(c2.nominal_dt(), 2.0);
}

TEST(StepController, AdvanceByEndsOnTheIntervalWithoutOvershooting) {
  StepController control(time_config(0.25, 10.0));
  StubSimulation sim;
  ASSERT_TRUE(control.advance_by(sim, 0.7));
  EXPECT_EQ(sim.tried, (std::vector<double>{0.25, 0.25, 0.7 - 0.5}));
  EXPECT_EQ(sim.t, 0.7);
  // The short step to the interval's end does not shrink the next one.
  EXPECT_EQ(control.dt(), 0.25);
  ASSERT_TRUE(control.advance_by(sim, 0.3));
  EXPECT_EQ(sim.tried.size(), 5u);
  EXPECT_DOUBLE_EQ(sim.t, 1.0);
  // An empty interval takes no step.
  ASSERT_TRUE(control.advance_by(sim, 0.0));
  EXPECT_EQ(sim.tried.size(), 5u);
  // A sliver (< 1e-6 dt) left after a nominal step is taken with it.
  ASSERT_TRUE(control.advance_by(sim, 0.25 + 1e-9));
  EXPECT_EQ(sim.tried.size(), 6u);
  EXPECT_EQ(sim.tried.back(), 0.25 + 1e-9);
  // With a cut-back inside: halves until it converges, grows back after 3 successes, and ends
  // on the interval all the same.
  sim.converges = [](double, double dt) { return dt < 0.2; };
  const double end = sim.t + 0.5;
  ASSERT_TRUE(control.advance_by(sim, 0.5));
  EXPECT_EQ(std::vector<double>(sim.tried.end() - 5, sim.tried.end()),
            (std::vector<double>{0.25, 0.125, 0.125, 0.125, 0.125}));
  EXPECT_DOUBLE_EQ(sim.t, end);
  EXPECT_EQ(control.cutbacks(), 1u);
  EXPECT_EQ(control.dt(), 0.25);
}

// The validation tests sample on their own grid t + k dt; while nothing fails, each interval
// must be one step of exactly dt (not the rounded (t + dt) - t), as when they stepped by dt.
TEST(StepController, AdvanceByTakesExactlyTheNominalStep) {
  StepController control(time_config(0.2, 10.0));
  StubSimulation sim;
  sim.t = 0.1;
  ASSERT_NE((0.1 + 0.2) - 0.1, 0.2);  // the rounding the rule is about
  ASSERT_TRUE(control.advance_by(sim, 0.2));
  EXPECT_EQ(sim.tried, (std::vector<double>{0.2}));
  EXPECT_EQ(sim.t, 0.1 + 0.2);
  // The same for a step below the nominal one (a finer phase of the caller's own).
  ASSERT_TRUE(control.advance_by(sim, 0.01));
  EXPECT_EQ(sim.tried.back(), 0.01);
  EXPECT_EQ(sim.t, 0.1 + 0.2 + 0.01);
}

TEST(StepController, DrivesARealSimulationToItsTarget) {
  const CaseConfig cfg = parse_case(nlohmann::json::parse(R"({
    "title": "block",
    "time": {"scheme": "quasi_static", "dt": 0.4, "end_time": 1.0},
    "materials": {"m": {"type": "linear_elastic", "E": 100.0, "nu": 0.3, "density": 2.0}},
    "bodies": [{"name": "b", "material": "m",
                "geometry": {"rectangle": [0.0, 0.0, 2.0, 1.0], "spacing": 0.5, "fill": "regular"}}],
    "boundary_conditions": [
      {"select": {"segment": [0, 0, 2, 0]}, "type": "fixed"},
      {"select": {"segment": [0, 1, 2, 1]}, "type": "displacement", "components": ["y"],
       "value": [-0.01]}],
    "output": {"progress": false}
  })"));
  Simulation sim(cfg, build_model(cfg));
  StepController control(cfg.time);
  StepReport last;
  ASSERT_TRUE(control.advance_by(sim, 1.0, &last)) << control.failure();
  EXPECT_TRUE(last.converged);
  EXPECT_DOUBLE_EQ(sim.time(), 1.0);
  EXPECT_EQ(sim.increment(), 3u);  // 0.4, 0.4, 0.2
  EXPECT_DOUBLE_EQ(control.last_step(), 0.2);
}
