// The solver settings of a case: time integration, the Newton loop, remeshing. They are read
// from the case file's `time`, `newton` and `remeshing` sections (io/case.cpp); docs/case-file.md
// documents every option.
#pragma once
#include "pfem/config/enum_names.hpp"

#include <utility>
#include <vector>

namespace pfem {

#define PFEM_TIME_SCHEMES(X) X(QuasiStatic, "quasi_static") X(Newmark, "newmark") X(Bossak, "bossak")
PFEM_OPTION_ENUM(TimeScheme, PFEM_TIME_SCHEMES)

// Initial guess of an increment's free displacements (Cuadro 2.1 step 3).
#define PFEM_PREDICTORS(X) X(Zero, "zero") X(Previous, "previous") X(Newmark, "newmark")
PFEM_OPTION_ENUM(Predictor, PFEM_PREDICTORS)

struct TimeConfig {
  TimeScheme scheme = TimeScheme::QuasiStatic;
  double dt = 0;                              // s (with stages: the first stage's)
  // Stages of constant nominal step: (start time, dt), the first at t = 0, start times
  // increasing (time.dt given as a table [[t, dt], ...]). Empty: one stage, dt.
  std::vector<std::pair<double, double>> dt_stages;
  // The nominal step at time t, and the start of the next stage after t (infinity: none).
  double dt_at(double t) const;
  double next_stage_after(double t) const;
  double min_stage_dt() const;
  double end_time = 0;                        // s
  double newmark_beta = 0.25, newmark_gamma = 0.5;
  double bossak_alpha = -1.0 / 3.0;
  Predictor predictor = Predictor::Zero;
  double rayleigh_mass = 0, rayleigh_stiffness = 0;  // C = a M + b K
  int max_cutbacks = 6;                       // halvings of dt before giving up
  double min_dt = 0;                          // 0: dt / 2^max_cutbacks
};

// Sparse direct solver of the Newton corrections: CHOLMOD for symmetric tangents, UMFPACK (LU)
// otherwise (auto), or one of them always.
#define PFEM_LINEAR_SOLVERS(X) X(Auto, "auto") X(Cholmod, "cholmod") X(Umfpack, "umfpack")
PFEM_OPTION_ENUM(LinearSolverPolicy, PFEM_LINEAR_SOLVERS)

struct NewtonConfig {
  int max_iterations = 25;
  double residual_tolerance = 1e-8;           // relative to the reference force norm
  double displacement_tolerance = 1e-8;       // relative to the increment norm
  double penetration_tolerance = 1e-3;        // relative to h (used by contact)
  LinearSolverPolicy linear_solver = LinearSolverPolicy::Auto;
  // Backtracking line search (halve a correction that raises the residual or inverts an
  // element). Off by default: with contact-set changes a rising residual is normal Newton.
  bool line_search = false;
  // Iterations after which the open / stick / slip states of the interface elements are frozen
  // (0: never). A state that flips back and forth between iterations (the slip direction at a
  // nearly sticking contact, a gap at zero) makes Newton cycle; frozen, the step converges, and
  // it is accepted only if the frozen states add no more than sqrt(residual_tolerance) (relative)
  // to the residual the contact laws themselves give.
  int contact_freeze_after = 0;
  // Reject a converged increment that moves a particle by more than this many of its spacings
  // h (0: no limit); the step is then cut back like a failed one.
  double max_increment_over_h = 0;
  // Accept an increment whose Newton loop used up max_iterations if its best iterate has a
  // relative residual of at most this (0: never). For kinks at the solution (a material point
  // or contact flipping state at every iteration) that keep the residual just above the
  // tolerance at any step size.
  double accept_residual = 0;
  // Print one line per Newton iteration to stderr (residual, correction, contact state).
  bool trace = false;
};

// How Gauss-point values return to the particles after an increment (SPEC §4): the increment
// of each value is smoothed and added to the particle's (incremental), or the value itself is
// smoothed (total).
#define PFEM_SMOOTHING_MODES(X) X(Incremental, "incremental") X(Total, "total")
PFEM_OPTION_ENUM(SmoothingMode, PFEM_SMOOTHING_MODES)

struct RemeshConfig {
  double alpha = 1.2;                         // alpha-shape parameter (SPEC §2)
  int every = 1;                              // remesh every N increments; 0 = never (t=0 mesh kept)
  SmoothingMode smoothing = SmoothingMode::Incremental;
  // An element of the new mesh with the same three particles as one of the old mesh keeps that
  // element's Gauss-point state instead of the average of its nodes (no remeshing jump there).
  bool keep_element_state = false;
  // Two particles of a body closer than this times their initial spacing h0 are merged: the
  // one with the larger index follows the other from then on (0 = off). See
  // docs/case-file.md#remeshing.
  double merge_distance = 0;
  // After a remeshing, body triangles that a paired rigid tool reaches into deeper than this
  // times their h are removed (geometry/wall_overlap.hpp; 0 = off).
  double tool_overlap_depth = 0.05;
};

}  // namespace pfem
