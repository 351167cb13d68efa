#include "pfem/solver/external_forces.hpp"

#include <fmt/format.h>

#include <cmath>

namespace pfem {

std::vector<Vec2> external_forces(const Model& model, const ParticleMerging& merging, double t) {
  const Particles& P = model.particles;
  const std::size_t n = P.size();
  std::vector<Vec2> fext(n, Vec2::Zero());
  for (std::size_t i = 0; i < n; ++i)
    fext[i] = merging.is_merged(i) ? Vec2::Zero() : Vec2(merging.moving_mass(P, i) * model.gravity);
  for (const SurfaceLoad& load : model.loads) {
    const double f = load.factor(t);
    if (load.type == LoadType::PointForce) {
      const Vec2 F(load.value[0], load.value[1]);
      for (int32_t i : load.particles) fext[i] += f * F / double(load.particles.size());
      continue;
    }
    for (const Body& body : model.bodies)
      for (const auto& e : body.boundary_edges) {
        const int32_t ia = e[0], ib = e[1];
        if (!load.selected[ia] || !load.selected[ib]) continue;
        const Vec2 xa = P.x[ia], xb = P.x[ib];
        const Vec2 d = xb - xa;
        const double L = d.norm();
        const Vec2 normal = Vec2(d.y(), -d.x()) / L;  // outward (body on the left)
        const Vec2 traction = load.type == LoadType::Pressure ? Vec2(-f * load.value[0] * normal)
                                                      : Vec2(f * Vec2(load.value[0], load.value[1]));
        if (model.analysis == AnalysisType::Axisymmetric) {
          // Consistent linear-edge integral of N_a * 2 pi r.
          fext[ia] += traction * 2 * M_PI * L * (2 * xa.x() + xb.x()) / 6.0;
          fext[ib] += traction * 2 * M_PI * L * (xa.x() + 2 * xb.x()) / 6.0;
        } else {
          fext[ia] += traction * L * model.thickness / 2.0;
          fext[ib] += traction * L * model.thickness / 2.0;
        }
      }
  }
  return fext;
}

void check_loads_apply(const Model& model) {
  // A selection without such an edge (interior particles, a single corner, a line just off the
  // boundary) would apply no force.
  for (const SurfaceLoad& load : model.loads) {
    if (load.type == LoadType::PointForce) continue;
    std::size_t edges = 0;
    for (const Body& body : model.bodies)
      for (const auto& e : body.boundary_edges) edges += load.selected[e[0]] && load.selected[e[1]];
    if (edges == 0)
      throw InputError(fmt::format(
          "{}.select: a '{}' load acts on boundary edges with both ends selected, and the {} "
          "selected particle(s) form no such edge at t = 0, so the load would apply no force",
          load.json_path, to_string(load.type), load.particles.size()));
  }
}

}  // namespace pfem
