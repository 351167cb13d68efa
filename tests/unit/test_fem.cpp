// Unit tests of the element kernels, the elastic material, the transfer operators and the sparse
// system: exactness on linear fields, finite-difference checks of every tangent, mass sums.
#include "pfem/fem/triangle_kernel.hpp"
#include "pfem/material/linear_elastic.hpp"
#include "pfem/solver/sparse_system.hpp"
#include "pfem/transfer/state_transfer.hpp"
#include "test_support.hpp"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <random>

using namespace pfem;

namespace {

const std::array<Vec2, 3> kTri = {Vec2(1.0, 0.5), Vec2(3.0, 0.8), Vec2(1.7, 2.9)};

// Internal force of one elastic triangle for displacement increment du, with initial stress s0.
Vec6 element_force(const TriangleGeometry& g, const Vec6& du, AnalysisType type,
                   const LinearElastic& mat, const StateVec& s0, Mat6* K = nullptr) {
  const StepDeformation d = step_deformation(g, du, type);
  const StrainOperator B = strain_operator(g, d, type);
  MaterialPointInput in{d.E, &s0, 1.0, d.J};
  MaterialPointOutput out;
  mat.update(in, out);
  if (K) *K = tangent_stiffness(g, B, out.tangent, out.S, type);
  return internal_force(g, B, out.S);
}

}  // namespace

TEST(TriangleKernel, AreaAndGradients) {
  const TriangleGeometry g = triangle_geometry(kTri, AnalysisType::PlaneStrain, 2.0);
  const double area = 0.5 * ((kTri[1] - kTri[0]).x() * (kTri[2] - kTri[0]).y() -
                             (kTri[1] - kTri[0]).y() * (kTri[2] - kTri[0]).x());
  EXPECT_NEAR(g.area, area, 1e-14);
  EXPECT_NEAR(g.weight, 2.0 * area, 1e-14);
  // Gradients of a partition of unity sum to zero and reproduce x and y exactly.
  Vec2 sum = Vec2::Zero();
  Mat2 grad_x = Mat2::Zero();
  for (int a = 0; a < 3; ++a) {
    sum += g.grad[a];
    grad_x += kTri[a] * g.grad[a].transpose();
  }
  EXPECT_LT(sum.norm(), 1e-14);
  EXPECT_LT((grad_x - Mat2::Identity()).norm(), 1e-14);
  const TriangleGeometry ga = triangle_geometry(kTri, AnalysisType::Axisymmetric, 2.0);
  EXPECT_NEAR(ga.weight, 2 * M_PI * (1.0 + 3.0 + 1.7) / 3.0 * area, 1e-12);
}

TEST(TriangleKernel, SmallStrainOperatorIsExactOnLinearFields) {
  for (AnalysisType type : {AnalysisType::PlaneStrain, AnalysisType::Axisymmetric}) {
    const TriangleGeometry g = triangle_geometry(kTri, type, 1.0);
    Mat2 H;
    H << 1e-3, -2e-3, 4e-3, 3e-3;
    Vec6 u;
    for (int a = 0; a < 3; ++a) u.segment<2>(2 * a) = H * kTri[a];
    const Voigt eps = small_strain_operator(g, type) * u;
    EXPECT_NEAR(eps[0], H(0, 0), 1e-15);
    EXPECT_NEAR(eps[1], H(1, 1), 1e-15);
    EXPECT_NEAR(eps[3], H(0, 1) + H(1, 0), 1e-15);
    // Hoop strain u_r/r at the centroid for the axisymmetric case.
    const double expected_hoop =
        type == AnalysisType::Axisymmetric ? (H.row(0).dot((kTri[0] + kTri[1] + kTri[2]) / 3.0)) /
                                                 g.radius
                                           : 0.0;
    EXPECT_NEAR(eps[2], expected_hoop, 1e-15);
  }
}

TEST(TriangleKernel, TangentMatchesFiniteDifferences) {
  // dF_int/du of the nonlinear kernel, with pre-stress, both analysis types (relative 1e-6).
  const LinearElastic mat(1000.0, 0.3, 1e-9);
  StateVec s0 = StateVec::Zero();
  s0.segment<4>(0) << 12.0, -7.0, 3.0, 4.0;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-0.05, 0.05);
  for (AnalysisType type : {AnalysisType::PlaneStrain, AnalysisType::Axisymmetric}) {
    const TriangleGeometry g = triangle_geometry(kTri, type, 1.0);
    Vec6 du;
    for (int k = 0; k < 6; ++k) du[k] = U(rng);
    Mat6 K;
    element_force(g, du, type, mat, s0, &K);
    const Mat6 Kfd = test::fd_jacobian(
        [&](const Vec6& u) { return element_force(g, u, type, mat, s0); }, du, 1e-7);
    EXPECT_LT((K - Kfd).norm() / K.norm(), 1e-6) << "type " << int(type);
    EXPECT_LT((K - K.transpose()).norm() / K.norm(), 1e-12);
  }
}

TEST(TriangleKernel, RigidRotationIsStressFreeAndObjective) {
  const LinearElastic mat(1000.0, 0.3, 1e-9);
  StateVec s0 = StateVec::Zero();
  s0.segment<4>(0) << 10.0, -5.0, 2.0, 3.0;
  const TriangleGeometry g = triangle_geometry(kTri, AnalysisType::PlaneStrain, 1.0);
  const double th = 0.7;
  const Eigen::Rotation2D<double> R(th);
  Vec6 du;
  for (int a = 0; a < 3; ++a) du.segment<2>(2 * a) = R * kTri[a] - kTri[a];
  const StepDeformation d = step_deformation(g, du, AnalysisType::PlaneStrain);
  EXPECT_LT(d.E.norm(), 1e-15);
  MaterialPointInput in{d.E, &s0, 1.0, d.J};
  MaterialPointOutput out;
  mat.update(in, out);
  const Voigt s = push_forward(out.S, d);
  Mat2 S0;
  S0 << 10.0, 3.0, 3.0, -5.0;
  const Mat2 expected = R.toRotationMatrix() * S0 * R.toRotationMatrix().transpose();
  EXPECT_NEAR(s[0], expected(0, 0), 1e-12);
  EXPECT_NEAR(s[1], expected(1, 1), 1e-12);
  EXPECT_NEAR(s[3], expected(0, 1), 1e-12);
  EXPECT_NEAR(s[2], 2.0, 1e-12);
}

// Engine's step stress of one elastic triangle: material update, stress-rate term, S and tangent.
struct StepStress {
  StepDeformation d;
  Voigt S, sigma;
  Mat6 K;
};
StepStress step_stress(const TriangleGeometry& g, const Vec6& du, const LinearElastic& mat,
                       const StateVec& s0) {
  StepStress r;
  r.d = step_deformation(g, du, AnalysisType::PlaneStrain);
  MaterialPointInput in{r.d.E, &s0, 1.0, r.d.J};
  MaterialPointOutput out;
  mat.update(in, out);
  kirchhoff_rate_correction(stress_of(s0), r.d.E, out.S, out.tangent);
  r.S = out.S;
  r.sigma = push_forward(out.S, r.d);
  r.K = tangent_stiffness(g, strain_operator(g, r.d, AnalysisType::PlaneStrain), out.tangent,
                          out.S, AnalysisType::PlaneStrain);
  return r;
}

// Jaumann rate of the Kirchhoff stress (tau_dot - w tau + tau w = C : d): a hydrostatic
// pre-stress -p is only rotated, so the incremental shear stiffness is mu whatever p. The
// second variation of the step energy for the simple-shear field du = gamma (y e_x) is exactly
// mu gamma^2 w (the stress-rate term +p gamma^2 cancels the initial-stress term -p gamma^2). With
// sigma_n read as a PK2 stress (Truesdell rate with constant C) it was (mu - p) gamma^2 w: with
// p > mu the element lost its shear stiffness (the powder under a punch with E = 0.1 MPa).
TEST(TriangleKernel, HydrostaticPreStressDoesNotChangeTheShearStiffness) {
  const double E = 0.1, nu = 0.3, mu = E / (2 * (1 + nu));
  const LinearElastic mat(E, nu, 1e-9);
  const TriangleGeometry g = triangle_geometry(kTri, AnalysisType::PlaneStrain, 1.0);
  Vec6 mode;
  for (int a = 0; a < 3; ++a) mode.segment<2>(2 * a) = Vec2(kTri[a].y(), 0.0);
  for (double p : {0.0, 0.5 * mu, 2 * mu, 10 * mu}) {
    StateVec s0 = StateVec::Zero();
    s0.segment<4>(0) << -p, -p, -p, 0.0;
    const StepStress r = step_stress(g, Vec6::Zero(), mat, s0);
    // Both numbers are exact sums of a few products: 1e-12 relative is round-off.
    EXPECT_NEAR(mode.dot(r.K * mode), mu * g.weight, 1e-12 * mu * g.weight) << "p = " << p;
    EXPECT_LT((r.K - r.K.transpose()).norm(), 1e-14 * r.K.norm());
  }
}

// A finite isochoric stretch F = diag(l, 1/l) of a body under hydrostatic pre-stress -p: the
// rotated Kirchhoff stress is -p + C : E, so (J = 1, R = I) sigma_xx - sigma_yy = 2 mu (Exx - Eyy)
// and the mean in-plane stress is -p + (lambda + mu)(Exx + Eyy). The step form
// S = tau^ - (sigma_n E + E sigma_n) agrees to O((p + E) |E|^2); with |E| = 1e-3 the tolerance
// 10 (p + E) |E|^2 keeps a factor ~3 over that bound. The Truesdell reading adds -2 p (Exx - Eyy)
// to the difference (here 8 mu |E|, 30 times the tolerance).
TEST(TriangleKernel, IsochoricStretchUnderPressureGivesTheElasticDeviator) {
  const double E = 0.1, nu = 0.3, mu = E / (2 * (1 + nu)), lambda = 2 * mu * nu / (1 - 2 * nu);
  const LinearElastic mat(E, nu, 1e-9);
  const TriangleGeometry g = triangle_geometry(kTri, AnalysisType::PlaneStrain, 1.0);
  const double l = 1.001, p = 2 * mu;
  Vec6 du;
  for (int a = 0; a < 3; ++a)
    du.segment<2>(2 * a) = Vec2((l - 1) * kTri[a].x(), (1 / l - 1) * kTri[a].y());
  StateVec s0 = StateVec::Zero();
  s0.segment<4>(0) << -p, -p, -p, 0.0;
  const StepStress r = step_stress(g, du, mat, s0);
  ASSERT_NEAR(r.d.J, 1.0, 1e-15);
  const double Exx = 0.5 * (l * l - 1), Eyy = 0.5 * (1 / (l * l) - 1);
  const double tol = 10 * (p + E) * Exx * Exx;
  EXPECT_NEAR(r.sigma[0] - r.sigma[1], 2 * mu * (Exx - Eyy), tol);
  EXPECT_NEAR(0.5 * (r.sigma[0] + r.sigma[1]), -p + (lambda + mu) * (Exx + Eyy), tol);
  EXPECT_NEAR(r.sigma[2], -p + lambda * (Exx + Eyy), tol);
  EXPECT_NEAR(r.sigma[3], 0.0, 1e-15);
}

// The stress-rate term is part of S(E): the engine's tangent (material tangent plus the term,
// plus the initial-stress part) must still match finite differences of the internal force.
TEST(TriangleKernel, TangentWithStressRateTermMatchesFiniteDifferences) {
  const LinearElastic mat(0.1, 0.3, 1e-9);
  const TriangleGeometry g = triangle_geometry(kTri, AnalysisType::PlaneStrain, 1.0);
  StateVec s0 = StateVec::Zero();
  s0.segment<4>(0) << -0.07, -0.12, -0.05, 0.03;
  Vec6 du;
  du << 0.01, -0.02, 0.03, 0.015, -0.01, 0.02;
  auto force = [&](const Vec6& u) {
    const StepStress r = step_stress(g, u, mat, s0);
    return Vec6(internal_force(g, strain_operator(g, r.d, AnalysisType::PlaneStrain), r.S));
  };
  const Mat6 K = step_stress(g, du, mat, s0).K;
  const Mat6 Kfd = test::fd_jacobian(force, du, 1e-6);
  // f is a cubic polynomial in du: central differences are exact up to h^2 |f'''| ~ 1e-12
  // relative; round-off 1e-16 / h ~ 1e-10.
  EXPECT_LT((K - Kfd).norm() / K.norm(), 1e-7);
}

TEST(TriangleKernel, VonMises) {
  Voigt s;
  s << 100.0, 0.0, 0.0, 0.0;
  EXPECT_NEAR(von_mises(s), 100.0, 1e-12);
  s << 0.0, 0.0, 0.0, 10.0;
  EXPECT_NEAR(von_mises(s), std::sqrt(3.0) * 10.0, 1e-12);
}

TEST(LinearElasticMaterial, StiffnessAndEnergy) {
  const LinearElastic mat(200.0, 0.25, 1e-9);
  const Mat4 C = isotropic_elasticity(200.0, 0.25);
  EXPECT_LT((C - C.transpose()).norm(), 1e-12);
  // Uniaxial stress: strain = s/E axially, -nu s/E laterally.
  Voigt s;
  s << 50.0, 0.0, 0.0, 0.0;
  const Voigt e = C.inverse() * s;
  EXPECT_NEAR(e[0], 0.25, 1e-12);
  EXPECT_NEAR(e[1], -0.0625, 1e-12);
  StateVec st = StateVec::Zero();
  st.segment<4>(0) = s;
  EXPECT_NEAR(mat.strain_energy_density(st), 0.5 * 50.0 * 0.25, 1e-12);
}

TEST(StateTransfer, ConstantFieldIsReproducedAndZeroIncrementsChangeNothing) {
  // Two triangles of a square with different areas weights.
  const std::vector<Triangle> tris = {{0, 1, 2}, {0, 2, 3}};
  const std::vector<double> w = {0.3, 0.7};
  std::vector<StateVec> nodal(4, StateVec::Constant(2.5));
  std::vector<StateVec> gauss;
  interpolate_to_gauss_points(tris, nodal, gauss);
  ASSERT_EQ(gauss.size(), 2u);
  EXPECT_NEAR((gauss[0] - StateVec::Constant(2.5)).norm(), 0.0, 1e-15);
  // Total projection of a constant is exact (lumped row-sum weights).
  std::vector<StateVec> out(4, StateVec::Zero());
  smooth_to_nodes(tris, w, gauss, gauss, SmoothingMode::Total, out);
  for (const auto& s : out) EXPECT_NEAR((s - StateVec::Constant(2.5)).norm(), 0.0, 1e-14);
  // Incremental: zero increments leave the nodes untouched; a constant increment is added.
  std::vector<StateVec> nodal2 = {StateVec::Constant(1), StateVec::Constant(2),
                                  StateVec::Constant(3), StateVec::Constant(4)};
  const auto before = nodal2;
  smooth_to_nodes(tris, w, gauss, gauss, SmoothingMode::Incremental, nodal2);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(nodal2[i], before[i]);
  std::vector<StateVec> gauss_new = {gauss[0] + StateVec::Constant(0.5),
                                     gauss[1] + StateVec::Constant(0.5)};
  smooth_to_nodes(tris, w, gauss_new, gauss, SmoothingMode::Incremental, nodal2);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR((nodal2[i] - before[i]).maxCoeff(), 0.5, 1e-14);
}

// Codes (e.g. the active zone of a powder model) are copied, never averaged: a Gauss point takes
// the value most of its nodes hold, a node the value of its largest adjacent element. The other
// components are averaged as before.
TEST(StateTransfer, CategoricalComponentsAreCopiedNotAveraged) {
  const std::vector<Triangle> tris = {{0, 1, 2}, {0, 2, 3}};
  const std::vector<double> w = {0.3, 0.7};
  const int k = kInternalOffset + 1;  // a code slot
  const CategoricalMasks masks = {uint32_t(1u << k), uint32_t(1u << k)};
  std::vector<StateVec> nodal(4, StateVec::Zero());
  const double codes[4] = {2, 2, 4, 1};
  for (int i = 0; i < 4; ++i) nodal[i][k] = codes[i], nodal[i][0] = codes[i];
  std::vector<StateVec> gauss;
  interpolate_to_gauss_points(tris, nodal, gauss, masks);
  EXPECT_EQ(gauss[0][k], 2.0);                    // nodes 2, 2, 4: majority 2
  EXPECT_EQ(gauss[1][k], 1.0);                    // nodes 2, 4, 1 all differ: the least
  EXPECT_NEAR(gauss[0][0], 8.0 / 3.0, 1e-15);     // a quantity is still averaged
  // Without masks the code would be averaged (the old behaviour: 8/3, not a zone).
  std::vector<StateVec> plain;
  interpolate_to_gauss_points(tris, nodal, plain);
  EXPECT_NEAR(plain[0][k], 8.0 / 3.0, 1e-15);
  // Back to the nodes: element 1 (weight 0.7) dominates the shared nodes 0 and 2.
  std::vector<StateVec> gauss_new = gauss;
  gauss_new[0][k] = 3, gauss_new[1][k] = 4;
  std::vector<StateVec> out = nodal;
  smooth_to_nodes(tris, w, gauss_new, gauss, SmoothingMode::Incremental, out, masks);
  EXPECT_EQ(out[0][k], 4.0);
  EXPECT_EQ(out[1][k], 3.0);  // only in element 0
  EXPECT_EQ(out[2][k], 4.0);
  EXPECT_EQ(out[3][k], 4.0);
}

// remeshing.keep_element_state: a triangle of the new mesh with the same particles in the same
// order as an old one gets that element's state back; a new triangle keeps the interpolated one,
// and so does a triangle with the same particles in the other orientation (not the same element).
TEST(StateTransfer, SurvivingElementsKeepTheirState) {
  // Old mesh of a square 0-1-2-3 with the diagonal 0-2, in an unsorted order; new mesh: one of
  // the old triangles, a flipped diagonal 1-3, and a re-oriented copy of the other old one.
  const std::vector<Triangle> old_tris = {{0, 2, 3}, {0, 1, 2}};
  const std::vector<StateVec> old_states = {StateVec::Constant(7), StateVec::Constant(5)};
  const std::vector<Triangle> tris = {{0, 1, 2}, {1, 3, 0}, {0, 3, 2}};
  std::vector<StateVec> gauss(3, StateVec::Constant(-1));  // "interpolated"
  EXPECT_EQ(keep_surviving_states(old_tris, old_states, tris, gauss), 1u);
  EXPECT_EQ(gauss[0], StateVec::Constant(5));
  EXPECT_EQ(gauss[1], StateVec::Constant(-1));
  EXPECT_EQ(gauss[2], StateVec::Constant(-1));
  // No old mesh: nothing kept.
  EXPECT_EQ(keep_surviving_states({}, {}, tris, gauss), 0u);
}

TEST(SparseSystem, AssemblyMatchesDenseAndSolversAgree) {
  // A 3x3-node patch of 8 triangles, node 0 fully constrained and node 1 constrained in y.
  std::vector<Triangle> tris;
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 2; ++i) {
      const int a = 3 * j + i, b = a + 1, c = a + 4, d = a + 3;
      tris.push_back({a, b, c});
      tris.push_back({a, c, d});
    }
  DofMap dofs;
  dofs.eq.assign(18, -1);
  for (int i = 0; i < 9; ++i)
    for (int c = 0; c < 2; ++c)
      if (!(i == 0 || (i == 1 && c == 1))) dofs.eq[2 * i + c] = dofs.n_free++;
  SparsePattern pattern;
  pattern.build(dofs, 9, tris);
  SparseMatrix K = pattern.make_matrix();
  Eigen::MatrixXd dense = Eigen::MatrixXd::Zero(dofs.n_free, dofs.n_free);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1, 1);
  for (std::size_t e = 0; e < tris.size(); ++e) {
    Mat6 Ke;
    for (int k = 0; k < 36; ++k) Ke.data()[k] = U(rng);
    scatter_add(K.valuePtr(), pattern.scatter(e), Ke);
    for (int a = 0; a < 6; ++a)
      for (int b = 0; b < 6; ++b) {
        const int r = dofs.of(tris[e][a / 2], a % 2), c = dofs.of(tris[e][b / 2], b % 2);
        if (r >= 0 && c >= 0) dense(r, c) += Ke(a, b);
      }
  }
  EXPECT_LT((Eigen::MatrixXd(K) - dense).norm(), 1e-12);
  // Symmetric positive definite version solved by CHOLMOD and UMFPACK.
  SparseMatrix A = SparseMatrix(K.transpose()) * K;
  for (int i = 0; i < A.rows(); ++i) A.coeffRef(i, i) += 1.0;
  VectorX b = VectorX::LinSpaced(A.rows(), 1.0, 2.0), x1, x2, x3;
  LinearSolver s1, s2, s3;
  s1.set_policy(LinearSolverPolicy::Cholmod);
  s2.set_policy(LinearSolverPolicy::Umfpack);
  ASSERT_TRUE(s1.factorize_and_solve(A, true, b, x1, true));
  ASSERT_TRUE(s2.factorize_and_solve(A, true, b, x2, true));
  EXPECT_STREQ(s1.last_backend(), "cholmod");
  EXPECT_STREQ(s2.last_backend(), "umfpack");
  EXPECT_LT((x1 - x2).norm() / x1.norm(), 1e-10);
  EXPECT_LT((A * x1 - b).norm() / b.norm(), 1e-10);
  // Non-symmetric matrix: auto policy goes to UMFPACK.
  SparseMatrix N = A;
  N.coeffRef(0, 1) += 0.5;
  ASSERT_TRUE(s3.factorize_and_solve(N, false, b, x3, true));
  EXPECT_STREQ(s3.last_backend(), "umfpack");
  EXPECT_LT((N * x3 - b).norm() / b.norm(), 1e-10);
  // Singular matrix is reported, not crashed on.
  SparseMatrix Z(3, 3);
  Z.insert(0, 0) = 1.0;
  Z.insert(1, 1) = 0.0;
  Z.insert(2, 2) = 0.0;
  VectorX bz = VectorX::Ones(3), xz;
  LinearSolver s4;
  EXPECT_FALSE(s4.factorize_and_solve(Z, true, bz, xz, true));
  EXPECT_FALSE(s4.message().empty());
}
