// Linear 3-node triangle kernels (one Gauss point at the centroid), plane strain and axisymmetric.
// Pure functions: geometry + state in, fixed-size Eigen matrices out; no allocation.
//
// Kinematics (SPEC §3, updated Lagrangian): the reference of every increment is the
// configuration at t_n. Within the increment the element is treated in a total-Lagrangian way
// relative to t_n: F = I + grad_n(du), the step Green-Lagrange strain E = (F^T F - I)/2, the
// material returns the 2nd Piola-Kirchhoff stress S relative to t_n (S = sigma_n at du = 0), and
// the Cauchy stress at t_{n+1} is the push-forward sigma = F S F^T / J. A rigid rotation gives
// E = 0 exactly and sigma_{n+1} = R sigma_n R^T: the update is objective (invariants preserved).
#pragma once
#include "pfem/common/types.hpp"

namespace pfem {

using StrainOperator = Eigen::Matrix<double, 4, 6>;

// Geometry of a triangle in the reference configuration of the increment.
struct TriangleGeometry {
  double area = 0;                 // signed area (> 0 for counter-clockwise nodes)
  std::array<Vec2, 3> grad;        // dN_a/dX, constant over the element
  double radius = 0;               // centroid radius (axisymmetric), x-coordinate
  double weight = 0;               // integration weight: area*thickness or 2*pi*r*area
};

TriangleGeometry triangle_geometry(const std::array<Vec2, 3>& X, AnalysisType type,
                                   double thickness);

// Deformation of the step from the nodal displacement increments du = [u1x u1y u2x u2y u3x u3y].
struct StepDeformation {
  Mat2 F = Mat2::Identity();       // in-plane deformation gradient of the step
  double F33 = 1;                  // out-of-plane (0 strain) or hoop stretch 1 + u_r/r
  Voigt E = Voigt::Zero();         // Green-Lagrange strain, [Exx, Eyy, Ezz, 2Exy]
  double J = 1;                    // det F * F33
};

StepDeformation step_deformation(const TriangleGeometry& g, const Vec6& du, AnalysisType type);

// Variation of E with respect to the nodal displacements: dE = B(F) d(du).
StrainOperator strain_operator(const TriangleGeometry& g, const StepDeformation& d,
                               AnalysisType type);

// Internal force f = B^T S w (eq. 2.19 with the weak form 2.13 evaluated on the t_n configuration).
inline Vec6 internal_force(const TriangleGeometry& g, const StrainOperator& B, const Voigt& S) {
  return B.transpose() * S * g.weight;
}

// Consistent tangent: material part B^T C B w plus the initial-stress (geometric) part.
Mat6 tangent_stiffness(const TriangleGeometry& g, const StrainOperator& B, const Mat4& C,
                       const Voigt& S, AnalysisType type);

// Cauchy stress at t_{n+1}: sigma = F S F^T / J (Voigt, with sigma_zz = F33^2 S_zz / J).
Voigt push_forward(const Voigt& S, const StepDeformation& d);

// Small-strain B matrix (F = I) on the given geometry: used by tests and the patch test.
StrainOperator small_strain_operator(const TriangleGeometry& g, AnalysisType type);

double von_mises(const Voigt& s);

}  // namespace pfem
