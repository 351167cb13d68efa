#include "pfem/contact/interface_kernel.hpp"

#include "pfem/common/assert.hpp"

#include <algorithm>

#include <cmath>

namespace pfem {

InterfaceResponse interface_response(const InterfaceElement& el, const ContactPairConfig& pair,
                                     const Vec6& du, double dt, double sigma_t_n,
                                     double relative_density, ContactMode* mode, bool freeze,
                                     double* frozen_force) {
  // The element comes from build_contact_interface: a base of positive length and unit normal.
  PFEM_ASSERT(el.hc > 0 && std::abs(el.normal.norm() - 1) < 1e-9 && std::isfinite(el.gap0),
              "interface_response: base segment of zero length, or no unit normal");
  InterfaceResponse r;
  const bool frozen = mode && freeze && *mode != ContactMode::kUnset;
  const double c[3] = {1.0, -(1.0 - el.xi), -el.xi};  // weights of p, q1, q2 in du_p - du_proj
  Vec6 bN, bT;
  for (int a = 0; a < 3; ++a) {
    bN.segment<2>(2 * a) = c[a] * el.normal / el.hc;
    bT.segment<2>(2 * a) = c[a] * el.tangent / (2 * el.hc);
  }
  r.eps_n = el.gap0 / el.hc + bN.dot(du);
  const double eps_t = bT.dot(du);
  r.slip = 2 * el.hc * eps_t;
  // Open gap: no force, no stiffness (contact released). A closed gap (eps_N = 0 exactly, bodies
  // just touching) keeps its stiffness, so that touching bodies are held in a quasi-static run.
  // A frozen state keeps the element open or closed whatever the gap.
  const bool open = frozen ? *mode == ContactMode::kOpen : r.eps_n > 0;
  ContactMode chosen = ContactMode::kOpen;
  if (!open) {
    r.active = true;
    chosen = ContactMode::kStick;
    const double KN = pair.normal_penalty;
    r.sigma_n = KN * r.eps_n;
    Vec6 dsigma_t = Vec6::Zero();  // d sigma_T / d du
    if (pair.friction.model) {
      FrictionPoint point;
      point.sigma_n = r.sigma_n;
      point.normal_penalty = KN;
      point.tangent_penalty = pair.tangent_penalty;
      point.eps_t = eps_t;
      point.sigma_t_n = sigma_t_n;
      point.slip = r.slip;
      point.dt = dt;
      point.hc = el.hc;
      point.relative_density = relative_density;
      point.bN = &bN;
      point.bT = &bT;
      point.frozen = frozen ? mode : nullptr;
      const FrictionResponse f = pair.friction.model->respond(point);
      chosen = f.mode;
      r.sigma_t = f.sigma_t;
      dsigma_t = f.dsigma_t;
      r.sliding = f.sliding;
      r.symmetric = f.symmetric;
    }
    r.force = el.weight * (r.sigma_n * bN + 2 * r.sigma_t * bT);
    r.tangent = el.weight * (KN * bN * bN.transpose() + 2 * bT * dsigma_t.transpose());
  }
  if (mode && !frozen) *mode = chosen;
  if (frozen_force) {
    *frozen_force = 0;
    if (frozen) {
      const InterfaceResponse own =
          interface_response(el, pair, du, dt, sigma_t_n, relative_density);
      *frozen_force = (r.force - own.force).norm();
    }
  }
  return r;
}

void settle_free_particles(const std::vector<InterfaceElement>& elements,
                           const std::vector<double>& sigma_n, const std::vector<uint8_t>& is_free,
                           std::vector<Vec2>& v, std::vector<Vec2>& a) {
  PFEM_ASSERT(v.size() == a.size() && is_free.size() == v.size(),
              "settle_free_particles: one velocity, acceleration and free flag per particle");
  for (std::size_t k = 0; k < elements.size() && k < sigma_n.size(); ++k) {
    const InterfaceElement& el = elements[k];
    PFEM_ASSERT(std::size_t(el.p) < v.size() && std::size_t(el.q1) < v.size() &&
                    std::size_t(el.q2) < v.size(),
                "settle_free_particles: an element node is not a particle");
    if (!(sigma_n[k] < 0) || !is_free[el.p]) continue;
    const Vec2& N = el.normal;
    const Vec2 v_base = (1 - el.xi) * v[el.q1] + el.xi * v[el.q2];
    const Vec2 a_base = (1 - el.xi) * a[el.q1] + el.xi * a[el.q2];
    v[el.p] -= (v[el.p] - v_base).dot(N) * N;
    a[el.p] -= (a[el.p] - a_base).dot(N) * N;
  }
}

}  // namespace pfem
