// Shared helpers of the validation tests: build a case from inline JSON, write measured numbers
// next to their references (build/validation/<case>/results.csv), and print them.
#pragma once
#include "pfem/driver/run_driver.hpp"
#include "pfem/driver/step_controller.hpp"
#include "pfem/io/curve_plot.hpp"
#include "pfem/io/case.hpp"
#include "pfem/solver/simulation.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace pfem::validation {

inline std::filesystem::path output_dir() {
  std::filesystem::path dir(PFEM_VALIDATION_OUT);
  std::filesystem::create_directories(dir);
  return dir;
}

inline CaseConfig case_from_json(const nlohmann::json& j) { return parse_case(j, "inline"); }

// A run's history.csv as columns of numbers by name (empty or "nan" cells read as NaN).
inline std::map<std::string, std::vector<double>> history_columns(
    const std::filesystem::path& file) {
  const CsvTable table = read_csv_table(file.string());
  std::map<std::string, std::vector<double>> cols;
  for (std::size_t k = 0; k < table.columns.size(); ++k) {
    std::vector<double>& c = cols[table.columns[k]];
    for (const auto& row : table.rows)
      c.push_back(row[k].empty() ? std::nan("") : std::stod(row[k]));
  }
  return cols;
}

// A geometry's "spacing_field" object (docs/case-file.md, Graded spacing): spacing h_min along
// the segment (x0, y0)-(x1, y1), s = h_min + growth * distance away from it, capped at h_max.
inline nlohmann::json graded_spacing(double x0, double y0, double x1, double y1, double h_min,
                                     double growth, double h_max) {
  return {{"segment", {x0, y0, x1, y1}}, {"min", h_min}, {"growth", growth}, {"max", h_max}};
}

// Runs a case with no files, no progress line and no banner; the observer samples the state.
inline RunResult run_quiet(const CaseConfig& cfg, const IncrementObserver& observer) {
  RunOptions opt;
  opt.progress = false;
  opt.quiet = true;
  return run_simulation(cfg, opt, observer);
}

// The one-line log of a run: particles, increments, cutbacks, Newton iterations, wall time.
inline void print_run_summary(const std::string& tag, std::size_t particles, const RunResult& r,
                              double seconds) {
  fmt::print(
      "run {}: {} particles, {} increments ({} cutbacks, {} Newton iterations), {:.1f} s{}\n", tag,
      particles, r.increments, r.cutbacks, r.newton_iterations, seconds,
      r.completed ? "" : ", FAILED: " + r.message);
}

// A mesh's connectivity as a set of vertex triples: sorted (orientation ignored), or with
// keep_orientation each rotated to start at its smallest index.
inline std::set<Triangle> triangle_set(const std::vector<Triangle>& tris,
                                       bool keep_orientation = false) {
  std::set<Triangle> s;
  for (Triangle t : tris) {
    if (keep_orientation)
      std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
    else
      std::sort(t.begin(), t.end());
    s.insert(t);
  }
  return s;
}

// Triangles of `now` that are not in `before`.
inline std::size_t changed_triangles(const std::set<Triangle>& before,
                                     const std::set<Triangle>& now) {
  std::size_t n = 0;
  for (const Triangle& t : now) n += before.count(t) == 0;
  return n;
}

// The samples of a run (index 0: the initial state) with active contact: the first and last
// (0: none) and the number of separate intervals of them. Sample::active counts the active
// interface elements.
struct ContactEpisodes {
  std::size_t first = 0, last = 0, count = 0;
};
template <class Sample>
ContactEpisodes contact_episodes(const std::vector<Sample>& samples) {
  ContactEpisodes e;
  for (std::size_t k = 1; k < samples.size(); ++k) {
    if (samples[k].active == 0) continue;
    if (e.first == 0) e.first = k;
    if (samples[k - 1].active == 0) ++e.count;
    e.last = k;
  }
  return e;
}

// Records "quantity, measured, reference, tolerance, passed" rows and prints each one, so the
// test log and results.csv quote every figure the validation report needs.
class ResultTable {
 public:
  // Writes <file> (CSV) and the same rows as a markdown table next to it (<stem>.md), which
  // scripts/validation_report.sh collects into docs/validation.md.
  explicit ResultTable(const std::string& file = "results.csv")
      : path_(output_dir() / file), out_(path_),
        md_(std::filesystem::path(path_).replace_extension(".md")) {
    out_ << "quantity,measured,reference,tolerance,passed\n";
    md_ << "| quantity | measured | reference | tolerance | passed |\n|---|---|---|---|---|\n";
  }
  // Records and returns |measured - reference| <= tolerance (absolute).
  bool check_abs(const std::string& what, double measured, double reference, double tol) {
    const bool ok = std::abs(measured - reference) <= tol;
    row(what, measured, reference, tol, ok);
    return ok;
  }
  // Records and returns |measured - reference| <= tol * |reference|.
  bool check_rel(const std::string& what, double measured, double reference, double tol) {
    const bool ok = std::abs(measured - reference) <= tol * std::abs(reference);
    row(what, measured, reference, tol, ok, true);
    return ok;
  }
  // Records a figure that has no single reference value (reported, e.g. a convergence rate).
  void note(const std::string& what, double measured) {
    out_ << fmt::format("{},{:.10g},,,\n", csv(what), measured);
    out_.flush();
    md_ << fmt::format("| {} | {:.6g} | | | |\n", md(what), measured);
    md_.flush();
    fmt::print("[measured] {:<50} {:.6g}\n", what, measured);
  }

 private:
  void row(const std::string& what, double m, double r, double tol, bool ok, bool rel = false) {
    out_ << fmt::format("{},{:.10g},{:.10g},{}{:.3g},{}\n", csv(what), m, r, rel ? "rel " : "",
                        tol, ok ? "yes" : "NO");
    out_.flush();
    md_ << fmt::format("| {} | {:.6g} | {:.6g} | {}{:.3g} | {} |\n", md(what), m, r,
                       rel ? "rel " : "abs ", tol, ok ? "yes" : "**NO**");
    md_.flush();
    fmt::print("[{}] {:<50} measured {:.8g}  reference {:.8g}  tol {}{:.3g}\n", ok ? "ok" : "FAIL",
               what, m, r, rel ? "rel " : "", tol);
  }
  static std::string md(const std::string& cell) {
    std::string out;
    for (char c : cell) out += c == '|' ? std::string("\\|") : std::string(1, c);
    return out;
  }
  static std::string csv(const std::string& field) {
    if (field.find_first_of(",\"") == std::string::npos) return field;
    std::string quoted = "\"";
    for (char c : field) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
    return quoted + "\"";
  }
  std::filesystem::path path_;
  std::ofstream out_;
  std::ofstream md_;
};

}  // namespace pfem::validation
