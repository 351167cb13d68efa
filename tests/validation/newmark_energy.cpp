// Validation: free vibration of an elastic bar with the Newmark average-acceleration scheme
// (beta = 1/4, gamma = 1/2, no damping, no gravity).
//
// Model: a 100 x 5 mm steel bar in plane strain, clamped at x = 0, on rollers (u_y = 0) along its
// top and bottom edges, free at x = L. The rollers suppress bending, so the lowest mode is the
// first axial mode, and the continuum problem is exactly one-dimensional in uniaxial strain
// (eps_yy = eps_zz = 0): the wave speed is the constrained (P-wave) one,
//   c_p = sqrt((lambda + 2 mu) / rho),   f1 = c_p / (4 L)   (clamped-free bar).
// (With free lateral faces the first mode would be bending, whose frequency linear triangles
// overestimate through shear locking, so there would be no sharp analytic value to compare with.)
//
// References for the period:
//  - discrete: the first eigenfrequency of the SAME discrete model, from K assembled with the
//    engine's triangle kernels on the t = 0 mesh and the lumped particle masses (generalised
//    eigenproblem K phi = omega^2 M phi, dense, M diagonal);
//  - analytic: c_p / (4 L) above; the discrete value differs from it by the spatial dispersion of
//    the lumped-mass linear elements, -(k h)^2 / 24 ~ 1.6e-5 for k = pi / (2L), h = 1.25 mm.
// The initial velocity is the discrete first mode itself (amplitude: peak strain 1e-6, so the
// response is linear), u(0) = 0, a(0) = 0 (consistent: K u0 = 0). Then u(t) = sin(omega_h t) * phi
// exactly for the linearised discrete system, and the trapezoidal rule advances the modal phase by
// omega_h dt = 2 atan(omega dt / 2) per step (energy exactly conserved, period elongation
// T_h / T = (omega dt / 2) / atan(omega dt / 2) ~ 1 + (omega dt)^2 / 12).
// With 50 steps per period, omega dt = 0.126 and the elongation is 1.3e-3, well below the 1 %
// tolerance on the period.
//
// Run 1 keeps the t = 0 connectivity (remeshing.every = 0): this isolates the time integrator,
// because every remesh re-interpolates the Gauss-point stress (a smoothing that dissipates
// energy) and may flip diagonals of the square lattice. Run 2 remeshes every increment; its drift
// is reported for information only.
#include "clamped_bar.hpp"
#include "modal_basis.hpp"
#include "validation_support.hpp"

#include <chrono>

namespace {

using namespace pfem;
using namespace pfem::validation::bar;
using validation::modal_basis;
using validation::ModalBasis;

constexpr int kStepsPerPeriod = 50;
constexpr int kPeriods = 10;

nlohmann::json bar_case(double dt, double end_time, int remesh_every) {
  return clamped_bar_case(
      "clamped bar, free axial vibration",
      {{"scheme", "newmark"},
       {"dt", dt},
       {"end_time", end_time},
       {"newmark", {{"beta", 0.25}, {"gamma", 0.5}}}},
      remesh_every);
}

// Times at which the sampled signal changes sign (linear interpolation between samples). A sample
// exactly at zero at t = 0 (the start of the sine) is not a crossing.
std::vector<double> zero_crossings(const std::vector<double>& t, const std::vector<double>& u) {
  std::vector<double> out;
  for (std::size_t k = 1; k + 1 < u.size(); ++k) {
    if (u[k] == 0 || (u[k] > 0) != (u[k + 1] > 0)) {
      if (u[k + 1] == 0 && k + 2 < u.size()) continue;  // counted at the next sample
      out.push_back(t[k] + (t[k + 1] - t[k]) * u[k] / (u[k] - u[k + 1]));
    }
  }
  return out;
}

struct BarRun {
  double energy0 = 0, max_drift = 0, final_drift = 0;
  double first_period = 0, mean_period = 0;
  std::size_t crossings = 0;
  double wall = 0;
  int max_newton = 0;
};

BarRun run_bar(int remesh_every, const std::string& curve_name, double& omega1_out,
                  validation::ResultTable* table) {
  const auto wall0 = std::chrono::steady_clock::now();
  // A first configuration to get the discrete frequency, hence dt; the same mesh is rebuilt for
  // the run (generation and triangulation are deterministic).
  double omega1 = omega1_out;
  if (omega1 <= 0) {
    const CaseConfig probe_cfg = validation::case_from_json(bar_case(1.0, 1.0, 0));
    Simulation probe_sim(probe_cfg, build_model(probe_cfg));
    omega1 = modal_basis(probe_sim, probe_cfg).omega[0];
    omega1_out = omega1;
  }
  const double T1 = 2 * M_PI / omega1;
  const double dt = T1 / kStepsPerPeriod;
  const double Th = T1 * (0.5 * omega1 * dt) / std::atan(0.5 * omega1 * dt);
  // Enough steps to see the 2 * kPeriods-th zero crossing (at kPeriods * Th) plus margin.
  const int n_steps = int(std::ceil(kPeriods * Th / dt)) + 3;
  const CaseConfig cfg = validation::case_from_json(bar_case(dt, n_steps * dt, remesh_every));
  Simulation sim(cfg, build_model(cfg));
  Particles& P = sim.model().particles;
  const ModalBasis mb = modal_basis(sim, cfg);
  EXPECT_NEAR(mb.omega[0], omega1, 1e-9 * omega1);  // same discrete model as the probe run

  // Initial velocity = first mode, scaled so that the peak strain is 1e-6 (v_max = 1e-6 * c_p).
  const double c_p = p_wave_speed();
  const Eigen::VectorXd mode = mb.phi.col(0);
  const double scale = 1e-6 * c_p / mode.cwiseAbs().maxCoeff();
  double e0 = 0;
  for (std::size_t k = 0; k < mb.eq.size(); ++k) {
    if (mb.eq[k] < 0) continue;
    P.v[k / 2][k % 2] = scale * mode[mb.eq[k]];
  }
  for (std::size_t i = 0; i < P.size(); ++i) e0 += 0.5 * P.mass[i] * P.v[i].squaredNorm();
  const std::size_t probe = free_end_probe(P);

  BarRun r;
  r.energy0 = e0;
  std::vector<double> ts{0.0}, us{0.0};
  std::ofstream curve(validation::output_dir() / curve_name);
  curve << "time,kinetic,strain,total,rel_drift,probe_ux,probe_vx\n";
  curve << fmt::format("{:.9e},{:.9e},{:.9e},{:.9e},{:.3e},{:.9e},{:.9e}\n", 0.0, e0, 0.0, e0, 0.0,
                       0.0, P.v[probe].x());
  for (int step = 1; step <= n_steps; ++step) {
    const StepReport rep = sim.advance(dt);
    EXPECT_TRUE(rep.converged) << "increment " << step << ": " << rep.message;
    if (!rep.converged) break;
    r.max_newton = std::max(r.max_newton, rep.iterations);
    const Energies en = sim.energies();
    const double total = en.kinetic + en.strain;
    const double drift = (total - e0) / e0;
    r.max_drift = std::max(r.max_drift, std::abs(drift));
    r.final_drift = drift;
    const double ux = P.x[probe].x() - P.x0[probe].x();
    ts.push_back(sim.time());
    us.push_back(ux);
    curve << fmt::format("{:.9e},{:.9e},{:.9e},{:.9e},{:.3e},{:.9e},{:.9e}\n", sim.time(),
                         en.kinetic, en.strain, total, drift, ux, P.v[probe].x());
  }
  const std::vector<double> zc = zero_crossings(ts, us);
  r.crossings = zc.size();
  // u = A sin(omega_h t): crossings at k T_h / 2, so the first period ends at the 2nd crossing.
  if (zc.size() >= 2) r.first_period = zc[1];
  if (zc.size() >= 2 * kPeriods) r.mean_period = zc[2 * kPeriods - 1] / kPeriods;
  r.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();

  if (table) {
    // References of the fixed-connectivity run.
    const double f1_analytic = c_p / (4 * kL);
    const double T_analytic = 1 / f1_analytic;
    table->note("particles", double(P.size()));
    table->note("free equations", double(mb.omega.size()));
    table->note("steps per period (T1/dt)", T1 / dt);
    table->note("omega1*dt", omega1 * dt);
    table->note("increments", n_steps);
    table->note("analytic T1 = 4L/c_p (s)", T_analytic);
    table->note("discrete modal T1 (s)", T1);
    // The discrete frequency of a lumped-mass linear-element bar, (2 c/h) sin(k h / 2).
    table->note("1D lumped chain T1 (s)",
                2 * M_PI / (2 * c_p / kSpacing * std::sin(M_PI / (2 * kL) * kSpacing / 2)));
    // 1 %: spatial dispersion is ~1.6e-5 (header); missing 1 % would mean a wrong stiffness or
    // mass (e.g. the free-lateral-face modulus E/(1-nu^2) instead of lambda+2mu changes c by 10 %).
    EXPECT_TRUE(table->check_rel("discrete modal T1 vs analytic 4L/c_p (s)", T1, T_analytic, 0.01));
    table->note("Newmark-predicted T_h = T1 (w dt/2)/atan(w dt/2) (s)", Th);
  }
  return r;
}

}  // namespace

TEST(Validation, NewmarkEnergy) {
  using validation::ResultTable;
  const auto wall0 = std::chrono::steady_clock::now();
  ResultTable table;
  double omega1 = 0;
  const BarRun fixed_run = run_bar(0, "energy_probe_fixed_mesh.csv", omega1, &table);
  const double T1 = 2 * M_PI / omega1;
  const double wdt = omega1 * T1 / kStepsPerPeriod;
  const double Th = T1 * (0.5 * wdt) / std::atan(0.5 * wdt);
  const double T_analytic = 4 * kL / p_wave_speed();

  ASSERT_GE(fixed_run.crossings, std::size_t(2 * kPeriods));
  table.note("initial energy (N mm)", fixed_run.energy0);
  table.note("max Newton iterations per increment", fixed_run.max_newton);
  // Brief: drift of kinetic + strain energy below 0.1 % over 10 periods. Linear theory: zero
  // (the trapezoidal rule conserves the energy of a linear system); the nonlinear kernel at peak
  // strain 1e-6 and the Newton tolerance contribute ~1e-6 at most.
  EXPECT_TRUE(table.check_abs("fixed mesh: max |E(t)-E0|/E0 over 10 periods", fixed_run.max_drift, 0, 1e-3));
  table.note("fixed mesh: final (E-E0)/E0", fixed_run.final_drift);
  // First period within 1 % of the discrete modal period (brief); expected offset: the Newmark
  // elongation 1.3e-3.
  EXPECT_TRUE(table.check_rel("fixed mesh: first period vs discrete modal T1 (s)", fixed_run.first_period, T1, 0.01));
  EXPECT_TRUE(table.check_rel("fixed mesh: mean period (10) vs discrete modal T1 (s)", fixed_run.mean_period, T1, 0.01));
  EXPECT_TRUE(table.check_rel("fixed mesh: first period vs analytic 4L/c_p (s)", fixed_run.first_period,
                              T_analytic, 0.01));
  // Sharper: against the exact trapezoidal-rule period T_h. Remaining errors: linear interpolation
  // of the zero crossing (~(w dt)^2 / 24 of a step ~ 1e-5 of a period) and the nonlinearity at
  // strain 1e-6, so 1e-4 is a safe bound, while a wrong beta (e.g. beta = 1/6: elongation
  // (w dt)^2/24 = 6.6e-4 instead of (w dt)^2/12 = 1.3e-3) would miss by 6.6e-4.
  EXPECT_TRUE(table.check_rel("fixed mesh: first period vs Newmark T_h (s)", fixed_run.first_period, Th, 1e-4));
  EXPECT_TRUE(table.check_rel("fixed mesh: mean period vs Newmark T_h (s)", fixed_run.mean_period, Th, 1e-4));
  table.note("fixed mesh: wall time (s)", fixed_run.wall);

  // Run 2, remeshing every increment: informative (stress re-interpolation smooths the field).
  const BarRun remeshed = run_bar(1, "energy_probe_remesh_every_increment.csv", omega1, nullptr);
  table.note("remesh every incr.: max |E(t)-E0|/E0", remeshed.max_drift);
  table.note("remesh every incr.: final (E-E0)/E0", remeshed.final_drift);
  table.note("remesh every incr.: first period (s)", remeshed.first_period);
  table.note("remesh every incr.: mean period over 10 (s)", remeshed.mean_period);
  table.note("remesh every incr.: wall time (s)", remeshed.wall);
  table.note("total wall time (s)",
             std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count());
}
