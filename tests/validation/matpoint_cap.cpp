// validation.matpoint_cap: the elastoplastic cap model (SPEC §6.3) at one material point, driven
// by the material-point driver (analysis/material_point.hpp) through laboratory paths:
//  1. Oedometric (uniaxial-strain) compaction 3.4 -> 7.45 g/cm^3 with Cuadro 4.7 verbatim
//     (E = 0.1 MPa): the cap is never reached (documents a data problem, see the report).
//  2. The same compaction with the Cuadro 4.7 surfaces and hardening and the stiffness of a
//     green compact: the stress path lies on the cap, eta_bar follows the plastic density and
//     the s1 law; the path converges at first order to an independent reference (RK4
//     integration of the continuum rate equations, no return mapping).
//  3. Elastic unloading from the compacted state (identical to a linear-elastic material).
//  4. Triaxial compression at constant confinement to the Drucker-Prager line: analytic limit
//     stress, isochoric plastic flow, no hardening.
//  5. Stress-controlled legs (oedometric and hydrostatic): the driver's global Newton with the
//     consistent tangent; iterations reported, plus the residual history of a Newton solve.
#include "validation_support.hpp"

#include "pfem/analysis/material_point.hpp"
#include "pfem/material/material.hpp"
#include "pfem/material/powder_surfaces.hpp"

#include <Eigen/LU>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <vector>

namespace {

using namespace pfem;
using nlohmann::json;
using validation::ResultTable;

constexpr int kEtaBar = kInternalOffset + 0, kEtaP = kInternalOffset + 1,
              kZone = kInternalOffset + 4, kS1 = kInternalOffset + 5;
constexpr int kElastic = 0, kDP = 1, kCap = 3;

constexpr double kRho0 = 3.4, kRhoEnd = 7.45;  // g/cm^3, SPEC §6.4 / §A.4.2
// Stiffness of the compact used where the cap must be reached (Cuadro 4.7's E = 0.1 MPa is the
// flow model's regularisation and cannot carry the pressures, test 1): a green iron compact.
constexpr double kECompact = 20000;  // MPa

json material_json(double E) {
  // Cuadro 4.7 (SPEC §6.2): b1 = 2.2, b2 = 1e-5 MPa, s1 = 0.0075 (eta_bar rho_ref)^5.2, s2 = 1,
  // gamma = 0.9, nu = 0.3; rho_ref = 7.85 g/cm^3 (full density of the iron powder: not given by
  // the monograph; s1 depends on eta_bar rho_ref = the density itself, so only eta <= 1 uses it).
  return {{"type", "powder_cap"}, {"E", E}, {"nu", 0.3}, {"density", kRho0},
          {"reference_density", 7.85}, {"b1", 2.2}, {"b2", 1e-5}, {"s1_coefficient", 0.0075},
          {"s1_exponent", 5.2}, {"s2", 1.0}, {"gamma", 0.9}};
}

MaterialPointLeg strain_leg(int n, const Voigt& total, const std::string& name) {
  MaterialPointLeg leg;
  leg.name = name;
  leg.increments = n;
  leg.value = total;
  return leg;
}

// Oedometric axial step d per increment (F = diag(1, 1 + d, 1), J = 1 + d) so that N steps take
// the density from rho_a to rho_b exactly.
double oedometric_step(double rho_a, double rho_b, int n) {
  return std::pow(rho_a / rho_b, 1.0 / n) - 1;
}

double cap_utilisation(const MaterialPointRow& r, const powder::PowderParameters& m) {
  return std::sqrt(r.q * r.q + 0.5 * m.s2 * m.s2 * r.p * r.p) / (m.s2 * r.state[kS1]);
}

// ------------------------------------------------------------------ continuum reference
// Oedometric compaction as a rate problem in the compaction c = -ln(stretch_y) (D = diag(0,-1,0)
// per unit c): Truesdell-type objective rate (what the step-wise S = sigma_n + C:(E - E^p) with
// sigma = F S F^T / J integrates), associated cap flow n = 2 dev sigma + (s2^2/3) p 1,
// consistency with s1(eta_p), d ln eta_p = -lambda tr n, d ln rho = -tr D. RK4 on a fine grid.
struct OdeState {
  double sr = 0, sa = 0, ln_eta_p = 0;  // radial (= hoop) and axial Cauchy stress, MPa
};
struct OdeSample {
  double c, sr, sa, eta_p;
};

std::vector<OdeSample> oedometric_reference(const powder::PowderParameters& m, double c_end,
                                            int steps) {
  const double K = m.bulk_modulus(), G = m.shear_modulus(), lam = K - 2 * G / 3;
  const double s2 = m.s2, mexp = m.s1_exponent;
  auto rate = [&](const OdeState& y) {
    const std::array<double, 3> sig = {y.sr, y.sa, y.sr};
    const double p = (2 * y.sr + y.sa) / 3;
    std::array<double, 3> n{};
    for (int i = 0; i < 3; ++i) n[i] = 2 * (sig[i] - p) + s2 * s2 / 3 * p;
    const std::array<double, 3> D = {0, -1, 0};
    // Elastic predictor rate C:D + L sigma + sigma L - tr(L) sigma (L = D, no spin).
    std::array<double, 3> rate_e{};
    for (int i = 0; i < 3; ++i) rate_e[i] = lam * (-1) + 2 * G * D[i] + 2 * D[i] * sig[i] + sig[i];
    const double eta_p = std::exp(y.ln_eta_p);
    const double s1 = m.s1(eta_p);
    const double q2 = [&] {
      double a = 0;
      for (int i = 0; i < 3; ++i) a += (sig[i] - p) * (sig[i] - p);
      return a;
    }();
    const double phi = std::sqrt(q2 + 0.5 * s2 * s2 * p * p) / (s2 * s1) - 1;
    double n_rate = 0;
    for (int i = 0; i < 3; ++i) n_rate += n[i] * rate_e[i];
    double lambda = 0;
    if (phi >= -1e-12 && n_rate > 0) {
      double trn = n[0] + n[1] + n[2];
      std::array<double, 3> Cn{};
      for (int i = 0; i < 3; ++i) Cn[i] = lam * trn + 2 * G * n[i];
      double nCn = 0;
      for (int i = 0; i < 3; ++i) nCn += n[i] * Cn[i];
      lambda = n_rate / (nCn - 2 * mexp * s1 * s1 * std::pow(s2, 4) * p);
      for (int i = 0; i < 3; ++i) rate_e[i] -= lambda * Cn[i];
    }
    OdeState d;
    d.sr = rate_e[0];
    d.sa = rate_e[1];
    d.ln_eta_p = -lambda * s2 * s2 * p;
    return d;
  };
  auto axpy = [](const OdeState& y, double h, const OdeState& k) {
    return OdeState{y.sr + h * k.sr, y.sa + h * k.sa, y.ln_eta_p + h * k.ln_eta_p};
  };
  std::vector<OdeSample> out;
  OdeState y;
  y.ln_eta_p = std::log(m.eta0());
  const double h = c_end / steps;
  out.push_back({0, y.sr, y.sa, std::exp(y.ln_eta_p)});
  for (int k = 0; k < steps; ++k) {
    const OdeState k1 = rate(y), k2 = rate(axpy(y, h / 2, k1)), k3 = rate(axpy(y, h / 2, k2)),
                   k4 = rate(axpy(y, h, k3));
    y.sr += h / 6 * (k1.sr + 2 * k2.sr + 2 * k3.sr + k4.sr);
    y.sa += h / 6 * (k1.sa + 2 * k2.sa + 2 * k3.sa + k4.sa);
    y.ln_eta_p += h / 6 * (k1.ln_eta_p + 2 * k2.ln_eta_p + 2 * k3.ln_eta_p + k4.ln_eta_p);
    out.push_back({(k + 1) * h, y.sr, y.sa, std::exp(y.ln_eta_p)});
  }
  return out;
}

OdeSample interpolate(const std::vector<OdeSample>& ref, double c) {
  const double h = ref[1].c - ref[0].c;
  const size_t i = std::min(ref.size() - 2, static_cast<size_t>(std::max(0.0, c / h)));
  const double t = (c - ref[i].c) / h;
  const OdeSample& a = ref[i];
  const OdeSample& b = ref[i + 1];
  return {c, a.sr + t * (b.sr - a.sr), a.sa + t * (b.sa - a.sa), a.eta_p + t * (b.eta_p - a.eta_p)};
}

struct OedometerErrors {
  double axial = 0, radial = 0, eta = 0;  // max |model - ref| / |ref at the end|
  double axial_end = 0, radial_end = 0, eta_end = 0;  // relative at 7.45 g/cm^3
};

OedometerErrors compare(const std::vector<MaterialPointRow>& rows, const std::vector<OdeSample>& ref) {
  OedometerErrors e;
  const OdeSample last = ref.back();
  for (const MaterialPointRow& r : rows) {
    const double c = std::log(r.density / (kRho0 * units::g_per_cm3));
    const OdeSample s = interpolate(ref, c);
    e.axial = std::max(e.axial, std::abs(r.stress[1] - s.sa) / std::abs(last.sa));
    e.radial = std::max(e.radial, std::abs(r.stress[0] - s.sr) / std::abs(last.sr));
    e.eta = std::max(e.eta, std::abs(r.state[kEtaBar] - s.eta_p) / last.eta_p);
  }
  const MaterialPointRow& r = rows.back();
  const OdeSample s = interpolate(ref, std::log(r.density / (kRho0 * units::g_per_cm3)));
  e.axial_end = std::abs(r.stress[1] / s.sa - 1);
  e.radial_end = std::abs(r.stress[0] / s.sr - 1);
  e.eta_end = std::abs(r.state[kEtaBar] / s.eta_p - 1);
  return e;
}

// ------------------------------------------------------------------ tests

TEST(Validation, matpoint_cap) {
  ResultTable table;
  const auto out = validation::output_dir();

  // 1. Cuadro 4.7 verbatim: E = 0.1 MPa. -----------------------------------------------------
  {
    MaterialPointCase c;
    c.title = "oedometer, Cuadro 4.7 verbatim";
    c.material = parse_material_config(material_json(0.1), "material");
    const int n = 400;
    c.legs.push_back(strain_leg(n, Voigt(0, n * oedometric_step(kRho0, kRhoEnd, n), 0, 0), "compaction"));
    const auto mat = make_material(c.material);
    const auto prm = powder::parse_powder_parameters(c.material);
    const auto rows = run_material_point(*mat, c);
    write_material_point_csv((out / "oedometer_E0.1.csv").string(), *mat, rows);
    double max_util = 0;
    int plastic = 0;
    for (const auto& r : rows) {
      max_util = std::max(max_util, cap_utilisation(r, prm));
      plastic += r.state[kZone] != kElastic;
    }
    // Elastic bound: |p| <= K |ln(rho/rho0)| up to the objective-rate terms (order p ln J).
    table.note("E=0.1: final axial stress (MPa)", rows.back().stress[1]);
    table.note("E=0.1: initial cap tip pressure -sqrt2 s1(3.4) (MPa)", -std::sqrt(2.0) * prm.s1(prm.eta0()));
    table.note("E=0.1: max cap utilisation sqrt(q^2+p^2/2)/s1", max_util);
    EXPECT_TRUE(table.check_abs("E=0.1: plastic increments in 3.4->7.45 compaction", plastic, 0, 0));
    EXPECT_TRUE(table.check_abs("E=0.1: final density (g/cm3)", rows.back().density / units::g_per_cm3,
                                kRhoEnd, 1e-10));  // exact kinematics: product of the J's
  }

  // 2. Compaction on the cap with the stiffness of a compact. ------------------------------
  const MaterialConfig cfg = parse_material_config(material_json(kECompact), "material");
  const auto mat = make_material(cfg);
  const auto prm = powder::parse_powder_parameters(cfg);
  const double c_end = std::log(kRhoEnd / kRho0);
  // RK4 with 2e5 steps: its own error (O(h^4) away from the elastic-plastic switch, O(h) once
  // at the switch, h = 4e-6) is far below the first-order error of the increments checked.
  const auto ref = oedometric_reference(prm, c_end, 200000);
  {
    std::ofstream f(out / "oedometer_reference.csv");
    f << "density_gcc,sxx,syy,eta_p\n";
    for (size_t i = 0; i < ref.size(); i += 500)
      f << fmt::format("{:.10g},{:.10g},{:.10g},{:.10g}\n", kRho0 * std::exp(ref[i].c), ref[i].sr,
                       ref[i].sa, ref[i].eta_p);
  }
  std::vector<MaterialPointRow> fine;
  double d_fine = 0;
  std::array<OedometerErrors, 2> err;
  const std::array<int, 2> ns = {200, 800};
  for (int pass = 0; pass < 2; ++pass) {
    MaterialPointCase c;
    c.title = "oedometer";
    c.material = cfg;
    const int n = ns[pass];
    const double d = oedometric_step(kRho0, kRhoEnd, n);
    c.legs.push_back(strain_leg(n, Voigt(0, n * d, 0, 0), "compaction"));
    const auto rows = run_material_point(*mat, c);
    write_material_point_csv((out / fmt::format("oedometer_N{}.csv", n)).string(), *mat, rows);
    err[pass] = compare(rows, ref);
    if (pass == 1) fine = rows, d_fine = d;
  }
  {
    const double d = std::abs(d_fine);
    // (a) On the cap: every increment after the first plastic one is in the cap zone, and the
    // Cauchy stress is on the cap of its own eta_bar up to the push-forward of the step
    // (sigma_yy = (1+d) S_yy, sigma_xx = S_xx / (1+d): relative change <= |d|/(1-|d|); bound
    // 1.5 |d|). S itself is on the cap to 1e-10 (unit test).
    int first_plastic = -1, non_cap = 0;
    double max_dev = 0, max_law = 0;
    for (size_t i = 1; i < fine.size(); ++i) {
      const auto& r = fine[i];
      if (r.state[kZone] != kElastic && first_plastic < 0) first_plastic = static_cast<int>(i);
      if (first_plastic < 0) continue;
      non_cap += r.state[kZone] != kCap;
      max_dev = std::max(max_dev, std::abs(cap_utilisation(r, prm) - 1));
      max_law = std::max(max_law, std::abs(r.state[kS1] / prm.s1(r.state[kEtaBar]) - 1));
    }
    table.note("N=800: first plastic increment", first_plastic);
    EXPECT_TRUE(table.check_abs("N=800: increments off the cap after first yield", non_cap, 0, 0));
    EXPECT_TRUE(table.check_abs("N=800: max |sqrt(q^2+p^2/2)/s1(eta_bar) - 1| (Cauchy)", max_dev, 0, 1.5 * d));
    // s1 slot = the s1 law of the eta_bar slot (round-off).
    EXPECT_TRUE(table.check_abs("N=800: max |s1 / (0.0075 (eta_bar rho_ref)^5.2) - 1|", max_law, 0, 1e-12));
    // (b) eta_bar = the plastic density: kinematic density times the elastic volume ratio. The
    // plastic density is below the kinematic one by the elastic compression ~ |p|/K.
    const auto& last = fine.back();
    table.note("N=800: final eta_bar * rho_ref (g/cm3)", last.state[kEtaBar] * 7.85);
    table.note("N=800: final axial stress (MPa)", last.stress[1]);
    table.note("N=800: final radial stress (MPa)", last.stress[0]);
    table.note("N=800: final radial/axial stress ratio (rigid-elastic limit 5/8)", last.stress[0] / last.stress[1]);
    EXPECT_TRUE(table.check_rel("N=800: final kinematic density (g/cm3)", last.density / units::g_per_cm3, kRhoEnd, 1e-12));
    // (c) Convergence to the continuum reference: backward Euler is first order in the step
    // (|d| ~ 1e-3 at N = 800); with s1 ~ eta^5.2 an error delta in eta_bar gives 5.2 delta in
    // the stress, so the a-priori bound is 2 * 5.2 |d| for the stresses and 2 |d| for eta_bar.
    for (int pass = 0; pass < 2; ++pass) {
      table.note(fmt::format("N={}: max axial stress error / |ref end|", ns[pass]), err[pass].axial);
      table.note(fmt::format("N={}: max radial stress error / |ref end|", ns[pass]), err[pass].radial);
      table.note(fmt::format("N={}: max eta_bar error / ref end", ns[pass]), err[pass].eta);
    }
    EXPECT_TRUE(table.check_abs("N=800: axial stress rel. error at 7.45 vs RK4 reference", err[1].axial_end, 0, 2 * 5.2 * d));
    EXPECT_TRUE(table.check_abs("N=800: radial stress rel. error at 7.45 vs RK4 reference", err[1].radial_end, 0, 2 * 5.2 * d));
    EXPECT_TRUE(table.check_abs("N=800: eta_bar rel. error at 7.45 vs RK4 reference", err[1].eta_end, 0, 2 * d));
    // Observed order from N = 200 to 800 (4x smaller steps): first order expected; >= 0.8.
    const double order_a = std::log(err[0].axial / err[1].axial) / std::log(4.0);
    const double order_e = std::log(err[0].eta / err[1].eta) / std::log(4.0);
    EXPECT_TRUE(table.check_abs("observed order, axial stress (N 200 -> 800)", order_a, 1.0, 0.2));
    EXPECT_TRUE(table.check_abs("observed order, eta_bar (N 200 -> 800)", order_e, 1.0, 0.2));
  }

  // 3. Elastic unloading from the compacted state. ------------------------------------------
  {
    MaterialPointCase c;
    c.material = cfg;
    const int n = 200;
    const double d = oedometric_step(kRho0, kRhoEnd, n);
    c.legs.push_back(strain_leg(n, Voigt(0, n * d, 0, 0), "compaction"));
    c.legs.push_back(strain_leg(50, Voigt(0, 0.01, 0, 0), "unloading"));
    const auto rows = run_material_point(*mat, c);
    write_material_point_csv((out / "oedometer_unloading.csv").string(), *mat, rows);
    // The same unloading leg for a linear-elastic material from the same stress and density.
    MaterialPointCase e;
    e.material = parse_material_config(
        json{{"type", "linear_elastic"}, {"E", kECompact}, {"nu", 0.3}, {"density", kRho0}}, "elastic");
    e.initial_stress = rows[n].stress;
    e.initial_density = rows[n].density;
    e.legs.push_back(c.legs[1]);
    const auto le = make_material(e.material);
    const auto erows = run_material_point(*le, e);
    double max_diff = 0, scale = rows[n].stress.cwiseAbs().maxCoeff();
    int plastic = 0;
    bool eta_const = true;
    for (int k = 1; k <= 50; ++k) {
      max_diff = std::max(max_diff, (rows[n + k].stress - erows[k].stress).cwiseAbs().maxCoeff() / scale);
      plastic += rows[n + k].state[kZone] != kElastic;
      eta_const = eta_const && rows[n + k].state[kEtaBar] == rows[n].state[kEtaBar];
    }
    table.note("unloading: axial stress before (MPa)", rows[n].stress[1]);
    table.note("unloading: axial stress after 1% extension (MPa)", rows.back().stress[1]);
    EXPECT_TRUE(table.check_abs("unloading: plastic increments", plastic, 0, 0));
    // Both are S = sigma_n + C:E pushed forward identically: equal up to round-off.
    EXPECT_TRUE(table.check_abs("unloading: max |sigma_cap - sigma_elastic| / |sigma|", max_diff, 0, 1e-12));
    EXPECT_TRUE(table.check_abs("unloading: eta_bar unchanged (1 = yes)", eta_const, 1, 0));
  }

  // 4. Triaxial compression at constant confinement to the DP line. -------------------------
  {
    const double conf = -0.1;  // MPa, radial (xx, zz) stress, held by stress control
    MaterialPointCase c;
    c.material = cfg;
    c.initial_stress = Voigt(conf, conf, conf, 0);
    MaterialPointLeg leg;
    leg.name = "triaxial";
    leg.increments = 100;
    leg.control = {{'s', 'e', 's', 'e'}};
    leg.value = Voigt(conf, -1e-3, conf, 0);
    c.legs.push_back(leg);
    const auto rows = run_material_point(*mat, c);
    write_material_point_csv((out / "triaxial.csv").string(), *mat, rows);
    // DP limit on this path: sigma_a = conf + t, q = sqrt(2/3)|t|, p = conf + t/3,
    // q + b1 p - b2 = 0  =>  t = (b2 - b1 conf) / (b1/3 - sqrt(2/3)).
    const double t = (prm.b2 - prm.b1 * conf) / (prm.b1 / 3 - std::sqrt(2.0 / 3));
    const double sa_ref = conf + t;
    int first_dp = -1, max_it = 0;
    double max_dev = 0;
    for (size_t i = 1; i < rows.size(); ++i) {
      max_it = std::max(max_it, rows[i].iterations);
      if (rows[i].state[kZone] == kDP && first_dp < 0) first_dp = static_cast<int>(i);
    }
    ASSERT_GT(first_dp, 0) << "the DP line was not reached";
    int non_dp = 0;
    for (size_t i = first_dp; i < rows.size(); ++i) {
      non_dp += rows[i].state[kZone] != kDP;
      max_dev = std::max(max_dev, std::abs(powder::phi_dp(rows[i].p, rows[i].q, prm)) /
                                      (prm.b2 + rows[i].q + prm.b1 * std::abs(rows[i].p)));
    }
    const double d = 1e-5;  // axial step
    table.note("triaxial: first DP increment", first_dp);
    EXPECT_TRUE(table.check_abs("triaxial: increments off DP after first yield", non_dp, 0, 0));
    // The push-forward of the step (F = diag(1 + dx, 1 + d, 1 + dx), dx = -d/2 + O(d^2) on the
    // isochoric plateau) maps S to sigma_yy = (1 + 2d) S_yy and sigma_xx = (1 - d) S_xx: the
    // Cauchy stress is off the line by O(|d|); bound 3|d| for the scaled phi1.
    EXPECT_TRUE(table.check_abs("triaxial: max |phi1| / (b2 + q + b1|p|) on DP (Cauchy)", max_dev, 0, 3 * d));
    // Limit axial stress. S is on the DP line with the confinement S_xx = (1 + d) sigma_xx, and
    // sigma_yy = (1 + 2d) S_yy: to first order sigma_a = sa_ref (1 + 3d) (the S_xx shift enters
    // through the DP slope: dS_a = d conf (1 + b1 / (sqrt(2/3) - b1/3)) = d sa_ref). Checked
    // against that to 0.1|d| (second-order terms ~d^2); the continuum limit d -> 0 is sa_ref.
    const double ds = -d;  // signed axial step (compression)
    table.note("triaxial: limit axial stress, analytic continuum value (MPa)", sa_ref);
    table.note("triaxial: |sigma_a / sa_ref - 1| (push-forward, O(d))", std::abs(rows.back().stress[1] / sa_ref - 1));
    EXPECT_TRUE(table.check_rel("triaxial: limit axial stress vs sa_ref (1 + 3d) (MPa)", rows.back().stress[1],
                                sa_ref * (1 + 3 * ds), 0.1 * d));
    // Deviatoric DP flow (A.21): no plastic volume change, no hardening. At constant Cauchy
    // stress the only volume changes per step are the elastic one caused by the push-forward
    // shift p(sigma_n) - p(S_n) ~ 2|d| |sigma_a - sigma_r| / 3 (divided by K) and the
    // second-order difference between tr E and ln J (~d^2); bound twice their sum over the plateau.
    const double plateau = static_cast<double>(rows.size() - first_dp);
    const double rho_tol = 2 * plateau * (2 * d * std::abs(t) / (3 * prm.bulk_modulus()) + d * d);
    const double rho_rel = rows.back().density / rows[first_dp].density - 1;
    EXPECT_TRUE(table.check_abs("triaxial: density change on the DP plateau", rho_rel, 0, rho_tol));
    EXPECT_TRUE(table.check_abs("triaxial: eta_bar change", rows.back().state[kEtaBar] - rows[0].state[kEtaBar], 0, 0));
    table.note("triaxial: max global Newton iterations (2 stress-controlled comps)", max_it);
    EXPECT_LE(max_it, 6);
  }

  // 5. Stress-controlled compaction legs: the global Newton with the consistent tangent. ----
  {
    // Strain-controlled compaction to 6 g/cm^3, then the axial stress is raised by 50 % under
    // stress control (lateral strains zero), then a hydrostatic stress-controlled leg.
    MaterialPointCase c;
    c.material = cfg;
    const int n = 300;
    c.legs.push_back(strain_leg(n, Voigt(0, n * oedometric_step(kRho0, 6.0, n), 0, 0), "to 6"));
    const auto pre = run_material_point(*mat, c);
    const double sa = pre.back().stress[1];
    MaterialPointLeg leg;
    leg.name = "stress-controlled oedometer";
    leg.increments = 20;
    leg.control = {{'e', 's', 'e', 'e'}};
    leg.value = Voigt(0, 1.5 * sa, 0, 0);
    c.legs.push_back(leg);
    const auto rows = run_material_point(*mat, c);
    write_material_point_csv((out / "oedometer_stress_controlled.csv").string(), *mat, rows);
    int max_it = 0, sum_it = 0, cap_rows = 0;
    for (size_t i = n + 1; i < rows.size(); ++i) {
      max_it = std::max(max_it, rows[i].iterations);
      sum_it += rows[i].iterations;
      cap_rows += rows[i].state[kZone] == kCap;
    }
    table.note("stress-controlled oedometer: max Newton iterations per increment", max_it);
    table.note("stress-controlled oedometer: mean Newton iterations", sum_it / 20.0);
    EXPECT_TRUE(table.check_abs("stress-controlled oedometer: increments on the cap", cap_rows, 20, 0));
    EXPECT_TRUE(table.check_rel("stress-controlled oedometer: final axial stress (MPa)", rows.back().stress[1], 1.5 * sa, 1e-9));
    // Quadratic convergence to 1e-10 from the previous increment's strain: a handful of
    // iterations; a tangent that is not the derivative would need many more (or the driver's
    // differenced fallback).
    EXPECT_LE(max_it, 5);

    // Hydrostatic, all three normal components stress-controlled (cap tip, q = 0).
    MaterialPointCase h;
    h.material = cfg;
    h.initial_stress = Voigt(-1, -1, -1, 0);
    MaterialPointLeg hl;
    hl.name = "hydrostatic";
    hl.increments = 40;
    hl.control = {{'s', 's', 's', 'e'}};
    hl.value = Voigt(-100, -100, -100, 0);
    h.legs.push_back(hl);
    const auto hrows = run_material_point(*mat, h);
    write_material_point_csv((out / "hydrostatic_stress_controlled.csv").string(), *mat, hrows);
    int hmax = 0;
    for (size_t i = 1; i < hrows.size(); ++i) hmax = std::max(hmax, hrows[i].iterations);
    table.note("hydrostatic: max Newton iterations (3 stress-controlled comps)", hmax);
    EXPECT_LE(hmax, 5);
    // On the cap tip: p(S) = -sqrt(2) s1(eta_bar); the isotropic push-forward F = (1 + d) I
    // gives sigma = S / (1 + d), so the Cauchy p is off by |d| / (1 - |d|); bound 1.5 |d|.
    const auto& hl_last = hrows.back();
    const double dh = std::cbrt(hrows[hrows.size() - 2].density / hl_last.density) - 1;
    EXPECT_TRUE(table.check_rel("hydrostatic: final p vs cap tip -sqrt2 s1(eta_bar)", hl_last.p,
                                -std::sqrt(2.0) * prm.s1(hl_last.state[kEtaBar]), 1.5 * std::abs(dh)));

    // Residual history of one global Newton solve (no push-forward: the S-level problem
    // S_yy(E_yy) = target with zero lateral strain), from the compacted state at 6 g/cm^3.
    const StateVec sn = pre.back().state;
    const double target = 1.05 * sn[1];
    double eyy = 0;
    std::vector<double> res;
    for (int it = 0; it < 10; ++it) {
      MaterialPointInput in;
      in.E = Voigt(0, eyy, 0, 0);
      in.state_n = &sn;
      in.J = std::sqrt(1 + 2 * eyy);
      MaterialPointOutput o;
      mat->update(in, o);
      const double r = o.S[1] - target;
      res.push_back(std::abs(r) / std::abs(target));
      if (res.back() < 1e-14) break;
      eyy -= r / o.tangent(1, 1);
    }
    std::string hist;
    for (double r : res) hist += fmt::format(" {:.2e}", r);
    fmt::print("global Newton residuals (|S_yy - target| / |target|):{}\n", hist);
    table.note("S-level oedometric Newton: iterations to 1e-14", static_cast<double>(res.size() - 1));
    // Quadratic: once below 1e-3, each residual is at most 10 x the square of the previous one.
    bool quadratic = true;
    for (size_t k = 0; k + 1 < res.size(); ++k)
      if (res[k] < 1e-3 && res[k + 1] > 1e-14) quadratic = quadratic && res[k + 1] <= 10 * res[k] * res[k];
    EXPECT_TRUE(table.check_abs("S-level oedometric Newton quadratic (1 = yes)", quadratic, 1, 0));
    EXPECT_LT(res.back(), 1e-14);
  }
}

}  // namespace
