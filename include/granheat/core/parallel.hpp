#pragma once
// Loops over grains on OpenMP threads, deterministic for a given thread count:
// static contiguous chunks, and sums added chunk by chunk in chunk order (so
// a sum on T threads is the same every run; with one thread it is the plain
// serial sum).
#include <omp.h>

#include <algorithm>
#include <array>
#include <cstddef>
#include <vector>

namespace granheat {

// [begin, end) of chunk k of n items in `chunks` chunks.
inline std::size_t chunk_begin(std::size_t n, std::size_t chunks, std::size_t k) { return n * k / chunks; }

template <class F>
void parallel_for(std::size_t n, int threads, F&& f) {
  if (threads <= 1) {
    for (std::size_t i = 0; i < n; ++i) f(i);
    return;
  }
#pragma omp parallel for schedule(static) num_threads(threads)
  for (std::size_t i = 0; i < n; ++i) f(i);
}

// sum_i f(i), starting from zero (T: anything with += and copy).
template <class T, class F>
T parallel_sum(std::size_t n, int threads, const T& zero, F&& f) {
  T total = zero;
  if (threads <= 1) {
    for (std::size_t i = 0; i < n; ++i) total += f(i);
    return total;
  }
  const auto chunks = static_cast<std::size_t>(threads);
  // Partial sums on the stack for usual thread counts: no allocation per step.
  constexpr std::size_t kOnStack = 16;
  std::array<T, kOnStack> on_stack;
  std::vector<T> on_heap;
  T* partial = on_stack.data();
  if (chunks > kOnStack) {
    on_heap.assign(chunks, zero);
    partial = on_heap.data();
  }
  std::fill_n(partial, chunks, zero);
#pragma omp parallel num_threads(threads)
  {
    // Every chunk is summed even if OpenMP gave fewer threads than asked for.
    const auto team = static_cast<std::size_t>(omp_get_num_threads());
    for (auto k = static_cast<std::size_t>(omp_get_thread_num()); k < chunks; k += team)
      for (std::size_t i = chunk_begin(n, chunks, k); i < chunk_begin(n, chunks, k + 1); ++i) partial[k] += f(i);
  }
  for (std::size_t k = 0; k < chunks; ++k) total += partial[k];
  return total;
}

}  // namespace granheat
