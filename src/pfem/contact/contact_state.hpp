// Contact state carried between increments and through the Newton iterations of one increment
// (ACIM, SPEC §5): the interface elements of the current positions, the converged tangential
// stress of each (Coulomb stick memory, kept across rebuilds), each iteration's trial response,
// and the nodal contact tractions and pressures written to the particles at convergence.
#pragma once
#include "pfem/contact/interface_kernel.hpp"
#include "pfem/contact/interface_mesh.hpp"
#include "pfem/model/model.hpp"

#include <vector>

namespace pfem {

struct ContactStats {
  std::size_t elements = 0;          // interface elements built for the increment
  std::size_t active = 0;            // in contact (eps_N < 0) at convergence
  std::size_t sliding = 0;           // slipping (Coulomb) or viscous (Norton-Hoff)
  double max_penetration = 0;        // max -h_c eps_N over active elements, mm
  double max_penetration_ratio = 0;  // same, divided by the local h
  std::size_t overlaps = 0;          // points where partner boundaries cross (no element there)
};

class ContactState {
 public:
  // Rebuilds the interface mesh on the current positions (and the tools' boundary normals).
  // skip: particles that take no part in contact (null: none); free_particle_contact: free
  // particles get node-to-segment elements (dynamic runs). Elements that reappear keep their
  // converged tangential stress; new ones take it from the particles' contact tractions.
  InterfaceStats rebuild(Model& model, const std::vector<uint8_t>* skip,
                         bool free_particle_contact);
  // Crossings of partner boundaries that no interface element holds apart (last rebuild).
  std::vector<InterfaceStats::Overlap>& overlaps() { return overlaps_; }
  const std::vector<InterfaceStats::Overlap>& overlaps() const { return overlaps_; }

  // Sizes the per-iteration arrays for the elements of this increment.
  void begin_increment();
  void begin_iteration();
  // Response of element k to the nodal increments du (p, q1, q2) in Newton iteration `iteration`
  // (frozen states: see interface_response), recorded as the trial state.
  InterfaceResponse evaluate(std::size_t k, const Model& model, const Vec6& du, double dt,
                             bool freeze, int iteration, double* frozen_force);
  // The trial statistics of the last iteration and the largest change of penetration between
  // its two last iterates, relative to h (the third convergence norm, Cuadros 3.9/3.12/3.14).
  const ContactStats& trial() const { return trial_; }
  double penetration_change() const { return pen_change_; }

  // The increment converged: its trial stresses become the state, and each particle gets the
  // traction and pressure of its interface elements.
  void commit(Model& model);

  const std::vector<InterfaceElement>& elements() const { return elements_; }
  std::size_t size() const { return elements_.size(); }
  // Converged normal pseudo-stress per element (<= 0 in contact).
  const std::vector<double>& sigma_n() const { return sigma_n_; }
  const ContactStats& stats() const { return stats_; }

 private:
  void update_nodal_tractions(Model& model) const;

  std::vector<InterfaceElement> elements_;
  std::vector<double> sigma_t_;      // converged tangential stress per element
  std::vector<InterfaceStats::Overlap> overlaps_;
  ContactStats stats_, trial_;
  // Per iteration of the increment being solved.
  std::vector<double> eps_, eps_prev_, sigma_t_new_, sigma_n_;
  std::vector<Vec6> force_;
  std::vector<ContactMode> mode_;    // open / stick / slip of the last iteration
  double pen_change_ = 0;
};

}  // namespace pfem
