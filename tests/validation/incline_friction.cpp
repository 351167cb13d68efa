// validation.incline_friction — Coulomb friction (SPEC §5, monograph §3.4.8, Cuadros 3.5/3.6):
// an elastic block on a rigid incline under gravity.
//
// Frame: the x axis runs along the incline, so the incline is the horizontal rigid floor y = 0
// (tool polyline drawn right to left, material below) and gravity is rotated by theta instead:
//   g_vec = g (sin theta, -cos theta),  g = 9810 mm/s^2.
// A rigid block on a Coulomb incline then has the textbook solution
//   tan(theta) > mu: it slides down (+x) with a = g (sin theta - mu cos theta);
//   tan(theta) < mu: it sticks (a = 0).
// The block is deformable (E = 1000 MPa), but the friction force is mu times the total normal
// force, which after the settling equals the weight component m g cos theta, so the centre of
// mass (CM) follows the rigid-block law exactly once the elastic transient has decayed.
//
// Model: 4 x 2 mm block, spacing 0.5 mm (regular lattice, 45 particles), plane strain, steel
// density 7.85 g/cm^3, nu = 0.3. It starts exactly touching (bottom at y = 0) at rest; a_0 is the
// free-fall acceleration (contact is not in a_0), so the first increments press the block onto
// the floor: this is the settling transient. Bossak (alpha_B = -1/3) damps it: every elastic and
// contact mode of the block has a period far below dt (P-wave transit 4H/c_p ~ 2e-5 s vs
// dt = 1e-4 s), and Bossak's spectral radius at omega dt -> infinity is 0.5, so those modes are
// quenched within a few increments and the block responds quasi-statically to the contact.
//
// Penalties: K_N = 1e5 MPa (100 E). Penetration = p h_c / K_N with p = rho g H cos(theta)
// ~ 1.5e-4 MPa, i.e. ~ 1e-9 mm = 2e-9 h: negligible. The contact mode (node mass ~1e-9 t,
// spring ~K_N t) is far above 1/dt, but the implicit scheme does not need to resolve it.
// K_T = 1e3 MPa (= E, the default): the stick compliance gives the finite elastic offset used in
// case (b).
#include "pfem/model/model.hpp"
#include "validation_support.hpp"

#include <chrono>

using namespace pfem;
using nlohmann::json;

namespace {

constexpr double kG = 9810.0;                   // mm/s^2
constexpr double kL = 4.0, kH = 2.0, kS = 0.5;  // block length, height, spacing (mm)
constexpr double kE = 1000.0, kNu = 0.3, kRhoGcc = 7.85;
constexpr double kKN = 1e5, kKT = 1e3;          // MPa
constexpr double kDt = 1e-4;                    // s

json incline_case(double theta, double mu, double end_time) {
  json j = {
      {"title", "elastic block on a Coulomb incline"},
      {"analysis", {{"type", "plane_strain"}, {"thickness", 1.0}}},
      {"gravity", {kG * std::sin(theta), -kG * std::cos(theta)}},
      {"time", {{"scheme", "bossak"}, {"dt", kDt}, {"end_time", end_time}}},
      // Tight residual: the stick case measures offsets of ~1e-7 mm, which the Newton error
      // must not pollute.
      {"newton", {{"residual_tolerance", 1e-11}, {"displacement_tolerance", 1e-12}}},
      {"materials",
       {{"m", {{"type", "linear_elastic"}, {"E", kE}, {"nu", kNu}, {"density", kRhoGcc}}}}},
      {"bodies",
       {{{"name", "block"},
         {"material", "m"},
         {"geometry", {{"rectangle", {0.0, 0.0, kL, kH}}, {"spacing", kS}, {"fill", "regular"}}}}}},
      // Right to left: the floor material is below y = 0; long enough for the whole slide.
      {"tools",
       {{{"name", "incline"}, {"closed", false}, {"outline", {{40.0, 0.0}, {-10.0, 0.0}}},
         {"spacing", kS}}}},
      {"contact",
       {{"pairs",
         {{{"bodies", {"block", "incline"}},
           {"normal_penalty", kKN},
           {"tangent_penalty", kKT},
           {"friction", {{"law", "coulomb"}, {"mu", mu}}}}}}}},
      {"output", {{"vtu", false}, {"progress", false}}}};
  return j;
}

struct Sample {
  double t, x_cm, y_cm, vx_cm, vy_cm, fx_tool, fy_tool, max_pen;
  std::size_t active, sliding;
};

struct InclineRun {
  std::vector<Sample> samples;
  double mass = 0;
  bool ok = true;
  std::string message;
  int cutbacks = 0;
  double seconds = 0;
};

// Centre of mass (position and velocity) of the block's particles (tool nodes have no mass).
void centre_of_mass(const Simulation& sim, Vec2& x, Vec2& v, double& m) {
  const Particles& P = sim.model().particles;
  x.setZero(), v.setZero(), m = 0;
  for (int32_t i : sim.model().bodies[0].particles) {
    x += P.mass[i] * P.x[i];
    v += P.mass[i] * P.v[i];
    m += P.mass[i];
  }
  x /= m, v /= m;
}

InclineRun run(double theta, double mu, double end_time, const std::string& csv_name) {
  const auto t0 = std::chrono::steady_clock::now();
  const CaseConfig cfg = validation::case_from_json(incline_case(theta, mu, end_time));
  Simulation sim(cfg, build_model(cfg));
  InclineRun res;
  std::ofstream csv(validation::output_dir() / csv_name);
  csv << "t,x_cm,y_cm,vx_cm,vy_cm,tool_fx,tool_fy,max_penetration,active,sliding\n";
  auto record = [&]() {
    Vec2 x, v;
    centre_of_mass(sim, x, v, res.mass);
    const Vec2 f = sim.tool_forces()[0];
    const ContactStats& cs = sim.contact_stats();
    res.samples.push_back({sim.time(), x.x(), x.y(), v.x(), v.y(), f.x(), f.y(),
                           cs.max_penetration, cs.active, cs.sliding});
    const Sample& s = res.samples.back();
    csv << fmt::format("{:.8e},{:.12e},{:.12e},{:.10e},{:.10e},{:.8e},{:.8e},{:.6e},{},{}\n", s.t,
                       s.x_cm, s.y_cm, s.vx_cm, s.vy_cm, s.fx_tool, s.fy_tool, s.max_pen, s.active,
                       s.sliding);
  };
  record();
  const int steps = static_cast<int>(std::lround(end_time / kDt));
  StepController control(cfg.time);
  for (int k = 0; k < steps; ++k) {
    if (!control.advance_by(sim, kDt)) {
      res.ok = false;
      res.message = control.failure();
      break;
    }
    record();
  }
  res.cutbacks = int(control.cutbacks());
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

// Least-squares slope of y(t) over the samples with t >= t_from.
double fit_slope(const std::vector<Sample>& s, double t_from, double Sample::*field) {
  double n = 0, st = 0, sy = 0, stt = 0, sty = 0;
  for (const Sample& p : s) {
    if (p.t < t_from) continue;
    n += 1, st += p.t, sy += p.*field, stt += p.t * p.t, sty += p.t * (p.*field);
  }
  return (n * sty - st * sy) / (n * stt - st * st);
}

}  // namespace

// (a) tan(theta) > mu: steady sliding at a = g (sin theta - mu cos theta).
TEST(Validation, InclineFrictionSliding) {
  validation::ResultTable table("results_sliding.csv");
  const double theta = 30.0 * M_PI / 180.0, mu = 0.2, end_time = 0.02;
  const InclineRun r = run(theta, mu, end_time, "sliding_history.csv");
  table.note("sliding: run time [s]", r.seconds);
  table.note("sliding: step cut-backs", r.cutbacks);
  ASSERT_TRUE(r.ok) << r.message;
  const double a_ref = kG * (std::sin(theta) - mu * std::cos(theta));
  // Settling: the first 2 ms (20 increments) are excluded; Bossak has damped the impact
  // transient by a factor 0.5^20 by then.
  const double t_fit = 0.002;
  const double a_fit = fit_slope(r.samples, t_fit, &Sample::vx_cm);
  // 2 %: the brief's bound. The exact discrete result differs from a_ref only through the
  // residual normal-force oscillation and the Bossak lag; a 2 % miss means a friction force
  // that is not mu times the normal force.
  EXPECT_TRUE(table.check_rel("sliding: CM acceleration along the incline [mm/s^2]", a_fit, a_ref,
                              0.02));
  // Normal force on the incline = weight component m g cos(theta); friction = mu times it,
  // averaged after settling. sim.tool_forces() has the sign of a support reaction (minus the
  // residual on the tool nodes): it is the force of the tool on the block, +y (normal) and -x
  // (friction up the slope).
  double fx = 0, fy = 0, n = 0;
  std::size_t min_active = SIZE_MAX, min_sliding = SIZE_MAX;
  double max_pen = 0, max_vy = 0;
  for (const Sample& s : r.samples) {
    if (s.t < t_fit) continue;
    fx += s.fx_tool, fy += s.fy_tool, n += 1;
    min_active = std::min(min_active, s.active);
    min_sliding = std::min(min_sliding, s.sliding);
    max_pen = std::max(max_pen, s.max_pen);
    max_vy = std::max(max_vy, std::abs(s.vy_cm));
  }
  fx /= n, fy /= n;
  const double W_n = r.mass * kG * std::cos(theta);
  // 1 %: the mean over 180 increments of a force whose settling oscillation has been damped.
  EXPECT_TRUE(table.check_rel("sliding: mean normal force on the incline [N]", fy, W_n, 0.01));
  EXPECT_TRUE(table.check_rel("sliding: mean friction force / normal force", -fx / fy, mu, 0.01));
  table.note("sliding: min active interface elements after settling", double(min_active));
  table.note("sliding: min sliding interface elements after settling", double(min_sliding));
  EXPECT_GT(min_sliding, 0u);
  // Penetration p h_c / K_N ~ 1e-9 mm; 1e-3 h is the engine's own penetration tolerance.
  EXPECT_TRUE(table.check_abs("sliding: max penetration after settling / h", max_pen / kS, 0.0,
                              1e-3));
  // The block stays on the incline: |v_y| of the CM after settling << the sliding speed.
  const double v_end = r.samples.back().vx_cm;
  EXPECT_TRUE(table.check_abs("sliding: max |v_y(CM)| / v_x(CM, end)", max_vy / v_end, 0.0, 1e-3));
}

// (b) tan(theta) < mu: the block sticks; only the elastic offset of the stick penalty and of the
// block's shear remains.
// The stick memory must survive the rebuild of the interface elements at every increment
// (Simulation::build_interfaces carries sigma_T of every element that reappears); when it was
// re-derived from nodal mean tractions, ~2 % of the tangential force was lost per rebuild and the
// block crept by ~5.6e-10 mm per increment, which the drift check below catches.
TEST(Validation, InclineFrictionSticking) {
  validation::ResultTable table("results_sticking.csv");
  const double theta = 10.0 * M_PI / 180.0, mu = 0.3, end_time = 0.02;
  const InclineRun r = run(theta, mu, end_time, "sticking_history.csv");
  table.note("sticking: run time [s]", r.seconds);
  table.note("sticking: step cut-backs", r.cutbacks);
  ASSERT_TRUE(r.ok) << r.message;
  // Static elastic offset of the CM along the incline, for the mean tangential traction
  // tau = rho g H sin(theta):
  //  - stick penalty: each boundary segment carries two interface elements (one each way), each
  //    with force 1/2 h_c sigma_T, so the traction is sigma_T = K_T eps_T = K_T u_T / (2 h_c)
  //    (interface_kernel.hpp) and the slip offset is u_K = 2 h_c tau / K_T;
  //  - shear of the block under the body force f = rho g sin(theta): u(y) = f (H y - y^2/2) / G,
  //    mean over the height u_G = f H^2 / (3 G) = tau H / (3 G).
  // Bound: 2 (u_K + u_G) — 2 is the largest dynamic amplification of a suddenly applied load on
  // an undamped linear system (gravity is switched on at t = 0); the corner stress
  // concentrations are covered by the same factor.
  const double rho = kRhoGcc * units::g_per_cm3;
  const double tau = rho * kG * kH * std::sin(theta);
  const double G = kE / (2 * (1 + kNu));
  const double u_K = 2 * kS * tau / kKT, u_G = tau * kH / (3 * G);
  const double bound = 2 * (u_K + u_G);
  table.note("sticking: stick-penalty offset u_K = 2 h_c tau / K_T [mm]", u_K);
  table.note("sticking: shear offset u_G = tau H / (3 G) [mm]", u_G);
  const double x0 = r.samples.front().x_cm;
  const double t_settle = 0.002;
  double max_u = 0, u_end = r.samples.back().x_cm - x0;
  std::size_t max_sliding = 0;
  for (const Sample& s : r.samples) {
    if (s.t < t_settle) continue;
    max_u = std::max(max_u, std::abs(s.x_cm - x0));
    max_sliding = std::max(max_sliding, s.sliding);
  }
  EXPECT_TRUE(table.check_abs("sticking: max |CM displacement along incline| [mm]", max_u, 0.0,
                              bound));
  table.note("sticking: CM displacement along incline at the end [mm]", u_end);
  table.note("sticking: max sliding interface elements after settling", double(max_sliding));
  // No creep: once settled the block is in static equilibrium, so the CM must not move any
  // more. Over the second half (100 increments) the drift must stay below 5 % of the elastic
  // offset u_K + u_G: the Newton error (residual 1e-11) is many orders smaller, so this only
  // allows for the remeshing transfer of the interior stress; a stick memory that is lost a
  // little at every rebuild of the interface elements shows up as a drift proportional to the
  // number of increments.
  const std::size_t mid = r.samples.size() / 2;
  const double drift = r.samples.back().x_cm - r.samples[mid].x_cm;
  const double n_incr = double(r.samples.size() - 1 - mid);
  EXPECT_TRUE(table.check_abs("sticking: CM drift over the second half [mm]", drift, 0.0,
                              0.05 * (u_K + u_G)));
  table.note("sticking: CM drift per increment, second half [mm]", drift / n_incr);
  // Tangential force on the block from the incline: it must balance the weight component
  // m g sin(theta) (statics; 1e-3 covers the Newton tolerance and the damped transient).
  double fx = 0, n = 0;
  for (std::size_t k = mid; k < r.samples.size(); ++k) fx += r.samples[k].fx_tool, n += 1;
  EXPECT_TRUE(table.check_rel("sticking: mean friction force on the block [N]", -fx / n,
                              r.mass * kG * std::sin(theta), 1e-3));
}
