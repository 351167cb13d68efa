// Coulomb friction with a tangential penalty (monograph §3.4.8, Cuadros 3.5-3.6): the trial
// stress sigma_T,n + K_T eps_T sticks while |trial| <= mu <-sigma_N>, else it slips at the limit,
// opposing the sliding.
#include "pfem/contact/friction_law.hpp"

#include <algorithm>
#include <cmath>

namespace pfem {

namespace {
class Coulomb : public FrictionLaw {
 public:
  explicit Coulomb(double mu) : mu_(mu) {}
  FrictionResponse respond(const FrictionPoint& p) const override {
    FrictionResponse r;
    const double trial = p.sigma_t_n + p.tangent_penalty * p.eps_t;
    const double limit = mu_ * std::max(0.0, -p.sigma_n);
    r.mode = std::abs(trial) <= limit ? ContactMode::kStick
             : trial > 0              ? ContactMode::kSlipPlus
                                      : ContactMode::kSlipMinus;
    if (p.frozen && *p.frozen != ContactMode::kOpen) r.mode = *p.frozen;
    if (r.mode == ContactMode::kStick) {
      r.sigma_t = trial;  // stick (Cuadro 3.5)
      r.dsigma_t = p.tangent_penalty * *p.bT;
    } else {
      // slip: opposes the sliding (Cuadro 3.6)
      const double s = r.mode == ContactMode::kSlipPlus ? 1.0 : -1.0;
      r.sigma_t = s * limit;
      r.dsigma_t = p.sigma_n < 0 ? Vec6(-s * mu_ * p.normal_penalty * *p.bN) : Vec6::Zero();
      r.sliding = true;
      r.symmetric = false;
    }
    return r;
  }

 private:
  double mu_;
};
}  // namespace

FrictionLawModel coulomb_friction_law() {
  return {"coulomb",
          "Coulomb stick-slip with a tangential penalty",
          {non_negative("mu", "-", "friction coefficient")},
          [](const ParameterValues& v) { return std::make_shared<const Coulomb>(v.number("mu")); }};
}

}  // namespace pfem
