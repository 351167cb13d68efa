// What the engine tells a user about an increment: why it failed (an inverted element, the
// weakest equation of a singular tangent), per-iteration Newton traces, checks of a converged
// increment that reject it, and warnings raised once per kind.
#pragma once
#include "pfem/contact/contact_state.hpp"
#include "pfem/fem/triangle_kernel.hpp"
#include "pfem/model/model.hpp"
#include "pfem/model/particle_merging.hpp"
#include "pfem/solver/sparse_system.hpp"

#include <string>
#include <vector>

namespace pfem {

// Warnings of a run, each kind (key) once, oldest first, stamped with the time.
class WarningLog {
 public:
  void warn_once(const std::string& key, const std::string& message, double time);
  const std::vector<std::string>& messages() const { return messages_; }

 private:
  std::vector<std::string> messages_, keys_;
};

// Where an inverted element is and how it compares with the particle spacing: a tiny element
// (crowded particles) inverts under a small increment, a normal one only under a large
// correction. Empty for e out of range.
std::string describe_inverted_element(const Model& model, const std::vector<Triangle>& triangles,
                                      const std::vector<int32_t>& triangle_body, std::size_t e,
                                      double area, const std::vector<Vec2>& du);

// For a failed factorisation: the free equation with the smallest stiffness (particle, body,
// position, component, its diagonal against the median, and what holds it).
std::string describe_weakest_equation(const Model& model, const std::vector<Triangle>& triangles,
                                      const std::vector<InterfaceElement>& interface,
                                      const SparseMatrix& K, const std::vector<int32_t>& diagonal,
                                      const std::vector<int32_t>& eq);

// One line per Newton iteration on stderr (newton.trace): residual, correction, contact state,
// and the particle with the largest free residual.
struct NewtonTraceLine {
  double t_new = 0, dt = 0;
  int iteration = 0;
  double rel_res = 0, correction = 0, ref = 0, pen_change = 0;
  bool frozen = false;
  double frozen_rel = 0;
};
void print_newton_trace(const NewtonTraceLine& line, const Particles& P, const DofMap& dofs,
                        const std::vector<Vec2>& residual, const ContactStats& contact);

// Checks of a converged increment: a message when it must be rejected (and cut back), empty
// otherwise. A material state that is not finite (an internal variable the forces do not see)
// must not be smoothed to the particles.
std::string check_finite_state(const Model& model, const std::vector<int32_t>& triangle_body,
                               const std::vector<StateVec>& gauss_new);
// newton.max_increment_over_h: Newton can land on a distant root (a particle squirted along a
// wall), which the remeshing would then take as the real motion.
std::string check_increment_size(const Model& model, const std::vector<uint8_t>& in_mesh,
                                 const std::vector<Vec2>& du, double max_increment_over_h);

// A powder denser than its full (reference) density has left the admissible domain: the
// density laws are extrapolated there. Warned once per body, with the densest element.
void warn_beyond_full_density(const Model& model, const std::vector<Triangle>& triangles,
                              const std::vector<int32_t>& triangle_body,
                              const std::vector<StateVec>& gauss_new, double time,
                              WarningLog& log);

// omega_c dt above which the trapezoidal rule no longer resolves the contact oscillation
// (period < pi increments): the contact opens and closes from one increment to the next.
constexpr double kMaxContactOmegaDt = 2.0;
// Warns (once per pair) when a closed contact is too stiff for dt under the Newmark scheme
// without dissipation.
void check_contact_time_step(const Model& model, const ParticleMerging& merging,
                             const ContactState& contact, double dt, double time,
                             WarningLog& log);

}  // namespace pfem
