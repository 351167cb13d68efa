// Step control of a run: the nominal step of each stage (time.dt or its table), halving of a
// step whose increment fails, down to min_dt, and growth back by 2x after 3 successes. The run
// driver and the validation tests that drive a Simulation themselves use this one policy.
#pragma once
#include "pfem/io/case.hpp"
#include "pfem/solver/simulation.hpp"

#include <cmath>
#include <cstddef>
#include <map>
#include <string>
#include <utility>

namespace pfem {

// A failure message with its numbers replaced by "#", so that rejected increments can be counted
// by cause ("Newton did not converge in # iterations (residual #)").
std::string failure_category(const std::string& message);

class StepController {
 public:
  explicit StepController(const TimeConfig& time);

  // Attempts increments, halving the step after each failure, until one is accepted (returned
  // in `accepted`). The increment ends no later than `limit` and never crosses the start of the
  // next stage. Returns false when the failed step can no longer be halved above min_dt;
  // failure() then says why. Stepper: time(), increment(), advance(dt) -> StepReport (a
  // Simulation; the unit test uses a stub).
  template <class Stepper>
  bool step(Stepper& sim, double limit, StepReport& accepted) {
    return step_until(sim, limit, 0.0, accepted);
  }

  // One interval of the caller's own sampling grid: accepted increments until sim.time() reaches
  // sim.time() + dt, never beyond it. While nothing fails the interval is one increment of
  // exactly dt, so a grid t + k dt is summed like the Simulation's clock; a failed attempt is
  // cut back as in step(). `last` gets the last accepted report. Returns false like step().
  template <class Stepper>
  bool advance_by(Stepper& sim, double dt, StepReport* last = nullptr);

  double dt() const { return dt_; }                // the step the next attempt starts from
  double nominal_dt() const { return dt_nominal_; }
  double min_dt() const { return min_dt_; }
  double last_step() const { return last_step_; }  // length of the last accepted increment
  std::size_t cutbacks() const { return cutbacks_; }
  // Rejected increments by failure_category of their message.
  const std::map<std::string, std::size_t>& cutback_reasons() const { return reasons_; }
  const std::string& failure() const { return failure_; }

 private:
  // step() for advance_by: `whole` > 0 is the caller's length of [sim.time(), limit]; an attempt
  // that spans the whole rest of it takes `whole` instead of the rounded limit - time.
  template <class Stepper>
  bool step_until(Stepper& sim, double limit, double whole, StepReport& accepted);
  // The step of the next attempt from time t: a new stage restarts at its own nominal step.
  double next_step(double t, double limit);
  // Counts a failed attempt of length `step` and halves it; false (and failure_ set) when the
  // halved step would be below min_dt.
  bool rejected(double t, std::size_t increment, double step, const std::string& message);
  void accepted(double step);

  TimeConfig time_;
  double dt_nominal_, dt_, min_dt_;
  double last_step_ = 0;
  int successes_since_cut_ = 0, consecutive_cuts_ = 0;
  std::size_t cutbacks_ = 0;
  std::map<std::string, std::size_t> reasons_;
  std::string failure_;
};

template <class Stepper>
bool StepController::step_until(Stepper& sim, double limit, double whole,
                                StepReport& accepted_report) {
  while (true) {
    double step = next_step(sim.time(), limit);
    if (whole > 0 && step == limit - sim.time()) step = whole;
    StepReport r = sim.advance(step);
    if (r.converged) {
      accepted(step);
      accepted_report = std::move(r);
      return true;
    }
    if (!rejected(sim.time(), sim.increment(), step, r.message)) return false;
  }
}

template <class Stepper>
bool StepController::advance_by(Stepper& sim, double dt, StepReport* last) {
  const double start = sim.time(), target = start + dt;
  StepReport r;
  // Reached to round-off of the sub-steps, like the driver's end time.
  while (sim.time() < target - 1e-12 * std::abs(target)) {
    if (!step_until(sim, target, sim.time() == start ? dt : 0.0, r)) return false;
    if (last) *last = r;
  }
  return true;
}

}  // namespace pfem
