// Material-point driver: one Material through a homogeneous, mixed strain/stress-controlled path.
#include "pfem/analysis/material_point.hpp"

#include "pfem/fem/triangle_kernel.hpp"
#include "pfem/io/json_reader.hpp"

#include <Eigen/LU>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>

namespace pfem {

namespace {

using json = nlohmann::json;
using json_reader::fail;
using json_reader::got;
using json_reader::gt;
using json_reader::index;
using json_reader::Node;
const char* const kComponent[4] = {"xx", "yy", "zz", "xy"};

// ---------------------------------------------------------------- parsing helpers
// Objects are read through the case parser's Node (io/json_reader.hpp); the resolved values it
// mirrors are not used here. Two readers keep this driver's own messages: a positive number
// reports a non-finite value as out of range, and an integer must be below 1e15 in magnitude
// (else "expected an integer") and is quoted as converted when out of range.

double positive_or(Node& n, const std::string& key, double def) {
  const json* v = n.find(key);
  if (v && v->is_number() && !std::isfinite(v->get<double>()))
    fail(n.at(key), "must be > 0, got " + v->dump());
  return n.number_or(key, def, gt(0));
}

long long integer_or(Node& n, const std::string& key, long long def, long long lo, long long hi) {
  const json* v = n.find(key);
  if (!v) return def;
  long long x = 0;
  if (v->is_number_integer() && !(v->is_number_unsigned() && v->get<unsigned long long>() > 1e15))
    x = v->get<long long>();
  else if (v->is_number_float() && std::isfinite(v->get<double>()) &&
           v->get<double>() == std::floor(v->get<double>()) && std::fabs(v->get<double>()) < 1e15)
    x = static_cast<long long>(v->get<double>());
  else
    fail(n.at(key), "expected an integer, got " + v->dump());
  if (x < lo || x > hi) fail(n.at(key), fmt::format("must be in [{}, {}], got {}", lo, hi, x));
  return x;
}

// [a, b, c, d]: 4 entries, numbers or (if allow_null) null; nullopt entries for null.
std::array<std::optional<double>, 4> four(const json& v, const std::string& path, bool allow_null,
                                          const std::string& layout) {
  const std::string expect = "expected an array of 4 " +
                             std::string(allow_null ? "numbers or nulls " : "numbers ") + layout;
  if (!v.is_array()) fail(path, expect + ", " + got(v));
  if (v.size() != 4) fail(path, expect + ", got " + std::to_string(v.size()) + " entries");
  std::array<std::optional<double>, 4> out;
  for (size_t i = 0; i < 4; ++i) {
    const std::string p = index(path, i);
    if (v[i].is_null() && allow_null) continue;
    if (!v[i].is_number())
      fail(p, std::string("expected a number") + (allow_null ? " or null" : "") + ", " + got(v[i]));
    const double x = v[i].get<double>();
    if (!std::isfinite(x)) fail(p, "expected a finite number, got " + v[i].dump());
    out[i] = x;
  }
  return out;
}

MaterialPointLeg parse_leg(const json& j, const std::string& path) {
  json resolved;
  Node n(j, path, resolved);
  MaterialPointLeg leg;
  leg.name = n.text_or("name", "");
  leg.increments = static_cast<int>(integer_or(n, "increments", 1, 1, 100000000));
  leg.duration = positive_or(n, "duration", 1.0);
  std::array<std::optional<double>, 4> strain, stress;
  if (const json* v = n.find("strain"))
    strain = four(*v, n.at("strain"), true, "[exx, eyy, ezz, gxy] (null: stress-controlled)");
  if (const json* v = n.find("stress"))
    stress = four(*v, n.at("stress"), true, "[sxx, syy, szz, sxy] (null: strain-controlled)");
  for (int i = 0; i < 4; ++i) {
    if (strain[i] && stress[i])
      fail(index(n.at("stress"), i),
           std::string("component ") + kComponent[i] +
               " is already strain-controlled (" + n.at("strain") +
               "); give each component in exactly one of 'strain' and 'stress' (null in the other)");
    if (!strain[i] && !stress[i])
      fail(path, std::string("component ") + kComponent[i] +
                     " is neither strain- nor stress-controlled: give it in 'strain' (a strain "
                     "increment, 0 = held) or in 'stress' (a target Cauchy stress)");
    leg.control[i] = strain[i] ? 'e' : 's';
    leg.value[i] = strain[i] ? *strain[i] : *stress[i];
  }
  n.finish();
  return leg;
}

// ---------------------------------------------------------------- kinematics of one step

// Step of a symmetric displacement gradient de = [dxx, dyy, dzz, gxy] (gxy engineering):
// F = I + de (gxy/2 on both in-plane off-diagonals), F33 = 1 + dzz, E = (F^T F - I)/2.
StepDeformation step_of(const Voigt& de) {
  StepDeformation d;
  d.F << 1 + de[0], 0.5 * de[3], 0.5 * de[3], 1 + de[1];
  d.F33 = 1 + de[2];
  // E = H + H^2/2 with H = F - I symmetric: the same as (F^T F - I)/2 without the cancellation
  // that would cost ~1e-16/|de| of relative accuracy for tiny steps.
  Mat2 H;
  H << de[0], 0.5 * de[3], 0.5 * de[3], de[1];
  const Mat2 E2 = H + 0.5 * H * H;
  d.E << E2(0, 0), E2(1, 1), de[2] + 0.5 * de[2] * de[2], 2 * E2(0, 1);
  d.J = d.F.determinant() * d.F33;
  return d;
}

struct Evaluation {
  StepDeformation d;
  MaterialPointOutput out;
  Voigt sigma;
  Mat4 dsigma;  // d sigma_{n+1} / d de (columns: dxx, dyy, dzz, gxy)
};

// Material update for the step de and the exact derivative of the push-forward
// sigma = F S(E(F)) F^T / J with respect to de, using the material tangent for dS = C dE.
void evaluate(const Material& material, const Voigt& de, const StateVec& state_n, double dt,
              Evaluation& ev) {
  ev.d = step_of(de);
  MaterialPointInput in;
  in.E = ev.d.E;
  in.state_n = &state_n;
  in.dt = dt;
  in.J = ev.d.J;
  material.update(in, ev.out);
  ev.sigma = push_forward(ev.out.S, ev.d);

  const Mat2& F = ev.d.F;
  const double F33 = ev.d.F33, J = ev.d.J, detF = F.determinant();
  const Mat2 Finv = F.inverse();
  Mat2 S2;
  S2 << ev.out.S[0], ev.out.S[3], ev.out.S[3], ev.out.S[1];
  Mat2 s2;
  s2 << ev.sigma[0], ev.sigma[3], ev.sigma[3], ev.sigma[1];
  for (int k = 0; k < 4; ++k) {
    Mat2 dF = Mat2::Zero();
    double dF33 = 0;
    if (k == 0) dF(0, 0) = 1;
    if (k == 1) dF(1, 1) = 1;
    if (k == 2) dF33 = 1;
    if (k == 3) dF(0, 1) = dF(1, 0) = 0.5;
    const Mat2 dE2 = 0.5 * (dF.transpose() * F + F.transpose() * dF);
    Voigt dE;
    dE << dE2(0, 0), dE2(1, 1), F33 * dF33, 2 * dE2(0, 1);
    const Voigt dS = ev.out.tangent * dE;
    Mat2 dS2;
    dS2 << dS[0], dS[3], dS[3], dS[1];
    const double dJ = detF * (Finv * dF).trace() * F33 + detF * dF33;
    const Mat2 ds2 =
        (dF * S2 * F.transpose() + F * S2 * dF.transpose() + F * dS2 * F.transpose()) / J -
        s2 * (dJ / J);
    const double dszz =
        (2 * F33 * dF33 * ev.out.S[2] + F33 * F33 * dS[2]) / J - ev.sigma[2] * (dJ / J);
    ev.dsigma.col(k) << ds2(0, 0), ds2(1, 1), dszz, ds2(0, 1);
  }
}

double mean_stress(const Voigt& s) { return (s[0] + s[1] + s[2]) / 3.0; }

double deviatoric_norm(const Voigt& s) {
  const double p = mean_stress(s);
  const double a = s[0] - p, b = s[1] - p, c = s[2] - p;
  return std::sqrt(a * a + b * b + c * c + 2 * s[3] * s[3]);
}

void set_invariants(MaterialPointRow& r) {
  r.p = mean_stress(r.stress);
  r.q = deviatoric_norm(r.stress);
}

std::string leg_label(const MaterialPointCase& c, size_t i) {
  const std::string base = "legs[" + std::to_string(i) + "]";
  return c.legs[i].name.empty() ? base : base + " ('" + c.legs[i].name + "')";
}

// ---------------------------------------------------------------- the driven path

// Row 0: the initial state (initial stress and density, then the material's own initialisation).
MaterialPointRow initial_row(const Material& material, const MaterialPointCase& c) {
  MaterialPointRow row;
  row.state.setZero();
  row.state.segment<4>(kStressOffset) = c.initial_stress;
  row.state[kDensityOffset] = c.initial_density > 0 ? c.initial_density : c.material.density;
  material.initialise_state(row.state);
  row.stress = stress_of(row.state);
  row.density = row.state[kDensityOffset];
  set_invariants(row);
  return row;
}

// One increment of a leg: Newton on the stress-controlled components, sigma_free(de) = target,
// for the entries of the step strain de that they leave free (the others are prescribed).
class MixedControlNewton {
 public:
  MixedControlNewton(const Material& material, const MaterialPointCase& c, size_t leg, int k,
                     double time, double dt, const std::vector<int>& free,
                     const Eigen::VectorXd& target, const StateVec& state_n)
      : material_(material), c_(c), leg_(leg), k_(k), time_(time), dt_(dt), free_(free),
        nf_(static_cast<int>(free.size())), target_(target), state_n_(state_n) {}

  // Iterates from the guess de, which holds the solution afterwards; returns the iterations.
  int solve(Voigt& de);
  const Evaluation& evaluation() const { return ev_; }

 private:
  Eigen::VectorXd residual(const Evaluation& e) const;
  bool converged(const Eigen::VectorXd& res, const Evaluation& e) const;
  static bool finite(const Evaluation& e) { return e.sigma.allFinite(); }
  NumericalFailure not_converged() const;
  Eigen::MatrixXd jacobian() const;
  bool at_round_off_floor(const Eigen::VectorXd& step) const;
  void backtrack(const Eigen::VectorXd& step);

  const Material& material_;
  const MaterialPointCase& c_;
  const size_t leg_;
  const int k_;
  const double time_, dt_;  // time at the increment's start, step
  const std::vector<int>& free_;
  const int nf_;
  const Eigen::VectorXd& target_;
  const StateVec& state_n_;
  Voigt de_;
  Evaluation ev_;        // at de_
  Eigen::VectorXd r_;    // residual at de_
  bool use_fd_ = false;  // differenced Jacobians instead of the material tangent
};

int MixedControlNewton::solve(Voigt& de) {
  de_ = de;
  evaluate(material_, de_, state_n_, dt_, ev_);
  if (!finite(ev_))
    throw NumericalFailure(fmt::format("{}, increment {} (t = {:.6g} s): the material "
                                       "returned a non-finite stress",
                                       leg_label(c_, leg_), k_, time_ + dt_));
  r_ = residual(ev_);
  int it = 0;
  while (!converged(r_, ev_)) {
    if (it >= c_.max_iterations) throw not_converged();
    ++it;
    const Eigen::MatrixXd Jac = jacobian();
    const Eigen::FullPivLU<Eigen::MatrixXd> lu(Jac);
    if (!lu.isInvertible() || !Jac.allFinite()) {
      if (!use_fd_) {
        use_fd_ = true;
        continue;
      }
      throw NumericalFailure(fmt::format(
          "{}, increment {} (t = {:.6g} s): singular tangent for the stress-controlled "
          "components (the material cannot carry the prescribed stress: limit state?)",
          leg_label(c_, leg_), k_, time_ + dt_));
    }
    const Eigen::VectorXd step = -lu.solve(r_);
    if (at_round_off_floor(step)) break;
    backtrack(step);
  }
  de = de_;
  return it;
}

Eigen::VectorXd MixedControlNewton::residual(const Evaluation& e) const {
  Eigen::VectorXd res(nf_);
  for (int a = 0; a < nf_; ++a) res[a] = e.sigma[free_[a]] - target_[a];
  return res;
}

// Convergence on the stress residual relative to the stress level of the step (the floor keeps
// a stress-free step, e.g. unloading to zero, from demanding 0 exactly).
bool MixedControlNewton::converged(const Eigen::VectorXd& res, const Evaluation& e) const {
  double scale = std::max({e.sigma.cwiseAbs().maxCoeff(), stress_of(state_n_).cwiseAbs().maxCoeff(),
                           nf_ ? target_.cwiseAbs().maxCoeff() : 0.0});
  scale = std::max(scale, 1e-12 * std::max(material_.young, 1.0));
  return res.size() == 0 || res.cwiseAbs().maxCoeff() <= c_.stress_tolerance * scale;
}

NumericalFailure MixedControlNewton::not_converged() const {
  std::string comps;
  for (int a = 0; a < nf_; ++a)
    comps += fmt::format("{}s{} = {:.6g} (target {:.6g})", a ? ", " : "", kComponent[free_[a]],
                         ev_.sigma[free_[a]], target_[a]);
  return NumericalFailure(fmt::format(
      "{}, increment {} (t = {:.6g} s): the stress-controlled components did not "
      "converge in {} iterations (residual {:.3e} MPa; {}); try more increments or a "
      "larger solver.max_iterations",
      leg_label(c_, leg_), k_, time_ + dt_, c_.max_iterations, r_.cwiseAbs().maxCoeff(), comps));
}

// Jacobian of the stress-controlled components: from the material tangent (exact for a
// consistent tangent) or, once that has failed to reduce the residual, by forward differences
// of the driver's own sigma(de) (for models whose tangent is only approximate, e.g. IMPL-EX or
// a tangent of a neighbouring zone).
Eigen::MatrixXd MixedControlNewton::jacobian() const {
  Eigen::MatrixXd Jac(nf_, nf_);
  if (!use_fd_) {
    for (int a = 0; a < nf_; ++a)
      for (int b = 0; b < nf_; ++b) Jac(a, b) = ev_.dsigma(free_[a], free_[b]);
  } else {
    double typical = 1e-8;
    for (int i = 0; i < 4; ++i) typical = std::max(typical, std::fabs(de_[i]));
    Evaluation probe;
    for (int b = 0; b < nf_; ++b) {
      const double h = 1e-7 * std::max(std::fabs(de_[free_[b]]), typical);
      Voigt de_h = de_;
      de_h[free_[b]] += h;
      evaluate(material_, de_h, state_n_, dt_, probe);
      for (int a = 0; a < nf_; ++a) Jac(a, b) = (probe.sigma[free_[a]] - ev_.sigma[free_[a]]) / h;
    }
  }
  return Jac;
}

// A correction below the precision of the step strain cannot improve the residual any
// further: the residual is at its round-off floor.
bool MixedControlNewton::at_round_off_floor(const Eigen::VectorXd& step) const {
  double de_size = 0;
  for (int a = 0; a < nf_; ++a) de_size = std::max(de_size, std::fabs(de_[free_[a]]));
  return step.cwiseAbs().maxCoeff() <= 1e-14 * de_size;
}

// Backtracking: halve the correction while the residual grows (a plastic corner can make the
// full Newton step overshoot). Without a decrease the old iterate stays (with differenced
// Jacobians from now on if the full step was cut).
void MixedControlNewton::backtrack(const Eigen::VectorXd& step) {
  double lambda = 1;
  Evaluation trial;
  Eigen::VectorXd r_trial;
  bool decreased = false;
  for (int cut = 0; cut <= 10; ++cut, lambda *= 0.5) {
    Voigt de_trial = de_;
    for (int a = 0; a < nf_; ++a) de_trial[free_[a]] += lambda * step[a];
    evaluate(material_, de_trial, state_n_, dt_, trial);
    r_trial = residual(trial);
    if (finite(trial) && r_trial.norm() < r_.norm()) {
      decreased = true;
      de_ = de_trial;
      break;
    }
  }
  // The full step did not help: the material tangent is not the derivative of its
  // stress here; continue with differenced Jacobians.
  if (lambda < 1) use_fd_ = true;
  if (!decreased) return;
  ev_ = std::move(trial);
  r_ = r_trial;
}

// The row after an increment from `prev` (state at t_n: state_n) with step strain de.
MaterialPointRow row_after(const MaterialPointRow& prev, int increment, double time, size_t leg,
                           int iterations, const Voigt& de, const Evaluation& ev,
                           const StateVec& state_n) {
  MaterialPointRow next;
  next.increment = increment;
  next.time = time;
  next.leg = static_cast<int>(leg);
  next.iterations = iterations;
  next.strain = prev.strain + de;
  next.state = ev.out.state;
  next.state.segment<4>(kStressOffset) = ev.sigma;
  next.state[kDensityOffset] = state_n[kDensityOffset] / ev.d.J;
  next.stress = ev.sigma;
  next.density = next.state[kDensityOffset];
  set_invariants(next);
  return next;
}

// Leg li: its increments appended to rows; increment and time count on across legs. The
// stress-controlled targets go linearly from the leg's starting stress to its end value.
void run_leg(const Material& material, const MaterialPointCase& c, size_t li,
             std::vector<MaterialPointRow>& rows, int& increment, double& time) {
  const MaterialPointLeg& leg = c.legs[li];
  if (leg.increments < 1 || !(leg.duration > 0))
    throw InputError(leg_label(c, li) + ": needs increments >= 1 and duration > 0");
  std::vector<int> free;  // stress-controlled components (their strain is unknown)
  for (int i = 0; i < 4; ++i)
    if (leg.control[i] == 's') free.push_back(i);
  const int nf = static_cast<int>(free.size());
  const Voigt sigma_start = rows.back().stress;
  const double dt = leg.duration / leg.increments, leg_start = time;
  Voigt de = Voigt::Zero();  // the previous increment's step strain is the next guess
  for (int i = 0; i < 4; ++i)
    if (leg.control[i] == 'e') de[i] = leg.value[i] / leg.increments;

  for (int k = 1; k <= leg.increments; ++k) {
    const StateVec state_n = rows.back().state;
    const double w = double(k) / leg.increments;
    Eigen::VectorXd target(nf);
    for (int a = 0; a < nf; ++a)
      target[a] = (1 - w) * sigma_start[free[a]] + w * leg.value[free[a]];

    MixedControlNewton newton(material, c, li, k, time, dt, free, target, state_n);
    const int it = newton.solve(de);
    const Evaluation& ev = newton.evaluation();
    if (!(ev.d.J > 0))
      throw NumericalFailure(fmt::format("{}, increment {}: step volume ratio J = {:.6g} <= 0",
                                         leg_label(c, li), k, ev.d.J));

    // Times from the leg start (no drift from summing dt); the leg ends exactly at its end.
    time = k == leg.increments ? leg_start + leg.duration : leg_start + k * dt;
    ++increment;
    rows.push_back(row_after(rows.back(), increment, time, li, it, de, ev, state_n));
  }
}

}  // namespace

// ---------------------------------------------------------------- public API

MaterialPointCase parse_material_point_case(const nlohmann::json& j, const std::string& source) {
  MaterialPointCase c;
  c.source_path = source;
  json resolved;
  Node root(j, "", resolved);
  c.title = root.text_or("title", "");
  if (const json* u = root.find("units"))
    if (!u->is_string() || u->get<std::string>() != "mm-N-s-MPa")
      fail(root.at("units"), "must be 'mm-N-s-MPa', got " + u->dump());
  c.material = parse_material_config(root.need("material"), root.at("material"));

  {
    Node n = root.child("initial");
    if (const json* s = n.find("stress")) {
      const auto v = four(*s, n.at("stress"), false, "[sxx, syy, szz, sxy] (MPa)");
      for (int i = 0; i < 4; ++i) c.initial_stress[i] = *v[i];
    }
    c.initial_density = positive_or(n, "density", 0) * units::g_per_cm3;
    n.finish();
  }

  const json& legs = root.need("legs");
  if (!legs.is_array()) fail(root.at("legs"), "expected an array, " + got(legs));
  if (legs.empty()) fail(root.at("legs"), "needs at least one leg");
  for (size_t i = 0; i < legs.size(); ++i)
    c.legs.push_back(parse_leg(legs[i], index("legs", i)));

  {
    Node n = root.child("solver");
    c.stress_tolerance = positive_or(n, "tolerance", c.stress_tolerance);
    c.max_iterations = static_cast<int>(integer_or(n, "max_iterations", c.max_iterations, 1, 100000));
    n.finish();
  }
  root.finish();
  return c;
}

MaterialPointCase load_material_point_case(const std::string& path) {
  return parse_material_point_case(
      json_reader::load_json_file(path, "material-point case", /*label_top_level=*/false), path);
}

std::vector<MaterialPointRow> run_material_point(const Material& material,
                                                 const MaterialPointCase& c,
                                                 std::vector<MaterialPointRow>* partial) {
  std::vector<MaterialPointRow> rows;
  rows.push_back(initial_row(material, c));
  try {
    int increment = 0;
    double time = 0;
    for (size_t li = 0; li < c.legs.size(); ++li) run_leg(material, c, li, rows, increment, time);
  } catch (...) {
    if (partial) *partial = rows;
    throw;
  }
  if (partial) *partial = rows;
  return rows;
}

std::vector<MaterialPointRow> run_material_point(const MaterialPointCase& c,
                                                 std::vector<MaterialPointRow>* partial) {
  const std::unique_ptr<Material> material = make_material(c.material);
  return run_material_point(*material, c, partial);
}

void write_material_point_csv(const std::string& path, const Material& material,
                              const std::vector<MaterialPointRow>& rows) {
  const std::filesystem::path p(path);
  if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path());
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot write the material-point CSV");
  const std::vector<std::string> names = material.internal_names();
  const size_t ni = std::min<size_t>(names.size(), kNumInternal);
  out << "increment,time,exx,eyy,ezz,gxy,sxx,syy,szz,sxy,p,q,density_gcc";
  for (size_t k = 0; k < ni; ++k) out << ',' << names[k];
  out << ",leg,iterations\n";
  for (const MaterialPointRow& r : rows) {
    std::string line = fmt::format("{},{:.17g}", r.increment, r.time);
    for (int i = 0; i < 4; ++i) line += fmt::format(",{:.17g}", r.strain[i]);
    for (int i = 0; i < 4; ++i) line += fmt::format(",{:.17g}", r.stress[i]);
    line += fmt::format(",{:.17g},{:.17g},{:.17g}", r.p, r.q, r.density / units::g_per_cm3);
    for (size_t k = 0; k < ni; ++k) line += fmt::format(",{:.17g}", r.state[kInternalOffset + k]);
    line += fmt::format(",{},{}\n", r.leg, r.iterations);
    out << line;
  }
  out.close();
  if (!out) throw std::runtime_error(path + ": error while writing the material-point CSV");
}

}  // namespace pfem
