#pragma once
// Wall-clock accumulators for the phases of the run loop.
#include <array>
#include <chrono>
#include <string_view>

namespace granheat {

// The last three are phases the execution plan runs fused (app/execution_plan.hpp):
// the second kick on the contact pass's threads, with the fused thermal update or not,
// and the fused thermal update with the kick after the pass.
enum class Phase {
  Neighbor,
  Contacts,
  Integrate,
  Thermal,
  Measure,
  Output,
  PassKick,
  PassKickThermal,
  KickThermal,
  Count
};

inline constexpr std::array<std::string_view, static_cast<int>(Phase::Count)> kPhaseNames = {
    "neighbour list", "contact pass", "integration",     "thermal",
    "measurements",   "output",       "contacts + kick", "contacts + kick + thermal",
    "kick + thermal"};

class Timers {
 public:
  class Scope {
   public:
    Scope(Timers& t, Phase p) : timers_(t), phase_(p), start_(std::chrono::steady_clock::now()) {}
    ~Scope() { timers_.seconds_[static_cast<int>(phase_)] += elapsed(); }
    Scope(const Scope&) = delete;
    Scope& operator=(const Scope&) = delete;

   private:
    [[nodiscard]] double elapsed() const {
      return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    }
    Timers& timers_;
    Phase phase_;
    std::chrono::steady_clock::time_point start_;
  };
  [[nodiscard]] Scope time(Phase p) { return Scope(*this, p); }
  [[nodiscard]] double seconds(Phase p) const { return seconds_[static_cast<int>(p)]; }
  [[nodiscard]] double total() const {
    double t = 0;
    for (double s : seconds_) t += s;
    return t;
  }

 private:
  std::array<double, static_cast<int>(Phase::Count)> seconds_{};
};

}  // namespace granheat
