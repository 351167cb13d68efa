#include "pfem/model/model.hpp"

#include "pfem/geometry/polygon.hpp"
#include "pfem/model/particle_generation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace pfem {

void Particles::resize(std::size_t n) {
  x.resize(n, Vec2::Zero());
  x0.resize(n, Vec2::Zero());
  v.resize(n, Vec2::Zero());
  a.resize(n, Vec2::Zero());
  mass.resize(n, 0.0);
  h.resize(n, 0.0);
  body.resize(n, -1);
  contact_traction.resize(n, Vec2::Zero());
  contact_pressure.resize(n, 0.0);
  state.resize(n, StateVec::Zero());
  on_boundary.resize(n, 0);
  is_free.resize(n, 0);
  normal.resize(n, Vec2::Zero());
}

std::vector<int32_t> select_particles(const Model& model, const Selection& sel,
                                      const std::vector<std::string>& body_names) {
  const Particles& P = model.particles;
  const double tol = sel.tolerance >= 0 ? sel.tolerance : 1e-6 * model.model_size;
  int body = -1;
  if (sel.body) {
    auto it = std::find(body_names.begin(), body_names.end(), *sel.body);
    if (it == body_names.end())
      throw InputError(fmt::format("{}.body: no body named '{}'", sel.json_path, *sel.body));
    body = static_cast<int>(it - body_names.begin());
  }
  std::vector<int32_t> out;
  if (sel.nearest) {
    const Vec2 q((*sel.nearest)[0], (*sel.nearest)[1]);
    double best = std::numeric_limits<double>::infinity();
    int32_t arg = -1;
    for (std::size_t i = 0; i < P.size(); ++i) {
      if ((body >= 0 && P.body[i] != body) || model.is_tool_node(int32_t(i))) continue;
      const double d = (P.x0[i] - q).squaredNorm();
      if (d < best) best = d, arg = static_cast<int32_t>(i);
    }
    if (arg >= 0) out.push_back(arg);
  } else {
    for (std::size_t i = 0; i < P.size(); ++i) {
      const Vec2& p = P.x0[i];
      if ((body >= 0 && P.body[i] != body) || model.is_tool_node(int32_t(i))) continue;
      if (sel.box) {
        const auto& b = *sel.box;
        if (p.x() < b[0] - tol || p.x() > b[2] + tol || p.y() < b[1] - tol || p.y() > b[3] + tol)
          continue;
      }
      if (sel.segment) {
        const auto& s = *sel.segment;
        if (point_segment_distance(p, Vec2(s[0], s[1]), Vec2(s[2], s[3])) > tol) continue;
      }
      if (sel.circle) {
        const auto& c = *sel.circle;
        if ((p - Vec2(c[0], c[1])).norm() > c[2] + tol) continue;
      }
      out.push_back(static_cast<int32_t>(i));
    }
  }
  if (out.empty())
    throw InputError(fmt::format("{}: the selection matches no particle", sel.json_path));
  return out;
}

Model build_model(const CaseConfig& config) {
  Model model;
  model.analysis = config.analysis;
  model.thickness = config.thickness;
  model.gravity = config.gravity;
  for (const auto& mc : config.materials) model.materials.push_back(make_material(mc));

  std::vector<std::string> body_names;
  Particles& P = model.particles;
  double min_spacing = std::numeric_limits<double>::infinity();
  for (std::size_t b = 0; b < config.bodies.size(); ++b) {
    const BodyConfig& bc = config.bodies[b];
    const std::string path = fmt::format("bodies[{}].geometry", b);
    std::vector<Vec2> pts = bc.geometry.msh_file.empty()
                                ? generate_particles(bc.geometry, path)
                                : read_gmsh_nodes(bc.geometry.msh_file, path + ".msh");
    Body body;
    body.name = bc.name;
    body.material = bc.material_index;
    body.formulation = bc.formulation;
    const std::size_t first = P.size();
    P.resize(first + pts.size());
    const Material& mat = *model.materials[body.material];
    for (std::size_t k = 0; k < pts.size(); ++k) {
      const std::size_t i = first + k;
      P.x[i] = P.x0[i] = pts[k];
      P.v[i] = bc.initial_velocity;
      P.body[i] = static_cast<int32_t>(b);
      P.state[i].setZero();
      P.state[i][kDensityOffset] = mat.initial_density;
      body.particles.push_back(static_cast<int32_t>(i));
    }
    if (bc.geometry.spacing > 0) min_spacing = std::min(min_spacing, bc.geometry.spacing);
    model.bodies.push_back(std::move(body));
    body_names.push_back(bc.name);
  }
  if (P.size() == 0) throw InputError("bodies: no particle was generated");
  // Rigid tools: nodes along each outline edge at about the given spacing, vertices included.
  for (std::size_t k = 0; k < config.tools.size(); ++k) {
    const ToolConfig& tc = config.tools[k];
    Tool tool;
    tool.name = tc.name;
    tool.entity = static_cast<int32_t>(model.bodies.size() + k);
    tool.motion = tc.motion;
    tool.table = tc.table;
    if (tc.rotation_center) tool.rotates = true, tool.rotation_center = *tc.rotation_center;
    tool.rotation = tc.rotation;
    const std::size_t nv = tc.outline.size();
    const std::size_t n_edges = tc.closed ? nv : nv - 1;
    std::vector<Vec2> pts;
    for (std::size_t e = 0; e < n_edges; ++e) {
      const Vec2 a = tc.outline[e], b = tc.outline[(e + 1) % nv];
      const int parts = std::max(1, int(std::ceil((b - a).norm() / tc.spacing - 1e-9)));
      for (int s = 0; s < parts; ++s) pts.push_back(a + (b - a) * (double(s) / parts));
    }
    if (!tc.closed) pts.push_back(tc.outline.back());
    const std::size_t first = P.size();
    P.resize(first + pts.size());
    for (std::size_t q = 0; q < pts.size(); ++q) {
      const std::size_t i = first + q;
      P.x[i] = P.x0[i] = pts[q];
      P.body[i] = tool.entity;
      P.h[i] = tc.spacing;
      tool.nodes.push_back(static_cast<int32_t>(i));
    }
    for (std::size_t q = 0; q + 1 < pts.size(); ++q)
      tool.edges.push_back({tool.nodes[q], tool.nodes[q + 1]});
    if (tc.closed) tool.edges.push_back({tool.nodes.back(), tool.nodes.front()});
    model.tools.push_back(std::move(tool));
  }
  model.contacts = config.contacts;
  Vec2 lo = P.x0[0], hi = P.x0[0];
  for (const Vec2& p : P.x0) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  model.model_size = std::max((hi - lo).norm(), 1e-12);
  model.initial_spacing = std::isfinite(min_spacing) ? min_spacing : model.model_size / 100;

  for (const auto& ic : config.initial_conditions) {
    for (int32_t i : select_particles(model, ic.select, body_names)) {
      if (ic.velocity) P.v[i] = *ic.velocity;
      if (ic.angular_velocity) {
        const Vec2 c = ic.rotation_center ? *ic.rotation_center : Vec2::Zero();
        const Vec2 r = P.x0[i] - c;
        P.v[i] += *ic.angular_velocity * Vec2(-r.y(), r.x());
      }
      if (ic.stress) P.state[i].segment<4>(kStressOffset) = *ic.stress;
      if (ic.density) P.state[i][kDensityOffset] = *ic.density;
    }
  }
  // Internal variables from the initial stress and density (e.g. eta_bar = eta_0 of a powder).
  for (const Body& b : model.bodies)
    for (int32_t i : b.particles) model.materials[b.material]->initialise_state(P.state[i]);
  for (const auto& bc : config.bcs) {
    DirichletCondition d;
    d.json_path = bc.json_path;
    d.particles = select_particles(model, bc.select, body_names);
    d.type = bc.type;
    d.components = bc.components;
    d.value = bc.value;
    d.table = bc.table;
    if (bc.rotation_center) d.rotation = true, d.center = *bc.rotation_center;
    model.dirichlet.push_back(std::move(d));
  }
  for (const auto& lc : config.loads) {
    SurfaceLoad l;
    l.json_path = lc.json_path;
    l.type = lc.type;
    l.particles = select_particles(model, lc.select, body_names);
    l.selected.assign(P.size(), 0);
    for (int32_t i : l.particles) l.selected[i] = 1;
    l.value = lc.value;
    l.ramp = lc.table;
    model.loads.push_back(std::move(l));
  }
  for (const auto& pc : config.output.probes) {
    Probe p;
    p.name = pc.name;
    p.quantity = pc.quantity;
    p.particles = select_particles(model, pc.select, body_names);
    model.probes.push_back(std::move(p));
  }
  return model;
}

}  // namespace pfem
