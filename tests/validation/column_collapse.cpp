// validation.column_collapse — a rectangular powder column released on a rigid floor collapses
// and stops.
//
// Issue text: "a rectangular powder column released on a rigid floor collapses and stops; run-out
// and final slope angle reported as a function of b1 and aspect ratio (the physics must be
// plausible: larger b1 -> shorter run-out, steeper slope)."
//
// Model: plane strain, half model of a column of width 2 W: the powder rectangle [0, W] x [0, H]
// (W = 10 mm, H = 10 and 20 mm, aspect a = H / W = 1 and 2) stands against a frictionless rigid
// wall at x = 0 (the symmetry plane) on a rigid floor with Coulomb friction mu = 0.5. powder_flow
// with the SPEC §6.2 data (as powder_at_rest) except b1, which is varied. Gravity is switched on
// at t = 0 with the column stress free; Bossak (alpha = -1/3), dt = 0.5 ms, as powder_at_rest.
//
// Which b1. b1 is the slope of the cone q + b1 p = b2 with q the Frobenius norm of the deviator.
// At a free vertical face sigma_xx = 0, sigma_yy = -sigma; over all sigma_zz the least q / |p|
// is sqrt(2) (at sigma_zz = sigma_yy / 2), so for b1 < sqrt(2) no stress state at the face is
// admissible and the column must fail (the cohesion b2 = 10 Pa holds only ~0.3 mm of powder).
// The SPEC b1 = 2.2 exceeds it (a vertical face can stand), so we compare b1 = 1.0 and 1.3,
// both below the bound.
// Dissipation. Plastic flow and floor friction dissipate most of the potential energy, but the
// deposit then rings elastically (E = 0.1 MPa; powder_at_rest explains why Bossak alone does not
// damp that ring at this dt). As in powder_at_rest we add Rayleigh mass damping, here light:
// a = 10 1/s. It is a drag a v per unit mass: at the collapse speeds (~ 0.3 sqrt(g H)) it is
// ~ 5-10 % of g, so it shortens the run-out somewhat, equally for all cases (a bias of the
// absolute figures, not of the orderings asserted); over 0.45 s it damps the ring by
// exp(-a t / 2) ~ 0.1.
//
// Measurements, at the end of the run (t = 0.45 s):
//  - run-out: max x of the powder minus W; normalised run-out (x_max - W) / W;
//  - final height at the wall: top of the powder in the first 1-spacing column of the profile;
//  - slope angle: least-squares line through the free-surface profile (top of the powder in
//    bins of one spacing) where the height is between 10 % and 90 % of the wall height;
//  - final max particle speed.
// All of these use the particles of the body's mesh: grains that detach (free particles) are
// counted and reported separately.
// Assertions: the plausibility orderings (larger b1 -> shorter normalised run-out and steeper
// slope at equal aspect; larger aspect -> longer normalised run-out at equal b1), stopping
// (final max speed < 1 % of sqrt(g H)), the collapse itself (run-out > 2 spacings), time-step
// independence (dt / 2) and the particle mass (exact).
// CSV: per case the time history of the max speed and the front position, and the final
// free-surface profile.
#include "pfem/model/model.hpp"
#include "validation_support.hpp"

#include <algorithm>
#include <chrono>
#include <map>

using namespace pfem;
using nlohmann::json;

namespace {

constexpr double kG = 9810.0;                  // mm/s^2
constexpr double kW = 10.0, kS = 1.0;          // half-width of the column, particle spacing (mm)
constexpr double kRho0 = 3.4, kRhoRef = 7.85;  // g/cm^3
constexpr double kE = 0.1, kNu = 0.3;          // MPa, -
constexpr double kDt = 5e-4;                   // s, as powder_at_rest
constexpr double kEnd = 0.45;                  // s
constexpr double kMu = 0.5;                    // floor friction
constexpr double kDamping = 10.0;              // 1/s, Rayleigh mass damping (header)
// Contact penalty 1000 x E (powder_at_rest: penetration ~1e-5 mm, good conditioning).
constexpr double kKN = 1e3 * kE;
// Sticking stiffness K_T = 10 E. The elastic slip of a sticking node is mu p h_c / K_T; with the
// basal pressure p <= rho g H = 6.7e-4 MPa (H = 20) and h_c ~ 1 mm it is below 3.4e-5 mm, five
// orders below the run-out, so stick is represented. K_T = K_N (1000 E) makes the tangential
// stiffness jump by 1e4 x the powder's between stick and slip: Newton then loses whole
// increments to stick/slip cycling at the spreading front (557 rejected increments in the first
// 0.15 s at b1 = 1.1 against 16 with 10 E).
constexpr double kKT = 10 * kE;
constexpr double kFloorLength = 80.0;  // mm: the floor reaches well beyond any run-out

json powder_material(double b1) {
  return {{"type", "powder_flow"},  {"E", kE},         {"nu", kNu},
          {"density", kRho0},       {"reference_density", kRhoRef},
          {"b1", b1},               {"b2", 1e-5},      {"s1_coefficient", 0.0075},
          {"s1_exponent", 5.2},     {"s2", 1.0},       {"gamma", 0.9},
          {"xi", 0.9}};
}

json collapse_case(double b1, double h, double dt) {
  const double c = 0.02 * kS;  // the floor ends just right of the wall (no crossing outlines)
  return {
      {"title", "powder column collapse"},
      {"analysis", {{"type", "plane_strain"}, {"thickness", 1.0}}},
      {"gravity", {0.0, -kG}},
      {"time",
       {{"scheme", "bossak"}, {"dt", dt}, {"end_time", kEnd},
        {"rayleigh", {{"mass", kDamping}}}}},
      {"materials", {{"powder", powder_material(b1)}}},
      {"bodies",
       {{{"name", "powder"},
         {"material", "powder"},
         {"geometry", {{"rectangle", {0.0, 0.0, kW, h}}, {"spacing", kS}, {"fill", "regular"}}}}}},
      // Tool material on the LEFT of each outline: floor below y = 0 (drawn right to left), wall
      // at x < 0 (drawn upwards).
      {"tools",
       {{{"name", "floor"}, {"closed", false},
         {"outline", {{kFloorLength, 0.0}, {c, 0.0}}}, {"spacing", kS}},
        {{"name", "wall"}, {"closed", false},
         {"outline", {{0.0, -kS}, {0.0, h + 2 * kS}}}, {"spacing", kS}}}},
      {"contact",
       {{"defaults", {{"normal_penalty", kKN}, {"tangent_penalty", kKT},
                      {"friction", {{"law", "frictionless"}}}}},
        {"pairs",
         {{{"bodies", {"powder", "floor"}}, {"friction", {{"law", "coulomb"}, {"mu", kMu}}}},
          {{"bodies", {"powder", "wall"}}}}}}},
      {"output", {{"vtu", false}, {"progress", false}}}};
}

struct Result {
  double b1 = 0, h = 0;
  double runout = 0, wall_height = 0, slope_deg = 0, vmax_end = 0, vmax_peak = 0;
  double mass_end = 0, mass_start = 0, seconds = 0;
  int slope_points = 0;
  std::size_t detached_max = 0, detached_end = 0;  // free (detached) particles
  bool completed = false;
  std::string message;
};

// Top of the powder in bins of one spacing from the wall: the free-surface profile.
std::vector<double> surface_profile(const Simulation& sim) {
  const Particles& P = sim.model().particles;
  std::vector<double> top;
  for (int32_t i : sim.model().bodies[0].particles) {
    if (P.is_free[i]) continue;  // detached grains are not part of the deposit
    const int bin = std::max(0, int(std::floor(P.x[i].x() / kS)));
    if (bin >= int(top.size())) top.resize(bin + 1, -1.0);
    top[bin] = std::max(top[bin], P.x[i].y());
  }
  return top;
}

Result run_case(double b1, double h, double dt = kDt) {
  Result res;
  res.b1 = b1, res.h = h;
  const auto t0 = std::chrono::steady_clock::now();
  const CaseConfig cfg = validation::case_from_json(collapse_case(b1, h, dt));
  std::vector<std::array<double, 3>> history;  // t, max speed, front x
  std::vector<double> profile;
  std::size_t particles = 0;
  const RunResult r = validation::run_quiet(cfg, [&](const Simulation& sim, const StepReport&) {
    const Particles& P = sim.model().particles;
    const auto& ids = sim.model().bodies[0].particles;
    particles = ids.size();
    double vmax = 0, xmax = -1e300, mass = 0;
    std::size_t detached = 0;
    for (int32_t i : ids) {
      mass += P.mass[i];
      // Grains that leave the body are free particles in ballistic flight (not meshed, and in
      // this engine without contact with the tools): reported, but not part of the deposit.
      if (P.is_free[i]) {
        ++detached;
        continue;
      }
      vmax = std::max(vmax, P.v[i].norm()), xmax = std::max(xmax, P.x[i].x());
    }
    res.detached_max = std::max(res.detached_max, detached);
    res.detached_end = detached;
    history.push_back({sim.time(), vmax, xmax});
    res.vmax_peak = std::max(res.vmax_peak, vmax);
    res.vmax_end = vmax, res.runout = xmax - kW, res.mass_end = mass;
    profile = surface_profile(sim);
  });
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  res.completed = r.completed, res.message = r.message, res.mass_start = r.initial_mass;
  validation::print_run_summary(fmt::format("b1 = {}, H = {}", b1, h), particles, r, res.seconds);

  // Slope: least squares of the profile points between 10 % and 90 % of the wall height.
  if (!profile.empty()) {
    res.wall_height = profile[0];
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    int n = 0;
    for (std::size_t b = 0; b < profile.size(); ++b) {
      const double y = profile[b];
      if (y < 0.1 * res.wall_height || y > 0.9 * res.wall_height) continue;
      const double x = (b + 0.5) * kS;
      sx += x, sy += y, sxx += x * x, sxy += x * y, ++n;
    }
    res.slope_points = n;
    if (n >= 2) {
      const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
      res.slope_deg = std::atan(-slope) * 180.0 / M_PI;
    } else {
      res.slope_deg = 90.0;  // no point in the band: a vertical face
    }
  }

  fmt::print("  b1 = {}, H = {}, dt = {}: run-out {:.3f} mm, wall height {:.3f} mm, slope {:.2f} deg ({} pts), "
             "final vmax {:.3g} mm/s (peak {:.3g})\n",
             b1, h, dt, res.runout, res.wall_height, res.slope_deg, res.slope_points, res.vmax_end,
             res.vmax_peak);
  const std::string tag =
      dt == kDt ? fmt::format("b1_{}_H_{}", b1, h) : fmt::format("b1_{}_H_{}_dt_{}", b1, h, dt);
  std::ofstream csv(validation::output_dir() / ("history_" + tag + ".csv"));
  csv << "t,max_speed_mm_s,front_x_mm\n";
  for (const auto& s : history) csv << fmt::format("{:.6g},{:.6e},{:.8g}\n", s[0], s[1], s[2]);
  std::ofstream pcsv(validation::output_dir() / ("profile_" + tag + ".csv"));
  pcsv << "x_bin_centre_mm,top_y_mm\n";
  for (std::size_t b = 0; b < profile.size(); ++b)
    pcsv << fmt::format("{:.6g},{:.8g}\n", (b + 0.5) * kS, profile[b]);
  return res;
}

}  // namespace

TEST(Validation, ColumnCollapse) {
  validation::ResultTable table;
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<double> b1s = {1.0, 1.3};
  const std::vector<double> heights = {10.0, 20.0};
  std::map<std::pair<double, double>, Result> res;
  for (double h : heights)
    for (double b1 : b1s) res[{b1, h}] = run_case(b1, h);
  // Time-step independence of the collapse (the IMPL-EX onset of flow, theory note D15): the
  // higher-friction, shorter column again at dt / 2.
  const Result half = run_case(b1s[1], heights[0], 0.5 * kDt);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  table.note("total run time [s]", seconds);

  std::ofstream csv(validation::output_dir() / "summary.csv");
  csv << "b1,aspect,runout_mm,runout_over_W,wall_height_mm,slope_deg,final_vmax_mm_s\n";
  for (const auto& [key, r] : res) {
    ASSERT_TRUE(r.completed) << "b1 = " << r.b1 << ", H = " << r.h << ": " << r.message;
    const std::string tag = fmt::format("b1 = {}, a = {}", r.b1, r.h / kW);
    csv << fmt::format("{},{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g}\n", r.b1, r.h / kW, r.runout,
                       r.runout / kW, r.wall_height, r.slope_deg, r.vmax_end);
    table.note(tag + ": run-out x_max - W [mm]", r.runout);
    table.note(tag + ": normalised run-out / W", r.runout / kW);
    table.note(tag + ": final height at the wall / H", r.wall_height / r.h);
    table.note(tag + ": slope angle 10-90 % [deg]", r.slope_deg);
    table.note(tag + ": profile points in the slope fit", r.slope_points);
    table.note(tag + ": peak max speed / sqrt(g H)", r.vmax_peak / std::sqrt(kG * r.h));
    // Stopping: the criterion.
    EXPECT_TRUE(table.check_abs(tag + ": final max speed / sqrt(g H)",
                                r.vmax_end / std::sqrt(kG * r.h), 0.0, 0.01));
    // Particle masses are fixed at t = 0: exact up to the summation round-off.
    EXPECT_TRUE(table.check_rel(tag + ": particle mass, end vs start", r.mass_end, r.mass_start,
                                1e-12));
    table.note(tag + ": detached (free) particles, max over the run", double(r.detached_max));
    table.note(tag + ": detached (free) particles at the end", double(r.detached_end));
    // The column must actually collapse (else the orderings below compare elastic spreading):
    // the front runs out by more than two particle spacings, against an elastic bulge of
    // nu rho0 g H W / E ~ 0.1 mm. The wall height is not a criterion: with these friction angles
    // (phi = asin(b1 / sqrt 2) = 45 and 67 degrees) the failure wedge from the toe meets the top
    // away from the wall at aspect 1, and the top next to the wall stays in place, as in the
    // low-aspect granular collapses of Lajeunesse et al. (2005).
    EXPECT_TRUE(table.check_abs(tag + ": column collapsed (run-out > 2 spacings)",
                                r.runout > 2 * kS ? 1.0 : 0.0, 1.0, 0.0));
  }
  // dt / 2 against dt. The deposit is measured on a particle lattice of spacing kS, so run-out
  // and wall height are resolved to about one spacing; IMPL-EX is first order in dt, and the
  // two runs differ in every increment. Tolerance: one spacing for run-out and wall height, 5
  // degrees for the slope (a one-spacing change of the wall height over the ~H-long slope).
  // The rigid-plastic explicit stress of Cuadro A.3 failed this qualitatively: at b1 = 1.1 the
  // column collapsed at dt = 0.5 ms and stood at 0.25 ms.
  {
    const Result& full = res[{b1s[1], heights[0]}];
    ASSERT_TRUE(half.completed) << half.message;
    EXPECT_TRUE(table.check_abs("dt / 2 vs dt: run-out [mm]", half.runout, full.runout, kS));
    EXPECT_TRUE(table.check_abs("dt / 2 vs dt: wall height [mm]", half.wall_height,
                                full.wall_height, kS));
    EXPECT_TRUE(table.check_abs("dt / 2 vs dt: slope [deg]", half.slope_deg, full.slope_deg, 5.0));
  }
  // Plausibility orderings. Each is a strict inequality between two computed figures: no
  // reference number, the physics fixes the sign (larger friction -> shorter run-out, steeper
  // deposit; taller column -> more potential energy per unit footprint -> longer normalised
  // run-out, as in the granular-collapse experiments of Lube et al. 2005 / Lajeunesse et al.
  // 2005).
  for (double h : heights) {
    const Result& lo = res[{b1s[0], h}];
    const Result& hi = res[{b1s[1], h}];
    const std::string tag = fmt::format("a = {}", h / kW);
    EXPECT_TRUE(table.check_abs(tag + ": run-out(b1 high) < run-out(b1 low)",
                                hi.runout < lo.runout ? 1.0 : 0.0, 1.0, 0.0));
    EXPECT_TRUE(table.check_abs(tag + ": slope(b1 high) > slope(b1 low)",
                                hi.slope_deg > lo.slope_deg ? 1.0 : 0.0, 1.0, 0.0));
  }
  for (double b1 : b1s) {
    const Result& a1 = res[{b1, heights[0]}];
    const Result& a2 = res[{b1, heights[1]}];
    EXPECT_TRUE(table.check_abs(fmt::format("b1 = {}: run-out/W(a = 2) > run-out/W(a = 1)", b1),
                                a2.runout > a1.runout ? 1.0 : 0.0, 1.0, 0.0));
  }
}
