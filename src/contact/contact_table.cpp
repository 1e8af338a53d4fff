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

namespace {

// v = m copies of `value`, growing the capacity with some headroom (a list
// that grows by a few pairs then reuses it).
template <class T>
void assign_with_headroom(std::vector<T>& v, std::size_t m, const T& value) {
  if (v.capacity() < m) v.reserve(m + m / 8);
  v.assign(m, value);
}

template <class T>
void copy_with_headroom(std::vector<T>& v, const std::vector<T>& from) {
  if (v.capacity() < from.size()) v.reserve(from.size() + from.size() / 8);
  v.assign(from.begin(), from.end());
}

}  // namespace

void ContactTable::assign_pairs(const std::vector<Index>& new_first, const std::vector<Index>& new_second) {
  const std::size_t m = new_first.size();
  std::vector<Vec3>& td = spare_tangential_;
  std::vector<Vec3>& ra = spare_rolling_;
  std::vector<Real>& ta = spare_twist_;
  std::vector<Real>& cr = spare_radius_;
  assign_with_headroom(td, m, Vec3(Vec3::Zero()));
  assign_with_headroom(ra, m, Vec3(Vec3::Zero()));
  assign_with_headroom(ta, m, 0.0);
  assign_with_headroom(cr, m, 0.0);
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
  copy_with_headroom(first, new_first);
  copy_with_headroom(second, new_second);
  tangential_displacement.swap(td);
  rolling_angle.swap(ra);
  twist_angle.swap(ta);
  contact_radius.swap(cr);
}

}  // namespace granheat
