#include "pfem/contact/interface_mesh.hpp"

#include "pfem/geometry/alpha_shape_mesh.hpp"
#include "pfem/geometry/constrained_delaunay.hpp"

#include <algorithm>
#include <cmath>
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
  std::vector<int32_t> local_of;
  std::vector<int32_t> global;
  std::unordered_map<int32_t, int32_t> local;
  std::vector<std::array<int32_t, 2>> segments;
  std::unordered_map<uint64_t, int32_t> edge_owner;  // oriented edge -> entity
  std::vector<std::array<int32_t, 2>> all_edges;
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
    }
  }
  if (global.size() < 3) return out;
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
  const std::vector<Triangle> tris = constrained_delaunay(pts, segments, &crossings);
  for (const SegmentCrossing& c : crossings) {
    // The entities of the crossing constraint pieces; a crossing of two declared partners (or of
    // a self-contact body with itself) is an overlap.
    int32_t pair = -1;
    for (std::size_t i = 0; i < c.ends.size() && pair < 0; ++i)
      for (std::size_t j = i + 1; j < c.ends.size() && pair < 0; ++j) {
        const int32_t ea = E[global[c.ends[i]]], eb = E[global[c.ends[j]]];
        pair = pair_of[std::size_t(ea) * n_entities + eb];
      }
    if (pair >= 0) st.overlaps.push_back({c.at, pair});
  }

  // Oriented boundary neighbours of every node (incoming and outgoing edge).
  std::unordered_map<int32_t, std::array<int32_t, 2>> prev_next;
  for (const auto& e : all_edges) {
    prev_next.try_emplace(e[0], std::array<int32_t, 2>{-1, -1}).first->second[1] = e[1];
    prev_next.try_emplace(e[1], std::array<int32_t, 2>{-1, -1}).first->second[0] = e[0];
  }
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
    if (!made.emplace(edge_key(p, q1), 1).second) return true;  // already there
    el.gap0 = (X[p] - X[q1]).dot(el.normal) - pairs[pair].reference_gap;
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
  st.elements = out.size();
  if (stats) *stats = st;
  return out;
}

}  // namespace pfem
