#pragma once
// Vectors that are refilled at every step or rebuild (pair lists, sparse
// matrices) and grow by a few items now and then: growing their capacity
// with some headroom keeps them from reallocating at every call.
#include <cstddef>
#include <vector>

namespace granheat {

template <class T>
void reserve_with_headroom(std::vector<T>& v, std::size_t m) {
  if (v.capacity() < m) v.reserve(m + m / 8);
}

// v.resize(m), growing the capacity with headroom.
template <class T>
void resize_with_headroom(std::vector<T>& v, std::size_t m) {
  reserve_with_headroom(v, m);
  v.resize(m);
}

}  // namespace granheat
