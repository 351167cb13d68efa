// Flow model for metal powders (SPEC §6.2, monograph Appendix A) integrated with IMPL-EX.
// The derivation, the zone rules and every departure from the monograph are in
// docs/theory/flow-model.md; section numbers below (§n) refer to that note.
#include "pfem/material/powder_flow.hpp"

#include "pfem/material/material_registry.hpp"
#include "pfem/material/powder_surfaces.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace pfem {

namespace {

using powder::PowderParameters;
using powder::ZoneLimits;

namespace slot_ = powder::flow_slot;

double& slot(StateVec& s, int k) { return s[kInternalOffset + k]; }
double slot(const StateVec& s, int k) { return s[kInternalOffset + k]; }

class PowderFlow final : public powder::PowderMaterial {
 public:
  explicit PowderFlow(const PowderParameters& m)
      : PowderMaterial(m), m_(m), kappa_(m.bulk_modulus()), mu_(m.shear_modulus()) {}

  std::string type() const override { return "powder_flow"; }
  // The IMPL-EX tangent is the isotropic pseudo-elastic C~ (Cuadro A.5): symmetric.
  bool symmetric_tangent() const override { return true; }

  std::vector<std::string> internal_names() const override {
    return {"eta_bar", "zone", "lambda_rate", "impl_dsxx", "impl_dsyy", "impl_dszz", "impl_dsxy"};
  }

  std::vector<int> categorical_internals() const override { return {slot_::zone}; }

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

  // The explicit stress at zero strain: the implicit stress of t_n relaxed by the extrapolated
  // flow of the step (Maxwell form, §4.3), p = (p_n + kappa c dl~ p_r)/(1 + kappa c dl~),
  // s = s_n / (1 + 2 mu dl~). In fast flow it is far below the stress slot.
  Voigt carried_stress(const StateVec& state_n, double dt) const override {
    MaterialPointInput in;
    in.E = Voigt::Zero();
    in.state_n = &state_n;
    in.dt = dt;
    in.J = 1;
    MaterialPointOutput out;
    update(in, out);
    return out.S;
  }

 private:
  PowderParameters m_;
  double kappa_, mu_;
};

}  // namespace

void PowderFlow::update(const MaterialPointInput& in, MaterialPointOutput& out) const {
  PFEM_ASSERT_MATERIAL_INPUT(in);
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
  // Extrapolated multiplier increment dl~ = (Dt_{n+1}/Dt_n) Dl_n = Dt_{n+1} * rate_n. The
  // elastic compliance is kept in series with the extrapolated flow (D15, Maxwell form):
  //   dev: d_dev = (s - s_n)/(2 mu) + dl~ s           ->  s = (s_n + 2 mu e) / (1 + 2 mu dl~)
  //   vol: T     = (p - p_n)/kappa  + dl~ c (p - p_r)  ->  p = (p_n + kappa T + kappa c dl~ p_r)
  //                                                           / (1 + kappa c dl~)
  // with tr n = c (p - p_r) per zone (§3.2). For kappa c dl~, 2 mu dl~ >> 1 this is Cuadro A.3
  // (s = e/dl~), in steady flow it equals the implicit stress exactly, and at the onset of flow
  // (dl~ -> 0) it tends to the elastic response instead of an unbounded viscosity, so the
  // pseudo-elastic moduli never exceed the elastic ones. dl~ = 0 (last step elastic) is elasticity.
  const double rate_n = slot(sn, slot_::lambda_rate);
  const int zone_n = static_cast<int>(std::lround(slot(sn, slot_::zone)));
  const double dlx = rate_n > 0 ? rate_n * dt : 0.0;
  double c = 0, p_r = 0;  // volumetric flow tr n = c (p - p_r); c = 0 in zone 2
  if (dlx > 0) {
    const ZoneLimits z = powder::zone_limits(eta_bar_n, m_);
    if (zone_n == 2 || (p_n > z.p_bstar && p_n <= z.p_a)) {
      c = 0, p_r = 0;                                  // zone 2: deviatoric flow
    } else if (p_n > z.p_a) {
      c = 3, p_r = z.p_a;                              // zone 1: tr n = 3 (p - p_a)
    } else if (p_n >= z.p_b && z.alpha > 0) {
      c = 3 * z.alpha, p_r = z.p_bstar;                // zone 3: tr n = 3 alpha (p - p_b*)
    } else {
      c = 0.5 * m_.s2 * m_.s2, p_r = 0;                // zone 4: tr n = (s2^2/2) p
    }
  }
  const double vol_flow = kappa_ * c * dlx, dev_flow = 2 * mu_ * dlx;
  const double K_t = kappa_ / (1 + vol_flow), mu_t = mu_ / (1 + dev_flow);
  const double p_x = (p_n + vol_flow * p_r) / (1 + vol_flow) + K_t * T;
  out.S = p_x * one + Voigt(s_n / (1 + dev_flow)) + 2 * mu_t * e;
  out.tangent = powder::isotropic_tangent(K_t, mu_t);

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
      // A trial above p_a with T <= 0 (a zone-1 state being compressed, D9) takes p = p_a, the
      // zone-1 pressure at T -> 0+: continuous with zone 1, and q_y >= gamma b2 > 0, so dl stays
      // finite (at the apex q_y = 0 would make dl = D/q_y unbounded, a point without stiffness
      // whose multiplier rate then spreads to its neighbours through the smoothing).
      zone = 2;
      p = std::clamp(p_tr, z.p_tip, z.p_a);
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
  return std::make_unique<PowderFlow>(powder::parse_powder_parameters(config));
}

MaterialModel powder_flow_material() {
  return {"powder_flow",
          "flow model of a loose powder: Drucker-Prager + elliptic cap, IMPL-EX (SPEC 6.2)",
          powder::powder_parameter_specs(true), make_powder_flow};
}

}  // namespace pfem
