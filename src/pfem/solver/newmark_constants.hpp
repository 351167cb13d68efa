// Constants of the implicit time schemes (eqs. 2.56-2.57 and 2.68-2.78): Newmark, its Bossak
// variant, and the quasi-static limit without inertia.
#pragma once
#include "pfem/common/types.hpp"

namespace pfem {

struct NewmarkConstants {
  bool dynamic = false;
  double beta = 0.25, gamma = 0.5, alpha_b = 0.0;

  static NewmarkConstants quasi_static() { return {}; }
  static NewmarkConstants newmark(double beta, double gamma) { return {true, beta, gamma, 0.0}; }
  static NewmarkConstants bossak(double alpha_b) {
    // eq. 2.73
    return {true, 0.25 * (1 - alpha_b) * (1 - alpha_b), 0.5 - alpha_b, alpha_b};
  }
  // a_{n+1} = a0 du - a2 v_n - a3 a_n ; v_{n+1} = v_n + dt((1-gamma) a_n + gamma a_{n+1})
  Vec2 acceleration(const Vec2& du, const Vec2& v, const Vec2& a, double dt) const {
    return du / (beta * dt * dt) - v / (beta * dt) - (0.5 / beta - 1.0) * a;
  }
  Vec2 velocity(const Vec2& v, const Vec2& a, const Vec2& a_new, double dt) const {
    return v + dt * ((1 - gamma) * a + gamma * a_new);
  }
  // d a_{n+1} / d du, weighted by (1 - alpha_B) (eq. 2.78), and d v_{n+1} / d du.
  double mass_coefficient(double dt) const {
    return dynamic ? (1 - alpha_b) / (beta * dt * dt) : 0;
  }
  double damping_coefficient(double dt) const { return dynamic ? gamma / (beta * dt) : 0; }
};

}  // namespace pfem
