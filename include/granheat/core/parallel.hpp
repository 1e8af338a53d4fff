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

// One chunk [begin, end) of parallel_reduce_blocks: its blocks in order,
// folded into a partial that starts from zero.
template <class T, class Visit>
T reduce_chunk_blocks(std::size_t begin, std::size_t end, std::size_t block, const T& zero, Visit&& visit) {
  T partial = zero;
  for (std::size_t b = begin; b < end; b += block) visit(b, std::min(end, b + block), partial);
  return partial;
}

// The chunks' partials combined as parallel_reduce_blocks does: the single
// partial itself for one chunk, else from zero in chunk order.
template <class T, class Combine>
T combine_chunk_partials(const T* partial, std::size_t chunks, const T& zero, Combine&& combine) {
  if (chunks <= 1) return partial[0];
  T total = zero;
  for (std::size_t k = 0; k < chunks; ++k) combine(total, partial[k]);
  return total;
}

// A reduction over [0, n) visited in blocks: one contiguous chunk per
// thread, each cut into blocks of at most `block` items visited in order;
// visit(begin, end, partial) handles one block and folds it into its
// chunk's partial (which starts from `zero`); the partials are combined in
// chunk order, combine(total, partial), from `zero`. With one thread the
// result is the single chunk's partial. So a grain loop can run several
// short passes over a block that stays in L1 (each pass a plain loop that
// vectorizes) and still reduce deterministically.
template <class T, class Visit, class Combine>
T parallel_reduce_blocks(std::size_t n, int threads, std::size_t block, const T& zero, Visit&& visit,
                         Combine&& combine) {
  auto run_chunk = [&](std::size_t begin, std::size_t end) {
    return reduce_chunk_blocks(begin, end, block, zero, visit);
  };
  if (threads <= 1) return run_chunk(0, n);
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
#pragma omp parallel num_threads(threads)
  {
    // Every chunk runs even if OpenMP gave fewer threads than asked for.
    const auto team = static_cast<std::size_t>(omp_get_num_threads());
    for (auto k = static_cast<std::size_t>(omp_get_thread_num()); k < chunks; k += team)
      partial[k] = run_chunk(chunk_begin(n, chunks, k), chunk_begin(n, chunks, k + 1));
  }
  return combine_chunk_partials(partial, chunks, zero, combine);
}

// sum_i f(i), starting from zero (T: anything with += and copy).
template <class T, class F>
T parallel_sum(std::size_t n, int threads, const T& zero, F&& f) {
  const std::size_t whole_chunk = n > 0 ? n : 1;
  return parallel_reduce_blocks(
      n, threads, whole_chunk, zero,
      [&](std::size_t begin, std::size_t end, T& partial) {
        for (std::size_t i = begin; i < end; ++i) partial += f(i);
      },
      [](T& total, const T& partial) { total += partial; });
}

}  // namespace granheat
