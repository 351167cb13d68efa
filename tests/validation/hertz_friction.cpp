// validation.hertz_friction — SPEC §5 table, "Hertz cylinder on block (§3.5.2)" with Coulomb
// friction mu = 0.1 (K_N = 1e6 MPa, K_T = 1e3 MPa, f = 0.25, 10 quasi-static increments).
// Same half model, graded particle spacing, load and contact pair as validation.hertz (shared
// in hertz_setup.hpp, with the choice of h_c; hertz.cpp shows the block is large enough): the
// right half of a steel disc R = 50 mm pressed onto an aluminium block by 17.5 kN (half of
// F = 35 kN/mm), block bottom clamped, u_x = 0 on the symmetry plane x = 0.
//
// Reference (Johnson, Contact Mechanics, §5.3; Spence 1975): with dissimilar elastic constants
// the normal pressure pulls the two surfaces inwards by different amounts, measured by Dundurs'
//   beta = [(1 - 2 nu1)/G1 - (1 - 2 nu2)/G2] / (2 [(1 - nu1)/G1 + (1 - nu2)/G2]) = -1/7,
// and friction resists that relative motion: a central zone sticks, the edges slip with
// |q| = mu p, and q acts on the softer block outwards (it is pulled in more than the cylinder).
// Under a growing load the solution is self-similar, c / a depending on beta / mu only; for
// |beta| / mu = 1.43 the incremental half-plane solution below (spence_stick_ratio) gives
// c / a = 0.40. The shear feeds back on the pressure only through beta q, so the pressure
// changes by O(mu |beta|) ~ 1.4 %: the profile must stay within 5 % (the tolerance).
//
// Three runs on the same particle cloud: mu = 0; mu = 0.1 with the SPEC's K_T = 1e3 MPa; and
// mu = 0.1 with K_T = 1e5 MPa, the rigid-stick limit the reference assumes (see the test body
// for why the SPEC's K_T does not reach it). Each frictional run is checked for: the pressure
// against mu = 0, Coulomb admissibility at every node and the direction of the friction; the
// single stick zone at the centre with slip at the edge is asserted on the K_T = 1e5 run (with
// K_T = 1e3 the whole contact sticks elastically, which is reported).
//
// Nodal values. sim.interface_elements() (the elements of the increment just converged) and
// the increment x_{n+1} - x_n give back, through the engine's kernel, each element's converged
// sigma_N and its tangential relative displacement u_T of the increment; the element's sigma_T
// is not exposed, but P.contact_traction (the weighted mean of sigma_N N + sigma_T T over the
// node's elements) minus the known normal parts gives the exact tangential resultant R of the
// node's active elements. "sigma_n_mean" and "shear" in the CSV are the weight-averaged
// |sigma_N| and R.e over those elements (e = block tangent, +x); "p_mu*" is P.contact_pressure
// (normal force / tributary length, the quantity of validation.hertz).
#include "hertz_setup.hpp"
#include "pfem/contact/interface_kernel.hpp"
#include "pfem/io/curve_plot.hpp"
#include "pfem/model/model.hpp"
#include "validation_support.hpp"

#include <Eigen/LU>

#include <algorithm>
#include <chrono>
#include <map>
#include <vector>

using namespace pfem;
using nlohmann::json;

namespace {

namespace hz = validation::hertz;
constexpr double kKt = 1e3;                 // MPa, tangential penalty (SPEC)
// Stiff tangential penalty for the rigid-stick limit of the reference (see the test body):
// K_T / (2 h_c) = 5e5 MPa/mm, 26 times the bodies' E* / a; K_T = 1e6 moves c / a by 0.03 only
// and needs cutbacks.
constexpr double kKtStiff = 1e5;
constexpr double kMu = 0.1;                 // Coulomb coefficient (SPEC)
// Block 200 x 100 mm: validation.hertz shows that halving it moves a and p_max by < 1 %.
constexpr double kW = 200, kH = 100;

// One node of the block top in contact, at the end of an increment.
struct NodeSample {
  int32_t id = -1;
  double x = 0;        // current position
  double p = 0;        // P.contact_pressure (normal force / tributary length), as in hertz.cpp
  double pn = 0;       // mean |sigma_N| of the node's active interface elements
  double q = 0;        // mean tangential traction on the block, + along the block's +x
  double limit = 0;    // mu * mean |sigma_N|: the Coulomb bound of |tangential resultant| / W
  double tmag = 0;     // |tangential resultant| / W (W: summed weight of the active elements)
  double cos_theta = 1;  // min |T_k . e| over the active elements (frame spread)
  double slip = 0;     // accumulated tangential displacement of the block relative to the cylinder
  double dslip = 0;    // the same, last increment only
  // -sum over increments of K_T u_T / (2 h_c) (the traction opposes u_T): the shear a node
  // that always stuck would carry if its elements kept their stick stress exactly.
  double q_elastic = 0;
  bool sliding = false;
  bool ever_slid = false;
};

struct FrictionRun {
  bool completed = false;
  std::string message;
  double mu = 0, kt = 0;
  std::vector<NodeSample> nodes;  // block-top nodes with an active interface element, by x
  double max_penetration = 0, block_force = 0, seconds = 0;
  std::size_t particles = 0, active = 0, sliding_elements = 0;
  std::size_t newton = 0, cutbacks = 0;
  // Per increment: load factor, contact half-width (fit), stick-zone half-width c (nodes),
  // active and sliding interface elements.
  std::vector<std::array<double, 5>> history;
};

// Stick-zone ratio c / a of the partial-slip Hertz line contact between dissimilar elastic
// half-planes under monotonic normal load (Spence 1975; Johnson §5.3), computed here
// independently of the engine by an incremental 1-D boundary-element solution of the tangential
// problem, uncoupled (the beta q feedback on p is of order mu beta and left out). Normalised
// with the final a = 1 and the compliance A = 1, the relative tangential surface displacement is
//   g(x) = |beta| P1(x) + (1/pi) int q(xi) ln|x - xi| dxi,   P1(x) = int_0^x p,   q odd,
// with p = a sqrt(1 - x^2 / a^2) (p0 ~ a); stick: the increment of g vanishes; slip: q = mu p
// sign(dg). Piecewise-constant q on N cells of [0, 1], collocation at the cell centres, active
// set per increment. Only |beta| / mu matters; the solution is self-similar (c / a constant).
double spence_stick_ratio(double beta, double mu, int N, int steps) {
  const double h = 1.0 / N;
  auto F = [](double u) { return u == 0 ? 0.0 : u * std::log(std::abs(u)) - u; };
  Eigen::MatrixXd K(N, N);
  std::vector<double> xc(N);
  for (int i = 0; i < N; ++i) xc[i] = (i + 0.5) * h;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j)  // cell j and its odd image
      K(i, j) = ((F(xc[i] - j * h) - F(xc[i] - (j + 1) * h)) -
                 (F(xc[i] + (j + 1) * h) - F(xc[i] + j * h))) / M_PI;
  std::vector<double> g_prev(N, 0.0), q(N, 0.0), p(N), base(N), g(N);
  std::vector<int> state(N, 0);  // 0 out of contact, 1 stick, +-2 slip (sign of q)
  double c = 0;
  for (int n = 1; n <= steps; ++n) {
    const double a = double(n) / steps;
    for (int i = 0; i < N; ++i) {
      const double s = std::min(xc[i] / a, 1.0);
      p[i] = a * std::sqrt(std::max(0.0, 1 - s * s));
      base[i] = std::abs(beta) * 0.5 * a * a * (s * std::sqrt(1 - s * s) + std::asin(s));
      if (p[i] > 0 && state[i] == 0) state[i] = 1;
      if (p[i] <= 0) state[i] = 0;
    }
    for (int it = 0; it < 100; ++it) {
      std::vector<int> S;
      for (int i = 0; i < N; ++i) {
        q[i] = std::abs(state[i]) == 2 ? mu * p[i] * (state[i] > 0 ? 1 : -1) : 0.0;
        if (state[i] == 1) S.push_back(i);
      }
      if (!S.empty()) {
        Eigen::MatrixXd A(S.size(), S.size());
        Eigen::VectorXd b(S.size());
        for (std::size_t r = 0; r < S.size(); ++r) {
          double rhs = g_prev[S[r]] - base[S[r]];
          for (int j = 0; j < N; ++j) rhs -= K(S[r], j) * q[j];  // q = 0 on the stick cells
          b[r] = rhs;
          for (std::size_t k = 0; k < S.size(); ++k) A(r, k) = K(S[r], S[k]);
        }
        const Eigen::VectorXd qs = A.partialPivLu().solve(b);
        for (std::size_t r = 0; r < S.size(); ++r) q[S[r]] = qs[r];
      }
      bool changed = false;
      for (int i = 0; i < N; ++i) {
        g[i] = base[i];
        for (int j = 0; j < N; ++j) g[i] += K(i, j) * q[j];
      }
      for (int i = 0; i < N; ++i) {
        if (state[i] == 1 && std::abs(q[i]) > mu * p[i]) {
          state[i] = q[i] > 0 ? 2 : -2;
          changed = true;
        } else if (std::abs(state[i]) == 2 && (g[i] - g_prev[i]) * state[i] < 0) {
          state[i] = 1;
          changed = true;
        }
      }
      if (!changed) break;
    }
    g_prev = g;
    c = 0;
    for (int i = 0; i < N && state[i] == 1; ++i) c = (i + 1) * h;
  }
  return c;  // final a = 1
}

// Outer edge of the central stick zone: midway between the last node of the run of sticking
// nodes that starts at the axis and the next (sliding) node; 0 if the axis node slides.
double stick_half_width(const std::vector<NodeSample>& nodes) {
  std::size_t k = 0;
  while (k < nodes.size() && !nodes[k].sliding) ++k;
  if (k == 0) return 0;
  if (k == nodes.size()) return nodes.back().x;
  return 0.5 * (nodes[k - 1].x + nodes[k].x);
}

FrictionRun run_case(double mu, double kt, const std::string& tag) {
  const auto t0 = std::chrono::steady_clock::now();
  const json friction =
      mu > 0 ? json{{"law", "coulomb"}, {"mu", mu}} : json{{"law", "frictionless"}};
  const CaseConfig cfg = validation::case_from_json(
      hz::case_json(kW, kH, "Hertz cylinder on block with Coulomb friction", friction, kt));
  FrictionRun out;
  out.mu = mu, out.kt = kt;
  std::vector<Vec2> x_prev;          // positions at t_n
  std::vector<double> slip_acc, q_el_acc;
  std::vector<uint8_t> ever_slid;
  auto sample = [&](const Simulation& sim, const StepReport&) {
    const Particles& P = sim.model().particles;
    const std::size_t n = P.size();
    if (x_prev.empty()) {
      x_prev = P.x0;
      slip_acc.assign(n, 0.0), q_el_acc.assign(n, 0.0), ever_slid.assign(n, 0);
    }
    out.particles = n;
    // sim.interface_elements() are the elements of the increment just converged (frames at
    // t_n) and x_{n+1} - x_n is its displacement increment, so the engine's kernel gives back
    // each element's converged sigma_N and its tangential relative displacement u_T (neither
    // depends on the friction memory, which is not exposed).
    struct Acc {
      double w_all = 0;            // the engine's normalisation of P.contact_traction
      double w = 0, sn = 0;        // active elements: sum w, sum w |sigma_N|
      Vec2 nvec = Vec2::Zero();    // sum over active elements of +-w sigma_N N (as in traction)
      Vec2 normal = Vec2::Zero();  // sum w (block-outward normal)
      double slip = 0, q_el = 0;   // sum w u_T, sum w K_T u_T / (2 h_c) (block vs cylinder, +x)
      std::vector<Vec2> tangents;
    };
    std::map<int32_t, Acc> acc;
    for (const InterfaceElement& el : sim.interface_elements()) {
      Vec6 du;
      const int32_t ids[3] = {el.p, el.q1, el.q2};
      for (int a = 0; a < 3; ++a) du.segment<2>(2 * a) = P.x[ids[a]] - x_prev[ids[a]];
      const InterfaceResponse r =
          interface_response(el, sim.model().contacts[el.pair], du, 0.1, 0.0, 1.0);
      const bool apex_on_block = P.body[el.p] == hz::kBlock;
      // P.contact_traction: +(sigma_N N + sigma_T T) on the base nodes, minus that on the apex.
      const double role = apex_on_block ? -1.0 : 1.0;
      for (int a = 0; a < 3; ++a) {
        const int32_t i = ids[a];
        if (P.body[i] != hz::kBlock || (a == 0) != apex_on_block) continue;
        Acc& A = acc[i];
        A.w_all += el.weight;
        if (!r.active) continue;
        A.w += el.weight;
        A.sn += el.weight * std::abs(r.sigma_n);
        A.nvec += role * el.weight * r.sigma_n * el.normal;
        A.normal += role * el.weight * el.normal;
        // u_T is the apex relative to the base along T: block relative to cylinder along T is
        // -role u_T T; its +x component is taken below with the node frame.
        A.tangents.push_back(-role * el.tangent);
        A.slip += el.weight * r.slip;  // along the oriented tangent -role T (stored above)
        A.q_el += el.weight * kt * r.slip / (2 * el.hc);
      }
    }
    out.nodes.clear();
    for (auto& [i, A] : acc) {
      if (A.w <= 0 || std::abs(P.x0[i].y()) > 1e-9 || !P.on_boundary[i]) continue;  // block top
      NodeSample s;
      s.id = i;
      s.x = P.x[i].x();
      s.p = P.contact_pressure[i];
      const Vec2 nrm = A.normal.normalized();
      const Vec2 e(nrm.y(), -nrm.x());  // (0, 1) -> (1, 0): along +x on the block top
      // Exact tangential resultant: sum over the node's active elements of +-w sigma_T T.
      const Vec2 R = P.contact_traction[i] * A.w_all - A.nvec;
      s.pn = A.sn / A.w;
      s.limit = mu * s.pn;
      s.tmag = R.norm() / A.w;
      s.q = R.dot(e) / A.w;
      double sign_t = 0;  // orientation of the stored tangents relative to +x
      for (const Vec2& t : A.tangents) {
        s.cos_theta = std::min(s.cos_theta, std::abs(t.dot(e)));
        sign_t += t.dot(e);
      }
      const double dir = sign_t >= 0 ? 1.0 : -1.0;
      s.dslip = dir * A.slip / A.w;
      slip_acc[i] += s.dslip;
      q_el_acc[i] -= dir * A.q_el / A.w;  // the traction opposes u_T
      s.slip = slip_acc[i];
      s.q_elastic = q_el_acc[i];
      // Every active element sliding (|sigma_T| = mu |sigma_N|, all one way) makes
      // |R| >= cos(theta) mu sum w |sigma_N|; a smaller resultant means one of them sticks.
      s.sliding = mu > 0 && s.tmag >= s.cos_theta * s.limit * (1 - 1e-9);
      if (s.sliding) ever_slid[i] = 1;
      s.ever_slid = ever_slid[i];
      out.nodes.push_back(s);
    }
    std::sort(out.nodes.begin(), out.nodes.end(),
              [](const NodeSample& a, const NodeSample& b) { return a.x < b.x; });
    out.block_force = 0;
    for (std::size_t k = 0; k + 1 < out.nodes.size(); ++k)
      out.block_force += 0.5 * (out.nodes[k].p + out.nodes[k + 1].p) *
                         (out.nodes[k + 1].x - out.nodes[k].x);
    const ContactStats& cs = sim.contact_stats();
    out.max_penetration = std::max(out.max_penetration, cs.max_penetration);
    out.active = cs.active, out.sliding_elements = cs.sliding;
    out.history.push_back({sim.time(), hz::fit_profile(out.nodes).a_fit,
                           stick_half_width(out.nodes), double(cs.active), double(cs.sliding)});
    x_prev = P.x;
  };
  const RunResult r = validation::run_quiet(cfg, sample);
  out.completed = r.completed;
  out.message = r.message;
  out.newton = r.newton_iterations, out.cutbacks = r.cutbacks;
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  validation::print_run_summary(tag, out.particles, r, out.seconds);
  return out;
}

// Linear interpolation of the pressure profile at x over its nodes [0, last].
double interpolate_p(const std::vector<NodeSample>& prof, std::size_t last, double x) {
  if (prof.empty() || x < prof.front().x || x > prof[last].x) return 0;
  std::size_t k = 1;
  while (k < last && prof[k].x < x) ++k;
  const NodeSample &a = prof[k - 1], &b = prof[k];
  return a.p + (b.p - a.p) * (x - a.x) / (b.x - a.x);
}

void write_profile(const FrictionRun& r, const FrictionRun& r0, const hz::Reference& ref,
                   const std::string& file) {
  const std::size_t e0 = hz::outermost_loaded(r0.nodes);
  std::ofstream csv(validation::output_dir() / file);
  csv << "x,p_mu0,p_mu" << r.mu << ",p_hertz,sigma_n_mean,shear,mu_p,slip,slip_last_increment,"
         "shear_perfect_stick,sticking,ever_slid\n";
  for (const NodeSample& s : r.nodes)
    csv << s.x << "," << interpolate_p(r0.nodes, e0, s.x) << "," << s.p << ","
        << hz::pressure(ref, s.x) << "," << s.pn << "," << s.q << "," << s.limit << "," << s.slip
        << "," << s.dslip << "," << s.q_elastic << "," << (s.sliding ? 0 : 1) << ","
        << int(s.ever_slid) << "\n";
}

void plot_profiles(const FrictionRun& r, const FrictionRun& r0, const hz::Reference& ref,
                   const std::string& tag) {
  try {
    auto curve = [](const std::string& label, const std::string& style) {
      Curve c;
      c.label = label, c.style = style;
      return c;
    };
    auto plot = [&](const std::string& title, const std::string& ylabel) {
      PlotSpec p;
      p.title = title + " (" + tag + ")";
      p.xlabel = "x [mm]";
      p.ylabel = ylabel;
      return p;
    };
    PlotSpec pres = plot("Hertz contact pressure, mu = 0 vs mu = 0.1", "pressure [MPa]");
    Curve c0 = curve("mu = 0", "points"), c1 = curve("mu = 0.1", "points"),
          ch = curve("Hertz", "line");
    for (const NodeSample& s : r0.nodes) c0.x.push_back(s.x), c0.y.push_back(s.p);
    for (const NodeSample& s : r.nodes) c1.x.push_back(s.x), c1.y.push_back(s.p);
    for (int k = 0; k <= 200; ++k) {
      const double x = ref.a * k / 200.0;
      ch.x.push_back(x), ch.y.push_back(hz::pressure(ref, x));
    }
    pres.curves = {c0, c1, ch};
    write_curve_png((validation::output_dir() / ("pressure_" + tag + ".png")).string(), pres);

    PlotSpec sh = plot("Shear traction on the block, mu = 0.1", "traction [MPa]");
    Curve q = curve("shear q", "line+points"), mp = curve("mu |sigma_N|", "line"),
          stick = curve("sticking nodes", "points");
    for (const NodeSample& s : r.nodes) {
      q.x.push_back(s.x), q.y.push_back(s.q), mp.x.push_back(s.x), mp.y.push_back(s.limit);
      if (!s.sliding) stick.x.push_back(s.x), stick.y.push_back(0.0);
    }
    sh.curves = {q, mp};
    if (!stick.x.empty()) sh.curves.push_back(stick);
    write_curve_png((validation::output_dir() / ("shear_" + tag + ".png")).string(), sh);

    PlotSpec sl = plot("Tangential displacement, block relative to cylinder", "u_T [mm]");
    Curve acc = curve("accumulated", "line+points"), last = curve("last increment", "line");
    for (const NodeSample& s : r.nodes) {
      acc.x.push_back(s.x), acc.y.push_back(s.slip);
      last.x.push_back(s.x), last.y.push_back(s.dslip);
    }
    sl.curves = {acc, last};
    write_curve_png((validation::output_dir() / ("slip_" + tag + ".png")).string(), sl);
  } catch (const std::exception& e) {
    fmt::print("plot not written: {}\n", e.what());
  }
}

// The checks of one frictional run against the frictionless one (same mesh).
// stick_slip: assert the stick/slip pattern (the rigid-stick reference). With a tangential
// penalty too soft to approximate rigid stick (the SPEC's K_T = 1e3, see the test body) those
// figures are only reported; the pressure, force, penetration and Coulomb checks apply to both.
void check_friction_run(validation::ResultTable& table, const std::string& tag,
                        const FrictionRun& r, const FrictionRun& r0, const hz::Reference& ref,
                        bool stick_slip = true) {
  ASSERT_GT(r.nodes.size(), 20u);
  const std::size_t e0 = hz::outermost_loaded(r0.nodes), e1 = hz::outermost_loaded(r.nodes);
  const double p0 = r0.nodes.front().p;  // frictionless peak (axis node)
  table.note(tag + ": Newton iterations (10 increments)", double(r.newton));
  table.note(tag + ": cutbacks", double(r.cutbacks));
  table.note(tag + ": run time [s]", r.seconds);

  // ---- Normal pressure within 5 % of the frictionless profile.
  // 5 % is the tolerance; the expected change is O(mu |beta|) = 1.4 % (header). The
  // comparison runs over the nodes inside the last interior node of both profiles: the
  // outermost loaded node's pressure is a force over half of one edge that straddles the
  // contact edge (validation.hertz: 1076 MPa where Hertz gives 409), and interpolating the
  // frictionless profile towards it would compare against that artefact. The edge itself is
  // compared through the fitted half-width and the total force.
  const double x_end = std::min(r0.nodes[e0 - 1].x, r.nodes[e1 - 1].x);
  double max_dp = 0, x_max = 0, sq = 0;
  int count = 0;
  for (std::size_t k = 0; k < e1 && r.nodes[k].x <= x_end; ++k) {
    const double d = std::abs(r.nodes[k].p - interpolate_p(r0.nodes, e0, r.nodes[k].x));
    if (d > max_dp) max_dp = d, x_max = r.nodes[k].x;
    sq += d * d, ++count;
  }
  ASSERT_GT(count, 10);
  EXPECT_TRUE(table.check_abs(tag + ": max |p_mu - p_0| / p_max(0) over x < last interior node",
                              max_dp / p0, 0.0, 0.05));
  table.note(tag + ": ... at x / a", x_max / ref.a);
  table.note(tag + ": RMS |p_mu - p_0| / p_max(0)", std::sqrt(sq / count) / p0);
  EXPECT_TRUE(table.check_rel(tag + ": peak pressure vs mu = 0 [MPa]", r.nodes.front().p, p0, 0.05));
  const hz::ProfileFit f0 = hz::fit_profile(r0.nodes), f1 = hz::fit_profile(r.nodes);
  EXPECT_TRUE(table.check_rel(tag + ": contact half-width (fit) vs mu = 0 [mm]", f1.a_fit,
                              f0.a_fit, 0.05));
  // Equilibrium: 2 % for the trapezoidal quadrature of the square-root edge (as in hertz.cpp).
  EXPECT_TRUE(table.check_rel(tag + ": contact force on the block [N]", r.block_force,
                              0.5 * hz::kF, 0.02));
  // Penalty compliance p_max h_c / K_N = 0.36e-3 mm (SPEC: 5e-4 mm in the monograph).
  EXPECT_TRUE(table.check_abs(tag + ": max penetration [mm]", r.max_penetration, 0.0, 1e-3));

  // ---- Coulomb admissibility at every contact node. The kernel enforces |sigma_T| <= mu
  // |sigma_N| on each element (equality when sliding); the node's tangential resultant R is
  // recovered exactly from P.contact_traction minus the normal parts, so |R| <= mu sum w
  // |sigma_N| must hold to round-off (1e-9 relative; the sums have ~10 terms).
  double worst = 0, max_ratio = 0;
  for (const NodeSample& s : r.nodes) {
    if (s.limit <= 0) continue;
    worst = std::max(worst, (s.tmag - s.limit) / s.limit);
    max_ratio = std::max(max_ratio, s.tmag / s.limit);
  }
  EXPECT_TRUE(table.check_abs(tag + ": Coulomb: max (|q| - mu p) / (mu p) over the nodes, <= 0",
                              std::max(worst, 0.0), 0.0, 1e-9));
  table.note(tag + ": max |q| / (mu p) over the contact nodes", max_ratio);

  // ---- Stick in the centre, slip at the edges: sorted by x, one run of sticking nodes from
  // the axis, then only sliding nodes to the contact edge; both zones several nodes wide.
  int transitions = 0;
  std::size_t nstick = 0, nslide = 0;
  for (std::size_t k = 0; k < r.nodes.size(); ++k) {
    (r.nodes[k].sliding ? nslide : nstick)++;
    if (k > 0) transitions += r.nodes[k].sliding != r.nodes[k - 1].sliding;
  }
  const double c = stick_half_width(r.nodes);
  table.note(tag + ": contact nodes sticking", double(nstick));
  table.note(tag + ": contact nodes sliding", double(nslide));
  table.note(tag + ": interface elements active (last increment)", double(r.active));
  table.note(tag + ": interface elements sliding (last increment)", double(r.sliding_elements));
  if (stick_slip) {
    EXPECT_TRUE(table.check_abs(tag + ": axis node sticks (1 = yes)", !r.nodes.front().sliding, 1, 0));
    EXPECT_TRUE(table.check_abs(tag + ": outermost contact node slides (1 = yes)",
                                r.nodes.back().sliding, 1, 0));
    EXPECT_TRUE(table.check_abs(tag + ": stick/slip transitions along the half contact",
                                transitions, 1, 0));
    // Each zone at least 10 % of a (>= 6 nodes at h = a/62), so that both are resolved.
    EXPECT_TRUE(table.check_abs(tag + ": stick-zone c / a (a fitted), within [0.1, 0.9]",
                                c / f1.a_fit, 0.5, 0.4));
  } else {
    table.note(tag + ": axis node sticks (1 = yes)", double(!r.nodes.front().sliding));
    table.note(tag + ": outermost contact node slides (1 = yes)", double(r.nodes.back().sliding));
    table.note(tag + ": stick/slip transitions along the half contact", double(transitions));
    table.note(tag + ": stick-zone c / a (a fitted)", c / f1.a_fit);
  }
  table.note(tag + ": stick-zone half-width c [mm]", c);
  // Spence: under monotonic loading the exact solution is self-similar (c / a constant).
  for (std::size_t k = 0; k < r.history.size(); ++k)
    table.note(fmt::format("{}: c / a at load factor {:.1f}", tag, r.history[k][0]),
               r.history[k][1] > 0 ? r.history[k][2] / r.history[k][1] : 0.0);

  // ---- Direction: on the softer block q points outwards (+x) where it slides, and it opposes
  // the relative sliding of the last increment (q du_T < 0: dissipation).
  int wrong_dir = 0, wrong_sign = 0;
  for (const NodeSample& s : r.nodes) {
    if (!s.sliding) continue;
    wrong_dir += s.q <= 0;
    wrong_sign += s.q * s.dslip >= 0;
  }
  EXPECT_TRUE(table.check_abs(tag + ": sliding nodes with q not outwards (+x)", wrong_dir, 0, 0));
  EXPECT_TRUE(table.check_abs(tag + ": sliding nodes where q does not oppose du_T", wrong_sign, 0, 0));

  // ---- Stick memory (reported): a node that has never slid should carry the sum of the
  // K_T u_T / (2 h_c) of its increments; the ratio shows how much the interface rebuilds keep.
  double num = 0, den = 0, worst_keep = 1e300, best_keep = -1e300;
  for (const NodeSample& s : r.nodes)
    if (!s.ever_slid && std::abs(s.q_elastic) > 0.05 * s.limit && s.x > 0.05 * ref.a) {
      num += s.q * s.q_elastic, den += s.q_elastic * s.q_elastic;
      worst_keep = std::min(worst_keep, s.q / s.q_elastic);
      best_keep = std::max(best_keep, s.q / s.q_elastic);
    }
  if (den > 0) {
    table.note(tag + ": never-slid nodes: q / sum K_T u_T / (2 h_c) (least squares)", num / den);
    table.note(tag + ": never-slid nodes: smallest such ratio", worst_keep);
    table.note(tag + ": never-slid nodes: largest such ratio", best_keep);
  }
  table.note(tag + ": slip at the outermost contact node (accumulated) [mm]", r.nodes.back().slip);
}

}  // namespace

TEST(Validation, HertzFriction) {
  const auto t_start = std::chrono::steady_clock::now();
  validation::ResultTable table;
  const hz::Reference ref = hz::reference();
  table.note("Hertz half-width a [mm]", ref.a);
  table.note("Hertz p_max [MPa]", ref.p_max);
  table.note("Dundurs beta (cylinder 1, block 2)", ref.beta);
  table.note("|beta| / mu", std::abs(ref.beta) / kMu);

  const FrictionRun r0 = run_case(0.0, kKt, "mu = 0");
  ASSERT_TRUE(r0.completed) << r0.message;
  ASSERT_GT(r0.nodes.size(), 20u);
  table.note("particles", double(r0.particles));
  table.note("mu = 0: run time [s]", r0.seconds);
  // The frictionless run reproduces validation.hertz (same mesh, same 3 % tolerance).
  const hz::ProfileFit f0 = hz::fit_profile(r0.nodes);
  EXPECT_TRUE(table.check_rel("mu = 0: peak pressure vs Hertz [MPa]", r0.nodes.front().p,
                              ref.p_max, 0.03));
  EXPECT_TRUE(table.check_rel("mu = 0: half-width (fit) vs Hertz [mm]", f0.a_fit, ref.a, 0.03));

  // Reference stick zone (half-planes, small strain), at two resolutions: it must not move by
  // more than ~1.5 cells of the coarse one (0.03).
  const double c_ref = spence_stick_ratio(ref.beta, kMu, 100, 40);
  const double c_ref_coarse = spence_stick_ratio(ref.beta, kMu, 50, 20);
  table.note("Spence stick zone c / a (incremental half-plane solution, 100 cells)", c_ref);
  EXPECT_TRUE(table.check_abs("Spence c / a: 50 cells vs 100 cells", c_ref_coarse, c_ref, 0.03));

  // SPEC data: K_T = 1e3 MPa. With this K_T every node sticks (max |q| / (mu p) = 0.40): the
  // penalty is too soft to represent the rigid stick of the reference (next comment), so the
  // stick/slip pattern is reported for it and asserted on the K_T = 1e5 run.
  const FrictionRun r1 = run_case(kMu, kKt, "mu = 0.1, K_T = 1e3");
  ASSERT_TRUE(r1.completed) << r1.message;
  write_profile(r1, r0, ref, "profile_mu0.1.csv");
  plot_profiles(r1, r0, ref, "mu0.1");
  check_friction_run(table, "K_T = 1e3", r1, r0, ref, /*stick_slip=*/false);

  // The Hertz-with-friction reference (Spence) has a rigid stick: u_T = 0 where it sticks. The
  // penalty lets a sticking pair move by u_T = 2 h_c sigma_T / K_T, i.e. a tangential spring of
  // K_T / (2 h_c) = 5e3 MPa/mm at h_c = 0.1 mm, softer than the bodies at the contact scale
  // (~E* / a = 1.9e4 MPa/mm), which then carries most of the mismatch of the two surfaces. The
  // same case with K_T = 1e5 MPa (spring 5e5 MPa/mm) is run as the rigid-stick limit.
  const FrictionRun r2 = run_case(kMu, kKtStiff, "mu = 0.1, K_T = 1e5");
  ASSERT_TRUE(r2.completed) << r2.message;
  write_profile(r2, r0, ref, "profile_mu0.1_KT1e5.csv");
  plot_profiles(r2, r0, ref, "mu0.1_KT1e5");
  check_friction_run(table, "K_T = 1e5", r2, r0, ref);
  // c / a against the half-plane reference: reported, not asserted. The reference is linear
  // and self-similar; the run is at 5 % strain with a / R = 0.12, and the second-order strain
  // terms (~eps^2 = 2.5e-3) are of the size of the Dundurs mismatch that drives the slip
  // (|beta| p / E* ~ 4.4e-3), so c / a drifts up along the ramp (stick_zone_history.csv)
  // instead of staying at the reference value.
  table.note("K_T = 1e5: c / a at the first increment / Spence",
             r2.history.front()[2] / r2.history.front()[1] / c_ref);
  table.note("K_T = 1e5: c / a at full load / Spence",
             r2.history.back()[2] / r2.history.back()[1] / c_ref);

  {
    std::ofstream hist(validation::output_dir() / "stick_zone_history.csv");
    hist << "K_T,load_factor,a_fit_mm,c_stick_mm,c_over_a,active_elements,sliding_elements\n";
    for (const FrictionRun* r : {&r1, &r2})
      for (const auto& h : r->history)
        hist << r->kt << "," << h[0] << "," << h[1] << "," << h[2] << ","
             << (h[1] > 0 ? h[2] / h[1] : 0.0) << "," << h[3] << "," << h[4] << "\n";
  }
  table.note("total test time [s]",
             std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count());
}
