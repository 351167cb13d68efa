// Filling a body's outline with particles (regular, triangular or jittered lattices, or a graded
// spacing field), or reading them from a gmsh .msh file.
#pragma once
#include "pfem/config/case_config.hpp"

#include <string>
#include <vector>

namespace pfem {

// Points inside the polygon `g.outline` minus `g.holes`, at spacing `g.spacing`:
//  - "regular": square lattice aligned with the bounding box (x0 + i*s, y0 + j*s);
//  - "triangular": rows s*sqrt(3)/2 apart, every other row shifted by s/2;
//  - "jittered": the regular lattice with each point moved uniformly by up to jitter*s in x and y
//    (deterministic for a given seed).
// With g.boundary_nodes, particles are also placed along every outline and hole edge at about
// `spacing` (each edge split into ceil(L/s) equal parts, vertices included), and lattice points
// closer than 0.5*s to a boundary particle (or outside) are dropped, so the outline is sharp.
// Points closer than 1e-9*s to another are merged. Throws InputError (message prefixed with
// `json_path`) for degenerate input: fewer than 3 outline vertices, self-intersecting outline,
// spacing <= 0, no point generated.
// With g.spacing_field the fill is graded instead, at s(x) = min(max, min + growth * distance):
// boundary particles at the local spacing (outline vertices turning by more than 10 degrees
// kept, each piece between them at most one local spacing), then a deterministic advancing
// front from the outline that offers hexagonal-lattice neighbours one local spacing away and
// keeps those farther than 0.9 * (s_p + s_q) / 2 from every kept particle and 0.5 * s from the
// outline. The field is validated (InputError under `json_path`.spacing_field).
std::vector<Vec2> generate_particles(const GeometryConfig& g, const std::string& json_path);

// Node coordinates (x, y) of a gmsh ASCII .msh file, format 2.2 or 4.1; nodes not used by any
// 2D element are skipped. Throws InputError on an unreadable or malformed file.
std::vector<Vec2> read_gmsh_nodes(const std::string& path, const std::string& json_path);

}  // namespace pfem
