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

// Stress rate of the step (SPEC §3: rotate with the incremental rotation). A material returns its
// stress tau^ of the step in the t_n frame, e.g. tau^ = sigma_n + C : E. Read as a 2nd
// Piola-Kirchhoff stress and pushed forward with F (F tau^ F^T / J), the carried stress would
// follow the Truesdell rate with constant moduli: a pressure p then changes the incremental
// response by terms of order p (the transverse wave modulus becomes mu + sigma_nn, so a powder with
// E = 0.1 MPa under a punch loses ellipticity once its compression exceeds the shear modulus).
// Instead tau^ is the step-relative Kirchhoff stress rotated back, tau_{n+1} = R tau^ R^T: the
// Jaumann rate tau_dot - w tau + tau w = C : d, in which a pressure is only rotated. Its PK2
// stress is S = U^-1 tau^ U^-1 = tau^ - (sigma_c E + E sigma_c) + O(|E|^2), sigma_c the stress the
// material carries through the step (its S at E = 0: sigma_n for elasticity, the relaxed stress
// for the flow model). This function adds that term to S and to its tangent (dE -> -(sigma_c dE +
// dE sigma_c), symmetric). A rigid rotation (E = 0) is unaffected.
void kirchhoff_rate_correction(const Voigt& sigma_c, const Voigt& E, Voigt& S, Mat4& tangent);
Mat4 kirchhoff_rate_tangent(const Voigt& sigma_c);  // the map dE -> -(sigma_c dE + dE sigma_c)

// Cauchy stress at t_{n+1}: sigma = F S F^T / J (Voigt, with sigma_zz = F33^2 S_zz / J).
Voigt push_forward(const Voigt& S, const StepDeformation& d);

// Small-strain B matrix (F = I) on the given geometry: used by tests and the patch test.
StrainOperator small_strain_operator(const TriangleGeometry& g, AnalysisType type);

double von_mises(const Voigt& s);

}  // namespace pfem
