#include "granheat/state/particles.hpp"

#include <algorithm>
#include <numbers>
#include <numeric>

namespace granheat {

void Particles::add(const Vec3& x, Real d, Real density, Real ks, Real cp) {
  const Real m = density * std::numbers::pi * d * d * d / 6.0;
  id.emplace_back(static_cast<Index>(size()));
  position.push_back(x);
  velocity.emplace_back(Vec3::Zero());
  angular_velocity.emplace_back(Vec3::Zero());
  force.emplace_back(Vec3::Zero());
  torque.emplace_back(Vec3::Zero());
  diameter.push_back(d);
  mass.push_back(m);
  inertia.push_back(m * d * d / 10.0);
  conductivity.push_back(ks);
  heat_capacity.push_back(m * cp);
}

Real Particles::solid_volume() const {
  Real v = 0;
  for (Real d : diameter) v += std::numbers::pi * d * d * d / 6.0;
  return v;
}

Real Particles::max_diameter() const {
  return diameter.empty() ? 0.0 : *std::max_element(diameter.begin(), diameter.end());
}

Real Particles::mean_diameter() const {
  return diameter.empty() ? 0.0
                          : std::accumulate(diameter.begin(), diameter.end(), 0.0) / static_cast<Real>(diameter.size());
}

Real Particles::total_mass() const { return std::accumulate(mass.begin(), mass.end(), 0.0); }

}  // namespace granheat
