#include "pfem/material/linear_elastic.hpp"

#include "pfem/common/assert.hpp"
#include "pfem/material/material_registry.hpp"

#include <Eigen/LU>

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

MaterialModel linear_elastic_material() {
  return {"linear_elastic", "isotropic linear elasticity (hypoelastic, objective update)",
          elastic_parameters(), [](const MaterialConfig& c) -> std::unique_ptr<Material> {
            return std::make_unique<LinearElastic>(c.E, c.nu, c.density);
          }};
}

}  // namespace pfem
