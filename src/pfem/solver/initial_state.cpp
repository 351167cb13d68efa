#include "pfem/solver/initial_state.hpp"

#include "pfem/fem/fbar.hpp"
#include "pfem/fem/triangle_kernel.hpp"
#include "pfem/solver/assembler.hpp"
#include "pfem/solver/external_forces.hpp"

#include <algorithm>
#include <cmath>

namespace pfem {

void set_initial_masses(Model& model, const std::vector<Triangle>& triangles,
                        const std::vector<StateVec>& gauss) {
  Particles& P = model.particles;
  std::fill(P.mass.begin(), P.mass.end(), 0.0);
  for (std::size_t e = 0; e < triangles.size(); ++e) {
    const Triangle& t = triangles[e];
    const TriangleGeometry g = triangle_geometry({P.x[t[0]], P.x[t[1]], P.x[t[2]]},
                                                 model.analysis, model.thickness);
    const double m = gauss[e][kDensityOffset] * g.weight / 3.0;
    for (int a = 0; a < 3; ++a) P.mass[t[a]] += m;
  }
  for (std::size_t i = 0; i < P.size(); ++i) {
    if (P.mass[i] > 0) continue;
    const double s = P.h[i] > 0 ? P.h[i] : model.initial_spacing;
    const double w = model.analysis == AnalysisType::Axisymmetric ? 2 * M_PI * P.x[i].x()
                                                                   : model.thickness;
    P.mass[i] = P.state[i][kDensityOffset] * s * s * w;
  }
}

void set_initial_accelerations(Model& model, const ParticleMerging& merging,
                               const std::vector<Triangle>& triangles,
                               const std::vector<int32_t>& triangle_body,
                               const std::vector<StateVec>& gauss) {
  Particles& P = model.particles;
  std::vector<Vec2> f = external_forces(model, merging, 0.0);
  // F-bar bodies: their internal force at du = 0 (F = I) over the patch stencils.
  bool any_fbar = false;
  const std::vector<uint8_t> fbar_element = fbar_elements(model, triangle_body, any_fbar);
  std::vector<TriangleGeometry> geom(triangles.size());
  for (std::size_t e = 0; e < triangles.size(); ++e) {
    const Triangle& t = triangles[e];
    geom[e] = triangle_geometry({P.x[t[0]], P.x[t[1]], P.x[t[2]]}, model.analysis,
                                model.thickness);
  }
  FbarPatches patches;
  std::vector<VolumeChange> volume;
  const StepDeformation identity;
  if (any_fbar) {
    patches.build(triangles, fbar_element, geom, P.size());
    volume.resize(triangles.size());
    for (std::size_t e = 0; e < triangles.size(); ++e)
      if (fbar_element[e])
        volume[e] = volume_change(geom[e], identity, Vec6::Zero(), model.analysis);
  }
  for (std::size_t e = 0; e < triangles.size(); ++e) {
    const Triangle& t = triangles[e];
    const TriangleGeometry& g = geom[e];
    if (any_fbar && fbar_element[e]) {
      const FbarKinematics kin = fbar_kinematics(patches, e, identity, volume, model.analysis);
      const Eigen::VectorXd fe =
          fbar_internal_force(g, identity, kin, stress_of(gauss[e]), model.analysis);
      const int32_t* nodes = patches.stencil(e);
      for (int a = 0; a < patches.stencil_size(e); ++a) f[nodes[a]] -= fe.segment<2>(2 * a);
      continue;
    }
    const Vec6 fe =
        internal_force(g, small_strain_operator(g, model.analysis), stress_of(gauss[e]));
    for (int a = 0; a < 3; ++a) f[t[a]] -= fe.segment<2>(2 * a);
  }
  std::vector<uint8_t> prescribed(P.size(), 0);
  for (const DirichletCondition& d : model.dirichlet)
    for (int32_t i : d.particles) prescribed[i] = 1;
  for (std::size_t i = 0; i < P.size(); ++i)
    P.a[i] = prescribed[i] || P.mass[i] <= 0 ? Vec2::Zero() : Vec2(f[i] / P.mass[i]);
}

}  // namespace pfem
