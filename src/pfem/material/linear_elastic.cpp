#include "pfem/material/linear_elastic.hpp"

#include "pfem/common/assert.hpp"
#include "pfem/material/powder_cap.hpp"
#include "pfem/material/powder_flow.hpp"

#include <Eigen/LU>
#include <fmt/format.h>

namespace pfem {

Mat4 isotropic_elasticity(double E, double nu) {
  // The case parser checks the ranges; other callers must stay inside them too.
  PFEM_ASSERT(std::isfinite(E) && nu > -1 && nu < 0.5,
              "isotropic_elasticity: E finite and -1 < nu < 0.5");
  const double lambda = E * nu / ((1 + nu) * (1 - 2 * nu));
  const double mu = E / (2 * (1 + nu));
  Mat4 C = Mat4::Zero();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) C(i, j) = lambda + (i == j ? 2 * mu : 0);
  C(3, 3) = mu;
  return C;
}

LinearElastic::LinearElastic(double E, double nu, double density) {
  C_ = isotropic_elasticity(E, nu);
  compliance_ = C_.inverse();
  reference_density = density;
  young = E;
  poisson = nu;
}

void LinearElastic::update(const MaterialPointInput& in, MaterialPointOutput& out) const {
  PFEM_ASSERT_MATERIAL_INPUT(in);
  out.S = stress_of(*in.state_n) + C_ * in.E;
  out.tangent = C_;
  out.state = *in.state_n;
}

double LinearElastic::strain_energy_density(const StateVec& state) const {
  const Voigt s = stress_of(state);
  return 0.5 * s.dot(compliance_ * s);
}

std::unique_ptr<Material> make_material(const MaterialConfig& config) {
  std::unique_ptr<Material> m;
  if (config.type == "linear_elastic")
    m = std::make_unique<LinearElastic>(config.E, config.nu, config.density);
  else if (config.type == "powder_flow")
    m = make_powder_flow(config);
  else if (config.type == "powder_cap")
    m = make_powder_cap(config);
  else
    throw InputError(fmt::format("materials.{}.type: unknown material type '{}'", config.name,
                                 config.type));
  // Every body starts at its material's "density" unless an initial condition says otherwise.
  if (m->initial_density <= 0) m->initial_density = config.density;
  return m;
}

}  // namespace pfem
