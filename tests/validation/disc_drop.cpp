// validation.disc_drop — dynamic impact of an elastic disc on a rigid frictionless floor
// (ACIM contact with a tool, SPEC §5; Newmark, SPEC §3).
//
// Model: disc of radius R = 5 mm (64-gon outline, spacing 0.5 mm, triangular fill, 403
// particles), plane strain, E = 1000 MPa, nu = 0.3, rho = 7.85 g/cm^3, released at rest with its
// lowest point d0 = 0.1 mm above the floor y = 0 (tool polyline drawn right to left: material
// below), gravity 9810 mm/s^2 downwards, frictionless contact. Newmark average acceleration
// (beta 1/4, gamma 1/2: no numerical dissipation). Two runs:
//  - kept mesh (remeshing.every = 0): isolates contact + time integration; an elastic body with
//    a non-dissipative integrator must conserve energy, so |E_after - E_before| is asserted;
//  - remeshed every increment (the PFEM default): only "no energy gain" is asserted, because
//    the nodal smoothing of the state at every remesh is dissipative (SPEC §4); the loss is
//    reported.
//
// Checks, in the order of the run:
//  1. free fall: a_0 = g exactly (no stress, no contact force), rigid translation gives E = 0 in
//     every element, so until the first contact the CM velocity is v = -g t to the Newton
//     tolerance (checked to 1e-6 relative);
//  2. total mass: the particle masses are fixed at t = 0, so sum m must stay constant to
//     round-off (1e-14 relative);
//  3. impact: the CM vertical velocity changes sign; the contact releases (no active interface
//     element) and the disc flies up;
//  4. penetration: bounded by energy (see below) and by 0.1 h;
//  5. energy: kinetic + strain + gravity potential after the bounce <= the initial value (no
//     energy gain), to 1 % of the impact kinetic energy m g d0 (the only energy exchanged; the
//     potential's zero is arbitrary, so m g (R + d0) is no scale for it); kept mesh: also no
//     loss beyond 1 %. The restitution v_up / sqrt(2 g d0) is reported and must be <= 1.
//
// Time steps: dt = 1e-4 s during the fall (44 increments), refined to 2e-6 s from 0.1 ms before
// the predicted impact until well after the release. The contact lasts ~ pi sqrt(m / k) with
// k ~ (pi / 4) E* per unit thickness (a cylinder pressed on a plane), i.e. ~ 1e-4 s, so ~ 50
// increments resolve it; the P-wave transit 2R / c_p ~ 2.4e-5 s is resolved by ~ 12.
//
// Penalty K_N = 1e5 MPa (100 E). Penetration bound from energy: the work of the contact force
// stored in one interface element is 1/2 k_e delta^2 with k_e = K_N t / 2 (force w sigma_N / h_c
// = K_N t delta / 2 on the apex, interface_kernel.hpp), and cannot exceed the kinetic energy at
// impact plus the work of gravity over the penetration, so
//   delta_max <= v_imp sqrt(m / k_e) (1 + small)  ~  1.6e-4 mm  =  3e-4 h,
// well below the brief's 0.1 h; both are asserted.
#include "pfem/model/model.hpp"
#include "validation_support.hpp"

#include <chrono>

using namespace pfem;
using nlohmann::json;

namespace {

constexpr double kG = 9810.0;                  // mm/s^2
constexpr double kR = 5.0, kS = 0.5, kD0 = 0.1;  // radius, spacing, drop height (mm)
constexpr double kE = 1000.0, kNu = 0.3, kRhoGcc = 7.85;
constexpr double kKN = 1e5;                    // MPa
constexpr double kDtFall = 1e-4, kDtImpact = 2e-6;  // s

json disc_case(const std::string& scheme, int remesh_every) {
  json outline = json::array();
  const int nv = 64;
  for (int k = 0; k < nv; ++k) {
    // Start at the lowest point so that it is a particle exactly d0 above the floor.
    const double a = -M_PI / 2 + 2 * M_PI * k / nv;
    outline.push_back({kR * std::cos(a), kR + kD0 + kR * std::sin(a)});
  }
  json j = {
      {"title", "elastic disc dropped on a rigid floor"},
      {"analysis", {{"type", "plane_strain"}, {"thickness", 1.0}}},
      {"gravity", {0.0, -kG}},
      // The impact steps (kDtImpact) are asked for by run_drop, below the nominal dt; min_dt
      // lets the step controller halve them 6 times too, as it does the nominal step.
      {"time",
       {{"scheme", scheme}, {"dt", kDtFall}, {"end_time", 1.0}, {"min_dt", kDtImpact / 64}}},
      // Tight Newton tolerance: the free-fall check is at 1e-6 and the energy balance at 1e-2 of
      // the small drop energy.
      {"newton", {{"residual_tolerance", 1e-10}, {"displacement_tolerance", 1e-12}}},
      {"materials",
       {{"m", {{"type", "linear_elastic"}, {"E", kE}, {"nu", kNu}, {"density", kRhoGcc}}}}},
      {"bodies",
       {{{"name", "disc"},
         {"material", "m"},
         {"geometry", {{"polygon", outline}, {"spacing", kS}, {"fill", "triangular"}}}}}},
      {"tools",
       {{{"name", "floor"}, {"closed", false}, {"outline", {{10.0, 0.0}, {-10.0, 0.0}}},
         {"spacing", kS}}}},
      {"contact",
       {{"pairs",
         {{{"bodies", {"disc", "floor"}},
           {"normal_penalty", kKN},
           {"friction", {{"law", "frictionless"}}}}}}}},
      {"output", {{"vtu", false}, {"progress", false}}}};
  j["remeshing"] = {{"every", remesh_every}};
  return j;
}

struct CM {
  Vec2 x = Vec2::Zero(), v = Vec2::Zero();
  double m = 0;
};
CM centre_of_mass(const Simulation& sim) {
  CM c;
  const Particles& P = sim.model().particles;
  for (int32_t i : sim.model().bodies[0].particles) {
    c.x += P.mass[i] * P.x[i];
    c.v += P.mass[i] * P.v[i];
    c.m += P.mass[i];
  }
  c.x /= c.m, c.v /= c.m;
  return c;
}



struct Sample {
  double t, dt, y, vy, kinetic, strain, potential, mass, max_pen, max_pen_ratio, floor_fy;
  std::size_t active;
  double total() const { return kinetic + strain + potential; }
};

struct DropRun {
  std::vector<Sample> s;  // s[0]: t = 0
  double m0 = 0;
  std::size_t n_particles = 0;
  bool ok = true;
  std::string message;
  int cutbacks = 0;
  double seconds = 0;
};

// Falls with the coarse step, refines 0.1 ms before the analytic impact, and stops 0.3 ms after
// the last contact has released (or at twice the impact time if it never releases).
DropRun run_drop(int remesh_every, const std::string& csv_name) {
  const auto wall0 = std::chrono::steady_clock::now();
  const CaseConfig cfg = validation::case_from_json(disc_case("newmark", remesh_every));
  Simulation sim(cfg, build_model(cfg));
  DropRun r;
  r.m0 = sim.energies().mass;
  r.n_particles = sim.model().bodies[0].particles.size();
  std::ofstream csv(validation::output_dir() / csv_name);
  csv << "t,dt,y_cm,vy_cm,free_fall_vy,kinetic,strain,gravity_potential,total_energy,mass,"
         "active,max_penetration,floor_fy\n";
  auto record = [&](double dt) {
    const CM c = centre_of_mass(sim);
    const Energies en = sim.energies();
    const ContactStats& cs = sim.contact_stats();
    const double fy = sim.tool_forces().empty() ? 0.0 : sim.tool_forces()[0].y();
    r.s.push_back({sim.time(), dt, c.x.y(), c.v.y(), en.kinetic, en.strain, en.gravity_potential,
                   en.mass, cs.max_penetration, cs.max_penetration_ratio, fy, cs.active});
    const Sample& q = r.s.back();
    csv << fmt::format("{:.8e},{:.3e},{:.12e},{:.10e},{:.10e},{:.10e},{:.10e},{:.12e},{:.12e},"
                       "{:.16e},{},{:.6e},{:.8e}\n",
                       q.t, q.dt, q.y, q.vy, -kG * q.t, q.kinetic, q.strain, q.potential,
                       q.total(), q.mass, q.active, q.max_pen, q.floor_fy);
  };
  record(0.0);
  const double t_impact = std::sqrt(2 * kD0 / kG);
  bool contact_seen = false;
  double t_last_contact = -1;
  StepController control(cfg.time);
  while (true) {
    const bool fine = contact_seen || sim.time() + kDtFall > t_impact - 1e-4;
    const double dt = fine ? kDtImpact : kDtFall;
    if (!control.advance_by(sim, dt)) {
      r.ok = false;
      r.message = control.failure();
      break;
    }
    record(dt);
    if (sim.contact_stats().active > 0) contact_seen = true, t_last_contact = sim.time();
    if (contact_seen && sim.time() > t_last_contact + 3e-4) break;
    if (sim.time() > 2 * t_impact) break;
  }
  r.cutbacks = int(control.cutbacks());
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return r;
}

// Checks shared by both runs; returns the restitution coefficient (or -1).
double check_drop(const DropRun& r, const std::string& tag, validation::ResultTable& table,
                  bool conservative) {
  table.note(tag + ": run time [s]", r.seconds);
  table.note(tag + ": increments", double(r.s.size() - 1));
  table.note(tag + ": step cut-backs", r.cutbacks);
  EXPECT_TRUE(r.ok) << r.message;
  if (!r.ok) return -1;
  const double m0 = r.m0, E_0 = r.s[0].total();
  const double t_impact = std::sqrt(2 * kD0 / kG), v_imp_ref = std::sqrt(2 * kG * kD0);
  // Contact episodes: first and last increment with an active interface element.
  const auto [first, last, episodes] = validation::contact_episodes(r.s);
  EXPECT_GT(first, 0u) << tag << ": the disc never touched the floor";
  if (first == 0) return -1;
  const bool released = last + 1 < r.s.size() && r.s.back().t > r.s[last].t + 2e-4;
  EXPECT_TRUE(released) << tag << ": the contact never released";

  // 1. Free fall before the first contact: v = -g t (1e-6 relative; round-off is ~1e-12).
  double worst_free_fall = 0, worst_mass = 0, max_pen = 0, max_pen_ratio = 0;
  for (std::size_t k = 1; k < first; ++k)
    worst_free_fall =
        std::max(worst_free_fall, std::abs(r.s[k].vy + kG * r.s[k].t) / (kG * r.s[k].t));
  for (const Sample& q : r.s) {
    worst_mass = std::max(worst_mass, std::abs(q.mass - m0) / m0);
    max_pen = std::max(max_pen, q.max_pen);
    max_pen_ratio = std::max(max_pen_ratio, q.max_pen_ratio);
  }
  EXPECT_TRUE(table.check_abs(tag + ": free fall, max |v_cm + g t| / (g t) before contact",
                              worst_free_fall, 0.0, 1e-6));
  // 2. Mass: the particle masses are fixed at t = 0; only the summation could differ.
  EXPECT_TRUE(table.check_abs(tag + ": max |sum m - m0| / m0", worst_mass, 0.0, 1e-14));
  table.note(tag + ": time of first contact [s]", r.s[first].t);
  table.note(tag + ": analytic impact time sqrt(2 d0 / g) [s]", t_impact);
  // The last free-fall sample is at most one fine step before the analytic impact, so its speed
  // is within g dt of sqrt(2 g d0).
  const double v_before = -r.s[first - 1].vy;
  EXPECT_TRUE(table.check_rel(tag + ": CM speed at the last increment before contact [mm/s]",
                              v_before, v_imp_ref, kG * kDtImpact / v_imp_ref));
  table.note(tag + ": contact episodes (separate intervals with active contact)", double(episodes));
  if (!released) return -1;
  // 3. Bounce: after the last release the CM goes up, no faster than it came down.
  const Sample& rel = r.s[last + 1];
  const Sample& end = r.s.back();
  table.note(tag + ": time of final release [s]", rel.t);
  table.note(tag + ": contact duration, first contact to final release [s]", rel.t - r.s[first].t);
  // Upward speed extrapolated back to the release instant is rel.vy + g dt at most; rel.vy itself
  // is the conservative figure.
  const double e = rel.vy / v_imp_ref;
  table.note(tag + ": CM upward velocity at the final release [mm/s]", rel.vy);
  table.note(tag + ": coefficient of restitution v_up / sqrt(2 g d0)", e);
  EXPECT_GT(rel.vy, 0.0) << tag << ": the vertical CM velocity did not change sign";
  // No energy gain: e <= 1 (the restitution of the CM can only lose to vibrations/dissipation).
  EXPECT_TRUE(table.check_abs(tag + ": excess restitution max(e - 1, 0)", std::max(e - 1, 0.0),
                              0.0, 1e-9));
  // Flight after the release: free fall again, dv_cm/dt = -g. The internal forces sum to zero,
  // so only a contact force left acting (spurious sticking) could change it; 2e-3 is far above
  // the Newton tolerance and would still catch a residual contact force of 0.2 % of the weight.
  const double a_flight = (end.vy - rel.vy) / (end.t - rel.t);
  EXPECT_TRUE(table.check_rel(tag + ": CM acceleration in flight after release [mm/s^2]",
                              -a_flight, kG, 2e-3));
  // Impulse balance (action = reaction between floor and disc): with Newmark gamma = 1/2 the
  // CM velocity changes by dt/2 (F_n + F_n+1)/m + g dt per increment, F = sim.tool_forces()
  // (force of the floor on the disc; the internal forces sum to zero), so
  //   m v_y(end) = sum dt/2 (F_n + F_n+1) - m g t_end
  // to the Newton tolerance (1e-10 of the forces): 1e-6 of m v_imp.
  double impulse = 0, f_peak = 0;
  for (std::size_t k = 1; k < r.s.size(); ++k) {
    impulse += 0.5 * r.s[k].dt * (r.s[k - 1].floor_fy + r.s[k].floor_fy);
    f_peak = std::max(f_peak, r.s[k].floor_fy);
  }
  table.note(tag + ": floor impulse [N s]", impulse);
  table.note(tag + ": m (v_up + v_impact) [N s] (impulse of an instantaneous impact)",
             m0 * (rel.vy + v_imp_ref));
  EXPECT_TRUE(table.check_abs(tag + ": impulse balance |m v(end) - I + m g t| / (m v_imp)",
                              std::abs(m0 * end.vy - impulse + m0 * kG * end.t) / (m0 * v_imp_ref),
                              0.0, 1e-6));
  table.note(tag + ": peak floor force [N]", f_peak);
  // 4. Penetration.
  const double k_e = 0.5 * kKN * 1.0;
  // If the peak force were carried by a single interface element, its penetration would be
  // F / k_e; the contact spreads it over several, so this is an upper estimate.
  table.note(tag + ": F_peak / k_e [mm] (single-element penetration estimate)", f_peak / k_e);
  const double pen_bound = v_imp_ref * std::sqrt(m0 / k_e) * 1.01;  // 1 %: work of gravity
  EXPECT_TRUE(table.check_abs(tag + ": max penetration [mm] (bound v sqrt(m / k_e))", max_pen,
                              0.0, pen_bound));
  EXPECT_TRUE(table.check_abs(tag + ": max penetration / h", max_pen_ratio, 0.0, 0.1));
  // 5. Energy after the bounce (contact released: no penalty energy stored).
  const double E_imp = m0 * kG * kD0;  // kinetic energy at impact = energy exchanged
  const double dE = (end.total() - E_0) / E_imp;
  const double vib = (end.strain + end.kinetic - 0.5 * m0 * end.vy * end.vy) / E_imp;
  table.note(tag + ": vibration energy after the bounce / m g d0", vib);
  table.note(tag + ": (E_after - E_before) / m g d0", dE);
  // 1 % of m g d0: Newmark conserves the energy of a linear system exactly; the penalty
  // switching between increments adds at most ~ the penalty energy of one increment,
  // k_e delta^2 / 2 ~ 1e-6 m g d0. A gain beyond 1 % is an energy-producing contact.
  EXPECT_TRUE(table.check_abs(tag + ": energy gain max(dE, 0) / m g d0", std::max(dE, 0.0), 0.0,
                              0.01));
  if (conservative)
    // Kept mesh: no transfer either, so nothing may dissipate: |dE| <= 1 % of m g d0.
    EXPECT_TRUE(table.check_abs(tag + ": energy change (E_after - E_before) / m g d0", dE, 0.0,
                                0.01));
  return e;
}

}  // namespace

// Kept t = 0 mesh (remeshing.every = 0): isolates the contact and the time integrator. The
// interface elements are still rebuilt every increment.
TEST(Validation, DiscDropKeptMesh) {
  validation::ResultTable table("results_kept_mesh.csv");
  const DropRun r = run_drop(0, "history_kept_mesh.csv");
  table.note("particles of the disc", double(r.n_particles));
  table.note("disc mass [t] (lumped, t = 0 mesh)", r.m0);
  // Below 1 by the chord error of the 64-gon (1 - sin(2 pi/64) / (2 pi/64) ~ 0.16 %).
  table.note("disc mass / (rho pi R^2)", r.m0 / (kRhoGcc * units::g_per_cm3 * M_PI * kR * kR));
  check_drop(r, "kept mesh", table, true);
}

// PFEM default: remesh every increment (Delaunay + alpha shape, state transferred through the
// particles). Only "no energy gain" is asserted; the loss is reported.
TEST(Validation, DiscDropRemeshed) {
  validation::ResultTable table("results_remeshed.csv");
  const DropRun r = run_drop(1, "history_remeshed.csv");
  check_drop(r, "remeshed", table, false);
}
