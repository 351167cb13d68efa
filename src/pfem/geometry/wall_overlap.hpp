// Body triangles that cover a rigid wall (SPEC §2 remeshing, §3 contact). The alpha shape sees
// only the body's own particles, so next to a convex tool corner it can join a particle on one
// face of the corner to a particle on the other face by a triangle that covers the corner.
// That triangle is powder inside the tool: contact then finds the corner's nodes a good part of
// h deep in the body, where nothing pushed at t_n, and the penalty throws the particles off
// (energy out of nothing). Such triangles are removed before the mesh is used.
#pragma once
#include "pfem/common/types.hpp"

#include <array>
#include <cstdint>
#include <vector>

namespace pfem {

// For each triangle (indices into points, counter-clockwise), 1 when some wall segment (an edge
// (i, j) of wall_x: a rigid tool's boundary) reaches into it farther than depth_ratio * h_tri
// from all three of its edges, where h_tri is the mean of nodal_h over its vertices. A wall that
// runs along or just across an edge does not count: particles in contact, the penalty's
// penetration, or a rounded corner of radius r bulging by c^2 / (8 r) across a chord c between
// two particles on it.
std::vector<uint8_t> triangles_covering_walls(const std::vector<Vec2>& points,
                                              const std::vector<Triangle>& triangles,
                                              const std::vector<double>& nodal_h,
                                              const std::vector<Vec2>& wall_x,
                                              const std::vector<std::array<int32_t, 2>>& walls,
                                              double depth_ratio);

// Deepest reach of segment a-b into triangle (p0, p1, p2) (counter-clockwise): the largest,
// over the points of the segment, of the smallest signed distance to the three edge lines
// (positive inside). Negative when the segment misses the triangle.
double segment_depth_in_triangle(const Vec2& p0, const Vec2& p1, const Vec2& p2, const Vec2& a,
                                 const Vec2& b);

}  // namespace pfem
