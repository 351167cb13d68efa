// PNG pictures of a scalar field over the particle mesh, with a colour bar (cairo).
#pragma once
#include "pfem/common/types.hpp"

#include <optional>
#include <string>
#include <vector>

namespace pfem {

struct PngOptions {
  int width = 900, height = 700;
  std::string title;                          // printed at the top (e.g. "t = 0.25 s")
  std::string field_label;                    // colour-bar label (e.g. "von Mises [MPa]")
  std::optional<std::array<double, 2>> range; // colour range; default min/max of the field
  bool show_mesh = true;                      // draw triangle edges thinly
  std::vector<std::vector<Vec2>> outlines;    // extra polylines to draw (rigid tools, later)
};

// Draws every triangle filled with the linearly interpolated nodal field (Gouraud-like via
// cairo mesh patterns), free particles as dots, equal aspect ratio, colour bar with ticks.
// Throws std::runtime_error if the file cannot be written.
void write_field_png(const std::string& path, const std::vector<Vec2>& points,
                     const std::vector<Triangle>& triangles, const std::vector<double>& nodal_field,
                     const std::vector<int32_t>& free_particles, const PngOptions& options);

}  // namespace pfem
