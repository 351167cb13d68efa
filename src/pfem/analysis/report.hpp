// `pfem report`: a markdown page with PNG pictures of a finished run folder (run summary, curves
// of history.csv, field snapshots read back from the VTU frames) or of a sweep folder (the
// combined table, columns against the sweep variable with reference bands, measured vs reference
// tables). What is drawn is driven by the case's `report` section (docs/report.md) plus defaults,
// so new history.csv columns (`<region>_<quantity>`) are plotted without code changes.
#pragma once
#include "pfem/common/types.hpp"
#include "pfem/io/vtu_reader.hpp"  // VtuFrame, read_vtu, read_pvd: the run's files read back

#include <nlohmann/json.hpp>

#include <array>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace pfem {

// ---------------------------------------------------------------- the `report` section

struct ReportCurve {
  std::string json_path;
  std::string name;                          // PNG file stem
  std::string title, xlabel, ylabel;
  std::string file = "history.csv";          // table, relative to the run folder
  std::string x = "time";
  std::vector<std::string> y;
  std::vector<std::string> labels;           // one per y, default the column names
  bool logy = false;
};

struct ReportSnapshots {
  std::optional<std::vector<double>> times;  // default: end time x {0, 1/4, 1/2, 3/4, 1}
  std::vector<std::string> fields;           // default: density if present, else von_mises
  std::map<std::string, std::array<double, 2>> ranges;  // fixed colour ranges per field
  int width = 640, height = 500;
  bool show_mesh = false;
};

struct ReportBand {
  double x = 0;
  std::optional<double> min, max;            // reference interval at x (one may be open)
};

struct ReportSweepPlot {
  std::string json_path;
  std::string y;                             // sweep.csv column
  std::string x;                             // default: the (first) sweep variable
  std::string label, title, xlabel, ylabel, name;
  std::string band_label = "reference";
  std::vector<ReportBand> bands;
};

struct ReportTableRow {
  std::string label, column;
  std::optional<double> reference;
  std::optional<double> x;                   // sweep: only the case whose variable equals x
};

struct ReportTable {
  std::string title;
  std::vector<ReportTableRow> rows;
};

struct ReportSpec {
  std::string title;                         // default: the case's title
  bool default_curves = true;                // energies, forces, contact, probes, column groups
  std::vector<ReportCurve> curves;
  ReportSnapshots snapshots;
  bool snapshots_enabled = true;
  std::vector<ReportSweepPlot> sweep_plots;
  std::vector<ReportTable> tables;
  bool case_reports = true;                  // sweep: also a report per case
};

// Reads and checks a `report` section (null or absent: all defaults). Throws InputError naming
// the path, e.g. "report.snapshots.times[1]: expected a number, got string".
ReportSpec parse_report_spec(const nlohmann::json& report);

// ---------------------------------------------------------------- writing the report

struct ReportResult {
  std::string markdown;                      // path of report.md
  std::vector<std::string> pictures;         // PNG files written (paths relative to the report)
  std::vector<std::string> missing;          // what was asked for (or expected) but not found
  bool sweep = false;
};

// Writes out_dir/report.md and the pictures (out_dir empty: DIR/report). DIR must be a run folder
// (summary.json, history.csv or case.resolved.json) or a sweep folder (sweep.csv or sweep.json);
// otherwise InputError. Everything else that is missing or unusable is listed in the report (and
// in ReportResult::missing), never fatal.
ReportResult write_report(const std::string& dir, const std::string& out_dir = "");

}  // namespace pfem
