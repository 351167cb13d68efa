// Curve plots with the PLplot C API (pngcairo device), and a small CSV reader.
//
// PLplot ends the process (plexit) on some errors and prompts on stdin when it cannot open its
// output file, so everything that could go wrong is checked here before a stream is created:
// the spec is validated and the output file is opened once by us. The axes are laid out by hand
// (our own "nice" ticks and label strings) rather than by plbox's automatic labelling, which
// lets us size the margins for the labels and choose a legend position that avoids the data.
#include "pfem/io/curve_plot.hpp"

#ifdef PFEM_HAVE_PLPLOT
#include <plplot.h>
#endif

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <numeric>
#include <sstream>
#include <stdexcept>

namespace pfem {
namespace {

// ---------------------------------------------------------------------------------------------
// Text helpers

bool is_blank(char c) { return c == ' ' || c == '\t'; }

std::string trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && (is_blank(s[b]) || s[b] == '\r')) ++b;
  while (e > b && (is_blank(s[e - 1]) || s[e - 1] == '\r')) --e;
  return s.substr(b, e - b);
}

// ---------------------------------------------------------------------------------------------
// Validation (before any PLplot call)

const char* const kStyles[] = {"line", "points", "line+points"};

bool valid_style(const std::string& s) {
  return std::find(std::begin(kStyles), std::end(kStyles), s) != std::end(kStyles);
}

std::string curve_name(const PlotSpec& spec, std::size_t i) {
  const auto& label = spec.curves[i].label;
  return label.empty() ? fmt::format("curve {}", i + 1) : fmt::format("curve {} ('{}')", i + 1, label);
}

void validate(const std::string& path, const PlotSpec& spec) {
  if (path.empty()) throw std::runtime_error("plot: empty output file name");
  if (path == "-") throw std::runtime_error("plot: output must be a file, not '-'");
  if (spec.width < 100 || spec.width > 10000 || spec.height < 100 || spec.height > 10000)
    throw std::runtime_error(fmt::format("plot: size {}x{} pixels is outside 100..10000",
                                         spec.width, spec.height));
  if (spec.curves.empty()) throw std::runtime_error("plot: no curves to draw");
  for (std::size_t i = 0; i < spec.curves.size(); ++i) {
    const Curve& c = spec.curves[i];
    if (c.x.size() != c.y.size())
      throw std::runtime_error(fmt::format("plot: {} has {} x values but {} y values",
                                           curve_name(spec, i), c.x.size(), c.y.size()));
    if (c.x.empty()) throw std::runtime_error(fmt::format("plot: {} has no points", curve_name(spec, i)));
    if (!valid_style(c.style))
      throw std::runtime_error(fmt::format(
          "plot: {} has style '{}' (expected line, points or line+points)", curve_name(spec, i),
          c.style));
    if (c.colour < -1)
      throw std::runtime_error(fmt::format("plot: {} has colour {} (expected -1 or >= 0)",
                                           curve_name(spec, i), c.colour));
    for (std::size_t k = 0; k < c.x.size(); ++k) {
      for (int axis = 0; axis < 2; ++axis) {
        const double v = axis == 0 ? c.x[k] : c.y[k];
        const char* name = axis == 0 ? "x" : "y";
        if (!std::isfinite(v))
          throw std::runtime_error(fmt::format("plot: {} point {}: {} = {} is not finite",
                                               curve_name(spec, i), k + 1, name, v));
        if ((axis == 0 ? spec.logx : spec.logy) && v <= 0)
          throw std::runtime_error(fmt::format(
              "plot: {} point {}: {} = {} cannot be shown on a logarithmic axis",
              curve_name(spec, i), k + 1, name, v));
      }
    }
  }
  if (spec.range) {
    const auto& r = *spec.range;
    for (int axis = 0; axis < 2; ++axis) {
      const double lo = r[2 * axis], hi = r[2 * axis + 1];
      const char* name = axis == 0 ? "x" : "y";
      const bool log = axis == 0 ? spec.logx : spec.logy;
      for (double v : {lo, hi}) {
        if (std::isinf(v))
          throw std::runtime_error(fmt::format("plot: {} range limit {} is not finite", name, v));
        if (log && !std::isnan(v) && v <= 0)
          throw std::runtime_error(
              fmt::format("plot: {} range limit {} is not positive (log axis)", name, v));
      }
      if (!std::isnan(lo) && !std::isnan(hi) && !(lo < hi))
        throw std::runtime_error(fmt::format("plot: {} range [{}, {}] is empty", name, lo, hi));
    }
  }
}

#ifdef PFEM_HAVE_PLPLOT

// ---------------------------------------------------------------------------------------------
// Text measures

// Estimated width of a PLplot string in units of the character height, a little on the wide side
// (PLplot's own measure, plstrl, is not exported): escapes (#u, #d, ...) take no room, UTF-8
// continuation bytes are not counted, super- and subscripts are smaller. The per-glyph widths
// were measured on pngcairo renderings with the default sans font (DejaVu Sans).
double text_width_chars(const std::string& s) {
  double w = 0, scale = 1;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c == '#' && i + 1 < s.size() && s[i + 1] != '#') {
      const char e = s[i + 1];
      if (e == 'u' || e == 'd') scale = scale < 1 ? 1 : 0.7;
      if (e == 'g') ++i;  // Greek letter: the next character is the letter itself
      ++i;
      continue;
    }
    if (c == '#') ++i;                 // "##" is one '#'
    if ((c & 0xC0) == 0x80) continue;  // UTF-8 continuation byte
    double g = 0.78;  // digits and most lower-case letters
    if (c >= 'A' && c <= 'Z') g = 0.9;
    if (c == 'm' || c == 'w' || c == 'M' || c == 'W') g = 1.22;
    if (c == '.' || c == ',' || c == ':' || c == ';' || c == '\'' || c == '|') g = 0.38;
    if (c == 'i' || c == 'l' || c == 'j') g = 0.34;
    if (c == ' ') g = 0.4;
    if (c == '-') g = 0.45;
    if (c == 'f' || c == 't' || c == 'r' || c == '(' || c == ')' || c == '[' || c == ']') g = 0.5;
    w += g * scale;
  }
  return 1.05 * w;
}

// How far (character heights) a string reaches beyond the baseline side of PLplot's reference
// line (half the capital height) because of subscripts or descenders.
double descent_chars(const std::string& s) {
  bool descender = false;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '#' && i + 1 < s.size()) {
      if (s[i + 1] == 'd') return 0.9;
      ++i;
      continue;
    }
    descender |= std::strchr("gjpqy|()[],;_", s[i]) != nullptr && s[i] != '\0';
  }
  return descender ? 0.35 : 0.0;
}

// ---------------------------------------------------------------------------------------------
// Axis limits and ticks. Limits and tick positions are in plot coordinates: the value itself on
// a linear axis, log10 of it on a logarithmic one.

struct Tick {
  double at;          // plot coordinate
  std::string label;  // empty: minor tick
};

struct Axis {
  bool log = false;
  double lo = 0, hi = 1;
  std::vector<Tick> ticks;  // major ticks carry a label, minor ones do not
  std::string multiplier;   // "×10#u-3#d" when the labels are mantissas of a common power
  double to_plot(double v) const { return log ? std::log10(v) : v; }
};

void choose_limits(Axis& axis, double data_lo, double data_hi, double fixed_lo, double fixed_hi) {
  double lo = std::isnan(fixed_lo) ? axis.to_plot(data_lo) : axis.to_plot(fixed_lo);
  double hi = std::isnan(fixed_hi) ? axis.to_plot(data_hi) : axis.to_plot(fixed_hi);
  if (lo > hi) {  // one fixed end lies beyond the data: the automatic end is widened below
    if (std::isnan(fixed_lo)) lo = hi;
    else hi = lo;
  }
  if (hi - lo <= 1e-12 * std::max(std::abs(lo), std::abs(hi))) {
    const double half = axis.log ? 0.5 : (lo == 0 ? 1.0 : 0.1 * std::abs(lo));
    if (std::isnan(fixed_lo)) lo -= half;
    if (std::isnan(fixed_hi)) hi += half;
    if (hi - lo <= 0) hi = lo + 2 * half;
  }
  const double pad = 0.04 * (hi - lo);
  if (std::isnan(fixed_lo)) lo -= pad;
  if (std::isnan(fixed_hi)) hi += pad;
  axis.lo = lo;
  axis.hi = hi;
}

double nice_step(double raw) {
  const double e = std::pow(10.0, std::floor(std::log10(raw)));
  const double m = raw / e;
  return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * e;
}

int floor_log10(double v) { return static_cast<int>(std::floor(std::log10(v) + 1e-9)); }

// v with as many decimals as a spacing of `step` needs; exact zero for |v| << step.
std::string fixed_label(double v, double step) {
  if (std::abs(v) < 1e-9 * step) return "0";
  return fmt::format("{:.{}f}", v, std::max(0, -floor_log10(step)));
}

// Label of m * 10^k on a log axis (m = 1..9).
std::string power_label(int m, int k) {
  if (k >= -4 && k <= 5) return fixed_label(m * std::pow(10.0, k), std::pow(10.0, k));
  return m == 1 ? fmt::format("10#u{}#d", k) : fmt::format("{}×10#u{}#d", m, k);
}

// Evenly spaced ticks (1-2-5 steps) over the values lo..hi. Very large or very small values are
// labelled by their mantissas and the common power of ten goes to axis.multiplier.
void linear_ticks(Axis& axis, double lo, double hi, int target, bool in_log) {
  const double step = nice_step((hi - lo) / std::max(target, 2));
  const double mant = step / std::pow(10.0, floor_log10(step));
  const double minor = step / (std::abs(mant - 2) < 1e-6 ? 4 : 5);
  const double mag = std::max(std::abs(lo), std::abs(hi));
  const int e = mag >= 1e5 || mag < 1e-3 ? floor_log10(mag) : 0;
  const double unit = std::pow(10.0, e);
  if (e != 0) axis.multiplier = fmt::format("×10#u{}#d", e);
  const double eps = 1e-9 * step;
  for (double k = std::ceil((lo - eps) / minor); k * minor <= hi + eps; k += 1) {
    const double v = k * minor;
    if (in_log && !(v > 0)) continue;
    const double ratio = v / step;
    const bool major = std::abs(ratio - std::round(ratio)) < 1e-6;
    axis.ticks.push_back({in_log ? std::log10(v) : v,
                          major ? fixed_label(std::round(ratio) * step / unit, step / unit) : ""});
  }
}

void log_ticks(Axis& axis, int target) {
  const int klo = static_cast<int>(std::ceil(axis.lo - 1e-9));
  const int khi = static_cast<int>(std::floor(axis.hi + 1e-9));
  const int kbelow = static_cast<int>(std::floor(axis.lo));
  auto inside = [&](double at) { return at >= axis.lo - 1e-12 && at <= axis.hi + 1e-12; };
  if (khi - klo + 1 >= 3) {  // three or more powers of ten inside: label those
    const int s = std::max(1, (khi - klo + target) / target);
    const bool plain = klo >= -3 && khi <= 4;
    for (int k = kbelow; k <= khi; ++k) {
      if (k >= klo) {
        const bool labelled = ((k % s) + s) % s == 0;
        axis.ticks.push_back(
            {double(k), !labelled ? "" : plain ? power_label(1, k) : fmt::format("10#u{}#d", k)});
      }
      if (s == 1)
        for (int m = 2; m <= 9; ++m)
          if (inside(k + std::log10(double(m)))) axis.ticks.push_back({k + std::log10(double(m)), ""});
    }
    return;
  }
  // Fewer: 1-2-5 or 1..9 times powers of ten, or evenly spaced values over a narrow range.
  if (axis.hi - axis.lo < 0.5) {
    linear_ticks(axis, std::pow(10.0, axis.lo), std::pow(10.0, axis.hi), target, true);
    return;
  }
  for (const std::vector<int>& mantissas :
       {std::vector<int>{1, 2, 5}, std::vector<int>{1, 2, 3, 4, 5, 6, 7, 8, 9}}) {
    std::vector<Tick> ticks;
    for (int k = kbelow; k <= khi + 1; ++k)
      for (int m = 1; m <= 9; ++m) {
        const double at = k + std::log10(double(m));
        if (!inside(at)) continue;
        const bool labelled = std::find(mantissas.begin(), mantissas.end(), m) != mantissas.end();
        ticks.push_back({at, labelled ? power_label(m, k) : ""});
      }
    const auto labels = std::count_if(ticks.begin(), ticks.end(), [](const Tick& t) { return !t.label.empty(); });
    if (labels >= 3) {
      axis.ticks = ticks;
      return;
    }
  }
  linear_ticks(axis, std::pow(10.0, axis.lo), std::pow(10.0, axis.hi), target, true);
}

void make_ticks(Axis& axis, int target) {
  axis.ticks.clear();
  axis.multiplier.clear();
  if (axis.log) log_ticks(axis, target);
  else linear_ticks(axis, axis.lo, axis.hi, target, false);
}

// ---------------------------------------------------------------------------------------------
// Colours (cmap0) and markers

enum : int { kWhite = 0, kBlack = 1, kGrid = 2, kFrameGrey = 3, kFirstCurveColour = 4 };
constexpr int kPalette[10][3] = {
    {31, 119, 180}, {214, 39, 40},  {44, 160, 44},   {255, 127, 14}, {148, 103, 189},
    {140, 86, 75},  {227, 119, 194}, {127, 127, 127}, {188, 189, 34}, {23, 190, 207}};
const char* const kMarkers[] = {"●", "■", "▲", "◆", "▼", "○", "□", "△"};
constexpr double kMarkerScale = 0.75;  // marker size relative to the default character height

int colour_index(const Curve& c, std::size_t i) {
  const int k = c.colour >= 0 ? c.colour : static_cast<int>(i);
  return kFirstCurveColour + k % 10;
}

// ---------------------------------------------------------------------------------------------

std::mutex& plplot_mutex() {
  static std::mutex m;
  return m;
}

// Owns one PLplot stream for the duration of a plot and restores the caller's stream.
class Stream {
 public:
  Stream() {
    plgstrm(&previous_);
    plmkstrm(&mine_);
    if (mine_ < 0) throw std::runtime_error("plot: no free PLplot stream");
  }
  ~Stream() {
    plsstrm(mine_);
    plend1();
    plsstrm(previous_);
  }
  Stream(const Stream&) = delete;
  Stream& operator=(const Stream&) = delete;

 private:
  PLINT previous_ = 0, mine_ = -1;
};

struct Box {
  double x0, y0, x1, y1;  // normalised viewport coordinates
};

// Page geometry shared by the drawing steps: axes, text size and margins.
struct Frame {
  Axis ax, ay;
  double text_scale = 1;
  PLFLT ch = 0;                  // character height, mm
  double page_w = 0, page_h = 0;  // page, mm
  std::string xlabel, ylabel;
  bool has_title = false;
  // Label displacements and margins, in character heights (title_disp in title heights).
  double ytick_disp = 0, ylabel_disp = 0, xlabel_disp = 0, title_disp = 0;
  double m_left = 0, m_right = 0, m_top = 0, m_bottom = 0;
  double vp_w = 0, vp_h = 0;  // viewport, mm
  double line_width = 0;
};

// Legend contents, size and where it goes.
struct Legend {
  std::vector<std::size_t> listed;
  double sample_mm = 0;  // length of the line sample in the legend
  double text_spacing = 1.9;
  double entry_w_mm = 0, entry_h_mm = 0;
  bool inside = true;
  PLINT position = PL_POSITION_TOP | PL_POSITION_RIGHT | PL_POSITION_INSIDE;
  int columns = 1;
  double inset_x = 0, inset_y = 0;  // legend to frame gap, viewport fractions
};

// Axis limits from the data and the requested range.
void choose_axes(const PlotSpec& spec, Axis& ax, Axis& ay) {
  ax.log = spec.logx;
  ay.log = spec.logy;
  double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin, ymin = xmin, ymax = -xmin;
  for (const Curve& c : spec.curves) {
    for (double v : c.x) xmin = std::min(xmin, v), xmax = std::max(xmax, v);
    for (double v : c.y) ymin = std::min(ymin, v), ymax = std::max(ymax, v);
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::array<double, 4> r = spec.range.value_or(std::array<double, 4>{nan, nan, nan, nan});
  choose_limits(ax, xmin, xmax, r[0], r[1]);
  choose_limits(ay, ymin, ymax, r[2], r[3]);
}

// Starts the pngcairo page on the current stream, with the fixed colours and the curve
// palette in cmap0.
void open_page(const std::string& path, const PlotSpec& spec) {
  plsdev("pngcairo");
  plsfnam(path.c_str());
  plspage(0, 0, spec.width, spec.height, 0, 0);
  const int n = kFirstCurveColour + 10;
  std::vector<PLINT> red(n), green(n), blue(n);
  const int fixed[kFirstCurveColour][3] = {{255, 255, 255}, {0, 0, 0}, {222, 222, 222}, {150, 150, 150}};
  for (int i = 0; i < n; ++i) {
    const int* rgb = i < kFirstCurveColour ? fixed[i] : kPalette[i - kFirstCurveColour];
    red[i] = rgb[0], green[i] = rgb[1], blue[i] = rgb[2];
  }
  plscmap0n(n);
  plscmap0(red.data(), green.data(), blue.data(), n);
  plinit();
  pladv(0);
}

// Text size and page size. Characters grow (and shrink, more slowly) with the picture;
// 1 suits 900 x 650.
void measure_page(const PlotSpec& spec, Frame& f) {
  f.text_scale = std::clamp(std::sqrt(std::min(spec.width / 900.0, spec.height / 650.0)), 0.6, 3.0);
  plschr(0, 1.05 * f.text_scale);
  PLFLT def_ch = 0;
  plgchr(&def_ch, &f.ch);
  PLFLT pxmin = 0, pxmax = 0, pymin = 0, pymax = 0;
  plgspa(&pxmin, &pxmax, &pymin, &pymax);
  f.page_w = pxmax - pxmin, f.page_h = pymax - pymin;
  f.line_width = 2.2 * f.text_scale;
}

// Tick density: a labelled tick per ~9 character heights across, per ~5 up the axis.
void make_axis_ticks(Frame& f) {
  const PLFLT ch = f.ch;
  auto x_target = [&](double vp_w_mm) { return std::max(3, static_cast<int>(vp_w_mm / (9 * ch))); };
  auto y_target = [&](double vp_h_mm) { return std::max(3, static_cast<int>(vp_h_mm / (5 * ch))); };
  make_ticks(f.ax, x_target(0.8 * f.page_w));
  make_ticks(f.ay, y_target(0.75 * f.page_h));
}

// Axis labels, with the common power of ten of the tick labels if there is one, and the
// margins (character heights) that leave room for them and the tick labels.
void layout_margins(const PlotSpec& spec, Frame& f) {
  auto axis_label = [](const std::string& label, const Axis& a) {
    if (a.multiplier.empty()) return label;
    return label.empty() ? a.multiplier : label + " (" + a.multiplier + ")";
  };
  f.xlabel = axis_label(spec.xlabel, f.ax), f.ylabel = axis_label(spec.ylabel, f.ay);

  double max_ylabel = 0;  // widest y tick label, in character heights
  for (const Tick& t : f.ay.ticks) max_ylabel = std::max(max_ylabel, text_width_chars(t.label));
  double last_xlabel = 0;
  for (const Tick& t : f.ax.ticks)
    if (!t.label.empty()) last_xlabel = text_width_chars(t.label);

  f.has_title = !spec.title.empty();
  f.ytick_disp = 0.8, f.ylabel_disp = f.ytick_disp + max_ylabel + 1.6 + descent_chars(f.ylabel);
  f.m_left = f.ylabel.empty() ? f.ytick_disp + max_ylabel + 1.0 : f.ylabel_disp + 1.4;
  f.m_right = std::max(2.0, 0.5 * last_xlabel + 1.0);
  f.title_disp = 1.3 + 0.6 * descent_chars(spec.title);
  f.m_top = f.has_title ? 1.25 * f.title_disp + 2.0 : 1.6;
  f.xlabel_disp = 3.6;
  f.m_bottom = f.xlabel.empty() ? 3.3 : f.xlabel_disp + 1.2 + descent_chars(f.xlabel);
}

// Legend entries and the size (mm) of one entry.
Legend measure_legend(const PlotSpec& spec, const Frame& f) {
  Legend lg;
  lg.listed = legend_entries(spec);
  lg.sample_mm = 16 * f.text_scale;
  double max_text = 0;
  for (std::size_t i : lg.listed) max_text = std::max(max_text, text_width_chars(spec.curves[i].label));
  lg.entry_w_mm = lg.sample_mm + (1.2 + max_text + 1.2) * f.ch;
  lg.entry_h_mm = lg.text_spacing * f.ch;
  return lg;
}

// Viewport inside the margins, with extra room at the bottom for a legend placed below.
void set_viewport(const Frame& f, double bottom_extra_mm) {
  plvpor(f.m_left * f.ch / f.page_w, 1 - f.m_right * f.ch / f.page_w,
         (f.m_bottom * f.ch + bottom_extra_mm) / f.page_h, 1 - f.m_top * f.ch / f.page_h);
  plwind(f.ax.lo, f.ax.hi, f.ay.lo, f.ay.hi);
}

// Reads back the size of the current viewport in mm.
void read_viewport_mm(Frame& f) {
  PLFLT x0, x1, y0, y1;
  plgvpd(&x0, &x1, &y0, &y1);
  f.vp_w = (x1 - x0) * f.page_w;
  f.vp_h = (y1 - y0) * f.page_h;
}

// Samples of every curve (vertices, and points along the drawn segments) in [0,1]^2.
std::vector<std::array<double, 2>> curve_samples(const PlotSpec& spec, const Axis& ax, const Axis& ay) {
  std::vector<std::array<double, 2>> samples;
  for (const Curve& c : spec.curves) {
    auto nx = [&](double v) { return (ax.to_plot(v) - ax.lo) / (ax.hi - ax.lo); };
    auto ny = [&](double v) { return (ay.to_plot(v) - ay.lo) / (ay.hi - ay.lo); };
    const bool line = c.style != "points";
    for (std::size_t k = 0; k < c.x.size(); ++k) {
      const double x1 = nx(c.x[k]), y1 = ny(c.y[k]);
      samples.push_back({x1, y1});
      if (line && k > 0) {
        const double x0 = nx(c.x[k - 1]), y0 = ny(c.y[k - 1]);
        const int n = std::clamp(static_cast<int>(std::hypot(x1 - x0, y1 - y0) / 0.005), 1, 400);
        for (int s = 1; s < n; ++s) samples.push_back({x0 + (x1 - x0) * s / n, y0 + (y1 - y0) * s / n});
      }
    }
  }
  return samples;
}

struct Spot {
  PLINT position;
  Box box;
};

// Index of the spot whose box covers the fewest samples (first one on ties); spots where
// the legend does not fit are skipped.
std::size_t least_covered_spot(const std::vector<Spot>& spots,
                               const std::vector<std::array<double, 2>>& samples,
                               std::size_t& best_count) {
  const double pad = 0.012;
  std::size_t best = 0;
  best_count = std::numeric_limits<std::size_t>::max();
  for (std::size_t s = 0; s < spots.size(); ++s) {
    const Box& b = spots[s].box;
    if (b.x0 < 0 || b.y0 < 0) continue;  // legend larger than the plot
    std::size_t count = 0;
    for (const auto& p : samples)
      if (p[0] >= b.x0 - pad && p[0] <= b.x1 + pad && p[1] >= b.y0 - pad && p[1] <= b.y1 + pad) ++count;
    if (count < best_count) best = s, best_count = count;
  }
  return best;
}

// Sets the viewport and picks the legend position: the inside spot covering the fewest
// samples of the curves, or below the plot when every spot is crowded.
void place_legend(const PlotSpec& spec, Frame& f, Legend& lg) {
  set_viewport(f, 0);
  read_viewport_mm(f);
  const PLFLT ch = f.ch;
  lg.inset_x = 0.7 * ch / f.vp_w, lg.inset_y = 0.7 * ch / f.vp_h;
  if (lg.listed.empty()) return;
  const std::size_t n_listed = lg.listed.size();
  const double lw = (lg.entry_w_mm + 0.6 * ch) / f.vp_w, lh = (n_listed * lg.entry_h_mm + 0.6 * ch) / f.vp_h;
  const double cx = 0.5 - 0.5 * lw, ix = lg.inset_x, iy = lg.inset_y;
  const std::vector<Spot> spots = {
      {PL_POSITION_TOP | PL_POSITION_RIGHT, {1 - ix - lw, 1 - iy - lh, 1 - ix, 1 - iy}},
      {PL_POSITION_TOP | PL_POSITION_LEFT, {ix, 1 - iy - lh, ix + lw, 1 - iy}},
      {PL_POSITION_BOTTOM | PL_POSITION_RIGHT, {1 - ix - lw, iy, 1 - ix, iy + lh}},
      {PL_POSITION_BOTTOM | PL_POSITION_LEFT, {ix, iy, ix + lw, iy + lh}},
      {PL_POSITION_TOP, {cx, 1 - iy - lh, cx + lw, 1 - iy}},
      {PL_POSITION_BOTTOM, {cx, iy, cx + lw, iy + lh}},
  };
  std::size_t best_count = 0;
  const std::size_t best = least_covered_spot(spots, curve_samples(spec, f.ax, f.ay), best_count);
  const int columns = std::clamp(static_cast<int>(f.vp_w / (lg.entry_w_mm + ch)), 1, static_cast<int>(n_listed));
  const int rows = static_cast<int>((n_listed + columns - 1) / columns);
  const double below_mm = rows * lg.entry_h_mm + 1.5 * ch;
  if (best_count == 0 || below_mm > 0.45 * f.page_h) {
    // A free spot inside, or (last resort, very many entries) the least crowded one.
    lg.position = spots[best].position | PL_POSITION_INSIDE;
  } else {
    // Every spot is crowded: put the legend below the plot, in as many columns as fit.
    lg.inside = false;
    lg.columns = columns;
    set_viewport(f, below_mm);
    read_viewport_mm(f);
  }
}

// Grid (major ticks), behind everything.
void draw_grid(const Frame& f) {
  const Axis &ax = f.ax, &ay = f.ay;
  plcol0(kGrid);
  plwidth(1.0 * f.text_scale);
  for (const Tick& t : ax.ticks)
    if (!t.label.empty() && t.at > ax.lo && t.at < ax.hi) pljoin(t.at, ay.lo, t.at, ay.hi);
  for (const Tick& t : ay.ticks)
    if (!t.label.empty() && t.at > ay.lo && t.at < ay.hi) pljoin(ax.lo, t.at, ax.hi, t.at);
}

// Curves: every line first, then every marker, so that markers stay visible.
void draw_curves(const PlotSpec& spec, const Frame& f) {
  std::vector<std::vector<PLFLT>> px(spec.curves.size()), py(spec.curves.size());
  for (std::size_t i = 0; i < spec.curves.size(); ++i) {
    const Curve& c = spec.curves[i];
    for (std::size_t k = 0; k < c.x.size(); ++k) {
      px[i].push_back(f.ax.to_plot(c.x[k]));
      py[i].push_back(f.ay.to_plot(c.y[k]));
    }
  }
  pllsty(1);
  plwidth(f.line_width);
  for (std::size_t i = 0; i < spec.curves.size(); ++i) {
    if (spec.curves[i].style == "points" || px[i].size() < 2) continue;
    plcol0(colour_index(spec.curves[i], i));
    plline(static_cast<PLINT>(px[i].size()), px[i].data(), py[i].data());
  }
  plschr(0, kMarkerScale * f.text_scale);
  for (std::size_t i = 0; i < spec.curves.size(); ++i) {
    if (spec.curves[i].style == "line" && px[i].size() > 1) continue;  // a lone point is marked
    plcol0(colour_index(spec.curves[i], i));
    plstring(static_cast<PLINT>(px[i].size()), px[i].data(), py[i].data(), kMarkers[i % 8]);
  }
  plschr(0, 1.05 * f.text_scale);
}

// Frame and ticks (inward, on all four sides).
void draw_frame(const Frame& f) {
  const Axis &ax = f.ax, &ay = f.ay;
  plcol0(kBlack);
  plwidth(1.2 * f.text_scale);
  pllsty(1);
  plbox("bc", 0, 0, "bc", 0, 0);
  const double major_mm = 0.9 * f.ch, minor_mm = 0.45 * f.ch;
  const double wx = (ax.hi - ax.lo) / f.vp_w, wy = (ay.hi - ay.lo) / f.vp_h;  // world units per mm
  for (const Tick& t : ax.ticks) {
    if (t.at < ax.lo - 1e-12 || t.at > ax.hi + 1e-12) continue;
    const double len = (t.label.empty() ? minor_mm : major_mm) * wy;
    pljoin(t.at, ay.lo, t.at, ay.lo + len);
    pljoin(t.at, ay.hi, t.at, ay.hi - len);
  }
  for (const Tick& t : ay.ticks) {
    if (t.at < ay.lo - 1e-12 || t.at > ay.hi + 1e-12) continue;
    const double len = (t.label.empty() ? minor_mm : major_mm) * wx;
    pljoin(ax.lo, t.at, ax.lo + len, t.at);
    pljoin(ax.hi, t.at, ax.hi - len, t.at);
  }
}

// Tick labels; an x label that would touch the previous one is left out, and so is a y label
// too close to the one below.
void draw_tick_labels(const Frame& f) {
  const Axis &ax = f.ax, &ay = f.ay;
  const PLFLT ch = f.ch;
  const double vp_w = f.vp_w, vp_h = f.vp_h;
  double prev_right = -1e300;
  for (const Tick& t : ax.ticks) {
    if (t.label.empty()) continue;
    const double pos = (t.at - ax.lo) / (ax.hi - ax.lo);
    const double half = 0.5 * text_width_chars(t.label) * ch / vp_w;
    if (pos - half < prev_right + 0.8 * ch / vp_w) continue;
    plmtex("b", 1.6, pos, 0.5, t.label.c_str());
    prev_right = pos + half;
  }
  double prev_top = -1e300;
  for (const Tick& t : ay.ticks) {
    if (t.label.empty()) continue;
    const double pos = (t.at - ay.lo) / (ay.hi - ay.lo);
    if (pos - 0.5 * ch / vp_h < prev_top + 0.4 * ch / vp_h) continue;
    plmtex("lv", f.ytick_disp, pos, 1.0, t.label.c_str());
    prev_top = pos + 0.5 * ch / vp_h;
  }
}

// Axis labels and title.
void draw_titles(const PlotSpec& spec, const Frame& f) {
  if (!f.xlabel.empty()) plmtex("b", f.xlabel_disp, 0.5, 0.5, f.xlabel.c_str());
  if (!f.ylabel.empty()) plmtex("l", f.ylabel_disp, 0.5, 0.5, f.ylabel.c_str());
  if (f.has_title) {  // centred on the plot; a long title is set smaller to stay on the page
    const double room = f.vp_w + 2 * std::min(f.m_left, f.m_right) * f.ch - 2 * f.ch;
    const double width = 1.25 * text_width_chars(spec.title) * f.ch;
    plschr(0, 1.25 * f.text_scale * std::clamp(room / width, 0.6, 1.0));
    plmtex("t", f.title_disp, 0.5, 0.5, spec.title.c_str());
    plschr(0, 1.05 * f.text_scale);
  }
}

// Legend with one entry per labelled curve, at the position chosen by place_legend.
void draw_legend(const PlotSpec& spec, const Frame& f, const Legend& lg) {
  const PLINT n = static_cast<PLINT>(lg.listed.size());
  std::vector<PLINT> opts(n), text_colours(n, kBlack), line_colours(n), line_styles(n, 1),
      symbol_colours(n), symbol_numbers(n, 1), box_colours(n, 0), box_patterns(n, 0);
  std::vector<PLFLT> line_widths(n, f.line_width), symbol_scales(n, kMarkerScale * f.text_scale),
      box_scales(n, 1), box_widths(n, 1);
  std::vector<const char*> texts(n), symbols(n);
  for (PLINT j = 0; j < n; ++j) {
    const std::size_t i = lg.listed[j];
    const Curve& c = spec.curves[i];
    const bool lone = c.x.size() == 1;  // drawn as a marker whatever its style
    opts[j] = (c.style != "points" && !lone ? PL_LEGEND_LINE : 0) |
              (c.style != "line" || lone ? PL_LEGEND_SYMBOL : 0);
    line_colours[j] = symbol_colours[j] = colour_index(c, i);
    symbol_numbers[j] = opts[j] & PL_LEGEND_LINE ? 2 : 3;  // pllegend cannot centre just one
    texts[j] = c.label.c_str();
    symbols[j] = kMarkers[i % 8];
  }
  PLINT opt = PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX;
  PLINT position = lg.position;
  // Offsets from the chosen standard position (none sideways for a centred legend).
  double lx = (position & (PL_POSITION_LEFT | PL_POSITION_RIGHT)) ? lg.inset_x : 0.0, ly = lg.inset_y;
  PLINT rows = n, cols = 1;
  if (!lg.inside) {
    position = PL_POSITION_BOTTOM | PL_POSITION_OUTSIDE;
    cols = lg.columns;
    rows = (n + cols - 1) / cols;
    opt = PL_LEGEND_ROW_MAJOR;
    lx = 0;
    ly = (f.m_bottom - 0.3) * f.ch / f.vp_h;
  }
  PLFLT w = 0, h = 0;
  pllegend(&w, &h, opt, position, lx, ly, lg.sample_mm / f.vp_w, kWhite, kFrameGrey, 1, rows, cols, n,
           opts.data(), 1.0, 1.05 * f.text_scale, lg.text_spacing, 0.0, text_colours.data(), texts.data(),
           box_colours.data(), box_patterns.data(), box_scales.data(), box_widths.data(),
           line_colours.data(), line_styles.data(), line_widths.data(), symbol_colours.data(),
           symbol_scales.data(), symbol_numbers.data(), symbols.data());
}

void draw(const std::string& path, const PlotSpec& spec) {
  Frame f;
  choose_axes(spec, f.ax, f.ay);
  Stream stream;
  open_page(path, spec);
  measure_page(spec, f);
  make_axis_ticks(f);
  layout_margins(spec, f);
  Legend lg = measure_legend(spec, f);
  place_legend(spec, f, lg);
  draw_grid(f);
  draw_curves(spec, f);
  draw_frame(f);
  draw_tick_labels(f);
  draw_titles(spec, f);
  if (!lg.listed.empty()) draw_legend(spec, f, lg);
}

#endif  // PFEM_HAVE_PLPLOT

}  // namespace

std::string plplot_literal(const std::string& s) {
  std::string out;
  for (char c : s) {
    out += c;
    if (c == '#') out += '#';
  }
  return out;
}

void write_curve_png(const std::string& path, const PlotSpec& spec) {
  validate(path, spec);
#ifndef PFEM_HAVE_PLPLOT
  throw std::runtime_error("plot: pfem was built without PLplot (install libplplot-dev)");
#else
  {  // Open the file ourselves first: PLplot would prompt on stdin if it could not.
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (!f) throw std::runtime_error(fmt::format("plot: cannot write '{}': {}", path, std::strerror(errno)));
    std::fclose(f);
  }
  {
    std::lock_guard<std::mutex> lock(plplot_mutex());
    draw(path, spec);
  }
  // pngcairo does not report write errors: check that a PNG arrived.
  std::ifstream is(path, std::ios::binary);
  char sig[8] = {};
  if (!is.read(sig, 8) || std::memcmp(sig, "\x89PNG\r\n\x1a\n", 8) != 0)
    throw std::runtime_error(fmt::format("plot: writing '{}' failed", path));
#endif
}

// ---------------------------------------------------------------------------------------------
// CSV

std::size_t CsvTable::column_index(const std::string& name) const {
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return i;
  std::string list;
  for (const auto& c : columns)
    list += (list.empty() ? "" : ", ") + (c.find(',') == std::string::npos ? c : '"' + c + '"');
  throw InputError(fmt::format("{}: no column '{}' (columns: {})", path, name, list));
}

CsvTable read_csv_table(const std::string& path) {
  std::ifstream is(path, std::ios::binary);
  if (!is) throw InputError(fmt::format("{}: cannot open file: {}", path, std::strerror(errno)));
  std::stringstream ss;
  ss << is.rdbuf();
  std::string text = ss.str();
  if (text.compare(0, 3, "\xEF\xBB\xBF") == 0) text.erase(0, 3);  // UTF-8 byte-order mark

  CsvTable table;
  table.path = path;
  std::vector<std::pair<int, std::vector<std::string>>> records;
  const std::size_t n = text.size();
  std::size_t i = 0;
  int line = 1;
  while (i < n) {
    // Skip blank and comment lines.
    std::size_t j = i;
    while (j < n && (is_blank(text[j]) || text[j] == '\r')) ++j;
    if (j == n) break;
    if (text[j] == '\n' || text[j] == '#') {
      while (j < n && text[j] != '\n') ++j;
      i = j + 1;
      ++line;
      continue;
    }
    const int record_line = line;
    std::vector<std::string> fields;
    bool end_of_record = false;
    while (!end_of_record) {
      while (i < n && is_blank(text[i])) ++i;
      std::string field;
      if (i < n && text[i] == '"') {
        ++i;
        bool closed = false;
        while (i < n) {
          const char c = text[i++];
          if (c == '"') {
            if (i < n && text[i] == '"') {
              field += '"';
              ++i;
            } else {
              closed = true;
              break;
            }
          } else {
            if (c == '\n') ++line;
            field += c;
          }
        }
        if (!closed)
          throw InputError(fmt::format("{}:{}: quoted field is not closed", path, record_line));
        while (i < n && (is_blank(text[i]) || text[i] == '\r')) ++i;
        if (i < n && text[i] != ',' && text[i] != '\n')
          throw InputError(fmt::format("{}:{}: unexpected '{}' after a closing quote", path, line, text[i]));
      } else {
        const std::size_t start = i;
        while (i < n && text[i] != ',' && text[i] != '\n') ++i;
        field = trim(text.substr(start, i - start));
      }
      fields.push_back(std::move(field));
      if (i >= n) {
        end_of_record = true;
      } else if (text[i] == ',') {
        ++i;
      } else {  // '\n'
        ++i;
        ++line;
        end_of_record = true;
      }
    }
    records.emplace_back(record_line, std::move(fields));
  }
  if (records.empty()) throw InputError(fmt::format("{}: empty file (a header row is expected)", path));

  table.columns = records[0].second;
  for (std::size_t c = 0; c < table.columns.size(); ++c) {
    if (table.columns[c].empty())
      throw InputError(fmt::format("{}:{}: column {} of the header has no name", path, records[0].first, c + 1));
    for (std::size_t d = 0; d < c; ++d)
      if (table.columns[d] == table.columns[c])
        throw InputError(fmt::format("{}:{}: column '{}' appears twice in the header", path,
                                     records[0].first, table.columns[c]));
  }
  for (std::size_t r = 1; r < records.size(); ++r) {
    auto& [rline, fields] = records[r];
    if (fields.size() != table.columns.size())
      throw InputError(fmt::format("{}:{}: {} field(s), but the header has {} column(s)", path, rline,
                                   fields.size(), table.columns.size()));
    table.rows.push_back(std::move(fields));
    table.line_of_row.push_back(rline);
  }
  return table;
}

namespace {

// Parses a whole cell as a number; nullopt for an empty or NaN cell (missing value).
std::optional<double> parse_cell(const CsvTable& t, std::size_t row, std::size_t col) {
  const std::string cell = trim(t.rows[row][col]);
  auto fail = [&](const char* why) {
    return InputError(fmt::format("{}:{}: column '{}': '{}' {}", t.path, t.line_of_row[row],
                                  t.columns[col], cell, why));
  };
  if (cell.empty()) return std::nullopt;
  const char* b = cell.data();
  const char* e = b + cell.size();
  if (*b == '+') ++b;
  double v = 0;
  const auto res = std::from_chars(b, e, v);
  if (res.ec == std::errc::result_out_of_range) throw fail("is out of the range of a double");
  if (res.ec != std::errc() || res.ptr != e) throw fail("is not a number");
  if (std::isnan(v)) return std::nullopt;
  if (!std::isfinite(v)) throw fail("is not finite");
  return v;
}

}  // namespace

Curve curve_from_csv(const CsvTable& table, const std::string& xcol, const std::string& ycol,
                     const std::optional<std::string>& label) {
  const std::size_t ix = table.column_index(xcol), iy = table.column_index(ycol);
  Curve c;
  // Only a missing label gets the default: "" is a request to leave the curve unlisted.
  c.label = label ? *label
                  : plplot_literal(std::filesystem::path(table.path).filename().string() + ":" + ycol);
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    const auto x = parse_cell(table, r, ix);
    const auto y = parse_cell(table, r, iy);
    if (!x || !y) continue;
    c.x.push_back(*x);
    c.y.push_back(*y);
  }
  if (c.x.empty())
    throw InputError(fmt::format("{}: no row has numbers in both '{}' and '{}'", table.path, xcol, ycol));
  return c;
}

std::vector<std::size_t> legend_entries(const PlotSpec& spec) {
  std::vector<std::size_t> listed;
  for (std::size_t i = 0; i < spec.curves.size(); ++i)
    if (!spec.curves[i].label.empty()) listed.push_back(i);
  return listed;
}

void sort_curve_by_x(Curve& c) {
  std::vector<std::size_t> order(c.x.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return c.x[a] < c.x[b]; });
  std::vector<double> x(order.size()), y(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) x[k] = c.x[order[k]], y[k] = c.y[order[k]];
  c.x = std::move(x);
  c.y = std::move(y);
}

// ---------------------------------------------------------------------------------------------
// JSON plot spec

namespace {

using nlohmann::json;

// Typed access to the keys of a spec; every error names the spec file and the JSON path.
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

  // nullopt when the key is absent, which is not the same as an empty string.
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

}  // namespace

PlotSpec read_plot_spec(const std::string& spec_path) {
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
  const std::filesystem::path base = std::filesystem::path(spec_path).parent_path();
  std::map<std::string, CsvTable> tables;  // each CSV file is read once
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
    const std::filesystem::path p =
        std::filesystem::path(*file).is_absolute() || base.empty() ? std::filesystem::path(*file)
                                                                   : base / *file;
    Curve c;
    try {
      auto it = tables.find(p.string());
      if (it == tables.end()) it = tables.emplace(p.string(), read_csv_table(p.string())).first;
      // The label stays optional here: absent means "file:y", "" means not in the legend.
      c = curve_from_csv(it->second, *x, *y, rd.string(cj, where, "label"));
    } catch (const InputError& e) {
      rd.fail(where, e.what());
    }
    c.style = rd.string(cj, where, "style").value_or(default_style);
    if (!valid_style(c.style)) rd.fail(where + ".style", "expected line, points or line+points");
    if (auto col = rd.integer(cj, where, "colour")) c.colour = *col;
    else if (auto col2 = rd.integer(cj, where, "color")) c.colour = *col2;
    if (c.colour < -1) rd.fail(where + ".colour", "expected -1 (automatic) or a palette index >= 0");
    if (rd.boolean(cj, where, "sort").value_or(default_sort)) sort_curve_by_x(c);
    spec.curves.push_back(std::move(c));
  }
  return spec;
}

}  // namespace pfem
