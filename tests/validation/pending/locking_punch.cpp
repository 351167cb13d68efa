// validation.locking_punch (STUDY, not registered in CMake) — issue item 7: does the linear
// triangle (1 Gauss point, plane strain) lock under isochoric plastic flow?
//
// Set-up: plane strain, a rigid smooth flat punch of half-width a = 1 mm pressed into a
// weightless layer of powder_cap (half model, u_x = 0 on x = 0). The punch is the prescribed
// vertical displacement of the layer's top particles with x <= a (x free: smooth base); the
// punch force is that boundary condition's reaction. Layer 8a x 6a, bottom fixed in y, right
// side fixed in x. Mesh kept from t = 0 (remeshing.every = 0): a pure finite-element question,
// no remeshing or smoothing in the way. Quasi-static, newton.line_search on.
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
#include "pfem/model/model.hpp"
#include "validation_support.hpp"

#include <algorithm>
#include <chrono>

using namespace pfem;
using nlohmann::json;

namespace {

constexpr double kA = 1.0;             // punch half-width, mm
constexpr double kW = 8.0, kH = 6.0;   // half layer, mm
constexpr double kB2 = 10.0;           // DP cohesion b2, MPa
constexpr double kE = 20000, kNu = 0.3;
constexpr double kTravel = 0.04 * kA;  // punch travel, mm (limit load reached by ~0.02 a)
constexpr int kIncrements = 40;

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

json punch_case(double h, double b1) {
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
      {"time", {{"scheme", "quasi_static"}, {"dt", 1.0 / kIncrements}, {"end_time", 1.0}}},
      {"newton", {{"line_search", true}}},
      {"remeshing", {{"every", 0}}},
      {"materials", {{"powder", mat}}},
      {"bodies",
       {{{"name", "layer"},
         {"material", "powder"},
         {"geometry", {{"rectangle", {0.0, -kH, kW, 0.0}}, {"spacing_field", field}}}}}},
      {"boundary_conditions",
       {// 0: the punch (smooth: only u_y).
        {{"select", {{"segment", {0.0, 0.0, kA + tol, 0.0}}, {"tolerance", tol}}},
         {"type", "displacement"},
         {"components", {"y"}},
         {"table", {{0.0, 0.0}, {1.0, -kTravel}}}},
        {{"select", {{"segment", {0.0, -kH, 0.0, 0.0}}}}, {"type", "fixed"}, {"components", {"x"}}},
        {{"select", {{"segment", {kW, -kH, kW, 0.0}}}}, {"type", "fixed"}, {"components", {"x"}}},
        {{"select", {{"segment", {0.0, -kH, kW, -kH}}}}, {"type", "fixed"}, {"components", {"y"}}}}},
      {"output", {{"vtu", false}, {"progress", false}}}};
}

struct Run {
  double h = 0, b1 = 0;
  std::vector<double> delta, q;  // punch travel, mean punch pressure F / a
  bool completed = false;
  std::string message;
  std::size_t particles = 0, triangles = 0;
  double a_last = 0, a_next = 0;  // last punch node and first free top node
  double seconds = 0;
};

Run run_punch(double h, double b1) {
  const auto t0 = std::chrono::steady_clock::now();
  const CaseConfig cfg = validation::case_from_json(punch_case(h, b1));
  Run out;
  out.h = h, out.b1 = b1;
  const RunResult r = validation::run_quiet(cfg, [&](const Simulation& sim, const StepReport&) {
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
    out.delta.push_back(kTravel * sim.time());
    // Reaction of the punch condition on the layer: -y when pressing down.
    out.q.push_back(-sim.reactions()[0].y() / kA);
  });
  out.completed = r.completed;
  out.message = r.message;
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  validation::print_run_summary(fmt::format("h = {} b1 = {}", h, b1), out.particles, r,
                                out.seconds);
  return out;
}

// Pressure at a given travel (linear interpolation in the recorded curve).
double q_at(const Run& r, double d) {
  for (std::size_t k = 1; k < r.delta.size(); ++k)
    if (r.delta[k] >= d) {
      const double w = (d - r.delta[k - 1]) / (r.delta[k] - r.delta[k - 1]);
      return r.q[k - 1] + w * (r.q[k] - r.q[k - 1]);
    }
  return r.q.back();
}

void study(double b1, validation::ResultTable& table) {
  const Prandtl ref = prandtl(b1);
  table.note(fmt::format("b1 = {}: phi [deg]", b1), ref.phi * 180 / M_PI);
  table.note(fmt::format("b1 = {}: c = b2 / sqrt(2 - b1^2) [MPa]", b1), ref.c);
  table.note(fmt::format("b1 = {}: N_c", b1), ref.Nc);
  table.note(fmt::format("b1 = {}: Prandtl q_u = c N_c [MPa]", b1), ref.q);
  std::vector<Run> runs;
  for (double h : {0.2, 0.1, 0.05}) runs.push_back(run_punch(h, b1));
  std::ofstream csv(validation::output_dir() / fmt::format("load_b1_{}.csv", b1));
  csv << "h,delta_mm,q_mpa,q_over_prandtl\n";
  for (const Run& r : runs) {
    for (std::size_t k = 0; k < r.q.size(); ++k)
      csv << fmt::format("{},{:.6g},{:.8g},{:.6g}\n", r.h, r.delta[k], r.q[k], r.q[k] / ref.q);
    const std::string tag = fmt::format("b1 = {}, h = {}", b1, r.h);
    table.note(tag + ": particles", double(r.particles));
    table.note(tag + ": run time [s]", r.seconds);
    EXPECT_TRUE(r.completed) << tag << ": " << r.message;
    if (r.q.empty()) continue;
    table.note(tag + ": last punch node x / a", r.a_last / kA);
    table.note(tag + ": first free top node x / a", r.a_next / kA);
    table.note(tag + ": q(0.02 a) / q_u", q_at(r, 0.02 * kA) / ref.q);
    table.note(tag + ": q(0.03 a) / q_u", q_at(r, 0.03 * kA) / ref.q);
    table.note(tag + ": q(0.04 a) / q_u", r.q.back() / ref.q);
    // Hardening of the curve over the last quarter of the travel, relative to the initial
    // (elastic) slope: a perfectly plastic limit gives ~0; a locked mesh keeps rising.
    const double s0 = r.q[0] / r.delta[0];
    const double s_end = (r.q.back() - q_at(r, 0.75 * kTravel)) / (0.25 * kTravel);
    table.note(tag + ": end slope / elastic slope", s_end / s0);
  }
  // The assertion the remedy has to meet: the finest limit load within 5 % of Prandtl. A
  // locking-free linear element overshoots a punch limit load by O(h/a) (the corner
  // singularity): a few % at h = a/20; the smooth-punch effective width (half a spacing beyond
  // the last punch node) adds up to h/(2a) = 2.5 % more.
  if (!runs.back().q.empty())
    EXPECT_TRUE(table.check_rel(fmt::format("b1 = {}: q(0.04 a), h = a/20, vs Prandtl", b1),
                                runs.back().q.back(), ref.q, 0.05));
}

}  // namespace

TEST(Validation, LockingPunch) {
  validation::ResultTable table;
  study(0.1, table);
}
