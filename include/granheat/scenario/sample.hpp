#pragma once
// Sample builders: a reproducible (seeded) random loose configuration.
#include <cstdint>

#include "granheat/cell/lees_edwards_cell.hpp"
#include "granheat/scenario/config.hpp"
#include "granheat/state/particles.hpp"

namespace granheat {

// Portable uniform [0, 1) from a 64-bit Mersenne twister (same numbers on
// every platform, unlike std::uniform_real_distribution).
class Random {
 public:
  explicit Random(std::uint64_t seed);
  double uniform();
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

 private:
  std::uint64_t state_[312];
  int index_ = 312;
  void refill();
};

// Diameters uniform in [d(1-p), d(1+p)], placed by random sequential addition
// without overlap at grains.cell.initial_solid_fraction in a cell of the
// configured aspect ratio. Sets the cell lengths; grains at rest.
Particles make_loose_packing(const Config& config, LeesEdwardsCell& cell);

}  // namespace granheat
