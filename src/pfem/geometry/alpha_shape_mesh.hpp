// Delaunay triangulation + alpha-shape boundary recovery of one body's particle cloud (SPEC §2,
// monograph §2.3.2-2.3.3). This folder is the only place that includes CGAL.
#pragma once
#include "pfem/common/types.hpp"

#include <vector>

namespace pfem {

struct AlphaShapeParams {
  double alpha = 1.2;  // keep a triangle when its circumradius r <= alpha * h_triangle
  // Triangles whose area is below `min_area_ratio * h_triangle^2` are treated as zero-area
  // (collinear) and removed.
  double min_area_ratio = 1e-10;
};

// Result for one cloud; all indices are LOCAL (0..n-1, the order of the input points).
struct BodyMesh {
  std::vector<Triangle> triangles;           // kept triangles, counter-clockwise
  std::vector<double> nodal_h;               // local mean spacing per particle (see .cpp)
  // Boundary edges (a, b) of the kept triangles, oriented so that the body lies on the LEFT of
  // a->b (outer loops run counter-clockwise, holes clockwise).
  std::vector<std::array<int32_t, 2>> boundary_edges;
  // Ordered closed loops of boundary particle indices (each loop lists every vertex once; the
  // closing edge back to the first vertex is implied). Same orientation as boundary_edges.
  std::vector<std::vector<int32_t>> boundary_loops;
  std::vector<uint8_t> on_boundary;          // 1 if the particle lies on a boundary edge
  std::vector<uint8_t> is_free;              // 1 if the particle belongs to no kept triangle
  std::vector<Vec2> normals;                 // outward unit nodal normal (zero off the boundary)
  int n_components = 0;                      // edge-connected components of kept triangles
  std::vector<int32_t> triangle_component;   // component id per kept triangle
};

// Full pipeline: spatially sorted CGAL Delaunay insertion (vertex info = local index),
// local h, alpha filter, zero-area removal, free particles, boundary edges/loops/normals.
BodyMesh build_alpha_shape_mesh(const std::vector<Vec2>& points, const AlphaShapeParams& params);

// Only the CGAL Delaunay insertion of the points (spatial sort + insert), returning the number
// of finite faces. Used by the benchmark as the "raw CGAL insertion" reference.
std::size_t delaunay_insert_only(const std::vector<Vec2>& points);

// Boundary edges, loops, normals and free flags of a given triangle set (used by
// build_alpha_shape_mesh and when a mesh is kept between remeshings).
void extract_boundary(const std::vector<Vec2>& points, BodyMesh& mesh);

// Circumradius of a triangle (infinite for collinear points).
double circumradius(const Vec2& a, const Vec2& b, const Vec2& c);

}  // namespace pfem
