#include "pfem/contact/interface_mesh.hpp"

#include "pfem/common/assert.hpp"
#include "pfem/geometry/alpha_shape_mesh.hpp"
#include "pfem/geometry/constrained_delaunay.hpp"
#include "pfem/geometry/polygon.hpp"
#include "pfem/geometry/segment_grid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <unordered_map>

namespace pfem {

void boundary_normals(const std::vector<Vec2>& x, const std::vector<std::array<int32_t, 2>>& edges,
                      std::vector<Vec2>& normals) {
  PFEM_ASSERT(normals.size() == x.size(), "boundary_normals: one normal per position");
  PFEM_ASSERT(std::all_of(edges.begin(), edges.end(),
                          [&](const std::array<int32_t, 2>& e) {
                            return e[0] >= 0 && e[1] >= 0 && std::size_t(e[0]) < x.size() &&
                                   std::size_t(e[1]) < x.size();
                          }),
              "boundary_normals: an edge node is not a position");
  for (const auto& e : edges) normals[e[0]].setZero(), normals[e[1]].setZero();
  for (const auto& e : edges) {
    const Vec2 d = x[e[1]] - x[e[0]];
    const Vec2 n(d.y(), -d.x());  // length-weighted outward normal (material on the left)
    normals[e[0]] += n;
    normals[e[1]] += n;
  }
  for (const auto& e : edges)
    for (int32_t i : e) {
      const double L = normals[i].norm();
      if (L > 0 && std::abs(L - 1.0) > 1e-15) normals[i] /= L;
    }
}

namespace {

// Depth (fraction of h) beyond which a node inside a partner that no closed gap element holds
// gets a node-to-segment element.
constexpr double kPenetrationDepth = 0.01;

inline uint64_t edge_key(int32_t a, int32_t b) {
  return (uint64_t(uint32_t(a)) << 32) | uint32_t(b);
}

// The point of entity ent's boundary nearest to x (within r), and the side of x there. The
// straight path from x to that point crosses no boundary, so x is inside exactly when the
// points next to it in x's direction are: on the segment's inner side when the nearest point
// is inside a segment; at a vertex, in the angular sector around it that contains x, which is
// material when the edge bounding it clockwise leaves the vertex (material on the left of
// each edge). The sector test holds at convex and reflex corners and at vertices shared by
// several loops alike. side: signed distance, < 0 on the material side.
struct Probe {
  int32_t edge = -1;            // nearest segment (-1: none within r)
  double distance = 0, s = 0;   // distance, unclamped projection parameter on `edge`
  Vec2 at = Vec2::Zero();       // the nearest point
  double side = 0;
  int32_t vertex = -1;          // the nearest point is this vertex of `edge`
  std::array<int32_t, 2> sector{-1, -1};  // at `vertex`: edges clockwise and anticlockwise of x
};

// Base segments for a node-to-segment element: the nearest segment, or the two segments that
// bound the sector of x at the nearest vertex.
std::array<int32_t, 2> bases(const Probe& pr) {
  return pr.vertex >= 0 ? pr.sector : std::array<int32_t, 2>{pr.edge, -1};
}

// The bases a node-to-segment pass keeps for one node and partner (at most two).
struct ChosenBases {
  std::array<int32_t, 2> edge{-1, -1};
  int n = 0;
};

// build_contact_interface in stages (monograph §3.4.2, App. II.B). The stages run once, in the
// order of build(); each reads what the earlier ones left in the members. The unordered maps are
// only searched, never iterated, so their insertion history does not reach the result.
class InterfaceBuilder {
 public:
  explicit InterfaceBuilder(const InterfaceInput& in)
      : in_(in), X_(*in.x), H_(*in.h), E_(*in.entity), pairs_(*in.pairs) {}

  std::vector<InterfaceElement> build(InterfaceStats* stats);

 private:
  // ---- set-up: numbering, shrunk boundaries, the triangulation of the gaps
  void index_pairs();
  void number_boundary_nodes();
  void link_neighbours();
  bool adjacent(int32_t a, int32_t b) const;
  void triangulate_shrunk_boundaries();
  void index_boundary_topology();
  void build_probe_grid();
  // ---- the inside probe
  Vec2 unit_normal(int32_t k) const;
  Probe probe(const Vec2& x, int32_t ent, double r);
  void side_at_vertex(const Vec2& x, int32_t ent, Probe& pr) const;
  // ---- first pass: gap elements
  void gap_pass();
  void gap_triangle_edge(const Triangle& t, int k);
  bool link_base_to_apex_segments(int32_t w, int32_t u, int32_t v, int32_t pair);
  bool make_gap_element(int32_t p, int32_t q1, int32_t q2, int32_t pair, bool redirected);
  std::optional<double> extended_base_limit(const InterfaceElement& el, double gap0);
  double gap_element_weight(const InterfaceElement& el, const Vec2& d) const;
  // ---- second pass: node-to-segment elements
  void index_partners_and_service();
  void mark_served(const InterfaceElement& el);
  int service(int32_t node, int32_t pair) const;
  void penetration_pass();
  void node_against_partner(int32_t p, int32_t ent, int32_t pair, int32_t partner, bool boundary,
                            bool free, int& near_outline);
  ChosenBases choose_bases(int32_t p, const Probe& pr, int32_t partner,
                          const ContactPairConfig& pc, bool inside) const;
  bool make_node_to_segment(int32_t p, int32_t k, int32_t pair);
  // ---- crossings of the shrunk boundaries
  void classify_crossings();
  int32_t crossing_pair(const SegmentCrossing& c) const;
  bool crossing_is_loose(const SegmentCrossing& c, int32_t pair);

  const InterfaceInput& in_;
  const std::vector<Vec2>& X_;
  const std::vector<double>& H_;
  const std::vector<int32_t>& E_;
  const std::vector<ContactPairConfig>& pairs_;
  InterfaceStats st_;
  std::vector<InterfaceElement> out_;

  // index_pairs
  int n_entities_ = 0;
  std::vector<int32_t> pair_of_;  // pair of (entity, entity), -1: none
  std::vector<double> shrink_;    // smallest shrink factor of each entity's pairs
  // number_boundary_nodes, link_neighbours
  std::vector<int32_t> global_;                                  // local -> global node
  std::unordered_map<int32_t, int32_t> local_;                   // global -> local node
  std::vector<std::array<int32_t, 2>> segments_;                 // boundary edges, local ids
  std::unordered_map<uint64_t, int32_t> edge_owner_;             // oriented edge -> entity
  std::vector<std::array<int32_t, 2>> all_edges_;                // boundary edges, global ids
  std::vector<int32_t> edge_entity_;                             // owner of all_edges_[k]
  std::unordered_map<int32_t, std::array<int32_t, 4>> neighbours_;
  // triangulate_shrunk_boundaries
  std::vector<Vec2> normal_;  // nodal outward normals
  std::vector<Vec2> pts_;     // shrunk boundary nodes, local ids
  std::vector<SegmentCrossing> crossings_;
  std::vector<Triangle> tris_;
  // index_boundary_topology, build_probe_grid
  std::unordered_map<int32_t, std::array<int32_t, 2>> prev_next_;
  std::unordered_map<int32_t, std::vector<int32_t>> incident_;  // boundary edges at each node
  std::vector<double> h_mean_;                                   // mean boundary spacing per entity
  std::optional<SegmentGrid> grid_;
  // the two passes
  std::unordered_map<uint64_t, char> made_;  // (apex, base start) of the elements made so far
  std::vector<std::vector<std::pair<int32_t, int32_t>>> partners_;  // (pair, entity)
  std::unordered_map<uint64_t, char> served_;  // (node, pair) -> 1 served, 2 held
};

std::vector<InterfaceElement> InterfaceBuilder::build(InterfaceStats* stats) {
  if (pairs_.empty()) return {};
  index_pairs();
  number_boundary_nodes();
  link_neighbours();
  triangulate_shrunk_boundaries();
  index_boundary_topology();
  build_probe_grid();
  gap_pass();
  index_partners_and_service();
  penetration_pass();
  classify_crossings();
  st_.elements = out_.size();
  if (stats) *stats = st_;
  return std::move(out_);
}

// Pair lookup by (entity, entity) and the smallest shrink factor of each entity's pairs.
void InterfaceBuilder::index_pairs() {
  for (const auto& b : in_.boundaries) n_entities_ = std::max(n_entities_, b.entity + 1);
  for (const auto& p : pairs_)
    n_entities_ = std::max({n_entities_, p.a_index + 1, p.b_index + 1});
  pair_of_.assign(std::size_t(n_entities_) * n_entities_, -1);
  shrink_.assign(n_entities_, 0.5);
  for (std::size_t k = 0; k < pairs_.size(); ++k) {
    const int a = pairs_[k].a_index, b = pairs_[k].b_index;
    pair_of_[a * n_entities_ + b] = pair_of_[b * n_entities_ + a] = static_cast<int32_t>(k);
    shrink_[a] = std::min(shrink_[a], pairs_[k].shrink_factor);
    shrink_[b] = std::min(shrink_[b], pairs_[k].shrink_factor);
  }
}

// Local numbering of every boundary node taking part in some pair, and the boundary edges of
// those entities (global and local ids, owner).
void InterfaceBuilder::number_boundary_nodes() {
  for (const auto& b : in_.boundaries) {
    bool involved = false;
    for (const auto& p : pairs_) involved |= p.a_index == b.entity || p.b_index == b.entity;
    if (!involved) continue;
    for (const auto& e : b.edges) {
      for (int32_t g : e)
        if (local_.emplace(g, static_cast<int32_t>(global_.size())).second) global_.push_back(g);
      segments_.push_back({local_[e[0]], local_[e[1]]});
      edge_owner_.emplace(edge_key(e[0], e[1]), b.entity);
      all_edges_.push_back(e);
      edge_entity_.push_back(b.entity);
    }
  }
}

// Adjacency along the boundaries (for self-contact: p must not be a neighbour of q1 or q2).
void InterfaceBuilder::link_neighbours() {
  auto add_neighbour = [&](int32_t a, int32_t b) {
    auto& nb = neighbours_.try_emplace(a, std::array<int32_t, 4>{-1, -1, -1, -1}).first->second;
    for (int32_t& s : nb)
      if (s < 0 || s == b) {
        s = b;
        return;
      }
  };
  for (const auto& e : all_edges_) add_neighbour(e[0], e[1]), add_neighbour(e[1], e[0]);
}

bool InterfaceBuilder::adjacent(int32_t a, int32_t b) const {
  auto it = neighbours_.find(a);
  if (it == neighbours_.end()) return false;
  return std::find(it->second.begin(), it->second.end(), b) != it->second.end();
}

// Shrink each boundary inward by f*h along its normal (only for building the mesh, §3.4.2), and
// triangulate the shrunk boundaries with their edges as constraints.
void InterfaceBuilder::triangulate_shrunk_boundaries() {
  normal_.assign(X_.size(), Vec2::Zero());
  boundary_normals(X_, all_edges_, normal_);
  pts_.resize(global_.size());
  for (std::size_t k = 0; k < global_.size(); ++k) {
    const int32_t g = global_[k];
    pts_[k] = X_[g] - shrink_[E_[g]] * H_[g] * normal_[g];
  }
  if (global_.size() >= 3) tris_ = constrained_delaunay(pts_, segments_, &crossings_);
}

// Oriented boundary neighbours of every node (incoming and outgoing edge), and the boundary
// edges incident to it.
void InterfaceBuilder::index_boundary_topology() {
  for (std::size_t k = 0; k < all_edges_.size(); ++k) {
    const auto& e = all_edges_[k];
    prev_next_.try_emplace(e[0], std::array<int32_t, 2>{-1, -1}).first->second[1] = e[1];
    prev_next_.try_emplace(e[1], std::array<int32_t, 2>{-1, -1}).first->second[0] = e[0];
    incident_[e[0]].push_back(int32_t(k));
    incident_[e[1]].push_back(int32_t(k));
  }
}

// Mean boundary spacing of each entity and a grid of all boundary segments, for the inside
// test (probe) of both passes.
void InterfaceBuilder::build_probe_grid() {
  std::vector<double> h_count(n_entities_, 0.0);
  h_mean_.assign(n_entities_, 0.0);  // the sum of the spacings until divided below
  for (int32_t g : global_) h_mean_[E_[g]] += H_[g], h_count[E_[g]] += 1;
  double cell = 0;  // the mean boundary spacing
  for (int e = 0; e < n_entities_; ++e) {
    cell += h_mean_[e];
    if (h_count[e] > 0) h_mean_[e] /= h_count[e];
  }
  cell /= std::max<double>(double(global_.size()), 1.0);
  grid_.emplace(X_, all_edges_, cell);
}

Vec2 InterfaceBuilder::unit_normal(int32_t k) const {
  const Vec2 d = (X_[all_edges_[k][1]] - X_[all_edges_[k][0]]).normalized();
  return Vec2(d.y(), -d.x());
}

// The nearest point of entity ent's boundary within r and the side of x there (see Probe).
Probe InterfaceBuilder::probe(const Vec2& x, int32_t ent, double r) {
  Probe pr;
  pr.distance = r;
  grid_->near(x, r, [&](int32_t k) {
    if (edge_entity_[k] != ent) return;
    const Vec2 a = X_[all_edges_[k][0]], b = X_[all_edges_[k][1]];
    if (!((b - a).squaredNorm() > 0)) return;
    const SegmentProjection q = project_on_segment(x, a, b);
    if (q.distance > pr.distance || (q.distance == pr.distance && pr.edge >= 0)) return;
    pr.edge = k, pr.distance = q.distance, pr.s = q.t, pr.at = q.at;
  });
  if (pr.edge < 0) return pr;
  const auto& e = all_edges_[pr.edge];
  if (pr.s > 0 && pr.s < 1) {
    pr.side = (x - X_[e[0]]).dot(unit_normal(pr.edge));
    return pr;
  }
  pr.vertex = pr.s <= 0 ? e[0] : e[1];
  side_at_vertex(x, ent, pr);
  return pr;
}

// The nearest point is the vertex pr.vertex: the sector of x between its edges of entity ent
// decides the side.
void InterfaceBuilder::side_at_vertex(const Vec2& x, int32_t ent, Probe& pr) const {
  const Vec2 dx = x - X_[pr.vertex];
  if (!(dx.squaredNorm() > 0)) return;  // on the vertex: side 0
  const double ax = std::atan2(dx.y(), dx.x());
  double cw = 1e300, ccw = 1e300;
  for (int32_t k : incident_.at(pr.vertex)) {
    if (edge_entity_[k] != ent) continue;
    const int32_t other = all_edges_[k][0] == pr.vertex ? all_edges_[k][1] : all_edges_[k][0];
    const Vec2 dk = X_[other] - X_[pr.vertex];
    const double ak = std::atan2(dk.y(), dk.x());
    const double to_x = std::fmod(ax - ak + 4 * M_PI, 2 * M_PI);  // anticlockwise from k to x
    const double from_x = std::fmod(ak - ax + 4 * M_PI, 2 * M_PI);
    if (to_x < cw) cw = to_x, pr.sector[0] = k;
    if (from_x < ccw) ccw = from_x, pr.sector[1] = k;
  }
  bool material = pr.sector[0] >= 0 && all_edges_[pr.sector[0]][0] == pr.vertex;
  if (pr.sector[0] == pr.sector[1]) {
    // The end of an open tool: beyond it the tool counts as continued along its end segment
    // over the projection margin (App. II.B), so x is inside when behind that line there.
    const int32_t k = pr.sector[0];
    const Vec2 a = X_[all_edges_[k][0]], d = X_[all_edges_[k][1]] - a;
    const double s = (x - a).dot(d) / d.squaredNorm();
    material = s >= -in_.projection_margin && s <= 1 + in_.projection_margin &&
               (x - a).dot(unit_normal(k)) < 0;
  }
  pr.side = material ? -pr.distance : pr.distance;
}

// ---- First pass: an interface element for every gap triangle (§3.4.2). ------------------------
void InterfaceBuilder::gap_pass() {
  for (const Triangle& t : tris_)
    for (int k = 0; k < 3; ++k) gap_triangle_edge(t, k);
}

// Edge k of t. A gap triangle holds a boundary edge reversed: the owner's material is on the
// other side, and the opposite vertex is the apex.
void InterfaceBuilder::gap_triangle_edge(const Triangle& t, int k) {
  const int32_t u = global_[t[k]], v = global_[t[(k + 1) % 3]], w = global_[t[(k + 2) % 3]];
  auto owner = edge_owner_.find(edge_key(v, u));
  if (owner == edge_owner_.end()) return;
  const int32_t base_entity = owner->second, apex_entity = E_[w];
  const int32_t pair = pair_of_[base_entity * n_entities_ + apex_entity];
  ++st_.gap_triangles;
  if (pair < 0) {
    ++st_.rejected_pair;
    return;
  }
  if (base_entity == apex_entity && (adjacent(w, u) || adjacent(w, v))) return;
  const Vec2 &a = pts_[t[0]], &b = pts_[t[1]], &c = pts_[t[2]];
  const double h_mean = (H_[u] + H_[v] + H_[w]) / 3.0;
  if (circumradius(a, b, c) > pairs_[pair].reach_alpha * h_mean) {
    ++st_.rejected_reach;
    return;
  }
  if (make_gap_element(w, v, u, pair, false)) return;
  if (!link_base_to_apex_segments(w, u, v, pair)) ++st_.rejected_projection;
}

// App. II.B: the apex w projects outside the base u-v (a coarse node facing a fine segment far
// from it). Rather than leave the base's nodes unsupported, link each of them to the segment
// next to w on w's boundary that it faces. True if any link was made.
bool InterfaceBuilder::link_base_to_apex_segments(int32_t w, int32_t u, int32_t v, int32_t pair) {
  bool linked = false;
  auto it = prev_next_.find(w);
  if (it != prev_next_.end())
    for (int32_t c_node : {u, v}) {
      const auto& pn = it->second;
      if (pn[0] >= 0) linked |= make_gap_element(c_node, pn[0], w, pair, true);
      if (pn[1] >= 0) linked |= make_gap_element(c_node, w, pn[1], pair, true);
    }
  return linked;
}

// Makes the element (apex p, base q1->q2) if its projection falls on the (extended) base.
// True when the element exists afterwards (made now or before).
bool InterfaceBuilder::make_gap_element(int32_t p, int32_t q1, int32_t q2, int32_t pair,
                                        bool redirected) {
  InterfaceElement el;
  el.p = p, el.q1 = q1, el.q2 = q2, el.pair = pair;
  const Vec2 d = X_[q2] - X_[q1];
  el.hc = d.norm();
  if (!(el.hc > 0)) return false;
  el.tangent = d / el.hc;
  el.normal = Vec2(el.tangent.y(), -el.tangent.x());
  el.xi = (X_[p] - X_[q1]).dot(el.tangent) / el.hc;
  if (el.xi < -in_.projection_margin || el.xi > 1 + in_.projection_margin) return false;
  // A redirected link must join two facing surfaces (opposed normals) across a small gap.
  if (redirected && (normal_[p].dot(el.normal) > -0.5 ||
                     std::abs((X_[p] - X_[q1]).dot(el.normal)) > 0.5 * H_[p]))
    return false;
  const double gap0 = (X_[p] - X_[q1]).dot(el.normal) - pairs_[pair].reference_gap;
  const std::optional<double> gap_limit = extended_base_limit(el, gap0);
  if (!gap_limit) return false;
  if (!made_.emplace(edge_key(p, q1), 1).second) return true;  // already there
  if (gap0 < *gap_limit) ++st_.capped_extended;
  el.gap0 = std::max(gap0, *gap_limit);
  el.weight = gap_element_weight(el, d);
  out_.push_back(el);
  return true;
}

// Over the extension of the base (App. II.B) the line of q1 q2 no longer bounds the partner:
// an apex behind that line next to a convex corner of the partner (a particle touching a
// wall below a slanted free surface that ends at the wall) is outside it, and the line gap,
// up to margin x h_c x tan(corner angle) deep, would fire a penalty force that nothing
// resisted at t_n. Such a "penetration" is checked against the partner's outline; if the
// apex is outside, the element is not made (nullopt): the partner's segment that the apex faces
// serves it (here or in the node-to-segment pass).
//
// An apex that is inside has its true depth (the distance to the partner's outline,
// which the probe finds within the distance to the base's end): the line gap can be far
// deeper (a wall node level with a particle pressed 1e-5 into the wall lies 1e-3 behind the
// line of a slanted edge that ends at that particle, traced in the full industrial part),
// and the penalty would push with that. The element keeps the true depth: the returned lower
// bound of its gap (-infinity where the line gap stands).
std::optional<double> InterfaceBuilder::extended_base_limit(const InterfaceElement& el,
                                                            double gap0) {
  const int32_t p = el.p, q1 = el.q1, q2 = el.q2, pair = el.pair;
  double gap_limit = -std::numeric_limits<double>::infinity();
  if ((el.xi < 0 || el.xi > 1) && gap0 < 0 && E_[p] != E_[q1]) {
    const Vec2& end = el.xi < 0 ? X_[q1] : X_[q2];
    const Probe pr = probe(X_[p], E_[q1], 1.001 * (X_[p] - end).norm() + 1e-12);
    if (pr.edge >= 0 && pr.side >= pairs_[pair].reference_gap) {
      ++st_.rejected_outside;
      return std::nullopt;
    }
    if (pr.edge >= 0) gap_limit = pr.side - pairs_[pair].reference_gap;
  }
  return gap_limit;
}

// Axisymmetric: revolve at the mean radius of q1, q2 and the projection of p. For an apex
// above a base end (xi = 0 or 1) this is r_p +- h_c/3, which makes the element force
// pi h_c sigma (r_p +- h_c/3) the consistent integral of N_p 2 pi r over that half of the
// apex's contact area: the axisymmetric patch test is exact, including the node on the axis
// (r_p = 0, which the projection radius alone would give no weight). d = q2 - q1.
double InterfaceBuilder::gap_element_weight(const InterfaceElement& el, const Vec2& d) const {
  const double r_proj = (X_[el.q1] + el.xi * d).x();
  const double r_mean = (X_[el.q1].x() + X_[el.q2].x() + r_proj) / 3.0;
  return 0.5 * el.hc * el.hc *
         (in_.analysis == AnalysisType::Axisymmetric ? 2 * M_PI * r_mean : in_.thickness);
}

// ---- Second pass: node-to-segment elements where the gap triangulation cannot serve. -------

// Partners of each entity (self-contact is left to the gap triangulation), and the service the
// gap elements give.
void InterfaceBuilder::index_partners_and_service() {
  partners_.resize(n_entities_);
  for (std::size_t k = 0; k < pairs_.size(); ++k) {
    const int a = pairs_[k].a_index, b = pairs_[k].b_index;
    if (a == b) continue;
    partners_[a].emplace_back(int32_t(k), b);
    partners_[b].emplace_back(int32_t(k), a);
  }
  for (const InterfaceElement& el : out_) mark_served(el);
}

// A node is "served" in a pair by an element of that pair that moves it: as the apex, or as a
// base node with a weight (1 - xi or xi) of at least 1/4; "held" when such an element is also
// closed at t_n (gap0 <= 0).
void InterfaceBuilder::mark_served(const InterfaceElement& el) {
  const char v = el.gap0 <= 0 ? 2 : 1;
  auto mark = [&](int32_t n) {
    char& c = served_[edge_key(n, el.pair)];
    c = std::max(c, v);
  };
  mark(el.p);
  if (1 - el.xi >= 0.25) mark(el.q1);
  if (el.xi >= 0.25) mark(el.q2);
}

int InterfaceBuilder::service(int32_t node, int32_t pair) const {
  auto it = served_.find(edge_key(node, pair));
  return it == served_.end() ? 0 : int(it->second);
}

// Candidates: boundary nodes (of bodies and tools), interior body particles within one h of
// their body's outline, free particles (dynamic runs); each against every partner in turn.
void InterfaceBuilder::penetration_pass() {
  std::vector<uint8_t> involved(n_entities_, 0);
  for (int e = 0; e < n_entities_; ++e) involved[e] = !partners_[e].empty();
  for (std::size_t ip = 0; ip < X_.size(); ++ip) {
    const int32_t p = int32_t(ip);
    const int32_t ent = E_[p];
    if (ent < 0 || ent >= n_entities_ || !involved[ent]) continue;
    if (in_.skip && (*in_.skip)[ip]) continue;
    const bool boundary = local_.count(p) > 0;
    const bool free = !boundary && in_.free && (*in_.free)[p];
    if (!free && !(H_[p] > 0)) continue;
    if (free && !in_.free_particle_contact) continue;
    int near_outline = boundary ? 1 : -1;  // interior: checked when first needed
    for (const auto& [pair, partner] : partners_[ent])
      node_against_partner(p, ent, pair, partner, boundary, free, near_outline);
  }
}

// Node p of entity ent against one partner: whether it needs node-to-segment elements of that
// pair, and which. near_outline: whether an interior p lies within one h of its own outline
// (-1: not yet known; found here when first needed, kept for p's other partners).
void InterfaceBuilder::node_against_partner(int32_t p, int32_t ent, int32_t pair,
                                            int32_t partner, bool boundary, bool free,
                                            int& near_outline) {
  const ContactPairConfig& pc = pairs_[pair];
  // Search radius: the reach for a free particle; one h (depth of a penetrated node, and
  // distance of an approaching one) otherwise.
  const double radius = free ? pc.reach_alpha * std::max(H_[p], h_mean_[partner]) : H_[p];
  const Probe pr = probe(X_[p], partner, radius);
  if (pr.edge < 0) return;
  // Penetrated: more than 1 % of h inside (a free particle: at all), unless already held;
  // a shallower penetration is the penalty compliance of a contact the gap elements carry,
  // or noise where two corners touch. Outside: free particles within reach; boundary nodes
  // that no element serves, within one h and facing the partner (the partner's nearest point
  // within 60 degrees of their outward normal: not across their own body, nor along their
  // own face); interior nodes within h/2 (a node of a flat sliver along the partner).
  const bool inside = pr.side < pc.reference_gap - (free ? 0.0 : kPenetrationDepth * H_[p]);
  const int have = service(p, pair);
  if (inside ? have == 2
             : !(free ||
                 (boundary && have == 0 && pr.side >= pc.reference_gap &&
                  normal_[p].dot(pr.at - X_[p]) > 0.5 * pr.distance) ||
                 (!boundary && pr.distance <= 0.5 * H_[p])))
    return;
  if (!free && near_outline < 0) {
    const Probe own = probe(X_[p], ent, H_[p]);
    near_outline = own.edge >= 0 ? 1 : 0;
  }
  if (!free && !near_outline) return;
  const ChosenBases chosen = choose_bases(p, pr, partner, pc, inside);
  bool any = false;
  for (int c = 0; c < chosen.n; ++c) any |= make_node_to_segment(p, chosen.edge[c], pair);
  if (any) ++(free ? st_.free_elements : inside ? st_.penetrated : st_.approaching);
}

// Bases. Inside: the segment(s) p is behind (closed); at a vertex both faces of a reflex
// corner (normals more than ~25 degrees apart), else the one p is deeper behind. Outside:
// one segment that p faces across an open gap and projects on (extended base), the
// nearest line; never one whose line p is behind.
ChosenBases InterfaceBuilder::choose_bases(int32_t p, const Probe& pr, int32_t partner,
                                           const ContactPairConfig& pc, bool inside) const {
  ChosenBases chosen;
  std::array<double, 2> gap_of{0, 0};
  for (int32_t k : bases(pr)) {
    if (k < 0 || edge_entity_[k] != partner) continue;
    const auto& e = all_edges_[k];
    const Vec2 d = X_[e[1]] - X_[e[0]];
    const double gap = (X_[p] - X_[e[0]]).dot(unit_normal(k)) - pc.reference_gap;
    const double xi = (X_[p] - X_[e[0]]).dot(d) / d.squaredNorm();
    if (inside ? gap >= 0
               : gap < 0 || xi < -in_.projection_margin || xi > 1 + in_.projection_margin)
      continue;
    chosen.edge[chosen.n] = k, gap_of[chosen.n] = gap, ++chosen.n;
  }
  if (chosen.n == 2) {
    const bool reflex =
        inside && unit_normal(chosen.edge[0]).dot(unit_normal(chosen.edge[1])) < 0.9;
    if (!reflex) {
      // One face: the smaller gap (inside the deeper, outside the nearer line).
      if (gap_of[1] < gap_of[0]) chosen.edge[0] = chosen.edge[1];
      chosen.edge[1] = -1, chosen.n = 1;
    }
  }
  return chosen;
}

// Node-to-segment element: apex p against base k. The contact point is the nearest point of
// the segment (xi clamped to [0, 1]). Weight: the virtual-element volume h_c * A of a node of
// tributary area A = s t (plane strain) or s 2 pi max(r_p, s/6) (axisymmetric, the consistent
// ring share of a node, pi s^2 / 3 on the axis) with s = h_p limited to [h_c / 2, 2 h_c]. Then
// the force on p is sigma_N A = K_N (gap / h_c) A: the pressure-gap relation of the gap
// elements, on the node's own share of the surface, and a contact spring K_N A / h_c within a
// factor of two of a node of the gap mesh (the spacing of a particle in no triangle can be far
// from its size).
bool InterfaceBuilder::make_node_to_segment(int32_t p, int32_t k, int32_t pair) {
  const int32_t q1 = all_edges_[k][0], q2 = all_edges_[k][1];
  if (p == q1 || p == q2) return false;
  if (made_.count(edge_key(p, q1))) return false;
  InterfaceElement el;
  el.p = p, el.q1 = q1, el.q2 = q2, el.pair = pair;
  el.node_to_segment = true;
  const Vec2 d = X_[q2] - X_[q1];
  el.hc = d.norm();
  if (!(el.hc > 0)) return false;
  el.tangent = d / el.hc;
  el.normal = Vec2(el.tangent.y(), -el.tangent.x());
  el.xi = std::clamp((X_[p] - X_[q1]).dot(el.tangent) / el.hc, 0.0, 1.0);
  el.gap0 = (X_[p] - X_[q1]).dot(el.normal) - pairs_[pair].reference_gap;
  // An isolated particle has no spacing of its own (all its Delaunay edges are outliers, h =
  // 0): it takes the base length.
  const double s = H_[p] > 0 ? std::clamp(H_[p], 0.5 * el.hc, 2 * el.hc) : el.hc;
  const double area = s * (in_.analysis == AnalysisType::Axisymmetric
                               ? 2 * M_PI * std::max(X_[p].x(), s / 6)
                               : in_.thickness);
  el.weight = el.hc * area;
  made_.emplace(edge_key(p, q1), 1);
  out_.push_back(el);
  mark_served(el);
  return true;
}

// ---- Crossings of the shrunk boundaries of a declared pair (or of a self-contact body with
// itself). ----------------------------------------------------------------------------------
// An overlap that no element resists when a node of the crossing is more than 1 % of h inside
// the partner and no closed element of the pair holds it (deeper than its h, or a depth the gap
// mesh missed), and every self-contact crossing. Otherwise held: the penetrated nodes are pushed
// out, or none is deeper than the penalty compliance (a crossing of the shrunk boundaries only,
// from the nodal normals at a sharp or new corner).
void InterfaceBuilder::classify_crossings() {
  for (const SegmentCrossing& c : crossings_) {
    const int32_t pair = crossing_pair(c);
    if (pair < 0) continue;
    (crossing_is_loose(c, pair) ? st_.overlaps : st_.held_overlaps).push_back({c.at, pair});
  }
}

// The declared pair of the first two ends of the crossing whose entities form one (-1: none).
int32_t InterfaceBuilder::crossing_pair(const SegmentCrossing& c) const {
  int32_t pair = -1;
  for (std::size_t i = 0; i < c.ends.size() && pair < 0; ++i)
    for (std::size_t j = i + 1; j < c.ends.size() && pair < 0; ++j) {
      const int32_t ea = E_[global_[c.ends[i]]], eb = E_[global_[c.ends[j]]];
      pair = pair_of_[std::size_t(ea) * n_entities_ + eb];
    }
  return pair;
}

bool InterfaceBuilder::crossing_is_loose(const SegmentCrossing& c, int32_t pair) {
  const int32_t a = pairs_[pair].a_index, b = pairs_[pair].b_index;
  bool loose = a == b;
  for (std::size_t i = 0; i < c.ends.size() && !loose; ++i) {
    const int32_t n = global_[c.ends[i]];
    if (E_[n] != a && E_[n] != b) continue;
    // The crossing is on the partner's (shrunk) boundary: search that far, plus one h.
    const Probe pr = probe(X_[n], E_[n] == a ? b : a, (X_[n] - c.at).norm() + H_[n]);
    const bool deep =
        pr.edge >= 0 && pr.side < pairs_[pair].reference_gap - kPenetrationDepth * H_[n];
    loose = deep && service(n, pair) < 2;
  }
  return loose;
}

}  // namespace

std::vector<InterfaceElement> build_contact_interface(const InterfaceInput& in,
                                                      InterfaceStats* stats) {
  PFEM_ASSERT(in.x && in.h && in.entity && in.pairs,
              "build_contact_interface: positions, spacings, entities and pairs are required");
  PFEM_ASSERT(in.h->size() == in.x->size() && in.entity->size() == in.x->size() &&
                  (!in.free || in.free->size() == in.x->size()) &&
                  (!in.skip || in.skip->size() == in.x->size()),
              "build_contact_interface: one spacing, entity (and flags) per particle");
  PFEM_ASSERT(all_finite(*in.x), "build_contact_interface: positions at t_n must be finite");
  return InterfaceBuilder(in).build(stats);
}

}  // namespace pfem
