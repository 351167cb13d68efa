#include "pfem/driver/step_controller.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>

namespace pfem {

std::string failure_category(const std::string& message) {
  std::string out;
  for (std::size_t i = 0; i < message.size();) {
    const char c = message[i];
    const bool starts_number = std::isdigit(static_cast<unsigned char>(c)) ||
                               ((c == '-' || c == '+' || c == '.') && i + 1 < message.size() &&
                                std::isdigit(static_cast<unsigned char>(message[i + 1])) &&
                                (i == 0 || !std::isalnum(static_cast<unsigned char>(message[i - 1]))));
    if (!starts_number) {
      out += c, ++i;
      continue;
    }
    ++i;
    while (i < message.size() && (std::isdigit(static_cast<unsigned char>(message[i])) ||
                                  message[i] == '.' || message[i] == 'e' ||
                                  ((message[i] == '-' || message[i] == '+') &&
                                   message[i - 1] == 'e')))
      ++i;
    out += '#';
  }
  return out;
}

StepController::StepController(const TimeConfig& time)
    : time_(time),
      dt_nominal_(time.dt_at(0.0)),
      dt_(dt_nominal_),
      min_dt_(time.min_dt > 0 ? time.min_dt
                              : time.min_stage_dt() / std::pow(2.0, time.max_cutbacks)) {}

double StepController::next_step(double t, double limit) {
  if (const double stage_dt = time_.dt_at(t); stage_dt != dt_nominal_) {
    dt_nominal_ = dt_ = stage_dt;
    successes_since_cut_ = 0;
  }
  const double stop = std::min(limit, time_.next_stage_after(t));
  double step = std::min(dt_, stop - t);
  // No sliver of a step left before the stop: take it with this one.
  if (stop - t - step < 1e-6 * dt_nominal_) step = stop - t;
  return step;
}

bool StepController::rejected(double t, std::size_t increment, double step,
                              const std::string& message) {
  ++cutbacks_;
  ++reasons_[failure_category(message)];
  dt_ = step / 2;
  successes_since_cut_ = 0;
  ++consecutive_cuts_;
  if (dt_ >= min_dt_ * (1 - 1e-12)) return true;
  failure_ = fmt::format(
      "increment {} at t = {:.6g} s failed at dt = {:.3g} s after {} consecutive cut-backs "
      "(min_dt {:.3g} s): {}",
      increment + 1, t, step, consecutive_cuts_, min_dt_, message);
  return false;
}

void StepController::accepted(double step) {
  consecutive_cuts_ = 0;
  last_step_ = step;
  // Grow the step back towards the nominal one after a run of successes.
  if (dt_ < dt_nominal_ && ++successes_since_cut_ >= 3) {
    dt_ = std::min(dt_nominal_, 2 * dt_);
    successes_since_cut_ = 0;
  }
}

}  // namespace pfem
