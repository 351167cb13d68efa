// Remeshing invariance (SPEC §2 + §4): a loaded elastic body solved with remeshing every increment
// (remeshing.every = 1) must reproduce the run on the t = 0 mesh (remeshing.every = 0).
// With remeshing, the Gauss-point stresses of every new mesh are interpolated from the particle
// values (nodal mean, eqs. 2.44-2.46), which were built by the incremental lumped smoothing
// (eqs. 2.31-2.43); on a kept mesh the Gauss state simply stays on its elements. The round trip
// Gauss -> particles -> new Gauss points reproduces a uniform field exactly and a varying one up to
// the discretisation error of the piecewise-constant stress field, O(h |grad sigma|). Hence
//  (a) a HOMOGENEOUS state (block on rollers, uniform compression) must agree to round-off even
//      when the connectivity changes;
//  (b) a bending state must agree to a discretisation-level tolerance, and the difference must
//      shrink when the spacing is halved.
// Both clouds are jittered, so their Delaunay triangulation is unique and any change of
// connectivity comes from the deformation itself; we count the triangles that change.
#include "validation_support.hpp"

#include <algorithm>
#include <chrono>
#include <set>

namespace {

using pfem::Triangle;
using pfem::Vec2;
using pfem::validation::changed_triangles;
using pfem::validation::triangle_set;

constexpr int kIncrements = 20;

double mesh_area(const pfem::Simulation& sim) {
  const auto& x = sim.model().particles.x;
  double a = 0;
  for (const Triangle& t : sim.triangles()) {
    const Vec2 u = x[t[1]] - x[t[0]], v = x[t[2]] - x[t[0]];
    a += 0.5 * (u.x() * v.y() - u.y() * v.x());
  }
  return a;
}

struct Sample {
  double time, probe, reaction;
};

struct RunResult {
  std::vector<Sample> history;
  std::size_t triangles0 = 0;          // triangles of the t = 0 mesh
  std::size_t changed_total = 0;       // sum over remeshes of triangles new w.r.t. the previous mesh
  std::size_t remeshes_with_change = 0;
  std::size_t changed_first_last = 0;  // triangles of the last mesh not in the t = 0 mesh
  double max_area_error = 0;           // bookkeeping for case (a)
  bool completed = false;
};

// Runs `j` with the given remeshing frequency. probe(sim) is the displacement probe,
// reaction(sim) the reaction component compared; area_ref(sim) (optional) the exact area the mesh
// should cover.
template <class Probe, class Reaction, class AreaRef>
RunResult run(nlohmann::json j, int every, Probe probe, Reaction reaction, AreaRef area_ref) {
  j["remeshing"] = {{"every", every}};
  const pfem::CaseConfig cfg = pfem::validation::case_from_json(j);
  pfem::Simulation sim(cfg, pfem::build_model(cfg));
  RunResult r;
  r.triangles0 = sim.triangles().size();
  const std::set<Triangle> first = triangle_set(sim.triangles());
  std::set<Triangle> previous = first;
  const double dt = cfg.time.dt;
  for (int k = 1; k <= kIncrements; ++k) {
    const pfem::StepReport rep = sim.advance(dt);
    EXPECT_TRUE(rep.converged) << "every = " << every << ", increment " << k << ": " << rep.message;
    if (!rep.converged) return r;
    std::set<Triangle> now = triangle_set(sim.triangles());
    const std::size_t c = changed_triangles(previous, now);
    r.changed_total += c;
    r.remeshes_with_change += c > 0;
    previous = std::move(now);
    const double aref = area_ref(sim);
    if (aref > 0) r.max_area_error = std::max(r.max_area_error, std::abs(mesh_area(sim) - aref) / aref);
    r.history.push_back({sim.time(), probe(sim), reaction(sim)});
  }
  r.changed_first_last = changed_triangles(first, previous);
  r.completed = true;
  return r;
}

double max_rel_difference(const RunResult& a, const RunResult& b, double Sample::*f) {
  // Relative to the final (largest) magnitude, so small early values do not dominate.
  const double ref = std::abs(b.history.back().*f);
  double d = 0;
  for (std::size_t k = 0; k < std::min(a.history.size(), b.history.size()); ++k)
    d = std::max(d, std::abs(a.history[k].*f - b.history[k].*f));
  return d / ref;
}

void write_history(const std::string& file, const RunResult& remeshed, const RunResult& fixed,
                   const std::string& probe_name, const std::string& reaction_name) {
  std::ofstream csv(pfem::validation::output_dir() / file);
  csv << "time," << probe_name << "_remesh," << probe_name << "_fixed," << reaction_name << "_remesh,"
      << reaction_name << "_fixed\n";
  for (std::size_t k = 0; k < std::min(remeshed.history.size(), fixed.history.size()); ++k)
    csv << fmt::format("{:.6g},{:.17g},{:.17g},{:.17g},{:.17g}\n", remeshed.history[k].time,
                       remeshed.history[k].probe, fixed.history[k].probe, remeshed.history[k].reaction,
                       fixed.history[k].reaction);
}

// (a) 10 x 10 mm block on rollers (x = 0: ux = 0, y = 0: uy = 0), top edge driven down by 3 mm
// (30 % compression) in 20 increments, right edge free: the exact discrete solution is affine.
nlohmann::json block_case() {
  return {
      {"title", "remesh invariance: homogeneous compression"},
      {"analysis", {{"type", "plane_strain"}, {"thickness", 1.0}}},
      // Predictor "previous": with the zero predictor the whole prescribed increment of the top
      // edge is first put into the top layer of elements, and Newton inverts an element in
      // increment 2 (see the report); the previous increment is an excellent guess for a ramp.
      {"time",
       {{"scheme", "quasi_static"}, {"dt", 1.0 / kIncrements}, {"end_time", 1.0},
        {"predictor", "previous"}}},
      {"materials", {{"solid", {{"E", 1000.0}, {"nu", 0.3}, {"density", 1.0}}}}},
      {"bodies",
       {{{"name", "block"},
         {"material", "solid"},
         {"geometry",
          {{"rectangle", {0.0, 0.0, 10.0, 10.0}}, {"spacing", 0.5}, {"fill", "jittered"},
           {"jitter", 0.2}, {"seed", 7}}}}}},
      {"boundary_conditions",
       {{{"select", {{"segment", {0.0, 0.0, 0.0, 10.0}}}}, {"type", "fixed"}, {"components", {"x"}}},
        {{"select", {{"segment", {0.0, 0.0, 10.0, 0.0}}}}, {"type", "fixed"}, {"components", {"y"}}},
        {{"select", {{"segment", {0.0, 10.0, 10.0, 10.0}}}},
         {"type", "displacement"},
         {"components", {"y"}},
         {"table", {{0.0, 0.0}, {1.0, -3.0}}}}}},
      {"output", {{"vtu", false}, {"progress", false}}}};
}

// (b) Propped cantilever, 10 x 1 mm, plane strain: left edge clamped, the mid-height particle of
// the right end on a roller (uy = 0), uniform downward traction on the top edge ramped to q in 20
// increments. Statically indeterminate, so both the deflection and the prop reaction depend on
// the stiffness distribution, i.e. on the transferred stresses.
constexpr double kL = 10.0, kH = 1.0, kQ = 0.8;  // mm, mm, MPa
nlohmann::json beam_case(double spacing) {
  return {
      {"title", "remesh invariance: propped cantilever"},
      {"analysis", {{"type", "plane_strain"}, {"thickness", 1.0}}},
      {"time", {{"scheme", "quasi_static"}, {"dt", 1.0 / kIncrements}, {"end_time", 1.0}}},
      {"materials", {{"solid", {{"E", 1000.0}, {"nu", 0.3}, {"density", 1.0}}}}},
      {"bodies",
       {{{"name", "beam"},
         {"material", "solid"},
         {"geometry",
          {{"rectangle", {0.0, 0.0, kL, kH}}, {"spacing", spacing}, {"fill", "jittered"},
           {"jitter", 0.2}, {"seed", 3}}}}}},
      {"boundary_conditions",
       {{{"select", {{"segment", {0.0, 0.0, 0.0, kH}}}}, {"type", "fixed"}},
        {{"select", {{"nearest", {kL, 0.5 * kH}}}}, {"type", "fixed"}, {"components", {"y"}}}}},
      {"loads",
       {{{"type", "traction"},
         {"select", {{"segment", {0.0, kH, kL, kH}}}},
         {"value", {0.0, -kQ}},
         {"ramp", {{0.0, 0.0}, {1.0, 1.0}}}}}},
      {"output", {{"vtu", false}, {"progress", false}}}};
}

// One results.csv for both tests of this executable (rows prefixed by the test).
pfem::validation::ResultTable& results() {
  static pfem::validation::ResultTable table;
  return table;
}

// Prefixes every quantity with the test name.
struct PrefixedTable {
  std::string prefix;
  void note(const std::string& what, double m) { results().note(prefix + what, m); }
  bool check_abs(const std::string& what, double m, double r, double tol) {
    return results().check_abs(prefix + what, m, r, tol);
  }
  bool check_rel(const std::string& what, double m, double r, double tol) {
    return results().check_rel(prefix + what, m, r, tol);
  }
};

int32_t nearest_particle(const pfem::Simulation& sim, const Vec2& q) {
  const auto& x0 = sim.model().particles.x0;
  int32_t best = 0;
  for (std::size_t i = 1; i < x0.size(); ++i)
    if ((x0[i] - q).squaredNorm() < (x0[best] - q).squaredNorm()) best = static_cast<int32_t>(i);
  return best;
}

}  // namespace

TEST(Validation, RemeshInvarianceHomogeneous) {
  const auto t0 = std::chrono::steady_clock::now();
  PrefixedTable table{"homogeneous: "};
  const nlohmann::json j = block_case();
  // Probe: ux of the right edge at mid-height (the lateral expansion); reaction: Fy of the top edge.
  auto probe = [](const pfem::Simulation& sim) {
    const int32_t i = nearest_particle(sim, Vec2(10.0, 5.0));
    return sim.model().particles.x[i].x() - sim.model().particles.x0[i].x();
  };
  auto reaction = [](const pfem::Simulation& sim) { return sim.reactions()[2].y(); };
  // The affine map keeps the rectangle a rectangle: the mesh must cover (10 + ux_right)(10 + uy_top)
  // exactly, i.e. the alpha shape removed nothing.
  auto area_ref = [](const pfem::Simulation& sim) {
    const auto& P = sim.model().particles;
    const int32_t r = nearest_particle(sim, Vec2(10.0, 10.0));
    return P.x[r].x() * P.x[r].y();
  };
  const RunResult remeshed = run(j, 1, probe, reaction, area_ref);
  const RunResult fixed = run(j, 0, probe, reaction, area_ref);
  ASSERT_TRUE(remeshed.completed && fixed.completed);

  table.note("triangles of the t=0 mesh", double(remeshed.triangles0));
  table.note("remeshed run: triangles changed, sum over remeshes", double(remeshed.changed_total));
  table.note("remeshed run: remeshes that changed the connectivity (of 20)",
             double(remeshed.remeshes_with_change));
  table.note("remeshed run: triangles of the last mesh not in the t=0 mesh",
             double(remeshed.changed_first_last));
  table.note("fixed run: triangles changed (must be 0)", double(fixed.changed_total));
  // The test is only meaningful if the connectivity really changed: ask for >= 5 % of the
  // triangles replaced by the end (a 30 % compression of a jittered cloud flips many cells).
  EXPECT_TRUE(table.check_abs("remeshed run: fraction of the t=0 triangles replaced (>= 0.05)",
                              double(remeshed.changed_first_last) / remeshed.triangles0, 0.525,
                              0.475));
  EXPECT_EQ(fixed.changed_total, 0u);
  // No triangle lost to the alpha shape in either run (round-off of the area sum).
  EXPECT_TRUE(table.check_abs("remeshed run: max relative mesh-area error", remeshed.max_area_error,
                              0.0, 1e-10));
  EXPECT_TRUE(table.check_abs("fixed run: max relative mesh-area error", fixed.max_area_error, 0.0,
                              1e-10));

  // Uniform stress is transferred exactly, and the Newton iterates are affine on any mesh, so
  // the two runs differ only by round-off in the assembly and the linear solves: 1e-8 relative
  // leaves a wide margin over ~1e-13 per increment while being far below any physical effect.
  const Sample& a = remeshed.history.back();
  const Sample& b = fixed.history.back();
  table.note("final lateral displacement ux(10,5), fixed mesh (mm)", b.probe);
  table.note("final top reaction Fy, fixed mesh (N)", b.reaction);
  EXPECT_TRUE(table.check_rel("final ux(10,5): remeshed vs fixed", a.probe, b.probe, 1e-8));
  EXPECT_TRUE(table.check_rel("final top reaction Fy: remeshed vs fixed", a.reaction, b.reaction, 1e-8));
  EXPECT_TRUE(table.check_abs("max over increments |d ux| / |ux final|",
                              max_rel_difference(remeshed, fixed, &Sample::probe), 0.0, 1e-8));
  EXPECT_TRUE(table.check_abs("max over increments |d Fy| / |Fy final|",
                              max_rel_difference(remeshed, fixed, &Sample::reaction), 0.0, 1e-8));
  write_history("homogeneous_history.csv", remeshed, fixed, "ux_right", "Fy_top");
  table.note("run time (s)",
             std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
}

TEST(Validation, RemeshInvarianceBending) {
  const auto t0 = std::chrono::steady_clock::now();
  PrefixedTable table{"bending: "};
  // Probe: deflection uy of the particle nearest the mid-span neutral axis; reaction: prop Fy.
  auto probe = [](const pfem::Simulation& sim) {
    const int32_t i = nearest_particle(sim, Vec2(0.5 * kL, 0.5 * kH));
    return sim.model().particles.x[i].y() - sim.model().particles.x0[i].y();
  };
  auto reaction = [](const pfem::Simulation& sim) { return sim.reactions()[1].y(); };
  auto no_area = [](const pfem::Simulation&) { return 0.0; };

  const std::vector<double> spacings{0.2, 0.1, 0.05};
  std::vector<double> d_probe, d_reaction, fixed_probe, fixed_reaction, remeshed_probe;
  std::ofstream conv(pfem::validation::output_dir() / "bending_refinement.csv");
  conv << "spacing,triangles,changed_first_last,uy_mid_remesh,uy_mid_fixed,rel_diff_uy,"
          "R_prop_remesh,R_prop_fixed,rel_diff_R\n";
  for (double s : spacings) {
    const nlohmann::json j = beam_case(s);
    const RunResult remeshed = run(j, 1, probe, reaction, no_area);
    const RunResult fixed = run(j, 0, probe, reaction, no_area);
    ASSERT_TRUE(remeshed.completed && fixed.completed);
    const Sample& a = remeshed.history.back();
    const Sample& b = fixed.history.back();
    const double dp = std::abs(a.probe - b.probe) / std::abs(b.probe);
    const double dr = std::abs(a.reaction - b.reaction) / std::abs(b.reaction);
    d_probe.push_back(dp);
    d_reaction.push_back(dr);
    fixed_probe.push_back(b.probe);
    fixed_reaction.push_back(b.reaction);
    remeshed_probe.push_back(a.probe);
    const std::string tag = fmt::format("s={}", s);
    table.note(tag + ": triangles of the t=0 mesh", double(remeshed.triangles0));
    table.note(tag + ": remeshes that changed the connectivity (of 20)",
               double(remeshed.remeshes_with_change));
    table.note(tag + ": triangles changed, sum over remeshes", double(remeshed.changed_total));
    table.note(tag + ": triangles of the last mesh not in the t=0 mesh",
               double(remeshed.changed_first_last));
    table.note(tag + ": mid-span deflection, fixed mesh (mm)", b.probe);
    table.note(tag + ": mid-span deflection, remeshed (mm)", a.probe);
    table.note(tag + ": prop reaction, fixed mesh (N)", b.reaction);
    table.note(tag + ": prop reaction, remeshed (N)", a.reaction);
    table.note(tag + ": max over increments |d uy_mid| / |uy_mid final|",
               max_rel_difference(remeshed, fixed, &Sample::probe));
    table.note(tag + ": max over increments |d R| / |R final|",
               max_rel_difference(remeshed, fixed, &Sample::reaction));
    EXPECT_GT(remeshed.changed_first_last, 0u) << tag << ": the connectivity never changed";
    EXPECT_EQ(fixed.changed_total, 0u);
    conv << fmt::format("{},{},{},{:.12g},{:.12g},{:.6e},{:.12g},{:.12g},{:.6e}\n", s,
                        remeshed.triangles0, remeshed.changed_first_last, a.probe, b.probe, dp,
                        a.reaction, b.reaction, dr);
    write_history(fmt::format("bending_history_s{}.csv", s), remeshed, fixed, "uy_mid", "R_prop");
  }
  // Context only (not a reference for this test): small-deflection Euler-Bernoulli values for a
  // propped cantilever, R = 3qL/8 and w(L/2) = qL^4/(192 EI) with the plane-strain modulus; shear
  // deformation (L/h = 10) and the large-displacement terms make the computed values differ.
  const double EI = 1000.0 / (1 - 0.3 * 0.3) * kH * kH * kH / 12.0;
  table.note("Euler-Bernoulli prop reaction 3qL/8 (N, context)", 3.0 * kQ * kL / 8.0);
  table.note("Euler-Bernoulli mid-span deflection qL^4/(192EI) (mm, context)",
             -kQ * std::pow(kL, 4) / (192.0 * EI));
  // Discretisation error of the fixed-mesh solution itself, seen as the change between levels.
  for (std::size_t k = 1; k < spacings.size(); ++k) {
    table.note(fmt::format("fixed mesh: |uy(s={}) - uy(s={})| / |uy(s={})|", spacings[k - 1], spacings[k],
                           spacings[k]),
               std::abs(fixed_probe[k - 1] - fixed_probe[k]) / std::abs(fixed_probe[k]));
    table.note(fmt::format("fixed mesh: |R(s={}) - R(s={})| / |R(s={})|", spacings[k - 1], spacings[k],
                           spacings[k]),
               std::abs(fixed_reaction[k - 1] - fixed_reaction[k]) / std::abs(fixed_reaction[k]));
  }

  // Why the difference is a discretisation effect: linear triangles give a piecewise-constant
  // stress whose error is O(h |grad sigma|); in bending sigma varies across the depth, and the
  // lumped smoothing + nodal-mean interpolation of each increment replaces the element values by
  // a smoothed field (most visibly in the outer fibres, where the patch is one-sided). That changes
  // the stress history by the same order as the discretisation error, so the two runs differ by
  // that order and converge to the same limit. Checks:
  //  1) halving the spacing must shrink the difference, for both quantities;
  for (std::size_t k = 1; k < spacings.size(); ++k) {
    table.note(fmt::format("deflection difference ratio s={} / s={}", spacings[k], spacings[k - 1]),
               d_probe[k] / d_probe[k - 1]);
    table.note(fmt::format("reaction difference ratio s={} / s={}", spacings[k], spacings[k - 1]),
               d_reaction[k] / d_reaction[k - 1]);
    EXPECT_LT(d_probe[k], d_probe[k - 1]) << "deflection difference did not decrease at s = " << spacings[k];
    EXPECT_LT(d_reaction[k], d_reaction[k - 1]) << "reaction difference did not decrease at s = " << spacings[k];
  }
  //  2) at the finest level (20 particle rows through the depth) the difference must be within 2 %:
  //     the fixed-mesh solution itself still moves by about that much between the last two levels
  //     (noted above), so a transfer effect of the order of the discretisation error is <= 2 %.
  //     The coarser levels are only reported: their differences are of the order of their own,
  //     larger, discretisation errors.
  for (std::size_t k = 0; k < spacings.size(); ++k) {
    const std::string tag = fmt::format("s={}", spacings[k]);
    const std::string q1 = tag + ": |uy_mid remesh - fixed| / |uy_mid fixed|";
    const std::string q2 = tag + ": |R remesh - fixed| / |R fixed|";
    if (k + 1 < spacings.size()) {
      table.note(q1, d_probe[k]);
      table.note(q2, d_reaction[k]);
    } else {
      EXPECT_TRUE(table.check_abs(q1, d_probe[k], 0.0, 0.02));
      EXPECT_TRUE(table.check_abs(q2, d_reaction[k], 0.0, 0.02));
    }
  }
  //  3) same limit: Richardson extrapolation of the deflection of each run from its three levels
  //     (observed order p from the level differences). The two limits must agree within their own
  //     error bars, taken as the size of each run's last Richardson correction.
  auto richardson = [](const std::vector<double>& f, double& limit, double& order) {
    const double d1 = f[1] - f[0], d2 = f[2] - f[1];
    const double ratio = d1 / d2;  // 2^p for a converging sequence (same sign)
    order = ratio > 1 ? std::log2(ratio) : std::nan("");
    limit = ratio > 1 ? f[2] + d2 / (ratio - 1) : std::nan("");
  };
  double lim_f = 0, p_f = 0, lim_r = 0, p_r = 0;
  richardson(fixed_probe, lim_f, p_f);
  richardson(remeshed_probe, lim_r, p_r);
  table.note("fixed mesh: observed order of the deflection", p_f);
  table.note("remeshed: observed order of the deflection", p_r);
  table.note("fixed mesh: extrapolated mid-span deflection (mm)", lim_f);
  table.note("remeshed: extrapolated mid-span deflection (mm)", lim_r);
  const double bar = std::abs(lim_f - fixed_probe.back()) + std::abs(lim_r - remeshed_probe.back());
  EXPECT_TRUE(std::isfinite(lim_f) && std::isfinite(lim_r)) << "a deflection sequence did not converge";
  EXPECT_TRUE(table.check_abs("extrapolated deflection: remeshed vs fixed (mm)", lim_r, lim_f, bar));
  table.note("run time (s)",
             std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
}
