// Typed, validated case configuration (the case file after parsing, with defaults applied).
// Units (SPEC §8): lengths mm, forces N, time s, stresses MPa; densities are given in g/cm^3 in the
// case file and stored here in tonne/mm^3; gravity in mm/s^2.
#pragma once
#include "pfem/common/types.hpp"
#include "pfem/geometry/polygon.hpp"  // point_segment_distance (SpacingField)

#include <nlohmann/json.hpp>
#include <algorithm>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace pfem {

// A piecewise-linear function of time given as (t, value...) rows; constant outside the table.
struct TimeTable {
  std::vector<double> t;
  std::vector<std::vector<double>> values;  // values[k] has one entry per component
  bool empty() const { return t.empty(); }
  std::vector<double> at(double time) const;
};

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

struct MaterialConfig {
  std::string name;
  std::string json_path;         // "materials.NAME", for messages
  std::string type = "linear_elastic";
  double E = 0, nu = 0;          // MPa, -
  double density = 0;            // tonne/mm^3 (input g/cm^3)
  nlohmann::json extra;          // further parameters of later material models, validated by them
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

// Particle generation inside a polygon with holes.
struct GeometryConfig {
  std::vector<Vec2> outline;                  // counter-clockwise or clockwise; closed implicitly
  std::vector<std::vector<Vec2>> holes;
  double spacing = 0;                         // mm
  std::string fill = "regular";               // regular | triangular | jittered
  double jitter = 0.2;                        // fraction of spacing, for "jittered"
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
enum class ElementFormulation { Standard, Fbar };

struct BodyConfig {
  std::string name;
  std::string json_path;                      // "bodies[i]", for messages (geometry: + ".geometry")
  std::string material;                       // key into CaseConfig::materials
  int material_index = -1;
  GeometryConfig geometry;
  Vec2 initial_velocity = Vec2::Zero();
  ElementFormulation formulation = ElementFormulation::Standard;  // "formulation"
};

struct BoundaryConditionConfig {
  std::string json_path;
  Selection select;
  std::string type = "fixed";                 // fixed | displacement | velocity
  std::array<bool, 2> components{true, true}; // which of x, y are prescribed
  std::vector<double> value;                  // constant value per prescribed component ("fixed":
                                              // zeros; empty when `table` or rotation is used)
  TimeTable table;                            // or a time table (one column per prescribed comp.)
  // For "displacement" with rotation: rigid rotation about `center` by angle(t) (rad, table col 0).
  // A constant "angle" is stored as the ramp [[0, 0], [end_time, angle]].
  std::optional<Vec2> rotation_center;
};

struct LoadConfig {
  std::string json_path;
  std::string type = "pressure";              // pressure | traction | point_force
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

struct TimeConfig {
  std::string scheme = "quasi_static";        // quasi_static | newmark | bossak
  double dt = 0;                              // s (with stages: the first stage's)
  // Stages of constant nominal step: (start time, dt), the first at t = 0, start times
  // increasing (time.dt given as a table [[t, dt], ...]). Empty: one stage, dt.
  std::vector<std::pair<double, double>> dt_stages;
  // The nominal step at time t, and the start of the next stage after t (infinity: none).
  double dt_at(double t) const;
  double next_stage_after(double t) const;
  double min_stage_dt() const;
  double end_time = 0;                        // s
  double newmark_beta = 0.25, newmark_gamma = 0.5;
  double bossak_alpha = -1.0 / 3.0;
  std::string predictor = "zero";             // zero | previous | newmark
  double rayleigh_mass = 0, rayleigh_stiffness = 0;  // C = a M + b K
  int max_cutbacks = 6;                       // halvings of dt before giving up
  double min_dt = 0;                          // 0: dt / 2^max_cutbacks
};

struct NewtonConfig {
  int max_iterations = 25;
  double residual_tolerance = 1e-8;           // relative to the reference force norm
  double displacement_tolerance = 1e-8;       // relative to the increment norm
  double penetration_tolerance = 1e-3;        // relative to h (used by contact)
  std::string linear_solver = "auto";         // auto | cholmod | umfpack
  // Backtracking line search (halve a correction that raises the residual or inverts an
  // element). Off by default: with contact-set changes a rising residual is normal Newton.
  bool line_search = false;
  // Iterations after which the open / stick / slip states of the interface elements are frozen
  // (0: never). A state that flips back and forth between iterations (the slip direction at a
  // nearly sticking contact, a gap at zero) makes Newton cycle; frozen, the step converges, and
  // it is accepted only if the frozen states add no more than sqrt(residual_tolerance) (relative)
  // to the residual the contact laws themselves give.
  int contact_freeze_after = 0;
  // Reject a converged increment that moves a particle by more than this many of its spacings
  // h (0: no limit); the step is then cut back like a failed one.
  double max_increment_over_h = 0;
  // Accept an increment whose Newton loop used up max_iterations if its best iterate has a
  // relative residual of at most this (0: never). For kinks at the solution (a material point
  // or contact flipping state at every iteration) that keep the residual just above the
  // tolerance at any step size.
  double accept_residual = 0;
  // Print one line per Newton iteration to stderr (residual, correction, contact state).
  bool trace = false;
};

struct RemeshConfig {
  double alpha = 1.2;                         // alpha-shape parameter (SPEC §2)
  int every = 1;                              // remesh every N increments; 0 = never (t=0 mesh kept)
  std::string smoothing = "incremental";      // incremental | total
  // An element of the new mesh with the same three particles as one of the old mesh keeps that
  // element's Gauss-point state instead of the average of its nodes (no remeshing jump there).
  bool keep_element_state = false;
  // Two particles of a body closer than this times their initial spacing h0 are merged: the
  // one with the larger index follows the other from then on (0 = off). See
  // docs/case-file.md#remeshing.
  double merge_distance = 0;
  // After a remeshing, body triangles that a paired rigid tool reaches into deeper than this
  // times their h are removed (geometry/wall_overlap.hpp; 0 = off).
  double tool_overlap_depth = 0.05;
};

struct ProbeConfig {
  std::string name;
  std::string json_path;
  std::string quantity;                       // ux uy vx vy x y sxx syy szz sxy von_mises pressure density
  Selection select;                           // averaged over the selected particles
};

struct PngConfig {
  std::string field = "von_mises";            // any output scalar field name
  int width = 900, height = 700;
  std::optional<std::array<double, 2>> range; // fixed colour range; default: per-frame min/max
  bool show_mesh = true;
};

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
  std::string motion = "fixed";               // fixed | displacement | velocity
  TimeTable table;                            // (t, ux, uy) or (t, vx, vy) rows
  // Optional rigid rotation about a point (rad as a function of time), added to the translation.
  std::optional<Vec2> rotation_center;
  TimeTable rotation;                         // (t, angle) rows
};

// Friction law of a contact pair (SPEC §5).
struct FrictionConfig {
  std::string law = "frictionless";           // frictionless | coulomb | norton_hoff
  double mu = 0;                              // Coulomb coefficient
  // Norton-Hoff: P_T = -mu(v,eta) sign(v_T) |v_T|^exponent <P_N>, mu = nu(|v|) kappa(eta) with
  //   nu(v)   = mu_static + (mu_dynamic - mu_static) (1 - exp(-|v| / velocity_scale))
  //   kappa(eta) = 1 / (1 + density_sensitivity * max(eta - reference_relative_density, 0))
  double mu_static = 0, mu_dynamic = 0;       // nu at v = 0 and v -> infinity
  double velocity_scale = 1.0;                // mm/s
  double exponent = 0.0;                      // Norton-Hoff alpha (0: rate-independent magnitude)
  double velocity_regularisation = 1e-3;      // mm/s, smooths sign(v) near v = 0
  double density_sensitivity = 0.0;
  double reference_relative_density = 0.0;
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

struct OutputConfig {
  int every = 1;                              // write VTU/PNG every N increments (and at the end)
  bool vtu = true;
  bool png = false;
  PngConfig png_options;
  std::vector<ProbeConfig> probes;
  bool progress = true;                       // progress line on stderr
};

struct RegionsConfig;  // `regions`, `groups`, `layers` (io/regions_config.hpp)

struct CaseConfig {
  std::string title;
  std::string source_path;                    // the case file, for relative paths
  AnalysisType analysis = AnalysisType::PlaneStrain;
  double thickness = 1.0;                     // mm, plane strain out-of-plane thickness
  // Objective stress rate of the update (docs/theory.md §2): false = push-forward of
  // sigma_n + C:E (Truesdell rate with constant moduli), true = Jaumann rate of the Kirchhoff stress.
  bool jaumann_rate = false;
  Vec2 gravity = Vec2::Zero();                // mm/s^2
  TimeConfig time;
  NewtonConfig newton;
  RemeshConfig remesh;
  std::vector<MaterialConfig> materials;
  std::vector<BodyConfig> bodies;
  std::vector<BoundaryConditionConfig> bcs;
  std::vector<LoadConfig> loads;
  std::vector<InitialConditionConfig> initial_conditions;
  std::vector<ToolConfig> tools;
  std::vector<ContactPairConfig> contacts;
  OutputConfig output;
  std::shared_ptr<const RegionsConfig> regions;  // null when the case has none of the sections
  nlohmann::json report;                      // `report` section, kept raw (analysis/report.hpp)
  nlohmann::json resolved;                    // the whole case with defaults filled in (echoed at start)
  std::vector<std::string> warnings;          // accepted but suspicious settings (printed by the app)
};

// Parse and validate. Throws InputError whose message starts with the JSON path of the offending
// entry, e.g. "bodies[1].material.E: must be > 0, got -3". Unknown keys are rejected.
CaseConfig parse_case(const nlohmann::json& j, const std::string& source_path = "");
CaseConfig load_case_file(const std::string& path);

// One material object, validated exactly like an entry of a case file's "materials" (type, E, nu,
// density in g/cm^3; further keys of non-elastic types go to `extra`). `json_path` prefixes the
// messages (e.g. "material"); the config's name is its last dotted component.
MaterialConfig parse_material_config(const nlohmann::json& j, const std::string& json_path);

}  // namespace pfem
