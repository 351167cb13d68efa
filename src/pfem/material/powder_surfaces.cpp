#include "pfem/material/powder_surfaces.hpp"

#include "pfem/material/material_registry.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <limits>

namespace pfem::powder {


std::vector<ParameterSpec> powder_parameter_specs(bool regularisation) {
  std::vector<ParameterSpec> specs = elastic_parameters();
  ParameterSpec full = positive("reference_density", "g/cm^3", "full (solid) density");
  full.scale = units::g_per_cm3;
  specs.push_back(full);
  specs.push_back(positive("b1", "-", "Drucker-Prager friction slope tan(alpha)"));
  specs.push_back(positive("b2", "MPa", "Drucker-Prager cohesion"));
  specs.push_back(positive("s1_coefficient", "MPa", "s1 law coefficient"));
  specs.push_back(positive("s1_exponent", "-", "s1 law exponent"));
  specs.push_back(positive("s2", "-", "cap aspect ratio"));
  ParameterSpec gamma = in_range("gamma", "-", "apex regularisation factor", 0, 1, true, false);
  ParameterSpec xi = in_range("xi", "-", "DP-cap transition factor", 0, 1, false, false);
  // Without the flow model's regularisation both keep their built-in 0.9 unless given.
  if (!regularisation) gamma.default_value = xi.default_value = 0.9;
  specs.push_back(gamma);
  specs.push_back(xi);
  return specs;
}

double PowderParameters::s1(double eta_bar) const {
  const double rho_gcc = eta_bar * reference_density / units::g_per_cm3;
  return s1_coefficient * std::pow(rho_gcc, s1_exponent);
}

double PowderParameters::ds1(double eta_bar) const {
  if (eta_bar <= 0) return 0;
  return s1_exponent * s1(eta_bar) / eta_bar;
}

double PowderParameters::eta_bar_of_s1(double s) const {
  const double rho_gcc = std::pow(s / s1_coefficient, 1 / s1_exponent);
  return rho_gcc * units::g_per_cm3 / reference_density;
}

PowderParameters parse_powder_parameters(const MaterialConfig& c) {
  const ParameterValues& x = c.parameters;
  const std::string& path = c.json_path;
  PowderParameters m;
  m.E = c.E;
  m.nu = c.nu;
  m.density = c.density;
  m.reference_density = x.number("reference_density");
  if (m.density > m.reference_density * (1 + 1e-12))
    throw InputError(fmt::format(
        "{}.reference_density: must be >= density (the full density bounds the initial one: "
        "eta_0 = density/reference_density <= 1), got {:g} < {:g} g/cm^3",
        path, m.reference_density / units::g_per_cm3, m.density / units::g_per_cm3));
  using P = PowderParameters;
  const std::pair<const char*, double P::*> surfaces[] = {
      {"b1", &P::b1}, {"b2", &P::b2}, {"s1_coefficient", &P::s1_coefficient},
      {"s1_exponent", &P::s1_exponent}, {"s2", &P::s2}, {"gamma", &P::gamma}, {"xi", &P::xi}};
  for (const auto& [key, member] : surfaces) m.*member = x.number(key);
  // The cap must enclose the DP cohesion point (p = 0, q = b2); otherwise there is no DP-cap
  // intersection on the compressive side and the admissible region is not a DP cone closed by
  // a cap (docs/theory/flow-model.md §2).
  const double s1_0 = m.s1(m.eta0());
  if (!(s1_0 * m.s2 > m.b2))
    throw InputError(fmt::format(
        "{}.b2: must be < s1(eta_0) * s2 = {:g} MPa (the cap at the initial density must enclose "
        "the DP cohesion point), got {:g}",
        path, s1_0 * m.s2, m.b2));
  return m;
}

// ---------------------------------------------------------------- Voigt helpers

Eigen::Matrix3d stress_tensor(const Voigt& s) {
  Eigen::Matrix3d t = Eigen::Matrix3d::Zero();
  t(0, 0) = s[0], t(1, 1) = s[1], t(2, 2) = s[2], t(0, 1) = t(1, 0) = s[3];
  return t;
}
Voigt stress_voigt(const Eigen::Matrix3d& t) {
  return (Voigt() << t(0, 0), t(1, 1), t(2, 2), 0.5 * (t(0, 1) + t(1, 0))).finished();
}
Eigen::Matrix3d strain_tensor(const Voigt& e) {
  Eigen::Matrix3d t = Eigen::Matrix3d::Zero();
  t(0, 0) = e[0], t(1, 1) = e[1], t(2, 2) = e[2], t(0, 1) = t(1, 0) = 0.5 * e[3];
  return t;
}
Voigt strain_voigt(const Eigen::Matrix3d& t) {
  return (Voigt() << t(0, 0), t(1, 1), t(2, 2), t(0, 1) + t(1, 0)).finished();
}

Voigt stress_deviator(const Voigt& s) {
  const double p = mean_stress(s);
  return (Voigt() << s[0] - p, s[1] - p, s[2] - p, s[3]).finished();
}

Voigt strain_deviator_tensor(const Voigt& e) {
  const double m = strain_trace(e) / 3;
  return (Voigt() << e[0] - m, e[1] - m, e[2] - m, 0.5 * e[3]).finished();
}

Mat4 isotropic_tangent(double bulk, double shear) {
  Mat4 C = Mat4::Zero();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) C(i, j) = bulk + 2 * shear * ((i == j ? 1.0 : 0.0) - 1.0 / 3);
  C(3, 3) = shear;
  return C;
}

// ---------------------------------------------------------------- surfaces

double q_dp(double p, const PowderParameters& m) { return std::max(0.0, m.b2 - m.b1 * p); }

double q_cap(double p, double s1, const PowderParameters& m) {
  const double r = s1 * s1 - 0.5 * p * p;
  return r > 0 ? m.s2 * std::sqrt(r) : 0.0;
}

double dp_cap_intersection(double s1, const PowderParameters& m) {
  // (b1^2 + s2^2/2) p^2 - 2 b1 b2 p + (b2^2 - s1^2 s2^2) = 0; the product of the roots is
  // negative iff s1 s2 > b2, then the negative root is the intersection.
  const double a = m.b1 * m.b1 + 0.5 * m.s2 * m.s2;
  const double b = -2 * m.b1 * m.b2;
  const double c = m.b2 * m.b2 - s1 * s1 * m.s2 * m.s2;
  if (c >= 0) return 0.0;
  const double disc = b * b - 4 * a * c;  // > b^2 > 0
  // Negative root (-b - sqrt(disc)) / (2a) written without cancellation: 2c / (-b + sqrt(disc)).
  return 2 * c / (-b + std::sqrt(disc));
}

ZoneLimits zone_limits(double eta_bar, const PowderParameters& m) {
  ZoneLimits z;
  z.s1 = m.s1(eta_bar);
  z.p_apex = dp_apex(m);
  z.p_a = (1 - m.gamma) * z.p_apex;
  z.p_bstar = dp_cap_intersection(z.s1, m);
  z.q_bstar = q_dp(z.p_bstar, m);
  z.p_tip = cap_tip(z.s1);
  z.p_b = (1 - m.xi) * z.p_bstar + m.xi * z.p_tip;
  // Linear interpolation of the volumetric flow part between 0 at p_bstar and the associated
  // cap value (s2^2/6) p_b at p_b (flow-model.md §3.3).
  const double gap = z.p_b - z.p_bstar;
  z.alpha = gap < 0 ? (m.s2 * m.s2 / 6) * z.p_b / gap : 0.0;
  return z;
}

double q_yield(double p, const ZoneLimits& z, const PowderParameters& m) {
  return p >= z.p_bstar ? q_dp(p, m) : q_cap(p, z.s1, m);
}

double flow_volumetric(double p, int zone, const ZoneLimits& z, const PowderParameters& m) {
  switch (zone) {
    case 1: return p - z.p_a;
    case 3: return z.alpha * (p - z.p_bstar);
    case 4: return m.s2 * m.s2 / 6 * p;
    default: return 0.0;
  }
}

}  // namespace pfem::powder
