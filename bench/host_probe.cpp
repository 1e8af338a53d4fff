// granheat_host_probe: how fast the core it runs on, and the memory behind
// it, are right now. On a shared VM the other guests take cycles and memory
// bandwidth that no load average inside the VM shows; bench/run.sh runs this
// on each core before and after its runs, so that a slow, contended hour is
// told apart from a slow build (docs/bench.md, "Reading the numbers on this
// machine").
//   - ns per dependent integer add (one add per clock on an idle core): the
//     core's share of the host, what the 5000-grain rows depend on;
//   - GB/s of a streaming read of 256 MiB (far beyond the L3): the memory
//     bandwidth left by the other guests, what the 1e5-grain rows depend on
//     (they stream the grains' arrays from memory, docs/bench.md "Which
//     misses grow").
//   - with --sync, instead: us per OpenMP fork/join and per barrier of a
//     team of all the cores' threads, what the two-thread rows pay per
//     synchronisation (two regions and a barrier per step, docs/bench.md), and ns per round
//     trip of a cache line between two threads: on a VM it tells where the
//     host has put the vCPUs (one core complex or two), which the per-core
//     figures cannot see.
// Usage: granheat_host_probe [--sync] [repetitions=5]; prints the min and the
// max of each.
#include <omp.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <numeric>
#include <string>
#include <vector>

namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

double ns_per_add() {
  constexpr long kAdds = 100'000'000;
  const auto start = std::chrono::steady_clock::now();
  long a = 0;
  for (long i = 0; i < kAdds; ++i) {
    a += i;
    asm volatile("" : "+r"(a));  // one add per iteration, in a chain the compiler cannot shorten
  }
  return 1e9 * seconds_since(start) / kAdds;
}

// One pass of a sum over `data` in GB/s: sixteen independent chains (eight
// SSE registers), so that the loads, not the adds, set the pace.
double read_gb_per_s(const std::vector<double>& data) {
  constexpr std::size_t kChains = 16;
  const auto start = std::chrono::steady_clock::now();
  std::array<double, kChains> partial{};
  for (std::size_t i = 0; i + kChains <= data.size(); i += kChains)
    for (std::size_t k = 0; k < kChains; ++k) partial[k] += data[i + k];
  double sum = std::accumulate(partial.begin(), partial.end(), 0.0);
  asm volatile("" : "+x"(sum));  // the sum is used: the loads stay
  return static_cast<double>(data.size() * sizeof(double)) / seconds_since(start) / 1e9;
}

// us per empty parallel region of `threads` threads (fork and join), and per
// barrier inside one region, each over `rounds` rounds.
struct SyncCost {
  double fork_join_us = 0.0, barrier_us = 0.0;
};
SyncCost sync_cost(int threads, int rounds) {
  SyncCost c;
  volatile int sink = 0;
  auto start = std::chrono::steady_clock::now();
  for (int r = 0; r < rounds; ++r) {
#pragma omp parallel num_threads(threads)
    {
      if (omp_get_thread_num() == 0) sink = sink + 1;
    }
  }
  c.fork_join_us = 1e6 * seconds_since(start) / rounds;
  start = std::chrono::steady_clock::now();
#pragma omp parallel num_threads(threads)
  {
    for (int r = 0; r < rounds; ++r) {
#pragma omp barrier
    }
  }
  c.barrier_us = 1e6 * seconds_since(start) / rounds;
  return c;
}

// ns per round trip of a cache line between two threads (each waits for the
// other's store): on a VM, whether the host has put the two vCPUs on one
// core complex sharing an L3 or on two; the contact pass's reduction and the
// grain loops move lines between the threads at every step.
double round_trip_ns(long rounds) {
  alignas(64) std::atomic<long> turn{0};
  double ns = 0.0;
#pragma omp parallel num_threads(2)
  {
    const bool first = omp_get_thread_num() == 0;
#pragma omp barrier
    const auto start = std::chrono::steady_clock::now();
    for (long r = 0; r < rounds; ++r) {
      if (first) {
        turn.store(2 * r + 1, std::memory_order_release);
        while (turn.load(std::memory_order_acquire) != 2 * r + 2) {
        }
      } else {
        while (turn.load(std::memory_order_acquire) != 2 * r + 1) {
        }
        turn.store(2 * r + 2, std::memory_order_release);
      }
    }
    if (first) ns = 1e9 * seconds_since(start) / static_cast<double>(rounds);
  }
  return ns;
}

int sync_probe(int repetitions) {
  const int threads = std::max(2, omp_get_num_procs());
  double fork_min = 1e30, fork_max = 0.0, barrier_min = 1e30, barrier_max = 0.0, trip_min = 1e30, trip_max = 0.0;
  (void)sync_cost(threads, 1000);  // the team exists before the timing
  for (int r = 0; r < repetitions; ++r) {
    const SyncCost c = sync_cost(threads, 50'000);
    fork_min = std::min(fork_min, c.fork_join_us);
    fork_max = std::max(fork_max, c.fork_join_us);
    barrier_min = std::min(barrier_min, c.barrier_us);
    barrier_max = std::max(barrier_max, c.barrier_us);
    const double trip = round_trip_ns(200'000);
    trip_min = std::min(trip_min, trip);
    trip_max = std::max(trip_max, trip);
  }
  std::printf(
      "threads=%d fork_join_us_min=%.3f fork_join_us_max=%.3f barrier_us_min=%.3f barrier_us_max=%.3f "
      "round_trip_ns_min=%.0f round_trip_ns_max=%.0f\n",
      threads, fork_min, fork_max, barrier_min, barrier_max, trip_min, trip_max);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const bool sync = argc > 1 && std::string(argv[1]) == "--sync";
  if (sync) {
    --argc;
    ++argv;
  }
  const int repetitions = argc > 1 ? std::max(1, std::atoi(argv[1])) : 5;
  if (sync) return sync_probe(repetitions);
  double add_min = 1e30, add_max = 0.0;
  for (int r = 0; r < repetitions; ++r) {
    const double ns = ns_per_add();
    add_min = std::min(add_min, ns);
    add_max = std::max(add_max, ns);
  }
  std::vector<double> data(std::size_t{256} << 17);  // 256 MiB
  std::iota(data.begin(), data.end(), 0.0);          // touched: every page is mapped before the timing
  double read_min = 1e30, read_max = 0.0;
  for (int r = 0; r < repetitions; ++r) {
    const double gb = read_gb_per_s(data);
    read_min = std::min(read_min, gb);
    read_max = std::max(read_max, gb);
  }
  std::printf("ns_per_add_min=%.3f ns_per_add_max=%.3f read_gb_s_min=%.2f read_gb_s_max=%.2f\n", add_min, add_max,
              read_min, read_max);
  return 0;
}
