#include "pfem/solver/diagnostics.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace pfem {

void WarningLog::warn_once(const std::string& key, const std::string& message, double time) {
  if (std::find(keys_.begin(), keys_.end(), key) != keys_.end()) return;
  keys_.push_back(key);
  messages_.push_back(fmt::format("t = {:.6g} s: {}", time, message));
}

std::string describe_inverted_element(const Model& model, const std::vector<Triangle>& triangles,
                                      const std::vector<int32_t>& triangle_body, std::size_t e,
                                      double area, const std::vector<Vec2>& du) {
  if (e >= triangles.size()) return "";
  const Particles& P = model.particles;
  const Triangle& t = triangles[e];
  double h = 0, step = 0;
  for (int a = 0; a < 3; ++a) {
    h += P.h[t[a]] / 3;
    step = std::max(step, du[t[a]].norm());
  }
  const Vec2 c = (P.x[t[0]] + P.x[t[1]] + P.x[t[2]]) / 3;
  std::string s = fmt::format(" (element {} of body '{}' at ({:.4g}, {:.4g}): area {:.3g}", e,
                              model.bodies[triangle_body[e]].name, c[0], c[1], area);
  if (h > 0)
    s += fmt::format(" = {:.3g} h^2, largest node increment {:.3g} h, h = {:.3g})",
                     area / (h * h), step / h, h);
  else
    s += fmt::format(", largest node increment {:.3g})", step);
  return s;
}

std::string describe_weakest_equation(const Model& model, const std::vector<Triangle>& triangles,
                                      const std::vector<InterfaceElement>& interface,
                                      const SparseMatrix& K, const std::vector<int32_t>& diagonal,
                                      const std::vector<int32_t>& eq) {
  // A singular tangent is an equation without stiffness: a particle held by no triangle and no
  // closed contact, or a patch of elements that carry nothing (powder at zero stress). The free
  // equation with the smallest diagonal, relative to the median, says where to look.
  const Particles& P = model.particles;
  std::vector<double> d;
  d.reserve(diagonal.size());
  for (int32_t q : diagonal)
    if (q >= 0) d.push_back(std::abs(K.valuePtr()[q]));
  if (d.empty()) return "";
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  const double median = d[d.size() / 2];
  std::size_t weakest_i = P.size();
  int weakest_c = 0;
  double weakest = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < P.size(); ++i)
    for (int c = 0; c < 2; ++c) {
      const int32_t q = eq[2 * i + c];
      if (q < 0 || diagonal[q] < 0) continue;
      const double v = std::abs(K.valuePtr()[diagonal[q]]);
      if (v < weakest) {
        weakest = v;
        weakest_i = i;
        weakest_c = c;
      }
    }
  if (weakest_i >= P.size()) return "";
  std::size_t in_triangles = 0, in_interface = 0;
  for (const Triangle& t : triangles)
    for (int a = 0; a < 3; ++a) in_triangles += t[a] == int32_t(weakest_i);
  for (const InterfaceElement& el : interface)
    in_interface += el.p == int32_t(weakest_i) || el.q1 == int32_t(weakest_i) ||
                    el.q2 == int32_t(weakest_i);
  const int32_t entity = P.body[weakest_i];
  const std::size_t nb = model.bodies.size();
  const std::string owner =
      entity >= 0 && std::size_t(entity) < nb
          ? fmt::format("body '{}'", model.bodies[entity].name)
          : (entity >= 0 && std::size_t(entity) - nb < model.tools.size()
                 ? fmt::format("tool '{}'", model.tools[std::size_t(entity) - nb].name)
                 : std::string("no body"));
  return fmt::format(
      "; weakest equation: particle {} of {} at ({:.4g}, {:.4g}), {} component, diagonal {:.3g} "
      "= {:.3g} x the median; it is in {} triangle(s) and {} interface element(s)",
      weakest_i, owner, P.x[weakest_i][0], P.x[weakest_i][1], weakest_c == 0 ? "x" : "y",
      weakest, median > 0 ? weakest / median : 0.0, in_triangles, in_interface);
}

void print_newton_trace(const NewtonTraceLine& line, const Particles& P, const DofMap& dofs,
                        const std::vector<Vec2>& residual, const ContactStats& contact) {
  // Where the largest free nodal residual is: the particle that keeps Newton from converging.
  const std::size_t n = P.size();
  std::size_t worst = n;
  double worst2 = -1;
  for (std::size_t i = 0; i < n; ++i) {
    double r2 = 0;
    for (int c = 0; c < 2; ++c)
      if (dofs.eq[2 * i + c] >= 0) r2 += residual[i][c] * residual[i][c];
    if (r2 > worst2) {
      worst2 = r2;
      worst = i;
    }
  }
  const double ref = line.ref;
  const std::string where =
      worst < n ? fmt::format(", largest at particle {} ({:.4g}, {:.4g}): {:.3e}", worst,
                              P.x[worst][0], P.x[worst][1],
                              ref > 0 ? std::sqrt(worst2) / ref : std::sqrt(worst2))
                : std::string();
  std::fprintf(stderr,
               "newton: t = %.9g dt = %.3g it %d: residual %.3e correction %.3e contacts "
               "%zu active %zu sliding, penetration change %.3e%s%s\n",
               line.t_new, line.dt, line.iteration, line.rel_res, line.correction, contact.active,
               contact.sliding, line.pen_change, where.c_str(),
               line.frozen ? fmt::format(", contacts frozen (add {:.3e})", line.frozen_rel).c_str()
                           : "");
}

std::string check_finite_state(const Model& model, const std::vector<int32_t>& triangle_body,
                               const std::vector<StateVec>& gauss_new) {
  for (std::size_t e = 0; e < triangle_body.size(); ++e)
    if (!gauss_new[e].allFinite())
      return fmt::format("element {} ({}): the material returned a non-finite state", e,
                         model.materials[model.bodies[triangle_body[e]].material]->type());
  return "";
}

std::string check_increment_size(const Model& model, const std::vector<uint8_t>& in_mesh,
                                 const std::vector<Vec2>& du, double max_increment_over_h) {
  if (!(max_increment_over_h > 0)) return "";
  const Particles& P = model.particles;
  const std::size_t n = P.size();
  std::size_t worst = n;
  double worst_ratio = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!in_mesh[i] || model.is_tool_node(static_cast<int32_t>(i))) continue;
    const double h = P.h[i] > 0 ? P.h[i] : model.initial_spacing;
    const double ratio = du[i].norm() / h;
    if (ratio > worst_ratio) worst_ratio = ratio, worst = i;
  }
  if (worst_ratio <= max_increment_over_h) return "";
  return fmt::format(
      "Newton converged to an increment of {:.3g} h at particle {} ({:.4g}, {:.4g}), above "
      "newton.max_increment_over_h = {:g}",
      worst_ratio, worst, P.x[worst][0], P.x[worst][1], max_increment_over_h);
}

void warn_beyond_full_density(const Model& model, const std::vector<Triangle>& triangles,
                              const std::vector<int32_t>& triangle_body,
                              const std::vector<StateVec>& gauss_new, double time,
                              WarningLog& log) {
  const Particles& P = model.particles;
  const std::size_t nb = model.bodies.size();
  std::vector<std::size_t> count(nb, 0);
  std::vector<double> worst(nb, 0.0);
  std::vector<std::size_t> worst_e(nb, 0);
  for (std::size_t e = 0; e < triangles.size(); ++e) {
    const int32_t b = triangle_body[e];
    const Material& mat = *model.materials[model.bodies[b].material];
    // Only a powder's reference density is a bound (an elastic body's is its own density).
    if (!mat.has_full_density()) continue;
    const double rho_ref = mat.reference_density;
    if (!(rho_ref > 0)) continue;
    const double eta = gauss_new[e][kDensityOffset] / rho_ref;
    if (eta > 1 + 1e-9) {
      ++count[b];
      if (eta > worst[b]) worst[b] = eta, worst_e[b] = e;
    }
  }
  for (std::size_t b = 0; b < nb; ++b) {
    if (count[b] == 0) continue;
    // Where: a relative density far above 1 is usually a crushed triangle, not powder.
    const Triangle& t = triangles[worst_e[b]];
    const Vec2 c = (P.x[t[0]] + P.x[t[1]] + P.x[t[2]]) / 3;
    log.warn_once("full-density:" + model.bodies[b].name,
                  fmt::format("body '{}' ({}): the relative density exceeds 1 (denser than "
                              "reference_density) at {} Gauss point(s), up to {:.4f} (element "
                              "{} at ({:.4g}, {:.4g})); the density-hardening law is used "
                              "beyond full density there",
                              model.bodies[b].name, model.materials[model.bodies[b].material]->type(),
                              count[b], worst[b], worst_e[b], c[0], c[1]),
                  time);
  }
}

void check_contact_time_step(const Model& model, const ParticleMerging& merging,
                             const ContactState& contact, double dt, double time,
                             WarningLog& log) {
  const Particles& P = model.particles;
  for (std::size_t k = 0; k < contact.size(); ++k) {
    if (!(contact.sigma_n()[k] < 0)) continue;
    const InterfaceElement& el = contact.elements()[k];
    // Contact spring on the apex: f_p = w K_N / h_c^2 per unit normal approach (the virtual
    // element, interface_kernel.hpp); mass: the reduced mass of apex and base (a tool node has no
    // mass and stands for an infinitely heavy side).
    const ContactPairConfig& pair = model.contacts[el.pair];
    const double k_c = pair.normal_penalty * el.weight / (el.hc * el.hc);
    const double m_apex = merging.moving_mass(P, el.p);
    const double m_base =
        (1 - el.xi) * merging.moving_mass(P, el.q1) + el.xi * merging.moving_mass(P, el.q2);
    double inv_m = 0;
    if (m_apex > 0) inv_m += 1 / m_apex;
    if (m_base > 0) inv_m += 1 / m_base;
    if (!(inv_m > 0)) continue;
    const double omega_dt = std::sqrt(k_c * inv_m) * dt;
    if (omega_dt <= kMaxContactOmegaDt) continue;
    const double ratio = kMaxContactOmegaDt / omega_dt;
    log.warn_once("contact-dt:" + pair.json_path,
                  fmt::format("{}: contact {} - {} is stiff for the time step (omega_c dt = {:.3g} "
                              "> {}, the contact oscillation lasts {:.2g} increments): with the "
                              "Newmark scheme (no numerical dissipation) impacts can chatter and "
                              "gain energy. Use time.scheme \"bossak\", or dt <= {:.3g} s, or "
                              "normal_penalty <= {:.3g} MPa",
                              pair.json_path, pair.a, pair.b, omega_dt, kMaxContactOmegaDt,
                              2 * M_PI / omega_dt, dt * ratio, pair.normal_penalty * ratio * ratio),
                  time);
  }
}

}  // namespace pfem
