// Information transfer between meshes (SPEC §4, monograph §2.4): the particles carry the state;
// Gauss points get it by interpolation and give back only the increment of each step.
#pragma once
#include "pfem/common/types.hpp"
#include "pfem/config/solver_settings.hpp"

#include <vector>

namespace pfem {

// Per triangle, a bit mask over the StateVec components that hold codes (a material's
// categorical_internals(), e.g. the active zone): they are copied, never averaged. Empty: none.
using CategoricalMasks = std::vector<uint32_t>;
static_assert(StateVec::SizeAtCompileTime <= 32, "CategoricalMasks has 32 bits per triangle");

// Nodes -> Gauss points of the new mesh with the new shape functions (eqs. 2.44-2.46);
// one Gauss point at the centroid, N_a = 1/3.
void interpolate_to_gauss_points(const std::vector<Triangle>& triangles,
                                 const std::vector<StateVec>& nodal,
                                 std::vector<StateVec>& gauss,
                                 const CategoricalMasks& categorical = {});

// remeshing.keep_element_state: a triangle of the new mesh made of the same three particles, in
// the same order, as a triangle of the old mesh takes that element's state in `gauss` instead of
// the interpolated one, so the remeshing changes nothing where the connectivity did not change.
// Returns how many triangles kept their state.
std::size_t keep_surviving_states(const std::vector<Triangle>& old_triangles,
                                  const std::vector<StateVec>& old_states,
                                  const std::vector<Triangle>& triangles,
                                  std::vector<StateVec>& gauss);

// Gauss points -> nodes with the lumped (row-sum) projection T_ii = sum_e w_e / 3 (eq. 2.36 in
// its lumped reading, so a constant field is reproduced exactly):
//  Incremental (default, eqs. 2.31-2.43): nodal += T^-1 sum_e (w_e/3) (gauss_new - gauss_old)_e
//  Total (only for the comparison test):   nodal  = T^-1 sum_e (w_e/3) gauss_new_e
// Nodes touched by no triangle keep their value. `weights` are the element volumes.
// Categorical components: a Gauss point takes the value most of its three nodes hold (the least
// one if all three differ); a node takes the value of its largest adjacent element.
void smooth_to_nodes(const std::vector<Triangle>& triangles, const std::vector<double>& weights,
                     const std::vector<StateVec>& gauss_new, const std::vector<StateVec>& gauss_old,
                     SmoothingMode mode, std::vector<StateVec>& nodal,
                     const CategoricalMasks& categorical = {});

}  // namespace pfem
