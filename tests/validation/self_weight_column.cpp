// Column under its own weight, plane strain, on a frictionless base.
//
// W x H column, gravity g downward, bottom on rollers (u_y = 0; one particle also u_x = 0 to
// remove the rigid sliding), sides and top free. Continuum solution (uniaxial stress):
//   sigma_yy = -rho g (H - y),  sigma_xx = sigma_xy = 0,  sigma_zz = nu sigma_yy (plane strain).
// It satisfies equilibrium and the free-side/free-top conditions exactly. Compatibility needs
// u_y = nu (1 + nu) rho g (x - x_c)^2 / (2E) + f(y), i.e. a slightly curved base, which the flat
// roller base forbids when nu != 0. The base then carries a self-equilibrated correction that
// decays over a distance ~W from the base (Saint-Venant) and peaks at the base corners (measured
// ~1.3 % of rho g H there). So two cases are run:
//  - nu = 0:   the uniaxial state is the exact solution everywhere, base included;
//  - nu = 0.3: the uniaxial state holds above y = W = 0.1 H; it also checks sigma_zz = nu sigma_yy.
// Discretisation: a constant-strain triangle carries one stress for a field that varies by
// rho g h across it, so the element (Gauss) stress error is first order, bounded by ~rho g h
// (measured: about rho g h / 3, alternating between the two triangles of a lattice cell, with a
// Poisson-coupled sigma_xx of the same size). Relative to the local value rho g (H - y) that is
// h / (H - y): it cannot be 1 % near the top, where the value tends to 0. Hence:
//  - whole column (nu = 0) or y >= W (nu = 0.3): errors relative to rho g H; the bound
//    rho g h / (rho g H) = h/H = 0.5 % is inside 1 %;
//  - local relative error only in the "mid-height" band W <= y <= H/2: H - y >= H/2, so the
//    bound rho g h / (rho g H/2) = 2 h/H = 1 % holds.
// Interior particles average the triangles around them, which cancels the alternating part
// (second order); they are checked locally in the same band.
// Total vertical reaction = weight, to 1e-10 relative.
// Units: rho [tonne/mm^3] * g [mm/s^2] = N/mm^3, so rho g (H - y) is in MPa.
#include "validation_support.hpp"

#include "pfem/model/model.hpp"

#include <chrono>
#include <cmath>
#include <fstream>

namespace {

using pfem::Vec2;
using nlohmann::json;

constexpr double kW = 10.0, kH = 100.0, kSpacing = 0.5;  // mm
constexpr double kE = 210000.0;
constexpr double kRhoGcm3 = 7.85, kG = 9810.0;
constexpr double kRho = kRhoGcm3 * pfem::units::g_per_cm3;  // tonne/mm^3

void run_column(double nu, pfem::validation::ResultTable& table) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string tag = fmt::format("nu={:g}: ", nu);
  const json j = {
      {"title", "self-weight column"},
      {"analysis", {{"type", "plane_strain"}, {"thickness", 1.0}}},
      {"gravity", {0.0, -kG}},
      {"time", {{"scheme", "quasi_static"}, {"dt", 1.0}, {"end_time", 1.0}}},
      // The reaction is compared with the weight to 1e-10, which needs the residual criterion at
      // 1e-12 (the free-dof residual is what unbalances the reactions). The correction criterion
      // keeps its default (1e-8, with rel. residual <= 1e-6) so that a run limited by round-off
      // still converges and the balance check below reports the floor instead of aborting.
      {"newton", {{"residual_tolerance", 1e-12}, {"displacement_tolerance", 1e-8}}},
      {"remeshing", {{"every", 0}}},
      {"materials", {{"steel", {{"E", kE}, {"nu", nu}, {"density", kRhoGcm3}}}}},
      {"bodies",
       {{{"name", "column"},
         {"material", "steel"},
         {"geometry",
          {{"rectangle", {0.0, 0.0, kW, kH}}, {"spacing", kSpacing}, {"fill", "regular"}}}}}},
      {"boundary_conditions",
       {{{"select", {{"segment", {0.0, 0.0, kW, 0.0}}}}, {"type", "fixed"}, {"components", {"y"}}},
        {{"select", {{"nearest", {0.5 * kW, 0.0}}}}, {"type", "fixed"}, {"components", {"x"}}}}},
      {"output", {{"vtu", false}, {"progress", false}}}};
  const pfem::CaseConfig cfg = pfem::validation::case_from_json(j);
  pfem::Simulation sim(cfg, pfem::build_model(cfg));
  const pfem::StepReport rep = sim.advance(1.0);
  ASSERT_TRUE(rep.converged) << rep.message;
  const auto& P = sim.model().particles;
  const double rho_g = kRho * kG;    // N/mm^3
  const double s_base = rho_g * kH;  // MPa, |sigma_yy| at the base
  table.note(tag + "rho g H [MPa]", s_base);
  table.note(tag + "particles", double(P.size()));
  table.note(tag + "Newton iterations", rep.iterations);
  table.note(tag + "final relative residual", rep.residual);

  // Total vertical reaction = weight rho g W H t. The unbalance is the free-dof Newton residual
  // (1e-12 relative) plus summation round-off: 1e-10 relative. The mass is the density times the
  // lumped area of the t = 0 mesh, exact for the rectangle up to round-off.
  const double weight = rho_g * kW * kH * cfg.thickness;
  const auto& R = sim.reactions();
  table.note(tag + "(total vertical reaction - weight) / weight",
             (R.at(0).y() + R.at(1).y() - weight) / weight);
  EXPECT_TRUE(table.check_rel(tag + "total vertical reaction [N]", R.at(0).y() + R.at(1).y(),
                              weight, 1e-10));
  EXPECT_TRUE(table.check_rel(tag + "sum of particle masses * g [N]", sim.energies().mass * kG,
                              weight, 1e-10));
  // No horizontal load: the single x-constraint must carry nothing (relative to the weight).
  EXPECT_TRUE(table.check_abs(tag + "horizontal reaction / weight",
                              (R.at(0).x() + R.at(1).x()) / weight, 0.0, 1e-10));

  // Where the uniaxial state is the reference: everywhere for nu = 0, above one width otherwise.
  const double y_valid = nu == 0.0 ? 0.0 : kW;
  const double band_lo = kW, band_hi = 0.5 * kH;  // "mid-height" band for local errors

  const auto& tri = sim.triangles();
  double g_band = 0, g_xx = 0, g_zz = 0, g_xy = 0, g_all = 0;
  std::ofstream gcsv(pfem::validation::output_dir() / fmt::format("gauss_syy_vs_y_nu{:g}.csv", nu));
  gcsv << "xc,yc,syy,syy_exact,sxx,szz,sxy\n";
  for (std::size_t e = 0; e < tri.size(); ++e) {
    const Vec2 c = (P.x0[tri[e][0]] + P.x0[tri[e][1]] + P.x0[tri[e][2]]) / 3.0;
    const pfem::Voigt s = pfem::stress_of(sim.gauss_state()[e]);
    const double ref = -rho_g * (kH - c.y());
    gcsv << fmt::format("{:.6g},{:.6g},{:.8e},{:.8e},{:.4e},{:.8e},{:.4e}\n", c.x(), c.y(), s[1],
                        ref, s[0], s[2], s[3]);
    if (c.y() < y_valid) continue;
    g_all = std::max(g_all, std::abs(s[1] - ref) / s_base);
    // sigma_zz = nu (sigma_xx + sigma_yy) pointwise (plane strain), so its error is nu times the
    // in-plane errors; sigma_xx and sigma_xy vanish in the continuum: all relative to rho g H.
    g_xx = std::max(g_xx, std::abs(s[0]) / s_base);
    g_xy = std::max(g_xy, std::abs(s[3]) / s_base);
    g_zz = std::max(g_zz, std::abs(s[2] - nu * ref) / s_base);
    if (c.y() >= band_lo && c.y() <= band_hi)
      g_band = std::max(g_band, std::abs(s[1] - ref) / std::abs(ref));
  }
  const std::string where = nu == 0.0 ? "whole column" : "y>=W";
  EXPECT_TRUE(table.check_abs(tag + "Gauss: max |syy - ref| / (rho g H), " + where, g_all, 0.0, 0.01));
  EXPECT_TRUE(table.check_abs(tag + "Gauss: max |syy - ref| / |ref|, W<=y<=H/2", g_band, 0.0, 0.01));
  EXPECT_TRUE(table.check_abs(tag + "Gauss: max |sxx| / (rho g H), " + where, g_xx, 0.0, 0.01));
  EXPECT_TRUE(table.check_abs(tag + "Gauss: max |sxy| / (rho g H), " + where, g_xy, 0.0, 0.01));
  EXPECT_TRUE(table.check_abs(tag + "Gauss: max |szz - nu ref| / (rho g H), " + where, g_zz, 0.0, 0.01));

  // Particles (smoothed Gauss values: the lumped average of the elements around a particle).
  double n_band = 0, n_all = 0;
  std::ofstream ncsv(pfem::validation::output_dir() / fmt::format("syy_vs_y_nu{:g}.csv", nu));
  ncsv << "x,y,syy,syy_exact,rel_error\n";
  for (std::size_t i = 0; i < P.size(); ++i) {
    const double y = P.x0[i].y();
    const double syy = pfem::stress_of(P.state[i])[1], ref = -rho_g * (kH - y);
    if (std::abs(P.x0[i].x() - 0.5 * kW) < 1e-9)  // centre line
      ncsv << fmt::format("{:.6g},{:.6g},{:.8e},{:.8e},{:.4e}\n", P.x0[i].x(), y, syy, ref,
                          ref != 0 ? std::abs(syy - ref) / std::abs(ref) : 0.0);
    if (y < y_valid) continue;
    n_all = std::max(n_all, std::abs(syy - ref) / s_base);
    if (!P.on_boundary[i] && y >= band_lo && y <= band_hi)
      n_band = std::max(n_band, std::abs(syy - ref) / std::abs(ref));
  }
  EXPECT_TRUE(table.check_abs(tag + "particles: max |syy - ref| / (rho g H), " + where, n_all, 0.0, 0.01));
  EXPECT_TRUE(table.check_abs(tag + "interior particles: max |syy - ref| / |ref|, W<=y<=H/2", n_band,
                              0.0, 0.01));

  // Mid-height probe (the textbook check): centre particle at y = H/2.
  std::size_t mid = 0;
  double best = 1e300;
  for (std::size_t i = 0; i < P.size(); ++i) {
    const double d = (P.x0[i] - Vec2(0.5 * kW, 0.5 * kH)).norm();
    if (d < best) best = d, mid = i;
  }
  EXPECT_TRUE(table.check_rel(tag + "particle sigma_yy at (W/2, H/2) [MPa]",
                              pfem::stress_of(P.state[mid])[1], -rho_g * (kH - P.x0[mid].y()), 0.01));
  table.note(tag + "run time [s]",
             std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
}

}  // namespace

TEST(Validation, SelfWeightColumn) {
  pfem::validation::ResultTable table;
  run_column(0.0, table);
  run_column(0.3, table);
}
