// Norton-Hoff friction (monograph §3.4.9, figs. 3.13-3.14): a viscous law whose coefficient grows
// with the sliding speed and falls with the powder's relative density,
//   P_T = -mu(v, eta) sign(v_T) |v_T|^exponent <P_N>,  mu = nu(|v|) kappa(eta),
//   nu(v) = mu_static + (mu_dynamic - mu_static) (1 - exp(-|v| / velocity_scale)),
//   kappa(eta) = 1 / (1 + density_sensitivity * max(eta - reference_relative_density, 0)),
// with sign(v)|v|^alpha regularised as v (v^2 + v_r^2)^((alpha - 1)/2) near v = 0.
#pragma once
#include "pfem/config/parameters.hpp"

namespace pfem {

struct NortonHoffParameters {
  double mu_static = 0, mu_dynamic = 0;       // nu at v = 0 and v -> infinity
  double velocity_scale = 1.0;                // mm/s
  double exponent = 0.0;                      // alpha (0: rate-independent magnitude)
  double velocity_regularisation = 1e-3;      // mm/s, smooths sign(v) near v = 0
  double density_sensitivity = 0.0;
  double reference_relative_density = 0.0;

  static NortonHoffParameters from(const ParameterValues& values);
  // mu(v, eta) and, if asked, d mu / d|v|.
  double mu(double speed, double eta, double* dmu_dspeed = nullptr) const;
};

}  // namespace pfem
