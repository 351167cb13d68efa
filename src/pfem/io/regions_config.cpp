// Parser of the `regions`, `layers` and `groups` sections (docs/case-file.md). Same conventions as
// io/case.cpp: every object is read through a json_reader::Node (typed values, defaults mirrored
// into the resolved case, unknown keys rejected) and every error names its JSON path.
#include "pfem/io/regions_config.hpp"

#include "pfem/geometry/polygon.hpp"
#include "pfem/io/json_reader.hpp"
#include "pfem/io/output_fields.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <set>

namespace pfem {

namespace {

using json = nlohmann::json;
using json_reader::as_point;
using json_reader::as_string;
using json_reader::fail;
using json_reader::got;
using json_reader::gt;
using json_reader::index;
using json_reader::list;
using json_reader::Node;
using json_reader::num;
using json_reader::suggestion;

// Names become history.csv column prefixes: [A-Za-z][A-Za-z0-9_]*.
void check_identifier(const std::string& s, const std::string& path) {
  const bool ok = !s.empty() && std::isalpha(static_cast<unsigned char>(s[0])) &&
                  std::all_of(s.begin(), s.end(), [](char ch) {
                    return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_';
                  });
  if (!ok)
    fail(path, "'" + s + "' is not a valid name: use a letter followed by letters, digits or '_' "
               "(it becomes a history.csv column prefix)");
}

// A simple polygon with >= 3 vertices and non-zero area, returned counter-clockwise.
std::vector<Vec2> parse_region_polygon(const json& v, const std::string& path) {
  if (!v.is_array()) fail(path, "expected an array of [x, y] points, " + got(v));
  if (v.size() < 3) fail(path, "a polygon needs at least 3 points, got " + std::to_string(v.size()));
  std::vector<Vec2> p;
  for (size_t i = 0; i < v.size(); ++i) p.push_back(as_point(v[i], index(path, i)));
  const size_t n = p.size();
  Vec2 lo = p[0], hi = p[0];
  for (const Vec2& q : p) lo = lo.cwiseMin(q), hi = hi.cwiseMax(q);
  const double size = (hi - lo).norm();
  const double eps = 1e-12 * size * size, tol = 1e-12 * size;
  const PolygonDefect d = find_polygon_defect(p, eps, tol, true);
  if (d.kind == PolygonDefect::ZeroEdge)
    fail(index(path, (d.i + 1) % n), "repeats the previous point (zero-length edge)");
  if (d) fail(path, defect_message(d, n, "polygon"));
  const double area2 = twice_signed_area(p);
  if (std::fabs(area2) <= eps) fail(path, "polygon encloses no area");
  if (area2 < 0) std::reverse(p.begin(), p.end());
  return p;
}

std::vector<std::string> names_of(const std::vector<RegionConfig>& v) {
  std::vector<std::string> out;
  for (const auto& r : v) out.push_back(r.name);
  return out;
}
std::vector<std::string> names_of(const std::vector<GroupConfig>& v) {
  std::vector<std::string> out;
  for (const auto& g : v) out.push_back(g.name);
  return out;
}

// "track": region names -> indices.
std::vector<int> parse_track(Node& n, const std::vector<RegionConfig>& regions) {
  std::vector<int> out;
  const json* t = n.find("track");
  json echo = json::array();
  if (t) {
    const std::string path = n.at("track");
    if (!t->is_array()) fail(path, "expected an array of region names, " + got(*t));
    const std::vector<std::string> names = names_of(regions);
    for (size_t i = 0; i < t->size(); ++i) {
      const std::string name = as_string((*t)[i], index(path, i));
      const auto it = std::find(names.begin(), names.end(), name);
      if (it == names.end())
        fail(index(path, i), "no region named '" + name + "' (regions: " +
                                 (names.empty() ? "none" : list(names)) + ")" +
                                 suggestion(name, names));
      const int k = static_cast<int>(it - names.begin());
      if (std::find(out.begin(), out.end(), k) != out.end())
        fail(index(path, i), "region '" + name + "' listed twice");
      out.push_back(k);
      echo.push_back(name);
    }
  }
  n.echo("track", echo);
  return out;
}

void parse_regions(Node& root, const CaseConfig& c, RegionsConfig& out) {
  std::vector<std::string> tool_names, body_names;
  for (const ToolConfig& t : c.tools) tool_names.push_back(t.name);
  for (const BodyConfig& b : c.bodies) body_names.push_back(b.name);
  for (Node& n : root.items("regions", false)) {
    RegionConfig r;
    r.json_path = n.path();
    r.name = n.text("name");
    check_identifier(r.name, n.at("name"));
    for (const RegionConfig& q : out.regions)
      if (q.name == r.name) fail(n.at("name"), "duplicate region name '" + r.name + "' (also " + q.json_path + ")");
    const bool poly = n.has("polygon"), rect = n.has("rectangle");
    if (poly == rect) fail(n.path(), "give exactly one of 'rectangle' or 'polygon'");
    if (rect) {
      const auto b = *n.opt_fixed<4>("rectangle", "[x0, y0, x1, y1]");
      if (!(b[0] < b[2]) || !(b[1] < b[3]))
        fail(n.at("rectangle"), "needs x0 < x1 and y0 < y1, got " + n.need("rectangle").dump());
      r.polygon = {Vec2(b[0], b[1]), Vec2(b[2], b[1]), Vec2(b[2], b[3]), Vec2(b[0], b[3])};
    } else {
      r.polygon = parse_region_polygon(n.need("polygon"), n.at("polygon"));
      n.echo("polygon", n.need("polygon"));
    }
    if (auto tool = n.opt_text("moves_with")) {
      const auto it = std::find(tool_names.begin(), tool_names.end(), *tool);
      if (it == tool_names.end())
        fail(n.at("moves_with"), "no tool named '" + *tool + "' (tools: " +
                                     (tool_names.empty() ? "none" : list(tool_names)) + ")" +
                                     suggestion(*tool, tool_names));
      r.moves_with = *tool;
      r.tool = static_cast<int>(it - tool_names.begin());
    }
    r.volume = n.opt_number("volume", gt(0));
    // Only these bodies count (e.g. the powder, not elastic tool bodies in the region).
    if (const json* b = n.find("bodies")) {
      if (!b->is_array() || b->empty())
        fail(n.at("bodies"), "expected a non-empty array of body names, " + got(*b));
      for (size_t k = 0; k < b->size(); ++k) {
        const std::string name = as_string((*b)[k], index(n.at("bodies"), k));
        const auto it = std::find(body_names.begin(), body_names.end(), name);
        if (it == body_names.end())
          fail(index(n.at("bodies"), k), "no body named '" + name + "' (bodies: " +
                                             list(body_names) + ")" + suggestion(name, body_names));
        r.bodies.push_back(static_cast<int>(it - body_names.begin()));
      }
      n.echo("bodies", *b);
    }
    n.finish();
    out.regions.push_back(std::move(r));
  }
}

void parse_layers(Node n, const CaseConfig& c, RegionsConfig& out) {
  LayersConfig L;
  L.json_path = n.path();
  std::vector<std::string> body_names;
  for (const BodyConfig& b : c.bodies) body_names.push_back(b.name);
  const std::string body = n.text("body");
  const auto it = std::find(body_names.begin(), body_names.end(), body);
  if (it == body_names.end())
    fail(n.at("body"), "no body named '" + body + "' (bodies: " + list(body_names) + ")" +
                           suggestion(body, body_names));
  L.body = static_cast<int>(it - body_names.begin());
  L.axis = n.choice_or("direction", "y", {"x", "y"}) == "x" ? 0 : 1;
  const bool count = n.has("count"), thick = n.has("thickness");
  if (count == thick) fail(n.path(), "give exactly one of 'count' or 'thickness'");
  const GeometryConfig& g = c.bodies[size_t(L.body)].geometry;
  if (g.outline.empty()) {  // a .msh body: the extent comes from its particles
    if (thick)
      fail(n.at("thickness"), "body '" + body + "' is read from a .msh file, whose extent is "
                              "known only from its nodes; give 'count' instead");
    L.origin = L.extent = std::numeric_limits<double>::quiet_NaN();
  } else {
    double lo = g.outline[0][L.axis], hi = lo;
    for (const Vec2& p : g.outline) lo = std::min(lo, p[L.axis]), hi = std::max(hi, p[L.axis]);
    L.origin = lo;
    L.extent = hi - lo;
  }
  if (count) {
    L.count = static_cast<int>(n.integer_or("count", 1, 1, 10000));
  } else {
    L.thickness = n.number("thickness", gt(0));
    L.count = std::max(1, static_cast<int>(std::ceil(L.extent / L.thickness - 1e-9)));
    if (L.count > 10000)
      fail(n.at("thickness"), num(L.thickness) + " mm makes " + std::to_string(L.count) +
                                  " layers (at most 10000)");
  }
  const std::vector<int> track = parse_track(n, out.regions);
  n.finish();
  for (int k = 0; k < L.count; ++k) {
    GroupConfig grp;
    grp.name = "layer" + std::to_string(k + 1);
    grp.json_path = L.json_path;
    grp.layer = k;
    grp.track = track;
    out.groups.push_back(std::move(grp));
  }
  out.layers = L;
}

void parse_groups(Node& root, const SelectionParser& parse_selection, RegionsConfig& out) {
  for (Node& n : root.items("groups", false)) {
    GroupConfig grp;
    grp.json_path = n.path();
    grp.name = n.text("name");
    check_identifier(grp.name, n.at("name"));
    if (grp.name == kOthersGroupName)
      fail(n.at("name"), std::string("'") + kOthersGroupName + "' is reserved (history column " +
                             others_in_region_column("<region>") + ")");
    for (const GroupConfig& q : out.groups)
      if (q.name == grp.name)
        fail(n.at("name"), "duplicate group name '" + grp.name + "' (also " +
                               (q.layer >= 0 ? "made by layers" : q.json_path) + ")");
    // "select": the selection syntax of the case file plus an optional "groups" list.
    const json& sel = n.need("select");
    const std::string sp = n.at("select");
    if (!sel.is_object()) fail(sp, "expected a selection object, " + got(sel));
    json geometric = sel;
    geometric.erase("groups");
    json resolved_select = json::object();
    if (!geometric.empty()) {
      // Read through a stand-in parent so the selection parser sees its usual layout and the
      // paths in its messages stay "groups[i].select...".
      const json holder = {{"select", geometric}};
      json holder_out = json::object();
      Node parent(holder, n.path(), holder_out);
      grp.select = parse_selection(parent, "select");
      resolved_select = holder_out["select"];
    }
    if (const auto g = sel.find("groups"); g != sel.end()) {
      const std::string gp = json_reader::join(sp, "groups");
      if (!g->is_array() || g->empty())
        fail(gp, "expected a non-empty array of group names, " + got(*g));
      const std::vector<std::string> names = names_of(out.groups);
      json echo = json::array();
      for (size_t i = 0; i < g->size(); ++i) {
        const std::string name = as_string((*g)[i], index(gp, i));
        const auto it = std::find(names.begin(), names.end(), name);
        if (it == names.end())
          fail(index(gp, i), "no earlier group named '" + name + "' (groups are defined in order; " +
                                 "defined so far: " + (names.empty() ? "none" : list(names)) + ")" +
                                 (name == grp.name ? "" : suggestion(name, names)));
        grp.of_groups.push_back(static_cast<int>(it - names.begin()));
        echo.push_back(name);
      }
      resolved_select["groups"] = echo;
    }
    if (!grp.select && grp.of_groups.empty())
      fail(sp, "select nothing: give selection keys (body, box, segment, circle, nearest) and/or "
               "'groups'");
    n.echo("select", resolved_select);
    grp.track = parse_track(n, out.regions);
    n.finish();
    out.groups.push_back(std::move(grp));
  }
}

// The history columns of the metrics (as analysis/regions.cpp names them) must not repeat each
// other or another column.
void check_columns(const CaseConfig& c, const RegionsConfig& r) {
  const std::vector<std::string> base = history_column_names();
  std::set<std::string> taken(base.begin(), base.end());
  for (const ProbeConfig& p : c.output.probes) taken.insert(p.name);
  for (const ToolConfig& t : c.tools) taken.insert(t.name + "_fx"), taken.insert(t.name + "_fy");
  auto add = [&](const std::string& col, const std::string& path) {
    if (!taken.insert(col).second)
      fail(path, "its history column '" + col + "' would repeat another column; rename it");
  };
  for (const RegionConfig& reg : r.regions)
    for (const char* s : kRegionColumnSuffixes) add(reg.name + s, reg.json_path + ".name");
  for (const GroupConfig& g : r.groups)
    for (int k : g.track)
      add(group_in_region_column(g.name, r.regions[size_t(k)].name), g.json_path);
  std::vector<uint8_t> tracked(r.regions.size(), 0);
  for (const GroupConfig& g : r.groups)
    for (int k : g.track) tracked[size_t(k)] = 1;
  for (size_t k = 0; k < r.regions.size(); ++k)
    if (tracked[k])
      add(others_in_region_column(r.regions[k].name), r.regions[k].json_path + ".name");
}

}  // namespace

std::shared_ptr<const RegionsConfig> parse_regions_config(Node& root, const CaseConfig& c,
                                                          const SelectionParser& parse_selection) {
  const bool any = root.given("regions") || root.given("layers") || root.given("groups");
  if (!any) return nullptr;
  auto out = std::make_shared<RegionsConfig>();
  parse_regions(root, c, *out);
  if (root.given("layers")) parse_layers(root.child("layers"), c, *out);
  parse_groups(root, parse_selection, *out);
  check_columns(c, *out);
  return out;
}

}  // namespace pfem
