// `pfem report`: thin front end of analysis/report.hpp.
#include "report_command.hpp"

#include "pfem/analysis/report.hpp"
#include "pfem/common/types.hpp"

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <cstdio>
#include <exception>

namespace pfem::cli {

CLI::App* add_report_subcommand(CLI::App& app, ReportCommandOptions& o) {
  auto* cmd = app.add_subcommand(
      "report", "write report.md and PNG pictures of a finished run or sweep folder (docs/report.md)");
  cmd->add_option("dir", o.dir, "run folder (pfem run --out DIR) or sweep folder")->required();
  cmd->add_option("--out,-o", o.out, "report folder (default: DIR/report)");
  cmd->add_flag("--quiet,-q", o.quiet, "print only errors");
  return cmd;
}

int run_report_command(const ReportCommandOptions& o) {
  try {
    const ReportResult r = write_report(o.dir, o.out);
    for (const auto& m : r.missing) fmt::print(stderr, "missing: {}\n", m);
    if (!o.quiet)
      fmt::print("{} report: {} picture(s), {} missing item(s) -> {}\n", r.sweep ? "sweep" : "run",
                 r.pictures.size(), r.missing.size(), r.markdown);
    return 0;
  } catch (const InputError& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "internal error: {}\n", e.what());
    return 1;
  }
}

}  // namespace pfem::cli
