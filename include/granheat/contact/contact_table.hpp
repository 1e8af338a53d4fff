#pragma once
// ContactTable: the pair list in use plus the per-pair contact history
// (tangential displacement, rolling and twist angles) as flat arrays.
//
// History follows the pair (i < j), not the list slot: at every neighbour-list
// rebuild the new sorted pair list is merged with the old one in one linear
// pass, carrying the history of pairs present in both. A pair that left the
// list was beyond cutoff + skin, hence not in contact, so its history is
// correctly forgotten. History is also reset when a pair separates.
#include <cstdint>
#include <vector>

#include "granheat/core/permute.hpp"
#include "granheat/core/types.hpp"

namespace granheat {

struct ContactTable {
  std::vector<Index> first, second;
  std::vector<Vec3> tangential_displacement;
  std::vector<Vec3> rolling_angle;
  std::vector<Real> twist_angle;
  std::vector<Real> contact_radius;  // a at the last update (0: new); the springs' energy balance uses it

  [[nodiscard]] std::size_t size() const { return first.size(); }

  // The m pairs (grain indices below `grains`) and their history by name,
  // for a checkpoint's writer or reader (app/checkpoint.cpp).
  template <class Self, class Fields>
  static void fields(Self& t, Fields& f, std::size_t m, std::size_t grains) {
    const auto last = static_cast<std::int64_t>(grains) - 1;
    f.array("first", t.first, m, last);
    f.array("second", t.second, m, last);
    f.array("tangential_displacement", t.tangential_displacement, m);
    f.array("rolling_angle", t.rolling_angle, m);
    f.array("twist_angle", t.twist_angle, m);
    f.array("contact_radius", t.contact_radius, m);
  }

  // Replace the pair list by (new_first, new_second), both sorted by
  // (first, second), keeping history of surviving pairs. In place, in the
  // arrays' own memory (fresh memory costs a page fault per 4 KB on first
  // touch).
  void assign_pairs(const std::vector<Index>& new_first, const std::vector<Index>& new_second);

  // The grains were renumbered, old index g -> new_index[g]: every pair
  // becomes (new_index[i], new_index[j]) with the smaller index first, the
  // history seen from that grain (a pair whose order flips has its
  // tangential displacement and rolling angle negated: they are j's motion
  // relative to i; the twist angle, about n = r_c / |r_c|, flips twice and
  // is unchanged), and the table is sorted again by (first, second).
  void renumber(const std::vector<std::size_t>& new_index);
  // The same with scratch.pair_order and scratch.moved: no allocation once
  // they have the size.
  void renumber(const std::vector<std::size_t>& new_index, PermutationScratch& scratch);

  void reset_history(std::size_t c) {
    tangential_displacement[c].setZero();
    rolling_angle[c].setZero();
    twist_angle[c] = 0.0;
    contact_radius[c] = 0.0;
  }

 private:
  std::vector<std::uint8_t> matched_;  // assign_pairs: which new slots found their old pair
};

}  // namespace granheat
