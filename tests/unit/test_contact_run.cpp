// Unit tests of the ACIM contact inside complete runs (SPEC §5): self-contact of a U-shaped
// strip, contact release without adhesion, the reach limit, the contact columns of history.csv,
// Newton convergence with a fixed contact set, the axisymmetric patch, a block pushed into a floor
// (node-to-segment elements) and a free particle landing on a floor. The kernel and the
// interface-mesh construction on their own are covered by test_contact.cpp; here everything goes
// through parse_case and Simulation::advance / run_simulation.
#include "pfem/contact/interface_kernel.hpp"
#include "pfem/driver/run_driver.hpp"
#include "pfem/fem/triangle_kernel.hpp"
#include "pfem/io/case.hpp"
#include "pfem/model/model.hpp"
#include "pfem/solver/simulation.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

using namespace pfem;
using nlohmann::json;

namespace {

// Prints a measured figure next to its reference so the test log quotes every number.
void note(const char* what, double value, const char* ref = "") {
  std::printf("  [measured] %-58s %.6e %s\n", what, value, ref);
}

// ---------------------------------------------------------------------------------------------
// Helpers that re-evaluate one converged increment from the outside.

struct StepStart {
  std::vector<Vec2> x;            // particle positions at t_n
  std::vector<StateVec> gauss;    // Gauss-point state at t_n (kept mesh only)
};

StepStart snapshot(const Simulation& sim) {
  return {sim.model().particles.x, sim.gauss_state()};
}

Vec6 element_increment(const std::vector<Vec2>& x1, const std::vector<Vec2>& x0,
                       const std::array<int32_t, 3>& n) {
  Vec6 du;
  for (int a = 0; a < 3; ++a) du.segment<2>(2 * a) = x1[n[a]] - x0[n[a]];
  return du;
}

// Response of every interface element of the last increment at its converged increment
// du = x_{n+1} - x_n (frictionless pairs: no stick memory is needed).
std::vector<InterfaceResponse> interface_responses(const Simulation& sim, const StepStart& s,
                                                   double dt) {
  std::vector<InterfaceResponse> out;
  const auto& X = sim.model().particles.x;
  for (const InterfaceElement& el : sim.interface_elements())
    out.push_back(interface_response(el, sim.model().contacts[el.pair],
                                     element_increment(X, s.x, {el.p, el.q1, el.q2}), dt, 0.0,
                                     1.0));
  return out;
}

// Nodal internal forces of the continuum alone (no contact) at the converged increment, from
// the same kernels as the solver (SPEC §3: total Lagrangian on the t_n configuration). Valid
// when the mesh is kept through the increment (remeshing.every = 0).
std::vector<Vec2> continuum_internal_forces(const Simulation& sim, const StepStart& s, double dt) {
  const Model& m = sim.model();
  const auto& X = m.particles.x;
  std::vector<Vec2> f(X.size(), Vec2::Zero());
  for (std::size_t e = 0; e < sim.triangles().size(); ++e) {
    const Triangle& t = sim.triangles()[e];
    const TriangleGeometry g =
        triangle_geometry({s.x[t[0]], s.x[t[1]], s.x[t[2]]}, m.analysis, m.thickness);
    const StepDeformation d = step_deformation(g, element_increment(X, s.x, t), m.analysis);
    MaterialPointInput in;
    in.E = d.E;
    in.state_n = &s.gauss[e];
    in.dt = dt;
    in.J = d.J;
    MaterialPointOutput out;
    m.materials[m.bodies[sim.triangle_body()[e]].material]->update(in, out);
    const Vec6 fe = internal_force(g, strain_operator(g, d, m.analysis), out.S);
    for (int a = 0; a < 3; ++a) f[t[a]] += fe.segment<2>(2 * a);
  }
  return f;
}

// ---------------------------------------------------------------------------------------------
// Case 1: a U-shaped strip (plane strain, h = 0.5 mm). Base [0, 3.5] x [0, 1], fixed at y = 0;
// arms 1 mm thick and 10 mm tall, inner faces at x = 1 and x = 2.5 (a 1.5 mm = 3 h slot). The
// outer faces of the top 3 mm are driven inwards by +-d(t) (x only), so the arm tips move as
// guided blocks and their inner faces stay parallel; they touch at d = 0.75 mm.

constexpr double kUh = 0.5;          // spacing
constexpr double kUslot = 1.5;       // initial gap between the inner faces
constexpr double kUpenalty = 1e5;    // K_N of the self-contact pair, MPa (100 E)

json u_case(bool self_pair, const json& table) {
  json j = json::parse(R"({
    "title": "U strip self-contact",
    "time": {"scheme": "quasi_static", "dt": 0.05, "end_time": 1.0},
    "newton": {"residual_tolerance": 1e-10},
    "remeshing": {"every": 0},
    "materials": {"m": {"type": "linear_elastic", "E": 1000.0, "nu": 0.3, "density": 1.0}},
    "bodies": [{"name": "u", "material": "m",
                "geometry": {"polygon": [[0, 0], [3.5, 0], [3.5, 11], [2.5, 11], [2.5, 1], [1, 1],
                                         [1, 11], [0, 11]],
                             "spacing": 0.5, "fill": "regular"}}],
    "output": {"progress": false}
  })");
  json neg = table;
  for (auto& row : neg) row[1] = -row[1].get<double>();
  j["boundary_conditions"] = json::array(
      {{{"select", {{"segment", {0.0, 0.0, 3.5, 0.0}}}}, {"type", "fixed"}},
       {{"select", {{"segment", {0.0, 8.0, 0.0, 11.0}}}}, {"type", "displacement"},
        {"components", {"x"}}, {"table", table}},
       {{"select", {{"segment", {3.5, 8.0, 3.5, 11.0}}}}, {"type", "displacement"},
        {"components", {"x"}}, {"table", neg}}});
  if (self_pair)
    j["contact"] = {{"defaults", {{"normal_penalty", kUpenalty}}},
                    {"pairs", json::array({{{"bodies", {"u", "u"}}}})}};
  return j;
}

enum class Arm { None, Left, Right };

Arm arm_of(const Vec2& x0) {
  if (x0.y() < 1.0 + 1e-9) return Arm::None;  // the base (slot floor included)
  if (x0.x() < 1.0 + 1e-9) return Arm::Left;
  if (x0.x() > 2.5 - 1e-9) return Arm::Right;
  return Arm::None;
}

// Apex on one arm, base on the other.
bool links_the_arms(const InterfaceElement& el, const Particles& P) {
  const Arm a = arm_of(P.x0[el.p]), b = arm_of(P.x0[el.q1]), c = arm_of(P.x0[el.q2]);
  return a != Arm::None && b == c && b != Arm::None && a != b;
}

// Smallest current distance x_right - x_left between inner-face particles at the same height
// (the lattice is symmetric, so every inner-face particle of the left arm has a partner on the
// right one). Negative: the arms overlap.
double min_inner_gap(const Particles& P) {
  std::map<long, std::pair<int32_t, int32_t>> rows;  // height index -> (left, right)
  for (std::size_t i = 0; i < P.size(); ++i) {
    if (P.x0[i].y() < 1.0 + 1e-9) continue;
    const long row = std::lround(P.x0[i].y() / kUh);
    if (std::abs(P.x0[i].x() - 1.0) < 1e-9) rows[row].first = int32_t(i);
    if (std::abs(P.x0[i].x() - 2.5) < 1e-9) rows[row].second = int32_t(i);
  }
  double g = 1e300;
  for (const auto& [row, lr] : rows) g = std::min(g, P.x[lr.second].x() - P.x[lr.first].x());
  return g;
}

std::vector<uint8_t> prescribed_particles(const Model& m) {
  std::vector<uint8_t> flag(m.particles.size(), 0);
  for (const DirichletCondition& d : m.dirichlet)
    for (int32_t i : d.particles) flag[i] = 1;
  for (const Tool& t : m.tools)
    for (int32_t i : t.nodes) flag[i] = 1;
  return flag;
}

// ---------------------------------------------------------------------------------------------
// Case 2: an elastic block [0, 4] x [0, 2] (h = 0.5, E = 1000, nu = 0.3) on rollers at y = 0,
// under a rigid punch wider than the block whose flat face starts g0 = 0.05 mm above the top.
// The punch goes down by 0.054 mm (compression 0.004 mm, strain 0.002), holds, then goes back
// up to 0.2 mm above its start.

constexpr double kBlockW = 4.0, kBlockH = 2.0, kGap0 = 0.05, kPress = 0.054, kLift = 0.2;
constexpr double kE = 1000.0, kNu = 0.3;

json block_punch_case() {
  json j = json::parse(R"({
    "title": "punch press and release",
    "time": {"scheme": "quasi_static", "dt": 0.05, "end_time": 1.0},
    "newton": {"residual_tolerance": 1e-10},
    "materials": {"m": {"type": "linear_elastic", "E": 1000.0, "nu": 0.3, "density": 1.0}},
    "bodies": [{"name": "block", "material": "m",
                "geometry": {"rectangle": [0, 0, 4, 2], "spacing": 0.5, "fill": "regular"}}],
    "boundary_conditions": [
      {"select": {"segment": [0, 0, 4, 0]}, "type": "fixed", "components": ["y"]},
      {"select": {"nearest": [2, 0]}, "type": "fixed", "components": ["x"]}
    ],
    "tools": [{"name": "punch", "outline": [[-1, 2.05], [5, 2.05], [5, 3], [-1, 3]],
               "spacing": 0.5}],
    "contact": {"pairs": [{"bodies": ["block", "punch"]}]},
    "output": {"progress": false, "vtu": false}
  })");
  j["tools"][0]["motion"] = {
      {"type", "displacement"},
      {"table", {{0.0, 0.0, 0.0}, {0.5, 0.0, -kPress}, {0.6, 0.0, -kPress}, {1.0, 0.0, kLift}}}};
  return j;
}

// Punch bottom at time t relative to the unloaded block top (negative: pressed in).
double punch_clearance(double t) {
  double u;
  if (t <= 0.5) u = -kPress * t / 0.5;
  else if (t <= 0.6) u = -kPress;
  else u = -kPress + (kLift + kPress) * (t - 0.6) / 0.4;
  return kGap0 + u;
}

}  // namespace

// =============================================================================================
// 1. Self-contact: the arms of the U touch through interface elements of the pair (u, u), do not
// interpenetrate beyond the penalty compliance, and exchange equal and opposite forces. Without
// the pair (control) the same motion drives the arms through each other.
TEST(ContactRun, SelfContactKeepsTheArmsOfAUStripApart) {
  // d: 0.72 mm at t = 0.5 (gap 0.06 mm), then 0.80 mm at t = 1 (0.1 mm of approach beyond
  // touching): seven increments in contact.
  const json table = {{0.0, 0.0}, {0.5, 0.72}, {1.0, 0.80}};
  const double approach = 2 * 0.80 - kUslot;  // overlap the arms would reach without contact
  const int steps = 20;
  const double dt = 0.05;

  // ---- control: no contact pair ----
  double control_overlap = 0;
  {
    const CaseConfig cfg = parse_case(u_case(false, table));
    Simulation sim(cfg, build_model(cfg));
    for (int k = 0; k < steps; ++k) ASSERT_TRUE(sim.advance(dt).converged) << "control " << k;
    EXPECT_TRUE(sim.interface_elements().empty());
    control_overlap = -min_inner_gap(sim.model().particles);
  }

  // ---- with the self-contact pair ----
  const CaseConfig cfg = parse_case(u_case(true, table));
  Simulation sim(cfg, build_model(cfg));
  const Particles& P = sim.model().particles;
  int first_linked_step = -1;
  double gap_when_linked = 0;
  std::size_t linked_first_step = 0;
  StepStart start;
  for (int k = 0; k < steps; ++k) {
    start = snapshot(sim);
    const double gap_n = min_inner_gap(P);
    const StepReport r = sim.advance(dt);
    ASSERT_TRUE(r.converged) << "step " << k << ": " << r.message;
    std::size_t linked = 0;
    for (const InterfaceElement& el : sim.interface_elements()) linked += links_the_arms(el, P);
    if (k == 0) linked_first_step = linked;
    if (linked > 0 && first_linked_step < 0) first_linked_step = k, gap_when_linked = gap_n;
  }
  const std::vector<InterfaceResponse> resp = interface_responses(sim, start, dt);

  // (a) Elements form between the arms as they approach, not before: at t = 0 a gap triangle
  // spanning the slot (1.5 mm + 2 f h_n between the shrunk boundaries) has a circumradius of at
  // least 0.805 mm, beyond the reach 1.4 h_n = 0.77 mm (h_n = 0.55 mm, the remesher's nodal
  // spacing, see test 3). They appear while the gap is still open, so contact is detected
  // before the faces touch.
  EXPECT_EQ(linked_first_step, 0u);
  ASSERT_GE(first_linked_step, 1);
  EXPECT_GT(gap_when_linked, 0.0);
  note("self: inner gap when arm-arm elements first appear [mm]", gap_when_linked);

  // (b) At the end the arms are in contact, and every active element links the two arms (no
  // spurious self-contact of an arm with itself or with the slot floor).
  std::size_t active = 0, active_linked = 0, linked = 0;
  for (std::size_t k = 0; k < resp.size(); ++k) {
    const bool l = links_the_arms(sim.interface_elements()[k], P);
    linked += l;
    active += resp[k].active;
    active_linked += resp[k].active && l;
  }
  EXPECT_GT(linked, 0u);
  EXPECT_GT(active, 0u);
  EXPECT_EQ(active_linked, active);
  // The statistics reported by the engine count the same active elements.
  EXPECT_EQ(sim.contact_stats().active, active);
  note("self: arm-arm interface elements / active", double(linked),
       ("/ " + std::to_string(active)).c_str());

  // (c) Interpenetration. Penalty contact lets the faces overlap by h_c |sigma_N| / K_N; with
  // sigma_N of the order of the nodal contact pressure p, the estimate is p_max h / K_N (h_c = h
  // on this matching lattice). The actual overlap must be of that scale: not larger than twice
  // the estimate (element stresses can exceed the nodal average near the ends of the contact
  // zone) and not vanishing either (penalty, not exact, enforcement).
  double p_max = 0;
  for (std::size_t i = 0; i < P.size(); ++i)
    if (arm_of(P.x0[i]) != Arm::None) p_max = std::max(p_max, std::abs(P.contact_pressure[i]));
  const double estimate = p_max * kUh / kUpenalty;
  const double overlap = std::max(0.0, -min_inner_gap(P));
  note("self: max contact pressure on the arms p_max [MPa]", p_max);
  note("self: penalty estimate p_max h / K_N [mm]", estimate);
  note("self: overlap of the inner faces with contact [mm]", overlap);
  note("self: engine max_penetration [mm]", sim.contact_stats().max_penetration);
  note("self: overlap without the contact pair (control) [mm]", control_overlap,
       "(kinematic approach 0.1)");
  ASSERT_GT(p_max, 0.0);
  EXPECT_LE(overlap, 2.0 * estimate);
  EXPECT_GE(overlap, 0.2 * estimate);
  // Control: without the pair the arms pass through each other by most of the 0.1 mm approach
  // (the rest is bending of the arms below the guided tips), hundreds of times the overlap
  // allowed with contact. This is what makes (c) able to fail.
  EXPECT_GT(control_overlap, 0.5 * approach);
  EXPECT_GT(control_overlap, 100 * overlap);

  // (d) Action = reaction. The contact force on each arm is measured from the arm's own
  // equilibrium: at every free particle the solver balanced the continuum internal force
  // against the contact force (no loads, no gravity), so sum over an arm of f_int(continuum)
  // is the force the contact exerts on that arm. It is compared with the forces of the
  // interface elements themselves.
  const std::vector<Vec2> fint = continuum_internal_forces(sim, start, dt);
  const std::vector<uint8_t> fixed = prescribed_particles(sim.model());
  std::vector<Vec2> fcontact(P.size(), Vec2::Zero());  // exerted by the interface on each node
  for (std::size_t k = 0; k < resp.size(); ++k) {
    const InterfaceElement& el = sim.interface_elements()[k];
    const int32_t n[3] = {el.p, el.q1, el.q2};
    for (int a = 0; a < 3; ++a) fcontact[n[a]] -= resp[k].force.segment<2>(2 * a);
  }
  Vec2 FL = Vec2::Zero(), FR = Vec2::Zero(), KL = Vec2::Zero(), KR = Vec2::Zero();
  for (std::size_t i = 0; i < P.size(); ++i) {
    const Arm a = arm_of(P.x0[i]);
    if (fixed[i] && fcontact[i].norm() > 0) ADD_FAILURE() << "contact on a prescribed particle";
    if (fixed[i] || a == Arm::None) continue;
    (a == Arm::Left ? FL : FR) += fint[i];
    (a == Arm::Left ? KL : KR) += fcontact[i];
  }
  note("self: contact force on the left arm, x [N]", FL.x());
  note("self: contact force on the right arm, x [N]", FR.x());
  note("self: |F_left + F_right| / |F_left|", (FL + FR).norm() / FL.norm());
  note("self: |F_left - interface forces on left| / |F_left|", (FL - KL).norm() / FL.norm());
  note("self: |F_left,y| / |F_left,x|", std::abs(FL.y()) / std::abs(FL.x()));
  // The right arm pushes the left one back (-x) and vice versa.
  EXPECT_LT(FL.x(), 0.0);
  EXPECT_GT(FR.x(), 0.0);
  // Round-off of the solve: the residual norm is below 1e-10 of the reference force norm (a
  // few times the contact force: reactions and contact forces dominate it), so a sum over the
  // ~100 free dofs of an arm is off by at most ~sqrt(100) * 1e-10 * ref ~ 3e-9 of the contact
  // force; 1e-8. (Measured: ~1e-14, the iteration overshoots the tolerance quadratically.)
  EXPECT_LT((FL + FR).norm(), 1e-8 * FL.norm());
  EXPECT_LT((FL - KL).norm(), 1e-8 * FL.norm());
  EXPECT_LT((FR - KR).norm(), 1e-8 * FR.norm());
  // Frictionless contact of faces that stay vertical: the force is normal to them (x). The faces
  // tilt only through the bending of the arms below the guided blocks; 1 % bounds that tilt.
  EXPECT_LT(std::abs(FL.y()), 0.01 * std::abs(FL.x()));
}

// =============================================================================================
// 1b. Self-contact with the default remeshing (every increment). The alpha shape of the U is
// rebuilt from its particles alone, so when the arms come within ~2.7 h of each other it may
// fill the slot with triangles that weld them together before any interface element acts. With
// a self-contact pair declared the arms must stay two separate parts of the boundary: no mesh
// triangle may join the left arm to the right one, and the run must reach the pressed state.
// (The engine keeps the previous connectivity of a self-contact body whenever the new alpha
// shape would weld it: Simulation::would_weld_self_contact. Before that, the slot filled with
// triangles at a gap of 2.7 h and the run stopped on inverted elements.)
TEST(ContactRun, SelfContactArmsAreNotWeldedByTheRemesher) {
  const json table = {{0.0, 0.0}, {0.5, 0.72}, {1.0, 0.80}};
  json j = u_case(true, table);
  j["remeshing"]["every"] = 1;
  const CaseConfig cfg = parse_case(j);
  Simulation sim(cfg, build_model(cfg));
  const Particles& P = sim.model().particles;
  for (int k = 0; k < 20; ++k) {
    const double gap_n = min_inner_gap(P);
    const StepReport r = sim.advance(0.05);
    std::size_t welds = 0;
    for (const Triangle& t : sim.triangles()) {
      bool left = false, right = false;
      for (int32_t i : t) {
        left |= arm_of(P.x0[i]) == Arm::Left;
        right |= arm_of(P.x0[i]) == Arm::Right;
      }
      welds += left && right;
    }
    ASSERT_EQ(welds, 0u) << "increment " << k + 1 << ": " << welds
                         << " triangles join the two arms, whose gap was " << gap_n << " mm";
    ASSERT_TRUE(r.converged) << "increment " << k + 1 << ": " << r.message;
  }
  EXPECT_GT(sim.contact_stats().active, 0u);
}

// =============================================================================================
// 2. Release: while the punch presses, contact is active and carries the load predicted by
// uniaxial plane-strain compression; once the punch is lifted there is no active element, no
// contact force and no contact pressure anywhere, and the block carries no load (no adhesion).
// Work of a tool (Simulation::tool_work, history.csv <tool>_work): a punch that starts touching
// the block compresses it by delta = 0.004 mm in 10 steps. The force grows linearly with the
// travel (elastic block in series with the penalty springs), so the trapezoidal rule is exact:
// W = F delta / 2, and the block stores it as strain energy except the penalty's share
// (p h_c / K_N = 1.1e-6 mm of the 0.004 mm, 0.03 %). Tolerance 0.5 %: geometric nonlinearity,
// O(strain) = 0.2 %.
TEST(ContactRun, ToolWorkEqualsTheStoredStrainEnergy) {
  json j = block_punch_case();
  // The face starts 1e-6 mm above the block (the work of the step in which contact begins is
  // then exact to 1e-6 / 4e-4), with nodes between the block's (spacing 0.4 against 0.5).
  j["tools"][0]["outline"] = json::parse("[[-1, 2.000001], [5, 2.000001], [5, 3], [-1, 3]]");
  j["tools"][0]["spacing"] = 0.4;
  const double delta = 0.004;
  j["tools"][0]["motion"]["table"] = {{0.0, 0.0, 0.0}, {0.5, 0.0, -delta - 1e-6}};
  j["time"]["end_time"] = 0.5;
  const CaseConfig cfg = parse_case(j);
  Simulation sim(cfg, build_model(cfg));
  ASSERT_EQ(sim.tool_work().size(), 1u);
  EXPECT_EQ(sim.tool_work()[0], 0.0);
  for (int k = 0; k < 10; ++k) {
    const StepReport r = sim.advance(0.05);
    ASSERT_TRUE(r.converged) << r.message;
    const double u = (delta + 1e-6) * sim.time() / 0.5 - 1e-6;  // compression
    const double F = -sim.tool_forces()[0].y();  // the punch pushes down
    ASSERT_GT(F, 0.0);
    const double W = sim.tool_work()[0];
    EXPECT_NEAR(W, 0.5 * F * u, 5e-3 * W) << "t = " << sim.time();
    EXPECT_NEAR(sim.energies().strain, W, 5e-3 * W) << "t = " << sim.time();
  }
}

// A punch that starts exactly on the block (same node positions) and presses it from the first
// step, with the zero predictor. The first Newton iteration is linearised about t_n, where the
// contacts are open and nothing couples to the punch: its correction is exactly zero. That zero
// once passed the round-off convergence test, and the first step was accepted at a residual of
// 0.7 with the block pushed 9 times the punch travel away. Every step must carry the uniaxial
// force F = E/(1 - nu^2) (u/H) W (1 %: geometric nonlinearity and penalty compliance, as in
// LiftedPunchReleasesTheBlockWithoutAdhesion).
TEST(ContactRun, PunchTouchingAtStartLoadsTheBlockFromTheFirstStep) {
  json j = block_punch_case();
  j["tools"][0]["outline"] = json::parse("[[-1, 2], [5, 2], [5, 3], [-1, 3]]");
  j["tools"][0]["motion"]["table"] = {{0.0, 0.0, 0.0}, {0.5, 0.0, -0.004}};
  j["time"]["end_time"] = 0.5;
  const CaseConfig cfg = parse_case(j);
  ASSERT_EQ(cfg.time.predictor, Predictor::Zero);
  Simulation sim(cfg, build_model(cfg));
  for (int k = 0; k < 3; ++k) {
    const StepReport r = sim.advance(0.05);
    ASSERT_TRUE(r.converged) << r.message;
    EXPECT_LT(r.residual, 1e-9) << "step " << k;
    const double u = 0.004 * sim.time() / 0.5;
    const double F_ref = kE / (1 - kNu * kNu) * u / kBlockH * kBlockW;
    EXPECT_NEAR(-sim.tool_forces()[0].y(), F_ref, 0.01 * F_ref) << "step " << k;
  }
}

TEST(ContactRun, LiftedPunchReleasesTheBlockWithoutAdhesion) {
  const CaseConfig cfg = parse_case(block_punch_case());
  Simulation sim(cfg, build_model(cfg));
  const Particles& P = sim.model().particles;
  const double dt = 0.05;
  // Uniform state sigma_yy = -E/(1 - nu^2) eps, sigma_xx = 0 (rollers + frictionless punch):
  // the linear triangles reproduce it exactly, so the force differs from the small-strain value
  // only by geometric nonlinearity O(eps) = 0.2 % and by the penalty compliance (p h_c / K_N =
  // 1.1e-6 mm of the 0.004 mm compression, 0.03 %). Tolerance 1 %.
  const double F_ref = kE / (1 - kNu * kNu) * (kPress - kGap0) / kBlockH * kBlockW;
  int pressed_steps = 0, released_steps = 0;
  double worst_force = 0, worst_balance = 0, sigma_pressed = 0;
  for (int k = 0; k < 20; ++k) {
    const StepReport r = sim.advance(dt);
    ASSERT_TRUE(r.converged) << "step " << k << ": " << r.message;
    const double t = sim.time();
    const Vec2 Ft = sim.tool_forces()[0];     // exerted by the punch on the block
    const Vec2 Rb = sim.reactions()[0] + sim.reactions()[1];  // supports on the block
    if (punch_clearance(t) < -1e-3) {
      // Pressed (t = 0.5, 0.55, 0.6): the punch is 0.004 mm into the unloaded block position.
      ++pressed_steps;
      EXPECT_GT(sim.contact_stats().active, 0u) << "t = " << t;
      EXPECT_LT(Ft.y(), 0.0) << "compressive: the punch pushes the block down";
      EXPECT_NEAR(-Ft.y(), F_ref, 0.01 * F_ref) << "t = " << t;
      // Frictionless flat punch: no tangential force (round-off of the solve).
      EXPECT_LT(std::abs(Ft.x()), 1e-8 * F_ref);
      // Equilibrium of the block: the supports carry exactly what the punch applies (residual
      // below 1e-10 of the force scale; 1e-8 leaves margin).
      EXPECT_LT((Ft + Rb).norm(), 1e-8 * F_ref);
      worst_force = std::max(worst_force, std::abs(-Ft.y() - F_ref) / F_ref);
      worst_balance = std::max(worst_balance, (Ft + Rb).norm() / F_ref);
      for (std::size_t i = 0; i < P.size(); ++i)
        if (!sim.model().is_tool_node(int32_t(i)))
          sigma_pressed = std::max(sigma_pressed, std::abs(P.state[i][1]));
    } else if (t > 0.6 + 1e-9) {
      // Lifted: from t = 0.65 on the punch is at least 0.028 mm clear of the block.
      ASSERT_GT(punch_clearance(t), 0.02);
      ++released_steps;
      EXPECT_FALSE(sim.interface_elements().empty()) << "still within reach: elements exist";
      EXPECT_EQ(sim.contact_stats().active, 0u) << "t = " << t;
      EXPECT_EQ(sim.contact_stats().max_penetration, 0.0);
      // Exactly zero: open interface elements contribute no force at all (no tension).
      EXPECT_EQ(Ft.x(), 0.0) << "t = " << t;
      EXPECT_EQ(Ft.y(), 0.0) << "t = " << t;
      std::size_t nonzero_pressure = 0, nonzero_traction = 0;
      for (std::size_t i = 0; i < P.size(); ++i) {
        nonzero_pressure += P.contact_pressure[i] != 0.0;
        nonzero_traction += P.contact_traction[i] != Vec2::Zero();
      }
      EXPECT_EQ(nonzero_pressure, 0u) << "t = " << t;
      EXPECT_EQ(nonzero_traction, 0u) << "t = " << t;
      // With the punch gone the block is unloaded: the supports carry nothing (residual level),
      // so the punch did not pull on it while leaving.
      EXPECT_LT(Rb.norm(), 1e-8 * F_ref) << "t = " << t;
    }
  }
  EXPECT_EQ(pressed_steps, 3);
  EXPECT_EQ(released_steps, 8);
  // The released block is stress free. In-plane: its top is free and it sits on rollers, so
  // equilibrium leaves only the transfer noise of the remeshed lattice; a punch that had kept
  // hold of the block would leave stresses of the order of the pressed one. 1e-3 separates the
  // two. Out of plane (sigma_zz, not constrained by equilibrium in plane strain): the path error
  // of the incremental update, O(eps) = 0.2 % of the pressed stress; 1 %.
  double in_plane = 0, out_of_plane = 0;
  for (std::size_t i = 0; i < P.size(); ++i) {
    if (sim.model().is_tool_node(int32_t(i))) continue;
    const StateVec& s = P.state[i];
    in_plane = std::max({in_plane, std::abs(s[0]), std::abs(s[1]), std::abs(s[3])});
    out_of_plane = std::max(out_of_plane, std::abs(s[2]));
  }
  note("release: reference force E' eps W [N]", F_ref);
  note("release: worst |F_punch - F_ref| / F_ref while pressed", worst_force, "(tol 1e-2)");
  note("release: worst |F_punch + F_supports| / F_ref", worst_balance, "(tol 1e-8)");
  note("release: max |sigma_yy| pressed [MPa]", sigma_pressed);
  note("release: max in-plane |sigma| after release [MPa]", in_plane, "(tol 1e-3 x pressed)");
  note("release: max |sigma_zz| after release [MPa]", out_of_plane, "(tol 1e-2 x pressed)");
  EXPECT_LT(in_plane, 1e-3 * sigma_pressed);
  EXPECT_LT(out_of_plane, 1e-2 * sigma_pressed);
}

// =============================================================================================
// 3. Reach: two blocks and a rigid wall, all paired, that stay 4 h or more apart never form an
// interface element. Control: the same run with reach_alpha = 2.5 forms them once the blocks are
// 4 h apart (but not at 6 h), so the emptiness does come from the reach limit.
namespace {

json reach_case(double reach_alpha) {
  json j = json::parse(R"({
    "title": "bodies beyond reach",
    "time": {"scheme": "quasi_static", "dt": 0.1, "end_time": 1.0},
    "materials": {"m": {"type": "linear_elastic", "E": 1000.0, "nu": 0.3, "density": 1.0}},
    "bodies": [
      {"name": "lower", "material": "m",
       "geometry": {"rectangle": [0, 0, 4, 1], "spacing": 0.5, "fill": "regular"}},
      {"name": "upper", "material": "m",
       "geometry": {"rectangle": [0, 4, 4, 5], "spacing": 0.5, "fill": "regular"}}
    ],
    "boundary_conditions": [
      {"select": {"body": "lower", "segment": [0, 0, 4, 0]}, "type": "fixed"},
      {"select": {"body": "upper", "segment": [0, 5, 4, 5]}, "type": "displacement",
       "table": [[0, 0, 0], [1, 0, -1]]}
    ],
    "tools": [{"name": "wall", "closed": false, "outline": [[7, 6], [7, -1]], "spacing": 0.5}],
    "contact": {"pairs": [{"bodies": ["lower", "upper"]}, {"bodies": ["upper", "wall"]},
                          {"bodies": ["lower", "wall"]}]},
    "output": {"progress": false}
  })");
  j["contact"]["defaults"] = {{"reach_alpha", reach_alpha}};
  return j;
}

}  // namespace

TEST(ContactRun, BodiesBeyondReachNeverFormInterfaceElements) {
  // Gaps: blocks 3 mm (6 h) apart at t = 0, 2 mm (4 h) at the end; wall 3 mm (6 h) away. A gap
  // triangle spanning a gap g has a circumradius R >= g / 2; between the aligned lattices the
  // best one has R = sqrt(h^2 + (g + 2 f h_n)^2) / 2 with the shrunk boundaries (f = 0.1). The
  // test is R <= reach_alpha * h_n, where h_n = 0.55 mm is the nodal spacing of the remesher
  // (mean length of the Delaunay edges, diagonals included, ~1.1 h). So R / h_n = 2.85 at 3 mm
  // and 1.96 at 2 mm: beyond the default reach 1.4 at every increment.
  {
    const CaseConfig cfg = parse_case(reach_case(1.4));
    ASSERT_EQ(cfg.contacts.size(), 3u);
    Simulation sim(cfg, build_model(cfg));
    const Particles& P = sim.model().particles;
    for (int k = 0; k < 10; ++k) {
      ASSERT_TRUE(sim.advance(0.1).converged) << k;
      EXPECT_TRUE(sim.interface_elements().empty()) << "increment " << k;
      EXPECT_EQ(sim.contact_stats().elements, 0u);
      EXPECT_EQ(sim.tool_forces()[0], Vec2::Zero());
      std::size_t loaded = 0;
      for (std::size_t i = 0; i < P.size(); ++i) loaded += P.contact_pressure[i] != 0.0;
      EXPECT_EQ(loaded, 0u);
    }
    // The upper block did come down by 1 mm (the run really moved the bodies closer).
    double ymin = 1e300;
    for (std::size_t i = 0; i < P.size(); ++i)
      if (P.body[i] == 1) ymin = std::min(ymin, P.x[i].y());
    EXPECT_NEAR(ymin, 3.0, 1e-9);
  }
  // Control, reach_alpha = 2.5: R / h_n = 2.85 at 3 mm (rejected, the first increment) and 1.96
  // at 2 mm (accepted, the last one).
  {
    const CaseConfig cfg = parse_case(reach_case(2.5));
    Simulation sim(cfg, build_model(cfg));
    std::size_t first = 0, last = 0;
    for (int k = 0; k < 10; ++k) {
      ASSERT_TRUE(sim.advance(0.1).converged) << k;
      if (k == 0) first = sim.interface_elements().size();
      last = sim.interface_elements().size();
    }
    note("reach control (alpha 2.5): elements at 6 h / at 4 h", double(first),
         ("/ " + std::to_string(last)).c_str());
    EXPECT_EQ(first, 0u);
    EXPECT_GT(last, 0u);
    EXPECT_EQ(sim.contact_stats().active, 0u);  // formed, but open
  }
}

// =============================================================================================
// 4. history.csv of run_simulation has the contact columns written by the run driver, and every
// row holds the contact statistics and punch force of that increment; the statistics themselves
// agree with the interface elements (max penetration = max of -h_c eps_N over active ones).
TEST(ContactRun, HistoryCsvContactColumnsMatchContactStats) {
  const CaseConfig cfg = parse_case(block_punch_case());
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("pfem_test_contact_run_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  struct Row {
    std::size_t increment, elements, active, sliding;
    double pen, pen_h, fx, fy;
  };
  std::vector<Row> rows;
  std::vector<Vec2> x_prev;  // positions at t_n of the increment being observed
  double worst_stat = 0, pen_pressed = 0, p_pressed = 0;
  Simulation::MeshingCorrections corrections;  // the totals at the last increment
  const IncrementObserver observer = [&](const Simulation& sim, const StepReport&) {
    const Particles& P = sim.model().particles;
    corrections = sim.meshing_corrections();
    if (x_prev.empty()) x_prev = P.x0;  // first increment starts from the initial positions
    const ContactStats& c = sim.contact_stats();
    rows.push_back({sim.increment(), c.elements, c.active, c.sliding, c.max_penetration,
                    c.max_penetration_ratio, sim.tool_forces()[0].x(), sim.tool_forces()[0].y()});
    // Recompute the statistics from the elements at the converged increment.
    double pen = 0, pen_h = 0;
    std::size_t active = 0;
    for (const InterfaceElement& el : sim.interface_elements()) {
      const InterfaceResponse r = interface_response(
          el, sim.model().contacts[el.pair], element_increment(P.x, x_prev, {el.p, el.q1, el.q2}),
          cfg.time.dt, 0.0, 1.0);
      if (!r.active) continue;
      ++active;
      pen = std::max(pen, -el.hc * r.eps_n);
      pen_h = std::max(pen_h, -el.hc * r.eps_n / P.h[el.p]);
    }
    EXPECT_EQ(active, c.active) << "increment " << sim.increment();
    EXPECT_EQ(c.elements, sim.interface_elements().size());
    // Same formula, same data: equal to round-off of the recomputed increments.
    EXPECT_NEAR(pen, c.max_penetration, 1e-12 + 1e-9 * pen);
    EXPECT_NEAR(pen_h, c.max_penetration_ratio, 1e-12 + 1e-9 * pen_h);
    worst_stat = std::max(worst_stat, std::abs(pen - c.max_penetration));
    if (std::abs(sim.time() - 0.6) < 1e-9) {
      pen_pressed = c.max_penetration;
      p_pressed = -sim.tool_forces()[0].y() / kBlockW;  // mean contact pressure
    }
    x_prev = P.x;
  };
  RunOptions opts;
  opts.out_dir = dir.string();
  opts.progress = false;
  opts.quiet = true;
  const RunResult res = run_simulation(cfg, opts, observer);
  ASSERT_TRUE(res.completed) << res.message;
  ASSERT_EQ(rows.size(), res.increments);

  std::ifstream in(dir / "history.csv");
  ASSERT_TRUE(in.good());
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  {
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) header.push_back(cell);
  }
  auto column = [&](const std::string& name) {
    for (std::size_t k = 0; k < header.size(); ++k)
      if (header[k] == name) return int(k);
    ADD_FAILURE() << "history.csv has no column " << name << ": " << line;
    return -1;
  };
  const int c_inc = column("increment"), c_el = column("contact_elements"),
            c_act = column("active_contacts"), c_sl = column("sliding_contacts"),
            c_pen = column("max_penetration"), c_penh = column("max_penetration_over_h"),
            c_fx = column("punch_fx"), c_fy = column("punch_fy");
  ASSERT_TRUE(c_inc >= 0 && c_el >= 0 && c_act >= 0 && c_sl >= 0 && c_pen >= 0 && c_penh >= 0 &&
              c_fx >= 0 && c_fy >= 0);
  // Optional column (being added to the driver): points where paired boundaries cross. The
  // punch penetrates 1e-6 mm, far less than the 0.05 mm shrink, so there is none in this run.
  int c_ovl = -1;
  for (std::size_t k = 0; k < header.size(); ++k)
    if (header[k] == "contact_overlaps") c_ovl = int(k);
  std::size_t n = 0, rows_active = 0;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::vector<std::string> cell;
    std::stringstream ss(line);
    for (std::string s; std::getline(ss, s, ',');) cell.push_back(s);
    ASSERT_EQ(cell.size(), header.size()) << line;
    ASSERT_LT(n, rows.size());
    const Row& r = rows[n++];
    EXPECT_EQ(std::stoul(cell[c_inc]), r.increment);
    EXPECT_EQ(std::stoul(cell[c_el]), r.elements);
    EXPECT_EQ(std::stoul(cell[c_act]), r.active);
    EXPECT_EQ(std::stoul(cell[c_sl]), r.sliding);
    rows_active += r.active > 0;
    if (c_ovl >= 0) EXPECT_EQ(std::stoul(cell[c_ovl]), 0u) << "increment " << r.increment;
    // Written with 6 significant digits (penetrations) and 10 (forces): half a unit in the last
    // digit is at most 5e-6 and 5e-10 relative; 1e-5 and 1e-9. Zeros are written exactly.
    EXPECT_NEAR(std::stod(cell[c_pen]), r.pen, 1e-5 * r.pen);
    EXPECT_NEAR(std::stod(cell[c_penh]), r.pen_h, 1e-5 * r.pen_h);
    EXPECT_NEAR(std::stod(cell[c_fx]), r.fx, 1e-9 * std::abs(r.fx));
    EXPECT_NEAR(std::stod(cell[c_fy]), r.fy, 1e-9 * std::abs(r.fy));
  }
  EXPECT_EQ(n, rows.size());
  EXPECT_EQ(rows_active, 3u);  // t = 0.5, 0.55, 0.6
  // The penetration of the pressed punch is the penalty compliance: uniform pressure p on equal
  // elements (h_c = h = 0.5 mm, punch and block nodes coincide) gives h_c p / K_N per element;
  // K_N = 1e6 MPa (default). p is taken as F / W on the initial width: the block widens by
  // nu/(1 - nu) eps ~ 0.1 %, so 1 %.
  const double pen_ref = 0.5 * p_pressed / 1e6;
  note("history: worst |max_penetration - recomputed| [mm]", worst_stat);
  note("history: max_penetration pressed [mm]", pen_pressed);
  note("history: estimate h_c p / K_N [mm]", pen_ref);
  EXPECT_NEAR(pen_pressed, pen_ref, 0.01 * pen_ref);
  // summary.json meshing_corrections holds the simulation's run totals: one interface build per
  // increment (the one at t = 0 serves the first increment; a cut-back reuses its increment's
  // mesh). The punch presses 0.004 mm, far less than the 0.05 mm shrink, so no node needs a
  // node-to-segment element, and the block's triangles never reach into the punch.
  std::ifstream sf(dir / "summary.json");
  const json summary = json::parse(sf);
  ASSERT_TRUE(summary.contains("meshing_corrections")) << summary.dump();
  const json& mc = summary["meshing_corrections"];
  EXPECT_EQ(mc["interface_builds"].get<std::size_t>(), res.increments);
  EXPECT_EQ(mc["interface_builds"].get<std::size_t>(), corrections.interface_builds);
  EXPECT_EQ(mc["gap_elements_rejected_outside"].get<std::size_t>(), corrections.gap_rejected_outside);
  EXPECT_EQ(mc["gap_elements_capped_extended"].get<std::size_t>(), corrections.gap_capped_extended);
  EXPECT_EQ(mc["penetrated_nodes"].get<std::size_t>(), 0u);
  EXPECT_EQ(mc["tool_covering_triangles_removed"].get<std::size_t>(), 0u);
  std::filesystem::remove_all(dir);
}

// =============================================================================================
// 5. Newton convergence with a fixed contact set. StepReport exposes only the final residual and
// the iteration count, not the per-iteration history, so the history is recovered from the
// outside: an increment that fails to converge leaves the simulation unchanged (simulation.hpp),
// so advancing the same increment with newton.max_iterations = m (and unreachable tolerances)
// reports the residual and the relative correction after m iterations, m = 1, 2, ... The result
// of the final, converged attempt is checked against an undisturbed run.
TEST(ContactRun, NewtonConvergesQuadraticallyOnceTheContactSetIsFixed) {
  // U strip pressed from d = 0.78 (fully developed contact, t = 0.8) to 0.80 in one increment.
  const json table = {{0.0, 0.0}, {0.5, 0.72}, {0.8, 0.78}, {1.0, 0.80}};
  CaseConfig cfg = parse_case(u_case(true, table));
  const CaseConfig reference_cfg = cfg;
  Simulation sim(cfg, build_model(cfg)), reference(reference_cfg, build_model(reference_cfg));
  for (int k = 0; k < 16; ++k) {
    ASSERT_TRUE(sim.advance(0.05).converged);
    ASSERT_TRUE(reference.advance(0.05).converged);
  }
  const StepStart start = snapshot(sim);
  NewtonConfig trial = cfg.newton;
  trial.residual_tolerance = 1e-300;
  trial.displacement_tolerance = 1e-300;
  std::vector<double> res, corr;  // relative residual and correction after m iterations
  bool converged = false;
  for (int m = 1; m <= 12 && !converged; ++m) {
    trial.max_iterations = m;
    sim.set_newton(trial);
    const StepReport r = sim.advance(0.2);
    converged = r.converged;  // only the round-off test can end it with these tolerances
    if (!converged) {
      res.push_back(r.residual);
      corr.push_back(r.displacement);
      std::printf("  [measured] iteration %d: relative residual %.3e, correction %.3e\n", m,
                  r.residual, r.displacement);
    }
  }
  sim.set_newton(cfg.newton);
  ASSERT_TRUE(converged);
  ASSERT_GE(res.size(), 3u);
  // The failed attempts changed nothing: the converged state equals the undisturbed run (which
  // stops at the 1e-10 residual tolerance instead of round-off: 1e-9 mm).
  const StepReport rr = reference.advance(0.2);
  ASSERT_TRUE(rr.converged);
  double dev = 0;
  for (std::size_t i = 0; i < sim.model().particles.size(); ++i)
    dev = std::max(dev, (sim.model().particles.x[i] - reference.model().particles.x[i]).norm());
  note("newton: max position difference to the undisturbed run [mm]", dev, "(tol 1e-9)");
  EXPECT_LT(dev, 1e-9);

  // Contact set: the elements active at the start of the increment (gap0 <= 0) are exactly
  // those active at convergence ...
  const std::vector<InterfaceResponse> resp = interface_responses(sim, start, 0.2);
  double du = 0, min_gap = 1e300;
  for (std::size_t i = 0; i < start.x.size(); ++i)
    du += (sim.model().particles.x[i] - start.x[i]).squaredNorm();
  du = std::sqrt(du);
  std::size_t changed = 0, active = 0;
  for (std::size_t k = 0; k < resp.size(); ++k) {
    const InterfaceElement& el = sim.interface_elements()[k];
    changed += (el.gap0 <= 0) != resp[k].active;
    active += resp[k].active;
    min_gap = std::min(min_gap, std::abs(el.hc * resp[k].eps_n));
  }
  EXPECT_GT(active, 0u);
  EXPECT_EQ(changed, 0u);
  // ... and from iterate k_fixed on no gap can change sign: the distance left to the solution,
  // bounded by the sum of the later corrections, is below half the smallest |gap| at the
  // solution (a gap moves by at most twice the largest nodal displacement change).
  std::size_t k_fixed = corr.size();
  for (std::size_t k = 0; k < corr.size(); ++k) {
    double remaining = 0;
    for (std::size_t j = k + 1; j < corr.size(); ++j) remaining += corr[j] * du;
    if (2 * remaining < min_gap) {
      k_fixed = k;
      break;
    }
  }
  ASSERT_LT(k_fixed, corr.size());
  note("newton: smallest |gap| at the solution [mm]", min_gap);
  note("newton: contact set fixed from iteration", double(k_fixed + 1));
  // Quadratic convergence in the fixed-set regime. Order estimate log e_{k+1} / log e_k for the
  // relative residual (iterate k in the regime) and for the correction delta_{k+1}, which
  // approximates the error of iterate k (so iterate k must be in the regime, k > k_fixed). For
  // Newton it is 2 + log C / log e_k with e_{k+1} = C e_k^2: within 0.25 of 2 for
  // 0.1 <= C <= 10 once e_k <= 1e-4, hence >= 1.75; a linear rate rho = 0.1 would give
  // 1 + log rho / log e_k <= 1.25 there. Pairs whose second member is at the round-off floor
  // (~1e-15 here; 1e-13 keeps clear of it) carry no information and are skipped.
  auto orders = [](const std::vector<double>& e, std::size_t from, const char* what) {
    std::size_t used = 0;
    for (std::size_t k = from; k + 1 < e.size(); ++k) {
      if (e[k] > 1e-4 || e[k + 1] < 1e-13) continue;
      const double order = std::log(e[k + 1]) / std::log(e[k]);
      note(what, order, "(>= 1.75)");
      EXPECT_GE(order, 1.75) << what << ", from iteration " << k + 1;
      ++used;
    }
    return used;
  };
  EXPECT_GE(orders(res, k_fixed, "newton: residual order log r_{k+1} / log r_k"), 1u);
  EXPECT_GE(orders(corr, k_fixed + 1, "newton: correction order log d_{k+1} / log d_k"), 1u);
}

// =============================================================================================
// 6. Axisymmetric patch test: two stacked cylinders r in [0, 2] (coincident nodes on the contact
// plane z = 1), uniform pressure q on the top, base on rollers, u_r = 0 on the axis. The exact
// solution is uniform uniaxial stress, so the contact pressure is q at every contact node,
// including the node on the axis, and the penetration is q h_c / K_N. The interface weight
// (revolved at the mean radius of q1, q2 and the apex projection) makes each element's force
// the consistent integral of N_p 2 pi r over its half of the apex's contact ring, and the
// nodal pressure divides by the consistent ring area (pi h^2 / 3 on the axis).
TEST(ContactRun, AxisymmetricPatchTransmitsUniformPressureExactly) {
  const double q = 0.04, KN = 1e6, h = 0.5;
  const json j = json::parse(R"({
    "analysis": {"type": "axisymmetric"},
    "time": {"scheme": "quasi_static", "dt": 1.0, "end_time": 1.0},
    "newton": {"residual_tolerance": 1e-12},
    "materials": {"m": {"type": "linear_elastic", "E": 100.0, "nu": 0.3, "density": 1.0}},
    "bodies": [
      {"name": "upper", "material": "m", "geometry": {"rectangle": [0, 1, 2, 2], "spacing": 0.5, "fill": "regular"}},
      {"name": "lower", "material": "m", "geometry": {"rectangle": [0, 0, 2, 1], "spacing": 0.5, "fill": "regular"}}],
    "boundary_conditions": [
      {"select": {"segment": [0, 0, 2, 0]}, "type": "fixed", "components": ["y"]},
      {"select": {"segment": [0, 0, 0, 2]}, "type": "fixed", "components": ["x"]}],
    "loads": [{"type": "pressure", "select": {"body": "upper", "segment": [0, 2, 2, 2]}, "value": 0.04}],
    "contact": {"pairs": [{"bodies": ["upper", "lower"], "normal_penalty": 1e6, "shrink_factor": 0.1}]},
    "output": {"progress": false, "vtu": false}})");
  const CaseConfig cfg = parse_case(j);
  Simulation sim(cfg, build_model(cfg));
  ASSERT_TRUE(sim.advance(1.0).converged);
  const Particles& P = sim.model().particles;
  double worst = 0, axis_p = -1;
  int nodes = 0;
  for (std::size_t i = 0; i < P.size(); ++i) {
    if (std::abs(P.x0[i].y() - 1.0) > 1e-9) continue;
    ++nodes;
    worst = std::max(worst, std::abs(P.contact_pressure[i] / q - 1));
    if (P.x0[i].x() == 0.0 && P.body[i] == 1) axis_p = P.contact_pressure[i];
  }
  note("axisymmetric patch: contact nodes", nodes);
  note("axisymmetric patch: max |p / q - 1|", worst, "(0)");
  note("axisymmetric patch: axis node pressure / q", axis_p / q, "(1)");
  note("axisymmetric patch: max penetration [mm]", sim.contact_stats().max_penetration,
       "(q h / K_N = 2e-8)");
  EXPECT_EQ(nodes, 10);  // 5 nodes on each side of z = 1
  // The discrete solution is exact up to the linear solve and the penalty compliance, which
  // changes the contact pressure by O(q / K_N) relative: 1e-8.
  EXPECT_LT(worst, 1e-8);
  EXPECT_NEAR(axis_p / q, 1.0, 1e-8);
  EXPECT_NEAR(sim.contact_stats().max_penetration, q * h / KN, 1e-3 * q * h / KN);
}

// =============================================================================================
// 7. Penetrated nodes keep contact: an elastic block (h = 0.5, E = 1000) under a top pressure
// p = 1 MPa rests on a rigid frictionless floor. After the first (equilibrium) increment the
// whole block is moved rigidly 0.05 mm = 0.1 h into the floor (no strain: the stresses stay those
// of equilibrium). With f = 0.04 the shrunk boundaries cross along the whole bottom (0.1 h >
// 2 f h), so the gap triangulation has no element there; every bottom node gets a node-to-segment
// element with gap -0.05 mm and the penalty pushes the block back out, in one increment, to the
// penalty equilibrium penetration p h_c / K_N (5e-5 mm), not 0.1 h. The increment after (gap
// elements again) returns to the first equilibrium, and the floor carries p W throughout.
TEST(ContactRun, BlockPushedIntoAFloorIsPushedBackToEquilibrium) {
  const double p = 1.0, KN = 1e4, h = 0.5, W = 2.0, depth = 0.05;
  const json j = json::parse(R"({
    "time": {"scheme": "quasi_static", "dt": 0.1, "end_time": 1.0},
    "newton": {"residual_tolerance": 1e-11},
    "remeshing": {"every": 0},
    "materials": {"m": {"type": "linear_elastic", "E": 1000.0, "nu": 0.3, "density": 1.0}},
    "bodies": [{"name": "block", "material": "m",
                "geometry": {"rectangle": [0, 0, 2, 1], "spacing": 0.5, "fill": "regular"}}],
    "boundary_conditions": [{"select": {"nearest": [1, 1]}, "type": "fixed", "components": ["x"]}],
    "loads": [{"type": "pressure", "select": {"segment": [0, 1, 2, 1]}, "value": 1.0}],
    "tools": [{"name": "floor", "closed": false, "outline": [[3, 0], [-1, 0]], "spacing": 0.5}],
    "contact": {"pairs": [{"bodies": ["block", "floor"], "normal_penalty": 1e4,
                           "shrink_factor": 0.04}]},
    "output": {"progress": false, "vtu": false}})");
  const CaseConfig cfg = parse_case(j);
  Simulation sim(cfg, build_model(cfg));
  Particles& P = sim.model().particles;
  std::vector<int32_t> bottom;
  for (std::size_t i = 0; i < P.size(); ++i)
    if (!sim.model().is_tool_node(int32_t(i)) && std::abs(P.x0[i].y()) < 1e-9)
      bottom.push_back(int32_t(i));
  ASSERT_EQ(bottom.size(), 5u);
  auto worst_penetration = [&]() {
    double w = 0;
    for (int32_t i : bottom) w = std::max(w, -P.x[i].y());
    return w;
  };
  ASSERT_TRUE(sim.advance(0.1).converged);
  EXPECT_EQ(sim.meshing_corrections().penetrated_nodes, 0u);
  std::vector<double> y_eq;
  for (int32_t i : bottom) y_eq.push_back(P.x[i].y());
  const double pen_eq = worst_penetration();
  EXPECT_NEAR(sim.tool_forces()[0].y(), p * W, 1e-8 * p * W);  // the floor pushes up
  // The pressure acts on the top edge at t_n (plane-strain lateral expansion: W (1 + O(nu p/E))).
  double top_lo = 1e300, top_hi = -1e300;
  for (std::size_t i = 0; i < P.size(); ++i)
    if (!sim.model().is_tool_node(int32_t(i)) && std::abs(P.x0[i].y() - 1.0) < 1e-9)
      top_lo = std::min(top_lo, P.x[i].x()), top_hi = std::max(top_hi, P.x[i].x());
  const double F_top = p * (top_hi - top_lo);
  // Rigid move into the floor.
  for (std::size_t i = 0; i < P.size(); ++i)
    if (!sim.model().is_tool_node(int32_t(i))) P.x[i].y() -= depth;
  sim.request_remesh();
  const StepReport r = sim.advance(0.1);
  ASSERT_TRUE(r.converged) << r.message;
  std::size_t held = 0;
  double s_inner = 0;  // spacing of the inner bottom nodes (their tributary width)
  for (const InterfaceElement& el : sim.interface_elements()) {
    const auto it = std::find(bottom.begin(), bottom.end(), el.p);
    if (!el.node_to_segment || it == bottom.end()) continue;
    ++held;
    EXPECT_NEAR(el.gap0, -depth + y_eq[std::size_t(it - bottom.begin())], 1e-12);
    if (std::abs(P.x0[el.p].x() - 1.0) < 1e-9) s_inner = el.weight / el.hc;
  }
  const double pen_pushed = worst_penetration();
  EXPECT_EQ(sim.contact_stats().overlaps, 0u);  // held, not reported
  const double F_pushed = sim.tool_forces()[0].y();
  // The run totals (summary.json meshing_corrections) count each held node once, per build.
  EXPECT_EQ(sim.meshing_corrections().penetrated_nodes, 5u);
  EXPECT_EQ(sim.meshing_corrections().interface_builds, 2u);
  ASSERT_TRUE(sim.advance(0.1).converged);
  EXPECT_EQ(sim.meshing_corrections().penetrated_nodes, 5u);
  EXPECT_EQ(sim.meshing_corrections().interface_builds, 3u);
  double back = 0;
  for (std::size_t k = 0; k < bottom.size(); ++k)
    back = std::max(back, std::abs(P.x[bottom[k]].y() - y_eq[k]));
  // Node-to-segment equilibrium of an inner bottom node: it carries p h on its tributary width
  // s (its nodal spacing, clamped to [h_c/2, 2 h_c]): K_N (g / h_c) s = p h, g = p h h_c / (K_N s).
  const double pen_nts = p * h * h / (KN * s_inner);
  note("pushed block: node-to-segment elements on the bottom row", double(held), "(5)");
  note("pushed block: equilibrium penetration before [mm]", pen_eq, "(p h / K_N = 5e-5)");
  note("pushed block: penetration after the push-out [mm]", pen_pushed, "(vs 0.05 pushed in)");
  note("pushed block: expected p h h_c / (K_N s) [mm]", pen_nts);
  note("pushed block: floor force after the push-out / (p L_top)", F_pushed / F_top, "(1)");
  note("pushed block: max |y - y_eq| one increment later [mm]", back);
  EXPECT_EQ(held, 5u);
  // Before: uniform pressure through the gap elements, penetration p h_c / K_N at the inner
  // nodes (the corner nodes carry half the load).
  EXPECT_NEAR(pen_eq, p * h / KN, 1e-3 * p * h / KN);
  // Pushed out in one increment to the penalty equilibrium of the node-to-segment elements, not
  // left 0.1 h deep. The corner nodes have the same spring for half the load, so the block
  // bends slightly and the inner nodes carry a little more than p h: 2 %.
  EXPECT_NEAR(pen_pushed, pen_nts, 0.02 * pen_nts);
  EXPECT_NEAR(F_pushed, F_top, 1e-8 * F_top);
  // Gap elements again: back at the first equilibrium (elastic, frictionless, rigid move), up
  // to the choice of gap triangles between coincident nodes (Delaunay ties: a node can be the
  // apex of one element or of two), which changes the discrete penetration by about 1 % of
  // p h / K_N.
  EXPECT_LT(back, 0.02 * p * h / KN);
}

// A particle merged into its partner (remeshing.merge_distance) has no equations of its own, so
// it takes no part in contact. A block, held at two top particles, hangs 0.001 mm above a rigid
// floor (an open gap, well within h/2). One bottom particle is moved 0.05 mm (0.1 h) from its
// neighbour, and the next remeshing merges the two. Lying by the floor, the follower would
// otherwise get a node-to-segment element as an interior particle within h/2 of a wall (it did
// before the fix: element (follower, floor, floor)). Open, that element has no stiffness, and in
// a quasi-static run it is the follower's only one: in the full industrial part with merging
// such a particle on the cover face made the tangent singular and stopped the run.
TEST(ContactRun, MergedParticleOnAWallGetsNoContactElement) {
  const json j = json::parse(R"({
    "time": {"scheme": "quasi_static", "dt": 0.1, "end_time": 1.0},
    "remeshing": {"every": 1, "merge_distance": 0.3},
    "materials": {"m": {"type": "linear_elastic", "E": 1000.0, "nu": 0.3, "density": 1.0}},
    "bodies": [{"name": "block", "material": "m",
                "geometry": {"rectangle": [0, 0, 2, 1], "spacing": 0.5, "fill": "regular"}}],
    "boundary_conditions": [{"select": {"nearest": [0.5, 1]}, "type": "fixed"},
                            {"select": {"nearest": [1.5, 1]}, "type": "fixed"}],
    "tools": [{"name": "floor", "closed": false, "outline": [[3, -0.001], [-1, -0.001]],
               "spacing": 0.5}],
    "contact": {"pairs": [{"bodies": ["block", "floor"], "normal_penalty": 1e4}]},
    "output": {"progress": false, "vtu": false}})");
  const CaseConfig cfg = parse_case(j);
  Simulation sim(cfg, build_model(cfg));
  Particles& P = sim.model().particles;
  ASSERT_TRUE(sim.advance(0.1).converged);
  // The bottom particles at x = 1.0 and 1.5: move the second next to the first.
  int32_t a = -1, b = -1;
  for (std::size_t i = 0; i < P.size(); ++i) {
    if (sim.model().is_tool_node(int32_t(i)) || std::abs(P.x0[i].y()) > 1e-9) continue;
    if (std::abs(P.x0[i].x() - 1.0) < 1e-9) a = int32_t(i);
    if (std::abs(P.x0[i].x() - 1.5) < 1e-9) b = int32_t(i);
  }
  ASSERT_TRUE(a >= 0 && b >= 0);
  P.x[b].x() = P.x[a].x() + 0.05;
  sim.request_remesh();
  const StepReport r = sim.advance(0.1);
  ASSERT_EQ(sim.merged_particle_count(), 1u);
  const int32_t follower = std::max(a, b);
  for (const InterfaceElement& el : sim.interface_elements())
    EXPECT_TRUE(el.p != follower && el.q1 != follower && el.q2 != follower)
        << "interface element (" << el.p << ", " << el.q1 << ", " << el.q2 << ")";
  ASSERT_TRUE(r.converged) << r.message;
  EXPECT_LT((P.x[follower] - P.x[std::min(a, b)]).norm(), 1e-12);  // it sits on its partner
}

// =============================================================================================
// 8. A free particle dropped onto a rigid floor (g = 9810 mm/s^2, drop 1 mm, impact speed
// sqrt(2 g H) = 140 mm/s, 0.14 mm per increment; Bossak and Newmark): it lands and stays on the
// floor instead of passing through, and never rebounds above its drop height (the rebound energy
// does not exceed the impact energy). The particle is one corner of a 4-particle body moved 3 mm
// away from the other three (which hang from two fixed particles), so that it is in no triangle;
// it has no spacing of its own (h = 0) and the mass of a square of the body spacing.
TEST(ContactRun, FreeParticleDroppedOnAFloorLandsAndStays) {
  for (const char* scheme : {"bossak", "newmark"}) {
    json j = json::parse(R"({
      "gravity": [0, -9810],
      "time": {"scheme": "bossak", "dt": 0.001, "end_time": 0.15},
      "materials": {"m": {"type": "linear_elastic", "E": 1000.0, "nu": 0.3, "density": 1.0}},
      "bodies": [{"name": "grain", "material": "m",
                  "geometry": {"rectangle": [0, 1, 0.5, 1.5], "spacing": 0.5, "fill": "regular"}}],
      "boundary_conditions": [{"select": {"box": [-1, 1.25, 1, 2]}, "type": "fixed"}],
      "tools": [{"name": "floor", "closed": false, "outline": [[4, 0], [2, 0]], "spacing": 0.5}],
      "contact": {"pairs": [{"bodies": ["grain", "floor"], "normal_penalty": 1e4}]},
      "output": {"progress": false, "vtu": false}})");
    j["time"]["scheme"] = scheme;
    const CaseConfig cfg = parse_case(j);
    Model m = build_model(cfg);
    int32_t g = -1;
    for (std::size_t i = 0; i < m.particles.size(); ++i)
      if ((m.particles.x[i] - Vec2(0.5, 1.0)).norm() < 1e-9) g = int32_t(i);
    ASSERT_GE(g, 0);
    m.particles.x[g] = m.particles.x0[g] = Vec2(3.1, 1.0);
    Simulation sim(cfg, std::move(m));
    const Particles& P = sim.model().particles;
    ASSERT_EQ(P.is_free[g], 1);
    const double mass = P.mass[g], gy = 9810.0, drop = 1.0;
    double y_min = 1e300, rebound = -1e300, impact_speed = 0;
    bool landed = false, had_element = false;
    for (int k = 0; k < 150; ++k) {
      const double v_before = P.v[g].y();
      const StepReport r = sim.advance(0.001);
      ASSERT_TRUE(r.converged) << scheme << " increment " << k << ": " << r.message;
      for (const InterfaceElement& el : sim.interface_elements()) had_element |= el.p == g;
      y_min = std::min(y_min, P.x[g].y());
      if (!landed && P.v[g].y() > v_before + 1e-9 && P.x[g].y() < 0.1) {
        landed = true;
        impact_speed = -v_before;
      }
      if (landed) rebound = std::max(rebound, P.x[g].y());
    }
    EXPECT_EQ(P.is_free[g], 1);
    const double E_impact = mass * gy * drop;                     // = 1/2 m v^2 at impact
    const double E_rebound = mass * gy * std::max(rebound, 0.0);  // at the top of the bounce
    std::printf("  %s:\n", scheme);
    note("free particle: speed one increment before the impact [mm/s]", impact_speed,
         "(sqrt(2 g H) = 140)");
    note("free particle: lowest y [mm]", y_min, "(floor y = 0)");
    note("free particle: highest y after the impact [mm]", rebound, "(drop 1 mm)");
    note("free particle: rebound / impact energy", E_rebound / E_impact, "(<= 1)");
    note("free particle: final y [mm]", P.x[g].y(), "(-m g / (K_N t) = -2.5e-10)");
    note("free particle: final speed [mm/s]", P.v[g].norm());
    EXPECT_TRUE(had_element) << scheme;
    EXPECT_TRUE(landed) << scheme;
    // No pass-through: it stops on the floor. The contact spring K_N A / h_c = K_N t = 1e4 N/mm
    // (A = h_c t: the particle has no h of its own) holds its weight m g = 2.5e-6 N at 2.5e-10
    // mm; the impact increment closes at most v dt = 0.14 mm against that spring, which stops
    // the particle within 1e-5 mm: 1e-3 mm bounds it with margin.
    EXPECT_GT(y_min, -1e-3) << scheme;
    EXPECT_LE(E_rebound, E_impact) << scheme;
    // At rest on the floor at the end: its weight on the spring.
    EXPECT_NEAR(P.x[g].y(), -mass * gy / (1e4 * 1.0), 1e-9) << scheme;
    EXPECT_LT(P.v[g].norm(), 1e-6 * impact_speed) << scheme;
  }
}
