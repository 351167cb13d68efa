// Assembly of one Newton iteration (eq. 2.19 without the inertia terms): the internal forces and
// tangents of the triangles (standard or F-bar) and of the ACIM interface elements, scattered
// into a CSR pattern that is built once per mesh and reused while the connectivity and the
// equation numbering stay the same.
#pragma once
#include "pfem/contact/contact_state.hpp"
#include "pfem/fem/fbar.hpp"
#include "pfem/fem/triangle_kernel.hpp"
#include "pfem/model/model.hpp"
#include "pfem/solver/sparse_system.hpp"

#include <string>
#include <vector>

namespace pfem {

// The mesh and state of the increment, fixed during its Newton loop.
struct IncrementMesh {
  const std::vector<Triangle>* triangles = nullptr;
  const std::vector<int32_t>* triangle_body = nullptr;
  const std::vector<StateVec>* gauss_old = nullptr;  // state at t_n per element
};

// What one iteration's assembly found wrong.
struct AssemblyFailure {
  bool any = false;
  std::size_t inverted;          // lowest-numbered inverted element (n_elements: none)
  std::string material;          // first material update that threw, with its element
};

class Assembler {
 public:
  // Per increment: reference geometry, F-bar patches, the pattern (rebuilt only when needed),
  // the stress carried by the Jaumann rate, and the zeroed matrix with its diagonal positions.
  // rayleigh_b > 0 (dynamic schemes only) adds the stiffness-proportional damping b K v, with K
  // the tangent of the step's first iteration (c_vel = d v_{n+1} / d du).
  void begin_increment(const Model& model, const IncrementMesh& mesh, const ContactState& contact,
                       const DofMap& dofs, double dt, bool jaumann, double rayleigh_b,
                       double c_vel);

  // Iteration `it`: internal forces (fint, all particles) and the tangent at du_eval; the trial
  // state per element goes to gauss_new. linearised: the first iteration is linearised about t_n
  // (the forces get K du_prescribed). v_new: the velocities for the damping force.
  AssemblyFailure assemble(int it, const std::vector<Vec2>& du_eval,
                           const std::vector<Vec2>& v_new, const std::vector<Vec2>& du_prescribed,
                           bool linearised, bool freeze_contacts, ContactState& contact,
                           std::vector<StateVec>& gauss_new, std::vector<Vec2>& fint);

  SparseMatrix& matrix() { return K_; }
  // Position in the value array of each equation's diagonal (-1: none).
  const std::vector<int32_t>& diagonal() const { return diagonal_; }
  // The fill-reducing ordering of the solver must be recomputed (the structure changed).
  bool structure_changed() const { return structure_changed_; }
  // Whether the last assembly's interface tangents were symmetric (frictionless or sticking).
  bool interfaces_symmetric() const { return interfaces_symmetric_; }
  // Squared force the frozen contact states added to the laws' own in the last assembly.
  double frozen_force2() const { return frozen_force2_; }
  // Reference geometry of element e (t_n).
  const TriangleGeometry& geometry(std::size_t e) const { return geom_[e]; }

 private:
  void build_pattern(const IncrementMesh& mesh, const ContactState& contact, const DofMap& dofs);
  // One triangle's update and contribution; false (and failure noted) when it inverts or its
  // material cannot return a state.
  bool assemble_element(std::size_t e, int it, const std::vector<Vec2>& du_eval,
                        const std::vector<Vec2>& v_new, const std::vector<Vec2>& du_prescribed,
                        bool linearised, bool parallel, std::vector<StateVec>& gauss_new,
                        std::vector<Vec2>& fint, AssemblyFailure& failure);
  void assemble_interfaces(int it, const std::vector<Vec2>& du_eval, bool freeze_contacts,
                           ContactState& contact, std::vector<Vec2>& fint);

  const Model* model_ = nullptr;
  IncrementMesh mesh_;
  double dt_ = 0, rayleigh_b_ = 0, c_vel_ = 0;
  bool jaumann_ = false, stiffness_damping_ = false;
  std::vector<TriangleGeometry> geom_;
  std::vector<uint8_t> fbar_element_;
  bool any_fbar_ = false;
  FbarPatches patches_;
  std::vector<Voigt> carried_stress_;            // Jaumann rate: the stress carried per element
  std::vector<StepDeformation> fbar_step_;       // F-bar: own step and volume change per element
  std::vector<VolumeChange> fbar_volume_;
  std::vector<Mat6> damping_K_;                  // first-iteration tangents (stiffness damping)
  std::vector<Eigen::MatrixXd> damping_K_fbar_;
  // Pattern kept across increments.
  SparsePattern pattern_;
  ElementStencils pattern_connectivity_;
  std::vector<int32_t> pattern_eq_;
  bool pattern_valid_ = false;
  bool structure_changed_ = true;
  SparseMatrix K_;
  std::vector<int32_t> diagonal_;
  bool interfaces_symmetric_ = true;
  double frozen_force2_ = 0;
};

// Flags of the elements of F-bar bodies; any: at least one.
std::vector<uint8_t> fbar_elements(const Model& model, const std::vector<int32_t>& triangle_body,
                                   bool& any);

}  // namespace pfem
