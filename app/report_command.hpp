// `pfem report DIR [--out REPORT_DIR]`: markdown report with PNG pictures of a finished run or
// sweep folder (docs/report.md).
#pragma once
#include <string>

namespace CLI {
class App;
}

namespace pfem::cli {

struct ReportCommandOptions {
  std::string dir;   // run or sweep folder
  std::string out;   // report folder (default DIR/report)
  bool quiet = false;
};

CLI::App* add_report_subcommand(CLI::App& app, ReportCommandOptions& options);

// Writes the report; prints what was written and what was missing. Returns 0, or 2 when DIR is
// not a run or sweep folder (1 for an internal error such as an unwritable report folder).
int run_report_command(const ReportCommandOptions& options);

}  // namespace pfem::cli
