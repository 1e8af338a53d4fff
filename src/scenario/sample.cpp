#include "granheat/scenario/sample.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "granheat/core/error.hpp"
#include "granheat/core/stop_flag.hpp"

namespace granheat {

// MT19937-64 (Matsumoto & Nishimura), written out so that the stream is
// fixed by the seed on every platform.
Random::Random(std::uint64_t seed) {
  state_[0] = seed;
  for (int i = 1; i < 312; ++i)
    state_[i] = 6364136223846793005ULL * (state_[i - 1] ^ (state_[i - 1] >> 62)) + static_cast<std::uint64_t>(i);
}

void Random::refill() {
  constexpr std::uint64_t upper = 0xFFFFFFFF80000000ULL, lower = 0x7FFFFFFFULL, matrix = 0xB5026F5AA96619E9ULL;
  for (int i = 0; i < 312; ++i) {
    const std::uint64_t x = (state_[i] & upper) | (state_[(i + 1) % 312] & lower);
    std::uint64_t xa = x >> 1;
    if (x & 1ULL) xa ^= matrix;
    state_[i] = state_[(i + 156) % 312] ^ xa;
  }
  index_ = 0;
}

double Random::uniform() {
  if (index_ >= 312) refill();
  std::uint64_t x = state_[index_++];
  x ^= (x >> 29) & 0x5555555555555555ULL;
  x ^= (x << 17) & 0x71D67FFFEDA60000ULL;
  x ^= (x << 37) & 0xFFF7EEE000000000ULL;
  x ^= x >> 43;
  return static_cast<double>(x >> 11) * 0x1.0p-53;
}

Particles make_loose_packing(const Config& config, LeesEdwardsCell& cell) {
  Random rng(config.grains.seed);
  const auto n = static_cast<std::size_t>(config.grains.count);
  const double d = config.grains.diameter, p = config.grains.polydispersity;
  std::vector<double> diameters(n);
  for (auto& di : diameters) di = rng.uniform(d * (1.0 - p), d * (1.0 + p));
  // Largest first: random sequential addition succeeds far more often.
  std::sort(diameters.begin(), diameters.end(), std::greater<>());

  double solid = 0.0;
  for (double di : diameters) solid += std::numbers::pi * di * di * di / 6.0;
  const auto& a = config.cell.aspect;
  const double scale = std::cbrt(solid / config.cell.initial_solid_fraction / (a[0] * a[1] * a[2]));
  const Vec3 L(a[0] * scale, a[1] * scale, a[2] * scale);
  cell = LeesEdwardsCell(L, 0.0);

  // Grid of bins no smaller than the largest diameter.
  const double dmax = diameters.front();
  std::array<int, 3> nb;
  for (int k = 0; k < 3; ++k) nb[k] = std::max(1, static_cast<int>(L[k] / dmax));
  std::vector<std::vector<Index>> bins(static_cast<std::size_t>(nb[0]) * nb[1] * nb[2]);
  auto bin_of = [&](const Vec3& x, int k) { return std::min(nb[k] - 1, static_cast<int>(x[k] / L[k] * nb[k])); };

  Particles grains;
  const MaterialConfig& m = config.material;
  for (std::size_t g = 0; g < n; ++g) {
    if (g % 1024 == 0) throw_if_stop_signalled("while placing the grains of the loose sample");
    const double di = diameters[g];
    bool placed = false;
    for (int attempt = 0; attempt < 100000 && !placed; ++attempt) {
      const Vec3 x(rng.uniform() * L.x(), rng.uniform() * L.y(), rng.uniform() * L.z());
      const int bx = bin_of(x, 0), by = bin_of(x, 1), bz = bin_of(x, 2);
      bool free = true;
      for (int dz = -1; dz <= 1 && free; ++dz)
        for (int dy = -1; dy <= 1 && free; ++dy)
          for (int dx = -1; dx <= 1 && free; ++dx) {
            const int cx = (bx + dx + nb[0]) % nb[0], cy = (by + dy + nb[1]) % nb[1], cz = (bz + dz + nb[2]) % nb[2];
            for (Index other : bins[(static_cast<std::size_t>(cz) * nb[1] + cy) * nb[0] + cx]) {
              const double reach = 0.5 * (di + grains.diameter[other]);
              if (cell.nearest_image(x, grains.position[other]).branch.squaredNorm() < reach * reach) {
                free = false;
                break;
              }
            }
          }
      if (!free) continue;
      bins[(static_cast<std::size_t>(bz) * nb[1] + by) * nb[0] + bx].push_back(static_cast<Index>(grains.size()));
      grains.add(x, di, m.density, m.conductivity, m.heat_capacity);
      placed = true;
    }
    if (!placed)
      throw ConfigError("cell.initial_solid_fraction",
                        "random placement failed at grain " + std::to_string(g) + ": the loose solid fraction " +
                            std::to_string(config.cell.initial_solid_fraction) + " is too dense, use 0.3 or less");
  }
  // Placed largest first, i.e. in random spatial order: sort for cache locality.
  grains.sort_spatially(L, dmax);
  return grains;
}

}  // namespace granheat
