// Thick-walled cylinder under internal pressure (Lamé), axisymmetric, plane strain in z.
//
// A slice a <= r <= b, 0 <= z <= t with u_z = 0 on both faces (the slice of an infinitely long
// cylinder, eps_zz = 0). Small-strain elasticity (Timoshenko & Goodier, Theory of Elasticity,
// ch. 4, stress distribution symmetrical about an axis; Barber, Elasticity, ch. 8):
//   u_r(r)      = (1+nu) a^2 p / (E (b^2 - a^2)) * ((1 - 2 nu) r + b^2 / r)
//   sigma_rr    = A - C / r^2,  sigma_tt = A + C / r^2,  A = p a^2/(b^2-a^2),  C = A b^2
//   sigma_zz    = nu (sigma_rr + sigma_tt) = 2 nu A   (constant)
// The engine is geometrically nonlinear; at p/E ~ 5e-4 the difference from the linear solution
// is of the order of the strain (~1e-3 relative), an order below the 1 % tolerance.
#include "validation_support.hpp"

#include "pfem/model/model.hpp"

#include <chrono>
#include <cmath>
#include <fstream>
#include <map>

namespace {

using pfem::Vec2;
using nlohmann::json;

constexpr double kA = 10.0, kB = 20.0, kT = 2.0;  // radii and slice height, mm
constexpr double kE = 210000.0, kNu = 0.3, kP = 100.0;
// A pressure 1e4 times smaller makes the geometric nonlinearity negligible (~1e-7 relative), so
// the convergence of the pure discretisation error can be measured.
constexpr double kPLinear = 0.01;

double lame_ur(double r, double p) {
  return (1 + kNu) * kA * kA * p / (kE * (kB * kB - kA * kA)) * ((1 - 2 * kNu) * r + kB * kB / r);
}
double lame_A(double p) { return p * kA * kA / (kB * kB - kA * kA); }

struct LameResult {
  double max_err = 0;      // max over all particles of |u_r - u_L| / u_L
  double mid_err = 0;      // max over the mid-plane particles
  double err_inner = 0, err_outer = 0;
  std::map<double, double> err_at;  // radius -> relative error (mid-plane particle)
  double hoop_err = 0;     // max Gauss |sigma_tt - ref| / sigma_tt(a)
  double radial_err = 0;   // max Gauss |sigma_rr - ref| / p
  double axial_bottom = 0, axial_top = 0;  // z reactions
  double seconds = 0;
  std::size_t particles = 0;
};

LameResult run_lame(double h, double p, bool write_curve) {
  const auto t0 = std::chrono::steady_clock::now();
  const json j = {
      {"title", "Lame cylinder"},
      {"analysis", {{"type", "axisymmetric"}}},
      {"time", {{"scheme", "quasi_static"}, {"dt", 1.0}, {"end_time", 1.0}}},
      {"newton", {{"residual_tolerance", 1e-10}, {"displacement_tolerance", 1e-10}}},
      {"remeshing", {{"every", 0}}},
      {"materials", {{"steel", {{"E", kE}, {"nu", kNu}, {"density", 7.85}}}}},
      {"bodies",
       {{{"name", "wall"},
         {"material", "steel"},
         {"geometry", {{"rectangle", {kA, 0.0, kB, kT}}, {"spacing", h}, {"fill", "regular"}}}}}},
      {"boundary_conditions",
       {{{"select", {{"segment", {kA, 0.0, kB, 0.0}}}}, {"type", "fixed"}, {"components", {"y"}}},
        {{"select", {{"segment", {kA, kT, kB, kT}}}}, {"type", "fixed"}, {"components", {"y"}}}}},
      // Positive pressure pushes into the body: on r = a that is the +r direction.
      {"loads", {{{"type", "pressure"}, {"select", {{"segment", {kA, 0.0, kA, kT}}}}, {"value", p}}}},
      {"output", {{"vtu", false}, {"progress", false}}}};
  const pfem::CaseConfig cfg = pfem::validation::case_from_json(j);
  pfem::Simulation sim(cfg, pfem::build_model(cfg));
  const pfem::StepReport rep = sim.advance(1.0);
  EXPECT_TRUE(rep.converged) << rep.message;
  const auto& P = sim.model().particles;

  LameResult res;
  res.particles = P.size();
  std::ofstream csv;
  if (write_curve) {
    csv.open(pfem::validation::output_dir() / fmt::format("ur_vs_r_h{:g}.csv", h));
    csv << "r,z,ur,ur_lame,rel_error\n";
  }
  for (std::size_t i = 0; i < P.size(); ++i) {
    const double r = P.x0[i].x(), ur = P.x[i].x() - r, ref = lame_ur(r, p);
    const double e = std::abs(ur - ref) / ref;
    res.max_err = std::max(res.max_err, e);
    if (std::abs(r - kA) < 1e-9) res.err_inner = std::max(res.err_inner, e);
    if (std::abs(r - kB) < 1e-9) res.err_outer = std::max(res.err_outer, e);
    if (std::abs(P.x0[i].y() - 0.5 * kT) < 1e-9) {
      res.mid_err = std::max(res.mid_err, e);
      for (double rr : {10.0, 12.0, 14.0, 16.0, 18.0, 20.0})
        if (std::abs(r - rr) < 1e-9) res.err_at[rr] = e;
      if (write_curve)
        csv << fmt::format("{:.10g},{:.10g},{:.10g},{:.10g},{:.4e}\n", r, P.x0[i].y(), ur, ref, e);
    }
  }
  // Gauss-point stresses against Lamé at the element centroid (reference radius: t_n centroid).
  const double A = lame_A(p), C = A * kB * kB;
  const auto& tri = sim.triangles();
  for (std::size_t e = 0; e < tri.size(); ++e) {
    const double r = (P.x0[tri[e][0]].x() + P.x0[tri[e][1]].x() + P.x0[tri[e][2]].x()) / 3.0;
    const pfem::Voigt s = pfem::stress_of(sim.gauss_state()[e]);
    res.hoop_err = std::max(res.hoop_err, std::abs(s[2] - (A + C / (r * r))) / (A + C / (kA * kA)));
    res.radial_err = std::max(res.radial_err, std::abs(s[0] - (A - C / (r * r))) / p);
  }
  res.axial_bottom = sim.reactions().at(0).y();
  res.axial_top = sim.reactions().at(1).y();
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace

TEST(Validation, LameCylinder) {
  pfem::validation::ResultTable table;
  table.note("Lame u_r(a) [mm]", lame_ur(kA, kP));
  table.note("Lame u_r(b) [mm]", lame_ur(kB, kP));
  const std::vector<double> spacings{1.0, 0.5, 0.25};
  std::vector<LameResult> results;
  for (double h : spacings) results.push_back(run_lame(h, kP, true));

  std::ofstream conv(pfem::validation::output_dir() / "error_vs_h.csv");
  conv << "p,h,particles,max_rel_error_ur,midplane,inner,outer,hoop_gauss,radial_gauss\n";
  for (std::size_t k = 0; k < spacings.size(); ++k) {
    const double h = spacings[k];
    const LameResult& r = results[k];
    conv << fmt::format("{},{},{},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e}\n", kP, h, r.particles,
                        r.max_err, r.mid_err, r.err_inner, r.err_outer, r.hoop_err, r.radial_err);
    const std::string tag = fmt::format("h={:g}: ", h);
    table.note(tag + "particles", double(r.particles));
    table.note(tag + "run time [s]", r.seconds);
    // 1 %: the tolerance asked of the discretisation. Linear triangles give O(h^2) nodal
    // displacements, and the geometric nonlinearity adds ~1e-3 (strain level) at most.
    for (const auto& [rr, e] : r.err_at)
      EXPECT_TRUE(table.check_abs(tag + fmt::format("rel error u_r at r={:g}", rr), e, 0.0, 0.01));
    EXPECT_TRUE(table.check_abs(tag + "rel error u_r inner surface (max over z)", r.err_inner, 0.0, 0.01));
    EXPECT_TRUE(table.check_abs(tag + "rel error u_r outer surface (max over z)", r.err_outer, 0.0, 0.01));
    EXPECT_TRUE(table.check_abs(tag + "max rel error u_r over all particles", r.max_err, 0.0, 0.01));
    // Constant-strain triangles: the element stress is first-order accurate; recorded, not asserted.
    table.note(tag + "max Gauss |sigma_tt - Lame| / sigma_tt(a)", r.hoop_err);
    table.note(tag + "max Gauss |sigma_rr - Lame| / p", r.radial_err);
    // Axial reactions: the faces carry sigma_zz = 2 nu A over the annulus pi (b^2 - a^2); bottom
    // face pulled down (-z), top face up. The resultant follows from the discrete equilibrium of
    // the slice, so only the (small) discretisation error of sigma_zz enters: 1 %.
    const double Fz = 2 * kNu * lame_A(kP) * M_PI * (kB * kB - kA * kA);
    EXPECT_TRUE(table.check_rel(tag + "axial reaction bottom face [N]", r.axial_bottom, -Fz, 0.01));
    EXPECT_TRUE(table.check_rel(tag + "axial reaction top face [N]", r.axial_top, Fz, 0.01));
  }
  // At p = 100 MPa the error is a discretisation part plus a geometric-nonlinearity part of the
  // order of the strain (~5e-4 to 9e-4 relative, the nonlinear solution differs from Lamé), so
  // it cannot fall with h forever; the max error (at the loaded corners) is still well above it.
  for (std::size_t k = 1; k < results.size(); ++k) {
    EXPECT_LT(results[k].max_err, results[k - 1].max_err);
    table.note(fmt::format("p=100: observed order of max error u_r (h={:g} -> {:g})", spacings[k - 1],
                           spacings[k]),
               std::log2(results[k - 1].max_err / results[k].max_err));
  }

  // Linear regime (p = 0.01 MPa): the discretisation error alone. Linear triangles on a smooth
  // solution give O(h^2) nodal displacements (L2 estimate; the Lamé field satisfies both the
  // pressure and the roller conditions, so no corner singularity). Band [1.5, 2.5] around 2
  // allows for pre-asymptotic terms on these coarse meshes (3 to 11 particles over the slice).
  std::vector<LameResult> lin;
  for (double h : spacings) lin.push_back(run_lame(h, kPLinear, false));
  for (std::size_t k = 0; k < spacings.size(); ++k) {
    const std::string tag = fmt::format("p=0.01, h={:g}: ", spacings[k]);
    table.note(tag + "max rel error u_r mid-plane", lin[k].mid_err);
    table.note(tag + "max rel error u_r all particles", lin[k].max_err);
    conv << fmt::format("{},{},{},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e}\n", kPLinear,
                        spacings[k], lin[k].particles, lin[k].max_err, lin[k].mid_err,
                        lin[k].err_inner, lin[k].err_outer, lin[k].hoop_err, lin[k].radial_err);
    // Geometric-nonlinearity share at p = 100: same mesh, relative to the linear-regime answer.
    table.note(fmt::format("h={:g}: nonlinear share at p=100 (mid-plane error p=100 minus p=0.01)",
                           spacings[k]),
               results[k].mid_err - lin[k].mid_err);
  }
  for (std::size_t k = 1; k < spacings.size(); ++k) {
    EXPECT_LT(lin[k].mid_err, lin[k - 1].mid_err);
    EXPECT_LT(lin[k].max_err, lin[k - 1].max_err);
    table.note(fmt::format("p=0.01: observed order of max error u_r (h={:g} -> {:g})",
                           spacings[k - 1], spacings[k]),
               std::log2(lin[k - 1].max_err / lin[k].max_err));
  }
  const std::size_t f = spacings.size() - 1;
  EXPECT_TRUE(table.check_abs("p=0.01: observed order of mid-plane u_r error (finest pair)",
                              std::log2(lin[f - 1].mid_err / lin[f].mid_err), 2.0, 0.5));
}
