#include "pfem/geometry/constrained_delaunay.hpp"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>
#include <CGAL/spatial_sort.h>

#include <numeric>

namespace pfem {

namespace {

struct VertexId {
  int32_t id = -1;  // -1: a vertex CGAL created at a constraint intersection
};
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vb = CGAL::Triangulation_vertex_base_with_info_2<VertexId, K>;
using Fb = CGAL::Constrained_triangulation_face_base_2<K>;
using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
// Exact_predicates_tag: tolerates intersecting constraints (bodies that already overlap).
using Cdt = CGAL::Constrained_Delaunay_triangulation_2<K, Tds, CGAL::Exact_predicates_tag>;
using Point = K::Point_2;

}  // namespace

std::vector<Triangle> constrained_delaunay(const std::vector<Vec2>& points,
                                           const std::vector<std::array<int32_t, 2>>& segments,
                                           std::vector<SegmentCrossing>* crossings) {
  std::vector<Triangle> out;
  if (points.size() < 3) return out;
  Cdt cdt;
  // Insert in spatial order (fast location), remembering each input point's vertex.
  std::vector<int32_t> order(points.size());
  std::iota(order.begin(), order.end(), 0);
  struct Traits {
    const std::vector<Vec2>* p;
    using Point_2 = int32_t;
    struct Less_x_2 {
      const std::vector<Vec2>* p;
      bool operator()(int32_t a, int32_t b) const { return (*p)[a].x() < (*p)[b].x(); }
    };
    struct Less_y_2 {
      const std::vector<Vec2>* p;
      bool operator()(int32_t a, int32_t b) const { return (*p)[a].y() < (*p)[b].y(); }
    };
    Less_x_2 less_x_2_object() const { return {p}; }
    Less_y_2 less_y_2_object() const { return {p}; }
  };
  CGAL::spatial_sort(order.begin(), order.end(), Traits{&points});
  std::vector<Cdt::Vertex_handle> handle(points.size());
  Cdt::Face_handle hint;
  for (int32_t i : order) {
    handle[i] = cdt.insert(Point(points[i].x(), points[i].y()), hint);
    if (handle[i]->info().id < 0) handle[i]->info().id = i;  // duplicates keep the first id
    hint = handle[i]->face();
  }
  for (const auto& s : segments)
    if (handle[s[0]] != handle[s[1]]) cdt.insert_constraint(handle[s[0]], handle[s[1]]);
  if (crossings) {
    crossings->clear();
    for (auto v = cdt.finite_vertices_begin(); v != cdt.finite_vertices_end(); ++v) {
      if (v->info().id >= 0) continue;
      SegmentCrossing c;
      c.at = Vec2(v->point().x(), v->point().y());
      auto e = cdt.incident_edges(v), end = e;
      if (e != nullptr) do {
          if (cdt.is_infinite(e) || !cdt.is_constrained(*e)) continue;
          const auto f = e->first;
          const int i = e->second;
          // The edge is opposite vertex i of face f; its other end is the one that is not v.
          const auto a = f->vertex(f->cw(i)), b = f->vertex(f->ccw(i));
          const auto other = a == Cdt::Vertex_handle(v) ? b : a;
          if (other->info().id >= 0) c.ends.push_back(other->info().id);
        } while (++e != end);
      crossings->push_back(std::move(c));
    }
  }
  out.reserve(cdt.number_of_faces());
  for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f) {
    const int32_t a = f->vertex(0)->info().id, b = f->vertex(1)->info().id,
                  c = f->vertex(2)->info().id;
    if (a < 0 || b < 0 || c < 0) continue;
    out.push_back({a, b, c});  // CGAL faces are counter-clockwise
  }
  return out;
}

}  // namespace pfem
