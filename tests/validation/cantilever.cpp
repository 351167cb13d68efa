// Plane-strain cantilever under a tip shear load: convergence of the tip deflection.
//
// Reference: the exact 2D elasticity solution of Timoshenko & Goodier (Theory of Elasticity,
// ch. 3, bending of a cantilever loaded at the end; in the form of Augarde & Deeks, Finite Elem. Anal. Des. 44 (2008) 595) for a beam
// 0 <= x <= L, -D/2 <= y <= D/2 loaded at x = L by a parabolic shear traction of resultant -P
// (downward), with sigma_xx = P (L - x) y / I, sigma_yy = 0, tau_xy = -P/(2I) (D^2/4 - y^2) and
//   u_x =  P y / (6 E' I) [ (6L - 3x) x + (2 + nu') (y^2 - D^2/4) ]
//   u_y = -P / (6 E' I) [ 3 nu' y^2 (L - x) + (4 + 5 nu') D^2 x / 4 + (3L - x) x^2 ]
// (plane strain: E' = E / (1 - nu^2), nu' = nu / (1 - nu); I = D^3/12 per unit thickness).
// Tip deflection on the axis: delta = P L^3 / (3 E' I) + (4 + 5 nu') P D^2 L / (24 E' I).
//
// Why this reference: it is the exact solution of the very boundary-value problem the model
// solves when (i) the end x = 0 is "clamped" by prescribing this field there (the beam-theory
// clamp u = 0 on the whole end section is not compatible with any simple exact solution: it adds
// corner singularities and a local Poisson effect, about -0.3 % on the deflection here (recorded
// below), which would make the error stagnate instead of converging), and (ii) the tip load is the parabolic traction, applied
// as consistent nodal forces (Simpson's rule is exact for N_a(y) * tau(y), a cubic). So the only
// error left is the discretisation error (the geometric nonlinearity is ~1e-6 relative at this
// load, measured below). The Euler-Bernoulli (P L^3 / (3 E' I)) and Timoshenko-beam (+ P L / (kappa G A),
// kappa = 5/6) deflections are recorded for comparison; they differ from the elasticity value by
// -0.76 % and +0.09 % here (L/D = 10).
//
// Expected rate: the tip deflection is a smooth functional of the displacement; for linear
// triangles the nodal displacement error of a smooth solution is O(h^2) (Aubin-Nitsche). Bending
// with constant-strain triangles is strongly pre-asymptotic on coarse meshes (shear locking: the
// error is large at 1-2 elements through the depth), so the rate is asserted only on the finest
// pair, in [1.7, 2.3]: 2 +- 0.3 for the O(h) correction of the asymptotic constant.
#include "validation_support.hpp"

#include "pfem/model/model.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>

namespace {

using pfem::Vec2;
using nlohmann::json;

constexpr double kL = 100.0, kD = 10.0;  // mm
constexpr double kE = 1000.0, kNu = 0.3;  // MPa
constexpr double kEp = kE / (1 - kNu * kNu), kNup = kNu / (1 - kNu);
constexpr double kI = kD * kD * kD / 12.0;  // per unit thickness (thickness 1)
// Tip load per unit thickness: tip deflection ~ 0.92e-3 L, strains ~ 1.4e-4 (linear response).
constexpr double kP = 0.025;  // N

Vec2 exact_u(double x, double y) {
  const double ux =
      kP * y / (6 * kEp * kI) * ((6 * kL - 3 * x) * x + (2 + kNup) * (y * y - kD * kD / 4));
  const double uy = -kP / (6 * kEp * kI) *
                    (3 * kNup * y * y * (kL - x) + (4 + 5 * kNup) * kD * kD * x / 4 +
                     (3 * kL - x) * x * x);
  return {ux, uy};
}
double shear_traction(double y) { return -kP / (2 * kI) * (kD * kD / 4 - y * y); }

struct LevelResult {
  double h = 0, delta = 0, seconds = 0;
  std::size_t particles = 0;
  int iterations = 0;
};

// exact_root: prescribe the elasticity field on x = 0 (the validated model); otherwise u = 0 on
// the whole root section (beam-theory clamp, for comparison). scale multiplies the load.
LevelResult run_level(int divisions, bool exact_root = true, double scale = 1.0) {
  const auto t0 = std::chrono::steady_clock::now();
  const double h = kD / divisions;
  json j = {
      {"title", "cantilever"},
      {"analysis", {{"type", "plane_strain"}, {"thickness", 1.0}}},
      {"time", {{"scheme", "quasi_static"}, {"dt", 1.0}, {"end_time", 1.0}}},
      {"newton", {{"residual_tolerance", 1e-10}, {"displacement_tolerance", 1e-10}}},
      {"remeshing", {{"every", 0}}},
      {"materials", {{"m", {{"E", kE}, {"nu", kNu}, {"density", 1.0}}}}},
      {"bodies",
       {{{"name", "beam"},
         {"material", "m"},
         {"geometry",
          {{"rectangle", {0.0, -kD / 2, kL, kD / 2}}, {"spacing", h}, {"fill", "regular"}}}}}},
      {"output", {{"vtu", false}, {"progress", false}}}};
  // Particles on the root and tip sections (the lattice and the boundary nodes coincide there).
  std::vector<Vec2> X;
  {
    const pfem::CaseConfig c = pfem::validation::case_from_json(j);
    X = pfem::build_model(c).particles.x0;
  }
  std::vector<double> root_y, tip_y;
  for (const Vec2& p : X) {
    if (std::abs(p.x()) < 1e-9) root_y.push_back(p.y());
    if (std::abs(p.x() - kL) < 1e-9) tip_y.push_back(p.y());
  }
  std::sort(tip_y.begin(), tip_y.end());
  EXPECT_EQ(int(root_y.size()), divisions + 1);
  EXPECT_EQ(int(tip_y.size()), divisions + 1);

  json bcs = json::array(), loads = json::array();
  for (double y : root_y) {
    const Vec2 u = exact_root ? Vec2(scale * exact_u(0.0, y)) : Vec2(Vec2::Zero());
    bcs.push_back({{"select", {{"nearest", {0.0, y}}}},
                   {"type", "displacement"},
                   {"value", {u.x(), u.y()}}});
  }
  // Consistent nodal forces of the parabolic traction: f_a = int N_a tau dy (Simpson, exact).
  std::vector<double> f(tip_y.size(), 0.0);
  for (std::size_t k = 0; k + 1 < tip_y.size(); ++k) {
    const double y0 = tip_y[k], y1 = tip_y[k + 1], ym = 0.5 * (y0 + y1), len = y1 - y0;
    const double t0v = scale * shear_traction(y0), tm = scale * shear_traction(ym),
                 t1v = scale * shear_traction(y1);
    f[k] += len / 6 * (t0v + 4 * 0.5 * tm);
    f[k + 1] += len / 6 * (t1v + 4 * 0.5 * tm);
  }
  double total = 0;
  for (std::size_t k = 0; k < tip_y.size(); ++k) {
    total += f[k];
    loads.push_back({{"type", "point_force"},
                     {"select", {{"nearest", {kL, tip_y[k]}}}},
                     {"value", {0.0, f[k]}}});
  }
  EXPECT_NEAR(total, -scale * kP, 1e-14 * scale * kP);
  j["boundary_conditions"] = bcs;
  j["loads"] = loads;

  const pfem::CaseConfig cfg = pfem::validation::case_from_json(j);
  pfem::Simulation sim(cfg, pfem::build_model(cfg));
  const pfem::StepReport rep = sim.advance(1.0);
  EXPECT_TRUE(rep.converged) << rep.message;
  const auto& P = sim.model().particles;
  std::size_t tip = 0;
  double best = 1e300;
  for (std::size_t i = 0; i < P.size(); ++i) {
    const double d = (P.x0[i] - Vec2(kL, 0.0)).norm();
    if (d < best) best = d, tip = i;
  }
  EXPECT_LT(best, 1e-9);  // a particle sits exactly on the axis at the tip
  LevelResult r;
  r.h = h;
  r.delta = -(P.x[tip].y() - P.x0[tip].y()) / scale;
  r.particles = P.size();
  r.iterations = rep.iterations;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace

TEST(Validation, CantileverTipDeflection) {
  pfem::validation::ResultTable table;
  const double delta_ref = -exact_u(kL, 0.0).y();
  const double delta_eb = kP * kL * kL * kL / (3 * kEp * kI);
  const double G = kE / (2 * (1 + kNu));
  const double delta_timo = delta_eb + kP * kL / (5.0 / 6.0 * G * kD);
  table.note("reference tip deflection, 2D elasticity (Timoshenko-Goodier) [mm]", delta_ref);
  table.note("Euler-Bernoulli tip deflection P L^3/(3 E' I) [mm]", delta_eb);
  table.note("Timoshenko beam tip deflection (kappa = 5/6) [mm]", delta_timo);
  // The closed form must match its own parts (guards against a typo in exact_u).
  EXPECT_TRUE(table.check_rel("exact_u(L, 0) vs P L^3/(3E'I) + (4+5nu') P D^2 L/(24 E' I)",
                              delta_ref,
                              delta_eb + (4 + 5 * kNup) * kP * kD * kD * kL / (24 * kEp * kI), 1e-14));

  const std::vector<int> divisions{2, 4, 8, 16, 32};  // h = D/2 ... D/32
  std::vector<LevelResult> levels;
  std::vector<double> err;
  std::ofstream csv(pfem::validation::output_dir() / "tip_deflection_vs_h.csv");
  csv << "h,elements_through_depth,particles,tip_deflection,reference,rel_error,rate\n";
  for (int n : divisions) {
    levels.push_back(run_level(n));
    const LevelResult& r = levels.back();
    err.push_back(std::abs(r.delta - delta_ref) / delta_ref);
    const std::string tag = fmt::format("h=D/{} ({:g} mm): ", n, r.h);
    table.note(tag + "tip deflection [mm]", r.delta);
    table.note(tag + "rel error vs elasticity", err.back());
    table.note(tag + "rel error vs Euler-Bernoulli", std::abs(r.delta - delta_eb) / delta_eb);
    table.note(tag + "rel error vs Timoshenko beam", std::abs(r.delta - delta_timo) / delta_timo);
    table.note(tag + "particles", double(r.particles));
    table.note(tag + "run time [s]", r.seconds);
    double rate = NAN;
    if (err.size() > 1) {
      rate = std::log2(err[err.size() - 2] / err.back());
      table.note(fmt::format("observed rate h=D/{} -> D/{}", n / 2, n), rate);
    }
    csv << fmt::format("{},{},{},{:.10g},{:.10g},{:.6e},{:.4f}\n", r.h, n, r.particles, r.delta,
                       delta_ref, err.back(), rate);
  }
  for (std::size_t k = 1; k < err.size(); ++k)
    EXPECT_LT(err[k], err[k - 1]) << "error must decrease monotonically (level " << k << ")";
  const std::size_t f = err.size() - 1;
  EXPECT_TRUE(table.check_abs("observed rate, finest pair (expected 2)",
                              std::log2(err[f - 1] / err[f]), 2.0, 0.3));
  // For comparison only (not asserted): the beam-theory clamp u = 0 on the whole root section,
  // and the share of the geometric nonlinearity (same mesh, load 1000 times smaller).
  for (int n : {16, 32}) {
    const LevelResult c = run_level(n, false);
    const std::string tag = fmt::format("fully clamped root, h=D/{}: ", n);
    table.note(tag + "tip deflection [mm]", c.delta);
    table.note(tag + "rel diff vs elasticity", (c.delta - delta_ref) / delta_ref);
    table.note(tag + "rel diff vs Timoshenko beam", (c.delta - delta_timo) / delta_timo);
  }
  {
    const LevelResult small = run_level(16, true, 1e-3);
    table.note("h=D/16: (delta(P) - delta(P/1000)*1000) / delta_ref (geometric nonlinearity)",
               (levels[std::find(divisions.begin(), divisions.end(), 16) - divisions.begin()].delta -
                small.delta) / delta_ref);
  }
  // Finest level (32 element rows through the depth): a converged bending solution is required
  // to be within 1 % of the exact elasticity value. Not a round-off bound: second-order
  // convergence from the tens-of-percent coarse-mesh errors is what brings it there.
  EXPECT_TRUE(table.check_abs("rel error tip deflection at h=D/32", err[f], 0.0, 0.01));
}
