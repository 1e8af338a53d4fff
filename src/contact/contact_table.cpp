#include "granheat/contact/contact_table.hpp"

namespace granheat {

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
