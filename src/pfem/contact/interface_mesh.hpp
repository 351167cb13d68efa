// ACIM interface meshes (SPEC §5, monograph §3.4.2): the gap between the boundaries of bodies
// and tools is triangulated with a constrained Delaunay triangulation of the (slightly shrunk)
// boundaries; every gap triangle that links a boundary segment q1-q2 of one entity to a node p of
// another entity (or of a non-adjacent part of the same boundary) becomes an interface element.
// The gap triangulation cannot serve nodes that are already inside a partner (the shrunk
// boundaries cross there, or the node is not on its body's boundary at all) nor particles in no
// triangle; those get node-to-segment elements of the same type against the partner's nearest
// boundary segment (build_contact_interface, second pass).
#pragma once
#include "pfem/common/types.hpp"
#include "pfem/config/model_config.hpp"

#include <vector>

namespace pfem {

// The boundary of one contact entity (a deformable body, or a rigid tool), in global particle ids.
struct ContactBoundary {
  int32_t entity = -1;                            // bodies first, then tools
  std::vector<std::array<int32_t, 2>> edges;      // oriented: entity material on the left of a->b
};

struct InterfaceElement {
  int32_t p = -1, q1 = -1, q2 = -1;  // apex node; base segment on the other side of the gap
  int32_t pair = -1;                 // index into the contact pairs
  Vec2 normal = Vec2::Zero();        // N: outward unit normal of the base at t_n (fixed in the step)
  Vec2 tangent = Vec2::Zero();       // T = (q2 - q1) / |q2 - q1|
  double hc = 0;                     // |q1 q2| at t_n
  double xi = 0;                     // projection of p on the base line, X_proj = q1 + xi (q2 - q1)
  double gap0 = 0;                   // (X_p - X_q1).N - g_ref at t_n (negative: penetration)
  double weight = 0;                 // volume of the virtual element (1/2 hc^2 times thickness or 2 pi r)
  bool node_to_segment = false;      // made by the second pass (weight hc * tributary area of p)
};

struct InterfaceStats {
  std::size_t gap_triangles = 0;     // CDT triangles outside every entity
  std::size_t elements = 0;
  std::size_t rejected_reach = 0;    // circumradius > reach_alpha * h
  std::size_t rejected_projection = 0;  // p projects outside the extended base (App. II.B)
  std::size_t rejected_pair = 0;     // the two entities are not a declared pair
  // apex behind the extended base line (xi outside [0, 1]) but outside the partner's outline
  std::size_t rejected_outside = 0;
  // apex behind the extended base line and inside the partner, but less deep than that line
  // says: the element's gap is the true depth
  std::size_t capped_extended = 0;
  // Node-to-segment elements (second pass), counted per (node, pair):
  std::size_t penetrated = 0;        // nodes inside a partner that no closed gap element holds
  std::size_t approaching = 0;       // nodes within one h of a partner that no gap element serves
  std::size_t free_elements = 0;     // free particles within reach
  // Boundaries of a declared pair that cross (after the f*h shrink): the bodies overlap there.
  // `overlaps`: crossings that no element holds apart: a node of the crossing more than 1 % of h
  // inside the partner that no closed element holds (it is deeper than its h), or self-contact.
  // `held_overlaps`: the other crossings (penetrated nodes held, mostly by node-to-segment
  // elements, or none deeper than the penalty compliance). One entry per crossing point.
  struct Overlap {
    Vec2 at = Vec2::Zero();
    int32_t pair = -1;
  };
  std::vector<Overlap> overlaps;
  std::vector<Overlap> held_overlaps;
};

struct InterfaceInput {
  const std::vector<Vec2>* x = nullptr;          // positions at t_n
  const std::vector<double>* h = nullptr;        // nodal spacing
  const std::vector<int32_t>* entity = nullptr;  // entity of each particle
  std::vector<ContactBoundary> boundaries;
  const std::vector<ContactPairConfig>* pairs = nullptr;
  AnalysisType analysis = AnalysisType::PlaneStrain;
  double thickness = 1;
  double projection_margin = 0.1;  // App. II.B: base segment extended by this fraction each side
  // Particles in no triangle (Model::is_free); null: every non-boundary particle is interior.
  const std::vector<uint8_t>* free = nullptr;
  // Free particles within reach of a partner get node-to-segment elements. Only for dynamic
  // runs: a free particle has no stiffness of its own, so in a quasi-static run the penalty would
  // be its only equation (singular while the gap is open or tangentially).
  bool free_particle_contact = false;
  // Particles that take no part in contact (non-zero entries; null: none): those merged into a
  // partner (remeshing.merge_distance), which have no equations of their own.
  const std::vector<uint8_t>* skip = nullptr;
};

std::vector<InterfaceElement> build_contact_interface(const InterfaceInput& in,
                                                      InterfaceStats* stats = nullptr);

// Outward unit normals (length-weighted mean of adjacent edge normals) of the nodes of oriented
// boundary edges; other entries are left untouched.
void boundary_normals(const std::vector<Vec2>& x, const std::vector<std::array<int32_t, 2>>& edges,
                      std::vector<Vec2>& normals);

}  // namespace pfem
