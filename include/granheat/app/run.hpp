#pragma once
// The run driver: prepare, shear to the target strain, measure and write at
// the configured intervals, checkpoint, show progress, and close with a
// performance summary (time per phase, grain-steps per second).
//
// The output's root attribute `status` says how the run ended: "running"
// (still going, or killed), "complete", "interrupted" (clean stop on SIGINT /
// SIGTERM, a checkpoint was written) or "failed: <reason>".
#include <iosfwd>
#include <string>
#include <vector>

#include "granheat/scenario/config.hpp"

namespace granheat {

struct RunSummary {
  double wall_seconds = 0.0;     // the whole run's, over every segment of a resumed run
  long shear_steps = 0;          // steps done in this invocation
  long rows = 0, snapshots = 0;  // in the output, in all
  double microseconds_per_grain_step = 0.0;
  bool interrupted = false;  // stopped by a signal; a checkpoint was written unless it came during the preparation
  int stop_signal = 0;
  std::string checkpoint;  // last checkpoint written ("" if none)
};

struct RunOptions {
  // Replace an existing output and remove its checkpoint (OUT.h5.ckpt.h5).
  // Without it a fresh run refuses (IoError) an output or a checkpoint that
  // exists: nothing is replaced silently.
  bool overwrite = false;
  // Files the run reads (the config file): the output may not be one of them
  // (compared as files: other spellings, symlinks and hard links included).
  std::vector<std::string> inputs;
  // No progress lines (the description and the closing summary stay).
  bool quiet = false;
};

// Runs `config` from scratch and writes its output to config.output.file.
// Progress and the summary go to `log`. The output's lock (OUT.h5.lock, see
// io/file_lock.hpp) is taken before the output is looked at: an output
// another process writes is an IoError, with nothing touched.
RunSummary run_simulation(const Config& config, std::ostream& log, const RunOptions& options = {});

// Continues the run stored in `checkpoint` into its output (or into `output`
// when not empty: that file must hold the run's output up to the checkpoint,
// and may not be the checkpoint itself). Rows and snapshots written after
// the checkpoint are dropped first, so the result equals an uninterrupted
// run. The output's lock is taken first, as for a fresh run.
// Of `options` only quiet applies.
RunSummary resume_simulation(const std::string& checkpoint, const std::string& output, std::ostream& log,
                             const RunOptions& options = {});

// Human-readable list of the derived parameters (for `granheat check`).
std::string describe(const Config& config);

// Clean stop: SIGINT and SIGTERM set a flag the run loop checks every step;
// it then writes a checkpoint, flushes and returns (interrupted = true).
void install_stop_handlers();
bool stop_requested();
// What the signal handler does (also for tests and drivers): stop at the end
// of the current step. clear_stop_request() re-arms a stopped process.
void request_stop(int signal);
void clear_stop_request();

}  // namespace granheat
