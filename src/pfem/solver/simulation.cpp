#include "pfem/solver/simulation.hpp"

#include "pfem/common/timing.hpp"
#include "pfem/fem/triangle_kernel.hpp"
#include "pfem/solver/external_forces.hpp"
#include "pfem/solver/implicit_integrator.hpp"
#include "pfem/solver/initial_state.hpp"
#include "pfem/transfer/state_transfer.hpp"

#include <fmt/format.h>


namespace pfem {

Simulation::Simulation(const CaseConfig& config, Model model)
    : Simulation(SimulationSettings::from(config), std::move(model)) {}

Simulation::Simulation(const SimulationSettings& settings, Model model)
    : settings_(settings),
      model_(std::move(model)),
      integrator_(make_integrator()),
      remesher_(settings.remesh) {
  const std::size_t n = model_.particles.size();
  previous_increment_.assign(n, Vec2::Zero());
  last_external_.assign(n, Vec2::Zero());
  reactions_.assign(model_.dirichlet.size(), Vec2::Zero());
  tool_forces_.assign(model_.tools.size(), Vec2::Zero());
  tool_work_.assign(model_.tools.size(), 0.0);
  tool_node_force_.assign(n, Vec2::Zero());
  remesh();
  set_initial_masses(model_, triangles_, gauss_old_);
  if (integrator_->dynamic()) {
    set_initial_accelerations(model_, merging_, triangles_, triangle_body_, gauss_old_);
    last_external_ = external_forces(model_, merging_, 0.0);
  }
  compute_energies();
  build_interfaces();
  interface_current_ = true;
  check_initial_geometry();
}

Simulation::~Simulation() = default;

std::unique_ptr<TimeIntegrator> Simulation::make_integrator() const {
  return std::make_unique<ImplicitIntegrator>(settings_.time, settings_.newton,
                                              settings_.jaumann_rate);
}

void Simulation::set_newton(const NewtonConfig& newton) {
  settings_.newton = newton;
  integrator_ = make_integrator();
}

void Simulation::check_initial_geometry() const {
  // Contact partners that already overlap at t = 0 cannot be separated by the interface mesh:
  // that is an input error (the geometry of the case), reported before anything runs.
  if (!contact_.overlaps().empty()) {
    const auto& o = contact_.overlaps().front();
    const ContactPairConfig& pair = model_.contacts[o.pair];
    throw InputError(fmt::format(
        "{}: '{}' and '{}' overlap at t = 0 (their boundaries cross at {} point(s), the first "
        "near ({:.6g}, {:.6g})): contact partners must start apart or touching",
        pair.json_path, pair.a, pair.b, contact_.overlaps().size(), o.at.x(), o.at.y()));
  }
  check_loads_apply(model_);
}

std::size_t Simulation::free_particle_count() const {
  std::size_t k = 0;
  for (uint8_t f : model_.particles.is_free) k += f;
  return k;
}

void Simulation::remesh() {
  const auto t0 = Clock::now();
  // The converged mesh and its Gauss-point states, for remeshing.keep_element_state.
  std::vector<Triangle> old_triangles;
  std::vector<StateVec> old_states;
  if (settings_.remesh.keep_element_state && remesher_.ever_built() &&
      gauss_old_.size() == triangles_.size()) {
    old_triangles.swap(triangles_);
    old_states.swap(gauss_old_);
  }
  remesher_.remesh(model_, merging_, triangles_, triangle_body_);
  corrections_.tool_covering_triangles = remesher_.tool_covering_triangles();
  times_.remesh += seconds_since(t0);
  const auto t1 = Clock::now();
  interpolate_to_gauss_points(triangles_, model_.particles.state, gauss_old_);
  if (!old_triangles.empty())
    kept_elements_ = keep_surviving_states(old_triangles, old_states, triangles_, gauss_old_);
  times_.transfer += seconds_since(t1);
  mesh_current_ = true;
  interface_current_ = false;
}

void Simulation::build_interfaces() {
  if (model_.contacts.empty()) return;
  const auto t0 = Clock::now();
  // Free particles get contact elements in dynamic runs only (contact/interface_mesh.hpp). A
  // merged particle sits on its partner and moves with it: no equations, so no contact (as an
  // interior particle next to a wall its node-to-segment element would be its only stiffness).
  const std::vector<uint8_t> merged = merging_.follower_flags();
  const InterfaceStats stats =
      contact_.rebuild(model_, merged.empty() ? nullptr : &merged, integrator_->dynamic());
  ++corrections_.interface_builds;
  corrections_.gap_rejected_outside += stats.rejected_outside;
  corrections_.gap_capped_extended += stats.capped_extended;
  corrections_.penetrated_nodes += stats.penetrated;
  auto& overlaps = contact_.overlaps();
  // At t = 0 every crossing is an input error, also one that node-to-segment elements hold.
  if (increment_ == 0)
    overlaps.insert(overlaps.end(), stats.held_overlaps.begin(), stats.held_overlaps.end());
  if (!overlaps.empty() && increment_ > 0) {
    const auto& o = overlaps.front();
    const ContactPairConfig& pair = model_.contacts[o.pair];
    warnings_.warn_once(
        "overlap:" + pair.json_path,
        fmt::format("{}: '{}' and '{}' interpenetrate deeper than the shrink offset f h (their "
                    "boundaries cross at {} point(s), the first near ({:.6g}, {:.6g})); no "
                    "interface element can push them apart there. Raise normal_penalty, "
                    "lower dt or refine; history.csv column contact_overlaps counts them",
                    pair.json_path, pair.a, pair.b, overlaps.size(), o.at.x(), o.at.y()),
        time_);
  }
  times_.contact += seconds_since(t0);
}

Increment Simulation::prepare_increment(double dt) {
  const std::size_t n = model_.particles.size();
  Increment inc;
  inc.t_n = time_;
  inc.dt = dt;
  inc.model = &model_;
  inc.mesh = {&triangles_, &triangle_body_, &gauss_old_};
  inc.gauss_new = &gauss_new_;
  inc.contact = &contact_;
  inc.merging = &merging_;
  inc.previous_increment = &previous_increment_;
  inc.last_dt = last_dt_;
  inc.times = &times_;
  // Equations: particles in the mesh or in an interface element, minus prescribed components.
  inc.in_mesh.assign(n, 0);
  for (const Triangle& t : triangles_)
    for (int a = 0; a < 3; ++a) inc.in_mesh[t[a]] = 1;
  for (const InterfaceElement& el : contact_.elements())
    inc.in_mesh[el.p] = inc.in_mesh[el.q1] = inc.in_mesh[el.q2] = 1;
  inc.motion = prescribe_motion(model_, time_, dt);
  inc.dofs = number_equations(inc.in_mesh, inc.motion.prescribed);
  // External forces at t_{n+1} on the t_n geometry.
  const auto t0 = Clock::now();
  inc.fext = external_forces(model_, merging_, time_ + dt);
  times_.assemble += seconds_since(t0);
  return inc;
}

StepReport Simulation::advance(double dt) {
  bool remeshed = false;
  if (!mesh_current_) {
    remesh();
    remeshed = true;
  }
  if (!interface_current_) {
    build_interfaces();
    interface_current_ = true;
  }
  Increment inc = prepare_increment(dt);
  StepReport report = integrator_->solve(inc);
  report.remeshed = remeshed;
  if (!report.converged) return report;
  // Checks that reject a converged increment (it is then cut back like a failed one).
  report.message = check_finite_state(model_, triangle_body_, gauss_new_);
  if (report.message.empty())
    report.message = check_increment_size(model_, inc.in_mesh, inc.motion.du,
                                          settings_.newton.max_increment_over_h);
  if (!report.message.empty()) {
    report.converged = false;
    return report;
  }
  warn_beyond_full_density(model_, triangles_, triangle_body_, gauss_new_, time_, warnings_);
  commit_increment(inc);
  return report;
}

void Simulation::record_reactions(const Increment& inc) {
  for (std::size_t k = 0; k < model_.dirichlet.size(); ++k) {
    Vec2 r = Vec2::Zero();
    const DirichletCondition& d = model_.dirichlet[k];
    for (int32_t i : d.particles)
      for (int c = 0; c < 2; ++c)
        if (d.components[c]) r[c] -= inc.residual[i][c];
    reactions_[k] = r;
  }
  // Tool resultants and work (the force of each tool node on the bodies is -residual).
  for (std::size_t k = 0; k < model_.tools.size(); ++k) {
    Vec2 f = Vec2::Zero();
    for (int32_t i : model_.tools[k].nodes) {
      const Vec2 fi = -inc.residual[i];
      f += fi;
      tool_work_[k] += 0.5 * (tool_node_force_[i] + fi).dot(inc.motion.du[i]);
      tool_node_force_[i] = fi;
    }
    tool_forces_[k] = f;
  }
}

void Simulation::commit_increment(Increment& inc) {
  const double dt = inc.dt;
  record_reactions(inc);
  if (integrator_->dynamic() && !integrator_->dissipative())
    check_contact_time_step(model_, merging_, contact_, dt, time_, warnings_);
  contact_.commit(model_);
  // Gauss-point increments -> particles, with the element volumes at t_{n+1}.
  const auto t0 = Clock::now();
  const Particles& P = model_.particles;
  const std::vector<Vec2>& du = inc.motion.du;
  std::vector<double> weights(triangles_.size());
  for (std::size_t e = 0; e < triangles_.size(); ++e) {
    const Triangle& t = triangles_[e];
    weights[e] = triangle_geometry({P.x[t[0]] + du[t[0]], P.x[t[1]] + du[t[1]],
                                    P.x[t[2]] + du[t[2]]},
                                   model_.analysis, model_.thickness)
                     .weight;
  }
  smooth_to_nodes(triangles_, weights, gauss_new_, gauss_old_,
                  settings_.remesh.smoothing,
                  model_.particles.state);
  gauss_old_.swap(gauss_new_);
  times_.transfer += seconds_since(t0);
  move_particles(inc);
  time_ = time_ + dt;
  last_dt_ = dt;
  ++increment_;
  // Remesh at the next increment when scheduled; otherwise the connectivity is kept and the
  // Gauss-point state stays on its elements (no transfer needed).
  const int every = settings_.remesh.every;
  mesh_current_ = !(every > 0 && increment_ % every == 0);
  interface_current_ = false;  // the particles moved: rebuild the interface mesh
  compute_energies();
}

void Simulation::move_particles(Increment& inc) {
  Particles& P = model_.particles;
  const double dt = inc.dt;
  const bool dynamic = integrator_->dynamic();
  std::vector<Vec2>& du = inc.motion.du;
  double work = 0;
  for (std::size_t i = 0; i < P.size(); ++i) {
    if (merging_.is_merged(i)) continue;  // moved with its root below
    if (inc.in_mesh[i]) {
      work += 0.5 * (last_external_[i] + inc.fext[i]).dot(du[i]);
      integrator_->update_motion(du[i], dt, P.v[i], P.a[i]);
      P.x[i] += du[i];
    } else if (inc.motion.prescribed[i][0] || inc.motion.prescribed[i][1]) {
      P.v[i] = du[i] / dt;
      P.x[i] += du[i];
    } else if (dynamic) {
      // Free particle (no element): ballistic flight under gravity until it reconnects.
      du[i] = P.v[i] * dt + 0.5 * dt * dt * model_.gravity;
      P.x[i] += du[i];
      P.v[i] += dt * model_.gravity;
      P.a[i] = model_.gravity;
    }
  }
  // Merged particles (remeshing.merge_distance) move with, and take the state of, their root.
  merging_.follow_roots(P, du);
  previous_increment_ = du;
  // Free particles in contact land inelastically (contact/interface_kernel.hpp).
  if (dynamic) settle_free_particles(contact_.elements(), contact_.sigma_n(), P.is_free, P.v, P.a);
  energies_.external_work += work;
  last_external_ = inc.fext;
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
