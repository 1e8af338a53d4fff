#pragma once
// Reordering of per-item arrays (grains, pairs) by an index order.
#include <cstddef>
#include <vector>

namespace granheat {

// v[k] <- v[order[k]] (an empty v stays empty).
template <class T>
void permute(std::vector<T>& v, const std::vector<std::size_t>& order) {
  if (v.empty()) return;
  std::vector<T> out;
  out.reserve(v.size());
  for (std::size_t k : order) out.push_back(v[k]);
  v = std::move(out);
}

}  // namespace granheat
