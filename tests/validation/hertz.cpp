// validation.hertz — SPEC §5 table: Hertz contact of a steel cylinder on an aluminium block,
// frictionless, plane strain. Half model by symmetry (x >= 0, u_x = 0 on x = 0 for both bodies):
// the right half of a disc of radius R = 50 mm resting on the block at the origin, loaded by a
// point force at the top of the disc on the axis, block bottom clamped, 10 ramped quasi-static
// increments. The contact pressure on the block is compared with Hertz's line-contact solution
// (Johnson, Contact Mechanics, §4.2):
//   E* = 2 E1 E2 / (E2 (1 - nu1^2) + E1 (1 - nu2^2)),   a = sqrt(8 F R / (pi E*)),
//   p_max = sqrt(F E* / (2 pi R)),   p(x) = p_max sqrt(1 - (x/a)^2),
// F being the load per unit thickness of the FULL cylinder (twice the half-model force).
#include "pfem/model/model.hpp"
#include "validation_support.hpp"

#include <algorithm>
#include <chrono>
#include <vector>

using namespace pfem;
using nlohmann::json;

namespace {

constexpr double kR = 50.0;                 // mm, cylinder radius
constexpr double kE1 = 210000, kNu1 = 0.3;  // steel cylinder
constexpr double kE2 = 70000, kNu2 = 0.3;   // aluminium block
constexpr double kF = 35000.0;              // N per mm thickness, full cylinder
constexpr double kKn = 1e6;                 // MPa, normal penalty
// Spacing along the contact zone. The penalty lets the bodies overlap by sigma_N h_c / K_N, so
// the required max penetration of 1e-3 mm at p_max = 3585 MPa needs h_c < 0.28 mm. Finer still
// because the outermost loaded node carries an exaggerated nodal pressure (its force is divided
// by half of one edge only, see the report): its weight in the RMS over x < a falls like
// sqrt(h / a), and at h = 0.25 mm it alone pushed the RMS to 6 % of p_max. 0.1 mm gives 62 nodes
// over the half-width and still runs in a few seconds thanks to the grading.
constexpr double kHc = 0.1;
// Spacing growth away from the contact zone (mm per mm), capped at kMaxBlock / kMaxCylinder.
constexpr double kGrowth = 0.1, kMaxBlock = 8.0, kMaxCylinder = 6.0;

struct HertzRef {
  double e_star, a, p_max;
};

HertzRef hertz() {
  HertzRef h;
  h.e_star = 2 * kE1 * kE2 / (kE2 * (1 - kNu1 * kNu1) + kE1 * (1 - kNu2 * kNu2));
  h.a = std::sqrt(8 * kF * kR / (M_PI * h.e_star));
  h.p_max = std::sqrt(kF * h.e_star / (2 * M_PI * kR));
  return h;
}

struct ProfilePoint {
  double x, p;
};

struct HertzRun {
  bool completed = false;
  std::string message;
  std::vector<ProfilePoint> block, cylinder;  // contact nodes (current x), sorted by x
  double max_penetration = 0;
  double block_force = 0;  // vertical contact force on the block top
  std::size_t particles = 0, increments = 0;
  double seconds = 0;
  std::vector<std::array<double, 4>> history;  // per increment: t, load factor, a_fit, p_peak
};

// Case for a half block W x H (x in [0, W], y in [-H, 0]).
json hertz_case(double W, double H) {
  const HertzRef ref = hertz();
  // The right half of the disc, counter-clockwise from the contact point: 720 pieces over the
  // half circle, so that the polygon's own chord error (~1e-4 mm) is far below the gaps that
  // matter (a^2 / 2R = 0.39 mm at the contact edge).
  json disc = json::array();
  const int n = 720;
  for (int k = 0; k <= n; ++k) {
    const double t = -M_PI / 2 + M_PI * k / n;
    const double x = (k == 0 || k == n) ? 0.0 : kR * std::cos(t);
    disc.push_back({x, kR + kR * std::sin(t)});
  }
  // Fine along the contact zone (up to 1.4 a, beyond the contact edge), coarsening away from it.
  const double xc = 1.4 * ref.a;
  const double yc = kR - std::sqrt(kR * kR - xc * xc);  // the arc's height at xc
  json j = {
      {"title", "Hertz cylinder on block"},
      {"analysis", {{"type", "plane_strain"}, {"thickness", 1.0}}},
      {"time", {{"scheme", "quasi_static"}, {"dt", 0.1}, {"end_time", 1.0}}},
      {"materials",
       {{"steel", {{"E", kE1}, {"nu", kNu1}, {"density", 7.85}}},
        {"aluminium", {{"E", kE2}, {"nu", kNu2}, {"density", 2.7}}}}},
      {"bodies",
       {{{"name", "cylinder"},
         {"material", "steel"},
         {"geometry",
          {{"polygon", disc},
           {"spacing_field",
            {{"segment", {0.0, 0.0, xc, yc}},
             {"min", kHc},
             {"growth", kGrowth},
             {"max", kMaxCylinder}}}}}},
        {{"name", "block"},
         {"material", "aluminium"},
         {"geometry",
          {{"rectangle", {0.0, -H, W, 0.0}},
           {"spacing_field",
            {{"segment", {0.0, 0.0, xc, 0.0}},
             {"min", kHc},
             {"growth", kGrowth},
             {"max", kMaxBlock}}}}}}}},
      {"boundary_conditions",
       {// Symmetry plane x = 0 of both bodies.
        {{"select", {{"segment", {0.0, -H, 0.0, 2 * kR}}}},
         {"type", "fixed"},
         {"components", {"x"}}},
        // Clamped block bottom.
        {{"select", {{"segment", {0.0, -H, W, -H}}}}, {"type", "fixed"}}}},
      {"loads",
       {{{"type", "point_force"},
         {"select", {{"body", "cylinder"}, {"nearest", {0.0, 2 * kR}}}},
         {"value", {0.0, -0.5 * kF}},  // half model: half of the line load
         {"ramp", {{0.0, 0.0}, {1.0, 1.0}}}}}},
      {"contact",
       {{"pairs",
         {{{"bodies", {"cylinder", "block"}},
           {"normal_penalty", kKn},
           {"shrink_factor", 0.25},
           {"friction", {{"law", "frictionless"}}}}}}}},
      {"output", {{"progress", false}, {"vtu", false}}},
  };
  return j;
}

struct ProfileFit {
  double a_fit = 0;   // half-width from the least-squares fit of p^2 = A - B x^2
  double p_fit = 0;   // sqrt(A)
  double a_zero = 0;  // where the linearly interpolated pressure first reaches zero
  double p_peak = 0;  // pressure at the axis node (x = 0)
};

// The Hertz profile is p^2 = p_max^2 (1 - x^2 / a^2): linear in x^2. The fit uses the loaded
// nodes except the outermost one, whose tributary length straddles the contact edge (its
// pressure is a force over a partly unloaded length).
ProfileFit fit_profile(const std::vector<ProfilePoint>& prof) {
  ProfileFit f;
  if (prof.empty()) return f;
  f.p_peak = prof.front().p;
  std::size_t last = 0;  // last node with a positive pressure
  while (last + 1 < prof.size() && prof[last + 1].p > 0) ++last;
  f.a_zero = last + 1 < prof.size() ? prof[last + 1].x : prof[last].x;
  double s1 = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t k = 0; k < last; ++k) {
    const double X = prof[k].x * prof[k].x, Y = prof[k].p * prof[k].p;
    s1 += 1, sx += X, sy += Y, sxx += X * X, sxy += X * Y;
  }
  const double det = s1 * sxx - sx * sx;
  if (s1 < 3 || det <= 0) return f;
  const double slope = (s1 * sxy - sx * sy) / det, A = (sy - slope * sx) / s1;
  if (A > 0 && slope < 0) {
    f.p_fit = std::sqrt(A);
    f.a_fit = std::sqrt(A / -slope);
  }
  return f;
}

HertzRun run_hertz(double W, double H, const std::string& tag) {
  const auto t0 = std::chrono::steady_clock::now();
  const CaseConfig cfg = validation::case_from_json(hertz_case(W, H));
  HertzRun out;
  const int cyl = 0, blk = 1;
  auto sample = [&](const Simulation& sim, const StepReport&) {
    const Particles& P = sim.model().particles;
    out.particles = P.size();
    out.block.clear();
    out.cylinder.clear();
    out.block_force = 0;
    for (std::size_t i = 0; i < P.size(); ++i) {
      const bool top = P.body[i] == blk && std::abs(P.x0[i].y()) < 1e-9;
      // Cylinder nodes on the arc near the contact (not the axis edge above the contact point);
      // they lie on the 720-gon's chords, within 1.2e-4 mm of the circle.
      const bool bottom = P.body[i] == cyl && P.x0[i].y() < 1.0 &&
                          std::abs((P.x0[i] - Vec2(0, kR)).norm() - kR) < 1e-3;
      if (!(top || bottom) || !P.on_boundary[i]) continue;
      (top ? out.block : out.cylinder).push_back({P.x[i].x(), P.contact_pressure[i]});
    }
    for (auto* v : {&out.block, &out.cylinder})
      std::sort(v->begin(), v->end(), [](const auto& a, const auto& b) { return a.x < b.x; });
    // Resultant of the pressure on the block (trapezoidal; plane strain, thickness 1).
    for (std::size_t k = 0; k + 1 < out.block.size(); ++k)
      out.block_force +=
          0.5 * (out.block[k].p + out.block[k + 1].p) * (out.block[k + 1].x - out.block[k].x);
    out.max_penetration = std::max(out.max_penetration, sim.contact_stats().max_penetration);
    ++out.increments;
    const ProfileFit fit = fit_profile(out.block);
    // The ramp [[0, 0], [1, 1]] makes the load factor equal to t.
    out.history.push_back({sim.time(), sim.time(), fit.a_fit, fit.p_peak});
  };
  RunOptions opt;
  opt.progress = false;
  opt.quiet = true;
  const RunResult r = run_simulation(cfg, opt, sample);
  out.completed = r.completed;
  out.message = r.message;
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  fmt::print(
      "run {}: {} particles, {} increments ({} cutbacks, {} Newton iterations), {:.1f} s{}\n", tag,
      out.particles, r.increments, r.cutbacks, r.newton_iterations, out.seconds,
      r.completed ? "" : ", FAILED: " + r.message);
  return out;
}

}  // namespace

TEST(Validation, Hertz) {
  validation::ResultTable table;
  const HertzRef ref = hertz();
  // The formulas must reproduce the textbook figures quoted in SPEC §5 (6.21 mm, 3585 MPa) to
  // their printed precision.
  table.note("E* = 2 E1 E2 / (E2 (1 - nu1^2) + E1 (1 - nu2^2)) [MPa]", ref.e_star);
  EXPECT_TRUE(
      table.check_abs("Hertz half-width a from the formula [mm] (SPEC: 6.21)", ref.a, 6.21, 0.005));
  EXPECT_TRUE(
      table.check_abs("Hertz p_max from the formula [MPa] (SPEC: 3585)", ref.p_max, 3585, 0.5));

  const HertzRun small = run_hertz(100, 50, "block 100 x 50");
  const HertzRun large = run_hertz(200, 100, "block 200 x 100");
  ASSERT_TRUE(small.completed) << small.message;
  ASSERT_TRUE(large.completed) << large.message;

  std::ofstream csv(validation::output_dir() / "pressure_profile.csv");
  csv << "block,body,x_mm,p_computed_MPa,p_hertz_MPa\n";
  auto hertz_p = [&](double x) {
    return std::abs(x) < ref.a ? ref.p_max * std::sqrt(1 - (x / ref.a) * (x / ref.a)) : 0.0;
  };
  for (const auto& [name, run] :
       {std::pair<const char*, const HertzRun*>{"100x50", &small}, {"200x100", &large}}) {
    for (const auto& q : run->block)
      csv << name << ",block," << q.x << "," << q.p << "," << hertz_p(q.x) << "\n";
    for (const auto& q : run->cylinder)
      csv << name << ",cylinder," << q.x << "," << q.p << "," << hertz_p(q.x) << "\n";
  }

  // Along the ramp Hertz gives a ~ sqrt(F) and p_max ~ sqrt(F) (reported, not asserted: at the
  // first increments the contact spans only a few nodes).
  std::ofstream hist(validation::output_dir() / "load_history.csv");
  hist << "t,F_full_N_per_mm,a_fit_mm,a_hertz_mm,p_peak_MPa,p_hertz_MPa\n";
  for (const auto& h : large.history) {
    const double F = kF * h[1];
    hist << h[0] << "," << F << "," << h[2] << "," << ref.a * std::sqrt(h[1]) << "," << h[3] << ","
         << ref.p_max * std::sqrt(h[1]) << "\n";
  }

  const ProfileFit fs = fit_profile(small.block), fl = fit_profile(large.block);
  table.note("block 100x50: half-width a from the fit [mm]", fs.a_fit);
  table.note("block 100x50: peak pressure at x = 0 [MPa]", fs.p_peak);
  table.note("block 100x50: particles", double(small.particles));
  table.note("block 100x50: run time [s]", small.seconds);
  table.note("block 200x100: particles", double(large.particles));
  table.note("block 200x100: run time [s]", large.seconds);

  // Hertz assumes half-spaces; doubling the block must not move the result (below 1 %), or the
  // block is too small for the comparison.
  EXPECT_TRUE(table.check_rel("half-width: 100x50 vs 200x100 block", fs.a_fit, fl.a_fit, 0.01));
  EXPECT_TRUE(
      table.check_rel("peak pressure: 100x50 vs 200x100 block", fs.p_peak, fl.p_peak, 0.01));

  // Against Hertz, on the larger block. 3 %: linear triangles at h = a/62 resolve the
  // elliptical profile to well under a percent (a refinement study h = 0.5 ... 0.09 mm moved a
  // and p_max by about 1 %); the rest is the finite a/R = 0.12 (Hertz is the a/R -> 0 limit, and
  // the run is geometrically nonlinear, with strains of ~5 % in the block) and the penalty
  // compliance.
  EXPECT_TRUE(
      table.check_rel("contact half-width a (fit of p^2 vs x^2) [mm]", fl.a_fit, ref.a, 0.03));
  table.note("contact half-width: first node with p = 0 [mm]", fl.a_zero);
  EXPECT_TRUE(table.check_rel("peak contact pressure (node on the axis) [MPa]", fl.p_peak,
                              ref.p_max, 0.03));
  table.note("peak pressure from the fit [MPa]", fl.p_fit);

  double sq = 0;
  int count = 0;
  for (const auto& q : large.block)
    if (q.x < ref.a) sq += std::pow(q.p - hertz_p(q.x), 2), ++count;
  ASSERT_GT(count, 10);
  const double rms = std::sqrt(sq / count);
  // 5 % of p_max over the contact: the profile error is largest at the edge, where the square
  // root's infinite slope is cut off by one element (and the edge node's pressure is inflated).
  EXPECT_TRUE(
      table.check_abs("RMS pressure error over x < a, / p_max", rms / ref.p_max, 0.0, 0.05));
  table.note("contact nodes with x < a", count);
  {
    // The same RMS without the outermost loaded node, to show how much of it is the edge node.
    std::size_t last = 0;
    while (last + 1 < large.block.size() && large.block[last + 1].p > 0) ++last;
    double sq2 = 0;
    int n2 = 0;
    for (std::size_t k = 0; k < last; ++k)
      if (large.block[k].x < ref.a)
        sq2 += std::pow(large.block[k].p - hertz_p(large.block[k].x), 2), ++n2;
    if (n2 > 0)
      table.note("RMS error without the outermost loaded node, / p_max",
                 std::sqrt(sq2 / n2) / ref.p_max);
    table.note("outermost loaded node: x [mm]", large.block[last].x);
    table.note("outermost loaded node: p [MPa]", large.block[last].p);
    table.note("outermost loaded node: Hertz p [MPa]", hertz_p(large.block[last].x));
  }

  // The cylinder side carries the same pressure (action and reaction through the interface).
  const ProfileFit fc = fit_profile(large.cylinder);
  table.note("cylinder side: peak pressure at x = 0 [MPa]", fc.p_peak);
  table.note("cylinder side: half-width a from the fit [mm]", fc.a_fit);
  double sqc = 0;
  int countc = 0;
  for (const auto& q : large.cylinder)
    if (q.x < ref.a) sqc += std::pow(q.p - hertz_p(q.x), 2), ++countc;
  if (countc > 0)
    table.note("cylinder side: RMS pressure error over x < a, / p_max",
               std::sqrt(sqc / countc) / ref.p_max);

  // Equilibrium: the nodal pressures integrate (trapezoidal rule) to the applied half load; 2 %
  // covers the quadrature of the square-root edge over one element.
  EXPECT_TRUE(table.check_rel("contact force on the block [N]", large.block_force, 0.5 * kF, 0.02));
  // Penalty compliance: penetration = sigma_N h_c / K_N ~ 3585 * 0.1 / 1e6 = 0.36e-3 mm.
  EXPECT_TRUE(table.check_abs("max penetration [mm]", large.max_penetration, 0.0, 1e-3));
  table.note("max penetration / (p_max h_c / K_N)",
             large.max_penetration / (ref.p_max * kHc / kKn));
}
