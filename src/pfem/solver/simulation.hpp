// One PFEM increment (SPEC §2, Cuadro 1.1): remesh the bodies -> build the contact interface ->
// interpolate the particles' state to the Gauss points -> solve the increment with the time
// integrator -> smooth the Gauss-point increments to the particles -> move the particles.
// Simulation orchestrates these stages; each lives in its own part (docs/architecture.md).
#pragma once
#include "pfem/common/types.hpp"
#include "pfem/contact/contact_state.hpp"
#include "pfem/config/case_config.hpp"
#include "pfem/model/body_remesher.hpp"
#include "pfem/model/model.hpp"
#include "pfem/model/particle_merging.hpp"
#include "pfem/solver/diagnostics.hpp"
#include "pfem/solver/time_integrator.hpp"

#include <memory>
#include <string>
#include <vector>

namespace pfem {

struct Energies {
  double kinetic = 0, strain = 0, gravity_potential = 0, external_work = 0;
  double mass = 0;            // sum of particle masses (constant by construction)
  double mesh_mass = 0;       // integral of the density field over the current mesh
};

// The solver settings a simulation runs with (copied from the case: a Simulation owns them).
struct SimulationSettings {
  TimeConfig time;
  NewtonConfig newton;
  RemeshConfig remesh;
  bool jaumann_rate = false;
  static SimulationSettings from(const CaseConfig& config) {
    return {config.time, config.newton, config.remesh, config.jaumann_rate};
  }
};

class Simulation {
 public:
  Simulation(const CaseConfig& config, Model model);
  Simulation(const SimulationSettings& settings, Model model);
  ~Simulation();

  // Advance by dt. On failure (the increment did not converge) nothing is changed, so the caller
  // can retry with a smaller dt.
  StepReport advance(double dt);

  double time() const { return time_; }
  std::size_t increment() const { return increment_; }
  const Model& model() const { return model_; }
  Model& model() { return model_; }
  const std::vector<Triangle>& triangles() const { return triangles_; }
  const std::vector<int32_t>& triangle_body() const { return triangle_body_; }
  const std::vector<StateVec>& gauss_state() const { return gauss_old_; }
  // Elements of the last remesh that kept their own state (remeshing.keep_element_state).
  std::size_t kept_elements() const { return kept_elements_; }
  Energies energies() const { return energies_; }
  const PhaseTimes& times() const { return times_; }
  PhaseTimes& times() { return times_; }
  // Reaction force (sum over its particles of the constrained components) of each Dirichlet
  // condition at the last converged increment.
  const std::vector<Vec2>& reactions() const { return reactions_; }
  // Resultant contact force EXERTED BY each rigid tool on the bodies at the last converged
  // increment (the force on the tool is its opposite), like the boundary-condition reactions
  // (N; axisymmetric: total over the circumference).
  const std::vector<Vec2>& tool_forces() const { return tool_forces_; }
  // Work done since t = 0 by each tool on the bodies it touches, N mm: per tool node, the
  // trapezoidal rule over each increment of the node's force on the bodies times its motion.
  const std::vector<double>& tool_work() const { return tool_work_; }
  const std::vector<InterfaceElement>& interface_elements() const { return contact_.elements(); }
  const ContactStats& contact_stats() const { return contact_.stats(); }
  std::size_t free_particle_count() const;
  // Particles that follow another one (remeshing.merge_distance).
  std::size_t merged_particle_count() const { return merging_.merged_count(); }
  // Run totals of the meshing and contact-search corrections (summary.json
  // "meshing_corrections"): what the mesher and the interface builder decided against the raw
  // geometry. Interface counts are summed over every interface build (one per increment).
  struct MeshingCorrections {
    std::size_t tool_covering_triangles = 0;  // removed by remeshing.tool_overlap_depth
    std::size_t interface_builds = 0;
    std::size_t gap_rejected_outside = 0;     // InterfaceStats::rejected_outside
    std::size_t gap_capped_extended = 0;      // InterfaceStats::capped_extended
    std::size_t penetrated_nodes = 0;         // InterfaceStats::penetrated (node-to-segment)
  };
  const MeshingCorrections& meshing_corrections() const { return corrections_; }
  // The mass each particle moves with: its own plus that of the particles merged into it.
  const std::vector<double>& moving_masses() const {
    return merging_.moving_masses(model_.particles);
  }
  // Recompute energies and mass integrals from the current state (after editing it directly).
  void compute_energies();
  // Warnings raised during the run (each kind once), oldest first, e.g. a penalty contact that
  // the time step cannot resolve.
  const std::vector<std::string>& warnings() const { return warnings_.messages(); }
  // Force a remesh at the start of the next increment.
  void request_remesh() { mesh_current_ = false; }
  // Newton settings for the next increments (e.g. a study of the iterations of one increment).
  void set_newton(const NewtonConfig& newton);

 private:
  void remesh();
  void build_interfaces();
  // The increment's prescribed motion, equations and loads, before the integrator solves it.
  Increment prepare_increment(double dt);
  // A converged increment: reactions and tool work, contact state, smoothing, particle motion.
  void commit_increment(Increment& inc);
  void record_reactions(const Increment& inc);
  void move_particles(Increment& inc);
  // Errors of the case that show only on the first mesh (overlapping partners, loads on no edge).
  void check_initial_geometry() const;
  // The time integrator the settings name.
  std::unique_ptr<TimeIntegrator> make_integrator() const;

  SimulationSettings settings_;
  Model model_;
  std::unique_ptr<TimeIntegrator> integrator_;
  double time_ = 0;
  std::size_t increment_ = 0;
  double last_dt_ = 0;
  PhaseTimes times_;
  Energies energies_;

  // Current mesh (all bodies) and Gauss-point state.
  std::vector<Triangle> triangles_;
  std::vector<int32_t> triangle_body_;
  std::vector<StateVec> gauss_old_;   // state at t_n at each Gauss point
  std::vector<StateVec> gauss_new_;   // trial state at t_{n+1}
  bool mesh_current_ = false;         // mesh built on the current particle positions
  bool interface_current_ = false;    // interface mesh built on the current positions
  BodyRemesher remesher_;
  ParticleMerging merging_;
  ContactState contact_;
  MeshingCorrections corrections_;
  std::size_t kept_elements_ = 0;

  // Per-increment data.
  std::vector<Vec2> previous_increment_;
  std::vector<Vec2> reactions_;
  std::vector<Vec2> tool_forces_;
  std::vector<double> tool_work_;
  std::vector<Vec2> tool_node_force_;  // per particle (tool nodes only): force at t_n
  std::vector<Vec2> last_external_;    // external nodal forces of the last increment (work)
  WarningLog warnings_;
};

}  // namespace pfem
