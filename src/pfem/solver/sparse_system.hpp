// Global sparse system: equation numbering, a compressed pattern built once per mesh, scatter
// maps per element, and the sparse direct solvers (CHOLMOD for SPD, UMFPACK for non-symmetric).
#pragma once
#include "pfem/common/types.hpp"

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
  int32_t of(int32_t particle, int comp) const { return eq[2 * particle + comp]; }
};

// Pattern of the stiffness over the free equations, plus for every 3-node element the 36
// positions of its entries in the value array (-1 where a dof is not free).
class SparsePattern {
 public:
  void build(const DofMap& dofs, std::size_t n_particles, const std::vector<Triangle>& elements);
  int32_t n_eq() const { return n_eq_; }
  std::size_t nnz() const { return rows_.size(); }
  const std::array<int32_t, 36>& scatter(std::size_t element) const { return scatter_[element]; }
  // Zero-valued matrix on this pattern.
  SparseMatrix make_matrix() const;
  // Same compressed structure (then a factorisation's symbolic analysis can be reused).
  bool same_structure(const SparsePattern& o) const {
    return n_eq_ == o.n_eq_ && colptr_ == o.colptr_ && rows_ == o.rows_;
  }

 private:
  int32_t n_eq_ = 0;
  std::vector<int> colptr_, rows_;
  std::vector<std::array<int32_t, 36>> scatter_;
};

// Add a 6x6 element matrix (row/col order u0x u0y u1x u1y u2x u2y) into `values` (thread safe).
void scatter_add(double* values, const std::array<int32_t, 36>& positions, const Mat6& Ke);

// Factorise-and-solve with the backend that fits: CHOLMOD (supernodal LL^T, AMD/METIS ordering)
// for symmetric systems, UMFPACK (LU) otherwise or when CHOLMOD finds the matrix not positive
// definite. analyze() once per pattern, factorize()/solve() every Newton iteration.
class LinearSolver {
 public:
  LinearSolver();
  ~LinearSolver();
  // policy: "auto" | "cholmod" | "umfpack"
  void set_policy(const std::string& policy) { policy_ = policy; }
  // Returns false (and sets message()) when the matrix is singular.
  bool factorize_and_solve(const SparseMatrix& A, bool symmetric, const VectorX& b, VectorX& x,
                           bool new_pattern);
  const std::string& message() const { return message_; }
  const char* last_backend() const { return last_backend_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string policy_ = "auto";
  std::string message_;
  const char* last_backend_ = "";
};

}  // namespace pfem
