// Validation: numerical dissipation of the Bossak scheme (alpha_B = -1/3, gamma = 1/2 - alpha_B,
// beta = (1 - alpha_B)^2 / 4) against Newmark average acceleration (beta = 1/4, gamma = 1/2).
//
// Model: the bar of newmark_energy.cpp (100 x 5 mm steel, plane strain, clamped at x = 0, rollers
// on the long edges, fixed connectivity so the discrete system stays the same linear system).
// Initial velocity: the discrete first mode (peak strain 1e-6) plus a seeded random nodal velocity
// field carrying the same kinetic energy; the random field puts most of its energy into modes that
// the time step cannot resolve. u(0) = 0, a(0) = 0.
//
// Measures, all from a modal decomposition of the SAME discrete model (K from the engine kernels
// on the t = 0 mesh, lumped masses, dense generalised eigenproblem):
//  - modal energies e_j = (qdot_j^2 + omega_j^2 q_j^2) / 2 with q = Phi^T M u, qdot = Phi^T M v;
//  - "high-frequency" (HF) energy: the sum of e_j over the modes with omega_j dt >= pi (fewer than
//    two steps per period: content the time grid cannot represent);
//  - the first-mode amplitude sqrt(qdot_1^2 + omega_1^2 q_1^2).
// Reference: linear theory. The schemes act on each mode independently, so every measured quantity
// is predicted by running the scalar Bossak / Newmark recurrence for each mode with its own initial
// condition (written out below from the scheme's equations, not from the engine). For omega dt -> inf
// the Bossak spectral radius tends to rho_inf = (1 + alpha_B) / (1 - alpha_B) = 1/2 per step.
//
// About "monotone energy decay": Bossak dissipates, but the physical energy (kinetic + strain) is
// NOT monotone step by step: for a resolved mode it oscillates twice per period around a
// decreasing trend (e.g. omega dt = 0.126: 221 of 500 steps increase the energy by up to 2.4e-4 in
// the scalar recurrence). A per-step test E_{n+1} <= E_n (1 + 1e-12) would therefore fail for a
// correct implementation. What does hold, and is asserted: (1) the energy never exceeds its
// initial value, (2) its envelope -- the maximum over each period window -- decreases strictly,
// and (3) the whole history agrees step by step with the linear modal prediction, which contains
// the oscillation. The count of increasing steps is reported next to the predicted count.
//
// Beyond linear theory: the kernel is geometrically nonlinear (updated Lagrangian, step strain
// E = Green-Lagrange of the step added to sigma_n). While unresolved content survives, as in the
// Newmark run, the step strains of the HF modes change sign every step, and (most likely) their
// second-order part H^T H / 2, which has a fixed sign, accumulates in the stress; this shifts the
// equilibrium seen by the linear modal measures, growing with the number of steps. At peak strain
// 1e-6 that is ~1e-4 of the first-mode amplitude after 500 steps in the Newmark run. The
// deviations scale linearly with the amplitude (checked at peak strains 1e-7, 1e-6, 1e-5: energy
// deviation 2.5e-6, 2.5e-5, 2.5e-4 of E0), so they are second order, not a scheme error.
// In the Bossak run the HF content is gone within ~20 steps and the agreement with linear theory
// stays at ~1e-6. The tolerances below follow from that.
#include "clamped_bar.hpp"
#include "modal_basis.hpp"
#include "validation_support.hpp"

#include <Eigen/Eigenvalues>

#include <chrono>
#include <random>

namespace {

using namespace pfem;
using namespace pfem::validation::bar;
using validation::modal_basis;
using validation::ModalBasis;

constexpr int kStepsPerPeriod = 50;
constexpr int kPeriods = 10;
constexpr int kSteps = kStepsPerPeriod * kPeriods;
constexpr double kAlpha = -1.0 / 3.0;

// Fixed connectivity: one linear system for the modal theory.
nlohmann::json bar_case(const std::string& scheme, double dt, double end_time) {
  nlohmann::json time = {{"scheme", scheme}, {"dt", dt}, {"end_time", end_time}};
  if (scheme == "bossak")
    time["bossak"] = {{"alpha", kAlpha}};  // beta, gamma derived: (1-a)^2/4, 1/2-a
  else
    time["newmark"] = {{"beta", 0.25}, {"gamma", 0.5}};
  return clamped_bar_case("clamped bar, free vibration with high-frequency content", time, 0);
}

// One step of the generalised (Bossak) Newmark scheme for q'' + w^2 q = 0:
//   (1 - a) q''_{n+1} + a q''_n + w^2 q_{n+1} = 0,
//   q_{n+1}  = q_n + dt q'_n + dt^2 ((1/2 - beta) q''_n + beta q''_{n+1}),
//   q'_{n+1} = q'_n + dt ((1 - gamma) q''_n + gamma q''_{n+1}).
// alpha = 0, beta = 1/4, gamma = 1/2 is Newmark's average acceleration.
struct ScalarScheme {
  double alpha, beta, gamma;
  static ScalarScheme bossak(double a) { return {a, 0.25 * (1 - a) * (1 - a), 0.5 - a}; }
  static ScalarScheme newmark() { return {0, 0.25, 0.5}; }
  void step(double w, double dt, double& q, double& v, double& acc) const {
    const double pred = q + dt * v + dt * dt * (0.5 - beta) * acc;
    const double a_new = -(alpha * acc + w * w * pred) / (1 - alpha + w * w * beta * dt * dt);
    q = pred + beta * dt * dt * a_new;
    v += dt * ((1 - gamma) * acc + gamma * a_new);
    acc = a_new;
  }
  // Spectral radius of the amplification matrix of (q, dt q', dt^2 q'') for w dt = Omega.
  double spectral_radius(double Omega) const {
    Eigen::Matrix3d A;
    for (int c = 0; c < 3; ++c) {
      double q = c == 0, v = c == 1, acc = c == 2;  // dt = 1
      step(Omega, 1.0, q, v, acc);
      A.col(c) << q, v, acc;
    }
    return Eigen::EigenSolver<Eigen::Matrix3d>(A).eigenvalues().cwiseAbs().maxCoeff();
  }
};

// Per-step histories of one run (index 0 = initial state).
struct History {
  std::vector<double> energy;         // engine: kinetic + strain
  std::vector<double> modal_total;    // sum of measured modal energies
  std::vector<double> hf;             // measured HF energy
  std::vector<double> mode1;          // measured first-mode amplitude (velocity units)
  std::vector<double> top;            // measured energy of the highest mode
  std::vector<double> probe_ux;       // u_x of the particle at the middle of the free end
  double wall = 0;
};

struct BarSetup {
  ModalBasis mb;
  Eigen::VectorXd v0;                 // initial velocity per equation
  double dt = 0;
  std::vector<uint8_t> is_hf;
};

History run(const std::string& scheme, const BarSetup& setup) {
  const auto wall0 = std::chrono::steady_clock::now();
  const CaseConfig cfg = validation::case_from_json(bar_case(scheme, setup.dt, kSteps * setup.dt));
  Simulation sim(cfg, build_model(cfg));
  Particles& P = sim.model().particles;
  const ModalBasis& mb = setup.mb;
  const int nf = int(mb.omega.size());
  for (std::size_t k = 0; k < mb.eq.size(); ++k) {
    P.v[k / 2][k % 2] = mb.eq[k] >= 0 ? setup.v0[mb.eq[k]] : 0.0;
    // The modal basis was computed on an identical model: check the masses are the same.
    if (mb.eq[k] >= 0) EXPECT_EQ(P.mass[k / 2], mb.mass[mb.eq[k]]);
  }
  const Eigen::MatrixXd W = mb.phi.transpose() * mb.mass.asDiagonal();  // q = W u
  const std::size_t probe = free_end_probe(P);
  History h;
  auto sample = [&](double engine_energy) {
    Eigen::VectorXd u(nf), v(nf);
    for (std::size_t k = 0; k < mb.eq.size(); ++k) {
      if (mb.eq[k] < 0) continue;
      u[mb.eq[k]] = P.x[k / 2][k % 2] - P.x0[k / 2][k % 2];
      v[mb.eq[k]] = P.v[k / 2][k % 2];
    }
    const Eigen::VectorXd q = W * u, qd = W * v;
    double total = 0, hf = 0;
    for (int j = 0; j < nf; ++j) {
      const double e = 0.5 * (qd[j] * qd[j] + mb.omega[j] * mb.omega[j] * q[j] * q[j]);
      total += e;
      if (setup.is_hf[j]) hf += e;
    }
    h.energy.push_back(engine_energy);
    h.modal_total.push_back(total);
    h.hf.push_back(hf);
    h.mode1.push_back(std::hypot(qd[0], mb.omega[0] * q[0]));
    h.probe_ux.push_back(P.x[probe].x() - P.x0[probe].x());
    h.top.push_back(0.5 * (qd[nf - 1] * qd[nf - 1] +
                           mb.omega[nf - 1] * mb.omega[nf - 1] * q[nf - 1] * q[nf - 1]));
  };
  double e0 = 0;
  for (std::size_t i = 0; i < P.size(); ++i) e0 += 0.5 * P.mass[i] * P.v[i].squaredNorm();
  sample(e0);  // sim.energies() predates the velocity set above, so use the direct sum
  for (int step = 1; step <= kSteps; ++step) {
    const StepReport rep = sim.advance(setup.dt);
    EXPECT_TRUE(rep.converged) << scheme << " increment " << step << ": " << rep.message;
    if (!rep.converged) break;
    sample(sim.energies().kinetic + sim.energies().strain);
  }
  h.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return h;
}

// Linear-theory prediction of the same histories (per-mode scalar recurrences).
History predict(const ScalarScheme& s, const BarSetup& setup) {
  const ModalBasis& mb = setup.mb;
  const int nf = int(mb.omega.size());
  const Eigen::VectorXd qd0 = mb.phi.transpose() * mb.mass.asDiagonal() * setup.v0;
  History h;
  h.energy.assign(kSteps + 1, 0.0);
  h.hf.assign(kSteps + 1, 0.0);
  h.top.assign(kSteps + 1, 0.0);
  h.mode1.assign(kSteps + 1, 0.0);
  for (int j = 0; j < nf; ++j) {
    const double w = mb.omega[j];
    double q = 0, v = qd0[j], acc = 0;
    for (int n = 0; n <= kSteps; ++n) {
      if (n > 0) s.step(w, setup.dt, q, v, acc);
      const double e = 0.5 * (v * v + w * w * q * q);
      h.energy[n] += e;
      if (setup.is_hf[j]) h.hf[n] += e;
      if (j == 0) h.mode1[n] = std::hypot(v, w * q);
      if (j == nf - 1) h.top[n] = e;
    }
  }
  h.modal_total = h.energy;
  return h;
}

}  // namespace

TEST(Validation, BossakDissipation) {
  using validation::ResultTable;
  const auto wall0 = std::chrono::steady_clock::now();
  ResultTable table;

  // Modal basis of the discrete model (built once; the runs rebuild the identical model).
  BarSetup setup;
  {
    const CaseConfig cfg = validation::case_from_json(bar_case("newmark", 1.0, 1.0));
    Simulation sim(cfg, build_model(cfg));
    setup.mb = modal_basis(sim, cfg);
  }
  const ModalBasis& mb = setup.mb;
  const int nf = int(mb.omega.size());
  const double omega1 = mb.omega[0];
  setup.dt = 2 * M_PI / omega1 / kStepsPerPeriod;
  setup.is_hf.resize(nf);
  int n_hf = 0;
  for (int j = 0; j < nf; ++j) n_hf += setup.is_hf[j] = mb.omega[j] * setup.dt >= M_PI;

  // Initial velocity: first mode (peak 1e-6 c_p, i.e. peak strain 1e-6) + random field with the
  // same kinetic energy (seeded: reproducible).
  const double c_p = p_wave_speed();
  const Eigen::VectorXd mode1 = mb.phi.col(0) * (1e-6 * c_p / mb.phi.col(0).cwiseAbs().maxCoeff());
  std::mt19937 rng(20240607u);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  Eigen::VectorXd noise(nf);
  for (int k = 0; k < nf; ++k) noise[k] = uni(rng);
  const auto ke = [&](const Eigen::VectorXd& v) { return 0.5 * v.dot(mb.mass.asDiagonal() * v); };
  noise *= std::sqrt(ke(mode1) / ke(noise));
  setup.v0 = mode1 + noise;

  const ScalarScheme bossak = ScalarScheme::bossak(kAlpha), newmark = ScalarScheme::newmark();
  const History hb = run("bossak", setup), hn = run("newmark", setup);
  ASSERT_EQ(hb.energy.size(), std::size_t(kSteps + 1)) << "Bossak run stopped early";
  ASSERT_EQ(hn.energy.size(), std::size_t(kSteps + 1)) << "Newmark run stopped early";
  const History pb = predict(bossak, setup), pn = predict(newmark, setup);
  const double E0 = hb.energy[0];

  table.note("free equations (modes)", nf);
  table.note("omega1*dt", omega1 * setup.dt);
  table.note("omega_max*dt", mb.omega[nf - 1] * setup.dt);
  table.note("HF modes (omega dt >= pi)", n_hf);
  table.note("increments per run", kSteps);
  table.note("initial energy (N mm)", E0);
  table.note("initial HF energy / total", hb.hf[0] / E0);
  table.note("rho_inf = (1+a)/(1-a) (theory)", (1 + kAlpha) / (1 - kAlpha));
  table.note("Bossak spectral radius at omega_max dt (theory)",
             bossak.spectral_radius(mb.omega[nf - 1] * setup.dt));
  table.note("Bossak spectral radius at omega dt = pi (theory)", bossak.spectral_radius(M_PI));
  table.note("Bossak spectral radius at omega1 dt (theory)", bossak.spectral_radius(omega1 * setup.dt));

  // --- Energy decay of Bossak ---------------------------------------------------------------
  double max_over_initial = -1e300;
  int increases = 0, predicted_increases = 0;
  double max_dev_b = 0, max_dev_n = 0;
  for (int n = 1; n <= kSteps; ++n) {
    max_over_initial = std::max(max_over_initial, hb.energy[n] / E0 - 1);
    increases += hb.energy[n] > hb.energy[n - 1] * (1 + 1e-12);
    predicted_increases += pb.energy[n] > pb.energy[n - 1] * (1 + 1e-12);
    max_dev_b = std::max(max_dev_b, std::abs(hb.energy[n] - pb.energy[n]) / E0);
    max_dev_n = std::max(max_dev_n, std::abs(hn.energy[n] - pn.energy[n]) / E0);
  }
  // (1) No energy creation: E_n <= E_0 (1 + 1e-12) at every step (1e-12: round-off allowance).
  // One-sided test recorded as |max(0, x)| <= 1e-12; the raw (negative) value is noted.
  table.note("Bossak: max_n E_n/E_0 - 1 over n >= 1", max_over_initial);
  EXPECT_TRUE(table.check_abs("Bossak: positive part of max_n E_n/E_0 - 1", std::max(0.0, max_over_initial),
                              0, 1e-12));
  // (2) Envelope: the maximum of E over each window of one first-mode period decreases strictly
  // (the first-mode energy loses ~0.2 % per period in theory, far above the 1e-6 nonlinear noise).
  int envelope_violations = 0;
  std::vector<double> window_max;
  for (int k = 0; (k + 1) * kStepsPerPeriod <= kSteps; ++k) {
    double m = 0;
    for (int n = k * kStepsPerPeriod + 1; n <= (k + 1) * kStepsPerPeriod; ++n)
      m = std::max(m, hb.energy[n]);
    if (!window_max.empty() && !(m < window_max.back())) ++envelope_violations;
    window_max.push_back(m);
  }
  EXPECT_TRUE(table.check_abs("Bossak: period windows whose max energy did not decrease",
                              envelope_violations, 0, 0));
  table.note("Bossak: energy after 1 period / E0", window_max.front() / E0);
  table.note("Bossak: energy max in last period window / E0", window_max.back() / E0);
  // (3) Step-by-step agreement with the linear modal prediction. Tolerance 1e-5 of E0: the
  // differences come from the geometric nonlinearity of the kernel at strains ~1e-6 (relative
  // ~1e-6 here, because Bossak removes the unresolved content within ~20 steps; header) and the
  // Newton error (relative residual <= 1e-8); an implementation error of the scheme (wrong gamma,
  // beta, or alpha placement; alpha = -0.3 instead of -1/3) changes the energy by >= 1e-4 E0.
  EXPECT_TRUE(table.check_abs("Bossak: max_n |E_n - E_n(modal theory)| / E0", max_dev_b, 0, 1e-5));
  // Newmark run: informative (second-order drift with persistent HF content, see the header).
  table.note("Newmark: max_n |E_n - E_n(modal theory)| / E0", max_dev_n);
  table.note("Bossak: steps with E_{n+1} > E_n (1+1e-12) - measured", increases);
  table.note("Bossak: steps with E_{n+1} > E_n (1+1e-12) - linear theory", predicted_increases);
  table.note("Bossak: final E/E0", hb.energy[kSteps] / E0);
  table.note("Bossak: final E/E0 (theory)", pb.energy[kSteps] / E0);
  table.note("Newmark: final E/E0", hn.energy[kSteps] / E0);
  // Consistency of the two energy measures (engine's energies() vs modal sum), Bossak run.
  double max_measure_gap = 0;
  for (int n = 0; n <= kSteps; ++n)
    max_measure_gap = std::max(max_measure_gap, std::abs(hb.energy[n] - hb.modal_total[n]) / E0);
  table.note("Bossak: max |energies() - modal sum| / E0", max_measure_gap);

  // --- High-frequency content ---------------------------------------------------------------
  const double hf0 = hb.hf[0];
  const int n_check = 10;  // early enough that the HF energy is far above round-off
  // Newmark keeps each modal energy exactly in linear theory; 1e-3 allows the second-order drift
  // (header: ~1e-4 at this amplitude), far from Bossak's <= 1e-6 below.
  EXPECT_TRUE(table.check_abs("Newmark: HF energy after run / initial", hn.hf[kSteps] / hf0, 1.0, 1e-3));
  // Bossak: after 10 steps the HF energy (~1e-4 of its initial value, ~rho^20) equals the modal
  // prediction. 5 % relative: the second-order effects are <= 1e-6 E0 in total (3), and the HF
  // part is ~7e-5 E0 here, so <= 1.5 %; a 0.25 % error in the spectral radius already shifts
  // rho^20 by 5 %.
  EXPECT_TRUE(table.check_rel(fmt::format("Bossak: HF energy after {} steps / initial", n_check),
                              hb.hf[n_check] / hf0, pb.hf[n_check] / hf0, 0.05));
  EXPECT_TRUE(table.check_abs(fmt::format("Newmark: HF energy after {} steps / initial", n_check),
                              hn.hf[n_check] / hf0, pn.hf[n_check] / hf0, 1e-4));
  // After the run, theory predicts < rho(pi)^(2*500) ~ 1e-100 of the HF energy left; what is
  // measured is the floor of the nonlinear coupling with the first mode and round-off. 1e-6 of
  // the initial HF energy is a threshold that only a working high-frequency dissipation meets
  // (Newmark, from (above), keeps ~1 of it).
  EXPECT_TRUE(table.check_abs("Bossak: HF energy after run / initial (<= 1e-6)",
                              hb.hf[kSteps] / hf0, 0, 1e-6));
  table.note("Bossak: HF energy after run / initial (theory)", pb.hf[kSteps] / hf0);
  // Removes substantially more than Newmark: ratio of the remaining HF energies.
  EXPECT_TRUE(table.check_abs("HF energy left: Bossak / Newmark (<= 1e-6)",
                              hb.hf[kSteps] / hn.hf[kSteps], 0, 1e-6));
  // Highest mode: effective amplitude factor per step over steps 2..12 (after the start-up
  // transient of the spurious root, before round-off), next to the spectral radius.
  const double top_factor = std::pow(hb.top[12] / hb.top[2], 1.0 / 20.0);
  const double top_factor_theory = std::pow(pb.top[12] / pb.top[2], 1.0 / 20.0);
  table.note("Bossak: highest-mode amplitude factor per step (steps 2-12)", top_factor);
  // Same quantity from the scalar recurrence. 1 %: that mode's energy at step 12 (~1e-9 of E0)
  // is still far above the second-order floor, and the factor is a 20th root of an energy ratio,
  // so 1 % means a 20 % error in that ratio; alpha = -0.3 instead of -1/3 changes rho by 7 %.
  EXPECT_TRUE(table.check_rel("Bossak: highest-mode factor per step vs scalar theory",
                              top_factor, top_factor_theory, 0.01));
  table.note("Bossak: highest-mode factor per step - scalar theory", top_factor_theory);

  // --- Low-frequency accuracy ----------------------------------------------------------------
  const double a1_ratio = hb.mode1[kSteps] / hn.mode1[kSteps];
  const double a1_ratio_theory = pb.mode1[kSteps] / pn.mode1[kSteps];
  // Brief: within a few % of Newmark. 3 %: the algorithmic damping of Bossak at omega dt = 0.126
  // costs ~1 % of amplitude over 10 periods in theory (ratio below); a scheme that damped the
  // resolved mode like the HF ones would lose far more.
  EXPECT_TRUE(table.check_rel("first-mode amplitude after run: Bossak / Newmark", a1_ratio, 1.0, 0.03));
  // And the measured ratio matches the linear theory (1e-3: the Newmark reference carries the
  // ~1e-4 second-order drift of the header; alpha = -0.3 would move the ratio by 1.5e-3).
  EXPECT_TRUE(table.check_rel("first-mode amplitude ratio vs theory", a1_ratio, a1_ratio_theory, 1e-3));
  // Newmark keeps the first-mode amplitude (linear theory: exactly); 1e-3 allows the second-order
  // drift of the header (~1e-4), while Bossak's algorithmic damping (~1 %) would fail it.
  EXPECT_TRUE(table.check_rel("Newmark: first-mode amplitude after run / initial",
                              hn.mode1[kSteps], hn.mode1[0], 1e-3));

  // --- Curves ---------------------------------------------------------------------------------
  std::ofstream curve(validation::output_dir() / "energy_history.csv");
  curve << "step,time,E_bossak,E_bossak_theory,E_newmark,E_newmark_theory,HF_bossak,HF_bossak_theory,"
           "HF_newmark,mode1_amp_bossak,mode1_amp_newmark,top_mode_bossak,top_mode_bossak_theory,"
           "probe_ux_bossak,probe_ux_newmark\n";
  for (int n = 0; n <= kSteps; ++n)
    curve << fmt::format("{},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.6e},{:.6e},{:.6e},{:.9e},{:.9e},{:.6e},{:.6e},{:.9e},{:.9e}\n",
                         n, n * setup.dt, hb.energy[n] / E0, pb.energy[n] / E0, hn.energy[n] / E0,
                         pn.energy[n] / E0, hb.hf[n] / hf0, pb.hf[n] / hf0, hn.hf[n] / hf0,
                         hb.mode1[n] / hb.mode1[0], hn.mode1[n] / hn.mode1[0], hb.top[n] / hb.top[0],
                         pb.top[n] / pb.top[0], hb.probe_ux[n], hn.probe_ux[n]);
  table.note("Bossak run wall time (s)", hb.wall);
  table.note("Newmark run wall time (s)", hn.wall);
  table.note("total wall time (s)",
             std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count());
}
