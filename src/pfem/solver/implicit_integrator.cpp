#include "pfem/solver/implicit_integrator.hpp"

#include "pfem/common/timing.hpp"
#include "pfem/solver/diagnostics.hpp"
#include "pfem/solver/newton_convergence.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>

namespace pfem {

NewmarkConstants newmark_constants(const TimeConfig& time) {
  if (time.scheme == TimeScheme::Newmark) return NewmarkConstants::newmark(time.newmark_beta, time.newmark_gamma);
  if (time.scheme == TimeScheme::Bossak) return NewmarkConstants::bossak(time.bossak_alpha);
  return NewmarkConstants::quasi_static();
}

ImplicitIntegrator::ImplicitIntegrator(const TimeConfig& time, const NewtonConfig& newton,
                                       bool jaumann)
    : scheme_(newmark_constants(time)),
      predictor_(time.predictor),
      rayleigh_mass_(time.rayleigh_mass),
      rayleigh_stiffness_(time.rayleigh_stiffness),
      newton_(newton),
      jaumann_(jaumann) {}

void ImplicitIntegrator::update_motion(const Vec2& du, double dt, Vec2& v, Vec2& a) const {
  if (scheme_.dynamic) {
    const Vec2 a_new = scheme_.acceleration(du, v, a, dt);
    v = scheme_.velocity(v, a, a_new, dt);
    a = a_new;
  } else {
    v = du / dt;
    a.setZero();
  }
}

void ImplicitIntegrator::predict(Increment& inc) const {
  const Particles& P = inc.model->particles;
  std::vector<Vec2>& du = inc.motion.du;
  const double dt = inc.dt;
  for (std::size_t i = 0; i < P.size(); ++i)
    for (int c = 0; c < 2; ++c) {
      if (inc.dofs.eq[2 * i + c] < 0) continue;
      if (predictor_ == Predictor::Previous && inc.last_dt > 0)
        du[i][c] = (*inc.previous_increment)[i][c] * dt / inc.last_dt;
      else if (predictor_ == Predictor::Newmark && scheme_.dynamic)
        du[i][c] = dt * P.v[i][c] + (0.5 - scheme_.beta) * dt * dt * P.a[i][c];
      else
        du[i][c] = 0;
    }
}

// The Newton-Raphson loop of one increment: its iterates, line search and stall bookkeeping.
class NewtonLoop {
 public:
  NewtonLoop(ImplicitIntegrator& owner, Increment& inc)
      : o_(owner), inc_(inc), P_(inc.model->particles), n_(P_.size()), du_(inc.motion.du),
        convergence_(owner.newton_) {}

  StepReport run();

 private:
  // What the loop does after an evaluation: solve for a correction, evaluate a changed du
  // again (a line-search cut, or the best iterate of a stalled loop), or end.
  enum class Next { kSolve, kReevaluate, kConverged, kStop };
  // Assembles at the current du: residual, its norms, the trace line; kStop on a failure that
  // no line search can undo.
  Next evaluate(int it, IterationMeasures& m);
  // After the measures: convergence, stall acceptance, line search.
  Next decide(int it, const IterationMeasures& m);
  // Solves for the correction and applies it.
  bool correct(int it);
  void backtrack() {
    step_fraction_ *= 0.5;
    for (std::size_t i = 0; i < n_; ++i) du_[i] -= step_fraction_ * last_correction_[i];
    ++backtracks_;
    ++report_.line_search_cuts;
  }

  ImplicitIntegrator& o_;
  Increment& inc_;
  Particles& P_;
  const std::size_t n_;
  std::vector<Vec2>& du_;
  NewtonConvergence convergence_;
  StepReport report_;
  bool symmetric_ = true, material_symmetric_ = true;
  VectorX rhs_, delta_;
  std::vector<Vec2> fint_, du_eval_, du_prescribed_, last_correction_;
  bool linearise_first_ = false;
  // Backtracking line search (newton.line_search): when a full Newton correction increases the
  // residual norm or inverts an element, it is halved (up to kMaxBacktracks times) before the
  // next solve. With non-smooth, softening-prone tangents (powder cap/DP corners) the full step
  // can overshoot far from the converged state.
  static constexpr int kMaxBacktracks = 6;
  double accepted_res_ = std::numeric_limits<double>::infinity();
  int backtracks_ = 0;
  double step_fraction_ = 1;
  // newton.accept_residual: the best iterate so far (lowest relative residual that passes the
  // penetration and frozen-contact tests), and whether the loop is re-evaluating it.
  double best_rel_ = std::numeric_limits<double>::infinity();
  std::vector<Vec2> best_du_;
  bool final_eval_ = false;
  bool can_backtrack_ = false;
};

StepReport NewtonLoop::run() {
  const int32_t n_free = inc_.dofs.n_free;
  fint_.assign(n_, Vec2::Zero());
  inc_.residual.assign(n_, Vec2::Zero());
  for (const auto& m : inc_.model->materials)
    material_symmetric_ = material_symmetric_ && m.get()->symmetric_tangent();
  symmetric_ = material_symmetric_;
  rhs_.resize(n_free);
  delta_.resize(n_free);
  // With the zero predictor, a non-zero prescribed increment would be applied to the first row
  // of elements only (large local strains, a poor first tangent). Instead the first iteration is
  // linearised about the state at t_n: R_1 = R(0) - K(0) du_prescribed.
  du_prescribed_.assign(n_, Vec2::Zero());
  if (o_.predictor_ == Predictor::Zero)
    for (std::size_t i = 0; i < n_; ++i)
      for (int c = 0; c < 2; ++c)
        if (inc_.motion.prescribed[i][c] && inc_.in_mesh[i] && du_[i][c] != 0) {
          du_prescribed_[i][c] = du_[i][c];
          linearise_first_ = true;
        }
  du_eval_.resize(n_);
  last_correction_.assign(n_, Vec2::Zero());
  const int max_it = o_.newton_.max_iterations;
  for (int it = 1; it <= max_it + 1 + int(final_eval_); ++it) {
    IterationMeasures m;
    Next next = evaluate(it, m);
    if (next == Next::kSolve) next = decide(it, m);
    if (next == Next::kConverged) break;
    if (next == Next::kStop) return report_;
    if (next == Next::kReevaluate) continue;
    if (!correct(it)) return report_;
  }
  // The loop can also end on a line-search cut in its last iteration.
  if (!report_.converged && report_.message.empty())
    report_.message = fmt::format("Newton did not converge in {} iterations (residual {:.3e}, "
                                  "last correction halved by the line search)",
                                  max_it, report_.residual);
  return report_;
}

NewtonLoop::Next NewtonLoop::evaluate(int it, IterationMeasures& m) {
  const NewmarkConstants& s = o_.scheme_;
  const double dt = inc_.dt;
  const auto t_asm = Clock::now();
  const bool linearised = linearise_first_ && it == 1;
  const int freeze_after = o_.newton_.contact_freeze_after;
  const bool freeze_contacts = freeze_after > 0 && it > freeze_after;
  for (std::size_t i = 0; i < n_; ++i)
    du_eval_[i] = linearised ? Vec2(du_[i] - du_prescribed_[i]) : du_[i];
  std::vector<Vec2> v_new(n_), a_new(n_);
  for (std::size_t i = 0; i < n_; ++i) {
    if (s.dynamic) {
      a_new[i] = s.acceleration(du_[i], P_.v[i], P_.a[i], dt);
      v_new[i] = s.velocity(P_.v[i], P_.a[i], a_new[i], dt);
    } else {
      a_new[i].setZero();
      v_new[i] = du_[i] / dt;
    }
  }
  Assembler& A = o_.assembler_;
  const AssemblyFailure failure = A.assemble(it, du_eval_, v_new, du_prescribed_, linearised,
                                             freeze_contacts, *inc_.contact, *inc_.gauss_new, fint_);
  symmetric_ = material_symmetric_ && A.interfaces_symmetric();
  // The previous iterate can be backtracked to unless it was the linearised first one (its
  // residual measures another function).
  can_backtrack_ = o_.newton_.line_search && it > 1 && !(linearise_first_ && it == 2) &&
                   backtracks_ < kMaxBacktracks;
  if (failure.any) {
    inc_.times->assemble += seconds_since(t_asm);
    if (can_backtrack_) {
      backtrack();
      return Next::kReevaluate;
    }
    report_.message =
        failure.material.empty()
            ? fmt::format("inverted element in Newton iteration {}{}", it,
                          describe_inverted_element(
                              *inc_.model, *inc_.mesh.triangles, *inc_.mesh.triangle_body,
                              failure.inverted,
                              failure.inverted < inc_.mesh.triangles->size()
                                  ? A.geometry(failure.inverted).area
                                  : 0.0,
                              du_eval_))
            : fmt::format("Newton iteration {}: {}", it, failure.material);
    return Next::kStop;
  }
  // Residual R = F_ext - F_int - M((1 - alpha_B) a_{n+1} + alpha_B a_n) - a_R M v (eq. 2.19).
  const double rayleigh_a = o_.rayleigh_mass_;
  const double c_acc = s.mass_coefficient(dt), c_vel = s.damping_coefficient(dt);
  SparseMatrix& K = A.matrix();
  const std::vector<int32_t>& diagonal = A.diagonal();
  std::vector<Vec2>& residual = inc_.residual;
  double res = 0;
  Eigen::Vector2d ref_parts = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < n_; ++i) {
    Vec2 inertia = Vec2::Zero();
    const double mass = inc_.merging->moving_mass(P_, i);
    if (s.dynamic && inc_.in_mesh[i])
      inertia = mass * ((1 - s.alpha_b) * a_new[i] + s.alpha_b * P_.a[i] + rayleigh_a * v_new[i]);
    residual[i] = inc_.in_mesh[i] ? Vec2(inc_.fext[i] - fint_[i] - inertia) : Vec2::Zero();
    ref_parts[0] += fint_[i].squaredNorm() + inertia.squaredNorm();
    ref_parts[1] += inc_.fext[i].squaredNorm();
    for (int c = 0; c < 2; ++c) {
      const int32_t q = inc_.dofs.eq[2 * i + c];
      if (q < 0) continue;
      rhs_[q] = residual[i][c];
      res += residual[i][c] * residual[i][c];
      if (diagonal[q] >= 0) K.valuePtr()[diagonal[q]] += mass * (c_acc + rayleigh_a * c_vel);
    }
  }
  const double ref = std::sqrt(std::max(ref_parts[0], ref_parts[1]));
  res = std::sqrt(res);
  inc_.times->assemble += seconds_since(t_asm);
  m.iteration = it;
  m.linearised = linearised;
  m.after_linearised = linearise_first_ && it == 2;
  m.rel_res = ref > 0 ? res / ref : res;
  m.res = res;
  m.correction = report_.displacement;
  m.pen_change = inc_.contact->penetration_change();
  m.no_equations = inc_.dofs.n_free == 0;
  report_.residual = m.rel_res;
  report_.iterations = it - 1;
  if (!std::isfinite(m.rel_res)) {
    report_.message = "non-finite residual";
    return Next::kStop;
  }
  // Force the frozen contact states add to the laws' own, relative to the force scale.
  const double frozen2 = A.frozen_force2();
  m.frozen_rel = frozen2 == 0 ? 0.0
                 : ref > 0    ? std::sqrt(frozen2) / ref
                              : std::numeric_limits<double>::infinity();
  if (o_.newton_.trace)
    print_newton_trace({inc_.t_n + dt, dt, it, m.rel_res, report_.displacement, ref,
                        m.pen_change, freeze_contacts, m.frozen_rel},
                       P_, inc_.dofs, residual, inc_.contact->trial());
  return Next::kSolve;
}

NewtonLoop::Next NewtonLoop::decide(int it, const IterationMeasures& m) {
  const NewtonConfig& cfg = o_.newton_;
  if (convergence_.converged(m)) {
    report_.converged = true;
    return Next::kConverged;
  }
  const bool pen_ok = convergence_.penetration_settled(m);
  const bool frozen_ok = convergence_.frozen_acceptable(m);
  // Stalled Newton (newton.accept_residual): after max_iterations the best iterate is evaluated
  // once more and accepted if its residual is within accept_residual. The residual is that of
  // total equilibrium, so what is left is corrected in the next increment.
  const double accept_residual = cfg.accept_residual;
  if (final_eval_) {
    // The penetration test held when this iterate was recorded; measured now it would compare it
    // with the last (worse) iterate.
    report_.converged = m.rel_res <= accept_residual && frozen_ok;
    report_.stalled = report_.converged;
    if (!report_.converged)
      report_.message = fmt::format(
          "Newton did not converge in {} iterations (best iterate {:.3e}, re-evaluated {:.3e}; "
          "the frozen contact states add {:.3e})",
          cfg.max_iterations, best_rel_, m.rel_res, m.frozen_rel);
    return report_.converged ? Next::kConverged : Next::kStop;
  }
  if (accept_residual > 0 && !m.linearised && m.rel_res < best_rel_ && pen_ok && frozen_ok) {
    best_rel_ = m.rel_res;
    best_du_ = du_;
  }
  if (accept_residual > 0 && it > cfg.max_iterations && best_rel_ <= accept_residual) {
    du_ = best_du_;
    final_eval_ = true;
    return Next::kReevaluate;
  }
  if (can_backtrack_ && m.res > accepted_res_) {
    backtrack();
    return Next::kReevaluate;
  }
  accepted_res_ = m.linearised ? std::numeric_limits<double>::infinity() : m.res;
  backtracks_ = 0;
  step_fraction_ = 1;
  if (it > cfg.max_iterations) {
    report_.message = fmt::format("Newton did not converge in {} iterations (residual {:.3e})",
                                  cfg.max_iterations, m.rel_res);
    if (!frozen_ok)
      report_.message +=
          fmt::format("; the frozen contact states add {:.3e} to it, above the accepted {:.3e}",
                      m.frozen_rel, convergence_.frozen_limit());
    if (accept_residual > 0)
      report_.message += fmt::format("; best iterate {:.3e}, above accept_residual {:.3e}",
                                     best_rel_, accept_residual);
    return Next::kStop;
  }
  return Next::kSolve;
}

bool NewtonLoop::correct(int it) {
  Assembler& A = o_.assembler_;
  const auto t_solve = Clock::now();
  const bool ok = o_.solver_.factorize_and_solve(A.matrix(), symmetric_, rhs_, delta_,
                                                 it == 1 && A.structure_changed());
  inc_.times->solve += seconds_since(t_solve);
  report_.backend = o_.solver_.last_backend();
  if (!ok) {
    report_.message = o_.solver_.message() +
                      describe_weakest_equation(*inc_.model, *inc_.mesh.triangles,
                                                inc_.contact->elements(), A.matrix(),
                                                A.diagonal(), inc_.dofs.eq);
    return false;
  }
  const std::vector<int32_t>& eq = inc_.dofs.eq;
  double dnorm = 0;
  for (std::size_t i = 0; i < n_; ++i)
    for (int c = 0; c < 2; ++c) {
      const int32_t q = eq[2 * i + c];
      if (q < 0) continue;
      du_[i][c] += delta_[q];
      dnorm += delta_[q] * delta_[q];
    }
  for (std::size_t i = 0; i < n_; ++i)
    for (int c = 0; c < 2; ++c) {
      const int32_t q = eq[2 * i + c];
      last_correction_[i][c] = q < 0 ? 0.0 : delta_[q];
    }
  double du_norm_ref = 0;
  for (std::size_t i = 0; i < n_; ++i) du_norm_ref += du_[i].squaredNorm();
  report_.displacement = std::sqrt(dnorm) / std::max(std::sqrt(du_norm_ref), 1e-300);
  return true;
}

StepReport ImplicitIntegrator::solve(Increment& inc) {
  predict(inc);
  const auto t_asm = Clock::now();
  const double c_vel = scheme_.damping_coefficient(inc.dt);
  assembler_.begin_increment(*inc.model, inc.mesh, *inc.contact, inc.dofs, inc.dt, jaumann_,
                             scheme_.dynamic ? rayleigh_stiffness_ : 0.0, c_vel);
  inc.times->assemble += seconds_since(t_asm);
  solver_.set_policy(newton_.linear_solver);
  inc.contact->begin_increment();
  inc.gauss_new->resize(inc.mesh.triangles->size());
  NewtonLoop loop(*this, inc);
  return loop.run();
}

}  // namespace pfem
