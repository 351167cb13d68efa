// Unit tests of the ACIM contact: the virtual-element gap identity (SPEC §5 erratum), tangents of
// every friction law against finite differences, and the interface-mesh construction.
#include "pfem/contact/friction_norton_hoff.hpp"
#include "pfem/contact/friction_registry.hpp"
#include "pfem/contact/interface_kernel.hpp"
#include "pfem/contact/interface_mesh.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <random>
#include <set>

using namespace pfem;

namespace {

// Base q1=(0,0)-q2=(2,0) seen from above: body A below (material on the left of q1->q2 means the
// edge must run right-to-left for material below; we build the element by hand instead).
InterfaceElement make_element(const Vec2& p, const Vec2& q1, const Vec2& q2) {
  InterfaceElement el;
  el.p = 0, el.q1 = 1, el.q2 = 2, el.pair = 0;
  const Vec2 d = q2 - q1;
  el.hc = d.norm();
  el.tangent = d / el.hc;
  el.normal = Vec2(el.tangent.y(), -el.tangent.x());
  el.xi = (p - q1).dot(el.tangent) / el.hc;
  el.gap0 = (p - q1).dot(el.normal);
  el.weight = 0.5 * el.hc * el.hc;
  return el;
}

const std::map<std::string, double> kNortonHoff = {
    {"mu_static", 0.2},         {"mu_dynamic", 0.5},         {"velocity_scale", 2.0},
    {"exponent", 0.4},          {"velocity_regularisation", 0.05},
    {"density_sensitivity", 1.5}, {"reference_relative_density", 0.4}};

// `changes` override the law's test parameters.
ContactPairConfig pair_with(const std::string& law, std::map<std::string, double> changes = {}) {
  ContactPairConfig c;
  c.normal_penalty = 1e4;
  c.tangent_penalty = 1e2;
  std::map<std::string, double> values;
  if (law == "coulomb") values = {{"mu", 0.3}};
  if (law == "norton_hoff") values = kNortonHoff;
  for (const auto& [key, value] : changes) values[key] = value;
  c.friction = make_friction(law, values);
  return c;
}

double norton_hoff_mu(const FrictionConfig& f, double speed, double eta, double* dmu) {
  return NortonHoffParameters::from(f.parameters).mu(speed, eta, dmu);
}

// frozen: evaluate every response with that state frozen (newton.contact_freeze_after).
void expect_tangent_matches_fd(const InterfaceElement& el, const ContactPairConfig& pair,
                               const Vec6& du, double sigma_t_n, const char* what,
                               ContactMode frozen = ContactMode::kUnset) {
  const double dt = 0.1, eta = 0.6;
  auto response = [&](const Vec6& d) {
    ContactMode mode = frozen;
    return interface_response(el, pair, d, dt, sigma_t_n, eta, &mode, true);
  };
  const InterfaceResponse r = response(du);
  ASSERT_TRUE(r.active) << what;
  const Mat6 fd =
      test::fd_jacobian([&](const Vec6& d) { return Vec6(response(d).force); }, du, 1e-8);
  EXPECT_LT((r.tangent - fd).norm(), 1e-6 * r.tangent.norm()) << what;
}

}  // namespace

TEST(InterfaceKernel, HcTimesNormalStrainIsTheLinearisedGap) {
  // p above a tilted base; any increment: h_c eps_N = gap0 + N.(du_p - du_proj) exactly.
  const Vec2 q1(0.3, -0.1), q2(2.1, 0.4), p(1.0, 0.25);
  const InterfaceElement el = make_element(p, q1, q2);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(-0.01, 0.01);
  for (int trial = 0; trial < 20; ++trial) {
    Vec6 du;
    for (int k = 0; k < 6; ++k) du[k] = U(rng);
    const InterfaceResponse r = interface_response(el, pair_with("frictionless"), du, 1, 0, 1);
    const Vec2 dproj = (1 - el.xi) * du.segment<2>(2) + el.xi * du.segment<2>(4);
    const double gap_lin = el.gap0 + el.normal.dot(du.segment<2>(0) - dproj);
    EXPECT_NEAR(el.hc * r.eps_n, gap_lin, 1e-15);
    // The exact new gap differs from it only by second-order terms (rotation of the base).
    const Vec2 np = p + du.segment<2>(0), nq1 = q1 + du.segment<2>(2), nq2 = q2 + du.segment<2>(4);
    const Vec2 t = (nq2 - nq1).normalized();
    const double gap_exact = (np - nq1).dot(Vec2(t.y(), -t.x()));
    EXPECT_NEAR(gap_lin, gap_exact, 2e-3);
  }
  EXPECT_NEAR(el.gap0, (p - q1).dot(el.normal), 1e-15);
}

TEST(InterfaceKernel, OpenGapHasNoForceAndContactPushesApart) {
  // Base along +x with outward normal (0,-1): p below the base is outside (positive gap).
  const Vec2 q1(0, 0), q2(1, 0);
  InterfaceElement el = make_element(Vec2(0.5, -0.2), q1, q2);
  ASSERT_GT(el.gap0, 0);
  InterfaceResponse r = interface_response(el, pair_with("frictionless"), Vec6::Zero(), 1, 0, 1);
  EXPECT_FALSE(r.active);
  EXPECT_EQ(r.force.norm(), 0.0);
  // Push p through the base by 0.25: penetration -> force on p (= -internal force) along N.
  Vec6 du = Vec6::Zero();
  du[1] = 0.25;
  r = interface_response(el, pair_with("frictionless"), du, 1, 0, 1);
  ASSERT_TRUE(r.active);
  EXPECT_NEAR(r.eps_n, -0.05, 1e-15);
  const Vec2 force_on_p = -r.force.segment<2>(0);
  EXPECT_GT(force_on_p.dot(el.normal), 0.0);  // pushed back out of the base body, along N
  // Equilibrium of the element: forces sum to zero.
  EXPECT_LT((r.force.segment<2>(0) + r.force.segment<2>(2) + r.force.segment<2>(4)).norm(),
            1e-12 * r.force.norm());
  // Pressure: force on p = sigma_N * h_c / 2 (virtual element of height h_c, unit thickness).
  EXPECT_NEAR(force_on_p.norm(), std::abs(r.sigma_n) * el.hc / 2, 1e-12);
}

TEST(InterfaceKernel, TangentsMatchFiniteDifferences) {
  const Vec2 q1(0.0, 0.0), q2(1.2, 0.1), p(0.5, -0.02);
  const InterfaceElement el = make_element(p, q1, q2);
  Vec6 du;
  du << 0.01, 0.1, -0.002, 0.001, 0.003, -0.002;  // p pushed into the base, sliding along it
  expect_tangent_matches_fd(el, pair_with("frictionless"), du, 0.0, "normal");
  // Coulomb stick: small tangential motion with a small carried stress.
  Vec6 stick = du;
  stick[0] = 1e-5;
  const InterfaceResponse rs = interface_response(el, pair_with("coulomb"), stick, 0.1, 0.0, 0.6);
  ASSERT_FALSE(rs.sliding);
  expect_tangent_matches_fd(el, pair_with("coulomb"), stick, 0.0, "coulomb stick");
  // Coulomb slip (a stiff tangential penalty makes the trial stress exceed mu |sigma_N|).
  ContactPairConfig slipping = pair_with("coulomb");
  slipping.tangent_penalty = 1e6;
  const InterfaceResponse rl = interface_response(el, slipping, du, 0.1, 0.0, 0.6);
  ASSERT_TRUE(rl.sliding);
  EXPECT_NEAR(std::abs(rl.sigma_t), 0.3 * std::abs(rl.sigma_n), 1e-12);
  EXPECT_GT(rl.sigma_t * rl.slip, 0.0);  // the tangential stress resists the sliding
  expect_tangent_matches_fd(el, slipping, du, 0.0, "coulomb slip");
  // Norton-Hoff, both signs of the sliding speed.
  expect_tangent_matches_fd(el, pair_with("norton_hoff"), du, 0.0, "norton-hoff +");
  Vec6 back = du;
  back[0] = -0.01;
  expect_tangent_matches_fd(el, pair_with("norton_hoff"), back, 0.0, "norton-hoff -");
}

// Frozen contact states (newton.contact_freeze_after): the element reports the state its laws
// choose, keeps a frozen one whatever du does, and measures the force the frozen state adds.
TEST(InterfaceKernel, FrozenStatesAreKeptAndTheirForceErrorMeasured) {
  const Vec2 q1(0.0, 0.0), q2(1.2, 0.1), p(0.5, -0.02);
  const InterfaceElement el = make_element(p, q1, q2);
  ContactPairConfig pair = pair_with("coulomb");
  pair.tangent_penalty = 1e6;  // slips for the increments below
  Vec6 du;
  du << 0.01, 0.1, -0.002, 0.001, 0.003, -0.002;  // penetrating, sliding one way
  Vec6 back = du;
  back[0] = -0.01;                                  // sliding the other way
  ContactMode mode = ContactMode::kUnset;
  double extra = -1;
  const InterfaceResponse fwd = interface_response(el, pair, du, 0.1, 0.0, 0.6, &mode, false, &extra);
  ASSERT_TRUE(fwd.sliding);
  const ContactMode forward_mode = mode;
  EXPECT_TRUE(forward_mode == ContactMode::kSlipPlus || forward_mode == ContactMode::kSlipMinus);
  EXPECT_EQ(extra, 0.0);  // not frozen: nothing added
  // Unfrozen, the reversed motion flips the slip direction.
  const InterfaceResponse own_back = interface_response(el, pair, back, 0.1, 0.0, 0.6, &mode);
  EXPECT_NE(mode, forward_mode);
  EXPECT_LT(own_back.sigma_t * fwd.sigma_t, 0.0);
  // Frozen in the forward state, it keeps that friction direction, and the force it adds to the
  // law's own is exactly the difference of the two tangential forces.
  mode = forward_mode;
  const InterfaceResponse frozen = interface_response(el, pair, back, 0.1, 0.0, 0.6, &mode, true, &extra);
  EXPECT_EQ(mode, forward_mode);
  EXPECT_GT(frozen.sigma_t * fwd.sigma_t, 0.0);
  EXPECT_NEAR(std::abs(frozen.sigma_t), 0.3 * std::abs(frozen.sigma_n), 1e-12);
  EXPECT_NEAR(extra, (frozen.force - own_back.force).norm(), 1e-12 * frozen.force.norm());
  EXPECT_GT(extra, 0.0);
  // The frozen state's tangent is the exact derivative of the frozen force.
  expect_tangent_matches_fd(el, pair, back, 0.0, "frozen slip", forward_mode);
  // Frozen open: no force even when penetrating; frozen closed: the penalty acts on an open gap.
  mode = ContactMode::kOpen;
  const InterfaceResponse held_open = interface_response(el, pair, du, 0.1, 0.0, 0.6, &mode, true, &extra);
  EXPECT_FALSE(held_open.active);
  EXPECT_EQ(held_open.force.norm(), 0.0);
  EXPECT_NEAR(extra, fwd.force.norm(), 1e-12 * fwd.force.norm());
  Vec6 apart = Vec6::Zero();
  apart[1] = -0.1;  // p moves away from the base: the gap opens
  ASSERT_FALSE(interface_response(el, pair, apart, 0.1, 0.0, 0.6).active);
  mode = ContactMode::kStick;
  const InterfaceResponse held_closed = interface_response(el, pair, apart, 0.1, 0.0, 0.6, &mode, true, &extra);
  EXPECT_TRUE(held_closed.active);
  EXPECT_GT(held_closed.sigma_n, 0.0);  // tension: the error the acceptance test bounds
  EXPECT_NEAR(extra, held_closed.force.norm(), 1e-12 * held_closed.force.norm());
}

// The regime of the wall-friction cylinder (validation.cylinder_compaction): alpha = 0, a small
// v_r and a long step, so that the smoothed sign is steep (slope 1/v_r at v = 0) and a stuck
// node sits on it. The tangent must match there too: on the sticking branch (|v| < v_r), at the
// bend (|v| ~ v_r) and sliding (|v| >> v_r), both signs. FD step 1e-8 mm against a slip scale
// v_r dt = 4.8e-4 mm.
TEST(InterfaceKernel, NortonHoffTangentMatchesFdOnTheStickingBranch) {
  const Vec2 q1(0.0, 0.0), q2(1.2, 0.1), p(0.5, -0.02);
  const InterfaceElement el = make_element(p, q1, q2);
  const double vr = 1e-3;
  const ContactPairConfig pair = pair_with(
      "norton_hoff",
      {{"exponent", 0.0}, {"velocity_regularisation", vr}, {"density_sensitivity", 0.0}});
  const double dt = 0.48;
  for (double v : {0.0, 0.3 * vr, vr, 3 * vr, 100 * vr, -0.3 * vr, -3 * vr}) {
    // p pressed 0.01 mm into the base and slid along T by v dt.
    Vec6 du = Vec6::Zero();
    du.segment<2>(0) = -(el.gap0 + 0.01) * el.normal + v * dt * el.tangent;
    const InterfaceResponse r = interface_response(el, pair, du, dt, 0.0, 0.6);
    ASSERT_TRUE(r.active);
    EXPECT_NEAR(r.slip / dt, v, 1e-12);
    Mat6 fd;
    const double h = 1e-8;
    for (int k = 0; k < 6; ++k) {
      Vec6 up = du, um = du;
      up[k] += h;
      um[k] -= h;
      fd.col(k) = (interface_response(el, pair, up, dt, 0.0, 0.6).force -
                   interface_response(el, pair, um, dt, 0.0, 0.6).force) /
                  (2 * h);
    }
    EXPECT_LT((r.tangent - fd).norm(), 1e-6 * r.tangent.norm()) << "v / v_r = " << v / vr;
    // P_T = nu(|v|) v / sqrt(v^2 + v_r^2) P_N, opposing the sliding.
    const double nu = norton_hoff_mu(pair.friction, std::abs(v), 0.6, nullptr);
    EXPECT_NEAR(r.sigma_t, nu * v / std::sqrt(v * v + vr * vr) * -r.sigma_n,
                1e-12 * std::abs(r.sigma_n))
        << "v / v_r = " << v / vr;
  }
}

TEST(InterfaceKernel, NortonHoffCoefficientShape) {
  const FrictionConfig f = pair_with("norton_hoff").friction;
  double d0 = 0;
  // Bounded growth with speed (fig. 3.13) ...
  EXPECT_NEAR(norton_hoff_mu(f, 0.0, 0.0, &d0), 0.2, 1e-15);
  EXPECT_LT(norton_hoff_mu(f, 1.0, 0.0, nullptr), norton_hoff_mu(f, 4.0, 0.0, nullptr));
  EXPECT_NEAR(norton_hoff_mu(f, 1e3, 0.0, nullptr), 0.5, 1e-12);
  EXPECT_GT(d0, 0.0);
  // ... decreasing with relative density above the reference (fig. 3.14).
  EXPECT_GT(norton_hoff_mu(f, 1.0, 0.5, nullptr), norton_hoff_mu(f, 1.0, 0.9, nullptr));
  EXPECT_EQ(norton_hoff_mu(f, 1.0, 0.3, nullptr), norton_hoff_mu(f, 1.0, 0.4, nullptr));
}

namespace {

// Two entities: a lower block (entity 0) and an upper block (entity 1), as boundary loops only.
struct TwoBlocks {
  std::vector<Vec2> x;
  std::vector<double> h;
  std::vector<int32_t> entity;
  std::vector<ContactBoundary> boundaries;
  std::vector<ContactPairConfig> pairs;
  // Rectangle boundary loop (counter-clockwise) with n_x nodes per horizontal side.
  void add_rectangle(double x0, double y0, double x1, double y1, int nx, int ny, int ent) {
    ContactBoundary b;
    b.entity = ent;
    std::vector<int32_t> loop;
    auto add = [&](double px, double py) {
      loop.push_back(static_cast<int32_t>(x.size()));
      x.emplace_back(px, py);
      h.push_back((x1 - x0) / (nx - 1));
      entity.push_back(ent);
    };
    for (int i = 0; i < nx - 1; ++i) add(x0 + (x1 - x0) * i / (nx - 1), y0);
    for (int j = 0; j < ny - 1; ++j) add(x1, y0 + (y1 - y0) * j / (ny - 1));
    for (int i = nx - 1; i > 0; --i) add(x0 + (x1 - x0) * i / (nx - 1), y1);
    for (int j = ny - 1; j > 0; --j) add(x0, y0 + (y1 - y0) * j / (ny - 1));
    for (std::size_t k = 0; k < loop.size(); ++k)
      b.edges.push_back({loop[k], loop[(k + 1) % loop.size()]});
    boundaries.push_back(b);
  }
  std::vector<InterfaceElement> build(InterfaceStats* st = nullptr) {
    InterfaceInput in;
    in.x = &x;
    in.h = &h;
    in.entity = &entity;
    in.boundaries = boundaries;
    in.pairs = &pairs;
    return build_contact_interface(in, st);
  }
};

}  // namespace

TEST(InterfaceMesh, TouchingBlocksLinkOppositeFacesOnly) {
  TwoBlocks tb;
  tb.add_rectangle(0, 0, 4, 1, 5, 3, 0);
  tb.add_rectangle(0, 1.0, 4, 2, 9, 3, 1);  // non-coincident nodes on the contact line
  ContactPairConfig pair;
  pair.a_index = 0, pair.b_index = 1;
  tb.pairs = {pair};
  const auto els = tb.build();
  ASSERT_FALSE(els.empty());
  std::set<int32_t> linked;
  for (const auto& el : els) {
    // Every element links the contact line y = 1: base and apex on opposite entities, gap 0.
    EXPECT_NE(tb.entity[el.p], tb.entity[el.q1]);
    EXPECT_EQ(tb.entity[el.q1], tb.entity[el.q2]);
    EXPECT_NEAR(tb.x[el.q1].y(), 1.0, 1e-12);
    EXPECT_NEAR(tb.x[el.p].y(), 1.0, 1e-12);
    EXPECT_NEAR(el.gap0, 0.0, 1e-12);
    // Fig. 3.34: no element may use a node as apex towards a base that is not on the facing side.
    EXPECT_NEAR(std::abs(el.normal.y()), 1.0, 1e-12);
    linked.insert({el.p, el.q1, el.q2});
  }
  // The strip between 5 and 9 nodes holds (5 - 1) + (9 - 1) gap triangles, all elements, and
  // every node of the contact line takes part.
  EXPECT_EQ(els.size(), 12u);
  EXPECT_EQ(linked.size(), 14u);
}

TEST(InterfaceMesh, FarApartBodiesGetNoInterface) {
  TwoBlocks tb;
  tb.add_rectangle(0, 0, 4, 1, 5, 3, 0);
  tb.add_rectangle(0, 6.0, 4, 7, 5, 3, 1);  // 5 mm apart, h = 1, reach 1.4 h
  ContactPairConfig pair;
  pair.a_index = 0, pair.b_index = 1;
  tb.pairs = {pair};
  InterfaceStats st;
  EXPECT_TRUE(tb.build(&st).empty());
  EXPECT_GT(st.rejected_reach, 0u);
}

TEST(InterfaceMesh, ConcavePocketSelfContactIsDetected) {
  // A "U" shaped body whose two arms face each other across a gap of 0.2 h: self-contact.
  TwoBlocks tb;
  ContactBoundary b;
  b.entity = 0;
  const std::vector<Vec2> outline = {{0, 0}, {3, 0}, {3, 3}, {1.6, 3}, {1.6, 1}, {1.4, 1},
                                     {1.4, 3}, {0, 3}};
  std::vector<int32_t> loop;
  for (std::size_t k = 0; k < outline.size(); ++k) {
    const Vec2 a = outline[k], c = outline[(k + 1) % outline.size()];
    const int parts = std::max(1, int(std::round((c - a).norm() / 0.5)));
    for (int s = 0; s < parts; ++s) {
      loop.push_back(static_cast<int32_t>(tb.x.size()));
      tb.x.push_back(a + (c - a) * (double(s) / parts));
      tb.h.push_back(0.5);
      tb.entity.push_back(0);
    }
  }
  for (std::size_t k = 0; k < loop.size(); ++k) b.edges.push_back({loop[k], loop[(k + 1) % loop.size()]});
  tb.boundaries = {b};
  ContactPairConfig self;
  self.a_index = self.b_index = 0;
  tb.pairs = {self};
  const auto els = tb.build();
  ASSERT_FALSE(els.empty());
  for (const auto& el : els) {
    // Only the facing inner walls x = 1.4 and x = 1.6 are linked, across the 0.2 mm gap.
    EXPECT_NEAR(std::abs(el.normal.x()), 1.0, 1e-12);
    EXPECT_NEAR(std::abs(el.gap0), 0.2, 1e-9);
  }
}

TEST(InterfaceMesh, OverlapsWithPenetratedNodesAreHeldOthersAreReported) {
  // The upper block (h = 0.75) sinks 0.4 mm into the lower one (h = 1), deeper than the shrink
  // offsets f h (0.075 + 0.1): the shrunk boundaries cross once on each vertical side of the
  // overlap. The nodes inside the partner (upper bottom row, lower top node x = 2) are less than
  // their h deep, get node-to-segment elements, and the crossings are held, not reported.
  TwoBlocks tb;
  tb.add_rectangle(0, 0, 4, 1, 5, 3, 0);
  tb.add_rectangle(1.25, 0.6, 2.75, 1.6, 3, 3, 1);
  ContactPairConfig pair;
  pair.a_index = 0, pair.b_index = 1;
  tb.pairs = {pair};
  InterfaceStats st;
  const auto els = tb.build(&st);
  EXPECT_TRUE(st.overlaps.empty());
  ASSERT_EQ(st.held_overlaps.size(), 2u);
  for (const auto& o : st.held_overlaps) {
    EXPECT_EQ(o.pair, 0);
    // Each crossing lies near the overlap region's outline (within the shrink offsets).
    EXPECT_GE(o.at.x(), 1.25 - 0.2);
    EXPECT_LE(o.at.x(), 2.75 + 0.2);
    EXPECT_GE(o.at.y(), 0.6 - 0.2);
    EXPECT_LE(o.at.y(), 1.0 + 0.2);
  }
  // The upper block's bottom row is held against the lower block's top face (gap -0.4): every
  // bottom node is moved by a closed element (as its apex, or as a base node with weight of at
  // least 1/4), a node-to-segment one where the gap triangulation has none.
  std::set<int32_t> held_bottom;
  std::size_t nts = 0;
  auto bottom = [&](int32_t i) { return tb.entity[i] == 1 && std::abs(tb.x[i].y() - 0.6) < 1e-12; };
  for (const auto& el : els) {
    if (!(el.gap0 < 0)) continue;
    if (bottom(el.p)) held_bottom.insert(el.p);
    if (bottom(el.q1) && 1 - el.xi >= 0.25) held_bottom.insert(el.q1);
    if (bottom(el.q2) && el.xi >= 0.25) held_bottom.insert(el.q2);
    if (el.node_to_segment && bottom(el.p)) {
      ++nts;
      EXPECT_NEAR(el.gap0, -0.4, 1e-12);
      EXPECT_NEAR(el.normal.y(), 1.0, 1e-12);
    }
  }
  EXPECT_EQ(held_bottom.size(), 3u);
  EXPECT_GE(nts, 1u);
  // The same overlap with an upper-block spacing of 0.3 mm: its bottom nodes are deeper than
  // their own h, no element can hold them and the crossings stay reported.
  TwoBlocks deep = tb;
  for (std::size_t i = 0; i < deep.h.size(); ++i)
    if (deep.entity[i] == 1) deep.h[i] = 0.3;
  InterfaceStats st_deep;
  deep.build(&st_deep);
  EXPECT_GE(st_deep.overlaps.size(), 1u);
  // Control: the same blocks just touching do not overlap.
  TwoBlocks touching;
  touching.add_rectangle(0, 0, 4, 1, 5, 3, 0);
  touching.add_rectangle(1, 1.0, 3, 2, 3, 3, 1);
  touching.pairs = {pair};
  InterfaceStats st2;
  EXPECT_FALSE(touching.build(&st2).empty());
  EXPECT_TRUE(st2.overlaps.empty());
  EXPECT_TRUE(st2.held_overlaps.empty());
  // Overlapping bodies that are not a declared pair are not reported.
  tb.pairs[0].b_index = 0;  // self-contact of body 0 only
  InterfaceStats st3;
  tb.build(&st3);
  EXPECT_TRUE(st3.overlaps.empty());
  EXPECT_TRUE(st3.held_overlaps.empty());
}

namespace {

// An open tool polyline through the given points, nodes about `spacing` apart (material on the
// left walking from each point to the next).
void add_polyline(TwoBlocks& tb, const std::vector<Vec2>& pts, double spacing, int ent) {
  ContactBoundary b;
  b.entity = ent;
  std::vector<int32_t> ids;
  for (std::size_t k = 0; k + 1 < pts.size(); ++k) {
    const int parts = std::max(1, int(std::round((pts[k + 1] - pts[k]).norm() / spacing)));
    for (int s = 0; s < parts; ++s) {
      ids.push_back(int32_t(tb.x.size()));
      tb.x.push_back(pts[k] + (pts[k + 1] - pts[k]) * (double(s) / parts));
      tb.h.push_back(spacing);
      tb.entity.push_back(ent);
    }
  }
  ids.push_back(int32_t(tb.x.size()));
  tb.x.push_back(pts.back());
  tb.h.push_back(spacing);
  tb.entity.push_back(ent);
  for (std::size_t k = 0; k + 1 < ids.size(); ++k) b.edges.push_back({ids[k], ids[k + 1]});
  tb.boundaries.push_back(b);
}

int32_t node_at(const TwoBlocks& tb, const Vec2& x, int ent) {
  for (std::size_t i = 0; i < tb.x.size(); ++i)
    if (tb.entity[i] == ent && (tb.x[i] - x).norm() < 1e-9) return int32_t(i);
  return -1;
}

ContactPairConfig pair_of_entities(int a, int b, double shrink) {
  ContactPairConfig c;
  c.a_index = a, c.b_index = b;
  c.shrink_factor = shrink;
  c.normal_penalty = 1e4;
  return c;
}

}  // namespace

// A block resting on a rigid floor (material below y = 0, h = 1) with one bottom node 0.1 h
// inside the floor. With f = 0.04 the shrunk boundaries cross there (0.1 > 2 f h), so the gap
// triangulation has no element for the node; the second pass gives it a node-to-segment element
// against the floor segment under it, gap -0.1 h, which pushes it back out with the penalty.
TEST(InterfaceMesh, NodeInsideARigidFloorGetsANodeToSegmentElement) {
  for (const double f : {0.04, 0.1}) {
    TwoBlocks tb;
    tb.add_rectangle(0, 0, 4, 1, 5, 3, 0);
    add_polyline(tb, {{5, 0}, {-1, 0}}, 1.0, 1);
    const int32_t n = node_at(tb, {2, 0}, 0);
    ASSERT_GE(n, 0);
    tb.x[n].y() = -0.1;
    tb.pairs = {pair_of_entities(0, 1, f)};
    InterfaceStats st;
    const auto els = tb.build(&st);
    EXPECT_TRUE(st.overlaps.empty()) << "f = " << f;
    // The node is the apex of a closed element against the floor, gap -0.1 (exact: the floor
    // is the line y = 0 and its outward normal is +y).
    const InterfaceElement* held = nullptr;
    for (const auto& el : els)
      if (el.p == n && tb.entity[el.q1] == 1) held = &el;
    ASSERT_NE(held, nullptr) << "f = " << f;
    EXPECT_NEAR(held->gap0, -0.1, 1e-12);
    EXPECT_NEAR(held->normal.y(), 1.0, 1e-12);
    if (f == 0.04) {
      // Crossing: the gap triangulation cannot serve the node, the second pass does.
      EXPECT_EQ(st.held_overlaps.size(), 2u);
      ASSERT_TRUE(held->node_to_segment);
      EXPECT_GE(st.penetrated, 1u);
      // Tributary area h t = 1 (plane strain, t = 1): weight h_c h t.
      EXPECT_NEAR(held->weight, held->hc * 1.0, 1e-12);
      // The penalty pushes the node out along +y with sigma_N A = K_N (0.1 / h_c) h t, and the
      // force vanishes once the node is back on the floor (du_p = +0.1).
      const ContactPairConfig pc = tb.pairs[0];
      const InterfaceResponse r0 = interface_response(*held, pc, Vec6::Zero(), 1, 0, 1);
      ASSERT_TRUE(r0.active);
      EXPECT_NEAR(-r0.force[1], pc.normal_penalty * 0.1 / held->hc * 1.0, 1e-9);
      EXPECT_NEAR(r0.force[0], 0.0, 1e-12);
      Vec6 out = Vec6::Zero();
      out[1] = 0.1;
      const InterfaceResponse r1 = interface_response(*held, pc, out, 1, 0, 1);
      EXPECT_NEAR(r1.force.norm(), 0.0, 1e-9);
    } else {
      EXPECT_TRUE(st.held_overlaps.empty());  // no crossing with f = 0.1: f h + f h = 0.2
    }
  }
}

// The corner of a die (floor y = 0 and wall x = 0, material outside the quadrant x, y > 0): a
// block corner node pushed 0.05 into the die's corner (diagonally) lies in the sector of the die
// corner vertex that is tool material. It gets an element against both faces, each with gap
// -0.05, so that it is pushed out diagonally, back into the free quadrant.
TEST(InterfaceMesh, NodeInAReflexToolCornerIsPushedOutOfBothFaces) {
  TwoBlocks tb;
  tb.add_rectangle(0, 0, 3, 2, 4, 3, 0);
  add_polyline(tb, {{5, 0}, {0, 0}, {0, 4}}, 1.0, 1);
  const int32_t n = node_at(tb, {0, 0}, 0);
  ASSERT_GE(n, 0);
  tb.x[n] = Vec2(-0.05, -0.05);
  tb.pairs = {pair_of_entities(0, 1, 0.02)};
  InterfaceStats st;
  const auto els = tb.build(&st);
  EXPECT_TRUE(st.overlaps.empty());
  bool floor = false, wall = false;
  for (const auto& el : els) {
    if (el.p != n || tb.entity[el.q1] != 1) continue;
    EXPECT_NEAR(el.gap0, -0.05, 1e-12);
    floor |= std::abs(el.normal.y() - 1) < 1e-12;
    wall |= std::abs(el.normal.x() - 1) < 1e-12;
  }
  EXPECT_TRUE(floor);
  EXPECT_TRUE(wall);
}

// Particles that are not on their body's boundary but next to a partner: the alpha shape can
// make a node on a floor interior (a flat triangle along the floor has it inside). Such a node
// is supported: within h/2 of the floor it gets an open node-to-segment element (so that it
// cannot sink into the floor during the next increment), and once inside the floor a closed
// one. An interior node farther from the floor gets none.
TEST(InterfaceMesh, InteriorNodesNextToAFloorAreSupported) {
  for (const double y_sliver : {0.3, -0.05}) {
    TwoBlocks tb;
    // Body outline (h = 1) whose bottom edge skips x = 2: (1, b) -> (3, b), b = -0.1 when the
    // sliver node is inside the floor (the outline is then 0.1 inside too).
    const double b = y_sliver < 0 ? -0.1 : 0.0;
    ContactBoundary body;
    body.entity = 0;
    const std::vector<Vec2> loop = {{0, b}, {1, b}, {3, b}, {4, b}, {4, 1}, {4, 2}, {3, 2},
                                    {2, 2}, {1, 2}, {0, 2}, {0, 1}};
    for (const Vec2& v : loop) {
      tb.x.push_back(v);
      tb.h.push_back(1.0);
      tb.entity.push_back(0);
    }
    for (std::size_t k = 0; k < loop.size(); ++k)
      body.edges.push_back({int32_t(k), int32_t((k + 1) % loop.size())});
    tb.boundaries.push_back(body);
    const int32_t sliver = int32_t(tb.x.size());
    tb.x.emplace_back(2.2, y_sliver), tb.h.push_back(1.0), tb.entity.push_back(0);
    const int32_t deep = int32_t(tb.x.size());
    tb.x.emplace_back(2, 1.0), tb.h.push_back(1.0), tb.entity.push_back(0);
    add_polyline(tb, {{5, 0}, {-1, 0}}, 1.0, 1);
    tb.pairs = {pair_of_entities(0, 1, 0.1)};
    const auto els = tb.build();
    int n_sliver = 0;
    for (const auto& el : els) {
      EXPECT_NE(el.p, deep) << "interior node 1 h above the floor";
      if (el.p != sliver) continue;
      ++n_sliver;
      EXPECT_TRUE(el.node_to_segment);
      EXPECT_EQ(tb.entity[el.q1], 1);
      EXPECT_NEAR(el.gap0, y_sliver, 1e-12);  // floor y = 0, normal +y
      EXPECT_NEAR(el.normal.y(), 1.0, 1e-12);
    }
    EXPECT_EQ(n_sliver, 1) << "sliver node at y = " << y_sliver;
  }
}

// A particle in no triangle ("free") 0.6 mm above a rigid floor gets a node-to-segment element
// against the floor segment under it (open gap 0.6, within reach 1.4 h), in dynamic runs only
// (free_particle_contact); farther than the reach it gets none, and without the free flag it is
// an interior particle more than h/2 from the floor and far from its body's outline: none.
TEST(InterfaceMesh, FreeParticleNearAToolGetsAnElementInDynamicRunsOnly) {
  for (const bool axisymmetric : {false, true}) {
    TwoBlocks tb;
    tb.add_rectangle(10, 5, 14, 6, 5, 2, 0);  // the rest of the body, far away
    add_polyline(tb, {{5, 0}, {-1, 0}}, 1.0, 1);
    const int32_t p = int32_t(tb.x.size());
    tb.x.emplace_back(2.4, 0.6), tb.h.push_back(1.0), tb.entity.push_back(0);
    const int32_t far = int32_t(tb.x.size());
    tb.x.emplace_back(3.6, 1.6), tb.h.push_back(1.0), tb.entity.push_back(0);
    std::vector<uint8_t> free(tb.x.size(), 0);
    free[p] = free[far] = 1;
    tb.pairs = {pair_of_entities(0, 1, 0.1)};
    InterfaceInput in;
    in.x = &tb.x, in.h = &tb.h, in.entity = &tb.entity, in.boundaries = tb.boundaries;
    in.pairs = &tb.pairs;
    in.analysis = axisymmetric ? AnalysisType::Axisymmetric : AnalysisType::PlaneStrain;
    in.free = &free;
    in.free_particle_contact = true;
    InterfaceStats st;
    auto els = build_contact_interface(in, &st);
    ASSERT_EQ(els.size(), 1u);
    const InterfaceElement& el = els[0];
    EXPECT_EQ(el.p, p);
    EXPECT_TRUE(el.node_to_segment);
    EXPECT_NEAR(el.gap0, 0.6, 1e-12);
    EXPECT_NEAR(el.xi, 0.6, 1e-12);  // the floor segment x = 3 -> 2 under p
    EXPECT_EQ(st.free_elements, 1u);
    // Weight h_c A, A = h t (plane strain, t = 1) or h 2 pi r_p (the ring of the particle).
    const double area = axisymmetric ? 1.0 * 2 * M_PI * 2.4 : 1.0;
    EXPECT_NEAR(el.weight, el.hc * area, 1e-12);
    in.free_particle_contact = false;  // quasi-static run
    EXPECT_TRUE(build_contact_interface(in).empty());
    in.free = nullptr;  // not flagged free: an interior particle
    EXPECT_TRUE(build_contact_interface(in).empty());
  }
}

// App. II.B extended base next to a wall, as traced in the coarse die filling (coordinates
// relative to the particle on the wall, spacings of that mesh): a loose body touches a rigid
// wall (x = 0, tool material at x > 0, h = 2.5) with one particle A (h = 7.7), and its free
// surface leaves the wall from A at 30 degrees. The wall node W 1.34 below A projects just
// beyond A on that slanted edge (xi ~ -0.05, inside the 0.1 margin) and lies 1.16 behind the
// edge's line, but it is outside the body: the body's side below A leaves the wall. An element
// of W on the slanted edge would see a penetration of 1.16 (0.15 h) that nothing pushed at t_n,
// and the penalty would throw A off the wall (in the die filling: 4 m/s, the kinetic energy
// times 7 in one step). It must not be made; no element starts from a penetration.
TEST(InterfaceMesh, WallNodeBeyondTheEndOfASlantedEdgeIsNotPenetrating) {
  TwoBlocks tb;
  ContactBoundary body;
  body.entity = 0;
  const std::vector<Vec2> loop = {{0, 0}, {-12.6, 7.3}, {-14, -10}, {-4, -10}, {-1.9, -6.7}};
  const std::vector<double> h = {7.7, 7.6, 3.2, 3.2, 3.2};
  double twice_area = 0;
  for (std::size_t k = 0; k < loop.size(); ++k) {
    tb.x.push_back(loop[k]), tb.h.push_back(h[k]), tb.entity.push_back(0);
    const Vec2& a = loop[k];
    const Vec2& b = loop[(k + 1) % loop.size()];
    twice_area += a.x() * b.y() - b.x() * a.y();
    body.edges.push_back({int32_t(k), int32_t((k + 1) % loop.size())});
  }
  ASSERT_GT(twice_area, 0);  // counter-clockwise: material on the left
  tb.boundaries.push_back(body);
  add_polyline(tb, {{0, 8.66}, {0, -11.34}}, 2.5, 1);  // left of the downward wall: x > 0
  const int32_t w = node_at(tb, {0, -1.34}, 1);
  ASSERT_GE(w, 0);
  tb.pairs = {pair_of_entities(0, 1, 0.1)};
  InterfaceStats st;
  const auto els = tb.build(&st);
  for (const auto& el : els) {
    if (tb.entity[el.p] == tb.entity[el.q1]) continue;
    EXPECT_GE(el.gap0, -1e-12) << "apex " << el.p << " base " << el.q1 << "-" << el.q2
                               << " xi " << el.xi;
  }
  EXPECT_GE(st.rejected_outside, 1u);  // the slanted edge's element of W was considered
}

// The same extension next to a wall, but with the end particle pressed into the wall, as traced
// in the full industrial part at t = 0.569 s (hub top under the die cover, coordinates relative
// to the particle A on the cover face, spacings of that mesh). The body's top edge A-B lies
// 1e-5 inside the wall (material of the wall above y = 0), and from A the body's side falls
// away at 2 degrees (the particle C next to A has left the cover). The wall node W 0.03 beyond
// A projects just past A on the edge C-A (xi ~ 1.05) and lies 1.1e-3 behind that edge's line,
// but only 1e-5 inside the body. Its element on C-A must push with the 1e-5 (in the run the
// line gap made the force on A a hundred times the pressure on the face, and the increment
// failed at every step size).
TEST(InterfaceMesh, WallNodeBeyondAPressedEndKeepsItsTrueDepth) {
  TwoBlocks tb;
  ContactBoundary body;
  body.entity = 0;
  const double d = 1e-5;  // how far the body's top edge is inside the wall
  const std::vector<Vec2> loop = {{0.587, -0.0215}, {0, d}, {-0.583, d}, {-1.2, d},
                                  {-1.2, -1.2},     {0.6, -1.2}};
  for (std::size_t k = 0; k < loop.size(); ++k) {
    tb.x.push_back(loop[k]), tb.h.push_back(0.58), tb.entity.push_back(0);
    body.edges.push_back({int32_t(k), int32_t((k + 1) % loop.size())});
  }
  tb.boundaries.push_back(body);
  // Wall along y = 0, material above (left of the polyline walked towards +x), nodes h/3 apart.
  add_polyline(tb, {{-1.8, 0}, {1.2, 0}}, 0.1933, 1);
  tb.x.push_back({-0.03, 0}), tb.h.push_back(0.1933), tb.entity.push_back(1);  // W, unlinked
  const int32_t w = static_cast<int32_t>(tb.x.size()) - 1;
  // Put W into the wall's outline: split the wall segment that contains x = -0.03.
  ContactBoundary& wall = tb.boundaries.back();
  for (std::size_t k = 0; k < wall.edges.size(); ++k) {
    const auto e = wall.edges[k];
    if (tb.x[e[0]].x() < -0.03 && tb.x[e[1]].x() > -0.03) {
      wall.edges[k] = {e[0], w};
      wall.edges.insert(wall.edges.begin() + k + 1, {w, e[1]});
      break;
    }
  }
  tb.pairs = {pair_of_entities(0, 1, 0.25)};
  InterfaceStats st;
  const auto els = tb.build(&st);
  const int32_t a = 1, c = 0;
  bool on_slanted_edge = false;
  for (const auto& el : els) {
    if (el.p != w) continue;
    EXPECT_GE(el.gap0, -d * 1.01) << "base " << el.q1 << "-" << el.q2 << " xi " << el.xi;
    on_slanted_edge = on_slanted_edge || (el.q1 == c && el.q2 == a);
  }
  // The element on C-A is made (W is inside), with the capped gap.
  EXPECT_TRUE(on_slanted_edge);
  EXPECT_GE(st.capped_extended, 1u);
}
