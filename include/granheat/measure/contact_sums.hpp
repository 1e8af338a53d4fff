#pragma once
// Contact-network sums of PHYSICS.md 3, accumulated as an observer of the
// contact pass (no second pass over the contacts):
//   V sigma^n = sum_c Fn_c (x) r_c,  V sigma^t = sum_c Ft_c (x) r_c   (eq. 9)
//   V k_sum   = sum_c H_c r_c (x) r_c                                  (eq. 8)
// plus the contacts per grain (for Z and rattlers).
#include <vector>

#include "granheat/forces/contact_pass.hpp"

namespace granheat {

struct ContactSums {
  Mat3 normal_stress_sum = Mat3::Zero();      // V sigma^n
  Mat3 tangential_stress_sum = Mat3::Zero();  // V sigma^t
  Mat3 conductance_sum = Mat3::Zero();        // V k_sum
  Real elastic_energy = 0.0;
  Real dissipated = 0.0;
  std::vector<Index> contacts_per_grain;
  std::vector<std::pair<Index, Index>> pairs;  // pairs in contact (for the rattler rule)

  explicit ContactSums(std::size_t grains) : contacts_per_grain(grains, 0) {}

  void operator()(const ContactRecord& c) {
    normal_stress_sum += c.normal_force * c.branch.transpose();
    tangential_stress_sum += c.tangential_force * c.branch.transpose();
    conductance_sum += c.conductance * c.branch * c.branch.transpose();
    elastic_energy += c.elastic_energy;
    dissipated += c.dissipated;
    ++contacts_per_grain[c.i];
    ++contacts_per_grain[c.j];
    pairs.emplace_back(c.i, c.j);
  }
};

// Per-contact data for snapshots (the HDF5 contract: pairs, branch, a, forces).
struct ContactRecorder {
  std::vector<Index> first, second;
  std::vector<Vec3> branch, normal_force, tangential_force;
  std::vector<Real> contact_radius;
  void operator()(const ContactRecord& c) {
    first.push_back(c.i);
    second.push_back(c.j);
    branch.push_back(c.branch);
    normal_force.push_back(c.normal_force);
    tangential_force.push_back(c.tangential_force);
    contact_radius.push_back(c.contact_radius);
  }
};

// Several observers in one pass.
template <class... Observers>
struct ObserverSet {
  std::tuple<Observers&...> observers;
  void operator()(const ContactRecord& c) {
    std::apply([&c](auto&... o) { (o(c), ...); }, observers);
  }
};
template <class... Observers>
ObserverSet<Observers...> observe_all(Observers&... o) {
  return ObserverSet<Observers...>{std::tuple<Observers&...>(o...)};
}

}  // namespace granheat
