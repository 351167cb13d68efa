// validation.die_filling — the coarse die-filling example (SPEC §7.1, monograph §4.2) fills the
// die: PENDING, it fails on the current engine (see pending/README.md).
//
// Issue 5 text: "mass exact; die full at the end, remainder in the shoe; fill ratio monotone in
// time." The case is examples/die_filling/die_filling_coarse_phi30.json (friction angle 30 deg,
// crowded particles merged; the file with the printed b1 = 2.2 keeps a steep heap and ends 0.76
// full), run exactly as a user runs it (run_simulation writing history.csv), so the test checks
// the example and the metrics together.
//
// Checks and tolerances:
//  - mass: particle masses are constant by construction (the summary's mass change); exact to
//    rounding, 1e-12 relative.
//  - die full: die_fill_ratio (mesh area inside the die / die area) >= 0.95 at the end. The
//    monograph shows the die completely full at 1 s. The mesh's free surface sits on the top
//    particle row, up to half a spacing (1.25 mm at h = 2.5) below the die top of 50 mm, so a
//    full die measures at least 1 - 1.25/50 = 0.975; 0.95 leaves the same again for voids at
//    the walls, which the monograph reports ("more voids near the die walls").
//  - remainder in the shoe: shoe_mass_fraction > 0.01 at the end (the monograph: the shoe keeps
//    a remainder because the powder dilates; one row of particles is ~5 % of the mass).
//  - fill monotone: die_fill_ratio never falls more than 0.01 below its running maximum.
//    Powder that has entered the die does not leave it; the mesh area fluctuates as the alpha
//    shape opens and closes triangles at the free surface, by about one boundary triangle
//    (h^2/2 = 3.1 mm^2 of 5000 mm^2 per mm, 6e-4) per event. 0.01 is many such events at once.
// Reported (not asserted): fill ratio and mass in die/shoe at 0.25, 0.5, 0.75 and 1 s of shoe
// travel, the die's mean density, the number of free particles.
#include "pfem/io/case.hpp"
#include "validation_support.hpp"


using namespace pfem;
using pfem::validation::ResultTable;

namespace {

double at_time(const std::vector<double>& t, const std::vector<double>& v, double when) {
  for (std::size_t i = 0; i < t.size(); ++i)
    if (t[i] >= when - 1e-12) return v[i];
  return v.empty() ? 0.0 : v.back();
}

}  // namespace

TEST(Validation, DieFilling) {
  const std::filesystem::path file = std::filesystem::path(PFEM_SOURCE_DIR) / "examples" /
                                     "die_filling" / "die_filling_coarse_phi30.json";
  const CaseConfig cfg = load_case_file(file.string());
  const std::filesystem::path out = pfem::validation::output_dir() / "run";
  std::filesystem::remove_all(out);
  RunOptions opt;
  opt.out_dir = out.string();
  opt.progress = false;
  opt.quiet = true;
  const RunResult r = run_simulation(cfg, opt);
  pfem::validation::print_run_summary("die_filling_coarse_phi30", 0, r, r.wall_time);
  ASSERT_TRUE(r.completed) << r.message;

  const auto h = pfem::validation::history_columns(out / "history.csv");
  const auto& t = h.at("time");
  const auto& fill = h.at("die_fill_ratio");
  const auto& die_mf = h.at("die_mass_fraction");
  const auto& shoe_mf = h.at("shoe_mass_fraction");
  ASSERT_FALSE(t.empty());

  ResultTable table;
  // The shoe starts moving at 0.05 s and crosses the die in 1 s (examples/die_filling/README.md).
  for (const double s : {0.25, 0.5, 0.75, 1.0}) {
    const double when = 0.06 + s;
    table.note(fmt::format("fill ratio of the die at {} s of travel", s), at_time(t, fill, when));
    table.note(fmt::format("mass in die / total at {} s", s), at_time(t, die_mf, when));
    table.note(fmt::format("mass in shoe / total at {} s", s), at_time(t, shoe_mf, when));
  }
  table.note("die mean density at the end [g/cm3]", h.at("die_mean_density").back());
  table.note("free particles at the end", h.at("free_particles").back());

  // Monotone: the fill ratio never falls more than 0.01 below the highest value it has had (a
  // slow decline, row by row below the tolerance, counts too). The drop between consecutive
  // rows is reported as well.
  double worst_drop = 0, worst_row_drop = 0, highest = 0;
  for (std::size_t i = 0; i < fill.size(); ++i) {
    if (i > 0) worst_row_drop = std::max(worst_row_drop, fill[i - 1] - fill[i]);
    highest = std::max(highest, fill[i]);
    worst_drop = std::max(worst_drop, highest - fill[i]);
  }
  table.note("largest drop of the fill ratio between consecutive rows", worst_row_drop);

  const double m0 = r.initial_mass, m1 = r.final_mass;
  EXPECT_TRUE(table.check_rel("particle mass, end / start", m1 / m0, 1.0, 1e-12));
  EXPECT_TRUE(table.check_abs("die full: fill ratio at the end (>= 0.95)", fill.back(), 1.0, 0.05));
  const double rem = shoe_mf.back();
  table.note("mass remaining in the shoe / total", rem);
  EXPECT_GT(rem, 0.01) << "no remainder in the shoe";
  EXPECT_TRUE(table.check_abs("largest drop of the fill ratio below its running maximum",
                              worst_drop, 0.0, 0.01));
}
