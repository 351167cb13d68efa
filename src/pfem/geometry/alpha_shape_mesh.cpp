// Delaunay triangulation of a particle cloud (CGAL) followed by an alpha-shape filter that
// recovers the body boundary. Everything after the CGAL insertion is a handful of linear passes
// over CGAL's faces and flat arrays, so the pipeline costs little more than the insertion.
#include "pfem/geometry/alpha_shape_mesh.hpp"

#include "pfem/geometry/polygon.hpp"

#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_data_structure_2.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace pfem {
namespace {

// ---- CGAL types (the only CGAL types of the project) ---------------------------------------
// Vertex info = local particle index (build_alpha_shape_mesh later reuses it for the vertex
// rank); face info = dense index of a finite face (-1: infinite).
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using VertexBase = CGAL::Triangulation_vertex_base_with_info_2<int32_t, Kernel>;
using FaceBase = CGAL::Triangulation_face_base_with_info_2<int32_t, Kernel>;
using Tds = CGAL::Triangulation_data_structure_2<VertexBase, FaceBase>;
using Delaunay = CGAL::Delaunay_triangulation_2<Kernel, Tds>;
using CgalPoint = Kernel::Point_2;

// Neighbour of each triangle across its edge e = (t[e], t[(e+1)%3]); -1 if there is none.
using TriangleNeighbors = std::vector<std::array<int32_t, 3>>;

// Insert the cloud with its local indices. The range insert of (point, info) pairs spatially
// sorts the points first, which is what makes the insertion fast.
void insert_cloud(const std::vector<Vec2>& points, Delaunay& dt) {
  std::vector<std::pair<CgalPoint, int32_t>> input;
  input.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i)
    input.emplace_back(CgalPoint(points[i].x(), points[i].y()), static_cast<int32_t>(i));
  dt.insert(input.begin(), input.end());
}

// Local spacing for a 1D (collinear) triangulation: there are edges but no faces. Rare, so the
// generic CGAL edge iterator is good enough here.
void nodal_h_from_cgal_edges(const std::vector<Vec2>& points, const Delaunay& dt,
                             std::vector<double>& nodal_h) {
  std::vector<std::array<int32_t, 2>> edges;
  for (auto e = dt.finite_edges_begin(); e != dt.finite_edges_end(); ++e) {
    const int32_t a = e->first->vertex(Delaunay::cw(e->second))->info();
    const int32_t b = e->first->vertex(Delaunay::ccw(e->second))->info();
    edges.push_back({a, b});
  }
  std::vector<double> min_len(points.size(), std::numeric_limits<double>::infinity());
  std::vector<double> lengths(edges.size());
  for (std::size_t k = 0; k < edges.size(); ++k) {
    const auto [a, b] = edges[k];
    lengths[k] = (points[a] - points[b]).norm();
    min_len[a] = std::min(min_len[a], lengths[k]);
    min_len[b] = std::min(min_len[b], lengths[k]);
  }
  std::vector<int32_t> count(points.size(), 0);
  for (std::size_t k = 0; k < edges.size(); ++k) {
    for (int32_t v : edges[k]) {
      if (lengths[k] <= 2.0 * min_len[v]) {
        nodal_h[v] += lengths[k];
        ++count[v];
      }
    }
  }
  for (std::size_t i = 0; i < points.size(); ++i)
    if (count[i] > 0) nodal_h[i] /= count[i];
}

// Neighbours of a triangle set found from the triangles alone: a vertex -> triangle incidence
// table (counting sort, linear), then for edge (a,b) of t we look for another triangle around a
// that also contains b. An edge shared by more than two triangles (invalid input) is not a
// boundary edge; it links to the first triangle found.
TriangleNeighbors neighbors_from_triangles(std::size_t n_points,
                                           const std::vector<Triangle>& triangles) {
  std::vector<int32_t> offset(n_points + 1, 0);
  for (const Triangle& t : triangles)
    for (int32_t v : t) {
      if (v < 0 || static_cast<std::size_t>(v) >= n_points)
        throw std::out_of_range("extract_boundary: triangle vertex index out of range");
      ++offset[v + 1];
    }
  for (std::size_t i = 0; i < n_points; ++i) offset[i + 1] += offset[i];
  std::vector<int32_t> incident(offset[n_points]);
  std::vector<int32_t> fill(offset.begin(), offset.end() - 1);
  for (std::size_t t = 0; t < triangles.size(); ++t)
    for (int32_t v : triangles[t]) incident[fill[v]++] = static_cast<int32_t>(t);

  TriangleNeighbors neighbors(triangles.size());
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    for (int e = 0; e < 3; ++e) {
      const int32_t a = triangles[t][e];
      const int32_t b = triangles[t][(e + 1) % 3];
      int32_t found = -1;
      for (int32_t k = offset[a]; k < offset[a + 1]; ++k) {
        const int32_t u = incident[k];
        if (u == static_cast<int32_t>(t)) continue;
        const Triangle& tu = triangles[u];
        if (tu[0] == b || tu[1] == b || tu[2] == b) {
          found = u;
          break;
        }
      }
      neighbors[t][e] = found;
    }
  }
  return neighbors;
}

// Chain oriented boundary edges into closed loops.
//
// Next-edge rule at a vertex with several unused outgoing edges (a non-manifold "pinch" vertex):
// take the one turning most to the LEFT of the incoming edge. With the body on the left this is
// the outgoing edge of the same fan of triangles as the incoming edge, so two triangles touching
// at a vertex give two separate loops. No local rule can make every loop simple (a "C" whose
// tips touch would come out as one loop through the pinch twice), so the walk also keeps the
// current path on a stack and splits off a loop whenever it returns to a vertex already on the
// path. Each emitted loop therefore visits each vertex once, and every edge is used once.
//
// All work arrays are sized by the number of boundary edges, not of particles: a boundary vertex
// is identified by its "slot", the first position of its outgoing edges in the source-sorted
// edge order.
std::vector<std::vector<int32_t>> chain_loops(const std::vector<Vec2>& points,
                                              const std::vector<std::array<int32_t, 2>>& edges) {
  std::vector<std::vector<int32_t>> loops;
  const int32_t n_edges = static_cast<int32_t>(edges.size());
  if (n_edges == 0) return loops;

  std::vector<int32_t> order(n_edges);
  for (int32_t k = 0; k < n_edges; ++k) order[k] = k;
  std::sort(order.begin(), order.end(),
            [&](int32_t x, int32_t y) { return edges[x][0] < edges[y][0]; });
  std::vector<int32_t> sorted_source(n_edges);
  for (int32_t k = 0; k < n_edges; ++k) sorted_source[k] = edges[order[k]][0];
  auto slot_of = [&](int32_t v) -> int32_t {
    const auto it = std::lower_bound(sorted_source.begin(), sorted_source.end(), v);
    return (it != sorted_source.end() && *it == v) ? static_cast<int32_t>(it - sorted_source.begin())
                                                    : -1;
  };

  std::vector<uint8_t> used(n_edges, 0);
  std::vector<int32_t> first_unused(n_edges);  // per slot: edges before it are all used
  for (int32_t k = 0; k < n_edges; ++k) first_unused[k] = k;
  std::vector<int32_t> position_on_path(n_edges, -1);  // per slot

  // Unused outgoing edge of v (slot `slot`) after arriving from came_from; -1 if none is left.
  auto pick_next = [&](int32_t v, int32_t slot, int32_t came_from) -> int32_t {
    if (slot < 0) return -1;
    int32_t k = first_unused[slot];
    while (k < n_edges && sorted_source[k] == v && used[order[k]]) ++k;
    first_unused[slot] = k;
    if (k == n_edges || sorted_source[k] != v) return -1;
    int32_t best = order[k];
    if (k + 1 == n_edges || sorted_source[k + 1] != v) return best;  // the usual, manifold case
    const Vec2 d_in = points[v] - points[came_from];
    auto left_turn = [&](int32_t e) {  // signed turn angle in (-pi, pi], + = left
      const Vec2 d_out = points[edges[e][1]] - points[v];
      return std::atan2(cross(d_in, d_out), d_in.dot(d_out));
    };
    double best_turn = left_turn(best);
    for (++k; k < n_edges && sorted_source[k] == v; ++k) {
      const int32_t e = order[k];
      if (used[e]) continue;
      const double turn = left_turn(e);
      if (turn > best_turn) {
        best = e;
        best_turn = turn;
      }
    }
    return best;
  };

  std::vector<int32_t> path, path_slot;
  for (int32_t start = 0; start < n_edges; ++start) {
    if (used[start]) continue;
    const int32_t s = edges[start][0];
    path.assign(1, s);
    path_slot.assign(1, slot_of(s));
    position_on_path[path_slot[0]] = 0;
    int32_t edge = start;
    while (edge >= 0) {
      used[edge] = 1;
      const int32_t from = edges[edge][0];
      const int32_t w = edges[edge][1];
      const int32_t w_slot = slot_of(w);
      const int32_t p = w_slot >= 0 ? position_on_path[w_slot] : -1;
      if (p >= 0) {
        // Closed a cycle: path[p..] is a simple loop. Keep w on the path to continue from it.
        loops.emplace_back(path.begin() + p, path.end());
        for (std::size_t k = p + 1; k < path.size(); ++k) position_on_path[path_slot[k]] = -1;
        path.resize(p + 1);
        path_slot.resize(p + 1);
      } else {
        if (w_slot >= 0) position_on_path[w_slot] = static_cast<int32_t>(path.size());
        path.push_back(w);
        path_slot.push_back(w_slot);
      }
      edge = pick_next(w, w_slot, from);
    }
    // With consistent input the walk can only stop back at its start (in-degree equals
    // out-degree everywhere). Invalid hand-made meshes may leave an open chain: keep it as a
    // loop rather than dropping edges.
    if (path.size() > 1) loops.emplace_back(path.begin(), path.end());
    for (int32_t slot : path_slot)
      if (slot >= 0) position_on_path[slot] = -1;
  }
  return loops;
}

// Last stage shared by both entry points, once mesh.triangles, mesh.boundary_edges, is_free and
// the components are known: boundary flags, nodal normals and loops.
void finish_boundary(const std::vector<Vec2>& points, BodyMesh& mesh) {
  const std::size_t n = points.size();
  // Outward normal of edge a->b (body on the left) is (dy, -dx)/L; weighting by L means simply
  // summing the unnormalised (dy, -dx).
  mesh.on_boundary.assign(n, 0);
  mesh.normals.assign(n, Vec2::Zero());
  for (const auto& [a, b] : mesh.boundary_edges) {
    mesh.on_boundary[a] = 1;
    mesh.on_boundary[b] = 1;
    const Vec2 d = points[b] - points[a];
    const Vec2 outward(d.y(), -d.x());
    mesh.normals[a] += outward;
    mesh.normals[b] += outward;
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!mesh.on_boundary[i]) continue;
    const double len = mesh.normals[i].norm();
    if (len > 0.0) mesh.normals[i] /= len;  // zero stays zero (e.g. a symmetric pinch)
  }

  mesh.boundary_loops = chain_loops(points, mesh.boundary_edges);
}

// Union-find over kept-triangle indices in which a root is always the smallest index of its
// set (parent[x] <= x), so one ascending pass turns parents into compact component ids.
int32_t find_root(std::vector<int32_t>& parent, int32_t x) {
  while (parent[x] != x) {
    parent[x] = parent[parent[x]];  // path halving keeps parent[x] <= x
    x = parent[x];
  }
  return x;
}

void unite(std::vector<int32_t>& parent, int32_t x, int32_t y) {
  x = find_root(parent, x);
  y = find_root(parent, y);
  if (x < y)
    parent[y] = x;
  else if (y < x)
    parent[x] = y;
}

// Replace parents by component ids 0..n_components-1 (numbered by their smallest triangle).
int32_t label_components(std::vector<int32_t>& parent) {
  int32_t n_components = 0;
  for (std::size_t k = 0; k < parent.size(); ++k) {
    const int32_t p = parent[k];
    // p < k was already relabelled with its component id; p == k is a new root.
    parent[k] = (p == static_cast<int32_t>(k)) ? n_components++ : parent[p];
  }
  return n_components;
}

}  // namespace

double circumradius(const Vec2& a, const Vec2& b, const Vec2& c) {
  const Vec2 ab = b - a;
  const Vec2 ac = c - a;
  const double twice_area = std::abs(cross(ab, ac));
  if (twice_area == 0.0) return std::numeric_limits<double>::infinity();
  // R = |ab| |ac| |bc| / (4 * area)
  return ab.norm() * ac.norm() * (c - b).norm() / (2.0 * twice_area);
}

std::size_t delaunay_insert_only(const std::vector<Vec2>& points) {
  Delaunay dt;
  insert_cloud(points, dt);
  return dt.number_of_faces();
}

void extract_boundary(const std::vector<Vec2>& points, BodyMesh& mesh) {
  const auto& tris = mesh.triangles;
  const TriangleNeighbors neighbors = neighbors_from_triangles(points.size(), tris);

  mesh.is_free.assign(points.size(), 1);
  for (const Triangle& t : tris)
    for (int32_t v : t) mesh.is_free[v] = 0;

  // Boundary edges: no triangle across. Triangles should be counter-clockwise already; a
  // clockwise one has its edges reversed so the body still lies on the left.
  mesh.boundary_edges.clear();
  std::vector<int32_t>& parent = mesh.triangle_component;
  parent.resize(tris.size());
  for (std::size_t t = 0; t < tris.size(); ++t) parent[t] = static_cast<int32_t>(t);
  for (std::size_t t = 0; t < tris.size(); ++t) {
    const Triangle& tri = tris[t];
    bool orientation_known = false, ccw = true;
    for (int e = 0; e < 3; ++e) {
      const int32_t other = neighbors[t][e];
      if (other >= 0) {
        unite(parent, static_cast<int32_t>(t), other);
        continue;
      }
      if (!orientation_known) {
        ccw = cross(points[tri[1]] - points[tri[0]], points[tri[2]] - points[tri[0]]) >= 0.0;
        orientation_known = true;
      }
      const int32_t a = tri[e];
      const int32_t b = tri[(e + 1) % 3];
      mesh.boundary_edges.push_back(ccw ? std::array<int32_t, 2>{a, b}
                                        : std::array<int32_t, 2>{b, a});
    }
  }
  mesh.n_components = label_components(parent);

  finish_boundary(points, mesh);
}

// Per-thread scratch reused across calls: this runs every increment, and on large clouds
// first-touching fresh scratch pages costs about as much as the passes that use it. Each thread
// keeps the largest size it has seen (roughly 80 bytes per particle).
struct VertexWork {
  double mean_len;  // mean length of all its Delaunay edges
  double ref_len;   // outlier reference: min mean_len over the vertex and its neighbours
  double h_sum;     // sum of the non-outlier edge lengths, then the mean (= nodal h)
  int32_t h_count;  // number of non-outlier edges
  uint8_t used;     // vertex of a kept triangle
};
struct BuildScratch {
  std::vector<Vec2> point;               // per vertex, in CGAL's (spatially sorted) order
  std::vector<int32_t> local_of;         // per vertex: its particle's local index
  std::vector<VertexWork> work;          // per vertex
  TriangleNeighbors across;              // per finite face
  std::vector<int32_t> kept_index;       // per finite face: kept-triangle index, or -1
};

namespace {

// Switches the vertex info from the particle index to the vertex rank in CGAL's order, keeping
// the particle index in local_of and the position in point. Returns the number of vertices.
int32_t rank_vertices(Delaunay& dt, BuildScratch& scratch) {
  const int32_t n_vertices = static_cast<int32_t>(dt.number_of_vertices());
  scratch.point.resize(n_vertices);
  scratch.local_of.resize(n_vertices);
  scratch.work.assign(n_vertices, {0.0, 0.0, 0.0, 0, 0});
  int32_t rank = 0;
  for (auto v = dt.finite_vertices_begin(); v != dt.finite_vertices_end(); ++v, ++rank) {
    scratch.local_of[rank] = v->info();
    scratch.point[rank] = Vec2(v->point().x(), v->point().y());
    v->info() = rank;
  }
  return n_vertices;
}

// CGAL's faces are read once, into flat arrays: 12-byte triangles and neighbour indices are
// much denser than CGAL faces, so the later passes stream through less memory.
// Face info = dense index of a finite face, -1 for infinite faces. Returns the face count.
int32_t flatten_faces(Delaunay& dt, BuildScratch& scratch, std::vector<Triangle>& faces) {
  int32_t n_faces = 0;
  for (auto f = dt.all_faces_begin(); f != dt.all_faces_end(); ++f)
    f->info() = dt.is_infinite(f) ? -1 : n_faces++;
  TriangleNeighbors& across = scratch.across;
  across.resize(n_faces);
  scratch.kept_index.resize(n_faces);
  faces.resize(n_faces);

  // Faces by vertex rank, plus the neighbour across each edge.
  for (auto f = dt.finite_faces_begin(); f != dt.finite_faces_end(); ++f) {
    const int32_t id = f->info();
    for (int i = 0; i < 3; ++i) {
      faces[id][i] = f->vertex(i)->info();
      across[id][i] = f->neighbor((i + 2) % 3)->info();
    }
  }
  return n_faces;
}

// Walks the half-edges of the first n_faces faces and calls add(vertex, edge length): the
// half-edge a->b serves endpoint a only, since the face across holds b->a for b; a hull edge
// has a single half-edge, which serves both ends.
template <class Add>
void for_each_half_edge(const std::vector<Triangle>& faces, int32_t n_faces,
                        const TriangleNeighbors& across, const std::vector<Vec2>& point,
                        Add&& add) {
  for (int32_t t = 0; t < n_faces; ++t) {
    const Triangle& tri = faces[t];
    for (int e = 0; e < 3; ++e) {
      const int32_t a = tri[e], b = tri[(e + 1) % 3];
      const double len = (point[a] - point[b]).norm();
      add(a, len);
      if (across[t][e] < 0) add(b, len);
    }
  }
}

// Local h: mean Delaunay edge length per particle, ignoring outlier edges longer than twice a
// reference length. Long hull edges across a concavity would otherwise inflate h at boundary
// particles (and let the alpha filter keep the spanning triangles). The reference is the
// smallest mean edge length among the particle and its neighbours: a particle at a re-entrant
// corner, most of whose edges span the notch, borrows the spacing of a regular neighbour, while
// one unusually close neighbour (jittered or compacted clouds) barely moves a mean, so it does
// not shrink h and punch spurious holes into the body. The result is left in work[v].h_sum.
void compute_vertex_h(const std::vector<Triangle>& faces, int32_t n_faces,
                      const TriangleNeighbors& across, const std::vector<Vec2>& point,
                      std::vector<VertexWork>& work) {
  // Pass 1: mean length of all edges per vertex.
  for_each_half_edge(faces, n_faces, across, point, [&](int32_t v, double len) {
    work[v].h_sum += len;
    ++work[v].h_count;
  });
  for (VertexWork& w : work) {
    w.mean_len = w.h_count > 0 ? w.h_sum / w.h_count : 0.0;
    w.ref_len = w.mean_len;
    w.h_sum = 0;
    w.h_count = 0;
  }
  // Pass 1b: reference = min of the own and the neighbours' mean lengths.
  for (int32_t t = 0; t < n_faces; ++t) {
    const Triangle& tri = faces[t];
    for (int e = 0; e < 3; ++e) {
      const int32_t a = tri[e], b = tri[(e + 1) % 3];
      work[a].ref_len = std::min(work[a].ref_len, work[b].mean_len);
      work[b].ref_len = std::min(work[b].ref_len, work[a].mean_len);
    }
  }
  // Pass 2: mean of the non-outlier edges, len <= 2 ref_len.
  for_each_half_edge(faces, n_faces, across, point, [&](int32_t v, double len) {
    if (len <= 2.0 * work[v].ref_len) {
      work[v].h_sum += len;
      ++work[v].h_count;
    }
  });
  for (VertexWork& w : work) w.h_sum = w.h_count > 0 ? w.h_sum / w.h_count : 0.0;
}

// Alpha filter + zero-area removal. Kept triangles are compacted in place (k <= t, so no
// unread face is overwritten) and translated to particle indices. Returns the kept count.
int32_t filter_faces(const AlphaShapeParams& params, int32_t n_faces, BuildScratch& scratch,
                     std::vector<Triangle>& faces) {
  const std::vector<Vec2>& point = scratch.point;
  const std::vector<int32_t>& local_of = scratch.local_of;
  std::vector<VertexWork>& work = scratch.work;
  std::vector<int32_t>& kept_index = scratch.kept_index;
  int32_t n_kept = 0;
  for (int32_t t = 0; t < n_faces; ++t) {
    const Triangle tri = faces[t];
    const Vec2& a = point[tri[0]];
    const Vec2& b = point[tri[1]];
    const Vec2& c = point[tri[2]];
    const double h_tri = (work[tri[0]].h_sum + work[tri[1]].h_sum + work[tri[2]].h_sum) / 3.0;
    const double twice_area = cross(b - a, c - a);
    // r = |ab| |ac| |bc| / (2 * twice_area) <= alpha h, squared to avoid the square roots.
    const double r_limit = params.alpha * h_tri * 2.0 * twice_area;
    const bool keep = twice_area > 0.0 &&
                      0.5 * twice_area >= params.min_area_ratio * h_tri * h_tri &&
                      (b - a).squaredNorm() * (c - a).squaredNorm() * (c - b).squaredNorm() <=
                          r_limit * r_limit;
    if (keep) {
      kept_index[t] = n_kept;
      faces[n_kept++] = {local_of[tri[0]], local_of[tri[1]], local_of[tri[2]]};
      for (int32_t v : tri) work[v].used = 1;
    } else {
      kept_index[t] = -1;
    }
  }
  return n_kept;
}

// Adjacency among kept triangles: an edge of a kept triangle is a boundary edge iff the face
// across is infinite or was dropped; otherwise both triangles join one component
// (union-find, each kept-kept edge once from its higher-index face).
void connect_kept_faces(int32_t n_faces, int32_t n_kept, const BuildScratch& scratch,
                        BodyMesh& mesh) {
  const TriangleNeighbors& across = scratch.across;
  const std::vector<int32_t>& kept_index = scratch.kept_index;
  const std::vector<Triangle>& faces = mesh.triangles;
  std::vector<int32_t>& parent = mesh.triangle_component;
  parent.resize(n_kept);
  for (int32_t k = 0; k < n_kept; ++k) parent[k] = k;
  for (int32_t t = 0; t < n_faces; ++t) {
    const int32_t k = kept_index[t];
    if (k < 0) continue;
    for (int e = 0; e < 3; ++e) {
      const int32_t other = across[t][e];
      const int32_t other_kept = other >= 0 ? kept_index[other] : -1;
      if (other_kept < 0)
        mesh.boundary_edges.push_back({faces[k][e], faces[k][(e + 1) % 3]});
      else if (other_kept < k)
        unite(parent, k, other_kept);
    }
  }
}

}  // namespace

BodyMesh build_alpha_shape_mesh(const std::vector<Vec2>& points, const AlphaShapeParams& params) {
  const std::size_t n = points.size();
  BodyMesh mesh;

  Delaunay dt;
  insert_cloud(points, dt);

  mesh.nodal_h.assign(n, 0.0);
  mesh.is_free.assign(n, 1);
  if (dt.dimension() < 2) {
    // Fewer than 3 distinct points or all collinear: no triangle, every particle is free.
    if (dt.dimension() == 1) nodal_h_from_cgal_edges(points, dt, mesh.nodal_h);
    finish_boundary(points, mesh);
    return mesh;
  }

  // Work in CGAL's vertex order, which is the spatial-sort order of the insertion: neighbouring
  // vertices then sit close in memory, which matters once the cloud no longer fits in cache.
  // Outputs are translated back to particle indices.
  thread_local BuildScratch scratch;
  const int32_t n_vertices = rank_vertices(dt, scratch);
  // Triangles by vertex rank until the filter compacts them (in place) into particle indices.
  std::vector<Triangle>& faces = mesh.triangles;
  const int32_t n_faces = flatten_faces(dt, scratch, faces);
  compute_vertex_h(faces, n_faces, scratch.across, scratch.point, scratch.work);
  const int32_t n_kept = filter_faces(params, n_faces, scratch, faces);
  connect_kept_faces(n_faces, n_kept, scratch, mesh);
  faces.resize(n_kept);
  mesh.n_components = label_components(mesh.triangle_component);

  // Per-vertex results back to particle indices. Particles merged away as duplicates carry no
  // vertex and keep h = 0, free.
  for (int32_t rank = 0; rank < n_vertices; ++rank) {
    const int32_t i = scratch.local_of[rank];
    mesh.nodal_h[i] = scratch.work[rank].h_sum;
    mesh.is_free[i] = scratch.work[rank].used ? 0 : 1;
  }

  finish_boundary(points, mesh);
  return mesh;
}

}  // namespace pfem
