#include "granheat/thermal/thermal_state.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

#include "granheat/contact/conduction.hpp"
#include "granheat/core/permute.hpp"

namespace granheat {

void ThermalState::permute(const std::vector<std::size_t>& order, std::vector<char>& moved) {
  for (std::size_t f = 0; f < fields(); ++f) granheat::permute(field(f), grains, order, moved);
  granheat::permute(capacity, order, moved);
  granheat::permute(source, order, moved);
  granheat::permute(fixed, order, moved);
  granheat::permute(ambient_conductance, order, moved);
}

bool ThermalState::has_local_terms() const {
  auto nonzero_bits = [](Real v) { return std::bit_cast<std::uint64_t>(v) != 0; };
  return std::any_of(source.begin(), source.end(), nonzero_bits) ||
         std::any_of(ambient_conductance.begin(), ambient_conductance.end(), nonzero_bits) ||
         std::any_of(fixed.begin(), fixed.end(), [](char c) { return c != 0; });
}

void conduction_rates(const ThermalState& s, const ThermalNetwork& net, const std::vector<Vec3>& positions,
                      std::vector<Real>& rate, const Real* theta) {
  const std::size_t n = s.grains;
  if (theta == nullptr) theta = s.theta.data();
  rate.assign(s.theta.size(), 0.0);
  for (std::size_t f = 0; f < s.fields(); ++f) {
    const Real* th = theta + f * n;
    Real* q = rate.data() + f * n;
    const Vec3& g = s.gradient[f];
    for (std::size_t c = 0; c < net.size(); ++c) {
      const Index i = net.first[c], j = net.second[c];
      const Real inflow_i = contact::heat_flow(net.conductance[c], g, net.branch[c], th[j], th[i]);
      q[i] += inflow_i;
      q[j] -= inflow_i;
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (s.fixed[i]) {
        q[i] = 0.0;
        continue;
      }
      q[i] += s.source[i];
      if (s.ambient_conductance[i] > 0.0)
        q[i] += s.ambient_conductance[i] * (s.ambient_temperature - s.gradient[f].dot(positions[i]) - th[i]);
      q[i] /= s.capacity[i];
    }
  }
}

Real explicit_stable_step(const ThermalState& s, const ThermalNetwork& net) {
  std::vector<Real> sum_h;
  return explicit_stable_step(s, net, sum_h);
}

Real explicit_stable_step(const ThermalState& s, const ThermalNetwork& net, std::vector<Real>& sum_h) {
  sum_h.assign(s.ambient_conductance.begin(), s.ambient_conductance.end());
  for (std::size_t c = 0; c < net.size(); ++c) {
    sum_h[net.first[c]] += net.conductance[c];
    sum_h[net.second[c]] += net.conductance[c];
  }
  Real dt = std::numeric_limits<Real>::infinity();
  for (std::size_t i = 0; i < s.grains; ++i)
    if (!s.fixed[i] && sum_h[i] > 0.0) dt = std::min(dt, s.capacity[i] / sum_h[i]);
  return dt;
}

}  // namespace granheat
