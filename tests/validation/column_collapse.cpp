// validation.column_collapse — a rectangular powder column released on a rigid floor collapses
// and stops.
//
// Issue text: "a rectangular powder column released on a rigid floor collapses and stops; run-out
// and final slope angle reported as a function of b1 and aspect ratio (the physics must be
// plausible: larger b1 -> shorter run-out, steeper slope)."
//
// Model: plane strain, half model of a column of width 2 W: the powder rectangle [0, W] x [0, H]
// (H = 10 mm, W = 20 and 10 mm, aspect a = H / W = 0.5 and 1, spacing 1 mm), symmetry plane
// x = 0 (u_x = 0 on the column's particles there). powder_flow with the SPEC §6.2 data (as
// powder_at_rest) except b1, which is varied. Gravity is switched on at t = 0 with the column
// stress free; Bossak (alpha = -1/3), dt = 0.5 ms, as powder_at_rest; end at t = 0.6 s.
//
// Floor: a sticking floor. The column stands on a bed of two particle rows (y = -1, 0 mm) of the
// same body, from x = 0 to W + 30 mm, whose particles are fixed. Powder that lands on the bed is
// joined to it by the remeshing (the PFEM contact of a body with itself) and cannot slip along
// it: the floor is as rough as the powder, so the deposit fails inside the powder, on planes set
// by b1, never along the floor. No contact pair is involved. Why not a Coulomb floor (the former
// setup: floor and wall tools, mu = 0.5, b1 = 1.0 / 1.3, a = 1 / 2):
//  - mu = 0.5 (26.6 deg) is below tan(phi) for both b1, so the floor, not b1, was the weak plane;
//  - the tool contact makes the deposit a lottery. Boundary particles that end up below the floor
//    (interior after a remesh, or crossing the shrunk boundaries) get no interface element, sink,
//    and are later thrown out by the penalty at up to 10-100 sqrt(g H). Moving the floor's far end
//    from 80 to 90, 100, 120 mm (the floor nodes under the deposit move by ~1e-3 mm) gave
//    run-out/W at a = 1 of 0.736, 0.680, 0.649, (run failed) for b1 = 1.0 and 0.718, 0.799,
//    0.819, 0.733 for b1 = 1.3: the asserted ordering held for the 80 mm floor only. With
//    mu = 2.5 (> tan phi for every b1 used) 5 runs in 25 at a = 1, and all 8 at a = 2 with
//    b1 = 0.5 and 0.9, burst or failed the same way.
//
// Which b1. b1 is the slope of the cone q + b1 p = b2 with q the Frobenius norm of the deviator;
// in plane-strain deviatoric flow (sigma_zz the mean of the in-plane stresses) it is
// Mohr-Coulomb with sin(phi) = b1 / sqrt(2). At a free vertical face sigma_xx = 0,
// sigma_yy = -sigma; over all sigma_zz the least q / |p| is sqrt(2), so for b1 < sqrt(2) no
// stress state at the face is admissible and the column must fail (the cohesion b2 = 10 Pa holds
// only ~0.3 mm of powder). b1 = 0.5, 0.7, 0.9: phi = 20.7, 29.7, 39.5 degrees. Rougher powders
// do not resolve b1 here: b1 = 1.3 (phi = 66.8) creeps for ~0.35 s before it fails, and its
// deposit equals that of b1 = 0.9 within the numerical scatter (a = 1: run-out/W 0.515-0.547
// against 0.551-0.561; a = 0.5: 0.295 against 0.309).
// Which aspects. a = 0.5 and 1, both with H = 10 mm (the same collapse speeds). Taller columns do
// not run robustly yet: at a = 1.5 a 1e-6 relative change of g moves run-out/W by up to 0.3
// (b1 = 0.5: 1.31-1.62; 0.7: 1.15-1.31; 0.9: 1.06-1.17, overlapping) and 4 runs in 14 have not
// stopped at 0.6 s; at a = 2, 3 of the 4 runs with b1 <= 0.7 end in inverted elements where the
// front folds onto the bed (no contact involved), and b1 = 1.3 moves by 4.9 mm at dt / 2.
//
// Measured (this setup, spacing 1 mm unless stated; run-out/W, wall height/H, slope [deg]):
//         |        a = 1 (run-out/W, wall/H, slope)           | a = 0.5 (run-out/W, slope)
//  b1  phi | dt              dt/2            h/2 = 0.5 mm    | dt         dt/2       h/2
//  0.5 20.7| 1.04 .874 19.1  0.86 .876 19.4  (run fails)     | .435 18.3  .443 18.5  .498 19.6
//  0.7 29.7| 0.69 .940 22.5  0.58 .945 22.4  0.85 .947 23.6  | .344 22.4  .325 23.3  .392 23.0
//  0.9 39.5| 0.56 .984 24.4  0.52 .985 25.6  0.73 .983 27.1  | .309 25.3  .294 26.9  (fails)
// (at a = 0.5 the wall height is 0.998 H in every run). Scatter under a 1e-6 relative change of
// g: at a = 1 run-out/W +-0.035, +-0.02, +-0.005 and slope +-0.6, +-1, +-0.1 deg; at a = 0.5
// run-out/W +-0.01 and slope +-0.7 deg. So from b1 = 0.5 to 0.9 the run-out shrinks by 4.8 mm
// (a = 1) and 2.5 mm (a = 0.5) and the slope steepens by 5-7 degrees, against dt / 2 changes of
// 0.2-1.8 mm and 0.1-1.6 degrees, and h / 2 changes of 1.0-1.7 mm (a longer run-out on the finer
// lattice, for every b1) and 0.6-2.7 degrees. The orderings hold at every dt, h and perturbation
// tried; the closest pair is b1 = 0.7 / 0.9 at a = 0.5 (0.4-0.7 mm apart). On the 0.5 mm lattice
// 2 of the 6 runs end in inverted elements (fold-over of the front), so it is not in the test.
// The wall height moves with b1 only at a = 1. The failure planes from the toe, at 45 + phi / 2
// degrees, meet the top 4.7-6.9 mm behind the face: 3-5 mm from the wall at a = 1, where the top
// at the wall then drops by 0.2-1.3 mm as the scarp retreats, and 13-15 mm from it at a = 0.5,
// where it stays in place, as in the low-aspect collapses of Lajeunesse et al. 2005.
// Slope and phi: a deposit at rest cannot stand steeper than phi. The weakest powder's slope is
// phi within 1-2 degrees (19-20 against 20.7): its deposit is at the limit. The rougher powders'
// deposits are well below phi (22-27 against 29.7 and 39.5): they stop by dissipating the run's
// momentum, not at the limit angle.
// Dissipation. Plastic flow dissipates most of the potential energy, but the deposit then rings
// elastically (E = 0.1 MPa; powder_at_rest explains why Bossak alone does not damp that ring at
// this dt). As in powder_at_rest we add Rayleigh mass damping, here light: a = 10 1/s. It is a
// drag a v per unit mass: at the collapse speeds (~ 0.6 sqrt(g H)) it is ~ 20 % of g, so it
// shortens the run-out somewhat, equally for all cases (a bias of the absolute figures, not of
// the orderings asserted); over 0.6 s it damps the ring by exp(-a t / 2) ~ 0.05.
//
// Measurements, at the end of the run (column particles only: the bed is not measured):
//  - run-out: max x of the powder minus W; normalised run-out (x_max - W) / W;
//  - final height at the wall: top of the powder in the first 1-spacing column of the profile;
//  - slope angle: least-squares line through the free-surface profile (top of the powder in
//    bins of one spacing) where the height is between 10 % and 90 % of the wall height;
//  - final and peak max particle speed.
// Grains that detach (free particles) are counted and reported, not measured.
// Assertions, every case at dt and at dt / 2: the plausibility orderings as trends over the three
// b1 (run-out decreasing, slope increasing at each aspect) and over the aspects (longer
// normalised run-out at a = 1 than at 0.5, at equal b1); the b1 effect resolved (run-out at
// b1 = 0.5 exceeds that at 0.9 by more than two spacings, twice the dt / 2 tolerance); stopping
// (final max speed < 1 % of sqrt(g H)); the collapse itself (run-out > 2 spacings); slope <= phi
// + 5 degrees (the fit's resolution); peak speed below sqrt(2 g H), the speed of free fall from
// the top (measured peaks are 0.5-0.8 sqrt(g H); a grain goes faster only if energy is gathered
// into it from others, which is what the contact bursts above did, at 10-100 sqrt(g H)); the
// particle mass (exact); and dt / 2 against dt within one spacing / 5 degrees for b1 = 0.9 at
// both aspects.
// Margins. Stopping is closest at b1 = 0.5, a = 1: a few particles at the toe keep rattling at
// 1-6 mm/s (remeshing), so the final max speed is 0.15-0.6 % of sqrt(g H) against the 1 % limit,
// and its maximum over the last 0.1 s is 0.5-0.7 % (1.9 % in 1 sample of 4).
// CSV: per case the time history of the max speed and the front position, and the final
// free-surface profile; summary.csv with every case.
#include "pfem/model/model.hpp"
#include "validation_support.hpp"

#include <algorithm>
#include <chrono>
#include <map>

using namespace pfem;
using nlohmann::json;

namespace {

constexpr double kG = 9810.0;                  // mm/s^2
constexpr double kH = 10.0, kS = 1.0;          // column height, particle spacing (mm)
constexpr double kRho0 = 3.4, kRhoRef = 7.85;  // g/cm^3
constexpr double kE = 0.1, kNu = 0.3;          // MPa, -
constexpr double kDt = 5e-4;                   // s, as powder_at_rest
constexpr double kEnd = 0.6;                   // s
constexpr double kDamping = 10.0;              // 1/s, Rayleigh mass damping (header)
constexpr double kBedReach = 30.0;             // mm of bed beyond the column (3 H)

// Drucker-Prager slope b1 -> plane-strain friction angle, sin(phi) = b1 / sqrt(2) (header).
double friction_angle_deg(double b1) { return std::asin(b1 / std::sqrt(2.0)) * 180.0 / M_PI; }

json powder_material(double b1) {
  return {{"type", "powder_flow"},  {"E", kE},         {"nu", kNu},
          {"density", kRho0},       {"reference_density", kRhoRef},
          {"b1", b1},               {"b2", 1e-5},      {"s1_coefficient", 0.0075},
          {"s1_exponent", 5.2},     {"s2", 1.0},       {"gamma", 0.9},
          {"xi", 0.9}};
}

// One body: the column [0, w] x [0, kH] standing on a bed (two particle rows, y = -kS and 0,
// from x = 0 to w + kBedReach) whose particles are fixed. Particles with y0 <= 0 are the floor,
// the others the column. Symmetry plane x = 0: u_x = 0 on the column's particles there.
json collapse_case(double b1, double w, double dt) {
  const double bed = w + kBedReach;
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
         {"geometry",
          {{"polygon", {{0.0, -kS}, {bed, -kS}, {bed, 0.0}, {w, 0.0}, {w, kH}, {0.0, kH}}},
           {"spacing", kS},
           {"fill", "regular"}}}}}},
      {"boundary_conditions",
       {{{"select", {{"box", {-kS, -2 * kS, bed + kS, 0.25 * kS}}}}, {"type", "fixed"}},
        {{"select", {{"box", {-0.25 * kS, 0.25 * kS, 0.25 * kS, kH + kS}}}},
         {"type", "fixed"},
         {"components", {"x"}}}}},
      {"output", {{"vtu", false}, {"progress", false}}}};
}

bool is_floor(const Particles& P, int32_t i) { return P.x0[i].y() < 0.25 * kS; }

struct Result {
  double b1 = 0, w = 0, dt = 0;
  double runout = 0, wall_height = 0, slope_deg = 0, vmax_end = 0, vmax_peak = 0;
  double mass_end = 0, mass_start = 0, seconds = 0;
  int slope_points = 0;
  std::size_t detached_max = 0, detached_end = 0;  // free (detached) particles
  bool completed = false;
  std::string message;
  double aspect() const { return kH / w; }
};

// Top of the column's powder in bins of one spacing from the symmetry plane.
std::vector<double> surface_profile(const Simulation& sim) {
  const Particles& P = sim.model().particles;
  std::vector<double> top;
  for (int32_t i : sim.model().bodies[0].particles) {
    if (is_floor(P, i) || P.is_free[i]) continue;  // detached grains are not part of the deposit
    const int bin = std::max(0, int(std::floor(P.x[i].x() / kS)));
    if (bin >= int(top.size())) top.resize(bin + 1, -1.0);
    top[bin] = std::max(top[bin], P.x[i].y());
  }
  return top;
}

Result run_case(double b1, double w, double dt = kDt) {
  Result res;
  res.b1 = b1, res.w = w, res.dt = dt;
  const auto t0 = std::chrono::steady_clock::now();
  const CaseConfig cfg = validation::case_from_json(collapse_case(b1, w, dt));
  std::vector<std::array<double, 3>> history;  // t, max speed, front x
  std::vector<double> profile;
  std::size_t particles = 0;
  const RunResult r = validation::run_quiet(cfg, [&](const Simulation& sim, const StepReport&) {
    const Particles& P = sim.model().particles;
    const auto& ids = sim.model().bodies[0].particles;
    double vmax = 0, xmax = -1e300, mass = 0;
    std::size_t detached = 0, column = 0;
    for (int32_t i : ids) {
      mass += P.mass[i];
      if (is_floor(P, i)) continue;
      ++column;
      // Grains that leave the body are free particles in ballistic flight (not meshed):
      // reported, but not part of the deposit.
      if (P.is_free[i]) {
        ++detached;
        continue;
      }
      vmax = std::max(vmax, P.v[i].norm()), xmax = std::max(xmax, P.x[i].x());
    }
    particles = column;
    res.detached_max = std::max(res.detached_max, detached);
    res.detached_end = detached;
    history.push_back({sim.time(), vmax, xmax});
    res.vmax_peak = std::max(res.vmax_peak, vmax);
    res.vmax_end = vmax, res.runout = xmax - w, res.mass_end = mass;
    profile = surface_profile(sim);
  });
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  res.completed = r.completed, res.message = r.message, res.mass_start = r.initial_mass;
  validation::print_run_summary(fmt::format("b1 = {}, W = {}, dt = {}", b1, w, dt), particles, r,
                                res.seconds);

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

  fmt::print("  b1 = {}, a = {}, dt = {}: run-out {:.3f} mm, wall height {:.3f} mm, slope {:.2f} "
             "deg ({} pts), final vmax {:.3g} mm/s (peak {:.3g})\n",
             b1, res.aspect(), dt, res.runout, res.wall_height, res.slope_deg, res.slope_points,
             res.vmax_end, res.vmax_peak);
  const std::string tag = dt == kDt ? fmt::format("b1_{}_a_{}", b1, res.aspect())
                                    : fmt::format("b1_{}_a_{}_dt_{}", b1, res.aspect(), dt);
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
  const std::vector<double> b1s = {0.5, 0.7, 0.9};  // phi = 20.7, 29.7, 39.5 degrees
  const std::vector<double> widths = {20.0, 10.0};  // aspect a = H / W = 0.5, 1
  // Every case at dt and at dt / 2 (the orderings must hold at both).
  std::map<std::pair<double, double>, Result> res, half;
  for (double w : widths)
    for (double b1 : b1s) {
      res[{b1, w}] = run_case(b1, w);
      half[{b1, w}] = run_case(b1, w, 0.5 * kDt);
    }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  table.note("total run time [s]", seconds);

  std::ofstream csv(validation::output_dir() / "summary.csv");
  csv << "b1,phi_deg,aspect,dt_s,runout_mm,runout_over_W,wall_height_mm,slope_deg,"
         "final_vmax_mm_s,peak_vmax_mm_s\n";
  for (const auto* set : {&res, &half})
    for (const auto& [key, r] : *set) {
      ASSERT_TRUE(r.completed) << "b1 = " << r.b1 << ", W = " << r.w << ", dt = " << r.dt << ": "
                               << r.message;
      csv << fmt::format("{},{:.4g},{},{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g}\n", r.b1,
                         friction_angle_deg(r.b1), r.aspect(), r.dt, r.runout, r.runout / r.w,
                         r.wall_height, r.slope_deg, r.vmax_end, r.vmax_peak);
      const std::string tag = fmt::format("b1 = {}, a = {}{}", r.b1, r.aspect(),
                                          r.dt == kDt ? "" : ", dt / 2");
      const double vref = std::sqrt(kG * kH);
      table.note(tag + ": run-out x_max - W [mm]", r.runout);
      table.note(tag + ": normalised run-out / W", r.runout / r.w);
      table.note(tag + ": final height at the wall / H", r.wall_height / kH);
      table.note(tag + ": slope angle 10-90 % [deg]", r.slope_deg);
      table.note(tag + ": profile points in the slope fit", r.slope_points);
      table.note(tag + ": peak max speed / sqrt(g H)", r.vmax_peak / vref);
      table.note(tag + ": detached (free) particles, max over the run", double(r.detached_max));
      table.note(tag + ": detached (free) particles at the end", double(r.detached_end));
      // Stopping: the criterion.
      EXPECT_TRUE(table.check_abs(tag + ": final max speed / sqrt(g H)", r.vmax_end / vref, 0.0,
                                  0.01));
      // No energy from nowhere: released from rest, a grain moves slower than free fall from the
      // top of the column, sqrt(2 g H) (header).
      EXPECT_TRUE(table.check_abs(tag + ": peak speed below free fall sqrt(2 g H)",
                                  r.vmax_peak < std::sqrt(2 * kG * kH) ? 1.0 : 0.0, 1.0, 0.0));
      // Particle masses are fixed at t = 0: exact up to the summation round-off.
      EXPECT_TRUE(table.check_rel(tag + ": particle mass, end vs start", r.mass_end, r.mass_start,
                                  1e-12));
      // The column must actually collapse (else the orderings compare elastic spreading): the
      // front runs out by more than two particle spacings, against an elastic bulge of
      // nu rho0 g H W / E ~ 0.1 mm.
      EXPECT_TRUE(table.check_abs(tag + ": column collapsed (run-out > 2 spacings)",
                                  r.runout > 2 * kS ? 1.0 : 0.0, 1.0, 0.0));
      // A deposit at rest cannot be steeper than the friction angle (header); 5 degrees is the
      // resolution of the profile fit (one spacing over the ~10 mm slope).
      EXPECT_TRUE(table.check_abs(
          fmt::format("{}: slope <= phi = {:.1f} deg (+ 5 deg fit resolution)", tag,
                      friction_angle_deg(r.b1)),
          r.slope_deg <= friction_angle_deg(r.b1) + 5.0 ? 1.0 : 0.0, 1.0, 0.0));
    }
  // dt / 2 against dt, absolute, for the roughest powder at each aspect (the collapse with the
  // least flow, the IMPL-EX onset of flow of theory note D15 being what depends on dt). The
  // deposit is measured on a particle lattice of spacing kS, so run-out and wall height are
  // resolved to about one spacing; IMPL-EX is first order in dt. Tolerance: one spacing for
  // run-out and wall height, 5 degrees for the slope (a one-spacing change of the wall height
  // over the ~H-long slope). The long, fast flows of the weaker powders at a = 1 move by up to
  // 2 spacings at dt / 2 (header); for them the test asks that the b1 trend hold at both dt.
  for (double w : widths) {
    const Result& full = res[{b1s.back(), w}];
    const Result& h2 = half[{b1s.back(), w}];
    const std::string tag = fmt::format("b1 = {}, a = {}: dt / 2 vs dt", b1s.back(), kH / w);
    EXPECT_TRUE(table.check_abs(tag + ": run-out [mm]", h2.runout, full.runout, kS));
    EXPECT_TRUE(table.check_abs(tag + ": wall height [mm]", h2.wall_height, full.wall_height, kS));
    EXPECT_TRUE(table.check_abs(tag + ": slope [deg]", h2.slope_deg, full.slope_deg, 5.0));
  }
  // Plausibility orderings, at dt and at dt / 2. Each is a strict inequality between two
  // computed figures: no reference number, the physics fixes the sign (larger friction ->
  // shorter run-out, steeper deposit; taller column -> more potential energy per unit footprint
  // -> longer normalised run-out, as in the granular-collapse experiments of Lube et al. 2005 /
  // Lajeunesse et al. 2005). Three b1 make each a trend over two steps.
  for (const auto* set : {&res, &half}) {
    const std::string step = set == &res ? "" : " (dt / 2)";
    for (double w : widths) {
      const std::string tag = fmt::format("a = {}{}", kH / w, step);
      for (std::size_t k = 0; k + 1 < b1s.size(); ++k) {
        const Result& lo = set->at({b1s[k], w});
        const Result& hi = set->at({b1s[k + 1], w});
        const std::string pair = fmt::format("{}: b1 {} -> {}", tag, b1s[k], b1s[k + 1]);
        EXPECT_TRUE(table.check_abs(pair + ": run-out decreases",
                                    hi.runout < lo.runout ? 1.0 : 0.0, 1.0, 0.0));
        EXPECT_TRUE(table.check_abs(pair + ": slope increases",
                                    hi.slope_deg > lo.slope_deg ? 1.0 : 0.0, 1.0, 0.0));
      }
      // The b1 effect is resolved: from b1 = 0.5 to 0.9 the run-out shrinks by more than two
      // spacings, twice the dt / 2 tolerance above.
      const Result& weak = set->at({b1s.front(), w});
      const Result& rough = set->at({b1s.back(), w});
      EXPECT_TRUE(table.check_abs(
          fmt::format("{}: run-out(b1 {}) - run-out(b1 {}) > 2 spacings", tag, b1s.front(),
                      b1s.back()),
          weak.runout - rough.runout > 2 * kS ? 1.0 : 0.0, 1.0, 0.0));
    }
    for (double b1 : b1s) {
      const Result& a05 = set->at({b1, widths[0]});
      const Result& a1 = set->at({b1, widths[1]});
      EXPECT_TRUE(table.check_abs(
          fmt::format("b1 = {}{}: run-out/W(a = 1) > run-out/W(a = 0.5)", b1, step),
          a1.runout / a1.w > a05.runout / a05.w ? 1.0 : 0.0, 1.0, 0.0));
    }
  }
}
