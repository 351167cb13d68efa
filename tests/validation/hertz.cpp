// validation.hertz — SPEC §5 table: Hertz contact of a steel cylinder on an aluminium block,
// frictionless, plane strain. Half model by symmetry (x >= 0, u_x = 0 on x = 0 for both bodies):
// the right half of a disc of radius R = 50 mm resting on the block at the origin, loaded by a
// point force at the top of the disc on the axis, block bottom clamped, 10 ramped quasi-static
// increments. The contact pressure on the block is compared with Hertz's line-contact solution
// (Johnson, Contact Mechanics, §4.2):
//   E* = 2 E1 E2 / (E2 (1 - nu1^2) + E1 (1 - nu2^2)),   a = sqrt(8 F R / (pi E*)),
//   p_max = sqrt(F E* / (2 pi R)),   p(x) = p_max sqrt(1 - (x/a)^2),
// F being the load per unit thickness of the FULL cylinder (twice the half-model force).
// Data, case, Hertz formulas and profile fit are shared with validation.hertz_friction
// (hertz_setup.hpp).
#include "hertz_setup.hpp"
#include "pfem/model/model.hpp"
#include "validation_support.hpp"

#include <algorithm>
#include <chrono>
#include <vector>

using namespace pfem;
using nlohmann::json;

namespace {

namespace hz = validation::hertz;
using hz::kF;
using hz::kHc;
using hz::kKn;
using hz::kR;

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

HertzRun run_hertz(double W, double H, const std::string& tag) {
  const auto t0 = std::chrono::steady_clock::now();
  const CaseConfig cfg =
      validation::case_from_json(hz::case_json(W, H, "Hertz cylinder on block"));
  HertzRun out;
  const int cyl = hz::kCylinder, blk = hz::kBlock;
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
    const hz::ProfileFit fit = hz::fit_profile(out.block);
    // The ramp [[0, 0], [1, 1]] makes the load factor equal to t.
    out.history.push_back({sim.time(), sim.time(), fit.a_fit, fit.p_peak});
  };
  const RunResult r = validation::run_quiet(cfg, sample);
  out.completed = r.completed;
  out.message = r.message;
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  validation::print_run_summary(tag, out.particles, r, out.seconds);
  return out;
}

}  // namespace

TEST(Validation, Hertz) {
  validation::ResultTable table;
  const hz::Reference ref = hz::reference();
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
  auto hertz_p = [&](double x) { return hz::pressure(ref, x); };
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

  const hz::ProfileFit fs = hz::fit_profile(small.block), fl = hz::fit_profile(large.block);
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
    const std::size_t last = hz::outermost_loaded(large.block);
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
  const hz::ProfileFit fc = hz::fit_profile(large.cylinder);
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
