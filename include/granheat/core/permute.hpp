#pragma once
// Reordering of per-item arrays (grains, pairs) by an index order, in place.
#include <cstddef>
#include <utility>
#include <vector>

namespace granheat {

// What a spatial sort needs besides the arrays it reorders (Simulation::
// sort_grains): once every vector has its size, a sort allocates nothing.
struct PermutationScratch {
  std::vector<std::size_t> order;       // the grains' new order: grain k comes from order[k]
  std::vector<std::size_t> new_index;   // its inverse
  std::vector<long> key;                // the sort key of each grain (Particles::spatial_order)
  std::vector<std::size_t> pair_order;  // the pairs' new order (ContactTable::renumber)
  std::vector<char> moved;              // per item: already in its place (permute)
};

// data[k] <- data[order[k]] for k < n, following the permutation's cycles:
// no copy of the data, one flag per item in `moved`.
template <class T>
void permute(T* data, std::size_t n, const std::vector<std::size_t>& order, std::vector<char>& moved) {
  moved.assign(n, 0);
  for (std::size_t start = 0; start < n; ++start) {
    if (moved[start]) continue;
    T carried = std::move(data[start]);
    std::size_t k = start;
    for (;;) {
      moved[k] = 1;
      const std::size_t from = order[k];
      if (from == start) break;
      data[k] = std::move(data[from]);
      k = from;
    }
    data[k] = std::move(carried);
  }
}

// v[k] <- v[order[k]] (an empty v stays empty).
template <class T>
void permute(std::vector<T>& v, const std::vector<std::size_t>& order, std::vector<char>& moved) {
  if (!v.empty()) permute(v.data(), v.size(), order, moved);
}

}  // namespace granheat
