// Parameter sweeps (io/sweep.hpp): the expression evaluator, JSON-pointer edits, expansion of a
// sweep case, and end-to-end sweeps run through the pfem binary (PFEM_EXE) with --jobs 2.
#include "pfem/io/case.hpp"
#include "pfem/io/curve_plot.hpp"
#include "pfem/io/sweep.hpp"

#include <gtest/gtest.h>

#include "test_support.hpp"
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace pfem;

namespace {

fs::path scratch_dir() { return pfem::test::scratch_dir("sweep"); }

[[maybe_unused]] ::testing::Environment* const kCleanup = pfem::test::remove_scratch_at_exit("sweep");

using pfem::test::input_error;

double eval(const std::string& text, std::map<std::string, double> vars = {}) {
  return evaluate_expression(text, vars, "sweep.set./x");
}

// Runs a shell command; its exit code and its stdout + stderr.
int run_command(const std::string& cmd, std::string* output = nullptr) {
  std::string text;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return -1;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) text += buf;
  const int status = ::pclose(p);
  if (output) *output = text;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

void write_json(const fs::path& p, const json& j) {
  std::ofstream os(p);
  os << j.dump(2);
}

// A 20 x 10 mm steel block (spacing 2 mm), fixed at the base, with a top pressure ramped to
// `value` over 1 s in 2 increments; probes follow the two top corners.
json block_case() {
  return json::parse(R"({
    "title": "sweep test block",
    "time": {"dt": 0.5, "end_time": 1.0},
    "materials": {"steel": {"E": 210000, "nu": 0.3, "density": 7.85}},
    "bodies": [{"name": "block", "material": "steel",
                "geometry": {"rectangle": [0, 0, 20, 10], "spacing": 2}}],
    "boundary_conditions": [{"select": {"segment": [0, 0, 20, 0]}, "type": "fixed"}],
    "loads": [{"type": "pressure", "select": {"segment": [0, 10, 20, 10]}, "value": 10,
               "ramp": [[0, 0], [1, 1]]}],
    "output": {"progress": false, "probes": [
      {"name": "left_x", "quantity": "x", "select": {"nearest": [0, 10]}},
      {"name": "right_x", "quantity": "x", "select": {"nearest": [20, 10]}}]}
  })");
}

}  // namespace

// ---------------------------------------------------------------- expressions

TEST(SweepExpression, ValuesAndPrecedence) {
  EXPECT_DOUBLE_EQ(eval("25 - Wp/2", {{"Wp", 10}}), 20);
  EXPECT_DOUBLE_EQ(eval("2 + 3 * 4"), 14);      // * before +
  EXPECT_DOUBLE_EQ(eval("(2 + 3) * 4"), 20);
  EXPECT_DOUBLE_EQ(eval("2 - 3 - 4"), -5);      // left to right
  EXPECT_DOUBLE_EQ(eval("8 / 4 / 2"), 1);
  EXPECT_DOUBLE_EQ(eval("-2 * -3"), 6);         // unary minus binds tighter than *
  EXPECT_DOUBLE_EQ(eval("-(Wp + 1)", {{"Wp", 2}}), -3);
  EXPECT_DOUBLE_EQ(eval("+4 - -1"), 5);
  EXPECT_DOUBLE_EQ(eval("1e3 + .5 + 2.5E-1"), 1000.75);
  EXPECT_DOUBLE_EQ(eval("H*W_p", {{"H", 3}, {"W_p", 7}}), 21);
  EXPECT_DOUBLE_EQ(eval("  ( ( 7 ) )  "), 7);
}

TEST(SweepExpression, ErrorsNameThePathAndPosition) {
  EXPECT_EQ(input_error([] { eval("2 + * 3"); }),
            "sweep.set./x: at position 5 of '2 + * 3': unexpected '*'");
  EXPECT_EQ(input_error([] { eval("Wq + 1", {{"Wp", 1}}); }),
            "sweep.set./x: at position 1 of 'Wq + 1': unknown variable 'Wq' (variables: Wp) "
            "(did you mean 'Wp'?)");
  EXPECT_EQ(input_error([] { eval("(1 + 2"); }),
            "sweep.set./x: at position 7 of '(1 + 2': expected ')' to close the '(' at position 1");
  EXPECT_EQ(input_error([] { eval("1/(Wp - 10)", {{"Wp", 10}}); }),
            "sweep.set./x: at position 2 of '1/(Wp - 10)': division by zero");
  EXPECT_EQ(input_error([] { eval("2 3"); }),
            "sweep.set./x: at position 3 of '2 3': unexpected '3' (an operator is missing?)");
  EXPECT_EQ(input_error([] { eval(""); }), "sweep.set./x: at position 1 of '': empty expression");
  EXPECT_EQ(input_error([] { eval("1e+"); }),
            "sweep.set./x: at position 2 of '1e+': exponent without digits");
  EXPECT_EQ(input_error([] { eval("2 ^ 3"); }),
            "sweep.set./x: at position 3 of '2 ^ 3': unexpected '^' (an operator is missing?)");
  EXPECT_NE(input_error([] { eval("1e308 * 10"); }).find("not finite"), std::string::npos);
}

// ---------------------------------------------------------------- JSON pointers

TEST(SweepPointer, SetsValuesInACase) {
  json c = block_case();
  set_json_pointer(c, "/bodies/0/geometry/rectangle/2", 30, "p");
  set_json_pointer(c, "/time/dt", 0.25, "p");
  set_json_pointer(c, "/newton/max_iterations", 7, "p");  // adds the missing "newton" object
  EXPECT_EQ(c["bodies"][0]["geometry"]["rectangle"], json({0, 0, 30, 10}));
  EXPECT_EQ(c["time"]["dt"], 0.25);
  EXPECT_EQ(c["newton"]["max_iterations"], 7);
  const CaseConfig parsed = parse_case(c);  // still a valid case
  EXPECT_EQ(parsed.newton.max_iterations, 7);
  EXPECT_DOUBLE_EQ(parsed.time.dt, 0.25);
  // RFC 6901 escapes: ~1 is '/', ~0 is '~'.
  json d = {{"a/b", {{"m~n", 1}}}};
  set_json_pointer(d, "/a~1b/m~0n", 2, "p");
  EXPECT_EQ(d["a/b"]["m~n"], 2);
}

TEST(SweepPointer, BadPointersNameThePath) {
  json c = block_case();
  const std::string p = "sweep.set./bodies/3/geometry";
  EXPECT_EQ(input_error([&] { set_json_pointer(c, "/bodies/3/geometry", 1, p); }),
            p + ": index 3 is out of range: '/bodies' has 1 element(s)");
  EXPECT_EQ(input_error([&] { set_json_pointer(c, "/bodies/first/name", 1, "q"); }),
            "q: 'first' is not an array index ('/bodies' is an array of 1)");
  EXPECT_EQ(input_error([&] { set_json_pointer(c, "/bodies/01/name", 1, "q"); }),
            "q: '01' is not an array index ('/bodies' is an array of 1)");
  EXPECT_EQ(input_error([&] { set_json_pointer(c, "/title/x", 1, "q"); }),
            "q: cannot look up 'x' inside '/title': it is a string, not an object or an array");
  EXPECT_EQ(input_error([&] { set_json_pointer(c, "time/dt", 1, "q"); }),
            "q: a JSON pointer starts with '/', e.g. /time/dt, got 'time/dt'");
  EXPECT_NE(input_error([&] { set_json_pointer(c, "", 1, "q"); }).find("empty pointer"),
            std::string::npos);
  EXPECT_NE(input_error([&] { set_json_pointer(c, "/a~2", 1, "q"); }).find("'~' must be"),
            std::string::npos);
  // A misspelt key is added by the pointer and then rejected by the case parser.
  set_json_pointer(c, "/time/dtt", 0.1, "q");
  EXPECT_EQ(input_error([&] { parse_case(c); }), "time: unknown key 'dtt' (did you mean 'dt'?)");
}

// ---------------------------------------------------------------- expansion

TEST(SweepExpand, OneCasePerValue) {
  json c = block_case();
  c["sweep"] = json::parse(R"({"name": "punch_width", "variable": "Wp",
      "values": [3, 5, 10, 20, 30],
      "set": {"/bodies/0/geometry/rectangle/2": "Wp", "/time/end_time": "25 - Wp/2",
              "/loads/0/ramp/1": [1, "Wp / 10"]}})");
  const auto cases = expand_sweep(c, "");
  ASSERT_EQ(cases.size(), 5u);
  const double widths[] = {3, 5, 10, 20, 30};
  for (std::size_t k = 0; k < 5; ++k) {
    const double w = widths[k];
    EXPECT_EQ(cases[k].label, "punch_width_" + std::to_string(int(w)));
    ASSERT_EQ(cases[k].values.size(), 1u);
    EXPECT_EQ(cases[k].values[0].first, "Wp");
    EXPECT_EQ(cases[k].values[0].second, w);
    EXPECT_FALSE(cases[k].case_json.contains("sweep"));
    EXPECT_EQ(cases[k].case_json["bodies"][0]["geometry"]["rectangle"][2], w);
    EXPECT_DOUBLE_EQ(cases[k].case_json["time"]["end_time"].get<double>(), 25 - w / 2);
    EXPECT_DOUBLE_EQ(cases[k].case_json["loads"][0]["ramp"][1][1].get<double>(), w / 10);
    const CaseConfig parsed = parse_case(cases[k].case_json);
    EXPECT_DOUBLE_EQ(parsed.time.end_time, 25 - w / 2);
    EXPECT_DOUBLE_EQ(parsed.bodies[0].geometry.outline[1].x(), w);  // rectangle corner x1
  }
  EXPECT_EQ(cases[0].describe(), "punch_width_3 (Wp = 3)");
  // Nothing else changed: the unswept case is the base with the values put back.
  json back = cases[2].case_json;
  back["bodies"][0]["geometry"]["rectangle"][2] = 20;
  back["time"]["end_time"] = 1.0;
  back["loads"][0]["ramp"][1] = {1, 1};
  json base = block_case();
  EXPECT_EQ(back, base);
}

// `pfem run --only LABEL`: a subset of the cases, in sweep order; an unknown label is an input
// error that lists the sweep's labels.
TEST(SweepExpand, OnlySelectsCasesByLabel) {
  json c = block_case();
  c["sweep"] = json::parse(R"({"name": "punch_width", "variable": "Wp", "values": [3, 5, 10],
      "set": {"/bodies/0/geometry/rectangle/2": "Wp"}})");
  const auto cases = expand_sweep(c, "");
  EXPECT_EQ(select_sweep_cases(cases, {}).size(), 3u);
  const auto two = select_sweep_cases(cases, {"punch_width_10", "punch_width_3"});
  ASSERT_EQ(two.size(), 2u);
  EXPECT_EQ(two[0].label, "punch_width_3");
  EXPECT_EQ(two[1].label, "punch_width_10");
  EXPECT_EQ(two[1].case_json["bodies"][0]["geometry"]["rectangle"][2], 10);
  try {
    select_sweep_cases(cases, {"punch_width_20"});
    FAIL() << "an unknown label was accepted";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("--only: 'punch_width_20'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("punch_width_3, punch_width_5, punch_width_10"), std::string::npos) << msg;
  }
}

TEST(SweepExpand, ZippedVariables) {
  json c = block_case();
  c["sweep"] = json::parse(R"({"name": "size", "variables": {"W": [10, 20], "H": [5, 8]},
      "set": {"/bodies/0/geometry/rectangle": [0, 0, "W", "H"]}})");
  const auto cases = expand_sweep(c, "");
  ASSERT_EQ(cases.size(), 2u);
  // Variables in name order (JSON objects are unordered): H, then W.
  EXPECT_EQ(cases[0].label, "size_H5_W10");
  EXPECT_EQ(cases[1].label, "size_H8_W20");
  EXPECT_EQ(cases[1].case_json["bodies"][0]["geometry"]["rectangle"], json({0, 0, 20, 8}));
  EXPECT_EQ(cases[1].describe(), "size_H8_W20 (H = 8, W = 20)");
}

TEST(SweepExpand, BadSweepSections) {
  auto err = [](const char* sweep) {
    json c = block_case();
    c["sweep"] = json::parse(sweep);
    return input_error([&] { expand_sweep(c, ""); });
  };
  EXPECT_EQ(err(R"({"variable": "P", "valuse": [1], "set": {"/time/dt": "P"}})"),
            "sweep.values: required value is missing (is 'valuse' a misspelling?)");
  EXPECT_EQ(err(R"({"variable": "P", "values": [1], "set": {"/time/dt": "P"}, "nmae": "x"})"),
            "sweep: unknown key 'nmae' (did you mean 'name'?)");
  EXPECT_EQ(err(R"({"variables": {"W": [1, 2], "H": [1]}, "set": {"/time/dt": "W"}})"),
            "sweep.variables.W: has 2 values but 'H' has 1; zipped variables need equal lengths");
  EXPECT_EQ(err(R"({"variable": "P", "values": [1, 2, 1], "set": {"/time/dt": "P"}})"),
            "sweep.values: case 2 repeats the values of case 0");
  EXPECT_EQ(err(R"({"variable": "P", "values": [1, "2"], "set": {"/time/dt": "P"}})"),
            "sweep.values[1]: expected a number, got string");
  EXPECT_EQ(err(R"({"variable": "2P", "values": [1], "set": {"/time/dt": "P"}})"),
            "sweep.variable: a variable name is letters, digits and '_', not starting with a "
            "digit, got '2P'");
  EXPECT_EQ(err(R"({"variable": "P", "values": [1], "set": {"/time/dt": true}})"),
            "sweep.set./time/dt: expected a number, an expression string (e.g. \"25 - Wp/2\") or "
            "an array of those, got boolean");
  EXPECT_EQ(err(R"({"variable": "P", "values": [2], "set": {"/bodies/4/name": "P"}})"),
            "sweep.set./bodies/4/name: index 4 is out of range: '/bodies' has 1 element(s) "
            "(in case P_2: P = 2)");
  EXPECT_EQ(err(R"({"variable": "P", "values": [1, 0], "set": {"/time/dt": "1/P"}})"),
            "sweep.set./time/dt: at position 2 of '1/P': division by zero (in case P_0: P = 0)");
}

// ---------------------------------------------------------------- end to end (pfem binary)

// Three pressures, two at a time. Equilibrium of the block: the base reaction balances the
// resultant of the pressure on the top edge, P x (edge length) x thickness (the vertical part of
// a normal pressure integrates to P dx along the edge). The edge stretches sideways by O(nu P/E)
// ~ 1e-5 during the run, so P L0 <= bc0_fy <= P L_end (L0 = 20 mm, L_end from the corner
// probes) whichever configuration the load is applied on, and bc0_fy / P - L0 is O(P/E) L0:
// linear in P (doubling P doubles it, to O(P/E) ~ 1e-4 relative, checked to 1 %).
TEST(SweepRun, ThreeCasesTwoJobs) {
  const fs::path dir = scratch_dir() / "pressure";
  json c = block_case();
  c["sweep"] = {{"name", "pressure"}, {"variable", "P"}, {"values", {5, 10, 20}},
                {"set", {{"/loads/0/value", "P"}}}};
  write_json(scratch_dir() / "pressure.json", c);
  std::string out;
  const int code = run_command(std::string(PFEM_EXE) + " run " + (scratch_dir() / "pressure.json").string() +
                                   " --out " + dir.string() + " --jobs 2",
                               &out);
  ASSERT_EQ(code, 0) << out;
  EXPECT_NE(out.find("2 job(s) at a time x 1 thread(s)"), std::string::npos) << out;
  EXPECT_NE(out.find("pressure_20 (P = 20) completed"), std::string::npos) << out;
  for (const char* label : {"pressure_5", "pressure_10", "pressure_20"}) {
    for (const char* f : {"case.json", "case.resolved.json", "history.csv", "summary.json", "run.log", "run.pvd"})
      EXPECT_TRUE(fs::exists(dir / label / f)) << label << "/" << f;
  }
  EXPECT_TRUE(fs::exists(dir / "sweep.md"));
  EXPECT_TRUE(fs::exists(dir / "sweep.json"));
  // The expanded case file runs as it is and carries the value.
  std::ifstream is(dir / "pressure_10" / "case.json");
  const json expanded = json::parse(is);
  EXPECT_EQ(expanded["loads"][0]["value"], 10.0);
  EXPECT_FALSE(expanded.contains("sweep"));

  const CsvTable t = read_csv_table((dir / "sweep.csv").string());
  ASSERT_EQ(t.rows.size(), 3u);
  const double P[] = {5, 10, 20};
  double per_mpa[3];
  for (std::size_t k = 0; k < 3; ++k) {
    auto at = [&](const char* col) { return t.rows[k][t.column_index(col)]; };
    auto num = [&](const char* col) { return std::stod(at(col)); };
    EXPECT_EQ(num("P"), P[k]);
    EXPECT_EQ(at("status"), "completed");
    EXPECT_EQ(at("exit_code"), "0");
    EXPECT_EQ(num("time"), 1.0);      // last history row
    EXPECT_EQ(num("increments"), 2);  // summary.json scalar
    EXPECT_EQ(at("summary_status"), "completed");
    const double top = num("right_x") - num("left_x");
    EXPECT_GT(top, 20.0);  // Poisson: the loaded edge gets longer
    EXPECT_GE(num("bc0_fy"), P[k] * 20.0) << "P = " << P[k];
    EXPECT_LE(num("bc0_fy"), P[k] * top) << "P = " << P[k];
    per_mpa[k] = num("bc0_fy") / P[k];
    EXPECT_NEAR(per_mpa[k], 20.0, 20.0 * 1e-4);  // N per MPa: the 20 mm x 1 mm edge
  }
  // The reaction is linear in P up to the stretch of the edge, which is itself linear in P.
  const double dev[] = {per_mpa[0] - 20, per_mpa[1] - 20, per_mpa[2] - 20};
  EXPECT_GT(dev[0], 0);
  EXPECT_NEAR(dev[1] / dev[0], 2.0, 0.02);
  EXPECT_NEAR(dev[2] / dev[1], 2.0, 0.02);
}

// One case fails numerically (Newton allowed a single iteration, no cut-back left): exit 3, the
// other case completes and both rows are in the table.
TEST(SweepRun, AFailureDoesNotStopTheOthers) {
  const fs::path dir = scratch_dir() / "iters";
  json c = block_case();
  c["time"]["max_cutbacks"] = 1;
  c["sweep"] = json::parse(R"({"name": "iters", "variable": "N", "values": [1, 25],
                               "set": {"/newton/max_iterations": "N"}})");
  write_json(scratch_dir() / "iters.json", c);
  std::string out;
  const int code = run_command(std::string(PFEM_EXE) + " run " + (scratch_dir() / "iters.json").string() +
                                   " --out " + dir.string() + " --jobs 2",
                               &out);
  EXPECT_EQ(code, 3) << out;
  const CsvTable t = read_csv_table((dir / "sweep.csv").string());
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[0][t.column_index("status")], "failed");
  EXPECT_EQ(t.rows[0][t.column_index("exit_code")], "3");
  EXPECT_NE(t.rows[0][t.column_index("message")].find("Newton did not converge"), std::string::npos);
  EXPECT_EQ(t.rows[1][t.column_index("status")], "completed");
  EXPECT_EQ(t.rows[1][t.column_index("time")], "1");
}

// A bad expanded case stops the sweep before anything runs (exit 2, no output folder); `check`
// checks every case.
TEST(SweepRun, InvalidCaseRunsNothingAndCheckChecksAll) {
  const fs::path dir = scratch_dir() / "bad";
  json c = block_case();
  c["sweep"] = json::parse(R"({"name": "E", "variable": "E", "values": [210000, -1],
                               "set": {"/materials/steel/E": "E"}})");
  write_json(scratch_dir() / "bad.json", c);
  std::string out;
  EXPECT_EQ(run_command(std::string(PFEM_EXE) + " run " + (scratch_dir() / "bad.json").string() +
                            " --out " + dir.string(),
                        &out),
            2);
  EXPECT_NE(out.find("error: sweep case E_-1 (E = -1): materials.steel.E: must be > 0, got -1"),
            std::string::npos)
      << out;
  EXPECT_FALSE(fs::exists(dir));
  EXPECT_EQ(run_command(std::string(PFEM_EXE) + " check " + (scratch_dir() / "bad.json").string(), &out), 2);

  c["sweep"]["values"] = {210000, 100000};
  write_json(scratch_dir() / "good.json", c);
  EXPECT_EQ(run_command(std::string(PFEM_EXE) + " check " + (scratch_dir() / "good.json").string(), &out), 0)
      << out;
  EXPECT_NE(out.find("sweep case 2 of 2: E_100000 (E = 100000)"), std::string::npos) << out;
  EXPECT_NE(out.find("check     : OK (2 sweep cases)"), std::string::npos) << out;
}
