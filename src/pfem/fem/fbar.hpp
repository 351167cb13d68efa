// F-bar linear triangles with the volume change averaged over node patches (opt-in per body,
// "formulation": "fbar"; docs/case-file.md). Remedy for the volumetric locking of the 1-point
// triangle under isochoric (plastic, nearly incompressible) flow.
//
// Per increment (reference t_n, notation of triangle_kernel.hpp), for every F-bar element e with
// weight w_e and step Jacobian J_e = det F_e (* F33_e):
//   nodal ratio     J_a    = sum_{f ni a} w_f J_f / W_a,   W_a = sum_{f ni a} w_f
//   element ratio   Jbar_e = (J_a + J_b + J_c) / 3 = sum_f c_ef J_f,
//                   c_ef   = (1/3) sum_{a in e and f} w_f / W_a   (sum_f c_ef = 1)
//   modified F      Fbar_e = alpha F_e, alpha = (Jbar_e / J_e)^(1/dim), det Fbar_e = Jbar_e
//                   (plane strain: dim = 2, F33 = 1 kept; axisymmetric: dim = 3, F33 scaled too)
//   strain          Ebar_e = (Fbar^T Fbar - I)/2 = beta E_e + (beta - 1)/2 I,  beta = alpha^2
// (de Souza Neto, Peric, Dutko, Owen 1996, F-bar; nodal averaging of the volume as in Bonet and
// Burton 1998). The material sees Ebar and J = Jbar; the push-forward and the density use Fbar
// and Jbar. The internal virtual work sum_e w_e S_e : dEbar_e couples every node of the patch
// of e (the nodes of all elements sharing a node with e): that patch is the element's stencil.
#pragma once
#include "pfem/common/types.hpp"
#include "pfem/fem/triangle_kernel.hpp"

#include <vector>

namespace pfem {

// Volume change of one element's step and its derivatives with respect to du_e (6 dofs).
struct VolumeChange {
  double J = 1;                  // det F * F33
  double jm1 = 0;                // J - 1, without the cancellation of forming J first
  Vec6 dlnJ = Vec6::Zero();      // d ln J / d du_e
  Mat6 d2lnJ = Mat6::Zero();     // d^2 ln J / d du_e^2
};

VolumeChange volume_change(const TriangleGeometry& g, const StepDeformation& d, const Vec6& du,
                           AnalysisType type);

// Patches of an increment (fixed during Newton): every element's stencil (its own three nodes
// first, then for an F-bar element the other nodes of its patch, ascending) and, for F-bar
// elements, the coefficients c_ef with the positions of f's nodes in e's stencil.
class FbarPatches {
 public:
  struct Neighbour {
    int32_t element = -1;
    double c = 0;                   // dJbar_e / dJ_f
    std::array<int32_t, 3> local{}; // stencil position of each of f's nodes
  };
  // fbar[e] != 0 marks the F-bar elements; the others keep their 3-node stencil.
  void build(const std::vector<Triangle>& triangles, const std::vector<uint8_t>& fbar,
             const std::vector<TriangleGeometry>& geom, std::size_t n_particles);
  std::size_t size() const { return node_start_.size() - 1; }
  bool is_fbar(std::size_t e) const { return nb_start_[e + 1] > nb_start_[e]; }
  int stencil_size(std::size_t e) const { return node_start_[e + 1] - node_start_[e]; }
  const int32_t* stencil(std::size_t e) const { return nodes_.data() + node_start_[e]; }
  const Neighbour* neighbours_begin(std::size_t e) const { return nb_.data() + nb_start_[e]; }
  const Neighbour* neighbours_end(std::size_t e) const { return nb_.data() + nb_start_[e + 1]; }
  // Largest stencil (nodes), for sizing buffers.
  int max_stencil() const { return max_stencil_; }

 private:
  std::vector<int32_t> node_start_{0}, nodes_;
  std::vector<int32_t> nb_start_{0};
  std::vector<Neighbour> nb_;
  int max_stencil_ = 3;
};

// Modified kinematics of an F-bar element and the first derivatives over its stencil.
struct FbarKinematics {
  StepDeformation d;         // Fbar, F33bar, Ebar, Jbar: what the material and push-forward see
  double beta = 1;           // (Jbar/J)^(2/dim)
  double jbar = 1;           // Jbar
  Eigen::VectorXd dJbar;     // dJbar / du over the stencil (2 s)
  Eigen::VectorXd dL;        // d ln beta / du over the stencil
};

// vol: the VolumeChange of every element (only the F-bar patch of e is read); d: e's own step.
FbarKinematics fbar_kinematics(const FbarPatches& patches, std::size_t e, const StepDeformation& d,
                               const std::vector<VolumeChange>& vol, AnalysisType type);

// Internal force over the stencil, f = w A^T S with A = dEbar/du (eq. of the header).
Eigen::VectorXd fbar_internal_force(const TriangleGeometry& g, const StepDeformation& d,
                                    const FbarKinematics& k, const Voigt& S, AnalysisType type);

// Internal force and exact consistent tangent K = df/du over the stencil (2s x 2s, stencil dof
// order): material part A^T C A w plus the geometric terms (second variations of E, of beta and
// so of Jbar and J). K is symmetric when C is.
void fbar_force_and_tangent(const FbarPatches& patches, std::size_t e, const TriangleGeometry& g,
                            const StepDeformation& d, const FbarKinematics& k,
                            const std::vector<VolumeChange>& vol, const Voigt& S, const Mat4& C,
                            AnalysisType type, Eigen::VectorXd& f, Eigen::MatrixXd& K);

}  // namespace pfem
