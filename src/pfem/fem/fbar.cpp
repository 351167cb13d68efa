#include "pfem/fem/fbar.hpp"

#include "pfem/common/assert.hpp"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>

namespace pfem {

namespace {

int dimension(AnalysisType type) { return type == AnalysisType::Axisymmetric ? 3 : 2; }

// Voigt image of C = F^T F that multiplies beta in Ebar: [C11, C22, C33, 2 C12]; C33 = F33^2 in
// axisymmetry, 0 in plane strain (Ebar_zz stays 0 there).
Voigt stretch_voigt(const StepDeformation& d, AnalysisType type) {
  const Mat2 C = d.F.transpose() * d.F;
  Voigt c;
  c << C(0, 0), C(1, 1), type == AnalysisType::Axisymmetric ? d.F33 * d.F33 : 0.0, 2 * C(0, 1);
  return c;
}

}  // namespace

VolumeChange volume_change(const TriangleGeometry& g, const StepDeformation& d, const Vec6& du,
                           AnalysisType type) {
  VolumeChange v;
  Mat2 H = Mat2::Zero();
  for (int a = 0; a < 3; ++a) H += Vec2(du[2 * a], du[2 * a + 1]) * g.grad[a].transpose();
  // det(I + H) - 1 = tr H + det H, free of the cancellation in det F - 1.
  const double jp = H.trace() + H.determinant();
  v.jm1 = jp;
  v.J = d.J;
  // d ln det F = F^-T : dF, so d ln J / du_a = F^-T grad N_a = m_a.
  const Mat2 FinvT = d.F.inverse().transpose();
  std::array<Vec2, 3> m;
  for (int a = 0; a < 3; ++a) {
    m[a] = FinvT * g.grad[a];
    v.dlnJ.segment<2>(2 * a) = m[a];
  }
  // d^2 ln det F = -tr(F^-1 dF F^-1 dF): block (a, b), entry (q, i) = -m_b[q] m_a[i].
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) v.d2lnJ.block<2, 2>(2 * a, 2 * b) = -m[b] * m[a].transpose();
  if (type == AnalysisType::Axisymmetric) {
    // J = det F * F33, F33 = 1 + sum u_r / (3 r): ln F33 adds q = 1/(3 r F33) per radial dof and
    // -q^2 per pair of radial dofs.
    const double h33 = (du[0] + du[2] + du[4]) / (3.0 * g.radius);
    v.jm1 = jp + h33 * (1.0 + jp);
    const double q = 1.0 / (3.0 * g.radius * d.F33);
    for (int a = 0; a < 3; ++a) {
      v.dlnJ[2 * a] += q;
      for (int b = 0; b < 3; ++b) v.d2lnJ(2 * a, 2 * b) -= q * q;
    }
  }
  return v;
}

void FbarPatches::build(const std::vector<Triangle>& triangles, const std::vector<uint8_t>& fbar,
                        const std::vector<TriangleGeometry>& geom, std::size_t n_particles) {
  const std::size_t ne = triangles.size();
  PFEM_ASSERT(fbar.size() == ne && geom.size() == ne,
              "FbarPatches::build: one F-bar flag and one geometry per triangle");
  PFEM_ASSERT(nodes_in_range(triangles, n_particles),
              "FbarPatches::build: a triangle node index is not a particle");
  // Node -> F-bar elements incidence and patch weights W_a = sum_{f ni a} w_f.
  std::vector<int32_t> inc_start(n_particles + 1, 0);
  std::vector<double> W(n_particles, 0.0);
  for (std::size_t e = 0; e < ne; ++e)
    if (fbar[e])
      for (int a = 0; a < 3; ++a) {
        ++inc_start[triangles[e][a] + 1];
        W[triangles[e][a]] += geom[e].weight;
      }
  for (std::size_t i = 0; i < n_particles; ++i) inc_start[i + 1] += inc_start[i];
  std::vector<int32_t> inc(inc_start.back()), fill(inc_start.begin(), inc_start.end() - 1);
  for (std::size_t e = 0; e < ne; ++e)
    if (fbar[e])
      for (int a = 0; a < 3; ++a) inc[fill[triangles[e][a]]++] = static_cast<int32_t>(e);

  node_start_.assign(1, 0);
  nodes_.clear();
  nodes_.reserve(3 * ne);
  nb_start_.assign(1, 0);
  nb_.clear();
  max_stencil_ = 3;
  std::vector<int32_t> others;
  for (std::size_t e = 0; e < ne; ++e) {
    const Triangle& t = triangles[e];
    nodes_.insert(nodes_.end(), t.begin(), t.end());
    if (fbar[e]) {
      const std::size_t nb0 = nb_.size();
      // c_ef = (1/3) sum_{a in e and f} w_f / W_a.
      for (int a = 0; a < 3; ++a)
        for (int32_t k = inc_start[t[a]]; k < inc_start[t[a] + 1]; ++k) {
          const int32_t f = inc[k];
          auto it = std::find_if(nb_.begin() + nb0, nb_.end(),
                                 [&](const Neighbour& n) { return n.element == f; });
          if (it == nb_.end()) {
            nb_.push_back(Neighbour{f, 0.0, {}});
            it = nb_.end() - 1;
          }
          it->c += geom[f].weight / (3.0 * W[t[a]]);
        }
      others.clear();
      for (std::size_t k = nb0; k < nb_.size(); ++k)
        for (int b = 0; b < 3; ++b) {
          const int32_t node = triangles[nb_[k].element][b];
          if (node != t[0] && node != t[1] && node != t[2]) others.push_back(node);
        }
      std::sort(others.begin(), others.end());
      others.erase(std::unique(others.begin(), others.end()), others.end());
      nodes_.insert(nodes_.end(), others.begin(), others.end());
      for (std::size_t k = nb0; k < nb_.size(); ++k)
        for (int b = 0; b < 3; ++b) {
          const int32_t node = triangles[nb_[k].element][b];
          int32_t pos = -1;
          for (int a = 0; a < 3; ++a)
            if (t[a] == node) pos = a;
          if (pos < 0)
            pos = 3 + static_cast<int32_t>(std::lower_bound(others.begin(), others.end(), node) -
                                           others.begin());
          nb_[k].local[b] = pos;
        }
      max_stencil_ = std::max(max_stencil_, 3 + static_cast<int>(others.size()));
    }
    node_start_.push_back(static_cast<int32_t>(nodes_.size()));
    nb_start_.push_back(static_cast<int32_t>(nb_.size()));
  }
}

FbarKinematics fbar_kinematics(const FbarPatches& patches, std::size_t e, const StepDeformation& d,
                               const std::vector<VolumeChange>& vol, AnalysisType type) {
  PFEM_ASSERT(e < patches.size() && vol.size() == patches.size(),
              "fbar_kinematics: element out of range, or not one VolumeChange per element");
  FbarKinematics k;
  const int n = 2 * patches.stencil_size(e);
  const double dim = dimension(type);
  const VolumeChange& ve = vol[e];
  // Jbar - J = sum_f c_ef (J_f - J_e) (sum_f c_ef = 1): exactly 0 when every J_f equals J_e.
  double diff = 0;
  k.dJbar = Eigen::VectorXd::Zero(n);
  for (const auto* nb = patches.neighbours_begin(e); nb != patches.neighbours_end(e); ++nb) {
    const VolumeChange& vf = vol[nb->element];
    diff += nb->c * (vf.jm1 - ve.jm1);
    // dJbar = sum_f c_ef J_f d ln J_f.
    for (int b = 0; b < 3; ++b)
      k.dJbar.segment<2>(2 * nb->local[b]) += (nb->c * vf.J) * vf.dlnJ.segment<2>(2 * b);
  }
  k.jbar = ve.J + diff;
  // beta = (Jbar/J)^(2/dim); beta - 1 by expm1 so that small strains keep their digits.
  const double log_ratio = std::log1p(diff / ve.J);
  k.beta = std::exp(2.0 * log_ratio / dim);
  const double beta_m1 = std::expm1(2.0 * log_ratio / dim);
  const double alpha = std::exp(log_ratio / dim);
  k.d.F = alpha * d.F;
  k.d.F33 = type == AnalysisType::Axisymmetric ? alpha * d.F33 : 1.0;
  k.d.J = k.jbar;
  // Ebar = (beta C - I)/2 = beta E + (beta - 1)/2 I (no zz part in plane strain).
  Voigt I;
  I << 1, 1, type == AnalysisType::Axisymmetric ? 1.0 : 0.0, 0;
  k.d.E = k.beta * d.E + 0.5 * beta_m1 * I;
  // d ln beta = (2/dim) (dJbar/Jbar - d ln J_e).
  k.dL = k.dJbar / k.jbar;
  k.dL.head<6>() -= ve.dlnJ;
  k.dL *= 2.0 / dim;
  return k;
}

Eigen::VectorXd fbar_internal_force(const TriangleGeometry& g, const StepDeformation& d,
                                    const FbarKinematics& k, const Voigt& S, AnalysisType type) {
  // dEbar = beta B du_e + (beta/2) c dL^T du: f = w (beta B^T S on e + (beta/2)(c.S) dL).
  const StrainOperator B = strain_operator(g, d, type);
  Eigen::VectorXd f = (0.5 * k.beta * stretch_voigt(d, type).dot(S) * g.weight) * k.dL;
  f.head<6>() += (k.beta * g.weight) * (B.transpose() * S);
  return f;
}

void fbar_force_and_tangent(const FbarPatches& patches, std::size_t e, const TriangleGeometry& g,
                            const StepDeformation& d, const FbarKinematics& k,
                            const std::vector<VolumeChange>& vol, const Voigt& S, const Mat4& C,
                            AnalysisType type, Eigen::VectorXd& f, Eigen::MatrixXd& K) {
  PFEM_ASSERT(e < patches.size() && vol.size() == patches.size(),
              "fbar_force_and_tangent: element out of range, or not one VolumeChange per element");
  PFEM_ASSERT(k.dL.size() == 2 * patches.stencil_size(e) && k.dJbar.size() == k.dL.size(),
              "fbar_force_and_tangent: kinematics of another stencil (fbar_kinematics of e?)");
  const double w = g.weight, beta = k.beta, dim = dimension(type);
  const StrainOperator B = strain_operator(g, d, type);
  const Voigt c = stretch_voigt(d, type);
  const Vec6 s = B.transpose() * S;  // (1/2) d(S:C)/du_e
  // A = dEbar/du = beta B (own dofs) + (beta/2) c dL^T;  f = w A^T S.
  f = (0.5 * beta * c.dot(S) * w) * k.dL;
  f.head<6>() += (beta * w) * s;
  // Material part w A^T C A, expanded so that only rank-1 terms span the stencil:
  //   beta^2 B^T C B + (beta^2/2)(B^T C c dL^T + dL c^T C B) + (beta^2/4)(c^T C c) dL dL^T.
  // Geometric part S : d^2 Ebar = (1/2) d^2 (beta S:C) with S fixed:
  //   sigma (dL dL^T + d^2 ln beta) + beta (s dL^T + dL s^T) + beta K_geo,
  //   sigma = (beta/2) S:C, K_geo = S : d^2 E (the standard initial-stress matrix);
  //   d^2 ln beta = (2/dim)(d^2 Jbar / Jbar - dJbar dJbar^T / Jbar^2 - d^2 ln J_e),
  //   d^2 Jbar = sum_f c_ef J_f (d ln J_f d ln J_f^T + d^2 ln J_f) on f's dofs.
  const double sigma = 0.5 * beta * c.dot(S);
  const double s2 = w * sigma * 2.0 / dim;
  const int n = static_cast<int>(k.dL.size());
  K.setZero(n, n);
  const Vec6 rows = w * (0.5 * beta * beta * (B.transpose() * (C * c)) + beta * s);
  const Vec6 cols = w * (0.5 * beta * beta * (B.transpose() * (C.transpose() * c)) + beta * s);
  K.noalias() += (w * (0.25 * beta * beta * c.dot(C * c) + sigma)) * k.dL * k.dL.transpose();
  K.noalias() -= (s2 / (k.jbar * k.jbar)) * k.dJbar * k.dJbar.transpose();
  K.topRows<6>().noalias() += rows * k.dL.transpose();
  K.leftCols<6>().noalias() += k.dL * cols.transpose();
  for (const auto* nb = patches.neighbours_begin(e); nb != patches.neighbours_end(e); ++nb) {
    const VolumeChange& vf = vol[nb->element];
    const Mat6 h = (s2 * nb->c * vf.J / k.jbar) * (vf.dlnJ * vf.dlnJ.transpose() + vf.d2lnJ);
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        K.block<2, 2>(2 * nb->local[a], 2 * nb->local[b]) += h.block<2, 2>(2 * a, 2 * b);
  }
  K.topLeftCorner<6, 6>() += (w * beta * beta) * (B.transpose() * C * B) - s2 * vol[e].d2lnJ +
                             beta * tangent_stiffness(g, B, Mat4::Zero(), S, type);
}

}  // namespace pfem
