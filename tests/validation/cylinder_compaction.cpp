// validation.cylinder_compaction — SPEC §6.4 (monograph §A.4.2): the calibration test, pure
// compaction of an axisymmetric powder cylinder in a rigid die.
//
// Iron powder (Sint D-10) with the powder_cap model and the SPEC §6.2 / Cuadro 4.7 data, density
// 3.4 -> 7.45 g/cm^3 by an upper punch travel of 9.08 mm in 48 s, lower punch and die fixed.
// Mass balance fixes the height: H0 (1 - 3.4 / 7.45) = 9.08 mm, so H0 = 16.70 mm; the radius is
// taken equal (slenderness H0 / R = 1). Rigid tools: upper punch, lower punch, die wall; u_r = 0
// on the axis. Quasi-static (48 s of slow pressing).
//
// Checks:
//  1. mass balance: the mean density m / (pi R^2 H(t)) ends at 7.45 g/cm^3 (0.5 %: the punch
//     travel and H0 are given to 3-4 digits) and the particle masses are constant (exact);
//  2. frictionless die: the density field is homogeneous, std / mean of the particle densities
//     < 1 % at every stage (issue text), since without wall friction uniaxial compaction is a
//     homogeneous state;
//  3. upper / lower punch force ratio > 0.95 along the whole curve (issue text): without wall
//     friction the die wall carries no axial force;
//  4. the pressure-density curve (punch pressure vs mean density) is written as CSV and follows
//     the cap: for uniaxial strain on the cap the axial stress is fixed by s1(eta_bar), reported
//     next to the s1 law;
//  5. with Norton-Hoff wall friction (second test): the ratio drops below the frictionless one,
//     the punch force difference is the axial force of the die wall (equilibrium of the powder),
//     and where the powder slides along the wall the wall traction obeys the friction law.
// Elasticity: E = 20000 MPa, not Cuadro 4.7's 0.1 MPa, with which the displacement-based cap
// model never reaches its cap (validation.matpoint_cap); rho_ref = 7.85 g/cm^3 (iron) is an
// assumption.
//
// Numerical set-up shared by both runs (both needed by the wall-friction run, see there):
//  - die spacing h/3: the die nodes must be at least as dense as the powder's wall nodes. With
//    wall friction the top layers compact most, and their axial spacing at the wall drops to
//    ~0.35 h. With a die node spacing of h, the powder's top corner node came to lie between
//    the lowest die node above it and the punch end; the gap triangle over that die segment then
//    has the punch end (a tool, no pair) as its apex, so the corner node had no element against
//    the die, lost its radial support and was squeezed out through the die line (t = 43 s).
//    A rigid tool has no unknowns, so the finer die costs nothing. In the frictionless run the
//    finer die also removes the corner's spurious axial die force (865 N at the end with h).
//  - time.predictor = "previous": each increment starts from the last one's velocities, which
//    the rate-type wall friction needs (see cylinder_case); in the frictionless run it only
//    saves Newton iterations (~230 for the 100 increments instead of ~590).
#include "pfem/model/model.hpp"
#include "validation_support.hpp"

#include <algorithm>
#include <chrono>
#include <numeric>

using namespace pfem;
using nlohmann::json;

namespace {

constexpr double kRho0 = 3.4, kRhoEnd = 7.45;  // g/cm^3
constexpr double kTravel = 9.08;               // mm
const double kH0 = kTravel / (1 - kRho0 / kRhoEnd);
const double kR = kH0;
constexpr double kDuration = 48.0;  // s
constexpr int kIncrements = 100;
// Powder elasticity and s1-law exponent (powder_material below; the viscous test derives the
// oedometric modulus and the hardening lag from them).
constexpr double kE = 20000.0, kNu = 0.3, kS1Exponent = 5.2;
const double kSpacing = kR / 16;  // 16 particles across the radius
const double kDieSpacing = kSpacing / 3;

// Wall friction: Norton-Hoff with alpha = 0, i.e. a Coulomb-like law whose coefficient falls from
// 0.2 at rest towards 0.1 over a sliding speed of 1 mm/s (docs/case-file.md, friction). The
// punch speed is V = 9.08 / 48 = 0.19 mm/s, so nu stays within 0.18-0.2. v_r = 1e-3 mm/s = V / 190
// is the speed below which the law sticks viscously: a stuck wall node creeps at most v_r.
constexpr double kMuStatic = 0.2, kMuDynamic = 0.1, kV0 = 1.0, kVr = 1e-3;

// The law's P_T / P_N at sliding speed v (docs/case-file.md: nu(v) times the smoothed sign
// v / sqrt(v^2 + v_r^2) for alpha = 0; no density sensitivity).
double friction_ratio(double v) {
  const double nu = kMuStatic + (kMuDynamic - kMuStatic) * (1 - std::exp(-v / kV0));
  return nu * v / std::sqrt(v * v + kVr * kVr);
}

// The powder: powder_cap with the SPEC §6.2 parameters (names as docs/case-file.md).
json powder_material(bool implex = false, double relaxation_time = 0);

json cylinder_case(bool wall_friction, bool implex = false, int increments = kIncrements,
                   double relaxation_time = 0) {
  const double s = kSpacing;
  json pair_defaults = {{"normal_penalty", 1e5}, {"shrink_factor", 0.25}};
  json die_pair = {{"bodies", {"powder", "die"}}};
  if (wall_friction)
    die_pair["friction"] = {{"law", "norton_hoff"},  {"mu_static", kMuStatic},
                            {"mu_dynamic", kMuDynamic}, {"velocity_scale", kV0},
                            {"exponent", 0.0},       {"velocity_regularisation", kVr}};
  const double gap = 0.0;
  return {
      {"title", wall_friction ? "cylinder compaction, wall friction" : "cylinder compaction"},
      {"analysis", {{"type", "axisymmetric"}}},
      // Predictor "previous": the Norton-Hoff stress depends on the sliding speed of the
      // increment, so the zero predictor (no motion) starts every increment with no wall
      // friction at all. Newton then has to rebuild 15-20 % of the punch force from the stiff
      // sticking branch of the smoothed sign, whose Newton iteration diverges for |v| >> v_r;
      // cut-backs do not help, since the lost friction does not shrink with dt (the run
      // stalled at t = 1.04 s with the zero predictor). Starting from the previous increment's
      // velocities keeps the wall friction of t_n. The frictionless run uses the same start.
      {"time",
       {{"scheme", "quasi_static"},
        {"dt", kDuration / increments},
        {"end_time", kDuration},
        {"predictor", "previous"}}},
      // The cap's corner/vertex tangents are soft and non-symmetric: without the line search the
      // full Newton step overshoots and inverts elements within the first increments.
      {"newton", {{"line_search", true}}},
      {"materials", {{"powder", powder_material(implex, relaxation_time)}}},
      {"bodies",
       {{{"name", "powder"},
         {"material", "powder"},
         {"geometry", {{"rectangle", {0.0, 0.0, kR, kH0}}, {"spacing", s}, {"fill", "regular"}}}}}},
      // Tool material on the LEFT of each outline as given.
      {"tools",
       {{{"name", "upper_punch"},
         {"closed", false},
         // The punches end just inside the die wall (a clearance of 2 % of h): an outline that
         // crossed the die line would cut the interface mesh at the corner.
         {"outline", {{0.0, kH0 + gap}, {kR - 0.02 * s, kH0 + gap}}},
         {"spacing", s},
         {"motion",
          {{"type", "displacement"}, {"table", {{0.0, 0.0, 0.0}, {kDuration, 0.0, -kTravel}}}}}},
        {{"name", "lower_punch"},
         {"closed", false},
         {"outline", {{kR - 0.02 * s, 0.0}, {0.0, 0.0}}},
         {"spacing", s}},
        {{"name", "die"},
         {"closed", false},
         {"outline", {{kR, kH0 + 2 * s}, {kR, -s}}},
         {"spacing", kDieSpacing}}}},
      {"contact",
       {{"defaults", pair_defaults},
        {"pairs",
         {{{"bodies", {"powder", "upper_punch"}}},
          {{"bodies", {"powder", "lower_punch"}}},
          die_pair}}}},
      {"boundary_conditions",
       {{{"select", {{"segment", {0.0, -1.0, 0.0, kH0 + 1.0}}}},
         {"type", "fixed"},
         {"components", {"x"}}}}},
      {"output", {{"vtu", false}, {"progress", false}}}};
}

// The powder's particles on the die wall, away from the punch corners (a corner node also
// carries a punch's traction): the measured wall state of one stage.
struct WallState {
  int nodes = 0, stuck = 0, sliding = 0;  // |v| < v_r; |v| > 10 v_r
  // Over the sliding nodes: the largest relative distance of |t_T| / t_N from the law's
  // P_T / P_N at the node's own speed, and from the interval of P_T / P_N over the speeds of
  // the node and its two wall neighbours (see the test).
  double worst_law = 0, worst_law_bracket = 0;
  int against_sliding = 0;   // sliding nodes whose friction opposes the sliding
  double k = 0;              // lateral pressure coefficient sum sigma_rr / sum sigma_zz
  double mean_speed = 0;     // mean |v| along the wall
};

WallState wall_state(const Simulation& sim, double height) {
  WallState w;
  const Particles& P = sim.model().particles;
  std::vector<int32_t> wall;  // the powder's wall nodes, corners included, bottom to top
  for (int32_t i : sim.model().bodies[0].particles)
    if (P.on_boundary[i] && P.x[i].x() > kR - 0.25 * kSpacing) wall.push_back(i);
  std::sort(wall.begin(), wall.end(), [&](int32_t a, int32_t b) { return P.x[a].y() < P.x[b].y(); });
  double srr = 0, szz = 0, speed = 0;
  for (std::size_t k = 1; k + 1 < wall.size(); ++k) {
    const int32_t i = wall[k];
    if (P.x[i].y() < 0.5 * P.h[i] || P.x[i].y() > height - 0.5 * P.h[i]) continue;
    ++w.nodes;
    const double v = std::abs(P.v[i].y());  // the die is fixed: v is the sliding speed
    speed += v;
    srr += P.state[i][kStressOffset + 0];
    szz += P.state[i][kStressOffset + 1];
    const Vec2 t = P.contact_traction[i];  // on the powder: normal -x, tangential y
    if (v < kVr) ++w.stuck;
    if (v > 10 * kVr && t.x() < 0) {
      ++w.sliding;
      const double ratio = std::abs(t.y()) / -t.x();
      w.worst_law = std::max(w.worst_law, std::abs(ratio / friction_ratio(v) - 1));
      double lo = 1e300, hi = 0;
      for (std::size_t j = k - 1; j <= k + 1; ++j) {
        const double f = friction_ratio(std::abs(P.v[wall[j]].y()));
        lo = std::min(lo, f), hi = std::max(hi, f);
      }
      w.worst_law_bracket = std::max({w.worst_law_bracket, ratio / hi - 1, 1 - ratio / lo});
      if (t.y() * P.v[i].y() < 0) ++w.against_sliding;
    }
  }
  w.k = szz != 0 ? srr / szz : 0;
  w.mean_speed = w.nodes ? speed / w.nodes : 0;
  return w;
}

struct Stage {
  double t, travel, mass, mean_density, mass_balance_density, std_density, f_upper, f_lower;
  double f_wall = 0, f_wall_normal = 0;  // axial and radial force of the die on the powder
  double density_top = 0, density_bottom = 0;  // mean particle density, top / bottom quarter
  WallState wall;
};

struct CompactionRun {
  std::vector<Stage> stages;
  bool completed = false;
  std::string message;
  double mass0 = 0, mass_end = 0, seconds = 0;
  std::size_t cutbacks = 0, increments = 0;
};

Stage sample(const Simulation& sim) {
  const Particles& P = sim.model().particles;
  const auto& ids = sim.model().bodies[0].particles;
  const double travel = kTravel * sim.time() / kDuration;
  const double height = kH0 - travel;
  double m = 0, sum = 0, sum2 = 0, top = 0, bottom = 0;
  int n_top = 0, n_bottom = 0;
  for (int32_t i : ids) {
    const double rho = P.state[i][kDensityOffset] / units::g_per_cm3;
    m += P.mass[i], sum += rho, sum2 += rho * rho;
    if (P.x[i].y() > 0.75 * height) top += rho, ++n_top;
    if (P.x[i].y() < 0.25 * height) bottom += rho, ++n_bottom;
  }
  const double n = double(ids.size()), mean = sum / n;
  const double volume = M_PI * kR * kR * height;
  Stage s;
  s.t = sim.time();
  s.travel = travel;
  s.mass = m;
  s.mean_density = mean;  // the particles' own density (rho_0 / prod J of the steps)
  s.mass_balance_density = m / volume / units::g_per_cm3;  // mass / die volume
  s.std_density = std::sqrt(std::max(sum2 / n - mean * mean, 0.0)) / mean;
  s.density_top = n_top ? top / n_top : 0;
  s.density_bottom = n_bottom ? bottom / n_bottom : 0;
  // Tool forces exerted BY the tools on the powder: the upper punch pushes down (-y), the
  // lower punch up (+y). The die's x component is the sum of its radial nodal forces, i.e.
  // the wall's total normal force (axisymmetric nodal forces are integrals over 2 pi r).
  s.f_upper = -sim.tool_forces()[0].y();
  s.f_lower = sim.tool_forces()[1].y();
  s.f_wall = sim.tool_forces()[2].y();
  s.f_wall_normal = -sim.tool_forces()[2].x();
  s.wall = wall_state(sim, height);
  return s;
}

// The stages are sampled on the nominal grid of kIncrements steps: the run driver's step
// controller (StepController::advance_by) ends each increment on the grid, and a cut step grows
// back by doubling inside it. The run driver itself steps towards the end time only: after the
// cut-backs of the first increment its grid is offset, and the run ends with a step of dt/32
// right after full steps. With the wall friction such a sudden short step is hard for Newton (a
// step of dt/32 after full steps failed at t = 30 s and took 14 iterations at t = 40 s; 3
// iterations without friction).
CompactionRun run_compaction(bool wall_friction, bool implex = false,
                             int increments = kIncrements, double relaxation_time = 0) {
  const auto t0 = std::chrono::steady_clock::now();
  const CaseConfig cfg =
      validation::case_from_json(cylinder_case(wall_friction, implex, increments, relaxation_time));
  Simulation sim(cfg, build_model(cfg));
  CompactionRun out;
  out.mass0 = sim.energies().mass;
  StepController control(cfg.time);
  const double dt = kDuration / increments;
  for (int k = 0; k < increments; ++k) {
    if (!control.advance_by(sim, dt)) {
      out.message = control.failure();
      break;
    }
    out.stages.push_back(sample(sim));
  }
  out.completed = out.stages.size() == std::size_t(increments);
  out.mass_end = out.stages.empty() ? 0 : out.stages.back().mass;
  out.cutbacks = control.cutbacks();
  out.increments = sim.increment();
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  fmt::print("run {}: {} particles, {} increments ({} cut-backs), {:.1f} s{}\n",
             wall_friction ? "wall friction" : "frictionless",
             sim.model().bodies[0].particles.size(), out.increments, out.cutbacks, out.seconds,
             out.completed ? "" : ", FAILED: " + out.message);
  return out;
}

// The rate-independent frictionless run at kIncrements, shared by the tests that compare with
// it (it is deterministic, so one run serves them all).
const CompactionRun& frictionless_run() {
  static const CompactionRun r = run_compaction(false);
  return r;
}

// Janssen's slice estimate of the transmitted ratio, F_lower / F_upper = exp(-4 mu k H / D),
// with mu the law's coefficient at the mean wall sliding speed and k the measured lateral
// pressure coefficient at the wall (the estimate assumes the whole wall slides).
double janssen_ratio(const Stage& s) {
  const double mu = kMuStatic + (kMuDynamic - kMuStatic) * (1 - std::exp(-s.wall.mean_speed / kV0));
  return std::exp(-4 * mu * s.wall.k * (kH0 - s.travel) / (2 * kR));
}

void write_curve(const CompactionRun& r, const std::string& file) {
  std::ofstream csv(validation::output_dir() / file);
  csv << "time,travel_mm,mean_density_gcc,mass_balance_density_gcc,density_std_over_mean,"
         "upper_pressure_mpa,lower_pressure_mpa,lower_over_upper,wall_axial_force_n,"
         "wall_normal_force_n,density_top_gcc,density_bottom_gcc,wall_k,wall_nodes_stuck,"
         "wall_nodes_sliding,janssen_ratio\n";
  const double area = M_PI * kR * kR;
  for (const Stage& s : r.stages)
    csv << fmt::format(
        "{:.6g},{:.6g},{:.8g},{:.8g},{:.6e},{:.8g},{:.8g},{:.6g},{:.8g},{:.8g},{:.6g},{:.6g},{:.6g},"
        "{},{},{:.6g}\n",
        s.t, s.travel, s.mean_density, s.mass_balance_density, s.std_density, s.f_upper / area,
        s.f_lower / area, s.f_upper > 0 ? s.f_lower / s.f_upper : 0.0, s.f_wall, s.f_wall_normal,
        s.density_top, s.density_bottom, s.wall.k, s.wall.stuck, s.wall.sliding, janssen_ratio(s));
}

// Stages where the ratio means something: the upper punch carries load (not the first increments).
bool loaded(const CompactionRun& run, const Stage& s) {
  return s.f_upper > 1e-3 * run.stages.back().f_upper;
}

double min_ratio(const CompactionRun& run) {
  double m = 1e300;
  for (const Stage& s : run.stages)
    if (loaded(run, s)) m = std::min(m, s.f_lower / s.f_upper);
  return m;
}

// The mass-balance checks shared by both runs (check 1).
void check_mass_balance(validation::ResultTable& table, const CompactionRun& r,
                        const std::string& tag) {
  EXPECT_TRUE(table.check_rel(tag + "particle mass, end vs start", r.mass_end, r.mass0, 1e-12));
  // The particles' density (carried by the material state through the steps' J) against the
  // mass balance m / (pi R^2 H): they differ by the penalty penetration at the tools and by
  // the smoothing; 0.5 %. And the end value against the SPEC's 7.45 g/cm^3 (travel and H0 are
  // given to 3-4 digits: 0.5 %).
  double worst_balance = 0;
  for (const Stage& s : r.stages)
    worst_balance = std::max(worst_balance, std::abs(s.mean_density / s.mass_balance_density - 1));
  EXPECT_TRUE(table.check_abs(tag + "max |mean particle density / (m / V) - 1|", worst_balance,
                              0.0, 0.005));
  EXPECT_TRUE(table.check_rel(tag + "final mean particle density [g/cm^3]",
                              r.stages.back().mean_density, kRhoEnd, 0.005));
}

// Checks 1-3 of a frictionless run: mass balance, homogeneous density (std / mean < 1 %), and
// the lower / upper punch force ratio above 0.95 along the whole curve.
void check_frictionless(validation::ResultTable& table, const CompactionRun& r,
                        const std::string& tag) {
  check_mass_balance(table, r, tag);
  double worst_std = 0;
  for (const Stage& s : r.stages) worst_std = std::max(worst_std, s.std_density);
  EXPECT_TRUE(table.check_abs(tag + "max std / mean of the particle density", worst_std, 0.0, 0.01));
  EXPECT_GT(min_ratio(r), 0.95) << tag << "lower / upper punch force ratio";
  table.note(tag + "min lower / upper punch force ratio", min_ratio(r));
}

}  // namespace

TEST(Validation, CylinderCompaction) {
  validation::ResultTable table;
  const CompactionRun& r = frictionless_run();
  table.note("frictionless: run time [s]", r.seconds);
  ASSERT_TRUE(r.completed) << r.message;
  ASSERT_FALSE(r.stages.empty());
  write_curve(r, "pressure_density.csv");
  check_frictionless(table, r, "");
  table.note("final upper punch pressure [MPa]", r.stages.back().f_upper / (M_PI * kR * kR));
}

// The same frictionless calibration with the IMPL-EX integration of the cap model
// ("integration": "implex"). The densities are kinematic (mass balance), so checks 1-3 are the
// frictionless test's own, at 100 increments. The punch force is compared with the implicit run
// of the same increments at every stage once the powder is on the cap (mean density >= 3.6
// g/cm^3): the explicit stress lags the implicit one by the change of the multiplier rates over
// a step, so the gap must shrink at least linearly with dt (IMPL-EX is first order; Oliver,
// Huespe & Cante 2008). Asserted: halving dt twice (100 -> 200 -> 400 increments) reduces the
// largest gap by a factor >= 1.7 each time (order >= 0.75), and the gap at 400 increments is
// below 1 %. What 100 increments give is reported (2.6 %, at 5.2 g/cm^3).
TEST(Validation, CylinderCompactionImplex) {
  validation::ResultTable table("results_implex.csv");
  const CompactionRun x = run_compaction(false, true);
  table.note("implex: run time [s]", x.seconds);
  ASSERT_TRUE(x.completed) << x.message;
  check_frictionless(table, x, "implex: ");
  double gap[3] = {0, 0, 0};
  for (int level = 0; level < 3; ++level) {
    const int n = kIncrements << level;
    const CompactionRun& r = level == 0 ? frictionless_run() : run_compaction(false, false, n);
    const CompactionRun e = level == 0 ? x : run_compaction(false, true, n);
    ASSERT_TRUE(r.completed && e.completed) << r.message << e.message;
    ASSERT_EQ(e.stages.size(), r.stages.size());
    double at = 0;
    for (std::size_t k = 0; k < e.stages.size(); ++k) {
      if (r.stages[k].mean_density < 3.6) continue;
      const double d = std::abs(e.stages[k].f_upper / r.stages[k].f_upper - 1);
      if (d > gap[level]) gap[level] = d, at = r.stages[k].mean_density;
    }
    table.note(fmt::format("{} increments: max |F_upper implex / implicit - 1|", n), gap[level]);
    table.note(fmt::format("{} increments: ... at mean density [g/cm^3]", n), at);
    table.note(fmt::format("{} increments: final upper punch pressure, implex [MPa]", n),
               e.stages.back().f_upper / (M_PI * kR * kR));
    table.note(fmt::format("{} increments: final upper punch pressure, implicit [MPa]", n),
               r.stages.back().f_upper / (M_PI * kR * kR));
  }
  EXPECT_GE(gap[0] / gap[1], 1.7) << gap[0] << " " << gap[1];
  EXPECT_GE(gap[1] / gap[2], 1.7) << gap[1] << " " << gap[2];
  EXPECT_TRUE(table.check_abs("400 increments: max |F_upper implex / implicit - 1|", gap[2], 0.0, 0.01));
}

// The viscous (Duvaut-Lions) regularisation, "relaxation_time" tau (docs/theory.md §5), on the
// frictionless cylinder. In uniaxial strain at a steady rate the discrete overstress o = S - S_inv
// obeys o = w (o + M de - dS_inv) with w = tau / (tau + dt), i.e. o = tau (M eps_dot - dp/dt), with
// M = K + 4G/3 the oedometric modulus, eps_dot = v / H the axial strain rate and p the axial
// pressure. The overstress is carried elastically, so the plastic strain, and with it ln eta_bar,
// lags the rate-independent run by o / M; on the cap the axial pressure scales with s1 ~ eta_bar^n
// (n = 5.2), which lowers the viscous run's pressure by n p o / M. Expected gap in the final punch
// pressure: tau (M eps_dot - dp_inv/dt) (1 - n p_inv / M), with p_inv and dp_inv/dt from the
// rate-independent run. Asserted:
//  - checks 1-3 as for the rate-independent run (homogeneous field, mass balance, force ratio);
//  - the final punch force tends to the rate-independent one linearly in tau: halving tau
//    twice (0.2 -> 0.1 -> 0.05 s, dt = 0.48 s) shrinks the gap by 1.7-2.3 each time;
//  - the final gap is the expected one to 3 % (measured 0.8-1.3 %: the estimate drops terms of
//    order w^2 and the lag of o behind a pressure rate that grows; w = 0.09-0.29 here).
TEST(Validation, CylinderCompactionViscousRegularisation) {
  validation::ResultTable table("results_viscous.csv");
  const CompactionRun& r = frictionless_run();
  ASSERT_TRUE(r.completed) << r.message;
  const double area = M_PI * kR * kR;
  const double M = kE * (1 - kNu) / ((1 + kNu) * (1 - 2 * kNu));
  const Stage& end = r.stages.back();
  // dp_inv/dt at the end: second-order backward difference (the pressure rises ever faster,
  // s1 ~ rho^5.2, so a first-order difference lags by ~5 %).
  const Stage& b1 = r.stages[r.stages.size() - 2];
  const Stage& b2 = r.stages[r.stages.size() - 3];
  const double dp_dt = (3 * end.f_upper - 4 * b1.f_upper + b2.f_upper) / area / (end.t - b2.t);
  const double eps_dot = (kTravel / kDuration) / (kH0 - end.travel);
  double gap[3] = {0, 0, 0};
  const double taus[3] = {0.2, 0.1, 0.05};
  for (int k = 0; k < 3; ++k) {
    const CompactionRun v = run_compaction(false, false, kIncrements, taus[k]);
    ASSERT_TRUE(v.completed) << v.message;
    const std::string tag = fmt::format("tau = {} s: ", taus[k]);
    check_frictionless(table, v, tag);
    gap[k] = (v.stages.back().f_upper - end.f_upper) / area;
    const double p_inv = end.f_upper / area;
    const double predicted = taus[k] * (M * eps_dot - dp_dt) * (1 - kS1Exponent * p_inv / M);
    table.note(tag + "final punch pressure [MPa]", v.stages.back().f_upper / area);
    table.note(tag + "cut-backs", double(v.cutbacks));
    if (k == 2)
      EXPECT_TRUE(table.check_rel(tag + "final pressure gap [MPa] vs the DL estimate", gap[k],
                                  predicted, 0.03));
    else
      table.note(tag + "final pressure gap [MPa]; estimate " + fmt::format("{:.4g}", predicted), gap[k]);
  }
  table.note("rate independent: final punch pressure [MPa]", end.f_upper / area);
  for (int k = 0; k < 2; ++k) {
    EXPECT_GE(gap[k] / gap[k + 1], 1.7) << gap[k] << " " << gap[k + 1];
    EXPECT_LE(gap[k] / gap[k + 1], 2.3) << gap[k] << " " << gap[k + 1];
  }
}

// Check 5 (issue text: "with Norton-Hoff wall friction the ratio drops (report it)").
// What the run shows: at first most of the lower wall sticks (|v| < v_r, 9 of 15 wall nodes
// at t = 0.48 s) and the top compacts first. The sliding zone then spreads down the wall, and
// from a mean density of 3.52 g/cm^3 (t ~ 3 s) on the whole wall slides. From then on the ratio
// follows Janssen's slice estimate exp(-4 mu k H / D) closely (k measured at the wall,
// 0.62-0.65), rising from 0.80 to 0.90 as the compact gets shorter (H / D from 0.49 to 0.23).
// While part of the wall sticks, the ratio lies above the estimate, which assumes full
// sliding. Janssen's figures are reported, not asserted: they come from a one-dimensional
// slice model.
// Not covered: with 32 particles across the radius the run stops at t = 47.5 s. A remesh then
// leaves a wall node next to the punch corner in no triangle. The top wall layer is compacted to
// an axial spacing of 0.16 mm against 0.52 mm radially. The local h of the alpha shape takes
// the radial edges (longer than twice the neighbours' spacing) for outliers, so h = 0.16 mm and
// the node's triangles fail the alpha test. The powder there loses its die contact. With the
// mesh kept (remeshing.every = 0) the run reaches the end.
TEST(Validation, CylinderCompactionWallFriction) {
  validation::ResultTable table("results_wall_friction.csv");
  const CompactionRun& r = frictionless_run();
  ASSERT_TRUE(r.completed) << r.message;
  const CompactionRun rf = run_compaction(true);
  table.note("wall friction: run time [s]", rf.seconds);
  table.note("wall friction: cut-backs", double(rf.cutbacks));
  table.note("wall friction: increments (with the halved ones)", double(rf.increments));
  ASSERT_TRUE(rf.completed) << rf.message;
  ASSERT_FALSE(rf.stages.empty());
  write_curve(rf, "pressure_density_wall_friction.csv");
  check_mass_balance(table, rf, "wall friction: ");

  // The ratio drops: the wall takes part of the punch force.
  table.note("frictionless: min lower / upper punch force ratio", min_ratio(r));
  table.note("wall friction: min lower / upper punch force ratio", min_ratio(rf));
  EXPECT_GT(min_ratio(r), 0.95);
  EXPECT_LT(min_ratio(rf), min_ratio(r)) << "wall friction must lower the transmitted force";

  // Equilibrium of the powder (no body force): F_upper - F_lower = axial force of the die. The
  // tool forces are the converged residuals, so this holds to the Newton tolerance: relative
  // residual 1e-8 of the nodal force norm, times sqrt(#dofs) ~ 25 for the sum, < 1e-6 F_upper.
  double worst_equilibrium = 0;
  for (const Stage& s : rf.stages)
    if (loaded(rf, s))
      worst_equilibrium =
          std::max(worst_equilibrium, std::abs(s.f_upper - s.f_lower - s.f_wall) / s.f_upper);
  EXPECT_TRUE(table.check_abs("wall friction: max |F_up - F_low - F_wall| / F_up",
                              worst_equilibrium, 0.0, 1e-6));

  // Where the powder slides (|v| > 10 v_r) the wall traction follows the law,
  // |t_T| / t_N = nu(|v|) v / sqrt(v^2 + v_r^2), and opposes the sliding. The nodal traction is
  // the weighted mean over the node's interface elements, whose sliding speeds are those of the
  // node (apex on a die segment) or interpolated between the node and a wall neighbour (die node
  // on a powder segment). So |t_T| / t_N must lie in the interval of the law's values over the
  // speeds of the node and its two neighbours. Margin 0.5 %: the interpolation reaches 10 % past
  // a segment's ends (projection margin), and an element's normal is tilted from the radial
  // direction by the differences of penetration between wall nodes, ~1e-3 rad, which mixes
  // ~1e-3 / mu = 0.5 % of the normal traction into the tangential one. Against the node's own
  // speed alone the deviation is larger (reported), by the speed gradient along the wall where
  // the sliding starts.
  double worst_law = 0, worst_bracket = 0;
  int sliding = 0, against = 0;
  for (const Stage& s : rf.stages) {
    worst_law = std::max(worst_law, s.wall.worst_law);
    worst_bracket = std::max(worst_bracket, s.wall.worst_law_bracket);
    sliding += s.wall.sliding, against += s.wall.against_sliding;
  }
  table.note("wall friction: sliding wall-node samples", sliding);
  EXPECT_GT(sliding, 0);
  EXPECT_EQ(against, sliding) << "friction must oppose the sliding";
  table.note("wall friction: max |(t_T / t_N) / (P_T / P_N)(v_node) - 1|, sliding", worst_law);
  EXPECT_TRUE(table.check_abs("wall friction: max distance of t_T / t_N from the law's interval",
                              worst_bracket, 0.0, 0.005));

  // Reported: sticking. At first the lower wall holds (|v| < v_r); the sliding zone spreads down.
  const auto most_stuck = std::max_element(
      rf.stages.begin(), rf.stages.end(),
      [](const Stage& a, const Stage& b) { return a.wall.stuck < b.wall.stuck; });
  table.note("wall friction: max stuck wall nodes (|v| < v_r)", most_stuck->wall.stuck);
  table.note("wall friction: ... of wall nodes", most_stuck->wall.nodes);
  table.note("wall friction: ... at mean density [g/cm^3]", most_stuck->mean_density);
  double all_sliding_from = 0;
  for (const Stage& s : rf.stages)
    if (s.wall.stuck > 0) all_sliding_from = s.mean_density;
  table.note("wall friction: last mean density with a stuck wall node [g/cm^3]", all_sliding_from);

  // Reported: the ratio along the curve with the Janssen estimate, the density field.
  const double area = M_PI * kR * kR;
  for (double rho : {3.42, 3.6, 4.0, 5.0, 6.0, 7.0}) {
    const auto it = std::find_if(rf.stages.begin(), rf.stages.end(),
                                 [&](const Stage& s) { return s.mean_density >= rho; });
    if (it == rf.stages.end()) continue;
    const std::string at = fmt::format("wall friction, rho = {:.4g}: ", it->mean_density);
    table.note(at + "lower / upper force ratio", it->f_lower / it->f_upper);
    table.note(at + "Janssen exp(-4 mu k H / D)", janssen_ratio(*it));
    table.note(at + "k = sigma_rr / sigma_zz at the wall", it->wall.k);
    table.note(at + "stuck wall nodes (|v| < v_r) of", it->wall.stuck);
    table.note(at + "wall nodes", it->wall.nodes);
    table.note(at + "upper punch pressure [MPa]", it->f_upper / area);
  }
  const Stage& end = rf.stages.back();
  table.note("wall friction, end: lower / upper force ratio", end.f_lower / end.f_upper);
  table.note("wall friction, end: Janssen exp(-4 mu k H / D)", janssen_ratio(end));
  table.note("wall friction, end: upper punch pressure [MPa]", end.f_upper / area);
  table.note("wall friction, end: density std / mean", end.std_density);
  table.note("wall friction, end: top-quarter mean density [g/cm^3]", end.density_top);
  table.note("wall friction, end: bottom-quarter mean density [g/cm^3]", end.density_bottom);
  double worst_std = 0;
  for (const Stage& s : rf.stages) worst_std = std::max(worst_std, s.std_density);
  table.note("wall friction: max density std / mean", worst_std);
  // Friction holds the lower layers back: the top (punch side) ends denser than the bottom.
  EXPECT_GT(end.density_top, end.density_bottom);
}

namespace {
json powder_material(bool implex, double relaxation_time) {
  json m = {{"type", "powder_cap"},
          {"density", kRho0},
          {"reference_density", 7.85},
          {"E", kE},
          {"nu", kNu},
          {"b1", 2.2},
          {"b2", 1e-5},
          {"s1_coefficient", 0.0075},
          {"s1_exponent", kS1Exponent},
          {"s2", 1.0},
          {"gamma", 0.9},
          {"xi", 0.9}};
  if (implex) m["integration"] = "implex";
  if (relaxation_time > 0) m["relaxation_time"] = relaxation_time;
  return m;
}
}  // namespace
