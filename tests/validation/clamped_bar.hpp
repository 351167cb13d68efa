// The vibrating bar of newmark_energy and bossak_dissipation: 100 x 5 mm steel in plane strain,
// clamped at x = 0, on rollers (u_y = 0) along its long edges, free at x = L, so that its
// continuum problem is one-dimensional in uniaxial strain (P-wave speed).
#pragma once
#include "pfem/model/model.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstddef>
#include <string>

namespace pfem::validation::bar {

constexpr double kL = 100, kH = 5, kSpacing = 1.25;
constexpr double kE = 210000, kNu = 0.3, kDensity = 7.85;  // MPa, -, g/cm^3

// The case with the given "time" object; remesh_every 0 keeps the t = 0 connectivity.
inline nlohmann::json clamped_bar_case(const std::string& title, const nlohmann::json& time,
                                       int remesh_every) {
  return {
      {"title", title},
      {"analysis", {{"type", "plane_strain"}, {"thickness", 1.0}}},
      {"time", time},
      // Default residual tolerance 1e-8: Newton converges quadratically on this nearly linear
      // problem (2 iterations), so the accepted residuals lie far below the tests' tolerances.
      {"newton", {{"residual_tolerance", 1e-8}}},
      {"remeshing", {{"every", remesh_every}}},
      {"materials",
       {{"steel", {{"type", "linear_elastic"}, {"E", kE}, {"nu", kNu}, {"density", kDensity}}}}},
      {"bodies",
       {{{"name", "bar"},
         {"material", "steel"},
         {"geometry", {{"rectangle", {0.0, 0.0, kL, kH}}, {"spacing", kSpacing}, {"fill", "regular"}}}}}},
      {"boundary_conditions",
       {{{"select", {{"segment", {0.0, 0.0, 0.0, kH}}}}, {"type", "fixed"}},
        {{"select", {{"segment", {0.0, 0.0, kL, 0.0}}}}, {"type", "fixed"}, {"components", {"y"}}},
        {{"select", {{"segment", {0.0, kH, kL, kH}}}}, {"type", "fixed"}, {"components", {"y"}}}}},
      {"output", {{"vtu", false}, {"progress", false}}}};
}

// Constrained (P-wave) speed sqrt((lambda + 2 mu) / rho), mm/s.
inline double p_wave_speed() {
  const double lambda_2mu = kE * (1 - kNu) / ((1 + kNu) * (1 - 2 * kNu));
  return std::sqrt(lambda_2mu / (kDensity * units::g_per_cm3));
}

// The particle nearest the middle of the free end (x = L, y = H / 2).
inline std::size_t free_end_probe(const Particles& P) {
  const Vec2 c(kL, kH / 2);
  std::size_t probe = 0;
  for (std::size_t i = 0; i < P.size(); ++i)
    if ((P.x0[i] - c).norm() < (P.x0[probe] - c).norm()) probe = i;
  return probe;
}

}  // namespace pfem::validation::bar
