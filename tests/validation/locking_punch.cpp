// validation.locking_punch — issue item 7: the linear triangle (1 Gauss point, plane strain)
// locks under isochoric plastic flow; the F-bar body formulation ("formulation": "fbar",
// fem/fbar.hpp) removes it.
//
// Set-up: plane strain, a rigid smooth flat punch of half-width a = 1 mm pressed into a
// weightless layer of powder_cap (half model, u_x = 0 on x = 0). The punch is the prescribed
// vertical displacement of the layer's top particles with x <= a (x free: smooth base); the
// punch force is that boundary condition's reaction. Layer 8a x 6a, bottom fixed in y, right
// side fixed in x. Mesh kept from t = 0 (remeshing.every = 0): a pure finite-element question,
// no remeshing or smoothing in the way. Quasi-static, newton.line_search on, punch step
// 1e-3 a per increment.
//
// Material: powder_cap in its Drucker-Prager regime. rho0 = 7.5 of rho_ref = 7.85 g/cm^3 gives
// s1 = 0.0075 * 7.5^5.2 ~ 262 MPa (cap tip at p = -370 MPa), an order of magnitude beyond the
// mean stress under the punch (~ -40 MPa): the cap is never reached. On the DP line the flow is
// purely deviatoric (p <= p_a), i.e. isochoric: exactly the constraint that locks linear
// triangles.
//
// Reference (Prandtl). phi1 = q + b1 p - b2 with q = ||dev sigma|| (Frobenius), tension +.
// At plastic collapse in plane strain with deviatoric flow, eps_zz^p = lambda s_zz = 0, so
// s_zz = 0: sigma_zz = (sigma_xx + sigma_yy)/2 = p. Then q = sqrt(2) t, with
// t = sqrt(((sxx - syy)/2)^2 + sxy^2) the in-plane maximum shear, and phi1 = 0 becomes
//   t = b2/sqrt(2) - (b1/sqrt(2)) p,
// Mohr-Coulomb t = c cos(phi) - p sin(phi) with
//   sin(phi) = b1 / sqrt(2),   c = b2 / sqrt(2 - b1^2)   (b1 -> 0: Tresca, c = b2 / sqrt(2)).
// Prandtl's bearing capacity of a weightless layer, smooth or rough strip footing:
//   q_u = c N_c,  N_c = cot(phi) [exp(pi tan phi) tan^2(pi/4 + phi/2) - 1]   (-> 2 + pi).
// N_c is the associated-flow (psi = phi) value; here psi = 0. For phi ~ 4 deg the difference is
// well under 1 % (the non-associated drop grows like phi^2), so it is the reference.
//
// Runs: the standard triangle at h = a/5, a/10, a/20 to delta = 0.04a (the locking detector:
// it must overshoot q_u by more than 10 % at h = a/5), the F-bar triangle at the same meshes to
// delta = 0.08a (within 5 % of q_u at h = a/20, and a plateau: the load rises by less than 2 %
// of q_u between 0.04a and 0.08a there). The plateau figure depends on the punch step: with
// half the step (160 increments to 0.08a) the F-bar run at h = a/20 gave +3.6 % at 0.04a and a
// rise of 1.99 %, against +3.1 % and 1.5 % here (first order in the step, like the standard
// triangle at h = a/10).
#include "pfem/model/model.hpp"
#include "validation_support.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>

using namespace pfem;
using nlohmann::json;

namespace {

constexpr double kA = 1.0;             // punch half-width, mm
constexpr double kW = 8.0, kH = 6.0;   // half layer, mm
constexpr double kB2 = 10.0;           // DP cohesion b2, MPa
constexpr double kE = 20000, kNu = 0.3;

struct Prandtl {
  double phi, c, Nc, q;
};

Prandtl prandtl(double b1) {
  Prandtl r;
  const double s = b1 / std::sqrt(2.0);
  r.phi = std::asin(s);
  r.c = kB2 / std::sqrt(2 - b1 * b1);
  const double t = std::tan(r.phi);
  r.Nc = (std::exp(M_PI * t) * (1 + s) / (1 - s) - 1) / t;
  r.q = r.c * r.Nc;
  return r;
}

json punch_case(double h, double b1, const std::string& formulation, double travel,
                int increments) {
  json mat = {{"type", "powder_cap"}, {"E", kE}, {"nu", kNu}, {"density", 7.5},
              {"reference_density", 7.85}, {"b1", b1}, {"b2", kB2},
              {"s1_coefficient", 0.0075}, {"s1_exponent", 5.2}, {"s2", 1.0},
              {"gamma", 0.9}};
  // Spacing h under the punch, growing at h per mm (so halving h halves the spacing
  // everywhere: a uniform refinement of the whole mesh), capped at 1 mm.
  json field = validation::graded_spacing(0.0, 0.0, kA, 0.0, h, h, 1.0);
  const double tol = 1e-6;
  return {
      {"title", "locking punch"},
      {"analysis", {{"type", "plane_strain"}, {"thickness", 1.0}}},
      {"time", {{"scheme", "quasi_static"}, {"dt", 1.0 / increments}, {"end_time", 1.0}}},
      {"newton", {{"line_search", true}}},
      {"remeshing", {{"every", 0}}},
      {"materials", {{"powder", mat}}},
      {"bodies",
       {{{"name", "layer"},
         {"material", "powder"},
         {"formulation", formulation},
         {"geometry", {{"rectangle", {0.0, -kH, kW, 0.0}}, {"spacing_field", field}}}}}},
      {"boundary_conditions",
       {// 0: the punch (smooth: only u_y).
        {{"select", {{"segment", {0.0, 0.0, kA + tol, 0.0}}, {"tolerance", tol}}},
         {"type", "displacement"},
         {"components", {"y"}},
         {"table", {{0.0, 0.0}, {1.0, -travel}}}},
        {{"select", {{"segment", {0.0, -kH, 0.0, 0.0}}}}, {"type", "fixed"}, {"components", {"x"}}},
        {{"select", {{"segment", {kW, -kH, kW, 0.0}}}}, {"type", "fixed"}, {"components", {"x"}}},
        {{"select", {{"segment", {0.0, -kH, kW, -kH}}}}, {"type", "fixed"}, {"components", {"y"}}}}},
      {"output", {{"vtu", false}, {"progress", false}}}};
}

struct PunchRun {
  double h = 0, b1 = 0;
  std::vector<double> delta, q;  // punch travel, mean punch pressure F / a
  bool completed = false;
  std::string message;
  std::size_t particles = 0, triangles = 0;
  double a_last = 0, a_next = 0;  // last punch node and first free top node
  double seconds = 0;
  std::size_t increments = 0, newton_iterations = 0;
  double assemble = 0, solve = 0;  // Simulation phase times, s
};

PunchRun run_punch(double h, double b1, const std::string& formulation, double travel,
                   int increments) {
  const auto t0 = std::chrono::steady_clock::now();
  const CaseConfig cfg =
      validation::case_from_json(punch_case(h, b1, formulation, travel, increments));
  PunchRun out;
  out.h = h, out.b1 = b1;
  const RunResult r = validation::run_quiet(cfg, [&](const Simulation& sim, const StepReport&) {
    out.assemble = sim.times().assemble;
    out.solve = sim.times().solve;
    if (out.particles == 0) {
      const Particles& P = sim.model().particles;
      out.particles = sim.model().bodies[0].particles.size();
      out.triangles = sim.triangles().size();
      out.a_next = kW;
      for (int32_t i : sim.model().bodies[0].particles) {
        if (std::abs(P.x0[i].y()) > 1e-9) continue;
        if (P.x0[i].x() <= kA + 1e-6) out.a_last = std::max(out.a_last, P.x0[i].x());
        else out.a_next = std::min(out.a_next, P.x0[i].x());
      }
    }
    out.delta.push_back(travel * sim.time());
    // Reaction of the punch condition on the layer: -y when pressing down.
    out.q.push_back(-sim.reactions()[0].y() / kA);
  });
  out.completed = r.completed;
  out.message = r.message;
  out.increments = r.increments;
  out.newton_iterations = r.newton_iterations;
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  validation::print_run_summary(fmt::format("{} h = {} b1 = {}", formulation, h, b1),
                                out.particles, r, out.seconds);
  return out;
}

// Pressure at a given travel (linear interpolation in the recorded curve).
double q_at(const PunchRun& r, double d) {
  for (std::size_t k = 1; k < r.delta.size(); ++k)
    if (r.delta[k] >= d) {
      const double w = (d - r.delta[k - 1]) / (r.delta[k] - r.delta[k - 1]);
      return r.q[k - 1] + w * (r.q[k] - r.q[k - 1]);
    }
  return r.q.back();
}

// Records one run: load curve (CSV), overshoots, plateau rise, cost.
struct Figures {
  double q04 = 0, q08 = 0, rise = 0;  // q(0.04a)/q_u - 1, q(0.08a)/q_u - 1, (q(0.08a) - q(0.04a))/q_u
};

Figures record(const PunchRun& r, const std::string& formulation, const Prandtl& ref,
               double travel, validation::ResultTable& table, std::ofstream& csv) {
  Figures fig;
  for (std::size_t k = 0; k < r.q.size(); ++k)
    csv << fmt::format("{},{},{:.6g},{:.8g},{:.6g}\n", formulation, r.h, r.delta[k], r.q[k],
                       r.q[k] / ref.q);
  const std::string tag = fmt::format("{}, h = a/{}", formulation, std::lround(kA / r.h));
  table.note(tag + ": particles", double(r.particles));
  table.note(tag + ": run time [s]", r.seconds);
  EXPECT_TRUE(r.completed) << tag << ": " << r.message;
  if (r.q.empty()) return fig;
  const double per_inc = r.seconds / std::max<std::size_t>(r.increments, 1);
  const double iterations = double(std::max<std::size_t>(r.newton_iterations, 1));
  table.note(tag + ": time per increment [ms]", 1e3 * per_inc);
  table.note(tag + ": Newton iterations per increment",
             double(r.newton_iterations) / std::max<std::size_t>(r.increments, 1));
  table.note(tag + ": assembly per Newton iteration [ms]", 1e3 * r.assemble / iterations);
  table.note(tag + ": linear solve per Newton iteration [ms]", 1e3 * r.solve / iterations);
  table.note(tag + ": last punch node x / a", r.a_last / kA);
  table.note(tag + ": first free top node x / a", r.a_next / kA);
  table.note(tag + ": q(0.02 a) / q_u", q_at(r, 0.02 * kA) / ref.q);
  fig.q04 = q_at(r, 0.04 * kA) / ref.q - 1;
  table.note(tag + ": overshoot q(0.04 a) / q_u - 1", fig.q04);
  // Hardening over the last quarter of the travel, relative to the initial (elastic) slope: a
  // perfectly plastic limit gives ~0; a locked mesh keeps rising.
  const double s0 = r.q[0] / r.delta[0];
  const double s_end = (r.q.back() - q_at(r, 0.75 * travel)) / (0.25 * travel);
  table.note(tag + ": end slope / elastic slope", s_end / s0);
  if (travel >= 0.08 * kA - 1e-12) {
    fig.q08 = q_at(r, 0.08 * kA) / ref.q - 1;
    fig.rise = (q_at(r, 0.08 * kA) - q_at(r, 0.04 * kA)) / ref.q;
    table.note(tag + ": overshoot q(0.08 a) / q_u - 1", fig.q08);
    table.note(tag + ": rise (q(0.08 a) - q(0.04 a)) / q_u", fig.rise);
  }
  return fig;
}

void study(double b1, validation::ResultTable& table) {
  const Prandtl ref = prandtl(b1);
  table.note(fmt::format("b1 = {}: phi [deg]", b1), ref.phi * 180 / M_PI);
  table.note(fmt::format("b1 = {}: c = b2 / sqrt(2 - b1^2) [MPa]", b1), ref.c);
  table.note(fmt::format("b1 = {}: N_c", b1), ref.Nc);
  table.note(fmt::format("b1 = {}: Prandtl q_u = c N_c [MPa]", b1), ref.q);
  std::ofstream csv(validation::output_dir() / fmt::format("load_b1_{}.csv", b1));
  csv << "formulation,h,delta_mm,q_mpa,q_over_prandtl\n";
  const std::vector<double> meshes = {0.2 * kA, 0.1 * kA, 0.05 * kA};
  // Standard triangle to 0.04a (40 increments): beyond it the finest mesh stops converging.
  std::vector<Figures> standard, fbar;
  for (double h : meshes)
    standard.push_back(record(run_punch(h, b1, "standard", 0.04 * kA, 40), "standard", ref,
                              0.04 * kA, table, csv));
  // F-bar to 0.08a with the same step (80 increments).
  for (double h : meshes)
    fbar.push_back(record(run_punch(h, b1, "fbar", 0.08 * kA, 80), "fbar", ref, 0.08 * kA,
                          table, csv));
  fmt::print("\n  h     standard q(0.04a)/q_u-1   fbar q(0.04a)/q_u-1   fbar q(0.08a)/q_u-1   "
             "fbar rise 0.04a->0.08a\n");
  for (std::size_t k = 0; k < meshes.size(); ++k)
    fmt::print("  a/{:<3} {:+8.2f} %               {:+8.2f} %             {:+8.2f} %             "
               "{:+8.2f} %\n", std::lround(kA / meshes[k]), 100 * standard[k].q04,
               100 * fbar[k].q04, 100 * fbar[k].q08, 100 * fbar[k].rise);
  fmt::print("\n");

  // Locking detector: the standard triangle at h = a/5 overshoots q_u by more than 10 %. A
  // locking-free linear element overshoots a punch limit load by O(h/a) (the corner
  // singularity) plus at most h/(2a) = 10 % from the smooth-punch effective width (half a
  // spacing beyond the last punch node); the locked one measures ~+40 %.
  table.note("locking detector: standard, h = a/5, overshoot (must be > 0.10)", standard[0].q04);
  EXPECT_GT(standard[0].q04, 0.10) << "the standard triangle no longer locks at h = a/5?";
  // The remedy: the finest limit load within 5 % of Prandtl (O(h/a) corner error and up to
  // h/(2a) = 2.5 % effective width at h = a/20).
  EXPECT_TRUE(table.check_rel("fbar, h = a/20: q(0.04 a) vs Prandtl q_u",
                              ref.q * (1 + fbar.back().q04), ref.q, 0.05));
  // A plateau: between 0.04a and 0.08a the load rises by less than 2 % of q_u (the locked
  // standard mesh rises by 6-10 %; a perfectly plastic limit load does not rise, up to the
  // geometric change of the embedded punch).
  EXPECT_TRUE(table.check_abs("fbar, h = a/20: rise (q(0.08 a) - q(0.04 a)) / q_u < 0.02",
                              fbar.back().rise, 0.0, 0.02));
}

}  // namespace

TEST(Validation, LockingPunch) {
  validation::ResultTable table;
  study(0.1, table);
}
