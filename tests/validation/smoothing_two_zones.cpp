// SPEC §4 smoothing test (monograph §2.4.2): a 5 x 10 mm rectangle made of two 5 x 5 mm squares,
// upper square (zone 1) 10 g/cm^3, lower square (zone 2) 2 g/cm^3, nothing moves, 1 s in 1000
// increments with remeshing and transfer every increment. Zone mass = integral of the transferred
// density over the zone = sum over the triangles whose centroid lies in the zone of
// (Gauss-point density x element volume).
//  - incremental smoothing (default, eqs. 2.31-2.43): the density increment is zero, so the
//    particles keep their values and each zone mass must stay constant (no spurious flux);
//  - total smoothing: the accumulated Gauss values are projected every increment, which is a
//    diffusion step; zone 1 loses mass to zone 2.
// The SPEC asks for a point set whose Delaunay triangulation is ambiguous, so that the
// connectivity really changes between increments. A square lattice is ambiguous (every cell is
// cocircular), but CGAL is deterministic: the same points give the same diagonals every time.
// We therefore move every particle, before each increment, to x0 + a random offset of at most
// 1e-12 x spacing in each direction. That picks each cell's diagonal at random (CGAL's predicates
// are exact, so the tiny offset decides the cocircular test) while changing element areas only by
// O(1e-12) relative.
// Finding checked below: with total smoothing the total over both zones is conserved to round-off
// only while the connectivity stays the same; when it changes, re-interpolating onto the new
// triangles (new lumped volumes) changes the total by a small second-order amount.
#include "validation_support.hpp"

#include <algorithm>
#include <chrono>
#include <random>
#include <set>

namespace {

using pfem::Triangle;
using pfem::Vec2;
using pfem::validation::changed_triangles;
using pfem::validation::triangle_set;

constexpr double kSpacing = 0.25;     // mm: 21 x 41 particles, 1600 triangles
constexpr double kDt = 1e-3;          // s: 1000 increments in 1 s
constexpr int kIncrements = 1000;
constexpr double kPerturbation = 1e-12;  // max offset per component, fraction of the spacing
constexpr double kInterfaceY = 5.0;   // zone 1: y > 5, zone 2: y < 5
constexpr double kTonneToGram = 1e6;

nlohmann::json smoothing_case(const std::string& smoothing) {
  return {
      {"title", "SPEC 4 smoothing test, " + smoothing},
      {"analysis", {{"type", "plane_strain"}, {"thickness", 1.0}}},
      {"time", {{"scheme", "quasi_static"}, {"dt", kDt}, {"end_time", kDt * kIncrements}}},
      {"remeshing", {{"every", 1}, {"smoothing", smoothing}}},
      {"materials", {{"solid", {{"E", 1000.0}, {"nu", 0.3}, {"density", 1.0}}}}},
      {"bodies",
       {{{"name", "block"},
         {"material", "solid"},
         {"geometry", {{"rectangle", {0.0, 0.0, 5.0, 10.0}}, {"spacing", kSpacing}, {"fill", "regular"}}}}}},
      // Every particle is fixed: no motion at all.
      {"boundary_conditions", {{{"select", {{"body", "block"}}}, {"type", "fixed"}}}},
      // Zone 2 is applied last, so the particles on the interface y = 5 carry 2 g/cm^3.
      {"initial_conditions",
       {{{"select", {{"box", {0.0, 5.0, 5.0, 10.0}}}}, {"density", 10.0}},
        {{"select", {{"box", {0.0, 0.0, 5.0, 5.0}}}}, {"density", 2.0}}}},
      {"output", {{"vtu", false}, {"progress", false}}}};
}

double tri_area(const std::vector<Vec2>& x, const Triangle& t) {
  const Vec2 a = x[t[1]] - x[t[0]], b = x[t[2]] - x[t[0]];
  return 0.5 * std::abs(a.x() * b.y() - a.y() * b.x());
}

struct ZoneMass {
  double zone1 = 0, zone2 = 0;  // g
  double total() const { return zone1 + zone2; }
};

// Integral of the Gauss-point density over each zone (1 Gauss point per triangle, thickness 1).
ZoneMass zone_mass(const pfem::Simulation& sim) {
  const auto& x = sim.model().particles.x;
  const auto& tris = sim.triangles();
  const auto& g = sim.gauss_state();
  ZoneMass m;
  for (std::size_t e = 0; e < tris.size(); ++e) {
    const Triangle& t = tris[e];
    const double yc = (x[t[0]].y() + x[t[1]].y() + x[t[2]].y()) / 3.0;
    const double dm = g[e][pfem::kDensityOffset] * tri_area(x, t) * kTonneToGram;
    (yc > kInterfaceY ? m.zone1 : m.zone2) += dm;
  }
  return m;
}

// Integral of the lumped nodal density field on the current mesh, sum_i T_ii rho_i: what the
// lumped projection conserves within one mesh.
double nodal_integral(const pfem::Simulation& sim) {
  const auto& P = sim.model().particles;
  double sum = 0;
  for (const Triangle& t : sim.triangles()) {
    const double w = tri_area(P.x, t) / 3.0;
    for (int a = 0; a < 3; ++a) sum += w * P.state[t[a]][pfem::kDensityOffset];
  }
  return sum * kTonneToGram;
}

void perturb(pfem::Model& model, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto& P = model.particles;
  const double amp = kPerturbation * kSpacing;
  for (std::size_t i = 0; i < P.size(); ++i) P.x[i] = P.x0[i] + amp * Vec2(u(rng), u(rng));
}

struct RunHistory {
  std::vector<double> time;
  std::vector<ZoneMass> mass;
  std::vector<std::size_t> changed;      // per increment k >= 2: triangles new w.r.t. mesh k-1
  std::vector<std::size_t> n_triangles;
  double max_projection_error = 0;       // |sum_i T_ii rho_i - integral of the Gauss field| / ref
  double max_area_change = 0;            // max |total mesh area - 50| / 50
  std::vector<std::set<Triangle>> meshes_sample;  // first few meshes, to compare the two runs
};

RunHistory run(const std::string& smoothing, bool perturbed, int increments) {
  const pfem::CaseConfig cfg = pfem::validation::case_from_json(smoothing_case(smoothing));
  pfem::Model model = pfem::build_model(cfg);
  std::mt19937_64 rng(20240611);  // same seed in both runs: identical mesh sequences
  if (perturbed) perturb(model, rng);
  pfem::Simulation sim(cfg, std::move(model));
  RunHistory h;
  h.time.push_back(0.0);
  h.mass.push_back(zone_mass(sim));
  std::set<Triangle> previous;
  for (int k = 1; k <= increments; ++k) {
    if (perturbed && k > 1) perturb(sim.model(), rng);  // before the remesh of increment k
    const pfem::StepReport r = sim.advance(kDt);
    EXPECT_TRUE(r.converged) << r.message;
    if (!r.converged) break;
    // sim.triangles() is the mesh increment k was solved on; its Gauss state is the state
    // interpolated at the remesh of increment k (the transfer of increments 1..k-1).
    std::set<Triangle> now = triangle_set(sim.triangles());
    if (k > 1) h.changed.push_back(changed_triangles(previous, now));
    if (h.meshes_sample.size() < 5) h.meshes_sample.push_back(now);
    previous = std::move(now);
    h.n_triangles.push_back(sim.triangles().size());
    h.time.push_back(sim.time());
    h.mass.push_back(zone_mass(sim));
    // Right after the smoothing, on the same mesh: the lumped projection must have conserved the
    // integral (sum_i T_ii rho_i = sum_e w_e rho_e).
    const double gauss_integral = h.mass.back().total();
    h.max_projection_error = std::max(
        h.max_projection_error, std::abs(nodal_integral(sim) - gauss_integral) / gauss_integral);
    double area = 0;
    for (const Triangle& t : sim.triangles()) area += tri_area(sim.model().particles.x, t);
    h.max_area_change = std::max(h.max_area_change, std::abs(area - 50.0) / 50.0);
  }
  return h;
}

double max_rel_drift(const std::vector<ZoneMass>& m, double ZoneMass::*zone) {
  double d = 0;
  for (const ZoneMass& z : m) d = std::max(d, std::abs(z.*zone - m.front().*zone) / m.front().*zone);
  return d;
}
double max_rel_drift_total(const std::vector<ZoneMass>& m) {
  double d = 0;
  for (const ZoneMass& z : m) d = std::max(d, std::abs(z.total() - m.front().total()) / m.front().total());
  return d;
}

}  // namespace

TEST(Validation, SmoothingTwoZones) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  pfem::validation::ResultTable table;

  // 1) The unperturbed lattice, total smoothing: does CGAL alone change the connectivity between
  //    increments? (It is deterministic, so we expect not; this is why the perturbation is needed.)
  //    The mesh is still rebuilt and the state re-interpolated every increment, so the diffusion of
  //    total smoothing acts, but on a connectivity that never changes.
  const RunHistory plain = run("total", false, kIncrements);
  std::size_t plain_changed = 0;
  for (std::size_t c : plain.changed) plain_changed += c;
  table.note("unperturbed lattice: triangles changed over 999 remeshes", double(plain_changed));

  // 2) The two runs on the perturbed lattice.
  const RunHistory inc = run("incremental", true, kIncrements);
  const RunHistory tot = run("total", true, kIncrements);
  ASSERT_EQ(inc.mass.size(), std::size_t(kIncrements + 1));
  ASSERT_EQ(tot.mass.size(), std::size_t(kIncrements + 1));

  // Both runs see the same mesh sequence (the mesh depends on the positions only).
  bool same_meshes = inc.meshes_sample == tot.meshes_sample;
  EXPECT_TRUE(same_meshes) << "the two runs were not meshed identically";

  // Connectivity changes. Every one of the 800 lattice cells is cocircular, and the random offset
  // picks its diagonal with probability 1/2, so about half of the 1600 triangles should change at
  // every remesh; "most increments" is required with margin: >= 90 % of the 999 remeshes.
  std::size_t with_change = 0, sum_changed = 0, min_changed = SIZE_MAX;
  for (std::size_t c : inc.changed) {
    with_change += c > 0;
    sum_changed += c;
    min_changed = std::min(min_changed, c);
  }
  const double frac_changed = double(with_change) / double(inc.changed.size());
  table.note("triangles per mesh", double(inc.n_triangles.front()));
  table.note("mean triangles changed per remesh", double(sum_changed) / inc.changed.size());
  table.note("min triangles changed per remesh", double(min_changed));
  EXPECT_TRUE(table.check_abs("fraction of remeshes that changed the connectivity (>= 0.9)",
                              frac_changed, 1.0, 0.1));
  // The offset changes the total mesh area by O(1e-12) relative; this bounds what the perturbation
  // itself can contribute to any measured drift.
  table.note("max relative change of the mesh area (perturbation effect)", inc.max_area_change);

  // Incremental smoothing: each zone mass and the total constant. Tolerance 1e-10: with a zero
  // density increment the nodal values never change, and for a two-valued field whose interface
  // is a lattice line the zone integrals do not depend on which diagonal each cell takes; what is
  // left is the O(1e-12) area change from the perturbation plus round-off of ~1600-term sums.
  const double z1_inc = max_rel_drift(inc.mass, &ZoneMass::zone1);
  const double z2_inc = max_rel_drift(inc.mass, &ZoneMass::zone2);
  table.note("zone 1 mass at t=0 (g)", inc.mass.front().zone1);
  table.note("zone 2 mass at t=0 (g)", inc.mass.front().zone2);
  EXPECT_TRUE(table.check_abs("incremental: zone 1 max relative mass drift", z1_inc, 0.0, 1e-10));
  EXPECT_TRUE(table.check_abs("incremental: zone 2 max relative mass drift", z2_inc, 0.0, 1e-10));
  EXPECT_TRUE(table.check_abs("incremental: total max relative mass drift",
                              max_rel_drift_total(inc.mass), 0.0, 1e-10));

  // Total smoothing: spurious flux from zone 1 to zone 2.
  const double loss_pct = 100.0 * (tot.mass.front().zone1 - tot.mass.back().zone1) / tot.mass.front().zone1;
  const double gain_pct = 100.0 * (tot.mass.back().zone2 - tot.mass.front().zone2) / tot.mass.front().zone2;
  table.note("total: zone 1 mass lost after 1 s (%)", loss_pct);
  table.note("total: zone 2 mass gained after 1 s (%)", gain_pct);
  table.note("total: zone 1 mass at 1 s (g)", tot.mass.back().zone1);
  table.note("total: zone 2 mass at 1 s (g)", tot.mass.back().zone2);
  // Clearly non-zero: 1e-3 % is seven orders of magnitude above the incremental drift bound.
  EXPECT_GT(loss_pct, 1e-3) << "total smoothing should show the spurious flux";

  // Within one mesh the lumped projection conserves the integral exactly (sum_i T_ii rho_i equals
  // sum_e w_e rho_e by construction): round-off, 1e-12.
  EXPECT_TRUE(table.check_abs("incremental: projection integral error (same mesh)",
                              inc.max_projection_error, 0.0, 1e-12));
  EXPECT_TRUE(table.check_abs("total: projection integral error (same mesh)",
                              tot.max_projection_error, 0.0, 1e-12));
  // Across meshes: the new Gauss values are nodal means, so the new integral is sum_i T'_ii rho_i
  // with the lumped volumes T' of the NEW connectivity. Flipping a cell's diagonal moves s^2/6 of
  // lumped volume between the ends of its two diagonals, which changes the integral by
  // s^2/6 (rho_2 + rho_4 - rho_1 - rho_3), a mixed second difference of the nodal field. It vanishes
  // for the initial two-valued field (interface on a lattice line) but not once total smoothing has
  // made the field vary in x and y: with total smoothing the total over both zones is conserved
  // exactly only while the connectivity stays the same.
  //  (a) fixed connectivity (unperturbed lattice): total constant to round-off, 1e-10 as above;
  const double plain_total_drift = max_rel_drift_total(plain.mass);
  const double plain_loss_pct =
      100.0 * (plain.mass.front().zone1 - plain.mass.back().zone1) / plain.mass.front().zone1;
  table.note("total, fixed connectivity: zone 1 mass lost after 1 s (%)", plain_loss_pct);
  EXPECT_GT(plain_loss_pct, 1e-3) << "total smoothing diffuses even on a fixed connectivity";
  EXPECT_TRUE(table.check_abs("total, fixed connectivity: total max relative mass drift",
                              plain_total_drift, 0.0, 1e-10));
  EXPECT_TRUE(table.check_abs("total, fixed connectivity: projection integral error",
                              plain.max_projection_error, 0.0, 1e-12));
  //  (b) changing connectivity: the total is not conserved to round-off (second-order transfer
  //      error above). Reported against the 1e-10 bound, not asserted there. What the SPEC's
  //      comparison needs is that the mass leaving zone 1 reappears in zone 2, i.e. that the total
  //      is constant on the scale of the spurious flux: its largest excursion over the run must be
  //      below 1 % of the zone-1 loss after 1 s.
  const double total_drift_tot = max_rel_drift_total(tot.mass);
  table.note("total, changing connectivity: total max relative mass drift (vs 1e-10)",
             total_drift_tot);
  const double loss_1s = tot.mass.front().zone1 - tot.mass.back().zone1;
  double max_dtotal = 0, worst_ratio = 0;
  for (const ZoneMass& z : tot.mass) {
    const double dtotal = std::abs(z.total() - tot.mass.front().total());
    max_dtotal = std::max(max_dtotal, dtotal);
    const double lost = tot.mass.front().zone1 - z.zone1;
    if (lost > 0) worst_ratio = std::max(worst_ratio, dtotal / lost);
  }
  // At the first transfers the loss is itself tiny, so this instantaneous ratio is large there;
  // reported only, to show where the non-conservation is relatively largest.
  table.note("total, changing connectivity: max over t of |change of total(t)| / zone-1 loss(t)",
             worst_ratio);
  EXPECT_TRUE(table.check_abs(
      "total, changing connectivity: max |change of total| / zone-1 loss at 1 s", max_dtotal / loss_1s,
      0.0, 0.01));

  // Curves.
  {
    std::ofstream csv(pfem::validation::output_dir() / "zone_mass.csv");
    // Masses in g; the last two columns are the total-smoothing run on the unperturbed lattice
    // (connectivity never changes).
    csv << "time,zone1_incremental,zone2_incremental,zone1_total,zone2_total,"
           "zone1_total_fixed_connectivity,zone2_total_fixed_connectivity\n";
    for (std::size_t k = 0; k < inc.mass.size(); ++k)
      csv << fmt::format("{:.6g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g}\n", inc.time[k],
                         inc.mass[k].zone1, inc.mass[k].zone2, tot.mass[k].zone1, tot.mass[k].zone2,
                         plain.mass[k].zone1, plain.mass[k].zone2);
    std::ofstream con(pfem::validation::output_dir() / "connectivity_changes.csv");
    con << "increment,triangles,changed_vs_previous_mesh\n";
    for (std::size_t k = 0; k < inc.changed.size(); ++k)
      con << fmt::format("{},{},{}\n", k + 2, inc.n_triangles[k + 1], inc.changed[k]);
  }
  table.note("run time (s)", std::chrono::duration<double>(Clock::now() - t0).count());
}
