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
#include <cstddef>
#include <functional>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "granheat/io/file_lock.hpp"
#include "granheat/io/hdf5_file.hpp"
#include "granheat/measure/steady_state.hpp"
#include "granheat/scenario/sweep.hpp"

namespace granheat {

// The most runs at a time (--jobs) one batch starts on one machine.
inline constexpr int kMaxJobs = 1024;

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
  // --resume: the runs run again because their files are not what the
  // sweep plans (another config, a damaged output), and why.
  std::vector<std::string> notes;
};

// Parses "i/n" (0 <= i < n).
std::pair<int, int> parse_shard(const std::string& text);

BatchReport run_batch(const Sweep& sweep, const BatchOptions& options, std::ostream& log);

// Creates the sweep's output_dir and takes the lock of one shard of it
// (OUTPUT_DIR/batch.lock for the whole sweep, batch.shard-I-of-N.lock for
// shard I/N): one batch at a time on a shard; a second one gets an IoError
// naming the lock. Shards of one sweep run side by side (each run's own
// output lock keeps them off each other's runs). run_batch takes it
// itself; a driver holds it across the batch and its summary (the lock is
// re-entrant within a process).
io::FileLock lock_batch_output(const Sweep& sweep, int shard_index = 0, int shard_count = 1);
std::string batch_lock_path(const Sweep& sweep, int shard_index, int shard_count);

// Building blocks of run_batch, shared with the MPI batch (batch_mpi.hpp).
//
// One run to do: run `index` of the sweep, fresh or continued from its
// checkpoint, as the process `args` (log in log_path).
struct BatchTask {
  std::size_t index = 0;
  bool from_checkpoint = false;
  std::vector<std::string> args;
  std::string log_path;
};
// How a run's process ended.
struct BatchOutcome {
  enum Kind { kComplete = 0, kFailed = 1, kInterrupted = 2 } kind = kFailed;
  std::string error;  // kFailed: the run's error message (from its log)
};

// The task of sweep run `index` (fresh, or --restart from its checkpoint),
// run by `executable` (empty: this process's); `replace`: a fresh run
// replaces an existing output and checkpoint (granheat run --overwrite).
BatchTask make_batch_task(const Sweep& sweep, std::size_t index, bool from_checkpoint, const std::string& executable,
                          bool replace = false);
// The tasks of this shard, in sweep order; with --resume, runs whose output
// is complete, intact and of the planned config are skipped (counted in
// report.skipped), runs with a checkpoint of the planned config continue from
// it, and the others run again (why: report.notes). Throws IoError if another live
// process owns a run's output (its lock is held), ConfigError if outputs
// exist and neither resume nor overwrite is set.
std::vector<BatchTask> plan_batch(const Sweep& sweep, const BatchOptions& options, BatchReport& report);
// A task's process: started by the constructor (throws IoError if it cannot
// be), polled until it ends.
class BatchProcess {
 public:
  explicit BatchProcess(const BatchTask& task);
  // The outcome once the process has ended (reaped), nothing before.
  std::optional<BatchOutcome> poll();
  // Sends SIGTERM (once): the run checkpoints and ends interrupted.
  void stop();

 private:
  int pid_ = -1;
  std::string log_path_;
  bool stopped_ = false;
};
// Runs one task to its end (its process's stdout and stderr go to its log).
// When a stop is requested (stop_requested(), or should_stop() if given),
// the run is stopped (BatchProcess::stop) and waited for.
BatchOutcome execute_batch_task(const BatchTask& task, const std::function<bool()>& should_stop = {});
// Counts an outcome in the report; returns the log text ("complete", ...).
std::string record_batch_outcome(BatchReport& report, const std::string& run_name, const BatchOutcome& outcome);
// The closing lines of a batch log: counts, then one line per failed run.
void log_batch_report(const BatchReport& report, std::ostream& log);

// The steady-state statistics of one output (the rows from strain
// `from_strain` on) of every timeseries quantity, tensors and per-field
// arrays split into components (sigma_xy, q_cond_f0_x, ...), in the file's
// order; the cumulative external_work and heat_generated as their rate over
// the window (external_work_rate, heat_generated_rate: steady_rate). The
// numbers of summary.csv and of `granheat info`.
struct RunSteadyStatistics {
  std::size_t samples = 0;
  std::vector<std::pair<std::string, SteadyStatistics>> quantities;
};
RunSteadyStatistics steady_run_statistics(const io::Hdf5File& file, double from_strain);

// Writes OUTPUT_DIR/summary.csv and summary.h5 from the outputs present.
// Under OUTPUT_DIR/summary.lock (waited for: concurrent shards take turns),
// each file written under FILE.tmp and renamed when complete.
void write_batch_summary(const Sweep& sweep, std::ostream& log);

// Status of a run's output: "missing", "unreadable", or the output's status
// attribute ("running", "complete", "interrupted", "failed: ...").
std::string run_status(const std::string& output);

}  // namespace granheat
