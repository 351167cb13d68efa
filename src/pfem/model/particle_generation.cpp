// Particle generation inside a polygon with holes, and the gmsh ASCII node reader.
#include "pfem/model/particle_generation.hpp"

#include "pfem/geometry/polygon.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <deque>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <unordered_map>

namespace pfem {

namespace {

// ------------------------------------------------------------------------------------------------
// Small geometric helpers
// ------------------------------------------------------------------------------------------------

enum class Where { Outside, OnBoundary, Inside };

struct Edge {
  Vec2 a, b;
  double ylo, yhi;
};

std::vector<Edge> edges_of(const std::vector<Vec2>& poly) {
  std::vector<Edge> e;
  const size_t n = poly.size();
  e.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    const Vec2& a = poly[i];
    const Vec2& b = poly[(i + 1) % n];
    e.push_back({a, b, std::min(a.y(), b.y()), std::max(a.y(), b.y())});
  }
  return e;
}

// Crossing-number classification with an explicit boundary band of width `tol`, so that lattice
// points lying exactly on an edge are decided consistently (the bare crossing rule is not).
template <class EdgeRange>
Where classify(const Vec2& p, const EdgeRange& edges, double tol) {
  bool inside = false;
  for (const Edge* ep : edges) {
    const Edge& e = *ep;
    if (p.y() < e.ylo - tol || p.y() > e.yhi + tol) continue;
    if (point_segment_distance(p, e.a, e.b) <= tol) return Where::OnBoundary;
    if (ray_crosses(p, e.a, e.b)) inside = !inside;
  }
  return inside ? Where::Inside : Where::Outside;
}

// Outline plus holes; `inside` = in the outline (boundary included) and not strictly in a hole.
// Queries are restricted to the edges overlapping a horizontal band, so that a lattice row only
// looks at the few edges it can cross.
struct Domain {
  std::vector<std::vector<Edge>> loops;  // [0] = outline, then holes
  double tol = 0;

  struct Band {
    std::vector<std::vector<const Edge*>> loops;
  };

  Band band(double ylo, double yhi) const {
    Band b;
    b.loops.resize(loops.size());
    for (size_t k = 0; k < loops.size(); ++k)
      for (const Edge& e : loops[k])
        if (e.yhi >= ylo - tol && e.ylo <= yhi + tol) b.loops[k].push_back(&e);
    return b;
  }

  bool inside(const Vec2& p, const Band& b) const {
    if (classify(p, b.loops[0], tol) == Where::Outside) return false;
    for (size_t k = 1; k < b.loops.size(); ++k)
      if (classify(p, b.loops[k], tol) == Where::Inside) return false;
    return true;
  }
};

// Uniform hash grid for "is there a point within r <= cell of p" queries.
class PointHash {
 public:
  explicit PointHash(double cell) : cell_(cell) {}

  void insert(const Vec2& p) {
    cells_[key(ix(p.x()), ix(p.y()))].push_back(pts_.size());
    pts_.push_back(p);
  }

  // Distance to the nearest stored point within one cell of p (infinity if none).
  double nearest(const Vec2& p) const {
    double best = std::numeric_limits<double>::infinity();
    const int64_t cx = ix(p.x()), cy = ix(p.y());
    for (int64_t dx = -1; dx <= 1; ++dx)
      for (int64_t dy = -1; dy <= 1; ++dy) {
        auto it = cells_.find(key(cx + dx, cy + dy));
        if (it == cells_.end()) continue;
        for (size_t i : it->second) best = std::min(best, (pts_[i] - p).norm());
      }
    return best;
  }

 private:
  int64_t ix(double v) const { return static_cast<int64_t>(std::floor(v / cell_)); }
  static uint64_t key(int64_t x, int64_t y) {
    return (static_cast<uint64_t>(x) * 0x9E3779B97F4A7C15ull) ^ static_cast<uint64_t>(y);
  }
  double cell_;
  std::vector<Vec2> pts_;
  std::unordered_map<uint64_t, std::vector<size_t>> cells_;
};

// Drops an explicit closing vertex and repeated consecutive vertices; `orig` maps the cleaned
// vertices back to the user's indices for error messages.
std::vector<Vec2> clean_loop(const std::vector<Vec2>& in, double tol, std::vector<int>& orig) {
  std::vector<Vec2> out;
  orig.clear();
  for (size_t i = 0; i < in.size(); ++i) {
    if (!out.empty() && (in[i] - out.back()).norm() <= tol) continue;
    out.push_back(in[i]);
    orig.push_back(static_cast<int>(i));
  }
  while (out.size() > 1 && (out.back() - out.front()).norm() <= tol) {
    out.pop_back();
    orig.pop_back();
  }
  return out;
}

// Returns the first pair (i, j) of intersecting edges (cleaned indices), or (-1, -1).
std::pair<int, int> find_self_intersection(const std::vector<Vec2>& v, double scale) {
  const int n = static_cast<int>(v.size());
  const double tol = 1e-12 * scale, eps = 1e-12 * scale * scale;
  for (int i = 0; i < n; ++i) {
    const Vec2& a = v[i];
    const Vec2& b = v[(i + 1) % n];
    for (int j = i + 1; j < n; ++j) {
      const Vec2& c = v[j];
      const Vec2& d = v[(j + 1) % n];
      const bool next = (j == i + 1), prev = (i == 0 && j == n - 1);
      if (next || prev) {
        // Neighbours share a vertex; they only conflict when they fold back onto each other.
        const Vec2& shared = next ? b : a;
        const Vec2 u = (next ? a : b) - shared;
        const Vec2 w = (next ? d : c) - shared;
        if (std::abs(cross(u, w)) <= eps && u.dot(w) > 0) return {i, j};
        continue;
      }
      if (segments_touch(a, b, c, d, eps, tol)) return {i, j};
    }
  }
  return {-1, -1};
}

std::string fmt_num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// Validated loop: cleaned vertices, checked for size, area and self-intersection.
std::vector<Vec2> checked_loop(const std::vector<Vec2>& raw, const std::string& where,
                               const char* what, double merge_tol) {
  for (size_t i = 0; i < raw.size(); ++i)
    if (!raw[i].allFinite())
      throw InputError(where + ": vertex " + std::to_string(i) + " is not finite");
  std::vector<int> orig;
  std::vector<Vec2> v = clean_loop(raw, merge_tol, orig);
  if (v.size() < 3)
    throw InputError(where + ": " + what + " needs at least 3 distinct vertices, got " +
                     std::to_string(v.size()));
  Vec2 lo = v[0], hi = v[0];
  for (const Vec2& p : v) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double scale = (hi - lo).norm();
  const auto [i, j] = find_self_intersection(v, scale);
  if (i >= 0)
    throw InputError(where + ": " + what + " intersects itself (edges " +
                     std::to_string(orig[i]) + " and " + std::to_string(orig[j]) + ")");
  if (std::abs(polygon_signed_area(v)) <= 1e-12 * scale * scale)
    throw InputError(where + ": " + what + " has zero area");
  return v;
}

// ------------------------------------------------------------------------------------------------
// gmsh reader helpers
// ------------------------------------------------------------------------------------------------

// Number of nodes of the gmsh element types (0 = unknown to this table).
int gmsh_nodes_per_element(int type) {
  switch (type) {
    case 1: return 2;   case 2: return 3;   case 3: return 4;   case 4: return 4;
    case 5: return 8;   case 6: return 6;   case 7: return 5;   case 8: return 3;
    case 9: return 6;   case 10: return 9;  case 11: return 10; case 12: return 27;
    case 13: return 18; case 14: return 14; case 15: return 1;  case 16: return 8;
    case 17: return 20; case 18: return 15; case 19: return 13; case 20: return 9;
    case 21: return 10; case 22: return 12; case 23: return 15; case 24: return 15;
    case 25: return 21; case 26: return 4;  case 27: return 5;  case 28: return 6;
    default: return 0;
  }
}

// Surface elements: linear/quadratic triangles and quadrilaterals, plus higher-order triangles.
bool gmsh_is_2d(int type) {
  switch (type) {
    case 2: case 3: case 9: case 10: case 16:
    case 20: case 21: case 22: case 23: case 24: case 25:
      return true;
    default:
      return false;
  }
}

class MshReader {
 public:
  MshReader(const std::string& path, const std::string& json_path)
      : path_(path), jp_(json_path), in_(path, std::ios::binary) {
    if (!in_) throw InputError(jp_ + ": cannot open gmsh file '" + path_ + "'");
  }

  [[noreturn]] void fail(const std::string& msg) const {
    throw InputError(jp_ + ": " + path_ + ":" + std::to_string(line_no_) + ": " + msg);
  }

  // Next line (CR stripped); false at end of file.
  bool next(std::string& line) {
    if (!std::getline(in_, line)) return false;
    ++line_no_;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return true;
  }

  // Next non-blank line, failing with `context` at end of file.
  std::string need(const char* context) {
    std::string line;
    while (next(line))
      if (line.find_first_not_of(" \t") != std::string::npos) return line;
    ++line_no_;
    fail(std::string("unexpected end of file in ") + context);
  }

  static std::vector<std::string> split(const std::string& line) {
    std::vector<std::string> t;
    std::istringstream s(line);
    std::string w;
    while (s >> w) t.push_back(w);
    return t;
  }

  double to_double(const std::string& s, const char* what) const {
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (end == s.c_str() || *end != '\0' || !std::isfinite(v))
      fail(std::string("expected a number for ") + what + ", got '" + s + "'");
    return v;
  }

  long long to_int(const std::string& s, const char* what) const {
    char* end = nullptr;
    const long long v = std::strtoll(s.c_str(), &end, 10);
    if (end == s.c_str() || *end != '\0')
      fail(std::string("expected an integer for ") + what + ", got '" + s + "'");
    return v;
  }

  // A line of exactly `n` integers (n < 0: at least -n).
  std::vector<long long> ints(const char* context, int n, const char* what) {
    const auto t = split(need(context));
    if ((n >= 0 && static_cast<int>(t.size()) != n) || (n < 0 && static_cast<int>(t.size()) < -n))
      fail(std::string("expected ") + what + ", got " + std::to_string(t.size()) + " values");
    std::vector<long long> v;
    for (const auto& s : t) v.push_back(to_int(s, what));
    return v;
  }

  void expect_end(const std::string& section) {
    const std::string line = need(section.c_str());
    if (split(line) != std::vector<std::string>{"$End" + section})
      fail("expected $End" + section + ", got '" + line + "'");
  }

  void add_node(long long tag, const Vec2& x) {
    if (!node_index_.emplace(tag, node_xy_.size()).second)
      fail("node " + std::to_string(tag) + " defined twice");
    node_xy_.push_back(x);
  }

  void use_node(long long tag) { used_.emplace(tag, line_no_); }

  void read_format() {
    const auto t = split(need("$MeshFormat"));
    if (t.size() < 3) fail("expected 'version file-type data-size' in $MeshFormat");
    const double version = to_double(t[0], "version");
    const long long file_type = to_int(t[1], "file-type");
    if (file_type != 0) fail("binary .msh not supported, save as ASCII");
    if (version >= 2.0 && version < 3.0) {
      v4_ = false;
    } else if (version >= 4.1 && version < 5.0) {
      v4_ = true;
    } else {
      fail("unsupported .msh format version " + t[0] + " (save as version 2.2 or 4.1)");
    }
    have_format_ = true;
    expect_end("MeshFormat");
  }

  void read_nodes_v2() {
    const auto h = ints("$Nodes", 1, "the node count");
    if (h[0] < 0) fail("negative node count");
    for (long long k = 0; k < h[0]; ++k) {
      const auto t = split(need("$Nodes"));
      if (t.size() != 4) fail("expected 'node-number x y z', got " + std::to_string(t.size()) + " values");
      const long long tag = to_int(t[0], "the node number");
      add_node(tag, Vec2(to_double(t[1], "x"), to_double(t[2], "y")));
      to_double(t[3], "z");
    }
    expect_end("Nodes");
  }

  // A format-4 section of entity blocks: the 'numEntityBlocks numItems minTag maxTag' header,
  // each block read by read_block (which returns how many items it held), the total checked
  // against the header, then $End<name>.
  template <class ReadBlock>
  void read_blocks_v4(const std::string& name, const char* header, const char* noun,
                      ReadBlock&& read_block) {
    const std::string section = "$" + name;
    const auto h = ints(section.c_str(), 4, header);
    if (h[0] < 0 || h[1] < 0) fail("negative count in " + section + " header");
    long long total = 0;
    for (long long b = 0; b < h[0]; ++b) total += read_block();
    if (total != h[1])
      fail(section + " header announces " + std::to_string(h[1]) + " " + noun + ", blocks hold " +
           std::to_string(total));
    expect_end(name);
  }

  void read_nodes_v4() {
    read_blocks_v4("Nodes", "'numEntityBlocks numNodes minNodeTag maxNodeTag'", "nodes",
                   [this] { return read_node_block_v4(); });
  }

  // One node block: its header, the node tags, then one coordinate line per node.
  long long read_node_block_v4() {
    const auto bh = ints("$Nodes", 4, "'entityDim entityTag parametric numNodesInBlock'");
    const long long dim = bh[0], parametric = bh[2], count = bh[3];
    if (dim < 0 || dim > 3 || count < 0 || (parametric != 0 && parametric != 1))
      fail("invalid node block header");
    std::vector<long long> tags;
    tags.reserve(static_cast<size_t>(count));
    for (long long k = 0; k < count; ++k) tags.push_back(ints("$Nodes", 1, "a node tag")[0]);
    const size_t ncoord = 3 + (parametric ? static_cast<size_t>(dim) : 0);
    for (long long k = 0; k < count; ++k) {
      const auto t = split(need("$Nodes"));
      if (t.size() != ncoord)
        fail("expected " + std::to_string(ncoord) + " coordinates, got " + std::to_string(t.size()));
      const Vec2 x(to_double(t[0], "x"), to_double(t[1], "y"));
      for (size_t c = 2; c < t.size(); ++c) to_double(t[c], "a coordinate");
      add_node(tags[static_cast<size_t>(k)], x);
    }
    return count;
  }

  void read_elements_v2() {
    const auto h = ints("$Elements", 1, "the element count");
    if (h[0] < 0) fail("negative element count");
    for (long long k = 0; k < h[0]; ++k) {
      const auto t = split(need("$Elements"));
      if (t.size() < 4) fail("expected 'elm-number elm-type number-of-tags tags... nodes...'");
      const int type = static_cast<int>(to_int(t[1], "the element type"));
      const long long ntags = to_int(t[2], "the number of tags");
      if (ntags < 0 || 3 + ntags >= static_cast<long long>(t.size()))
        fail("element has no nodes after its " + std::to_string(ntags) + " tags");
      const size_t first = static_cast<size_t>(3 + ntags);
      const int expected = gmsh_nodes_per_element(type);
      if (expected > 0 && t.size() - first != static_cast<size_t>(expected))
        fail("element type " + std::to_string(type) + " needs " + std::to_string(expected) +
             " nodes, got " + std::to_string(t.size() - first));
      for (size_t c = 3; c < first; ++c) to_int(t[c], "a tag");
      for (size_t c = first; c < t.size(); ++c) {
        const long long n = to_int(t[c], "a node number");
        if (gmsh_is_2d(type)) use_node(n);
      }
      if (gmsh_is_2d(type)) ++n2d_;
    }
    expect_end("Elements");
  }

  void read_elements_v4() {
    read_blocks_v4("Elements", "'numEntityBlocks numElements minElementTag maxElementTag'",
                   "elements", [this] { return read_element_block_v4(); });
  }

  // One element block: its header, then one 'elementTag nodeTag...' line per element.
  long long read_element_block_v4() {
    const auto bh = ints("$Elements", 4, "'entityDim entityTag elementType numElementsInBlock'");
    const int type = static_cast<int>(bh[2]);
    const long long count = bh[3];
    if (count < 0) fail("negative element count in block");
    const int expected = gmsh_nodes_per_element(type);
    for (long long k = 0; k < count; ++k) {
      const auto t = split(need("$Elements"));
      if (t.size() < 2) fail("expected 'elementTag nodeTag...'");
      if (expected > 0 && t.size() - 1 != static_cast<size_t>(expected))
        fail("element type " + std::to_string(type) + " needs " + std::to_string(expected) +
             " nodes, got " + std::to_string(t.size() - 1));
      to_int(t[0], "the element tag");
      for (size_t c = 1; c < t.size(); ++c) {
        const long long n = to_int(t[c], "a node tag");
        if (gmsh_is_2d(type)) use_node(n);
      }
      if (gmsh_is_2d(type)) ++n2d_;
    }
    return count;
  }

  void skip_section(const std::string& name) {
    const std::string end = "$End" + name;
    std::string line;
    while (next(line))
      if (split(line) == std::vector<std::string>{end}) return;
    fail("section $" + name + " is not closed by " + end);
  }

  std::vector<Vec2> read() {
    std::string line;
    bool have_nodes = false, have_elements = false;
    while (next(line)) {
      const auto t = split(line);
      if (t.empty()) continue;
      if (t[0].size() < 2 || t[0][0] != '$' || t.size() != 1)
        fail("expected a section header like $Nodes, got '" + line + "'");
      const std::string name = t[0].substr(1);
      if (name == "MeshFormat") {
        read_format();
        continue;
      }
      if (!have_format_) fail("missing $MeshFormat before $" + name);
      if (name == "Nodes") {
        if (have_nodes) fail("second $Nodes section");
        v4_ ? read_nodes_v4() : read_nodes_v2();
        have_nodes = true;
      } else if (name == "Elements") {
        if (have_elements) fail("second $Elements section");
        v4_ ? read_elements_v4() : read_elements_v2();
        have_elements = true;
      } else {
        skip_section(name);
      }
    }
    if (!have_format_) fail("not a gmsh file (no $MeshFormat section)");
    if (!have_nodes) fail("no $Nodes section");
    if (n2d_ == 0) fail("no 2D elements (triangles or quadrilaterals)");
    // Elements may name nodes that were never defined: report the first such element line.
    std::vector<char> keep(node_xy_.size(), 0);
    long long bad_tag = 0;
    int bad_line = 0;
    for (const auto& [tag, line_of_use] : used_) {
      auto it = node_index_.find(tag);
      if (it == node_index_.end()) {
        if (bad_line == 0 || line_of_use < bad_line) {
          bad_line = line_of_use;
          bad_tag = tag;
        }
      } else {
        keep[it->second] = 1;
      }
    }
    if (bad_line != 0) {
      line_no_ = bad_line;
      fail("element uses undefined node " + std::to_string(bad_tag));
    }
    std::vector<Vec2> out;
    for (size_t i = 0; i < node_xy_.size(); ++i)
      if (keep[i]) out.push_back(node_xy_[i]);
    return out;
  }

 private:
  std::string path_, jp_;
  std::ifstream in_;
  int line_no_ = 0;
  bool have_format_ = false, v4_ = false;
  long long n2d_ = 0;
  std::vector<Vec2> node_xy_;                        // file order
  std::unordered_map<long long, size_t> node_index_; // tag -> position in node_xy_
  std::unordered_map<long long, int> used_;          // node tag -> first line using it
};

}  // namespace

// ------------------------------------------------------------------------------------------------
// Public functions
// ------------------------------------------------------------------------------------------------

std::vector<Vec2> read_gmsh_nodes(const std::string& path, const std::string& json_path) {
  return MshReader(path, json_path).read();
}

// ------------------------------------------------------------------------------------------------
// Graded fill (GeometryConfig::spacing_field)
// ------------------------------------------------------------------------------------------------

namespace {

// The edges of all loops (outline first, then holes) bucketed into horizontal strips, so that the
// inside test and the distance-to-boundary query of a candidate only look at nearby edges.
class EdgeStrips {
 public:
  EdgeStrips(const std::vector<std::vector<Vec2>>& loops, double ylo, double yhi, double height,
             double tol)
      : y0_(ylo), h_(height), tol_(tol) {
    n_ = std::max<long long>(1, static_cast<long long>(std::ceil((yhi - ylo) / h_)));
    for (const auto& l : loops) loops_.push_back(edges_of(l));
    strips_.assign(static_cast<size_t>(n_), std::vector<std::vector<const Edge*>>(loops_.size()));
    for (size_t k = 0; k < loops_.size(); ++k)
      for (const Edge& e : loops_[k])
        for (long long i = strip(e.ylo - tol_); i <= strip(e.yhi + tol_); ++i)
          strips_[static_cast<size_t>(i)][k].push_back(&e);
  }

  // In the outline (boundary band included) and not strictly inside a hole.
  bool inside(const Vec2& p) const {
    if (p.y() < y0_ - tol_ || p.y() > y0_ + double(n_) * h_ + tol_) return false;
    const auto& s = strips_[static_cast<size_t>(strip(p.y()))];
    if (classify(p, s[0], tol_) == Where::Outside) return false;
    for (size_t k = 1; k < s.size(); ++k)
      if (classify(p, s[k], tol_) == Where::Inside) return false;
    return true;
  }

  // Whether some edge passes closer than r to p.
  bool near_edge(const Vec2& p, double r) const {
    for (long long i = strip(p.y() - r); i <= strip(p.y() + r); ++i)
      for (const auto& loop : strips_[static_cast<size_t>(i)])
        for (const Edge* e : loop) {
          if (std::min(e->a.x(), e->b.x()) > p.x() + r || std::max(e->a.x(), e->b.x()) < p.x() - r)
            continue;
          if (point_segment_distance(p, e->a, e->b) < r) return true;
        }
    return false;
  }

 private:
  long long strip(double y) const {
    return std::clamp<long long>(static_cast<long long>(std::floor((y - y0_) / h_)), 0, n_ - 1);
  }
  double y0_, h_, tol_;
  long long n_ = 1;
  std::vector<std::vector<Edge>> loops_;
  std::vector<std::vector<std::vector<const Edge*>>> strips_;  // [strip][loop] -> edges
};

// Points with their local spacing, for the exclusion test |p - q| >= kappa (s_p + s_q) / 2.
// A single grid would be either too fine for the coarse points (many cells to scan) or too
// coarse for the fine ones (many points per cell), so point q goes to level L with
// s_q in [s_min 2^L, s_min 2^(L+1)), whose cells are s_min 2^(L+1) wide. Since s is Lipschitz
// with constant g, a point within R of p has |s_q - s_p| <= g R: only the levels that can hold
// such spacings are scanned, each over a few cells.
class GradedPoints {
 public:
  GradedPoints(double s_min, double growth) : s_min_(s_min), g_(growth) {}

  size_t size() const { return pts_.size(); }
  const Vec2& operator[](size_t i) const { return pts_[i]; }

  void add(const Vec2& p, double s) {
    const size_t L = level(s);
    if (levels_.size() <= L) levels_.resize(L + 1);
    Level& lv = levels_[L];
    const double cell = cell_of(L);
    lv.cells[key(ix(p.x(), cell), ix(p.y(), cell))].push_back(static_cast<int32_t>(pts_.size()));
    pts_.push_back(p);
    s_.push_back(s);
  }

  // No stored q with |p - q| < kappa (s + s_q) / 2.
  bool clear(const Vec2& p, double s, double kappa) const {
    for (size_t L = 0; L < levels_.size(); ++L) {
      const Level& lv = levels_[L];
      if (lv.cells.empty()) continue;
      const double cell = cell_of(L), s_lo = 0.5 * cell, s_hi = cell;
      const double R = 0.5 * kappa * (s + s_hi);
      if (s_hi < s - g_ * R || s_lo > s + g_ * R) continue;  // no such spacing within R of p
      const int64_t x0 = ix(p.x() - R, cell), x1 = ix(p.x() + R, cell);
      const int64_t y0 = ix(p.y() - R, cell), y1 = ix(p.y() + R, cell);
      for (int64_t cx = x0; cx <= x1; ++cx)
        for (int64_t cy = y0; cy <= y1; ++cy) {
          const auto it = lv.cells.find(key(cx, cy));
          if (it == lv.cells.end()) continue;
          for (int32_t q : it->second) {
            const double r = 0.5 * kappa * (s + s_[q]);
            if ((pts_[q] - p).squaredNorm() < r * r) return false;
          }
        }
    }
    return true;
  }

 private:
  struct Level {
    std::unordered_map<uint64_t, std::vector<int32_t>> cells;
  };
  size_t level(double s) const {
    const double l = std::floor(std::log2(std::max(s / s_min_, 1.0)));
    return static_cast<size_t>(std::min(l, 60.0));
  }
  double cell_of(size_t L) const { return s_min_ * std::ldexp(1.0, static_cast<int>(L) + 1); }
  static int64_t ix(double v, double cell) { return static_cast<int64_t>(std::floor(v / cell)); }
  static uint64_t key(int64_t x, int64_t y) {
    return (static_cast<uint64_t>(x) * 0x9E3779B97F4A7C15ull) ^ static_cast<uint64_t>(y);
  }
  double s_min_, g_;
  std::vector<Vec2> pts_;
  std::vector<double> s_;
  std::vector<Level> levels_;
};

// A vertex where the outline turns by more than this is always a particle; gentler vertices (a
// finely discretised arc) are not, so that their spacing follows the field.
constexpr double kCornerTurn = 10.0 * M_PI / 180.0;

// Boundary particles of one loop at the local spacing, with the unit direction of the outline at
// each. Between two corners the chain of edges is one curve, split into n pieces of equal
// "spacing count" (integral of dt / s(t), trapezoidal on sub-steps of s/8), n = that integral
// rounded up: each piece is at most one local spacing long, and at least half of one (unless
// the whole chain is shorter).
void march_loop(const std::vector<Vec2>& v, const SpacingField& f, std::vector<Vec2>& nodes,
                std::vector<Vec2>& dirs) {
  const size_t n = v.size();
  std::vector<size_t> corners;
  for (size_t i = 0; i < n; ++i) {
    const Vec2 u = v[i] - v[(i + n - 1) % n], w = v[(i + 1) % n] - v[i];
    if (std::abs(std::atan2(cross(u, w), u.dot(w))) > kCornerTurn) corners.push_back(i);
  }
  const bool smooth = corners.empty();  // e.g. a polygonal circle: one closed chain from v[0]
  if (smooth) corners.push_back(0);

  for (size_t c = 0; c < corners.size(); ++c) {
    const size_t first = corners[c];
    const size_t last =
        smooth ? first + n : (c + 1 < corners.size() ? corners[c + 1] : corners[0] + n);
    // Samples along the chain: position and running integral of 1/s.
    std::vector<Vec2> pos{v[first]};
    std::vector<double> count{0.0};
    for (size_t i = first; i < last; ++i) {
      const Vec2 a = v[i % n], b = v[(i + 1) % n];
      const double len = (b - a).norm();
      const double s_lo = std::max(f.min, std::min(f.at(a), f.at(b)) - 0.5 * f.growth * len);
      const long long m =
          std::clamp<long long>(static_cast<long long>(std::ceil(8.0 * len / s_lo)), 1, 1000000);
      double s_prev = f.at(a);
      for (long long k = 1; k <= m; ++k) {
        const Vec2 p = k == m ? b : (a * double(m - k) + b * double(k)) / double(m);
        const double s_p = f.at(p);
        count.push_back(count.back() + 0.5 * (1.0 / s_prev + 1.0 / s_p) * len / double(m));
        pos.push_back(p);
        s_prev = s_p;
      }
    }
    const double total = count.back();
    long long pieces = std::max(1LL, static_cast<long long>(std::ceil(total - 1e-9)));
    if (corners.size() == 1) pieces = std::max(3LL, pieces);  // a closed chain
    size_t j = 0;
    for (long long k = 0; k < pieces; ++k) {
      const double target = total * double(k) / double(pieces);
      while (j + 2 < count.size() && count[j + 1] <= target) ++j;
      const double w =
          count[j + 1] > count[j] ? (target - count[j]) / (count[j + 1] - count[j]) : 0;
      nodes.push_back(k == 0 ? pos[0] : pos[j] + std::clamp(w, 0.0, 1.0) * (pos[j + 1] - pos[j]));
      dirs.push_back((pos[j + 1] - pos[j]).normalized());
    }
  }
}

std::vector<Vec2> generate_graded(const GeometryConfig& g, const std::string& json_path) {
  const SpacingField& f = *g.spacing_field;
  const std::string fp = json_path + ".spacing_field";
  if (!f.a.allFinite() || !f.b.allFinite())
    throw InputError(fp + (f.segment ? ".segment" : ".point") + ": is not finite");
  if (f.segment && !((f.b - f.a).norm() > 0)) throw InputError(fp + ".segment: has zero length");
  for (std::size_t k = 0; k < f.more.size(); ++k)
    if (!f.more[k][0].allFinite() || !f.more[k][1].allFinite() ||
        !((f.more[k][1] - f.more[k][0]).norm() > 0))
      throw InputError(fp + ".segments[" + std::to_string(k + 1) + "]: is not finite or has zero length");
  if (!(f.min > 0) || !std::isfinite(f.min))
    throw InputError(fp + ".min: must be > 0, got " + fmt_num(f.min));
  if (!(f.growth >= 0 && f.growth <= SpacingField::max_growth))
    throw InputError(fp + ".growth: must be in [0, " + fmt_num(SpacingField::max_growth) +
                     "], got " + fmt_num(f.growth));
  if (!(f.max >= f.min) || !std::isfinite(f.max))
    throw InputError(fp + ".max: must be >= min (" + fmt_num(f.min) + "), got " + fmt_num(f.max));
  if (!g.boundary_nodes)
    throw InputError(json_path + ".boundary_nodes: must be true with a spacing field");

  const double merge_tol = 1e-9 * f.min;
  std::vector<std::vector<Vec2>> loops;
  loops.push_back(checked_loop(g.outline, json_path + ".polygon", "outline", merge_tol));
  for (size_t k = 0; k < g.holes.size(); ++k) {
    const std::string where = json_path + ".holes[" + std::to_string(k) + "]";
    loops.push_back(checked_loop(g.holes[k], where, "hole", merge_tol));
    for (size_t i = 0; i < loops.back().size(); ++i)
      if (!point_in_polygon(loops.back()[i], loops[0]))
        throw InputError(where + ": vertex " + std::to_string(i) + " lies outside the outline");
  }
  Vec2 lo = loops[0][0], hi = loops[0][0];
  for (const Vec2& p : loops[0]) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Vec2 size = hi - lo;
  const EdgeStrips domain(loops, lo.y(), hi.y(), std::max(f.min, size.y() / 4096.0), merge_tol);

  // Guard against a field that would ask for an absurd cloud: integrate the particle density of
  // a triangular arrangement, 2 / (sqrt(3) s^2), over a coarse sampling of the outline.
  {
    const int m = 128;
    double estimate = 0;
    for (int i = 0; i < m; ++i)
      for (int j = 0; j < m; ++j) {
        const Vec2 p = lo + Vec2((i + 0.5) * size.x() / m, (j + 0.5) * size.y() / m);
        if (!domain.inside(p)) continue;
        const double s = f.at(p);
        estimate += size.x() * size.y() / (m * m) * 2.0 / (std::sqrt(3.0) * s * s);
      }
    if (estimate > 2e7)
      throw InputError(fp + ": would give about " + fmt_num(estimate) +
                       " particles; use a larger min, growth or max");
  }

  GradedPoints pts(f.min, f.growth);
  // Hex-star directions relative to a point's reference direction: the six lattice directions
  // first, then the six in between as fall-backs where fronts meet out of step.
  static const double kTurn[12] = {0, 60, 120, 180, 240, 300, 30, 90, 150, 210, 270, 330};
  std::vector<Vec2> rot;
  for (double deg : kTurn) rot.emplace_back(std::cos(deg * M_PI / 180), std::sin(deg * M_PI / 180));

  struct FrontItem {
    size_t point;
    Vec2 dir;
  };
  std::deque<FrontItem> front;

  {
    PointHash seen(f.min);
    for (const auto& loop : loops) {
      std::vector<Vec2> nodes, dirs;
      march_loop(loop, f, nodes, dirs);
      for (size_t k = 0; k < nodes.size(); ++k) {
        if (seen.nearest(nodes[k]) <= merge_tol) continue;
        seen.insert(nodes[k]);
        front.push_back({pts.size(), dirs[k]});
        pts.add(nodes[k], f.at(nodes[k]));
      }
    }
  }

  // Advancing front, breadth first from the outline: each point offers candidates one local
  // spacing away (the spacing at the pair's midpoint, by fixed-point iteration) along its
  // hex-star directions, aligned with the direction it was reached from (the outline tangent for
  // boundary particles). A candidate is accepted when it lies in the body, at least half its
  // spacing from the outline (no slivers along the boundary) and at least kappa times the mean
  // spacing from every accepted point. kappa < 1 lets misaligned fronts still fill the gaps
  // between them, so no hole wider than about one spacing is left for the alpha shape to open.
  constexpr double kappa = 0.9, wall = 0.5;
  const size_t cap = 40000000;
  while (!front.empty()) {
    const FrontItem item = front.front();
    front.pop_front();
    const Vec2 p = pts[item.point];
    const double sp = f.at(p);
    for (const Vec2& r : rot) {
      const Vec2 d(item.dir.x() * r.x() - item.dir.y() * r.y(),
                   item.dir.x() * r.y() + item.dir.y() * r.x());
      double len = sp;
      for (int it = 0; it < 2; ++it) len = 0.5 * (sp + f.at(p + len * d));
      const Vec2 c = p + len * d;
      const double sc = f.at(c);
      if (!domain.inside(c) || domain.near_edge(c, wall * sc)) continue;
      if (!pts.clear(c, sc, kappa)) continue;
      front.push_back({pts.size(), d});
      pts.add(c, sc);
      if (pts.size() > cap)
        throw InputError(fp + ": more than " + fmt_num(double(cap)) + " particles generated");
    }
  }

  std::vector<Vec2> out(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) out[i] = pts[i];
  return out;
}

}  // namespace

std::vector<Vec2> generate_particles(const GeometryConfig& g, const std::string& json_path) {
  if (!g.msh_file.empty()) return read_gmsh_nodes(g.msh_file, json_path + ".msh");
  if (g.spacing_field) return generate_graded(g, json_path);

  const double s = g.spacing;
  if (!(s > 0) || !std::isfinite(s))
    throw InputError(json_path + ".spacing: must be > 0, got " + fmt_num(s));
  const bool jittered = g.fill == FillPattern::Jittered;
  const bool triangular = g.fill == FillPattern::Triangular;
  if (jittered && !(g.jitter >= 0 && g.jitter <= 0.5))
    throw InputError(json_path + ".jitter: must be in [0, 0.5], got " + fmt_num(g.jitter));

  const double merge_tol = 1e-9 * s;
  const std::vector<Vec2> outline = checked_loop(g.outline, json_path + ".polygon", "outline", merge_tol);
  std::vector<std::vector<Vec2>> holes;
  for (size_t k = 0; k < g.holes.size(); ++k) {
    const std::string where = json_path + ".holes[" + std::to_string(k) + "]";
    holes.push_back(checked_loop(g.holes[k], where, "hole", merge_tol));
    for (size_t i = 0; i < holes.back().size(); ++i)
      if (!point_in_polygon(holes.back()[i], outline))
        throw InputError(where + ": vertex " + std::to_string(i) + " lies outside the outline");
  }

  Vec2 lo = outline[0], hi = outline[0];
  for (const Vec2& p : outline) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double dy = triangular ? s * std::sqrt(3.0) / 2.0 : s;
  // A small slack so that a lattice line landing exactly on the far side is not lost to round-off.
  const long long nx = static_cast<long long>(std::floor((hi.x() - lo.x()) / s + 1e-9));
  const long long ny = static_cast<long long>(std::floor((hi.y() - lo.y()) / dy + 1e-9));
  const double estimate = double(nx + 1) * double(ny + 1);
  if (estimate > 5e7)
    throw InputError(json_path + ".spacing: " + fmt_num(s) + " would give about " +
                     fmt_num(estimate) + " lattice points; use a larger spacing");

  Domain dom;
  dom.tol = merge_tol;
  dom.loops.push_back(edges_of(outline));
  for (const auto& h : holes) dom.loops.push_back(edges_of(h));

  std::vector<Vec2> out;
  PointHash boundary(s), placed(s);
  auto add_unique = [&](const Vec2& p, PointHash& hash) {
    if (placed.nearest(p) <= merge_tol) return;
    out.push_back(p);
    placed.insert(p);
    if (&hash != &placed) hash.insert(p);
  };

  if (g.boundary_nodes) {
    std::vector<const std::vector<Vec2>*> loops{&outline};
    for (const auto& h : holes) loops.push_back(&h);
    for (const auto* loop : loops) {
      const size_t n = loop->size();
      for (size_t i = 0; i < n; ++i) {
        const Vec2& a = (*loop)[i];
        const Vec2& b = (*loop)[(i + 1) % n];
        const double parts = std::max(1.0, std::ceil((b - a).norm() / s - 1e-9));
        const long long m = static_cast<long long>(parts);
        // Weighted form keeps coordinates exact along axis-aligned edges with integer ends.
        for (long long k = 0; k < m; ++k)
          add_unique((a * double(m - k) + b * double(k)) / double(m), boundary);
      }
    }
  }

  // mt19937 is fully specified by the standard, unlike uniform_real_distribution, so mapping its
  // raw output ourselves gives the same points with every standard library.
  std::mt19937 rng(g.seed);
  const double amp = jittered ? g.jitter * s : 0.0;
  auto draw = [&]() { return ((double(rng()) + 0.5) / 4294967296.0 * 2.0 - 1.0) * amp; };
  // Two jittered lattice points stay at least (1 - 2 jitter) s apart and keep 0.5 s from the
  // boundary particles, so the (costly) merge test is only needed for jitter close to 0.5.
  const bool may_coincide = (1.0 - 2.0 * g.jitter) * s <= 2.0 * merge_tol;

  for (long long j = 0; j <= ny; ++j) {
    const double y = lo.y() + double(j) * dy;
    const double x0 = lo.x() + ((triangular && (j % 2 == 1)) ? 0.5 * s : 0.0);
    const Domain::Band band = dom.band(y - amp, y + amp);
    for (long long i = 0;; ++i) {
      const Vec2 p0(x0 + double(i) * s, y);
      if (p0.x() > hi.x() + merge_tol) break;
      // Always consume the two draws so a point's jitter does not depend on its neighbours.
      Vec2 jit = Vec2::Zero();
      if (jittered) {
        const double jx = draw(), jy = draw();
        jit = Vec2(jx, jy);
      }
      // The point set is decided on the lattice positions, so jitter only perturbs it.
      if (!dom.inside(p0, band)) continue;
      if (g.boundary_nodes && boundary.nearest(p0) < 0.5 * s) continue;
      if (!jittered) {
        // Lattice points are distinct by construction; only boundary coincidence needed a check.
        out.push_back(p0);
        continue;
      }
      // A jittered point that leaves the body, or lands next to a boundary particle, falls back
      // to its lattice position rather than being lost.
      Vec2 p = p0 + jit;
      if (!dom.inside(p, band) || (g.boundary_nodes && boundary.nearest(p) < 0.5 * s)) p = p0;
      if (may_coincide)
        add_unique(p, placed);
      else
        out.push_back(p);
    }
  }

  if (out.empty())
    throw InputError(json_path + ": no particle generated (spacing " + fmt_num(s) +
                     " too large for the outline?)");
  return out;
}

}  // namespace pfem
