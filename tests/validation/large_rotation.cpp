// Validation: objectivity of the stress update under a large rigid rotation.
//
// A block carrying a uniform initial Cauchy stress sigma_0 = [100, -50, 20, 30] MPa is turned
// rigidly by 90 degrees about a point outside its centre, in 100 quasi-static increments, with
// every particle prescribed (rotation boundary condition on the whole body) and a fresh
// alpha-shape mesh every increment. A rigid motion must not change the material state, so
//   - every stress invariant (I1 = trace of the 3x3 tensor, J2, the in-plane principal stresses,
//     von Mises) keeps its initial value, and
//   - the tensor itself is carried along with the body: sigma(theta) = R(theta) sigma_0 R^T.
//
// Objective update under test (SPEC §3, src/pfem/fem/triangle_kernel.hpp): each increment is
// total-Lagrangian relative to t_n. The step deformation gradient of a rigid rotation is F = R(dtheta),
// so the step Green-Lagrange strain E = (F^T F - I)/2 is zero, S = sigma_n, and the push-forward
// sigma_{n+1} = F S F^T / J = R sigma_n R^T rotates the stress exactly (no rate integration).
// The particle state is then updated by the incremental smoothing (all Gauss points carry the same
// rotated tensor, so the smoothing reproduces it) and re-interpolated on the next mesh.
//
// Why the test can fail: a non-objective (small-strain) update would leave sigma unrotated
// (error |sigma_0 - R sigma_0 R^T| ~ 100 MPa at 90 degrees) and would even create stress from the
// linearised strain of a rotation, eps = (cos dtheta - 1) I, i.e. E*dtheta^2/2 ~ 26 MPa per step;
// a first-order objective rate (Jaumann, explicit) errs by O(dtheta^2) ~ 2.5e-4 relative per step.
#include "validation_support.hpp"

#include "pfem/fem/triangle_kernel.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <set>

namespace {

using pfem::Voigt;

struct Invariants {
  double I1, J2, s1, s2, vm;
};

Invariants invariants(const Voigt& s) {
  Invariants r;
  r.I1 = s[0] + s[1] + s[2];
  const double p = r.I1 / 3.0;
  const double dx = s[0] - p, dy = s[1] - p, dz = s[2] - p;
  r.J2 = 0.5 * (dx * dx + dy * dy + dz * dz) + s[3] * s[3];
  const double c = 0.5 * (s[0] + s[1]);
  const double rad = std::hypot(0.5 * (s[0] - s[1]), s[3]);
  r.s1 = c + rad;
  r.s2 = c - rad;
  r.vm = std::sqrt(3.0 * r.J2);
  return r;
}

// R sigma R^T for the in-plane part; the out-of-plane component is untouched.
Voigt rotate(const Voigt& s, double theta) {
  const Eigen::Matrix2d R = Eigen::Rotation2D<double>(theta).toRotationMatrix();
  Eigen::Matrix2d S;
  S << s[0], s[3], s[3], s[1];
  const Eigen::Matrix2d T = R * S * R.transpose();
  Voigt out;
  out << T(0, 0), T(1, 1), s[2], T(0, 1);
  return out;
}

double tensor_norm(const Voigt& s) {  // Frobenius norm of the 3x3 tensor
  return std::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2] + 2 * s[3] * s[3]);
}

}  // namespace

TEST(Validation, LargeRotation) {
  using namespace pfem;
  using validation::ResultTable;
  const auto wall0 = std::chrono::steady_clock::now();

  const double quarter = M_PI / 2;
  const int n_steps = 100;
  const Vec2 centre(2.0, 1.0);  // off the block centre: the particles also translate
  const Voigt sigma0 = (Voigt() << 100.0, -50.0, 20.0, 30.0).finished();
  const nlohmann::json j = {
      {"title", "pre-stressed block rotated rigidly by 90 degrees"},
      {"analysis", {{"type", "plane_strain"}, {"thickness", 1.0}}},
      {"time", {{"scheme", "quasi_static"}, {"dt", 1.0 / n_steps}, {"end_time", 1.0}}},
      {"remeshing", {{"every", 1}}},
      {"materials",
       {{"steel", {{"type", "linear_elastic"}, {"E", 210000.0}, {"nu", 0.3}, {"density", 7.85}}}}},
      // A square lattice: its Delaunay triangulation is degenerate (four co-circular points per
      // cell), so the remesher may pick different diagonals as the cloud turns; the state must
      // survive those connectivity changes too.
      {"bodies",
       {{{"name", "block"},
         {"material", "steel"},
         {"geometry", {{"rectangle", {0.0, 0.0, 10.0, 5.0}}, {"spacing", 0.5}, {"fill", "regular"}}}}}},
      {"boundary_conditions",
       {{{"select", {{"body", "block"}}},
         {"type", "displacement"},
         {"rotation",
          {{"center", {centre.x(), centre.y()}}, {"table", {{0.0, 0.0}, {1.0, quarter}}}}}}}},
      {"initial_conditions",
       {{{"select", {{"body", "block"}}},
         {"stress", {sigma0[0], sigma0[1], sigma0[2], sigma0[3]}}}}},
      {"output", {{"vtu", false}, {"progress", false}}}};
  const CaseConfig cfg = validation::case_from_json(j);
  Simulation sim(cfg, build_model(cfg));
  const Particles& P = sim.model().particles;
  const std::size_t np = P.size();
  ASSERT_GT(np, 100u);

  const Invariants ref = invariants(sigma0);
  const double rho0 = P.state[0][kDensityOffset];
  const double size = std::hypot(10.0, 5.0);

  // Worst values over every particle and Gauss point and every increment.
  double max_I1 = 0, max_J2 = 0, max_s1 = 0, max_s2 = 0, max_vm = 0, max_tensor = 0, max_rho = 0;
  double max_pos = 0;
  std::size_t max_free = 0, min_triangles = SIZE_MAX, connectivity_changes = 0;
  std::set<Triangle> previous_mesh;
  auto record = [&](const Voigt& s, double theta, double density) {
    const Invariants v = invariants(s);
    max_I1 = std::max(max_I1, std::abs(v.I1 - ref.I1) / std::abs(ref.I1));
    max_J2 = std::max(max_J2, std::abs(v.J2 - ref.J2) / std::abs(ref.J2));
    max_s1 = std::max(max_s1, std::abs(v.s1 - ref.s1) / std::abs(ref.s1));
    max_s2 = std::max(max_s2, std::abs(v.s2 - ref.s2) / std::abs(ref.s2));
    max_vm = std::max(max_vm, std::abs(v.vm - ref.vm) / std::abs(ref.vm));
    max_tensor = std::max(max_tensor, tensor_norm(s - rotate(sigma0, theta)) / tensor_norm(sigma0));
    max_rho = std::max(max_rho, std::abs(density - rho0) / rho0);
  };

  std::ofstream curve(validation::output_dir() / "rotation_history.csv");
  curve << "increment,angle_deg,max_rel_I1,max_rel_J2,max_rel_s1,max_rel_s2,max_rel_von_mises,"
           "max_rel_tensor,particle_sxx,particle_syy,particle_sxy,triangles,connectivity_changed\n";
  for (int step = 1; step <= n_steps; ++step) {
    const StepReport rep = sim.advance(1.0 / n_steps);
    ASSERT_TRUE(rep.converged) << "increment " << step << ": " << rep.message;
    // The table is constant after t = 1, so the last increment (t may be 1 + ulp) is 90 degrees.
    const double theta = quarter * std::min(sim.time(), 1.0);
    for (std::size_t i = 0; i < np; ++i) {
      record(stress_of(P.state[i]), theta, P.state[i][kDensityOffset]);
      const Vec2 expected = centre + Eigen::Rotation2D<double>(theta) * (P.x0[i] - centre);
      max_pos = std::max(max_pos, (P.x[i] - expected).norm() / size);
    }
    for (const StateVec& g : sim.gauss_state()) record(stress_of(g), theta, g[kDensityOffset]);
    max_free = std::max(max_free, sim.free_particle_count());
    min_triangles = std::min(min_triangles, sim.triangles().size());

    std::set<Triangle> mesh = validation::triangle_set(sim.triangles(), true);  // orientation kept
    const bool changed = step > 1 && mesh != previous_mesh;
    connectivity_changes += changed;
    previous_mesh.swap(mesh);
    curve << fmt::format("{},{:.6f},{:.3e},{:.3e},{:.3e},{:.3e},{:.3e},{:.3e},{:.10g},{:.10g},{:.10g},{},{}\n",
                         step, theta * 180 / M_PI, max_I1, max_J2, max_s1, max_s2, max_vm, max_tensor,
                         P.state[0][0], P.state[0][1], P.state[0][3], sim.triangles().size(),
                         int(changed));
  }

  ResultTable table;
  table.note("particles", double(np));
  table.note("increments", n_steps);
  table.note("increments whose new mesh differs from the previous one", double(connectivity_changes));
  table.note("fewest triangles in a mesh", double(min_triangles));
  // Every particle must stay in the mesh, otherwise its state would not be pushed forward.
  EXPECT_TRUE(table.check_abs("free particles (max over run)", double(max_free), 0, 0));

  // Tolerance 1e-6 (relative): the exact update leaves only round-off. The step strain of a
  // rotation is zero up to eps_machine * (model size / spacing) ~ 2e-15, which the stiffness turns
  // into a stress error E * 2e-15 ~ 4e-10 MPa per increment, i.e. ~1e-11 of |sigma_0| per increment
  // and <= ~1e-9 after 100 increments. Any objectivity defect is >= 1e-4 (see the header), so 1e-6
  // separates the two by orders of magnitude either way.
  const double tol = 1e-6;
  EXPECT_TRUE(table.check_abs("max rel change I1 (particles + Gauss pts)", max_I1, 0, tol));
  EXPECT_TRUE(table.check_abs("max rel change J2", max_J2, 0, tol));
  EXPECT_TRUE(table.check_abs("max rel change principal s1", max_s1, 0, tol));
  EXPECT_TRUE(table.check_abs("max rel change principal s2", max_s2, 0, tol));
  EXPECT_TRUE(table.check_abs("max rel change von Mises", max_vm, 0, tol));
  EXPECT_TRUE(table.check_abs("max |sigma - R sigma0 R^T| / |sigma0| (all incr.)", max_tensor, 0, tol));
  // A rigid motion has J = 1: the density must not change (same round-off argument).
  EXPECT_TRUE(table.check_abs("max rel change density", max_rho, 0, tol));
  // The particles follow the prescribed rigid motion exactly (positions relative to model size).
  EXPECT_TRUE(table.check_abs("max position error / model size", max_pos, 0, 1e-12));

  // Final state at 90 degrees: R(90) sigma0 R(90)^T = [syy, sxx, szz, -sxy] = [-50, 100, 20, -30].
  const Voigt expected = rotate(sigma0, quarter);
  const char* names[4] = {"sxx", "syy", "szz", "sxy"};
  for (int c = 0; c < 4; ++c) {
    // Report the worst particle / Gauss point of each component.
    double worst = expected[c];
    auto consider = [&](double v) {
      if (std::abs(v - expected[c]) > std::abs(worst - expected[c])) worst = v;
    };
    for (std::size_t i = 0; i < np; ++i) consider(P.state[i][c]);
    for (const StateVec& g : sim.gauss_state()) consider(g[c]);
    EXPECT_TRUE(table.check_rel(fmt::format("final {} (MPa; worst particle or Gauss pt)", names[c]),
                                worst, expected[c], tol));
  }
  table.note("initial I1 (MPa)", ref.I1);
  table.note("initial J2 (MPa^2)", ref.J2);
  table.note("initial principal s1 (MPa)", ref.s1);
  table.note("initial principal s2 (MPa)", ref.s2);
  table.note("initial von Mises (MPa)", ref.vm);
  table.note("wall time (s)",
             std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count());
}
