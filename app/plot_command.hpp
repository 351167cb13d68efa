// `pfem plot`: curve plots (PNG) from CSV tables, given on the command line or in a JSON spec.
// Format and examples: docs/plotting.md.
#pragma once
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace pfem::cli {

struct PlotCommandOptions {
  std::vector<std::string> files;   // CSV files (command-line mode)
  std::string x;                    // x column
  std::vector<std::string> y;       // y columns; each (file, column) pair is a curve
  std::vector<std::string> labels;  // one per curve, in file-major order
  std::vector<std::string> styles;  // one for all curves, or one per curve
  std::string title, xlabel, ylabel;
  std::string range;                // "XMIN,XMAX,YMIN,YMAX", empty entries automatic
  bool logx = false, logy = false, sort = false;
  int width = 0, height = 0;        // 0: default (or the spec's)
  std::string spec;                 // JSON spec file (spec mode)
  std::string out;                  // PNG file
};

// Declares the `plot` subcommand and its options on `app`, storing into `options`.
CLI::App* add_plot_subcommand(CLI::App& app, PlotCommandOptions& options);

// Builds the plot and writes the PNG. Prints "error: ..." and returns 2 for any problem with the
// input (missing file or column, non-numeric cell, bad spec, unwritable output); 0 on success.
int run_plot_command(const PlotCommandOptions& options);

}  // namespace pfem::cli
