// validation.body_body_impact — two deformable bodies colliding through a frictionless ACIM
// body-body contact pair (SPEC §5, monograph §3.4): interpenetration, action = reaction,
// rebound and release.
//
// Model: two identical elastic bars, 4 x 1 mm each (spacing 0.25 mm, regular lattice, 85
// particles each), plane strain, E = 1000 MPa, nu = 0.3, rho = 7.85 g/cm^3, no gravity, a gap
// g0 = 2^-7 mm between their facing short ends, initial velocities +v (left bar) and -v (right
// bar), v = 128 mm/s. Newmark average acceleration (no numerical dissipation).
//
// Reference (elementary 1D wave theory, equal bars, equal and opposite speeds): on impact a
// compression wave sigma = rho c v runs into each bar (c = sqrt(E' / rho), E' = E / (1 - nu^2)
// for a plane-strain bar with free lateral faces) and reflects at the free end; after
// t_c = 2 L / c the bars leave the interface with reversed velocities -v and +v, the interface
// stress drops to zero and the contact releases. In 2D the lateral (Poisson) inertia disperses
// the wave, and the penalty compliance adds an interface spring, so part of the energy stays
// as vibration and the rebound is slightly below v.
//
// Checks:
//  1. total momentum sum m v: the contact forces are internal (every interface element's nodal
//     forces sum to zero: the weights 1, -(1-xi), -xi of p, q1, q2 in interface_kernel.hpp), so
//     it stays at its initial value 0 through the impact; its drift per increment is dt times the
//     sum of the Newton residuals, so with residual tolerance 1e-12 it must stay below 1e-10 m v
//     (m = one bar's mass);
//  2. no interpenetration: max penetration / h below 3 rho c v / K_N (the 1D contact pressure
//     rho c v gives the penalty penetration p h_c / K_N, h_c ~ h; the factor 3 covers the
//     overshoot of the discrete wave front, at most ~ 2 for linear elements);
//  3. rebound: the CM velocities reverse (v_A' < 0 < v_B'), are equal and opposite (momentum),
//     and no faster than v (no energy gain); kept mesh: the total energy is conserved to 1 %,
//     and the reversal is approximate: |v_A'| within 10 % of v (10 % of the velocity leaves up
//     to 19 % of the energy to vibration, the 2D share allowed for a 4:1 bar);
//  4. release: no active interface element after the separation, and the bars keep their
//     velocities afterwards (no spurious sticking force).
// The main run keeps the t = 0 meshes (remeshing.every = 0) so that the energy balance is exact
// up to the contact; a second run remeshes every increment (PFEM default): its nodal smoothing
// dissipates, so there only "no gain" is asserted for the energy.
//
// Penalty K_N = 1e3 MPa (= E). Penetration rho c v h_c / K_N ~ 1e-4 mm = 4e-4 h, small vs h.
// The penalty must not be stiffer: a contact node of mass m_c ~ rho h^2 t / 2 on the penalty
// spring ~ K_N t has omega_c = sqrt(K_N t / m_c), and omega_c dt = 0.97 here. A stiffer penalty
// leaves the contact mode unresolved, and the trapezoidal rule then chatters (the contact opens
// and closes every increment) and gains energy: see the StiffPenalty test below.
// Time step dt = 2^-21 s = 4.77e-7 s: c dt / h = 0.71 (wave front resolved); t_c / dt ~ 45
// increments.
#include "pfem/model/model.hpp"
#include "validation_support.hpp"

#include <chrono>

using namespace pfem;
using nlohmann::json;

namespace {

constexpr double kL = 4.0, kH = 1.0, kS = 0.25, kGap = 0.0078125;  // mm (gap 2^-7)
constexpr double kE = 1000.0, kNu = 0.3, kRhoGcc = 7.85;
// v and dt are powers of two and the predictor is "newmark": the free-flight increments are then
// computed exactly (du = v dt, a = 0 and every element strain exactly 0), so the Newton residual
// is exactly 0 before the impact. With other values it is pure round-off, which the engine's
// relative convergence test cannot accept (see the FreeFlight test at the end of this file).
const double kV = 128.0;                // mm/s
constexpr double kKN = 1e3;             // MPa (= E, see the header)
const double kDt = std::ldexp(1.0, -21);  // s, 4.77e-7

json impact_case(int remesh_every, double KN = kKN, const std::string& scheme = "newmark") {
  const double xa = -0.5 * kGap, xb = 0.5 * kGap;
  return {
      {"title", "two elastic bars colliding"},
      {"analysis", {{"type", "plane_strain"}, {"thickness", 1.0}}},
      {"time", {{"scheme", scheme}, {"dt", kDt}, {"end_time", 1.0}, {"predictor", "newmark"}}},
      // 1e-12: the momentum check is at 1e-10 m v (see check 1).
      {"newton", {{"residual_tolerance", 1e-12}, {"displacement_tolerance", 1e-14}}},
      {"remeshing", {{"every", remesh_every}}},
      {"materials",
       {{"m", {{"type", "linear_elastic"}, {"E", kE}, {"nu", kNu}, {"density", kRhoGcc}}}}},
      {"bodies",
       {{{"name", "left"},
         {"material", "m"},
         {"initial_velocity", {kV, 0.0}},
         {"geometry", {{"rectangle", {xa - kL, 0.0, xa, kH}}, {"spacing", kS}, {"fill", "regular"}}}},
        {{"name", "right"},
         {"material", "m"},
         {"initial_velocity", {-kV, 0.0}},
         {"geometry",
          {{"rectangle", {xb, 0.0, xb + kL, kH}}, {"spacing", kS}, {"fill", "regular"}}}}}},
      {"contact",
       {{"pairs",
         {{{"bodies", {"left", "right"}},
           {"normal_penalty", KN},
           {"friction", {{"law", "frictionless"}}}}}}}},
      {"output", {{"vtu", false}, {"progress", false}}}};
}

struct Sample {
  double t;
  Vec2 p_total;          // sum m v over all particles
  double vA, vB;         // CM x-velocities
  double gap;            // min x of the right bar - max x of the left bar (mm)
  double kinetic, strain;
  std::size_t active, elements;
  double max_pen_ratio, max_pen;
};

struct ImpactRun {
  std::vector<Sample> s;
  double mA = 0, mB = 0;
  bool ok = true;
  std::string message;
  std::vector<std::string> warnings;  // Simulation::warnings() at the end
  int cutbacks = 0;
  double seconds = 0;
};


ImpactRun run_impact(int remesh_every, const std::string& csv_name, double KN = kKN,
                     const std::string& scheme = "newmark") {
  const auto wall0 = std::chrono::steady_clock::now();
  const CaseConfig cfg = validation::case_from_json(impact_case(remesh_every, KN, scheme));
  Simulation sim(cfg, build_model(cfg));
  ImpactRun r;
  const Particles& P = sim.model().particles;
  for (int32_t i : sim.model().bodies[0].particles) r.mA += P.mass[i];
  for (int32_t i : sim.model().bodies[1].particles) r.mB += P.mass[i];
  std::ofstream csv(validation::output_dir() / csv_name);
  csv << "t,momentum_x,momentum_y,vA_cm,vB_cm,gap,kinetic,strain,total_energy,elements,active,"
         "max_penetration\n";
  auto record = [&]() {
    Sample q{};
    q.t = sim.time();
    double pA = 0, pB = 0, xa_max = -1e300, xb_min = 1e300;
    for (int32_t i : sim.model().bodies[0].particles) {
      pA += P.mass[i] * P.v[i].x();
      xa_max = std::max(xa_max, P.x[i].x());
    }
    for (int32_t i : sim.model().bodies[1].particles) {
      pB += P.mass[i] * P.v[i].x();
      xb_min = std::min(xb_min, P.x[i].x());
    }
    // Total momentum summed particle by particle over the whole system, as the check requires.
    q.p_total.setZero();
    for (std::size_t i = 0; i < P.size(); ++i) q.p_total += P.mass[i] * P.v[i];
    q.vA = pA / r.mA, q.vB = pB / r.mB;
    q.gap = xb_min - xa_max;
    q.kinetic = sim.energies().kinetic, q.strain = sim.energies().strain;
    const ContactStats& cs = sim.contact_stats();
    q.active = cs.active, q.elements = cs.elements;
    q.max_pen_ratio = cs.max_penetration_ratio, q.max_pen = cs.max_penetration;
    r.s.push_back(q);
    csv << fmt::format("{:.8e},{:.6e},{:.6e},{:.10e},{:.10e},{:.8e},{:.10e},{:.10e},{:.10e},{},{},"
                       "{:.6e}\n",
                       q.t, q.p_total.x(), q.p_total.y(), q.vA, q.vB, q.gap, q.kinetic, q.strain,
                       q.kinetic + q.strain, q.elements, q.active, q.max_pen);
  };
  record();
  // Approach g0 / (2 v) = 3.9e-5 s, contact ~ 2.1e-5 s, then ~ 6e-5 s of separation.
  const int steps = static_cast<int>(std::lround(1.2e-4 / kDt));
  StepController control(cfg.time);
  for (int k = 0; k < steps; ++k) {
    if (!control.advance_by(sim, kDt)) {
      r.ok = false;
      r.message = control.failure();
      break;
    }
    record();
  }
  r.cutbacks = int(control.cutbacks());
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  r.warnings = sim.warnings();
  return r;
}

// bossak_alpha: the scheme's alpha_B (0 for Newmark), which changes two expectations below.
void check_impact(const ImpactRun& r, const std::string& tag, validation::ResultTable& table,
                  bool conservative, double KN = kKN, double bossak_alpha = 0) {
  table.note(tag + ": run time [s]", r.seconds);
  table.note(tag + ": increments", double(r.s.size() - 1));
  table.note(tag + ": step cut-backs", r.cutbacks);
  ASSERT_TRUE(r.ok) << r.message;
  const double rho = kRhoGcc * units::g_per_cm3;
  const double c = std::sqrt(kE / (1 - kNu * kNu) / rho);
  const double m = r.mA, mv = m * kV;
  EXPECT_TRUE(table.check_rel(tag + ": mass of the right bar / mass of the left bar", r.mB / r.mA,
                              1.0, 1e-12));
  // Contact interval: first and last increments with an active interface element.
  const auto [first, last, episodes] = validation::contact_episodes(r.s);
  ASSERT_GT(first, 0u) << tag << ": the bars never touched";
  table.note(tag + ": first contact [s]", r.s[first].t);
  table.note(tag + ": analytic first contact g0 / (2 v) [s]", kGap / (2 * kV));
  table.note(tag + ": contact episodes", double(episodes));
  const bool released = last + 1 < r.s.size();
  EXPECT_TRUE(released) << tag << ": the contact never released";
  const double duration = r.s[last + (released ? 1 : 0)].t - r.s[first].t;
  table.note(tag + ": contact duration [s]", duration);
  table.note(tag + ": 1D reference 2 L / c [s]", 2 * kL / c);

  // 1. Momentum (round-off, Newton residual 1e-12).
  double worst_p = 0, max_pen_ratio = 0;
  for (const Sample& q : r.s) {
    worst_p = std::max(worst_p, q.p_total.norm() / mv);
    max_pen_ratio = std::max(max_pen_ratio, q.max_pen_ratio);
  }
  EXPECT_TRUE(table.check_abs(tag + ": max |sum m v| / (m v) over the run", worst_p, 0.0, 1e-10));
  // 2. Penetration.
  // When the contact mode is not resolved (omega_c dt >> 1, the stiff Bossak case), the first
  // contact increment can close up to the relative approach of one step, 2 v dt, before the
  // penalty acts at its end: the bound is the larger of the two.
  const double pen_bound = std::max(3 * rho * c * kV / KN, bossak_alpha != 0 ? 2 * kV * kDt / kS : 0.0);
  EXPECT_TRUE(table.check_abs(tag + ": max penetration / h", max_pen_ratio, 0.0, pen_bound));
  if (!released) return;
  // 3. Rebound (the end state, 5e-5 s after the first contact ended).
  const Sample& end = r.s.back();
  table.note(tag + ": left bar CM velocity after separation / v", end.vA / kV);
  table.note(tag + ": right bar CM velocity after separation / v", end.vB / kV);
  EXPECT_LT(end.vA, 0.0) << tag << ": left bar did not rebound";
  EXPECT_GT(end.vB, 0.0) << tag << ": right bar did not rebound";
  // Equal and opposite: follows from check 1 with equal masses.
  EXPECT_TRUE(table.check_abs(tag + ": (v_A' + v_B') / v", (end.vA + end.vB) / kV, 0.0, 1e-9));
  const double e = -end.vA / kV;
  table.note(tag + ": coefficient of restitution -v_A' / v", e);
  EXPECT_TRUE(table.check_abs(tag + ": excess restitution max(e - 1, 0)", std::max(e - 1, 0.0),
                              0.0, 1e-9));
  const double E0 = r.s[0].kinetic + r.s[0].strain, E1 = end.kinetic + end.strain;
  table.note(tag + ": vibration energy after separation / initial energy",
             (E1 - 0.5 * (r.mA * end.vA * end.vA + r.mB * end.vB * end.vB)) / E0);
  table.note(tag + ": (E_after - E_before) / E_before", (E1 - E0) / E0);
  EXPECT_TRUE(table.check_abs(tag + ": energy gain max(dE, 0) / E_before",
                              std::max((E1 - E0) / E0, 0.0), 0.0, 0.01));
  if (conservative) {
    // Kept meshes and Newmark: nothing dissipates; the trapezoidal rule's error on the penalty
    // force switched on and off is O(dt^2) (the force is ~ 0 when the gap closes and opens);
    // 1 % both ways.
    EXPECT_TRUE(table.check_abs(tag + ": energy change (E_after - E_before) / E_before",
                                (E1 - E0) / E0, 0.0, 0.01));
    EXPECT_TRUE(table.check_rel(tag + ": rebound speed |v_A'| / v", -end.vA / kV, 1.0, 0.1));
  }
  // 4. Release: nothing active after the last contact, and the bars fly apart freely (CM
  // velocities constant: a spurious contact force would change them).
  std::size_t active_after = 0;
  double dv = 0, gap_min_after = 1e300;
  // Bossak keeps a memory of the contact acceleration: with the CM force zero after the release,
  // M((1 - alpha_B) a_{n+1} + alpha_B a_n) = 0 gives a_{n+1} = alpha_B / (alpha_B - 1) a_n, so the
  // CM velocity settles geometrically; start comparing once that factor is below 1e-11.
  std::size_t settle = 0;
  if (bossak_alpha != 0)
    settle = std::size_t(std::ceil(std::log(1e-11) /
                                   std::log(std::abs(bossak_alpha / (bossak_alpha - 1)))));
  table.note(tag + ": increments skipped after the release (Bossak memory)", double(settle));
  for (std::size_t k = last + 1; k < r.s.size(); ++k)
    active_after = std::max(active_after, r.s[k].active);
  ASSERT_LT(last + 1 + settle, r.s.size()) << tag << ": run too short after the release";
  const Sample& rel = r.s[last + 1 + settle];
  for (std::size_t k = last + 1 + settle; k < r.s.size(); ++k) {
    dv = std::max(dv, std::abs(r.s[k].vA - rel.vA) / kV);
    gap_min_after = std::min(gap_min_after, r.s[k].gap);
  }
  EXPECT_TRUE(table.check_abs(tag + ": max active interface elements after release",
                              double(active_after), 0.0, 0.0));
  // Internal vibration does not change the CM velocity; only contact forces could: round-off.
  EXPECT_TRUE(table.check_abs(tag + ": max |v_A(t) - v_A(release)| / v after release", dv, 0.0,
                              1e-9));
  table.note(tag + ": min gap after the release [mm]", gap_min_after);
  table.note(tag + ": gap at the end [mm]", end.gap);
  EXPECT_GT(end.gap, 0.0) << tag << ": bars still touching at the end";
}

}  // namespace

TEST(Validation, BodyBodyImpactKeptMesh) {
  validation::ResultTable table("results_kept_mesh.csv");
  const ImpactRun r = run_impact(0, "history_kept_mesh.csv");
  check_impact(r, "kept mesh", table, true);
}

TEST(Validation, BodyBodyImpactRemeshed) {
  validation::ResultTable table("results_remeshed.csv");
  const ImpactRun r = run_impact(1, "history_remeshed.csv");
  check_impact(r, "remeshed", table, false);
}

bool has_contact_dt_warning(const ImpactRun& r) {
  for (const std::string& w : r.warnings)
    if (w.find("omega_c dt") != std::string::npos) return true;
  return false;
}

// The same impact with a stiffer penalty, K_N = 1e5 MPa (100 E; the engine default is 1e6):
// omega_c dt ~ 10, the contact mode is far from resolved. With the trapezoidal rule (Newmark,
// no dissipation) the contact then opens and closes at every increment and the energy grows
// (measured when this was written: +199 %): plain penalty + trapezoidal rule is not energy
// stable for unresolved stiff contact. The engine detects this and warns (Simulation::
// warnings(), printed by `pfem run` and written to summary.json), recommending Bossak; the
// resolved case above must not warn.
TEST(Validation, BodyBodyImpactStiffPenaltyWarning) {
  validation::ResultTable table("results_stiff_penalty_newmark.csv");
  const ImpactRun stiff = run_impact(0, "history_stiff_penalty_newmark.csv", 1e5);
  ASSERT_TRUE(stiff.ok) << stiff.message;
  for (const std::string& w : stiff.warnings) std::printf("[warning] %s\n", w.c_str());
  EXPECT_TRUE(has_contact_dt_warning(stiff)) << "no warning for an unresolved stiff contact";
  const double E0 = stiff.s.front().kinetic + stiff.s.front().strain;
  const double E1 = stiff.s.back().kinetic + stiff.s.back().strain;
  table.note("stiff penalty, Newmark: (E_after - E_before) / E_before (energy gain)", (E1 - E0) / E0);
  const ImpactRun resolved = run_impact(0, "history_resolved_check.csv");
  ASSERT_TRUE(resolved.ok) << resolved.message;
  EXPECT_FALSE(has_contact_dt_warning(resolved)) << "spurious warning, omega_c dt ~ 1";
}

// The recommended remedy: the same stiff penalty with Bossak (alpha_B = -1/3). Its numerical
// dissipation quenches the unresolved contact mode (spectral radius 0.5 at omega dt -> inf), so
// the physics checks hold: no energy gain, restitution <= 1, momentum, penetration, release.
TEST(Validation, BodyBodyImpactStiffPenaltyBossak) {
  validation::ResultTable table("results_stiff_penalty_bossak.csv");
  const double KN = 1e5;
  const ImpactRun r = run_impact(0, "history_stiff_penalty_bossak.csv", KN, "bossak");
  EXPECT_FALSE(has_contact_dt_warning(r)) << "Bossak damps the contact mode: no warning expected";
  check_impact(r, "stiff penalty, Bossak", table, false, KN, -1.0 / 3.0);
}

// Engine check behind the choice of v and dt above: a body in uniform motion without loads must
// be advanced with the default Newton settings (zero predictor, residual tolerance 1e-8). The
// converged increment is du = v dt; its residual is round-off only, and so is the reference
// force it is divided by, so the relative residual is O(1) unless the test has an absolute
// floor. Status when written: FAILS (Newton "does not converge", relative residual ~0.96 with a
// correction of 1.7e-17: Simulation::advance, convergence test on ref / res_ok / du_ok).
TEST(Validation, BodyBodyImpactFreeFlight) {
  validation::ResultTable table("results_free_flight.csv");
  json j = impact_case(1);
  j["time"] = {{"scheme", "newmark"}, {"dt", 5e-7}, {"end_time", 1.0}};
  j["newton"] = json::object();
  j["bodies"][0]["initial_velocity"] = {100.0, 0.0};
  j["bodies"][1]["initial_velocity"] = {-100.0, 0.0};
  const CaseConfig cfg = validation::case_from_json(j);
  Simulation sim(cfg, build_model(cfg));
  const StepReport rep = sim.advance(5e-7);
  table.note("free flight, first increment: final relative residual", rep.residual);
  table.note("free flight, first increment: final relative correction", rep.displacement);
  EXPECT_TRUE(table.check_abs("free flight: first increment converged (1 = yes)",
                              rep.converged ? 1.0 : 0.0, 1.0, 0.0))
      << rep.message;
  if (rep.converged) {
    const Particles& P = sim.model().particles;
    double worst = 0;
    for (std::size_t i = 0; i < P.size(); ++i)
      worst = std::max(worst, std::abs(std::abs(P.v[i].x()) - 100.0) / 100.0);
    EXPECT_TRUE(table.check_abs("free flight: max |v - v0| / v0 after one increment", worst, 0.0,
                                1e-12));
  }
}
