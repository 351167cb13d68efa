// ParaView output: VTK XML unstructured grid (.vtu) per output step and a .pvd collection.
#pragma once
#include "pfem/common/types.hpp"

#include <string>
#include <vector>

namespace pfem {

// A field given per point (or per cell): n_items x n_components values, row-major.
// n_components: 1 scalar, 2 or 3 vector (2 is written padded to 3), 9 tensor.
struct FieldData {
  std::string name;
  int n_components = 1;
  std::vector<double> values;
};

struct VtuSnapshot {
  const std::vector<Vec2>* points = nullptr;          // written with z = 0
  const std::vector<Triangle>* triangles = nullptr;   // VTK_TRIANGLE cells
  std::vector<int32_t> vertex_cells;                  // particles shown as VTK_VERTEX cells (free ones)
  std::vector<FieldData> point_fields;
  std::vector<FieldData> cell_fields;                 // per triangle, then per vertex cell
  double time = 0;
};

// Writes a binary (base64-encoded, inline) .vtu file; written to a temporary name first and
// renamed, so a reader never sees a half-written file. Throws std::runtime_error on I/O failure.
void write_vtu(const std::string& path, const VtuSnapshot& snapshot);

// A ParaView .pvd time collection; rewritten (atomically) after each add() so it is always valid.
class PvdCollection {
 public:
  explicit PvdCollection(std::string pvd_path);
  void add(double time, const std::string& vtu_relative_path);

 private:
  std::string path_;
  std::vector<std::pair<double, std::string>> entries_;
  void write() const;
};

}  // namespace pfem
