// granheat_host_probe: how fast the core it runs on is right now, as
// nanoseconds per dependent integer add (one add per clock on an idle
// core). On a shared VM the other guests take cycles that no load average
// inside the VM shows; bench/run.sh runs this on each core before and after
// its runs, so that a slow, contended hour is told apart from a slow build
// (docs/bench.md, "Reading the numbers on this machine").
// Usage: granheat_host_probe [repetitions=5]; prints the min and the max.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>

int main(int argc, char** argv) {
  const int repetitions = argc > 1 ? std::max(1, std::atoi(argv[1])) : 5;
  constexpr long kAdds = 100'000'000;
  double best = 1e30, worst = 0.0;
  for (int r = 0; r < repetitions; ++r) {
    const auto start = std::chrono::steady_clock::now();
    long a = 0;
    for (long i = 0; i < kAdds; ++i) {
      a += i;
      asm volatile("" : "+r"(a));  // one add per iteration, in a chain the compiler cannot shorten
    }
    const double ns = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - start).count();
    best = std::min(best, ns / kAdds);
    worst = std::max(worst, ns / kAdds);
  }
  std::printf("ns_per_add_min=%.3f ns_per_add_max=%.3f\n", best, worst);
  return 0;
}
