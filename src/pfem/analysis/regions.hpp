// PM process metrics over control regions and particle groups (SPEC §7; case-file sections
// `regions`, `groups`, `layers`, io/regions_config.hpp): mass and mass fraction inside a region,
// fill ratio of the region by the bodies' mesh, mean density of the mesh inside it, and the
// transfer index of each group (the fraction of its t = 0 mass still inside a region, §7.2).
//
// Everything here is a pure function of the model state (particle positions and masses, the
// current triangles and their Gauss-point densities), so it can be tested without a run.
// Masses follow material (a particle keeps its t = 0 mass, SPEC §4); volumes and densities come
// from the mesh, whose triangles are clipped exactly against the region polygons.
#pragma once
#include "pfem/common/types.hpp"
#include "pfem/io/regions_config.hpp"
#include "pfem/model/model.hpp"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace pfem {

// ---------------------------------------------------------------- geometry

// Area integrals of a polygon: A = ∫dA and Sx = ∫x dA (signed: > 0 counter-clockwise).
struct AreaMoments {
  double area = 0;
  double first_x = 0;
};
AreaMoments polygon_moments(const std::vector<Vec2>& polygon);

// Moments of the intersection of a triangle with a simple polygon (any shape, counter-
// clockwise). Sutherland-Hodgman: the polygon is clipped by the three half-planes of the
// (convex) triangle. The result may contain zero-width bridges along the triangle's sides, which
// add nothing to the area integrals, so the moments are exact (up to round-off) for any simple
// polygon: straight cuts are exact.
AreaMoments clip_moments(const std::array<Vec2, 3>& triangle, const std::vector<Vec2>& polygon);

// Volume of plane area moments: thickness * A (plane strain) or 2 pi Sx (axisymmetric, revolved
// about the y axis, Pappus).
double volume_of(const AreaMoments& m, AnalysisType type, double thickness);

// ---------------------------------------------------------------- resolved regions and groups

struct RegionSet {
  struct Region {
    std::string name;
    std::vector<Vec2> polygon0;       // counter-clockwise, at t = 0
    int tool = -1;                    // moves rigidly with this tool (index into Model::tools)
    int32_t anchor = -1, far = -1;    // two tool nodes far apart: translation and rotation
    double volume_override = 0;       // > 0: replaces the region's own volume (mm^3)
    bool convex = false;
    std::vector<int> groups;          // groups that track this region, in group order
    std::vector<uint8_t> in_tracked;  // per particle: member of one of those groups
    double tracked_mass = 0;          // t = 0 mass of the union of those groups
    std::vector<uint8_t> body_in;     // per body: counts here; empty: every body
    double bodies_mass = 0;           // mass of the counted bodies (mass_fraction's reference)
    bool counts(int32_t body) const { return body_in.empty() || body_in[size_t(body)]; }
  };
  struct Group {
    std::string name;
    std::vector<int32_t> particles;   // sorted particle ids
    std::vector<int> track;           // region indices
    double initial_mass = 0;          // sum of the members' (constant) masses
  };
  std::vector<Region> regions;
  std::vector<Group> groups;
  std::vector<int32_t> first_group;   // per particle: index of its first group, -1 none
  double body_mass = 0;               // total mass of the body particles
  double tolerance = 0;               // point-in-region tolerance (mm)
  bool empty() const { return regions.empty() && groups.empty(); }
};

// Resolves the configuration on the model at t = 0 (particle masses already set, i.e. after the
// Simulation was constructed). Throws InputError "<groups[i]...>: ..." for a group that selects
// no particle.
RegionSet build_region_set(const RegionsConfig& config, const Model& model,
                           const std::vector<std::string>& body_names);

// Current polygon of a region (moved rigidly with its tool: translation of a tool node plus the
// rotation of the tool read from two of its nodes).
std::vector<Vec2> current_polygon(const RegionSet::Region& region, const Model& model);

// ---------------------------------------------------------------- metrics

struct RegionValues {
  double mass = 0;            // t, t = 0 masses of the body particles inside
  double mass_fraction = 0;   // mass / total body mass
  double volume = 0;          // mm^3, the region's own (or its `volume` override)
  double mesh_volume = 0;     // mm^3, volume of the bodies' mesh inside the region
  double fill_ratio = 0;      // mesh_volume / volume
  double mean_density = 0;    // g/cm^3, ∫ρ dV / ∫dV over the mesh inside (0 when no mesh inside)
  // g/cm^3, the mesh-consistent density: each particle's mass spread over its lumped volume
  // (rho_a = m_a / sum_e w_e/3), averaged per triangle and integrated over the mesh inside like
  // mean_density. It rests on the exact particle masses, not on the Gauss-point densities,
  // which a crushed element can make arbitrarily large; over a whole body it integrates to the
  // body's mass (0 when no mesh inside).
  double bulk_density = 0;
  std::vector<double> group_in;  // per group of Region::groups: mass inside / its initial mass
  double others_in = 0;       // others' mass inside / tracked_mass (when tracked)
};

// One pass over the particles and one over the triangles (bounding boxes first).
// `node_mass`: the mass each particle carries in the mesh (Simulation::moving_masses(), which
// adds merged followers to their partner); null: the particle masses.
std::vector<RegionValues> compute_region_metrics(const RegionSet& set, const Model& model,
                                                 const std::vector<Triangle>& triangles,
                                                 const std::vector<StateVec>& gauss_state,
                                                 const std::vector<double>* node_mass = nullptr);

// ---------------------------------------------------------------- output (driver)

// Column names in history.csv order: per region R_mass, R_mass_fraction, R_fill_ratio,
// R_mean_density; per group G and tracked region R: G_in_R; per tracked region: others_in_R.
std::vector<std::string> region_columns(const RegionSet& set);
std::vector<double> region_column_values(const RegionSet& set,
                                         const std::vector<RegionValues>& values);
// summary.json entries {"regions": {...}, "groups": {...}}.
nlohmann::json region_summary(const RegionSet& set, const std::vector<RegionValues>& values);

// What the run driver needs: built from the case (nothing when it has no regions/groups).
class RegionMonitor {
 public:
  RegionMonitor(const CaseConfig& config, const Model& model);
  bool active() const { return !set_.empty(); }
  bool has_groups() const { return !set_.groups.empty(); }
  const RegionSet& set() const { return set_; }
  // ",col,col..." (empty when inactive).
  std::string csv_header() const;
  // ",v,v..." of the current state (empty when inactive).
  // `node_mass` as in compute_region_metrics.
  std::string csv_values(const Model& model, const std::vector<Triangle>& triangles,
                         const std::vector<StateVec>& gauss_state,
                         const std::vector<double>* node_mass = nullptr) const;
  // Adds "regions" and "groups" to a summary.json object (nothing when inactive).
  void add_summary(nlohmann::json& summary, const Model& model,
                   const std::vector<Triangle>& triangles,
                   const std::vector<StateVec>& gauss_state,
                   const std::vector<double>* node_mass = nullptr) const;
  // VTU point field `group`: first group index per particle, -1 none.
  std::vector<double> group_field() const;

 private:
  RegionSet set_;
};

}  // namespace pfem
