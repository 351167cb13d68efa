// External nodal forces: gravity on the moving masses (lumped), pressure and traction on
// boundary edges, point forces.
#pragma once
#include "pfem/model/model.hpp"
#include "pfem/model/particle_merging.hpp"

#include <vector>

namespace pfem {

// Gravity, surface loads and point forces at time t on the current geometry. A merged particle
// carries none (its mass moves with its root).
std::vector<Vec2> external_forces(const Model& model, const ParticleMerging& merging, double t);

// Throws InputError for a pressure or traction load whose selection forms no boundary edge
// with both ends selected at t = 0 (it would silently apply nothing).
void check_loads_apply(const Model& model);

}  // namespace pfem
