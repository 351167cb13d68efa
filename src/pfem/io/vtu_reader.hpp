// Reading back what io/vtk_writer.hpp writes: .vtu frames and the .pvd time collection.
#pragma once
#include "pfem/common/types.hpp"

#include <map>
#include <string>
#include <vector>

namespace pfem {

// One .vtu frame as io/vtk_writer.cpp writes it (binary base64 arrays with a UInt64 header; ASCII
// arrays are read too): points (z dropped), triangles, vertex cells and point fields.
struct VtuFrame {
  double time = 0;                           // field data TimeValue (0 if absent)
  std::vector<Vec2> points;
  std::vector<Triangle> triangles;           // VTK_TRIANGLE cells
  std::vector<int32_t> vertex_cells;         // VTK_VERTEX cells (free particles, tool nodes)
  struct Field {
    int n_components = 1;
    std::vector<double> values;              // n_points x n_components
  };
  std::map<std::string, Field> point_fields;
  // Nodal scalar by name: the field itself, or the Euclidean norm of a 2/3-component vector.
  // Returns false if there is no such field or it is a tensor.
  bool scalar(const std::string& name, std::vector<double>& out) const;
};

// Throws InputError "<path>: ..." for a missing file or a file it cannot make sense of.
VtuFrame read_vtu(const std::string& path);

// The TimeValue of a .vtu file, read from its first 8 KiB only (NaN when not found there or the
// file cannot be read): cheap enough to order a folder of frames.
double read_vtu_time(const std::string& path);

struct PvdEntry {
  double time = 0;
  std::string file;                          // as written in the .pvd (relative to its folder)
};
// The data sets of a .pvd collection, sorted by time (stable); throws InputError when the file
// cannot be read.
std::vector<PvdEntry> read_pvd(const std::string& path);

}  // namespace pfem
