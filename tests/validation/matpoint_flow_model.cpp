// Validation of the powder flow model at a material point (SPEC §6.2 checks i-v; theory in
// docs/theory/flow-model.md). Paths are run through the material-point driver
// (analysis/material_point.hpp: Green-Lagrange step strains, push-forward, mixed control); the
// flow-direction and constant-pressure checks drive Material::update directly because they need
// exact control of the step strain (trace exactly zero, prescribed direction ratios).
//
// What is checked on which stress: the yield conditions are enforced on the IMPLICIT stress of
// IMPL-EX in the frame of t_n (the Material contract: S is the stress at t_{n+1} in the t_n
// frame). A driver row stores the explicit (equilibrium) stress pushed forward plus the
// implicit-minus-explicit difference in the internal slots; implicit_at() pulls the row's
// stress back with the step's F and adds the difference. The distance of the pushed-forward
// explicit stress to the surface (IMPL-EX extrapolation plus push-forward) is reported only.
#include "validation_support.hpp"

#include "pfem/analysis/material_point.hpp"
#include "pfem/io/case.hpp"
#include "pfem/material/powder_flow.hpp"
#include "pfem/material/powder_surfaces.hpp"

#include <Eigen/LU>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <vector>

using namespace pfem;
namespace pw = pfem::powder;
namespace fs = pfem::powder::flow_slot;

namespace {

// SPEC §6.2 parameters (b1 = 2.2, b2 = 10 Pa, s1 = 0.0075 (eta_bar rho_ref)^5.2, s2 = 1, gamma =
// xi = 0.9) on a sand-like powder (bulk 1.58 g/cm^3, grains 2.65 g/cm^3). E is the SPEC 0.1 MPa
// for the DP paths; the cap paths use E = 10 MPa so that the cap is reached from rest within a
// modest strain (with kappa = 0.083 MPa the elastic approach alone would need a volumetric strain
// ~ |p_tip| / kappa ~ 1.4). The cap-zone stresses do not depend on E (A.52, A.56).
MaterialConfig powder_config(double E) {
  const nlohmann::json j = {{"type", "powder_flow"}, {"E", E}, {"nu", 0.3}, {"density", 1.58},
                           {"reference_density", 2.65}, {"b1", 2.2},  {"b2", 1e-5},
                           {"s1_coefficient", 0.0075}, {"s1_exponent", 5.2}, {"s2", 1.0},
                           {"gamma", 0.9}, {"xi", 0.9}};
  return parse_material_config(j, "materials.powder");
}

int zone_of(const StateVec& s) { return static_cast<int>(std::lround(s[kInternalOffset + fs::zone])); }
double eta_bar_of(const StateVec& s) { return s[kInternalOffset + fs::eta_bar]; }

// The model's implicit stress of driver row k in the frame of t_{k-1}, where the yield
// conditions are enforced (Material interface: S is the stress at t_{n+1} in the t_n frame): the
// row's Cauchy stress pulled back with the step's F (S = J F^-1 sigma F^-T, F = I + de as in the
// driver) plus the stored implicit-minus-explicit difference.
Voigt implicit_at(const std::vector<MaterialPointRow>& rows, size_t k) {
  const StateVec& s = rows[k].state;
  if (k == 0) return pw::flow_implicit_stress(s);
  const Voigt de = rows[k].strain - rows[k - 1].strain;
  Eigen::Matrix2d F;
  F << 1 + de[0], 0.5 * de[3], 0.5 * de[3], 1 + de[1];
  const double F33 = 1 + de[2], J = F.determinant() * F33;
  Eigen::Matrix2d sig;
  sig << s[0], s[3], s[3], s[1];
  const Eigen::Matrix2d Fi = F.inverse();
  const Eigen::Matrix2d S2 = J * Fi * sig * Fi.transpose();
  const Voigt S = (Voigt() << S2(0, 0), S2(1, 1), J * s[2] / (F33 * F33), S2(0, 1)).finished();
  return S + s.segment<4>(kInternalOffset + fs::delta);
}

// Relative yield residual of a flowing implicit state on the surface of its zone.
double surface_residual(const Voigt& tau, const StateVec& s, const pw::PowderParameters& m) {
  const double p = pw::mean_stress(tau), q = pw::deviatoric_norm(tau);
  const pw::ZoneLimits z = pw::zone_limits(eta_bar_of(s), m);
  const int zone = zone_of(s);
  if (zone == 1 || (zone == 2 && p >= z.p_bstar))
    return std::abs(pw::phi_dp(p, q, m)) / (m.b2 + m.b1 * std::abs(p));
  return std::abs(pw::phi_cap(p, q, z.s1, m)) / std::pow(z.s1 * m.s2, 2);
}

// Writes the p-q path (implicit and slot stress) and eta_bar of the rows.
void write_path_csv(const std::string& name, const std::vector<MaterialPointRow>& rows,
                    const pw::PowderParameters& m) {
  std::ofstream f(validation::output_dir() / (name + ".csv"));
  f << "increment,leg,zone,p_impl,q_impl,p_slot,q_slot,eta_bar,eta,density_gcc,s1,p_bstar,"
       "q_yield_at_p\n";
  for (size_t k = 0; k < rows.size(); ++k) {
    const MaterialPointRow& r = rows[k];
    const Voigt tau = implicit_at(rows, k);
    const double p = pw::mean_stress(tau);
    const pw::ZoneLimits z = pw::zone_limits(eta_bar_of(r.state), m);
    f << fmt::format("{},{},{},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},"
                     "{:.12g},{:.12g}\n",
                     r.increment, r.leg, zone_of(r.state), p, pw::deviatoric_norm(tau),
                     pw::mean_stress(r.stress), pw::deviatoric_norm(r.stress), eta_bar_of(r.state),
                     r.density / m.reference_density, r.density / units::g_per_cm3, z.s1,
                     z.p_bstar, pw::q_yield(p, z, m));
  }
}

MaterialPointLeg leg(int n, std::array<char, 4> control, const Voigt& value, double duration = 1) {
  MaterialPointLeg l;
  l.increments = n;
  l.duration = duration;
  l.control = control;
  l.value = value;
  return l;
}

Voigt v4(double a, double b, double c, double d) { return (Voigt() << a, b, c, d).finished(); }

// Direct call of Material::update from an isotropic state p0 (fresh), J = 1 (no hardening).
StateVec one_step(const Material& mat, double p0, const Voigt& E, double rho) {
  StateVec s = StateVec::Zero();
  s.segment<4>(kStressOffset) = v4(p0, p0, p0, 0);
  s[kDensityOffset] = rho;
  mat.initialise_state(s);
  MaterialPointInput in;
  in.E = E;
  in.state_n = &s;
  in.dt = 0.01;
  in.J = 1;
  MaterialPointOutput out;
  mat.update(in, out);
  out.state.segment<4>(kStressOffset) = out.S;  // as the caller stores it (F = I)
  return out.state;
}

// Step strain with trace T and a deviator of norm D along diag(1,-1,0)/sqrt(2).
Voigt strain_TD(double T, double D) {
  return v4(T / 3 + D / std::sqrt(2.0), T / 3 - D / std::sqrt(2.0), T / 3, 0);
}

}  // namespace

TEST(Validation, matpoint_flow_model) {
  const auto t0 = std::chrono::steady_clock::now();
  validation::ResultTable table;
  const double rho0 = 1.58 * units::g_per_cm3;

  // ============================================================ (i) + (iii): DP shear paths
  {
    const MaterialConfig cfg = powder_config(0.1);
    const auto mat = make_powder_flow(cfg);
    const pw::PowderParameters m = pw::parse_powder_parameters(cfg);
    const pw::ZoneLimits z0 = pw::zone_limits(m.eta0(), m);
    const double p0 = 0.5 * z0.p_bstar;  // mid DP deviatoric zone (-0.0177 MPa)

    // Start just inside the DP surface (q = 0.999 q_DP(p0), shear stress sxy), since with the
    // SPEC E = 0.1 MPa the elastic approach from an isotropic state would need g ~ 0.7.
    const double sxy0 = 0.999 * pw::q_dp(p0, m) / std::sqrt(2.0);
    // Driver, strain control: simple shear gxy = 0.2 in 200 increments (1 s).
    MaterialPointCase c;
    c.title = "DP simple shear";
    c.material = cfg;
    c.initial_stress = v4(p0, p0, p0, sxy0);
    c.legs = {leg(200, {'e', 'e', 'e', 'e'}, v4(0, 0, 0, 0.2))};
    const auto rows = run_material_point(*mat, c);
    write_material_point_csv((validation::output_dir() / "dp_shear_driver.csv").string(), *mat,
                             rows);
    write_path_csv("dp_shear_path", rows, m);
    double worst = 0, plastic_volume = 0, shear = 0;
    int flowing = 0, zone2 = 0;
    for (size_t k = 1; k < rows.size(); ++k) {
      const int zone = zone_of(rows[k].state);
      if (zone == 0) continue;
      ++flowing;
      zone2 += zone == 2;
      worst = std::max(worst, surface_residual(implicit_at(rows, k), rows[k].state, m));
      // Plastic volumetric increment: total trace of the step strain minus its elastic part
      // dp / kappa (A.48); the step E is recovered from the accumulated strains of the driver as
      // the Green-Lagrange strain of F = I + de.
      const Voigt de = rows[k].strain - rows[k - 1].strain;
      Eigen::Matrix2d F = Eigen::Matrix2d::Identity();
      F(0, 0) += de[0], F(1, 1) += de[1], F(0, 1) += 0.5 * de[3], F(1, 0) += 0.5 * de[3];
      const Eigen::Matrix2d E2 = 0.5 * (F.transpose() * F - Eigen::Matrix2d::Identity());
      const double F33 = 1 + de[2];
      const double T = E2.trace() + 0.5 * (F33 * F33 - 1);
      const double dp = pw::mean_stress(implicit_at(rows, k)) -
                        pw::mean_stress(pw::flow_implicit_stress(rows[k - 1].state));
      plastic_volume += T - dp / m.bulk_modulus();
      shear += std::abs(de[3]);
    }
    // Every increment after the first flows on the DP surface in the deviatoric zone.
    EXPECT_TRUE(table.check_abs("DP shear: flowing increments (of 200)", flowing, 200, 0));
    EXPECT_TRUE(table.check_abs("DP shear: increments in zone 2 (of 200)", zone2, 200, 0));
    // (i) Tolerance 1e-8 relative (SPEC): the implicit state is on the surface by construction,
    // up to round-off of a few operations (~1e-15); 1e-8 leaves room for nothing else.
    EXPECT_TRUE(table.check_abs("(i) DP shear: max relative |phi1| of flowing states", worst, 0,
                                1e-8));
    // (iii) Plastic volume change per unit shear: the deviatoric flow rule (A.21) makes it zero up
    // to round-off of the strain bookkeeping (|de| ~ 2.5e-4, 1e-16 relative each): 1e-10.
    EXPECT_TRUE(table.check_abs("(iii) DP shear: plastic volumetric strain / shear strain",
                                plastic_volume / shear, 0, 1e-10));
    // Kinematics of the driver (and of the engine): sigma = F S F^T / J adds (2/3) S_xy g per
    // increment to the Cauchy pressure under simple shear, ~ 200 * (2/3) * 0.027 * 1e-3 =
    // 3.6e-3 MPa over the path; it is the stress-update convention shared with linear_elastic,
    // not a volume change of the model (reported, not asserted).
    table.note("DP shear (driver): implicit p change over the path, MPa",
               pw::mean_stress(implicit_at(rows, rows.size() - 1)) - p0);
    table.note("DP shear (driver): slot (explicit, pushed-forward) max rel |phi1|", [&] {
      double w = 0;
      for (size_t k = 2; k < rows.size(); ++k)
        if (zone_of(rows[k].state) != 0 && zone_of(rows[k - 1].state) != 0)
          w = std::max(w, std::abs(pw::phi_dp(pw::mean_stress(rows[k].stress),
                                            pw::deviatoric_norm(rows[k].stress), m)) /
                            (m.b2 + m.b1 * std::abs(pw::mean_stress(rows[k].stress))));
      return w;
    }());

    // (iii) Exactly isochoric shear at constant p: traceless step strains straight into
    // Material::update (J = 1), 200 increments of a rotating shear direction.
    StateVec s = StateVec::Zero();
    s.segment<4>(kStressOffset) = v4(p0, p0, p0, sxy0);
    s[kDensityOffset] = rho0;
    mat->initialise_state(s);
    // The first increments load elastically (their direction is orthogonal to the initial shear
    // stress); from the onset of flow every increment must stay on the surface in zone 2.
    double pmax_dev = 0, worst_iso = 0;
    int onset = -1, off_zone2 = 0;
    for (int k = 0; k < 200; ++k) {
      const double a = 0.01 * k;
      const Voigt E = v4(1e-3 * std::cos(a), -1e-3 * std::cos(a), 0, 2e-3 * std::sin(a));
      MaterialPointInput in;
      in.E = E;
      in.state_n = &s;
      in.dt = 0.005;
      in.J = 1;
      MaterialPointOutput out;
      mat->update(in, out);
      s = out.state;
      s.segment<4>(kStressOffset) = out.S;  // F = I: the push-forward is the identity
      pmax_dev = std::max(pmax_dev, std::abs(pw::mean_stress(pw::flow_implicit_stress(s)) - p0));
      if (onset < 0 && zone_of(s) != 0) onset = k;
      if (onset < 0) continue;
      worst_iso = std::max(worst_iso, surface_residual(pw::flow_implicit_stress(s), s, m));
      off_zone2 += zone_of(s) != 2;
    }
    table.note("(iii) isochoric shear: elastic increments before the onset of flow", onset);
    EXPECT_GE(onset, 0);
    EXPECT_LT(onset, 20);
    EXPECT_TRUE(table.check_abs("(iii) isochoric shear: increments after onset not in zone 2",
                                off_zone2, 0, 0));
    EXPECT_TRUE(table.check_abs("(iii) isochoric shear: max |p - p0| / |p0|", pmax_dev / std::abs(p0),
                                0, 1e-12));
    EXPECT_TRUE(table.check_abs("(i) isochoric shear: max relative |phi1|", worst_iso, 0, 1e-8));
    EXPECT_TRUE(table.check_abs("(iii) isochoric shear: eta_bar change", eta_bar_of(s) - m.eta0(),
                                0, 0));
  }

  // ============================================================ dilatant path through zone 1
  {
    const MaterialConfig cfg = powder_config(0.1);
    const auto mat = make_powder_flow(cfg);
    const pw::PowderParameters m = pw::parse_powder_parameters(cfg);
    MaterialPointCase c;
    c.title = "dilatant extension";
    c.material = cfg;
    c.legs = {leg(100, {'e', 'e', 'e', 'e'}, v4(0.02, -0.005, 0, 0))};
    const auto rows = run_material_point(*mat, c);
    write_path_csv("dilatant_path", rows, m);
    double worst = 0;
    int zone1 = 0;
    for (size_t k = 1; k < rows.size(); ++k) {
      if (zone_of(rows[k].state) == 0) continue;
      zone1 += zone_of(rows[k].state) == 1;
      worst = std::max(worst, surface_residual(implicit_at(rows, k), rows[k].state, m));
    }
    table.note("dilatant extension: increments in zone 1 (of 100)", zone1);
    EXPECT_GT(zone1, 50);
    EXPECT_TRUE(table.check_abs("(i) dilatant extension: max relative |phi1|", worst, 0, 1e-8));
  }

  // ============================================================ (i), (iv), (v): cap compaction
  {
    const MaterialConfig cfg = powder_config(10.0);
    const auto mat = make_powder_flow(cfg);
    const pw::PowderParameters m = pw::parse_powder_parameters(cfg);
    // Oedometric compaction: exx = -0.25 in 500 increments (yy, zz, xy fixed), then unloading
    // exx = +0.002 in 20 increments, then reloading exx = -0.01 in 20 increments.
    MaterialPointCase c;
    c.title = "oedometric compaction";
    c.material = cfg;
    c.legs = {leg(500, {'e', 'e', 'e', 'e'}, v4(-0.25, 0, 0, 0), 5),
              leg(20, {'e', 'e', 'e', 'e'}, v4(0.002, 0, 0, 0), 0.2),
              leg(20, {'e', 'e', 'e', 'e'}, v4(-0.01, 0, 0, 0), 0.2)};
    const auto rows = run_material_point(*mat, c);
    write_material_point_csv((validation::output_dir() / "oedometer_driver.csv").string(), *mat,
                             rows);
    write_path_csv("oedometer_path", rows, m);
    {
      std::ofstream f(validation::output_dir() / "eta_bar_vs_p.csv");
      f << "increment,leg,zone,p_impl,q_impl,eta_bar,eta,eta_bar_from_s1_law\n";
      for (size_t k = 0; k < rows.size(); ++k) {
        const MaterialPointRow& r = rows[k];
        const Voigt tau = implicit_at(rows, k);
        const double p = pw::mean_stress(tau), q = pw::deviatoric_norm(tau);
        const double s1 = std::sqrt(q * q / (m.s2 * m.s2) + 0.5 * p * p);
        f << fmt::format("{},{},{},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g}\n", r.increment, r.leg,
                         zone_of(r.state), p, q, eta_bar_of(r.state),
                         r.density / m.reference_density, m.eta_bar_of_s1(s1));
      }
    }
    double worst_surface = 0, worst_law = 0, worst_density = 0;
    int cap_rows = 0;
    bool monotone = true;
    size_t last_loading = 0;
    for (size_t k = 1; k < rows.size(); ++k) {
      const MaterialPointRow& r = rows[k];
      monotone = monotone && eta_bar_of(r.state) >= eta_bar_of(rows[k - 1].state);
      if (r.leg != 0) continue;
      last_loading = k;
      const int zone = zone_of(r.state);
      if (zone == 0) continue;
      worst_surface = std::max(worst_surface, surface_residual(implicit_at(rows, k), r.state, m));
      if (zone != 3 && zone != 4) continue;
      ++cap_rows;
      // (iv) eta_bar from the s1 law inverted at the cap state vs the stored eta_bar and vs the
      // density of the driver (monotonic compaction: eta_bar = eta = rho / rho_ref).
      const Voigt tau = implicit_at(rows, k);
      const double p = pw::mean_stress(tau), q = pw::deviatoric_norm(tau);
      const double s1 = std::sqrt(q * q / (m.s2 * m.s2) + 0.5 * p * p);
      const double eb = eta_bar_of(r.state);
      worst_law = std::max(worst_law, std::abs(m.eta_bar_of_s1(s1) - eb) / eb);
      worst_density = std::max(worst_density, std::abs(r.density / m.reference_density - eb) / eb);
    }
    const double eta_end = eta_bar_of(rows[last_loading].state);
    table.note("compaction: eta_bar at the end of loading", eta_end);
    table.note("compaction: density at the end of loading, g/cm^3",
               rows[last_loading].density / units::g_per_cm3);
    // Most increments reach the cap (the first ones approach it elastically).
    EXPECT_GT(cap_rows, 400);
    table.note("compaction: increments on the cap (zones 3-4, of 500)", cap_rows);
    EXPECT_TRUE(monotone);
    EXPECT_GT(eta_end, m.eta0() * 1.2);  // the path compacts by > 20 %
    // (i) on the cap: same round-off argument, 1e-8.
    EXPECT_TRUE(table.check_abs("(i) compaction: max relative |phi| of flowing states",
                                worst_surface, 0, 1e-8));
    // (iv) The cap size follows s1(eta_bar_{n+1}) exactly (the hardening variable is implicit
    // in the density of the step): s1^-1 of the state equals eta_bar to round-off amplified by
    // 1/s1_exponent and the sqrt: 1e-10.
    EXPECT_TRUE(table.check_abs("(iv) compaction: max rel |s1^-1(cap state) - eta_bar|",
                                worst_law, 0, 1e-10));
    // eta_bar = density / rho_ref along monotonic compaction; the driver and the model both
    // use density_n / J: round-off, 1e-12.
    EXPECT_TRUE(table.check_abs("(iv) compaction: max rel |rho/rho_ref - eta_bar|", worst_density,
                                0, 1e-12));

    // (v) Unloading (leg 1): every increment elastic, eta_bar frozen, dp = kappa tr E and
    // dq follows 2 mu dev E (the trial is inside: A.14-A.16 with lambda = 0).
    int elastic = 0;
    double worst_dp = 0, worst_dev = 0;
    for (size_t k = last_loading + 1; k < rows.size() && rows[k].leg == 1; ++k) {
      elastic += zone_of(rows[k].state) == 0;
      const Voigt de = rows[k].strain - rows[k - 1].strain;
      const double F = 1 + de[0];
      const Voigt E = v4(0.5 * (F * F - 1), 0, 0, 0);
      const Voigt t1 = implicit_at(rows, k);                      // t_{k-1} frame
      const Voigt t0 = pw::flow_implicit_stress(rows[k - 1].state);  // start of the step
      const Voigt expect = t0 + pw::isotropic_tangent(m.bulk_modulus(), m.shear_modulus()) * E;
      worst_dp = std::max(worst_dp, std::abs((pw::mean_stress(t1) - pw::mean_stress(t0)) -
                                             m.bulk_modulus() * pw::strain_trace(E)) /
                                        std::abs(pw::mean_stress(t0)));
      worst_dev = std::max(worst_dev, (t1 - expect).cwiseAbs().maxCoeff() /
                                          std::abs(pw::mean_stress(t0)));
      EXPECT_EQ(eta_bar_of(rows[k].state), eta_end);
    }
    EXPECT_TRUE(table.check_abs("(v) unloading: elastic increments (of 20)", elastic, 20, 0));
    // Elastic update from the stored implicit stress: exact up to round-off, 1e-12 of |p|.
    EXPECT_TRUE(table.check_abs("(v) unloading: max rel |dp - kappa trE|", worst_dp, 0, 1e-12));
    EXPECT_TRUE(table.check_abs("(v) unloading: max rel |tau - (tau_n + C E)|", worst_dev, 0,
                                1e-12));
    // IMPL-EX lag: the first unloading increment still uses the extrapolated multiplier in the
    // explicit part; from the second on the explicit stress is elastic too (reported).
    {
      const size_t k1 = last_loading + 1;
      table.note("(v) unloading: |p_slot - p_impl| / |p_impl| at increment 1 (IMPL-EX lag)",
                 std::abs(pw::mean_stress(rows[k1].stress) -
                          pw::mean_stress(pw::flow_implicit_stress(rows[k1].state))) /
                     std::abs(pw::mean_stress(pw::flow_implicit_stress(rows[k1].state))));
      const size_t k2 = last_loading + 5;
      table.note("(v) unloading: |p_slot - p_impl| / |p_impl| at increment 5",
                 std::abs(pw::mean_stress(rows[k2].stress) -
                          pw::mean_stress(pw::flow_implicit_stress(rows[k2].state))) /
                     std::abs(pw::mean_stress(pw::flow_implicit_stress(rows[k2].state))));
    }
    // Reloading (leg 2) comes back to the cap with the same eta_bar first (no hardening while
    // inside), then hardens again.
    int first_flow = -1;
    for (size_t k = last_loading + 21; k < rows.size(); ++k)
      if (zone_of(rows[k].state) != 0) {
        first_flow = static_cast<int>(k - last_loading - 20);
        break;
      }
    table.note("(v) reloading: first flowing increment of the reloading leg", first_flow);
    EXPECT_GT(first_flow, 1);  // elastic re-approach before flowing again
    EXPECT_GT(eta_bar_of(rows.back().state), eta_end);
  }

  // ============================================================ (ii) flow direction continuity
  {
    const MaterialConfig cfg = powder_config(10.0);
    const auto mat = make_powder_flow(cfg);
    const pw::PowderParameters m = pw::parse_powder_parameters(cfg);
    const pw::ZoneLimits z = pw::zone_limits(m.eta0(), m);
    // Deviatoric step large enough that the elastic trial 2 mu D = 0.77 MPa is outside the
    // surfaces from every starting point used (q on the surfaces <= s1 s2 = 0.081 MPa).
    const double D = 0.1;
    // Flow direction of a flowing state: the angle in the (plastic volumetric, deviatoric) plane
    // of the step's plastic strain, theta = atan2(tr d^p, ||dev d||), with tr d^p = tr d in the
    // rigid-plastic zones 1, 3, 4 (A.8) and tr d - dp/kappa in zone 2 (A.48).
    struct Sample {
      double p, theta;
      int zone;
    };
    auto sample = [&](double p0, double T) {
      const StateVec s = one_step(*mat, p0, strain_TD(T, D), rho0);
      const double p = pw::mean_stress(pw::flow_implicit_stress(s));
      const int zone = zone_of(s);
      const double Tp = zone == 2 ? T - (p - p0) / m.bulk_modulus() : T;
      return Sample{p, std::atan2(Tp, D), zone};
    };
    // Bisection on the strain-trace ratio T/D for the rigid-plastic zones: the state's p is a
    // monotone function of it (found from the model's output only, not from the formulas).
    auto at_pressure = [&](double p0, double target, double lo, double hi) {
      Sample s{};
      for (int it = 0; it < 200; ++it) {
        const double mid = 0.5 * (lo + hi);
        s = sample(p0, mid * D);
        (s.p < target ? lo : hi) = mid;
      }
      return s;
    };
    std::ofstream csv(validation::output_dir() / "flow_direction_continuity.csv");
    csv << "boundary,delta,p_minus,zone_minus,theta_minus,p_plus,zone_plus,theta_plus,jump\n";
    struct Boundary {
      const char* name;
      double p;
      int zone_minus, zone_plus;
    };
    const Boundary boundaries[] = {{"p_a (zone 2 | zone 1)", z.p_a, 2, 1},
                                   {"p_bstar (zone 3 | zone 2)", z.p_bstar, 3, 2},
                                   {"p_b (zone 4 | zone 3)", z.p_b, 4, 3}};
    const double scale = std::abs(z.p_tip);
    for (const Boundary& b : boundaries) {
      std::vector<double> jumps;
      double worst_miss = 0;
      const double deltas[] = {1e-3, 1e-4, 1e-5};
      for (double rel : deltas) {
        // Near p_a the zone-1 width is only gamma * p_apex (4e-6 MPa): offsets scale with it.
        const double delta = rel * (b.zone_plus == 1 ? z.p_apex : scale);
        Sample lo, hi;
        auto side = [&](int zone, double target) {
          if (zone == 2) return sample(target, 0.0);  // shear at p0 = target: stays at target
          if (zone == 1) return at_pressure(z.p_a, target, 0.0, 100.0);
          return at_pressure(z.p_bstar, target, -100.0, 0.0);
        };
        lo = side(b.zone_minus, b.p - delta);
        hi = side(b.zone_plus, b.p + delta);
        EXPECT_EQ(lo.zone, b.zone_minus) << b.name;
        EXPECT_EQ(hi.zone, b.zone_plus) << b.name;
        // The states must sit at the requested pressures: a discontinuous flow rule shows up as a
        // gap in the pressures reachable by flowing states (the bisection then stalls at the
        // gap). Tolerance 1e-3 delta: the bisection resolves the ratio to round-off.
        worst_miss = std::max({worst_miss, std::abs(lo.p - (b.p - delta)) / delta,
                               std::abs(hi.p - (b.p + delta)) / delta});
        const double jump = std::abs(hi.theta - lo.theta);
        jumps.push_back(jump);
        csv << fmt::format("\"{}\",{:.6g},{:.12g},{},{:.12g},{:.12g},{},{:.12g},{:.6g}\n", b.name,
                           delta, lo.p, lo.zone, lo.theta, hi.p, hi.zone, hi.theta, jump);
      }
      // A continuous, piecewise-smooth flow rule gives a jump O(delta): order 1 per decade.
      // A discontinuity would leave the jump at a finite value (order 0). Tolerance: the order
      // must exceed 0.9 (1 minus the curvature of theta(p), negligible over these offsets), and
      // the last jump must be below 1e-4 rad (the slope |dtheta/dp| * delta is ~ 1e-5 here).
      const double order = std::log10(jumps[1] / jumps[2]);
      table.note(std::string("(ii) flow-direction jump at ") + b.name + ", delta = 1e-3", jumps[0]);
      table.note(std::string("(ii) flow-direction jump at ") + b.name + ", delta = 1e-5", jumps[2]);
      EXPECT_TRUE(table.check_abs(std::string("(ii) max |p - target| / delta at ") + b.name,
                                  worst_miss, 0, 1e-3));
      EXPECT_TRUE(table.check_abs(std::string("(ii) convergence order of the jump at ") + b.name,
                                  order, 1.0, 0.1));
      EXPECT_TRUE(table.check_abs(std::string("(ii) jump at ") + b.name + " (rad), delta 1e-5",
                                  jumps[2], 0, 1e-4));
    }
  }

  const double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  table.note("run time, s", secs);
}
