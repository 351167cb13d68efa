// Output requests of a case: VTU/PNG frames, probes and the progress line (docs/case-file.md,
// output). The driver (driver/run_driver.cpp) acts on them.
#pragma once
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "pfem/config/model_config.hpp"

namespace pfem {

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

struct OutputConfig {
  int every = 1;                              // write VTU/PNG every N increments (and at the end)
  bool vtu = true;
  bool png = false;
  PngConfig png_options;
  std::vector<ProbeConfig> probes;
  bool progress = true;                       // progress line on stderr
};

}  // namespace pfem
