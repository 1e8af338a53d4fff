#pragma once
// The run driver: prepare, shear to the target strain, measure and write at
// the configured intervals, show progress, and close with a performance
// summary (time per phase, grain-steps per second).
#include <iosfwd>
#include <string>

#include "granheat/scenario/config.hpp"

namespace granheat {

struct RunSummary {
  double wall_seconds = 0.0;
  long shear_steps = 0;
  long rows = 0, snapshots = 0;
  double microseconds_per_grain_step = 0.0;
};

// Runs `config` and writes its output to config.output.file. Progress and the
// summary go to `log`.
RunSummary run_simulation(const Config& config, std::ostream& log);

// Human-readable list of the derived parameters (for `granheat check`).
std::string describe(const Config& config);

}  // namespace granheat
