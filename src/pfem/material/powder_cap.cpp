// Elastoplastic cap model for powder compaction (SPEC §6.3, monograph §4.4.2; Oliver, Oller &
// Cante 1996). Same surfaces as the flow model (SPEC §6.2, eqs. A.9-A.12): Drucker-Prager
// phi1 = q + b1 p - b2 and the centred elliptic cap phi2 = q^2 + (s2^2/2) p^2 - (s1 s2)^2 with
// s1 = s1_coefficient (eta_bar rho_ref)^s1_exponent. Here the step is displacement based and
// rate independent: isotropic linear elasticity plus an implicit (backward Euler) return mapping.
//
// Formulation (the choices, and why):
// - Stress measure. The surfaces are evaluated on S, the 2nd Piola-Kirchhoff stress of the step
//   relative to t_n, which for the small steps of the contract is the Cauchy stress at t_{n+1} in
//   the t_n frame (S = sigma_n + C:(E - E^p)). The calibration of s1 (§A.4.2) used measured punch
//   pressures, i.e. Cauchy stresses, so Cauchy (not the total Kirchhoff J*sigma) is the measure
//   the s1 law belongs to. The push-forward of the caller moves sigma off the surface by O(|E|).
// - Flow rules. Cap: associated, n2 = dphi2/dsigma = 2 dev(sigma) + (s2^2/3) p 1 (A.25 with the
//   centred ellipse of A.12). Drucker-Prager: non-associated with the potential of A.17,
//   n1 = dev(sigma) + <p - p_a> 1, p_a = (1 - gamma) b2/b1 (A.18-A.22): isochoric shear for
//   p <= p_a, and a regularised vertex for p > p_a whose volumetric flow lets tensile trial states
//   return without a singular apex (this "apex" regime replaces the classical return to the
//   vertex, which a purely deviatoric potential cannot reach). xi (regularised DP-cap
//   transition of the flow model, A.23-A.24) is not needed: the corner is a genuine two-surface
//   (Koiter) return with both multipliers >= 0.
// - Hardening variable. eta_bar is the maximum PLASTIC relative density,
//   eta_p = eta_0 exp(-eps_v^p), eta_bar = max over the history of eta_p. The kinematic density
//   rho_n / J (slot 4, set by the caller) also contains the elastic volume change. SPEC's
//   "hardened by the maximum relative density reached" is A.5, stated for the flow model, where
//   d^e ~ 0 (A.8) so that total and plastic densities coincide; for an elastoplastic model the
//   density that is "reached" and kept is the permanent one: elastic compression is recovered on
//   unloading and must not enlarge the elastic domain (otherwise a purely elastic load cycle
//   would harden the material without dissipation, and with soft elasticity the cap would run
//   away from the stress: d(sqrt2 s1)/d eps_v = 5.2 sqrt2 s1 can exceed the bulk modulus). With
//   eta_bar driven by eps_v^p the model is a standard strain-hardening plasticity model
//   (Kuhn-Tucker, consistency) and the return mapping is implicit in eta_bar as well. The
//   step's J (input) is therefore not used: the plastic volume change comes from the return.
// - Algorithm. Isotropic elasticity and flow directions built from dev(sigma) and 1 keep the
//   deviatoric direction of the trial stress: dev S = alpha dev S_trial. Every regime reduces to
//   one scalar equation in the multiplier (closed form on the DP line), solved by a safeguarded
//   Newton method; the consistent tangent follows from implicit differentiation of that scalar
//   equation with respect to (p_trial, q_trial).
// - IMPL-EX option ("integration": "implex"; Oliver, Huespe & Cante 2008, the scheme the flow
//   model uses, SPEC §6.2). The implicit return above still gives the true state (eta_bar,
//   multipliers, zone, stress), but the stress handed to equilibrium is explicit: the last
//   increment's multiplier RATES, extrapolated over the new dt, applied to this step's trial
//   stress. Every return above has the form dev S = dev S_tr / (1 + 2G x_dp + 4G x_cap) and
//   p = (p_tr + 3K x_a p_a) / (1 + K s2^2 x_cap + 3K x_a) (x_a = x_dp in the vertex zone, else 0),
//   so with the multipliers frozen the explicit stress is linear in E with the constant isotropic
//   tangent 2G~ Idev + K~ 1(x)1 (G~ = G/(1 + r_dev dt), K~ = K/(1 + (r_cap + r_apex) dt)),
//   which is symmetric positive definite: the material never stalls the global Newton loop. The
//   implicit stress is stored as its difference from the explicit one (as in the flow model),
//   so the error is O(dt) per step and does not accumulate.
// - Viscous regularisation option ("relaxation_time" tau > 0; Duvaut & Lions 1972, in the
//   discrete form of Simo & Hughes, Computational Inelasticity §2.7): the step's stress and
//   plastic density are the weighted means S = w S_trial + (1 - w) S_inv and
//   ln eta_p = w ln eta_p_n + (1 - w) ln eta_p_inv with w = tau / (tau + dt), where S_inv and
//   eta_p_inv are the rate-independent return above; the tangent is w C + (1 - w) C_ep. The
//   stress may then lie outside the surface by an overstress that relaxes with time tau, and the
//   model tends to the rate-independent one as tau / dt -> 0. Why: where powder unloads to the
//   vertex (loose powder carrying almost no stress) C_ep has almost no stiffness and the global
//   Newton loop has nothing to stop its particles swinging from one correction to the next; the
//   weight w of the elastic tangent keeps them in place, and a step cut back to dt << tau is
//   nearly elastic, so cutting back always ends in a step Newton can solve.
#include "pfem/material/powder_cap.hpp"

#include "pfem/material/material_registry.hpp"
#include "pfem/material/powder_surfaces.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace pfem {

// Test hook (declared extern by tests/unit/test_powder_cap.cpp, not part of the public API):
// when non-null, each local Newton solve appends its scaled residuals |r_k| / scale.
namespace powder_cap_detail {
thread_local std::vector<double>* newton_trace = nullptr;
}

namespace {

// Internal slots (state[kInternalOffset + k]).
enum Slot {
  kEtaBar = 0, kEtaP = 1, kDLambdaDP = 2, kDLambdaCap = 3, kZone = 4, kS1 = 5, kIter = 6,
  // IMPL-EX only: dimensionless multiplier rates of the last increment (1/s) and the implicit
  // minus explicit stress (Voigt, 4 slots).
  kRateDev = 7, kRateCap = 8, kRateApex = 9, kImplDelta = 10
};
static_assert(kImplDelta + 4 <= kNumInternal, "powder_cap needs 14 internal slots");
enum Zone { kElastic = 0, kDP = 1, kApex = 2, kCap = 3, kCorner = 4 };

using powder::PowderParameters;

// Result of the return in the (p, q) plane: p, the ratio alpha = q / q_trial (dev S = alpha dev
// S_trial), their derivatives with respect to (p_trial, q_trial), and the multipliers.
struct Return2D {
  int zone = kElastic;
  double p = 0, alpha = 1;
  double dp_dpt = 1, dp_dqt = 0, da_dpt = 0, da_dqt = 0;
  double dl_dp = 0, dl_cap = 0;    // multiplier increments (1/MPa, potentials A.17 and A.11)
  double eta_p = 0, eta_bar = 0, s1 = 0;
  int iterations = 0;
};

class PowderCap final : public powder::PowderMaterial {
 public:
  PowderCap(const PowderParameters& prm, bool implex, double relaxation_time)
      : PowderMaterial(prm), P_(prm), implex_(implex), tau_(relaxation_time) {
    G_ = prm.shear_modulus();
    K_ = prm.bulk_modulus();
    C_ = powder::isotropic_tangent(K_, G_);
    h_ = 0.5 * prm.s2 * prm.s2;
    pa_ = (1 - prm.gamma) * prm.b2 / prm.b1;
  }
  std::string type() const override { return "powder_cap"; }
  // The IMPL-EX tangent is isotropic (symmetric); the consistent one of the implicit return is not.
  bool symmetric_tangent() const override { return implex_; }
  std::vector<std::string> internal_names() const override {
    std::vector<std::string> names = {"eta_bar", "eta_p", "dlambda_dp", "dlambda_cap",
                                      "zone",    "s1",    "local_iterations"};
    if (implex_)
      names.insert(names.end(), {"rate_dev", "rate_cap", "rate_apex", "impl_dsxx", "impl_dsyy",
                                 "impl_dszz", "impl_dsxy"});
    return names;
  }
  std::vector<int> categorical_internals() const override { return {kZone}; }
  void initialise_state(StateVec& state) const override {
    const double eta = state[kDensityOffset] / reference_density;
    state.segment<kNumInternal>(kInternalOffset).setZero();
    state[kInternalOffset + kEtaBar] = eta;
    state[kInternalOffset + kEtaP] = eta;
    state[kInternalOffset + kS1] = s1_of(eta);
  }
  double strain_energy_density(const StateVec& state) const override {
    const Voigt s = implicit_stress(state);
    const double p = (s[0] + s[1] + s[2]) / 3;
    const double q2 = sq(s[0] - p) + sq(s[1] - p) + sq(s[2] - p) + 2 * sq(s[3]);
    return p * p / (2 * K_) + q2 / (4 * G_);
  }
  void update(const MaterialPointInput& in, MaterialPointOutput& out) const override;

  double s1_of(double eta_bar) const { return P_.s1(eta_bar); }

 private:
  // The stress the return mapping starts from: the stored (explicit) stress plus, with IMPL-EX,
  // the stored implicit-minus-explicit difference.
  Voigt implicit_stress(const StateVec& s) const {
    Voigt v = stress_of(s);
    if (implex_) v += s.segment<4>(kInternalOffset + kImplDelta);
    return v;
  }
  static double sq(double x) { return x * x; }
  Return2D return_map(double pt, double qt, double eta_bar_n, double eta_p_n) const;
  void cap_return(double pt, double qt, double eta_bar_n, double eta_p_n, Return2D& r) const;
  bool corner_return(double pt, double qt, double eta_bar_n, double eta_p_n, Return2D& r) const;
  void dp_return(double pt, double qt, double eta_bar_n, double eta_p_n, Return2D& r) const;
  // Negative root of phi1 = phi2 = 0 (the DP-cap intersection p_b*) and d p_b* / d s1.
  void intersection(double s1, double& pb, double& dpb_ds1) const;

  PowderParameters P_;
  bool implex_ = false;
  double tau_ = 0;  // Duvaut-Lions relaxation time, s (0: rate independent)
  Mat4 C_;
  double G_ = 0, K_ = 0, h_ = 0, pa_ = 0;
};

// Plastic compaction of the cap flow: w = -Delta eps_v^p = -s2^2 x p with p = pt / (1 + K s2^2 x);
// eta_p = eta_p_n exp(w). s1 follows eta_bar = max(eta_bar_n, eta_p). Returns s1, and its
// derivatives with respect to x and pt (zero while eta_p stays below eta_bar_n).
struct Hardening {
  double s1, ds1_dx, ds1_dpt, eta_p, eta_bar;
};

// Safeguarded Newton for a decreasing (sign = -1) or increasing (sign = +1) scalar function with
// a root in (0, inf): f(0) has the opposite sign of f(inf). Brackets the root as it goes.
template <class F>
double solve_scalar(F&& f, int sign, double scale, int& iterations) {
  double lo = 0, hi = std::numeric_limits<double>::infinity();
  double x = 0, fx = 0, dfx = 0;
  f(x, fx, dfx);
  if (powder_cap_detail::newton_trace)  // NaN separates the solves of one update
    powder_cap_detail::newton_trace->push_back(std::numeric_limits<double>::quiet_NaN());
  auto trace = [&] {
    if (powder_cap_detail::newton_trace) powder_cap_detail::newton_trace->push_back(std::abs(fx) / scale);
  };
  trace();
  for (iterations = 0; iterations < 60; ++iterations) {
    if (std::abs(fx) <= 1e-14 * scale) return x;
    // Keep the bracket: on the near side of the root f has the sign -sign.
    if (fx * sign < 0) lo = x; else hi = x;
    double next = dfx != 0 ? x - fx / dfx : std::numeric_limits<double>::quiet_NaN();
    if (!(next > lo && next < hi))  // Newton left the bracket: bisect (or expand it)
      next = std::isfinite(hi) ? 0.5 * (lo + hi) : (x > 0 ? 4 * x : 1e-6);
    const bool tiny = std::abs(next - x) <= 1e-15 * std::abs(next);
    x = next;
    f(x, fx, dfx);
    trace();
    if (tiny) { ++iterations; return x; }
  }
  if (std::abs(fx) <= 1e-10 * scale) return x;
  throw NumericalFailure(
      fmt::format("powder_cap: local Newton did not converge (scaled residual {:.3e})", std::abs(fx) / scale));
}

void PowderCap::intersection(double s1, double& pb, double& dpb_ds1) const {
  const double b1 = P_.b1, b2 = P_.b2, s2 = P_.s2;
  // g(p, s1) = (b2 - b1 p)^2 + h p^2 - (s1 s2)^2 = 0 at the negative root; dp/ds1 = -g_s1/g_p.
  pb = powder::dp_cap_intersection(s1, P_);
  const double gp = -2 * b1 * (b2 - b1 * pb) + 2 * h_ * pb;
  dpb_ds1 = 2 * s1 * s2 * s2 / gp;
}

void PowderCap::cap_return(double pt, double qt, double eta_bar_n, double eta_p_n,
                           Return2D& r) const {
  const double s2 = P_.s2, ks = K_ * s2 * s2, m = P_.s1_exponent;
  const double w0 = std::log(eta_bar_n / eta_p_n);  // compaction needed before eta_bar grows
  auto harden = [&](double x) {
    const double b = 1 / (1 + ks * x);
    const double w = -s2 * s2 * x * pt * b;
    Hardening H{};
    H.eta_p = eta_p_n * std::exp(w);
    if (w > w0) {
      H.eta_bar = H.eta_p;
      H.s1 = s1_of(H.eta_bar);
      H.ds1_dx = m * H.s1 * (-s2 * s2 * pt * b * b);
      H.ds1_dpt = m * H.s1 * (-s2 * s2 * x * b);
    } else {
      H.eta_bar = eta_bar_n;
      H.s1 = s1_of(eta_bar_n);
      H.ds1_dx = H.ds1_dpt = 0;
    }
    return H;
  };
  // r(x) = sqrt(q^2 + h p^2) - s2 s1: the cap in a form homogeneous of degree 1 in the stress.
  auto resid = [&](double x, double& f, double& df) {
    const double a = 1 / (1 + 4 * G_ * x), b = 1 / (1 + ks * x);
    const double R = std::sqrt(sq(qt * a) + h_ * sq(pt * b));
    const Hardening H = harden(x);
    f = R - s2 * H.s1;
    const double dR = R > 0 ? (sq(qt) * a * (-4 * G_ * a * a) + h_ * sq(pt) * b * (-ks * b * b)) / R : 0;
    df = dR - s2 * H.ds1_dx;
  };
  const double scale = s2 * s1_of(eta_bar_n) + std::sqrt(sq(qt) + h_ * sq(pt));
  int it = 0;
  const double x = solve_scalar(resid, -1, scale, it);
  const double a = 1 / (1 + 4 * G_ * x), b = 1 / (1 + ks * x);
  const double R = std::sqrt(sq(qt * a) + h_ * sq(pt * b));
  const Hardening H = harden(x);
  // Implicit differentiation of r(x, pt, qt) = 0.
  double f = 0, rx = 0;
  resid(x, f, rx);
  const double r_pt = (R > 0 ? h_ * pt * b * b / R : 0) - s2 * H.ds1_dpt;
  const double r_qt = R > 0 ? qt * a * a / R : 0;
  const double dx_dpt = -r_pt / rx, dx_dqt = -r_qt / rx;
  const double db = -ks * b * b, da = -4 * G_ * a * a;
  r.zone = kCap;
  r.p = pt * b;
  r.alpha = a;
  r.dp_dpt = b + pt * db * dx_dpt;
  r.dp_dqt = pt * db * dx_dqt;
  r.da_dpt = da * dx_dpt;
  r.da_dqt = da * dx_dqt;
  r.dl_dp = 0;
  r.dl_cap = x;
  r.eta_p = H.eta_p;
  r.eta_bar = H.eta_bar;
  r.s1 = H.s1;
  r.iterations = it;
}

void PowderCap::dp_return(double pt, double qt, double eta_bar_n, double eta_p_n,
                          Return2D& r) const {
  const double b1 = P_.b1, b2 = P_.b2;
  r.eta_bar = eta_bar_n;
  r.s1 = s1_of(eta_bar_n);
  if (pt <= pa_) {
    // Deviatoric flow (A.21): p = pt, q = b2 - b1 pt, closed form.
    r.zone = kDP;
    r.p = pt;
    r.alpha = (b2 - b1 * pt) / qt;
    r.dp_dpt = 1;
    r.dp_dqt = 0;
    r.da_dpt = -b1 / qt;
    r.da_dqt = -r.alpha / qt;
    r.dl_dp = (1 / r.alpha - 1) / (2 * G_);
    r.dl_cap = 0;
    r.eta_p = eta_p_n;
    r.iterations = 0;
    return;
  }
  // Regularised vertex (A.20, A.22): p - p_a = (pt - p_a) / (1 + 3 K x), q = qt / (1 + 2 G x).
  // phi1 = 0 is solved multiplied by (1 + 2 G x): g(x) = qt + (1 + 2Gx)(b1 p - b2) tends to a
  // straight line for large x (with b2 << b1 |pt| the root is at large x, where phi1 ~ 1/x would
  // make Newton crawl), and is convex and decreasing for nu > 0, so Newton from x = 0 is monotone.
  auto resid = [&](double x, double& f, double& df) {
    const double A1 = 1 + 2 * G_ * x, B = 1 / (1 + 3 * K_ * x);
    const double p = pa_ + (pt - pa_) * B;
    f = qt + A1 * (b1 * p - b2);
    df = 2 * G_ * (b1 * p - b2) + A1 * b1 * (pt - pa_) * (-3 * K_ * B * B);
  };
  int it = 0;
  const double x = solve_scalar(resid, -1, b2 + qt + b1 * std::abs(pt), it);
  const double A = 1 / (1 + 2 * G_ * x), B = 1 / (1 + 3 * K_ * x);
  const double fx = -2 * G_ * qt * A * A - 3 * K_ * b1 * (pt - pa_) * B * B;
  const double dx_dpt = -(b1 * B) / fx, dx_dqt = -A / fx;
  const double dB = -3 * K_ * B * B, dA = -2 * G_ * A * A;
  r.zone = kApex;
  r.p = pa_ + (pt - pa_) * B;
  r.alpha = A;
  r.dp_dpt = B + (pt - pa_) * dB * dx_dpt;
  r.dp_dqt = (pt - pa_) * dB * dx_dqt;
  r.da_dpt = dA * dx_dpt;
  r.da_dqt = dA * dx_dqt;
  r.dl_dp = x;
  r.dl_cap = 0;
  // Dilatant vertex flow: Delta eps_v^p = 3 x (p - p_a) > 0 lowers eta_p; eta_bar keeps its max.
  r.eta_p = eta_p_n * std::exp(-3 * x * (r.p - pa_));
  r.iterations = it;
}

bool PowderCap::corner_return(double pt, double qt, double eta_bar_n, double eta_p_n,
                              Return2D& r) const {
  const double b1 = P_.b1, b2 = P_.b2, s2 = P_.s2, ks = K_ * s2 * s2, m = P_.s1_exponent;
  const double w0 = std::log(eta_bar_n / eta_p_n);
  // At the corner p < 0 < p_a, so the DP flow is deviatoric and p depends on the cap multiplier
  // x alone: p = pt / (1 + K s2^2 x) must equal p_b*(s1(eta_bar(x))).
  struct Eval {
    double c, cx, cpt, s1, eta_p, eta_bar;
  };
  auto eval = [&](double x) {
    Eval e{};
    const double b = 1 / (1 + ks * x);
    const double w = -s2 * s2 * x * pt * b;
    e.eta_p = eta_p_n * std::exp(w);
    double ds1_dx = 0, ds1_dpt = 0;
    if (w > w0) {
      e.eta_bar = e.eta_p;
      e.s1 = s1_of(e.eta_bar);
      ds1_dx = m * e.s1 * (-s2 * s2 * pt * b * b);
      ds1_dpt = m * e.s1 * (-s2 * s2 * x * b);
    } else {
      e.eta_bar = eta_bar_n;
      e.s1 = s1_of(eta_bar_n);
    }
    double pb = 0, dpb = 0;
    intersection(e.s1, pb, dpb);
    e.c = pt * b - pb;
    e.cx = pt * (-ks * b * b) - dpb * ds1_dx;
    e.cpt = b - dpb * ds1_dpt;
    return e;
  };
  auto resid = [&](double x, double& f, double& df) {
    const Eval e = eval(x);
    f = e.c;
    df = e.cx;
  };
  double pb0 = 0, dpb0 = 0;
  intersection(s1_of(eta_bar_n), pb0, dpb0);
  if (!(pt < pb0)) return false;  // the corner needs compaction on the cap side
  int it = 0;
  const double x2 = solve_scalar(resid, +1, std::abs(pt) + std::abs(pb0), it);
  const Eval e = eval(x2);
  const double b = 1 / (1 + ks * x2);
  const double p = pt * b, q = b2 - b1 * p;
  const double x1 = (qt / q - 1 - 4 * G_ * x2) / (2 * G_);
  if (x1 < -1e-12 * (1 + 4 * G_ * x2) / (2 * G_)) return false;
  const double dx2_dpt = -e.cpt / e.cx;
  r.zone = kCorner;
  r.p = p;
  r.alpha = q / qt;
  r.dp_dpt = b + pt * (-ks * b * b) * dx2_dpt;
  r.dp_dqt = 0;
  r.da_dpt = -b1 * r.dp_dpt / qt;
  r.da_dqt = -r.alpha / qt;
  r.dl_dp = std::max(0.0, x1);
  r.dl_cap = x2;
  r.eta_p = e.eta_p;
  r.eta_bar = e.eta_bar;
  r.s1 = e.s1;
  r.iterations = it;
  return true;
}

Return2D PowderCap::return_map(double pt, double qt, double eta_bar_n, double eta_p_n) const {
  const double b1 = P_.b1, b2 = P_.b2, s2 = P_.s2;
  const double s1n = s1_of(eta_bar_n);
  const double tol = 1e-13;
  const double phi1 = qt + b1 * pt - b2;
  const double scale1 = b2 + qt + b1 * std::abs(pt);
  const double phi2 = std::sqrt(sq(qt) + h_ * sq(pt)) - s2 * s1n;
  const double scale2 = s2 * s1n + std::sqrt(sq(qt) + h_ * sq(pt));
  Return2D r;
  r.p = pt;
  r.eta_bar = eta_bar_n;
  r.eta_p = eta_p_n;
  r.s1 = s1n;
  if (phi1 <= tol * scale1 && phi2 <= tol * scale2) return r;  // elastic
  if (phi2 > tol * scale2) {
    cap_return(pt, qt, eta_bar_n, eta_p_n, r);
    const double q = r.alpha * qt;
    if (q + b1 * r.p - b2 <= tol * scale1) return r;
  }
  if (phi1 > tol * scale1) {
    Return2D d;
    dp_return(pt, qt, eta_bar_n, eta_p_n, d);
    const double q = d.alpha * qt;
    if (std::sqrt(sq(q) + h_ * sq(d.p)) - s2 * s1n <= tol * scale2) return d;
  }
  if (corner_return(pt, qt, eta_bar_n, eta_p_n, r)) return r;
  throw NumericalFailure(fmt::format(
      "powder_cap: no admissible return for trial p = {:.6g}, q = {:.6g} MPa (s1 = {:.6g})", pt,
      qt, s1n));
}

void PowderCap::update(const MaterialPointInput& in, MaterialPointOutput& out) const {
  PFEM_ASSERT_MATERIAL_INPUT(in);
  const StateVec& sn = *in.state_n;
  out.state = sn;
  double eta_bar_n = sn[kInternalOffset + kEtaBar];
  double eta_p_n = sn[kInternalOffset + kEtaP];
  if (!(eta_bar_n > 0) || !(eta_p_n > 0)) {
    // A state that was never initialised: start from its density.
    eta_bar_n = eta_p_n = sn[kDensityOffset] / reference_density;
    if (!(eta_bar_n > 0))
      throw NumericalFailure("powder_cap: state without density (eta_bar cannot be initialised)");
  }
  // eta_p <= eta_bar by definition; an average of states (mesh transfer) keeps it, round-off may
  // not, and eta_p above eta_bar would make s1 jump at the first plastic step.
  eta_p_n = std::min(eta_p_n, eta_bar_n);
  const Voigt trial = implicit_stress(sn) + C_ * in.E;
  const double pt = (trial[0] + trial[1] + trial[2]) / 3;
  Voigt st = trial;
  for (int i = 0; i < 3; ++i) st[i] -= pt;
  const double qt = std::sqrt(sq(st[0]) + sq(st[1]) + sq(st[2]) + 2 * sq(st[3]));

  const Return2D r = return_map(pt, qt, eta_bar_n, eta_p_n);

  const Voigt one(1, 1, 1, 0);
  out.S = r.p * one + r.alpha * st;
  auto slot = [&](int k) -> double& { return out.state[kInternalOffset + k]; };
  if (implex_) {
    // Explicit stress from the extrapolated rates (see the header), its constant tangent, and
    // the new rates from this increment's implicit multipliers.
    const double dt = in.dt > 0 ? in.dt : 1.0;
    const double r_dev = sn[kInternalOffset + kRateDev], r_cap = sn[kInternalOffset + kRateCap],
                 r_apex = sn[kInternalOffset + kRateApex];
    const double a = 1 / (1 + std::max(0.0, r_dev) * dt);
    const double b = 1 / (1 + std::max(0.0, r_cap + r_apex) * dt);
    const double p_ex = (pt + std::max(0.0, r_apex) * dt * pa_) * b;
    const Voigt S_implicit = out.S;
    out.S = p_ex * one + a * st;
    Mat4 Cdev = Mat4::Zero();
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) Cdev(i, j) = 2 * G_ * ((i == j ? 1.0 : 0.0) - 1.0 / 3);
    Cdev(3, 3) = G_;
    out.tangent = (K_ * b) * one * one.transpose() + a * Cdev;
    slot(kRateDev) = (2 * G_ * r.dl_dp + 4 * G_ * r.dl_cap) / dt;
    slot(kRateCap) = K_ * P_.s2 * P_.s2 * r.dl_cap / dt;
    slot(kRateApex) = r.zone == kApex ? 3 * K_ * r.dl_dp / dt : 0.0;
    out.state.segment<4>(kInternalOffset + kImplDelta) = S_implicit - out.S;
  } else if (r.zone == kElastic) {
    out.tangent = C_;
  } else {
    // dS = dp 1 + alpha d(dev S_tr) + dev S_tr d alpha with dp_tr = K 1.dE and
    // dq_tr = 2G n.dE (n = dev S_tr / q_tr; engineering shear makes n_xy the right weight).
    Voigt n = Voigt::Zero();
    if (qt > 0) n = st / qt;
    Mat4 Cdev = Mat4::Zero();
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) Cdev(i, j) = 2 * G_ * ((i == j ? 1.0 : 0.0) - 1.0 / 3);
    Cdev(3, 3) = G_;
    const Eigen::Matrix<double, 1, 4> dpt = K_ * one.transpose();
    const Eigen::Matrix<double, 1, 4> dqt = 2 * G_ * n.transpose();
    out.tangent = one * (r.dp_dpt * dpt + r.dp_dqt * dqt) + r.alpha * Cdev +
                  st * (r.da_dpt * dpt + r.da_dqt * dqt);
  }
  double eta_p = r.eta_p, eta_bar = r.eta_bar, s1 = r.s1, dl_dp = r.dl_dp, dl_cap = r.dl_cap;
  if (!implex_ && tau_ > 0 && r.zone != kElastic && in.dt > 0) {
    // Duvaut-Lions (see the header): a fraction w of the trial stays, the internal variable
    // (plastic volumetric strain, ln eta_p) moves by the fraction 1 - w of the inviscid flow.
    const double w = tau_ / (tau_ + in.dt);
    out.S = w * trial + (1 - w) * out.S;
    out.tangent = w * C_ + (1 - w) * out.tangent;
    eta_p = eta_p_n * std::exp((1 - w) * std::log(r.eta_p / eta_p_n));
    eta_bar = std::max(eta_bar_n, eta_p);
    s1 = s1_of(eta_bar);
    dl_dp *= 1 - w;
    dl_cap *= 1 - w;
  }
  slot(kEtaBar) = eta_bar;
  slot(kEtaP) = eta_p;
  slot(kDLambdaDP) = dl_dp;
  slot(kDLambdaCap) = dl_cap;
  slot(kZone) = r.zone;
  slot(kS1) = s1;
  slot(kIter) = r.iterations;
}

}  // namespace

std::unique_ptr<Material> make_powder_cap(const MaterialConfig& config) {
  // Shared parameter set and validation (powder_surfaces): the same material block serves both
  // powder models. gamma (default 0.9) is used here for the vertex potential; xi is accepted for
  // compatibility with powder_flow and has no effect (the corner is returned to exactly).
  const PowderParameters prm = powder::parse_powder_parameters(config);
  const bool implex = config.parameters.text("integration") == "implex";
  const double tau = config.parameters.number("relaxation_time");
  if (tau > 0 && implex)
    throw InputError(fmt::format(
        "{}.relaxation_time: the viscous regularisation works on the implicit return; it cannot "
        "be combined with \"integration\": \"implex\"",
        config.json_path));
  return std::make_unique<PowderCap>(prm, implex, tau);
}

MaterialModel powder_cap_material() {
  std::vector<ParameterSpec> specs = powder::powder_parameter_specs(false);
  specs.push_back(choice("integration", "stress integration of the return mapping",
                         {"implicit", "implex"}));
  specs.push_back(with_default(
      non_negative("relaxation_time", "s", "Duvaut-Lions relaxation time (0: rate independent)"),
      0.0));
  return {"powder_cap", "elastoplastic cap model of a compact (SPEC 6.3)", std::move(specs),
          make_powder_cap};
}

}  // namespace pfem
