#include "pfem/model/particle_merging.hpp"

#include <utility>

namespace pfem {

std::size_t ParticleMerging::merge_crowded(Model& model, const std::vector<Triangle>& triangles,
                                           double ratio, const std::vector<double>& h0) {
  // Two particles joined by an edge that have come closer than merge_distance times their
  // initial spacing make needle triangles, which a tiny relative motion inverts (a fixed
  // particle set under large strains crowds particles along the compression direction). The
  // one with the larger index then follows the other.
  Particles& P = model.particles;
  const std::size_t merged_before = merged_count_;
  if (merged_into_.empty()) {
    merged_into_.assign(P.size(), -1);
    moving_mass_ = P.mass;
    held_.assign(P.size(), 0);  // particles with prescribed motion never merge
    for (const DirichletCondition& d : model.dirichlet)
      for (int32_t i : d.particles) held_[i] = 1;
  }
  for (const Triangle& t : triangles)
    for (int a = 0; a < 3; ++a) {
      int32_t i = t[a], j = t[(a + 1) % 3];
      if (merged_into_[i] >= 0 || merged_into_[j] >= 0 || held_[i] || held_[j]) continue;
      const double limit = ratio * 0.5 * (h0[i] + h0[j]);
      if (!((P.x[i] - P.x[j]).squaredNorm() < limit * limit)) continue;
      if (i > j) std::swap(i, j);  // j follows i
      const double mi = moving_mass_[i], mj = moving_mass_[j], m = mi + mj;
      if (m > 0) {
        P.v[i] = (mi * P.v[i] + mj * P.v[j]) / m;
        P.a[i] = (mi * P.a[i] + mj * P.a[j]) / m;
      }
      moving_mass_[i] = m;
      merged_into_[j] = i;
      P.x[j] = P.x[i];
      P.v[j] = P.v[i], P.a[j] = P.a[i];
      ++merged_count_;
    }
  return merged_count_ - merged_before;
}

void ParticleMerging::hide_followers(const Body& body, Particles& P) const {
  if (merged_into_.empty()) return;
  for (int32_t i : body.particles) {
    if (merged_into_[i] < 0) continue;
    const int32_t r = root(i);
    P.h[i] = P.h[r];
    P.on_boundary[i] = 0;
    P.is_free[i] = 0;
    P.normal[i] = Vec2::Zero();
  }
}

void ParticleMerging::follow_roots(Particles& P, std::vector<Vec2>& du) const {
  for (std::size_t i = 0; i < merged_into_.size(); ++i) {
    if (merged_into_[i] < 0) continue;
    const int32_t r = root(static_cast<int32_t>(i));
    du[i] = P.x[r] - P.x[i];
    P.x[i] = P.x[r], P.v[i] = P.v[r], P.a[i] = P.a[r];
    P.state[i] = P.state[r];
  }
}

std::vector<uint8_t> ParticleMerging::follower_flags() const {
  std::vector<uint8_t> flags;
  if (merged_into_.empty()) return flags;
  flags.assign(merged_into_.size(), 0);
  for (std::size_t i = 0; i < flags.size(); ++i) flags[i] = merged_into_[i] >= 0;
  return flags;
}

}  // namespace pfem
