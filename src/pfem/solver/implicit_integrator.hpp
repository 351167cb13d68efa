// Implicit time integration (SPEC §3, Cuadro 2.1): quasi-static, Newmark or Bossak equilibrium
// at t_n + dt, solved for the displacement increment by Newton-Raphson on the assembled tangent
// with a sparse direct solver. Options: the predictor, a linearised first iteration for
// prescribed motion, a backtracking line search, frozen contact states, and the acceptance of a
// stalled loop (newton.accept_residual).
#pragma once
#include "pfem/config/solver_settings.hpp"
#include "pfem/solver/assembler.hpp"
#include "pfem/solver/newmark_constants.hpp"
#include "pfem/solver/sparse_system.hpp"
#include "pfem/solver/time_integrator.hpp"

namespace pfem {

class ImplicitIntegrator : public TimeIntegrator {
 public:
  ImplicitIntegrator(const TimeConfig& time, const NewtonConfig& newton, bool jaumann);

  bool dynamic() const override { return scheme_.dynamic; }
  bool dissipative() const override {
    return scheme_.alpha_b != 0 || rayleigh_mass_ > 0 || rayleigh_stiffness_ > 0;
  }
  StepReport solve(Increment& inc) override;
  void update_motion(const Vec2& du, double dt, Vec2& v, Vec2& a) const override;

  const NewmarkConstants& constants() const { return scheme_; }

 private:
  friend class NewtonLoop;
  // Initial guess of the free components (Cuadro 2.1 step 3).
  void predict(Increment& inc) const;

  NewmarkConstants scheme_;
  Predictor predictor_ = Predictor::Zero;
  double rayleigh_mass_ = 0, rayleigh_stiffness_ = 0;
  NewtonConfig newton_;
  bool jaumann_ = false;
  // Kept across increments: the pattern (while the mesh is unchanged) and the solver's analysis.
  Assembler assembler_;
  LinearSolver solver_;
};

// The scheme the time settings name (quasi_static, newmark, bossak).
NewmarkConstants newmark_constants(const TimeConfig& time);

}  // namespace pfem
