#include "pfem/solver/simulation.hpp"

#include <unordered_map>

#include "pfem/contact/interface_kernel.hpp"
#include "pfem/fem/fbar.hpp"
#include "pfem/fem/triangle_kernel.hpp"
#include "pfem/geometry/wall_overlap.hpp"

#include <Eigen/Geometry>
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <limits>
#include <unordered_map>

namespace pfem {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Newmark/Bossak constants (eqs. 2.56-2.57 and 2.68-2.78). Quasi-static: no inertia.
struct TimeScheme {
  bool dynamic = false;
  double beta = 0.25, gamma = 0.5, alpha_b = 0.0;
  static TimeScheme from(const TimeConfig& t) {
    TimeScheme s;
    if (t.scheme == "newmark") {
      s.dynamic = true;
      s.beta = t.newmark_beta;
      s.gamma = t.newmark_gamma;
    } else if (t.scheme == "bossak") {
      s.dynamic = true;
      s.alpha_b = t.bossak_alpha;
      s.gamma = 0.5 - s.alpha_b;                           // eq. 2.73
      s.beta = 0.25 * (1 - s.alpha_b) * (1 - s.alpha_b);  // eq. 2.73
    }
    return s;
  }
  // a_{n+1} = a0 du - a2 v_n - a3 a_n ; v_{n+1} = v_n + dt((1-gamma) a_n + gamma a_{n+1})
  Vec2 acceleration(const Vec2& du, const Vec2& v, const Vec2& a, double dt) const {
    return du / (beta * dt * dt) - v / (beta * dt) - (0.5 / beta - 1.0) * a;
  }
  Vec2 velocity(const Vec2& v, const Vec2& a, const Vec2& a_new, double dt) const {
    return v + dt * ((1 - gamma) * a + gamma * a_new);
  }
};

double integrate_table(const TimeTable& table, int col, double t0, double t1) {
  // Exact integral of the piecewise-linear table over [t0, t1] (split at breakpoints).
  std::vector<double> cuts{t0};
  for (double tk : table.t)
    if (tk > t0 && tk < t1) cuts.push_back(tk);
  cuts.push_back(t1);
  double sum = 0;
  for (std::size_t k = 0; k + 1 < cuts.size(); ++k)
    sum += 0.5 * (cuts[k + 1] - cuts[k]) * (table.at(cuts[k])[col] + table.at(cuts[k + 1])[col]);
  return sum;
}

}  // namespace

Simulation::Simulation(const CaseConfig& config, Model model)
    : config_(config), model_(std::move(model)) {
  const std::size_t n = model_.particles.size();
  previous_increment_.assign(n, Vec2::Zero());
  last_external_.assign(n, Vec2::Zero());
  reactions_.assign(model_.dirichlet.size(), Vec2::Zero());
  tool_forces_.assign(model_.tools.size(), Vec2::Zero());
  tool_work_.assign(model_.tools.size(), 0.0);
  tool_node_force_.assign(n, Vec2::Zero());
  remesh();
  set_initial_masses();
  set_initial_acceleration();
  compute_energies();
  // Contact partners that already overlap at t = 0 cannot be separated by the interface mesh:
  // that is an input error (the geometry of the case), reported before anything runs.
  build_interfaces();
  interface_current_ = true;
  if (!interface_overlaps_.empty()) {
    const auto& o = interface_overlaps_.front();
    const ContactPairConfig& pair = model_.contacts[o.pair];
    throw InputError(fmt::format(
        "{}: '{}' and '{}' overlap at t = 0 (their boundaries cross at {} point(s), the first "
        "near ({:.6g}, {:.6g})): contact partners must start apart or touching",
        pair.json_path, pair.a, pair.b, interface_overlaps_.size(), o.at.x(), o.at.y()));
  }
  // A pressure or traction load acts on boundary edges whose two ends are both selected. A
  // selection without such an edge (interior particles, a single corner, a line just off the
  // boundary) would silently apply nothing.
  for (const SurfaceLoad& load : model_.loads) {
    if (load.type == "point_force") continue;
    std::size_t edges = 0;
    for (const Body& body : model_.bodies)
      for (const auto& e : body.boundary_edges) edges += load.selected[e[0]] && load.selected[e[1]];
    if (edges == 0)
      throw InputError(fmt::format(
          "{}.select: a '{}' load acts on boundary edges with both ends selected, and the {} "
          "selected particle(s) form no such edge at t = 0, so the load would apply no force",
          load.json_path, load.type, load.particles.size()));
  }
}

std::vector<uint8_t> Simulation::fbar_elements(bool& any) const {
  std::vector<uint8_t> fbar(triangles_.size(), 0);
  any = false;
  for (std::size_t e = 0; e < triangles_.size(); ++e)
    if (model_.bodies[triangle_body_[e]].formulation == ElementFormulation::Fbar) {
      fbar[e] = 1;
      any = true;
    }
  return fbar;
}

std::size_t Simulation::free_particle_count() const {
  std::size_t k = 0;
  for (uint8_t f : model_.particles.is_free) k += f;
  return k;
}

std::size_t Simulation::merge_crowded_particles(const std::vector<Triangle>& triangles) {
  // Two particles joined by an edge of `triangles` that have come closer than merge_distance
  // times their initial spacing make needle triangles, which a tiny relative motion inverts
  // (a fixed particle set under large strains crowds particles along the compression
  // direction). The one with the larger index then follows the other: it leaves the mesh and
  // moves with it, and the pair moves with their summed mass and their common momentum. Both
  // keep their identity and mass (regions, output), so the particle set stays the same.
  Particles& P = model_.particles;
  const double ratio = config_.remesh.merge_distance;
  const std::size_t merged_before = merged_count_;
  if (merged_into_.empty()) {
    merged_into_.assign(P.size(), -1);
    moving_mass_ = P.mass;
    merge_held_.assign(P.size(), 0);  // particles with prescribed motion never merge
    for (const DirichletCondition& d : model_.dirichlet)
      for (int32_t i : d.particles) merge_held_[i] = 1;
  }
  const std::vector<uint8_t>& held = merge_held_;
  for (const Triangle& t : triangles)
    for (int a = 0; a < 3; ++a) {
      int32_t i = t[a], j = t[(a + 1) % 3];
      if (merged_into_[i] >= 0 || merged_into_[j] >= 0 || held[i] || held[j]) continue;
      const double limit = ratio * 0.5 * (initial_h_[i] + initial_h_[j]);
      if (!((P.x[i] - P.x[j]).squaredNorm() < limit * limit)) continue;
      if (i > j) std::swap(i, j);  // j follows i
      const double mi = moving_mass_[i], mj = moving_mass_[j], m = mi + mj;
      if (m > 0) {
        P.v[i] = (mi * P.v[i] + mj * P.v[j]) / m;
        P.a[i] = (mi * P.a[i] + mj * P.a[j]) / m;
      }
      moving_mass_[i] = m;
      merged_into_[j] = i;
      P.x[j] = P.x[i];
      P.v[j] = P.v[i], P.a[j] = P.a[i];
      ++merged_count_;
    }
  return merged_count_ - merged_before;
}

void Simulation::remesh() {
  const auto t0 = Clock::now();
  Particles& P = model_.particles;
  // The converged mesh and its Gauss-point states, for remeshing.keep_element_state.
  std::vector<Triangle> old_triangles;
  std::vector<StateVec> old_states;
  if (config_.remesh.keep_element_state && mesh_ever_built_ &&
      gauss_old_.size() == triangles_.size()) {
    old_triangles.swap(triangles_);
    old_states.swap(gauss_old_);
  }
  triangles_.clear();
  triangle_body_.clear();
  AlphaShapeParams params;
  params.alpha = config_.remesh.alpha;
  const bool keep_connectivity = mesh_ever_built_ && config_.remesh.every == 0;
  for (std::size_t b = 0; b < model_.bodies.size(); ++b) {
    Body& body = model_.bodies[b];
    // remeshing.merge_distance: merged particles are not meshed (they follow their partner).
    const bool merging = config_.remesh.merge_distance > 0 && mesh_ever_built_ &&
                         !keep_connectivity && !has_self_contact(b);
    // Pairs joined in the last mesh first; then pairs the new mesh joins (they may have come
    // together within the step), remeshing without them (a few rounds at most).
    if (merging) merge_crowded_particles(body.triangles);
    const bool filtered = merging || !merged_into_.empty();
    std::vector<int32_t> meshed;
    const auto& ids = filtered ? meshed : body.particles;
    std::vector<Vec2> pts;
    auto gather = [&] {  // the particles to triangulate and their positions
      if (filtered) {
        meshed.clear();
        for (int32_t i : body.particles)
          if (merged_into_.empty() || merged_into_[i] < 0) meshed.push_back(i);
      }
      pts.resize(ids.size());
      for (std::size_t k = 0; k < ids.size(); ++k) pts[k] = P.x[ids[k]];
    };
    gather();
    BodyMesh mesh;
    for (int round = 0; merging && round < 4; ++round) {
      mesh = build_alpha_shape_mesh(pts, params);
      std::vector<Triangle> global(mesh.triangles.size());
      for (std::size_t e = 0; e < global.size(); ++e)
        for (int a = 0; a < 3; ++a) global[e][a] = ids[mesh.triangles[e][a]];
      if (merge_crowded_particles(global) == 0) break;
      gather();
      mesh = BodyMesh{};
    }
    // A body in self-contact keeps its previous connectivity when the new alpha shape would weld
    // two parts of its boundary together (see would_weld_self_contact).
    if (!keep_connectivity && mesh.triangles.empty()) mesh = build_alpha_shape_mesh(pts, params);
    const bool keep_old = keep_connectivity || (mesh_ever_built_ && has_self_contact(b) &&
                                                would_weld_self_contact(body, pts, mesh));
    if (!keep_old && mesh_ever_built_) drop_triangles_covering_tools(b, ids, pts, mesh);
    if (keep_old) {
      mesh = BodyMesh{};
      // Keep the previous connectivity (remeshing disabled, or a self-contact weld avoided);
      // only boundary data is refreshed.
      std::vector<int32_t> local(P.size(), -1);
      for (std::size_t k = 0; k < ids.size(); ++k) local[ids[k]] = static_cast<int32_t>(k);
      for (const Triangle& t : body.triangles)
        mesh.triangles.push_back({local[t[0]], local[t[1]], local[t[2]]});
      mesh.nodal_h.resize(ids.size());
      for (std::size_t k = 0; k < ids.size(); ++k) mesh.nodal_h[k] = P.h[ids[k]];
      extract_boundary(pts, mesh);
    }
    // Canonical order (each triangle starting at its smallest particle id, orientation kept,
    // then sorted): CGAL returns an unchanged triangulation in a different order, and a fixed
    // order lets an unchanged mesh keep its stiffness pattern (docs/performance.md).
    body.triangles.clear();
    for (const Triangle& t : mesh.triangles) {
      Triangle g{ids[t[0]], ids[t[1]], ids[t[2]]};
      std::rotate(g.begin(), std::min_element(g.begin(), g.end()), g.end());
      body.triangles.push_back(g);
    }
    std::sort(body.triangles.begin(), body.triangles.end());
    for (const Triangle& t : body.triangles) {
      triangles_.push_back(t);
      triangle_body_.push_back(static_cast<int32_t>(b));
    }
    body.boundary_edges.clear();
    for (const auto& e : mesh.boundary_edges) body.boundary_edges.push_back({ids[e[0]], ids[e[1]]});
    body.boundary_loops.clear();
    for (const auto& loop : mesh.boundary_loops) {
      body.boundary_loops.emplace_back();
      for (int32_t k : loop) body.boundary_loops.back().push_back(ids[k]);
    }
    body.n_components = mesh.n_components;
    for (std::size_t k = 0; k < ids.size(); ++k) {
      const int32_t i = ids[k];
      P.h[i] = mesh.nodal_h[k];
      P.on_boundary[i] = mesh.on_boundary[k];
      P.is_free[i] = mesh.is_free[k];
      P.normal[i] = mesh.normals[k];
    }
    if (!merged_into_.empty())
      for (int32_t i : body.particles) {
        if (merged_into_[i] < 0) continue;
        const int32_t r = merge_root(i);
        P.h[i] = P.h[r];
        P.on_boundary[i] = 0;
        P.is_free[i] = 0;
        P.normal[i] = Vec2::Zero();
      }
  }
  if (initial_h_.empty() &&
      (config_.remesh.merge_distance > 0 || config_.remesh.tool_overlap_depth > 0))
    initial_h_ = P.h;
  times_.remesh += seconds_since(t0);
  const auto t1 = Clock::now();
  interpolate_to_gauss_points(triangles_, P.state, gauss_old_);
  if (!old_triangles.empty())
    kept_elements_ = keep_surviving_states(old_triangles, old_states, triangles_, gauss_old_);
  times_.transfer += seconds_since(t1);
  mesh_current_ = true;
  mesh_ever_built_ = true;
  interface_current_ = false;
}

void Simulation::drop_triangles_covering_tools(std::size_t b, const std::vector<int32_t>& ids,
                                               const std::vector<Vec2>& pts,
                                               BodyMesh& mesh) {
  const double depth = config_.remesh.tool_overlap_depth;
  if (!(depth > 0) || mesh.triangles.empty() || initial_h_.empty()) return;
  const Particles& P = model_.particles;
  std::vector<std::array<int32_t, 2>> walls;  // boundary edges of the paired tools
  for (const Tool& t : model_.tools) {
    bool paired = false;
    for (const ContactPairConfig& c : model_.contacts)
      paired |= (c.a_index == int(b) && c.b_index == t.entity) ||
                (c.b_index == int(b) && c.a_index == t.entity);
    if (paired) walls.insert(walls.end(), t.edges.begin(), t.edges.end());
  }
  if (walls.empty()) return;
  // The depth is measured against the particles' spacing in the first mesh: where particles
  // crowd (a tool corner under a punch), their current h shrinks by orders of magnitude, and
  // the penalty's penetration would already count as a tool inside the body.
  std::vector<double> h0(ids.size());
  for (std::size_t k = 0; k < ids.size(); ++k) h0[k] = initial_h_[ids[k]];
  const std::vector<uint8_t> covers =
      triangles_covering_walls(pts, mesh.triangles, h0, P.x, walls, depth);
  std::size_t kept = 0;
  for (std::size_t e = 0; e < mesh.triangles.size(); ++e)
    if (!covers[e]) mesh.triangles[kept++] = mesh.triangles[e];
  if (kept == mesh.triangles.size()) return;
  corrections_.tool_covering_triangles += mesh.triangles.size() - kept;
  mesh.triangles.resize(kept);
  extract_boundary(pts, mesh);
}

void Simulation::set_initial_masses() {
  // Constant particle masses from density x lumped nodal volume of the t = 0 mesh (eq. 2.79).
  Particles& P = model_.particles;
  std::fill(P.mass.begin(), P.mass.end(), 0.0);
  for (std::size_t e = 0; e < triangles_.size(); ++e) {
    const Triangle& t = triangles_[e];
    const TriangleGeometry g = triangle_geometry({P.x[t[0]], P.x[t[1]], P.x[t[2]]},
                                                 model_.analysis, model_.thickness);
    const double m = gauss_old_[e][kDensityOffset] * g.weight / 3.0;
    for (int a = 0; a < 3; ++a) P.mass[t[a]] += m;
  }
  for (std::size_t i = 0; i < P.size(); ++i) {
    if (P.mass[i] > 0) continue;
    // A particle in no triangle at t = 0: give it the mass of a square cell of its spacing.
    const double s = P.h[i] > 0 ? P.h[i] : model_.initial_spacing;
    const double w = model_.analysis == AnalysisType::Axisymmetric ? 2 * M_PI * P.x[i].x()
                                                                    : model_.thickness;
    P.mass[i] = P.state[i][kDensityOffset] * s * s * w;
  }
}

std::vector<Vec2> Simulation::external_forces(double t) const {
  const Particles& P = model_.particles;
  const std::size_t n = P.size();
  const AnalysisType type = model_.analysis;
  const double t_new = t;
  // Gravity (lumped) and surface loads.
  std::vector<Vec2> fext(n, Vec2::Zero());
  for (std::size_t i = 0; i < n; ++i)
    fext[i] = is_merged(i) ? Vec2::Zero() : Vec2(moving_mass(i) * model_.gravity);
  for (const SurfaceLoad& load : model_.loads) {
    const double f = load.factor(t_new);
    if (load.type == "point_force") {
      const Vec2 F(load.value[0], load.value[1]);
      for (int32_t i : load.particles) fext[i] += f * F / double(load.particles.size());
      continue;
    }
    for (const Body& body : model_.bodies)
      for (const auto& e : body.boundary_edges) {
        const int32_t ia = e[0], ib = e[1];
        if (!load.selected[ia] || !load.selected[ib]) continue;
        const Vec2 xa = P.x[ia], xb = P.x[ib];
        const Vec2 d = xb - xa;
        const double L = d.norm();
        const Vec2 normal = Vec2(d.y(), -d.x()) / L;  // outward (body on the left)
        const Vec2 traction = load.type == "pressure" ? Vec2(-f * load.value[0] * normal)
                                                      : Vec2(f * Vec2(load.value[0], load.value[1]));
        if (type == AnalysisType::Axisymmetric) {
          // Consistent linear-edge integral of N_a * 2 pi r.
          fext[ia] += traction * 2 * M_PI * L * (2 * xa.x() + xb.x()) / 6.0;
          fext[ib] += traction * 2 * M_PI * L * (xa.x() + 2 * xb.x()) / 6.0;
        } else {
          fext[ia] += traction * L * model_.thickness / 2.0;
          fext[ib] += traction * L * model_.thickness / 2.0;
        }
      }
  }
  return fext;
}

void Simulation::set_initial_acceleration() {
  if (!TimeScheme::from(config_.time).dynamic) return;
  Particles& P = model_.particles;
  std::vector<Vec2> f = external_forces(0.0);
  // F-bar bodies: their internal force at du = 0 (F = I) over the patch stencils.
  bool any_fbar = false;
  const std::vector<uint8_t> fbar_element = fbar_elements(any_fbar);
  std::vector<TriangleGeometry> geom(triangles_.size());
  for (std::size_t e = 0; e < triangles_.size(); ++e) {
    const Triangle& t = triangles_[e];
    geom[e] = triangle_geometry({P.x[t[0]], P.x[t[1]], P.x[t[2]]}, model_.analysis,
                                model_.thickness);
  }
  FbarPatches patches;
  std::vector<VolumeChange> volume;
  const StepDeformation identity;
  if (any_fbar) {
    patches.build(triangles_, fbar_element, geom, P.size());
    volume.resize(triangles_.size());
    for (std::size_t e = 0; e < triangles_.size(); ++e)
      if (fbar_element[e])
        volume[e] = volume_change(geom[e], identity, Vec6::Zero(), model_.analysis);
  }
  for (std::size_t e = 0; e < triangles_.size(); ++e) {
    const Triangle& t = triangles_[e];
    const TriangleGeometry& g = geom[e];
    if (any_fbar && fbar_element[e]) {
      const FbarKinematics kin = fbar_kinematics(patches, e, identity, volume, model_.analysis);
      const Eigen::VectorXd fe =
          fbar_internal_force(g, identity, kin, stress_of(gauss_old_[e]), model_.analysis);
      const int32_t* nodes = patches.stencil(e);
      for (int a = 0; a < patches.stencil_size(e); ++a) f[nodes[a]] -= fe.segment<2>(2 * a);
      continue;
    }
    const Vec6 fe = internal_force(g, small_strain_operator(g, model_.analysis),
                                   stress_of(gauss_old_[e]));
    for (int a = 0; a < 3; ++a) f[t[a]] -= fe.segment<2>(2 * a);
  }
  std::vector<uint8_t> prescribed(P.size(), 0);
  for (const DirichletCondition& d : model_.dirichlet)
    for (int32_t i : d.particles) prescribed[i] = 1;
  for (std::size_t i = 0; i < P.size(); ++i)
    P.a[i] = prescribed[i] || P.mass[i] <= 0 ? Vec2::Zero() : Vec2(f[i] / P.mass[i]);
  last_external_ = external_forces(0.0);
}

void Simulation::build_interfaces() {
  if (model_.contacts.empty()) {
    interface_.clear();
    return;
  }
  const auto t0 = Clock::now();
  InterfaceInput in;
  in.x = &model_.particles.x;
  in.h = &model_.particles.h;
  in.entity = &model_.particles.body;
  in.pairs = &model_.contacts;
  in.analysis = model_.analysis;
  in.thickness = model_.thickness;
  // Free particles get contact elements too, in dynamic runs only (contact/interface_mesh.hpp).
  in.free = &model_.particles.is_free;
  in.free_particle_contact = TimeScheme::from(config_.time).dynamic;
  // A merged particle sits on its partner and moves with it: no equations, so no contact. As an
  // interior particle next to a wall it would get a node-to-segment element, and in a
  // quasi-static run that element would be its only stiffness (a singular tangent).
  std::vector<uint8_t> merged;
  if (!merged_into_.empty()) {
    merged.assign(model_.particles.size(), 0);
    for (std::size_t i = 0; i < merged.size(); ++i) merged[i] = is_merged(i);
    in.skip = &merged;
  }
  for (std::size_t b = 0; b < model_.bodies.size(); ++b)
    in.boundaries.push_back({int32_t(b), model_.bodies[b].boundary_edges});
  for (const Tool& t : model_.tools) {
    in.boundaries.push_back({t.entity, t.edges});
    boundary_normals(model_.particles.x, t.edges, model_.particles.normal);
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
  if (interface_sigma_t_.size() == interface_.size()) {
    carried.reserve(interface_.size());
    for (std::size_t k = 0; k < interface_.size(); ++k)
      if (interface_sigma_t_[k] != 0.0)
        carried.emplace(key_of(interface_[k]),
                        Carried{{interface_[k].p, interface_[k].q1, interface_[k].q2},
                                interface_sigma_t_[k]});
  }
  InterfaceStats stats;
  interface_ = build_contact_interface(in, &stats);
  ++corrections_.interface_builds;
  corrections_.gap_rejected_outside += stats.rejected_outside;
  corrections_.gap_capped_extended += stats.capped_extended;
  corrections_.penetrated_nodes += stats.penetrated;
  interface_overlaps_ = stats.overlaps;
  // At t = 0 every crossing is an input error, also one that node-to-segment elements hold.
  if (increment_ == 0)
    interface_overlaps_.insert(interface_overlaps_.end(), stats.held_overlaps.begin(),
                               stats.held_overlaps.end());
  if (!interface_overlaps_.empty() && increment_ > 0) {
    const auto& o = interface_overlaps_.front();
    const ContactPairConfig& pair = model_.contacts[o.pair];
    warn_once("overlap:" + pair.json_path,
              fmt::format("{}: '{}' and '{}' interpenetrate deeper than the shrink offset f h (their "
                          "boundaries cross at {} point(s), the first near ({:.6g}, {:.6g})); no "
                          "interface element can push them apart there. Raise normal_penalty, "
                          "lower dt or refine; history.csv column contact_overlaps counts them",
                          pair.json_path, pair.a, pair.b, interface_overlaps_.size(), o.at.x(),
                          o.at.y()));
  }
  // Elements that are new: interpolate the tangential stress carried by the particles.
  const Particles& P = model_.particles;
  interface_sigma_t_.assign(interface_.size(), 0.0);
  for (std::size_t k = 0; k < interface_.size(); ++k) {
    const InterfaceElement& el = interface_[k];
    bool found = false;
    const auto range = carried.equal_range(key_of(el));
    for (auto it = range.first; it != range.second && !found; ++it)
      if (it->second.nodes == std::array<int32_t, 3>{el.p, el.q1, el.q2}) {
        interface_sigma_t_[k] = it->second.sigma_t;
        found = true;
      }
    if (found) continue;
    // Traction on the base entity is +sigma_T T; on the apex entity -sigma_T T.
    const double on_base = 0.5 * (P.contact_traction[el.q1] + P.contact_traction[el.q2]).dot(el.tangent);
    const double on_apex = -P.contact_traction[el.p].dot(el.tangent);
    interface_sigma_t_[k] = 0.5 * (on_base + on_apex);
  }
  times_.contact += seconds_since(t0);
}

std::string Simulation::describe_weakest_equation(const SparseMatrix& K,
                                                  const std::vector<int32_t>& diagonal,
                                                  const std::vector<int32_t>& eq) const {
  // A singular tangent is an equation without stiffness: a particle held by no triangle and no
  // closed contact, or a patch of elements that carry nothing (powder at zero stress). The free
  // equation with the smallest diagonal, relative to the median, says where to look.
  const Particles& P = model_.particles;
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
  for (const Triangle& t : triangles_)
    for (int a = 0; a < 3; ++a) in_triangles += t[a] == int32_t(weakest_i);
  for (const InterfaceElement& el : interface_)
    in_interface += el.p == int32_t(weakest_i) || el.q1 == int32_t(weakest_i) ||
                    el.q2 == int32_t(weakest_i);
  const int32_t entity = P.body[weakest_i];
  const std::size_t nb = model_.bodies.size();
  const std::string owner =
      entity >= 0 && std::size_t(entity) < nb
          ? fmt::format("body '{}'", model_.bodies[entity].name)
          : (entity >= 0 && std::size_t(entity) - nb < model_.tools.size()
                 ? fmt::format("tool '{}'", model_.tools[std::size_t(entity) - nb].name)
                 : std::string("no body"));
  return fmt::format(
      "; weakest equation: particle {} of {} at ({:.4g}, {:.4g}), {} component, diagonal {:.3g} "
      "= {:.3g} x the median; it is in {} triangle(s) and {} interface element(s)",
      weakest_i, owner, P.x[weakest_i][0], P.x[weakest_i][1], weakest_c == 0 ? "x" : "y",
      weakest, median > 0 ? weakest / median : 0.0, in_triangles, in_interface);
}

StepReport Simulation::advance(double dt) {
  StepReport report;
  Particles& P = model_.particles;
  const std::size_t n = P.size();
  const AnalysisType type = model_.analysis;
  const TimeScheme scheme = TimeScheme::from(config_.time);
  const double t_new = time_ + dt;

  if (!mesh_current_) {
    remesh();
    report.remeshed = true;
  }
  if (!interface_current_) {
    build_interfaces();
    interface_current_ = true;
  }
  const std::size_t ne = triangles_.size();
  const std::size_t ni = interface_.size();

  // Equation numbering: particles in the mesh or in an interface element, minus prescribed
  // components.
  std::vector<uint8_t> in_mesh(n, 0);
  for (const Triangle& t : triangles_)
    for (int a = 0; a < 3; ++a) in_mesh[t[a]] = 1;
  for (const InterfaceElement& el : interface_) in_mesh[el.p] = in_mesh[el.q1] = in_mesh[el.q2] = 1;
  std::vector<Vec2> du(n, Vec2::Zero());
  std::vector<std::array<uint8_t, 2>> prescribed(n, {0, 0});
  for (const DirichletCondition& d : model_.dirichlet) {
    for (int32_t i : d.particles) {
      Vec2 target = du[i];
      if (d.rotation) {
        const double th = d.table.empty() ? d.value.at(0) : d.table.at(t_new)[0];
        const Eigen::Rotation2D<double> R(th);
        target = d.center + R * (P.x0[i] - d.center) - P.x[i];
      }
      int col = 0;
      for (int c = 0; c < 2; ++c) {
        if (!d.components[c]) continue;
        prescribed[i][c] = 1;
        if (d.rotation) {
          du[i][c] = target[c];
        } else if (d.type == "fixed") {
          du[i][c] = 0;
        } else if (d.type == "displacement") {
          const double value = d.table.empty() ? d.value.at(col) : d.table.at(t_new)[col];
          du[i][c] = (P.x0[i][c] + value) - P.x[i][c];
        } else {  // velocity
          du[i][c] = d.table.empty() ? d.value.at(col) * dt
                                     : integrate_table(d.table, col, time_, t_new);
        }
        ++col;
      }
    }
  }
  for (const Tool& tool : model_.tools) {
    for (int32_t i : tool.nodes) {
      Vec2 target = P.x0[i];
      if (tool.rotates) {
        const Eigen::Rotation2D<double> R(tool.rotation.at(t_new)[0]);
        target = tool.rotation_center + R * (P.x0[i] - tool.rotation_center);
      }
      Vec2 step = target - P.x[i];
      if (tool.motion == "displacement") {
        const auto u = tool.table.at(t_new);
        step += Vec2(u[0], u[1]);
      } else if (tool.motion == "velocity") {
        // Translation so far is x - (rotated x0); add this step's integral of the velocity.
        Vec2 moved = P.x[i] - target;
        step += moved + Vec2(integrate_table(tool.table, 0, time_, t_new),
                             integrate_table(tool.table, 1, time_, t_new));
      }
      du[i] = step;
      prescribed[i] = {1, 1};
    }
  }
  DofMap dofs;
  dofs.eq.assign(2 * n, -1);
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < 2; ++c)
      if (in_mesh[i] && !prescribed[i][c]) dofs.eq[2 * i + c] = dofs.n_free++;

  // Predictor for the free components (Cuadro 2.1 step 3).
  const std::string& pred = config_.time.predictor;
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < 2; ++c) {
      if (dofs.eq[2 * i + c] < 0) continue;
      if (pred == "previous" && last_dt_ > 0)
        du[i][c] = previous_increment_[i][c] * dt / last_dt_;
      else if (pred == "newmark" && scheme.dynamic)
        du[i][c] = dt * P.v[i][c] + (0.5 - scheme.beta) * dt * dt * P.a[i][c];
      else
        du[i][c] = 0;
    }

  auto t_asm = Clock::now();
  // Reference-configuration geometry of the increment (fixed during Newton).
  std::vector<TriangleGeometry> geom(ne);
#pragma omp parallel for schedule(static) if (ne > kParallelMinItems)
  for (std::size_t e = 0; e < ne; ++e) {
    const Triangle& t = triangles_[e];
    geom[e] = triangle_geometry({P.x[t[0]], P.x[t[1]], P.x[t[2]]}, type, model_.thickness);
  }
  // Where an inverted element is and how it compares with the particle spacing: a tiny
  // element (crowded particles) inverts under a small increment, a normal one only under a
  // large correction.
  auto describe_inverted = [&](std::size_t e, const std::vector<Vec2>& du_e) -> std::string {
    if (e >= ne) return "";
    const Triangle& t = triangles_[e];
    double h = 0, step = 0;
    for (int a = 0; a < 3; ++a) {
      h += P.h[t[a]] / 3;
      step = std::max(step, du_e[t[a]].norm());
    }
    const Vec2 c = (P.x[t[0]] + P.x[t[1]] + P.x[t[2]]) / 3;
    std::string s = fmt::format(" (element {} of body '{}' at ({:.4g}, {:.4g}): area {:.3g}", e,
                                model_.bodies[triangle_body_[e]].name, c[0], c[1], geom[e].area);
    if (h > 0)
      s += fmt::format(" = {:.3g} h^2, largest node increment {:.3g} h, h = {:.3g})",
                       geom[e].area / (h * h), step / h, h);
    else
      s += fmt::format(", largest node increment {:.3g})", step);
    return s;
  };
  // F-bar bodies (fem/fbar.hpp): their elements couple their whole node patch.
  bool any_fbar = false;
  const std::vector<uint8_t> fbar_element = fbar_elements(any_fbar);
  FbarPatches patches;
  if (any_fbar) patches.build(triangles_, fbar_element, geom, n);
  ElementStencils connectivity;  // elements, then interface elements
  connectivity.start.reserve(ne + ni + 1);
  connectivity.nodes.reserve(3 * (ne + ni));
  for (std::size_t e = 0; e < ne; ++e) {
    if (any_fbar && fbar_element[e]) connectivity.add(patches.stencil(e), patches.stencil_size(e));
    else connectivity.add(triangles_[e].data(), 3);
  }
  for (const InterfaceElement& el : interface_) {
    const int32_t nodes[3] = {el.p, el.q1, el.q2};
    connectivity.add(nodes, 3);
  }
  // The pattern (and its scatter maps) is rebuilt only when the connectivity or the equation
  // numbering changed; the solver's symbolic analysis (fill-reducing ordering) only when the
  // compressed structure changed. With a kept mesh, or a remesh that reproduces the same
  // triangles, both are reused (docs/performance.md: the analysis is ~30 % of a large solve).
  bool structure_changed = true;
  if (!(pattern_valid_ && connectivity == pattern_connectivity_ && dofs.eq == pattern_eq_)) {
    SparsePattern fresh;
    fresh.build(dofs, n, connectivity);
    structure_changed = !(pattern_valid_ && fresh.same_structure(pattern_));
    pattern_ = std::move(fresh);
    pattern_connectivity_ = std::move(connectivity);
    pattern_eq_ = dofs.eq;
    pattern_valid_ = true;
  } else {
    structure_changed = false;
  }
  const SparsePattern& pattern = pattern_;
  SparseMatrix K = pattern.make_matrix();
  std::vector<int32_t> diagonal(dofs.n_free, -1);
  for (int32_t col = 0; col < dofs.n_free; ++col)
    for (SparseMatrix::InnerIterator it(K, col); it; ++it)
      if (it.row() == col) diagonal[col] = static_cast<int32_t>(&it.value() - K.valuePtr());

  // External forces at t_{n+1} on the t_n geometry.
  const std::vector<Vec2> fext = external_forces(t_new);
  times_.assemble += seconds_since(t_asm);

  // Newton-Raphson on du.
  const double rayleigh_a = config_.time.rayleigh_mass, rayleigh_b = config_.time.rayleigh_stiffness;
  const double c_acc = scheme.dynamic ? (1 - scheme.alpha_b) / (scheme.beta * dt * dt) : 0;
  const double c_vel = scheme.dynamic ? scheme.gamma / (scheme.beta * dt) : 0;
  std::vector<Vec2> fint(n), residual(n);
  bool material_symmetric = true;
  for (const auto& m : model_.materials)
    material_symmetric = material_symmetric && m.get()->symmetric_tangent();
  bool symmetric = material_symmetric;
  interface_eps_.assign(ni, 0.0);
  interface_eps_prev_.assign(ni, 0.0);
  interface_sigma_t_new_.assign(ni, 0.0);
  // Contact states (open / stick / slip) of the last iteration; frozen after
  // newton.contact_freeze_after iterations.
  std::vector<ContactMode> contact_mode(ni, ContactMode::kUnset);
  interface_sigma_n_.assign(ni, 0.0);
  interface_force_.assign(ni, Vec6::Zero());
  LinearSolver& solver = solver_;
  solver.set_policy(config_.newton.linear_solver);
  gauss_new_.resize(ne);
  // analysis.stress_rate = "jaumann": the stress carried through the increment by the
  // stress-rate term (kirchhoff_rate_correction, fem/triangle_kernel.hpp): sigma_n for elastic
  // and elasto-plastic materials, the relaxed stress for the flow model (carried_stress).
  const bool jaumann = config_.jaumann_rate;
  std::vector<Voigt> carried_stress(jaumann ? ne : 0);
  if (jaumann) {
#pragma omp parallel for schedule(static) if (ne > kParallelMinItems)
    for (std::size_t e = 0; e < ne; ++e) {
      const Material& mat = *model_.materials[model_.bodies[triangle_body_[e]].material];
      try {
        carried_stress[e] = mat.carried_stress(gauss_old_[e], dt);
      } catch (const std::exception&) {
        carried_stress[e] = stress_of(gauss_old_[e]);  // the Newton loop reports the failure
      }
    }
  }
  VectorX rhs(dofs.n_free), delta(dofs.n_free);
  double du_norm_ref = 0;
  // With the zero predictor, a non-zero prescribed increment would be applied to the first row
  // of elements only (large local strains, a poor first tangent). Instead the first iteration is
  // linearised about the state at t_n: R_1 = R(0) - K(0) du_prescribed.
  std::vector<Vec2> du_prescribed(n, Vec2::Zero());
  bool linearise_first = false;
  if (pred == "zero")
    for (std::size_t i = 0; i < n; ++i)
      for (int c = 0; c < 2; ++c)
        if (prescribed[i][c] && in_mesh[i] && du[i][c] != 0) {
          du_prescribed[i][c] = du[i][c];
          linearise_first = true;
        }
  std::vector<Vec2> du_eval(n);
  // Backtracking line search (newton.line_search): when a full Newton correction increases the
  // residual norm or inverts an element, it is halved (up to kMaxBacktracks times) before the
  // next solve. With non-smooth, softening-prone tangents (powder cap/DP corners) the full step
  // can overshoot far from the converged state.
  constexpr int kMaxBacktracks = 6;
  double accepted_res = std::numeric_limits<double>::infinity();
  // newton.accept_residual: the best iterate so far (lowest relative residual that passes the
  // penetration and frozen-contact tests), and whether the loop is re-evaluating it.
  const double accept_residual = config_.newton.accept_residual;
  double best_rel = std::numeric_limits<double>::infinity();
  std::vector<Vec2> best_du;
  bool final_eval = false;  // one more pass that only evaluates best_du
  int backtracks = 0;
  double step_fraction = 1;
  std::vector<Vec2> last_correction(n, Vec2::Zero());
  // F-bar elements: own step and volume change, computed before the element loop because an
  // element needs those of its whole patch.
  std::vector<StepDeformation> fbar_step(any_fbar ? ne : 0);
  std::vector<VolumeChange> fbar_volume(any_fbar ? ne : 0);
  // Stiffness-proportional damping b K v with K the tangent of the step's first iteration, held
  // for the whole step: the damping force is then linear in v and its tangent b c_vel K is exact
  // (with the current tangent, the neglected dK/du v slows Newton to linear convergence).
  const bool stiffness_damping = rayleigh_b > 0 && scheme.dynamic;
  std::vector<Mat6> damping_K(stiffness_damping ? ne : 0);
  std::vector<Eigen::MatrixXd> damping_K_fbar(stiffness_damping && any_fbar ? ne : 0);
  auto backtrack = [&]() {
    step_fraction *= 0.5;
    for (std::size_t i = 0; i < n; ++i) du[i] -= step_fraction * last_correction[i];
    ++backtracks;
    ++report.line_search_cuts;
  };
  for (int it = 1; it <= config_.newton.max_iterations + 1 + int(final_eval); ++it) {
    t_asm = Clock::now();
    const bool linearised = linearise_first && it == 1;
    const bool freeze_contacts = config_.newton.contact_freeze_after > 0 &&
                                 it > config_.newton.contact_freeze_after;
    double frozen_force2 = 0;  // squared force the frozen contact states add to the laws' own
    for (std::size_t i = 0; i < n; ++i) du_eval[i] = linearised ? Vec2(du[i] - du_prescribed[i]) : du[i];
    std::fill(K.valuePtr(), K.valuePtr() + K.nonZeros(), 0.0);
    std::fill(fint.begin(), fint.end(), Vec2::Zero());
    std::vector<Vec2> v_new(n), a_new(n);
    for (std::size_t i = 0; i < n; ++i) {
      if (scheme.dynamic) {
        a_new[i] = scheme.acceleration(du[i], P.v[i], P.a[i], dt);
        v_new[i] = scheme.velocity(P.v[i], P.a[i], a_new[i], dt);
      } else {
        a_new[i].setZero();
        v_new[i] = du[i] / dt;
      }
    }
    bool element_failure = false;
    std::string material_failure;
    // The lowest-numbered inverted element of the iteration, for the failure message.
    std::size_t inverted = ne;
    auto note_inverted = [&inverted](std::size_t e) {
#pragma omp critical(pfem_inverted_element)
      inverted = std::min(inverted, e);
    };
    const bool parallel_elements = ne > kParallelMinItems;  // the loops' OpenMP condition
    if (any_fbar) {
#pragma omp parallel for schedule(static) if (parallel_elements)
      for (std::size_t e = 0; e < ne; ++e) {
        if (!fbar_element[e]) continue;
        const Triangle& t = triangles_[e];
        Vec6 due;
        for (int a = 0; a < 3; ++a) due.segment<2>(2 * a) = du_eval[t[a]];
        fbar_step[e] = step_deformation(geom[e], due, type);
        fbar_volume[e] = volume_change(geom[e], fbar_step[e], due, type);
      }
    }
#pragma omp parallel for schedule(static) if (parallel_elements)
    for (std::size_t e = 0; e < ne; ++e) {
      const Triangle& t = triangles_[e];
      const TriangleGeometry& g = geom[e];
      const bool fbar = any_fbar && fbar_element[e];
      StepDeformation d;
      if (fbar) {
        d = fbar_step[e];
      } else {
        Vec6 due;
        for (int a = 0; a < 3; ++a) due.segment<2>(2 * a) = du_eval[t[a]];
        d = step_deformation(g, due, type);
      }
      if (!(d.J > 0)) {
        note_inverted(e);
        element_failure = true;
        continue;
      }
      FbarKinematics kin;
      if (fbar) {
        kin = fbar_kinematics(patches, e, d, fbar_volume, type);
        if (!(kin.jbar > 0 && std::isfinite(kin.beta))) {
          note_inverted(e);
          element_failure = true;
          continue;
        }
      }
      // What the material, the push-forward and the density see: F (standard) or Fbar.
      const StepDeformation& dm = fbar ? kin.d : d;
      MaterialPointInput in;
      in.E = dm.E;
      in.state_n = &gauss_old_[e];
      in.dt = dt;
      in.J = dm.J;
      MaterialPointOutput out;
      const Material& mat = *model_.materials[model_.bodies[triangle_body_[e]].material];
      // A material that cannot return a state throws; an exception must not leave the
      // (possibly parallel) loop, so it becomes an element failure with its message.
      try {
        mat.update(in, out);
      } catch (const std::exception& ex) {
#pragma omp critical(pfem_material_failure)
        if (material_failure.empty())
          material_failure = fmt::format("element {} ({}): {}", e, mat.type(), ex.what());
        element_failure = true;
        continue;
      }
      // Stress rate of the step: Jaumann rate of the Kirchhoff stress (fem/triangle_kernel.hpp).
      if (jaumann) kirchhoff_rate_correction(carried_stress[e], dm.E, out.S, out.tangent);
      StateVec s = out.state;
      s.segment<4>(kStressOffset) = push_forward(out.S, dm);
      s[kDensityOffset] = gauss_old_[e][kDensityOffset] / dm.J;  // mass conservation
      gauss_new_[e] = s;
      if (fbar) {
        const int ns = patches.stencil_size(e);
        const int32_t* nodes = patches.stencil(e);
        Eigen::VectorXd fe;
        Eigen::MatrixXd Ke;
        fbar_force_and_tangent(patches, e, g, d, kin, fbar_volume, out.S, out.tangent, type, fe,
                               Ke);
        if (linearised) {
          Eigen::VectorXd dpe(2 * ns);
          for (int a = 0; a < ns; ++a) dpe.segment<2>(2 * a) = du_prescribed[nodes[a]];
          fe += Ke * dpe;
        }
        if (stiffness_damping) {
          if (it == 1) damping_K_fbar[e] = Ke;
          const Eigen::MatrixXd& Kd = damping_K_fbar[e];
          Eigen::VectorXd ve(2 * ns);
          for (int a = 0; a < ns; ++a) ve.segment<2>(2 * a) = v_new[nodes[a]];
          fe += rayleigh_b * Kd * ve;
          Ke += (rayleigh_b * c_vel) * Kd;
        }
        // Atomic adds only when the loop runs in parallel (the wide scatter is a third of the
        // F-bar assembly when serial).
        scatter_add(K.valuePtr(), pattern.scatter_map(e), Ke, parallel_elements);
        for (int a = 0; a < ns; ++a)
          for (int c = 0; c < 2; ++c) {
#pragma omp atomic
            fint[nodes[a]][c] += fe[2 * a + c];
          }
        continue;
      }
      const StrainOperator B = strain_operator(g, d, type);
      Vec6 fe = internal_force(g, B, out.S);
      Mat6 Ke = tangent_stiffness(g, B, out.tangent, out.S, type);
      if (linearised) {
        Vec6 dpe;
        for (int a = 0; a < 3; ++a) dpe.segment<2>(2 * a) = du_prescribed[t[a]];
        fe += Ke * dpe;
      }
      if (stiffness_damping) {
        if (it == 1) damping_K[e] = Ke;
        const Mat6& Kd = damping_K[e];
        Vec6 ve;
        for (int a = 0; a < 3; ++a) ve.segment<2>(2 * a) = v_new[t[a]];
        fe += rayleigh_b * Kd * ve;
        Ke += (rayleigh_b * c_vel) * Kd;
      }
      scatter_add(K.valuePtr(), pattern.scatter(e), Ke);
      for (int a = 0; a < 3; ++a)
        for (int c = 0; c < 2; ++c) {
#pragma omp atomic
          fint[t[a]][c] += fe[2 * a + c];
        }
    }
    // Interface elements (ACIM): assembled like elements, after them in the pattern.
    bool interface_symmetric = true;
    ContactStats cstats;
    cstats.elements = ni;
    cstats.overlaps = interface_overlaps_.size();
    double pen_change = 0;
    for (std::size_t k = 0; k < ni; ++k) {
      const InterfaceElement& el = interface_[k];
      const int32_t nodes[3] = {el.p, el.q1, el.q2};
      Vec6 due;
      for (int a = 0; a < 3; ++a) due.segment<2>(2 * a) = du_eval[nodes[a]];
      const int32_t powder = model_.is_tool_node(el.p) ? el.q1 : el.p;
      const double rho_ref = model_.material_of_particle(powder).reference_density;
      const double eta = rho_ref > 0 ? P.state[powder][kDensityOffset] / rho_ref : 1.0;
      double frozen_force = 0;
      const InterfaceResponse r =
          interface_response(el, model_.contacts[el.pair], due, dt, interface_sigma_t_[k], eta,
                             &contact_mode[k], freeze_contacts, &frozen_force);
      frozen_force2 += frozen_force * frozen_force;
      interface_eps_[k] = r.eps_n;
      interface_sigma_t_new_[k] = r.sigma_t;
      interface_sigma_n_[k] = r.sigma_n;
      interface_force_[k] = r.force;
      // Spacing of the apex; an isolated free particle has none (h = 0): the base length.
      const double h_p = P.h[el.p] > 0 ? P.h[el.p] : el.hc;
      if (it > 1) pen_change = std::max(pen_change, std::abs(r.eps_n - interface_eps_prev_[k]) *
                                                        el.hc / std::max(h_p, 1e-300));
      interface_eps_prev_[k] = r.eps_n;
      if (r.active) {
        ++cstats.active;
        cstats.sliding += r.sliding;
        const double pen = -el.hc * r.eps_n;
        cstats.max_penetration = std::max(cstats.max_penetration, pen);
        cstats.max_penetration_ratio =
            std::max(cstats.max_penetration_ratio, pen / std::max(h_p, 1e-300));
      }
      interface_symmetric = interface_symmetric && r.symmetric;
      scatter_add(K.valuePtr(), pattern.scatter(ne + k), r.tangent);
      for (int a = 0; a < 3; ++a) fint[nodes[a]] += r.force.segment<2>(2 * a);
    }
    contact_trial_ = cstats;
    pen_change_ = pen_change;
    symmetric = material_symmetric && interface_symmetric;
    // The previous iterate can be backtracked to unless it was the linearised first one (its
    // residual measures another function).
    const bool can_backtrack = config_.newton.line_search && it > 1 &&
                               !(linearise_first && it == 2) && backtracks < kMaxBacktracks;
    if (element_failure) {
      times_.assemble += seconds_since(t_asm);
      if (can_backtrack) {
        backtrack();
        continue;
      }
      report.message = material_failure.empty()
                           ? fmt::format("inverted element in Newton iteration {}{}", it,
                                         describe_inverted(inverted, du_eval))
                           : fmt::format("Newton iteration {}: {}", it, material_failure);
      return report;
    }
    // Residual R = F_ext - F_int - M((1 - alpha_B) a_{n+1} + alpha_B a_n) - a_R M v (eq. 2.19).
    double ref = 0, res = 0;
    Eigen::Vector2d ref_parts = Eigen::Vector2d::Zero();
    for (std::size_t i = 0; i < n; ++i) {
      Vec2 inertia = Vec2::Zero();
      if (scheme.dynamic && in_mesh[i])
        inertia = moving_mass(i) * ((1 - scheme.alpha_b) * a_new[i] + scheme.alpha_b * P.a[i] +
                               rayleigh_a * v_new[i]);
      residual[i] = in_mesh[i] ? Vec2(fext[i] - fint[i] - inertia) : Vec2::Zero();
      ref_parts[0] += fint[i].squaredNorm() + inertia.squaredNorm();
      ref_parts[1] += fext[i].squaredNorm();
      for (int c = 0; c < 2; ++c) {
        const int32_t q = dofs.eq[2 * i + c];
        if (q < 0) continue;
        rhs[q] = residual[i][c];
        res += residual[i][c] * residual[i][c];
        if (diagonal[q] >= 0)
          K.valuePtr()[diagonal[q]] += moving_mass(i) * (c_acc + rayleigh_a * c_vel);
      }
    }
    ref = std::sqrt(std::max(ref_parts[0], ref_parts[1]));
    res = std::sqrt(res);
    times_.assemble += seconds_since(t_asm);
    const double rel_res = ref > 0 ? res / ref : res;
    report.residual = rel_res;
    report.iterations = it - 1;
    if (!std::isfinite(rel_res)) {
      report.message = "non-finite residual";
      return report;
    }
    // Force the frozen contact states add to the laws' own, relative to the force scale.
    const double frozen_rel = frozen_force2 == 0 ? 0.0
                              : ref > 0          ? std::sqrt(frozen_force2) / ref
                                                 : std::numeric_limits<double>::infinity();
    if (config_.newton.trace) {
      // Where the largest free nodal residual is: the particle that keeps Newton from converging.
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
      const std::string where =
          worst < n ? fmt::format(", largest at particle {} ({:.4g}, {:.4g}): {:.3e}", worst,
                                  P.x[worst][0], P.x[worst][1],
                                  ref > 0 ? std::sqrt(worst2) / ref : std::sqrt(worst2))
                    : std::string();
      std::fprintf(stderr,
                   "newton: t = %.9g dt = %.3g it %d: residual %.3e correction %.3e contacts "
                   "%zu active %zu sliding, penetration change %.3e%s%s\n",
                   time_ + dt, dt, it, rel_res, report.displacement, cstats.active,
                   cstats.sliding, pen_change_, where.c_str(),
                   freeze_contacts
                       ? fmt::format(", contacts frozen (add {:.3e})", frozen_rel).c_str()
                       : "");
    }
    const bool res_ok = rel_res <= config_.newton.residual_tolerance || res < 1e-300;
    const bool du_ok = it > 1 && report.displacement <= config_.newton.displacement_tolerance &&
                       rel_res <= std::sqrt(config_.newton.residual_tolerance);
    // A correction at round-off level means the residual is round-off too, even when every
    // force is so small (free flight without loads) that its relative size looks large. Not
    // after the linearised first iteration: its correction answers another residual, and is
    // exactly zero when nothing couples to the prescribed motion at t_n (a tool that only
    // touches the body within the step), while the residual at the moved tool is not.
    const bool roundoff =
        it > 1 && !(linearise_first && it == 2) && report.displacement <= 1e-13;
    // Third norm (Cuadros 3.9/3.12/3.14): the penetration must have settled, relative to h.
    const bool pen_ok = pen_change_ <= config_.newton.penetration_tolerance;
    // Frozen contact states: the step stands only if the laws' own residual is small too.
    const bool frozen_ok = frozen_rel <= std::sqrt(config_.newton.residual_tolerance);
    if (!linearised && (res_ok || du_ok || roundoff || dofs.n_free == 0) && pen_ok && frozen_ok) {
      report.converged = true;
      break;
    }
    // Stalled Newton (newton.accept_residual): after max_iterations the best iterate is
    // evaluated once more and accepted if its residual is within accept_residual. The residual
    // is that of total equilibrium, so what is left is corrected in the next increment.
    if (final_eval) {
      // The penetration test held when this iterate was recorded; measured now it would compare
      // it with the last (worse) iterate.
      report.converged = rel_res <= accept_residual && frozen_ok;
      report.stalled = report.converged;
      if (!report.converged)
        report.message = fmt::format(
            "Newton did not converge in {} iterations (best iterate {:.3e}, re-evaluated {:.3e}; "
            "the frozen contact states add {:.3e})",
            config_.newton.max_iterations, best_rel, rel_res, frozen_rel);
      break;
    }
    if (accept_residual > 0 && !linearised && rel_res < best_rel && pen_ok && frozen_ok) {
      best_rel = rel_res;
      best_du = du;
    }
    if (accept_residual > 0 && it > config_.newton.max_iterations && best_rel <= accept_residual) {
      du = best_du;
      final_eval = true;
      continue;
    }
    if (can_backtrack && res > accepted_res) {
      backtrack();
      continue;
    }
    accepted_res = linearised ? std::numeric_limits<double>::infinity() : res;
    backtracks = 0;
    step_fraction = 1;
    if (it > config_.newton.max_iterations) {
      report.message = fmt::format("Newton did not converge in {} iterations (residual {:.3e})",
                                   config_.newton.max_iterations, rel_res);
      if (!frozen_ok)
        report.message += fmt::format(
            "; the frozen contact states add {:.3e} to it, above the accepted {:.3e}",
            frozen_rel, std::sqrt(config_.newton.residual_tolerance));
      if (accept_residual > 0)
        report.message += fmt::format("; best iterate {:.3e}, above accept_residual {:.3e}",
                                      best_rel, accept_residual);
      return report;
    }
    const auto t_solve = Clock::now();
    const bool ok = solver.factorize_and_solve(K, symmetric, rhs, delta, it == 1 && structure_changed);
    times_.solve += seconds_since(t_solve);
    report.backend = solver.last_backend();
    if (!ok) {
      report.message = solver.message() + describe_weakest_equation(K, diagonal, dofs.eq);
      return report;
    }
    double dnorm = 0;
    for (std::size_t i = 0; i < n; ++i)
      for (int c = 0; c < 2; ++c) {
        const int32_t q = dofs.eq[2 * i + c];
        if (q < 0) continue;
        du[i][c] += delta[q];
        dnorm += delta[q] * delta[q];
      }
    for (std::size_t i = 0; i < n; ++i)
      for (int c = 0; c < 2; ++c) {
        const int32_t q = dofs.eq[2 * i + c];
        last_correction[i][c] = q < 0 ? 0.0 : delta[q];
      }
    du_norm_ref = 0;
    for (std::size_t i = 0; i < n; ++i) du_norm_ref += du[i].squaredNorm();
    report.displacement = std::sqrt(dnorm) / std::max(std::sqrt(du_norm_ref), 1e-300);
  }

  // The loop can also end on a line-search cut in its last iteration.
  if (!report.converged) {
    if (report.message.empty())
      report.message = fmt::format("Newton did not converge in {} iterations (residual {:.3e}, "
                                   "last correction halved by the line search)",
                                   config_.newton.max_iterations, report.residual);
    return report;
  }
  // A converged increment whose material state is not finite (an internal variable the forces do
  // not see) must not be smoothed to the particles: reject it like a failed increment.
  for (std::size_t e = 0; e < ne; ++e)
    if (!gauss_new_[e].allFinite()) {
      report.converged = false;
      report.message = fmt::format(
          "element {} ({}): the material returned a non-finite state", e,
          model_.materials[model_.bodies[triangle_body_[e]].material]->type());
      return report;
    }
  // A converged increment that moves a particle by more than newton.max_increment_over_h of
  // its spacing is rejected and cut back: Newton can land on a distant root (a particle squirted
  // along a wall), which the remeshing would then take as the real motion.
  if (config_.newton.max_increment_over_h > 0) {
    std::size_t worst = n;
    double worst_ratio = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (!in_mesh[i] || model_.is_tool_node(static_cast<int32_t>(i))) continue;
      const double h = P.h[i] > 0 ? P.h[i] : model_.initial_spacing;
      const double ratio = du[i].norm() / h;
      if (ratio > worst_ratio) worst_ratio = ratio, worst = i;
    }
    if (worst_ratio > config_.newton.max_increment_over_h) {
      report.converged = false;
      report.message = fmt::format(
          "Newton converged to an increment of {:.3g} h at particle {} ({:.4g}, {:.4g}), above "
          "newton.max_increment_over_h = {:g}",
          worst_ratio, worst, P.x[worst][0], P.x[worst][1], config_.newton.max_increment_over_h);
      return report;
    }
  }
  // A powder denser than its full (reference) density has left the admissible domain: the
  // density laws are extrapolated there. Warned once per body, with the first occurrence.
  {
    std::vector<std::size_t> count(model_.bodies.size(), 0);
    std::vector<double> worst(model_.bodies.size(), 0.0);
    std::vector<std::size_t> worst_e(model_.bodies.size(), 0);
    for (std::size_t e = 0; e < ne; ++e) {
      const int32_t b = triangle_body_[e];
      const Material& mat = *model_.materials[model_.bodies[b].material];
      // An elastic body's reference density is its own density: any compression exceeds it.
      if (mat.type() == "linear_elastic") continue;
      const double rho_ref = mat.reference_density;
      if (!(rho_ref > 0)) continue;
      const double eta = gauss_new_[e][kDensityOffset] / rho_ref;
      if (eta > 1 + 1e-9) {
        ++count[b];
        if (eta > worst[b]) worst[b] = eta, worst_e[b] = e;
      }
    }
    for (std::size_t b = 0; b < model_.bodies.size(); ++b)
      if (count[b] > 0) {
        // Where: a relative density far above 1 is usually a crushed triangle, not powder.
        const Triangle& t = triangles_[worst_e[b]];
        const Vec2 c = (P.x[t[0]] + P.x[t[1]] + P.x[t[2]]) / 3;
        warn_once("full-density:" + model_.bodies[b].name,
                  fmt::format("body '{}' ({}): the relative density exceeds 1 (denser than "
                              "reference_density) at {} Gauss point(s), up to {:.4f} (element "
                              "{} at ({:.4g}, {:.4g})); the density-hardening law is used "
                              "beyond full density there",
                              model_.bodies[b].name,
                              model_.materials[model_.bodies[b].material]->type(), count[b],
                              worst[b], worst_e[b], c[0], c[1]));
      }
  }
  // Converged: reactions, transfer, then move the particles.
  for (std::size_t k = 0; k < model_.dirichlet.size(); ++k) {
    Vec2 r = Vec2::Zero();
    const DirichletCondition& d = model_.dirichlet[k];
    for (int32_t i : d.particles)
      for (int c = 0; c < 2; ++c)
        if (d.components[c]) r[c] -= residual[i][c];
    reactions_[k] = r;
  }
  // Contact: tool resultants, converged interface stresses, nodal contact tractions.
  for (std::size_t k = 0; k < model_.tools.size(); ++k) {
    Vec2 f = Vec2::Zero();
    for (int32_t i : model_.tools[k].nodes) {
      const Vec2 fi = -residual[i];
      f += fi;
      tool_work_[k] += 0.5 * (tool_node_force_[i] + fi).dot(du[i]);
      tool_node_force_[i] = fi;
    }
    tool_forces_[k] = f;
  }
  contact_stats_ = contact_trial_;
  if (scheme.dynamic) check_contact_time_step(dt, scheme.alpha_b);
  interface_sigma_t_ = interface_sigma_t_new_;
  {
    // Traction on each particle's entity, weighted mean over its interface elements (the
    // contact state is rebuilt from the gaps every increment, so no increment is smoothed).
    std::vector<double> wsum(n, 0.0), normal_force(n, 0.0);
    std::fill(P.contact_traction.begin(), P.contact_traction.end(), Vec2::Zero());
    std::fill(P.contact_pressure.begin(), P.contact_pressure.end(), 0.0);
    for (std::size_t k = 0; k < ni; ++k) {
      const InterfaceElement& el = interface_[k];
      const Vec2 on_base = interface_sigma_n_[k] * el.normal + interface_sigma_t_[k] * el.tangent;
      const double w = el.weight;
      P.contact_traction[el.q1] += w * on_base;
      P.contact_traction[el.q2] += w * on_base;
      P.contact_traction[el.p] -= w * on_base;
      wsum[el.q1] += w, wsum[el.q2] += w, wsum[el.p] += w;
      // Compressive normal force on each node (the apex is pushed along +N, the base along -N).
      const Vec6& f = interface_force_[k];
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
        if (type == AnalysisType::Axisymmetric) {
          // Consistent share of the revolved edge, integral of N_a 2 pi r ds (pi L^2 / 3 for a
          // node on the axis, not half the edge's mean-radius area).
          const double r0 = P.x[e[0]].x(), r1 = P.x[e[1]].x();
          area[e[0]] += 2 * M_PI * L * (2 * r0 + r1) / 6.0;
          area[e[1]] += 2 * M_PI * L * (r0 + 2 * r1) / 6.0;
        } else {
          area[e[0]] += 0.5 * L * model_.thickness;
          area[e[1]] += 0.5 * L * model_.thickness;
        }
      }
    };
    for (const Body& b : model_.bodies) add_edges(b.boundary_edges);
    for (const Tool& t : model_.tools) add_edges(t.edges);
    for (std::size_t i = 0; i < n; ++i)
      P.contact_pressure[i] = area[i] > 0 ? normal_force[i] / area[i] : 0.0;
  }
  const auto t_tr = Clock::now();
  std::vector<double> weights(ne);
  for (std::size_t e = 0; e < ne; ++e) {
    const Triangle& t = triangles_[e];
    weights[e] = triangle_geometry({P.x[t[0]] + du[t[0]], P.x[t[1]] + du[t[1]],
                                    P.x[t[2]] + du[t[2]]},
                                   type, model_.thickness)
                     .weight;
  }
  smooth_to_nodes(triangles_, weights, gauss_new_, gauss_old_,
                  config_.remesh.smoothing == "total" ? SmoothingMode::Total
                                                      : SmoothingMode::Incremental,
                  P.state);
  gauss_old_.swap(gauss_new_);
  times_.transfer += seconds_since(t_tr);

  double work = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (is_merged(i)) continue;  // moved with its partner below
    if (in_mesh[i]) {
      work += 0.5 * (last_external_[i] + fext[i]).dot(du[i]);
      if (scheme.dynamic) {
        const Vec2 a_new = scheme.acceleration(du[i], P.v[i], P.a[i], dt);
        P.v[i] = scheme.velocity(P.v[i], P.a[i], a_new, dt);
        P.a[i] = a_new;
      } else {
        P.v[i] = du[i] / dt;
        P.a[i].setZero();
      }
      P.x[i] += du[i];
    } else if (prescribed[i][0] || prescribed[i][1]) {
      P.v[i] = du[i] / dt;
      P.x[i] += du[i];
    } else if (scheme.dynamic) {
      // Free particle (no element): ballistic flight under gravity until it reconnects.
      du[i] = P.v[i] * dt + 0.5 * dt * dt * model_.gravity;
      P.x[i] += du[i];
      P.v[i] += dt * model_.gravity;
      P.a[i] = model_.gravity;
    }
    previous_increment_[i] = du[i];
  }
  // Merged particles (remeshing.merge_distance) move with, and take the state of, their partner.
  for (std::size_t i = 0; i < merged_into_.size(); ++i) {
    if (merged_into_[i] < 0) continue;
    const int32_t r = merge_root(static_cast<int32_t>(i));
    du[i] = P.x[r] - P.x[i];
    P.x[i] = P.x[r], P.v[i] = P.v[r], P.a[i] = P.a[r];
    P.state[i] = P.state[r];
    previous_increment_[i] = du[i];
  }
  // Free particles in contact land inelastically (contact/interface_kernel.hpp).
  if (scheme.dynamic) settle_free_particles(interface_, interface_sigma_n_, P.is_free, P.v, P.a);
  energies_.external_work += work;
  last_external_ = fext;
  time_ = t_new;
  last_dt_ = dt;
  ++increment_;
  // Remesh at the next increment when scheduled; otherwise the connectivity is kept and the
  // Gauss-point state stays on its elements (no transfer needed).
  const int every = config_.remesh.every;
  mesh_current_ = !(every > 0 && increment_ % every == 0);
  interface_current_ = false;  // the particles moved: rebuild the interface mesh
  compute_energies();
  return report;
}

void Simulation::compute_energies() {
  const Particles& P = model_.particles;
  Energies E;
  E.external_work = energies_.external_work;
  for (std::size_t i = 0; i < P.size(); ++i) {
    E.kinetic += 0.5 * P.mass[i] * P.v[i].squaredNorm();
    E.gravity_potential -= P.mass[i] * model_.gravity.dot(P.x[i]);
    E.mass += P.mass[i];
  }
  for (std::size_t e = 0; e < triangles_.size(); ++e) {
    const Triangle& t = triangles_[e];
    const double w = triangle_geometry({P.x[t[0]], P.x[t[1]], P.x[t[2]]}, model_.analysis,
                                       model_.thickness)
                         .weight;
    const Material& mat = *model_.materials[model_.bodies[triangle_body_[e]].material];
    E.strain += w * mat.strain_energy_density(gauss_old_[e]);
    E.mesh_mass += w * gauss_old_[e][kDensityOffset];
  }
  energies_ = E;
}

}  // namespace pfem

namespace pfem {

void Simulation::warn_once(const std::string& key, const std::string& message) {
  if (std::find(warning_keys_.begin(), warning_keys_.end(), key) != warning_keys_.end()) return;
  warning_keys_.push_back(key);
  warnings_.push_back(fmt::format("t = {:.6g} s: {}", time_, message));
}

void Simulation::check_contact_time_step(double dt, double bossak_alpha) {
  // Only the trapezoidal rule without any dissipation is at risk: Bossak damps the unresolved
  // contact mode, Rayleigh damping too.
  if (bossak_alpha != 0 || config_.time.rayleigh_mass > 0 || config_.time.rayleigh_stiffness > 0)
    return;
  for (std::size_t k = 0; k < interface_.size(); ++k) {
    if (!(interface_sigma_n_[k] < 0)) continue;
    const InterfaceElement& el = interface_[k];
    // Contact spring on the apex: f_p = w K_N / h_c^2 per unit normal approach (the virtual
    // element, interface_kernel.hpp); mass: the reduced mass of apex and base (a tool node has no
    // mass and stands for an infinitely heavy side).
    const double k_c = model_.contacts[el.pair].normal_penalty * el.weight / (el.hc * el.hc);
    const double m_apex = moving_mass(el.p);
    const double m_base = (1 - el.xi) * moving_mass(el.q1) + el.xi * moving_mass(el.q2);
    double inv_m = 0;
    if (m_apex > 0) inv_m += 1 / m_apex;
    if (m_base > 0) inv_m += 1 / m_base;
    if (!(inv_m > 0)) continue;
    const double omega_dt = std::sqrt(k_c * inv_m) * dt;
    if (omega_dt <= kMaxContactOmegaDt) continue;
    const ContactPairConfig& pair = model_.contacts[el.pair];
    const double ratio = kMaxContactOmegaDt / omega_dt;
    warn_once("contact-dt:" + pair.json_path,
              fmt::format("{}: contact {} - {} is stiff for the time step (omega_c dt = {:.3g} "
                          "> {}, the contact oscillation lasts {:.2g} increments): with the "
                          "Newmark scheme (no numerical dissipation) impacts can chatter and gain "
                          "energy. Use time.scheme \"bossak\", or dt <= {:.3g} s, or "
                          "normal_penalty <= {:.3g} MPa",
                          pair.json_path, pair.a, pair.b, omega_dt, kMaxContactOmegaDt,
                          2 * M_PI / omega_dt, dt * ratio,
                          pair.normal_penalty * ratio * ratio));
  }
}

}  // namespace pfem

namespace pfem {

bool Simulation::has_self_contact(std::size_t body) const {
  for (const ContactPairConfig& c : model_.contacts)
    if (c.a_index == int(body) && c.b_index == int(body)) return true;
  return false;
}

bool Simulation::would_weld_self_contact(const Body& body, const std::vector<Vec2>& pts,
                                         const BodyMesh& mesh) const {
  // A body in self-contact must not be welded across its own gaps by the alpha shape: when two
  // parts of its boundary come within ~alpha h, new triangles fill the gap before (or while) the
  // interface elements act. Such a triangle joins nodes that were far apart in the previous
  // mesh, whereas a remeshing that flips diagonals or follows the flow joins nodes at most two
  // edges apart and stays inside the previous mesh. A new triangle welds when one of its edges
  // joins nodes more than two old edges apart (topological, so it also holds when the two sides
  // touch or overlap slightly under the penalty), or when its three nodes were on the boundary
  // and its centroid is outside the previous mesh (at the current positions). Dropping only the
  // welding triangles is not enough: near the weld the Delaunay triangulation of the merged cloud
  // also replaces triangles inside each part. So when any weld is found the caller keeps the
  // previous connectivity for this increment and contact is left to the interface elements
  // (monograph §3.4.2). Limitation: a strongly shearing flow can make a legitimate triangle join
  // nodes three edges apart; the body then keeps its mesh until the flow relaxes or elements
  // distort.
  const Particles& P = model_.particles;
  const auto& ids = body.particles;
  std::unordered_map<int32_t, int32_t> local;
  local.reserve(ids.size());
  for (std::size_t k = 0; k < ids.size(); ++k) local.emplace(ids[k], int32_t(k));
  std::vector<std::vector<int32_t>> adj(ids.size());
  for (const Triangle& t : body.triangles)
    for (int a = 0; a < 3; ++a) {
      const int32_t u = local.at(t[a]), v = local.at(t[(a + 1) % 3]);
      adj[u].push_back(v);
      adj[v].push_back(u);
    }
  auto within_two = [&](int32_t u, int32_t v) {
    for (int32_t w : adj[u]) {
      if (w == v) return true;
      for (int32_t z : adj[w])
        if (z == v) return true;
    }
    return false;
  };
  auto inside_old_mesh = [&](const Vec2& c) {
    auto cross = [](const Vec2& u, const Vec2& v) { return u.x() * v.y() - u.y() * v.x(); };
    for (const Triangle& t : body.triangles) {
      const Vec2 &a = P.x[t[0]], &b = P.x[t[1]], &d = P.x[t[2]];
      const double s0 = cross(b - a, c - a), s1 = cross(d - b, c - b), s2 = cross(a - d, c - d);
      if ((s0 >= 0 && s1 >= 0 && s2 >= 0) || (s0 <= 0 && s1 <= 0 && s2 <= 0)) return true;
    }
    return false;
  };
  auto sorted = [](Triangle t) {
    std::sort(t.begin(), t.end());
    return t;
  };
  std::vector<Triangle> old_set;
  old_set.reserve(body.triangles.size());
  for (const Triangle& t : body.triangles)
    old_set.push_back(sorted({local.at(t[0]), local.at(t[1]), local.at(t[2])}));
  std::sort(old_set.begin(), old_set.end());
  for (const Triangle& t : mesh.triangles) {
    if (std::binary_search(old_set.begin(), old_set.end(), sorted(t))) continue;  // unchanged
    bool weld = false;
    for (int a = 0; a < 3 && !weld; ++a) weld = !within_two(t[a], t[(a + 1) % 3]);
    if (!weld && P.on_boundary[ids[t[0]]] && P.on_boundary[ids[t[1]]] && P.on_boundary[ids[t[2]]])
      weld = !inside_old_mesh((pts[t[0]] + pts[t[1]] + pts[t[2]]) / 3.0);
    if (weld) return true;
  }
  return false;
}

}  // namespace pfem
