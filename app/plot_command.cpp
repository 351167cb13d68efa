// `pfem plot`: turns CSV columns into curves and hands them to write_curve_png.
#include "plot_command.hpp"

#include "pfem/common/types.hpp"
#include "pfem/io/curve_plot.hpp"

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <numeric>
#include <set>

namespace pfem::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kExitOk = 0, kExitInput = 2;

std::string escape_text(const std::string& s) {  // literal text for PLplot ('#' is its escape)
  std::string out;
  for (char c : s) {
    out += c;
    if (c == '#') out += '#';
  }
  return out;
}

bool valid_style(const std::string& s) {
  return s == "line" || s == "points" || s == "line+points";
}

void sort_by_x(Curve& c) {
  std::vector<std::size_t> order(c.x.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return c.x[a] < c.x[b]; });
  std::vector<double> x(order.size()), y(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) x[k] = c.x[order[k]], y[k] = c.y[order[k]];
  c.x = std::move(x);
  c.y = std::move(y);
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
      Curve c = curve_from_csv(table, o.x, col,
                               o.labels.empty() ? escape_text(shown + ":" + col) : o.labels[k]);
      if (!o.styles.empty()) c.style = o.styles.size() == 1 ? o.styles[0] : o.styles[k];
      if (o.sort) sort_by_x(c);
      spec.curves.push_back(std::move(c));
    }
  }
  spec.xlabel = escape_text(o.x);
  if (o.y.size() == 1) spec.ylabel = escape_text(o.y[0]);
  return spec;
}

// ---------------------------------------------------------------------------------------------
// Spec mode

class SpecReader {
 public:
  explicit SpecReader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& where, const std::string& what) const {
    throw InputError(fmt::format("{}: {}{}{}", file_, where, where.empty() ? "" : ": ", what));
  }

  void check_keys(const json& obj, const std::string& where, std::initializer_list<const char*> known) const {
    if (!obj.is_object()) fail(where, "expected an object");
    for (const auto& item : obj.items()) {
      bool ok = false;
      for (const char* k : known) ok |= item.key() == k;
      if (!ok) {
        std::string list;
        for (const char* k : known) list += (list.empty() ? "" : ", ") + std::string(k);
        fail(join(where, item.key()), "unknown key (known: " + list + ")");
      }
    }
  }

  static std::string join(const std::string& where, const std::string& key) {
    return where.empty() ? key : where + "." + key;
  }

  std::optional<std::string> string(const json& obj, const std::string& where, const char* key) const {
    if (!obj.contains(key)) return std::nullopt;
    const json& v = obj.at(key);
    if (!v.is_string()) fail(join(where, key), "expected a string");
    return v.get<std::string>();
  }
  std::optional<bool> boolean(const json& obj, const std::string& where, const char* key) const {
    if (!obj.contains(key)) return std::nullopt;
    const json& v = obj.at(key);
    if (!v.is_boolean()) fail(join(where, key), "expected true or false");
    return v.get<bool>();
  }
  std::optional<int> integer(const json& obj, const std::string& where, const char* key) const {
    if (!obj.contains(key)) return std::nullopt;
    const json& v = obj.at(key);
    if (!v.is_number_integer()) fail(join(where, key), "expected an integer");
    return v.get<int>();
  }

 private:
  std::string file_;
};

PlotSpec spec_from_json(const std::string& spec_path) {
  std::ifstream is(spec_path);
  if (!is) throw InputError(fmt::format("{}: cannot open file", spec_path));
  json root;
  try {
    root = json::parse(is);
  } catch (const json::parse_error& e) {
    throw InputError(fmt::format("{}: invalid JSON: {}", spec_path, e.what()));
  }
  const SpecReader rd(spec_path);
  rd.check_keys(root, "", {"title", "xlabel", "ylabel", "logx", "logy", "range", "width", "height",
                           "file", "x", "style", "sort", "curves"});
  PlotSpec spec;
  spec.title = rd.string(root, "", "title").value_or("");
  spec.xlabel = rd.string(root, "", "xlabel").value_or("");
  spec.ylabel = rd.string(root, "", "ylabel").value_or("");
  spec.logx = rd.boolean(root, "", "logx").value_or(false);
  spec.logy = rd.boolean(root, "", "logy").value_or(false);
  if (auto w = rd.integer(root, "", "width")) spec.width = *w;
  if (auto h = rd.integer(root, "", "height")) spec.height = *h;
  if (root.contains("range")) {
    const json& r = root.at("range");
    if (!r.is_array() || r.size() != 4)
      rd.fail("range", "expected [xmin, xmax, ymin, ymax] (null entries automatic)");
    std::array<double, 4> v{};
    for (int i = 0; i < 4; ++i) {
      if (r[i].is_null()) v[i] = std::numeric_limits<double>::quiet_NaN();
      else if (r[i].is_number()) v[i] = r[i].get<double>();
      else rd.fail(fmt::format("range[{}]", i), "expected a number or null");
    }
    spec.range = v;
  }
  const auto default_file = rd.string(root, "", "file");
  const auto default_x = rd.string(root, "", "x");
  const std::string default_style = rd.string(root, "", "style").value_or("line");
  if (!valid_style(default_style)) rd.fail("style", "expected line, points or line+points");
  const bool default_sort = rd.boolean(root, "", "sort").value_or(false);

  if (!root.contains("curves") || !root.at("curves").is_array() || root.at("curves").empty())
    rd.fail("curves", "expected a non-empty array of curves");
  const fs::path base = fs::path(spec_path).parent_path();
  TableCache cache;
  const json& curves = root.at("curves");
  for (std::size_t i = 0; i < curves.size(); ++i) {
    const std::string where = fmt::format("curves[{}]", i);
    const json& cj = curves[i];
    rd.check_keys(cj, where, {"file", "x", "y", "label", "style", "colour", "color", "sort"});
    const auto file = rd.string(cj, where, "file") ? rd.string(cj, where, "file") : default_file;
    if (!file) rd.fail(where, "no 'file' (give it here or at the top level)");
    const auto x = rd.string(cj, where, "x") ? rd.string(cj, where, "x") : default_x;
    if (!x) rd.fail(where, "no 'x' column (give it here or at the top level)");
    const auto y = rd.string(cj, where, "y");
    if (!y) rd.fail(where, "no 'y' column");
    const fs::path p = fs::path(*file).is_absolute() || base.empty() ? fs::path(*file) : base / *file;
    Curve c;
    try {
      c = curve_from_csv(cache.get(p.string()), *x, *y, rd.string(cj, where, "label").value_or(""));
    } catch (const InputError& e) {
      rd.fail(where, e.what());
    }
    c.style = rd.string(cj, where, "style").value_or(default_style);
    if (!valid_style(c.style)) rd.fail(where + ".style", "expected line, points or line+points");
    if (auto col = rd.integer(cj, where, "colour")) c.colour = *col;
    else if (auto col2 = rd.integer(cj, where, "color")) c.colour = *col2;
    if (c.colour < -1) rd.fail(where + ".colour", "expected -1 (automatic) or a palette index >= 0");
    if (rd.boolean(cj, where, "sort").value_or(default_sort)) sort_by_x(c);
    spec.curves.push_back(std::move(c));
  }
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
      spec = spec_from_json(o.spec);
      if (o.sort)
        for (auto& c : spec.curves) sort_by_x(c);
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
