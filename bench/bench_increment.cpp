// Cost of one PFEM increment as the particle count grows (docs/performance.md).
//
// For each size N an elastic square block (plane strain, jittered lattice, bottom fixed, pressure
// on top, quasi-static, remeshing every increment) is built through the public API
// (parse_case + Simulation). Increment 1 warms caches and allocators; increment 2 is the timed
// one and it includes a full remesh (the mesh built by the constructor serves increment 1, the
// remesh scheduled after it runs at the start of increment 2). Reported:
//   - the per-phase wall times of increment 2 from Simulation::times() (remesh, assemble, solve,
//     transfer) and the rest of advance() ("other");
//   - the raw CGAL insertion (delaunay_insert_only) and the full alpha-shape pipeline
//     (build_alpha_shape_mesh) on the very points remeshed in increment 2, min of --reps runs;
//   - a breakdown of assembly and solve, obtained by re-running the engine's steps here with the
//     engine's public functions on the final mesh (the engine itself is not instrumented);
//   - a CHOLMOD fill-reducing-ordering study (forced AMD / METIS / NESDIS, and a particle-graph
//     METIS permutation given to CHOLMOD, fresh or reused from the previous mesh).
// --timed K times increments 2..K+1 and keeps the fastest (the least disturbed on a shared
// machine); --no-orderings skips the ordering study (half the run time at 1e6).
//
// --increments N (N >= 2) runs a different study instead: the reuse of the stiffness pattern and
// of the solver's symbolic analysis across increments (Simulation keeps both while the
// connectivity, the numbering and the compressed structure are unchanged). For each size, the
// block is advanced N increments twice, with remeshing.every = 0 (kept mesh) and every = 1
// (remeshed each increment), and the phases of increment 1 (fresh pattern + analysis) are set
// against the mean of increments 2..N. Whether the engine could reuse them is decided here with
// the engine's own criteria (same ordered connectivity and numbering; same compressed structure),
// since the engine does not report it. One throwaway increment per size first takes the
// process warm-up out of the first case. The case runs to t = 1 s in 10 steps: N <= 10 stays
// within the load ramp.
#include "pfem/fem/triangle_kernel.hpp"
#include "pfem/geometry/alpha_shape_mesh.hpp"
#include "pfem/io/case.hpp"
#include "pfem/model/model.hpp"
#include "pfem/solver/simulation.hpp"
#include "pfem/solver/sparse_system.hpp"

#include <CLI/CLI.hpp>
#include <Eigen/CholmodSupport>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <omp.h>
#ifdef PFEM_BENCH_HAVE_METIS
#include <metis.h>
#endif
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <functional>
#include <iostream>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Minimum wall time of `reps` runs: the least disturbed run on a shared machine.
double min_time(int reps, const std::function<void()>& f) {
  double best = std::numeric_limits<double>::infinity();
  for (int r = 0; r < reps; ++r) {
    const auto t0 = Clock::now();
    f();
    best = std::min(best, seconds_since(t0));
  }
  return best;
}

// Process CPU times and minor page faults (all threads).
struct Usage {
  double user = 0, sys = 0;
  long minflt = 0;
  static Usage now() {
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    Usage u;
    u.user = ru.ru_utime.tv_sec + 1e-6 * ru.ru_utime.tv_usec;
    u.sys = ru.ru_stime.tv_sec + 1e-6 * ru.ru_stime.tv_usec;
    u.minflt = ru.ru_minflt;
    return u;
  }
};

std::string load_average() {
  std::ifstream f("/proc/loadavg");
  double a = 0, b = 0, c = 0;
  f >> a >> b >> c;
  return fmt::format("{:.2f} {:.2f} {:.2f}", a, b, c);
}

// Square block [0, L]^2 at spacing 1: (L + 1)^2 particles. The jitter (0.2 h, the parser's
// default) breaks the co-circular quadruples of the square lattice so the Delaunay is unique.
nlohmann::json block_case(int L) {
  const double l = L;
  return nlohmann::json::parse(fmt::format(R"({{
    "title": "bench: elastic block {0} x {0}",
    "analysis": {{"type": "plane_strain", "thickness": 1.0}},
    "time": {{"scheme": "quasi_static", "dt": 0.1, "end_time": 1.0}},
    "remeshing": {{"every": 1, "alpha": 1.2}},
    "materials": {{"steel": {{"type": "linear_elastic", "E": 210000.0, "nu": 0.3, "density": 7.85}}}},
    "bodies": [{{"name": "block", "material": "steel",
                 "geometry": {{"rectangle": [0.0, 0.0, {0}, {0}], "spacing": 1.0,
                               "fill": "jittered", "jitter": 0.2, "seed": 7}}}}],
    "boundary_conditions": [{{"select": {{"segment": [0.0, 0.0, {0}, 0.0]}}, "type": "fixed"}}],
    "loads": [{{"type": "pressure", "select": {{"segment": [0.0, {0}, {0}, {0}]}},
                "value": 10.0, "ramp": [[0.0, 0.0], [1.0, 1.0]]}}],
    "output": {{"vtu": false, "png": false, "progress": false}}
  }})",
                                           l));
}

struct OrderingResult {
  int ordering = 0;
  double analyze = 0, factorize = 0, lnz = 0, flops = 0;
  bool ok = false;
  bool upper = false;  // Eigen::Upper view instead of the engine's Eigen::Lower
  std::string label;   // set for the CHOLMOD_GIVEN experiments
};

const char* ordering_name(int o) {
  switch (o) {
    case CHOLMOD_NATURAL: return "natural";
    case CHOLMOD_AMD: return "AMD";
    case CHOLMOD_METIS: return "METIS";
    case CHOLMOD_NESDIS: return "NESDIS";
    case CHOLMOD_COLAMD: return "COLAMD";
    default: return "other";
  }
}

struct Result {
  std::size_t particles = 0, triangles = 0, nnz = 0;
  int32_t dofs = 0;
  int iterations = 0;  // linear solves of the timed increment
  std::string backend, load_before, load_after;
  double setup = 0, incr1 = 0;                                // s
  double incr = 0, remesh = 0, assemble = 0, solve = 0, transfer = 0;  // timed increment, s
  double cpu_user = 0, cpu_sys = 0;  // process CPU time during the timed increment, s
  long minflt = 0;                   // minor page faults during the timed increment
  int timed = 1;                     // increments timed after the warm-up; the fastest is kept
  bool same_mesh = false;            // remeshed connectivity identical to increment 1's
  double cgal_insert = 0, alpha_mesh = 0;                     // min of reps, s
  // Bench-side breakdown (min of reps) on the final mesh.
  double numbering = 0, pattern = 0, geometry = 0, element_loop = 0, kernels_only = 0;
  double residual_loop = 0, analyze = 0, factorize = 0, backsolve = 0;
  double scatter_atomic = 0, scatter_plain = 0;  // serial scatter of precomputed Ke
  double solver_first = 0, solver_second = 0;    // pfem::LinearSolver, 1st and 2nd call
  int default_ordering = -1;
  std::vector<OrderingResult> orderings;
  double contact = 0;  // no contact pair in this case: expected 0
  double other() const { return incr - remesh - contact - assemble - solve - transfer; }
};

// Equation numbering exactly as Simulation::advance does it: particles in the mesh, minus the
// prescribed components.
pfem::DofMap number_dofs(const pfem::Simulation& sim) {
  const pfem::Particles& P = sim.model().particles;
  const std::size_t n = P.size();
  std::vector<uint8_t> in_mesh(n, 0);
  for (const pfem::Triangle& t : sim.triangles())
    for (int32_t v : t) in_mesh[v] = 1;
  std::vector<std::array<uint8_t, 2>> prescribed(n, {0, 0});
  for (const pfem::DirichletCondition& d : sim.model().dirichlet)
    for (int32_t i : d.particles)
      for (int c = 0; c < 2; ++c)
        if (d.components[c]) prescribed[i][c] = 1;
  pfem::DofMap dofs;
  dofs.eq.assign(2 * n, -1);
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < 2; ++c)
      if (in_mesh[i] && !prescribed[i][c]) dofs.eq[2 * i + c] = dofs.n_free++;
  return dofs;
}

#ifdef PFEM_BENCH_HAVE_METIS
// Fill-reducing ordering of the DOFs from a nested dissection of the PARTICLE graph (2 DOFs per
// particle, so the graph is 2x smaller and ~4x sparser than the DOF graph CHOLMOD's METIS
// option works on). Particles with no free DOF are left out; each particle's free DOFs are
// numbered consecutively in the particle's position of the ordering.
std::vector<int> node_graph_ordering(const pfem::DofMap& dofs, std::size_t n,
                                     const std::vector<pfem::Triangle>& tris) {
  std::vector<idx_t> node_of(n, -1), particle;  // compact ids of particles with a free DOF
  for (std::size_t i = 0; i < n; ++i)
    if (dofs.eq[2 * i] >= 0 || dofs.eq[2 * i + 1] >= 0) {
      node_of[i] = static_cast<idx_t>(particle.size());
      particle.push_back(static_cast<idx_t>(i));
    }
  const idx_t nv = static_cast<idx_t>(particle.size());
  std::vector<idx_t> start(nv + 1, 0);
  for (const pfem::Triangle& t : tris)
    for (int a = 0; a < 3; ++a)
      if (node_of[t[a]] >= 0) start[node_of[t[a]] + 1] += 2;
  for (idx_t v = 0; v < nv; ++v) start[v + 1] += start[v];
  std::vector<idx_t> adj(start[nv]), fill(start.begin(), start.end() - 1);
  for (const pfem::Triangle& t : tris)
    for (int a = 0; a < 3; ++a) {
      const idx_t u = node_of[t[a]];
      if (u < 0) continue;
      for (int b = 0; b < 3; ++b)
        if (b != a && node_of[t[b]] >= 0) adj[fill[u]++] = node_of[t[b]];
    }
  // Deduplicate each adjacency list (an interior edge appears in two triangles).
  std::vector<idx_t> xadj(nv + 1, 0), adjncy;
  adjncy.reserve(adj.size() / 2);
  for (idx_t v = 0; v < nv; ++v) {
    auto first = adj.begin() + start[v], last = adj.begin() + fill[v];
    std::sort(first, last);
    last = std::unique(first, last);
    adjncy.insert(adjncy.end(), first, last);
    xadj[v + 1] = static_cast<idx_t>(adjncy.size());
  }
  std::vector<idx_t> perm(nv), iperm(nv);
  idx_t options[METIS_NOPTIONS];
  METIS_SetDefaultOptions(options);
  idx_t nvtxs = nv;
  if (nv > 0 && METIS_NodeND(&nvtxs, xadj.data(), adjncy.data(), nullptr, options, perm.data(),
                             iperm.data()) != METIS_OK)
    throw std::runtime_error("METIS_NodeND failed");
  // METIS: row k of the permuted matrix is row perm[k] of the original (CHOLMOD's Perm too).
  std::vector<int> dof_perm;
  dof_perm.reserve(dofs.n_free);
  for (idx_t k = 0; k < nv; ++k)
    for (int c = 0; c < 2; ++c) {
      const int32_t q = dofs.eq[2 * particle[perm[k]] + c];
      if (q >= 0) dof_perm.push_back(q);
    }
  return dof_perm;
}
#endif

// Re-run the steps of one assembly and one linear solve with the engine's own functions, each
// timed on its own (the same loops and OpenMP settings as Simulation::advance, du = 0: for the
// linear elastic material the cost does not depend on the values).
void breakdown(const pfem::Simulation& sim, const std::vector<pfem::Triangle>& previous_mesh,
               int reps, bool orderings, Result& r) {
  using namespace pfem;
  const Particles& P = sim.model().particles;
  const std::vector<Triangle>& tris = sim.triangles();
  const std::vector<StateVec>& gauss = sim.gauss_state();
  const Model& model = sim.model();
  const std::size_t n = P.size(), ne = tris.size();

  DofMap dofs;
  r.numbering = min_time(reps, [&] { dofs = number_dofs(sim); });

  SparsePattern pattern;
  SparseMatrix K;
  std::vector<int32_t> diagonal;
  r.pattern = min_time(reps, [&] {
    pattern = SparsePattern();
    pattern.build(dofs, n, tris);
    K = pattern.make_matrix();
    diagonal.assign(dofs.n_free, -1);
    for (int32_t col = 0; col < dofs.n_free; ++col)
      for (SparseMatrix::InnerIterator it(K, col); it; ++it)
        if (it.row() == col) diagonal[col] = static_cast<int32_t>(&it.value() - K.valuePtr());
  });
  r.nnz = pattern.nnz();

  std::vector<TriangleGeometry> geom(ne);
  r.geometry = min_time(reps, [&] {
#pragma omp parallel for schedule(static) if (ne > kParallelMinItems)
    for (std::size_t e = 0; e < ne; ++e) {
      const Triangle& t = tris[e];
      geom[e] = triangle_geometry({P.x[t[0]], P.x[t[1]], P.x[t[2]]}, model.analysis,
                                  model.thickness);
    }
  });

  const double dt = 0.1;
  std::vector<Vec2> du(n, Vec2::Zero()), fint(n);
  std::vector<StateVec> gauss_new(ne);
  // One element pass; with scatter = false the element matrices are only summed into a
  // checksum, which isolates the kernels from the atomic scatter into K.
  auto element_pass = [&](bool scatter) {
    std::fill(K.valuePtr(), K.valuePtr() + K.nonZeros(), 0.0);
    std::fill(fint.begin(), fint.end(), Vec2::Zero());
    double checksum = 0;
#pragma omp parallel for schedule(static) if (ne > kParallelMinItems) reduction(+ : checksum)
    for (std::size_t e = 0; e < ne; ++e) {
      const Triangle& t = tris[e];
      const TriangleGeometry& g = geom[e];
      Vec6 due;
      for (int a = 0; a < 3; ++a) due.segment<2>(2 * a) = du[t[a]];
      const StepDeformation d = step_deformation(g, due, model.analysis);
      const StrainOperator B = strain_operator(g, d, model.analysis);
      MaterialPointInput in;
      in.E = d.E;
      in.state_n = &gauss[e];
      in.dt = dt;
      in.J = d.J;
      MaterialPointOutput out;
      model.materials[model.bodies[0].material]->update(in, out);
      const Vec6 fe = internal_force(g, B, out.S);
      const Mat6 Ke = tangent_stiffness(g, B, out.tangent, out.S, model.analysis);
      StateVec s = out.state;
      s.segment<4>(kStressOffset) = push_forward(out.S, d);
      s[kDensityOffset] = gauss[e][kDensityOffset] / d.J;
      gauss_new[e] = s;
      if (scatter) {
        scatter_add(K.valuePtr(), pattern.scatter(e), Ke);
        for (int a = 0; a < 3; ++a)
          for (int c = 0; c < 2; ++c) {
#pragma omp atomic
            fint[t[a]][c] += fe[2 * a + c];
          }
      } else {
        checksum += Ke.sum() + fe.sum();
      }
    }
    return checksum;
  };
  volatile double sink = 0;
  r.kernels_only = min_time(reps, [&] { sink = sink + element_pass(false); });
  r.element_loop = min_time(reps, [&] { sink = sink + element_pass(true); });

  // Cost of the scatter itself, serial: the engine's scatter_add (one atomic add per entry,
  // also when the loop runs on one thread) versus plain adds to the same positions.
  std::vector<Mat6> Ke_all(std::min<std::size_t>(ne, 4000000));
  for (std::size_t e = 0; e < Ke_all.size(); ++e) Ke_all[e].setConstant(1e-3 * double(e % 7));
  r.scatter_atomic = min_time(reps, [&] {
    for (std::size_t e = 0; e < ne; ++e) scatter_add(K.valuePtr(), pattern.scatter(e), Ke_all[e]);
  });
  r.scatter_plain = min_time(reps, [&] {
    double* values = K.valuePtr();
    for (std::size_t e = 0; e < ne; ++e) {
      const auto& pos = pattern.scatter(e);
      const double* k = Ke_all[e].data();
      for (int i = 0; i < 36; ++i)
        if (pos[i] >= 0) values[pos[i]] += k[i];
    }
  });
  Ke_all = {};

  // Residual / rhs gathering pass of advance() (serial), quasi-static variant.
  VectorX rhs(dofs.n_free);
  r.residual_loop = min_time(reps, [&] {
    double res = 0, ref_int = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const Vec2 residual = -fint[i];
      ref_int += fint[i].squaredNorm();
      for (int c = 0; c < 2; ++c) {
        const int32_t q = dofs.eq[2 * i + c];
        if (q < 0) continue;
        rhs[q] = residual[c];
        res += residual[c] * residual[c];
      }
    }
    sink = sink + res + ref_int;
  });
  // Use a non-trivial right-hand side (the residual at du = 0 is ~0 for the converged state).
  rhs.setOnes();

  // CHOLMOD as LinearSolver uses it (supernodal LL^T, lower triangle), split in its three parts.
  Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower> llt;
  llt.cholmod().print = 0;
  r.analyze = min_time(reps, [&] { llt.analyzePattern(K); });
  r.factorize = min_time(reps, [&] { llt.factorize(K); });
  VectorX x;
  r.backsolve = min_time(reps, [&] { x = llt.solve(rhs); });
  if (llt.info() != Eigen::Success) std::cerr << "warning: CHOLMOD failed in the breakdown\n";

  // The engine's own LinearSolver as advance() uses it: a fresh object per increment, the first
  // call analyses + factorises + solves, the second (same pattern) factorises + solves.
  r.solver_first = r.solver_second = std::numeric_limits<double>::infinity();
  for (int k = 0; k < reps; ++k) {
    LinearSolver solver;
    solver.set_policy(pfem::LinearSolverPolicy::Auto);
    VectorX xs;
    auto t0 = Clock::now();
    solver.factorize_and_solve(K, true, rhs, xs, true);
    r.solver_first = std::min(r.solver_first, seconds_since(t0));
    t0 = Clock::now();
    solver.factorize_and_solve(K, true, rhs, xs, false);
    r.solver_second = std::min(r.solver_second, seconds_since(t0));
  }
  r.default_ordering = llt.cholmod().method[llt.cholmod().selected].ordering;

  // Fill-reducing ordering study: the engine leaves CHOLMOD's default (nmethods = 0: AMD, and
  // METIS only when AMD's fill looks poor). Analyse + factorise with each ordering forced.
  if (!orderings) return;
  const int ord_reps = n > 300000 ? 1 : reps;  // a 1e6 factorisation takes seconds
  for (int ordering : {CHOLMOD_AMD, CHOLMOD_METIS, CHOLMOD_NESDIS}) {
    Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower> f;
    f.cholmod().print = 0;
    f.cholmod().nmethods = 1;
    f.cholmod().method[0].ordering = ordering;
    OrderingResult o;
    o.ordering = ordering;
    o.analyze = min_time(ord_reps, [&] { f.analyzePattern(K); });
    o.lnz = f.cholmod().lnz;
    o.flops = f.cholmod().fl;
    o.factorize = min_time(ord_reps, [&] { f.factorize(K); });
    o.ok = f.info() == Eigen::Success;
    r.orderings.push_back(o);
  }
  // Same default settings, but CHOLMOD reads the upper triangle (K is stored in full, so either
  // view is valid): shows whether the Lower view costs an extra transpose per factorisation.
  {
    Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Upper> f;
    f.cholmod().print = 0;
    OrderingResult o;
    o.upper = true;
    o.analyze = min_time(ord_reps, [&] { f.analyzePattern(K); });
    o.ordering = f.cholmod().method[f.cholmod().selected].ordering;
    o.lnz = f.cholmod().lnz;
    o.flops = f.cholmod().fl;
    o.factorize = min_time(ord_reps, [&] { f.factorize(K); });
    o.ok = f.info() == Eigen::Success;
    r.orderings.push_back(o);
  }
#ifdef PFEM_BENCH_HAVE_METIS
  // A permutation handed to CHOLMOD (CHOLMOD_GIVEN): (1) nested dissection of the particle graph
  // of this mesh, timed including the graph build; (2) the same computed on the mesh of the
  // previous increment (particles keep their identity, so an ordering stays valid from one
  // remesh to the next), where only the symbolic analysis remains per increment.
  for (int variant = 0; variant < 2; ++variant) {
    Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower> f;  // for its configured common
    cholmod_common& c = f.cholmod();
    c.print = 0;
    c.nmethods = 1;
    c.method[0].ordering = CHOLMOD_GIVEN;
    const SparseMatrix& Kc = K;
    cholmod_sparse A = Eigen::viewAsCholmod(Kc.selfadjointView<Eigen::Lower>());
    OrderingResult o;
    o.ordering = CHOLMOD_GIVEN;
    o.label = variant == 0 ? "METIS on particle graph, given" :
                             "same, from the previous increment's mesh (reused), given";
    std::vector<int> perm;
    if (variant == 1) perm = node_graph_ordering(dofs, n, previous_mesh);
    cholmod_factor* L = nullptr;
    o.analyze = min_time(ord_reps, [&] {
      if (variant == 0) perm = node_graph_ordering(dofs, n, tris);
      if (L) cholmod_free_factor(&L, &c);
      L = cholmod_analyze_p(&A, perm.data(), nullptr, 0, &c);
    });
    o.lnz = c.lnz;
    o.flops = c.fl;
    o.factorize = min_time(ord_reps, [&] { cholmod_factorize(&A, L, &c); });
    o.ok = L && c.status == CHOLMOD_OK && L->minor == L->n;
    if (L) cholmod_free_factor(&L, &c);
    r.orderings.push_back(o);
  }
#endif
}

Result run_size(int L, int reps, int timed, bool orderings) {
  Result r;
  r.load_before = load_average();
  const pfem::CaseConfig cfg = pfem::parse_case(block_case(L));  // must outlive sim
  auto t0 = Clock::now();
  pfem::Simulation sim(cfg, pfem::build_model(cfg));
  r.setup = seconds_since(t0);
  const double dt = cfg.time.dt;

  t0 = Clock::now();
  pfem::StepReport rep = sim.advance(dt);  // warm-up increment (no remesh: constructor's mesh)
  r.incr1 = seconds_since(t0);
  if (!rep.converged) throw std::runtime_error("increment 1 did not converge: " + rep.message);

  // The points that the remesh of increment 2 triangulates (body 0, in body order).
  const pfem::Particles& P = sim.model().particles;
  const auto& ids = sim.model().bodies[0].particles;
  std::vector<pfem::Vec2> pts(ids.size());
  for (std::size_t k = 0; k < ids.size(); ++k) pts[k] = P.x[ids[k]];

  // Mesh of increment 1 (the constructor's), for the "reuse the previous ordering" experiment.
  const std::vector<pfem::Triangle> previous_mesh = sim.triangles();

  // Timed increments (2, 3, ...): keep the fastest, the least disturbed by other processes.
  // The alpha-shape references below use the points of increment 2.
  r.timed = timed;
  r.incr = std::numeric_limits<double>::infinity();
  for (int k = 0; k < timed; ++k) {
    const pfem::PhaseTimes before = sim.times();
    const Usage u0 = Usage::now();
    t0 = Clock::now();
    rep = sim.advance(dt);
    const double wall = seconds_since(t0);
    const Usage u1 = Usage::now();
    const pfem::PhaseTimes after = sim.times();
    if (!rep.converged) throw std::runtime_error("timed increment did not converge: " + rep.message);
    if (!rep.remeshed) throw std::runtime_error("timed increment did not remesh");
    if (wall >= r.incr) continue;
    r.incr = wall;
    r.remesh = after.remesh - before.remesh;
    r.contact = after.contact - before.contact;
    r.assemble = after.assemble - before.assemble;
    r.solve = after.solve - before.solve;
    r.transfer = after.transfer - before.transfer;
    r.cpu_user = u1.user - u0.user;
    r.cpu_sys = u1.sys - u0.sys;
    r.minflt = u1.minflt - u0.minflt;
    r.iterations = rep.iterations;
    r.backend = rep.backend;
  }
  {
    // Same connectivity up to triangle order and rotation (CGAL's face order is not stable).
    auto canonical = [](std::vector<pfem::Triangle> t) {
      for (auto& x : t) std::rotate(x.begin(), std::min_element(x.begin(), x.end()), x.end());
      std::sort(t.begin(), t.end());
      return t;
    };
    r.same_mesh = canonical(sim.triangles()) == canonical(previous_mesh);
  }
  r.particles = P.size();
  r.triangles = sim.triangles().size();
  r.dofs = number_dofs(sim).n_free;

  std::size_t faces = 0;
  r.cgal_insert = min_time(reps, [&] { faces = pfem::delaunay_insert_only(pts); });
  pfem::AlphaShapeParams params;
  params.alpha = cfg.remesh.alpha;
  std::size_t kept = 0;
  r.alpha_mesh = min_time(reps, [&] { kept = pfem::build_alpha_shape_mesh(pts, params).triangles.size(); });
  if (kept != r.triangles)
    std::cerr << fmt::format("note: alpha mesh has {} triangles, simulation {}\n", kept, r.triangles);
  (void)faces;

  breakdown(sim, previous_mesh, reps, orderings, r);
  r.load_after = load_average();
  return r;
}

std::string ms(double s) { return fmt::format("{:.1f}", 1e3 * s); }

std::string tables(const std::vector<Result>& rs, int reps) {
  std::ostringstream o;
  const int timed = rs.empty() ? 1 : rs.front().timed;
  o << "Times in ms (wall clock unless marked CPU). Increment 1 is the warm-up; the timed\n"
       "increment is "
    << (timed == 1 ? std::string("increment 2")
                   : fmt::format("the fastest of increments 2..{}", timed + 1))
    << ", which includes a full remesh.\nRemeshing references and the breakdown are the min of "
    << reps << " runs.\n\n";

  o << "### Phases of the timed increment (Simulation::times())\n\n"
       "| particles | triangles | DOFs | Newton solves | backend | increment | remesh | assemble | "
       "solve | transfer | other | CPU user / sys | minor faults | load avg (before / after) |\n"
       "|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---|\n";
  for (const Result& r : rs)
    o << fmt::format(
        "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} / {} | {} | {} / {} |\n",
        r.particles, r.triangles, r.dofs, r.iterations, r.backend, ms(r.incr), ms(r.remesh),
        ms(r.assemble), ms(r.solve), ms(r.transfer), ms(r.other()), ms(r.cpu_user),
        ms(r.cpu_sys), r.minflt, r.load_before, r.load_after);

  o << "\n### Remeshing vs raw CGAL insertion (target: remesh / insertion <= 1.3)\n\n"
       "| particles | CGAL insertion | build_alpha_shape_mesh | alpha / insertion | "
       "remesh phase | remesh phase / insertion |\n"
       "|---:|---:|---:|---:|---:|---:|\n";
  for (const Result& r : rs)
    o << fmt::format("| {} | {} | {} | {:.2f} | {} | {:.2f} |\n", r.particles, ms(r.cgal_insert),
                     ms(r.alpha_mesh), r.alpha_mesh / r.cgal_insert, ms(r.remesh),
                     r.remesh / r.cgal_insert);

  o << "\n### Newton: per iteration (target: assemble / solve <= 0.3 at 1e5)\n\n"
       "Each increment assembles K and the residual (solves + 1) times (the last assembly only\n"
       "confirms convergence) and factorises + solves `solves` times; the first factorisation of\n"
       "an increment also does the symbolic analysis (the pattern changes with every remesh).\n\n"
       "| particles | assemblies | assemble / assembly | solves | (factorise + solve) / solve | "
       "assemble / solve |\n"
       "|---:|---:|---:|---:|---:|---:|\n";
  for (const Result& r : rs)
    o << fmt::format("| {} | {} | {} | {} | {} | {:.2f} |\n", r.particles, r.iterations + 1,
                     ms(r.assemble / (r.iterations + 1)), r.iterations,
                     ms(r.iterations > 0 ? r.solve / r.iterations : 0.0), r.assemble / r.solve);

  o << "\n### Breakdown (bench-side re-run of the engine's steps on the final mesh, min of " << reps
    << ")\n\n"
       "| particles | nnz(K) | DOF numbering | pattern + scatter map | geometry | element kernels "
       "only | element loop with scatter | serial scatter, atomic / plain | residual gather | "
       "CHOLMOD analyse | CHOLMOD factorise | CHOLMOD solve | LinearSolver 1st / 2nd call |\n"
       "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const Result& r : rs)
    o << fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} / {} | {} | {} | {} | {} | {} / {} |\n",
                     r.particles, r.nnz, ms(r.numbering), ms(r.pattern), ms(r.geometry),
                     ms(r.kernels_only), ms(r.element_loop), ms(r.scatter_atomic),
                     ms(r.scatter_plain), ms(r.residual_loop), ms(r.analyze), ms(r.factorize),
                     ms(r.backsolve), ms(r.solver_first), ms(r.solver_second));

  o << "\n### CHOLMOD fill-reducing ordering (engine default: nmethods = 0)\n\n"
       "| particles | ordering | selected by default (Lower view, as the engine) | nnz(L) | flops | analyse | factorise |\n"
       "|---:|---|---|---:|---:|---:|---:|\n";
  for (const Result& r : rs)
    for (const OrderingResult& x : r.orderings)
      o << fmt::format("| {} | {}{} | {} | {:.3g} | {:.3g} | {} | {}{} |\n", r.particles,
                       x.label.empty() ? ordering_name(x.ordering) : x.label,
                       x.upper ? ", default, Upper view" : "",
                       !x.upper && x.ordering == r.default_ordering ? "yes" : "",
                       x.lnz, x.flops, ms(x.analyze), ms(x.factorize), x.ok ? "" : " (failed)");

  o << "\n### Setup and warm-up (not part of the targets)\n\n"
       "| particles | build_model + Simulation constructor (first mesh) | "
       "increment 1 (no remesh) | remeshed triangles identical to increment 1's |\n"
       "|---:|---:|---:|---|\n";
  for (const Result& r : rs)
    o << fmt::format("| {} | {} | {} | {} |\n", r.particles, ms(r.setup), ms(r.incr1),
                     r.same_mesh ? "yes" : "no");
  return o.str();
}

// ---------------------------------------------------------------------------------------------
// Reuse study (--increments N).

struct IncrementRecord {
  double wall = 0, remesh = 0, contact = 0, assemble = 0, solve = 0, transfer = 0;
  int iterations = 0;
  bool remeshed = false;
  bool pattern_rebuilt = true;   // ordered connectivity or numbering changed: pattern rebuilt
  bool analysis_redone = true;   // compressed structure changed: symbolic analysis redone
  std::size_t changed = 0;       // triangles not in the previous increment's mesh (as sets)
  double other() const { return wall - remesh - contact - assemble - solve - transfer; }
};

struct ReuseResult {
  int every = 0;
  std::size_t particles = 0, triangles = 0;
  int32_t dofs = 0;
  std::string backend, load_before, load_after;
  std::vector<IncrementRecord> incs;
  // Bench-side references on the final mesh (min of reps): what a reuse skips.
  double ref_pattern = 0;   // SparsePattern::build + make_matrix + diagonal search
  double ref_analyze = 0;   // CHOLMOD analyzePattern (fill-reducing ordering + symbolic)
  double ref_solver_new = 0, ref_solver_reused = 0;  // LinearSolver call, new / reused analysis
};

ReuseResult run_reuse(int L, int every, int increments, int reps, bool references) {
  using namespace pfem;
  ReuseResult r;
  r.every = every;
  r.load_before = load_average();
  nlohmann::json j = block_case(L);
  j["remeshing"]["every"] = every;
  const CaseConfig cfg = parse_case(j);  // must outlive sim
  Simulation sim(cfg, build_model(cfg));
  const double dt = cfg.time.dt;
  const std::size_t n = sim.model().particles.size();

  // Triangle set up to order and rotation (CGAL's face order is not stable).
  auto canonical = [](std::vector<Triangle> t) {
    for (auto& x : t) std::rotate(x.begin(), std::min_element(x.begin(), x.end()), x.end());
    std::sort(t.begin(), t.end());
    return t;
  };
  std::vector<Triangle> prev_tris, prev_canon;
  std::vector<int32_t> prev_eq;
  SparsePattern prev_pattern;
  for (int k = 0; k < increments; ++k) {
    const PhaseTimes before = sim.times();
    const auto t0 = Clock::now();
    const StepReport rep = sim.advance(dt);
    IncrementRecord rec;
    rec.wall = seconds_since(t0);
    const PhaseTimes after = sim.times();
    if (!rep.converged)
      throw std::runtime_error(fmt::format("increment {} did not converge: {}", k + 1, rep.message));
    rec.remesh = after.remesh - before.remesh;
    rec.contact = after.contact - before.contact;
    rec.assemble = after.assemble - before.assemble;
    rec.solve = after.solve - before.solve;
    rec.transfer = after.transfer - before.transfer;
    rec.iterations = rep.iterations;
    rec.remeshed = rep.remeshed;
    r.backend = rep.backend;
    // The engine's criteria (Simulation::advance): the triangles the increment used are
    // sim.triangles() (a remesh only happens at the start of advance); no contact here, so the
    // connectivity is the triangles alone. Checked outside the timed call.
    const std::vector<Triangle>& tris = sim.triangles();
    const DofMap dofs = number_dofs(sim);
    std::vector<Triangle> canon = canonical(tris);
    if (k > 0) {
      std::vector<Triangle> diff;
      std::set_difference(canon.begin(), canon.end(), prev_canon.begin(), prev_canon.end(),
                          std::back_inserter(diff));
      rec.changed = diff.size();
      rec.pattern_rebuilt = !(tris == prev_tris && dofs.eq == prev_eq);
      if (rec.pattern_rebuilt) {
        SparsePattern fresh;
        fresh.build(dofs, n, tris);
        rec.analysis_redone = !fresh.same_structure(prev_pattern);
        prev_pattern = std::move(fresh);
      } else {
        rec.analysis_redone = false;
      }
    } else {
      prev_pattern.build(dofs, n, tris);
    }
    prev_tris = tris;
    prev_canon = std::move(canon);
    prev_eq = dofs.eq;
    r.incs.push_back(rec);
  }
  r.particles = n;
  r.triangles = sim.triangles().size();
  r.dofs = number_dofs(sim).n_free;

  if (references) {
    const DofMap dofs = number_dofs(sim);
    SparsePattern pattern;
    SparseMatrix K;
    r.ref_pattern = min_time(reps, [&] {
      pattern = SparsePattern();
      pattern.build(dofs, n, sim.triangles());
      K = pattern.make_matrix();
      std::vector<int32_t> diagonal(dofs.n_free, -1);
      for (int32_t col = 0; col < dofs.n_free; ++col)
        for (SparseMatrix::InnerIterator it(K, col); it; ++it)
          if (it.row() == col) diagonal[col] = static_cast<int32_t>(&it.value() - K.valuePtr());
    });
    Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower> llt;  // as LinearSolver
    llt.cholmod().print = 0;
    r.ref_analyze = min_time(reps, [&] { llt.analyzePattern(K); });
    // The engine's LinearSolver on an SPD matrix of this structure (graph Laplacian + I: the
    // supernodal cost depends on the structure only): a call that analyses (fresh object, as
    // after a structure change) against one that reuses the analysis and the factor's memory.
    for (int32_t col = 0; col < dofs.n_free; ++col) {
      const double deg = static_cast<double>(K.col(col).nonZeros());
      for (SparseMatrix::InnerIterator it(K, col); it; ++it)
        it.valueRef() = it.row() == col ? deg + 1.0 : -1.0;
    }
    const VectorX b = VectorX::Ones(dofs.n_free);
    VectorX x;
    r.ref_solver_new = min_time(reps, [&] {
      LinearSolver s;
      s.factorize_and_solve(K, true, b, x, true);
    });
    LinearSolver kept;
    kept.factorize_and_solve(K, true, b, x, true);
    r.ref_solver_reused = min_time(reps, [&] { kept.factorize_and_solve(K, true, b, x, false); });
  }
  r.load_after = load_average();
  return r;
}

std::string reuse_tables(const std::vector<ReuseResult>& rs, int increments, int reps) {
  std::ostringstream o;
  o << "Times in ms (wall clock). Each case advances " << increments
    << " increments on one Simulation. Increment 1 builds the stiffness pattern and the solver's\n"
       "symbolic analysis from scratch (and warms caches and allocator); increments 2.." << increments
    << " reuse them\nwhen the engine's criteria allow (counts in the last two columns). The "
       "assemble phase includes the\npattern build, solve the analysis + factorisation + "
       "back-substitution of every Newton iteration.\n\n";
  o << "### Phases: increment 1 vs mean (min) of increments 2.." << increments << "\n\n"
       "| particles | remeshing.every | increments | Newton solves | increment | remesh | assemble | "
       "solve | transfer | other | pattern rebuilt | analysis redone | load avg (before / after) |\n"
       "|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|\n";
  for (const ReuseResult& r : rs) {
    const IncrementRecord& f = r.incs.front();
    o << fmt::format("| {} | {} | 1 | {} | {} | {} | {} | {} | {} | {} | yes | yes | {} |\n",
                     r.particles, r.every, f.iterations, ms(f.wall), ms(f.remesh),
                     ms(f.assemble), ms(f.solve), ms(f.transfer), ms(f.other()), r.load_before);
    const std::size_t m = r.incs.size() - 1;
    if (m == 0) continue;
    IncrementRecord mean, mn;
    mn.wall = mn.remesh = mn.assemble = mn.solve = mn.transfer = mn.contact =
        std::numeric_limits<double>::infinity();
    double its = 0;
    int rebuilt = 0, redone = 0, remeshed = 0;
    for (std::size_t k = 1; k < r.incs.size(); ++k) {
      const IncrementRecord& x = r.incs[k];
      mean.wall += x.wall / m;
      mean.remesh += x.remesh / m;
      mean.contact += x.contact / m;
      mean.assemble += x.assemble / m;
      mean.solve += x.solve / m;
      mean.transfer += x.transfer / m;
      mn.wall = std::min(mn.wall, x.wall);
      mn.remesh = std::min(mn.remesh, x.remesh);
      mn.assemble = std::min(mn.assemble, x.assemble);
      mn.solve = std::min(mn.solve, x.solve);
      mn.transfer = std::min(mn.transfer, x.transfer);
      its += static_cast<double>(x.iterations) / m;
      rebuilt += x.pattern_rebuilt;
      redone += x.analysis_redone;
      remeshed += x.remeshed;
    }
    double min_other = std::numeric_limits<double>::infinity();
    for (std::size_t k = 1; k < r.incs.size(); ++k) min_other = std::min(min_other, r.incs[k].other());
    auto pair = [](double a, double b) { return fmt::format("{} ({})", ms(a), ms(b)); };
    o << fmt::format("| {} | {} | 2..{} mean (min), {} remeshed | {:.2g} | {} | {} | {} | {} | {} | {} | "
                     "{} / {} | {} / {} | {} |\n",
                     r.particles, r.every, r.incs.size(), remeshed, its, pair(mean.wall, mn.wall),
                     pair(mean.remesh, mn.remesh), pair(mean.assemble, mn.assemble),
                     pair(mean.solve, mn.solve), pair(mean.transfer, mn.transfer),
                     pair(mean.other(), min_other), rebuilt, m, redone, m, r.load_after);
  }

  bool refs = false;
  for (const ReuseResult& r : rs) refs = refs || r.ref_analyze > 0;
  if (refs) {
    o << "\n### What a reuse skips (bench-side, final mesh of the every = 0 run, min of " << reps
      << ")\n\n"
         "| particles | triangles | DOFs | pattern + scatter map + diagonal search | CHOLMOD analyse | "
         "LinearSolver call: new analysis / reused |\n"
         "|---:|---:|---:|---:|---:|---:|\n";
    for (const ReuseResult& r : rs)
      if (r.ref_analyze > 0)
        o << fmt::format("| {} | {} | {} | {} | {} | {} / {} |\n", r.particles, r.triangles,
                         r.dofs, ms(r.ref_pattern), ms(r.ref_analyze), ms(r.ref_solver_new),
                         ms(r.ref_solver_reused));
  }

  o << "\n### Every increment\n\n"
       "| particles | every | increment # | remeshed | pattern rebuilt | triangles changed | "
       "analysis redone | Newton solves | increment | remesh | assemble | solve | transfer | "
       "other |\n"
       "|---:|---:|---:|---|---|---:|---|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const ReuseResult& r : rs)
    for (std::size_t k = 0; k < r.incs.size(); ++k) {
      const IncrementRecord& x = r.incs[k];
      auto yn = [](bool b) { return b ? "yes" : "no"; };
      o << fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
                       r.particles, r.every, k + 1, yn(x.remeshed), yn(x.pattern_rebuilt),
                       k == 0 ? std::string("-") : std::to_string(x.changed), yn(x.analysis_redone), x.iterations, ms(x.wall), ms(x.remesh),
                       ms(x.assemble), ms(x.solve), ms(x.transfer), ms(x.other()));
    }
  return o.str();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Per-phase cost of one PFEM increment (elastic block, remeshing every increment)"};
  std::vector<double> sizes{1e4, 1e5, 1e6};
  std::string out;
  int reps = 3;
  app.add_option("-n,--sizes", sizes, "particle counts (approximate: (L+1)^2 with L = round(sqrt(N)) - 1)")
      ->delimiter(',');
  app.add_option("-o,--out", out, "also write the markdown tables to this file");
  app.add_option("-r,--reps", reps, "repetitions for the min-of timings")->check(CLI::PositiveNumber);
  bool orderings = true;
  int timed = 1;
  app.add_option("-t,--timed", timed,
                 "increments timed after the warm-up increment; the fastest is reported")
      ->check(CLI::PositiveNumber);
  app.add_flag("--orderings,!--no-orderings", orderings,
               "also time CHOLMOD with AMD / METIS / NESDIS forced (default on)");
  int increments = 1;
  app.add_option("--increments", increments,
                 "N >= 2: instead of the one-increment study, advance N increments with "
                 "remeshing.every = 0 and = 1 and compare increment 1 with the mean of 2..N "
                 "(pattern and solver-analysis reuse); default 1")
      ->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);

  if (increments > 1) {
    std::vector<ReuseResult> results;
    for (double N : sizes) {
      const int L = std::max(2, static_cast<int>(std::lround(std::sqrt(N))) - 1);
      {
        // Process warm-up (allocator, page cache of the code, OpenBLAS/OpenMP pools) on a
        // throwaway Simulation, so that it is not charged to the first case's increment 1.
        const pfem::CaseConfig cfg = pfem::parse_case(block_case(L));
        pfem::Simulation warm(cfg, pfem::build_model(cfg));
        warm.advance(cfg.time.dt);
      }
      for (int every : {0, 1}) {
        std::cerr << fmt::format("N ~ {:.0f}: block {} x {}, every = {}, {} increments (load {})\n",
                                 N, L, L, every, increments, load_average());
        results.push_back(run_reuse(L, every, increments, reps, every == 0));
      }
    }
    std::ostringstream text;
    text << "OpenMP threads: " << omp_get_max_threads() << "\n\n"
         << reuse_tables(results, increments, reps);
    std::cout << text.str();
    if (!out.empty()) {
      std::ofstream f(out);
      if (!f) {
        std::cerr << "cannot write " << out << "\n";
        return 1;
      }
      f << text.str();
    }
    return 0;
  }

  std::vector<Result> results;
  for (double N : sizes) {
    const int L = std::max(2, static_cast<int>(std::lround(std::sqrt(N))) - 1);
    std::cerr << fmt::format("N ~ {:.0f}: block {} x {} (load {})\n", N, L, L, load_average());
    results.push_back(run_size(L, reps, timed, orderings));
  }
  std::ostringstream header;
  header << "OpenMP threads: " << omp_get_max_threads() << "\n\n";
  const std::string text = header.str() + tables(results, reps);
  std::cout << text;
  if (!out.empty()) {
    std::ofstream f(out);
    if (!f) {
      std::cerr << "cannot write " << out << "\n";
      return 1;
    }
    f << text;
  }
  return 0;
}
