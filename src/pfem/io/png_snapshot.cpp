// Field pictures with cairo: Gouraud-shaded triangles (mesh patterns), mesh edges, free
// particles, tool outlines and a colour bar.
#include "pfem/io/png_snapshot.hpp"

#include "pfem/common/text_file.hpp"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <stdexcept>

namespace pfem {
namespace {

struct Rgb {
  double r, g, b;
};

// Viridis sampled at nine equally spaced points; in between we interpolate linearly in sRGB,
// which stays visually very close to the full table.
constexpr unsigned char kViridis[9][3] = {
    {68, 1, 84},    {71, 45, 123},  {59, 82, 139},  {44, 114, 142}, {33, 145, 140},
    {40, 174, 128}, {94, 201, 98},  {173, 220, 48}, {253, 231, 37},
};
constexpr int kNumStops = 9;
constexpr Rgb kNanColour{0.6, 0.6, 0.6};

Rgb colour_of_fraction(double s) {
  if (std::isnan(s)) return kNanColour;
  s = std::clamp(s, 0.0, 1.0) * (kNumStops - 1);
  const int i = std::min(static_cast<int>(s), kNumStops - 2);
  const double w = s - i;
  auto mix = [&](int c) {
    return ((1 - w) * kViridis[i][c] + w * kViridis[i + 1][c]) / 255.0;
  };
  return {mix(0), mix(1), mix(2)};
}

struct CairoSurfaceDeleter {
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
struct CairoDeleter {
  void operator()(cairo_t* c) const { cairo_destroy(c); }
};
struct CairoPatternDeleter {
  void operator()(cairo_pattern_t* p) const { cairo_pattern_destroy(p); }
};
using PatternPtr = std::unique_ptr<cairo_pattern_t, CairoPatternDeleter>;

// World (mm) to pixel transform: uniform scale, y pointing up in the world.
struct View {
  double scale = 1, ox = 0, oy = 0;
  double px(const Vec2& p) const { return ox + scale * p.x(); }
  double py(const Vec2& p) const { return oy - scale * p.y(); }
};

// Colour range with the degenerate cases (no data, constant field, reversed range) resolved.
struct Range {
  double lo = 0, hi = 1;
  double fraction(double v) const { return (v - lo) / (hi - lo); }
};

Range resolve_range(const std::vector<double>& field, const PngOptions& opt) {
  Range r;
  if (opt.range) {
    r.lo = (*opt.range)[0];
    r.hi = (*opt.range)[1];
    if (r.lo > r.hi) std::swap(r.lo, r.hi);
  } else {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (double v : field) {
      if (std::isfinite(v)) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    }
    if (lo > hi) lo = 0, hi = 1;  // no finite values at all
    r.lo = lo;
    r.hi = hi;
  }
  if (!(r.hi - r.lo > 1e-12 * std::max(std::abs(r.lo), std::abs(r.hi)))) {
    // Constant field: open the range a little around the value so ticks stay readable.
    const double c = 0.5 * (r.lo + r.hi);
    const double e = c != 0 ? 1e-3 * std::abs(c) : 1.0;
    r.lo = c - e;
    r.hi = c + e;
  }
  return r;
}

// Tick step from {1, 2, 2.5, 5} x 10^k giving the number of ticks closest to ~5.5.
double nice_step(double lo, double hi) {
  const double span = hi - lo;
  const int k0 = static_cast<int>(std::floor(std::log10(span / 5.5)));
  double best = span, best_score = 1e300;
  for (int k = k0 - 1; k <= k0 + 1; ++k) {
    for (double m : {1.0, 2.0, 2.5, 5.0}) {
      const double step = m * std::pow(10.0, k);
      const double count = std::floor(hi / step + 1e-9) - std::ceil(lo / step - 1e-9) + 1;
      const double score = std::abs(count - 5.5) + (m == 2.5 ? 0.3 : 0.0);  // 2.5 is less tidy
      if (score < best_score) best_score = score, best = step;
    }
  }
  return best;
}

void set_rgb(cairo_t* cr, const Rgb& c) { cairo_set_source_rgb(cr, c.r, c.g, c.b); }

// Adds one triangle to a mesh pattern; triangles whose values span more than one colour-map
// segment are split, because the pattern blends RGB linearly and would otherwise leave the map.
void add_patch(cairo_pattern_t* mesh, const double x[3], const double y[3], const double s[3],
               int depth, std::size_t& n_patches) {
  const double smin = std::min({s[0], s[1], s[2]}), smax = std::max({s[0], s[1], s[2]});
  if (depth > 0 && (std::min(smax, 1.0) - std::max(smin, 0.0)) > 1.0 / (kNumStops - 1)) {
    const double mx[3] = {0.5 * (x[0] + x[1]), 0.5 * (x[1] + x[2]), 0.5 * (x[2] + x[0])};
    const double my[3] = {0.5 * (y[0] + y[1]), 0.5 * (y[1] + y[2]), 0.5 * (y[2] + y[0])};
    const double ms[3] = {0.5 * (s[0] + s[1]), 0.5 * (s[1] + s[2]), 0.5 * (s[2] + s[0])};
    const double ax[3] = {x[0], mx[0], mx[2]}, ay[3] = {y[0], my[0], my[2]},
                 as[3] = {s[0], ms[0], ms[2]};
    const double bx[3] = {mx[0], x[1], mx[1]}, by[3] = {my[0], y[1], my[1]},
                 bs[3] = {ms[0], s[1], ms[1]};
    const double cx[3] = {mx[2], mx[1], x[2]}, cy[3] = {my[2], my[1], y[2]},
                 cs[3] = {ms[2], ms[1], s[2]};
    add_patch(mesh, ax, ay, as, depth - 1, n_patches);
    add_patch(mesh, bx, by, bs, depth - 1, n_patches);
    add_patch(mesh, cx, cy, cs, depth - 1, n_patches);
    add_patch(mesh, mx, my, ms, depth - 1, n_patches);
    return;
  }
  cairo_mesh_pattern_begin_patch(mesh);
  cairo_mesh_pattern_move_to(mesh, x[0], y[0]);
  cairo_mesh_pattern_line_to(mesh, x[1], y[1]);
  cairo_mesh_pattern_line_to(mesh, x[2], y[2]);
  for (int c = 0; c < 3; ++c) {
    const Rgb col = colour_of_fraction(s[c]);
    cairo_mesh_pattern_set_corner_color_rgb(mesh, c, col.r, col.g, col.b);
  }
  // The closing side collapses onto corner 0, so corner 3 takes corner 0's colour; the
  // bilinear patch then reduces to exact linear interpolation over the triangle.
  const Rgb c0 = colour_of_fraction(s[0]);
  cairo_mesh_pattern_set_corner_color_rgb(mesh, 3, c0.r, c0.g, c0.b);
  cairo_mesh_pattern_end_patch(mesh);
  ++n_patches;
}

// Text helpers (toy API). Returns the advance width.
double text_width(cairo_t* cr, const std::string& s) {
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  return e.x_advance;
}

// Rejects image sizes cairo cannot handle and indices that would read past the point array.
void check_png_inputs(const std::string& path, const std::vector<Vec2>& points,
                      const std::vector<Triangle>& triangles,
                      const std::vector<double>& nodal_field,
                      const std::vector<int32_t>& free_particles, const PngOptions& opt) {
  const int W = opt.width, H = opt.height;
  if (W <= 0 || H <= 0 || W > 32767 || H > 32767) {
    throw std::invalid_argument("write_field_png('" + path + "'): bad image size " +
                                std::to_string(W) + "x" + std::to_string(H));
  }
  if (nodal_field.size() != points.size()) {
    throw std::invalid_argument("write_field_png('" + path + "'): field has " +
                                std::to_string(nodal_field.size()) + " values for " +
                                std::to_string(points.size()) + " points");
  }
  const auto n_pts = static_cast<int64_t>(points.size());
  for (const Triangle& t : triangles)
    for (int32_t v : t)
      if (v < 0 || v >= n_pts)
        throw std::invalid_argument("write_field_png('" + path + "'): triangle index " +
                                    std::to_string(v) + " out of range");
  for (int32_t v : free_particles)
    if (v < 0 || v >= n_pts)
      throw std::invalid_argument("write_field_png('" + path + "'): particle index " +
                                  std::to_string(v) + " out of range");
}

// Page layout in pixels: plot box on the left, colour bar column on the right.
struct Layout {
  int W = 0, H = 0;
  double fs = 0;          // base font size
  double margin = 0;
  double split = 0;       // x where the colour bar column starts
  double plot_x0 = 0, plot_x1 = 0, plot_y0 = 0, plot_y1 = 0;
};

Layout make_layout(const PngOptions& opt) {
  Layout L;
  L.W = opt.width;
  L.H = opt.height;
  const int W = L.W, H = L.H;
  L.fs = std::clamp(std::min(W, H) / 45.0, 9.0, 18.0);
  L.margin = std::max(8.0, 0.03 * std::min(W, H));
  const double title_band = opt.title.empty() ? 0.0 : 2.0 * L.fs;
  L.split = 0.8 * W;
  L.plot_x0 = L.margin, L.plot_x1 = L.split - L.margin;
  L.plot_y0 = L.margin + title_band, L.plot_y1 = H - L.margin;
  return L;
}

// Axis-aligned box grown point by point; non-finite points are ignored.
struct Box {
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  void grow(const Vec2& p) {
    if (!std::isfinite(p.x()) || !std::isfinite(p.y())) return;
    x0 = std::min(x0, p.x()), x1 = std::max(x1, p.x());
    y0 = std::min(y0, p.y()), y1 = std::max(y1, p.y());
  }
};

// Box of everything that will be drawn: mesh, tool outlines and the nearby free particles.
Box drawing_box(const std::vector<Vec2>& points, const std::vector<Triangle>& triangles,
                const std::vector<int32_t>& free_particles, const PngOptions& opt) {
  Box b;
  for (const Triangle& t : triangles)
    for (int32_t v : t) b.grow(points[v]);
  for (const auto& line : opt.outlines)
    for (const Vec2& p : line) b.grow(p);
  // Free particles widen the view only near the bodies and tools: one grain thrown far away
  // (or lost through a tool) would otherwise shrink the whole picture to a dot.
  if (b.x0 <= b.x1) {
    const double pad = 0.25 * std::max(b.x1 - b.x0, b.y1 - b.y0);
    const double x0 = b.x0 - pad, x1 = b.x1 + pad, y0 = b.y0 - pad, y1 = b.y1 + pad;
    for (int32_t v : free_particles) {
      const Vec2& p = points[v];
      if (p.x() >= x0 && p.x() <= x1 && p.y() >= y0 && p.y() <= y1) b.grow(p);
    }
  } else {
    for (int32_t v : free_particles) b.grow(points[v]);
    if (b.x0 > b.x1)
      for (const Vec2& p : points) b.grow(p);
  }
  return b;
}

// Largest uniform scale that fits the box into the plot area, centred there.
View fit_view(const Box& b, const Layout& L) {
  View view;
  if (b.x0 <= b.x1) {
    const double dx = b.x1 - b.x0, dy = b.y1 - b.y0;
    const double aw = std::max(1.0, L.plot_x1 - L.plot_x0),
                 ah = std::max(1.0, L.plot_y1 - L.plot_y0);
    double s;
    if (dx <= 0 && dy <= 0) s = 1;
    else if (dx <= 0) s = ah / dy;
    else if (dy <= 0) s = aw / dx;
    else s = std::min(aw / dx, ah / dy);
    view.scale = s;
    // Centre the body in the plot box.
    view.ox = 0.5 * (L.plot_x0 + L.plot_x1) - s * 0.5 * (b.x0 + b.x1);
    view.oy = 0.5 * (L.plot_y0 + L.plot_y1) + s * 0.5 * (b.y0 + b.y1);
  }
  return view;
}

// Appends one closed triangle to the current path.
void add_triangle_path(cairo_t* cr, const View& view, const std::vector<Vec2>& points,
                       const Triangle& t) {
  cairo_move_to(cr, view.px(points[t[0]]), view.py(points[t[0]]));
  cairo_line_to(cr, view.px(points[t[1]]), view.py(points[t[1]]));
  cairo_line_to(cr, view.px(points[t[2]]), view.py(points[t[2]]));
  cairo_close_path(cr);
}

// Smooth fill through batched mesh patterns; triangles touching a NaN value are collected
// in nan_triangles instead of being drawn.
void fill_gouraud(cairo_t* cr, const View& view, const std::vector<Vec2>& points,
                  const std::vector<Triangle>& triangles, const std::vector<double>& nodal_field,
                  const Range& range, std::vector<std::size_t>& nan_triangles) {
  // Split only where it matters, and less for big meshes whose triangles are small anyway.
  const int depth = triangles.size() < 20000 ? 3 : (triangles.size() < 100000 ? 1 : 0);
  constexpr std::size_t kBatch = 20000;  // bounds the memory held by one mesh pattern
  PatternPtr mesh;
  std::size_t in_batch = 0;
  auto flush = [&] {
    if (mesh && in_batch > 0) {
      cairo_set_source(cr, mesh.get());
      cairo_paint(cr);
    }
    mesh.reset();
    in_batch = 0;
  };
  for (std::size_t i = 0; i < triangles.size(); ++i) {
    const Triangle& t = triangles[i];
    double x[3], y[3], s[3];
    bool bad = false;
    for (int c = 0; c < 3; ++c) {
      const double v = nodal_field[t[c]];
      if (std::isnan(v)) bad = true;
      x[c] = view.px(points[t[c]]);
      y[c] = view.py(points[t[c]]);
      s[c] = range.fraction(v);
    }
    if (bad) {
      nan_triangles.push_back(i);
      continue;
    }
    if (!mesh) mesh.reset(cairo_pattern_create_mesh());
    add_patch(mesh.get(), x, y, s, depth, in_batch);
    if (in_batch >= kBatch) flush();
  }
  flush();
}

// Flat colour per triangle, one path per quantised colour: a few hundred fills instead
// of one per triangle. No antialiasing, so neighbouring fills leave no seams.
void fill_flat(cairo_t* cr, const View& view, const std::vector<Vec2>& points,
               const std::vector<Triangle>& triangles, const std::vector<double>& nodal_field,
               const Range& range, std::vector<std::size_t>& nan_triangles) {
  constexpr int kBins = 256;
  std::vector<std::vector<std::size_t>> bins(kBins);
  for (std::size_t i = 0; i < triangles.size(); ++i) {
    const Triangle& t = triangles[i];
    const double mean = (nodal_field[t[0]] + nodal_field[t[1]] + nodal_field[t[2]]) / 3.0;
    if (std::isnan(mean)) {
      nan_triangles.push_back(i);
      continue;
    }
    const double f = std::clamp(range.fraction(mean), 0.0, 1.0);
    bins[std::min(kBins - 1, static_cast<int>(f * kBins))].push_back(i);
  }
  cairo_set_antialias(cr, CAIRO_ANTIALIAS_NONE);
  for (int b = 0; b < kBins; ++b) {
    if (bins[b].empty()) continue;
    for (std::size_t i : bins[b]) add_triangle_path(cr, view, points, triangles[i]);
    set_rgb(cr, colour_of_fraction((b + 0.5) / kBins));
    cairo_fill(cr);
  }
  cairo_set_antialias(cr, CAIRO_ANTIALIAS_DEFAULT);
}

// Filled triangles coloured by the field; triangles with NaN values are painted grey.
void fill_triangles(cairo_t* cr, const View& view, const std::vector<Vec2>& points,
                    const std::vector<Triangle>& triangles,
                    const std::vector<double>& nodal_field, const Range& range) {
  std::vector<std::size_t> nan_triangles;
  const bool gouraud = triangles.size() <= 200000;
  if (gouraud) fill_gouraud(cr, view, points, triangles, nodal_field, range, nan_triangles);
  else fill_flat(cr, view, points, triangles, nodal_field, range, nan_triangles);
  if (!nan_triangles.empty()) {
    for (std::size_t i : nan_triangles) add_triangle_path(cr, view, points, triangles[i]);
    set_rgb(cr, kNanColour);
    cairo_fill(cr);
  }
}

// Mesh edges, only when triangles are big enough on screen for edges to be informative.
void draw_mesh_edges(cairo_t* cr, const View& view, const std::vector<Vec2>& points,
                     const std::vector<Triangle>& triangles) {
  const std::size_t stride = std::max<std::size_t>(1, triangles.size() / 5000);
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < triangles.size(); i += stride, ++n) {
    const Triangle& t = triangles[i];
    sum += (points[t[0]] - points[t[1]]).norm() + (points[t[1]] - points[t[2]]).norm() +
           (points[t[2]] - points[t[0]]).norm();
  }
  const double mean_edge_px = view.scale * sum / (3.0 * static_cast<double>(n));
  if (mean_edge_px >= 3.0) {
    for (const Triangle& t : triangles) add_triangle_path(cr, view, points, t);
    // One stroke for all edges, so shared edges are not darkened twice by the alpha.
    cairo_set_source_rgba(cr, 0.25, 0.25, 0.25, 0.45);
    cairo_set_line_width(cr, mean_edge_px > 12 ? 0.8 : 0.5);
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    cairo_stroke(cr);
  }
}

// Mesh boundary (edges used by one triangle only); also hides the aliased pattern rim.
void draw_mesh_boundary(cairo_t* cr, const View& view, const std::vector<Vec2>& points,
                        const std::vector<Triangle>& triangles) {
  std::vector<uint64_t> edges;
  edges.reserve(3 * triangles.size());
  for (const Triangle& t : triangles) {
    for (int c = 0; c < 3; ++c) {
      const uint32_t a = static_cast<uint32_t>(t[c]), b = static_cast<uint32_t>(t[(c + 1) % 3]);
      edges.push_back((uint64_t(std::min(a, b)) << 32) | std::max(a, b));
    }
  }
  std::sort(edges.begin(), edges.end());
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i + 1;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    if (j - i == 1) {
      const Vec2& a = points[edges[i] >> 32];
      const Vec2& b = points[edges[i] & 0xffffffffu];
      cairo_move_to(cr, view.px(a), view.py(a));
      cairo_line_to(cr, view.px(b), view.py(b));
    }
    i = j;
  }
  cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
  cairo_set_line_width(cr, 1.0);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  cairo_stroke(cr);
}

// Free particles as small dark dots, sized with the image.
void draw_free_particles(cairo_t* cr, const View& view, const std::vector<Vec2>& points,
                         const std::vector<int32_t>& free_particles, const Layout& L) {
  const double r = std::clamp(0.004 * std::min(L.W, L.H), 1.5, 4.0);
  for (int32_t v : free_particles) {
    const double x = view.px(points[v]), y = view.py(points[v]);
    cairo_new_sub_path(cr);
    cairo_arc(cr, x, y, r, 0, 6.283185307179586);
  }
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.12);
  cairo_fill(cr);
}

// Rigid tool outlines as black polylines.
void draw_outlines(cairo_t* cr, const View& view, const PngOptions& opt) {
  for (const auto& line : opt.outlines) {
    for (std::size_t i = 0; i < line.size(); ++i) {
      if (i == 0) cairo_move_to(cr, view.px(line[i]), view.py(line[i]));
      else cairo_line_to(cr, view.px(line[i]), view.py(line[i]));
    }
  }
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 1.5);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  cairo_stroke(cr);
}

// Everything inside the plot area (left of the colour bar), clipped to it.
void draw_plot_area(cairo_t* cr, const View& view, const Layout& L,
                    const std::vector<Vec2>& points, const std::vector<Triangle>& triangles,
                    const std::vector<double>& nodal_field,
                    const std::vector<int32_t>& free_particles, const Range& range,
                    const PngOptions& opt) {
  cairo_save(cr);
  cairo_rectangle(cr, 0, 0, L.split, L.H);
  cairo_clip(cr);
  fill_triangles(cr, view, points, triangles, nodal_field, range);
  if (opt.show_mesh && !triangles.empty()) draw_mesh_edges(cr, view, points, triangles);
  if (!triangles.empty()) draw_mesh_boundary(cr, view, points, triangles);
  if (!free_particles.empty()) draw_free_particles(cr, view, points, free_particles, L);
  if (!opt.outlines.empty()) draw_outlines(cr, view, opt);
  cairo_restore(cr);
}

// Title centred above the plot.
void draw_title(cairo_t* cr, const Layout& L, const std::string& title) {
  cairo_set_font_size(cr, 1.2 * L.fs);
  const double w = text_width(cr, title);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_move_to(cr, std::max(2.0, 0.5 * (L.W - w)), L.margin + 1.2 * L.fs);
  cairo_show_text(cr, title.c_str());
}

// Field label above the colour bar, as one or two lines with the font size that fits.
struct BarLabel {
  std::vector<std::string> lines;
  double fs = 0;
};

// One line if it fits, else split at the space nearest the middle, then shrunk as needed
// so it stays inside the image.
BarLabel fit_bar_label(cairo_t* cr, const Layout& L, double bar_x0, const std::string& label) {
  BarLabel out;
  out.fs = L.fs;
  const double label_avail = L.W - bar_x0 - 4;
  if (!label.empty()) {
    cairo_set_font_size(cr, out.fs);
    out.lines = {label};
    if (text_width(cr, label) > label_avail) {
      const std::string& l = label;
      std::size_t best = std::string::npos;
      for (std::size_t i = l.find(' '); i != std::string::npos; i = l.find(' ', i + 1)) {
        if (best == std::string::npos ||
            std::abs(double(i) - 0.5 * l.size()) < std::abs(double(best) - 0.5 * l.size()))
          best = i;
      }
      if (best != std::string::npos) out.lines = {l.substr(0, best), l.substr(best + 1)};
    }
    double widest = 0;
    for (const auto& line : out.lines) widest = std::max(widest, text_width(cr, line));
    if (widest > label_avail && widest > 0)
      out.fs = std::max(7.0, out.fs * label_avail / widest);
  }
  return out;
}

// The colour map is piecewise linear, so a gradient with its stops reproduces it exactly.
void draw_bar_gradient(cairo_t* cr, double bar_x0, double bar_y0, double bar_w, double bar_h,
                       double bar_y1) {
  PatternPtr grad(cairo_pattern_create_linear(0, bar_y1, 0, bar_y0));
  for (int i = 0; i < kNumStops; ++i) {
    cairo_pattern_add_color_stop_rgb(grad.get(), double(i) / (kNumStops - 1),
                                     kViridis[i][0] / 255.0, kViridis[i][1] / 255.0,
                                     kViridis[i][2] / 255.0);
  }
  cairo_rectangle(cr, bar_x0, bar_y0, bar_w, bar_h);
  cairo_set_source(cr, grad.get());
  cairo_fill_preserve(cr);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 1.0);
  cairo_stroke(cr);
}

// Tick values on the nice step inside the range, with their printed labels.
std::vector<std::pair<double, std::string>> bar_ticks(const Range& range) {
  const double step = nice_step(range.lo, range.hi);
  std::vector<std::pair<double, std::string>> ticks;
  const double first = std::ceil(range.lo / step - 1e-9);
  const double last = std::floor(range.hi / step + 1e-9);
  for (double k = first; k <= last; k += 1) {
    double v = k * step;
    if (std::abs(v) < 1e-9 * step) v = 0;  // avoid "-0" and 1e-17 style labels
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    ticks.emplace_back(v, buf);
  }
  return ticks;
}

// Ticks and labels right of the bar; the tick font shrinks if the longest label would
// leave the image.
void draw_bar_ticks(cairo_t* cr, const Layout& L, const Range& range, double bar_x1,
                    double bar_y1, double bar_h) {
  const auto ticks = bar_ticks(range);
  double tick_size = 0.9 * L.fs;
  cairo_set_font_size(cr, tick_size);
  double widest_tick = 0;
  for (const auto& t : ticks) widest_tick = std::max(widest_tick, text_width(cr, t.second));
  const double tick_avail = L.W - bar_x1 - 9;
  if (widest_tick > tick_avail && widest_tick > 0) {
    tick_size = std::max(6.0, tick_size * tick_avail / widest_tick);
    cairo_set_font_size(cr, tick_size);
  }
  cairo_font_extents_t fe;
  cairo_font_extents(cr, &fe);
  for (const auto& [v, text] : ticks) {
    const double y = bar_y1 - range.fraction(v) * bar_h;
    cairo_move_to(cr, bar_x1, y);
    cairo_line_to(cr, bar_x1 + 4, y);
    cairo_stroke(cr);
    // Baseline placed so the digits are vertically centred on the tick.
    cairo_move_to(cr, bar_x1 + 7, y + 0.5 * (fe.ascent - fe.descent));
    cairo_show_text(cr, text.c_str());
  }
}

// Colour bar column: field label, gradient bar and ticks.
void draw_colour_bar(cairo_t* cr, const Layout& L, const Range& range, const PngOptions& opt) {
  const double fs = L.fs;
  const double bar_w = std::clamp(0.025 * L.W, 8.0, 30.0);
  const double bar_x0 = L.split + 0.3 * L.margin;
  const double bar_x1 = bar_x0 + bar_w;

  const BarLabel label = fit_bar_label(cr, L, bar_x0, opt.field_label);
  const std::vector<std::string>& label_lines = label.lines;
  const double line_h = 1.2 * label.fs;
  const double bar_y0 =
      L.plot_y0 + (label_lines.empty() ? 0.5 * fs : line_h * label_lines.size() + 0.8 * fs);
  const double bar_y1 = L.plot_y1 - 0.5 * fs;
  const double bar_h = std::max(1.0, bar_y1 - bar_y0);

  draw_bar_gradient(cr, bar_x0, bar_y0, bar_w, bar_h, bar_y1);
  draw_bar_ticks(cr, L, range, bar_x1, bar_y1, bar_h);

  cairo_set_font_size(cr, label.fs);
  for (std::size_t i = 0; i < label_lines.size(); ++i) {
    const double w = text_width(cr, label_lines[i]);
    const double x = std::max(2.0, std::min(bar_x0, L.W - 4 - w));
    const double y = bar_y0 - 0.6 * fs - line_h * (label_lines.size() - 1 - i);
    cairo_move_to(cr, x, y);
    cairo_show_text(cr, label_lines[i].c_str());
  }
}

// Writes the surface through a temporary file, so readers never see a half-written PNG.
void save_png(cairo_surface_t* surface, const std::string& path) {
  cairo_surface_flush(surface);
  const std::string tmp = temporary_path(path);
  const cairo_status_t st = cairo_surface_write_to_png(surface, tmp.c_str());
  if (st != CAIRO_STATUS_SUCCESS) {
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot write PNG '" + path + "': " + cairo_status_to_string(st));
  }
  replace_file(tmp, path);
}

}  // namespace

void write_field_png(const std::string& path, const std::vector<Vec2>& points,
                     const std::vector<Triangle>& triangles, const std::vector<double>& nodal_field,
                     const std::vector<int32_t>& free_particles, const PngOptions& opt) {
  check_png_inputs(path, points, triangles, nodal_field, free_particles, opt);
  const int W = opt.width, H = opt.height;

  std::unique_ptr<cairo_surface_t, CairoSurfaceDeleter> surface(
      cairo_image_surface_create(CAIRO_FORMAT_ARGB32, W, H));
  if (cairo_surface_status(surface.get()) != CAIRO_STATUS_SUCCESS) {
    throw std::runtime_error("write_field_png('" + path + "'): cannot create surface: " +
                             cairo_status_to_string(cairo_surface_status(surface.get())));
  }
  std::unique_ptr<cairo_t, CairoDeleter> ctx(cairo_create(surface.get()));
  cairo_t* cr = ctx.get();

  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);

  const Layout layout = make_layout(opt);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  const View view = fit_view(drawing_box(points, triangles, free_particles, opt), layout);
  const Range range = resolve_range(nodal_field, opt);

  draw_plot_area(cr, view, layout, points, triangles, nodal_field, free_particles, range, opt);
  if (!opt.title.empty()) draw_title(cr, layout, opt.title);
  draw_colour_bar(cr, layout, range, opt);
  save_png(surface.get(), path);
}

}  // namespace pfem
