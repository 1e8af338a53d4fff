#include "granheat/contact/contact_table.hpp"

#include <algorithm>
#include <numeric>

#include "granheat/core/headroom.hpp"
#include "granheat/core/permute.hpp"

namespace granheat {

void ContactTable::renumber(const std::vector<std::size_t>& new_index) {
  PermutationScratch scratch;
  renumber(new_index, scratch);
}

void ContactTable::renumber(const std::vector<std::size_t>& new_index, PermutationScratch& scratch) {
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
  std::vector<std::size_t>& order = scratch.pair_order;
  order.resize(m);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return first[a] < first[b] || (first[a] == first[b] && second[a] < second[b]);
  });
  std::vector<char>& moved = scratch.moved;
  permute(first, order, moved);
  permute(second, order, moved);
  permute(tangential_displacement, order, moved);
  permute(rolling_angle, order, moved);
  permute(twist_angle, order, moved);
  permute(contact_radius, order, moved);
}

namespace {

// to = from (unless they are the same vector), with headroom.
template <class T>
void copy_with_headroom(std::vector<T>& to, const std::vector<T>& from) {
  if (&to == &from) return;
  reserve_with_headroom(to, from.size());
  to.assign(from.begin(), from.end());
}

}  // namespace

void ContactTable::assign_pairs(const std::vector<Index>& new_first, const std::vector<Index>& new_second) {
  // New slot c takes the history of old slot o(c), the same pair, if there
  // is one; o increases with c. In place: first the slots with o(c) >= c in
  // ascending c (each reads at or beyond where anything has been written),
  // then those with o(c) < c in descending c (likewise from the other end;
  // a slot of the first kind is never the source of one of the second: c1
  // = o(c) < c would give o(c1) < o(c) = c1), then zeros in the new pairs.
  const std::size_t m = new_first.size(), n_old = first.size();
  const std::size_t room = std::max(m, n_old);
  resize_with_headroom(tangential_displacement, room);
  resize_with_headroom(rolling_angle, room);
  resize_with_headroom(twist_angle, room);
  resize_with_headroom(contact_radius, room);
  auto before = [&](std::size_t o, std::size_t c) {  // old pair o sorts before new pair c
    return first[o] < new_first[c] || (first[o] == new_first[c] && second[o] < new_second[c]);
  };
  auto same = [&](std::size_t o, std::size_t c) { return first[o] == new_first[c] && second[o] == new_second[c]; };
  auto move = [&](std::size_t o, std::size_t c) {
    tangential_displacement[c] = tangential_displacement[o];
    rolling_angle[c] = rolling_angle[o];
    twist_angle[c] = twist_angle[o];
    contact_radius[c] = contact_radius[o];
  };
  // Which new slots found their pair (the zeros go to the others at the end).
  matched_.assign(m, 0);
  std::size_t o = 0;
  for (std::size_t c = 0; c < m; ++c) {
    while (o < n_old && before(o, c)) ++o;
    if (o < n_old && same(o, c)) {
      matched_[c] = 1;
      if (o >= c) move(o, c);
    }
  }
  o = n_old;
  for (std::size_t c = m; c-- > 0;) {
    if (matched_[c] == 0) continue;
    while (o > 0 && !before(o - 1, c) && !same(o - 1, c)) --o;  // old pairs after new pair c
    --o;                                                        // the same pair
    if (o < c) move(o, c);
  }
  for (std::size_t c = 0; c < m; ++c)
    if (matched_[c] == 0) reset_history(c);
  tangential_displacement.resize(m);
  rolling_angle.resize(m);
  twist_angle.resize(m);
  contact_radius.resize(m);
  copy_with_headroom(first, new_first);
  copy_with_headroom(second, new_second);
}

}  // namespace granheat
