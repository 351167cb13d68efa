#include "pfem/contact/interface_mesh.hpp"

#include "pfem/geometry/alpha_shape_mesh.hpp"
#include "pfem/geometry/constrained_delaunay.hpp"
#include "pfem/geometry/polygon.hpp"
#include "pfem/geometry/segment_grid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

namespace pfem {

void boundary_normals(const std::vector<Vec2>& x, const std::vector<std::array<int32_t, 2>>& edges,
                      std::vector<Vec2>& normals) {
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

}  // namespace

std::vector<InterfaceElement> build_contact_interface(const InterfaceInput& in,
                                                      InterfaceStats* stats) {
  InterfaceStats st;
  std::vector<InterfaceElement> out;
  const auto& X = *in.x;
  const auto& H = *in.h;
  const auto& E = *in.entity;
  const auto& pairs = *in.pairs;
  if (pairs.empty()) return out;

  // Pair lookup by (entity, entity) and the smallest shrink factor of each entity's pairs.
  int n_entities = 0;
  for (const auto& b : in.boundaries) n_entities = std::max(n_entities, b.entity + 1);
  for (const auto& p : pairs) n_entities = std::max({n_entities, p.a_index + 1, p.b_index + 1});
  std::vector<int32_t> pair_of(std::size_t(n_entities) * n_entities, -1);
  std::vector<double> shrink(n_entities, 0.5);
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const int a = pairs[k].a_index, b = pairs[k].b_index;
    pair_of[a * n_entities + b] = pair_of[b * n_entities + a] = static_cast<int32_t>(k);
    shrink[a] = std::min(shrink[a], pairs[k].shrink_factor);
    shrink[b] = std::min(shrink[b], pairs[k].shrink_factor);
  }

  // Local numbering of every boundary node taking part in some pair.
  std::vector<int32_t> global;
  std::unordered_map<int32_t, int32_t> local;
  std::vector<std::array<int32_t, 2>> segments;
  std::unordered_map<uint64_t, int32_t> edge_owner;  // oriented edge -> entity
  std::vector<std::array<int32_t, 2>> all_edges;
  std::vector<int32_t> edge_entity;                  // owner of all_edges[k]
  for (const auto& b : in.boundaries) {
    bool involved = false;
    for (const auto& p : pairs) involved |= p.a_index == b.entity || p.b_index == b.entity;
    if (!involved) continue;
    for (const auto& e : b.edges) {
      for (int32_t g : e)
        if (local.emplace(g, static_cast<int32_t>(global.size())).second) global.push_back(g);
      segments.push_back({local[e[0]], local[e[1]]});
      edge_owner.emplace(edge_key(e[0], e[1]), b.entity);
      all_edges.push_back(e);
      edge_entity.push_back(b.entity);
    }
  }
  // Adjacency along the boundaries (for self-contact: p must not be a neighbour of q1 or q2).
  std::unordered_map<int32_t, std::array<int32_t, 4>> neighbours;
  auto add_neighbour = [&](int32_t a, int32_t b) {
    auto& nb = neighbours.try_emplace(a, std::array<int32_t, 4>{-1, -1, -1, -1}).first->second;
    for (int32_t& s : nb)
      if (s < 0 || s == b) {
        s = b;
        return;
      }
  };
  for (const auto& e : all_edges) add_neighbour(e[0], e[1]), add_neighbour(e[1], e[0]);
  auto adjacent = [&](int32_t a, int32_t b) {
    auto it = neighbours.find(a);
    if (it == neighbours.end()) return false;
    return std::find(it->second.begin(), it->second.end(), b) != it->second.end();
  };

  // Shrink each boundary inward by f*h along its normal (only for building the mesh, §3.4.2).
  std::vector<Vec2> normal(X.size(), Vec2::Zero());
  boundary_normals(X, all_edges, normal);
  std::vector<Vec2> pts(global.size());
  for (std::size_t k = 0; k < global.size(); ++k) {
    const int32_t g = global[k];
    pts[k] = X[g] - shrink[E[g]] * H[g] * normal[g];
  }
  std::vector<SegmentCrossing> crossings;
  std::vector<Triangle> tris;
  if (global.size() >= 3) tris = constrained_delaunay(pts, segments, &crossings);

  // Oriented boundary neighbours of every node (incoming and outgoing edge).
  std::unordered_map<int32_t, std::array<int32_t, 2>> prev_next;
  std::unordered_map<int32_t, std::vector<int32_t>> incident;  // boundary edges at each node
  for (std::size_t k = 0; k < all_edges.size(); ++k) {
    const auto& e = all_edges[k];
    prev_next.try_emplace(e[0], std::array<int32_t, 2>{-1, -1}).first->second[1] = e[1];
    prev_next.try_emplace(e[1], std::array<int32_t, 2>{-1, -1}).first->second[0] = e[0];
    incident[e[0]].push_back(int32_t(k));
    incident[e[1]].push_back(int32_t(k));
  }
  // Mean boundary spacing of each entity and a grid of all boundary segments, for the inside
  // test (probe) of both passes.
  std::vector<double> h_sum(n_entities, 0.0), h_count(n_entities, 0.0);
  for (int32_t g : global) h_sum[E[g]] += H[g], h_count[E[g]] += 1;
  double cell = 0;  // the mean boundary spacing
  for (int e = 0; e < n_entities; ++e) {
    cell += h_sum[e];
    if (h_count[e] > 0) h_sum[e] /= h_count[e];
  }
  cell /= std::max<double>(double(global.size()), 1.0);
  SegmentGrid grid(X, all_edges, cell);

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
  auto unit_normal = [&](int32_t k) {
    const Vec2 d = (X[all_edges[k][1]] - X[all_edges[k][0]]).normalized();
    return Vec2(d.y(), -d.x());
  };
  auto probe = [&](const Vec2& x, int32_t ent, double r) {
    Probe pr;
    pr.distance = r;
    grid.near(x, r, [&](int32_t k) {
      if (edge_entity[k] != ent) return;
      const Vec2 a = X[all_edges[k][0]], b = X[all_edges[k][1]];
      if (!((b - a).squaredNorm() > 0)) return;
      const SegmentProjection q = project_on_segment(x, a, b);
      if (q.distance > pr.distance || (q.distance == pr.distance && pr.edge >= 0)) return;
      pr.edge = k, pr.distance = q.distance, pr.s = q.t, pr.at = q.at;
    });
    if (pr.edge < 0) return pr;
    const auto& e = all_edges[pr.edge];
    if (pr.s > 0 && pr.s < 1) {
      pr.side = (x - X[e[0]]).dot(unit_normal(pr.edge));
      return pr;
    }
    pr.vertex = pr.s <= 0 ? e[0] : e[1];
    const Vec2 dx = x - X[pr.vertex];
    if (!(dx.squaredNorm() > 0)) return pr;  // on the vertex: side 0
    const double ax = std::atan2(dx.y(), dx.x());
    double cw = 1e300, ccw = 1e300;
    for (int32_t k : incident.at(pr.vertex)) {
      if (edge_entity[k] != ent) continue;
      const int32_t other = all_edges[k][0] == pr.vertex ? all_edges[k][1] : all_edges[k][0];
      const Vec2 dk = X[other] - X[pr.vertex];
      const double ak = std::atan2(dk.y(), dk.x());
      const double to_x = std::fmod(ax - ak + 4 * M_PI, 2 * M_PI);  // anticlockwise from k to x
      const double from_x = std::fmod(ak - ax + 4 * M_PI, 2 * M_PI);
      if (to_x < cw) cw = to_x, pr.sector[0] = k;
      if (from_x < ccw) ccw = from_x, pr.sector[1] = k;
    }
    bool material = pr.sector[0] >= 0 && all_edges[pr.sector[0]][0] == pr.vertex;
    if (pr.sector[0] == pr.sector[1]) {
      // The end of an open tool: beyond it the tool counts as continued along its end segment
      // over the projection margin (App. II.B), so x is inside when behind that line there.
      const int32_t k = pr.sector[0];
      const Vec2 a = X[all_edges[k][0]], d = X[all_edges[k][1]] - a;
      const double s = (x - a).dot(d) / d.squaredNorm();
      material = s >= -in.projection_margin && s <= 1 + in.projection_margin &&
                 (x - a).dot(unit_normal(k)) < 0;
    }
    pr.side = material ? -pr.distance : pr.distance;
    return pr;
  };

  std::unordered_map<uint64_t, char> made;  // (apex, base start) of the elements made so far
  // Makes the element (apex p, base q1->q2) if its projection falls on the (extended) base.
  auto make = [&](int32_t p, int32_t q1, int32_t q2, int32_t pair, bool redirected) {
    InterfaceElement el;
    el.p = p, el.q1 = q1, el.q2 = q2, el.pair = pair;
    const Vec2 d = X[q2] - X[q1];
    el.hc = d.norm();
    if (!(el.hc > 0)) return false;
    el.tangent = d / el.hc;
    el.normal = Vec2(el.tangent.y(), -el.tangent.x());
    el.xi = (X[p] - X[q1]).dot(el.tangent) / el.hc;
    if (el.xi < -in.projection_margin || el.xi > 1 + in.projection_margin) return false;
    // A redirected link must join two facing surfaces (opposed normals) across a small gap.
    if (redirected && (normal[p].dot(el.normal) > -0.5 ||
                       std::abs((X[p] - X[q1]).dot(el.normal)) > 0.5 * H[p]))
      return false;
    const double gap0 = (X[p] - X[q1]).dot(el.normal) - pairs[pair].reference_gap;
    // Over the extension of the base (App. II.B) the line of q1 q2 no longer bounds the partner:
    // an apex behind that line next to a convex corner of the partner (a particle touching a
    // wall below a slanted free surface that ends at the wall) is outside it, and the line gap,
    // up to margin x h_c x tan(corner angle) deep, would fire a penalty force that nothing
    // resisted at t_n. Such a "penetration" is checked against the partner's outline; if the
    // apex is outside, the element is not made: the partner's segment that the apex faces
    // serves it (here or in the node-to-segment pass).
    //
    // An apex that is inside has its true depth (the distance to the partner's outline,
    // which the probe finds within the distance to the base's end): the line gap can be far
    // deeper (a wall node level with a particle pressed 1e-5 into the wall lies 1e-3 behind the
    // line of a slanted edge that ends at that particle, traced in the full industrial part),
    // and the penalty would push with that. The element keeps the true depth.
    double gap_limit = -std::numeric_limits<double>::infinity();
    if ((el.xi < 0 || el.xi > 1) && gap0 < 0 && E[p] != E[q1]) {
      const Vec2& end = el.xi < 0 ? X[q1] : X[q2];
      const Probe pr = probe(X[p], E[q1], 1.001 * (X[p] - end).norm() + 1e-12);
      if (pr.edge >= 0 && pr.side >= pairs[pair].reference_gap) {
        ++st.rejected_outside;
        return false;
      }
      if (pr.edge >= 0) gap_limit = pr.side - pairs[pair].reference_gap;
    }
    if (!made.emplace(edge_key(p, q1), 1).second) return true;  // already there
    if (gap0 < gap_limit) ++st.capped_extended;
    el.gap0 = std::max(gap0, gap_limit);
    // Axisymmetric: revolve at the mean radius of q1, q2 and the projection of p. For an apex
    // above a base end (xi = 0 or 1) this is r_p +- h_c/3, which makes the element force
    // pi h_c sigma (r_p +- h_c/3) the consistent integral of N_p 2 pi r over that half of the
    // apex's contact area: the axisymmetric patch test is exact, including the node on the axis
    // (r_p = 0, which the projection radius alone would give no weight).
    const double r_proj = (X[q1] + el.xi * d).x();
    const double r_mean = (X[q1].x() + X[q2].x() + r_proj) / 3.0;
    el.weight = 0.5 * el.hc * el.hc *
                (in.analysis == AnalysisType::Axisymmetric ? 2 * M_PI * r_mean : in.thickness);
    out.push_back(el);
    return true;
  };

  for (const Triangle& t : tris) {
    // A gap triangle holds a boundary edge reversed: the owner's material is on the other side.
    for (int k = 0; k < 3; ++k) {
      const int32_t u = global[t[k]], v = global[t[(k + 1) % 3]], w = global[t[(k + 2) % 3]];
      auto owner = edge_owner.find(edge_key(v, u));
      if (owner == edge_owner.end()) continue;
      const int32_t base_entity = owner->second, apex_entity = E[w];
      const int32_t pair = pair_of[base_entity * n_entities + apex_entity];
      ++st.gap_triangles;
      if (pair < 0) {
        ++st.rejected_pair;
        continue;
      }
      if (base_entity == apex_entity && (adjacent(w, u) || adjacent(w, v))) continue;
      const Vec2 &a = pts[t[0]], &b = pts[t[1]], &c = pts[t[2]];
      const double h_mean = (H[u] + H[v] + H[w]) / 3.0;
      if (circumradius(a, b, c) > pairs[pair].reach_alpha * h_mean) {
        ++st.rejected_reach;
        continue;
      }
      if (make(w, v, u, pair, false)) continue;
      // App. II.B: the apex projects outside the base (a coarse node facing a fine segment far
      // from it). Rather than leave the base's nodes unsupported, link each of them to the
      // segment next to w on w's boundary that it faces.
      bool linked = false;
      auto it = prev_next.find(w);
      if (it != prev_next.end())
        for (int32_t c_node : {u, v}) {
          const auto& pn = it->second;
          if (pn[0] >= 0) linked |= make(c_node, pn[0], w, pair, true);
          if (pn[1] >= 0) linked |= make(c_node, w, pn[1], pair, true);
        }
      if (!linked) ++st.rejected_projection;
    }
  }

  // ---- Second pass: node-to-segment elements where the gap triangulation cannot serve. -------
  // Partners of each entity (self-contact is left to the gap triangulation).
  std::vector<std::vector<std::pair<int32_t, int32_t>>> partners(n_entities);  // (pair, entity)
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const int a = pairs[k].a_index, b = pairs[k].b_index;
    if (a == b) continue;
    partners[a].emplace_back(int32_t(k), b);
    partners[b].emplace_back(int32_t(k), a);
  }
  // A node is "served" in a pair by an element of that pair that moves it: as the apex, or as a
  // base node with a weight (1 - xi or xi) of at least 1/4; "held" when such an element is also
  // closed at t_n (gap0 <= 0).
  std::unordered_map<uint64_t, char> served;  // (node, pair) -> 1 served, 2 held
  auto mark_served = [&](const InterfaceElement& el) {
    const char v = el.gap0 <= 0 ? 2 : 1;
    auto mark = [&](int32_t n) {
      char& c = served[edge_key(n, el.pair)];
      c = std::max(c, v);
    };
    mark(el.p);
    if (1 - el.xi >= 0.25) mark(el.q1);
    if (el.xi >= 0.25) mark(el.q2);
  };
  for (const InterfaceElement& el : out) mark_served(el);
  auto service = [&](int32_t node, int32_t pair) {
    auto it = served.find(edge_key(node, pair));
    return it == served.end() ? 0 : int(it->second);
  };

  // Base segments for a node-to-segment element: the nearest segment, or the two segments that
  // bound the sector of x at the nearest vertex.
  auto bases = [&](const Probe& pr) {
    return pr.vertex >= 0 ? pr.sector : std::array<int32_t, 2>{pr.edge, -1};
  };
  // Node-to-segment element: apex p against base k. The contact point is the nearest point of
  // the segment (xi clamped to [0, 1]). Weight: the virtual-element volume h_c * A of a node of
  // tributary area A = s t (plane strain) or s 2 pi max(r_p, s/6) (axisymmetric, the consistent
  // ring share of a node, pi s^2 / 3 on the axis) with s = h_p limited to [h_c / 2, 2 h_c]. Then
  // the force on p is sigma_N A = K_N (gap / h_c) A: the pressure-gap relation of the gap
  // elements, on the node's own share of the surface, and a contact spring K_N A / h_c within a
  // factor of two of a node of the gap mesh (the spacing of a particle in no triangle can be far
  // from its size).
  auto make_node_to_segment = [&](int32_t p, int32_t k, int32_t pair) {
    const int32_t q1 = all_edges[k][0], q2 = all_edges[k][1];
    if (p == q1 || p == q2) return false;
    if (made.count(edge_key(p, q1))) return false;
    InterfaceElement el;
    el.p = p, el.q1 = q1, el.q2 = q2, el.pair = pair;
    el.node_to_segment = true;
    const Vec2 d = X[q2] - X[q1];
    el.hc = d.norm();
    if (!(el.hc > 0)) return false;
    el.tangent = d / el.hc;
    el.normal = Vec2(el.tangent.y(), -el.tangent.x());
    el.xi = std::clamp((X[p] - X[q1]).dot(el.tangent) / el.hc, 0.0, 1.0);
    el.gap0 = (X[p] - X[q1]).dot(el.normal) - pairs[pair].reference_gap;
    // An isolated particle has no spacing of its own (all its Delaunay edges are outliers, h =
    // 0): it takes the base length.
    const double s = H[p] > 0 ? std::clamp(H[p], 0.5 * el.hc, 2 * el.hc) : el.hc;
    const double area = s * (in.analysis == AnalysisType::Axisymmetric
                                 ? 2 * M_PI * std::max(X[p].x(), s / 6)
                                 : in.thickness);
    el.weight = el.hc * area;
    made.emplace(edge_key(p, q1), 1);
    out.push_back(el);
    mark_served(el);
    return true;
  };

  // Candidates: boundary nodes (of bodies and tools), interior body particles within one h of
  // their body's outline, free particles (dynamic runs).
  std::vector<uint8_t> involved(n_entities, 0);
  for (int e = 0; e < n_entities; ++e) involved[e] = !partners[e].empty();
  for (std::size_t ip = 0; ip < X.size(); ++ip) {
    const int32_t p = int32_t(ip);
    const int32_t ent = E[p];
    if (ent < 0 || ent >= n_entities || !involved[ent]) continue;
    if (in.skip && (*in.skip)[ip]) continue;
    const bool boundary = local.count(p) > 0;
    const bool free = !boundary && in.free && (*in.free)[p];
    if (!free && !(H[p] > 0)) continue;
    if (free && !in.free_particle_contact) continue;
    int near_outline = boundary ? 1 : -1;  // interior: checked when first needed
    for (const auto& [pair, partner] : partners[ent]) {
      const ContactPairConfig& pc = pairs[pair];
      // Search radius: the reach for a free particle; one h (depth of a penetrated node, and
      // distance of an approaching one) otherwise.
      const double radius = free ? pc.reach_alpha * std::max(H[p], h_sum[partner]) : H[p];
      const Probe pr = probe(X[p], partner, radius);
      if (pr.edge < 0) continue;
      // Penetrated: more than 1 % of h inside (a free particle: at all), unless already held;
      // a shallower penetration is the penalty compliance of a contact the gap elements carry,
      // or noise where two corners touch. Outside: free particles within reach; boundary nodes
      // that no element serves, within one h and facing the partner (the partner's nearest point
      // within 60 degrees of their outward normal: not across their own body, nor along their
      // own face); interior nodes within h/2 (a node of a flat sliver along the partner).
      const bool inside = pr.side < pc.reference_gap - (free ? 0.0 : kPenetrationDepth * H[p]);
      const int have = service(p, pair);
      if (inside ? have == 2
                 : !(free ||
                     (boundary && have == 0 && pr.side >= pc.reference_gap &&
                      normal[p].dot(pr.at - X[p]) > 0.5 * pr.distance) ||
                     (!boundary && pr.distance <= 0.5 * H[p])))
        continue;
      if (!free && near_outline < 0) {
        const Probe own = probe(X[p], ent, H[p]);
        near_outline = own.edge >= 0 ? 1 : 0;
      }
      if (!free && !near_outline) continue;
      // Bases. Inside: the segment(s) p is behind (closed); at a vertex both faces of a reflex
      // corner (normals more than ~25 degrees apart), else the one p is deeper behind. Outside:
      // one segment that p faces across an open gap and projects on (extended base), the
      // nearest line; never one whose line p is behind.
      std::array<int32_t, 2> chosen{-1, -1};
      std::array<double, 2> gap_of{0, 0};
      int n_chosen = 0;
      for (int32_t k : bases(pr)) {
        if (k < 0 || edge_entity[k] != partner) continue;
        const auto& e = all_edges[k];
        const Vec2 d = X[e[1]] - X[e[0]];
        const double gap = (X[p] - X[e[0]]).dot(unit_normal(k)) - pc.reference_gap;
        const double xi = (X[p] - X[e[0]]).dot(d) / d.squaredNorm();
        if (inside ? gap >= 0
                   : gap < 0 || xi < -in.projection_margin || xi > 1 + in.projection_margin)
          continue;
        chosen[n_chosen] = k, gap_of[n_chosen] = gap, ++n_chosen;
      }
      if (n_chosen == 2) {
        const bool reflex = inside && unit_normal(chosen[0]).dot(unit_normal(chosen[1])) < 0.9;
        if (!reflex) {
          // One face: the smaller gap (inside the deeper, outside the nearer line).
          if (gap_of[1] < gap_of[0]) chosen[0] = chosen[1];
          chosen[1] = -1, n_chosen = 1;
        }
      }
      bool any = false;
      for (int c = 0; c < n_chosen; ++c) any |= make_node_to_segment(p, chosen[c], pair);
      if (any) ++(free ? st.free_elements : inside ? st.penetrated : st.approaching);
    }
  }

  // Crossings of the shrunk boundaries of a declared pair (or of a self-contact body with
  // itself): an overlap that no element resists when a node of the crossing is more than 1 % of
  // h inside the partner and no closed element of the pair holds it (deeper than its h, or a
  // depth the gap mesh missed), and every self-contact crossing. Otherwise held: the penetrated
  // nodes are pushed out, or none is deeper than the penalty compliance (a crossing of the
  // shrunk boundaries only, from the nodal normals at a sharp or new corner).
  for (const SegmentCrossing& c : crossings) {
    int32_t pair = -1;
    for (std::size_t i = 0; i < c.ends.size() && pair < 0; ++i)
      for (std::size_t j = i + 1; j < c.ends.size() && pair < 0; ++j) {
        const int32_t ea = E[global[c.ends[i]]], eb = E[global[c.ends[j]]];
        pair = pair_of[std::size_t(ea) * n_entities + eb];
      }
    if (pair < 0) continue;
    const int32_t a = pairs[pair].a_index, b = pairs[pair].b_index;
    bool loose = a == b;
    for (std::size_t i = 0; i < c.ends.size() && !loose; ++i) {
      const int32_t n = global[c.ends[i]];
      if (E[n] != a && E[n] != b) continue;
      // The crossing is on the partner's (shrunk) boundary: search that far, plus one h.
      const Probe pr = probe(X[n], E[n] == a ? b : a, (X[n] - c.at).norm() + H[n]);
      const bool deep =
          pr.edge >= 0 && pr.side < pairs[pair].reference_gap - kPenetrationDepth * H[n];
      loose = deep && service(n, pair) < 2;
    }
    (loose ? st.overlaps : st.held_overlaps).push_back({c.at, pair});
  }
  st.elements = out.size();
  if (stats) *stats = st;
  return out;
}

}  // namespace pfem
