// Unit tests of the elastoplastic cap model (material/powder_cap.cpp, SPEC §6.3): consistent
// tangent against central differences in every regime, quadratic local Newton, stresses on the
// active surface(s), hardening by the plastic density and the s1 law, elastic unloading, and the
// parameter validation.
#include "pfem/io/case.hpp"
#include "pfem/material/material.hpp"
#include "pfem/material/powder_surfaces.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <array>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

namespace pfem::powder_cap_detail {
// Test hook defined in powder_cap.cpp: scaled residuals of each local Newton solve.
extern thread_local std::vector<double>* newton_trace;
}  // namespace pfem::powder_cap_detail

namespace {

using namespace pfem;
using nlohmann::json;

enum Zone { kElastic = 0, kDP = 1, kApex = 2, kCap = 3, kCorner = 4 };
constexpr int kVertexZone = kApex;  // the regularised DP vertex (zone 2)
constexpr int kEtaBar = kInternalOffset + 0, kEtaP = kInternalOffset + 1,
              kZone = kInternalOffset + 4, kS1 = kInternalOffset + 5,
              kIter = kInternalOffset + 6;

// Cuadro 4.7 surfaces and hardening (SPEC §6.2) with an elastic modulus of a green compact: the
// E = 0.1 MPa of Cuadro 4.7 cannot carry compaction pressures elastically (see the validation
// test matpoint_cap); here E only sets the size of the strain steps used.
json cuadro_47(double E = 20000) {
  return {{"type", "powder_cap"}, {"E", E}, {"nu", 0.3}, {"density", 5.0},
          {"reference_density", 7.85}, {"b1", 2.2}, {"b2", 1e-5}, {"s1_coefficient", 0.0075},
          {"s1_exponent", 5.2}, {"s2", 1.0}, {"gamma", 0.9}};
}
// A generic set: non-unit s2, a visible cohesion and vertex zone, another Poisson ratio.
json generic_set() {
  return {{"type", "powder_cap"}, {"E", 5000}, {"nu", 0.25}, {"density", 5.0},
          {"reference_density", 7.85}, {"b1", 1.3}, {"b2", 0.8}, {"s1_coefficient", 0.0075},
          {"s1_exponent", 5.2}, {"s2", 0.7}, {"gamma", 0.5}};
}

struct Model {
  MaterialConfig cfg;
  std::unique_ptr<Material> mat;
  powder::PowderParameters prm;
  explicit Model(const json& j)
      : cfg(parse_material_config(j, "material")), mat(make_material(cfg)),
        prm(powder::parse_powder_parameters(cfg)) {}
  StateVec state(const Voigt& stress) const {
    StateVec s = StateVec::Zero();
    s.segment<4>(kStressOffset) = stress;
    s[kDensityOffset] = cfg.density;
    mat->initialise_state(s);
    return s;
  }
  MaterialPointOutput update(const StateVec& sn, const Voigt& E, double dt = 1) const {
    MaterialPointInput in;
    in.E = E;
    in.state_n = &sn;
    in.dt = dt;
    const Eigen::Matrix3d C = Eigen::Matrix3d::Identity() + 2 * powder::strain_tensor(E);
    in.J = std::sqrt(C.determinant());
    MaterialPointOutput out;
    mat->update(in, out);
    return out;
  }
};

Voigt iso(double p) { return (Voigt() << p, p, p, 0).finished(); }

double rel_tangent_error(const Model& m, const StateVec& sn, const Voigt& E, int zone) {
  const MaterialPointOutput base = m.update(sn, E);
  EXPECT_EQ(base.state[kZone], zone);
  const double h = 1e-8;  // strain; round-off ~1e-16 |S| / h, truncation ~h^2 |S'''|, both << 1e-6
  Mat4 fd;
  for (int j = 0; j < 4; ++j) {
    Voigt ep = E, em = E;
    ep[j] += h;
    em[j] -= h;
    const MaterialPointOutput op = m.update(sn, ep), om = m.update(sn, em);
    EXPECT_EQ(op.state[kZone], zone) << "FD stencil left the regime";
    EXPECT_EQ(om.state[kZone], zone) << "FD stencil left the regime";
    fd.col(j) = (op.S - om.S) / (2 * h);
  }
  return (fd - base.tangent).cwiseAbs().maxCoeff() / base.tangent.cwiseAbs().maxCoeff();
}

double pq_p(const Voigt& S) { return powder::mean_stress(S); }
double pq_q(const Voigt& S) { return powder::deviatoric_norm(S); }

// |phi1| scaled by the size of its terms; the cap in its degree-1 form scaled by s2 s1.
double dp_residual(const Voigt& S, const powder::PowderParameters& m) {
  const double p = pq_p(S), q = pq_q(S);
  return std::abs(powder::phi_dp(p, q, m)) / (m.b2 + q + m.b1 * std::abs(p));
}
double cap_residual(const Voigt& S, double s1, const powder::PowderParameters& m) {
  const double p = pq_p(S), q = pq_q(S);
  return std::abs(std::sqrt(q * q + 0.5 * m.s2 * m.s2 * p * p) - m.s2 * s1) / (m.s2 * s1);
}

// One regime: the step (state_n, E), its expected zone, and which surfaces must hold.
struct Case {
  const char* name;
  Voigt stress_n;
  Voigt E;
  int zone;
};

std::vector<Case> cases_for(const Model& m) {
  // Sizes from the model: s1 at the state density, the DP-cap intersection, the moduli.
  const double s1 = m.prm.s1(m.prm.eta0());
  const double pb = powder::dp_cap_intersection(s1, m.prm);
  const double K = m.prm.bulk_modulus(), G = m.prm.shear_modulus();
  std::vector<Case> c;
  // Elastic: well inside, a mixed small step.
  c.push_back({"elastic", iso(0.5 * pb), Voigt(1e-6, -2e-6, 0.5e-6, 1e-6) * s1 / K, kElastic});
  // DP: at p = pb/2 shear far beyond the line q = b2 - b1 p (trial q ~ 3x the line).
  {
    const double qline = m.prm.b2 - m.prm.b1 * 0.5 * pb;
    const double g = 3 * qline / (std::sqrt(2.0) * G);
    c.push_back({"dp", iso(0.5 * pb), Voigt(0.2 * g, -0.1 * g, -0.1 * g, g), kDP});
  }
  // Apex (regularised vertex): a tensile volumetric step from a stress-free state.
  {
    const double e = (m.prm.b2 / m.prm.b1 + 0.05 * s1) / K;
    c.push_back({"apex", iso(0), Voigt(1.5 * e, 0.8 * e, 0.7 * e, 0.3 * e), kApex});
  }
  // Cap: compaction beyond the cap tip, little shear.
  {
    const double e = -0.8 * s1 / K;
    c.push_back({"cap", iso(0.5 * pb), Voigt(e, 0.7 * e, 0.9 * e, 0.1 * e), kCap});
  }
  // Corner: p just beyond the intersection, shear far above both surfaces.
  {
    const double e = 0.8 * pb / K;  // volumetric strain bringing p to ~ 1.3 pb
    const double qb = m.prm.b2 - m.prm.b1 * pb;
    const double g = 3 * qb / (std::sqrt(2.0) * G);
    c.push_back({"corner", iso(0.5 * pb), Voigt(e / 3 + 0.1 * g, e / 3, e / 3 - 0.1 * g, g),
                 kCorner});
  }
  return c;
}

void check_model(const json& j, const char* set) {
  Model m(j);
  for (const Case& c : cases_for(m)) {
    SCOPED_TRACE(fmt::format("{} / {}", set, c.name));
    const StateVec sn = m.state(c.stress_n);
    std::vector<double> trace;
    powder_cap_detail::newton_trace = &trace;
    const MaterialPointOutput out = m.update(sn, c.E);
    powder_cap_detail::newton_trace = nullptr;
    ASSERT_EQ(out.state[kZone], c.zone);

    // Consistent tangent = central-difference derivative of S(E), 1e-6 relative (brief).
    const double err = rel_tangent_error(m, sn, c.E, c.zone);
    fmt::print("[{:8s} {:6s}] tangent rel. error {:.2e}, local Newton iterations {}, residuals:",
               set, c.name, err, out.state[kIter]);
    for (double r : trace) fmt::print(std::isnan(r) ? " |" : " {:.1e}", r);
    fmt::print("\n");
    EXPECT_LE(err, 1e-6);

    // Local Newton: converged to round-off, and quadratically: once the scaled residual is
    // below 1e-2, r_{k+1} <= 10 r_k^2 (the constants measured are ~2-4; iterates below 1e-14
    // are at round-off and excluded). NaN in the trace separates successive solves.
    if (!trace.empty()) {
      EXPECT_LE(trace.back(), 1e-13);
      EXPECT_LE(out.state[kIter], 8);
      for (size_t k = 0; k + 1 < trace.size(); ++k)
        if (trace[k] < 1e-2 && trace[k + 1] > 1e-14)  // false for NaN
          EXPECT_LE(trace[k + 1], 10 * trace[k] * trace[k])
              << "step " << k << ": " << trace[k] << " -> " << trace[k + 1];
    }

    // On the active surface(s) to 1e-10 relative (the return solves them to ~1e-14).
    const double s1 = m.prm.s1(out.state[kEtaBar]);
    EXPECT_NEAR(out.state[kS1], s1, 1e-12 * s1) << "s1 slot follows the s1 law of eta_bar";
    if (c.zone == kDP || c.zone == kApex || c.zone == kCorner)
      EXPECT_LE(dp_residual(out.S, m.prm), 1e-10);
    if (c.zone == kCap || c.zone == kCorner) EXPECT_LE(cap_residual(out.S, s1, m.prm), 1e-10);
    // Admissible w.r.t. the other surface.
    const double p = pq_p(out.S), q = pq_q(out.S);
    EXPECT_LE(powder::phi_dp(p, q, m.prm), 1e-10 * (m.prm.b2 + q + m.prm.b1 * std::abs(p)));
    EXPECT_LE(std::sqrt(q * q + 0.5 * m.prm.s2 * m.prm.s2 * p * p), m.prm.s2 * s1 * (1 + 1e-10));

    // Hardening by the plastic density: eta_p = eta_p,n exp(-Delta eps_v^p), with
    // Delta eps_v^p = tr E - (p - p_n)/K from the elastic law alone (independent of the return).
    const double dev_p = powder::strain_trace(c.E) - (p - pq_p(c.stress_n)) / m.prm.bulk_modulus();
    const double eta_p = sn[kEtaP] * std::exp(-dev_p);
    EXPECT_NEAR(out.state[kEtaP], eta_p, 1e-11 * eta_p);
    EXPECT_NEAR(out.state[kEtaBar], std::max(sn[kEtaBar], eta_p), 1e-11 * eta_p);
    if (c.zone == kDP) EXPECT_NEAR(dev_p, 0, 1e-13) << "DP flow is isochoric (A.21)";
    if (c.zone == kCap || c.zone == kCorner) EXPECT_GT(out.state[kEtaBar], sn[kEtaBar]);
    if (c.zone == kApex) EXPECT_GT(dev_p, 0) << "the regularised vertex dilates (A.22)";
    // The deviatoric direction of the trial stress is kept (isotropy, flow along dev + 1).
    const Mat4 C = powder::isotropic_tangent(m.prm.bulk_modulus(), m.prm.shear_modulus());
    const Voigt dt = powder::stress_deviator(c.stress_n + C * c.E), ds = powder::stress_deviator(out.S);
    if (pq_q(out.S) > 0)
      EXPECT_LE((ds / pq_q(out.S) - dt / pq_q(c.stress_n + C * c.E)).norm(), 1e-12);
  }
}

TEST(PowderCap, TangentSurfacesAndNewtonCuadro47) { check_model(cuadro_47(), "cuadro47"); }
TEST(PowderCap, TangentSurfacesAndNewtonGenericSet) { check_model(generic_set(), "generic"); }

TEST(PowderCap, ElasticUnloadingAfterCompaction) {
  Model m(cuadro_47());
  const double s1 = m.prm.s1(m.prm.eta0()), K = m.prm.bulk_modulus();
  StateVec sn = m.state(iso(-1.0));
  // Oedometric compaction in a few steps (reaches the cap), then one unloading step.
  const Voigt load(0, -0.5 * s1 / K, 0, 0);
  for (int i = 0; i < 6; ++i) {
    const MaterialPointOutput o = m.update(sn, load);
    sn = o.state;
    sn.segment<4>(0) = o.S;
  }
  ASSERT_EQ(sn[kZone], kCap);
  const Voigt unload = -0.3 * load;
  const MaterialPointOutput o = m.update(sn, unload);
  EXPECT_EQ(o.state[kZone], kElastic);
  const Mat4 C = powder::isotropic_tangent(K, m.prm.shear_modulus());
  const Voigt expect = sn.segment<4>(0) + C * unload;
  EXPECT_LE((o.S - expect).cwiseAbs().maxCoeff(), 1e-12 * expect.cwiseAbs().maxCoeff());
  EXPECT_LE((o.tangent - C).cwiseAbs().maxCoeff(), 1e-12 * C.cwiseAbs().maxCoeff());
  EXPECT_EQ(o.state[kEtaBar], sn[kEtaBar]);
  EXPECT_EQ(o.state[kEtaP], sn[kEtaP]);
  // Reloading by the same amount returns to the cap state elastically (no hardening on the way).
  StateVec s2 = o.state;
  s2.segment<4>(0) = o.S;
  const MaterialPointOutput back = m.update(s2, -unload);
  EXPECT_LE((back.S - sn.segment<4>(0)).cwiseAbs().maxCoeff(),
            1e-10 * sn.segment<4>(0).cwiseAbs().maxCoeff());
  EXPECT_EQ(back.state[kEtaBar], sn[kEtaBar]);
}

TEST(PowderCap, InterfaceAndNames) {
  Model m(cuadro_47());
  EXPECT_EQ(m.mat->type(), "powder_cap");
  EXPECT_FALSE(m.mat->symmetric_tangent());
  const std::vector<std::string> names = m.mat->internal_names();
  ASSERT_EQ(names.size(), 7u);
  EXPECT_EQ(names[0], "eta_bar");
  EXPECT_EQ(names[4], "zone");
  EXPECT_NEAR(m.mat->reference_density, 7.85 * units::g_per_cm3, 1e-24);
  const StateVec s = m.state(iso(0));
  EXPECT_NEAR(s[kEtaBar], 5.0 / 7.85, 1e-15);
  EXPECT_NEAR(s[kS1], 0.0075 * std::pow(5.0, 5.2), 1e-12 * s[kS1]);
}

void expect_input_error(const json& j, const std::string& fragment) {
  try {
    Model m(j);
    ADD_FAILURE() << "accepted: " << j.dump();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos)
        << "message '" << e.what() << "' lacks '" << fragment << "'";
  }
}

TEST(PowderCap, ParameterValidation) {
  json j = cuadro_47();
  j["bogus"] = 1;
  expect_input_error(j, "material: unknown key 'bogus'");
  j = cuadro_47();
  j.erase("b1");
  expect_input_error(j, "material.b1");
  j = cuadro_47();
  j["gamma"] = 1.5;
  expect_input_error(j, "material.gamma");
  expect_input_error(j, "(0, 1]");
  j = cuadro_47();
  j["s2"] = -1;
  expect_input_error(j, "material.s2");
  j = cuadro_47();
  j["reference_density"] = 4.0;  // below the initial density 5.0
  expect_input_error(j, "material.reference_density");
  j = cuadro_47();
  j["s1_coefficient"] = "big";
  expect_input_error(j, "material.s1_coefficient");
  // gamma is optional (default 0.9); xi is accepted (shared block with powder_flow) and unused.
  j = cuadro_47();
  j.erase("gamma");
  j["xi"] = 0.9;
  EXPECT_NO_THROW(Model{j});
  // The integration scheme: a string, one of two.
  j = cuadro_47();
  j["integration"] = "explicit";
  expect_input_error(j, "material.integration");
  expect_input_error(j, "implicit, implex");
  j["integration"] = 1;
  expect_input_error(j, "material.integration");
  j["integration"] = "implicit";
  EXPECT_NO_THROW(Model{j});
  // The Duvaut-Lions relaxation time: a number >= 0, not with IMPL-EX.
  j = cuadro_47();
  j["relaxation_time"] = -1e-3;
  expect_input_error(j, "material.relaxation_time");
  j["relaxation_time"] = "short";
  expect_input_error(j, "material.relaxation_time");
  j["relaxation_time"] = 1e-3;
  j["integration"] = "implex";
  expect_input_error(j, "cannot be combined");
  j["integration"] = "implicit";
  EXPECT_NO_THROW(Model{j});
}

// Duvaut-Lions regularisation (relaxation_time tau): in every zone the step's stress is
// w S_trial + (1 - w) S_inv and ln eta_p moves by (1 - w) of the inviscid flow, w = tau/(tau+dt),
// with S_inv, eta_p_inv from the rate-independent model on the same step; the tangent is exact
// (central differences, 1e-6 as above). tau = 0 is the rate-independent model bit for bit.
TEST(PowderCap, ViscousRegularisationIsTheWeightedMeanOfTrialAndReturn) {
  for (const json& base : {cuadro_47(), generic_set()}) {
    json jv = base;
    jv["relaxation_time"] = 0.5;  // with dt = 1: w = 1/3
    json j0 = base;
    j0["relaxation_time"] = 0.0;
    const Model inviscid(base), viscous(jv), zero(j0);
    const double w = 0.5 / 1.5;
    const Mat4 C = powder::isotropic_tangent(inviscid.prm.bulk_modulus(), inviscid.prm.shear_modulus());
    for (const Case& c : cases_for(inviscid)) {
      SCOPED_TRACE(c.name);
      const StateVec sn = inviscid.state(c.stress_n);
      const MaterialPointOutput a = inviscid.update(sn, c.E), v = viscous.update(sn, c.E),
                                z = zero.update(sn, c.E);
      EXPECT_EQ(z.S, a.S);
      EXPECT_EQ(z.tangent, a.tangent);
      EXPECT_EQ(z.state, a.state);
      EXPECT_EQ(v.state[kZone], c.zone);
      const Voigt trial = c.stress_n + C * c.E;
      const Voigt expect = w * trial + (1 - w) * a.S;
      EXPECT_LE((v.S - expect).cwiseAbs().maxCoeff(), 1e-13 * trial.cwiseAbs().maxCoeff());
      const double ln_inv = std::log(a.state[kEtaP] / sn[kEtaP]);
      EXPECT_NEAR(std::log(v.state[kEtaP] / sn[kEtaP]), (1 - w) * ln_inv, 1e-13 + 1e-12 * std::abs(ln_inv));
      EXPECT_DOUBLE_EQ(v.state[kEtaBar], std::max(sn[kEtaBar], v.state[kEtaP]));
      EXPECT_NEAR(v.state[kS1], viscous.prm.s1(v.state[kEtaBar]), 1e-12 * v.state[kS1]);
      if (c.zone != kElastic) {
        // Overstress: the viscous stress lies outside the surface the inviscid one is on.
        const double p = pq_p(v.S), q = pq_q(v.S);
        if (c.zone == kDP || c.zone == kApex)
          EXPECT_GT(powder::phi_dp(p, q, inviscid.prm), 0);
        if (c.zone == kCap)
          EXPECT_GT(std::sqrt(q * q + 0.5 * inviscid.prm.s2 * inviscid.prm.s2 * p * p),
                    inviscid.prm.s2 * inviscid.prm.s1(a.state[kEtaBar]));
      }
      EXPECT_LE(rel_tangent_error(viscous, sn, c.E, c.zone), 1e-6);
    }
  }
}

// The overstress relaxes with time tau: on the Drucker-Prager line (p below p_a, where the
// return keeps p and sets q = b2 - b1 p), steps of dt at fixed strain (E = 0) shrink q - q_line
// by w = tau/(tau + dt) each, exactly; the stress of the first step tends to the trial as
// dt/tau -> 0 and to the inviscid return as dt/tau -> infinity.
TEST(PowderCap, ViscousOverstressRelaxesWithTheRelaxationTime) {
  json j = cuadro_47();
  const double tau = 2e-3, dt = 1e-3, w = tau / (tau + dt);
  j["relaxation_time"] = tau;
  const Model m(j);
  const Model inviscid(cuadro_47());
  const Case dp = cases_for(m)[1];
  ASSERT_STREQ(dp.name, "dp");
  const StateVec s0 = m.state(dp.stress_n);
  MaterialPointOutput o = m.update(s0, dp.E, dt);
  ASSERT_EQ(o.state[kZone], kDP);
  const double p = pq_p(o.S), qline = m.prm.b2 - m.prm.b1 * p;
  const double C = powder::deviatoric_norm(
      dp.stress_n + powder::isotropic_tangent(m.prm.bulk_modulus(), m.prm.shear_modulus()) * dp.E);
  double over = pq_q(o.S) - qline;
  EXPECT_NEAR(over, w * (C - qline), 1e-12 * C);
  for (int k = 0; k < 8; ++k) {
    StateVec s = o.state;
    s.segment<4>(kStressOffset) = o.S;
    o = m.update(s, Voigt::Zero(), dt);
    EXPECT_NEAR(pq_p(o.S), p, 1e-12 * std::abs(p)) << "DP flow is deviatoric: p stays";
    const double next = pq_q(o.S) - qline;
    EXPECT_NEAR(next, w * over, 1e-11 * C) << "relaxation step " << k;
    over = next;
  }
  // Limits of the first step.
  const MaterialPointOutput fast = m.update(s0, dp.E, 1e-9 * tau);  // dt << tau: nearly elastic
  EXPECT_NEAR(pq_q(fast.S), C, 1e-8 * C);
  const MaterialPointOutput slow = m.update(s0, dp.E, 1e9 * tau);  // dt >> tau: rate independent
  EXPECT_NEAR(pq_q(slow.S), pq_q(inviscid.update(s0, dp.E).S), 1e-8 * C);
}

// Random steps from random admissible states (both parameter sets): every return succeeds, the
// result is admissible, the zone's surfaces hold to 1e-10, and away from regime boundaries the
// tangent matches central differences. Guards the regime selection (cap first, then DP/vertex,
// then corner) against trial states the hand-picked cases miss.
TEST(PowderCap, RandomStepsAreAdmissible) {
  for (const json& j : {cuadro_47(), generic_set()}) {
    Model m(j);
    const double s1 = m.prm.s1(m.prm.eta0()), K = m.prm.bulk_modulus();
    std::srand(12345);
    auto uni = [] { return 2.0 * std::rand() / RAND_MAX - 1; };
    std::array<int, 5> count{};
    int fd_checked = 0;
    double worst_fd = 0;
    for (int k = 0; k < 3000; ++k) {
      // A state inside the elastic domain: a random point scaled into the cap/DP region.
      const double pn = -std::sqrt(2.0) * s1 * 0.95 * (0.5 * (uni() + 1));
      const double qmax = std::min(m.prm.b2 - m.prm.b1 * pn,
                                   m.prm.s2 * std::sqrt(std::max(0.0, s1 * s1 - 0.5 * pn * pn)));
      Voigt dir(uni(), uni(), uni(), uni());
      Voigt dev = powder::stress_deviator(dir);
      const double dn = powder::deviatoric_norm(dir);
      const Voigt sig = iso(pn) + (dn > 0 ? 0.95 * (0.5 * (uni() + 1)) * qmax / dn : 0.0) * dev;
      const StateVec sn = m.state(sig);
      const double mag = std::pow(10.0, -1 - 2 * (0.5 * (uni() + 1))) * s1 / K * 10;
      const Voigt E = mag * Voigt(uni(), uni(), uni(), uni());
      MaterialPointOutput out;
      ASSERT_NO_THROW(out = m.update(sn, E)) << "state " << sig.transpose() << " E " << E.transpose();
      const int zone = static_cast<int>(out.state[kZone]);
      ++count[zone];
      const double s1n = m.prm.s1(out.state[kEtaBar]);
      const double p = pq_p(out.S), q = pq_q(out.S);
      EXPECT_LE(powder::phi_dp(p, q, m.prm), 1e-10 * (m.prm.b2 + q + m.prm.b1 * std::abs(p)));
      EXPECT_LE(std::sqrt(q * q + 0.5 * m.prm.s2 * m.prm.s2 * p * p), m.prm.s2 * s1n * (1 + 1e-10));
      if (zone == kDP || zone == kApex || zone == kCorner) EXPECT_LE(dp_residual(out.S, m.prm), 1e-10);
      if (zone == kCap || zone == kCorner) EXPECT_LE(cap_residual(out.S, s1n, m.prm), 1e-10);
      // Tangent: only where the FD stencil stays in the zone (checked inside).
      bool same = true;
      const double h = 1e-8;
      Mat4 fd;
      for (int c = 0; c < 4 && same; ++c) {
        Voigt ep = E, em = E;
        ep[c] += h, em[c] -= h;
        const MaterialPointOutput a = m.update(sn, ep), b = m.update(sn, em);
        same = a.state[kZone] == zone && b.state[kZone] == zone;
        fd.col(c) = (a.S - b.S) / (2 * h);
      }
      if (same) {
        const double e = (fd - out.tangent).cwiseAbs().maxCoeff() / out.tangent.cwiseAbs().maxCoeff();
        worst_fd = std::max(worst_fd, e);
        ++fd_checked;
      }
    }
    fmt::print("random steps: elastic {}, DP {}, vertex {}, cap {}, corner {}; FD-checked {}, worst "
               "tangent error {:.2e}\n",
               count[0], count[1], count[2], count[3], count[4], fd_checked, worst_fd);
    // Same 1e-6 as the hand-picked cases (stencils that leave the zone are skipped).
    EXPECT_LE(worst_fd, 1e-6);
    for (int z = 0; z < 5; ++z) EXPECT_GT(count[z], 0) << "zone " << z << " never visited";
  }
}

// eta_p below eta_bar (after dilatant vertex flow): cap compaction first closes the gap without
// hardening, then eta_bar grows again (the max of A.5 on the plastic density).
TEST(PowderCap, HardeningResumesAtThePreviousMaximum) {
  Model m(cuadro_47());
  const double s1 = m.prm.s1(m.prm.eta0()), K = m.prm.bulk_modulus();
  StateVec sn = m.state(iso(0));
  sn[kEtaP] = sn[kEtaBar] * std::exp(-0.05);  // as after 5 % plastic dilatancy
  // Trial p = -1.6 s1, just beyond the tip -sqrt2 s1: plastic compaction ~0.19 s1/K = 4e-4,
  // far below the 5 % gap: eta_bar and s1 stay (perfectly plastic cap).
  const double e = -1.6 * s1 / K / 3;
  const Voigt small(e, e, e, 0);
  const MaterialPointOutput a = m.update(sn, small);
  ASSERT_EQ(a.state[kZone], kCap);
  EXPECT_EQ(a.state[kEtaBar], sn[kEtaBar]);
  EXPECT_GT(a.state[kEtaP], sn[kEtaP]);
  EXPECT_LE(cap_residual(a.S, s1, m.prm), 1e-10);
  // 40x: trial p = -64 s1, plastic compaction ~0.12 > 0.05: the plastic density passes the old
  // maximum and eta_bar = eta_p again.
  const MaterialPointOutput b = m.update(sn, small * 40.0);
  ASSERT_EQ(b.state[kZone], kCap);
  EXPECT_GT(b.state[kEtaBar], sn[kEtaBar]);
  EXPECT_EQ(b.state[kEtaBar], b.state[kEtaP]);
  EXPECT_LE(cap_residual(b.S, m.prm.s1(b.state[kEtaBar]), m.prm), 1e-10);
}

// Low pressure, large shear, b2 = 1e-5 MPa (SPEC §6.2 data, the bulk density 3.2655 of the
// industrial part): the states of repro_half_punch_block.json where the global Newton iteration
// stalls. The steps start stress-free and are taken from its first iterations: DP flow at
// p ~ -1e-3 MPa, and vertex returns with tension of 1e-2 MPa (10^4 p_a) and 4e-2 MPa, all with
// q_trial ~ 10^3..3 10^4 b2, so the plastic multipliers are large. The consistent tangent holds
// here, so the stall is not caused by a wrong tangent.
// The stencil is scaled with the step (h = 1e-4 |E|): the steps are ~1e-6 in strain and S varies
// on that scale (third derivative ~|S| / |E|^3), so the fixed h = 1e-8 of check_model would give
// a truncation error ~(h/|E|)^2 = 1e-4. Here truncation ~1e-8 and round-off ~1e-16 |S| / h
// <= 1e-12 of the largest tangent entry; 1e-6 as in check_model.
json cuadro_47_loose() {
  json j = cuadro_47();
  j["density"] = 3.2655;
  return j;
}

TEST(PowderCap, TangentAtLowPressureShear) {
  Model m(cuadro_47_loose());
  const StateVec sn = m.state(iso(0));
  const double pa = (1 - 0.9) * m.prm.b2 / m.prm.b1;
  struct Step {
    const char* name;
    Voigt E;
    int zone;
  };
  const Step steps[] = {
      {"dp, p ~ -1e-3", Voigt(-2.785e-08, -3.678e-08, 0, 1.130e-06), kDP},
      {"dp, p ~ -2e-2", Voigt(-3.211e-06, 2.030e-06, 0, -5.907e-06), kDP},
      {"vertex, p_t ~ 1e-2", Voigt(-2.122e-06, 2.546e-06, 0, -1.831e-07), kVertexZone},
      {"vertex, p_t ~ 4e-2", Voigt(6.264e-06, -3.775e-06, 0, -2.162e-05), kVertexZone},
  };
  for (const Step& st : steps) {
    SCOPED_TRACE(st.name);
    const MaterialPointOutput base = m.update(sn, st.E);
    ASSERT_EQ(base.state[kZone], st.zone);
    const double p = pq_p(base.S), q = pq_q(base.S);
    // On the DP line; on the vertex zone's side of p_a.
    EXPECT_LE(dp_residual(base.S, m.prm), 1e-10);
    if (st.zone == kVertexZone) EXPECT_GT(p, pa);
    if (st.zone == kDP) EXPECT_LE(p, pa);
    const double h = 1e-4 * st.E.cwiseAbs().maxCoeff();
    Mat4 fd;
    for (int j = 0; j < 4; ++j) {
      Voigt ep = st.E, em = st.E;
      ep[j] += h;
      em[j] -= h;
      const MaterialPointOutput op = m.update(sn, ep), om = m.update(sn, em);
      ASSERT_EQ(op.state[kZone], st.zone) << "FD stencil left the regime";
      ASSERT_EQ(om.state[kZone], st.zone) << "FD stencil left the regime";
      fd.col(j) = (op.S - om.S) / (2 * h);
    }
    const double scale = base.tangent.cwiseAbs().maxCoeff();
    const double err = (fd - base.tangent).cwiseAbs().maxCoeff() / scale;
    fmt::print("[low p  {:20s}] p {:.3e} q {:.3e} MPa, max |tangent| {:.3e} MPa, rel. error {:.2e}\n",
               st.name, p, q, scale, err);
    EXPECT_LE(err, 1e-6);
  }
}

// The response is continuous where the DP return (p_t <= p_a, deviatoric flow) hands over to the
// vertex return (p_t > p_a): at p_t = p_a both give p = p_a, q = b2 - b1 p_a. Scanned in 400
// volumetric steps across p_a at a fixed, large shear (q_t = 1e4 b2). Between two neighbouring
// points the stress may change by no more than the DP branch allows, |dp| = K |d eps_v| and
// |dq| = b1 |dp| (the vertex branch is softer), so |dS| <= (1 + b1) K |d eps_v| up to the
// direction of dev S (fixed: the shear is the same). A jump would exceed it by orders of magnitude
// (the stress scale b2 is 440 K |d eps_v|, i.e. 140 times the bound).
TEST(PowderCap, ContinuousAcrossTheVertexBoundary) {
  Model m(cuadro_47_loose());
  const StateVec sn = m.state(iso(0));
  const double K = m.prm.bulk_modulus(), G = m.prm.shear_modulus();
  const double pa = (1 - 0.9) * m.prm.b2 / m.prm.b1;
  const double g = 1e4 * m.prm.b2 / (std::sqrt(2.0) * G);  // engineering shear strain
  const double de = 0.05 * pa / K;                          // p_t steps of pa / 20
  int dp = 0, vertex = 0;
  Voigt prev = Voigt::Zero();
  for (int k = 0; k < 400; ++k) {
    // p_t from -10 p_a to +10 p_a, half a step off p_a (no point within round-off of the switch)
    const double ev = (-10 * pa + (k + 0.5) * 0.05 * pa) / K;
    const Voigt E(ev / 3, ev / 3, ev / 3, g);
    const MaterialPointOutput o = m.update(sn, E);
    const int zone = static_cast<int>(o.state[kZone]);
    ASSERT_TRUE(zone == kDP || zone == kVertexZone) << "k = " << k;
    (zone == kDP ? dp : vertex)++;
    const double pt = K * ev;
    EXPECT_EQ(zone, pt <= pa ? kDP : kVertexZone) << "p_t = " << pt;
    if (k > 0) {
      const double jump = (o.S - prev).cwiseAbs().maxCoeff();
      EXPECT_LE(jump, (1 + m.prm.b1) * K * de) << "p_t = " << pt;
    }
    prev = o.S;
  }
  EXPECT_GT(dp, 100);
  EXPECT_GT(vertex, 100);
}

// ---------------------------------------------------------------- IMPL-EX ("integration": "implex")

json cuadro_47_implex() {
  json j = cuadro_47();
  j["integration"] = "implex";
  return j;
}
constexpr int kImplDelta = kInternalOffset + 10;

// One strain-driven increment as the solver does it: the returned (explicit) stress becomes the
// state's stress slot.
StateVec advance(const Model& m, const StateVec& sn, const Voigt& E, double dt, Voigt* S = nullptr) {
  const MaterialPointOutput o = m.update(sn, E, dt);
  StateVec s = o.state;
  s.segment<4>(kStressOffset) = o.S;
  if (S) *S = o.S;
  return s;
}

// A strain path that visits the cap, the DP line and the vertex: oedometric compaction, then
// shear at constant volume, then unloading in tension. Returns the step E of step k of n.
Voigt path_step(int k, int n) {
  const double t = double(k) / n;
  if (t < 0.5) return Voigt(0, -0.2 / n, 0, 0);           // compaction, 10 % in half the steps
  if (t < 0.8) return Voigt(0.02 / n, -0.02 / n, 0, 0.06 / n);  // isochoric shear
  return Voigt(0.01 / n, 0.005 / n, 0, 0);                 // tensile unloading
}

// IMPL-EX keeps the implicit state untouched: under strain control its implicit part sees the
// same trial stresses as the implicit model, so eta_bar, the zone sequence and the implicit
// stress (stress slot + stored difference) coincide with the implicit integration exactly.
TEST(PowderCapImplex, ImplicitStateIsTheImplicitIntegration) {
  const Model imp(cuadro_47()), ex(cuadro_47_implex());
  StateVec a = imp.state(iso(-1.0)), b = ex.state(iso(-1.0));
  const int n = 80;
  int plastic = 0;
  for (int k = 0; k < n; ++k) {
    const Voigt E = path_step(k, n);
    a = advance(imp, a, E, 0.01);
    b = advance(ex, b, E, 0.01);
    const Voigt implicit_b = b.segment<4>(kStressOffset) + b.segment<4>(kImplDelta);
    ASSERT_LE((implicit_b - a.segment<4>(kStressOffset)).cwiseAbs().maxCoeff(),
              1e-9 * (1 + a.segment<4>(kStressOffset).cwiseAbs().maxCoeff()))
        << "step " << k;
    ASSERT_EQ(b[kZone], a[kZone]) << "step " << k;
    ASSERT_NEAR(b[kEtaBar], a[kEtaBar], 1e-13) << "step " << k;
    plastic += a[kZone] != kElastic;
  }
  EXPECT_GT(plastic, n / 2);  // the path is mostly plastic (cap, then DP)
}

// The explicit stress is linear in the step's strain with the returned tangent, which is
// symmetric positive definite (what makes IMPL-EX robust), in every zone of the path.
TEST(PowderCapImplex, StepIsLinearWithASymmetricPositiveTangent) {
  const Model ex(cuadro_47_implex());
  EXPECT_TRUE(ex.mat->symmetric_tangent());
  EXPECT_EQ(ex.mat->internal_names().size(), 14u);
  StateVec s = ex.state(iso(-1.0));
  const int n = 60;
  std::srand(7);
  for (int k = 0; k < n; ++k) {
    const Voigt E = path_step(k, n);
    const MaterialPointOutput o0 = ex.update(s, Voigt::Zero(), 0.01);
    const MaterialPointOutput o = ex.update(s, E, 0.01);
    Voigt probe;
    for (int i = 0; i < 4; ++i) probe[i] = (std::rand() / double(RAND_MAX) - 0.5) * 1e-3;
    const MaterialPointOutput o2 = ex.update(s, probe, 0.01);
    const double scale = o.tangent.cwiseAbs().maxCoeff();
    EXPECT_LE((o.S - o0.S - o.tangent * E).cwiseAbs().maxCoeff(), 1e-9 * scale * E.norm() + 1e-12)
        << "step " << k;
    EXPECT_LE((o2.S - o0.S - o.tangent * probe).cwiseAbs().maxCoeff(),
              1e-9 * scale * probe.norm() + 1e-12)
        << "step " << k;
    // Symmetric in the solver's sense: engineering shear strain, tensor shear stress.
    EXPECT_LE((o.tangent - o.tangent.transpose()).cwiseAbs().maxCoeff(), 1e-12 * scale);
    const Eigen::SelfAdjointEigenSolver<Mat4> eig(o.tangent);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 0) << "step " << k;
    s = advance(ex, s, E, 0.01);
  }
}

// Accuracy of the explicit stress. It lags the implicit one by the change of the multiplier
// rates over one step. Where the strain path is smooth (inside the compaction and the shear legs)
// the rates vary smoothly and the gap is O(dt^2); at the step just after the path turns a corner
// (compaction -> shear) the rates jump and the gap is O(dt), which makes the scheme first order
// overall (Oliver, Huespe & Cante 2008). The implicit state carries no error of its own (test
// above), so the gap does not accumulate.
TEST(PowderCapImplex, ExplicitStressLagsByOneStep) {
  const Model ex(cuadro_47_implex());
  struct Gaps { double smooth = 0, kink = 0; };
  auto gaps = [&](int n) {
    StateVec s = ex.state(iso(-1.0));
    Gaps g;
    for (int k = 0; k < n; ++k) {
      s = advance(ex, s, path_step(k, n), 1.0 / n);
      const double rel = s.segment<4>(kImplDelta).norm() / s.segment<4>(kStressOffset).norm();
      if (k + 1 == n / 2 || k + 1 == (8 * n) / 10) g.smooth = std::max(g.smooth, rel);
      if (k == n / 2) g.kink = rel;  // the first shear step
    }
    return g;
  };
  const Gaps g1 = gaps(100), g2 = gaps(200), g3 = gaps(400);
  const std::string all = fmt::format("smooth {:.3e} {:.3e} {:.3e}, kink {:.3e} {:.3e} {:.3e}",
                                      g1.smooth, g2.smooth, g3.smooth, g1.kink, g2.kink, g3.kink);
  fmt::print("IMPL-EX gap (relative): {}\n", all);
  EXPECT_LT(g1.smooth, 0.01) << all;  // well below 1 % at 100 steps
  EXPECT_NEAR(std::log2(g2.smooth / g3.smooth), 2.0, 0.3) << all;
  EXPECT_NEAR(std::log2(g2.kink / g3.kink), 1.0, 0.3) << all;
  EXPECT_NEAR(std::log2(g1.kink / g2.kink), 1.0, 0.3) << all;
}

}  // namespace
