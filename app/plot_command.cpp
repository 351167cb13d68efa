// `pfem plot`: turns CSV columns into curves and hands them to write_curve_png.
#include "plot_command.hpp"

#include "pfem/common/types.hpp"
#include "pfem/io/curve_plot.hpp"

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <set>

namespace pfem::cli {
namespace {

namespace fs = std::filesystem;

constexpr int kExitOk = 0, kExitInput = 2;

bool valid_style(const std::string& s) {
  return s == "line" || s == "points" || s == "line+points";
}

// "a,b,c,d" with empty or "auto" entries meaning automatic (NaN).
std::array<double, 4> parse_range(const std::string& text) {
  std::vector<std::string> parts;
  std::string cur;
  for (char c : text) {
    if (c == ',') parts.push_back(cur), cur.clear();
    else cur += c;
  }
  parts.push_back(cur);
  if (parts.size() != 4)
    throw InputError(fmt::format("--range '{}': expected XMIN,XMAX,YMIN,YMAX (4 entries, empty = auto)", text));
  std::array<double, 4> r{};
  for (int i = 0; i < 4; ++i) {
    std::string p = parts[i];
    p.erase(0, p.find_first_not_of(" \t"));
    p.erase(p.find_last_not_of(" \t") + 1);
    if (p.empty() || p == "auto") {
      r[i] = std::numeric_limits<double>::quiet_NaN();
      continue;
    }
    std::size_t used = 0;
    try {
      r[i] = std::stod(p, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != p.size() || !std::isfinite(r[i]))
      throw InputError(fmt::format("--range '{}': entry {} ('{}') is not a number", text, i + 1, p));
  }
  return r;
}

// CSV files are read once even when several curves use them.
class TableCache {
 public:
  const CsvTable& get(const std::string& path) {
    auto it = tables_.find(path);
    if (it == tables_.end()) it = tables_.emplace(path, read_csv_table(path)).first;
    return it->second;
  }

 private:
  std::map<std::string, CsvTable> tables_;
};

// ---------------------------------------------------------------------------------------------
// Command-line mode

PlotSpec spec_from_arguments(const PlotCommandOptions& o) {
  if (o.files.empty()) throw InputError("plot: no CSV file given (or use --spec FILE.json)");
  if (o.x.empty()) throw InputError("plot: --x COLUMN is required");
  if (o.y.empty()) throw InputError("plot: --y COLUMN[,COLUMN...] is required");
  const std::size_t n = o.files.size() * o.y.size();
  if (!o.labels.empty() && o.labels.size() != n)
    throw InputError(fmt::format("plot: {} label(s) given for {} curve(s) ({} file(s) x {} column(s))",
                                 o.labels.size(), n, o.files.size(), o.y.size()));
  if (!o.styles.empty() && o.styles.size() != 1 && o.styles.size() != n)
    throw InputError(fmt::format("plot: {} style(s) given for {} curve(s) (give one, or one per curve)",
                                 o.styles.size(), n));
  for (const auto& s : o.styles)
    if (!valid_style(s))
      throw InputError(fmt::format("plot: --style '{}' (expected line, points or line+points)", s));

  // Default labels "file:column" use the file name unless two files share a name.
  std::set<std::string> names;
  bool clash = false;
  for (const auto& f : o.files) clash |= !names.insert(fs::path(f).filename().string()).second;

  PlotSpec spec;
  TableCache cache;
  for (const auto& file : o.files) {
    const CsvTable& table = cache.get(file);
    for (const auto& col : o.y) {
      const std::size_t k = spec.curves.size();
      const std::string shown = clash ? file : fs::path(file).filename().string();
      // An empty --label entry keeps the default label (only spec mode's "" hides a curve).
      const bool given = !o.labels.empty() && !o.labels[k].empty();
      Curve c = curve_from_csv(table, o.x, col, given ? o.labels[k] : plplot_literal(shown + ":" + col));
      if (!o.styles.empty()) c.style = o.styles.size() == 1 ? o.styles[0] : o.styles[k];
      if (o.sort) sort_curve_by_x(c);
      spec.curves.push_back(std::move(c));
    }
  }
  spec.xlabel = plplot_literal(o.x);
  if (o.y.size() == 1) spec.ylabel = plplot_literal(o.y[0]);
  return spec;
}

}  // namespace

CLI::App* add_plot_subcommand(CLI::App& app, PlotCommandOptions& o) {
  auto* plot = app.add_subcommand("plot", "plot CSV columns as curves into a PNG (docs/plotting.md)");
  plot->add_option("csv", o.files, "CSV file(s) with a header row");
  plot->add_option("--x", o.x, "column for the horizontal axis");
  plot->add_option("--y", o.y, "column(s) for the vertical axis, comma separated")->delimiter(',');
  plot->add_option("--label", o.labels, "legend labels, one per curve, comma separated")->delimiter(',');
  plot->add_option("--style", o.styles, "line, points or line+points (one, or one per curve)")
      ->delimiter(',');
  plot->add_option("--title", o.title, "title above the plot");
  plot->add_option("--xlabel", o.xlabel, "x-axis label (default: the x column)");
  plot->add_option("--ylabel", o.ylabel, "y-axis label (default: the y column if only one)");
  plot->add_option("--range", o.range, "axis limits XMIN,XMAX,YMIN,YMAX; empty entry = automatic");
  plot->add_flag("--logx", o.logx, "logarithmic x axis");
  plot->add_flag("--logy", o.logy, "logarithmic y axis");
  plot->add_flag("--sort", o.sort, "sort each curve by x before drawing");
  plot->add_option("--width", o.width, "picture width in pixels (default 900)")->check(CLI::Range(100, 10000));
  plot->add_option("--height", o.height, "picture height in pixels (default 650)")->check(CLI::Range(100, 10000));
  plot->add_option("--spec", o.spec, "JSON plot description instead of CSV arguments");
  plot->add_option("--out,-o", o.out, "PNG file to write")->required();
  return plot;
}

int run_plot_command(const PlotCommandOptions& o) {
  try {
    PlotSpec spec;
    if (!o.spec.empty()) {
      if (!o.files.empty() || !o.x.empty() || !o.y.empty() || !o.labels.empty() || !o.styles.empty())
        throw InputError("plot: --spec cannot be combined with CSV files, --x, --y, --label or --style");
      spec = read_plot_spec(o.spec);
      if (o.sort)
        for (auto& c : spec.curves) sort_curve_by_x(c);
    } else {
      spec = spec_from_arguments(o);
    }
    // Command-line settings override the spec's (and the defaults).
    if (!o.title.empty()) spec.title = o.title;
    if (!o.xlabel.empty()) spec.xlabel = o.xlabel;
    if (!o.ylabel.empty()) spec.ylabel = o.ylabel;
    if (!o.range.empty()) spec.range = parse_range(o.range);
    spec.logx = spec.logx || o.logx;
    spec.logy = spec.logy || o.logy;
    if (o.width > 0) spec.width = o.width;
    if (o.height > 0) spec.height = o.height;
    write_curve_png(o.out, spec);
    fmt::print("plot: wrote {} ({} curve{})\n", o.out, spec.curves.size(),
               spec.curves.size() == 1 ? "" : "s");
    return kExitOk;
  } catch (const std::runtime_error& e) {  // InputError, and write_curve_png's refusals
    fmt::print(stderr, "error: {}\n", e.what());
    return kExitInput;
  }
}

}  // namespace pfem::cli
