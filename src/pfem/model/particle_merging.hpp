// remeshing.merge_distance: particles of a body that crowd closer than a fraction of their
// initial spacing are merged. The follower leaves the mesh and moves with its partner (the root),
// and the pair moves with their summed mass and common momentum; both keep their identity and
// mass, so the particle set (regions, output) stays the same.
#pragma once
#include "pfem/model/model.hpp"

#include <vector>

namespace pfem {

class ParticleMerging {
 public:
  // Whether any bookkeeping exists yet (the first merge pass sets it up).
  bool started() const { return !merged_into_.empty(); }
  bool is_merged(std::size_t i) const { return !merged_into_.empty() && merged_into_[i] >= 0; }
  // The particle a follower moves with (itself when it follows nobody).
  int32_t root(int32_t i) const {
    while (merged_into_[i] >= 0) i = merged_into_[i];
    return i;
  }
  // The mass particle i moves with: its own plus that of its followers.
  double moving_mass(const Particles& P, std::size_t i) const {
    return moving_mass_.empty() ? P.mass[i] : moving_mass_[i];
  }
  const std::vector<double>& moving_masses(const Particles& P) const {
    return moving_mass_.empty() ? P.mass : moving_mass_;
  }
  std::size_t merged_count() const { return merged_count_; }

  // Merges the pairs joined by an edge of `triangles` (global ids) that are closer than
  // ratio x their mean initial spacing h0; returns how many merged.
  std::size_t merge_crowded(Model& model, const std::vector<Triangle>& triangles, double ratio,
                            const std::vector<double>& h0);
  // The body's followers take their root's spacing and leave the boundary (after a remesh).
  void hide_followers(const Body& body, Particles& P) const;
  // Followers take position, velocity, acceleration and state of their root; their motion of
  // the increment is stored in du (after the roots have moved).
  void follow_roots(Particles& P, std::vector<Vec2>& du) const;
  // Non-zero for every follower (they take part in no contact); empty while nothing merged.
  std::vector<uint8_t> follower_flags() const;

 private:
  std::vector<int32_t> merged_into_;  // the particle each one follows (-1: none)
  std::vector<double> moving_mass_;
  std::vector<uint8_t> held_;         // particles with a boundary condition (never merged)
  std::size_t merged_count_ = 0;
};

}  // namespace pfem
