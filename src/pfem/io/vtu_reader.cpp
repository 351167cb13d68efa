// Reading back the VTK XML files io/vtk_writer.cpp writes: a small scan of the XML (no full
// parser: the files are ours), arrays decoded with io/base64.
#include "pfem/io/vtu_reader.hpp"

#include "pfem/common/text_escape.hpp"
#include "pfem/common/text_file.hpp"
#include "pfem/io/base64.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

namespace pfem {

namespace {

// ---------------------------------------------------------------- small XML scanning

// Value of attribute `name` in the tag text `tag` ("" if absent), entities decoded.
std::string xml_attr(const std::string& tag, const std::string& name) {
  for (std::size_t at = 0; (at = tag.find(name + "=\"", at)) != std::string::npos; ++at) {
    if (at > 0 && !std::isspace(static_cast<unsigned char>(tag[at - 1]))) continue;
    const std::size_t v0 = at + name.size() + 2, v1 = tag.find('"', v0);
    if (v1 == std::string::npos) return "";
    return xml_unescape(tag.substr(v0, v1 - v0));
  }
  return "";
}

template <class T>
void append_as_double(const unsigned char* p, std::size_t count, std::vector<double>& out) {
  for (std::size_t i = 0; i < count; ++i) {
    T v;
    std::memcpy(&v, p + i * sizeof(T), sizeof(T));
    out.push_back(static_cast<double>(v));
  }
}

// The values of one <DataArray> as doubles.
std::vector<double> data_array_values(const std::string& text, const std::string& tag,
                                      std::size_t body0, std::size_t body1, bool header64,
                                      const std::string& where) {
  const std::string type = xml_attr(tag, "type"), format = xml_attr(tag, "format");
  std::vector<double> out;
  if (format == "ascii") {
    std::istringstream is(text.substr(body0, body1 - body0));
    double v;
    while (is >> v) out.push_back(v);
    return out;
  }
  if (format != "binary")
    throw InputError(where + ": DataArray format '" + format + "' is not supported (binary or ascii)");
  const std::vector<unsigned char> bytes = base64_decode(text, body0, body1, where);
  const std::size_t hsize = header64 ? 8 : 4;
  if (bytes.size() < hsize) throw InputError(where + ": DataArray without its size header");
  std::uint64_t nbytes = 0;
  if (header64) {
    std::memcpy(&nbytes, bytes.data(), 8);
  } else {
    std::uint32_t n32 = 0;
    std::memcpy(&n32, bytes.data(), 4);
    nbytes = n32;
  }
  if (bytes.size() < hsize + nbytes) throw InputError(where + ": DataArray shorter than its header says");
  const unsigned char* p = bytes.data() + hsize;
  auto take = [&](auto tag_value) {
    using T = decltype(tag_value);
    append_as_double<T>(p, nbytes / sizeof(T), out);
  };
  if (type == "Float64") take(double{});
  else if (type == "Float32") take(float{});
  else if (type == "Int64") take(std::int64_t{});
  else if (type == "UInt64") take(std::uint64_t{});
  else if (type == "Int32") take(std::int32_t{});
  else if (type == "UInt32") take(std::uint32_t{});
  else if (type == "Int16") take(std::int16_t{});
  else if (type == "UInt16") take(std::uint16_t{});
  else if (type == "Int8") take(std::int8_t{});
  else if (type == "UInt8") take(std::uint8_t{});
  else throw InputError(where + ": DataArray type '" + type + "' is not supported");
  return out;
}

}  // namespace

bool VtuFrame::scalar(const std::string& name, std::vector<double>& out) const {
  const auto it = point_fields.find(name);
  if (it == point_fields.end()) return false;
  const Field& f = it->second;
  if (f.n_components == 1) {
    out = f.values;
    return true;
  }
  if (f.n_components > 3) return false;
  out.assign(points.size(), 0.0);
  for (std::size_t i = 0; i < points.size(); ++i) {
    double s = 0;
    for (int c = 0; c < f.n_components; ++c) s += f.values[i * f.n_components + c] * f.values[i * f.n_components + c];
    out[i] = std::sqrt(s);
  }
  return true;
}

VtuFrame read_vtu(const std::string& path) {
  const std::string text = read_text_file(path, "VTU file");
  if (text.find("<VTKFile") == std::string::npos || text.find("UnstructuredGrid") == std::string::npos)
    throw InputError(path + ": not a VTK XML unstructured grid");
  const std::size_t vtkfile = text.find("<VTKFile");
  const std::string head = text.substr(vtkfile, text.find('>', vtkfile) - vtkfile);
  if (!xml_attr(head, "compressor").empty())
    throw InputError(path + ": compressed VTU files are not supported");
  const bool header64 = xml_attr(head, "header_type") == "UInt64";
  const std::size_t piece = text.find("<Piece");
  if (piece == std::string::npos) throw InputError(path + ": no <Piece>");
  const std::string piece_tag = text.substr(piece, text.find('>', piece) - piece);
  const long long n_points = std::atoll(xml_attr(piece_tag, "NumberOfPoints").c_str());
  // Section of the file each array is in.
  auto section_of = [&](std::size_t at) -> std::string {
    std::string best;
    std::size_t best_pos = 0;
    for (const char* s : {"<FieldData", "<PointData", "<CellData", "<Points", "<Cells"}) {
      const std::size_t p = text.rfind(s, at);
      if (p == std::string::npos) continue;
      const std::string close = std::string("</") + (s + 1);
      const std::size_t c = text.find(close, p);
      if (c != std::string::npos && c < at) continue;  // that section already ended
      if (p >= best_pos) best_pos = p, best = s + 1;
    }
    return best;
  };
  VtuFrame f;
  std::vector<double> connectivity, offsets, types;
  for (std::size_t at = 0; (at = text.find("<DataArray", at)) != std::string::npos;) {
    const std::size_t tag_end = text.find('>', at);
    if (tag_end == std::string::npos) throw InputError(path + ": unterminated <DataArray>");
    const std::string tag = text.substr(at, tag_end - at);
    const std::string name = xml_attr(tag, "Name");
    const std::size_t body1 = text.find("</DataArray>", tag_end);
    if (body1 == std::string::npos) throw InputError(path + ": unterminated DataArray '" + name + "'");
    const std::string where = path + ": array '" + name + "'";
    const std::string section = section_of(at);
    std::vector<double> values = data_array_values(text, tag, tag_end + 1, body1, header64, where);
    const int nc = std::max(1, std::atoi(xml_attr(tag, "NumberOfComponents").c_str()));
    if (section == "FieldData" && name == "TimeValue" && !values.empty()) {
      f.time = values[0];
    } else if (section == "Points") {
      if (values.size() != static_cast<std::size_t>(n_points) * nc)
        throw InputError(where + ": " + std::to_string(values.size()) + " values for " +
                         std::to_string(n_points) + " points");
      for (long long i = 0; i < n_points; ++i) f.points.emplace_back(values[i * nc], nc > 1 ? values[i * nc + 1] : 0.0);
    } else if (section == "Cells") {
      if (name == "connectivity") connectivity = std::move(values);
      else if (name == "offsets") offsets = std::move(values);
      else if (name == "types") types = std::move(values);
    } else if (section == "PointData") {
      if (values.size() != static_cast<std::size_t>(n_points) * nc)
        throw InputError(where + ": " + std::to_string(values.size()) + " values for " +
                         std::to_string(n_points) + " points x " + std::to_string(nc));
      f.point_fields[name] = VtuFrame::Field{nc, std::move(values)};
    }
    at = body1;
  }
  if (f.points.size() != static_cast<std::size_t>(n_points)) throw InputError(path + ": no <Points>");
  if (offsets.size() != types.size()) throw InputError(path + ": cell offsets and types differ in length");
  std::size_t begin = 0;
  for (std::size_t c = 0; c < types.size(); ++c) {
    const auto end = static_cast<std::size_t>(offsets[c]);
    if (end < begin || end > connectivity.size()) throw InputError(path + ": bad cell offsets");
    auto vertex = [&](std::size_t k) {
      const double v = connectivity[k];
      if (v < 0 || v >= static_cast<double>(n_points)) throw InputError(path + ": cell vertex out of range");
      return static_cast<int32_t>(v);
    };
    if (types[c] == 5 && end - begin == 3) f.triangles.push_back({vertex(begin), vertex(begin + 1), vertex(begin + 2)});
    else if (types[c] == 1 && end - begin == 1) f.vertex_cells.push_back(vertex(begin));
    begin = end;
  }
  return f;
}

double read_vtu_time(const std::string& path) {
  std::ifstream is(path, std::ios::binary);
  std::string head(8192, '\0');
  is.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(is.gcount()));
  // The writer puts the TimeValue array first; decode just that one.
  const std::size_t at = head.find("Name=\"TimeValue\"");
  if (at == std::string::npos) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t b0 = head.find('>', at) + 1, b1 = head.find("</DataArray>", at);
  const std::size_t tag0 = head.rfind("<DataArray", at);
  try {
    if (b1 != std::string::npos) {
      const auto v = data_array_values(head, head.substr(tag0, b0 - tag0), b0, b1,
                                       head.find("header_type=\"UInt64\"") != std::string::npos,
                                       path);
      if (!v.empty()) return v[0];
    }
  } catch (const InputError&) {
  }
  return std::numeric_limits<double>::quiet_NaN();
}

std::vector<PvdEntry> read_pvd(const std::string& path) {
  const std::string text = read_text_file(path, "PVD file");
  std::vector<PvdEntry> out;
  for (std::size_t at = 0; (at = text.find("<DataSet", at)) != std::string::npos; ++at) {
    const std::string tag = text.substr(at, text.find('>', at) - at);
    PvdEntry e;
    e.time = std::strtod(xml_attr(tag, "timestep").c_str(), nullptr);
    e.file = xml_attr(tag, "file");
    if (!e.file.empty()) out.push_back(e);
  }
  std::stable_sort(out.begin(), out.end(), [](const PvdEntry& a, const PvdEntry& b) { return a.time < b.time; });
  return out;
}

}  // namespace pfem
