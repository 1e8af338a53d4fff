#pragma once
// Shared helpers of the mechanics tests: grains, lattices, random sets, a
// brute-force nearest image and a one-call contact pass over a freshly built
// list. Contact models come from the code's own contact_model_from
// (scenario/model_from_config.hpp): contact_model_from({.friction = 0.3}, zeta).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <random>
#include <utility>
#include <vector>

#include "granheat/cell/lees_edwards_cell.hpp"
#include "granheat/contact/contact_model.hpp"
#include "granheat/contact/contact_table.hpp"
#include "granheat/forces/contact_pass.hpp"
#include "granheat/neighbor/neighbor_list.hpp"
#include "granheat/scenario/model_from_config.hpp"
#include "granheat/state/particles.hpp"

namespace granheat::test {

// Natural units of the default config: d = 1 gives m = 1.
inline constexpr Real kDensity = 6.0 / std::numbers::pi;

inline void add_grain(Particles& p, const Vec3& x, Real d, Real density = kDensity, Real ks = 1.0, Real cp = 1.0) {
  p.add(x, d, density, ks, cp);
}

// Image of x_j shifted by (kx, ky, kz) cells with the Lees-Edwards rule: one
// cell up (ky = +1) moves x by +s.
inline Vec3 image_shift(const LeesEdwardsCell& cell, int kx, int ky, int kz) {
  const Vec3& L = cell.lengths();
  return Vec3(kx * L.x() + ky * cell.shear_offset(), ky * L.y(), kz * L.z());
}

// Brute force over the 5^3 images kx, ky, kz in -2..2: the shortest x_j
// image - x_i, and the ky of that image.
struct BruteImage {
  Vec3 branch;
  int ky = 0;
};
inline BruteImage brute_nearest_image(const LeesEdwardsCell& cell, const Vec3& xi, const Vec3& xj) {
  BruteImage best{Vec3::Constant(std::numeric_limits<Real>::infinity()), 0};
  for (int ky = -2; ky <= 2; ++ky)
    for (int kx = -2; kx <= 2; ++kx)
      for (int kz = -2; kz <= 2; ++kz) {
        const Vec3 d = xj + image_shift(cell, kx, ky, kz) - xi;
        if (d.squaredNorm() < best.branch.squaredNorm()) best = {d, ky};
      }
  return best;
}

// Random polydisperse grains (uniform diameters in [d(1-p), d(1+p)]) at
// uniform random positions in the cell; overlaps allowed.
inline Particles random_grains(std::size_t n, const Vec3& L, Real d, Real poly, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<Real> u(0.0, 1.0);
  Particles p;
  for (std::size_t g = 0; g < n; ++g) {
    const Vec3 x(u(rng) * L.x(), u(rng) * L.y(), u(rng) * L.z());
    add_grain(p, x, d * (1.0 - poly + 2.0 * poly * u(rng)));
  }
  return p;
}

// Simple cubic lattice of n^3 equal grains, spacing l, cell (n l)^3. Grain
// centres at (i + 1/2) l so that none sits on a cell face.
inline Particles simple_cubic(int n, Real l, Real d) {
  Particles p;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) add_grain(p, l * Vec3(i + 0.5, j + 0.5, k + 0.5), d);
  return p;
}

// FCC lattice of n^3 conventional cubes of side ac (4 grains each), nearest
// neighbour distance ac / sqrt(2).
inline Particles face_centred_cubic(int n, Real ac, Real d) {
  static const Vec3 basis[4] = {Vec3(0, 0, 0), Vec3(0.5, 0.5, 0), Vec3(0.5, 0, 0.5), Vec3(0, 0.5, 0.5)};
  Particles p;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        for (const Vec3& b : basis) add_grain(p, ac * (Vec3(i, j, k) + b + Vec3::Constant(0.25)), d);
  return p;
}

// Every pair (i < j) whose nearest-image distance is below r, by O(N^2).
inline std::vector<std::pair<Index, Index>> brute_pairs(const Particles& p, const LeesEdwardsCell& cell, Real r) {
  std::vector<std::pair<Index, Index>> out;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j)
      if (cell.nearest_image(p.position[i], p.position[j]).branch.squaredNorm() < r * r)
        out.emplace_back(static_cast<Index>(i), static_cast<Index>(j));
  return out;
}

// Every pair (i < j) whose nearest-image distance is below its reach
// (d_i + d_j)/2 plus `margin`, by O(N^2).
inline std::vector<std::pair<Index, Index>> brute_pairs_within_reach(const Particles& p, const LeesEdwardsCell& cell,
                                                                     Real margin) {
  std::vector<std::pair<Index, Index>> out;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const Real r = 0.5 * (p.diameter[i] + p.diameter[j]) + margin;
      if (cell.nearest_image(p.position[i], p.position[j]).branch.squaredNorm() < r * r)
        out.emplace_back(static_cast<Index>(i), static_cast<Index>(j));
    }
  return out;
}

// Pairs actually in contact (centre distance below the sum of radii).
inline std::vector<std::pair<Index, Index>> contact_pairs(const Particles& p, const LeesEdwardsCell& cell) {
  std::vector<std::pair<Index, Index>> out;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const Real reach = 0.5 * (p.diameter[i] + p.diameter[j]);
      if (cell.nearest_image(p.position[i], p.position[j]).branch.squaredNorm() < reach * reach)
        out.emplace_back(static_cast<Index>(i), static_cast<Index>(j));
    }
  return out;
}

inline std::vector<std::pair<Index, Index>> list_pairs(const NeighborList& list) {
  std::vector<std::pair<Index, Index>> out;
  for (std::size_t c = 0; c < list.size(); ++c) out.emplace_back(list.first()[c], list.second()[c]);
  return out;
}

// True if every pair of `needed` is in `have` (both sorted).
inline bool includes_all(const std::vector<std::pair<Index, Index>>& have,
                         const std::vector<std::pair<Index, Index>>& needed) {
  return std::includes(have.begin(), have.end(), needed.begin(), needed.end());
}

// Builds a list (cutoff = largest diameter, given skin) and the contact table.
inline void build_table(const Particles& p, const LeesEdwardsCell& cell, NeighborList& list, ContactTable& table,
                        Real skin = 0.3) {
  list = NeighborList(p.max_diameter(), skin);
  list.build(p, cell);
  table.assign_pairs(list.first(), list.second());
}

// A table holding exactly the given pairs (sorted).
inline ContactTable table_of(std::vector<std::pair<Index, Index>> pairs) {
  std::sort(pairs.begin(), pairs.end());
  std::vector<Index> f, s;
  for (const auto& [i, j] : pairs) {
    f.push_back(i);
    s.push_back(j);
  }
  ContactTable t;
  t.assign_pairs(f, s);
  return t;
}

}  // namespace granheat::test
