// Region and group metrics (analysis/regions.hpp): SPEC §7.1 fill ratio and mass in die/shoe,
// §7.2 transfer index per zone and zone-7 inflow, mean chamber density.
#include "pfem/analysis/regions.hpp"

#include "pfem/geometry/polygon.hpp"
#include "pfem/io/output_fields.hpp"

#include <Eigen/Geometry>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace pfem {

namespace {

struct Box {
  Vec2 lo = Vec2::Constant(std::numeric_limits<double>::infinity());
  Vec2 hi = Vec2::Constant(-std::numeric_limits<double>::infinity());
  void add(const Vec2& p) { lo = lo.cwiseMin(p), hi = hi.cwiseMax(p); }
  bool overlaps(const Box& b) const {
    return lo.x() <= b.hi.x() && b.lo.x() <= hi.x() && lo.y() <= b.hi.y() && b.lo.y() <= hi.y();
  }
  bool contains(const Vec2& p, double tol) const {
    return p.x() >= lo.x() - tol && p.x() <= hi.x() + tol && p.y() >= lo.y() - tol &&
           p.y() <= hi.y() + tol;
  }
};

Box box_of(const std::vector<Vec2>& p) {
  Box b;
  for (const Vec2& q : p) b.add(q);
  return b;
}

AreaMoments triangle_moments(const Vec2& a, const Vec2& b, const Vec2& c) {
  const double area = 0.5 * cross(b - a, c - a);
  return {area, area * (a.x() + b.x() + c.x()) / 3.0};
}

// Moments of triangle ∩ polygon with caller-owned scratch buffers (no allocation once warm).
AreaMoments clip_moments_into(const std::array<Vec2, 3>& t, const std::vector<Vec2>& polygon,
                              std::vector<Vec2>& buf_a, std::vector<Vec2>& buf_b) {
  std::array<Vec2, 3> w = t;
  if (cross(w[1] - w[0], w[2] - w[0]) < 0) std::swap(w[1], w[2]);  // counter-clockwise window
  clip_to_half_plane(polygon, w[0], w[1], buf_a);
  clip_to_half_plane(buf_a, w[1], w[2], buf_b);
  clip_to_half_plane(buf_b, w[2], w[0], buf_a);
  return polygon_moments(buf_a);
}

}  // namespace

// ---------------------------------------------------------------- geometry

AreaMoments polygon_moments(const std::vector<Vec2>& p) {
  // Shoelace formulas: A = 1/2 sum c_i, Sx = 1/6 sum (x_i + x_{i+1}) c_i, c_i = p_i x p_{i+1}.
  AreaMoments m;
  const std::size_t n = p.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2& a = p[i];
    const Vec2& b = p[(i + 1) % n];
    const double c = cross(a, b);
    m.area += c;
    m.first_x += (a.x() + b.x()) * c;
  }
  m.area *= 0.5;
  m.first_x /= 6.0;
  return m;
}

AreaMoments clip_moments(const std::array<Vec2, 3>& triangle, const std::vector<Vec2>& polygon) {
  std::vector<Vec2> a, b;
  return clip_moments_into(triangle, polygon, a, b);
}

double volume_of(const AreaMoments& m, AnalysisType type, double thickness) {
  return type == AnalysisType::Axisymmetric ? 2 * M_PI * m.first_x : thickness * m.area;
}

// ---------------------------------------------------------------- set-up

RegionSet build_region_set(const RegionsConfig& config, const Model& model,
                           const std::vector<std::string>& body_names) {
  const Particles& P = model.particles;
  const std::size_t n = P.size();
  RegionSet set;
  set.tolerance = 1e-6 * model.model_size;  // as the default selection tolerance
  for (std::size_t i = 0; i < n; ++i)
    if (!model.is_tool_node(int32_t(i))) set.body_mass += P.mass[i];

  for (const RegionConfig& rc : config.regions) {
    RegionSet::Region r;
    r.name = rc.name;
    r.polygon0 = rc.polygon;
    r.tool = rc.tool;
    r.volume_override = rc.volume.value_or(0.0);
    r.convex = is_convex(rc.polygon);
    r.bodies_mass = set.body_mass;
    if (!rc.bodies.empty()) {
      r.body_in.assign(model.bodies.size(), 0);
      for (int b : rc.bodies) r.body_in.at(size_t(b)) = 1;
      r.bodies_mass = 0;
      for (std::size_t i = 0; i < n; ++i)
        if (!model.is_tool_node(int32_t(i)) && r.counts(P.body[i])) r.bodies_mass += P.mass[i];
    }
    if (r.tool >= 0) {
      const Tool& tool = model.tools.at(size_t(r.tool));
      r.anchor = tool.nodes.front();
      double best = -1;
      for (int32_t k : tool.nodes) {
        const double d = (P.x0[k] - P.x0[r.anchor]).squaredNorm();
        if (d > best) best = d, r.far = k;
      }
    }
    set.regions.push_back(std::move(r));
  }

  // Layer bands (SPEC §7.1 coloured layers): equal bands of the body along the axis at t = 0.
  double origin = 0, width = 1;
  int nbands = 0;
  if (config.layers) {
    const LayersConfig& L = *config.layers;
    origin = L.origin;
    double extent = L.extent;
    if (!std::isfinite(origin)) {  // .msh body: from its particles
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (int32_t i : model.bodies.at(size_t(L.body)).particles)
        lo = std::min(lo, P.x0[i][L.axis]), hi = std::max(hi, P.x0[i][L.axis]);
      origin = lo;
      extent = hi - lo;
    }
    nbands = L.count;
    width = L.thickness > 0 ? L.thickness : extent / L.count;
  }
  auto band_of = [&](double coordinate) {
    // Relative tolerance: a particle on a band limit goes to the upper band, whatever round-off.
    const int k = static_cast<int>(std::floor((coordinate - origin) / width + 1e-9));
    return std::clamp(k, 0, nbands - 1);
  };

  std::vector<uint8_t> mark(n, 0);
  for (const GroupConfig& gc : config.groups) {
    RegionSet::Group g;
    g.name = gc.name;
    g.track = gc.track;
    if (gc.layer >= 0) {
      const LayersConfig& L = *config.layers;
      for (int32_t i : model.bodies.at(size_t(L.body)).particles)
        if (band_of(P.x0[i][L.axis]) == gc.layer) g.particles.push_back(i);
      if (g.particles.empty()) {
        const double lo = origin + gc.layer * width;
        throw InputError(fmt::format(
            "{}: {} (band {:.6g} to {:.6g} mm in {}) has no particle; use fewer or thicker layers",
            gc.json_path, gc.name, lo, lo + width, L.axis == 0 ? "x" : "y"));
      }
    } else {
      // All given criteria: the selection AND the union of the listed groups.
      std::fill(mark.begin(), mark.end(), 0);
      if (gc.select) {
        for (int32_t i : select_particles(model, *gc.select, body_names)) mark[i] = 1;
      } else {
        for (std::size_t i = 0; i < n; ++i) mark[i] = !model.is_tool_node(int32_t(i));
      }
      if (!gc.of_groups.empty()) {
        std::vector<uint8_t> in_union(n, 0);
        for (int k : gc.of_groups)
          for (int32_t i : set.groups.at(size_t(k)).particles) in_union[i] = 1;
        for (std::size_t i = 0; i < n; ++i) mark[i] = mark[i] && in_union[i];
      }
      for (std::size_t i = 0; i < n; ++i)
        if (mark[i]) g.particles.push_back(static_cast<int32_t>(i));
      if (g.particles.empty())
        throw InputError(gc.json_path + ".select: the group has no particle (its selection and "
                                        "the listed groups have no particle in common)");
    }
    for (int32_t i : g.particles) g.initial_mass += P.mass[i];
    set.groups.push_back(std::move(g));
  }

  set.first_group.assign(n, -1);
  for (std::size_t k = set.groups.size(); k-- > 0;)
    for (int32_t i : set.groups[k].particles) set.first_group[i] = static_cast<int32_t>(k);

  for (std::size_t g = 0; g < set.groups.size(); ++g)
    for (int r : set.groups[g].track) set.regions.at(size_t(r)).groups.push_back(int(g));
  for (RegionSet::Region& r : set.regions) {
    if (r.groups.empty()) continue;
    r.in_tracked.assign(n, 0);
    for (int g : r.groups)
      for (int32_t i : set.groups[size_t(g)].particles) r.in_tracked[i] = 1;
    for (std::size_t i = 0; i < n; ++i)
      if (r.in_tracked[i]) r.tracked_mass += P.mass[i];
  }
  return set;
}

std::vector<Vec2> current_polygon(const RegionSet::Region& region, const Model& model) {
  if (region.tool < 0) return region.polygon0;
  const Particles& P = model.particles;
  const Tool& tool = model.tools.at(size_t(region.tool));
  const Vec2 a0 = P.x0[region.anchor], a = P.x[region.anchor];
  std::vector<Vec2> out = region.polygon0;
  if (!tool.rotates) {
    for (Vec2& p : out) p += a - a0;  // pure translation (exact)
    return out;
  }
  // Rigid motion of the tool: rotation of the anchor->far chord, then the anchor's translation.
  const Vec2 d0 = P.x0[region.far] - a0, d = P.x[region.far] - a;
  const double angle = std::atan2(cross(d0, d), d0.dot(d));
  const Eigen::Rotation2D<double> R(angle);
  for (Vec2& p : out) p = a + R * (p - a0);
  return out;
}

// ---------------------------------------------------------------- metrics

std::vector<RegionValues> compute_region_metrics(const RegionSet& set, const Model& model,
                                                 const std::vector<Triangle>& triangles,
                                                 const std::vector<StateVec>& gauss_state,
                                                 const std::vector<double>* node_mass) {
  const Particles& P = model.particles;
  const std::size_t n = P.size();
  const std::size_t nr = set.regions.size();
  std::vector<RegionValues> out(nr);
  std::vector<std::vector<Vec2>> poly(nr);
  std::vector<Box> box(nr);
  for (std::size_t r = 0; r < nr; ++r) {
    poly[r] = current_polygon(set.regions[r], model);
    box[r] = box_of(poly[r]);
    RegionValues& v = out[r];
    v.group_in.assign(set.regions[r].groups.size(), 0.0);
    if (set.regions[r].volume_override > 0) {
      v.volume = set.regions[r].volume_override;
    } else if (model.analysis == AnalysisType::Axisymmetric) {
      // Only the part at r >= 0 revolves into a volume.
      std::vector<Vec2> half;
      clip_to_half_plane(poly[r], Vec2(0, 1), Vec2(0, 0), half);
      v.volume = volume_of(polygon_moments(half), model.analysis, model.thickness);
    } else {
      v.volume = volume_of(polygon_moments(poly[r]), model.analysis, model.thickness);
    }
  }

  // Particles: mass inside each region, split by tracked group (a particle counts once per
  // group it belongs to) and "others" (in none of the region's tracked groups).
  std::vector<std::vector<int>> slot(nr);  // slot[r][g]: position of group g in region r's list
  for (std::size_t r = 0; r < nr; ++r) {
    slot[r].assign(set.groups.size(), -1);
    for (std::size_t j = 0; j < set.regions[r].groups.size(); ++j)
      slot[r][size_t(set.regions[r].groups[j])] = int(j);
  }
  std::vector<std::vector<double>> group_mass(nr);
  std::vector<double> others(nr, 0.0);
  for (std::size_t r = 0; r < nr; ++r) group_mass[r].assign(set.regions[r].groups.size(), 0.0);
  for (std::size_t r = 0; r < nr; ++r) {
    const RegionSet::Region& reg = set.regions[r];
    for (std::size_t i = 0; i < n; ++i) {
      if (model.is_tool_node(int32_t(i)) || !reg.counts(P.body[i]) ||
          !box[r].contains(P.x[i], set.tolerance))
        continue;
      if (!point_in_polygon(P.x[i], poly[r], set.tolerance)) continue;
      out[r].mass += P.mass[i];
      if (reg.groups.empty()) continue;
      if (!reg.in_tracked[i]) others[r] += P.mass[i];
    }
    // Tracked groups: over their members only.
    for (std::size_t j = 0; j < reg.groups.size(); ++j)
      for (int32_t i : set.groups[size_t(reg.groups[j])].particles)
        if (box[r].contains(P.x[i], set.tolerance) &&
            point_in_polygon(P.x[i], poly[r], set.tolerance))
          group_mass[r][j] += P.mass[i];
  }

  // Mesh-consistent particle densities m_a / V_a (V_a = lumped volume of the particle's
  // triangles) for bulk_density.
  const std::vector<double>& m_node = node_mass ? *node_mass : P.mass;
  std::vector<double> lumped(n, 0.0);
  for (const Triangle& t : triangles) {
    const AreaMoments m = triangle_moments(P.x[t[0]], P.x[t[1]], P.x[t[2]]);
    const double w = std::abs(volume_of(m, model.analysis, model.thickness)) / 3.0;
    for (int32_t a : t) lumped[a] += w;
  }
  // Triangles: exact clipped volume and mass of the mesh inside each region.
  std::vector<double> mesh_mass(nr, 0.0), lumped_mass(nr, 0.0);
  std::vector<Vec2> buf_a, buf_b;
  for (std::size_t e = 0; e < triangles.size(); ++e) {
    const Triangle& t = triangles[e];
    const std::array<Vec2, 3> x = {P.x[t[0]], P.x[t[1]], P.x[t[2]]};
    Box tb;
    for (const Vec2& p : x) tb.add(p);
    const double rho = gauss_state[e][kDensityOffset];
    double rho_lumped = 0;
    for (int32_t a : t) rho_lumped += lumped[a] > 0 ? m_node[a] / lumped[a] / 3.0 : 0.0;
    for (std::size_t r = 0; r < nr; ++r) {
      if (!tb.overlaps(box[r]) || !set.regions[r].counts(P.body[t[0]])) continue;
      AreaMoments m;
      if (set.regions[r].convex && convex_contains(poly[r], x[0]) &&
          convex_contains(poly[r], x[1]) && convex_contains(poly[r], x[2])) {
        m = triangle_moments(x[0], x[1], x[2]);
        if (m.area < 0) m.area = -m.area, m.first_x = -m.first_x;
      } else {
        m = clip_moments_into(x, poly[r], buf_a, buf_b);
      }
      const double vol = volume_of(m, model.analysis, model.thickness);
      out[r].mesh_volume += vol;
      mesh_mass[r] += rho * vol;
      lumped_mass[r] += rho_lumped * vol;
    }
  }

  for (std::size_t r = 0; r < nr; ++r) {
    RegionValues& v = out[r];
    const RegionSet::Region& reg = set.regions[r];
    v.mass_fraction = reg.bodies_mass > 0 ? v.mass / reg.bodies_mass : 0.0;
    v.fill_ratio = v.volume > 0 ? v.mesh_volume / v.volume : 0.0;
    v.mean_density = v.mesh_volume > 0 ? mesh_mass[r] / v.mesh_volume / units::g_per_cm3 : 0.0;
    v.bulk_density =
        v.mesh_volume > 0 ? lumped_mass[r] / v.mesh_volume / units::g_per_cm3 : 0.0;
    for (std::size_t j = 0; j < reg.groups.size(); ++j) {
      const double m0 = set.groups[size_t(reg.groups[j])].initial_mass;
      v.group_in[j] = m0 > 0 ? group_mass[r][j] / m0 : 0.0;
    }
    v.others_in = reg.tracked_mass > 0 ? others[r] / reg.tracked_mass : 0.0;
  }
  return out;
}

// ---------------------------------------------------------------- output

std::vector<std::string> region_columns(const RegionSet& set) {
  std::vector<std::string> cols;
  for (const auto& r : set.regions)
    for (const char* s : kRegionColumnSuffixes) cols.push_back(r.name + s);
  for (const auto& g : set.groups)
    for (int r : g.track)
      cols.push_back(group_in_region_column(g.name, set.regions[size_t(r)].name));
  for (const auto& r : set.regions)
    if (!r.groups.empty()) cols.push_back(others_in_region_column(r.name));
  return cols;
}

std::vector<double> region_column_values(const RegionSet& set,
                                         const std::vector<RegionValues>& values) {
  std::vector<double> out;
  for (const RegionValues& v : values)  // in the order of kRegionColumnSuffixes
    out.insert(out.end(),
               {v.mass, v.mass_fraction, v.fill_ratio, v.mean_density, v.bulk_density});
  for (std::size_t g = 0; g < set.groups.size(); ++g)
    for (int r : set.groups[g].track) {
      const auto& list = set.regions[size_t(r)].groups;
      const auto j = std::find(list.begin(), list.end(), int(g)) - list.begin();
      out.push_back(values[size_t(r)].group_in[size_t(j)]);
    }
  for (std::size_t r = 0; r < set.regions.size(); ++r)
    if (!set.regions[r].groups.empty()) out.push_back(values[r].others_in);
  return out;
}

nlohmann::json region_summary(const RegionSet& set, const std::vector<RegionValues>& values) {
  nlohmann::json regions = nlohmann::json::object(), groups = nlohmann::json::object();
  for (std::size_t r = 0; r < set.regions.size(); ++r) {
    const RegionValues& v = values[r];
    const RegionSet::Region& reg = set.regions[r];
    nlohmann::json j = {{"mass", v.mass},
                        {"mass_fraction", v.mass_fraction},
                        {"volume", v.volume},
                        {"mesh_volume", v.mesh_volume},
                        {"fill_ratio", v.fill_ratio},
                        {"mean_density", v.mean_density},
                        {"bulk_density", v.bulk_density}};
    if (!reg.groups.empty()) {
      nlohmann::json in = nlohmann::json::object();
      for (std::size_t k = 0; k < reg.groups.size(); ++k)
        in[set.groups[size_t(reg.groups[k])].name] = v.group_in[k];
      j["groups_in"] = in;
      j["others_in"] = v.others_in;
    }
    regions[reg.name] = j;
  }
  for (std::size_t g = 0; g < set.groups.size(); ++g) {
    nlohmann::json track = nlohmann::json::array();
    for (int r : set.groups[g].track) track.push_back(set.regions[size_t(r)].name);
    groups[set.groups[g].name] = {{"index", g},
                                  {"particles", set.groups[g].particles.size()},
                                  {"initial_mass", set.groups[g].initial_mass},
                                  {"track", track}};
  }
  return {{"regions", regions}, {"groups", groups}};
}

RegionMonitor::RegionMonitor(const CaseConfig& config, const Model& model) {
  if (!config.regions) return;
  std::vector<std::string> body_names;
  for (const BodyConfig& b : config.bodies) body_names.push_back(b.name);
  set_ = build_region_set(*config.regions, model, body_names);
}

std::string RegionMonitor::csv_header() const {
  std::string s;
  for (const std::string& c : region_columns(set_)) s += "," + c;
  return s;
}

std::string RegionMonitor::csv_values(const Model& model, const std::vector<Triangle>& triangles,
                                      const std::vector<StateVec>& gauss_state,
                                      const std::vector<double>* node_mass) const {
  if (!active()) return "";
  std::string s;
  for (double v : region_column_values(
           set_, compute_region_metrics(set_, model, triangles, gauss_state, node_mass)))
    s += fmt::format(",{:.12g}", v);
  return s;
}

void RegionMonitor::add_summary(nlohmann::json& summary, const Model& model,
                                const std::vector<Triangle>& triangles,
                                const std::vector<StateVec>& gauss_state,
                                const std::vector<double>* node_mass) const {
  if (!active()) return;
  nlohmann::json s = region_summary(
      set_, compute_region_metrics(set_, model, triangles, gauss_state, node_mass));
  summary["regions"] = s["regions"];
  summary["groups"] = s["groups"];
}

std::vector<double> RegionMonitor::group_field() const {
  return std::vector<double>(set_.first_group.begin(), set_.first_group.end());
}

}  // namespace pfem
