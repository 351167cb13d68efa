// Constrained Delaunay triangulation of boundary points with boundary segments as constraints,
// used to build the ACIM contact interface meshes (SPEC §5, monograph §3.4.2).
#pragma once
#include "pfem/common/types.hpp"

#include <vector>

namespace pfem {

// Finite triangles (counter-clockwise, indices into `points`) of the CDT of `points` with every
// segment (a, b) inserted as a constraint. Points that coincide exactly are merged (the first
// index wins). Constraints that cross each other are split by CGAL at a new vertex; triangles
// touching such a vertex are dropped, since they cannot be interface elements.
struct SegmentCrossing {
  Vec2 at = Vec2::Zero();          // where two constraints cross
  std::vector<int32_t> ends;       // input points joined to it by constraint pieces
};
std::vector<Triangle> constrained_delaunay(const std::vector<Vec2>& points,
                                           const std::vector<std::array<int32_t, 2>>& segments,
                                           std::vector<SegmentCrossing>* crossings = nullptr);

}  // namespace pfem
