// Output ownership between processes (issue 30): a second run, restart or
// batch on files a live process owns fails with a named error and exit
// code 2 before touching them, and the owner's output ends complete and
// readable; a killed batch's runs die with it, and --resume then continues
// them.
#include <gtest/gtest.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cli_support.hpp"
#include "granheat/app/batch.hpp"
#include "granheat/app/checkpoint.hpp"
#include "granheat/core/error.hpp"
#include "granheat/io/hdf5_file.hpp"
#include "granheat/scenario/sweep.hpp"

namespace granheat {
namespace {

namespace fs = std::filesystem;
using namespace cli_test;

fs::path scratch_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("granheat_ownership_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A run of a few seconds (120 grains, a long strain), checkpointing often.
const std::vector<std::string> kLongRun = {"--set", "grains.count=120",
                                           "--set", "loading.strain=10",
                                           "--set", "output.every_strain=0.02",
                                           "--set", "output.snapshot_every_strain=1.0",
                                           "--set", "output.checkpoint_every_strain=0.1",
                                           "--set", "preparation.relax_time=50"};

std::vector<std::string> run_args(const fs::path& out, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> a = {GRANHEAT_BINARY, "run", kDefaultConfig, "-o", out.string()};
  a.insert(a.end(), kLongRun.begin(), kLongRun.end());
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

std::string status_of(const fs::path& out) {
  try {
    return io::Hdf5File::open_read(out.string()).read_attribute_string("/", "status");
  } catch (const Error&) {
    return "unreadable";
  }
}

// The output opens, says complete, and its time series are whole: every
// series has the rows of `strain`, which grows monotonically.
void expect_complete_output(const fs::path& out) {
  SCOPED_TRACE(out.string());
  const io::Hdf5File f = io::Hdf5File::open_read(out.string());
  EXPECT_EQ(f.read_attribute_string("/", "status"), "complete");
  const std::vector<double> strain = f.read_double("/timeseries/strain");
  ASSERT_GT(strain.size(), 10u);
  for (std::size_t k = 1; k < strain.size(); ++k) EXPECT_GT(strain[k], strain[k - 1]);
  for (const std::string& name : f.list_children("/timeseries")) {
    std::vector<std::uint64_t> shape;
    (void)f.read_double("/timeseries/" + name, &shape);
    EXPECT_EQ(shape.at(0), strain.size()) << name;
  }
  EXPECT_FALSE(f.list_children("/snapshots").empty());
}

TEST(OutputOwnership, ASecondRunOrRestartOnALiveOutputFailsWithoutTouchingIt) {
  const fs::path dir = scratch_dir("run");
  const fs::path out = dir / "x.h5";
  const std::string checkpoint = checkpoint_path_for(out.string());
  const pid_t first = start(run_args(out), dir / "first.log");
  ASSERT_GT(first, 0);
  // Wait for the first's first checkpoint: it owns x.h5 and x.h5.ckpt.h5.
  ASSERT_TRUE(wait_until([&] { return fs::exists(checkpoint) && status_of(out) == "running"; }, 120))
      << read_text(dir / "first.log");
  const auto size_before = fs::file_size(out);

  struct Attempt {
    const char* what;
    std::vector<std::string> args;
  };
  const std::vector<Attempt> attempts = {
      {"the same run again", run_args(out)},
      {"a restart from the live run's checkpoint", {GRANHEAT_BINARY, "run", "--restart", checkpoint}},
      {"a restart into the live output", {GRANHEAT_BINARY, "run", "--restart", checkpoint, "-o", out.string()}},
  };
  for (const Attempt& a : attempts) {
    SCOPED_TRACE(a.what);
    const Result r = run(a.args, dir / "second.log");
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("in use by another process"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(out.string()), std::string::npos) << "the message names the output: " << r.output;
    // Nothing was truncated: the file still opens and has grown or kept its size.
    EXPECT_NE(status_of(out), "unreadable");
    EXPECT_GE(fs::file_size(out), size_before);
  }
  if (!still_running(first)) GTEST_SKIP() << "the first run ended before the second ones were tried";
  EXPECT_EQ(wait_exit_code(first), 0) << read_text(dir / "first.log");
  expect_complete_output(out);
  EXPECT_FALSE(fs::exists(checkpoint)) << "a complete run removes its checkpoint";
}

TEST(OutputOwnership, ABatchOwnsItsOutputDirAndItsRunsDieWithIt) {
  const fs::path dir = scratch_dir("batch");
  const fs::path sweep_file = dir / "sweep.toml";
  std::ofstream(sweep_file) << "base = \"" << kDefaultConfig << R"("
output_dir = "out"
[set]
"grains.count" = 120
"loading.strain" = 4.0
"output.every_strain" = 0.02
"output.snapshot_every_strain" = 1.0
"output.checkpoint_every_strain" = 0.1
"preparation.relax_time" = 50.0
[sweep]
"material.friction" = [0.1, 0.5]
)";
  const Sweep sweep = load_sweep(sweep_file.string());
  ASSERT_EQ(sweep.runs.size(), 2u);
  std::vector<fs::path> outputs;
  for (const SweepRun& r : sweep.runs) outputs.emplace_back(r.config.output.file);

  const pid_t batch = start({GRANHEAT_BINARY, "batch", sweep_file.string(), "--jobs", "2"}, dir / "batch.log");
  ASSERT_GT(batch, 0);
  // Both runs under way (each holds its output's lock and has checkpointed).
  ASSERT_TRUE(wait_until(
      [&] {
        for (const fs::path& o : outputs)
          if (!flock_held(o.string() + ".lock") || !fs::exists(checkpoint_path_for(o.string()))) return false;
        return true;
      },
      120))
      << read_text(dir / "batch.log");

  // A second batch on the same sweep is refused before it touches anything.
  const Result second = run({GRANHEAT_BINARY, "batch", sweep_file.string(), "--resume"}, dir / "second.log");
  EXPECT_EQ(second.code, 2) << second.output;
  EXPECT_NE(second.output.find("in use by another process"), std::string::npos) << second.output;
  EXPECT_NE(second.output.find((fs::path(sweep.output_dir) / "batch.lock").string()), std::string::npos)
      << second.output;
  // Planning a resume (as a batch does once it holds the directory) refuses
  // to restart runs a live process owns.
  BatchOptions resume;
  resume.resume = true;
  resume.executable = GRANHEAT_BINARY;
  BatchReport report;
  try {
    plan_batch(sweep, resume, report);
    ADD_FAILURE() << "planned a restart of runs that are still running";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("in use by another process"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(outputs[0].string()), std::string::npos) << e.what();
  }
  for (const fs::path& o : outputs) EXPECT_EQ(status_of(o), "running") << o;

  // Kill the batch without a chance to clean up: its runs get SIGTERM
  // (checkpoint, status interrupted) instead of running on as orphans.
  if (!still_running(batch)) GTEST_SKIP() << "the batch ended before it could be killed";
  ::kill(batch, SIGKILL);
  EXPECT_EQ(wait_exit_code(batch), 128 + SIGKILL);
  EXPECT_TRUE(wait_until(
      [&] {
        for (const fs::path& o : outputs)
          if (flock_held(o.string() + ".lock") || status_of(o) == "running") return false;
        return true;
      },
      60))
      << "the killed batch's runs went on as orphans";
  for (const fs::path& o : outputs) {
    EXPECT_EQ(status_of(o), "interrupted") << o;
    EXPECT_TRUE(fs::exists(checkpoint_path_for(o.string()))) << o;
  }

  // --resume continues both from their checkpoints to complete outputs.
  const Result resumed = run({GRANHEAT_BINARY, "batch", sweep_file.string(), "--resume"}, dir / "resume.log");
  EXPECT_EQ(resumed.code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("from its checkpoint"), std::string::npos) << resumed.output;
  for (const fs::path& o : outputs) expect_complete_output(o);
  EXPECT_TRUE(fs::exists(fs::path(sweep.output_dir) / "summary.csv"));
}

// Another program's writer (h5py, an older granheat) holds HDF5's own lock:
// creating the file over it is refused before anything is truncated.
TEST(OutputOwnership, CreateRefusesAFileAnotherProcessHasOpenThroughHdf5) {
  const fs::path file = scratch_dir("foreign") / "held.h5";
  {
    io::Hdf5File f = io::Hdf5File::create(file.string());
    f.set_attribute("/", "owner", std::string("the other process"));
  }
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t holder = ::fork();
  if (holder == 0) {
    try {
      io::Hdf5File f = io::Hdf5File::open_readwrite(file.string());
      (void)!::write(ready[1], "1", 1);
      ::pause();
    } catch (...) {
    }
    ::_exit(1);
  }
  ::close(ready[1]);
  char byte = 0;
  ASSERT_EQ(::read(ready[0], &byte, 1), 1) << "the holder could not open the file";
  ::close(ready[0]);
  const auto size = fs::file_size(file);
  try {
    io::Hdf5File::create(file.string());
    ADD_FAILURE() << "created over a file another process has open";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("open in another process"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
  }
  EXPECT_EQ(fs::file_size(file), size);
  ::kill(holder, SIGKILL);
  EXPECT_EQ(wait_exit_code(holder), 128 + SIGKILL);
  EXPECT_EQ(io::Hdf5File::open_read(file.string()).read_attribute_string("/", "owner"), "the other process");
}

}  // namespace
}  // namespace granheat
