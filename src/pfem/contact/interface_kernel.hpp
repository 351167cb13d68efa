// Interface-element kernel (SPEC §5, monograph §3.4.5-3.4.9): the interface element acts as a
// penalty "material" on a virtual element of height h_c over the base segment q1-q2, so that
// h_c * eps_N is exactly the linearised signed gap (the SPEC erratum on eqs. 3.55/3.60/3.62):
//   eps_N = gap0/h_c + N.(du_p - (1 - xi) du_q1 - xi du_q2)/h_c       (Cuadro 3.2)
//   eps_T = T.(du_p - (1 - xi) du_q1 - xi du_q2)/(2 h_c),  slip u_T = 2 h_c eps_T
// (the tangential strain T.de.N of the virtual element without its base-rotation part, so that
// a rigid rotation of two touching bodies produces no slip).
// Stresses: sigma_N = K_N eps_N when eps_N < 0 (else 0); friction per law. Nodal forces
// f = w (sigma_N b_N + 2 sigma_T b_T) with w the virtual element volume; dof order p, q1, q2.
#pragma once
#include "pfem/contact/friction_law.hpp"
#include "pfem/contact/interface_mesh.hpp"

namespace pfem {

struct InterfaceResponse {
  Vec6 force = Vec6::Zero();   // internal force (p, q1, q2)
  Mat6 tangent = Mat6::Zero();
  double eps_n = 0;            // normal strain (h_c eps_n = linearised gap)
  double sigma_n = 0;          // normal pseudo-stress (<= 0 in contact)
  double sigma_t = 0;          // tangential pseudo-stress
  double slip = 0;             // u_T of the step
  bool active = false;
  bool sliding = false;
  bool symmetric = true;
};

// du: increments of p, q1, q2. sigma_t_n: tangential stress carried from t_n (Coulomb stick
// memory). relative_density: eta of the powder at the contact (Norton-Hoff kappa(eta)).
// mode (optional): without freeze, or while unset, it receives the state the element's laws
// choose from this du; with freeze and a set mode the element keeps that state whatever the gap
// and the trial friction stress (the Newton loop freezes the states when they cycle,
// simulation.cpp). frozen_force: |f - f_own|, the force the frozen state adds to the one the
// laws would give (0 when not frozen).
InterfaceResponse interface_response(const InterfaceElement& el, const ContactPairConfig& pair,
                                     const Vec6& du, double dt, double sigma_t_n,
                                     double relative_density, ContactMode* mode = nullptr,
                                     bool freeze = false, double* frozen_force = nullptr);

// Inelastic landing of free particles (dynamic runs, after the velocity update of a converged
// increment). A penalty contact that closes within one increment stops the particle in that
// increment (omega_c dt >> 1): the Newmark/Bossak update then stores the contact impulse as an
// acceleration a_{n+1} ~ v / dt, and the next increment's average of a_n and a_{n+1} applies
// half of it again after the contact has opened, which throws the particle off with more energy
// than it came with. A body node spreads that impulse into its continuum; a free particle has
// none. So a free particle that is the apex of an element in contact at t_{n+1}
// (sigma_n[k] < 0) keeps no normal velocity and no normal acceleration relative to the element's
// base (its projection point): a perfectly inelastic normal impact, as for a lump of powder. The
// tangential motion is left to the friction law.
void settle_free_particles(const std::vector<InterfaceElement>& elements,
                           const std::vector<double>& sigma_n, const std::vector<uint8_t>& is_free,
                           std::vector<Vec2>& v, std::vector<Vec2>& a);

}  // namespace pfem
