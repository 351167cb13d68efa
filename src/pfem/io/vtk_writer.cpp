// VTK XML (.vtu, .pvd) output. Binary arrays are written inline as base64 of
// [uint64 byte count][raw little-endian data], encoded as one continuous stream per array.
#include "pfem/io/vtk_writer.hpp"

#include "pfem/common/text_escape.hpp"
#include "pfem/common/text_file.hpp"
#include "pfem/io/base64.hpp"

#include <cstdint>
#include <cstdio>
#include <memory>
#include <stdexcept>

namespace pfem {
namespace {

#if defined(__BYTE_ORDER__) && (__BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__)
#error "vtk_writer writes raw host-order data and declares LittleEndian; port needed"
#endif

// Collects values of one type in a small block and forwards full blocks to the encoder,
// so arrays that need reshaping (padding, offsets) never exist as a whole in memory.
template <typename T>
class StagedArray {
 public:
  explicit StagedArray(Base64Encoder& sink) : sink_(sink) {}
  void push(T v) {
    block_[n_++] = v;
    if (n_ == kBlock) flush();
  }
  void flush() {
    if (n_ > 0) sink_.write(block_, n_ * sizeof(T));
    n_ = 0;
  }

 private:
  static constexpr std::size_t kBlock = 4096;
  Base64Encoder& sink_;
  T block_[kBlock];
  std::size_t n_ = 0;
};

void check_field(const FieldData& f, std::size_t n_items, const char* where) {
  if (f.n_components < 1) {
    throw std::invalid_argument(std::string(where) + " field '" + f.name +
                                "': n_components must be >= 1, got " +
                                std::to_string(f.n_components));
  }
  const std::size_t expected = n_items * static_cast<std::size_t>(f.n_components);
  if (f.values.size() != expected) {
    throw std::invalid_argument(std::string(where) + " field '" + f.name + "' has " +
                                std::to_string(f.values.size()) + " values, expected " +
                                std::to_string(n_items) + " x " +
                                std::to_string(f.n_components) + " = " +
                                std::to_string(expected));
  }
}

void begin_array(std::ostream& os, const char* indent, const char* type, const std::string& name,
                 int n_components) {
  os << indent << "<DataArray type=\"" << type << "\" Name=\"" << xml_escape(name) << "\"";
  if (n_components > 1) os << " NumberOfComponents=\"" << n_components << "\"";
  os << " format=\"binary\">\n" << indent << "  ";
}

void end_array(std::ostream& os, const char* indent) {
  os << "\n" << indent << "</DataArray>\n";
}

// One Float64 field; 2-component fields gain a zero z so ParaView shows them as vectors.
void write_field(std::ostream& os, const char* indent, const FieldData& f, std::size_t n_items) {
  const int nc_out = f.n_components == 2 ? 3 : f.n_components;
  begin_array(os, indent, "Float64", f.name, nc_out);
  Base64Encoder sink(os);
  const std::uint64_t nbytes = n_items * static_cast<std::uint64_t>(nc_out) * sizeof(double);
  sink.write(&nbytes, sizeof nbytes);
  if (f.n_components == 2) {
    auto staged = std::make_unique<StagedArray<double>>(sink);
    for (std::size_t i = 0; i < n_items; ++i) {
      staged->push(f.values[2 * i]);
      staged->push(f.values[2 * i + 1]);
      staged->push(0.0);
    }
    staged->flush();
  } else {
    sink.write(f.values.data(), f.values.size() * sizeof(double));
  }
  sink.finish();
  end_array(os, indent);
}

}  // namespace

void write_vtu(const std::string& path, const VtuSnapshot& snap) {
  if (snap.points == nullptr) throw std::invalid_argument("write_vtu('" + path + "'): no points");
  static const std::vector<Triangle> kNoTriangles;
  const std::vector<Vec2>& pts = *snap.points;
  const std::vector<Triangle>& tris = snap.triangles ? *snap.triangles : kNoTriangles;
  const std::size_t n_points = pts.size();
  const std::size_t n_tri = tris.size();
  const std::size_t n_cells = n_tri + snap.vertex_cells.size();

  // Validate everything before touching the file system.
  for (const auto& f : snap.point_fields) check_field(f, n_points, "point");
  for (const auto& f : snap.cell_fields) check_field(f, n_cells, "cell");
  for (const Triangle& t : tris) {
    for (int32_t v : t) {
      if (v < 0 || static_cast<std::size_t>(v) >= n_points) {
        throw std::invalid_argument("write_vtu('" + path + "'): triangle vertex index " +
                                    std::to_string(v) + " out of range");
      }
    }
  }
  for (int32_t v : snap.vertex_cells) {
    if (v < 0 || static_cast<std::size_t>(v) >= n_points) {
      throw std::invalid_argument("write_vtu('" + path + "'): vertex cell index " +
                                  std::to_string(v) + " out of range");
    }
  }

  write_file_atomic(path, [&](std::ostream& os) {
    os << "<?xml version=\"1.0\"?>\n"
          "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
          "header_type=\"UInt64\">\n"
          "  <UnstructuredGrid>\n"
          "    <FieldData>\n";
    {
      os << "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" "
            "format=\"binary\">\n        ";
      Base64Encoder sink(os);
      const std::uint64_t nbytes = sizeof(double);
      sink.write(&nbytes, sizeof nbytes);
      sink.write(&snap.time, sizeof(double));
      sink.finish();
      end_array(os, "      ");
    }
    os << "    </FieldData>\n"
       << "    <Piece NumberOfPoints=\"" << n_points << "\" NumberOfCells=\"" << n_cells
       << "\">\n";

    const char* ind = "        ";
    os << "      <PointData>\n";
    for (const auto& f : snap.point_fields) write_field(os, ind, f, n_points);
    os << "      </PointData>\n";
    os << "      <CellData>\n";
    for (const auto& f : snap.cell_fields) write_field(os, ind, f, n_cells);
    os << "      </CellData>\n";

    os << "      <Points>\n";
    {
      begin_array(os, ind, "Float64", "Points", 3);
      Base64Encoder sink(os);
      const std::uint64_t nbytes = n_points * 3 * sizeof(double);
      sink.write(&nbytes, sizeof nbytes);
      auto staged = std::make_unique<StagedArray<double>>(sink);
      for (const Vec2& p : pts) {
        staged->push(p.x());
        staged->push(p.y());
        staged->push(0.0);
      }
      staged->flush();
      sink.finish();
      end_array(os, ind);
    }
    os << "      </Points>\n";

    os << "      <Cells>\n";
    {
      begin_array(os, ind, "Int64", "connectivity", 1);
      Base64Encoder sink(os);
      const std::uint64_t nbytes = (3 * n_tri + snap.vertex_cells.size()) * sizeof(std::int64_t);
      sink.write(&nbytes, sizeof nbytes);
      auto staged = std::make_unique<StagedArray<std::int64_t>>(sink);
      for (const Triangle& t : tris)
        for (int32_t v : t) staged->push(v);
      for (int32_t v : snap.vertex_cells) staged->push(v);
      staged->flush();
      sink.finish();
      end_array(os, ind);
    }
    {
      begin_array(os, ind, "Int64", "offsets", 1);
      Base64Encoder sink(os);
      const std::uint64_t nbytes = n_cells * sizeof(std::int64_t);
      sink.write(&nbytes, sizeof nbytes);
      auto staged = std::make_unique<StagedArray<std::int64_t>>(sink);
      std::int64_t end = 0;
      for (std::size_t i = 0; i < n_tri; ++i) staged->push(end += 3);
      for (std::size_t i = 0; i < snap.vertex_cells.size(); ++i) staged->push(end += 1);
      staged->flush();
      sink.finish();
      end_array(os, ind);
    }
    {
      begin_array(os, ind, "UInt8", "types", 1);
      Base64Encoder sink(os);
      const std::uint64_t nbytes = n_cells;
      sink.write(&nbytes, sizeof nbytes);
      auto staged = std::make_unique<StagedArray<std::uint8_t>>(sink);
      for (std::size_t i = 0; i < n_tri; ++i) staged->push(5);  // VTK_TRIANGLE
      for (std::size_t i = 0; i < snap.vertex_cells.size(); ++i) staged->push(1);  // VTK_VERTEX
      staged->flush();
      sink.finish();
      end_array(os, ind);
    }
    os << "      </Cells>\n"
          "    </Piece>\n"
          "  </UnstructuredGrid>\n"
          "</VTKFile>\n";
  });
}

PvdCollection::PvdCollection(std::string pvd_path) : path_(std::move(pvd_path)) {}

void PvdCollection::add(double time, const std::string& vtu_relative_path) {
  entries_.emplace_back(time, vtu_relative_path);
  write();
}

void PvdCollection::write() const {
  write_file_atomic(path_, [&](std::ostream& os) {
    os << "<?xml version=\"1.0\"?>\n"
          "<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n"
          "  <Collection>\n";
    char t[64];
    for (const auto& [time, file] : entries_) {
      std::snprintf(t, sizeof t, "%.10g", time);
      os << "    <DataSet timestep=\"" << t << "\" group=\"\" part=\"0\" file=\""
         << xml_escape(file) << "\"/>\n";
    }
    os << "  </Collection>\n"
          "</VTKFile>\n";
  });
}

}  // namespace pfem
