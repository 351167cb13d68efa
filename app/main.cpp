// pfem: command-line front end. Exit codes (DESIGN): 0 success, 1 internal error, 2 invalid
// input (nothing written but the message), 3 numerical failure (last good state kept on disk).
#include "pfem/analysis/material_point.hpp"
#include "pfem/analysis/regions.hpp"
#include "pfem/analysis/report.hpp"
#include "pfem/driver/run_driver.hpp"
#include "pfem/io/case.hpp"
#include "pfem/io/curve_plot.hpp"
#include "pfem/io/json_reader.hpp"
#include "pfem/io/sweep.hpp"
#include "pfem/model/model.hpp"
#include "pfem/solver/simulation.hpp"
#include "plot_command.hpp"
#include "report_command.hpp"

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

namespace {

constexpr int kExitOk = 0, kExitInternal = 1, kExitInput = 2, kExitNumerical = 3;

// Runs a subcommand, mapping its exceptions to the exit codes: InputError -> 2, any other -> 1.
template <class Body>
int with_exit_codes(Body&& body) {
  try {
    return body();
  } catch (const pfem::InputError& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return kExitInput;
  } catch (const std::exception& e) {
    fmt::print(stderr, "internal error: {}\n", e.what());
    return kExitInternal;
  }
}

void print_warnings(const pfem::CaseConfig& config) {
  for (const auto& w : config.warnings) fmt::print(stderr, "warning: {}\n", w);
}

void print_model_summary(const pfem::CaseConfig& config, const pfem::Simulation& sim) {
  const auto& m = sim.model();
  fmt::print("case      : {} ({})\n", config.title, config.source_path);
  fmt::print("analysis  : {}, scheme {}, dt {} s, end {} s\n",
             config.analysis == pfem::AnalysisType::Axisymmetric ? "axisymmetric" : "plane strain",
             to_string(config.time.scheme), config.time.dt, config.time.end_time);
  fmt::print("remeshing : alpha {}, every {} increment(s), {} smoothing\n", config.remesh.alpha,
             config.remesh.every, to_string(config.remesh.smoothing));
  for (const auto& b : m.bodies)
    fmt::print("body      : {:<16} {:>8} particles {:>8} triangles {:>3} boundary loop(s)\n",
               b.name, b.particles.size(), b.triangles.size(), b.boundary_loops.size());
  fmt::print("particles : {} in total, {} free, mass {:.6g} t\n", m.particles.size(),
             sim.free_particle_count(), sim.energies().mass);
}

// `pfem matpoint CASE.json [--out FILE.csv] [--plot FILE.png]` (docs/matpoint.md). Exit codes as
// for `run`: 2 bad input (nothing written), 3 a stress-controlled increment did not converge
// (the rows computed so far are written), 0 success.
int run_matpoint(const std::string& case_path, std::string csv, const std::string& png,
                 bool quiet) {
  return with_exit_codes([&] {
    const pfem::MaterialPointCase c = pfem::load_material_point_case(case_path);
    const std::unique_ptr<pfem::Material> material = pfem::make_material(c.material);
    if (csv.empty())
      csv = (std::filesystem::path("out") /
             (std::filesystem::path(case_path).stem().string() + ".csv"))
                .string();
    std::vector<pfem::MaterialPointRow> rows;
    std::string failure;
    try {
      pfem::run_material_point(*material, c, &rows);
    } catch (const pfem::NumericalFailure& e) {
      failure = e.what();
    }
    try {
      pfem::write_material_point_csv(csv, *material, rows);
    } catch (const std::exception& e) {
      throw pfem::InputError(std::string("--out: ") + e.what());
    }
    if (!png.empty()) {
      pfem::PlotSpec spec;
      spec.title = c.title.empty() ? "stress path" : c.title;
      spec.xlabel = "-p = -tr(#gs)/3 (MPa)";
      spec.ylabel = "q = ||dev #gs|| (MPa)";
      pfem::Curve path;
      path.label = "";
      path.style = "line+points";
      for (const auto& r : rows) {
        path.x.push_back(-r.p);
        path.y.push_back(r.q);
      }
      spec.curves.push_back(path);
      try {
        pfem::write_curve_png(png, spec);
      } catch (const std::exception& e) {
        throw pfem::InputError(std::string("--plot: ") + e.what());
      }
    }
    int iterations = 0, worst = 0;
    for (const auto& r : rows) iterations += r.iterations, worst = std::max(worst, r.iterations);
    const pfem::MaterialPointRow& last = rows.back();
    if (!quiet || !failure.empty())
      fmt::print("matpoint {}: {} increments in {} leg(s), {} Newton iterations (max {} per "
                 "increment), final p = {:.6g} MPa, q = {:.6g} MPa, density {:.6g} g/cm^3 -> {}\n",
                 failure.empty() ? "completed" : "FAILED", rows.size() - 1, c.legs.size(),
                 iterations, worst, last.p, last.q, last.density / pfem::units::g_per_cm3, csv);
    if (!failure.empty()) {
      fmt::print(stderr, "error: {}\n(rows up to the last converged increment written to {})\n",
                 failure, csv);
      return kExitNumerical;
    }
    return kExitOk;
  });
}

// Parses every case of a sweep and builds its model, so that a bad case stops the sweep before
// anything runs; each message names the case. Returns the parsed cases in sweep order.
std::vector<pfem::CaseConfig> validate_sweep_cases(const std::vector<pfem::SweepCase>& cases,
                                                   const std::string& case_path, bool models) {
  std::vector<pfem::CaseConfig> configs;
  for (const pfem::SweepCase& c : cases) {
    try {
      configs.push_back(pfem::parse_case(c.case_json, case_path));
      pfem::parse_report_spec(pfem::report_section(configs.back()));
      if (models) (void)pfem::build_model(configs.back());
    } catch (const pfem::InputError& e) {
      throw pfem::InputError("sweep case " + c.describe() + ": " + e.what());
    }
  }
  return configs;
}

// `pfem check` / `pfem run` of a case file with a `sweep` section (docs/case-file.md, sweep).
int run_sweep_case(const nlohmann::json& j, const std::string& case_path, std::string out_dir,
                   bool check_only, int jobs, bool quiet, const std::vector<std::string>& only) {
  const std::vector<pfem::SweepCase> cases =
      pfem::select_sweep_cases(pfem::expand_sweep(j, case_path), only);
  const pfem::SweepSpec spec = pfem::parse_sweep(j.at("sweep"));
  if (check_only) {
    const auto configs = validate_sweep_cases(cases, case_path, false);
    for (std::size_t k = 0; k < cases.size(); ++k) {
      fmt::print("--- sweep case {} of {}: {}\n", k + 1, cases.size(), cases[k].describe());
      for (const auto& w : configs[k].warnings) fmt::print(stderr, "warning: {}: {}\n", cases[k].label, w);
      pfem::Simulation sim(configs[k], pfem::build_model(configs[k]));
      print_model_summary(configs[k], sim);
      if (sim.triangles().empty())
        throw pfem::InputError("sweep case " + cases[k].describe() +
                               ": bodies: no triangle could be built (spacing vs. alpha?)");
    }
    fmt::print("check     : OK ({} sweep cases)\n", cases.size());
    return kExitOk;
  }
  const auto configs = validate_sweep_cases(cases, case_path, true);
  for (std::size_t k = 0; k < cases.size(); ++k)
    for (const auto& w : configs[k].warnings) fmt::print(stderr, "warning: {}: {}\n", cases[k].label, w);
  if (out_dir.empty())
    out_dir = (std::filesystem::path("out") /
               std::filesystem::path(case_path).parent_path().filename())
                  .string();
  pfem::SweepRunOptions options;
  options.out_dir = out_dir;
  options.jobs = jobs;
  options.progress = !quiet;
  options.report = j.contains("report") ? j["report"] : nlohmann::json();
  options.source_path = case_path;
  const auto results = pfem::run_sweep(spec, cases, options);
  std::size_t failed = 0;
  for (const auto& r : results) failed += r.status != "completed";
  if (!quiet || failed)
    fmt::print("sweep {}: {} of {} case(s) completed{} -> {}/sweep.csv\n", spec.name,
               results.size() - failed, results.size(),
               failed ? fmt::format(", {} FAILED (their run.log says why)", failed) : "", out_dir);
  return failed ? kExitNumerical : kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"pfem - Particle Finite Element Method solver for powder-metallurgy processes"};
  app.require_subcommand(1);
  std::string case_path, out_dir;
  bool no_progress = false, quiet = false;
  int jobs = 0;

  auto* run = app.add_subcommand("run", "run a case file");
  run->add_option("case", case_path, "case file (JSON)")->required();
  run->add_option("--out,-o", out_dir, "output folder (default: out/<case name>)");
  run->add_flag("--no-progress", no_progress, "do not print the progress line");
  run->add_flag("--quiet,-q", quiet, "print only errors");
  run->add_option("--jobs,-j", jobs,
                  "sweep cases run at the same time (default: number of cores)")
      ->check(CLI::PositiveNumber);
  std::vector<std::string> only;
  run->add_option("--only", only,
                  "run only these cases of a sweep, by folder label (e.g. punch_width_20); "
                  "repeat for several");

  auto* check = app.add_subcommand("check", "validate a case file and report the initial model");
  check->add_option("case", case_path, "case file (JSON)")->required();

  std::string matpoint_csv, matpoint_png;
  auto* matpoint = app.add_subcommand(
      "matpoint", "drive one material through a strain/stress-controlled path (docs/matpoint.md)");
  matpoint->add_option("case", case_path, "material-point case (JSON)")->required();
  matpoint->add_option("--out,-o", matpoint_csv, "CSV file (default: out/<case name>.csv)");
  matpoint->add_option("--plot", matpoint_png, "also plot the p-q stress path (PNG)");
  matpoint->add_flag("--quiet,-q", quiet, "print only errors");

  pfem::cli::PlotCommandOptions plot_options;
  auto* plot = pfem::cli::add_plot_subcommand(app, plot_options);

  pfem::cli::ReportCommandOptions report_options;
  auto* report = pfem::cli::add_report_subcommand(app, report_options);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitInput;
  }
  if (plot->parsed()) return pfem::cli::run_plot_command(plot_options);  // 0 or 2
  if (report->parsed()) return pfem::cli::run_report_command(report_options);  // 0, 1 or 2
  if (matpoint->parsed()) return run_matpoint(case_path, matpoint_csv, matpoint_png, quiet);

  return with_exit_codes([&] {
    const nlohmann::json case_json = pfem::json_reader::load_json_file(case_path, "case file");
    if (pfem::has_sweep(case_json))
      return run_sweep_case(case_json, case_path, out_dir, check->parsed(), jobs, quiet, only);
    if (!only.empty())
      throw pfem::InputError("--only: the case file has no sweep (--only picks sweep cases)");
    const pfem::CaseConfig config = pfem::parse_case(case_json, case_path);
    pfem::parse_report_spec(pfem::report_section(config));  // a bad `report` section is an input error too
    print_warnings(config);
    if (check->parsed()) {
      pfem::Simulation sim(config, pfem::build_model(config));
      pfem::RegionMonitor regions(config, sim.model());  // groups that select nothing, etc.
      (void)regions;
      print_model_summary(config, sim);
      if (sim.triangles().empty())
        throw pfem::InputError("bodies: no triangle could be built (spacing vs. alpha?)");
      fmt::print("check     : OK\n");
      return kExitOk;
    }
    // Validate fully (model construction included) before anything is written.
    {
      pfem::Model probe_model = pfem::build_model(config);
      (void)probe_model;
    }
    if (out_dir.empty())
      out_dir = (std::filesystem::path("out") /
                 std::filesystem::path(case_path).parent_path().filename())
                    .string();
    if (!quiet) {
      fmt::print("pfem run {} -> {}\n", case_path, out_dir);
      fmt::print("resolved settings:\n{}\n", pfem::resolved_case(config).dump(2));
    }
    pfem::RunOptions options;
    options.out_dir = out_dir;
    options.progress = !no_progress && !quiet;
    const pfem::RunResult r = pfem::run_simulation(config, options);
    if (!quiet || !r.completed)
      fmt::print("{}: {} increments, {} cut-backs, {} Newton iterations, t = {:.6g} s, "
                 "wall {:.2f} s, mass change {:.2e}\n",
                 r.completed ? "completed" : "FAILED", r.increments, r.cutbacks,
                 r.newton_iterations, r.final_time, r.wall_time,
                 r.initial_mass > 0 ? (r.final_mass - r.initial_mass) / r.initial_mass : 0.0);
    if (r.stalled_increments > 0)
      fmt::print("{} increments accepted stalled (newton.accept_residual), largest residual {:.3e}\n",
                 r.stalled_increments, r.largest_stalled_residual);
    if (!r.completed) {
      fmt::print(stderr, "error: {}\n(last good state written to {})\n", r.message, out_dir);
      return kExitNumerical;
    }
    if (!quiet) fmt::print("results in {}: run.pvd (ParaView), history.csv, summary.json\n", out_dir);
    return kExitOk;
  });
}
