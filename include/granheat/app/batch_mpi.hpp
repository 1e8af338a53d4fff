#pragma once
// granheat batch over MPI (CMake option GRANHEAT_MPI; src/app/batch_mpi.cpp,
// the only file that includes mpi.h):
//
//   mpirun -np R granheat batch SWEEP.toml [--shard i/n] [--resume] [--overwrite] [--summary-only]
//
// Every rank loads the sweep. Rank 0 plans it as the serial batch does
// (plan_batch: the shard's runs, --resume skips and continues, --overwrite),
// then hands the runs out one at a time, in sweep order, to whichever rank is
// idle, itself included (rank 0 dispatches between polls of its own run), so
// long and short runs balance: R runs go at a time. Each rank runs one run at
// a time as its own process (execute_batch_task / BatchProcess), with the
// cores mpirun gave the rank. A run that fails, or a rank that cannot start
// one, is reported to rank 0 with its error and the rank takes the next run.
// Rank 0 logs, and writes summary.csv / summary.h5 (write_batch_summary) once
// every run has ended. SIGINT / SIGTERM on any rank stops the batch: no new
// runs, the running ones checkpoint and end interrupted (--resume continues
// them). --jobs > 1 is rejected (start more ranks instead).
//
// Without an MPI launcher (no OMPI_COMM_WORLD_SIZE / PMIX_RANK / PMI_SIZE in
// the environment) MPI is not initialised; with one rank the serial batch
// runs (run_batch), unchanged.
#include <iosfwd>
#include <string>

#include "granheat/app/batch.hpp"

namespace granheat {

// True when an MPI launcher (mpirun, mpiexec, srun) started this process.
bool launched_by_mpi();

class MpiBatch {
 public:
  MpiBatch();   // MPI_Init when launched_by_mpi(), else a world of one
  ~MpiBatch();  // MPI_Finalize
  MpiBatch(const MpiBatch&) = delete;
  MpiBatch& operator=(const MpiBatch&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool parallel() const { return size_ > 1; }

  // The whole `granheat batch` command on every rank (load the sweep, run,
  // summarise); errors are printed once, by the lowest rank that has one.
  // Returns the exit code: 0, 1 (failed runs), 2 (bad input, I/O), 3
  // (unexpected error), 128 + SIGTERM (stopped); the workers return 0 after
  // a successful start.
  int batch_main(const std::string& sweep_path, const std::string& shard, const BatchOptions& options,
                 bool summary_only, std::ostream& log) const;

 private:
  int rank_ = 0, size_ = 1;
  bool initialized_ = false;
};

}  // namespace granheat
