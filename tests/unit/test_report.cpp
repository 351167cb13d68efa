// `pfem report` (analysis/report.hpp): VTU/PVD read-back, the `report` section, and reports of a
// small finished run, of a run with region columns, and of a sweep folder.
#include "pfem/analysis/report.hpp"
#include "pfem/driver/run_driver.hpp"
#include "pfem/io/case.hpp"
#include "pfem/io/vtk_writer.hpp"

#include <gtest/gtest.h>

#include "test_support.hpp"
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace pfem;

namespace {

fs::path scratch_dir() { return pfem::test::scratch_dir("report"); }

[[maybe_unused]] ::testing::Environment* const kCleanup = pfem::test::remove_scratch_at_exit("report");

using pfem::test::input_error;

bool has_png_signature(const fs::path& p) {
  std::ifstream is(p, std::ios::binary);
  char sig[8] = {};
  return is.read(sig, 8) && std::memcmp(sig, "\x89PNG\r\n\x1a\n", 8) == 0;
}

std::string slurp(const fs::path& p) {
  std::ifstream is(p, std::ios::binary);
  std::stringstream ss;
  ss << is.rdbuf();
  return ss.str();
}

void write_text(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream os(p, std::ios::binary);
  os << text;
}

bool contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

// A block pressed by a punch onto a floor: 4 increments, a frame each, small enough for < 1 s.
json punch_case() {
  return json::parse(R"({
    "title": "report test: punch on a block",
    "time": {"dt": 0.25, "end_time": 1.0},
    "materials": {"soft": {"E": 1000, "nu": 0.3, "density": 7.85}},
    "bodies": [{"name": "block", "material": "soft",
                "geometry": {"rectangle": [0, 0, 10, 5], "spacing": 1}}],
    "boundary_conditions": [{"select": {"nearest": [5, 0]}, "type": "fixed", "components": ["x"]}],
    "tools": [{"name": "punch", "outline": [[1, 5.5], [9, 5.5], [9, 8], [1, 8]], "spacing": 0.5,
               "motion": {"type": "displacement", "table": [[0, 0, 0], [1, 0, -1]]}},
              {"name": "floor", "closed": false, "outline": [[12, 0], [-2, 0]], "spacing": 1}],
    "contact": {"pairs": [{"bodies": ["block", "punch"]}, {"bodies": ["block", "floor"]}]},
    "output": {"progress": false, "probes": [
      {"name": "top_uy", "quantity": "uy", "select": {"nearest": [5, 5]}}]},
    "report": {
      "snapshots": {"times": [0.5, 1.0], "fields": ["von_mises", "layer", "velocity"]},
      "curves": [{"name": "punch_force", "title": "punch force", "y": ["punch_fy", "zone9_IT"],
                  "ylabel": "force [N]"}],
      "tables": [{"title": "checks", "rows": [
        {"label": "increments", "column": "increments", "reference": 4},
        {"label": "zone 1 IT", "column": "zone1_IT", "reference": 0.5}]}]
    }
  })");
}

fs::path finished_run(const std::string& name, const json& j) {
  const fs::path dir = scratch_dir() / name;
  const CaseConfig c = parse_case(j);
  RunOptions o;
  o.out_dir = dir.string();
  o.progress = false;
  o.quiet = true;
  const RunResult r = run_simulation(c, o);
  EXPECT_TRUE(r.completed) << r.message;
  return dir;
}

}  // namespace

// ---------------------------------------------------------------- reading back

TEST(ReportVtu, ReadsBackWhatTheWriterWrites) {
  const std::vector<Vec2> pts = {{0, 0}, {1, 0}, {0, 1}, {1.5, 2.25}};
  const std::vector<Triangle> tris = {{0, 1, 2}};
  VtuSnapshot s;
  s.points = &pts;
  s.triangles = &tris;
  s.vertex_cells = {3};
  s.time = 0.375;
  s.point_fields.push_back({"density", 1, {1.5, 2.5, 3.5, -4}});
  s.point_fields.push_back({"velocity", 2, {3, 4, 0, 0, 1, 0, 0, -2}});
  std::vector<double> stress(9 * 4);
  for (std::size_t i = 0; i < stress.size(); ++i) stress[i] = 0.5 * i;
  s.point_fields.push_back({"stress", 9, stress});
  s.cell_fields.push_back({"cell_body", 1, {0, 0}});
  const fs::path p = scratch_dir() / "frame.vtu";
  write_vtu(p.string(), s);
  const VtuFrame f = read_vtu(p.string());
  EXPECT_EQ(f.time, 0.375);
  ASSERT_EQ(f.points.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(f.points[i], pts[i]);
  ASSERT_EQ(f.triangles.size(), 1u);
  EXPECT_EQ(f.triangles[0], tris[0]);
  EXPECT_EQ(f.vertex_cells, std::vector<int32_t>{3});
  EXPECT_EQ(f.point_fields.at("density").values, (std::vector<double>{1.5, 2.5, 3.5, -4}));
  EXPECT_EQ(f.point_fields.at("velocity").n_components, 3);  // 2D vectors are padded with z = 0
  EXPECT_EQ(f.point_fields.at("stress").values, stress);
  std::vector<double> speed;
  ASSERT_TRUE(f.scalar("velocity", speed));
  EXPECT_EQ(speed, (std::vector<double>{5, 0, 1, 2}));  // |(3,4)| = 5
  EXPECT_FALSE(f.scalar("stress", speed));               // a tensor is not a scalar
  EXPECT_FALSE(f.scalar("layer", speed));

  PvdCollection pvd((scratch_dir() / "x.pvd").string());
  pvd.add(0, "vtu/a&b.vtu");
  pvd.add(0.5, "vtu/c.vtu");
  const auto entries = read_pvd((scratch_dir() / "x.pvd").string());
  ASSERT_EQ(entries.size(), 2u);
  EXPECT_EQ(entries[0].file, "vtu/a&b.vtu");  // XML entity decoded
  EXPECT_EQ(entries[1].time, 0.5);

  write_text(scratch_dir() / "junk.vtu", "<html></html>");
  EXPECT_NE(input_error([&] { read_vtu((scratch_dir() / "junk.vtu").string()); }).find("not a VTK XML"),
            std::string::npos);
}

// ---------------------------------------------------------------- the report section

TEST(ReportSpec, DefaultsAndErrors) {
  const ReportSpec d = parse_report_spec(json());
  EXPECT_TRUE(d.default_curves);
  EXPECT_TRUE(d.snapshots_enabled);
  EXPECT_FALSE(d.snapshots.times.has_value());
  const ReportSpec s = parse_report_spec(json::parse(R"({
      "snapshots": {"times": [0.25, 0.5, 0.75, 1.0], "fields": ["density", "layer"],
                    "ranges": {"density": [1.2, 1.8]}},
      "sweep_plots": [{"y": "IT_total", "bands": [{"x": 3, "max": 0.15}, {"x": 10, "min": 0.35, "max": 0.7}]}],
      "tables": [{"title": "zone densities", "rows": [{"label": "zone 1", "column": "zone1_mean_density", "reference": 6.83}]}]})"));
  EXPECT_EQ(*s.snapshots.times, (std::vector<double>{0.25, 0.5, 0.75, 1.0}));
  EXPECT_EQ(s.snapshots.fields, (std::vector<std::string>{"density", "layer"}));
  EXPECT_EQ(s.snapshots.ranges.at("density")[1], 1.8);
  ASSERT_EQ(s.sweep_plots.size(), 1u);
  EXPECT_FALSE(s.sweep_plots[0].bands[0].min.has_value());
  EXPECT_EQ(*s.sweep_plots[0].bands[1].min, 0.35);
  EXPECT_EQ(s.tables[0].rows[0].reference, 6.83);

  auto err = [](const char* text) { return input_error([&] { parse_report_spec(json::parse(text)); }); };
  EXPECT_EQ(err(R"({"curvs": []})"), "report: unknown key 'curvs' (did you mean 'curves'?)");
  EXPECT_EQ(err(R"({"snapshots": {"times": [0.5, "1"]}})"),
            "report.snapshots.times[1]: expected a number, got string");
  EXPECT_EQ(err(R"({"snapshots": {"times": [-1]}})"), "report.snapshots.times[0]: must be >= 0, got -1");
  EXPECT_EQ(err(R"({"sweep_plots": [{"y": "a", "bands": [{"x": 1}]}]})"),
            "report.sweep_plots[0].bands[0]: a band needs \"min\", \"max\" or both");
  EXPECT_EQ(err(R"({"curves": [{"y": ["a", "b"], "labels": ["A"]}]})"),
            "report.curves[0].labels: 1 label(s) for 2 column(s) in y");
  EXPECT_EQ(err(R"({"tables": [{"rows": [{"label": "x"}]}]})"),
            "report.tables[0].rows[0].column: required value is missing");
}

// The case parser keeps the section as given and echoes it into the resolved case.
TEST(ReportSpec, KeptByTheCaseParser) {
  const CaseConfig c = parse_case(punch_case());
  EXPECT_EQ(report_section(c), punch_case()["report"]);
  EXPECT_EQ(resolved_case(c)["report"], punch_case()["report"]);
  EXPECT_NO_THROW(parse_report_spec(report_section(c)));
}

// ---------------------------------------------------------------- reports

TEST(Report, FinishedRunFolder) {
  const fs::path dir = finished_run("punch", punch_case());
  const ReportResult r = write_report(dir.string());
  EXPECT_FALSE(r.sweep);
  const fs::path out = dir / "report";
  ASSERT_TRUE(fs::exists(out / "report.md"));
  const std::string md = slurp(out / "report.md");
  // Default curves for this case, the requested one, and the snapshots of two frames (0.5, 1 s).
  for (const char* p : {"energies.png", "reactions.png", "tool_forces.png", "tool_work.png", "contact.png",
                        "newton_iterations.png", "probes_uy.png", "punch_force.png",
                        "von_mises_step_000002.png", "von_mises_step_000004.png",
                        "velocity_step_000004.png"})
    EXPECT_TRUE(contains(r.pictures, p)) << p;
  EXPECT_GE(r.pictures.size(), 10u);
  for (const std::string& p : r.pictures) {
    EXPECT_TRUE(has_png_signature(out / p)) << p;
    EXPECT_NE(md.find("](" + p + ")"), std::string::npos) << p << " not linked in report.md";
  }
  EXPECT_NE(md.find("| status | **completed** |"), std::string::npos);
  EXPECT_NE(md.find("| increments | 4 |"), std::string::npos);
  EXPECT_NE(md.find("| increments | `increments` | 4 | 4 | +0 % |"), std::string::npos) << md;
  // What was asked for but is not there is listed, not fatal.
  ASSERT_EQ(r.missing.size(), 3u) << md;
  EXPECT_EQ(r.missing[0], "report.curves[0]: history.csv: no column 'zone9_IT'");
  EXPECT_NE(r.missing[1].find("snapshot field 'layer': not in the VTU frames"), std::string::npos);
  EXPECT_EQ(r.missing[2], "report.tables[0]: column 'zone1_IT' not in history.csv or summary.json");
  EXPECT_NE(md.find("## Missing"), std::string::npos);
  EXPECT_NE(md.find("- report.tables[0]: column 'zone1_IT' not in history.csv or summary.json"), std::string::npos);
  EXPECT_NE(md.find("| zone 1 IT | `zone1_IT` | missing | 0.5 | – |"), std::string::npos);

  // Not a run folder: an input error naming it.
  fs::create_directories(scratch_dir() / "empty");
  EXPECT_NE(input_error([] { write_report((scratch_dir() / "empty").string()); }).find("neither a run folder"),
            std::string::npos);
}

// Region columns `<region>_<quantity>` (as the process analyses will add them) are grouped by
// quantity without any configuration; a column with no partner gets a plot of its own.
TEST(Report, RegionColumnsAreGroupedBySuffix) {
  const fs::path dir = scratch_dir() / "regions";
  std::string csv = "increment,time,zone1_IT,zone2_IT,total_IT,die_fill_ratio,shoe_fill_ratio,chamber_mean_density\n";
  for (int k = 1; k <= 5; ++k)
    csv += std::to_string(k) + "," + std::to_string(0.2 * k) + ",1,0.9,0.95,0.5,0.4,1.58\n";
  write_text(dir / "history.csv", csv);
  write_text(dir / "summary.json", R"({"status": "completed", "increments": 5, "IT_total": 0.95})");
  write_text(dir / "case.resolved.json",
             R"({"report": {"snapshots": false, "tables": [{"rows": [{"column": "IT_total", "reference": 1.0}]}]}})");
  const ReportResult r = write_report(dir.string(), (scratch_dir() / "regions_report").string());
  EXPECT_TRUE(contains(r.pictures, "group_IT.png"));
  EXPECT_TRUE(contains(r.pictures, "group_fill_ratio.png"));
  EXPECT_TRUE(contains(r.pictures, "chamber_mean_density.png"));
  for (const auto& p : r.pictures) EXPECT_TRUE(has_png_signature(scratch_dir() / "regions_report" / p)) << p;
  // run.pvd/vtu are missing, but snapshots are off; the summary scalar fills the table.
  EXPECT_TRUE(r.missing.empty()) << r.missing.front();
  const std::string md = slurp(scratch_dir() / "regions_report" / "report.md");
  EXPECT_NE(md.find("| IT_total | `IT_total` | 0.95 | 1 | -5 % |"), std::string::npos) << md;
}

// A sweep folder: plots against the sweep variable with reference bands and the table of
// measured vs reference values (sweep.csv/sweep.json as io/sweep.cpp writes them).
TEST(Report, SweepFolder) {
  const fs::path dir = scratch_dir() / "sweep";
  write_text(dir / "sweep.csv",
             "case,Wp,status,exit_code,wall_s,IT_total,zone1_mean_density\n"
             "w_3,3,completed,0,1.0,0.05,1.30\n"
             "w_10,10,completed,0,1.0,0.80,1.46\n"
             "w_30,30,failed,3,1.0,,\n");
  json sj;
  sj["name"] = "w";
  sj["variable_order"] = {"Wp"};
  sj["report"] = json::parse(R"({
      "case_reports": false,
      "sweep_plots": [{"y": "IT_total", "label": "PFEM", "bands": [
          {"x": 3, "max": 0.15}, {"x": 10, "min": 0.35, "max": 0.70}, {"x": 30, "min": 0.9}]}],
      "tables": [{"title": "chamber density", "rows": [
          {"label": "Wp = 10", "column": "zone1_mean_density", "reference": 1.46, "x": 10},
          {"label": "Wp = 5", "column": "zone1_mean_density", "reference": 1.38, "x": 5}]}]})");
  write_text(dir / "sweep.json", sj.dump());
  const ReportResult r = write_report(dir.string());
  EXPECT_TRUE(r.sweep);
  ASSERT_TRUE(contains(r.pictures, "sweep_IT_total.png"));
  EXPECT_TRUE(has_png_signature(dir / "report" / "sweep_IT_total.png"));
  const std::string md = slurp(dir / "report" / "report.md");
  // 0.05 <= 0.15 inside; 0.80 > 0.70 outside; Wp = 30 failed (no value).
  EXPECT_NE(md.find("| 3 | 0.05 |  … 0.15 | yes |"), std::string::npos) << md;
  EXPECT_NE(md.find("| 10 | 0.8 | 0.35 … 0.7 | **no** |"), std::string::npos) << md;
  EXPECT_NE(md.find("| 30 | no value | 0.9 …  | – |"), std::string::npos) << md;
  EXPECT_NE(md.find("| Wp = 10 | w_10 | 1.46 | 1.46 | +0 % |"), std::string::npos) << md;
  ASSERT_EQ(r.missing.size(), 1u);
  EXPECT_EQ(r.missing[0], "report.tables[0]: no case with Wp = 5");
}
