// Global sparse system: equation numbering, a compressed pattern built once per mesh, scatter
// maps per element, and the sparse direct solvers (CHOLMOD for SPD, UMFPACK for non-symmetric).
#pragma once
#include "pfem/common/assert.hpp"
#include "pfem/common/types.hpp"
#include "pfem/config/solver_settings.hpp"

#include <Eigen/SparseCore>

#include <memory>
#include <string>
#include <vector>

namespace pfem {

using SparseMatrix = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;
using VectorX = Eigen::VectorXd;

// Equation number of every particle displacement component: >= 0 free, -1 prescribed or
// not part of the system (free particles).
struct DofMap {
  std::vector<int32_t> eq;  // size 2 * n_particles
  int32_t n_free = 0;
  int32_t of(int32_t particle, int comp) const {
    PFEM_ASSERT(particle >= 0 && std::size_t(2 * particle + comp) < eq.size() && comp >= 0 &&
                    comp < 2,
                "DofMap::of: particle or component out of range");
    return eq[2 * particle + comp];
  }
};

// Nodes coupled by each element, in compressed form: element k couples (and its element
// matrix is ordered by) nodes[start[k] .. start[k+1]), two dofs per node (x, y). A triangle has
// 3 nodes; an F-bar element (fem/fbar.hpp) its whole patch.
struct ElementStencils {
  std::vector<int32_t> start{0};
  std::vector<int32_t> nodes;
  std::size_t size() const { return start.size() - 1; }
  int count(std::size_t k) const {
    PFEM_ASSERT(k < size(), "ElementStencils::count: element out of range");
    return start[k + 1] - start[k];
  }
  const int32_t* of(std::size_t k) const {
    PFEM_ASSERT(k < size(), "ElementStencils::of: element out of range");
    return nodes.data() + start[k];
  }
  void add(const int32_t* first, int n) {
    nodes.insert(nodes.end(), first, first + n);
    start.push_back(static_cast<int32_t>(nodes.size()));
  }
  void clear() {
    start.assign(1, 0);
    nodes.clear();
  }
  bool operator==(const ElementStencils& o) const { return start == o.start && nodes == o.nodes; }
  bool operator!=(const ElementStencils& o) const { return !(*this == o); }
};

// Pattern of the stiffness over the free equations, plus for every element the positions of its
// (2s)^2 entries in the value array (-1 where a dof is not free), column-major like Eigen.
class SparsePattern {
 public:
  void build(const DofMap& dofs, std::size_t n_particles, const std::vector<Triangle>& elements);
  void build(const DofMap& dofs, std::size_t n_particles, const ElementStencils& elements);
  int32_t n_eq() const { return n_eq_; }
  std::size_t nnz() const { return rows_.size(); }
  // 3-node elements only: the 36 positions of its 6x6 matrix.
  const std::array<int32_t, 36>& scatter(std::size_t element) const {
    PFEM_ASSERT(element < stencil_.size() && stencil_[element] == 3,
                "SparsePattern::scatter: not a 3-node element of the pattern");
    return scatter_[element];
  }
  // Any element: (2s)^2 positions, s = its stencil size.
  const int32_t* scatter_map(std::size_t element) const {
    PFEM_ASSERT(element < stencil_.size(), "SparsePattern::scatter_map: element out of range");
    return stencil_[element] == 3 ? scatter_[element].data() : wide_.data() + wide_start_[element];
  }
  int stencil_size(std::size_t element) const {
    PFEM_ASSERT(element < stencil_.size(), "SparsePattern::stencil_size: element out of range");
    return stencil_[element];
  }
  // Zero-valued matrix on this pattern.
  SparseMatrix make_matrix() const;
  // Same compressed structure (then a factorisation's symbolic analysis can be reused).
  bool same_structure(const SparsePattern& o) const {
    return n_eq_ == o.n_eq_ && colptr_ == o.colptr_ && rows_ == o.rows_;
  }

 private:
  int32_t n_eq_ = 0;
  std::vector<int> colptr_, rows_;
  std::vector<std::array<int32_t, 36>> scatter_;  // 3-node elements (unused entries otherwise)
  std::vector<int32_t> stencil_;                  // stencil size of every element
  std::vector<int64_t> wide_start_;               // larger stencils: offset into wide_
  std::vector<int32_t> wide_;
};

// Add a 6x6 element matrix (row/col order u0x u0y u1x u1y u2x u2y) into `values` (thread safe).
void scatter_add(double* values, const std::array<int32_t, 36>& positions, const Mat6& Ke);
// Add an n x n element matrix (column-major, n = 2s, stencil dof order); thread safe with
// atomic = true, plain adds (several times cheaper for wide stencils) from a serial loop.
void scatter_add(double* values, const int32_t* positions, const Eigen::MatrixXd& Ke,
                 bool atomic = true);

// Factorise-and-solve with the backend that fits: CHOLMOD (supernodal LL^T, AMD/METIS ordering)
// for symmetric systems, UMFPACK (LU) otherwise or when CHOLMOD finds the matrix not positive
// definite. analyze() once per pattern, factorize()/solve() every Newton iteration.
class LinearSolver {
 public:
  LinearSolver();
  ~LinearSolver();
  void set_policy(LinearSolverPolicy policy) { policy_ = policy; }
  // Returns false (and sets message()) when the matrix is singular.
  bool factorize_and_solve(const SparseMatrix& A, bool symmetric, const VectorX& b, VectorX& x,
                           bool new_pattern);
  const std::string& message() const { return message_; }
  const char* last_backend() const { return last_backend_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  LinearSolverPolicy policy_ = LinearSolverPolicy::Auto;
  std::string message_;
  const char* last_backend_ = "";
};

}  // namespace pfem
