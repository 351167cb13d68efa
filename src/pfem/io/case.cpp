// Case-file parser: JSON -> CaseConfig, with defaults, range checks and path-qualified messages.
//
// Every JSON object is read through a `Node` (io/json_reader.hpp), which knows its dotted path,
// hands out typed values, mirrors them into the `resolved` tree and rejects unknown keys.
// Sections are plain functions over Nodes, in a fixed order so that cross references
// (material names, body names, end_time) are known when they are needed.
#include "pfem/io/case.hpp"

#include "pfem/contact/friction_registry.hpp"
#include "pfem/geometry/polygon.hpp"
#include "pfem/io/json_reader.hpp"
#include "pfem/io/output_fields.hpp"
#include "pfem/io/parameter_block.hpp"
#include "pfem/material/material_registry.hpp"
#include "pfem/io/regions_config.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <filesystem>
#include <limits>
#include <set>

namespace pfem {

namespace {

using json = nlohmann::json;
using json_reader::any;
using json_reader::as_fixed;
using json_reader::as_number;
using json_reader::as_numbers;
using json_reader::as_point;
using json_reader::as_string;
using json_reader::fail;
using json_reader::ge;
using json_reader::got;
using json_reader::gt;
using json_reader::index;
using json_reader::interval;
using json_reader::join;
using json_reader::list;
using json_reader::Node;
using json_reader::num;
using json_reader::Range;
using json_reader::suggestion;
constexpr double kInf = std::numeric_limits<double>::infinity();

// ---------------------------------------------------------------- polygons and time tables

std::vector<Vec2> as_polygon(const json& v, const std::string& path) {
  if (!v.is_array()) fail(path, "expected an array of [x, y] points, " + got(v));
  if (v.size() < 3) fail(path, "a polygon needs at least 3 points, got " + std::to_string(v.size()));
  std::vector<Vec2> pts;
  for (size_t i = 0; i < v.size(); ++i) pts.push_back(as_point(v[i], index(path, i)));
  return pts;
}

// Rows [t, v1, ..., v_ncols] with strictly increasing t.
TimeTable as_table(const json& v, const std::string& path, size_t ncols, const std::string& what) {
  if (!v.is_array()) fail(path, "expected an array of [t, " + what + "] rows, " + got(v));
  if (v.empty()) fail(path, "a table needs at least one row");
  TimeTable table;
  for (size_t k = 0; k < v.size(); ++k) {
    const std::string rp = index(path, k);
    if (!v[k].is_array()) fail(rp, "expected a row [t, " + what + "], " + got(v[k]));
    if (v[k].size() != ncols + 1)
      fail(rp, "expected " + std::to_string(ncols + 1) + " numbers [t, " + what + "], got " +
                   std::to_string(v[k].size()));
    const auto row = as_numbers(v[k], rp, ncols + 1);
    if (!table.t.empty() && row[0] <= table.t.back())
      fail(rp, "time must increase from row to row: t = " + num(row[0]) + " follows t = " +
                   num(table.t.back()));
    table.t.push_back(row[0]);
    table.values.emplace_back(row.begin() + 1, row.end());
  }
  return table;
}

// ---------------------------------------------------------------- tool outlines

// Points [x, y] of a tool outline: a polyline (open) or a polygon closed implicitly (closed).
// Consecutive points must differ; a closed outline must not repeat its first point at the end.
std::vector<Vec2> as_outline(const json& v, const std::string& path, bool closed) {
  if (!v.is_array()) fail(path, "expected an array of [x, y] points, " + got(v));
  const size_t need = closed ? 3 : 2;
  if (v.size() < need)
    fail(path, std::string(closed ? "a closed outline" : "an open outline") + " needs at least " +
                   std::to_string(need) + " points, got " + std::to_string(v.size()) +
                   (closed && v.size() == 2 ? " (set \"closed\": false for a single segment)" : ""));
  std::vector<Vec2> pts;
  for (size_t i = 0; i < v.size(); ++i) {
    pts.push_back(as_point(v[i], index(path, i)));
    if (i > 0 && pts[i] == pts[i - 1])
      fail(index(path, i), "same point as " + index("outline", i - 1) + " (zero-length edge)");
  }
  if (closed && pts.back() == pts.front())
    fail(index(path, pts.size() - 1),
         "repeats the first point; a closed outline is closed implicitly, leave the last point out");
  return pts;
}

// Rejects a closed outline whose edges cross, touch or fold back onto each other, then one that
// encloses no area or runs clockwise.
void check_closed_outline(const std::vector<Vec2>& p, const std::string& path) {
  const size_t n = p.size();
  Vec2 lo = p[0], hi = p[0];
  for (const Vec2& q : p) lo = lo.cwiseMin(q), hi = hi.cwiseMax(q);
  const double size = (hi - lo).norm();
  const double eps = 1e-12 * size * size, tol = 1e-12 * size;
  if (const PolygonDefect d = find_polygon_defect(p, eps, tol, false))
    fail(path, defect_message(d, n, "closed outline"));
  const double area2 = twice_signed_area(p);
  if (std::fabs(area2) <= eps) fail(path, "closed outline encloses no area");
  if (area2 < 0)
    fail(path, "closed outline is clockwise; list the vertices counter-clockwise (tool material "
               "on the left)");
}

// Side of x relative to an open polyline, judged at its nearest point: +1 left (the tool's
// material side), -1 right, 0 undecided (on the line, or nearest to an end point).
int side_of_polyline(const Vec2& x, const std::vector<Vec2>& p) {
  double best = kInf, best_s = 0;
  size_t best_i = 0;
  for (size_t i = 0; i + 1 < p.size(); ++i) {
    const SegmentProjection q = project_on_segment(x, p[i], p[i + 1]);
    if (q.distance < best) best = q.distance, best_i = i, best_s = std::clamp(q.t, 0.0, 1.0);
  }
  auto sign = [](double v) { return v > 0 ? 1 : (v < 0 ? -1 : 0); };
  if (best_s > 0 && best_s < 1) return sign(cross(p[best_i + 1] - p[best_i], x - p[best_i]));
  const size_t v = best_s <= 0 ? best_i : best_i + 1;
  if (v == 0 || v + 1 == p.size()) return 0;
  // Nearest to an interior vertex: x is in the outer wedge of the corner, which is on the right
  // of a left turn and on the left of a right turn.
  const int turn = sign(cross(p[v] - p[v - 1], p[v + 1] - p[v]));
  return turn != 0 ? -turn : sign(cross(p[v + 1] - p[v], x - p[v]));
}

// ---------------------------------------------------------------- sections

struct Context {
  std::filesystem::path folder;          // of the case file, for relative msh paths
  std::vector<std::string> body_names;
  std::vector<std::string> tool_names;
};

}  // namespace

namespace {

void parse_analysis(Node n, CaseConfig& c) {
  const auto type = n.choice_or("type", "plane_strain", {"plane_strain", "axisymmetric"});
  c.analysis = type == "axisymmetric" ? AnalysisType::Axisymmetric : AnalysisType::PlaneStrain;
  c.thickness = n.number_or("thickness", 1.0, gt(0));
  c.jaumann_rate = n.choice_or("stress_rate", "truesdell", {"truesdell", "jaumann"}) == "jaumann";
  n.finish();
}

void parse_time(Node n, TimeConfig& t) {
  t.scheme = n.enum_or("scheme", TimeScheme::QuasiStatic);
  if (n.given("dt") && n.need("dt").is_array()) {
    // Stages [[t_start, dt], ...]: the first starts at 0; each dt > 0.
    const TimeTable table = as_table(n.need("dt"), n.at("dt"), 1, "dt");
    if (table.t.front() != 0)
      fail(index(n.at("dt"), 0), "the first stage must start at t = 0, got " + num(table.t.front()));
    for (size_t k = 0; k < table.t.size(); ++k) {
      if (!(table.values[k][0] > 0))
        fail(index(n.at("dt"), k), "dt must be > 0, got " + num(table.values[k][0]));
      t.dt_stages.emplace_back(table.t[k], table.values[k][0]);
    }
    n.echo("dt", n.need("dt"));
    t.dt = t.dt_stages.front().second;
  } else {
    t.dt = n.number("dt", gt(0));
  }
  t.end_time = n.number("end_time", gt(0));
  if (t.end_time < t.dt)
    fail(n.at("end_time"), "must be >= " + n.at("dt") + " (" + num(t.dt) + "), got " + num(t.end_time));

  Node bossak = n.child("bossak");
  Range alpha_range = interval(-1.0 / 3.0 - 1e-12, 0, false, false);
  alpha_range.text = "in [-1/3, 0]";
  t.bossak_alpha = bossak.number_or("alpha", -1.0 / 3.0, alpha_range);
  bossak.finish();

  // Bossak's consistent Newmark parameters unless given explicitly.
  const double a = t.scheme == TimeScheme::Bossak ? t.bossak_alpha : 0.0;
  Node newmark = n.child("newmark");
  t.newmark_beta = newmark.number_or("beta", 0.25 * (1 - a) * (1 - a), interval(0, 0.5, true, false));
  t.newmark_gamma = newmark.number_or("gamma", 0.5 - a, interval(0.5, 1, false, false));
  newmark.finish();

  t.predictor = n.enum_or("predictor", Predictor::Zero);
  Node rayleigh = n.child("rayleigh");
  t.rayleigh_mass = rayleigh.number_or("mass", 0, ge(0));
  t.rayleigh_stiffness = rayleigh.number_or("stiffness", 0, ge(0));
  rayleigh.finish();
  t.max_cutbacks = static_cast<int>(n.integer_or("max_cutbacks", 6, 0, 60));
  t.min_dt = n.number_or("min_dt", 0, ge(0));
  if (t.min_dt > t.min_stage_dt())
    fail(n.at("min_dt"), "must be <= " + n.at("dt") + " (" + num(t.min_stage_dt()) + "), got " +
                             num(t.min_dt));
  if (!t.dt_stages.empty() && t.dt_stages.back().first >= t.end_time)
    fail(index(n.at("dt"), t.dt_stages.size() - 1),
         "a stage must start before end_time (" + num(t.end_time) + "), got t = " +
             num(t.dt_stages.back().first));
  n.finish();
}

void parse_newton(Node n, NewtonConfig& s) {
  s.max_iterations = static_cast<int>(n.integer_or("max_iterations", 25, 1, 100000));
  s.residual_tolerance = n.number_or("residual_tolerance", 1e-8, gt(0));
  s.displacement_tolerance = n.number_or("displacement_tolerance", 1e-8, gt(0));
  s.penetration_tolerance = n.number_or("penetration_tolerance", 1e-3, gt(0));
  s.linear_solver = n.enum_or("linear_solver", LinearSolverPolicy::Auto);
  s.line_search = n.flag_or("line_search", false);
  s.contact_freeze_after =
      static_cast<int>(n.integer_or("contact_freeze_after", 0, 0, 100000));
  s.max_increment_over_h = n.number_or("max_increment_over_h", 0.0, ge(0));
  s.accept_residual = n.number_or("accept_residual", 0.0, ge(0));
  if (s.accept_residual > 0 && s.accept_residual < s.residual_tolerance)
    fail(n.at("accept_residual"), "must be 0 (off) or >= residual_tolerance (" +
                                      num(s.residual_tolerance) + "), got " +
                                      num(s.accept_residual));
  if (s.accept_residual >= 1)
    fail(n.at("accept_residual"), "must be < 1 (a relative residual), got " + num(s.accept_residual));
  s.trace = n.flag_or("trace", false);
  n.finish();
}

void parse_remeshing(Node n, RemeshConfig& r, std::vector<std::string>& warnings) {
  r.alpha = n.number_or("alpha", 1.2, gt(0.5));
  if (r.alpha <= 1.0)
    warnings.push_back(n.at("alpha") + ": " + num(r.alpha) +
                       " <= 1 removes elements even from an undistorted particle lattice; "
                       "values of 1.2-1.4 are usual");
  r.every = static_cast<int>(n.integer_or("every", 1, 0, INT_MAX));
  r.smoothing = n.enum_or("smoothing", SmoothingMode::Incremental);
  r.keep_element_state = n.flag_or("keep_element_state", false);
  r.merge_distance = n.number_or("merge_distance", 0.0, ge(0));
  if (r.merge_distance > 0.5)
    fail(n.at("merge_distance"),
         num(r.merge_distance) +
             " would merge particles of an undistorted lattice (their neighbours are 1 h0 "
             "apart); use about 0.05-0.2");
  if (r.merge_distance > 0 && r.every == 0)
    fail(n.at("merge_distance"), "needs remeshing (every > 0): merged particles leave the mesh");
  r.tool_overlap_depth = n.number_or("tool_overlap_depth", 0.05, ge(0));
  if (r.tool_overlap_depth > 0.5)
    fail(n.at("tool_overlap_depth"),
         num(r.tool_overlap_depth) +
             " would keep triangles that a tool passes through the middle of (the centre of an "
             "equilateral triangle of side h is 0.29 h from its edges); use about 0.05, or 0 "
             "to turn the check off");
  n.finish();
}

// One material object (a "materials" entry; also the material of a material-point case): its
// model's parameters as the material registry declares them.
MaterialConfig parse_material(Node& n, const std::string& name) {
  MaterialConfig m;
  m.name = name;
  m.json_path = n.path();
  m.type = n.text_or("type", "linear_elastic", false);
  const MaterialModel* model = MaterialModels::find(m.type);
  if (!model) {
    const std::vector<std::string> known = MaterialModels::names();
    fail(n.at("type"), "unknown material type '" + m.type + "' (known: " + list(known) + ")" +
                           suggestion(m.type, known));
  }
  m.parameters = parse_parameters(n, model->parameters);
  m.E = m.parameters.number("E");
  m.nu = m.parameters.number("nu");
  m.density = m.parameters.number("density");
  n.finish();
  return m;
}

void parse_materials(Node& root, CaseConfig& c) {
  const json& mats = root.need("materials");
  const std::string path = root.at("materials");
  if (!mats.is_object()) fail(path, "expected an object of named materials, " + got(mats));
  if (mats.empty()) fail(path, "define at least one material");
  json& out = root.out()["materials"] = json::object();
  for (const auto& item : mats.items()) {
    if (item.key().empty()) fail(path, "material names must not be empty");
    Node n(item.value(), join(path, item.key()), out[item.key()]);
    c.materials.push_back(parse_material(n, item.key()));
  }
}

SpacingField parse_spacing_field(Node f, std::vector<std::string>& warnings) {
  SpacingField sf;
  const bool point = f.has("point"), segment = f.has("segment"), segments = f.has("segments");
  if (int(point) + int(segment) + int(segments) != 1)
    fail(f.path(), "give exactly one of 'point', 'segment' or 'segments'");
  if (point) {
    sf.a = sf.b = f.point("point");
  } else if (segments) {
    // Several segments: the spacing is `min` along each, graded by the distance to the nearest.
    const json& v = *f.find("segments");
    const std::string path = f.at("segments");
    if (!v.is_array() || v.empty())
      fail(path, "must be a non-empty list of segments [x0, y0, x1, y1]");
    json echoed = json::array();
    for (size_t k = 0; k < v.size(); ++k) {
      const auto s = as_fixed<4>(v[k], index(path, k), "[x0, y0, x1, y1]");
      const Vec2 p(s[0], s[1]), q(s[2], s[3]);
      if ((q - p).norm() == 0) fail(index(path, k), "has zero length");
      if (k == 0)
        sf.a = p, sf.b = q;
      else
        sf.more.push_back({p, q});
      echoed.push_back(s);
    }
    sf.segment = true;
    f.echo("segments", echoed);
  } else {
    const auto s = *f.opt_fixed<4>("segment", "[x0, y0, x1, y1]");
    sf.a = Vec2(s[0], s[1]);
    sf.b = Vec2(s[2], s[3]);
    sf.segment = true;
    if ((sf.b - sf.a).norm() == 0)
      fail(f.at("segment"), "has zero length (use 'point' for a single point)");
  }
  sf.min = f.number("min", gt(0));
  Range growth = interval(0, SpacingField::max_growth, false, false);
  sf.growth = f.number("growth", growth);
  if (sf.growth > SpacingField::gentle_growth)
    warnings.push_back(f.at("growth") + ": " + num(sf.growth) + " > " +
                       num(SpacingField::gentle_growth) +
                       " grades the spacing quickly; the particle cloud (and the mesh) gets "
                       "poorer; values up to 0.2-0.3 are usual");
  sf.max = f.number("max", gt(0));
  if (sf.max < sf.min)
    fail(f.at("max"), "must be >= " + f.at("min") + " (" + num(sf.min) + "), got " + num(sf.max));
  f.finish();
  return sf;
}

void parse_geometry(Node n, GeometryConfig& g, const Context& ctx,
                    std::vector<std::string>& warnings) {
  const bool poly = n.has("polygon"), rect = n.has("rectangle"), msh = n.has("msh");
  if (int(poly) + int(rect) + int(msh) != 1)
    fail(n.path(), "give exactly one of 'polygon', 'rectangle' or 'msh'");
  if (poly) {
    g.outline = as_polygon(n.need("polygon"), n.at("polygon"));
    n.echo("polygon", n.need("polygon"));
  }
  if (rect) {
    const auto r = *n.opt_fixed<4>("rectangle", "[xmin, ymin, xmax, ymax]");
    if (!(r[0] < r[2]) || !(r[1] < r[3]))
      fail(n.at("rectangle"),
           "needs xmin < xmax and ymin < ymax, got " + n.need("rectangle").dump());
    g.outline = {Vec2(r[0], r[1]), Vec2(r[2], r[1]), Vec2(r[2], r[3]), Vec2(r[0], r[3])};
  }
  if (const json* holes = n.find("holes")) {
    if (msh) fail(n.at("holes"), "holes cannot be combined with 'msh' (the mesh defines them)");
    if (!holes->is_array()) fail(n.at("holes"), "expected an array of polygons, " + got(*holes));
    for (size_t i = 0; i < holes->size(); ++i)
      g.holes.push_back(as_polygon((*holes)[i], index(n.at("holes"), i)));
    n.echo("holes", *holes);
  } else if (!msh) {
    n.echo("holes", json::array());
  }
  if (n.given("spacing_field")) {
    if (msh)
      fail(n.at("spacing_field"), "cannot be combined with 'msh' (the mesh gives the nodes)");
    g.spacing_field = parse_spacing_field(n.need_child("spacing_field"), warnings);
    // The graded fill places its own points: the lattice options would be silently ignored.
    for (const char* key : {"fill", "jitter", "seed"})
      if (n.given(key))
        fail(n.at(key), "not used with 'spacing_field' (the graded fill is not a lattice)");
    g.spacing = n.number_or("spacing", g.spacing_field->max, gt(0));
    g.boundary_nodes = n.flag_or("boundary_nodes", true);
    if (!g.boundary_nodes)
      fail(n.at("boundary_nodes"),
           "must be true with 'spacing_field' (the graded fill grows inwards from the outline)");
  } else {
    if (msh)
      g.spacing = n.opt_number("spacing", gt(0)).value_or(0.0);
    else
      g.spacing = n.number("spacing", gt(0));
    g.fill = n.enum_or("fill", FillPattern::Regular);
    g.jitter = n.number_or("jitter", 0.2, interval(0, 0.5, false, true));
    g.seed = static_cast<unsigned>(n.integer_or("seed", 1, 0, UINT_MAX));
    g.boundary_nodes = n.flag_or("boundary_nodes", true);
  }
  if (msh) {
    std::filesystem::path p = n.text("msh");
    if (p.is_relative() && !ctx.folder.empty()) p = ctx.folder / p;
    p = p.lexically_normal();
    g.msh_file = p.string();
    std::error_code ec;
    if (!std::filesystem::is_regular_file(p, ec)) fail(n.at("msh"), "file not found: '" + g.msh_file + "'");
    n.echo("msh", g.msh_file);
  }
  n.finish();
}

// "duplicate body name 'x' (also bodies[k])" if `name` is already in `names`.
void reject_duplicate(const std::vector<std::string>& names, const std::string& name,
                      const std::string& at, const char* kind, const char* section) {
  const auto dup = std::find(names.begin(), names.end(), name);
  if (dup != names.end())
    fail(at, std::string("duplicate ") + kind + " name '" + name + "' (also " + section + "[" +
                 std::to_string(dup - names.begin()) + "])");
}

void parse_bodies(Node& root, CaseConfig& c, Context& ctx) {
  std::vector<std::string> material_names;
  for (const auto& m : c.materials) material_names.push_back(m.name);
  for (Node& n : root.items("bodies", true)) {
    BodyConfig b;
    b.json_path = n.path();
    b.name = n.text("name");
    reject_duplicate(ctx.body_names, b.name, n.at("name"), "body", "bodies");
    b.material = n.text("material");
    const auto m = std::find(material_names.begin(), material_names.end(), b.material);
    if (m == material_names.end())
      fail(n.at("material"), "no material named '" + b.material + "' (defined: " +
                                 list(material_names) + ")" + suggestion(b.material, material_names));
    b.material_index = static_cast<int>(m - material_names.begin());
    parse_geometry(n.need_child("geometry"), b.geometry, ctx, c.warnings);
    b.initial_velocity = n.point_or("initial_velocity", Vec2::Zero());
    b.formulation = n.enum_or("formulation", ElementFormulation::Standard);
    n.finish();
    ctx.body_names.push_back(b.name);
    c.bodies.push_back(std::move(b));
  }
}

// ---- tools

void parse_tool_motion(Node n, ToolConfig& t) {
  t.motion = n.enum_or("type", ToolMotion::Fixed);
  if (t.motion == ToolMotion::Fixed) {
    if (n.given("table")) fail(n.at("table"), "motion type 'fixed' takes no table");
    if (n.given("rotation"))
      fail(n.at("rotation"), "a 'fixed' tool does not move; use type 'displacement' with the "
                             "table [[0, 0, 0]] to rotate it in place");
  } else {
    const std::string cols = t.motion == ToolMotion::Displacement ? "ux, uy" : "vx, vy";
    if (!n.has("table"))
      fail(n.at("table"), "required for motion type '" + std::string(to_string(t.motion)) + "' (rows [t, " + cols + "])");
    t.table = as_table(n.need("table"), n.at("table"), 2, cols);
    n.echo("table", n.need("table"));
    if (n.has("rotation")) {
      Node r = n.need_child("rotation");
      t.rotation_center = r.point("center");
      t.rotation = as_table(r.need("table"), r.at("table"), 1, "angle");
      r.echo("table", r.need("table"));
      r.finish();
    }
  }
  n.finish();
}

void parse_tools(Node& root, CaseConfig& c, Context& ctx) {
  for (Node& n : root.items("tools", false)) {
    ToolConfig t;
    t.json_path = n.path();
    t.name = n.text("name");
    const auto body = std::find(ctx.body_names.begin(), ctx.body_names.end(), t.name);
    if (body != ctx.body_names.end())
      fail(n.at("name"), "'" + t.name + "' is already the name of bodies[" +
                             std::to_string(body - ctx.body_names.begin()) +
                             "]; body and tool names must all be different");
    reject_duplicate(ctx.tool_names, t.name, n.at("name"), "tool", "tools");
    t.closed = n.flag_or("closed", true);
    t.outline = as_outline(n.need("outline"), n.at("outline"), t.closed);
    if (t.closed) check_closed_outline(t.outline, n.at("outline"));
    n.echo("outline", n.need("outline"));
    t.spacing = n.number("spacing", gt(0));
    parse_tool_motion(n.child("motion"), t);
    n.finish();
    ctx.tool_names.push_back(t.name);
    c.tools.push_back(std::move(t));
  }
}

// ---- contact

// `base` is the friction in effect when this object is absent (the contact defaults, or the
// built-in law for the defaults themselves). Parameters not given keep base's values when the
// law is the same; with another law they start from the law's defaults, and its required
// parameters (the coefficients) must be given.
FrictionConfig parse_friction(Node n, const FrictionConfig& base) {
  const std::string law = n.choice_or("law", base.law, FrictionLaws::names());
  const FrictionLawModel* model = FrictionLaws::find(law);
  const bool inherit = law == base.law && !base.parameters.numbers.empty();
  // A parameter of another law is a likely mix-up of laws: say so before asking for this law's.
  for (const FrictionLawModel& other : FrictionLaws::all()) {
    if (other.name == law) continue;
    for (const ParameterSpec& s : other.parameters) {
      bool own = false;
      for (const ParameterSpec& mine : model->parameters) own = own || mine.key == s.key;
      if (!own && n.given(s.key))
        fail(n.path(), "key '" + s.key + "' belongs to law '" + other.name +
                           "' (the law here is '" + law + "')");
    }
  }
  FrictionConfig f;
  f.law = law;
  f.parameters = parse_parameters(n, model->parameters, inherit ? &base.parameters : nullptr);
  f.model = model->make(f.parameters);
  n.finish();
  return f;
}

// The options shared by contact.defaults and every pair; absent ones keep base's values.
void parse_pair_options(Node& n, const ContactPairConfig& base, ContactPairConfig& p) {
  p.normal_penalty = n.number_or("normal_penalty", base.normal_penalty, gt(0));
  p.tangent_penalty = n.number_or("tangent_penalty", base.tangent_penalty, gt(0));
  p.shrink_factor = n.number_or("shrink_factor", base.shrink_factor, interval(0, 0.5, true, false));
  p.reach_alpha = n.number_or("reach_alpha", base.reach_alpha, gt(1));
  p.reference_gap = n.number_or("reference_gap", base.reference_gap, ge(0));
  p.friction = parse_friction(n.child("friction"), base.friction);
}

void parse_contact(Node n, CaseConfig& c, const Context& ctx) {
  ContactPairConfig defaults;
  {
    Node d = n.child("defaults");
    parse_pair_options(d, ContactPairConfig{}, defaults);
    d.finish();
  }
  // Contact entities: bodies first, then tools.
  std::vector<std::string> names = ctx.body_names;
  names.insert(names.end(), ctx.tool_names.begin(), ctx.tool_names.end());
  const int nbodies = static_cast<int>(ctx.body_names.size());
  auto is_tool = [&](int k) { return k >= nbodies; };

  for (Node& p : n.items("pairs", false)) {
    ContactPairConfig pair;
    pair.json_path = p.path();
    const std::string bp = p.at("bodies");
    const json& b = p.need("bodies");
    if (!b.is_array() || b.size() != 2)
      fail(bp, "expected two names [a, b] (bodies or tools; [a, a] for self-contact), got " + b.dump());
    int k[2];
    for (size_t i = 0; i < 2; ++i) {
      const std::string name = as_string(b[i], index(bp, i));
      const auto it = std::find(names.begin(), names.end(), name);
      if (it == names.end())
        fail(index(bp, i), "no body or tool named '" + name + "' (bodies: " + list(ctx.body_names) +
                               "; tools: " + (ctx.tool_names.empty() ? "none" : list(ctx.tool_names)) +
                               ")" + suggestion(name, names));
      k[i] = static_cast<int>(it - names.begin());
    }
    if (k[0] == k[1] && is_tool(k[0]))
      fail(bp, "tool '" + names[k[0]] + "' cannot be in contact with itself (self-contact is for "
               "deformable bodies)");
    if (is_tool(k[0]) && is_tool(k[1]))
      fail(bp, "'" + names[k[0]] + "' and '" + names[k[1]] + "' are both tools; two rigid tools "
               "cannot form a contact pair");
    if (is_tool(k[0])) std::swap(k[0], k[1]);  // the body first, the tool second
    for (const ContactPairConfig& q : c.contacts)
      if ((q.a_index == k[0] && q.b_index == k[1]) || (q.a_index == k[1] && q.b_index == k[0]))
        fail(bp, "the pair (" + names[k[0]] + ", " + names[k[1]] + ") is already defined in " +
                     q.json_path);
    pair.a_index = k[0], pair.b_index = k[1];
    pair.a = names[k[0]], pair.b = names[k[1]];
    p.echo("bodies", {pair.a, pair.b});
    parse_pair_options(p, defaults, pair);
    p.finish();
    c.contacts.push_back(std::move(pair));
  }
  n.finish();

  // An open tool with a whole body on its material side is most likely drawn the wrong way round.
  for (const ContactPairConfig& q : c.contacts) {
    if (!is_tool(q.b_index)) continue;
    const ToolConfig& tool = c.tools[size_t(q.b_index - nbodies)];
    const BodyConfig& body = c.bodies[size_t(q.a_index)];
    if (tool.closed || body.geometry.outline.empty()) continue;
    int material = 0, other = 0;
    for (const Vec2& x : body.geometry.outline) {
      const int side = side_of_polyline(x, tool.outline);
      material += side > 0, other += side < 0;
    }
    if (material > 0 && other == 0)
      c.warnings.push_back(tool.json_path + ".outline: body '" + body.name +
                           "' lies on the tool's material side (left of the outline as given); "
                           "reverse the order of the points if the tool is meant to be on the "
                           "other side");
  }
  for (size_t t = 0; t < c.tools.size(); ++t) {
    const int k = nbodies + static_cast<int>(t);
    const bool used = std::any_of(c.contacts.begin(), c.contacts.end(),
                                  [&](const ContactPairConfig& q) { return q.b_index == k; });
    if (!used)
      c.warnings.push_back(c.tools[t].json_path + ": tool '" + c.tools[t].name +
                           "' is in no contact pair, so nothing touches it");
  }
}

Selection parse_selection(Node& parent, const std::string& key, const Context& ctx) {
  Node n = parent.need_child(key);
  Selection s;
  s.json_path = n.path();
  s.body = n.opt_text("body");
  if (s.body && std::find(ctx.body_names.begin(), ctx.body_names.end(), *s.body) == ctx.body_names.end()) {
    const bool tool =
        std::find(ctx.tool_names.begin(), ctx.tool_names.end(), *s.body) != ctx.tool_names.end();
    fail(n.at("body"), "no body named '" + *s.body + "' (defined: " + list(ctx.body_names) + ")" +
                           (tool ? "; '" + *s.body + "' is a tool, and selections pick particles "
                                   "of bodies only (a tool moves by its 'motion')"
                                 : suggestion(*s.body, ctx.body_names)));
  }
  s.box = n.opt_fixed<4>("box", "[xmin, ymin, xmax, ymax]");
  if (s.box && ((*s.box)[0] > (*s.box)[2] || (*s.box)[1] > (*s.box)[3]))
    fail(n.at("box"), "needs xmin <= xmax and ymin <= ymax");
  s.segment = n.opt_fixed<4>("segment", "[x0, y0, x1, y1]");
  if (s.segment && (*s.segment)[0] == (*s.segment)[2] && (*s.segment)[1] == (*s.segment)[3])
    fail(n.at("segment"), "has zero length (use 'nearest' or a small 'circle' for a point)");
  s.circle = n.opt_fixed<3>("circle", "[cx, cy, r]");
  if (s.circle && !((*s.circle)[2] > 0))
    fail(n.at("circle"), "radius must be > 0, got " + num((*s.circle)[2]));
  s.nearest = n.opt_fixed<2>("nearest", "[x, y]");
  if (auto tol = n.opt_number("tolerance", ge(0))) s.tolerance = *tol;
  n.finish();
  if (!s.body && !s.box && !s.segment && !s.circle && !s.nearest)
    fail(n.path(), "select nothing: give at least one of body, box, segment, circle, nearest");
  if (s.nearest && (s.box || s.segment || s.circle))
    fail(n.path(), "'nearest' cannot be combined with box, segment or circle");
  return s;
}

// "value": a number (one prescribed component) or an array with one entry per component.
std::vector<double> component_values(const json& v, const std::string& path, size_t ncomp) {
  if (v.is_number()) {
    if (ncomp != 1)
      fail(path, "expected " + std::to_string(ncomp) +
                     " values (one per prescribed component), got a single number");
    return {as_number(v, path)};
  }
  if (v.is_array() && v.size() != ncomp)
    fail(path, "expected " + std::to_string(ncomp) + " value" + (ncomp == 1 ? "" : "s") +
                   " (one per prescribed component), got " + std::to_string(v.size()));
  return as_numbers(v, path, ncomp);
}

void parse_rotation(Node n, BoundaryConditionConfig& bc, const TimeConfig& time) {
  bc.rotation_center = n.point("center");
  const bool angle = n.has("angle"), table = n.has("table");
  if (angle == table) fail(n.path(), "give exactly one of 'angle' (final, rad) or 'table'");
  if (angle) {
    const double a = n.number("angle");
    bc.table.t = {0.0, time.end_time};
    bc.table.values = {{0.0}, {a}};
  } else {
    bc.table = as_table(n.need("table"), n.at("table"), 1, "angle");
    n.echo("table", n.need("table"));
  }
  n.finish();
}

// Each object of the optional array `key`, read by `parse` into an item that records its JSON
// path; unknown keys are rejected after `parse`.
template <class T, class Parse>
void parse_each(Node& root, const std::string& key, std::vector<T>& out, Parse&& parse) {
  for (Node& n : root.items(key, false)) {
    T item;
    item.json_path = n.path();
    parse(n, item);
    n.finish();
    out.push_back(std::move(item));
  }
}

void parse_boundary_conditions(Node& root, CaseConfig& c, const Context& ctx) {
  parse_each(root, "boundary_conditions", c.bcs, [&](Node& n, BoundaryConditionConfig& bc) {
    bc.select = parse_selection(n, "select", ctx);
    bc.type = n.enum_or("type", BcType::Fixed);
    if (const json* comps = n.find("components")) {
      const std::string p = n.at("components");
      if (!comps->is_array() || comps->empty() || comps->size() > 2)
        fail(p, "expected [\"x\"], [\"y\"] or [\"x\", \"y\"], got " + comps->dump());
      bc.components = {false, false};
      for (size_t i = 0; i < comps->size(); ++i) {
        const std::string s = as_string((*comps)[i], index(p, i));
        if (s != "x" && s != "y") fail(index(p, i), "must be \"x\" or \"y\", got '" + s + "'");
        bool& flag = bc.components[s == "x" ? 0 : 1];
        if (flag) fail(index(p, i), "component '" + s + "' given twice");
        flag = true;
      }
    }
    json comps_out = json::array();
    if (bc.components[0]) comps_out.push_back("x");
    if (bc.components[1]) comps_out.push_back("y");
    n.echo("components", comps_out);
    const size_t ncomp = size_t(bc.components[0]) + size_t(bc.components[1]);
    const std::string cols = ncomp == 1 ? "value" : "vx, vy";

    const bool has_value = n.has("value"), has_table = n.has("table"), has_rot = n.has("rotation");
    if (has_rot) {
      if (bc.type != BcType::Displacement) fail(n.at("rotation"), "only allowed with type 'displacement'");
      if (ncomp != 2) fail(n.at("components"), "a rotation prescribes both components (x and y)");
      if (has_value || has_table) fail(n.path(), "'rotation' cannot be combined with 'value' or 'table'");
      parse_rotation(n.need_child("rotation"), bc, c.time);
    } else if (bc.type == BcType::Fixed) {
      if (has_value || has_table) fail(n.at(has_value ? "value" : "table"), "type 'fixed' takes no value");
      bc.value.assign(ncomp, 0.0);
    } else {
      if (has_value == has_table)
        fail(n.path(), "type '" + std::string(to_string(bc.type)) + "' needs exactly one of 'value' or 'table'");
      if (has_value) {
        bc.value = component_values(n.need("value"), n.at("value"), ncomp);
        n.echo("value", n.need("value"));
      } else {
        bc.table = as_table(n.need("table"), n.at("table"), ncomp, cols);
        n.echo("table", n.need("table"));
      }
    }
  });
}

void parse_loads(Node& root, CaseConfig& c, const Context& ctx) {
  parse_each(root, "loads", c.loads, [&](Node& n, LoadConfig& l) {
    l.type = n.enum_or("type", LoadType::Pressure);
    l.select = parse_selection(n, "select", ctx);
    const json& v = n.need("value");
    if (l.type == LoadType::Pressure)
      l.value = {as_number(v, n.at("value"))};
    else
      l.value = as_numbers(v, n.at("value"), 2, "[x, y] for " + std::string(to_string(l.type)));
    n.echo("value", v);
    if (const json* ramp = n.find("ramp")) {
      l.table = as_table(*ramp, n.at("ramp"), 1, "factor");
      n.echo("ramp", *ramp);
    }
  });
}

void parse_initial_conditions(Node& root, CaseConfig& c, const Context& ctx) {
  for (Node& n : root.items("initial_conditions", false)) {
    InitialConditionConfig ic;
    ic.json_path = n.path();
    ic.select = parse_selection(n, "select", ctx);
    ic.velocity = n.opt_point("velocity");
    ic.angular_velocity = n.opt_number("angular_velocity");
    ic.rotation_center = n.opt_point("rotation_center");
    if (auto s = n.opt_fixed<4>("stress", "[sxx, syy, szz, sxy]"))
      ic.stress = Voigt((*s)[0], (*s)[1], (*s)[2], (*s)[3]);
    if (auto rho = n.opt_number("density", gt(0))) ic.density = *rho * units::g_per_cm3;
    n.finish();
    if (ic.angular_velocity && !ic.rotation_center)
      fail(n.at("rotation_center"), "required with 'angular_velocity'");
    if (ic.rotation_center && !ic.angular_velocity)
      fail(n.at("angular_velocity"), "required with 'rotation_center'");
    if (!ic.velocity && !ic.angular_velocity && !ic.stress && !ic.density)
      fail(n.path(), "sets nothing: give velocity, angular_velocity, stress or density");
    c.initial_conditions.push_back(std::move(ic));
  }
}


void parse_output(Node n, OutputConfig& o, const Context& ctx) {
  o.every = static_cast<int>(n.integer_or("every", 1, 1, INT_MAX));
  o.vtu = n.flag_or("vtu", true);
  const json* png = n.find("png");
  if (png && png->is_object()) {
    o.png = true;
    Node p = n.child("png");
    PngConfig& po = o.png_options;
    // The scalar fields the snapshot renderer can colour by (io/output_fields.hpp).
    static const std::vector<std::string> kPngFields = png_fields();
    po.field = p.choice_or("field", po.field, kPngFields);
    po.width = static_cast<int>(p.integer_or("width", po.width, 16, 20000));
    po.height = static_cast<int>(p.integer_or("height", po.height, 16, 20000));
    if (auto r = p.opt_fixed<2>("range", "[lo, hi]")) {
      if (!((*r)[0] < (*r)[1])) fail(p.at("range"), "needs lo < hi, got " + p.need("range").dump());
      po.range = r;
    }
    po.show_mesh = p.flag_or("show_mesh", po.show_mesh);
    p.finish();
  } else if (png && !png->is_boolean()) {
    fail(n.at("png"), "expected true, false or an object of png options, " + got(*png));
  } else {
    o.png = n.flag_or("png", false);
    if (o.png) {  // echo the options in effect
      json& out = n.out()["png"] = json::object();
      out["field"] = o.png_options.field;
      out["width"] = o.png_options.width;
      out["height"] = o.png_options.height;
      out["show_mesh"] = o.png_options.show_mesh;
    }
  }
  std::set<std::string> names;
  for (Node& p : n.items("probes", false)) {
    ProbeConfig pr;
    pr.json_path = p.path();
    pr.name = p.text("name");
    if (!names.insert(pr.name).second) fail(p.at("name"), "duplicate probe name '" + pr.name + "'");
    static const std::vector<std::string> kProbeQuantities = probe_quantities();
    pr.quantity = p.choice("quantity", kProbeQuantities);
    pr.select = parse_selection(p, "select", ctx);
    p.finish();
    o.probes.push_back(std::move(pr));
  }
  o.progress = n.flag_or("progress", true);
  n.finish();
}

}  // namespace

CaseConfig parse_case(const nlohmann::json& j, const std::string& source_path) {
  CaseConfig c;
  c.source_path = source_path;
  Context ctx;
  if (!source_path.empty()) ctx.folder = std::filesystem::path(source_path).parent_path();

  json resolved = json::object();
  Node root(j, "", resolved);
  c.title = root.text_or("title", "");
  root.choice_or("units", "mm-N-s-MPa", {"mm-N-s-MPa"});
  parse_analysis(root.child("analysis"), c);
  c.gravity = root.point_or("gravity", Vec2::Zero());
  parse_time(root.need_child("time"), c.time);
  parse_newton(root.child("newton"), c.newton);
  parse_remeshing(root.child("remeshing"), c.remesh, c.warnings);
  parse_materials(root, c);
  parse_bodies(root, c, ctx);
  parse_tools(root, c, ctx);
  parse_contact(root.child("contact"), c, ctx);
  parse_boundary_conditions(root, c, ctx);
  parse_loads(root, c, ctx);
  parse_initial_conditions(root, c, ctx);
  parse_output(root.child("output"), c.output, ctx);
  // Regions, particle groups and layers (io/regions_config.cpp), with the selection rules above.
  c.regions = parse_regions_config(root, c, [&](Node& parent, const std::string& key) {
    return parse_selection(parent, key, ctx);
  });
  // `report` is read by `pfem report` (analysis/report.cpp); here it is only kept and echoed.
  // (`sweep` never gets here: io/sweep.cpp expands it into plain cases first.)
  auto document = std::make_shared<CaseDocument>();
  if (const json* report = root.find("report")) document->report = resolved["report"] = *report;
  root.finish();
  document->resolved = std::move(resolved);
  c.document = std::move(document);
  return c;
}

const nlohmann::json& report_section(const CaseConfig& config) {
  static const nlohmann::json none;
  return config.document ? config.document->report : none;
}

const nlohmann::json& resolved_case(const CaseConfig& config) {
  static const nlohmann::json none;
  return config.document ? config.document->resolved : none;
}

MaterialConfig parse_material_config(const nlohmann::json& j, const std::string& json_path) {
  json resolved = json::object();
  Node n(j, json_path, resolved);
  const size_t dot = json_path.find_last_of('.');
  return parse_material(n, dot == std::string::npos ? json_path : json_path.substr(dot + 1));
}

CaseConfig load_case_file(const std::string& path) {
  return parse_case(json_reader::load_json_file(path, "case file"), path);
}

}  // namespace pfem
