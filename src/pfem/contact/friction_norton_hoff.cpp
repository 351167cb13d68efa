#include "pfem/contact/friction_norton_hoff.hpp"

#include "pfem/common/assert.hpp"
#include "pfem/contact/friction_law.hpp"

#include <algorithm>
#include <cmath>

namespace pfem {

NortonHoffParameters NortonHoffParameters::from(const ParameterValues& v) {
  using P = NortonHoffParameters;
  P p;
  const std::pair<const char*, double P::*> fields[] = {
      {"mu_static", &P::mu_static},
      {"mu_dynamic", &P::mu_dynamic},
      {"velocity_scale", &P::velocity_scale},
      {"exponent", &P::exponent},
      {"velocity_regularisation", &P::velocity_regularisation},
      {"density_sensitivity", &P::density_sensitivity},
      {"reference_relative_density", &P::reference_relative_density}};
  for (const auto& [key, member] : fields) p.*member = v.number(key);
  return p;
}

double NortonHoffParameters::mu(double speed, double eta, double* dmu_dspeed) const {
  // nu: bounded growth with sliding speed (fig. 3.13); kappa: decreasing with density (fig. 3.14).
  const double e = std::exp(-speed / velocity_scale);
  const double nu = mu_static + (mu_dynamic - mu_static) * (1 - e);
  const double kappa =
      1.0 / (1.0 + density_sensitivity * std::max(eta - reference_relative_density, 0.0));
  if (dmu_dspeed) *dmu_dspeed = (mu_dynamic - mu_static) * e / velocity_scale * kappa;
  return nu * kappa;
}

namespace {
class NortonHoff : public FrictionLaw {
 public:
  explicit NortonHoff(const NortonHoffParameters& p) : p_(p) {}
  FrictionResponse respond(const FrictionPoint& pt) const override;

 private:
  NortonHoffParameters p_;
};

FrictionResponse NortonHoff::respond(const FrictionPoint& pt) const {
  PFEM_ASSERT(pt.dt > 0, "norton_hoff friction: a rate-type law needs dt > 0");
  FrictionResponse r;
  const double v = pt.slip / pt.dt;
  const double vr = p_.velocity_regularisation;
  const double q = v * v + vr * vr;
  const double g = v * std::pow(q, 0.5 * (p_.exponent - 1));  // ~ sign(v)|v|^alpha
  const double dg_dv =
      std::pow(q, 0.5 * (p_.exponent - 1)) * (1 + (p_.exponent - 1) * v * v / q);
  double dmu = 0;
  const double mu = p_.mu(std::abs(v), pt.relative_density, &dmu);
  const double pn = -pt.sigma_n;
  r.sigma_t = mu * g * pn;
  const double dv = 2 * pt.hc / pt.dt;  // dv/d(eps_t)
  const double dsig_dv = (dmu * (v >= 0 ? 1.0 : -1.0) * g + mu * dg_dv) * pn;
  r.dsigma_t = dsig_dv * dv * *pt.bT - mu * g * pt.normal_penalty * *pt.bN;
  r.sliding = true;
  r.symmetric = false;
  return r;
}

}  // namespace

FrictionLawModel norton_hoff_friction_law() {
  return {"norton_hoff",
          "rate- and density-dependent viscous friction",
          {non_negative("mu_static", "-", "coefficient nu at zero sliding speed"),
           non_negative("mu_dynamic", "-", "coefficient nu at high sliding speed"),
           with_default(positive("velocity_scale", "mm/s", "speed of the nu transition"), 1.0),
           with_default(in_range("exponent", "-", "Norton-Hoff rate exponent alpha", 0, 1, false,
                                 false),
                        0.0),
           with_default(positive("velocity_regularisation", "mm/s",
                                 "speed below which sign(v) is smoothed"),
                        1e-3),
           with_default(non_negative("density_sensitivity", "-", "slope of 1/kappa in eta"), 0.0),
           with_default(in_range("reference_relative_density", "-",
                                 "eta above which friction falls", 0, 1, false, false),
                        0.0)},
          [](const ParameterValues& v) {
            return std::make_shared<const NortonHoff>(NortonHoffParameters::from(v));
          }};
}

}  // namespace pfem
