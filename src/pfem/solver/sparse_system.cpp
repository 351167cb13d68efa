#include "pfem/solver/sparse_system.hpp"

#include <Eigen/CholmodSupport>
#include <Eigen/UmfPackSupport>

#include <algorithm>

namespace pfem {

void SparsePattern::build(const DofMap& dofs, std::size_t n_particles,
                          const std::vector<Triangle>& elements) {
  ElementStencils stencils;
  stencils.start.reserve(elements.size() + 1);
  stencils.nodes.reserve(3 * elements.size());
  for (const Triangle& t : elements) stencils.add(t.data(), 3);
  build(dofs, n_particles, stencils);
}

void SparsePattern::build(const DofMap& dofs, std::size_t n_particles,
                          const ElementStencils& elements) {
  PFEM_ASSERT(dofs.eq.size() == 2 * n_particles, "SparsePattern::build: two dofs per particle");
  PFEM_ASSERT(std::all_of(elements.nodes.begin(), elements.nodes.end(),
                          [&](int32_t i) { return i >= 0 && std::size_t(i) < n_particles; }),
              "SparsePattern::build: an element node index is not a particle");
  PFEM_ASSERT(std::all_of(dofs.eq.begin(), dofs.eq.end(),
                          [&](int32_t q) { return q >= -1 && q < dofs.n_free; }),
              "SparsePattern::build: an equation number outside [-1, n_free)");
  n_eq_ = dofs.n_free;
  const std::size_t ne = elements.size();
  // Node adjacency (including the node itself) by counting sort, then sort + unique per node.
  std::vector<int64_t> start(n_particles + 1, 0);
  for (std::size_t e = 0; e < ne; ++e) {
    const int s = elements.count(e);
    const int32_t* t = elements.of(e);
    for (int a = 0; a < s; ++a) start[t[a] + 1] += s;
  }
  for (std::size_t i = 0; i < n_particles; ++i) start[i + 1] += start[i];
  std::vector<int32_t> adj(start.back());
  std::vector<int64_t> fill(start.begin(), start.end() - 1);
  for (std::size_t e = 0; e < ne; ++e) {
    const int s = elements.count(e);
    const int32_t* t = elements.of(e);
    for (int a = 0; a < s; ++a)
      for (int b = 0; b < s; ++b) adj[fill[t[a]]++] = t[b];
  }
  std::vector<int> degree(n_particles, 0);
  for (std::size_t i = 0; i < n_particles; ++i) {
    auto first = adj.begin() + start[i], last = adj.begin() + start[i + 1];
    std::sort(first, last);
    degree[i] = static_cast<int>(std::unique(first, last) - first);
  }
  // Columns in equation order. Equations increase with particle index and component, so rows
  // listed by sorted neighbour then component come out sorted.
  colptr_.assign(n_eq_ + 1, 0);
  for (std::size_t j = 0; j < n_particles; ++j)
    for (int cj = 0; cj < 2; ++cj) {
      const int32_t col = dofs.of(static_cast<int32_t>(j), cj);
      if (col < 0) continue;
      int count = 0;
      for (int k = 0; k < degree[j]; ++k)
        for (int ck = 0; ck < 2; ++ck) count += dofs.of(adj[start[j] + k], ck) >= 0;
      colptr_[col + 1] = count;
    }
  for (int32_t c = 0; c < n_eq_; ++c) colptr_[c + 1] += colptr_[c];
  rows_.resize(colptr_.back());
  for (std::size_t j = 0; j < n_particles; ++j)
    for (int cj = 0; cj < 2; ++cj) {
      const int32_t col = dofs.of(static_cast<int32_t>(j), cj);
      if (col < 0) continue;
      int pos = colptr_[col];
      for (int k = 0; k < degree[j]; ++k)
        for (int ck = 0; ck < 2; ++ck) {
          const int32_t row = dofs.of(adj[start[j] + k], ck);
          if (row >= 0) rows_[pos++] = row;
        }
    }
  // Scatter maps: 3-node elements in scatter_, larger stencils in wide_.
  scatter_.resize(ne);
  stencil_.resize(ne);
  wide_start_.assign(ne, 0);
  int64_t wide_size = 0;
  for (std::size_t e = 0; e < ne; ++e) {
    const int s = elements.count(e);
    stencil_[e] = s;
    if (s == 3) continue;
    wide_start_[e] = wide_size;
    wide_size += int64_t(4) * s * s;
  }
  wide_.assign(wide_size, -1);
  auto position = [&](int32_t row, int32_t col) {
    if (col < 0 || row < 0) return int32_t(-1);
    auto first = rows_.begin() + colptr_[col], last = rows_.begin() + colptr_[col + 1];
    return static_cast<int32_t>(std::lower_bound(first, last, row) - rows_.begin());
  };
#pragma omp parallel for schedule(static) if (ne > kParallelMinItems)
  for (std::size_t e = 0; e < ne; ++e) {
    const int s = elements.count(e), n = 2 * s;
    const int32_t* t = elements.of(e);
    int32_t* out = s == 3 ? scatter_[e].data() : wide_.data() + wide_start_[e];
    for (int b = 0; b < n; ++b) {
      const int32_t col = dofs.of(t[b / 2], b % 2);
      for (int a = 0; a < n; ++a)
        out[n * b + a] = position(dofs.of(t[a / 2], a % 2), col);  // column-major n x n
    }
  }
}

SparseMatrix SparsePattern::make_matrix() const {
  SparseMatrix A(n_eq_, n_eq_);
  A.resizeNonZeros(static_cast<Eigen::Index>(rows_.size()));
  std::copy(colptr_.begin(), colptr_.end(), A.outerIndexPtr());
  std::copy(rows_.begin(), rows_.end(), A.innerIndexPtr());
  std::fill(A.valuePtr(), A.valuePtr() + rows_.size(), 0.0);
  return A;
}

void scatter_add(double* values, const std::array<int32_t, 36>& positions, const Mat6& Ke) {
  const double* k = Ke.data();  // column-major
  for (int i = 0; i < 36; ++i) {
    const int32_t p = positions[i];
    if (p < 0) continue;
#pragma omp atomic
    values[p] += k[i];
  }
}

void scatter_add(double* values, const int32_t* positions, const Eigen::MatrixXd& Ke,
                 bool atomic) {
  PFEM_ASSERT(Ke.rows() == Ke.cols() && Ke.rows() % 2 == 0,
              "scatter_add: an element matrix is square, two dofs per node");
  const double* k = Ke.data();  // column-major
  const Eigen::Index size = Ke.size();
  if (!atomic) {
    for (Eigen::Index i = 0; i < size; ++i)
      if (positions[i] >= 0) values[positions[i]] += k[i];
    return;
  }
  for (Eigen::Index i = 0; i < size; ++i) {
    const int32_t p = positions[i];
    if (p < 0) continue;
#pragma omp atomic
    values[p] += k[i];
  }
}

struct LinearSolver::Impl {
  Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower> cholmod;
  Eigen::UmfPackLU<SparseMatrix> umfpack;
  bool cholmod_analyzed = false, umfpack_analyzed = false;
  // A failed Cholesky is expected (we fall back to LU): keep CHOLMOD from printing warnings.
  Impl() { cholmod.cholmod().print = 0; }
};

LinearSolver::LinearSolver() : impl_(std::make_unique<Impl>()) {}
LinearSolver::~LinearSolver() = default;

bool LinearSolver::factorize_and_solve(const SparseMatrix& A, bool symmetric, const VectorX& b,
                                       VectorX& x, bool new_pattern) {
  PFEM_ASSERT(A.rows() == A.cols() && b.size() == A.rows(),
              "factorize_and_solve: square matrix and a right-hand side of its size");
  message_.clear();
  if (A.rows() == 0) {
    x.resize(0);
    return true;
  }
  if (new_pattern) impl_->cholmod_analyzed = impl_->umfpack_analyzed = false;
  const bool try_cholmod = policy_ == LinearSolverPolicy::Cholmod || (policy_ == LinearSolverPolicy::Auto && symmetric);
  if (try_cholmod) {
    if (!impl_->cholmod_analyzed) {
      impl_->cholmod.analyzePattern(A);
      impl_->cholmod_analyzed = true;
    }
    impl_->cholmod.factorize(A);
    if (impl_->cholmod.info() == Eigen::Success) {
      x = impl_->cholmod.solve(b);
      if (impl_->cholmod.info() == Eigen::Success && x.allFinite()) {
        last_backend_ = "cholmod";
        return true;
      }
    }
    if (policy_ == LinearSolverPolicy::Cholmod) {
      message_ = "CHOLMOD: matrix not positive definite (is every body constrained?)";
      return false;
    }
  }
  if (!impl_->umfpack_analyzed) {
    impl_->umfpack.analyzePattern(A);
    impl_->umfpack_analyzed = true;
  }
  impl_->umfpack.factorize(A);
  if (impl_->umfpack.info() != Eigen::Success) {
    message_ = "UMFPACK: singular matrix (a body or particle is not constrained)";
    return false;
  }
  x = impl_->umfpack.solve(b);
  last_backend_ = "umfpack";
  // ||A|| ||x|| / ||b|| bounds the condition number from below; near 1/eps the matrix is
  // singular to working precision (an unconstrained rigid-body mode, typically).
  const double a_max = Eigen::Map<const VectorX>(A.valuePtr(), A.nonZeros()).cwiseAbs().maxCoeff();
  const double b_max = b.cwiseAbs().maxCoeff();
  if (!x.allFinite() || (b_max > 0 && a_max * x.cwiseAbs().maxCoeff() > 1e14 * b_max)) {
    message_ = "singular matrix (a body or a particle is not constrained: add supports or "
               "contact, or use a dynamic scheme)";
    return false;
  }
  return true;
}

}  // namespace pfem
