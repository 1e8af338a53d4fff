#include "granheat/state/particles.hpp"

#include <algorithm>
#include <array>
#include <numbers>
#include <numeric>
#include <tuple>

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

std::vector<std::size_t> Particles::spatial_order(const Vec3& lengths, Real bin) const {
  PermutationScratch scratch;
  spatial_order(lengths, bin, scratch);
  return std::move(scratch.order);
}

void Particles::spatial_order(const Vec3& lengths, Real bin, PermutationScratch& scratch) const {
  std::array<long, 3> nb{};
  for (int a = 0; a < 3; ++a) nb[a] = std::max(1L, static_cast<long>(lengths[a] / bin));
  // The axis with the most bins slowest: a layer of the other two is the
  // smallest, and so is the memory distance to the next layer's neighbours.
  std::array<int, 3> axes{0, 1, 2};  // fast, mid, slow
  // (std::sort with the axis as tie-break: std::stable_sort would allocate a buffer.)
  std::sort(axes.begin(), axes.end(), [&](int a, int b) { return std::tie(nb[a], a) < std::tie(nb[b], b); });
  const int fast = axes[0], mid = axes[1], slow = axes[2];
  auto cell_of = [&](const Vec3& x) {
    std::array<long, 3> c{};
    for (int a = 0; a < 3; ++a)
      c[a] = std::clamp(static_cast<long>(x[a] / lengths[a] * static_cast<Real>(nb[a])), 0L, nb[a] - 1);
    return (c[slow] * nb[mid] + c[mid]) * nb[fast] + c[fast];
  };
  std::vector<long>& key = scratch.key;
  key.resize(size());
  for (std::size_t i = 0; i < size(); ++i) key[i] = cell_of(position[i]);
  std::vector<std::size_t>& order = scratch.order;
  order.resize(size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  // By cell, then by index: a stable sort by cell, without std::stable_sort's buffer.
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return std::tie(key[a], a) < std::tie(key[b], b); });
}

void Particles::permute(const std::vector<std::size_t>& order) {
  std::vector<char> moved;
  permute(order, moved);
}

void Particles::permute(const std::vector<std::size_t>& order, std::vector<char>& moved) {
  granheat::permute(id, order, moved);
  granheat::permute(position, order, moved);
  granheat::permute(velocity, order, moved);
  granheat::permute(angular_velocity, order, moved);
  granheat::permute(force, order, moved);
  granheat::permute(torque, order, moved);
  granheat::permute(diameter, order, moved);
  granheat::permute(mass, order, moved);
  granheat::permute(inertia, order, moved);
  granheat::permute(conductivity, order, moved);
  granheat::permute(heat_capacity, order, moved);
}

void Particles::sort_spatially(const Vec3& lengths, Real bin) {
  permute(spatial_order(lengths, bin));
  for (std::size_t i = 0; i < id.size(); ++i) id[i] = static_cast<Index>(i);
}

}  // namespace granheat
