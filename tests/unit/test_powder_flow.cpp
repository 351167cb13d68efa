// Unit tests of the powder flow model (SPEC §6.2; docs/theory/flow-model.md): parameter
// validation, the shared surfaces, zone classification of the implicit part, and the
// consistency of the IMPL-EX explicit part with the implicit one.
#include "pfem/io/case.hpp"
#include "pfem/material/powder_flow.hpp"
#include "pfem/material/powder_surfaces.hpp"

#include <Eigen/LU>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <string>

using namespace pfem;
namespace pw = pfem::powder;
namespace fs = pfem::powder::flow_slot;

namespace {

// SPEC §6.2 parameter set (Cuadros 4.2/4.7) on a sand-like powder: 1.58 g/cm^3 bulk, 2.65
// g/cm^3 grains.
nlohmann::json spec_extra() {
  return {{"reference_density", 2.65}, {"b1", 2.2},  {"b2", 1e-5},   {"s1_coefficient", 0.0075},
          {"s1_exponent", 5.2},        {"s2", 1.0},  {"gamma", 0.9}, {"xi", 0.9}};
}

// The material block `extra` plus the elastic constants, as the case parser reads it.
MaterialConfig config(const nlohmann::json& extra, double E = 0.1, double nu = 0.3,
                      double density_gcc = 1.58) {
  nlohmann::json j = extra;
  j["type"] = "powder_flow";
  j["E"] = E;
  j["nu"] = nu;
  j["density"] = density_gcc;
  return parse_material_config(j, "materials.powder");
}

// The message of a block that the parser or the model rejects ("" if accepted).
std::string error_of(const nlohmann::json& extra, double E = 0.1, double nu = 0.3) {
  try {
    make_powder_flow(config(extra, E, nu));
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

StateVec fresh_state(const Material& m, double density, const Voigt& stress) {
  StateVec s = StateVec::Zero();
  s.segment<4>(kStressOffset) = stress;
  s[kDensityOffset] = density;
  m.initialise_state(s);
  return s;
}

Voigt iso(double p) { return (Voigt() << p, p, p, 0).finished(); }

// One call of Material::update; J from the (small) step strain so the density follows.
MaterialPointOutput step(const Material& m, const StateVec& s, const Voigt& E, double dt,
                         double J = -1) {
  MaterialPointInput in;
  in.E = E;
  in.state_n = &s;
  in.dt = dt;
  in.J = J > 0 ? J : std::sqrt((Eigen::Matrix3d::Identity() + 2 * pw::strain_tensor(E)).determinant());
  MaterialPointOutput out;
  m.update(in, out);
  return out;
}

// The implicit stress after an increment, once the caller has stored S in the stress slot (here
// F = I, so the push-forward is the identity).
Voigt implicit_of(const MaterialPointOutput& o) {
  StateVec s = o.state;
  s.segment<4>(kStressOffset) = o.S;
  return pw::flow_implicit_stress(s);
}

}  // namespace

// ---------------------------------------------------------------- parameters

TEST(PowderFlowParameters, AcceptsTheSpecSet) {
  const auto m = make_powder_flow(config(spec_extra()));
  EXPECT_EQ(m->type(), "powder_flow");
  EXPECT_NEAR(m->reference_density, 2.65e-9, 1e-20);
  EXPECT_TRUE(m->symmetric_tangent());
  ASSERT_GE(m->internal_names().size(), 2u);
  EXPECT_EQ(m->internal_names()[0], "eta_bar");
  EXPECT_EQ(m->internal_names()[1], "zone");
  EXPECT_LE(m->internal_names().size(), static_cast<size_t>(kNumInternal));
}

TEST(PowderFlowParameters, ErrorsNameTheJsonPathAndTheRange) {
  {
    auto x = spec_extra();
    x.erase("b1");
    const std::string msg = error_of(x);
    EXPECT_NE(msg.find("materials.powder.b1"), std::string::npos) << msg;
    EXPECT_NE(msg.find("missing"), std::string::npos) << msg;
    EXPECT_NE(msg.find("> 0"), std::string::npos) << msg;
  }
  {
    auto x = spec_extra();
    x["b3"] = 1;
    const std::string msg = error_of(x);
    EXPECT_NE(msg.find("materials.powder: unknown key 'b3'"), std::string::npos) << msg;
  }
  for (const auto& [key, bad, range] :
       {std::tuple<std::string, double, std::string>{"gamma", 0.0, "(0, 1]"},
        {"gamma", 1.5, "(0, 1]"},
        {"xi", -0.1, "[0, 1]"},
        {"xi", 1.1, "[0, 1]"},
        {"s2", 0.0, "> 0"},
        {"b2", -1.0, "> 0"},
        {"s1_exponent", -2.0, "> 0"},
        {"s1_coefficient", 0.0, "> 0"}}) {
    auto x = spec_extra();
    x[key] = bad;
    const std::string msg = error_of(x);
    EXPECT_NE(msg.find("materials.powder." + key), std::string::npos) << key << ": " << msg;
    EXPECT_NE(msg.find(range), std::string::npos) << key << ": " << msg;
  }
  {
    auto x = spec_extra();
    x["b1"] = "steep";
    EXPECT_NE(error_of(x).find("expected a number"), std::string::npos);
  }
  {
    auto x = spec_extra();
    x["reference_density"] = 1.0;  // below the bulk density 1.58
    const std::string msg = error_of(x);
    EXPECT_NE(msg.find("materials.powder.reference_density"), std::string::npos) << msg;
  }
  {
    auto x = spec_extra();
    x["b2"] = 1.0;  // larger than s1(eta_0) s2 = 0.081 MPa: the cap would not close the DP cone
    const std::string msg = error_of(x);
    EXPECT_NE(msg.find("materials.powder.b2"), std::string::npos) << msg;
  }
  {
    const std::string msg = error_of(spec_extra(), 0.1, 0.5);
    EXPECT_NE(msg.find("materials.powder.nu"), std::string::npos) << msg;
  }
}

// ---------------------------------------------------------------- surfaces

TEST(PowderSurfaces, IntersectionAndZoneLimits) {
  const pw::PowderParameters m = pw::parse_powder_parameters(config(spec_extra()));
  // s1 law with the density in g/cm^3 (SPEC §6.2): eta_bar rho_ref = 1.58.
  EXPECT_NEAR(m.s1(m.eta0()), 0.0075 * std::pow(1.58, 5.2), 1e-15);
  EXPECT_NEAR(m.eta_bar_of_s1(m.s1(0.7)), 0.7, 1e-13);
  EXPECT_NEAR(m.ds1(0.7), (m.s1(0.7 + 1e-7) - m.s1(0.7 - 1e-7)) / 2e-7, 1e-6 * m.ds1(0.7));
  const pw::ZoneLimits z = pw::zone_limits(m.eta0(), m);
  EXPECT_LT(z.p_bstar, 0);
  EXPECT_NEAR(pw::phi_dp(z.p_bstar, z.q_bstar, m), 0, 1e-15);
  EXPECT_NEAR(pw::phi_cap(z.p_bstar, z.q_bstar, z.s1, m), 0, 1e-15);
  EXPECT_NEAR(z.p_a, 0.1 * 1e-5 / 2.2, 1e-18);
  EXPECT_NEAR(z.p_b, 0.1 * z.p_bstar + 0.9 * z.p_tip, 1e-15);
  // The transition slope makes the volumetric flow continuous at p_b (§3.3).
  EXPECT_NEAR(pw::flow_volumetric(z.p_b, 3, z, m), pw::flow_volumetric(z.p_b, 4, z, m), 1e-15);
  EXPECT_EQ(pw::flow_volumetric(z.p_bstar, 3, z, m), 0.0);
  EXPECT_EQ(pw::flow_volumetric(z.p_a, 1, z, m), 0.0);
  // q_yield is continuous at p_bstar and vanishes at the apex and the tip.
  EXPECT_NEAR(pw::q_yield(z.p_bstar * (1 + 1e-12), z, m), pw::q_yield(z.p_bstar * (1 - 1e-12), z, m),
              1e-10 * z.q_bstar);
  EXPECT_NEAR(pw::q_yield(z.p_apex, z, m), 0, 1e-18);
  EXPECT_NEAR(pw::q_yield(z.p_tip, z, m), 0, 1e-9);
}

TEST(PowderSurfaces, VoigtHelpers) {
  const Voigt e = (Voigt() << 1e-3, -2e-3, 0.5e-3, 4e-3).finished();  // engineering shear
  EXPECT_TRUE(pw::strain_voigt(pw::strain_tensor(e)).isApprox(e));
  const Voigt d = pw::strain_deviator_tensor(e);
  EXPECT_NEAR(d[0] + d[1] + d[2], 0, 1e-18);
  EXPECT_NEAR(d[3], 2e-3, 1e-18);
  const Voigt s = (Voigt() << 1, 2, 3, 4).finished();
  EXPECT_NEAR(pw::mean_stress(s), 2, 1e-15);
  EXPECT_NEAR(pw::deviatoric_norm(s), std::sqrt(1 + 0 + 1 + 2 * 16.0), 1e-14);
  // The tangent maps engineering shear to tensor shear.
  const Mat4 C = pw::isotropic_tangent(3, 2);
  EXPECT_NEAR((C * e)[3], 2 * e[3], 1e-15);
  EXPECT_NEAR((C * Voigt(pw::identity_voigt()))[0], 9, 1e-14);
  // Implicit-stress storage: difference from the explicit stress, recovered exactly once the
  // caller has stored the explicit stress in the slot.
  StateVec st = StateVec::Zero();
  const Voigt explicit_S = (Voigt() << -1, -3, -2, 0.5).finished();
  const Voigt tau = (Voigt() << -1.2, -2.9, -2.2, 0.4).finished();
  pw::store_flow_implicit_stress(st, tau, explicit_S);
  st.segment<4>(0) = explicit_S;
  EXPECT_TRUE(pw::flow_implicit_stress(st).isApprox(tau, 1e-15));
}

// ---------------------------------------------------------------- zones

class PowderFlowZones : public ::testing::Test {
 protected:
  void SetUp() override {
    // Stiffer elastic regularisation than SPEC (E = 10 MPa) so that small steps reach every
    // zone from a state at rest; the zone algebra does not depend on E.
    mat = make_powder_flow(config(spec_extra(), 10.0, 0.3));
    m = pw::parse_powder_parameters(config(spec_extra(), 10.0, 0.3));
    rho = 1.58 * units::g_per_cm3;
  }
  // Runs one step of strain E from an isotropic state p0, J = 1 (no hardening in the step),
  // returns the output; the implicit state is in out.state.
  MaterialPointOutput run(double p0, const Voigt& E, double J = 1) {
    state = fresh_state(*mat, rho, iso(p0));
    return step(*mat, state, E, 0.01, J);
  }
  static int zone_of(const StateVec& s) { return static_cast<int>(s[kInternalOffset + fs::zone]); }
  std::unique_ptr<Material> mat;
  pw::PowderParameters m;
  double rho = 0;
  StateVec state;
};

TEST_F(PowderFlowZones, EachZoneIsReachedAndItsStateLiesOnTheSurface) {
  const pw::ZoneLimits z = pw::zone_limits(m.eta0(), m);
  const double D = 1e-2;  // deviatoric strain size of the probes
  // Strain with trace T and deviator of norm D along a fixed shear-like direction.
  auto strain = [](double T, double Dn) {
    // deviator diag(1,-1,0)/sqrt(2) has unit norm; engineering shear 0.
    Voigt e = Voigt::Zero();
    e[0] = T / 3 + Dn / std::sqrt(2.0);
    e[1] = T / 3 - Dn / std::sqrt(2.0);
    e[2] = T / 3;
    return e;
  };
  struct Probe {
    const char* what;
    double p0, T;
    int zone;
  };
  // T/D from the flow rule of each zone: tr n / ||dev n|| = 3 v(p) / q at the target pressure.
  auto ratio = [&](double p, int zone) {
    return 3 * pw::flow_volumetric(p, zone, z, m) / pw::q_yield(p, z, m);
  };
  const double p1 = z.p_a + 0.5 * (z.p_apex - z.p_a);
  const double p3 = 0.5 * (z.p_b + z.p_bstar);
  const double p4 = 0.5 * (z.p_b + z.p_tip);
  const Probe probes[] = {
      {"elastic", 0.5 * z.p_bstar, 0.0, 0},
      {"DP deviatoric", 0.5 * z.p_bstar, 0.0, 2},
      {"DP apex", z.p_a, ratio(p1, 1) * D, 1},
      {"cap transition", z.p_bstar, ratio(p3, 3) * D, 3},
      {"cap associated", z.p_bstar, ratio(p4, 4) * D, 4},
  };
  for (const Probe& pr : probes) {
    const double Dn = pr.zone == 0 ? 1e-9 : D;
    const MaterialPointOutput out = run(pr.p0, strain(pr.T, Dn));
    const Voigt tau = implicit_of(out);
    const double p = pw::mean_stress(tau), q = pw::deviatoric_norm(tau);
    EXPECT_EQ(zone_of(out.state), pr.zone) << pr.what << " p = " << p << " q = " << q;
    if (pr.zone == 0) continue;
    const double qy = pw::q_yield(p, z, m);
    EXPECT_NEAR(q, qy, 1e-12 * z.q_bstar) << pr.what;
    switch (pr.zone) {
      case 1: EXPECT_NEAR(p, p1, 1e-12 * std::abs(z.p_apex)) << pr.what; break;
      case 2: EXPECT_NEAR(p, pr.p0, 1e-15) << pr.what; break;
      case 3: EXPECT_NEAR(p, p3, 1e-12 * std::abs(z.p_tip)) << pr.what; break;
      case 4: EXPECT_NEAR(p, p4, 1e-12 * std::abs(z.p_tip)) << pr.what; break;
    }
  }
  // Pure isotropic compression beyond the trial cap ends at the cap tip (zone 4, q = 0).
  const MaterialPointOutput tip = run(z.p_bstar, iso(-0.5));
  EXPECT_EQ(zone_of(tip.state), 4);
  EXPECT_NEAR(pw::mean_stress(implicit_of(tip)), z.p_tip, 1e-12 * std::abs(z.p_tip));
  // Pure dilation from the apex zone ends at the apex.
  const MaterialPointOutput apex = run(z.p_a * 1.01, iso(1e-3));
  EXPECT_EQ(zone_of(apex.state), 1);
  EXPECT_NEAR(pw::mean_stress(implicit_of(apex)), z.p_apex, 1e-12 * z.p_apex);
}

TEST_F(PowderFlowZones, HardeningUsesTheDensityOfTheStep) {
  // Isotropic compression with J = 0.99: eta_bar_{n+1} = eta_0 / 0.99 and the tip follows it.
  const MaterialPointOutput out = run(0.0, iso(-0.2), 0.99);
  EXPECT_NEAR(out.state[kInternalOffset + fs::eta_bar], m.eta0() / 0.99, 1e-14);
  EXPECT_EQ(zone_of(out.state), 4);
  EXPECT_NEAR(pw::mean_stress(implicit_of(out)),
              pw::cap_tip(m.s1(m.eta0() / 0.99)), 1e-12);
  // Above full density eta_bar is clamped to 1 (documented).
  const MaterialPointOutput full = run(0.0, iso(-0.2), 0.5);
  EXPECT_EQ(full.state[kInternalOffset + fs::eta_bar], 1.0);
}

// ---------------------------------------------------------------- IMPL-EX consistency

// If the extrapolated multiplier equals the implicit one of the step (steady flow, no hardening
// in the step), the explicit stress equals the implicit stress, in every zone; and the explicit
// stress is linear in E with the returned tangent.
TEST_F(PowderFlowZones, ExplicitPartReproducesTheImplicitOneInSteadyFlow) {
  const pw::ZoneLimits z = pw::zone_limits(m.eta0(), m);
  const double D = 1e-2;
  auto strain = [](double T, double Dn, double g) {
    Voigt e = Voigt::Zero();
    e[0] = T / 3 + Dn / std::sqrt(2.0) * std::cos(g);
    e[1] = T / 3 - Dn / std::sqrt(2.0) * std::cos(g);
    e[2] = T / 3;
    e[3] = Dn * std::sin(g) * std::sqrt(2.0);  // engineering shear: 2 e_xy, e_xy = Dn sin/sqrt2
    return e;
  };
  auto ratio = [&](double p, int zone) {
    return 3 * pw::flow_volumetric(p, zone, z, m) / pw::q_yield(p, z, m);
  };
  struct Case {
    int zone;
    double p0, T;
  };
  const Case cases[] = {{1, z.p_a, ratio(0.5 * (z.p_a + z.p_apex), 1) * D},
                        {2, 0.5 * z.p_bstar, 0.0},
                        {3, z.p_bstar, ratio(0.5 * (z.p_b + z.p_bstar), 3) * D},
                        {4, z.p_bstar, ratio(0.5 * (z.p_b + z.p_tip), 4) * D}};
  for (const Case& c : cases) {
    const Voigt E = strain(c.T, D, 0.4);
    const MaterialPointOutput first = run(c.p0, E);
    ASSERT_EQ(zone_of(first.state), c.zone);
    StateVec s1 = first.state;  // as the caller would store it (J = 1, F ~ I for the check)
    s1.segment<4>(kStressOffset) = first.S;
    const MaterialPointOutput second = step(*mat, s1, E, 0.01, 1.0);
    EXPECT_EQ(zone_of(second.state), c.zone);
    const Voigt tau = implicit_of(second);
    const double scale = std::abs(z.p_tip);
    EXPECT_LT((second.S - tau).cwiseAbs().maxCoeff(), 1e-11 * scale) << "zone " << c.zone;
    // Linearity with the returned tangent (IMPL-EX: constant tangent within the step).
    const Voigt dE = (Voigt() << 1e-4, -3e-4, 2e-4, 5e-4).finished();
    const MaterialPointOutput pert = step(*mat, s1, E + dE, 0.01, 1.0);
    EXPECT_LT((pert.S - second.S - second.tangent * dE).cwiseAbs().maxCoeff(), 1e-12 * scale)
        << "zone " << c.zone;
    EXPECT_TRUE(second.tangent.isApprox(second.tangent.transpose()));
  }
}

TEST_F(PowderFlowZones, ExtrapolationScalesWithTheTimeStep) {
  // Same strain RATE with half the time step: the explicit stress of the second step is the
  // same (the multiplier increment is extrapolated with dt_{n+1}/dt_n).
  const pw::ZoneLimits z = pw::zone_limits(m.eta0(), m);
  const Voigt E = (Voigt() << 5e-3, -5e-3, 0, 2e-3).finished();
  const MaterialPointOutput first = run(0.5 * z.p_bstar, E);
  StateVec s1 = first.state;
  s1.segment<4>(kStressOffset) = first.S;
  const MaterialPointOutput full = step(*mat, s1, E, 0.01, 1.0);
  const MaterialPointOutput half = step(*mat, s1, Voigt(0.5 * E), 0.005, 1.0);
  EXPECT_LT((full.S - half.S).cwiseAbs().maxCoeff(), 1e-12 * std::abs(z.p_bstar));
}

TEST_F(PowderFlowZones, FirstStepAfterRestIsElasticInTheExplicitPart) {
  const Voigt E = (Voigt() << 1e-6, -1e-6, 0, 0).finished();
  const MaterialPointOutput out = run(-0.01, E);
  const Mat4 C = pw::isotropic_tangent(m.bulk_modulus(), m.shear_modulus());
  EXPECT_TRUE(out.tangent.isApprox(C));
  EXPECT_TRUE(out.S.isApprox(Voigt(iso(-0.01) + C * E), 1e-14));
}

// A point that stops flowing: strain increments of the same direction decaying geometrically,
// then an unloading increment. The explicit part keeps the elastic compliance in series with the
// extrapolated flow (theory note §4.3, D15), so its pseudo-elastic moduli never exceed the
// elastic ones however small the extrapolated multiplier becomes, and after unloading the point
// is back on the elastic branch (zone 0, tangent C).
TEST_F(PowderFlowZones, DeceleratingFlowIsNeverStifferThanElastic) {
  const pw::ZoneLimits z = pw::zone_limits(m.eta0(), m);
  Voigt E = (Voigt() << 5e-3, -5e-3, 0, 0).finished();
  MaterialPointOutput out = run(0.5 * z.p_bstar, E);
  ASSERT_EQ(zone_of(out.state), 2);
  StateVec s = out.state;
  s.segment<4>(kStressOffset) = out.S;
  const double mu = m.shear_modulus(), kappa = m.bulk_modulus();
  double max_shear = 0, max_bulk = 0;
  for (int k = 0; k < 40; ++k) {
    E *= 0.5;
    out = step(*mat, s, E, 0.01, 1.0);
    ASSERT_TRUE(out.S.allFinite());
    ASSERT_EQ(zone_of(out.state), 2) << "continued loading at yield flows (step " << k << ")";
    max_shear = std::max(max_shear, out.tangent(3, 3));
    max_bulk = std::max(max_bulk, (out.tangent(0, 0) + 2 * out.tangent(0, 1)) / 3);
    s = out.state;
    s.segment<4>(kStressOffset) = out.S;
  }
  EXPECT_LE(max_shear, mu * (1 + 1e-12));
  EXPECT_LE(max_bulk, kappa * (1 + 1e-12));
  EXPECT_GT(out.tangent(3, 3), 0.99 * mu);  // the extrapolated flow has died out: elastic
  // Unloading: the implicit step is elastic; the explicit part of the step after is exactly C.
  out = step(*mat, s, Voigt(-1e-4 * (Voigt() << 1, -1, 0, 0).finished()), 0.01, 1.0);
  EXPECT_EQ(zone_of(out.state), 0);
  s = out.state;
  s.segment<4>(kStressOffset) = out.S;
  out = step(*mat, s, Voigt(-1e-5 * (Voigt() << 1, -1, 0, 0).finished()), 0.01, 1.0);
  EXPECT_TRUE(out.tangent.isApprox(pw::isotropic_tangent(kappa, mu), 1e-12));
}
