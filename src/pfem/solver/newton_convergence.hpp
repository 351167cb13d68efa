// When a Newton iterate stands (Cuadros 3.9/3.12/3.14): the residual or the correction is small
// enough, the contact penetration has settled, and frozen contact states add little.
#pragma once
#include "pfem/config/solver_settings.hpp"

#include <cmath>

namespace pfem {

// What one iteration measured.
struct IterationMeasures {
  int iteration = 0;
  bool linearised = false;        // the first iteration, linearised about t_n
  bool after_linearised = false;  // the iteration after that one (its correction answers another residual)
  double rel_res = 0;             // residual norm relative to the force scale
  double res = 0;                 // absolute residual norm
  double correction = 0;          // last correction relative to the increment
  double pen_change = 0;          // change of penetration relative to h
  double frozen_rel = 0;          // force added by frozen contact states, relative
  bool no_equations = false;
};

class NewtonConvergence {
 public:
  explicit NewtonConvergence(const NewtonConfig& c) : c_(c) {}

  bool penetration_settled(const IterationMeasures& m) const {
    return m.pen_change <= c_.penetration_tolerance;
  }
  // Frozen contact states: the step stands only if the laws' own residual is small too.
  bool frozen_acceptable(const IterationMeasures& m) const {
    return m.frozen_rel <= frozen_limit();
  }
  double frozen_limit() const { return std::sqrt(c_.residual_tolerance); }

  bool converged(const IterationMeasures& m) const {
    const bool res_ok = m.rel_res <= c_.residual_tolerance || m.res < 1e-300;
    const bool du_ok = m.iteration > 1 && m.correction <= c_.displacement_tolerance &&
                       m.rel_res <= std::sqrt(c_.residual_tolerance);
    // A correction at round-off level means the residual is round-off too, even when every
    // force is so small (free flight without loads) that its relative size looks large. Not
    // after the linearised first iteration: its correction answers another residual, and is
    // exactly zero when nothing couples to the prescribed motion at t_n (a tool that only
    // touches the body within the step), while the residual at the moved tool is not.
    const bool roundoff = m.iteration > 1 && !m.after_linearised && m.correction <= 1e-13;
    return !m.linearised && (res_ok || du_ok || roundoff || m.no_equations) &&
           penetration_settled(m) && frozen_acceptable(m);
  }

 private:
  NewtonConfig c_;
};

}  // namespace pfem
