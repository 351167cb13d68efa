// x-y curve plots written as PNG (PLplot, cairo driver), and the small CSV reader that feeds them
// from the tables the validation tests and the driver write (history.csv, ur_vs_r_*.csv, ...).
#pragma once
#include "pfem/common/types.hpp"

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace pfem {

// One curve. Text (labels, titles) goes to PLplot as is: UTF-8 is fine, '#' starts a PLplot
// escape (#u / #d super/subscript, #gr Greek r, ...), "##" is a literal '#'.
struct Curve {
  std::string label;                 // legend entry; curves with an empty label are not listed
  std::vector<double> x, y;          // same length, at least one point, finite values
  std::string style = "line";        // "line", "points" or "line+points"
  int colour = -1;                   // index into the built-in palette of 10; -1: by curve order
};

struct PlotSpec {
  std::string title, xlabel, ylabel;
  std::vector<Curve> curves;
  bool logx = false, logy = false;   // log axes need strictly positive data
  // Axis limits xmin, xmax, ymin, ymax in data units; a NaN entry is chosen from the data.
  std::optional<std::array<double, 4>> range;
  int width = 900, height = 650;     // pixels
};

// s as literal PLplot text: every '#' doubled.
std::string plplot_literal(const std::string& s);

// Draws the curves with a framed box, ticks, a light grid, axis labels, title and a legend that
// is put in the corner of the plot where it covers the least data (below the plot if every corner
// is crowded). Each call uses its own PLplot stream and restores the caller's current stream, so
// it leaves no plotting state behind; calls from several threads are serialised.
// Throws std::runtime_error for an unusable spec (no curve, an empty curve, mismatched x/y,
// non-finite values, non-positive values on a log axis, bad range or size, unknown style) or if
// the file cannot be written; the spec is checked completely before anything is drawn.
void write_curve_png(const std::string& path, const PlotSpec& spec);

// Indices of the curves that the legend lists, in curve order: those with a non-empty label.
std::vector<std::size_t> legend_entries(const PlotSpec& spec);

// A CSV table: one header row of column names, then rows of fields. Fields are separated by
// commas; a field may be quoted ("a, b" or "say ""hi""", line breaks allowed inside quotes).
// Unquoted fields are trimmed of surrounding blanks; blank lines and lines starting with '#'
// are skipped; CRLF line ends are accepted.
struct CsvTable {
  std::string path;                          // as given, for messages
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;  // every row has columns.size() fields
  std::vector<int> line_of_row;              // 1-based line in the file where each row starts

  // Index of the named column; throws InputError naming the file and listing the columns.
  std::size_t column_index(const std::string& name) const;
};

// Throws InputError if the file cannot be read, has no header, a duplicate or empty column
// name, an unterminated quote, or a row whose field count differs from the header's.
CsvTable read_csv_table(const std::string& path);

// Curve of column ycol against column xcol. A row where either cell is empty (or "nan") is
// skipped; any other cell that is not a finite number throws InputError naming the file, line
// and column. Without a label (nullopt) the curve is labelled "<file name>:<ycol>"; a given label
// is used as is, so an empty one keeps the curve out of the legend.
Curve curve_from_csv(const CsvTable& table, const std::string& xcol, const std::string& ycol,
                     const std::optional<std::string>& label = std::nullopt);

// Reorders the points of a curve by increasing x (stable: equal x keep their order).
void sort_curve_by_x(Curve& curve);

// Reads a JSON plot description (`pfem plot --spec`, docs/plotting.md) and the CSV files it
// names (relative paths are relative to the spec's folder). Throws InputError naming the spec
// file and the key at fault, for a bad spec or an unusable CSV file or column.
PlotSpec read_plot_spec(const std::string& spec_path);

}  // namespace pfem
