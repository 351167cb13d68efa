// Flow model for metal powders (SPEC §6.2, monograph Appendix A) integrated with IMPL-EX.
// The derivation, the zone rules and every departure from the monograph are in
// docs/theory/flow-model.md; section numbers below (§n) refer to that note.
#include "pfem/material/powder_flow.hpp"

#include "pfem/material/powder_surfaces.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace pfem {

namespace {

using powder::PowderParameters;
using powder::ZoneLimits;

namespace slot_ = powder::flow_slot;

// Bound of the IMPL-EX pseudo-elastic shear modulus, as a multiple of the elastic one (D15).
constexpr double kMaxViscousStiffening = 1e6;
double& slot(StateVec& s, int k) { return s[kInternalOffset + k]; }
double slot(const StateVec& s, int k) { return s[kInternalOffset + k]; }

class PowderFlow final : public Material {
 public:
  explicit PowderFlow(const PowderParameters& m)
      : m_(m), kappa_(m.bulk_modulus()), mu_(m.shear_modulus()) {
    reference_density = m.reference_density;
    young = m.E;
    poisson = m.nu;
    elastic_ = powder::isotropic_tangent(kappa_, mu_);
  }

  std::string type() const override { return "powder_flow"; }
  // The IMPL-EX tangent is the isotropic pseudo-elastic C~ (Cuadro A.5): symmetric.
  bool symmetric_tangent() const override { return true; }

  std::vector<std::string> internal_names() const override {
    return {"eta_bar", "zone", "lambda_rate", "impl_dsxx", "impl_dsyy", "impl_dszz", "impl_dsxy"};
  }

  void initialise_state(StateVec& s) const override {
    const double eta = s[kDensityOffset] / m_.reference_density;
    slot(s, slot_::eta_bar) = std::min(eta, 1.0);  // D3: no hardening above full density
    slot(s, slot_::zone) = 0;
    slot(s, slot_::lambda_rate) = 0;
    powder::store_flow_implicit_stress(s, stress_of(s), stress_of(s));  // difference 0
  }

  // Elastic energy the current (implicit) stress would release on elastic unloading.
  double strain_energy_density(const StateVec& s) const override {
    const Voigt tau = powder::flow_implicit_stress(s);
    const double p = powder::mean_stress(tau), q = powder::deviatoric_norm(tau);
    return 0.5 * p * p / kappa_ + 0.25 * q * q / mu_;
  }

  void update(const MaterialPointInput& in, MaterialPointOutput& out) const override;

 private:
  PowderParameters m_;
  double kappa_, mu_;
  Mat4 elastic_;
};

}  // namespace

void PowderFlow::update(const MaterialPointInput& in, MaterialPointOutput& out) const {
  const StateVec& sn = *in.state_n;
  out.state = sn;
  const Voigt& de = in.E;
  const double T = powder::strain_trace(de);            // tr(d), d = strain increment (§4)
  const Voigt e = powder::strain_deviator_tensor(de);  // dev(d), tensor components
  const double D = powder::tensor_norm(e);
  const Voigt one = powder::identity_voigt();
  const double dt = in.dt > 0 ? in.dt : 1.0;  // multiplier rates are per unit time

  // Hardening variable: eta_bar_n for the explicit part (keeps it linear in d), eta_bar_{n+1}
  // from the density of the step for the implicit part (A.4-A.5; §4.1).
  double eta_bar_n = slot(sn, slot_::eta_bar);
  if (!(eta_bar_n > 0)) eta_bar_n = std::min(1.0, sn[kDensityOffset] / m_.reference_density);
  const double J = in.J > 0 ? in.J : 1.0;
  const double eta_next = sn[kDensityOffset] / (J * m_.reference_density);
  const double eta_bar = std::min(1.0, std::max(eta_bar_n, eta_next));

  // Implicit stress at t_n (§4.4): the stress slot (sigma_n, the t_n-frame stress of this step)
  // plus the stored implicit-minus-explicit difference.
  const Voigt tau_n = powder::flow_implicit_stress(sn);
  const double p_n = powder::mean_stress(tau_n);
  const Voigt s_n = powder::stress_deviator(tau_n);

  // ------------------------------------------------ explicit part (Cuadro A.3 corrected, §4.3)
  const double rate_n = slot(sn, slot_::lambda_rate);
  const int zone_n = static_cast<int>(std::lround(slot(sn, slot_::zone)));
  if (rate_n > 0) {
    // Extrapolated multiplier increment (Dt_{n+1}/Dt_n) Dl_n, floored so that the pseudo-elastic
    // shear modulus 1/(2 dl) stays below kMaxViscousStiffening * mu (§4.3, D15): a point held
    // below yield after flowing decelerates geometrically and would otherwise stiffen without
    // bound, ruining the conditioning of the global system.
    const double dl = std::max(rate_n * dt, 1 / (2 * kMaxViscousStiffening * mu_));
    const ZoneLimits z = powder::zone_limits(eta_bar_n, m_);
    double K, p0;  // p~ = p0 + K tr(d)
    if (zone_n == 2 || (p_n > z.p_bstar && p_n <= z.p_a)) {
      K = kappa_, p0 = p_n;                                   // zone 2
    } else if (p_n > z.p_a) {
      K = 1 / (3 * dl), p0 = z.p_a;                           // zone 1
    } else if (p_n >= z.p_b && z.alpha > 0) {
      K = 1 / (3 * z.alpha * dl), p0 = z.p_bstar;             // zone 3
    } else {
      K = 2 / (m_.s2 * m_.s2 * dl), p0 = 0;                   // zone 4
    }
    const double mu_t = 1 / (2 * dl);
    out.S = (p0 + K * T) * one + 2 * mu_t * e;
    out.tangent = powder::isotropic_tangent(K, mu_t);
  } else {
    out.S = tau_n + elastic_ * de;
    out.tangent = elastic_;
  }

  // ------------------------------------------------ implicit part (Cuadro A.4 corrected, §4.2)
  const ZoneLimits z = powder::zone_limits(eta_bar, m_);
  const double p_tr = p_n + kappa_ * T;
  const Voigt s_tr = s_n + 2 * mu_ * e;
  const double q_tr = powder::tensor_norm(s_tr);
  int zone = 0;
  double p = p_tr, dl = 0;
  Voigt dev = s_tr;
  if (powder::phi_dp(p_tr, q_tr, m_) > 0 || powder::phi_cap(p_tr, q_tr, z.s1, m_) > 0) {
    const double s2sq = m_.s2 * m_.s2;
    double x = 0;  // 1 / dl
    if (p_tr > z.p_a && T > 0) {  // zone 1: regularised apex (A.29-A.31, A.43-A.45)
      zone = 1;
      dl = (D + m_.b1 * T / 3) / (m_.b1 * m_.gamma * z.p_apex);
      x = 1 / dl;
      p = z.p_a + T * x / 3;
    } else if (p_tr < z.p_bstar && T < 0) {  // cap zones 3-4 (A.34-A.41, A.49-A.56)
      const double dl4 = std::sqrt(D * D + 2 * T * T / s2sq) / (z.s1 * m_.s2);
      const double p4 = 2 * T / (s2sq * dl4);
      if (p4 <= z.p_b || !(z.alpha > 0)) {
        zone = 4, dl = dl4, x = 1 / dl4, p = p4;
      } else {
        // Zone 3: x = 1/dl solves D^2 x^2 + (s2^2/2)(p_bstar + T x/(3 alpha))^2 = (s1 s2)^2,
        // i.e. A x^2 + B x + C = 0 with C = -q_bstar^2 < 0: exactly one positive root.
        const double a3 = 3 * z.alpha;
        const double A = D * D + 0.5 * s2sq * T * T / (a3 * a3);
        const double B = s2sq * z.p_bstar * T / a3;
        const double C = 0.5 * s2sq * z.p_bstar * z.p_bstar - z.s1 * z.s1 * s2sq;
        const double disc = std::sqrt(std::max(0.0, B * B - 4 * A * C));
        x = B >= 0 ? -2 * C / (B + disc) : (-B + disc) / (2 * A);
        zone = 3, dl = 1 / x, p = z.p_bstar + T * x / a3;
      }
    } else {  // zone 2: deviatoric flow, elastic pressure (A.46-A.48)
      zone = 2;
      p = std::clamp(p_tr, z.p_tip, z.p_apex);
      const double q = powder::q_yield(p, z, m_);
      if (D > 0) {
        dl = D / std::max(q, 1e-12 * m_.b2);
        x = q / D;
      } else {
        // No deviatoric strain: the deviator keeps its direction, scaled back to the surface.
        dl = 0;
        dev = q_tr > 0 ? Voigt(s_tr * (q / q_tr)) : Voigt(Voigt::Zero());
      }
    }
    if (zone != 2 || D > 0) dev = x * e;  // dev(tau) = dev(d) / dl (A.44, A.47, A.51, A.55)
  }

  StateVec& s = out.state;
  slot(s, slot_::eta_bar) = eta_bar;
  slot(s, slot_::zone) = zone;
  slot(s, slot_::lambda_rate) = dl / dt;
  powder::store_flow_implicit_stress(s, Voigt(p * one + dev), out.S);
}

std::unique_ptr<Material> make_powder_flow(const MaterialConfig& config) {
  return std::make_unique<PowderFlow>(powder::parse_powder_parameters(config, true));
}

}  // namespace pfem
