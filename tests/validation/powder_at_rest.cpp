// validation.powder_at_rest — a powder layer in a rigid box stays at rest under its own weight.
//
// Issue text: "powder in a rigid box stays at rest: maximum particle speed after settling < 1 %
// of sqrt(g h), no creep over 1 s."
//
// Model: plane strain, a powder_flow layer (SPEC §6.2 data: E = 0.1 MPa, nu = 0.3, b1 = 2.2,
// b2 = 1e-5 MPa, s1 = 0.0075 (eta_bar rho_ref)^5.2, s2 = 1, gamma = xi = 0.9; iron powder, bulk
// 3.4 g/cm^3, rho_ref = 7.85 g/cm^3) of height h = 20 mm and width W = 40 mm in a rigid box: a
// floor and two side walls (frictionless rigid tools). Starting stress-free, gravity
// [0, -9810] mm/s^2 is switched on at t = 0 (Bossak, alpha = -1/3); the layer settles for 0.5 s
// and is then observed for 1 s at rest.
//
// Settling needs dissipation. Bossak alone does not provide it at this dt: the first vertical
// mode (omega_1 = pi c_p / (2 h) = 494 rad/s, omega_1 dt = 0.25) loses only ~0.2 % of its
// amplitude per radian, so a linear-elastic layer with the same data still rings at 14 mm/s
// (3 % of sqrt(g h)) after 0.5 s, and the powder layer, whose top unloads to zero stress in that
// oscillation and flows there, keeps moving and creeping (0.036 mm in the rest second). We use
// Rayleigh mass damping a = omega_1 (damping ratio 1/2 of the first mode) for the whole run, as a
// stand-in for the interparticle dissipation of a real powder. It cannot hide creep: at a creep
// speed v its force is a v / g of the weight (5e-5 at 1 mm/s).
//
// The exact static state (frictionless walls, so nothing depends on x): uniaxial strain, with
// the Cauchy stress sigma_yy(Y) = -rho0 g (h - Y) in terms of the initial height Y of a point (the
// weight above it per unit width; the width is fixed by the walls), and sigma_xx = K0 sigma_yy
// with the elastic K0 = nu / (1 - nu). This state is inside the Drucker-Prager cone (q / |p| =
// 0.75 < b1 = 2.2 at any depth) and far from the cap (s1(3.4 g/cm^3) = 4.4 MPa against
// rho g h = 6.7e-4 MPa), so the powder_flow model responds elastically (flow-model.md §4.2 step 2)
// and must hold it with no creep.
//
// Checks (tolerances justified where they are asserted):
//  1. max particle speed over the 1 s at rest < 1 % sqrt(g h) (issue text);
//  2. creep: the mean vertical position of the top surface's centre over the first and the last
//     window of the rest period differ by less than 1 % of the elastic settlement;
//  3. settlement of the top surface against the oedometric solution rho0 g h^2 / (2 M);
//  4. equilibrium: the floor force against the weight, the wall force against K0 rho0 g h^2 / 2
//     (lateral/vertical ratio, K0 information), and the Gauss-point stress of the bottom row of
//     elements against -rho0 g (h - Y);
//  5. particle mass constant (exact);
//  6. every Gauss point elastic in the last increment (the static state is inside the surfaces).
// CSV: time history of the top-centre displacement, the max speed, the floor and wall forces.
#include "pfem/material/powder_surfaces.hpp"
#include "pfem/model/model.hpp"
#include "validation_support.hpp"

#include <algorithm>
#include <chrono>

using namespace pfem;
using nlohmann::json;

namespace {

constexpr double kG = 9810.0;                    // mm/s^2
constexpr double kH = 20.0, kW = 40.0, kS = 2.0;  // layer height, width, particle spacing (mm)
constexpr double kRho0 = 3.4, kRhoRef = 7.85;    // g/cm^3
constexpr double kE = 0.1, kNu = 0.3;            // MPa, -
// dt: 0.5 ms (a free-standing block of this powder needed dt <= 0.5 ms to avoid cut-backs).
// The first vertical mode of the column has the period 4 h / c_p with c_p = sqrt(M / rho0) =
// 6.3 m/s, i.e. 12.7 ms: 25 steps per period.
constexpr double kDt = 5e-4;          // s
constexpr double kSettle = 0.5;       // s, settling transient
constexpr double kRest = 1.0;         // s, observed at rest
constexpr double kWindow = 0.1;       // s, averaging window for the creep and force figures
// Normal contact penalty 1000 x E: the floor penetration |p| h_c / K_N is then ~1e-5 mm, below
// 1e-3 of the elastic settlement; a much stiffer penalty only worsens the conditioning
// (K_N / E = 1e7 with the 1e6 MPa default).
constexpr double kKN = 1e3 * kE;

// Oedometric (constrained) modulus in plane strain and the elastic K0.
const double kM = kE * (1 - kNu) / ((1 + kNu) * (1 - 2 * kNu));
const double kK0 = kNu / (1 - kNu);
// First vertical mode of the column: quarter wave over h, c_p = sqrt(M / rho0).
const double kOmega1 = M_PI / (2 * kH) * std::sqrt(kM / (kRho0 * units::g_per_cm3));

json powder_material() {
  return {{"type", "powder_flow"},  {"E", kE},         {"nu", kNu},
          {"density", kRho0},       {"reference_density", kRhoRef},
          {"b1", 2.2},              {"b2", 1e-5},      {"s1_coefficient", 0.0075},
          {"s1_exponent", 5.2},     {"s2", 1.0},       {"gamma", 0.9},
          {"xi", 0.9}};
}

json box_case() {
  const double c = 0.02 * kS;  // the floor ends just inside the walls (no crossing outlines)
  return {
      {"title", "powder at rest in a rigid box"},
      {"analysis", {{"type", "plane_strain"}, {"thickness", 1.0}}},
      {"gravity", {0.0, -kG}},
      {"time",
       {{"scheme", "bossak"}, {"dt", kDt}, {"end_time", kSettle + kRest},
        {"rayleigh", {{"mass", kOmega1}}}}},
      {"materials", {{"powder", powder_material()}}},
      {"bodies",
       {{{"name", "powder"},
         {"material", "powder"},
         {"geometry", {{"rectangle", {0.0, 0.0, kW, kH}}, {"spacing", kS}, {"fill", "regular"}}}}}},
      // Tool material on the LEFT of each outline: floor below y = 0 (drawn right to left), left
      // wall at x < 0 (drawn upwards), right wall at x > W (drawn downwards).
      {"tools",
       {{{"name", "floor"}, {"closed", false}, {"outline", {{kW - c, 0.0}, {c, 0.0}}}, {"spacing", kS}},
        {{"name", "left_wall"}, {"closed", false},
         {"outline", {{0.0, -kS}, {0.0, kH + 2 * kS}}}, {"spacing", kS}},
        {{"name", "right_wall"}, {"closed", false},
         {"outline", {{kW, kH + 2 * kS}, {kW, -kS}}}, {"spacing", kS}}}},
      {"contact",
       {{"defaults", {{"normal_penalty", kKN}, {"friction", {{"law", "frictionless"}}}}},
        {"pairs",
         {{{"bodies", {"powder", "floor"}}},
          {{"bodies", {"powder", "left_wall"}}},
          {{"bodies", {"powder", "right_wall"}}}}}}},
      {"output", {{"vtu", false}, {"progress", false}}}};
}

struct Sample {
  double t, uy_top, vmax, floor_fy, left_fx, right_fx, mass;
};

struct BottomStress {
  double syy_ratio_mean = 0, syy_ratio_worst = 0, k0_mean = 0;  // sigma_yy / exact, sxx / syy
  int elements = 0, flowing_gauss_points = 0, gauss_points = 0;
};

// Gauss-point stress of the bottom row of elements (all three nodes in the lowest lattice row
// pair at t = 0) against the exact sigma_yy = -rho0 g (h - Y). Each triangle of a square cell
// spans the cell's full height with one vertical edge, so its constant strain is the secant
// strain of that edge and its stress the exact one at the cell's mid-height Y = s / 2 (1-D
// linear elements with lumped gravity are nodally exact). The two outer columns are skipped.
BottomStress bottom_stress(const Simulation& sim) {
  BottomStress b;
  b.syy_ratio_worst = 1;
  const Particles& P = sim.model().particles;
  const double rho0 = kRho0 * units::g_per_cm3;
  const auto& tris = sim.triangles();
  const auto& gs = sim.gauss_state();
  double sum_ratio = 0, sum_k0 = 0;
  for (std::size_t e = 0; e < tris.size(); ++e) {
    const StateVec& st = gs[e];
    ++b.gauss_points;
    if (std::lround(st[kInternalOffset + powder::flow_slot::zone]) != 0) ++b.flowing_gauss_points;
    double ymin = 1e300, ymax = -1e300, xmin = 1e300, xmax = -1e300;
    for (int32_t i : tris[e]) {
      ymin = std::min(ymin, P.x0[i].y()), ymax = std::max(ymax, P.x0[i].y());
      xmin = std::min(xmin, P.x0[i].x()), xmax = std::max(xmax, P.x0[i].x());
    }
    if (ymax > kS * 1.01 || xmin < kS * 0.99 || xmax > kW - kS * 0.99) continue;
    const double exact = -rho0 * kG * (kH - 0.5 * (ymin + ymax));
    const double ratio = st[1] / exact;
    sum_ratio += ratio;
    sum_k0 += st[0] / st[1];
    b.syy_ratio_worst =
        std::abs(ratio - 1) > std::abs(b.syy_ratio_worst - 1) ? ratio : b.syy_ratio_worst;
    ++b.elements;
  }
  if (b.elements > 0) b.syy_ratio_mean = sum_ratio / b.elements, b.k0_mean = sum_k0 / b.elements;
  return b;
}

}  // namespace

TEST(Validation, PowderAtRest) {
  validation::ResultTable table;
  const auto t0 = std::chrono::steady_clock::now();
  const CaseConfig cfg = validation::case_from_json(box_case());

  std::vector<Sample> samples;
  int top_centre = -1;
  BottomStress bottom;
  std::size_t particles = 0;
  const RunResult r = validation::run_quiet(cfg, [&](const Simulation& sim, const StepReport&) {
    const Particles& P = sim.model().particles;
    const auto& ids = sim.model().bodies[0].particles;
    particles = ids.size();
    if (top_centre < 0) {
      double best = 1e300;
      for (int32_t i : ids) {
        const double d = (P.x0[i] - Vec2(kW / 2, kH)).norm();
        if (d < best) best = d, top_centre = i;
      }
    }
    Sample s{};
    s.t = sim.time();
    s.uy_top = P.x[top_centre].y() - P.x0[top_centre].y();
    for (int32_t i : ids) s.vmax = std::max(s.vmax, P.v[i].norm()), s.mass += P.mass[i];
    // Forces exerted BY the tools on the powder.
    s.floor_fy = sim.tool_forces()[0].y();
    s.left_fx = sim.tool_forces()[1].x();
    s.right_fx = sim.tool_forces()[2].x();
    samples.push_back(s);
    if (sim.time() > kSettle + kRest - kDt / 2) bottom = bottom_stress(sim);
  });
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  validation::print_run_summary("powder at rest", particles, r, seconds);
  table.note("run time [s]", seconds);
  table.note("increments", double(r.increments));
  table.note("cut-backs", double(r.cutbacks));
  ASSERT_TRUE(r.completed) << r.message;
  ASSERT_GE(top_centre, 0);

  {
    std::ofstream csv(validation::output_dir() / "history.csv");
    csv << "t,uy_top_centre_mm,max_speed_mm_s,floor_fy_N,left_wall_fx_N,right_wall_fx_N\n";
    for (const Sample& s : samples)
      csv << fmt::format("{:.6g},{:.10g},{:.6e},{:.10g},{:.10g},{:.10g}\n", s.t, s.uy_top, s.vmax,
                         s.floor_fy, s.left_fx, s.right_fx);
  }

  // Exact references (per unit thickness).
  const double rho0 = kRho0 * units::g_per_cm3;
  const double weight = rho0 * kG * kH * kW;                      // N
  const double settlement = rho0 * kG * kH * kH / (2 * kM);       // mm, top of the column
  const double v_ref = std::sqrt(kG * kH);                         // mm/s
  table.note("sqrt(g h) [mm/s]", v_ref);
  table.note("elastic settlement rho0 g h^2 / (2 M) [mm]", settlement);
  table.note("Rayleigh mass damping a = omega_1 [1/s]", kOmega1);

  // Means over a time window [a, b] of the rest period.
  auto window_mean = [&](double a, double b, double Sample::*f) {
    double sum = 0;
    int n = 0;
    for (const Sample& s : samples)
      if (s.t > a + 1e-12 && s.t <= b + 1e-12) sum += s.*f, ++n;
    return n > 0 ? sum / n : std::nan("");
  };
  const double t_end = kSettle + kRest;

  // 1. At rest: the criterion, over the whole rest period.
  double vmax_rest = 0;
  for (const Sample& s : samples)
    if (s.t > kSettle + 1e-12) vmax_rest = std::max(vmax_rest, s.vmax);
  double vmax_settle = 0;
  for (const Sample& s : samples) vmax_settle = std::max(vmax_settle, s.vmax);
  table.note("max particle speed during settling [mm/s]", vmax_settle);
  EXPECT_TRUE(table.check_abs("max particle speed over the 1 s at rest / sqrt(g h)",
                              vmax_rest / v_ref, 0.0, 0.01));

  // 2. Creep over the 1 s at rest: the window means remove the residual oscillation. Tolerance:
  // 1 % of the elastic settlement per second. The static state is elastic, so the exact drift is
  // zero and only numerical drift is admissible: the IMPL-EX viscous floor (flow-model.md §4.3,
  // [D15]) bounds the creep strain of a point held below yield after flowing by q / (2e6 mu) per
  // increment, < 3e-9 x 2000 increments x h = 1.2e-4 mm, a quarter of this tolerance; a residual
  // oscillation of amplitude v / omega_1 averaged over 8 periods biases a window mean by
  // < 2e-4 mm at the speed bound of check 1. The remeshing transfer of the stress (nodal means of
  // a linearly varying field, O(s |grad sigma|) at the boundary rows) also leaks a little stress
  // at every remesh; the solver recovers it by a small extra settlement each time (a steady
  // ~1e-4 mm/s here; the same run on the kept t = 0 mesh, remeshing.every = 0, shows no drift).
  const double uy_first = window_mean(kSettle, kSettle + kWindow, &Sample::uy_top);
  const double uy_last = window_mean(t_end - kWindow, t_end, &Sample::uy_top);
  table.note("top-centre uy, first rest window mean [mm]", uy_first);
  table.note("top-centre uy, last rest window mean [mm]", uy_last);
  EXPECT_TRUE(table.check_abs("creep of the top centre over the rest period [mm]",
                              uy_last - uy_first, 0.0, 0.01 * settlement));

  // 3. Settlement against the oedometric solution. 2 %: the geometric nonlinearity is of the
  // order of the largest strain (rho0 g h / M = 0.5 %), the penalty penetration < 0.1 %, and the
  // regular lattice with lumped gravity reproduces the 1-D nodal solution; to that the numerical
  // drift admitted by check 2 (1 % per second) adds up to 1.5 % over the 1.5 s run.
  EXPECT_TRUE(table.check_rel("top-centre settlement, last window [mm]", -uy_last, settlement,
                              0.02));

  // 4. Equilibrium. Floor force: its window mean differs from the weight by the momentum change
  // over the window, |dP| / (M g T_w) <= 2 v_max / (g T_w) = 2 x 1 % sqrt(g h) / (g T_w) = 0.9 %
  // with the speed bound of check 1; 1 %.
  const double floor_fy = window_mean(t_end - kWindow, t_end, &Sample::floor_fy);
  EXPECT_TRUE(table.check_rel("floor force, last window mean / weight", floor_fy / weight, 1.0,
                              0.01));
  // Wall forces: the lateral stress integrated over the height, K0 rho0 g h^2 / 2 for the elastic
  // K0 = nu / (1 - nu); 2 % as check 3 (the same strains; the horizontal momentum is zero by
  // symmetry, so no dynamic term).
  const double left = window_mean(t_end - kWindow, t_end, &Sample::left_fx);
  const double right = -window_mean(t_end - kWindow, t_end, &Sample::right_fx);
  table.note("elastic K0 = nu / (1 - nu)", kK0);
  EXPECT_TRUE(table.check_rel("left wall force / (rho0 g h^2 / 2) (= K0)",
                              left / (rho0 * kG * kH * kH / 2), kK0, 0.02));
  EXPECT_TRUE(table.check_rel("right wall force / (rho0 g h^2 / 2) (= K0)",
                              right / (rho0 * kG * kH * kH / 2), kK0, 0.02));
  // Bottom row of Gauss points. The row mean is fixed by equilibrium of the layer above the row
  // (frictionless walls carry no vertical force): 1 % as the floor force. The single elements
  // scatter by the remeshing transfer error O(s / (3 h)) ~ 3 % of a boundary row (eqs.
  // 2.44-2.46 on a linearly varying field; it averages out over the row), so the worst element is
  // reported, not asserted.
  ASSERT_GT(bottom.elements, 0);
  table.note("bottom-row elements compared", bottom.elements);
  table.note("bottom-row exact sigma_yy at mid-row, -rho0 g (h - s/2) [MPa]",
             -rho0 * kG * (kH - kS / 2));
  EXPECT_TRUE(table.check_rel("bottom-row sigma_yy / (-rho0 g (h - Y)), mean",
                              bottom.syy_ratio_mean, 1.0, 0.01));
  table.note("bottom-row sigma_yy / (-rho0 g (h - Y)), worst element", bottom.syy_ratio_worst);
  table.note("bottom-row sigma_xx / sigma_yy, mean (K0 info)", bottom.k0_mean);
  // The static state is inside both surfaces (header), so every Gauss point must be elastic in
  // the last increment (flow-model.md §4.2, step 2): exact count.
  table.note("Gauss points", bottom.gauss_points);
  EXPECT_TRUE(table.check_abs("Gauss points flowing (zone != 0) in the last increment",
                              bottom.flowing_gauss_points, 0, 0));
  // 5. Mass: particle masses are fixed at t = 0.
  EXPECT_TRUE(table.check_rel("particle mass, end vs start", samples.back().mass, r.initial_mass,
                              1e-12));
}
