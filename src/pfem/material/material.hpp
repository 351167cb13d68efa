// The one material-point interface (DESIGN: strategies instead of class explosions).
#pragma once
#include "pfem/common/assert.hpp"
#include "pfem/common/types.hpp"
#include "pfem/config/model_config.hpp"

#include <cmath>
#include <memory>
#include <string>
#include <vector>

namespace pfem {

// What a material sees at one Gauss point for one increment.
struct MaterialPointInput {
  Voigt E;                 // Green-Lagrange strain of the step relative to t_n, [xx yy zz 2xy]
  const StateVec* state_n; // state at t_n; its stress is the Cauchy stress at t_n (= S at E = 0)
  double dt = 0;
  double J = 1;            // volume ratio of the step (for density-dependent models)
};

// What every Material::update may assume (debug builds check it): a state at t_n, finite like
// every committed state, a finite strain (inverted steps are rejected before the material) and
// dt >= 0.
#define PFEM_ASSERT_MATERIAL_INPUT(in)                                                     \
  PFEM_ASSERT((in).state_n != nullptr && (in).state_n->allFinite(),                        \
              "material update: the state at t_n is missing or not finite");               \
  PFEM_ASSERT((in).E.allFinite() && std::isfinite((in).J) && (in).dt >= 0,                 \
              "material update: the step strain and J must be finite and dt >= 0")

struct MaterialPointOutput {
  Voigt S;                 // 2nd Piola-Kirchhoff stress relative to t_n
  Mat4 tangent;            // dS/dE
  StateVec state;          // updated internal variables (stress and density are set by the caller)
};

class Material {
 public:
  virtual ~Material() = default;
  virtual std::string type() const = 0;
  virtual void update(const MaterialPointInput& in, MaterialPointOutput& out) const = 0;
  // Stress the material carries through an increment from state_n, i.e. its S at E = 0 on the
  // branch of its elastic predictor: sigma_n for (elasto-plastic) hypoelastic models. The engine's
  // stress-rate term rotates it (kirchhoff_rate_correction, fem/triangle_kernel.hpp).
  virtual Voigt carried_stress(const StateVec& state_n, double dt) const {
    return stress_of(state_n);
  }
  // False when the tangent is not symmetric: the solver then uses LU (UMFPACK).
  virtual bool symmetric_tangent() const { return true; }
  // Stored elastic energy per unit volume of a state (for energy balances in history.csv).
  virtual double strain_energy_density(const StateVec& state) const { return 0; }
  // Initialise the internal variables of a fresh particle (its stress and density are set).
  virtual void initialise_state(StateVec& state) const {}
  // Names of the internal variables state[kInternalOffset + k], k = 0.., for output (VTU point
  // data, material-point CSV), e.g. {"eta_bar", "zone"}. Empty: none worth writing.
  virtual std::vector<std::string> internal_names() const { return {}; }
  // Internal variables that are codes, not quantities (e.g. the active zone): the transfer
  // between meshes copies them (majority / dominant element) instead of averaging them.
  virtual std::vector<int> categorical_internals() const { return {}; }
  // True when reference_density is a full (solid) density that no state should exceed (powders).
  virtual bool has_full_density() const { return false; }
  double reference_density = 0;  // tonne/mm^3: rho_ref (eta = rho / rho_ref; full density of a powder)
  double initial_density = 0;    // tonne/mm^3: the case file's "density" (a powder's bulk density)
  // Elastic moduli used for estimates (critical time step, penalty scaling).
  double young = 0, poisson = 0;
};

std::unique_ptr<Material> make_material(const MaterialConfig& config);

}  // namespace pfem
