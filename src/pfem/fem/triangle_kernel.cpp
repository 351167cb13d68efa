#include "pfem/fem/triangle_kernel.hpp"

#include "pfem/common/assert.hpp"
#include "pfem/geometry/polygon.hpp"

#include <Eigen/LU>

#include <cmath>

namespace pfem {

TriangleGeometry triangle_geometry(const std::array<Vec2, 3>& X, AnalysisType type,
                                   double thickness) {
  PFEM_ASSERT(X[0].allFinite() && X[1].allFinite() && X[2].allFinite(),
              "triangle_geometry: node positions must be finite");
  PFEM_ASSERT(type == AnalysisType::Axisymmetric || thickness > 0,
              "triangle_geometry: plane strain needs a thickness > 0");
  TriangleGeometry g;
  const Vec2 e1 = X[1] - X[0], e2 = X[2] - X[0];
  const double twoA = cross(e1, e2);
  g.area = 0.5 * twoA;
  // dN_a/dX = (y_b - y_c, x_c - x_b) / 2A for (a, b, c) cyclic.
  for (int a = 0; a < 3; ++a) {
    const Vec2& Xb = X[(a + 1) % 3];
    const Vec2& Xc = X[(a + 2) % 3];
    g.grad[a] = Vec2(Xb.y() - Xc.y(), Xc.x() - Xb.x()) / twoA;
  }
  g.radius = (X[0].x() + X[1].x() + X[2].x()) / 3.0;
  // Axisymmetric weights integrate over the full circumference (2*pi), so forces are totals.
  g.weight = (type == AnalysisType::Axisymmetric) ? 2.0 * M_PI * g.radius * g.area
                                                  : g.area * thickness;
  return g;
}

StepDeformation step_deformation(const TriangleGeometry& g, const Vec6& du, AnalysisType type) {
  StepDeformation d;
  Mat2 H = Mat2::Zero();  // displacement gradient of the step
  for (int a = 0; a < 3; ++a) H += Vec2(du[2 * a], du[2 * a + 1]) * g.grad[a].transpose();
  d.F = Mat2::Identity() + H;
  double h33 = 0;  // hoop displacement gradient u_r / r
  if (type == AnalysisType::Axisymmetric) {
    h33 = (du[0] + du[2] + du[4]) / (3.0 * g.radius);  // N_a = 1/3 at the centroid
    d.F33 = 1.0 + h33;
  }
  // E = sym(H) + H^T H / 2 from the displacement gradient itself: forming F^T F - I would lose
  // about half the digits of very small strains to cancellation.
  const Mat2 HtH = H.transpose() * H;
  d.E << H(0, 0) + 0.5 * HtH(0, 0), H(1, 1) + 0.5 * HtH(1, 1), h33 + 0.5 * h33 * h33,
      H(0, 1) + H(1, 0) + HtH(0, 1);
  d.J = d.F.determinant() * d.F33;
  return d;
}

StrainOperator strain_operator(const TriangleGeometry& g, const StepDeformation& d,
                               AnalysisType type) {
  StrainOperator B = StrainOperator::Zero();
  const Mat2& F = d.F;
  for (int a = 0; a < 3; ++a) {
    const double b1 = g.grad[a].x(), b2 = g.grad[a].y();
    const int cx = 2 * a, cy = 2 * a + 1;
    // dE = sym(F^T grad(du)) in Voigt form.
    B(0, cx) = F(0, 0) * b1;
    B(0, cy) = F(1, 0) * b1;
    B(1, cx) = F(0, 1) * b2;
    B(1, cy) = F(1, 1) * b2;
    B(3, cx) = F(0, 0) * b2 + F(0, 1) * b1;
    B(3, cy) = F(1, 0) * b2 + F(1, 1) * b1;
    if (type == AnalysisType::Axisymmetric) B(2, cx) = d.F33 / (3.0 * g.radius);
  }
  return B;
}

Mat6 tangent_stiffness(const TriangleGeometry& g, const StrainOperator& B, const Mat4& C,
                       const Voigt& S, AnalysisType type) {
  Mat6 K = B.transpose() * C * B * g.weight;
  // Initial-stress part: grad(dv)^T S grad(du), identical for both displacement components.
  Mat2 S2;
  S2 << S[0], S[3], S[3], S[1];
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      const double kab = g.grad[a].dot(S2 * g.grad[b]) * g.weight;
      K(2 * a, 2 * b) += kab;
      K(2 * a + 1, 2 * b + 1) += kab;
    }
  if (type == AnalysisType::Axisymmetric) {
    // Hoop term: d(E_zz) = F33 * u_r / r, second variation (1/(3r))^2 for each pair of nodes.
    const double khoop = S[2] * g.weight / (9.0 * g.radius * g.radius);
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) K(2 * a, 2 * b) += khoop;
  }
  return K;
}

Mat4 kirchhoff_rate_tangent(const Voigt& s) {
  // -(sigma dE + dE sigma) in Voigt form: E = [Exx Eyy Ezz 2Exy] in, [xx yy zz xy] out.
  Mat4 G = Mat4::Zero();
  G(0, 0) = -2 * s[0];
  G(0, 3) = -s[3];
  G(1, 1) = -2 * s[1];
  G(1, 3) = -s[3];
  G(2, 2) = -2 * s[2];
  G(3, 0) = -s[3];
  G(3, 1) = -s[3];
  G(3, 3) = -0.5 * (s[0] + s[1]);
  return G;
}

void kirchhoff_rate_correction(const Voigt& sigma_c, const Voigt& E, Voigt& S, Mat4& tangent) {
  const Mat4 G = kirchhoff_rate_tangent(sigma_c);
  S += G * E;
  tangent += G;
}

Voigt push_forward(const Voigt& S, const StepDeformation& d) {
  // Callers reject inverted steps (J <= 0, NaN) before they push a stress forward.
  PFEM_ASSERT(d.J > 0, "push_forward: the step's J must be > 0");
  Mat2 S2;
  S2 << S[0], S[3], S[3], S[1];
  const Mat2 s = d.F * S2 * d.F.transpose() / d.J;
  Voigt sigma;
  sigma << s(0, 0), s(1, 1), d.F33 * d.F33 * S[2] / d.J, s(0, 1);
  return sigma;
}

StrainOperator small_strain_operator(const TriangleGeometry& g, AnalysisType type) {
  StepDeformation identity;
  return strain_operator(g, identity, type);
}

double von_mises(const Voigt& s) {
  const double dxx = s[0] - s[1], dyy = s[1] - s[2], dzz = s[2] - s[0];
  return std::sqrt(0.5 * (dxx * dxx + dyy * dyy + dzz * dzz) + 3.0 * s[3] * s[3]);
}

}  // namespace pfem
