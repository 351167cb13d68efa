#include "pfem/contact/contact_state.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace pfem {

InterfaceStats ContactState::rebuild(Model& model, const std::vector<uint8_t>* skip,
                                     bool free_particle_contact) {
  InterfaceInput in;
  in.x = &model.particles.x;
  in.h = &model.particles.h;
  in.entity = &model.particles.body;
  in.pairs = &model.contacts;
  in.analysis = model.analysis;
  in.thickness = model.thickness;
  in.free = &model.particles.is_free;
  in.free_particle_contact = free_particle_contact;
  in.skip = skip;
  for (std::size_t b = 0; b < model.bodies.size(); ++b)
    in.boundaries.push_back({int32_t(b), model.bodies[b].boundary_edges});
  for (const Tool& t : model.tools) {
    in.boundaries.push_back({t.entity, t.edges});
    boundary_normals(model.particles.x, t.edges, model.particles.normal);
  }
  // Coulomb stick memory across the rebuild: an element that reappears with the same apex and
  // base (p, q1, q2) keeps its converged tangential stress exactly; otherwise a sticking contact
  // would lose part of its tangential force at every rebuild and creep. Pseudo-stress sigma_T is
  // proportional to the traction (force / contact area), so it carries over unchanged.
  struct Carried {
    std::array<int32_t, 3> nodes;
    double sigma_t;
  };
  // Key: the three node ids folded into 64 bits; the stored ids resolve any collision.
  auto key_of = [](const InterfaceElement& el) {
    return (uint64_t(uint32_t(el.p)) << 42) ^ (uint64_t(uint32_t(el.q1)) << 21) ^
           uint64_t(uint32_t(el.q2));
  };
  std::unordered_multimap<uint64_t, Carried> carried;
  if (sigma_t_.size() == elements_.size()) {
    carried.reserve(elements_.size());
    for (std::size_t k = 0; k < elements_.size(); ++k)
      if (sigma_t_[k] != 0.0)
        carried.emplace(key_of(elements_[k]),
                        Carried{{elements_[k].p, elements_[k].q1, elements_[k].q2}, sigma_t_[k]});
  }
  InterfaceStats stats;
  elements_ = build_contact_interface(in, &stats);
  overlaps_ = stats.overlaps;
  // Elements that are new: interpolate the tangential stress carried by the particles.
  const Particles& P = model.particles;
  sigma_t_.assign(elements_.size(), 0.0);
  for (std::size_t k = 0; k < elements_.size(); ++k) {
    const InterfaceElement& el = elements_[k];
    bool found = false;
    const auto range = carried.equal_range(key_of(el));
    for (auto it = range.first; it != range.second && !found; ++it)
      if (it->second.nodes == std::array<int32_t, 3>{el.p, el.q1, el.q2}) {
        sigma_t_[k] = it->second.sigma_t;
        found = true;
      }
    if (found) continue;
    // Traction on the base entity is +sigma_T T; on the apex entity -sigma_T T.
    const double on_base =
        0.5 * (P.contact_traction[el.q1] + P.contact_traction[el.q2]).dot(el.tangent);
    const double on_apex = -P.contact_traction[el.p].dot(el.tangent);
    sigma_t_[k] = 0.5 * (on_base + on_apex);
  }
  return stats;
}

void ContactState::begin_increment() {
  const std::size_t ni = elements_.size();
  eps_.assign(ni, 0.0);
  eps_prev_.assign(ni, 0.0);
  sigma_t_new_.assign(ni, 0.0);
  mode_.assign(ni, ContactMode::kUnset);
  sigma_n_.assign(ni, 0.0);
  force_.assign(ni, Vec6::Zero());
}

void ContactState::begin_iteration() {
  trial_ = ContactStats{};
  trial_.elements = elements_.size();
  trial_.overlaps = overlaps_.size();
  pen_change_ = 0;
}

InterfaceResponse ContactState::evaluate(std::size_t k, const Model& model, const Vec6& du,
                                         double dt, bool freeze, int iteration,
                                         double* frozen_force) {
  const Particles& P = model.particles;
  const InterfaceElement& el = elements_[k];
  // Relative density of the powder side (Norton-Hoff kappa(eta)).
  const int32_t powder = model.is_tool_node(el.p) ? el.q1 : el.p;
  const double rho_ref = model.material_of_particle(powder).reference_density;
  const double eta = rho_ref > 0 ? P.state[powder][kDensityOffset] / rho_ref : 1.0;
  const InterfaceResponse r = interface_response(el, model.contacts[el.pair], du, dt, sigma_t_[k],
                                                 eta, &mode_[k], freeze, frozen_force);
  eps_[k] = r.eps_n;
  sigma_t_new_[k] = r.sigma_t;
  sigma_n_[k] = r.sigma_n;
  force_[k] = r.force;
  // Spacing of the apex; an isolated free particle has none (h = 0): the base length.
  const double h_p = P.h[el.p] > 0 ? P.h[el.p] : el.hc;
  if (iteration > 1)
    pen_change_ = std::max(pen_change_, std::abs(r.eps_n - eps_prev_[k]) * el.hc /
                                            std::max(h_p, 1e-300));
  eps_prev_[k] = r.eps_n;
  if (r.active) {
    ++trial_.active;
    trial_.sliding += r.sliding;
    const double pen = -el.hc * r.eps_n;
    trial_.max_penetration = std::max(trial_.max_penetration, pen);
    trial_.max_penetration_ratio =
        std::max(trial_.max_penetration_ratio, pen / std::max(h_p, 1e-300));
  }
  return r;
}

void ContactState::commit(Model& model) {
  stats_ = trial_;
  sigma_t_ = sigma_t_new_;
  update_nodal_tractions(model);
}

void ContactState::update_nodal_tractions(Model& model) const {
  // Traction on each particle's entity, weighted mean over its interface elements (the contact
  // state is rebuilt from the gaps every increment, so no increment is smoothed).
  Particles& P = model.particles;
  const std::size_t n = P.size();
  std::vector<double> wsum(n, 0.0), normal_force(n, 0.0);
  std::fill(P.contact_traction.begin(), P.contact_traction.end(), Vec2::Zero());
  std::fill(P.contact_pressure.begin(), P.contact_pressure.end(), 0.0);
  for (std::size_t k = 0; k < elements_.size(); ++k) {
    const InterfaceElement& el = elements_[k];
    const Vec2 on_base = sigma_n_[k] * el.normal + sigma_t_[k] * el.tangent;
    const double w = el.weight;
    P.contact_traction[el.q1] += w * on_base;
    P.contact_traction[el.q2] += w * on_base;
    P.contact_traction[el.p] -= w * on_base;
    wsum[el.q1] += w, wsum[el.q2] += w, wsum[el.p] += w;
    // Compressive normal force on each node (the apex is pushed along +N, the base along -N).
    const Vec6& f = force_[k];
    normal_force[el.p] -= f.segment<2>(0).dot(el.normal);
    normal_force[el.q1] += f.segment<2>(2).dot(el.normal);
    normal_force[el.q2] += f.segment<2>(4).dot(el.normal);
  }
  for (std::size_t i = 0; i < n; ++i)
    if (wsum[i] > 0) P.contact_traction[i] /= wsum[i];
  // Nodal contact pressure = normal contact force / tributary boundary area, counting the
  // halves of the boundary edges whose two ends are both in contact.
  std::vector<double> area(n, 0.0);
  auto add_edges = [&](const std::vector<std::array<int32_t, 2>>& edges) {
    for (const auto& e : edges) {
      if (!(normal_force[e[0]] > 0 && normal_force[e[1]] > 0)) continue;
      const double L = (P.x[e[1]] - P.x[e[0]]).norm();
      if (model.analysis == AnalysisType::Axisymmetric) {
        // Consistent share of the revolved edge, integral of N_a 2 pi r ds (pi L^2 / 3 for a
        // node on the axis, not half the edge's mean-radius area).
        const double r0 = P.x[e[0]].x(), r1 = P.x[e[1]].x();
        area[e[0]] += 2 * M_PI * L * (2 * r0 + r1) / 6.0;
        area[e[1]] += 2 * M_PI * L * (r0 + 2 * r1) / 6.0;
      } else {
        area[e[0]] += 0.5 * L * model.thickness;
        area[e[1]] += 0.5 * L * model.thickness;
      }
    }
  };
  for (const Body& b : model.bodies) add_edges(b.boundary_edges);
  for (const Tool& t : model.tools) add_edges(t.edges);
  for (std::size_t i = 0; i < n; ++i)
    P.contact_pressure[i] = area[i] > 0 ? normal_force[i] / area[i] : 0.0;
}

}  // namespace pfem
