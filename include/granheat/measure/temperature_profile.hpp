#pragma once
// The mean temperature (field 0) of the conducting grains in `bins` layers
// along y (NaN: an empty bin). A grain without contacts (rattler) is outside
// the conducting medium and keeps its own temperature, which would bias
// every bin towards its initial value.
#include <vector>

#include "granheat/forces/thermal_network.hpp"
#include "granheat/state/particles.hpp"
#include "granheat/thermal/thermal_state.hpp"

namespace granheat {

std::vector<Real> temperature_profile(const ThermalState& thermal, const ThermalNetwork& network, const Particles& p,
                                      Real ly, std::size_t bins);

}  // namespace granheat
