#include "pfem/solver/assembler.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace pfem {

std::vector<uint8_t> fbar_elements(const Model& model, const std::vector<int32_t>& triangle_body,
                                   bool& any) {
  std::vector<uint8_t> fbar(triangle_body.size(), 0);
  any = false;
  for (std::size_t e = 0; e < triangle_body.size(); ++e)
    if (model.bodies[triangle_body[e]].formulation == ElementFormulation::Fbar) {
      fbar[e] = 1;
      any = true;
    }
  return fbar;
}

void Assembler::begin_increment(const Model& model, const IncrementMesh& mesh,
                                const ContactState& contact, const DofMap& dofs, double dt,
                                bool jaumann, double rayleigh_b, double c_vel) {
  model_ = &model;
  mesh_ = mesh;
  dt_ = dt;
  jaumann_ = jaumann;
  rayleigh_b_ = rayleigh_b;
  c_vel_ = c_vel;
  stiffness_damping_ = rayleigh_b > 0;
  const Particles& P = model.particles;
  const std::vector<Triangle>& triangles = *mesh.triangles;
  const std::size_t ne = triangles.size();
  // Reference-configuration geometry of the increment (fixed during Newton).
  geom_.resize(ne);
#pragma omp parallel for schedule(static) if (ne > kParallelMinItems)
  for (std::size_t e = 0; e < ne; ++e) {
    const Triangle& t = triangles[e];
    geom_[e] = triangle_geometry({P.x[t[0]], P.x[t[1]], P.x[t[2]]}, model.analysis,
                                 model.thickness);
  }
  // F-bar bodies (fem/fbar.hpp): their elements couple their whole node patch.
  fbar_element_ = fbar_elements(model, *mesh.triangle_body, any_fbar_);
  patches_ = FbarPatches{};
  if (any_fbar_) patches_.build(triangles, fbar_element_, geom_, P.size());
  build_pattern(mesh, contact, dofs);
  K_ = pattern_.make_matrix();
  diagonal_.assign(dofs.n_free, -1);
  for (int32_t col = 0; col < dofs.n_free; ++col)
    for (SparseMatrix::InnerIterator it(K_, col); it; ++it)
      if (it.row() == col) diagonal_[col] = static_cast<int32_t>(&it.value() - K_.valuePtr());
  // analysis.stress_rate = "jaumann": the stress carried through the increment by the
  // stress-rate term (kirchhoff_rate_correction, fem/triangle_kernel.hpp): sigma_n for elastic
  // and elasto-plastic materials, the relaxed stress for the flow model.
  carried_stress_.assign(jaumann ? ne : 0, Voigt::Zero());
  if (jaumann) {
#pragma omp parallel for schedule(static) if (ne > kParallelMinItems)
    for (std::size_t e = 0; e < ne; ++e) {
      const Material& mat = *model.materials[model.bodies[(*mesh.triangle_body)[e]].material];
      try {
        carried_stress_[e] = mat.carried_stress((*mesh.gauss_old)[e], dt);
      } catch (const std::exception&) {
        carried_stress_[e] = stress_of((*mesh.gauss_old)[e]);  // the Newton loop reports it
      }
    }
  }
  fbar_step_.assign(any_fbar_ ? ne : 0, StepDeformation{});
  fbar_volume_.assign(any_fbar_ ? ne : 0, VolumeChange{});
  damping_K_.assign(stiffness_damping_ ? ne : 0, Mat6::Zero());
  damping_K_fbar_.assign(stiffness_damping_ && any_fbar_ ? ne : 0, Eigen::MatrixXd());
}

void Assembler::build_pattern(const IncrementMesh& mesh, const ContactState& contact,
                              const DofMap& dofs) {
  const std::vector<Triangle>& triangles = *mesh.triangles;
  const std::size_t ne = triangles.size(), ni = contact.size();
  ElementStencils connectivity;  // elements, then interface elements
  connectivity.start.reserve(ne + ni + 1);
  connectivity.nodes.reserve(3 * (ne + ni));
  for (std::size_t e = 0; e < ne; ++e) {
    if (any_fbar_ && fbar_element_[e])
      connectivity.add(patches_.stencil(e), patches_.stencil_size(e));
    else
      connectivity.add(triangles[e].data(), 3);
  }
  for (const InterfaceElement& el : contact.elements()) {
    const int32_t nodes[3] = {el.p, el.q1, el.q2};
    connectivity.add(nodes, 3);
  }
  // The pattern (and its scatter maps) is rebuilt only when the connectivity or the equation
  // numbering changed; the solver's symbolic analysis (fill-reducing ordering) only when the
  // compressed structure changed. With a kept mesh, or a remesh that reproduces the same
  // triangles, both are reused (docs/performance.md: the analysis is ~30 % of a large solve).
  if (pattern_valid_ && connectivity == pattern_connectivity_ && dofs.eq == pattern_eq_) {
    structure_changed_ = false;
    return;
  }
  SparsePattern fresh;
  fresh.build(dofs, model_->particles.size(), connectivity);
  structure_changed_ = !(pattern_valid_ && fresh.same_structure(pattern_));
  pattern_ = std::move(fresh);
  pattern_connectivity_ = std::move(connectivity);
  pattern_eq_ = dofs.eq;
  pattern_valid_ = true;
}

AssemblyFailure Assembler::assemble(int it, const std::vector<Vec2>& du_eval,
                                    const std::vector<Vec2>& v_new,
                                    const std::vector<Vec2>& du_prescribed, bool linearised,
                                    bool freeze_contacts, ContactState& contact,
                                    std::vector<StateVec>& gauss_new, std::vector<Vec2>& fint) {
  const std::vector<Triangle>& triangles = *mesh_.triangles;
  const std::size_t ne = triangles.size();
  const AnalysisType type = model_->analysis;
  std::fill(K_.valuePtr(), K_.valuePtr() + K_.nonZeros(), 0.0);
  std::fill(fint.begin(), fint.end(), Vec2::Zero());
  AssemblyFailure failure;
  failure.inverted = ne;
  const bool parallel = ne > kParallelMinItems;  // the loops' OpenMP condition
  // F-bar elements: own step and volume change first (an element needs its whole patch's).
  if (any_fbar_) {
#pragma omp parallel for schedule(static) if (parallel)
    for (std::size_t e = 0; e < ne; ++e) {
      if (!fbar_element_[e]) continue;
      const Triangle& t = triangles[e];
      Vec6 due;
      for (int a = 0; a < 3; ++a) due.segment<2>(2 * a) = du_eval[t[a]];
      fbar_step_[e] = step_deformation(geom_[e], due, type);
      fbar_volume_[e] = volume_change(geom_[e], fbar_step_[e], due, type);
    }
  }
  bool element_failure = false;
#pragma omp parallel for schedule(static) if (parallel)
  for (std::size_t e = 0; e < ne; ++e)
    if (!assemble_element(e, it, du_eval, v_new, du_prescribed, linearised, parallel, gauss_new,
                          fint, failure))
      element_failure = true;
  failure.any = element_failure;
  assemble_interfaces(it, du_eval, freeze_contacts, contact, fint);
  return failure;
}

bool Assembler::assemble_element(std::size_t e, int it, const std::vector<Vec2>& du_eval,
                                 const std::vector<Vec2>& v_new,
                                 const std::vector<Vec2>& du_prescribed, bool linearised,
                                 bool parallel, std::vector<StateVec>& gauss_new,
                                 std::vector<Vec2>& fint, AssemblyFailure& failure) {
  const Model& model = *model_;
  const AnalysisType type = model.analysis;
  const Triangle& t = (*mesh_.triangles)[e];
  const StateVec& state_n = (*mesh_.gauss_old)[e];
  const TriangleGeometry& g = geom_[e];
  const bool fbar = any_fbar_ && fbar_element_[e];
  auto note_inverted = [&failure](std::size_t k) {
#pragma omp critical(pfem_inverted_element)
    failure.inverted = std::min(failure.inverted, k);
  };
  StepDeformation d;
  if (fbar) {
    d = fbar_step_[e];
  } else {
    Vec6 due;
    for (int a = 0; a < 3; ++a) due.segment<2>(2 * a) = du_eval[t[a]];
    d = step_deformation(g, due, type);
  }
  if (!(d.J > 0)) {
    note_inverted(e);
    return false;
  }
  FbarKinematics kin;
  if (fbar) {
    kin = fbar_kinematics(patches_, e, d, fbar_volume_, type);
    if (!(kin.jbar > 0 && std::isfinite(kin.beta))) {
      note_inverted(e);
      return false;
    }
  }
  // What the material, the push-forward and the density see: F (standard) or Fbar.
  const StepDeformation& dm = fbar ? kin.d : d;
  MaterialPointInput in;
  in.E = dm.E;
  in.state_n = &state_n;
  in.dt = dt_;
  in.J = dm.J;
  MaterialPointOutput out;
  const Material& mat = *model.materials[model.bodies[(*mesh_.triangle_body)[e]].material];
  // A material that cannot return a state throws; an exception must not leave the (possibly
  // parallel) loop, so it becomes an element failure with its message.
  try {
    mat.update(in, out);
  } catch (const std::exception& ex) {
#pragma omp critical(pfem_material_failure)
    if (failure.material.empty())
      failure.material = fmt::format("element {} ({}): {}", e, mat.type(), ex.what());
    return false;
  }
  // Stress rate of the step: Jaumann rate of the Kirchhoff stress (fem/triangle_kernel.hpp).
  if (jaumann_) kirchhoff_rate_correction(carried_stress_[e], dm.E, out.S, out.tangent);
  StateVec s = out.state;
  s.segment<4>(kStressOffset) = push_forward(out.S, dm);
  s[kDensityOffset] = state_n[kDensityOffset] / dm.J;  // mass conservation
  gauss_new[e] = s;
  if (fbar) {
    const int ns = patches_.stencil_size(e);
    const int32_t* nodes = patches_.stencil(e);
    Eigen::VectorXd fe;
    Eigen::MatrixXd Ke;
    fbar_force_and_tangent(patches_, e, g, d, kin, fbar_volume_, out.S, out.tangent, type, fe, Ke);
    if (linearised) {
      Eigen::VectorXd dpe(2 * ns);
      for (int a = 0; a < ns; ++a) dpe.segment<2>(2 * a) = du_prescribed[nodes[a]];
      fe += Ke * dpe;
    }
    if (stiffness_damping_) {
      if (it == 1) damping_K_fbar_[e] = Ke;
      const Eigen::MatrixXd& Kd = damping_K_fbar_[e];
      Eigen::VectorXd ve(2 * ns);
      for (int a = 0; a < ns; ++a) ve.segment<2>(2 * a) = v_new[nodes[a]];
      fe += rayleigh_b_ * Kd * ve;
      Ke += (rayleigh_b_ * c_vel_) * Kd;
    }
    // Atomic adds only when the loop runs in parallel (the wide scatter is a third of the
    // F-bar assembly when serial).
    scatter_add(K_.valuePtr(), pattern_.scatter_map(e), Ke, parallel);
    for (int a = 0; a < ns; ++a)
      for (int c = 0; c < 2; ++c) {
#pragma omp atomic
        fint[nodes[a]][c] += fe[2 * a + c];
      }
    return true;
  }
  const StrainOperator B = strain_operator(g, d, type);
  Vec6 fe = internal_force(g, B, out.S);
  Mat6 Ke = tangent_stiffness(g, B, out.tangent, out.S, type);
  if (linearised) {
    Vec6 dpe;
    for (int a = 0; a < 3; ++a) dpe.segment<2>(2 * a) = du_prescribed[t[a]];
    fe += Ke * dpe;
  }
  if (stiffness_damping_) {
    if (it == 1) damping_K_[e] = Ke;
    const Mat6& Kd = damping_K_[e];
    Vec6 ve;
    for (int a = 0; a < 3; ++a) ve.segment<2>(2 * a) = v_new[t[a]];
    fe += rayleigh_b_ * Kd * ve;
    Ke += (rayleigh_b_ * c_vel_) * Kd;
  }
  scatter_add(K_.valuePtr(), pattern_.scatter(e), Ke);
  for (int a = 0; a < 3; ++a)
    for (int c = 0; c < 2; ++c) {
#pragma omp atomic
      fint[t[a]][c] += fe[2 * a + c];
    }
  return true;
}

void Assembler::assemble_interfaces(int it, const std::vector<Vec2>& du_eval,
                                    bool freeze_contacts, ContactState& contact,
                                    std::vector<Vec2>& fint) {
  // ACIM interface elements: assembled like elements, after them in the pattern.
  const std::size_t ne = mesh_.triangles->size();
  interfaces_symmetric_ = true;
  frozen_force2_ = 0;
  contact.begin_iteration();
  for (std::size_t k = 0; k < contact.size(); ++k) {
    const InterfaceElement& el = contact.elements()[k];
    const int32_t nodes[3] = {el.p, el.q1, el.q2};
    Vec6 due;
    for (int a = 0; a < 3; ++a) due.segment<2>(2 * a) = du_eval[nodes[a]];
    double frozen_force = 0;
    const InterfaceResponse r =
        contact.evaluate(k, *model_, due, dt_, freeze_contacts, it, &frozen_force);
    frozen_force2_ += frozen_force * frozen_force;
    interfaces_symmetric_ = interfaces_symmetric_ && r.symmetric;
    scatter_add(K_.valuePtr(), pattern_.scatter(ne + k), r.tangent);
    for (int a = 0; a < 3; ++a) fint[nodes[a]] += r.force.segment<2>(2 * a);
  }
}

}  // namespace pfem
