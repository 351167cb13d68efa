// Patch test on a distorted particle cloud (SPEC §3: linear triangles, updated Lagrangian step).
//
// A homogeneous deformation x = F X + c is represented exactly by linear triangles, also in the
// geometrically nonlinear setting: every element sees the same F, hence the same Green-Lagrange
// strain E = (F^T F - I)/2, the same S = C:E (St Venant-Kirchhoff for the linear elastic model with
// zero initial stress) and the same Cauchy stress sigma = F S F^T / J. A constant nominal stress is
// in equilibrium at every interior node, so prescribing the field on ALL boundary particles must
// reproduce it at the interior particles to round-off, whatever the element shapes.
//
// Plane strain: u = a + B X (F = I + B, general non-symmetric B).
// Axisymmetric (x = r, y = z): u_r = a r, u_z = b z + c. Constant stress is an axisymmetric
// equilibrium state only if S_rz = 0 and the radial nominal stress equals the hoop one
// (d(r P_rr)/dr = F33 S_tt), which holds for this field because E_rr = E_tt (F_rr = F33 = 1 + a).
// The element's hoop stretch 1 + u_r/r uses centroid values; for u_r = a r the centroid mean of
// u_r divided by the centroid radius is exactly a, so the discrete field is exact as well.
//
// Two amplitudes are run: 1e-4 (small strain, as in a classical patch test; the difference between
// the linear and the nonlinear reference is ~1e-4 relative, far above the 1e-10 check, so the test
// does see the kinematics) and 3e-2 (finite strain: the nonlinear kinematics must be exact too).
#include "validation_support.hpp"

#include "pfem/fem/triangle_kernel.hpp"
#include "pfem/model/model.hpp"

#include <Eigen/LU>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <vector>

namespace {

using pfem::Vec2;
using pfem::Voigt;
using nlohmann::json;

constexpr double kE = 210000.0, kNu = 0.3;

// A convex, non-rectangular quadrilateral: its Delaunay triangulation (alpha very large keeps the
// whole convex hull) has no two alike triangles, with the jittered interior particles.
std::vector<Vec2> outline(double x_shift) {
  return {Vec2(x_shift + 0.0, 0.0), Vec2(x_shift + 4.0, 0.6), Vec2(x_shift + 3.6, 3.2),
          Vec2(x_shift + 0.4, 2.6)};
}

double distance_to_outline(const Vec2& p, const std::vector<Vec2>& poly) {
  double best = 1e300;
  for (std::size_t k = 0; k < poly.size(); ++k) {
    const Vec2 a = poly[k], b = poly[(k + 1) % poly.size()];
    const Vec2 ab = b - a;
    const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    best = std::min(best, (p - (a + t * ab)).norm());
  }
  return best;
}

json base_case(bool axisymmetric, const std::vector<Vec2>& poly) {
  json polygon = json::array();
  for (const Vec2& p : poly) polygon.push_back({p.x(), p.y()});
  json analysis = {{"type", axisymmetric ? "axisymmetric" : "plane_strain"}};
  return {
      {"title", "patch test"},
      {"analysis", analysis},
      {"time", {{"scheme", "quasi_static"}, {"dt", 1.0}, {"end_time", 1.0}}},
      // Tight Newton tolerances: the check is at 1e-10, the iteration must not be the limit.
      {"newton",
       {{"residual_tolerance", 1e-13}, {"displacement_tolerance", 1e-13}, {"max_iterations", 25}}},
      // A huge alpha keeps every Delaunay triangle (the convex hull of the convex patch).
      {"remeshing", {{"alpha", 1e6}, {"every", 0}}},
      {"materials", {{"steel", {{"E", kE}, {"nu", kNu}, {"density", 7.85}}}}},
      {"bodies",
       {{{"name", "patch"},
         {"material", "steel"},
         {"geometry",
          {{"polygon", polygon},
           {"spacing", 0.5},
           {"fill", "jittered"},
           {"jitter", 0.4},
           {"seed", 11}}}}}},
      {"output", {{"vtu", false}, {"progress", false}}}};
}

// Reference Cauchy stress of a homogeneous deformation (F in-plane, F33 out-of-plane / hoop) for
// the St Venant-Kirchhoff law S = lambda tr(E) I + 2 mu E, pushed forward: sigma = F S F^T / J.
// Written in 3x3 tensor form, independently of the engine's Voigt kernels.
Voigt reference_cauchy(const pfem::Mat2& F2, double F33) {
  Eigen::Matrix3d F = Eigen::Matrix3d::Zero();
  F.topLeftCorner<2, 2>() = F2;
  F(2, 2) = F33;
  const double lambda = kE * kNu / ((1 + kNu) * (1 - 2 * kNu));
  const double mu = kE / (2 * (1 + kNu));
  const Eigen::Matrix3d E = 0.5 * (F.transpose() * F - Eigen::Matrix3d::Identity());
  const Eigen::Matrix3d S = lambda * E.trace() * Eigen::Matrix3d::Identity() + 2 * mu * E;
  const Eigen::Matrix3d sigma = F * S * F.transpose() / F.determinant();
  Voigt v;
  v << sigma(0, 0), sigma(1, 1), sigma(2, 2), sigma(0, 1);
  return v;
}

double min_angle_deg(const Vec2& a, const Vec2& b, const Vec2& c) {
  auto ang = [](const Vec2& p, const Vec2& q, const Vec2& r) {
    const Vec2 u = q - p, v = r - p;
    return std::acos(std::clamp(u.dot(v) / (u.norm() * v.norm()), -1.0, 1.0)) * 180.0 / M_PI;
  };
  return std::min({ang(a, b, c), ang(b, c, a), ang(c, a, b)});
}

struct PatchField {
  std::string name;
  bool axisymmetric;
  Vec2 a;          // translation (plane strain) / (unused, c) (axisymmetric: a.y() = c)
  pfem::Mat2 B;    // displacement gradient (axisymmetric: diag(a, b))
  Vec2 u(const Vec2& X) const { return a + B * X; }
};

void run_patch(const PatchField& field, pfem::validation::ResultTable& table) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<Vec2> poly = outline(field.axisymmetric ? 2.0 : 0.0);
  const double tol_geom = 1e-9;

  // 1) Generate the cloud once to find the boundary particles (on the outline).
  json j = base_case(field.axisymmetric, poly);
  std::vector<Vec2> X;
  {
    const pfem::CaseConfig probe_cfg = pfem::validation::case_from_json(j);
    const pfem::Model probe = pfem::build_model(probe_cfg);
    X = probe.particles.x0;
  }
  // 2) Prescribe the linear field on every boundary particle, one condition per particle.
  json bcs = json::array();
  std::vector<uint8_t> on_outline(X.size(), 0);
  for (std::size_t i = 0; i < X.size(); ++i) {
    if (distance_to_outline(X[i], poly) > tol_geom) continue;
    on_outline[i] = 1;
    const Vec2 ui = field.u(X[i]);
    bcs.push_back({{"select", {{"nearest", {X[i].x(), X[i].y()}}}},
                   {"type", "displacement"},
                   {"value", {ui.x(), ui.y()}}});
  }
  j["boundary_conditions"] = bcs;
  const pfem::CaseConfig cfg = pfem::validation::case_from_json(j);
  pfem::Simulation sim(cfg, pfem::build_model(cfg));
  const auto& P = sim.model().particles;
  ASSERT_EQ(P.size(), X.size());

  // The mesh is the whole patch, distorted, with interior particles to test.
  int n_interior = 0;
  for (std::size_t i = 0; i < P.size(); ++i) {
    ASSERT_EQ((P.x0[i] - X[i]).norm(), 0.0) << "particle generation is not repeatable";
    ASSERT_FALSE(P.is_free[i]);
    // The engine's own boundary detection must agree with the outline test (convex hull kept).
    EXPECT_EQ(bool(P.on_boundary[i]), bool(on_outline[i])) << "particle " << i;
    n_interior += !on_outline[i];
  }
  double worst_angle = 180, area = 0;
  for (const auto& t : sim.triangles()) {
    worst_angle = std::min(worst_angle, min_angle_deg(P.x0[t[0]], P.x0[t[1]], P.x0[t[2]]));
    area += 0.5 * ((P.x0[t[1]] - P.x0[t[0]]).x() * (P.x0[t[2]] - P.x0[t[0]]).y() -
                   (P.x0[t[1]] - P.x0[t[0]]).y() * (P.x0[t[2]] - P.x0[t[0]]).x());
  }
  const std::string tag = field.name;
  table.note(tag + ": particles", double(P.size()));
  table.note(tag + ": interior (unconstrained) particles", double(n_interior));
  table.note(tag + ": triangles", double(sim.triangles().size()));
  table.note(tag + ": smallest triangle angle [deg] (distortion)", worst_angle);
  ASSERT_GE(n_interior, 20);
  double poly_area = 0;  // shoelace formula of the outline
  for (std::size_t k = 0; k < poly.size(); ++k) {
    const Vec2 a = poly[k], b = poly[(k + 1) % poly.size()];
    poly_area += 0.5 * (a.x() * b.y() - b.x() * a.y());
  }
  // The mesh must cover the patch exactly (round-off only), i.e. no triangle was dropped.
  EXPECT_TRUE(table.check_rel(tag + ": mesh area", area, poly_area, 1e-12));

  const pfem::StepReport rep = sim.advance(1.0);
  ASSERT_TRUE(rep.converged) << rep.message;
  table.note(tag + ": Newton iterations", rep.iterations);

  // Interior displacements: error relative to the largest displacement of the field.
  double umax = 0, uerr = 0;
  for (std::size_t i = 0; i < P.size(); ++i) umax = std::max(umax, field.u(P.x0[i]).norm());
  for (std::size_t i = 0; i < P.size(); ++i) {
    if (on_outline[i]) continue;
    const Vec2 u_num = P.x[i] - P.x0[i];
    uerr = std::max(uerr, (u_num - field.u(P.x0[i])).norm());
  }
  // 1e-10: the field is reproduced exactly by the discretisation, so only round-off (~1e-15 of
  // the coordinates, i.e. ~1e-12 of u for u/X ~ 1e-4) and the 1e-13 Newton tolerance remain.
  EXPECT_TRUE(table.check_abs(tag + ": max interior |u - u_exact| / max|u|", uerr / umax, 0.0, 1e-10));

  // Stress: every Gauss point and every particle must carry the constant reference stress.
  const pfem::Mat2 F = pfem::Mat2::Identity() + field.B;
  const double F33 = field.axisymmetric ? 1.0 + field.B(0, 0) : 1.0;
  const Voigt s_ref = reference_cauchy(F, F33);
  const double s_scale = s_ref.cwiseAbs().maxCoeff();
  double g_err = 0, n_err = 0;
  for (const pfem::StateVec& s : sim.gauss_state())
    g_err = std::max(g_err, (pfem::stress_of(s) - s_ref).cwiseAbs().maxCoeff());
  for (const pfem::StateVec& s : P.state)
    n_err = std::max(n_err, (pfem::stress_of(s) - s_ref).cwiseAbs().maxCoeff());
  // Sensitivity: how far the small-strain answer sigma = C : sym(B) is from the reference; the
  // 1e-10 checks below resolve it by many orders, so they do test the nonlinear kinematics.
  {
    const double lambda = kE * kNu / ((1 + kNu) * (1 - 2 * kNu)), mu = kE / (2 * (1 + kNu));
    const double exx = field.B(0, 0), eyy = field.B(1, 1);
    const double ezz = field.axisymmetric ? field.B(0, 0) : 0.0;
    const double tr = exx + eyy + ezz;
    Voigt lin;
    lin << lambda * tr + 2 * mu * exx, lambda * tr + 2 * mu * eyy, lambda * tr + 2 * mu * ezz,
        mu * (field.B(0, 1) + field.B(1, 0));
    table.note(tag + ": |sigma_small_strain - sigma_ref| / max|sigma_ref|",
               (lin - s_ref).cwiseAbs().maxCoeff() / s_scale);
  }
  table.note(tag + ": reference sigma_xx [MPa]", s_ref[0]);
  table.note(tag + ": reference sigma_yy [MPa]", s_ref[1]);
  table.note(tag + ": reference sigma_zz [MPa]", s_ref[2]);
  table.note(tag + ": reference sigma_xy [MPa]", s_ref[3]);
  // Same round-off argument: the stress comes from differences of nodal increments (~1e-12
  // relative to the step gradient) and a constant field is smoothed to the particles unchanged.
  EXPECT_TRUE(table.check_abs(tag + ": max Gauss |sigma - sigma_ref| / max|sigma_ref|",
                              g_err / s_scale, 0.0, 1e-10));
  EXPECT_TRUE(table.check_abs(tag + ": max particle |sigma - sigma_ref| / max|sigma_ref|",
                              n_err / s_scale, 0.0, 1e-10));

  // Reaction balance: with no external load the boundary reactions are self-equilibrated. Plane
  // strain: resultant and moment (about the origin, in the current configuration, where the
  // Cauchy stress is symmetric). Axisymmetric: only the axial resultant is a balance (radial
  // nodal forces are ring loads). 1e-10 relative to the sum of magnitudes: the unbalance equals
  // the interior Newton residual (1e-13 relative) plus summation round-off.
  Vec2 sum = Vec2::Zero(), mag = Vec2::Zero();
  double moment = 0, moment_mag = 0;
  const auto& R = sim.reactions();
  for (std::size_t k = 0; k < R.size(); ++k) {
    const int32_t i = sim.model().dirichlet[k].particles.at(0);
    sum += R[k];
    mag += R[k].cwiseAbs();
    moment += P.x[i].x() * R[k].y() - P.x[i].y() * R[k].x();
    moment_mag += P.x[i].norm() * R[k].norm();
  }
  if (!field.axisymmetric) {
    EXPECT_TRUE(table.check_abs(tag + ": |sum R_x| / sum |R_x|", std::abs(sum.x()) / mag.x(), 0, 1e-10));
    EXPECT_TRUE(table.check_abs(tag + ": |sum R_y| / sum |R_y|", std::abs(sum.y()) / mag.y(), 0, 1e-10));
    EXPECT_TRUE(table.check_abs(tag + ": |sum x cross R| / sum |x||R|", std::abs(moment) / moment_mag,
                                0, 1e-10));
  } else {
    EXPECT_TRUE(table.check_abs(tag + ": |sum R_z| / sum |R_z|", std::abs(sum.y()) / mag.y(), 0, 1e-10));
  }

  // Particle displacements for inspection.
  std::ofstream csv(pfem::validation::output_dir() / (tag + "_displacements.csv"));
  csv << "X,Y,boundary,ux,uy,ux_exact,uy_exact\n";
  for (std::size_t i = 0; i < P.size(); ++i) {
    const Vec2 u = P.x[i] - P.x0[i], ue = field.u(P.x0[i]);
    csv << fmt::format("{:.17g},{:.17g},{},{:.17g},{:.17g},{:.17g},{:.17g}\n", P.x0[i].x(),
                       P.x0[i].y(), int(on_outline[i]), u.x(), u.y(), ue.x(), ue.y());
  }
  table.note(tag + ": run time [s]",
             std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
}

PatchField plane_strain_field(double amp) {
  PatchField f;
  f.name = fmt::format("plane_strain_amp{:g}", amp);
  f.axisymmetric = false;
  f.a = Vec2(0.7, -0.4) * amp;
  f.B << 1.3, -0.6, 0.45, -0.8;  // general: stretch, shear and rotation parts all present
  f.B *= amp;
  return f;
}

PatchField axisymmetric_field(double amp) {
  PatchField f;
  f.name = fmt::format("axisymmetric_amp{:g}", amp);
  f.axisymmetric = true;
  f.a = Vec2(0.0, 0.5) * amp;          // u_z = b z + c with c = 0.5 amp; u_r has no constant
  f.B << 1.2 * amp, 0.0, 0.0, -0.7 * amp;  // u_r = a r, u_z = b z
  return f;
}

}  // namespace

TEST(Validation, PatchTestPlaneStrain) {
  pfem::validation::ResultTable table("results_plane_strain.csv");
  run_patch(plane_strain_field(1e-4), table);
  run_patch(plane_strain_field(3e-2), table);
}

TEST(Validation, PatchTestAxisymmetric) {
  pfem::validation::ResultTable table("results_axisymmetric.csv");
  run_patch(axisymmetric_field(1e-4), table);
  run_patch(axisymmetric_field(3e-2), table);
}
