// STATUS: ready
// What the two powder models (flow model, SPEC §6.2; cap model, SPEC §6.3) share: the parameter
// set and its validation, the s1(eta_bar) hardening law, the Drucker-Prager and cap yield
// functions in the p-q plane, their intersection, the zone limits of the flow model, and small
// Voigt helpers. Theory and every departure from the monograph: docs/theory/flow-model.md.
//
// Conventions (docs/theory/flow-model.md §1): tension positive, p = tr(tau)/3 (< 0 in
// compression), q = ||dev tau|| (Frobenius norm, NOT sqrt(3 J2)). Stresses in Voigt [xx yy zz xy]
// hold the tensor shear tau_xy; strains hold the ENGINEERING shear 2 e_xy (common/types.hpp).
#pragma once
#include "pfem/common/types.hpp"
#include "pfem/config/model_config.hpp"
#include "pfem/material/material.hpp"

#include <cmath>
#include <string>
#include <vector>

namespace pfem::powder {

// ---------------------------------------------------------------- parameters

struct PowderParameters {
  // From MaterialConfig (already validated by the case parser).
  double E = 0, nu = 0;         // MPa, -
  double density = 0;           // initial bulk (apparent) density, tonne/mm^3
  // The model's own parameters (powder_parameter_specs).
  double reference_density = 0; // rho_ref = full (solid) density, tonne/mm^3 (input g/cm^3)
  double b1 = 0;                // DP friction slope, b1 = tan(alpha) (A.9-A.10), > 0
  double b2 = 0;                // DP cohesion, MPa (q at p = 0), > 0
  double s1_coefficient = 0;    // s1 = s1_coefficient * (eta_bar * rho_ref[g/cm^3])^s1_exponent MPa
  double s1_exponent = 0;       // (A.4.2: 0.0075 and 5.2)
  double s2 = 1;                // cap aspect ratio (A.11-A.12), > 0
  double gamma = 0.9;           // apex regularisation factor (A.18), 0 < gamma <= 1
  double xi = 0.9;              // DP-cap transition factor (A.24), 0 <= xi <= 1

  double bulk_modulus() const { return E / (3 * (1 - 2 * nu)); }  // kappa (A.48 footnote)
  double shear_modulus() const { return E / (2 * (1 + nu)); }     // mu
  double eta0() const { return density / reference_density; }     // initial relative density
  // s1(eta_bar), MPa, and its derivative d s1 / d eta_bar.
  double s1(double eta_bar) const;
  double ds1(double eta_bar) const;
  // Inverse of the s1 law: the relative density eta_bar whose s1 is the given value.
  double eta_bar_of_s1(double s1) const;
};

// The parameters both powder models declare (E, nu, density first). `regularisation` = true
// (the flow model) makes gamma and xi required; the cap model takes 0.9 for both unless given.
std::vector<ParameterSpec> powder_parameter_specs(bool regularisation);

// The powder parameters of a validated material config, with the conditions between them
// checked (reference_density >= density; the initial cap encloses the DP cohesion point).
// Errors are InputError "<json_path>.<key>: ...".
PowderParameters parse_powder_parameters(const MaterialConfig& config);

// What both powder models share as Materials: the constants the engine reads, and the full
// density as the bound of their density.
class PowderMaterial : public Material {
 public:
  explicit PowderMaterial(const PowderParameters& p) {
    reference_density = p.reference_density;
    young = p.E;
    poisson = p.nu;
  }
  bool has_full_density() const override { return true; }
};

// ---------------------------------------------------------------- Voigt helpers

// Stress Voigt (tensor shear) <-> 3x3 tensor.
Eigen::Matrix3d stress_tensor(const Voigt& s);
Voigt stress_voigt(const Eigen::Matrix3d& t);
// Strain Voigt (engineering shear) <-> 3x3 tensor (e_xy = gamma_xy / 2).
Eigen::Matrix3d strain_tensor(const Voigt& e);
Voigt strain_voigt(const Eigen::Matrix3d& t);

inline double stress_trace(const Voigt& s) { return s[0] + s[1] + s[2]; }
inline double strain_trace(const Voigt& e) { return e[0] + e[1] + e[2]; }
// Deviator of a stress in stress-Voigt form (tensor shear kept).
Voigt stress_deviator(const Voigt& s);
// Deviator of a strain, returned in TENSOR components [xx yy zz e_xy] (shear halved), so that
// tensor_norm() is its Frobenius norm and dev(tau) = dev(e)/lambda holds component-wise.
Voigt strain_deviator_tensor(const Voigt& e);
// Frobenius norm of a symmetric tensor given by tensor components [xx yy zz xy].
inline double tensor_norm(const Voigt& t) {
  return std::sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2] + 2 * t[3] * t[3]);
}
inline double mean_stress(const Voigt& s) { return stress_trace(s) / 3; }    // p
inline double deviatoric_norm(const Voigt& s) { return tensor_norm(stress_deviator(s)); }  // q
// Voigt of the identity (for p 1): [1 1 1 0].
inline Voigt identity_voigt() { return (Voigt() << 1, 1, 1, 0).finished(); }

// Isotropic tangent 2 mu_t (I - 1/3 1x1) + K_t 1x1 in the Voigt convention of Material::update
// (engineering shear in, tensor shear out: the xy diagonal entry is mu_t).
Mat4 isotropic_tangent(double bulk, double shear);

// ---------------------------------------------------------------- yield functions

// Drucker-Prager phi1 = q + b1 p - b2 (A.10).
inline double phi_dp(double p, double q, const PowderParameters& m) { return q + m.b1 * p - m.b2; }
// Centred elliptic cap phi2 = q^2 + (s2^2/2) p^2 - (s1 s2)^2 (A.12).
inline double phi_cap(double p, double q, double s1, const PowderParameters& m) {
  return q * q + 0.5 * m.s2 * m.s2 * p * p - s1 * s1 * m.s2 * m.s2;
}
// q on each surface at pressure p (0 where the surface does not reach p).
double q_dp(double p, const PowderParameters& m);
double q_cap(double p, double s1, const PowderParameters& m);
// Apex of the DP cone p_a* = b2 / b1 (A.18) and cap tip on the p axis -sqrt(2) s1.
inline double dp_apex(const PowderParameters& m) { return m.b2 / m.b1; }
inline double cap_tip(double s1) { return -std::sqrt(2.0) * s1; }
// DP-cap intersection p_b* (<= 0): the negative root of (b2 - b1 p)^2 + (s2^2/2) p^2 = (s1 s2)^2.
// When s1 s2 <= b2 the cap does not reach beyond the DP line at p <= 0; returns 0 then (the cap
// only closes the compressive side, see the theory notes).
double dp_cap_intersection(double s1, const PowderParameters& m);

// Zone limits of the flow model at a given eta_bar (docs/theory/flow-model.md §3):
//   zone 1 (DP, regularised apex):  p_a  <  p <= p_apex, flow dev tau + (p - p_a) 1
//   zone 2 (DP, deviatoric flow):   p_bstar < p <= p_a,  flow dev tau
//   zone 3 (cap, transition):       p_b  <= p <= p_bstar, flow dev tau + alpha (p - p_bstar) 1
//   zone 4 (cap, associated):       p_tip <= p < p_b,    flow dev tau + (s2^2/6) p 1
struct ZoneLimits {
  double s1 = 0;       // MPa
  double p_apex = 0;   // p_a* = b2/b1
  double p_a = 0;      // (1 - gamma) p_a*
  double p_bstar = 0;  // DP-cap intersection
  double q_bstar = 0;  // q there
  double p_b = 0;      // (1 - xi) p_bstar + xi p_tip
  double p_tip = 0;    // -sqrt(2) s1
  double alpha = 0;    // transition slope (s2^2/6) p_b / (p_b - p_bstar); 0 if xi = 0
};
ZoneLimits zone_limits(double eta_bar, const PowderParameters& m);
// The admissible boundary q_y(p) = DP for p >= p_bstar, cap below (0 outside [p_tip, p_apex]).
double q_yield(double p, const ZoneLimits& z, const PowderParameters& m);
// Volumetric part v(p) of the flow direction n = dev tau + v(p) 1 in each zone (0 in zone 2).
double flow_volumetric(double p, int zone, const ZoneLimits& z, const PowderParameters& m);

// ---------------------------------------------------------------- flow-model internal state
// Layout of the flow model's internal slots (state[kInternalOffset + k]); docs/theory/
// flow-model.md §4.4. The stress slot holds the explicit (equilibrium) stress of IMPL-EX as
// pushed forward by the caller; the implicit stress is kept as its difference from the
// explicit stress of the same increment, so that both share the caller's push-forward (and the
// difference vanishes in elastic and steady flowing increments).
namespace flow_slot {
constexpr int eta_bar = 0;      // max relative density reached (A.5), <= 1
constexpr int zone = 1;         // implicit zone of the last increment: 0 elastic, 1..4
constexpr int lambda_rate = 2;  // implicit multiplier increment / dt (last increment), 1/(MPa s)
constexpr int delta = 3;        // 3..6: implicit minus explicit stress, Voigt [xx yy zz xy], MPa
}  // namespace flow_slot
// The implicit stress of a flow-model state as the model sees it at the start of the next
// increment: stress slot + stored difference.
inline Voigt flow_implicit_stress(const StateVec& s) {
  return stress_of(s) + s.segment<4>(kInternalOffset + flow_slot::delta);
}
// Stores the implicit stress `tau` of an increment whose returned (explicit) stress is `S`.
inline void store_flow_implicit_stress(StateVec& s, const Voigt& tau, const Voigt& S) {
  s.segment<4>(kInternalOffset + flow_slot::delta) = tau - S;
}

}  // namespace pfem::powder
