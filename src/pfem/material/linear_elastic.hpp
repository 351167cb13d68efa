// Linear isotropic elasticity in the rate form of the step: S = sigma_n + C : E (hypoelastic with
// an objective update, see fem/triangle_kernel.hpp). Used for tools and validation bodies.
#pragma once
#include "pfem/material/material.hpp"

namespace pfem {

Mat4 isotropic_elasticity(double E, double nu);  // Voigt [xx yy zz 2xy] -> [xx yy zz xy]

class LinearElastic final : public Material {
 public:
  LinearElastic(double E, double nu, double density);
  std::string type() const override { return "linear_elastic"; }
  void update(const MaterialPointInput& in, MaterialPointOutput& out) const override;
  double strain_energy_density(const StateVec& state) const override;

 private:
  Mat4 C_, compliance_;
};

}  // namespace pfem
