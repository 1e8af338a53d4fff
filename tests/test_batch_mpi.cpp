// The MPI batch (GRANHEAT_MPI): the granheat binary under
// `mpirun -np 3 granheat batch` runs every run of a tiny sweep, reports a run
// that fails at run time without stopping the others, and writes the same
// summary as the serial batch; --resume, refusing to overwrite and --jobs
// behave as documented. Skipped when granheat was built without MPI or the
// launcher is missing.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "granheat/app/batch.hpp"
#include "granheat/scenario/sweep.hpp"

namespace granheat {
namespace {

namespace fs = std::filesystem;

#ifdef GRANHEAT_MPIEXEC
const std::string kMpiexec = GRANHEAT_MPIEXEC;
#else
const std::string kMpiexec;
#endif

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> lines_of(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::string> out;
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

// Runs `granheat batch SWEEP ARGS` under the launcher with 3 ranks; returns
// the exit code, the combined output in `log`.
int mpirun_batch(const fs::path& sweep, const std::string& args, const fs::path& log_file, std::string& log) {
  const std::string cmd = "'" + kMpiexec + "' --allow-run-as-root --oversubscribe -np 3 '" + GRANHEAT_BINARY +
                          "' batch '" + sweep.string() + "' " + args + " > '" + log_file.string() + "' 2>&1";
  const int status = std::system(cmd.c_str());
  log = read_text(log_file);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

TEST(BatchMpi, SpreadsRunsOverRanksAndMatchesTheSerialBatch) {
  if (kMpiexec.empty()) GTEST_SKIP() << "granheat was built without MPI (GRANHEAT_MPI)";
  if (!fs::exists(kMpiexec)) GTEST_SKIP() << "MPI launcher " << kMpiexec << " not found";

  const fs::path dir = fs::temp_directory_path() / ("granheat_batch_mpi_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  // Five tiny runs; with a fixed single thermal substep, heat capacity 1e-6
  // passes validation but exceeds the explicit stability bound at run time.
  auto sweep_text = [](const std::string& out) {
    return std::string("base = \"") + GRANHEAT_SOURCE_DIR + "/configs/default.toml\"\noutput_dir = \"" + out + "\"\n" +
           R"(steady_from_strain = 0.1
[set]
"grains.count" = 120
"loading.strain" = 0.3
"output.every_strain" = 0.02
"output.snapshot_every_strain" = 0.0
"preparation.relax_time" = 50.0
"thermal.substeps" = 1
[sweep]
"material.heat_capacity" = [1.0, 1e-6, 2.0, 4.0, 1.5]
)";
  };
  const fs::path mpi_sweep = dir / "mpi.toml", serial_sweep = dir / "serial.toml";
  std::ofstream(mpi_sweep) << sweep_text("mpi");
  std::ofstream(serial_sweep) << sweep_text("serial");

  // The reference: the serial batch of the same sweep.
  const Sweep serial = load_sweep(serial_sweep.string());
  BatchOptions options;
  options.jobs = 2;
  options.executable = GRANHEAT_BINARY;
  std::ostringstream serial_log;
  const BatchReport report = run_batch(serial, options, serial_log);
  ASSERT_EQ(report.complete, 4) << serial_log.str();
  ASSERT_EQ(report.failed, 1) << serial_log.str();
  write_batch_summary(serial, serial_log);

  std::string log;
  EXPECT_EQ(mpirun_batch(mpi_sweep, "", dir / "mpi.log", log), 1) << log;  // 1: a run failed
  EXPECT_NE(log.find("over 3 MPI ranks"), std::string::npos) << log;
  for (int rank = 0; rank < 3; ++rank)  // five runs, three ranks: every rank ran one
    EXPECT_NE(log.find(" on rank " + std::to_string(rank)), std::string::npos) << log;
  EXPECT_NE(log.find("batch: 4 complete, 0 skipped, 1 failed"), std::string::npos) << log;

  const Sweep sweep = load_sweep(mpi_sweep.string());
  ASSERT_EQ(sweep.runs.size(), 5u);
  for (std::size_t r = 0; r < sweep.runs.size(); ++r) {
    const std::string& out = sweep.runs[r].config.output.file;
    SCOPED_TRACE(out);
    EXPECT_TRUE(fs::exists(out));
    EXPECT_TRUE(fs::exists(fs::path(out).replace_extension(".log")));
    if (r == 1) {
      EXPECT_NE(run_status(out).find("stability bound"), std::string::npos) << run_status(out);
      EXPECT_NE(log.find(sweep.runs[r].name + " (rank "), std::string::npos);
    } else {
      EXPECT_EQ(run_status(out), "complete");
    }
  }
  // One row per run, the same values as the serial batch (runs are deterministic).
  const std::vector<std::string> rows = lines_of(dir / "mpi" / "summary.csv");
  const std::vector<std::string> expected = lines_of(dir / "serial" / "summary.csv");
  ASSERT_EQ(rows.size(), 1u + sweep.runs.size());
  EXPECT_EQ(rows, expected);
  EXPECT_NE(rows[2].find(",failed: explicit thermal step"), std::string::npos) << rows[2];
  EXPECT_TRUE(fs::exists(dir / "mpi" / "summary.h5"));

  // Existing outputs are not overwritten silently.
  EXPECT_EQ(mpirun_batch(mpi_sweep, "", dir / "again.log", log), 2) << log;
  EXPECT_NE(log.find("outputs exist already"), std::string::npos) << log;
  // --jobs does not combine with MPI: the error names it.
  EXPECT_EQ(mpirun_batch(mpi_sweep, "--resume --jobs 2", dir / "jobs.log", log), 2) << log;
  EXPECT_NE(log.find("--jobs"), std::string::npos) << log;
  // --resume skips the complete runs and retries the failed one.
  EXPECT_EQ(mpirun_batch(mpi_sweep, "--resume", dir / "resume.log", log), 1) << log;
  EXPECT_NE(log.find("batch: 0 complete, 4 skipped, 1 failed"), std::string::npos) << log;
  EXPECT_EQ(lines_of(dir / "mpi" / "summary.csv"), expected);

  fs::remove_all(dir);
}

}  // namespace
}  // namespace granheat
