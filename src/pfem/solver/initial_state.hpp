// The state at t = 0 that follows from the first mesh: particle masses (eq. 2.79) and, for
// dynamic schemes, accelerations in balance with the initial loads (Cuadro 2.1 step 1).
#pragma once
#include "pfem/model/model.hpp"
#include "pfem/model/particle_merging.hpp"

#include <vector>

namespace pfem {

// Constant particle masses: density x lumped nodal volume of the t = 0 mesh. A particle in no
// triangle gets the mass of a square cell of its spacing.
void set_initial_masses(Model& model, const std::vector<Triangle>& triangles,
                        const std::vector<StateVec>& gauss);

// a_0 = M^-1 (F_ext(0) - F_int(0)) so that dynamic runs start in balance; prescribed particles
// and particles without mass start at rest.
void set_initial_accelerations(Model& model, const ParticleMerging& merging,
                               const std::vector<Triangle>& triangles,
                               const std::vector<int32_t>& triangle_body,
                               const std::vector<StateVec>& gauss);

}  // namespace pfem
