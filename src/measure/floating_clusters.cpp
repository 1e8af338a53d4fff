#include "granheat/measure/floating_clusters.hpp"

#include <vector>

namespace granheat {

FloatingClusters floating_clusters(const ThermalNetwork& net, const ThermalState& s, const LeesEdwardsCell& cell) {
  const std::size_t n = s.grains;
  // Adjacency of the conducting contacts (compressed rows); the branch is
  // stored from the row's grain to its neighbour.
  std::vector<std::size_t> start(n + 1, 0);
  for (std::size_t c = 0; c < net.size(); ++c) {
    if (!(net.conductance[c] > 0.0)) continue;
    ++start[static_cast<std::size_t>(net.first[c]) + 1];
    ++start[static_cast<std::size_t>(net.second[c]) + 1];
  }
  for (std::size_t i = 0; i < n; ++i) start[i + 1] += start[i];
  std::vector<Index> neighbour(start[n]);
  std::vector<Vec3> branch(start[n]);
  std::vector<std::size_t> fill(start.begin(), start.end() - 1);
  for (std::size_t c = 0; c < net.size(); ++c) {
    if (!(net.conductance[c] > 0.0)) continue;
    const auto i = static_cast<std::size_t>(net.first[c]), j = static_cast<std::size_t>(net.second[c]);
    neighbour[fill[i]] = net.second[c];
    branch[fill[i]++] = net.branch[c];
    neighbour[fill[j]] = net.first[c];
    branch[fill[j]++] = -net.branch[c];
  }

  // Breadth-first search per component, carrying each grain's unwrapped
  // position relative to the component's first grain. A contact that closes
  // a loop off by more than half the shortest cell length closes it through
  // a periodic image: the component wraps the cell.
  const Real wrap_tolerance = 0.5 * cell.lengths().minCoeff();
  constexpr Index kUnseen = -1;
  std::vector<Index> component(n, kUnseen);
  std::vector<Vec3> unwrapped(n, Vec3::Zero());
  std::vector<char> keeps_constant;  // per component: percolating or anchored
  std::vector<std::size_t> queue;
  queue.reserve(n);
  for (std::size_t seed = 0; seed < n; ++seed) {
    if (component[seed] != kUnseen) continue;
    const auto id = static_cast<Index>(keeps_constant.size());
    char fixed_constant = 0;
    queue.clear();
    queue.push_back(seed);
    component[seed] = id;
    for (std::size_t head = 0; head < queue.size(); ++head) {
      const std::size_t i = queue[head];
      if (s.fixed[i] || s.ambient_conductance[i] > 0.0) fixed_constant = 1;
      for (std::size_t k = start[i]; k < start[i + 1]; ++k) {
        const auto j = static_cast<std::size_t>(neighbour[k]);
        const Vec3 reached = unwrapped[i] + branch[k];
        if (component[j] == kUnseen) {
          component[j] = id;
          unwrapped[j] = reached;
          queue.push_back(j);
        } else if ((reached - unwrapped[j]).norm() > wrap_tolerance) {
          fixed_constant = 1;
        }
      }
    }
    keeps_constant.push_back(fixed_constant);
  }

  FloatingClusters out;
  out.cluster.assign(n, FloatingClusters::kNone);
  std::vector<Index> renumbered(keeps_constant.size(), FloatingClusters::kNone);
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<std::size_t>(component[i]);
    if (keeps_constant[c]) continue;
    if (renumbered[c] == FloatingClusters::kNone) renumbered[c] = static_cast<Index>(out.count++);
    out.cluster[i] = renumbered[c];
  }
  return out;
}

std::vector<Real> theta_relative_to_floating_means(const ThermalState& s, std::size_t f,
                                                   const FloatingClusters& clusters) {
  const Real* th = s.field(f);
  std::vector<Real> out(th, th + s.grains);
  if (clusters.count == 0) return out;
  std::vector<Real> heat(clusters.count, 0.0), capacity(clusters.count, 0.0);
  for (std::size_t i = 0; i < s.grains; ++i) {
    const Index c = clusters.cluster[i];
    if (c == FloatingClusters::kNone) continue;
    heat[static_cast<std::size_t>(c)] += s.capacity[i] * th[i];
    capacity[static_cast<std::size_t>(c)] += s.capacity[i];
  }
  for (std::size_t i = 0; i < s.grains; ++i) {
    const Index c = clusters.cluster[i];
    if (c == FloatingClusters::kNone) continue;
    const auto k = static_cast<std::size_t>(c);
    // A cluster of zero capacity has no heat to carry: theta relative to 0.
    out[i] -= capacity[k] > 0.0 ? heat[k] / capacity[k] : th[i];
  }
  return out;
}

}  // namespace granheat
