// What the case file says about the model: materials, bodies and their particle generation,
// boundary conditions, loads, initial conditions, rigid tools and contact pairs. Parsed and
// validated by io/case.cpp; built into a Model by model/model.cpp. Units (SPEC §8): lengths mm,
// forces N, time s, stresses MPa, densities tonne/mm^3 (g/cm^3 in the case file), gravity mm/s^2.
#pragma once
#include "pfem/common/types.hpp"
#include "pfem/config/enum_names.hpp"
#include "pfem/config/parameters.hpp"
#include "pfem/config/time_table.hpp"
#include "pfem/geometry/polygon.hpp"

#include <algorithm>
#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace pfem {

// Geometric selection of particles, evaluated once on the initial positions (particles keep their
// identity for the whole run). All present criteria must hold (logical AND).
struct Selection {
  std::string json_path;                      // where it was declared, for messages
  std::optional<std::string> body;            // body name
  std::optional<std::array<double, 4>> box;   // xmin, ymin, xmax, ymax (inclusive, with tolerance)
  std::optional<std::array<double, 4>> segment;  // x0, y0, x1, y1: particles within `tolerance` of it
  std::optional<std::array<double, 3>> circle;   // cx, cy, r: particles inside
  std::optional<std::array<double, 2>> nearest;  // the single particle nearest to this point
  double tolerance = -1;                      // < 0: 1e-6 * model size (box/segment tolerance)
};

// A material of the case: its model (a name of the material registry,
// material/material_registry.hpp) and that model's parameters.
struct MaterialConfig {
  std::string name;
  std::string json_path;         // "materials.NAME", for messages
  std::string type = "linear_elastic";
  double E = 0, nu = 0;          // MPa, - (every model has them)
  double density = 0;            // tonne/mm^3 (input g/cm^3)
  ParameterValues parameters;    // every parameter the model declares, E, nu and density too
};

// Graded particle spacing s(x) = min(max, min + growth * d(x)), d being the distance from x to a
// point (a == b), to the segment a-b, or to the nearest of several segments (a-b and `more`).
// s is Lipschitz with constant `growth`.
struct SpacingField {
  Vec2 a = Vec2::Zero(), b = Vec2::Zero();
  bool segment = false;                       // false: a point at a (b == a)
  std::vector<std::array<Vec2, 2>> more;      // further segments ("segments" beyond the first)
  double min = 0;                             // mm, spacing at the point/segment
  double growth = 0;                          // mm of spacing per mm of distance (>= 0)
  double max = 0;                             // mm, cap far away (>= min)
  // Accepted growth rates: up to max_growth; above gentle_growth the parser warns (neighbouring
  // spacings then differ by more than ~30 %, which degrades the cloud).
  static constexpr double gentle_growth = 0.3;
  static constexpr double max_growth = 1.0;

  double distance(const Vec2& x) const {
    double d = point_segment_distance(x, a, b);
    for (const auto& s : more) d = std::min(d, point_segment_distance(x, s[0], s[1]));
    return d;
  }
  double at(const Vec2& x) const { return std::min(max, min + growth * distance(x)); }
};

// Lattice of the particles that fill a body's outline.
#define PFEM_FILL_PATTERNS(X) X(Regular, "regular") X(Triangular, "triangular") X(Jittered, "jittered")
PFEM_OPTION_ENUM(FillPattern, PFEM_FILL_PATTERNS)

// Particle generation inside a polygon with holes.
struct GeometryConfig {
  std::vector<Vec2> outline;                  // counter-clockwise or clockwise; closed implicitly
  std::vector<std::vector<Vec2>> holes;
  double spacing = 0;                         // mm
  FillPattern fill = FillPattern::Regular;
  double jitter = 0.2;                        // fraction of spacing, for Jittered
  unsigned seed = 1;
  std::string msh_file;                       // if set: gmsh .msh (v2/v4 ASCII) nodes are the particles
  bool boundary_nodes = true;                 // also place particles along the outline at `spacing`
  // Graded fill instead of a lattice (fill/jitter/seed unused; boundary_nodes must stay true).
  // `spacing` then defaults to field.max and only serves as the body's nominal spacing.
  std::optional<SpacingField> spacing_field;
};

// Element formulation of a body (docs/case-file.md, bodies): the standard 1-point linear triangle,
// or the F-bar triangle with nodal-averaged volume change (fem/fbar.hpp) against volumetric
// locking under plastic or nearly incompressible flow.
#define PFEM_FORMULATIONS(X) X(Standard, "standard") X(Fbar, "fbar")
PFEM_OPTION_ENUM(ElementFormulation, PFEM_FORMULATIONS)

struct BodyConfig {
  std::string name;
  std::string json_path;                      // "bodies[i]", for messages (geometry: + ".geometry")
  std::string material;                       // key into CaseConfig::materials
  int material_index = -1;
  GeometryConfig geometry;
  Vec2 initial_velocity = Vec2::Zero();
  ElementFormulation formulation = ElementFormulation::Standard;  // "formulation"
};

// What a boundary condition prescribes: zero motion, a displacement from t = 0 or a velocity.
#define PFEM_BC_TYPES(X) X(Fixed, "fixed") X(Displacement, "displacement") X(Velocity, "velocity")
PFEM_OPTION_ENUM(BcType, PFEM_BC_TYPES)

struct BoundaryConditionConfig {
  std::string json_path;
  Selection select;
  BcType type = BcType::Fixed;
  std::array<bool, 2> components{true, true}; // which of x, y are prescribed
  std::vector<double> value;                  // constant value per prescribed component (Fixed:
                                              // zeros; empty when `table` or rotation is used)
  TimeTable table;                            // or a time table (one column per prescribed comp.)
  // For Displacement with rotation: rigid rotation about `center` by angle(t) (rad, table col 0).
  // A constant "angle" is stored as the ramp [[0, 0], [end_time, angle]].
  std::optional<Vec2> rotation_center;
};

#define PFEM_LOAD_TYPES(X) X(Pressure, "pressure") X(Traction, "traction") X(PointForce, "point_force")
PFEM_OPTION_ENUM(LoadType, PFEM_LOAD_TYPES)

struct LoadConfig {
  std::string json_path;
  LoadType type = LoadType::Pressure;
  Selection select;                           // boundary edges with both ends selected (pressure,
                                              // traction) or the selected particles (point_force)
  std::vector<double> value;                  // pressure: 1 value (MPa, positive pushes inward);
                                              // traction: 2 (MPa); point_force: 2 (N, total split
                                              // equally over the selected particles)
  TimeTable table;                            // optional ramp: multiplies value (1 column)
};

struct InitialConditionConfig {
  std::string json_path;
  Selection select;
  std::optional<Vec2> velocity;
  std::optional<Voigt> stress;                // [sxx, syy, szz, sxy] MPa
  std::optional<double> density;              // tonne/mm^3 (input g/cm^3)
  // rigid rotation velocity about a centre (rad/s), added to velocity
  std::optional<double> angular_velocity;
  std::optional<Vec2> rotation_center;
};

// How a rigid tool moves: not at all, by a displacement table, or by a velocity table.
#define PFEM_TOOL_MOTIONS(X) X(Fixed, "fixed") X(Displacement, "displacement") X(Velocity, "velocity")
PFEM_OPTION_ENUM(ToolMotion, PFEM_TOOL_MOTIONS)

// A rigid tool (punch, die wall, core rod, feed shoe, floor): a polyline or closed polygon
// discretised into nodes at `spacing`, moved as a rigid body. The tool's material lies on the
// LEFT of the outline as given (counter-clockwise polygons; a floor with its material below
// y = 0 is drawn from right to left).
struct ToolConfig {
  std::string name;
  std::string json_path;
  std::vector<Vec2> outline;
  bool closed = true;
  double spacing = 0;                         // mm, node spacing along the outline
  ToolMotion motion = ToolMotion::Fixed;
  TimeTable table;                            // (t, ux, uy) or (t, vx, vy) rows
  // Optional rigid rotation about a point (rad as a function of time), added to the translation.
  std::optional<Vec2> rotation_center;
  TimeTable rotation;                         // (t, angle) rows
};

class FrictionLaw;  // contact/friction_law.hpp

// Friction law of a contact pair (SPEC §5): a name of the friction-law registry
// (contact/friction_registry.hpp), its parameters, and the law built from them.
struct FrictionConfig {
  std::string law = "frictionless";
  ParameterValues parameters;
  std::shared_ptr<const FrictionLaw> model;   // null: frictionless
};

// Contact between two bodies/tools, or of a body with itself (a == b), through ACIM interface
// elements (SPEC §5).
struct ContactPairConfig {
  std::string json_path;
  std::string a, b;                           // body or tool names
  int a_index = -1, b_index = -1;             // contact-entity indices: bodies first, then tools
  double normal_penalty = 1e6;                // K_N, MPa
  double tangent_penalty = 1e3;               // K_T, MPa
  double shrink_factor = 0.1;                 // f: boundary offset f*h used to build the CDT
  double reach_alpha = 1.4;                   // keep interface triangles with r <= reach_alpha*h
  double reference_gap = 0;                   // g_ref, mm
  FrictionConfig friction;
};

}  // namespace pfem
