// Shared set-up of the Hertz cylinder-on-block tests (validation.hertz, validation.hertz_friction):
// SPEC §5 table, "Hertz cylinder on block (§3.5.2)" of the monograph. Half model by symmetry:
// the right half of a steel disc of radius R on an aluminium block W x H (x in [0, W], y in
// [-H, 0]), touching at the origin, point load at the top of the disc on the axis, block bottom
// clamped, u_x = 0 on x = 0 for both bodies, 10 ramped quasi-static increments. Here: the data,
// Hertz's line-contact solution (Johnson, Contact Mechanics, §4.2), the case JSON and the fit of
// the computed pressure profile.
#pragma once
#include "validation_support.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace pfem::validation::hertz {

constexpr double kR = 50.0;                 // mm, cylinder radius (SPEC §5)
constexpr double kE1 = 210000, kNu1 = 0.3;  // steel cylinder
constexpr double kE2 = 70000, kNu2 = 0.3;   // aluminium block
constexpr double kF = 35000.0;              // N per mm thickness, full cylinder
constexpr double kKn = 1e6;                 // MPa, normal penalty (SPEC §5)
// Spacing along the contact zone. The penalty lets the bodies overlap by sigma_N h_c / K_N, so
// the required max penetration of 1e-3 mm at p_max = 3585 MPa needs h_c < 0.28 mm. Finer still
// because the outermost loaded node carries an exaggerated nodal pressure (its force is divided
// by half of one edge only, see the report): its weight in the RMS over x < a falls like
// sqrt(h / a), and at h = 0.25 mm it alone pushed the RMS to 6 % of p_max. 0.1 mm gives 62 nodes
// over the half-width and still runs in a few seconds thanks to the grading.
constexpr double kHc = 0.1;
// Spacing growth away from the contact zone (mm per mm), capped at kMaxBlock / kMaxCylinder.
constexpr double kGrowth = 0.1, kMaxBlock = 8.0, kMaxCylinder = 6.0;
// Body indices, in the order case_json() lists them.
constexpr int kCylinder = 0, kBlock = 1;

// Hertz line contact (SPEC §5; Johnson §4.2), F per unit thickness of the FULL cylinder:
//   E* = 2 E1 E2 / (E2 (1 - nu1^2) + E1 (1 - nu2^2)),   a = sqrt(8 F R / (pi E*)),
//   p_max = sqrt(F E* / (2 pi R)),
// and Dundurs' beta = [(1 - 2 nu1)/G1 - (1 - 2 nu2)/G2] / (2 [(1 - nu1)/G1 + (1 - nu2)/G2])
// (Johnson §5.3), which drives the partial slip under friction.
struct Reference {
  double e_star, a, p_max, beta;
};

inline Reference reference() {
  Reference h;
  h.e_star = 2 * kE1 * kE2 / (kE2 * (1 - kNu1 * kNu1) + kE1 * (1 - kNu2 * kNu2));
  h.a = std::sqrt(8 * kF * kR / (M_PI * h.e_star));
  h.p_max = std::sqrt(kF * h.e_star / (2 * M_PI * kR));
  const double G1 = kE1 / (2 * (1 + kNu1)), G2 = kE2 / (2 * (1 + kNu2));
  h.beta = ((1 - 2 * kNu1) / G1 - (1 - 2 * kNu2) / G2) /
           (2 * ((1 - kNu1) / G1 + (1 - kNu2) / G2));
  return h;
}

// Hertz pressure p(x) = p_max sqrt(1 - (x/a)^2) inside the contact, 0 outside.
inline double pressure(const Reference& ref, double x) {
  return std::abs(x) < ref.a ? ref.p_max * std::sqrt(1 - (x / ref.a) * (x / ref.a)) : 0.0;
}

// The right half of the disc, counter-clockwise from the contact point: 720 pieces over the
// half circle, so that the polygon's own chord error (~1e-4 mm) is far below the gaps that
// matter (a^2 / 2R = 0.39 mm at the contact edge).
inline nlohmann::json half_disc() {
  nlohmann::json disc = nlohmann::json::array();
  const int n = 720;
  for (int k = 0; k <= n; ++k) {
    const double t = -M_PI / 2 + M_PI * k / n;
    const double x = (k == 0 || k == n) ? 0.0 : kR * std::cos(t);
    disc.push_back({x, kR + kR * std::sin(t)});
  }
  return disc;
}

// The case for a half block W x H. `friction` is the contact pair's friction object;
// `tangent_penalty` (K_T, MPa) is written only when given (otherwise the engine's default).
inline nlohmann::json case_json(double W, double H, const std::string& title,
                                const nlohmann::json& friction = {{"law", "frictionless"}},
                                std::optional<double> tangent_penalty = std::nullopt) {
  const Reference ref = reference();
  // Fine along the contact zone (up to 1.4 a, beyond the contact edge), coarsening away from it.
  const double xc = 1.4 * ref.a;
  const double yc = kR - std::sqrt(kR * kR - xc * xc);  // the arc's height at xc
  nlohmann::json pair = {{"bodies", {"cylinder", "block"}},
                         {"normal_penalty", kKn},
                         {"shrink_factor", 0.25},
                         {"friction", friction}};
  if (tangent_penalty) pair["tangent_penalty"] = *tangent_penalty;
  return {
      {"title", title},
      {"analysis", {{"type", "plane_strain"}, {"thickness", 1.0}}},
      {"time", {{"scheme", "quasi_static"}, {"dt", 0.1}, {"end_time", 1.0}}},
      {"materials",
       {{"steel", {{"E", kE1}, {"nu", kNu1}, {"density", 7.85}}},
        {"aluminium", {{"E", kE2}, {"nu", kNu2}, {"density", 2.7}}}}},
      {"bodies",
       {{{"name", "cylinder"},
         {"material", "steel"},
         {"geometry",
          {{"polygon", half_disc()},
           {"spacing_field", graded_spacing(0.0, 0.0, xc, yc, kHc, kGrowth, kMaxCylinder)}}}},
        {{"name", "block"},
         {"material", "aluminium"},
         {"geometry",
          {{"rectangle", {0.0, -H, W, 0.0}},
           {"spacing_field", graded_spacing(0.0, 0.0, xc, 0.0, kHc, kGrowth, kMaxBlock)}}}}}},
      {"boundary_conditions",
       {// Symmetry plane x = 0 of both bodies.
        {{"select", {{"segment", {0.0, -H, 0.0, 2 * kR}}}},
         {"type", "fixed"},
         {"components", {"x"}}},
        // Clamped block bottom.
        {{"select", {{"segment", {0.0, -H, W, -H}}}}, {"type", "fixed"}}}},
      {"loads",
       {{{"type", "point_force"},
         {"select", {{"body", "cylinder"}, {"nearest", {0.0, 2 * kR}}}},
         {"value", {0.0, -0.5 * kF}},  // half model: half of the line load
         {"ramp", {{0.0, 0.0}, {1.0, 1.0}}}}}},
      {"contact", {{"pairs", nlohmann::json::array({pair})}}},
      {"output", {{"progress", false}, {"vtu", false}}},
  };
}

// Index of the outermost node with a positive pressure, the run of loaded nodes starting at the
// axis (profile sorted by x; Point has members x and p).
template <class Point>
std::size_t outermost_loaded(const std::vector<Point>& prof) {
  std::size_t last = 0;
  while (last + 1 < prof.size() && prof[last + 1].p > 0) ++last;
  return last;
}

struct ProfileFit {
  double a_fit = 0;   // half-width from the least-squares fit of p^2 = A - B x^2
  double p_fit = 0;   // sqrt(A)
  double a_zero = 0;  // where the linearly interpolated pressure first reaches zero
  double p_peak = 0;  // pressure at the axis node (x = 0)
};

// The Hertz profile is p^2 = p_max^2 (1 - x^2 / a^2): linear in x^2. The fit uses the loaded
// nodes except the outermost one, whose tributary length straddles the contact edge (its
// pressure is a force over a partly unloaded length).
template <class Point>
ProfileFit fit_profile(const std::vector<Point>& prof) {
  ProfileFit f;
  if (prof.empty()) return f;
  f.p_peak = prof.front().p;
  const std::size_t last = outermost_loaded(prof);
  f.a_zero = last + 1 < prof.size() ? prof[last + 1].x : prof[last].x;
  double s1 = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t k = 0; k < last; ++k) {
    const double X = prof[k].x * prof[k].x, Y = prof[k].p * prof[k].p;
    s1 += 1, sx += X, sy += Y, sxx += X * X, sxy += X * Y;
  }
  const double det = s1 * sxx - sx * sx;
  if (s1 < 3 || det <= 0) return f;
  const double slope = (s1 * sxy - sx * sy) / det, A = (sy - slope * sx) / s1;
  if (A > 0 && slope < 0) {
    f.p_fit = std::sqrt(A);
    f.a_fit = std::sqrt(A / -slope);
  }
  return f;
}

}  // namespace pfem::validation::hertz
