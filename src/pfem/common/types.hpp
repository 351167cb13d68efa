// Basic types shared by every stage of the PFEM loop.
#pragma once
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace pfem {

using Vec2 = Eigen::Vector2d;
using Mat2 = Eigen::Matrix2d;
// Voigt vectors of symmetric 2D tensors with the out-of-plane (plane strain) or hoop
// (axisymmetric) component: order [xx, yy, zz, xy]; for axisymmetry x = r, y = z, zz = theta-theta.
// Strains store the engineering shear 2*E_xy, stresses store S_xy.
using Voigt = Eigen::Matrix<double, 4, 1>;
using Mat4 = Eigen::Matrix<double, 4, 4>;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

enum class AnalysisType { PlaneStrain, Axisymmetric };

// State carried by every particle and every Gauss point, transferred generically between meshes
// (SPEC §4). Layout: stress (Cauchy, Voigt) | density (tonne/mm^3) | material internal variables.
constexpr int kStressOffset = 0;
constexpr int kDensityOffset = 4;
constexpr int kInternalOffset = 5;
constexpr int kNumInternal = 14;
constexpr int kStateSize = kInternalOffset + kNumInternal;  // 19
using StateVec = Eigen::Matrix<double, kStateSize, 1>;

inline Voigt stress_of(const StateVec& s) { return s.segment<4>(kStressOffset); }

// Triangle = three particle indices, counter-clockwise.
using Triangle = std::array<int32_t, 3>;

// Loops over fewer items than this run serially: thread start-up and spinning cost more than
// the work, especially when the cores are shared with other processes.
constexpr std::size_t kParallelMinItems = 20000;

// Input error: a problem with the user's case file or command line (exit code 2).
struct InputError : std::runtime_error {
  explicit InputError(const std::string& what) : std::runtime_error(what) {}
};
// Numerical failure that survived every step cut-back (exit code 3).
struct NumericalFailure : std::runtime_error {
  explicit NumericalFailure(const std::string& what) : std::runtime_error(what) {}
};

// Unit system used internally (SPEC §8): mm, N, s, MPa = N/mm^2, tonne/mm^3.
namespace units {
constexpr double g_per_cm3 = 1e-9;  // 1 g/cm^3 in tonne/mm^3
}

}  // namespace pfem
