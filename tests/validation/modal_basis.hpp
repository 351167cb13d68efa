// The modal basis of a linear elastic discrete model on its current mesh: K from the engine's
// triangle kernels (stress-free state), lumped particle masses, dense eigenproblem. The
// vibration tests (newmark_energy, bossak_dissipation) compare the engine with it.
#pragma once
#include "pfem/fem/triangle_kernel.hpp"
#include "pfem/io/case.hpp"
#include "pfem/material/linear_elastic.hpp"
#include "pfem/solver/simulation.hpp"

#include <Eigen/Eigenvalues>

#include <cstdint>
#include <vector>

namespace pfem::validation {

struct ModalBasis {
  std::vector<int32_t> eq;      // equation of particle component 2*i+c, -1 if prescribed
  Eigen::VectorXd mass;         // lumped mass per equation
  Eigen::VectorXd omega;        // ascending circular frequencies
  Eigen::MatrixXd phi;          // M-orthonormal mode shapes (columns)
};

// The first material's E and nu make the stiffness (the tests have one material).
inline ModalBasis modal_basis(const Simulation& sim, const CaseConfig& cfg) {
  const Model& model = sim.model();
  const Particles& P = model.particles;
  const std::size_t n = P.size();
  ModalBasis mb;
  std::vector<uint8_t> fixed(2 * n, 0);
  for (const DirichletCondition& d : model.dirichlet)
    for (int32_t i : d.particles)
      for (int c = 0; c < 2; ++c)
        if (d.components[c]) fixed[2 * i + c] = 1;
  mb.eq.assign(2 * n, -1);
  int nf = 0;
  for (std::size_t k = 0; k < 2 * n; ++k)
    if (!fixed[k]) mb.eq[k] = nf++;
  mb.mass.resize(nf);
  for (std::size_t k = 0; k < 2 * n; ++k)
    if (mb.eq[k] >= 0) mb.mass[mb.eq[k]] = P.mass[k / 2];
  // Stress-free initial state: the tangent is the small-strain B^T C B w of each triangle.
  const Mat4 C = isotropic_elasticity(cfg.materials.at(0).E, cfg.materials.at(0).nu);
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(nf, nf);
  for (const Triangle& t : sim.triangles()) {
    const TriangleGeometry g =
        triangle_geometry({P.x[t[0]], P.x[t[1]], P.x[t[2]]}, model.analysis, model.thickness);
    const StrainOperator B = small_strain_operator(g, model.analysis);
    const Mat6 Ke = tangent_stiffness(g, B, C, Voigt::Zero(), model.analysis);
    for (int a = 0; a < 6; ++a) {
      const int32_t qa = mb.eq[2 * t[a / 2] + a % 2];
      if (qa < 0) continue;
      for (int b = 0; b < 6; ++b) {
        const int32_t qb = mb.eq[2 * t[b / 2] + b % 2];
        if (qb >= 0) K(qa, qb) += Ke(a, b);
      }
    }
  }
  // M diagonal: K phi = w^2 M phi  <=>  (M^-1/2 K M^-1/2) y = w^2 y,  phi = M^-1/2 y.
  const Eigen::VectorXd s = mb.mass.cwiseSqrt().cwiseInverse();
  const Eigen::MatrixXd A = s.asDiagonal() * K * s.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(A);
  mb.omega = es.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  mb.phi = s.asDiagonal() * es.eigenvectors();
  return mb;
}

}  // namespace pfem::validation
