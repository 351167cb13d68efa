// Case-file sections `regions`, `groups` and `layers` (docs/case-file.md): control volumes and
// Lagrangian particle sets for the PM process metrics of SPEC §7 (mass in the die or the shoe,
// fill ratio, transfer index per zone, mean density in a region). The metrics themselves are
// computed by analysis/regions.hpp.
#pragma once
#include "pfem/io/case.hpp"

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace pfem {

namespace json_reader {
class Node;
}

// A control volume: a closed polygon (stored counter-clockwise) given at t = 0, fixed or moving
// rigidly with a tool.
struct RegionConfig {
  std::string name;
  std::string json_path;                  // "regions[i]"
  std::vector<Vec2> polygon;              // counter-clockwise; a rectangle as its 4 corners
  std::string moves_with;                 // tool name; empty: the region is fixed
  int tool = -1;                          // index into CaseConfig::tools, -1 when fixed
  std::optional<double> volume;           // mm^3: replaces the region's own volume in fill_ratio
  std::vector<int> bodies;                // indices into CaseConfig::bodies; empty: every body
};

// A set of body particles fixed at t = 0. Membership: all given criteria hold, i.e. the
// geometric selection (if any) AND membership of at least one of `of_groups` (if any).
// Layer groups (from `layers`) carry a band instead of a selection.
struct GroupConfig {
  std::string name;
  std::string json_path;                  // "groups[i]" or "layers"
  std::optional<Selection> select;        // the usual selection syntax
  std::vector<int> of_groups;             // indices of earlier groups (union of them)
  std::vector<int> track;                 // indices of regions where the group's mass is followed
  int layer = -1;                         // band index (0 = lowest) of a layer group, else -1
};

// `layers`: equal bands of a body at t = 0 (the coloured layers of the die-filling case, §7.1).
struct LayersConfig {
  std::string json_path = "layers";
  int body = -1;                          // index into CaseConfig::bodies
  int axis = 1;                           // "direction": x (0) or y (1)
  int count = 0;                          // number of bands
  double thickness = 0;                   // "thickness" (mm), or 0 when "count" was given
  // Bands start at `origin`, the lowest coordinate of the body outline along the axis, and cover
  // `extent` (its span): count bands of extent/count, or ceil(extent/thickness) bands of
  // `thickness` (the last one thinner). For a body read from a .msh file both are NaN here and
  // are taken from its particles when the model is built ("count" only).
  double origin = 0, extent = 0;
};

struct RegionsConfig {
  std::vector<RegionConfig> regions;
  std::optional<LayersConfig> layers;
  // layer1..layerN first (when `layers` is given), then the entries of `groups` in order. The
  // position in this list is the group's index (VTU field `group`).
  std::vector<GroupConfig> groups;
  bool empty() const { return regions.empty() && groups.empty(); }
};

// Parses `regions`, `layers` and `groups` of the case (those present) into a RegionsConfig and
// mirrors them into the resolved case. `parse_selection(parent, key)` reads the selection object
// parent[key] with the case file's selection rules (io/case.cpp). Needs c.bodies, c.tools and
// c.output.probes (names are checked against the history columns they would collide with).
// Returns null when none of the three sections is present. Throws InputError naming the path.
using SelectionParser = std::function<Selection(json_reader::Node& parent, const std::string& key)>;
std::shared_ptr<const RegionsConfig> parse_regions_config(json_reader::Node& root,
                                                          const CaseConfig& c,
                                                          const SelectionParser& parse_selection);

}  // namespace pfem
