// Tests of the output stage: .vtu/.pvd files are parsed back, PNGs are read back with cairo.
#include "pfem/io/png_snapshot.hpp"
#include "pfem/io/vtk_writer.hpp"

#include <cairo.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

namespace fs = std::filesystem;
using namespace pfem;

namespace {

fs::path scratch_dir() {
  fs::path d = fs::temp_directory_path() / ("pfem_test_io_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream is(p, std::ios::binary);
  std::stringstream ss;
  ss << is.rdbuf();
  return ss.str();
}

std::vector<uint8_t> base64_decode(const std::string& text) {
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  std::vector<uint8_t> out;
  uint32_t acc = 0;
  int bits = 0;
  for (char c : text) {
    if (c == '=') break;
    const int v = value(c);
    if (v < 0) continue;  // whitespace
    acc = (acc << 6) | static_cast<uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<uint8_t>((acc >> bits) & 0xff));
    }
  }
  return out;
}

// A DataArray found by its Name attribute: the opening tag and the decoded payload (without
// the uint64 header, which is checked here against the payload size).
struct Array {
  std::string tag;
  std::vector<uint8_t> bytes;
};

Array find_array(const std::string& xml, const std::string& name) {
  Array a;
  const std::string key = "Name=\"" + name + "\"";
  const auto at = xml.find(key);
  EXPECT_NE(at, std::string::npos) << "no DataArray named " << name;
  if (at == std::string::npos) return a;
  const auto tag_begin = xml.rfind('<', at);
  const auto tag_end = xml.find('>', at);
  const auto data_end = xml.find("</DataArray>", tag_end);
  a.tag = xml.substr(tag_begin, tag_end - tag_begin + 1);
  std::vector<uint8_t> raw = base64_decode(xml.substr(tag_end + 1, data_end - tag_end - 1));
  EXPECT_GE(raw.size(), 8u);
  if (raw.size() < 8) return a;
  uint64_t header;
  std::memcpy(&header, raw.data(), 8);
  EXPECT_EQ(header, raw.size() - 8) << "byte-count header of " << name;
  a.bytes.assign(raw.begin() + 8, raw.end());
  return a;
}

template <typename T>
std::vector<T> as(const Array& a) {
  EXPECT_EQ(a.bytes.size() % sizeof(T), 0u);
  std::vector<T> v(a.bytes.size() / sizeof(T));
  if (!v.empty()) std::memcpy(v.data(), a.bytes.data(), v.size() * sizeof(T));
  return v;
}

std::string attribute(const std::string& tag, const std::string& name) {
  const std::string key = name + "=\"";
  const auto at = tag.find(key);
  if (at == std::string::npos) return "";
  const auto b = at + key.size();
  return tag.substr(b, tag.find('"', b) - b);
}

// Square [0,1]^2 as two triangles, plus one free particle shown as a vertex cell.
struct SmallMesh {
  std::vector<Vec2> points{{0, 0}, {1, 0}, {1, 1}, {0, 1}, {2, 0.5}};
  std::vector<Triangle> triangles{{0, 1, 2}, {0, 2, 3}};
};

}  // namespace

TEST(VtuWriter, RoundTripOfMeshAndFields) {
  const fs::path dir = scratch_dir();
  const std::string path = (dir / "mesh.vtu").string();
  SmallMesh m;
  VtuSnapshot snap;
  snap.points = &m.points;
  snap.triangles = &m.triangles;
  snap.vertex_cells = {4};
  snap.time = 0.125;

  FieldData scalar{"pressure", 1, {1.5, -2.0, 3.25, 4.0, 1e-300}};
  FieldData vec{"velocity", 2, {}};
  FieldData ten{"stress", 9, {}};
  for (int i = 0; i < 5; ++i) {
    vec.values.push_back(10.0 * i + 1);
    vec.values.push_back(-10.0 * i - 2);
    for (int c = 0; c < 9; ++c) ten.values.push_back(100.0 * i + c + 0.5);
  }
  FieldData cell{"material", 1, {7, 8, 9}};  // 2 triangles + 1 vertex cell
  snap.point_fields = {scalar, vec, ten};
  snap.cell_fields = {cell};

  write_vtu(path, snap);
  ASSERT_TRUE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".tmp"));

  const std::string xml = slurp(path);
  EXPECT_NE(xml.find("type=\"UnstructuredGrid\""), std::string::npos);
  EXPECT_NE(xml.find("version=\"1.0\""), std::string::npos);
  EXPECT_NE(xml.find("byte_order=\"LittleEndian\""), std::string::npos);
  EXPECT_NE(xml.find("header_type=\"UInt64\""), std::string::npos);
  EXPECT_NE(xml.find("NumberOfPoints=\"5\""), std::string::npos);
  EXPECT_NE(xml.find("NumberOfCells=\"3\""), std::string::npos);

  // Time as field data.
  EXPECT_EQ(as<double>(find_array(xml, "TimeValue")), std::vector<double>{0.125});

  // Points padded with z = 0.
  const Array pts = find_array(xml, "Points");
  EXPECT_EQ(attribute(pts.tag, "NumberOfComponents"), "3");
  EXPECT_EQ(attribute(pts.tag, "type"), "Float64");
  const auto xyz = as<double>(pts);
  ASSERT_EQ(xyz.size(), 15u);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(xyz[3 * i], m.points[i].x());
    EXPECT_EQ(xyz[3 * i + 1], m.points[i].y());
    EXPECT_EQ(xyz[3 * i + 2], 0.0);
  }

  const Array s = find_array(xml, "pressure");
  EXPECT_EQ(attribute(s.tag, "type"), "Float64");
  EXPECT_EQ(as<double>(s), scalar.values);

  const Array v = find_array(xml, "velocity");
  EXPECT_EQ(attribute(v.tag, "NumberOfComponents"), "3");
  const auto vv = as<double>(v);
  ASSERT_EQ(vv.size(), 15u);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(vv[3 * i], vec.values[2 * i]);
    EXPECT_EQ(vv[3 * i + 1], vec.values[2 * i + 1]);
    EXPECT_EQ(vv[3 * i + 2], 0.0);
  }

  const Array t = find_array(xml, "stress");
  EXPECT_EQ(attribute(t.tag, "NumberOfComponents"), "9");
  EXPECT_EQ(as<double>(t), ten.values);

  const Array c = find_array(xml, "material");
  EXPECT_EQ(as<double>(c), cell.values);
  // The cell field sits in CellData, the point fields in PointData.
  EXPECT_GT(xml.find("Name=\"material\""), xml.find("<CellData>"));
  EXPECT_LT(xml.find("Name=\"material\""), xml.find("</CellData>"));
  EXPECT_LT(xml.find("Name=\"stress\""), xml.find("</PointData>"));

  const Array conn = find_array(xml, "connectivity");
  EXPECT_EQ(attribute(conn.tag, "type"), "Int64");
  EXPECT_EQ(as<int64_t>(conn), (std::vector<int64_t>{0, 1, 2, 0, 2, 3, 4}));
  const Array offs = find_array(xml, "offsets");
  EXPECT_EQ(attribute(offs.tag, "type"), "Int64");
  EXPECT_EQ(as<int64_t>(offs), (std::vector<int64_t>{3, 6, 7}));
  const Array types = find_array(xml, "types");
  EXPECT_EQ(attribute(types.tag, "type"), "UInt8");
  EXPECT_EQ(types.bytes, (std::vector<uint8_t>{5, 5, 1}));

  fs::remove_all(dir);
}

// Enough points to cross the encoder's internal block and buffer boundaries.
TEST(VtuWriter, LargeArraysSurviveChunking) {
  const fs::path dir = scratch_dir();
  const std::string path = (dir / "big.vtu").string();
  const int n = 30011;
  std::vector<Vec2> pts(n);
  FieldData f{"f", 1, std::vector<double>(n)};
  FieldData g{"g", 2, std::vector<double>(2 * n)};
  for (int i = 0; i < n; ++i) {
    pts[i] = Vec2(0.001 * i, std::sin(i));
    f.values[i] = std::cos(0.1 * i);
    g.values[2 * i] = i;
    g.values[2 * i + 1] = -i;
  }
  VtuSnapshot snap;
  snap.points = &pts;
  snap.point_fields = {f, g};
  write_vtu(path, snap);
  const std::string xml = slurp(path);
  EXPECT_EQ(as<double>(find_array(xml, "f")), f.values);
  const auto gv = as<double>(find_array(xml, "g"));
  ASSERT_EQ(gv.size(), 3u * n);
  for (int i = 0; i < n; i += 997) {
    EXPECT_EQ(gv[3 * i], i);
    EXPECT_EQ(gv[3 * i + 1], -i);
    EXPECT_EQ(gv[3 * i + 2], 0.0);
  }
  const auto xyz = as<double>(find_array(xml, "Points"));
  ASSERT_EQ(xyz.size(), 3u * n);
  EXPECT_EQ(xyz[3 * (n - 1) + 1], pts[n - 1].y());
  fs::remove_all(dir);
}

TEST(VtuWriter, SizeMismatchThrowsInvalidArgument) {
  const fs::path dir = scratch_dir();
  SmallMesh m;
  VtuSnapshot snap;
  snap.points = &m.points;
  snap.triangles = &m.triangles;
  snap.point_fields = {{"short_field", 2, {1, 2, 3}}};
  try {
    write_vtu((dir / "bad.vtu").string(), snap);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("short_field"), std::string::npos);
  }
  // A cell field must cover triangles and vertex cells.
  snap.point_fields.clear();
  snap.vertex_cells = {4};
  snap.cell_fields = {{"cellf", 1, {1, 2}}};
  EXPECT_THROW(write_vtu((dir / "bad.vtu").string(), snap), std::invalid_argument);
  EXPECT_FALSE(fs::exists(dir / "bad.vtu"));
  EXPECT_FALSE(fs::exists(dir / "bad.vtu.tmp"));
  fs::remove_all(dir);
}

TEST(VtuWriter, UnwritablePathThrowsRuntimeError) {
  SmallMesh m;
  VtuSnapshot snap;
  snap.points = &m.points;
  snap.triangles = &m.triangles;
  try {
    write_vtu("/nonexistent_dir/x.vtu", snap);
    FAIL() << "expected std::runtime_error";
  } catch (const std::invalid_argument&) {
    FAIL() << "wrong exception type";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent_dir/x.vtu"), std::string::npos);
  }
}

TEST(PvdCollection, ListsEntriesInOrder) {
  const fs::path dir = scratch_dir();
  const std::string path = (dir / "run.pvd").string();
  PvdCollection pvd(path);
  pvd.add(0.0, "vtu/step_0000.vtu");
  pvd.add(0.0012345678901, "vtu/step_0001.vtu");
  pvd.add(2.5, "vtu/step_0002.vtu");
  EXPECT_FALSE(fs::exists(path + ".tmp"));

  const std::string xml = slurp(path);
  EXPECT_NE(xml.find("type=\"Collection\""), std::string::npos);
  std::vector<std::string> lines;
  std::istringstream is(xml);
  for (std::string line; std::getline(is, line);)
    if (line.find("<DataSet") != std::string::npos) lines.push_back(line);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(attribute(lines[0], "timestep"), "0");
  EXPECT_EQ(attribute(lines[0], "file"), "vtu/step_0000.vtu");
  EXPECT_EQ(attribute(lines[1], "timestep"), "0.00123456789");
  EXPECT_EQ(attribute(lines[1], "file"), "vtu/step_0001.vtu");
  EXPECT_EQ(attribute(lines[2], "timestep"), "2.5");
  EXPECT_EQ(attribute(lines[2], "file"), "vtu/step_0002.vtu");
  EXPECT_NE(xml.find("</VTKFile>"), std::string::npos);
  fs::remove_all(dir);
}

namespace {

struct Pixel {
  int r, g, b, a;
};

Pixel pixel_at(cairo_surface_t* s, int x, int y) {
  const unsigned char* data = cairo_image_surface_get_data(s);
  const int stride = cairo_image_surface_get_stride(s);
  uint32_t p;
  std::memcpy(&p, data + y * stride + 4 * x, 4);
  const int a = cairo_image_surface_get_format(s) == CAIRO_FORMAT_ARGB32 ? int(p >> 24) : 255;
  return {int((p >> 16) & 255), int((p >> 8) & 255), int(p & 255), a};
}

// Square [-1,1]^2 as a fan of four triangles around the centre node; the top triangle has
// value 1 at all its nodes, the bottom corners are 0.
struct FanMesh {
  std::vector<Vec2> points{{-1, -1}, {1, -1}, {1, 1}, {-1, 1}, {0, 0}};
  std::vector<Triangle> triangles{{0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4}};
  std::vector<double> field{0, 0, 1, 1, 1};
};

// The fan is centred in the left 80 % of the picture: a point straight above the centre node
// lies well inside the top triangle (world |x| < y), whose colour is the top of the map.
Pixel top_triangle_pixel(cairo_surface_t* s, const PngOptions& opt) {
  const int cx = static_cast<int>(0.4 * opt.width);
  const int cy = opt.height / 2 - static_cast<int>(0.25 * std::min(0.4 * opt.width, 0.5 * opt.height));
  return pixel_at(s, cx, cy);
}

}  // namespace

TEST(FieldPng, WritesImageWithExpectedColours) {
  const fs::path dir = scratch_dir();
  const std::string path = (dir / "field.png").string();
  FanMesh m;
  PngOptions opt;
  opt.width = 640;
  opt.height = 480;
  opt.show_mesh = false;
  opt.field_label = "value [-]";
  write_field_png(path, m.points, m.triangles, m.field, {}, opt);
  ASSERT_TRUE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".tmp"));

  const std::string bytes = slurp(path);
  ASSERT_GE(bytes.size(), 8u);
  EXPECT_EQ(bytes.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));

  cairo_surface_t* img = cairo_image_surface_create_from_png(path.c_str());
  ASSERT_EQ(cairo_surface_status(img), CAIRO_STATUS_SUCCESS);
  EXPECT_EQ(cairo_image_surface_get_width(img), 640);
  EXPECT_EQ(cairo_image_surface_get_height(img), 480);

  const Pixel p = top_triangle_pixel(img, opt);
  EXPECT_NEAR(p.r, 253, 3);
  EXPECT_NEAR(p.g, 231, 3);
  EXPECT_NEAR(p.b, 37, 3);
  EXPECT_EQ(p.a, 255);
  // The image corner is background.
  const Pixel corner = pixel_at(img, 1, opt.height - 2);
  EXPECT_EQ(corner.r, 255);
  EXPECT_EQ(corner.g, 255);
  EXPECT_EQ(corner.b, 255);
  cairo_surface_destroy(img);
  fs::remove_all(dir);
}

// A grain thrown far away must not shrink the picture: the view stays on the mesh, so the
// pixel above the centre node is still inside the top triangle (as in the test above).
TEST(FieldPng, DistantFreeParticleDoesNotShrinkTheView) {
  const fs::path dir = scratch_dir();
  const std::string path = (dir / "field.png").string();
  FanMesh m;
  m.points.emplace_back(1000.0, -1000.0);
  m.field.push_back(0.0);
  PngOptions opt;
  opt.width = 640;
  opt.height = 480;
  opt.show_mesh = false;
  write_field_png(path, m.points, m.triangles, m.field, {5}, opt);
  cairo_surface_t* img = cairo_image_surface_create_from_png(path.c_str());
  ASSERT_EQ(cairo_surface_status(img), CAIRO_STATUS_SUCCESS);
  const Pixel p = top_triangle_pixel(img, opt);
  EXPECT_NEAR(p.r, 253, 3);
  EXPECT_NEAR(p.g, 231, 3);
  EXPECT_NEAR(p.b, 37, 3);
  cairo_surface_destroy(img);
  fs::remove_all(dir);
}

TEST(FieldPng, ConstantAndNanFieldsDoNotCrash) {
  const fs::path dir = scratch_dir();
  FanMesh m;
  PngOptions opt;
  opt.width = 300;
  opt.height = 200;
  opt.title = "constant";
  const std::vector<double> constant(m.points.size(), 3.0);
  EXPECT_NO_THROW(write_field_png((dir / "c.png").string(), m.points, m.triangles, constant,
                                  {4}, opt));
  const std::vector<double> zero(m.points.size(), 0.0);
  EXPECT_NO_THROW(write_field_png((dir / "z.png").string(), m.points, m.triangles, zero, {}, opt));
  std::vector<double> with_nan = m.field;
  with_nan[0] = std::nan("");
  EXPECT_NO_THROW(
      write_field_png((dir / "n.png").string(), m.points, m.triangles, with_nan, {}, opt));
  EXPECT_TRUE(fs::exists(dir / "c.png"));
  EXPECT_TRUE(fs::exists(dir / "z.png"));
  EXPECT_TRUE(fs::exists(dir / "n.png"));
  fs::remove_all(dir);
}

TEST(FieldPng, ErrorsAreReported) {
  FanMesh m;
  PngOptions opt;
  EXPECT_THROW(write_field_png("/nonexistent_dir/x.png", m.points, m.triangles, m.field, {}, opt),
               std::runtime_error);
  const std::vector<double> short_field(2, 0.0);
  EXPECT_THROW(write_field_png("/tmp/never.png", m.points, m.triangles, short_field, {}, opt),
               std::invalid_argument);
}

// A 20 x 10 grid with sin(x) * y, free particles and a tool outline; the picture is kept at
// $TMPDIR/pfem_io_sample_grid.png for visual inspection.
TEST(FieldPng, SampleGridPicture) {
  const int nx = 20, ny = 10;
  std::vector<Vec2> pts;
  std::vector<double> f;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      const double x = 2.0 * M_PI * i / nx, y = 0.5 * M_PI * j / ny;
      pts.emplace_back(x, y);
      f.push_back(std::sin(x) * y * 100);
    }
  std::vector<Triangle> tris;
  auto id = [&](int i, int j) { return j * (nx + 1) + i; };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      tris.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      tris.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  std::vector<int32_t> free_ids;
  for (int k = 0; k < 5; ++k) {
    pts.emplace_back(1.0 + 0.8 * k, 1.9 + 0.1 * k);
    f.push_back(0);
    free_ids.push_back(static_cast<int32_t>(pts.size() - 1));
  }
  PngOptions opt;
  opt.title = "t = 0.25 s";
  opt.field_label = "sin(x) y [MPa]";
  opt.outlines = {{{-0.2, 2.4}, {-0.2, 1.7}, {1.0, 1.7}, {1.0, 2.4}}};
  const fs::path out = fs::temp_directory_path() / "pfem_io_sample_grid.png";
  write_field_png(out.string(), pts, tris, f, free_ids, opt);
  cairo_surface_t* img = cairo_image_surface_create_from_png(out.string().c_str());
  ASSERT_EQ(cairo_surface_status(img), CAIRO_STATUS_SUCCESS);
  EXPECT_EQ(cairo_image_surface_get_width(img), opt.width);
  EXPECT_EQ(cairo_image_surface_get_height(img), opt.height);
  cairo_surface_destroy(img);
}
