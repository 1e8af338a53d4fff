// A LAMMPS data file as the start of a run (packing_file.hpp).
#include "granheat/scenario/packing_file.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <vector>

#include "granheat/core/error.hpp"
#include "granheat/core/format.hpp"

namespace granheat {

namespace {

std::string number(double x) { return format("%.4g", x); }

}  // namespace

WorstOverlap worst_overlap(const Particles& p, const LeesEdwardsCell& cell) {
  WorstOverlap worst;
  const std::size_t n = p.size();
  if (n < 2) return worst;
  const Vec3& L = cell.lengths();
  const Real reach = p.max_diameter();
  // Bins no smaller than the largest diameter: a touching pair is in
  // neighbouring bins, except across the y boundary, where the Lees-Edwards
  // offset shifts x: there every x bin of the row is a candidate.
  std::array<int, 3> nb{};
  for (int k = 0; k < 3; ++k) nb[k] = std::max(1, std::min(64, static_cast<int>(L[k] / reach)));
  auto bin_of = [&](const Vec3& x, int k) { return std::clamp(static_cast<int>(x[k] / L[k] * nb[k]), 0, nb[k] - 1); };
  auto flat = [&](int x, int y, int z) {
    return (static_cast<std::size_t>(z) * nb[1] + static_cast<std::size_t>(y)) * nb[0] + static_cast<std::size_t>(x);
  };
  std::vector<std::vector<std::size_t>> bins(static_cast<std::size_t>(nb[0]) * nb[1] * nb[2]);
  for (std::size_t i = 0; i < n; ++i)
    bins[flat(bin_of(p.position[i], 0), bin_of(p.position[i], 1), bin_of(p.position[i], 2))].push_back(i);

  std::vector<std::size_t> candidates;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& xi = p.position[i];
    const int bx = bin_of(xi, 0), by = bin_of(xi, 1), bz = bin_of(xi, 2);
    candidates.clear();
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy) {
        const int y = by + dy;
        const bool across_y = y < 0 || y >= nb[1];
        const int cy = (y + nb[1]) % nb[1], cz = (bz + dz + nb[2]) % nb[2];
        if (across_y) {
          for (int cx = 0; cx < nb[0]; ++cx) candidates.push_back(flat(cx, cy, cz));
        } else {
          for (int dx = -1; dx <= 1; ++dx) candidates.push_back(flat((bx + dx + nb[0]) % nb[0], cy, cz));
        }
      }
    std::sort(candidates.begin(), candidates.end());
    candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
    for (std::size_t b : candidates)
      for (std::size_t j : bins[b]) {
        if (j <= i) continue;
        const Real di = p.diameter[i], dj = p.diameter[j];
        const Real dn = 0.5 * (di + dj) - cell.nearest_image(xi, p.position[j]).branch.norm();
        if (dn <= 0) continue;
        const Real fraction = dn / (2.0 * di * dj / (di + dj));
        if (fraction > worst.fraction) worst = {fraction, i, j};
      }
  }
  return worst;
}

LammpsData read_packing_file(const std::string& path, const MaterialConfig& material, double max_overlap) {
  LammpsDataOptions options;
  options.conductivity = material.conductivity;
  options.heat_capacity = material.heat_capacity;
  LammpsData data = read_lammps_data(path, options);
  const WorstOverlap worst = worst_overlap(data.particles, data.cell);
  if (worst.fraction > max_overlap) {
    const auto i = worst.first, j = worst.second;
    throw IoError(path + ":" + std::to_string(data.line[i]) + ": atom " + std::to_string(data.lammps_id[i]) +
                  " and atom " + std::to_string(data.lammps_id[j]) + " (line " + std::to_string(data.line[j]) +
                  ") overlap by " + number(worst.fraction) +
                  " of their pair diameter, more than grains.max_overlap = " + number(max_overlap) +
                  " (raise it if the packing is meant to be this compressed)");
  }
  return data;
}

Particles load_packing(const Config& config, LeesEdwardsCell& cell) {
  const std::string& path = config.grains.data_file;
  LammpsData data = read_packing_file(path, config.material, config.grains.max_overlap);
  if (static_cast<std::int64_t>(data.particles.size()) != config.grains.count)
    throw ConfigError("grains.count", "= " + std::to_string(config.grains.count) + " contradicts the " +
                                          std::to_string(data.particles.size()) + " atoms of grains.data_file '" +
                                          path + "': leave grains.count out, the file sets it");
  cell = data.cell;
  return std::move(data.particles);
}

}  // namespace granheat
