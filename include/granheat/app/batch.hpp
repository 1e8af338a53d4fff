#pragma once
// granheat batch: the runs of a sweep (scenario/sweep.hpp), each in its own
// process (`granheat run ... -o OUTPUT_DIR/NAME.h5`, log in NAME.log), with
// `jobs` at a time; a failed run is reported and does not stop the others.
// Sharding (run r belongs to shard r mod n) splits a sweep over Slurm array
// tasks; resume skips complete runs and continues killed or interrupted ones
// from their checkpoints. After the runs, summary.csv and summary.h5 hold one
// row per run: parameters, status, and the steady-state mean and standard
// error (autocorrelation-corrected) of every timeseries quantity and
// tensor component.
#include <iosfwd>
#include <string>
#include <vector>

#include "granheat/scenario/sweep.hpp"

namespace granheat {

struct BatchOptions {
  int jobs = 1;
  int shard_index = 0, shard_count = 1;
  bool resume = false;     // skip complete runs, continue from checkpoints
  bool overwrite = false;  // rerun runs whose outputs exist
  std::string executable;  // the granheat binary to run (default: this process's)
};

struct BatchReport {
  int complete = 0, skipped = 0, failed = 0, interrupted = 0;
  std::vector<std::pair<std::string, std::string>> failures;  // run name, error
};

// Parses "i/n" (0 <= i < n).
std::pair<int, int> parse_shard(const std::string& text);

BatchReport run_batch(const Sweep& sweep, const BatchOptions& options, std::ostream& log);

// Writes OUTPUT_DIR/summary.csv and summary.h5 from the outputs present.
void write_batch_summary(const Sweep& sweep, std::ostream& log);

// Status of a run's output: "missing", "unreadable", or the output's status
// attribute ("running", "complete", "interrupted", "failed: ...").
std::string run_status(const std::string& output);

}  // namespace granheat
