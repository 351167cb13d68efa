// `pfem report`: reads a run (or sweep) folder back and writes report.md with PNG pictures.
// File formats read here are those written by driver/run_driver.cpp and io/vtk_writer.cpp
// (docs/output.md) and by io/sweep.cpp (sweep.csv, sweep.json).
#include "pfem/analysis/report.hpp"

#include "pfem/common/text_escape.hpp"
#include "pfem/common/text_file.hpp"
#include "pfem/io/curve_plot.hpp"
#include "pfem/io/json_reader.hpp"
#include "pfem/io/output_fields.hpp"
#include "pfem/io/png_snapshot.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

namespace pfem {

namespace fs = std::filesystem;
using json = nlohmann::json;
using json_reader::fail;
using json_reader::got;
using json_reader::index;
using json_reader::Node;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

// ---------------------------------------------------------------- the `report` section

namespace {

std::vector<std::string> string_list(const json& v, const std::string& path, bool allow_single) {
  std::vector<std::string> out;
  if (allow_single && v.is_string()) return {v.get<std::string>()};
  if (!v.is_array()) fail(path, std::string("expected ") + (allow_single ? "a string or " : "") +
                                    "an array of strings, " + got(v));
  if (v.empty()) fail(path, "needs at least one entry");
  for (std::size_t i = 0; i < v.size(); ++i) out.push_back(json_reader::as_string(v[i], index(path, i)));
  return out;
}

}  // namespace

ReportSpec parse_report_spec(const json& j) {
  ReportSpec s;
  if (j.is_null()) return s;
  json resolved = json::object();
  Node n(j, "report", resolved);
  s.title = n.text_or("title", "");
  s.default_curves = n.flag_or("default_curves", true);
  s.case_reports = n.flag_or("case_reports", true);
  for (Node& c : n.items("curves", false)) {
    ReportCurve rc;
    rc.json_path = c.path();
    rc.y = string_list(c.need("y"), c.at("y"), true);
    rc.x = c.text_or("x", "time", false);
    rc.file = c.text_or("file", "history.csv", false);
    rc.title = c.text_or("title", "");
    rc.xlabel = c.text_or("xlabel", "");
    rc.ylabel = c.text_or("ylabel", "");
    rc.name = c.text_or("name", "");
    rc.logy = c.flag_or("logy", false);
    if (const json* l = c.find("labels")) {
      rc.labels = string_list(*l, c.at("labels"), false);
      if (rc.labels.size() != rc.y.size())
        fail(c.at("labels"), fmt::format("{} label(s) for {} column(s) in y", rc.labels.size(), rc.y.size()));
    }
    c.finish();
    s.curves.push_back(std::move(rc));
  }
  if (const json* sn = n.find("snapshots"); sn && sn->is_boolean()) {
    s.snapshots_enabled = sn->get<bool>();
  } else if (sn) {
    Node p = n.child("snapshots");
    ReportSnapshots& o = s.snapshots;
    if (const json* t = p.find("times")) {
      if (!t->is_array() || t->empty())
        fail(p.at("times"), "expected a non-empty array of times (s), " + got(*t));
      std::vector<double> times;
      for (std::size_t i = 0; i < t->size(); ++i) {
        times.push_back(json_reader::as_number((*t)[i], index(p.at("times"), i)));
        json_reader::check_range(times.back(), json_reader::ge(0), index(p.at("times"), i), &(*t)[i]);
      }
      o.times = times;
    }
    if (const json* f = p.find("fields")) o.fields = string_list(*f, p.at("fields"), true);
    if (const json* r = p.find("ranges")) {
      if (!r->is_object()) fail(p.at("ranges"), "expected an object {\"FIELD\": [lo, hi]}, " + got(*r));
      for (const auto& item : r->items()) {
        const std::string rp = p.at("ranges") + "." + item.key();
        const auto lohi = json_reader::as_fixed<2>(item.value(), rp, "[lo, hi]");
        if (!(lohi[0] < lohi[1])) fail(rp, "needs lo < hi, got " + item.value().dump());
        o.ranges[item.key()] = lohi;
      }
    }
    o.width = static_cast<int>(p.integer_or("width", o.width, 100, 10000));
    o.height = static_cast<int>(p.integer_or("height", o.height, 100, 10000));
    o.show_mesh = p.flag_or("show_mesh", o.show_mesh);
    p.finish();
  }
  for (Node& p : n.items("sweep_plots", false)) {
    ReportSweepPlot sp;
    sp.json_path = p.path();
    sp.y = p.text("y");
    sp.x = p.text_or("x", "");
    sp.label = p.text_or("label", "");
    sp.title = p.text_or("title", "");
    sp.xlabel = p.text_or("xlabel", "");
    sp.ylabel = p.text_or("ylabel", "");
    sp.name = p.text_or("name", "");
    sp.band_label = p.text_or("band_label", sp.band_label);
    for (Node& b : p.items("bands", false)) {
      ReportBand band;
      band.x = b.number("x");
      band.min = b.opt_number("min");
      band.max = b.opt_number("max");
      if (!band.min && !band.max) fail(b.path(), "a band needs \"min\", \"max\" or both");
      if (band.min && band.max && *band.min > *band.max)
        fail(b.path(), fmt::format("min {} > max {}", *band.min, *band.max));
      b.finish();
      sp.bands.push_back(band);
    }
    p.finish();
    s.sweep_plots.push_back(std::move(sp));
  }
  for (Node& t : n.items("tables", false)) {
    ReportTable table;
    table.title = t.text_or("title", "");
    for (Node& r : t.items("rows", true)) {
      ReportTableRow row;
      row.column = r.text("column");
      row.label = r.text_or("label", row.column);
      row.reference = r.opt_number("reference");
      row.x = r.opt_number("x");
      r.finish();
      table.rows.push_back(std::move(row));
    }
    t.finish();
    s.tables.push_back(std::move(table));
  }
  n.finish();
  return s;
}

// ---------------------------------------------------------------- writing the report

namespace {

std::set<std::string> set_of(const std::vector<std::string>& names) {
  return {names.begin(), names.end()};
}

// History columns the driver always writes, not region quantities (io/output_fields.hpp).
const std::set<std::string> kBaseColumns = set_of(history_column_names());

// summary.json keys that describe the run and the fixed sweep.csv columns: not results.
const std::set<std::string> kRunKeys = [] {
  std::set<std::string> keys = set_of(summary_run_keys());
  for (const std::string& c : sweep_run_columns()) keys.insert(c);
  return keys;
}();

std::string file_stem(const std::string& s) {
  std::string out;
  for (char c : s) out += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.') ? c : '_';
  return out.empty() ? "plot" : out;
}

std::string number_text(double v) {
  if (!std::isfinite(v)) return "–";
  return fmt::format("{:.6g}", v);
}

double to_number(const std::string& s) {
  if (s.empty()) return kNaN;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  return (end && *end == '\0') ? v : kNaN;
}

// Equal up to round-off (sweep values and frame times compared with what the user wrote).
bool same_x(double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(1.0, std::abs(b)); }

std::vector<double> numeric_column(const CsvTable& t, std::size_t c) {
  std::vector<double> out;
  for (const auto& row : t.rows) out.push_back(to_number(row[c]));
  return out;
}

bool has_column(const CsvTable& t, const std::string& name) {
  return std::find(t.columns.begin(), t.columns.end(), name) != t.columns.end();
}

// The part of the report common to run and sweep reports.
class Writer {
 public:
  Writer(fs::path out) : out_(std::move(out)) {}

  fs::path out_;
  std::string md;
  ReportResult res;
  std::set<std::string> names_;

  void missing(const std::string& what) { res.missing.push_back(what); }

  std::string unique_name(const std::string& want) {
    std::string base = file_stem(want), name = base;
    for (int k = 2; names_.count(name); ++k) name = fmt::format("{}_{}", base, k);
    names_.insert(name);
    return name;
  }

  // Writes the PNG and the markdown image line; problems go to `missing`.
  bool plot(const std::string& name_wanted, PlotSpec spec, const std::string& caption) {
    const std::string name = unique_name(name_wanted) + ".png";
    try {
      write_curve_png((out_ / name).string(), spec);
    } catch (const std::exception& e) {
      missing(fmt::format("plot {} ({}): {}", name, caption, e.what()));
      return false;
    }
    res.pictures.push_back(name);
    md += fmt::format("![{}]({})\n\n{}\n\n", markdown_escape(caption), name, markdown_escape(caption));
    return true;
  }
};

// A curve of two numeric columns, rows where either is not a finite number left out.
std::optional<Curve> table_curve(const CsvTable& t, const std::string& x, const std::string& y,
                                 const std::string& label, std::vector<std::string>& missing,
                                 const std::string& file_label) {
  if (!has_column(t, x)) {
    missing.push_back(fmt::format("{}: no column '{}'", file_label, x));
    return std::nullopt;
  }
  if (!has_column(t, y)) {
    missing.push_back(fmt::format("{}: no column '{}'", file_label, y));
    return std::nullopt;
  }
  const auto xs = numeric_column(t, t.column_index(x)), ys = numeric_column(t, t.column_index(y));
  Curve c;
  c.label = plplot_literal(label);
  for (std::size_t i = 0; i < xs.size(); ++i)
    if (std::isfinite(xs[i]) && std::isfinite(ys[i])) c.x.push_back(xs[i]), c.y.push_back(ys[i]);
  if (c.x.empty()) {
    missing.push_back(fmt::format("{}: column '{}' has no numeric values", file_label, y));
    return std::nullopt;
  }
  return c;
}

bool all_zero(const Curve& c) {
  return std::all_of(c.y.begin(), c.y.end(), [](double v) { return v == 0; });
}

// Columns grouped by the text after their last '_' (`zone3_IT`, `total_IT` -> "IT"); the group
// is named by the longest suffix its members share ("fill_ratio" for die_/shoe_fill_ratio), and
// each member is labelled by what precedes that suffix. A column with no partner is alone.
struct ColumnGroup {
  std::string suffix;
  std::vector<std::string> columns, labels;
};

std::vector<ColumnGroup> group_by_suffix(const std::vector<std::string>& columns) {
  std::vector<ColumnGroup> groups;
  std::map<std::string, std::size_t> by_token;
  for (const std::string& c : columns) {
    const std::size_t u = c.rfind('_');
    const std::string token = (u == std::string::npos || u == 0 || u + 1 == c.size()) ? "" : c.substr(u + 1);
    const std::string key = token.empty() ? "\x01" + c : token;
    auto [it, fresh] = by_token.emplace(key, groups.size());
    if (fresh) groups.push_back({token.empty() ? c : token, {}, {}});
    groups[it->second].columns.push_back(c);
  }
  for (ColumnGroup& g : groups) {
    if (g.columns.size() == 1) {
      g.suffix = g.columns[0];
      g.labels = {g.columns[0]};
      continue;
    }
    // Longest common suffix that starts after an '_' in every member.
    std::string common = g.suffix;
    for (;;) {
      const std::string& c0 = g.columns[0];
      if (common.size() + 1 >= c0.size()) break;
      const std::size_t u = c0.rfind('_', c0.size() - common.size() - 2);
      if (u == std::string::npos) break;
      const std::string longer = c0.substr(u + 1);
      bool ok = true;
      for (const std::string& c : g.columns)
        ok = ok && c.size() > longer.size() + 1 && c.compare(c.size() - longer.size(), longer.size(), longer) == 0 &&
             c[c.size() - longer.size() - 1] == '_';
      if (!ok) break;
      common = longer;
    }
    g.suffix = common;
    for (const std::string& c : g.columns) g.labels.push_back(c.substr(0, c.size() - common.size() - 1));
  }
  return groups;
}

json load_json_or_note(const fs::path& p, std::vector<std::string>& missing, bool required) {
  if (!fs::exists(p)) {
    if (required) missing.push_back(p.filename().string() + ": not found");
    return nullptr;
  }
  try {
    return json::parse(read_text_file(p.string(), "file"));
  } catch (const std::exception& e) {
    missing.push_back(p.filename().string() + ": not valid JSON (" + e.what() + ")");
    return nullptr;
  }
}

std::optional<CsvTable> load_csv_or_note(const fs::path& p, std::vector<std::string>& missing) {
  if (!fs::exists(p)) {
    missing.push_back(p.filename().string() + ": not found");
    return std::nullopt;
  }
  try {
    return read_csv_table(p.string());
  } catch (const std::exception& e) {
    missing.push_back(e.what());
    return std::nullopt;
  }
}

ReportSpec spec_or_note(const json& j, std::vector<std::string>& missing) {
  try {
    return parse_report_spec(j);
  } catch (const InputError& e) {
    missing.push_back(std::string("the report section is not usable, defaults used: ") + e.what());
    return ReportSpec{};
  }
}

std::string json_scalar_text(const json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number_float()) return number_text(v.get<double>());
  return v.dump();
}

// ---------------------------------------------------------------- run report sections

void summary_section(Writer& w, const json& s) {
  w.md += "## Run summary\n\n";
  if (!s.is_object()) {
    w.md += "No usable `summary.json`.\n\n";
    return;
  }
  auto get = [&](const char* k) { return s.contains(k) ? json_scalar_text(s[k]) : std::string("–"); };
  w.md += "| | |\n|---|---|\n";
  w.md += "| status | **" + get("status") + "** |\n";
  if (s.contains("message") && s["message"].is_string() && !s["message"].get<std::string>().empty())
    w.md += "| message | " + markdown_escape(get("message")) + " |\n";
  w.md += "| time reached | " + get("final_time") + " s of " + get("end_time") + " s |\n";
  w.md += "| increments | " + get("increments") + " |\n";
  w.md += "| cut-backs | " + get("cutbacks") + " |\n";
  w.md += "| Newton iterations | " + get("newton_iterations") + " |\n";
  w.md += "| particles (tool nodes included) | " + get("particles") + " |\n";
  w.md += "| triangles / free particles at the end | " + get("triangles") + " / " + get("free_particles") + " |\n";
  w.md += "| relative mass change | " + get("relative_mass_change") + " |\n";
  w.md += "| frames written | " + get("snapshots") + " |\n";
  w.md += "| wall time | " + (s.contains("wall_time_s") && s["wall_time_s"].is_number()
                                  ? fmt::format("{:.3g}", s["wall_time_s"].get<double>())
                                  : std::string("–")) + " s |\n\n";
  if (s.contains("phase_times_s") && s["phase_times_s"].is_object()) {
    const double wall = s.value("wall_time_s", 0.0);
    w.md += "Wall time per phase:\n\n| phase | s | share of the wall time |\n|---|---|---|\n";
    for (const auto& item : s["phase_times_s"].items()) {
      const double t = item.value().is_number() ? item.value().get<double>() : kNaN;
      w.md += fmt::format("| {} | {} | {} |\n", item.key(), std::isfinite(t) ? fmt::format("{:.3g}", t) : "–",
                          wall > 0 && std::isfinite(t) ? fmt::format("{:.1f} %", 100 * t / wall) : "–");
    }
    w.md += "\n";
  }
  if (s.contains("cutback_reasons") && s["cutback_reasons"].is_object() && !s["cutback_reasons"].empty()) {
    w.md += "Rejected increments by cause:\n\n| cause | count |\n|---|---|\n";
    for (const auto& item : s["cutback_reasons"].items())
      w.md += "| " + markdown_escape(item.key()) + " | " + json_scalar_text(item.value()) + " |\n";
    w.md += "\n";
  }
  if (s.contains("warnings") && s["warnings"].is_array() && !s["warnings"].empty()) {
    w.md += "Warnings:\n\n";
    for (const auto& x : s["warnings"]) w.md += "- " + markdown_escape(json_scalar_text(x)) + "\n";
    w.md += "\n";
  } else {
    w.md += "No warnings.\n\n";
  }
}

// A plot of several history columns against time; all-zero curves are left out when `skip_zero`.
void history_plot(Writer& w, const CsvTable& h, const std::string& name, const std::string& title,
                  const std::string& ylabel, const std::vector<std::string>& cols,
                  const std::vector<std::string>& labels, bool skip_zero, const std::string& style = "line") {
  PlotSpec spec;
  spec.title = plplot_literal(title);
  spec.xlabel = "time t [s]";
  spec.ylabel = plplot_literal(ylabel);
  std::vector<std::string> dropped;
  for (std::size_t i = 0; i < cols.size(); ++i) {
    std::vector<std::string> ignore;
    auto c = table_curve(h, "time", cols[i], labels[i], ignore, "history.csv");
    if (!c) continue;
    if (skip_zero && all_zero(*c)) {
      dropped.push_back(cols[i]);
      continue;
    }
    c->style = style;
    spec.curves.push_back(std::move(*c));
  }
  if (spec.curves.empty()) return;
  std::string caption = title;
  if (!dropped.empty()) {
    caption += " (zero throughout, not drawn:";
    for (const auto& d : dropped) caption += " " + d;
    caption += ")";
  }
  w.plot(name, spec, caption);
}

void default_curves(Writer& w, const CsvTable& h, const json& resolved) {
  auto present = [&](const std::vector<std::string>& cols) {
    std::vector<std::string> out;
    for (const auto& c : cols)
      if (has_column(h, c)) out.push_back(c);
    return out;
  };
  std::set<std::string> used(kBaseColumns.begin(), kBaseColumns.end());
  {
    const auto e = present({"kinetic_energy", "strain_energy", "external_work", "gravity_potential"});
    history_plot(w, h, "energies", "Energies", "energy [N mm]", e, e, true);
  }
  if (has_column(h, "mesh_mass") && has_column(h, "total_mass")) {
    // Remeshing mass error mesh_mass / total_mass - 1 (docs/output.md, mass and energy).
    const auto t = numeric_column(h, h.column_index("time"));
    const auto mm = numeric_column(h, h.column_index("mesh_mass"));
    const auto tm = numeric_column(h, h.column_index("total_mass"));
    Curve c;
    c.label = "";
    for (std::size_t i = 0; i < t.size(); ++i)
      if (std::isfinite(t[i]) && std::isfinite(mm[i]) && tm[i] > 0) c.x.push_back(t[i]), c.y.push_back(mm[i] / tm[i] - 1);
    if (!c.x.empty()) {
      PlotSpec spec;
      spec.title = "Mass of the mesh relative to the particle mass";
      spec.xlabel = "time t [s]";
      spec.ylabel = "mesh_mass / total_mass - 1";
      spec.curves.push_back(c);
      w.plot("mesh_mass_error", spec, "Remeshing mass error mesh_mass / total_mass − 1");
    }
  }
  if (has_column(h, "newton_iterations"))
    history_plot(w, h, "newton_iterations", "Newton iterations per increment", "iterations",
                 {"newton_iterations"}, {""}, false, "points");
  {  // support reactions bc<k>_fx/_fy
    std::vector<std::string> cols;
    for (const auto& c : h.columns)
      if (c.size() > 5 && c.compare(0, 2, "bc") == 0 &&
          (c.compare(c.size() - 3, 3, "_fx") == 0 || c.compare(c.size() - 3, 3, "_fy") == 0) &&
          std::all_of(c.begin() + 2, c.end() - 3, [](char ch) { return std::isdigit(static_cast<unsigned char>(ch)); }))
        cols.push_back(c);
    for (const auto& c : cols) used.insert(c);
    history_plot(w, h, "reactions", "Support reactions (force of the support on the body)", "force [N]", cols, cols, true);
  }
  {  // tool forces <tool>_fx/_fy
    std::vector<std::string> cols;
    if (resolved.is_object() && resolved.contains("tools") && resolved["tools"].is_array()) {
      for (const auto& t : resolved["tools"])
        if (t.is_object() && t.contains("name") && t["name"].is_string())
          for (const char* comp : {"_fx", "_fy"})
            if (has_column(h, t["name"].get<std::string>() + comp)) cols.push_back(t["name"].get<std::string>() + comp);
    } else {
      for (const auto& c : h.columns)
        if (!used.count(c) && c.size() > 3 &&
            (c.compare(c.size() - 3, 3, "_fx") == 0 || c.compare(c.size() - 3, 3, "_fy") == 0))
          cols.push_back(c);
    }
    for (const auto& c : cols) used.insert(c);
    history_plot(w, h, "tool_forces", "Tool forces (force of each tool on the bodies)", "force [N]", cols, cols, false);
    // Work of each tool on the bodies (<tool>_work; the press energy of a punch).
    std::vector<std::string> work;
    if (resolved.is_object() && resolved.contains("tools") && resolved["tools"].is_array())
      for (const auto& t : resolved["tools"])
        if (t.is_object() && t.contains("name") && t["name"].is_string() &&
            has_column(h, t["name"].get<std::string>() + "_work"))
          work.push_back(t["name"].get<std::string>() + "_work");
    for (const auto& c : work) used.insert(c);
    history_plot(w, h, "tool_work", "Work done by each tool on the bodies", "work [N mm]", work,
                 work, false);
  }
  {
    const auto c = present({"contact_elements", "active_contacts", "sliding_contacts", "contact_overlaps"});
    history_plot(w, h, "contact", "Contact interface elements", "elements", c, c, true);
    const auto p = present({"max_penetration_over_h"});
    history_plot(w, h, "penetration", "Largest contact penetration / local spacing h", "penetration / h", p, p, true);
  }
  // Probes, one plot per quantity.
  if (resolved.is_object() && resolved.contains("output") && resolved["output"].is_object() &&
      resolved["output"].contains("probes") && resolved["output"]["probes"].is_array()) {
    std::map<std::string, std::vector<std::string>> by_quantity;
    for (const auto& p : resolved["output"]["probes"])
      if (p.is_object() && p.contains("name") && p["name"].is_string() && has_column(h, p["name"])) {
        by_quantity[p.value("quantity", std::string("value"))].push_back(p["name"]);
        used.insert(p["name"].get<std::string>());
      }
    for (const auto& [q, cols] : by_quantity)
      history_plot(w, h, "probes_" + q, "Probes: " + q, q, cols, cols, false);
  }
  // Everything else: region quantities `<region>_<quantity>`, grouped by quantity.
  std::vector<std::string> rest;
  for (const auto& c : h.columns)
    if (!used.count(c)) rest.push_back(c);
  for (const ColumnGroup& g : group_by_suffix(rest)) {
    const bool many = g.columns.size() > 1;
    history_plot(w, h, many ? "group_" + g.suffix : g.suffix,
                 many ? fmt::format("{} ({})", g.suffix, fmt::join(g.labels, ", ")) : g.suffix,
                 g.suffix, g.columns, many ? g.labels : std::vector<std::string>{""}, false);
  }
}

void requested_curves(Writer& w, const fs::path& dir, const ReportSpec& spec) {
  std::map<std::string, std::optional<CsvTable>> tables;
  for (std::size_t k = 0; k < spec.curves.size(); ++k) {
    const ReportCurve& rc = spec.curves[k];
    if (!tables.count(rc.file)) {
      std::vector<std::string> notes;
      tables[rc.file] = load_csv_or_note(dir / rc.file, notes);
      for (auto& n : notes) w.missing(rc.json_path + ": " + n);
    }
    const auto& t = tables[rc.file];
    if (!t) continue;
    PlotSpec ps;
    ps.title = plplot_literal(rc.title.empty() ? fmt::format("{} vs {}", fmt::join(rc.y, ", "), rc.x) : rc.title);
    ps.xlabel = plplot_literal(rc.xlabel.empty() ? rc.x : rc.xlabel);
    ps.ylabel = plplot_literal(rc.ylabel.empty() ? (rc.y.size() == 1 ? rc.y[0] : "") : rc.ylabel);
    ps.logy = rc.logy;
    std::vector<std::string> notes;
    for (std::size_t i = 0; i < rc.y.size(); ++i) {
      auto c = table_curve(*t, rc.x, rc.y[i], rc.labels.empty() ? (rc.y.size() == 1 ? "" : rc.y[i]) : rc.labels[i],
                           notes, rc.file);
      if (c) ps.curves.push_back(std::move(*c));
    }
    for (auto& n : notes) w.missing(rc.json_path + ": " + n);
    if (ps.curves.empty()) {
      w.md += fmt::format("*{}: nothing to draw (see Missing).*\n\n", markdown_escape(rc.title.empty() ? rc.json_path : rc.title));
      continue;
    }
    w.plot(rc.name.empty() ? (rc.title.empty() ? fmt::format("curve_{}", k) : rc.title) : rc.name, ps,
           rc.title.empty() ? fmt::format("{} against {}", fmt::join(rc.y, ", "), rc.x) : rc.title);
  }
}

// Frames of the run: from run.pvd, or the vtu/ folder (times read from each file's TimeValue).
std::vector<PvdEntry> run_frames(const fs::path& dir, std::vector<std::string>& missing) {
  if (fs::exists(dir / "run.pvd")) {
    try {
      return read_pvd((dir / "run.pvd").string());
    } catch (const std::exception& e) {
      missing.push_back(e.what());
    }
  }
  std::vector<PvdEntry> out;
  if (!fs::is_directory(dir / "vtu")) {
    missing.push_back("run.pvd and vtu/: not found (output.vtu off?), no field snapshots");
    return out;
  }
  missing.push_back("run.pvd: not found, frames taken from vtu/*.vtu");
  for (const auto& e : fs::directory_iterator(dir / "vtu"))
    if (e.path().extension() == ".vtu") {
      const double t = read_vtu_time(e.path().string());
      if (std::isfinite(t)) out.push_back({t, "vtu/" + e.path().filename().string()});
    }
  std::sort(out.begin(), out.end(), [](const PvdEntry& a, const PvdEntry& b) { return a.time < b.time; });
  return out;
}

void snapshots_section(Writer& w, const fs::path& dir, const ReportSpec& spec, const json& resolved) {
  if (!spec.snapshots_enabled) return;
  w.md += "## Field snapshots\n\n";
  const std::vector<PvdEntry> frames = run_frames(dir, w.res.missing);
  if (frames.empty()) {
    w.md += "No frames to show.\n\n";
    return;
  }
  std::vector<double> times;
  if (spec.snapshots.times) {
    times = *spec.snapshots.times;
  } else {
    const double t_end = frames.back().time;
    for (double f : {0.0, 0.25, 0.5, 0.75, 1.0}) times.push_back(f * t_end);
  }
  // Nearest frame to each time (the earlier one on a tie), in time order, each once.
  std::vector<std::size_t> picked;
  std::map<std::size_t, std::vector<double>> asked;
  for (double t : times) {
    std::size_t best = 0;
    for (std::size_t k = 1; k < frames.size(); ++k)
      if (std::abs(frames[k].time - t) < std::abs(frames[best].time - t)) best = k;
    if (!asked.count(best)) picked.push_back(best);
    asked[best].push_back(t);
  }
  std::sort(picked.begin(), picked.end());
  std::vector<VtuFrame> vtus;
  std::vector<std::size_t> ok_frames;
  for (std::size_t k : picked) {
    try {
      vtus.push_back(read_vtu((dir / frames[k].file).string()));
      ok_frames.push_back(k);
    } catch (const std::exception& e) {
      w.missing(e.what());
    }
  }
  if (vtus.empty()) {
    w.md += "No readable frame.\n\n";
    return;
  }
  // Tool nodes: `body` >= number of bodies (docs/output.md, point fields).
  const std::size_t n_bodies = resolved.is_object() && resolved.contains("bodies") && resolved["bodies"].is_array()
                                   ? resolved["bodies"].size() : 0;
  auto tool_index = [&](const VtuFrame& f, std::vector<double>& idx) {
    idx.assign(f.points.size(), -1.0);
    const auto b = f.point_fields.find("body");
    const auto m = f.point_fields.find("mass");
    for (std::size_t i = 0; i < f.points.size(); ++i) {
      if (b != f.point_fields.end() && n_bodies > 0) {
        const double v = b->second.values[i];
        if (v >= static_cast<double>(n_bodies)) idx[i] = v - static_cast<double>(n_bodies);
      } else if (m != f.point_fields.end() && m->second.values[i] == 0 && b != f.point_fields.end()) {
        idx[i] = b->second.values[i];  // tools by mass 0, grouped by their body value
      }
    }
  };
  std::vector<std::string> fields = spec.snapshots.fields;
  if (fields.empty())
    fields = {vtus.front().point_fields.count("density") ? "density" : "von_mises"};
  std::string table = "| field |";
  std::string rule = "|---|";
  for (std::size_t j = 0; j < vtus.size(); ++j) {
    const double t = frames[ok_frames[j]].time;
    std::string head = fmt::format("t = {:.4g} s", t);
    const auto& req = asked[ok_frames[j]];
    if (std::any_of(req.begin(), req.end(), [&](double r) { return !same_x(t, r); })) {
      std::vector<std::string> asked_text;
      for (double r : req) asked_text.push_back(fmt::format("{:.4g}", r));
      head += fmt::format(" (nearest frame to {} s)", fmt::join(asked_text, ", "));
    }
    table += " " + head + " |";
    rule += "---|";
  }
  table += "\n" + rule + "\n";
  bool any = false;
  for (const std::string& field : fields) {
    std::vector<std::vector<double>> values(vtus.size());
    std::vector<std::vector<double>> tools(vtus.size());
    bool present = true;
    for (std::size_t j = 0; j < vtus.size(); ++j) {
      if (!vtus[j].scalar(field, values[j])) present = false;
      tool_index(vtus[j], tools[j]);
    }
    if (!present) {
      std::vector<std::string> known;
      for (const auto& [name, f] : vtus.front().point_fields)
        if (f.n_components <= 3) known.push_back(name);
      w.missing(fmt::format("snapshot field '{}': not in the VTU frames (available: {})", field, json_reader::list(known)));
      continue;
    }
    // One colour range for all frames of a field, over body particles only.
    std::optional<std::array<double, 2>> range;
    if (auto it = spec.snapshots.ranges.find(field); it != spec.snapshots.ranges.end()) {
      range = it->second;
    } else {
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (std::size_t j = 0; j < vtus.size(); ++j)
        for (std::size_t i = 0; i < values[j].size(); ++i)
          if (tools[j][i] < 0 && std::isfinite(values[j][i])) lo = std::min(lo, values[j][i]), hi = std::max(hi, values[j][i]);
      if (lo < hi) range = std::array<double, 2>{lo, hi};
    }
    const auto fit = vtus.front().point_fields.find(field);
    const std::string shown_name = fit->second.n_components > 1 ? "|" + field + "|" : field;
    table += "| " + markdown_escape(shown_name) + " |";
    for (std::size_t j = 0; j < vtus.size(); ++j) {
      const VtuFrame& f = vtus[j];
      PngOptions opt;
      opt.width = spec.snapshots.width;
      opt.height = spec.snapshots.height;
      opt.show_mesh = spec.snapshots.show_mesh;
      opt.range = range;
      opt.title = fmt::format("{}   t = {:.4g} s", shown_name, f.time);
      opt.field_label = shown_name;
      // Tool outlines from the tool nodes (in outline order), closed as the case says.
      std::map<int, std::vector<Vec2>> lines;
      for (std::size_t i = 0; i < f.points.size(); ++i)
        if (tools[j][i] >= 0) lines[static_cast<int>(tools[j][i])].push_back(f.points[i]);
      for (auto& [k, line] : lines) {
        bool closed = true;
        if (resolved.is_object() && resolved.contains("tools") && resolved["tools"].is_array() &&
            k < static_cast<int>(resolved["tools"].size()))
          closed = resolved["tools"][k].value("closed", true);
        if (closed && line.size() > 2) line.push_back(line.front());
        opt.outlines.push_back(line);
      }
      std::vector<int32_t> free;
      for (int32_t v : f.vertex_cells)
        if (tools[j][v] < 0) free.push_back(v);
      std::vector<double> shown = values[j];
      for (std::size_t i = 0; i < shown.size(); ++i)
        if (tools[j][i] >= 0) shown[i] = kNaN;
      const std::string stem = fs::path(frames[ok_frames[j]].file).stem().string();
      const std::string name = w.unique_name(field + "_" + stem) + ".png";
      try {
        write_field_png((w.out_ / name).string(), f.points, f.triangles, shown, free, opt);
        w.res.pictures.push_back(name);
        table += " ![" + markdown_escape(shown_name) + fmt::format(" at t = {:.4g} s", f.time) + "](" + name + ") |";
        any = true;
      } catch (const std::exception& e) {
        w.missing(fmt::format("snapshot {}: {}", name, e.what()));
        table += " – |";
      }
    }
    table += "\n";
  }
  if (any) w.md += table + "\n";
  else w.md += "No snapshot could be drawn (see Missing).\n\n";
}

// Measured value of a column in a run folder: the last history row, else a summary.json scalar.
double run_value(const std::optional<CsvTable>& h, const json& summary, const std::string& column) {
  if (h && has_column(*h, column)) {
    const auto v = numeric_column(*h, h->column_index(column));
    for (auto it = v.rbegin(); it != v.rend(); ++it)
      if (std::isfinite(*it)) return *it;
  }
  if (summary.is_object() && summary.contains(column) && summary[column].is_number()) return summary[column].get<double>();
  return kNaN;
}

std::string difference_text(double measured, std::optional<double> reference) {
  if (!reference || !std::isfinite(measured)) return "–";
  if (*reference != 0) return fmt::format("{:+.3g} %", 100 * (measured - *reference) / std::abs(*reference));
  return fmt::format("{:+.4g}", measured - *reference);
}

// `sweep_x`: the value of the sweep variable when the run is a case of a sweep; rows that name
// another x are then left out.
void run_tables(Writer& w, const ReportSpec& spec, const std::optional<CsvTable>& h, const json& summary,
                std::optional<double> sweep_x) {
  for (std::size_t k = 0; k < spec.tables.size(); ++k) {
    const ReportTable& t = spec.tables[k];
    std::string rows;
    for (const ReportTableRow& r : t.rows) {
      if (r.x && sweep_x && !same_x(*sweep_x, *r.x)) continue;
      const double v = run_value(h, summary, r.column);
      if (!std::isfinite(v)) w.missing(fmt::format("report.tables[{}]: column '{}' not in history.csv or summary.json", k, r.column));
      rows += fmt::format("| {} | `{}` | {} | {} | {} |\n", markdown_escape(r.label), r.column,
                          std::isfinite(v) ? number_text(v) : "missing",
                          r.reference ? number_text(*r.reference) : "–", difference_text(v, r.reference));
    }
    if (rows.empty()) continue;  // every row is about another case of the sweep
    w.md += "### " + markdown_escape(t.title.empty() ? fmt::format("Table {}", k + 1) : t.title) + "\n\n";
    w.md += "| quantity | column | measured | reference | difference |\n|---|---|---|---|---|\n" + rows + "\n";
  }
}

void missing_section(Writer& w) {
  w.md += "## Missing\n\n";
  if (w.res.missing.empty()) {
    w.md += "Nothing: every requested column, file and picture was found and drawn.\n";
    return;
  }
  for (const auto& m : w.res.missing) w.md += "- " + markdown_escape(m) + "\n";
}

bool is_run_dir(const fs::path& d) {
  return fs::exists(d / "summary.json") || fs::exists(d / "history.csv") || fs::exists(d / "case.resolved.json");
}
bool is_sweep_dir(const fs::path& d) { return fs::exists(d / "sweep.csv") || fs::exists(d / "sweep.json"); }

void write_markdown(const fs::path& p, const std::string& text) {
  write_text_atomic(p.string(), text);
}

ReportResult run_report(const fs::path& dir, const fs::path& out, const std::string& heading_note,
                        std::optional<double> sweep_x = std::nullopt) {
  fs::create_directories(out);
  Writer w(out);
  const json summary = load_json_or_note(dir / "summary.json", w.res.missing, true);
  const json resolved = load_json_or_note(dir / "case.resolved.json", w.res.missing, true);
  const ReportSpec spec = spec_or_note(resolved.is_object() && resolved.contains("report") ? resolved["report"] : json(),
                                       w.res.missing);
  std::string title = spec.title;
  if (title.empty() && resolved.is_object()) title = resolved.value("title", std::string());
  if (title.empty() && summary.is_object()) title = summary.value("title", std::string());
  w.md += "# Report: " + markdown_escape(title.empty() ? dir.filename().string() : title) + "\n\n";
  w.md += "Run folder: `" + dir.string() + "`" + heading_note + ". Files: [summary.json](" +
          fs::relative(dir / "summary.json", out).generic_string() + "), [history.csv](" +
          fs::relative(dir / "history.csv", out).generic_string() + "), [case.resolved.json](" +
          fs::relative(dir / "case.resolved.json", out).generic_string() + ").\n\n";
  summary_section(w, summary);
  const std::optional<CsvTable> h = load_csv_or_note(dir / "history.csv", w.res.missing);
  w.md += "## Curves\n\n";
  if (h && h->rows.empty()) w.md += "`history.csv` has no rows (no increment converged).\n\n";
  if (h && !h->rows.empty() && !has_column(*h, "time")) w.missing("history.csv: no column 'time'");
  if (h && !h->rows.empty() && has_column(*h, "time")) {
    if (spec.default_curves) default_curves(w, *h, resolved);
  }
  if (!spec.curves.empty()) requested_curves(w, dir, spec);
  snapshots_section(w, dir, spec, resolved);
  if (!spec.tables.empty()) {
    const std::size_t before = w.md.size();
    w.md += "## Tables\n\n";
    const std::size_t after = w.md.size();
    run_tables(w, spec, h, summary, sweep_x);
    if (w.md.size() == after) w.md.resize(before);  // no table applies to this case
  }
  missing_section(w);
  w.res.markdown = (out / "report.md").string();
  write_markdown(out / "report.md", w.md);
  return w.res;
}

// ---------------------------------------------------------------- sweep report

void sweep_plot(Writer& w, const CsvTable& t, const ReportSweepPlot& sp, const std::string& x,
                std::vector<std::string>& notes) {
  auto c = table_curve(t, x, sp.y, sp.label.empty() ? "computed" : sp.label, notes, "sweep.csv");
  if (!c) {
    w.md += fmt::format("*{}: nothing to draw (see Missing).*\n\n", markdown_escape(sp.title.empty() ? sp.y : sp.title));
    return;
  }
  sort_curve_by_x(*c);
  c->style = "line+points";
  PlotSpec ps;
  ps.title = plplot_literal(sp.title.empty() ? sp.y + " vs " + x : sp.title);
  ps.xlabel = plplot_literal(sp.xlabel.empty() ? x : sp.xlabel);
  ps.ylabel = plplot_literal(sp.ylabel.empty() ? sp.y : sp.ylabel);
  ps.curves.push_back(*c);
  // Reference bands as I-shaped bars at their x, between min and max; an open end has no cap
  // and runs to the edge of the frame, whose y range covers the data and every band bound.
  double xlo = *std::min_element(c->x.begin(), c->x.end()), xhi = *std::max_element(c->x.begin(), c->x.end());
  double ylo = *std::min_element(c->y.begin(), c->y.end()), yhi = *std::max_element(c->y.begin(), c->y.end());
  for (const ReportBand& b : sp.bands) {
    xlo = std::min(xlo, b.x), xhi = std::max(xhi, b.x);
    for (const auto& v : {b.min, b.max})
      if (v) ylo = std::min(ylo, *v), yhi = std::max(yhi, *v);
  }
  const double xspan = xhi > xlo ? xhi - xlo : std::max(1.0, std::abs(xlo));
  const double yspan = yhi > ylo ? yhi - ylo : std::max(1e-12, 0.1 * std::abs(ylo));
  const double y0 = ylo - 0.08 * yspan, y1 = yhi + 0.08 * yspan;
  const double cap = 0.015 * xspan;
  for (std::size_t k = 0; k < sp.bands.size(); ++k) {
    const ReportBand& b = sp.bands[k];
    const double lo = b.min ? *b.min : y0, hi = b.max ? *b.max : y1;
    Curve bar;
    bar.label = k == 0 ? plplot_literal(sp.band_label) : "";
    bar.colour = 1;
    if (b.min) bar.x.insert(bar.x.end(), {b.x - cap, b.x + cap, b.x}), bar.y.insert(bar.y.end(), {lo, lo, lo});
    else bar.x.push_back(b.x), bar.y.push_back(lo);
    if (b.max) bar.x.insert(bar.x.end(), {b.x, b.x - cap, b.x + cap}), bar.y.insert(bar.y.end(), {hi, hi, hi});
    else bar.x.push_back(b.x), bar.y.push_back(hi);
    ps.curves.push_back(bar);
  }
  ps.range = std::array<double, 4>{xlo - 0.05 * xspan, xhi + 0.05 * xspan, y0, y1};
  std::string caption = (sp.title.empty() ? sp.y + " against " + x : sp.title);
  if (!sp.bands.empty()) caption += "; bars: " + sp.band_label;
  w.plot(sp.name.empty() ? "sweep_" + sp.y : sp.name, ps, caption);
  // The numbers next to the picture.
  if (!sp.bands.empty()) {
    w.md += fmt::format("| {} | {} | {} range | inside |\n|---|---|---|---|\n", markdown_escape(x), markdown_escape(sp.y), markdown_escape(sp.band_label));
    for (const ReportBand& b : sp.bands) {
      double v = kNaN;
      for (std::size_t i = 0; i < c->x.size(); ++i)
        if (same_x(c->x[i], b.x)) v = c->y[i];
      const bool inside = std::isfinite(v) && (!b.min || v >= *b.min) && (!b.max || v <= *b.max);
      w.md += fmt::format("| {} | {} | {} … {} | {} |\n", number_text(b.x), std::isfinite(v) ? number_text(v) : "no value",
                          b.min ? number_text(*b.min) : "", b.max ? number_text(*b.max) : "",
                          std::isfinite(v) ? (inside ? "yes" : "**no**") : "–");
    }
    w.md += "\n";
  }
}

// What a sweep folder provides: its table, variables, case labels and report section.
struct SweepInputs {
  json sj;                                // sweep.json (null when missing)
  std::optional<CsvTable> t;              // sweep.csv
  std::vector<std::string> variables;     // sweep variables, first one on the x axis
  std::vector<std::string> labels;        // case labels, in table order
  ReportSpec spec;
  std::string name;
};

// Reads sweep.json and sweep.csv; the report section is that kept in sweep.json, else that of
// the first case. Missing files are noted in the writer.
SweepInputs read_sweep_inputs(const fs::path& dir, Writer& w) {
  SweepInputs in;
  in.sj = load_json_or_note(dir / "sweep.json", w.res.missing, true);
  in.t = load_csv_or_note(dir / "sweep.csv", w.res.missing);
  const json& sj = in.sj;
  const std::optional<CsvTable>& t = in.t;
  std::vector<std::string>& variables = in.variables;
  if (sj.is_object() && sj.contains("variable_order") && sj["variable_order"].is_array())
    for (const auto& v : sj["variable_order"])
      if (v.is_string()) variables.push_back(v);
  if (variables.empty() && t && t->columns.size() > 1 && t->columns[0] == "case") variables.push_back(t->columns[1]);
  json report = sj.is_object() && sj.contains("report") ? sj["report"] : json();
  std::vector<std::string>& labels = in.labels;
  if (t && has_column(*t, "case"))
    for (const auto& row : t->rows) labels.push_back(row[t->column_index("case")]);
  else if (sj.is_object() && sj.contains("cases") && sj["cases"].is_array())
    for (const auto& c : sj["cases"]) labels.push_back(c.value("label", std::string()));
  if (report.is_null() && !labels.empty()) {
    std::vector<std::string> ignore;
    const json r = load_json_or_note(dir / labels[0] / "case.resolved.json", ignore, false);
    if (r.is_object() && r.contains("report")) report = r["report"];
  }
  in.spec = spec_or_note(report, w.res.missing);
  in.name = sj.is_object() ? sj.value("name", dir.filename().string()) : dir.filename().string();
  return in;
}

// Per-case reports in sub-folders of out; returns the link to each case's report.md.
std::map<std::string, std::string> sweep_case_reports(Writer& w, const fs::path& dir, const fs::path& out,
                                                      const SweepInputs& in) {
  std::map<std::string, std::string> case_links;
  const std::optional<CsvTable>& t = in.t;
  const std::vector<std::string>& variables = in.variables;
  for (const std::string& label : in.labels) {
    if (label.empty() || !is_run_dir(dir / label)) {
      w.missing("case " + label + ": no run folder");
      continue;
    }
    std::optional<double> x;
    if (t && !variables.empty() && has_column(*t, variables[0]) && has_column(*t, "case"))
      for (const auto& row : t->rows)
        if (row[t->column_index("case")] == label) x = to_number(row[t->column_index(variables[0])]);
    const ReportResult r = run_report(dir / label, out / label, " (case of the sweep `" + in.name + "`)", x);
    for (const auto& p : r.pictures) w.res.pictures.push_back(label + "/" + p);
    for (const auto& m : r.missing) w.res.missing.push_back(label + ": " + m);
    case_links[label] = label + "/report.md";
  }
  return case_links;
}

// Table of the cases: label (linked to its report), variables, run columns and plotted values.
void sweep_cases_table(Writer& w, const CsvTable& t, const SweepInputs& in,
                       std::map<std::string, std::string>& case_links) {
  std::vector<std::string> cols = {"case"};
  for (const auto& v : in.variables) cols.push_back(v);
  std::vector<std::string> run_cols = sweep_run_columns();
  run_cols.insert(run_cols.end(), {"increments", "cutbacks"});
  for (const std::string& c : run_cols)
    if (has_column(t, c)) cols.push_back(c);
  for (const auto& sp : in.spec.sweep_plots)
    if (has_column(t, sp.y) && std::find(cols.begin(), cols.end(), sp.y) == cols.end()) cols.push_back(sp.y);
  w.md += "|";
  for (const auto& c : cols) w.md += " " + markdown_escape(c) + " |";
  w.md += "\n|";
  for (std::size_t i = 0; i < cols.size(); ++i) w.md += "---|";
  w.md += "\n";
  for (const auto& row : t.rows) {
    w.md += "|";
    for (const auto& c : cols) {
      if (!has_column(t, c)) {
        w.md += " – |";
        continue;
      }
      std::string v = row[t.column_index(c)];
      const double d = to_number(v);
      if (std::isfinite(d) && v.size() > 8) v = number_text(d);
      if (c == "case" && case_links.count(v)) v = "[" + v + "](" + case_links[v] + ")";
      w.md += " " + markdown_escape(v) + " |";
    }
    w.md += "\n";
  }
  w.md += "\n";
}

// Default plots against the sweep variable: wall time, then every other numeric column of the
// cases grouped by quantity.
void default_sweep_plots(Writer& w, const CsvTable& t, const std::vector<std::string>& variables,
                         std::vector<std::string>& notes) {
  ReportSweepPlot wall;
  wall.y = "wall_s";
  wall.title = "Wall time per case";
  wall.ylabel = "wall time [s]";
  sweep_plot(w, t, wall, variables[0], notes);
  std::vector<std::string> rest;
  for (const auto& c : t.columns) {
    if (kBaseColumns.count(c) || kRunKeys.count(c) || c.rfind("summary_", 0) == 0 ||
        std::find(variables.begin(), variables.end(), c) != variables.end())
      continue;
    const auto v = numeric_column(t, t.column_index(c));
    if (std::any_of(v.begin(), v.end(), [](double d) { return std::isfinite(d); })) rest.push_back(c);
  }
  for (const ColumnGroup& g : group_by_suffix(rest)) {
    PlotSpec ps;
    ps.title = plplot_literal("final " + g.suffix + " vs " + variables[0]);
    ps.xlabel = plplot_literal(variables[0]);
    ps.ylabel = plplot_literal(g.suffix);
    for (std::size_t i = 0; i < g.columns.size(); ++i) {
      auto c = table_curve(t, variables[0], g.columns[i], g.columns.size() > 1 ? g.labels[i] : "", notes, "sweep.csv");
      if (!c) continue;
      sort_curve_by_x(*c);
      c->style = "line+points";
      ps.curves.push_back(*c);
    }
    if (!ps.curves.empty())
      w.plot("sweep_" + g.suffix, ps,
             fmt::format("final value of {} against {}", fmt::join(g.columns, ", "), variables[0]));
  }
}

// Plots against the sweep variable: those of the report section, else the defaults.
void sweep_plots_section(Writer& w, const SweepInputs& in) {
  w.md += "## Against the sweep variable\n\n";
  const std::optional<CsvTable>& t = in.t;
  const std::vector<std::string>& variables = in.variables;
  if (t && !variables.empty()) {
    std::vector<std::string> notes;
    if (!in.spec.sweep_plots.empty()) {
      for (const auto& sp : in.spec.sweep_plots) {
        std::vector<std::string> n;
        sweep_plot(w, *t, sp, sp.x.empty() ? variables[0] : sp.x, n);
        for (auto& m : n) notes.push_back(sp.json_path + ": " + m);
      }
    } else {
      default_sweep_plots(w, *t, variables, notes);
    }
    for (auto& n : notes) w.missing(n);
  } else {
    w.md += "No sweep table or variable.\n\n";
  }
}

// One table of measured vs reference values; rows without a column or a matching case say so.
void sweep_reference_table(Writer& w, const SweepInputs& in, std::size_t k) {
  const std::optional<CsvTable>& t = in.t;
  const std::vector<std::string>& variables = in.variables;
  const ReportTable& tb = in.spec.tables[k];
  w.md += "### " + markdown_escape(tb.title.empty() ? fmt::format("Table {}", k + 1) : tb.title) + "\n\n";
  w.md += "| quantity | case | measured | reference | difference |\n|---|---|---|---|---|\n";
  for (const ReportTableRow& r : tb.rows) {
    if (!t) break;
    if (!has_column(*t, r.column)) {
      w.missing(fmt::format("report.tables[{}]: column '{}' not in sweep.csv", k, r.column));
      w.md += fmt::format("| {} | – | missing | {} | – |\n", markdown_escape(r.label), r.reference ? number_text(*r.reference) : "–");
      continue;
    }
    bool matched = false;
    for (const auto& row : t->rows) {
      const double xv = variables.empty() ? kNaN : to_number(row[t->column_index(variables[0])]);
      if (r.x && !same_x(xv, *r.x)) continue;
      matched = true;
      const double v = to_number(row[t->column_index(r.column)]);
      w.md += fmt::format("| {} | {} | {} | {} | {} |\n", markdown_escape(r.label), markdown_escape(row[0]),
                          std::isfinite(v) ? number_text(v) : "missing",
                          r.reference ? number_text(*r.reference) : "–", difference_text(v, r.reference));
    }
    if (!matched) {
      w.missing(fmt::format("report.tables[{}]: no case with {} = {}", k, variables.empty() ? "x" : variables[0], number_text(*r.x)));
      w.md += fmt::format("| {} | {} = {} | no such case | {} | – |\n", markdown_escape(r.label),
                          variables.empty() ? "x" : variables[0], number_text(*r.x),
                          r.reference ? number_text(*r.reference) : "–");
    }
  }
  w.md += "\n";
}

ReportResult sweep_report(const fs::path& dir, const fs::path& out) {
  fs::create_directories(out);
  Writer w(out);
  const SweepInputs in = read_sweep_inputs(dir, w);
  const std::vector<std::string>& variables = in.variables;
  w.res.sweep = true;
  w.md += "# Sweep report: " + markdown_escape(in.spec.title.empty() ? in.name : in.spec.title) + "\n\n";
  w.md += fmt::format("Sweep folder: `{}`; sweep variable(s): {}. Combined table: [sweep.csv]({}), [sweep.md]({}).\n\n",
                      dir.string(), variables.empty() ? "unknown" : "`" + fmt::format("{}", fmt::join(variables, "`, `")) + "`",
                      fs::relative(dir / "sweep.csv", out).generic_string(),
                      fs::relative(dir / "sweep.md", out).generic_string());
  // Per-case reports first (their pictures live in sub-folders), so the table can link them.
  std::map<std::string, std::string> case_links;
  if (in.spec.case_reports) case_links = sweep_case_reports(w, dir, out, in);
  w.md += "## Cases\n\n";
  if (in.t) sweep_cases_table(w, *in.t, in, case_links);
  sweep_plots_section(w, in);
  // Measured vs reference.
  if (!in.spec.tables.empty()) {
    w.md += "## Tables\n\n";
    for (std::size_t k = 0; k < in.spec.tables.size(); ++k) sweep_reference_table(w, in, k);
  }
  if (!case_links.empty()) {
    w.md += "## Case reports\n\n";
    for (const auto& label : in.labels)
      if (case_links.count(label)) w.md += "- [" + label + "](" + case_links[label] + ")\n";
    w.md += "\n";
  }
  missing_section(w);
  w.res.markdown = (out / "report.md").string();
  write_markdown(out / "report.md", w.md);
  return w.res;
}

}  // namespace

ReportResult write_report(const std::string& dir_text, const std::string& out_text) {
  const fs::path dir(dir_text);
  if (!fs::is_directory(dir)) throw InputError(dir_text + ": no such folder");
  const fs::path out = out_text.empty() ? dir / "report" : fs::path(out_text);
  if (is_sweep_dir(dir)) return sweep_report(dir, out);
  if (is_run_dir(dir)) return run_report(dir, out, "");
  throw InputError(dir_text + ": neither a run folder (no summary.json, history.csv or "
                   "case.resolved.json) nor a sweep folder (no sweep.csv or sweep.json)");
}

}  // namespace pfem
