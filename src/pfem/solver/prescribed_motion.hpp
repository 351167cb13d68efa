// Prescribed motion of one increment: Dirichlet conditions (fixed, displacement, velocity, rigid
// rotation) and rigid tools, and the equation numbering that follows from them.
#pragma once
#include "pfem/model/model.hpp"
#include "pfem/solver/sparse_system.hpp"

#include <array>
#include <vector>

namespace pfem {

struct PrescribedMotion {
  std::vector<Vec2> du;                           // prescribed components set, others zero
  std::vector<std::array<uint8_t, 2>> prescribed;  // per particle and component
};

// The increments that the boundary conditions and tools prescribe from t_n to t_n + dt.
PrescribedMotion prescribe_motion(const Model& model, double t_n, double dt);

// Equations of the increment: every component of a particle in the mesh or in an interface
// element (in_mesh) that is not prescribed.
DofMap number_equations(const std::vector<uint8_t>& in_mesh,
                        const std::vector<std::array<uint8_t, 2>>& prescribed);

// Exact integral over [t0, t1] of column col of a piecewise-linear table.
double integrate_table(const TimeTable& table, int col, double t0, double t1);

}  // namespace pfem
