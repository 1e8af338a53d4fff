// granheat batch over MPI: see granheat/app/batch_mpi.hpp. Built only with
// GRANHEAT_MPI; the only translation unit that includes mpi.h.
#define OMPI_SKIP_MPICXX 1  // the C API only: no deprecated C++ bindings
#define MPICH_SKIP_MPICXX 1
#include "granheat/app/batch_mpi.hpp"

#include <mpi.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <exception>
#include <filesystem>
#include <map>
#include <ostream>
#include <sstream>
#include <thread>
#include <tuple>

#include "granheat/app/run.hpp"
#include "granheat/core/error.hpp"

namespace granheat {

namespace {

// Messages. Rank 0 -> worker: kRun {run index, from checkpoint}, kStop (stop
// the current run; ignored when idle), kExit. Worker -> rank 0: kResult
// "index\nkind\nworker stopping\nerror" (chars).
enum Tag : int { kRun = 1, kStop = 2, kExit = 3, kResult = 4 };

constexpr auto kPoll = std::chrono::milliseconds(50);

void send_ints(int a, int b, int to, Tag tag) {
  int msg[2] = {a, b};
  MPI_Send(msg, 2, MPI_INT, to, tag, MPI_COMM_WORLD);
}

struct Result {
  std::size_t index = 0;
  BatchOutcome outcome;
  bool worker_stopping = false;  // the worker itself was asked to stop (signal)
};

void send_result(const Result& r) {
  const std::string text = std::to_string(r.index) + "\n" + std::to_string(static_cast<int>(r.outcome.kind)) + "\n" +
                           (r.worker_stopping ? "1" : "0") + "\n" + r.outcome.error;
  MPI_Send(text.data(), static_cast<int>(text.size()), MPI_CHAR, 0, kResult, MPI_COMM_WORLD);
}

Result receive_result(const MPI_Status& probed) {
  int count = 0;
  MPI_Get_count(&probed, MPI_CHAR, &count);
  std::string text(static_cast<std::size_t>(count), '\0');
  MPI_Recv(text.data(), count, MPI_CHAR, probed.MPI_SOURCE, kResult, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  std::istringstream in(text);
  Result r;
  int kind = 1, stopping = 0;
  in >> r.index >> kind >> stopping;
  in.ignore(1);
  std::getline(in, r.outcome.error, '\0');
  r.outcome.kind = static_cast<BatchOutcome::Kind>(kind);
  r.worker_stopping = stopping != 0;
  return r;
}

// Waits (without spinning a core) for a message from rank 0.
MPI_Status wait_for_rank0() {
  for (;;) {
    int flag = 0;
    MPI_Status status;
    MPI_Iprobe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &status);
    if (flag) return status;
    std::this_thread::sleep_for(kPoll);
  }
}

// Runs the error-prone `step` on every rank that passes `here`; all ranks
// agree on the outcome. The lowest rank with an error prints it. Returns the
// exit code (0: every rank succeeded).
template <class Step>
int agree(int rank, bool here, std::ostream& log, Step&& step) {
  int code = 0;
  std::string error;
  if (here) {
    try {
      step();
    } catch (const Error& e) {
      code = 2;
      error = e.what();
    } catch (const std::exception& e) {
      code = 3;
      error = std::string("unexpected error: ") + e.what();
    }
  }
  int size = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  int worst = 0, first = size;
  const int failed_rank = code != 0 ? rank : size;
  MPI_Allreduce(&code, &worst, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  MPI_Allreduce(&failed_rank, &first, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
  if (code != 0 && rank == first)
    log << "granheat: " << (rank == 0 ? "" : "rank " + std::to_string(rank) + ": ") << error << "\n" << std::flush;
  return worst;
}

// Rank 0: hands the tasks out to the idle ranks (itself included) one at a
// time and collects the outcomes.
void dispatch(const Sweep& sweep, const std::vector<BatchTask>& tasks, int size, BatchReport& report,
              std::ostream& log) {
  std::deque<const BatchTask*> queue;
  for (const BatchTask& t : tasks) queue.push_back(&t);
  std::deque<int> idle;
  for (int r = 1; r < size; ++r) idle.push_back(r);
  std::map<int, const BatchTask*> busy;  // worker rank -> its task
  std::optional<BatchProcess> local;     // rank 0's own run
  const BatchTask* local_task = nullptr;

  const std::size_t total = queue.size();
  const auto start = std::chrono::steady_clock::now();
  std::size_t done = 0;
  auto started = [&](const BatchTask& t, int rank) {
    log << "  start " << sweep.runs[t.index].name << " on rank " << rank
        << (t.from_checkpoint ? " (from its checkpoint)" : "") << "\n"
        << std::flush;
  };
  auto finished = [&](const BatchTask& t, int rank, const BatchOutcome& outcome) {
    ++done;
    const std::string& name = sweep.runs[t.index].name;
    const std::string what = record_batch_outcome(report, name, outcome);
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double eta = done < total ? elapsed / static_cast<double>(done) * static_cast<double>(total - done) : 0.0;
    char line[160];
    std::snprintf(line, sizeof line, "  [%zu/%zu, %.0f s, eta %.0f s] ", done, total, elapsed, eta);
    log << line << name << " (rank " << rank << "): " << what << "\n" << std::flush;
  };

  bool stopping = false;
  while ((!stopping && !queue.empty()) || !busy.empty() || local) {
    if (stop_requested() && !stopping) {
      stopping = true;
      log << "stop requested: letting the " << busy.size() + (local ? 1 : 0) << " running runs checkpoint\n"
          << std::flush;
      if (local) local->stop();
      for (const auto& [rank, task] : busy) send_ints(0, 0, rank, kStop);
      queue.clear();
    }
    while (!stopping && !queue.empty() && !idle.empty()) {
      const BatchTask* t = queue.front();
      queue.pop_front();
      const int rank = idle.front();
      idle.pop_front();
      send_ints(static_cast<int>(t->index), t->from_checkpoint ? 1 : 0, rank, kRun);
      busy.emplace(rank, t);
      started(*t, rank);
    }
    if (!stopping && !queue.empty() && !local) {
      local_task = queue.front();
      queue.pop_front();
      try {
        local.emplace(*local_task);
        started(*local_task, 0);
      } catch (const std::exception& e) {
        finished(*local_task, 0, {BatchOutcome::kFailed, e.what()});
      }
    }
    bool progressed = false;
    if (local) {
      if (const std::optional<BatchOutcome> outcome = local->poll()) {
        local.reset();
        finished(*local_task, 0, *outcome);
        progressed = true;
      }
    }
    int flag = 0;
    MPI_Status status;
    MPI_Iprobe(MPI_ANY_SOURCE, kResult, MPI_COMM_WORLD, &flag, &status);
    if (flag) {
      const Result r = receive_result(status);
      const auto it = busy.find(status.MPI_SOURCE);
      if (it != busy.end()) {
        finished(*it->second, status.MPI_SOURCE, r.outcome);
        busy.erase(it);
        idle.push_back(status.MPI_SOURCE);
      }
      // A signal that reached a worker stops the whole batch.
      if (r.worker_stopping && !stop_requested()) request_stop(SIGTERM);
      progressed = true;
    }
    if (!progressed) std::this_thread::sleep_for(kPoll);
  }
  for (int r = 1; r < size; ++r) send_ints(0, 0, r, kExit);
}

// Ranks > 0: run the tasks rank 0 sends until it says exit.
void work(const Sweep& sweep, const BatchOptions& options) {
  for (;;) {
    const MPI_Status probed = wait_for_rank0();
    int msg[2] = {0, 0};
    MPI_Recv(msg, 2, MPI_INT, 0, probed.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    if (probed.MPI_TAG == kExit) return;
    if (probed.MPI_TAG != kRun) continue;  // a stop for a run that had already ended
    Result r;
    r.index = static_cast<std::size_t>(msg[0]);
    try {
      const BatchTask task =
          make_batch_task(sweep, r.index, msg[1] != 0, options.executable, options.resume || options.overwrite);
      r.outcome = execute_batch_task(task, [] {
        int flag = 0;
        MPI_Iprobe(0, kStop, MPI_COMM_WORLD, &flag, MPI_STATUS_IGNORE);
        if (flag) {
          int stop[2];
          MPI_Recv(stop, 2, MPI_INT, 0, kStop, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        }
        return flag != 0;
      });
    } catch (const std::exception& e) {
      r.outcome = {BatchOutcome::kFailed, e.what()};
    }
    r.worker_stopping = stop_requested();
    send_result(r);
  }
}

}  // namespace

bool launched_by_mpi() {
  constexpr std::array<const char*, 4> kLauncherVariables = {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE",
                                                             "PMI_RANK"};
  return std::ranges::any_of(kLauncherVariables, [](const char* v) { return std::getenv(v) != nullptr; });
}

MpiBatch::MpiBatch() {
  if (!launched_by_mpi()) return;
  MPI_Init(nullptr, nullptr);
  initialized_ = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

MpiBatch::~MpiBatch() {
  if (initialized_) MPI_Finalize();
}

int MpiBatch::batch_main(const std::string& sweep_path, const std::string& shard, const BatchOptions& options_in,
                         bool summary_only, std::ostream& log) const {
  Sweep sweep;
  BatchOptions options = options_in;
  // Every rank needs the sweep: the runs' command lines come from it.
  if (const int code = agree(rank_, true, log, [&] {
        sweep = load_sweep(sweep_path);
        std::tie(options.shard_index, options.shard_count) = parse_shard(shard);
        if (options.jobs != 1)
          throw ConfigError("--jobs", "cannot be combined with an MPI batch (" + std::to_string(size_) +
                                          " ranks): each rank runs one run at a time; start more ranks "
                                          "(mpirun -np) instead");
      }))
    return code;

  if (summary_only) {
    const int code = agree(rank_, rank_ == 0, log, [&] { write_batch_summary(sweep, log); });
    return code;
  }

  install_stop_handlers();
  BatchReport report;
  std::vector<BatchTask> tasks;
  io::FileLock lock;  // rank 0: one batch at a time on the sweep's outputs, to the summary
  if (const int code = agree(rank_, rank_ == 0, log, [&] {
        lock = lock_batch_output(sweep, options.shard_index, options.shard_count);
        tasks = plan_batch(sweep, options, report);
      }))
    return code;

  try {
    if (rank_ == 0) {
      for (const std::string& note : report.notes) log << "batch: " << note << "\n";
      log << "batch " << sweep.path << ": " << sweep.runs.size() << " runs in the sweep, " << tasks.size()
          << " to run in shard " << options.shard_index << "/" << options.shard_count << " (" << report.skipped
          << " complete, skipped), over " << size_ << " MPI ranks, one run each at a time -> " << sweep.output_dir
          << "\n"
          << std::flush;
      dispatch(sweep, tasks, size_, report, log);
      log_batch_report(report, log);
    } else {
      work(sweep, options);
    }
  } catch (const std::exception& e) {
    // The other ranks would wait for this one forever: end the job.
    log << "granheat: rank " << rank_ << ": unexpected error in the MPI batch: " << e.what() << "\n" << std::flush;
    MPI_Abort(MPI_COMM_WORLD, 3);
  }

  const int code = agree(rank_, rank_ == 0, log, [&] { write_batch_summary(sweep, log); });
  if (code != 0) return code;
  if (rank_ != 0) return 0;
  if (stop_requested()) return 128 + SIGTERM;
  return report.failed > 0 ? 1 : 0;
}

}  // namespace granheat
