#include "granheat/app/batch.hpp"

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <limits>
#include <list>
#include <map>
#include <optional>
#include <ostream>
#include <sstream>
#include <string>
#include <thread>
#include <utility>

#include "granheat/app/checkpoint.hpp"
#include "granheat/app/run.hpp"
#include "granheat/core/error.hpp"
#include "granheat/core/parse.hpp"
#include "granheat/io/atomic_file.hpp"
#include "granheat/io/file_lock.hpp"
#include "granheat/io/hdf5_file.hpp"
#include "granheat/io/output_writer.hpp"
#include "granheat/measure/steady_state.hpp"
#include "granheat/scenario/config_hash.hpp"

namespace granheat {

namespace {

namespace fs = std::filesystem;

std::string self_executable() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw IoError("cannot find the granheat executable (/proc/self/exe): " + ec.message());
  return p.string();
}

std::string log_path(const SweepRun& run) {
  return fs::path(run.config.output.file).replace_extension(".log").string();
}

// Last "granheat: ..." line of a run's log: its error message.
std::string error_from_log(const std::string& path) {
  std::ifstream in(path);
  std::string line, error;
  while (std::getline(in, line))
    if (line.rfind("granheat: ", 0) == 0) error = line.substr(10);
  return error.empty() ? "no error message (see " + path + ")" : error;
}

// Starts `args` with stdout and stderr appended to `log`. The child dies
// with the batch: PR_SET_PDEATHSIG delivers SIGTERM to it (the run
// checkpoints and stops) when the batch ends however it ends, even by
// SIGKILL, so no run goes on as an orphan that a later --resume would race.
// (It survives exec, also through a wrapper script that execs granheat.)
pid_t spawn_logged(const std::vector<std::string>& args, const std::string& log) {
  std::vector<char*> argv;
  argv.reserve(args.size() + 1);
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  int report[2];  // the child's errno if it cannot exec (closed on exec)
  if (::pipe2(report, O_CLOEXEC) != 0) throw IoError("cannot start '" + args[0] + "': " + std::strerror(errno));
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) {
    const int err = errno;
    ::close(report[0]);
    ::close(report[1]);
    throw IoError("cannot start '" + args[0] + "': " + std::strerror(err));
  }
  if (pid == 0) {  // the child: async-signal-safe calls only, until exec
    auto fail = [&] {
      const int err = errno;
      (void)!::write(report[1], &err, sizeof err);
      ::_exit(127);
    };
    if (::prctl(PR_SET_PDEATHSIG, SIGTERM) != 0) fail();
    if (::getppid() != parent) ::_exit(128 + SIGTERM);  // the batch died before the prctl
    const int out = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (out < 0 || ::dup2(out, STDOUT_FILENO) < 0 || ::dup2(out, STDERR_FILENO) < 0) fail();
    if (out > STDERR_FILENO) ::close(out);
    const int in = ::open("/dev/null", O_RDONLY);
    if (in < 0 || ::dup2(in, STDIN_FILENO) < 0) fail();
    if (in > STDERR_FILENO) ::close(in);
    ::execve(argv[0], argv.data(), environ);
    fail();
  }
  ::close(report[1]);
  int err = 0;
  ssize_t got = 0;
  do {
    got = ::read(report[0], &err, sizeof err);
  } while (got < 0 && errno == EINTR);
  ::close(report[0]);
  if (got == static_cast<ssize_t>(sizeof err)) {
    int status = 0;
    ::waitpid(pid, &status, 0);
    throw IoError("cannot start '" + args[0] + "' (log '" + log + "'): " + std::strerror(err));
  }
  return pid;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (const char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

// One column of a time series: "sigma_xy", "q_cond_f1_z", "Z", ...
struct Series {
  std::string name;
  std::vector<double> values;
};

std::vector<Series> split_components(const std::string& name, const std::vector<double>& data,
                                     const std::vector<std::uint64_t>& shape) {
  static const char* axes = "xyz";
  std::vector<Series> out;
  if (shape.empty()) return out;
  const std::size_t rows = shape[0];
  std::size_t width = 1;
  for (std::size_t k = 1; k < shape.size(); ++k) width *= shape[k];
  auto column = [&](std::size_t c) {
    std::vector<double> v(rows);
    for (std::size_t r = 0; r < rows; ++r) v[r] = data[r * width + c];
    return v;
  };
  if (shape.size() == 1) {
    out.push_back({name, column(0)});
  } else if (shape.size() == 3 && shape[1] == 3 && shape[2] == 3 && name.rfind("q_", 0) != 0) {
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        out.push_back(
            {name + "_" + axes[a] + axes[b], column(3 * static_cast<std::size_t>(a) + static_cast<std::size_t>(b))});
  } else if (shape.size() == 3 && shape[2] == 3) {  // fields x components
    for (std::size_t f = 0; f < shape[1]; ++f)
      for (int c = 0; c < 3; ++c)
        out.push_back({name + "_f" + std::to_string(f) + "_" + axes[c], column(3 * f + static_cast<std::size_t>(c))});
  } else if (shape.size() == 2) {
    for (std::size_t f = 0; f < shape[1]; ++f) out.push_back({name + "_f" + std::to_string(f), column(f)});
  }
  return out;
}

// Totals since the start of the run (the energy budget): the summary has
// their rate over the window, as <name>_rate, instead of a mean.
bool cumulative(const std::string& column) { return column == "external_work" || column == "heat_generated"; }

}  // namespace

RunSteadyStatistics steady_run_statistics(const io::Hdf5File& f, double from_strain) {
  const std::vector<double> strain = f.read_double("/timeseries/strain");
  std::vector<std::size_t> keep;
  for (std::size_t k = 0; k < strain.size(); ++k)
    if (strain[k] >= from_strain) keep.push_back(k);
  auto window_of = [&](const std::vector<double>& values) {
    std::vector<double> window;
    window.reserve(keep.size());
    for (const std::size_t k : keep)
      if (k < values.size()) window.push_back(values[k]);
    return window;
  };
  RunSteadyStatistics out;
  out.samples = keep.size();
  std::optional<std::vector<double>> time_window;
  for (const std::string& name : f.list_children("/timeseries")) {
    std::vector<std::uint64_t> shape;
    const std::vector<double> data = f.read_double("/timeseries/" + name, &shape);
    for (Series& s : split_components(name, data, shape)) {
      if (!cumulative(s.name)) {
        out.quantities.emplace_back(s.name, steady_statistics(window_of(s.values)));
        continue;
      }
      if (!time_window) time_window = window_of(f.read_double("/timeseries/time"));
      out.quantities.emplace_back(s.name + "_rate", steady_rate(*time_window, window_of(s.values)));
    }
  }
  return out;
}

std::pair<int, int> parse_shard(const std::string& text) {
  const std::string usage =
      "expected i/n with 0 <= i < n (e.g. 3/16, as $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT), got '" + text + "'";
  const std::size_t slash = text.find('/');
  if (slash == std::string::npos || text.find('/', slash + 1) != std::string::npos) throw ConfigError("--shard", usage);
  // Each part checked on its own: an overflowing i or n is an error, not a wrapped value.
  constexpr int kMax = std::numeric_limits<int>::max();
  const std::string_view all(text);
  const int i = parse_integer<int>(all.substr(0, slash), 0, kMax, "--shard", " for i (" + usage + ")");
  const int n = parse_integer<int>(all.substr(slash + 1), 1, kMax, "--shard", " for n (" + usage + ")");
  if (i >= n) throw ConfigError("--shard", usage);
  return {i, n};
}

std::string run_status(const std::string& output) {
  if (!fs::exists(output)) return "missing";
  try {
    const io::Hdf5File f = io::Hdf5File::open_read(output);
    return f.read_attribute_string("/", "status");
  } catch (const Error&) {
    return "unreadable";
  }
}

BatchTask make_batch_task(const Sweep& sweep, std::size_t index, bool from_checkpoint, const std::string& executable,
                          bool replace) {
  const SweepRun& run = sweep.runs.at(index);
  const std::string exe = executable.empty() ? self_executable() : executable;
  const std::string out = run.config.output.file;
  BatchTask t;
  t.index = index;
  t.from_checkpoint = from_checkpoint;
  t.log_path = log_path(run);
  if (from_checkpoint) {
    t.args = {exe, "run", "--restart", checkpoint_path_for(out), "-o", out};
  } else {
    t.args = {exe, "run", sweep.base, "-o", out};
    if (replace) t.args.emplace_back("--overwrite");
    for (const auto& o : run.overrides) t.args.insert(t.args.end(), {"--set", o});
  }
  return t;
}

namespace {

std::string run_in_use(const std::string& name, const std::string& output, const std::string& lock) {
  const std::string pid = io::FileLock::owner(lock);
  return "run " + name + ": output '" + output + "' is in use by another process (" +
         (pid.empty() ? "" : "pid " + pid + " ") + "holds the lock '" + lock + "')";
}

// What --resume does with a run whose files exist: skip it (complete and
// intact), continue it from its checkpoint, or run it again (why: for the
// log; empty for a plain rerun of a failed or unfinished run).
struct ResumeVerdict {
  enum Action { kSkip, kRestart, kFresh } action = kFresh;
  std::string why;
};

long count_attribute(const io::Hdf5File& f, const char* name, long otherwise) {
  return f.has_attribute("/", name) ? static_cast<long>(f.read_attribute_int("/", name)) : otherwise;
}

// The output of `run` is checked, not trusted: it must open, hold the
// planned config, and (complete) every row and snapshot it says it has, or
// (unfinished) those up to its checkpoint, whose config must be the planned
// one too.
ResumeVerdict resume_verdict(const SweepRun& run, const std::string& status, bool has_checkpoint) {
  const std::string out = run.config.output.file;
  if (status == "missing") return {};
  if (status == "unreadable") return {ResumeVerdict::kFresh, "the output does not open"};
  const std::string planned = config_hash(run.config);
  try {
    const io::Hdf5File f = io::Hdf5File::open_read(out);
    const std::string hash = f.has_attribute("/", "config_hash") ? f.read_attribute_string("/", "config_hash") : "";
    if (hash != planned) {
      const std::string stored = f.has_attribute("/", "config") ? f.read_attribute_string("/", "config") : "";
      const std::vector<std::string> differences = config_differences(stored, config_to_toml(run.config));
      if (!differences.empty())
        return {ResumeVerdict::kFresh,
                "the output is of another config (output -> planned: " + join_differences(differences) + ")"};
    }
    if (status == "complete") {
      const long rows = count_attribute(
          f, "rows",
          f.exists("/timeseries/strain") ? static_cast<long>(f.read_double("/timeseries/strain").size()) : 0);
      const long snapshots = count_attribute(
          f, "snapshots", f.exists("/snapshots") ? static_cast<long>(f.list_children("/snapshots").size()) : 0);
      if (const std::string damage = output_damage(f, rows, snapshots, true); !damage.empty())
        return {ResumeVerdict::kFresh, "the output says complete, but " + damage};
      return {ResumeVerdict::kSkip, ""};
    }
    if (!has_checkpoint || (status != "running" && status != "interrupted")) return {};
    const std::string checkpoint = checkpoint_path_for(out);
    const CheckpointHeader header = read_checkpoint_header(checkpoint);
    if (header.config_hash != planned)
      return {ResumeVerdict::kFresh,
              "its checkpoint is of another config (checkpoint -> planned: " +
                  join_differences(config_differences(header.config_text, config_to_toml(run.config))) + ")"};
    if (const std::string damage = output_damage(f, header.progress.rows, header.progress.snapshots, false);
        !damage.empty())
      return {ResumeVerdict::kFresh, "the output does not hold what its checkpoint says: " + damage};
    return {ResumeVerdict::kRestart, ""};
  } catch (const Error& e) {
    return {ResumeVerdict::kFresh, e.what()};
  }
}

}  // namespace

namespace {

void create_output_dir(const Sweep& sweep) {
  std::error_code ec;
  fs::create_directories(sweep.output_dir, ec);
  if (ec || !fs::is_directory(sweep.output_dir))
    throw ConfigError("output_dir", "cannot use '" + sweep.output_dir + "' as the output directory: " +
                                        (ec ? ec.message() : std::string("not a directory")));
}

}  // namespace

std::string batch_lock_path(const Sweep& sweep, int shard_index, int shard_count) {
  const std::string name =
      shard_count == 1 ? std::string("batch.lock")
                       : "batch.shard-" + std::to_string(shard_index) + "-of-" + std::to_string(shard_count) + ".lock";
  return (fs::path(sweep.output_dir) / name).string();
}

io::FileLock lock_batch_output(const Sweep& sweep, int shard_index, int shard_count) {
  create_output_dir(sweep);
  const std::string what = shard_count == 1
                               ? "the batch output directory '" + sweep.output_dir + "'"
                               : "shard " + std::to_string(shard_index) + "/" + std::to_string(shard_count) +
                                     " of the batch output directory '" + sweep.output_dir + "'";
  return io::FileLock::acquire(batch_lock_path(sweep, shard_index, shard_count), what);
}

std::vector<BatchTask> plan_batch(const Sweep& sweep, const BatchOptions& options, BatchReport& report) {
  const std::string exe = options.executable.empty() ? self_executable() : options.executable;
  std::vector<BatchTask> tasks;
  std::vector<std::string> existing, busy;
  for (std::size_t r = 0; r < sweep.runs.size(); ++r) {
    if (static_cast<int>(r % static_cast<std::size_t>(options.shard_count)) != options.shard_index) continue;
    const std::string out = sweep.runs[r].config.output.file;
    // A run another live process owns (a run started by hand, or one a
    // killed batch left behind) is never restarted or overwritten.
    if (const std::string lock = io::output_lock_path(out); io::FileLock::held_elsewhere(lock)) {
      busy.push_back(run_in_use(sweep.runs[r].name, out, lock));
      continue;
    }
    const std::string status = run_status(out);
    const bool has_checkpoint = fs::exists(checkpoint_path_for(out));
    ResumeVerdict verdict;
    if (options.resume) {
      verdict = resume_verdict(sweep.runs[r], status, has_checkpoint);
      if (verdict.action == ResumeVerdict::kSkip) {
        ++report.skipped;
        continue;
      }
      if (!verdict.why.empty())
        report.notes.push_back("run " + sweep.runs[r].name + ": " + verdict.why + ": running it again");
    }
    if ((status != "missing" || has_checkpoint) && !options.resume && !options.overwrite) existing.push_back(out);
    const bool restart = verdict.action == ResumeVerdict::kRestart;
    // A fresh run over what is left of an earlier one replaces it: the batch has
    // decided so (--resume: it is not complete; --overwrite).
    tasks.push_back(make_batch_task(sweep, r, restart, exe, options.resume || options.overwrite));
  }
  if (!busy.empty())
    throw IoError(busy.front() + (busy.size() > 1 ? " (and " + std::to_string(busy.size() - 1) + " more)" : "") +
                  ": not started; wait for it to end or stop it");
  if (!existing.empty())
    throw ConfigError("output_dir", std::to_string(existing.size()) + " outputs exist already (e.g. '" +
                                        existing.front() +
                                        "'): pass --resume to continue the sweep or --overwrite to rerun them");
  return tasks;
}

namespace {

// How a run's process ended, from its waitpid status.
BatchOutcome outcome_of(int status, const std::string& log) {
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  BatchOutcome o;
  if (code == 0) {
    o.kind = BatchOutcome::kComplete;
  } else if (code == 128 + SIGTERM || code == 128 + SIGINT) {
    o.kind = BatchOutcome::kInterrupted;
  } else {
    o.kind = BatchOutcome::kFailed;
    o.error = WIFSIGNALED(status) ? "killed by signal " + std::to_string(WTERMSIG(status)) : error_from_log(log);
  }
  return o;
}

}  // namespace

BatchProcess::BatchProcess(const BatchTask& task)
    : pid_(spawn_logged(task.args, task.log_path)), log_path_(task.log_path) {}

std::optional<BatchOutcome> BatchProcess::poll() {
  int status = 0;
  const pid_t done = waitpid(pid_, &status, WNOHANG);
  if (done == pid_) return outcome_of(status, log_path_);
  if (done < 0 && errno != EINTR)
    return BatchOutcome{BatchOutcome::kFailed, std::string("cannot wait for the run: ") + std::strerror(errno)};
  return std::nullopt;
}

void BatchProcess::stop() {
  if (stopped_) return;
  stopped_ = true;
  ::kill(pid_, SIGTERM);
}

BatchOutcome execute_batch_task(const BatchTask& task, const std::function<bool()>& should_stop) {
  BatchProcess process(task);
  bool stopping = false;
  for (;;) {
    if (!stopping && (stop_requested() || (should_stop && should_stop()))) {
      stopping = true;
      process.stop();
    }
    if (std::optional<BatchOutcome> outcome = process.poll()) return *outcome;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

void log_batch_report(const BatchReport& report, std::ostream& log) {
  log << "batch: " << report.complete << " complete, " << report.skipped << " skipped, " << report.failed << " failed, "
      << report.interrupted << " interrupted\n";
  for (const auto& [name, error] : report.failures) log << "  failed: " << name << ": " << error << "\n";
}

std::string record_batch_outcome(BatchReport& report, const std::string& run_name, const BatchOutcome& outcome) {
  switch (outcome.kind) {
    case BatchOutcome::kComplete: ++report.complete; return "complete";
    case BatchOutcome::kInterrupted: ++report.interrupted; return "interrupted (resume with --resume)";
    case BatchOutcome::kFailed: break;
  }
  ++report.failed;
  report.failures.emplace_back(run_name, outcome.error);
  return "FAILED: " + outcome.error;
}

BatchReport run_batch(const Sweep& sweep, const BatchOptions& options, std::ostream& log) {
  if (options.jobs < 1) throw ConfigError("--jobs", "must be at least 1");
  const io::FileLock lock = lock_batch_output(sweep, options.shard_index, options.shard_count);
  BatchReport report;
  const std::vector<BatchTask> tasks = plan_batch(sweep, options, report);
  for (const std::string& note : report.notes) log << "batch: " << note << "\n";
  std::deque<const BatchTask*> queue;
  for (const BatchTask& t : tasks) queue.push_back(&t);

  const std::size_t total = queue.size();
  log << "batch " << sweep.path << ": " << sweep.runs.size() << " runs in the sweep, " << total << " to run in shard "
      << options.shard_index << "/" << options.shard_count << " (" << report.skipped << " complete, skipped), "
      << options.jobs << " at a time -> " << sweep.output_dir << "\n"
      << std::flush;
  const auto start = std::chrono::steady_clock::now();
  std::list<std::pair<BatchProcess, const BatchTask*>> running;
  std::size_t done = 0;
  bool stopping = false;
  while (!queue.empty() || !running.empty()) {
    if (stop_requested() && !stopping) {
      stopping = true;
      log << "stop requested: letting the " << running.size() << " running runs checkpoint\n" << std::flush;
      for (auto& [process, task] : running) process.stop();
    }
    while (!stopping && !queue.empty() && static_cast<int>(running.size()) < options.jobs) {
      const BatchTask* t = queue.front();
      queue.pop_front();
      running.emplace_back(BatchProcess(*t), t);
      log << "  start " << sweep.runs[t->index].name << (t->from_checkpoint ? " (from its checkpoint)" : "") << "\n"
          << std::flush;
    }
    if (stopping && !queue.empty()) queue.clear();
    bool ended = false;
    for (auto it = running.begin(); it != running.end();) {
      const std::optional<BatchOutcome> outcome = it->first.poll();
      if (!outcome) {
        ++it;
        continue;
      }
      ended = true;
      const std::string& name = sweep.runs[it->second->index].name;
      it = running.erase(it);
      ++done;
      const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const std::string what = record_batch_outcome(report, name, *outcome);
      const double eta = done < total ? elapsed / static_cast<double>(done) * static_cast<double>(total - done) : 0.0;
      char line[160];
      std::snprintf(line, sizeof line, "  [%zu/%zu, %.0f s, eta %.0f s] ", done, total, elapsed, eta);
      log << line << name << ": " << what << "\n" << std::flush;
    }
    if (!ended) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  log_batch_report(report, log);
  return report;
}

namespace {

// How long a batch waits for another process's summary write to end.
constexpr double kSummaryLockWaitSeconds = 600.0;

// A file written under a temporary name: removed when this goes out of
// scope, unless renamed onto its final path first.
class TemporaryFile {
 public:
  explicit TemporaryFile(std::string path) : path_(std::move(path)) {}
  TemporaryFile(const TemporaryFile&) = delete;
  TemporaryFile& operator=(const TemporaryFile&) = delete;
  ~TemporaryFile() {
    if (!renamed_) std::remove(path_.c_str());
  }
  [[nodiscard]] const std::string& path() const { return path_; }
  void rename_onto(const std::string& target) {
    if (std::rename(path_.c_str(), target.c_str()) != 0)
      throw IoError(target + ": cannot rename the finished file onto it: " + std::strerror(errno));
    renamed_ = true;
  }

 private:
  std::string path_;
  bool renamed_ = false;
};

}  // namespace

void write_batch_summary(const Sweep& sweep, std::ostream& log) {
  // Shards of one sweep finish at their own times and each rewrites the
  // summary: one at a time, each reading the outputs after the previous
  // one wrote (so the last one sees every shard's runs), and each file
  // renamed into place whole, so a reader never sees half of one.
  create_output_dir(sweep);
  const fs::path dir(sweep.output_dir);
  const io::FileLock summary_lock = io::FileLock::acquire_waiting(
      (dir / "summary.lock").string(), "the summary of '" + sweep.output_dir + "'", kSummaryLockWaitSeconds);
  struct Row {
    std::string status;
    std::size_t samples = 0;
    std::map<std::string, SteadyStatistics> stats;
  };
  std::vector<Row> rows(sweep.runs.size());
  std::vector<std::string> columns;  // quantity names in first-seen order
  for (std::size_t r = 0; r < sweep.runs.size(); ++r) {
    const SweepRun& run = sweep.runs[r];
    Row& row = rows[r];
    row.status = run_status(run.config.output.file);
    if (row.status.rfind("failed", 0) == 0 || row.status == "missing" || row.status == "unreadable") continue;
    try {
      const io::Hdf5File f = io::Hdf5File::open_read(run.config.output.file);
      const double from = sweep.steady_from_strain >= 0 ? sweep.steady_from_strain : 0.5 * run.config.loading.strain;
      const RunSteadyStatistics steady = steady_run_statistics(f, from);
      row.samples = steady.samples;
      for (const auto& [name, stats] : steady.quantities) {
        if (std::find(columns.begin(), columns.end(), name) == columns.end()) columns.push_back(name);
        row.stats[name] = stats;
      }
    } catch (const Error& e) {
      row.status = std::string("unreadable: ") + e.what();
    }
  }

  std::ostringstream csv;
  csv << "run,status";
  for (const auto& k : sweep.swept_keys) csv << "," << k;
  csv << ",steady_samples";
  for (const auto& c : columns) csv << "," << c << "_mean," << c << "_stderr";
  csv << "\n";
  char num[64];
  auto fmt = [&](double v) {
    std::snprintf(num, sizeof num, "%.10g", v);
    return std::string(num);
  };
  for (std::size_t r = 0; r < rows.size(); ++r) {
    csv << csv_field(sweep.runs[r].name) << "," << csv_field(rows[r].status);
    for (const auto& [key, value] : sweep.runs[r].parameters) csv << "," << csv_field(value);
    csv << "," << rows[r].samples;
    for (const auto& c : columns) {
      const auto it = rows[r].stats.find(c);
      if (it == rows[r].stats.end())
        csv << ",,";
      else
        csv << "," << fmt(it->second.mean) << "," << fmt(it->second.stderr_mean);
    }
    csv << "\n";
  }
  io::AtomicFile csv_file((dir / "summary.csv").string());
  std::fputs(csv.str().c_str(), csv_file.get());

  // summary.h5 is written as summary.h5.tmp and renamed once closed.
  const std::string h5_path = (dir / "summary.h5").string();
  TemporaryFile h5_temporary(h5_path + ".tmp");
  io::Hdf5File h5 = io::Hdf5File::create(h5_temporary.path());
  std::string names, statuses;
  for (std::size_t r = 0; r < rows.size(); ++r) {
    names += (r ? "\n" : "") + sweep.runs[r].name;
    statuses += (r ? "\n" : "") + rows[r].status;
  }
  h5.set_attribute("/", "runs", names);
  h5.set_attribute("/", "status", statuses);
  h5.set_attribute("/", "sweep", sweep.path);
  const auto n = static_cast<std::uint64_t>(rows.size());
  for (std::size_t k = 0; k < sweep.swept_keys.size(); ++k) {
    std::vector<double> v(rows.size());
    std::string text;
    for (std::size_t r = 0; r < rows.size(); ++r) {
      const std::string& s = sweep.runs[r].parameters[k].second;
      v[r] = std::strtod(s.c_str(), nullptr);
      text += (r ? "\n" : "") + s;
    }
    const std::string path = "/parameters/" + sweep.swept_keys[k];
    h5.write_dataset(path, v, {n});
    h5.set_attribute(path, "values_text", text);
  }
  std::vector<double> samples(rows.size());
  for (std::size_t r = 0; r < rows.size(); ++r) samples[r] = static_cast<double>(rows[r].samples);
  h5.write_dataset("/steady_samples", samples, {n});
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const auto& c : columns) {
    std::vector<double> mean(rows.size(), nan), err(rows.size(), nan);
    for (std::size_t r = 0; r < rows.size(); ++r)
      if (const auto it = rows[r].stats.find(c); it != rows[r].stats.end()) {
        mean[r] = it->second.mean;
        err[r] = it->second.stderr_mean;
      }
    h5.write_dataset("/mean/" + c, mean, {n});
    h5.write_dataset("/stderr/" + c, err, {n});
  }
  h5.close();
  h5_temporary.rename_onto(h5_path);
  csv_file.commit();
  log << "summary: " << (dir / "summary.csv").string() << ", " << h5_path << " (" << rows.size() << " runs, "
      << columns.size() << " quantities)\n";
}

}  // namespace granheat
