// The time loop of a run: step control with automatic cut-back, output scheduling (VTU/PVD,
// PNG, history.csv), progress reporting and the run summary.
#pragma once
#include "pfem/io/case.hpp"
#include "pfem/solver/simulation.hpp"

#include <functional>
#include <map>
#include <string>

namespace pfem {

struct RunOptions {
  std::string out_dir;          // empty: no files written (tests)
  bool progress = true;         // progress line on stderr
  bool quiet = false;           // no start-up banner
};

struct RunResult {
  bool completed = false;
  std::string message;
  std::size_t increments = 0, cutbacks = 0, newton_iterations = 0;
  // Increments accepted by newton.accept_residual, and the largest residual among them.
  std::size_t stalled_increments = 0;
  double largest_stalled_residual = 0;
  // Why increments were rejected: the failure message with its numbers replaced by "#"
  // (e.g. "Newton did not converge in # iterations") -> count. summary.json "cutback_reasons".
  std::map<std::string, std::size_t> cutback_reasons;
  double final_time = 0;
  double wall_time = 0;
  double initial_mass = 0, final_mass = 0;
};

// Optional per-increment callback (tests use it to sample the state).
using IncrementObserver = std::function<void(const Simulation&, const StepReport&)>;

// Runs the case to its end time. Throws InputError for problems found while setting up; a
// numerical failure is reported in RunResult (completed = false) after the last good state has
// been written.
RunResult run_simulation(const CaseConfig& config, const RunOptions& options,
                         const IncrementObserver& observer = {});

// Scalar nodal fields by name (for probes, PNG and VTU): the kNodalQuantities of
// io/output_fields.hpp. Returns false for an unknown name.
bool nodal_scalar_field(const Simulation& sim, const std::string& name, std::vector<double>& out);
double probe_value(const Simulation& sim, const Probe& probe);

}  // namespace pfem
