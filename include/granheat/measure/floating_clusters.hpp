#pragma once
// Floating clusters of the conducting network (PHYSICS.md 5): connected
// components of the graph of conducting contacts (H_c > 0) that neither
// percolate through the periodic cell nor are anchored (no grain with a
// fixed temperature or an ambient exchange). Single grains without a
// conducting contact (rattlers) are floating clusters of one.
//
// A floating cluster exchanges no heat with the rest, so its theta is
// defined only up to a constant of its own; a measurement that must not
// depend on that constant (q_adv) takes theta relative to the cluster's
// capacity-weighted mean.
//
// A component percolates when it wraps the periodic cell: going round one
// of its loops along the branch vectors r_c (j's nearest image from i) ends
// at a lattice image of the start, a vector at least as long as the
// shortest cell length, instead of at the start itself.
#include <vector>

#include "granheat/cell/lees_edwards_cell.hpp"
#include "granheat/forces/thermal_network.hpp"
#include "granheat/thermal/thermal_state.hpp"

namespace granheat {

struct FloatingClusters {
  static constexpr Index kNone = -1;
  std::vector<Index> cluster;  // per grain: its floating cluster 0..count-1, or kNone
  std::size_t count = 0;
};

FloatingClusters floating_clusters(const ThermalNetwork& network, const ThermalState& state,
                                   const LeesEdwardsCell& cell);

// theta of field f relative to the capacity-weighted mean of each floating
// cluster; the grains of no floating cluster keep their theta exactly.
std::vector<Real> theta_relative_to_floating_means(const ThermalState& state, std::size_t f,
                                                   const FloatingClusters& clusters);

}  // namespace granheat
