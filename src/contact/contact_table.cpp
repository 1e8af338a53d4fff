#include "granheat/contact/contact_table.hpp"

#include <algorithm>
#include <numeric>

#include "granheat/core/permute.hpp"

namespace granheat {

void ContactTable::renumber(const std::vector<std::size_t>& new_index) {
  const std::size_t m = size();
  for (std::size_t c = 0; c < m; ++c) {
    const auto i = static_cast<Index>(new_index[static_cast<std::size_t>(first[c])]);
    const auto j = static_cast<Index>(new_index[static_cast<std::size_t>(second[c])]);
    first[c] = std::min(i, j);
    second[c] = std::max(i, j);
    if (i > j) {
      tangential_displacement[c] = -tangential_displacement[c];
      rolling_angle[c] = -rolling_angle[c];
    }
  }
  std::vector<std::size_t> order(m);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return first[a] < first[b] || (first[a] == first[b] && second[a] < second[b]);
  });
  permute(first, order);
  permute(second, order);
  permute(tangential_displacement, order);
  permute(rolling_angle, order);
  permute(twist_angle, order);
  permute(contact_radius, order);
}

void ContactTable::assign_pairs(const std::vector<Index>& new_first, const std::vector<Index>& new_second) {
  const std::size_t m = new_first.size();
  std::vector<Vec3> td(m, Vec3::Zero()), ra(m, Vec3::Zero());
  std::vector<Real> ta(m, 0.0), cr(m, 0.0);
  std::size_t old = 0;
  const std::size_t n_old = first.size();
  for (std::size_t c = 0; c < m; ++c) {
    const Index i = new_first[c], j = new_second[c];
    while (old < n_old && (first[old] < i || (first[old] == i && second[old] < j))) ++old;
    if (old < n_old && first[old] == i && second[old] == j) {
      td[c] = tangential_displacement[old];
      ra[c] = rolling_angle[old];
      ta[c] = twist_angle[old];
      cr[c] = contact_radius[old];
    }
  }
  first = new_first;
  second = new_second;
  tangential_displacement = std::move(td);
  rolling_angle = std::move(ra);
  twist_angle = std::move(ta);
  contact_radius = std::move(cr);
}

}  // namespace granheat
