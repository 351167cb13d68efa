// Remeshing of the bodies (SPEC §2, Cuadro 1.1 step 1): every body's particles are
// re-triangulated by Delaunay + alpha shape, with three corrections of the raw mesh:
// crowded particles merge (remeshing.merge_distance), triangles that cover a paired rigid tool
// are dropped (remeshing.tool_overlap_depth), and a body in self-contact keeps its previous
// connectivity when the new mesh would weld two parts of its boundary together.
#pragma once
#include "pfem/geometry/alpha_shape_mesh.hpp"
#include "pfem/model/model.hpp"
#include "pfem/model/particle_merging.hpp"

#include <vector>

namespace pfem {

class BodyRemesher {
 public:
  explicit BodyRemesher(const RemeshConfig& settings) : settings_(settings) {}

  // Rebuilds every body's mesh, boundary and nodal data (h, normals, boundary and free flags)
  // and lists all triangles with their body. The first call builds the t = 0 mesh.
  void remesh(Model& model, ParticleMerging& merging, std::vector<Triangle>& triangles,
              std::vector<int32_t>& triangle_body);

  bool ever_built() const { return ever_built_; }
  // Triangles removed so far because they covered a rigid tool.
  std::size_t tool_covering_triangles() const { return tool_covering_; }

 private:
  // The new mesh of body b on particles ids at positions pts (local indices).
  BodyMesh mesh_body(Model& model, ParticleMerging& merging, std::size_t b,
                     std::vector<int32_t>& ids, std::vector<Vec2>& pts, bool keep_connectivity);
  // Writes a body mesh (local indices) back as global ids in canonical order, and the nodal data.
  static void store_body_mesh(const BodyMesh& mesh, const std::vector<int32_t>& ids, Body& body,
                              Particles& P);
  bool has_self_contact(const Model& model, std::size_t body) const;
  bool would_weld_self_contact(const Model& model, const Body& body, const std::vector<Vec2>& pts,
                               const BodyMesh& mesh) const;
  void drop_triangles_covering_tools(const Model& model, std::size_t b,
                                     const std::vector<int32_t>& ids, const std::vector<Vec2>& pts,
                                     BodyMesh& mesh);

  RemeshConfig settings_;
  bool ever_built_ = false;
  // Each particle's h in the first mesh: the reference length of merge_distance and
  // tool_overlap_depth (empty when both are off).
  std::vector<double> initial_h_;
  std::size_t tool_covering_ = 0;
};

}  // namespace pfem
