#include "granheat/measure/temperature_profile.hpp"

#include <algorithm>
#include <limits>

namespace granheat {

std::vector<Real> temperature_profile(const ThermalState& thermal, const ThermalNetwork& network, const Particles& p,
                                      Real ly, std::size_t bins) {
  std::vector<Real> sum(bins, 0.0), count(bins, 0.0);
  const std::vector<char> conducting = network.conducting_grains(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (conducting[i] == 0) continue;
    const auto b = std::min(bins - 1, static_cast<std::size_t>(p.position[i].y() / ly * static_cast<Real>(bins)));
    sum[b] += thermal.temperature(0, i, p.position[i]);
    count[b] += 1.0;
  }
  std::vector<Real> profile(bins);
  for (std::size_t b = 0; b < bins; ++b)
    profile[b] = count[b] > 0 ? sum[b] / count[b] : std::numeric_limits<Real>::quiet_NaN();
  return profile;
}

}  // namespace granheat
