// The seam between the PFEM increment and the time-integration family that finds its motion.
// Simulation (solver/simulation.hpp) remeshes, builds the contact interface, prescribes the
// boundary motion and numbers the equations; a TimeIntegrator then finds the displacement
// increment of the free equations, the trial state of every element and the contact trial
// state; Simulation checks and commits the result (reactions, smoothing, particle motion).
// The implicit family (Newton on quasi-static, Newmark or Bossak equilibrium) is
// solver/implicit_integrator.hpp; a scheme without a global matrix implements the same seam.
#pragma once
#include "pfem/contact/contact_state.hpp"
#include "pfem/model/model.hpp"
#include "pfem/model/particle_merging.hpp"
#include "pfem/solver/assembler.hpp"
#include "pfem/solver/prescribed_motion.hpp"
#include "pfem/solver/sparse_system.hpp"

#include <memory>
#include <string>
#include <vector>

namespace pfem {

struct PhaseTimes {
  double remesh = 0, contact = 0, assemble = 0, solve = 0, transfer = 0, output = 0;
};

struct StepReport {
  bool converged = false;
  int iterations = 0;
  int line_search_cuts = 0;   // Newton corrections halved by the backtracking line search
  bool stalled = false;       // accepted by newton.accept_residual, not by the tolerances
  double residual = 0;        // final relative residual norm
  double displacement = 0;    // final relative correction norm
  bool remeshed = false;
  std::string message;        // why it failed
  const char* backend = "";
};

// One increment from t_n to t_n + dt, as the integrator sees it.
struct Increment {
  double t_n = 0, dt = 0;
  Model* model = nullptr;
  IncrementMesh mesh;
  std::vector<StateVec>* gauss_new = nullptr;  // out: trial state per element at t_n + dt
  ContactState* contact = nullptr;
  const ParticleMerging* merging = nullptr;
  std::vector<uint8_t> in_mesh;                // particle in a triangle or interface element
  PrescribedMotion motion;                     // in: prescribed part; out: du of every particle
  DofMap dofs;
  std::vector<Vec2> fext;                      // external forces at t_n + dt
  std::vector<Vec2> residual;                  // out: nodal out-of-balance force (reactions)
  // The last converged increment, for the "previous" predictor.
  const std::vector<Vec2>* previous_increment = nullptr;
  double last_dt = 0;
  PhaseTimes* times = nullptr;
};

class TimeIntegrator {
 public:
  virtual ~TimeIntegrator() = default;
  // Inertia present: particles start in balance (a_0), free particles fly and meet contacts.
  virtual bool dynamic() const = 0;
  // Numerical dissipation (Bossak, Rayleigh damping) that damps an unresolved contact mode.
  virtual bool dissipative() const = 0;
  // Finds the increment's motion; on failure report.converged is false and the model unchanged.
  virtual StepReport solve(Increment& inc) = 0;
  // Velocity and acceleration at t_n + dt of a particle in the mesh that moved by du.
  virtual void update_motion(const Vec2& du, double dt, Vec2& v, Vec2& a) const = 0;
};

}  // namespace pfem
