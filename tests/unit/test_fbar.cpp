// Unit tests of the nodal-averaged F-bar triangle (fem/fbar.hpp) and its assembly in the
// solver: the consistent tangent of an assembled patch against central differences (elastic
// and plastic, plane strain and axisymmetric), homogeneous deformations (Jbar = J, the same
// forces as the standard triangle) and rigid rotations (zero strain), the stencil scatter of
// SparsePattern, and the quadratic convergence of the engine's Newton iteration on an F-bar body.
#include "pfem/fem/fbar.hpp"
#include "pfem/io/case.hpp"
#include "pfem/material/linear_elastic.hpp"
#include "pfem/material/material.hpp"
#include "pfem/model/model.hpp"
#include "pfem/solver/simulation.hpp"
#include "pfem/solver/sparse_system.hpp"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <random>

using namespace pfem;
using nlohmann::json;

namespace {

constexpr int kZone = kInternalOffset + 4;  // powder_cap: 0 elastic, 1 Drucker-Prager, ...

// A 4 x 4-node patch (18 triangles, both diagonal directions, jittered nodes), x offset by x0
// (axisymmetric runs keep r > 0). Interior nodes 5, 6, 9, 10 have full patches.
struct Patch {
  AnalysisType type;
  std::vector<Vec2> X;
  std::vector<Triangle> tris;
  std::vector<TriangleGeometry> geom;
  FbarPatches patches;
  Patch(AnalysisType t, double x0) : type(t) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> U(-0.15, 0.15);
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 4; ++i) {
        const bool inner = i > 0 && i < 3 && j > 0 && j < 3;
        X.emplace_back(x0 + i + (inner ? U(rng) : 0.0), j + (inner ? U(rng) : 0.0));
      }
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i) {
        const int a = 4 * j + i, b = a + 1, c = a + 5, d = a + 4;
        if ((i + j) % 2 == 0) {
          tris.push_back({a, b, c});
          tris.push_back({a, c, d});
        } else {
          tris.push_back({a, b, d});
          tris.push_back({b, c, d});
        }
      }
    for (const Triangle& t : tris) geom.push_back(triangle_geometry({X[t[0]], X[t[1]], X[t[2]]}, type, 1.0));
    patches.build(tris, std::vector<uint8_t>(tris.size(), 1), geom, X.size());
  }
  int ndof() const { return 2 * static_cast<int>(X.size()); }
};

struct Assembly {
  Eigen::VectorXd f;
  Eigen::MatrixXd K;
  std::vector<double> zone, J, jbar;
  std::vector<Voigt> E, Ebar;
};

// Assembled F-bar internal force (and tangent) of the patch for nodal displacements u.
Assembly assemble(const Patch& p, const Eigen::VectorXd& u, const Material& mat,
                  const std::vector<StateVec>& state_n) {
  const std::size_t ne = p.tris.size();
  std::vector<StepDeformation> d(ne);
  std::vector<VolumeChange> vol(ne);
  for (std::size_t e = 0; e < ne; ++e) {
    Vec6 due;
    for (int a = 0; a < 3; ++a) due.segment<2>(2 * a) = u.segment<2>(2 * p.tris[e][a]);
    d[e] = step_deformation(p.geom[e], due, p.type);
    vol[e] = volume_change(p.geom[e], d[e], due, p.type);
  }
  Assembly out;
  out.f = Eigen::VectorXd::Zero(p.ndof());
  out.K = Eigen::MatrixXd::Zero(p.ndof(), p.ndof());
  for (std::size_t e = 0; e < ne; ++e) {
    const FbarKinematics k = fbar_kinematics(p.patches, e, d[e], vol, p.type);
    MaterialPointInput in;
    in.E = k.d.E;
    in.state_n = &state_n[e];
    in.dt = 1;
    in.J = k.jbar;
    MaterialPointOutput mo;
    mat.update(in, mo);
    Eigen::VectorXd fe;
    Eigen::MatrixXd Ke;
    fbar_force_and_tangent(p.patches, e, p.geom[e], d[e], k, vol, mo.S, mo.tangent, p.type, fe,
                           Ke);
    const Eigen::VectorXd f_only = fbar_internal_force(p.geom[e], d[e], k, mo.S, p.type);
    EXPECT_LE((f_only - fe).norm(), 1e-13 * fe.norm());
    const int s = p.patches.stencil_size(e);
    const int32_t* nodes = p.patches.stencil(e);
    for (int a = 0; a < 2 * s; ++a) {
      out.f[2 * nodes[a / 2] + a % 2] += fe[a];
      for (int b = 0; b < 2 * s; ++b)
        out.K(2 * nodes[a / 2] + a % 2, 2 * nodes[b / 2] + b % 2) += Ke(a, b);
    }
    out.zone.push_back(mo.state[kZone]);
    out.J.push_back(d[e].J);
    out.jbar.push_back(k.jbar);
    out.E.push_back(d[e].E);
    out.Ebar.push_back(k.d.E);
  }
  return out;
}

// max |K - K_fd| / max |K|, K_fd by central differences of the assembled force.
double fd_tangent_error(const Patch& p, const Eigen::VectorXd& u, const Material& mat,
                        const std::vector<StateVec>& sn, double h, Eigen::MatrixXd* K_out) {
  const Assembly base = assemble(p, u, mat, sn);
  Eigen::MatrixXd fd(p.ndof(), p.ndof());
  for (int j = 0; j < p.ndof(); ++j) {
    Eigen::VectorXd up = u, um = u;
    up[j] += h;
    um[j] -= h;
    const Assembly ap = assemble(p, up, mat, sn), am = assemble(p, um, mat, sn);
    EXPECT_EQ(ap.zone, base.zone) << "FD stencil left the regime (dof " << j << ")";
    EXPECT_EQ(am.zone, base.zone) << "FD stencil left the regime (dof " << j << ")";
    fd.col(j) = (ap.f - am.f) / (2 * h);
  }
  if (K_out) *K_out = base.K;
  return (fd - base.K).cwiseAbs().maxCoeff() / base.K.cwiseAbs().maxCoeff();
}

std::unique_ptr<Material> powder(double b1 = 0.1, double b2 = 10) {
  const json j = {{"type", "powder_cap"}, {"E", 20000}, {"nu", 0.3}, {"density", 7.5},
                  {"reference_density", 7.85}, {"b1", b1}, {"b2", b2},
                  {"s1_coefficient", 0.0075}, {"s1_exponent", 5.2}, {"s2", 1.0},
                  {"gamma", 0.9}};
  return make_material(parse_material_config(j, "material"));
}

Eigen::VectorXd affine(const Patch& p, const Mat2& H, const Vec2& c) {
  Eigen::VectorXd u(p.ndof());
  for (std::size_t i = 0; i < p.X.size(); ++i) u.segment<2>(2 * i) = H * p.X[i] + c;
  return u;
}

const char* name(AnalysisType t) {
  return t == AnalysisType::Axisymmetric ? "axisymmetric" : "plane strain";
}

}  // namespace

TEST(Fbar, PatchCoefficientsAndStencils) {
  const Patch p(AnalysisType::PlaneStrain, 0.0);
  for (std::size_t e = 0; e < p.tris.size(); ++e) {
    ASSERT_TRUE(p.patches.is_fbar(e));
    double sum = 0;
    for (auto* nb = p.patches.neighbours_begin(e); nb != p.patches.neighbours_end(e); ++nb) {
      sum += nb->c;
      // Every neighbour's nodes are found at their stencil positions.
      for (int b = 0; b < 3; ++b)
        EXPECT_EQ(p.patches.stencil(e)[nb->local[b]], p.tris[nb->element][b]);
    }
    EXPECT_NEAR(sum, 1.0, 1e-15);  // sum_f c_ef = 1: Jbar is a weighted mean of the J_f
    for (int a = 0; a < 3; ++a) EXPECT_EQ(p.patches.stencil(e)[a], p.tris[e][a]);
    // The stencil is the set of nodes of the elements sharing a node with e (brute force).
    std::vector<int32_t> expect;
    for (const Triangle& f : p.tris) {
      bool shares = false;
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) shares = shares || f[a] == p.tris[e][b];
      if (shares) expect.insert(expect.end(), f.begin(), f.end());
    }
    std::sort(expect.begin(), expect.end());
    expect.erase(std::unique(expect.begin(), expect.end()), expect.end());
    std::vector<int32_t> got(p.patches.stencil(e), p.patches.stencil(e) + p.patches.stencil_size(e));
    EXPECT_TRUE(std::is_sorted(got.begin() + 3, got.end()));
    std::sort(got.begin(), got.end());
    EXPECT_EQ(got, expect) << "element " << e;
  }
}

TEST(Fbar, TangentMatchesFiniteDifferencesElastic) {
  const LinearElastic mat(20000, 0.3, 7.85e-9);
  for (AnalysisType type : {AnalysisType::PlaneStrain, AnalysisType::Axisymmetric}) {
    SCOPED_TRACE(name(type));
    const Patch p(type, type == AnalysisType::Axisymmetric ? 0.5 : 0.0);
    // Finite random displacements (~2 % strains) and a non-uniform prestress: every geometric
    // term (E, beta, Jbar, J) is exercised.
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> U(-1, 1);
    Eigen::VectorXd u(p.ndof());
    for (int i = 0; i < p.ndof(); ++i) u[i] = 0.02 * U(rng);
    std::vector<StateVec> sn(p.tris.size(), StateVec::Zero());
    for (StateVec& s : sn) s.segment<4>(0) << 50 * U(rng), 80 * U(rng), 30 * U(rng), 40 * U(rng);
    Eigen::MatrixXd K;
    const double err = fd_tangent_error(p, u, mat, sn, 1e-7, &K);
    const double asym = (K - K.transpose()).cwiseAbs().maxCoeff() / K.cwiseAbs().maxCoeff();
    fmt::print("[F-bar elastic {}] tangent vs central differences: rel. error {:.2e}, "
               "asymmetry {:.1e}\n", name(type), err, asym);
    // Central differences with h = 1e-7: truncation ~h^2, round-off ~1e-16/h = 1e-9.
    EXPECT_LE(err, 1e-6);
    EXPECT_LE(asym, 1e-13) << "a symmetric material tangent gives a symmetric F-bar tangent";
  }
}

TEST(Fbar, TangentMatchesFiniteDifferencesPlastic) {
  const auto mat = powder();
  for (AnalysisType type : {AnalysisType::PlaneStrain, AnalysisType::Axisymmetric}) {
    SCOPED_TRACE(name(type));
    const Patch p(type, type == AnalysisType::Axisymmetric ? 0.5 : 0.0);
    // Compression plus a shear ~4x the elastic limit of the DP line (q = b2 - b1 p, 2G ~ 15400
    // MPa), plus random parts: every element flows on the Drucker-Prager line.
    // (Axisymmetric: u_r proportional to r, so the hoop strain stays compressive.)
    Mat2 H;
    if (type == AnalysisType::Axisymmetric) H << -2e-3, 0.0, 4e-3, -1e-3;
    else H << -2e-3, 4e-3, 0.0, -1e-3;
    Eigen::VectorXd u = affine(p, H, Vec2::Zero());
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> U(-1, 1);
    for (int i = 0; i < p.ndof(); ++i) u[i] += 5e-4 * U(rng);
    std::vector<StateVec> sn(p.tris.size(), StateVec::Zero());
    for (StateVec& s : sn) {
      s[kDensityOffset] = 7.5e-9;
      s.segment<4>(0) << -5, -6, -5, 1;
      mat->initialise_state(s);
    }
    const Assembly a = assemble(p, u, *mat, sn);
    for (double z : a.zone) ASSERT_EQ(z, 1.0) << "every element on the Drucker-Prager line";
    Eigen::MatrixXd K;
    // h = 1e-9 (displacement, the strains are ~1e-3): round-off ~1e-16 |f| / h ~ 1e-7, below
    // the 1e-6 asked.
    const double err = fd_tangent_error(p, u, *mat, sn, 1e-9, &K);
    const double asym = (K - K.transpose()).cwiseAbs().maxCoeff() / K.cwiseAbs().maxCoeff();
    fmt::print("[F-bar plastic {}] tangent vs central differences: rel. error {:.2e}, "
               "asymmetry {:.1e} (non-associated DP: C is not symmetric)\n", name(type), err,
               asym);
    EXPECT_LE(err, 1e-6);
  }
}

TEST(Fbar, HomogeneousDeformationGivesJbarEqualJAndTheStandardForces) {
  const LinearElastic mat(20000, 0.3, 7.85e-9);
  for (AnalysisType type : {AnalysisType::PlaneStrain, AnalysisType::Axisymmetric}) {
    SCOPED_TRACE(name(type));
    const Patch p(type, type == AnalysisType::Axisymmetric ? 0.5 : 0.0);
    // Axisymmetric: u_r = a r keeps the hoop stretch u_r/r uniform (a homogeneous field needs
    // u_r proportional to r there).
    Mat2 H;
    if (type == AnalysisType::Axisymmetric) H << 0.03, 0.0, 0.02, -0.05;
    else H << 0.03, -0.02, 0.01, -0.05;
    const Eigen::VectorXd u = affine(p, H, type == AnalysisType::Axisymmetric ? Vec2(0, 0.1)
                                                                           : Vec2(0.2, 0.1));
    StateVec s0 = StateVec::Zero();
    s0.segment<4>(0) << -20, 10, -5, 7;
    const std::vector<StateVec> sn(p.tris.size(), s0);
    const Assembly a = assemble(p, u, mat, sn);
    // Standard forces for comparison.
    Eigen::VectorXd f_std = Eigen::VectorXd::Zero(p.ndof());
    for (std::size_t e = 0; e < p.tris.size(); ++e) {
      const Triangle& t = p.tris[e];
      Vec6 due;
      for (int k = 0; k < 3; ++k) due.segment<2>(2 * k) = u.segment<2>(2 * t[k]);
      const StepDeformation d = step_deformation(p.geom[e], due, type);
      MaterialPointInput in{d.E, &s0, 1.0, d.J};
      MaterialPointOutput mo;
      mat.update(in, mo);
      const Vec6 fe = internal_force(p.geom[e], strain_operator(p.geom[e], d, type), mo.S);
      for (int k = 0; k < 3; ++k) f_std.segment<2>(2 * t[k]) += fe.segment<2>(2 * k);
    }
    double jerr = 0, eerr = 0;
    for (std::size_t e = 0; e < p.tris.size(); ++e) {
      jerr = std::max(jerr, std::abs(a.jbar[e] - a.J[e]));
      eerr = std::max(eerr, (a.Ebar[e] - a.E[e]).cwiseAbs().maxCoeff());
    }
    const double ferr = (a.f - f_std).cwiseAbs().maxCoeff() / f_std.cwiseAbs().maxCoeff();
    fmt::print("[F-bar homogeneous {}] max |Jbar - J| {:.1e}, max |Ebar - E| {:.1e}, "
               "assembled force vs standard {:.1e}\n", name(type), jerr, eerr, ferr);
    // Round-off: the J_e of different triangles agree to a few ulps, so Jbar = J to ~1e-15.
    EXPECT_LE(jerr, 1e-14);
    EXPECT_LE(eerr, 1e-14);
    // sum_e w_e (c.S) dL_e cancels for uniform J and S: same nodal forces as the standard
    // triangle (the patch test is unchanged).
    EXPECT_LE(ferr, 1e-12);
  }
}

TEST(Fbar, RigidRotationGivesZeroStrain) {
  // Plane strain (an in-plane rotation is not rigid in axisymmetry: it changes the radius).
  const Patch p(AnalysisType::PlaneStrain, 0.0);
  const Eigen::Rotation2D<double> R(0.7);
  const Mat2 H = R.toRotationMatrix() - Mat2::Identity();
  const Eigen::VectorXd u = affine(p, H, Vec2(0.3, -0.4));
  const LinearElastic mat(20000, 0.3, 7.85e-9);
  const std::vector<StateVec> sn(p.tris.size(), StateVec::Zero());
  const Assembly a = assemble(p, u, mat, sn);
  double jerr = 0, eerr = 0;
  for (std::size_t e = 0; e < p.tris.size(); ++e) {
    jerr = std::max(jerr, std::abs(a.jbar[e] - 1));
    eerr = std::max(eerr, a.Ebar[e].cwiseAbs().maxCoeff());
  }
  fmt::print("[F-bar rotation 0.7 rad] max |Jbar - 1| {:.1e}, max |Ebar| {:.1e}, max |f| {:.1e}\n",
             jerr, eerr, a.f.cwiseAbs().maxCoeff());
  EXPECT_LE(jerr, 1e-14);
  EXPECT_LE(eerr, 1e-14);
  EXPECT_LE(a.f.cwiseAbs().maxCoeff(), 1e-9);  // E = 20000 MPa times a 1e-14 strain, ~1 mm^2
}

TEST(Fbar, StencilScatterMatchesDense) {
  const Patch p(AnalysisType::PlaneStrain, 0.0);
  ElementStencils st;
  for (std::size_t e = 0; e < p.tris.size(); ++e)
    st.add(p.patches.stencil(e), p.patches.stencil_size(e));
  const int32_t extra[3] = {0, 5, 15};  // a 3-node element after the wide ones
  st.add(extra, 3);
  DofMap dofs;
  dofs.eq.assign(p.ndof(), -1);
  for (int i = 0; i < p.ndof(); ++i)
    if (i != 0 && i != 7) dofs.eq[i] = dofs.n_free++;
  SparsePattern pattern;
  pattern.build(dofs, p.X.size(), st);
  SparseMatrix K = pattern.make_matrix();
  Eigen::MatrixXd dense = Eigen::MatrixXd::Zero(dofs.n_free, dofs.n_free);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> U(-1, 1);
  for (std::size_t e = 0; e < st.size(); ++e) {
    const int n = 2 * st.count(e);
    EXPECT_EQ(pattern.stencil_size(e), st.count(e));
    Eigen::MatrixXd Ke(n, n);
    for (int k = 0; k < n * n; ++k) Ke.data()[k] = U(rng);
    scatter_add(K.valuePtr(), pattern.scatter_map(e), Ke);
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b) {
        const int r = dofs.of(st.of(e)[a / 2], a % 2), c = dofs.of(st.of(e)[b / 2], b % 2);
        if (r >= 0 && c >= 0) dense(r, c) += Ke(a, b);
      }
  }
  EXPECT_LT((Eigen::MatrixXd(K) - dense).norm(), 1e-12);
  // The triangle overload gives the same pattern as 3-node stencils.
  ElementStencils tri_st;
  for (const Triangle& t : p.tris) tri_st.add(t.data(), 3);
  SparsePattern a, b;
  a.build(dofs, p.X.size(), p.tris);
  b.build(dofs, p.X.size(), tri_st);
  EXPECT_TRUE(a.same_structure(b));
  for (std::size_t e = 0; e < p.tris.size(); ++e) EXPECT_EQ(a.scatter(e), b.scatter(e));
}

namespace {

// A 2 x 1 mm DP block (powder_cap, b1 = 0.1, b2 = 10 MPa) on a smooth base, left side on a
// symmetry line, pressed 1 % by its top in one quasi-static increment: the whole block flows.
double kPress = 0.001;  // mm

json block_case(const std::string& formulation, int max_iterations, bool elastic = false,
                double top_end = 1.0, const std::string& analysis = "plane_strain") {
  json mat = {{"type", "powder_cap"}, {"E", 20000}, {"nu", 0.3}, {"density", 7.5},
              {"reference_density", 7.85}, {"b1", 0.1}, {"b2", 10.0},
              {"s1_coefficient", 0.0075}, {"s1_exponent", 5.2}, {"s2", 1.0}, {"gamma", 0.9}};
  if (elastic) mat = {{"E", 20000}, {"nu", 0.3}, {"density", 7.85}};
  return {
      {"analysis", {{"type", analysis}}},
      {"time", {{"dt", 1.0}, {"end_time", 1.0}, {"max_cutbacks", 0}}},
      {"newton",
       {{"max_iterations", max_iterations}, {"residual_tolerance", 1e-15},
        {"displacement_tolerance", 1e-15}}},
      {"remeshing", {{"every", 0}}},
      {"materials", {{"m", mat}}},
      {"bodies",
       {{{"name", "block"},
         {"material", "m"},
         {"formulation", formulation},
         {"geometry", {{"rectangle", {0.0, 0.0, 2.0, 1.0}}, {"spacing", 0.2}, {"fill", "jittered"}}}}}},
      {"boundary_conditions",
       {{{"select", {{"segment", {0.0, 0.0, 2.0, 0.0}}}}, {"type", "fixed"}, {"components", {"y"}}},
        {{"select", {{"segment", {0.0, 0.0, 0.0, 1.0}}}}, {"type", "fixed"}, {"components", {"x"}}},
        {{"select", {{"segment", {0.0, 1.0, top_end, 1.0}}}},
         {"type", "displacement"},
         {"components", {"y"}},
         {"value", {-kPress}}}}},
      {"output", {{"vtu", false}, {"progress", false}}}};
}

// Relative residual after k Newton corrections of the single increment: the engine stops at
// max_iterations = k and reports the residual of the last assembly.
double residual_after(const std::string& formulation, int k) {
  const CaseConfig cfg = parse_case(block_case(formulation, k));
  Simulation sim(cfg, build_model(cfg));
  const StepReport r = sim.advance(1.0);
  return r.residual;
}

}  // namespace

TEST(Fbar, EngineNewtonConvergesQuadratically) {
  for (const std::string f : {"fbar", "standard"}) {
    std::vector<double> r;
    for (int k = 1; k <= 7; ++k) {
      r.push_back(residual_after(f, k));
      if (r.back() < 1e-13) break;
    }
    std::string seq;
    for (double v : r) seq += fmt::format(" {:.2e}", v);
    fmt::print("[Newton {}] relative residual after 1, 2, ... corrections:{}\n", f, seq);
    // Quadratic convergence: once r_k < 1e-2, r_{k+1} <= C r_k^2. The first correction solves
    // the problem linearised about t_n (zero predictor, simulation.cpp), so r[0] is already
    // after one solve. C = 20 bounds the constants seen (3-7 for both formulations); iterates at
    // round-off (< 1e-13) are excluded. The order log(r_{k+1}/r_k)/log(r_k/r_{k-1}) is printed.
    std::string orders;
    for (std::size_t k = 1; k + 1 < r.size(); ++k)
      orders += fmt::format(" {:.2f}", std::log(r[k + 1] / r[k]) / std::log(r[k] / r[k - 1]));
    fmt::print("[Newton {}] observed orders:{}\n", f, orders);
    EXPECT_LT(r.back(), 1e-13) << f;
    for (std::size_t k = 0; k + 1 < r.size(); ++k)
      if (r[k] < 1e-2 && r[k + 1] > 1e-13)
        EXPECT_LE(r[k + 1], 20 * r[k] * r[k]) << f << ": " << r[k] << " -> " << r[k + 1];
  }
}

TEST(Fbar, EngineHomogeneousCompressionMatchesStandard) {
  // Uniaxial compression of an elastic block (or cylinder) on smooth supports is homogeneous:
  // the F-bar body must reproduce the standard one (positions and stresses) to round-off.
  for (const std::string analysis : {"plane_strain", "axisymmetric"}) {
    std::vector<std::vector<Vec2>> x;
    std::vector<std::vector<StateVec>> s;
    for (const std::string f : {"standard", "fbar"}) {
      const CaseConfig cfg = parse_case(block_case(f, 25, true, 2.0, analysis));
      Simulation sim(cfg, build_model(cfg));
      ASSERT_TRUE(sim.advance(1.0).converged) << analysis << " " << f;
      x.push_back(sim.model().particles.x);
      s.push_back(sim.gauss_state());
    }
    double dx = 0, ds = 0, smax = 0;
    for (std::size_t i = 0; i < x[0].size(); ++i) dx = std::max(dx, (x[0][i] - x[1][i]).norm());
    for (std::size_t e = 0; e < s[0].size(); ++e) {
      ds = std::max(ds, (s[0][e] - s[1][e]).segment<4>(0).cwiseAbs().maxCoeff());
      smax = std::max(smax, s[0][e].segment<4>(0).cwiseAbs().maxCoeff());
    }
    fmt::print("[F-bar vs standard, elastic compression, {}] max |dx| {:.1e} mm, max |dsigma| "
               "{:.1e} of {:.3g} MPa\n", analysis, dx, ds, smax);
    // Both runs converge to round-off (tolerances 1e-15); the fields then agree to ~1e-12.
    EXPECT_LE(dx, 1e-12) << analysis;
    EXPECT_LE(ds, 1e-9 * smax) << analysis;
  }
}

TEST(Fbar, StandardAndFbarBodiesMixInOneCase) {
  // Two separate DP blocks pressed on part of their tops; a body's result must not depend on
  // the formulation of the other body (they share no node): compare each block of the mixed
  // case with the same block in a case where both bodies use its formulation.
  auto two_blocks = [](const std::string& fa, const std::string& fb) {
    json j = block_case(fa, 25);
    json second = j["bodies"][0];
    second["name"] = "block2";
    second["formulation"] = fb;
    second["geometry"]["rectangle"] = {3.0, 0.0, 5.0, 1.0};
    j["bodies"].push_back(second);
    j["newton"] = {{"residual_tolerance", 1e-12}, {"displacement_tolerance", 1e-12}};
    j["boundary_conditions"].push_back(
        {{"select", {{"segment", {3.0, 0.0, 5.0, 0.0}}}}, {"type", "fixed"}, {"components", {"y"}}});
    j["boundary_conditions"].push_back(
        {{"select", {{"segment", {3.0, 0.0, 3.0, 1.0}}}}, {"type", "fixed"}, {"components", {"x"}}});
    j["boundary_conditions"].push_back({{"select", {{"segment", {3.0, 1.0, 4.0, 1.0}}}},
                                        {"type", "displacement"},
                                        {"components", {"y"}},
                                        {"value", {-kPress}}});
    return j;
  };
  auto run = [](const json& j) {
    const CaseConfig cfg = parse_case(j);
    Simulation sim(cfg, build_model(cfg));
    EXPECT_TRUE(sim.advance(1.0).converged);
    return sim.model().particles.x;
  };
  const auto mixed = run(two_blocks("standard", "fbar"));
  const auto all_std = run(two_blocks("standard", "standard"));
  const auto all_fbar = run(two_blocks("fbar", "fbar"));
  const std::size_t half = mixed.size() / 2;  // identical bodies: the first half is block 1
  double d1 = 0, d2 = 0, dfs = 0;
  for (std::size_t i = 0; i < mixed.size(); ++i) {
    const double d = (mixed[i] - (i < half ? all_std[i] : all_fbar[i])).norm();
    (i < half ? d1 : d2) = std::max(i < half ? d1 : d2, d);
    if (i >= half) dfs = std::max(dfs, (all_std[i] - all_fbar[i]).norm());
  }
  fmt::print("[mixed bodies] standard block vs all-standard {:.1e} mm, F-bar block vs all-F-bar "
             "{:.1e} mm (the formulations themselves differ by {:.1e} mm)\n", d1, d2, dfs);
  EXPECT_LE(d1, 1e-13);
  EXPECT_LE(d2, 1e-13);
  EXPECT_GT(dfs, 1e-6);  // the F-bar block really is F-bar
}
