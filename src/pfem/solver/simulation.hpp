// One PFEM increment (SPEC §2, Cuadro 1.1): remesh -> interpolate state to Gauss points ->
// Newton-Raphson on the displacement increment (quasi-static, Newmark or Bossak) -> smooth the
// Gauss-point increments to the particles -> move the particles.
#pragma once
#include "pfem/common/types.hpp"
#include "pfem/contact/interface_mesh.hpp"
#include "pfem/geometry/alpha_shape_mesh.hpp"
#include "pfem/io/case.hpp"
#include "pfem/model/model.hpp"
#include "pfem/solver/sparse_system.hpp"
#include "pfem/transfer/state_transfer.hpp"

#include <string>
#include <vector>

namespace pfem {

struct PhaseTimes {
  double remesh = 0, contact = 0, assemble = 0, solve = 0, transfer = 0, output = 0;
};

struct StepReport {
  bool converged = false;
  int iterations = 0;
  int line_search_cuts = 0;   // Newton corrections halved by the backtracking line search
  bool stalled = false;       // accepted by newton.accept_residual, not by the tolerances
  double residual = 0;        // final relative residual norm
  double displacement = 0;    // final relative correction norm
  bool remeshed = false;
  std::string message;        // why it failed
  const char* backend = "";
};

struct ContactStats {
  std::size_t elements = 0;        // interface elements built for the increment
  std::size_t active = 0;          // in contact (eps_N < 0) at convergence
  std::size_t sliding = 0;         // slipping (Coulomb) or viscous (Norton-Hoff)
  double max_penetration = 0;      // max -h_c eps_N over active elements, mm
  double max_penetration_ratio = 0;  // same, divided by the local h
  std::size_t overlaps = 0;        // points where partner boundaries cross (no element there)
};

struct Energies {
  double kinetic = 0, strain = 0, gravity_potential = 0, external_work = 0;
  double mass = 0;            // sum of particle masses (constant by construction)
  double mesh_mass = 0;       // integral of the density field over the current mesh
};

class Simulation {
 public:
  Simulation(const CaseConfig& config, Model model);

  // Advance by dt. On failure (Newton did not converge) nothing is changed, so the caller can
  // retry with a smaller dt.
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
  const std::vector<InterfaceElement>& interface_elements() const { return interface_; }
  const ContactStats& contact_stats() const { return contact_stats_; }
  std::size_t free_particle_count() const;
  // Particles that follow another one (remeshing.merge_distance).
  std::size_t merged_particle_count() const { return merged_count_; }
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
    return moving_mass_.empty() ? model_.particles.mass : moving_mass_;
  }
  // Recompute energies and mass integrals from the current state (after editing it directly).
  void compute_energies();
  // Warnings raised during the run (each kind once), oldest first, e.g. a penalty contact that
  // the time step cannot resolve.
  const std::vector<std::string>& warnings() const { return warnings_; }
  // Force a remesh at the start of the next increment.
  void request_remesh() { mesh_current_ = false; }

 private:
  const CaseConfig& config_;
  Model model_;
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
  bool mesh_ever_built_ = false;
  // Each particle's h in the first mesh (the reference length of remeshing.merge_distance and
  // remeshing.tool_overlap_depth; empty when both are off). remeshing.merge_distance: the
  // particle each one follows (-1: none), and the mass each particle moves with (its own plus
  // its followers'); empty while nothing has merged.
  std::vector<double> initial_h_;
  std::vector<int32_t> merged_into_;
  std::vector<double> moving_mass_;
  std::vector<uint8_t> merge_held_;  // particles with a boundary condition (never merged)
  std::size_t merged_count_ = 0;
  MeshingCorrections corrections_;
  int32_t merge_root(int32_t i) const {
    while (merged_into_[i] >= 0) i = merged_into_[i];
    return i;
  }
  double moving_mass(std::size_t i) const {
    return moving_mass_.empty() ? model_.particles.mass[i] : moving_mass_[i];
  }
  bool is_merged(std::size_t i) const { return !merged_into_.empty() && merged_into_[i] >= 0; }
  // Merges the pairs of `triangles` (global ids) closer than merge_distance h0; returns how many.
  std::size_t merge_crowded_particles(const std::vector<Triangle>& triangles);
  // remeshing.keep_element_state: how many elements of the last remesh kept their own state.
  std::size_t kept_elements_ = 0;
  bool interface_current_ = false;    // interface mesh built on the current positions

  // Per-increment data.
  std::vector<Vec2> previous_increment_;
  std::vector<Vec2> reactions_;
  std::vector<Vec2> tool_forces_;
  std::vector<double> tool_work_;
  std::vector<Vec2> tool_node_force_;  // per particle (tool nodes only): force at t_n
  std::vector<InterfaceElement> interface_;
  std::vector<double> interface_sigma_t_;  // converged tangential stress per interface element
  ContactStats contact_stats_, contact_trial_;
  std::vector<double> interface_eps_, interface_eps_prev_, interface_sigma_t_new_,
      interface_sigma_n_;
  std::vector<Vec6> interface_force_;
  std::vector<InterfaceStats::Overlap> interface_overlaps_;
  double pen_change_ = 0;
  void build_interfaces();
  // Stiffness pattern and linear solver kept across increments (reused while unchanged).
  SparsePattern pattern_;
  ElementStencils pattern_connectivity_;
  std::vector<int32_t> pattern_eq_;
  bool pattern_valid_ = false;
  LinearSolver solver_;
  std::vector<Vec2> last_external_;   // external nodal forces of the last increment (work)

  void remesh();
  // Flags of the elements of F-bar bodies (any: at least one).
  std::vector<uint8_t> fbar_elements(bool& any) const;
  bool has_self_contact(std::size_t body) const;
  // Removes from a new body mesh (particles ids, positions pts) the triangles that cover a rigid
  // tool the body is paired with (geometry/wall_overlap.hpp) and refreshes its boundary.
  void drop_triangles_covering_tools(std::size_t b, const std::vector<int32_t>& ids,
                                     const std::vector<Vec2>& pts, BodyMesh& mesh);
  // For a failed factorisation: the free equation with the smallest stiffness (particle, body,
  // position, component, its diagonal against the median, and what holds it).
  std::string describe_weakest_equation(const SparseMatrix& K, const std::vector<int32_t>& diagonal,
                                        const std::vector<int32_t>& eq) const;
  bool would_weld_self_contact(const Body& body, const std::vector<Vec2>& pts,
                               const BodyMesh& mesh) const;
  std::vector<std::string> warnings_, warning_keys_;
  void warn_once(const std::string& key, const std::string& message);
  // omega_c dt above which the trapezoidal rule no longer resolves the contact oscillation
  // (period < pi increments): the contact opens and closes from one increment to the next.
  static constexpr double kMaxContactOmegaDt = 2.0;
  void check_contact_time_step(double dt, double bossak_alpha);
  // Gravity, surface loads and point forces at time t on the current geometry.
  std::vector<Vec2> external_forces(double t) const;
  // a_0 = M^-1 (F_ext(0) - F_int(0)) so that dynamic runs start in balance (Cuadro 2.1 step 1).
  void set_initial_acceleration();
  void set_initial_masses();
};

}  // namespace pfem
