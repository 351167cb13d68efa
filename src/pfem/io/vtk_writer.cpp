// VTK XML (.vtu, .pvd) output. Binary arrays are written inline as base64 of
// [uint64 byte count][raw little-endian data], encoded as one continuous stream per array.
#include "pfem/io/vtk_writer.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <memory>
#include <stdexcept>

namespace pfem {
namespace {

#if defined(__BYTE_ORDER__) && (__BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__)
#error "vtk_writer writes raw host-order data and declares LittleEndian; port needed"
#endif

constexpr char kBase64Alphabet[] =
    "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

// Streaming base64 encoder: bytes arrive in arbitrary chunks, at most two are carried over
// between calls, and the text goes to the stream through a fixed-size character buffer.
class Base64Sink {
 public:
  explicit Base64Sink(std::ostream& os) : os_(os) {}
  ~Base64Sink() = default;

  void write(const void* data, std::size_t n) {
    auto* p = static_cast<const unsigned char*>(data);
    // Complete a triple left over from the previous call.
    while (n_pending_ > 0 && n_pending_ < 3 && n > 0) {
      pending_[n_pending_++] = *p++;
      --n;
    }
    if (n_pending_ == 3) {
      emit_triple(pending_);
      n_pending_ = 0;
    }
    while (n >= 3) {
      emit_triple(p);
      p += 3;
      n -= 3;
    }
    for (; n > 0; --n) pending_[n_pending_++] = *p++;
  }

  // Pads the final partial triple and hands everything to the stream.
  void finish() {
    if (n_pending_ > 0) {
      unsigned char b[3] = {pending_[0], n_pending_ > 1 ? pending_[1] : (unsigned char)0, 0};
      const std::uint32_t v = (std::uint32_t(b[0]) << 16) | (std::uint32_t(b[1]) << 8);
      put(kBase64Alphabet[(v >> 18) & 63]);
      put(kBase64Alphabet[(v >> 12) & 63]);
      put(n_pending_ > 1 ? kBase64Alphabet[(v >> 6) & 63] : '=');
      put('=');
      n_pending_ = 0;
    }
    flush();
  }

 private:
  static constexpr std::size_t kBufSize = 1 << 16;
  std::ostream& os_;
  unsigned char pending_[3] = {0, 0, 0};
  int n_pending_ = 0;
  char buf_[kBufSize];
  std::size_t used_ = 0;

  void emit_triple(const unsigned char* b) {
    if (used_ + 4 > kBufSize) flush();
    const std::uint32_t v = (std::uint32_t(b[0]) << 16) | (std::uint32_t(b[1]) << 8) | b[2];
    buf_[used_++] = kBase64Alphabet[(v >> 18) & 63];
    buf_[used_++] = kBase64Alphabet[(v >> 12) & 63];
    buf_[used_++] = kBase64Alphabet[(v >> 6) & 63];
    buf_[used_++] = kBase64Alphabet[v & 63];
  }
  void put(char c) {
    if (used_ + 1 > kBufSize) flush();
    buf_[used_++] = c;
  }
  void flush() {
    os_.write(buf_, static_cast<std::streamsize>(used_));
    used_ = 0;
  }
};

// Collects values of one type in a small block and forwards full blocks to the encoder,
// so arrays that need reshaping (padding, offsets) never exist as a whole in memory.
template <typename T>
class StagedArray {
 public:
  explicit StagedArray(Base64Sink& sink) : sink_(sink) {}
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
  Base64Sink& sink_;
  T block_[kBlock];
  std::size_t n_ = 0;
};

std::string xml_escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

// Writes a whole file to path + ".tmp" and renames it over path, so readers (ParaView polling a
// running simulation) never see a truncated file.
void write_atomically(const std::string& path, const std::function<void(std::ostream&)>& body) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream os;
    // A large stream buffer: the file is written in big sequential chunks.
    std::unique_ptr<char[]> iobuf(new char[1 << 20]);
    os.rdbuf()->pubsetbuf(iobuf.get(), 1 << 20);
    os.open(tmp, std::ios::binary | std::ios::trunc);
    if (!os) {
      throw std::runtime_error("cannot open '" + tmp + "' for writing (output file '" + path +
                               "'): " + std::strerror(errno));
    }
    try {
      body(os);
    } catch (...) {
      os.close();
      std::remove(tmp.c_str());
      throw;
    }
    os.flush();
    const bool ok = static_cast<bool>(os);
    os.close();
    if (!ok || os.fail()) {
      std::remove(tmp.c_str());
      throw std::runtime_error("write error on '" + tmp + "' (output file '" + path + "')");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string reason = std::strerror(errno);
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot rename '" + tmp + "' to '" + path + "': " + reason);
  }
}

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
  Base64Sink sink(os);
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

  write_atomically(path, [&](std::ostream& os) {
    os << "<?xml version=\"1.0\"?>\n"
          "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
          "header_type=\"UInt64\">\n"
          "  <UnstructuredGrid>\n"
          "    <FieldData>\n";
    {
      os << "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" "
            "format=\"binary\">\n        ";
      Base64Sink sink(os);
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
      Base64Sink sink(os);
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
      Base64Sink sink(os);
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
      Base64Sink sink(os);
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
      Base64Sink sink(os);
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
  write_atomically(path_, [&](std::ostream& os) {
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
