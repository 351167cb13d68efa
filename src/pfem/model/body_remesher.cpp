#include "pfem/model/body_remesher.hpp"

#include "pfem/geometry/polygon.hpp"
#include "pfem/geometry/wall_overlap.hpp"

#include <algorithm>
#include <unordered_map>

namespace pfem {

void BodyRemesher::remesh(Model& model, ParticleMerging& merging,
                          std::vector<Triangle>& triangles, std::vector<int32_t>& triangle_body) {
  Particles& P = model.particles;
  triangles.clear();
  triangle_body.clear();
  const bool keep_connectivity = ever_built_ && settings_.every == 0;
  std::vector<int32_t> ids;
  std::vector<Vec2> pts;
  for (std::size_t b = 0; b < model.bodies.size(); ++b) {
    Body& body = model.bodies[b];
    const BodyMesh mesh = mesh_body(model, merging, b, ids, pts, keep_connectivity);
    store_body_mesh(mesh, ids, body, P);
    for (const Triangle& t : body.triangles) {
      triangles.push_back(t);
      triangle_body.push_back(static_cast<int32_t>(b));
    }
    merging.hide_followers(body, P);
  }
  if (initial_h_.empty() && (settings_.merge_distance > 0 || settings_.tool_overlap_depth > 0))
    initial_h_ = P.h;
  ever_built_ = true;
}

BodyMesh BodyRemesher::mesh_body(Model& model, ParticleMerging& merging, std::size_t b,
                                 std::vector<int32_t>& ids, std::vector<Vec2>& pts,
                                 bool keep_connectivity) {
  const Particles& P = model.particles;
  const Body& body = model.bodies[b];
  AlphaShapeParams params;
  params.alpha = settings_.alpha;
  // Merged particles are not meshed (they follow their partner).
  const bool merging_now = settings_.merge_distance > 0 && ever_built_ && !keep_connectivity &&
                           !has_self_contact(model, b);
  // Pairs joined in the last mesh first; then pairs the new mesh joins (they may have come
  // together within the step), remeshing without them (a few rounds at most).
  if (merging_now) merging.merge_crowded(model, body.triangles, settings_.merge_distance, initial_h_);
  auto gather = [&] {  // the particles to triangulate and their positions
    ids.clear();
    for (int32_t i : body.particles)
      if (!merging.is_merged(i)) ids.push_back(i);
    pts.resize(ids.size());
    for (std::size_t k = 0; k < ids.size(); ++k) pts[k] = P.x[ids[k]];
  };
  gather();
  BodyMesh mesh;
  for (int round = 0; merging_now && round < 4; ++round) {
    mesh = build_alpha_shape_mesh(pts, params);
    std::vector<Triangle> global(mesh.triangles.size());
    for (std::size_t e = 0; e < global.size(); ++e)
      for (int a = 0; a < 3; ++a) global[e][a] = ids[mesh.triangles[e][a]];
    if (merging.merge_crowded(model, global, settings_.merge_distance, initial_h_) == 0) break;
    gather();
    mesh = BodyMesh{};
  }
  if (!keep_connectivity && mesh.triangles.empty()) mesh = build_alpha_shape_mesh(pts, params);
  // A body in self-contact keeps its previous connectivity when the new alpha shape would weld
  // two parts of its boundary together (see would_weld_self_contact).
  const bool keep_old = keep_connectivity || (ever_built_ && has_self_contact(model, b) &&
                                              would_weld_self_contact(model, body, pts, mesh));
  if (!keep_old) {
    if (ever_built_) drop_triangles_covering_tools(model, b, ids, pts, mesh);
    return mesh;
  }
  // Keep the previous connectivity (remeshing disabled, or a self-contact weld avoided); only
  // boundary data is refreshed.
  mesh = BodyMesh{};
  std::vector<int32_t> local(P.size(), -1);
  for (std::size_t k = 0; k < ids.size(); ++k) local[ids[k]] = static_cast<int32_t>(k);
  for (const Triangle& t : body.triangles)
    mesh.triangles.push_back({local[t[0]], local[t[1]], local[t[2]]});
  mesh.nodal_h.resize(ids.size());
  for (std::size_t k = 0; k < ids.size(); ++k) mesh.nodal_h[k] = P.h[ids[k]];
  extract_boundary(pts, mesh);
  return mesh;
}

void BodyRemesher::store_body_mesh(const BodyMesh& mesh, const std::vector<int32_t>& ids,
                                   Body& body, Particles& P) {
  // Canonical order (each triangle starting at its smallest particle id, orientation kept, then
  // sorted): CGAL returns an unchanged triangulation in a different order, and a fixed order
  // lets an unchanged mesh keep its stiffness pattern (docs/performance.md).
  body.triangles.clear();
  for (const Triangle& t : mesh.triangles) {
    Triangle g{ids[t[0]], ids[t[1]], ids[t[2]]};
    std::rotate(g.begin(), std::min_element(g.begin(), g.end()), g.end());
    body.triangles.push_back(g);
  }
  std::sort(body.triangles.begin(), body.triangles.end());
  body.boundary_edges.clear();
  for (const auto& e : mesh.boundary_edges) body.boundary_edges.push_back({ids[e[0]], ids[e[1]]});
  body.boundary_loops.clear();
  for (const auto& loop : mesh.boundary_loops) {
    body.boundary_loops.emplace_back();
    for (int32_t k : loop) body.boundary_loops.back().push_back(ids[k]);
  }
  body.n_components = mesh.n_components;
  for (std::size_t k = 0; k < ids.size(); ++k) {
    const int32_t i = ids[k];
    P.h[i] = mesh.nodal_h[k];
    P.on_boundary[i] = mesh.on_boundary[k];
    P.is_free[i] = mesh.is_free[k];
    P.normal[i] = mesh.normals[k];
  }
}

void BodyRemesher::drop_triangles_covering_tools(const Model& model, std::size_t b,
                                                 const std::vector<int32_t>& ids,
                                                 const std::vector<Vec2>& pts, BodyMesh& mesh) {
  const double depth = settings_.tool_overlap_depth;
  if (!(depth > 0) || mesh.triangles.empty() || initial_h_.empty()) return;
  std::vector<std::array<int32_t, 2>> walls;  // boundary edges of the paired tools
  for (const Tool& t : model.tools) {
    bool paired = false;
    for (const ContactPairConfig& c : model.contacts)
      paired |= (c.a_index == int(b) && c.b_index == t.entity) ||
                (c.b_index == int(b) && c.a_index == t.entity);
    if (paired) walls.insert(walls.end(), t.edges.begin(), t.edges.end());
  }
  if (walls.empty()) return;
  // The depth is measured against the particles' spacing in the first mesh: where particles
  // crowd (a tool corner under a punch), their current h shrinks by orders of magnitude, and
  // the penalty's penetration would already count as a tool inside the body.
  std::vector<double> h0(ids.size());
  for (std::size_t k = 0; k < ids.size(); ++k) h0[k] = initial_h_[ids[k]];
  const std::vector<uint8_t> covers =
      triangles_covering_walls(pts, mesh.triangles, h0, model.particles.x, walls, depth);
  std::size_t kept = 0;
  for (std::size_t e = 0; e < mesh.triangles.size(); ++e)
    if (!covers[e]) mesh.triangles[kept++] = mesh.triangles[e];
  if (kept == mesh.triangles.size()) return;
  tool_covering_ += mesh.triangles.size() - kept;
  mesh.triangles.resize(kept);
  extract_boundary(pts, mesh);
}

bool BodyRemesher::has_self_contact(const Model& model, std::size_t body) const {
  for (const ContactPairConfig& c : model.contacts)
    if (c.a_index == int(body) && c.b_index == int(body)) return true;
  return false;
}

bool BodyRemesher::would_weld_self_contact(const Model& model, const Body& body,
                                           const std::vector<Vec2>& pts,
                                           const BodyMesh& mesh) const {
  // A body in self-contact must not be welded across its own gaps by the alpha shape: when two
  // parts of its boundary come within ~alpha h, new triangles fill the gap before (or while) the
  // interface elements act. Such a triangle joins nodes that were far apart in the previous
  // mesh, whereas a remeshing that flips diagonals or follows the flow joins nodes at most two
  // edges apart and stays inside the previous mesh. A new triangle welds when one of its edges
  // joins nodes more than two old edges apart (topological, so it also holds when the two sides
  // touch or overlap slightly under the penalty), or when its three nodes were on the boundary
  // and its centroid is outside the previous mesh (at the current positions). Dropping only the
  // welding triangles is not enough: near the weld the Delaunay triangulation of the merged cloud
  // also replaces triangles inside each part. So when any weld is found the caller keeps the
  // previous connectivity for this increment and contact is left to the interface elements
  // (monograph §3.4.2). Limitation: a strongly shearing flow can make a legitimate triangle join
  // nodes three edges apart; the body then keeps its mesh until the flow relaxes or elements
  // distort.
  const Particles& P = model.particles;
  const auto& ids = body.particles;
  std::unordered_map<int32_t, int32_t> local;
  local.reserve(ids.size());
  for (std::size_t k = 0; k < ids.size(); ++k) local.emplace(ids[k], int32_t(k));
  std::vector<std::vector<int32_t>> adj(ids.size());
  for (const Triangle& t : body.triangles)
    for (int a = 0; a < 3; ++a) {
      const int32_t u = local.at(t[a]), v = local.at(t[(a + 1) % 3]);
      adj[u].push_back(v);
      adj[v].push_back(u);
    }
  auto within_two = [&](int32_t u, int32_t v) {
    for (int32_t w : adj[u]) {
      if (w == v) return true;
      for (int32_t z : adj[w])
        if (z == v) return true;
    }
    return false;
  };
  auto inside_old_mesh = [&](const Vec2& c) {
    for (const Triangle& t : body.triangles)
      if (point_in_triangle(c, P.x[t[0]], P.x[t[1]], P.x[t[2]])) return true;
    return false;
  };
  auto sorted = [](Triangle t) {
    std::sort(t.begin(), t.end());
    return t;
  };
  std::vector<Triangle> old_set;
  old_set.reserve(body.triangles.size());
  for (const Triangle& t : body.triangles)
    old_set.push_back(sorted({local.at(t[0]), local.at(t[1]), local.at(t[2])}));
  std::sort(old_set.begin(), old_set.end());
  for (const Triangle& t : mesh.triangles) {
    if (std::binary_search(old_set.begin(), old_set.end(), sorted(t))) continue;  // unchanged
    bool weld = false;
    for (int a = 0; a < 3 && !weld; ++a) weld = !within_two(t[a], t[(a + 1) % 3]);
    if (!weld && P.on_boundary[ids[t[0]]] && P.on_boundary[ids[t[1]]] && P.on_boundary[ids[t[2]]])
      weld = !inside_old_mesh((pts[t[0]] + pts[t[1]] + pts[t[2]]) / 3.0);
    if (weld) return true;
  }
  return false;
}

}  // namespace pfem
