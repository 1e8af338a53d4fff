// Checkpoint / restart: a run stopped cleanly (SIGTERM path) or killed
// (SIGKILL) and continued from its checkpoint gives the same output, bitwise
// on one thread, as an uninterrupted run; a killed run's output stays
// readable up to its last flush.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>
#include <chrono>
#include <csignal>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <streambuf>
#include <string>
#include <thread>
#include <utility>

#include "granheat/app/checkpoint.hpp"
#include "granheat/app/run.hpp"
#include "granheat/core/error.hpp"
#include "granheat/io/hdf5_file.hpp"

extern char** environ;

namespace granheat {
namespace {

namespace fs = std::filesystem;

const std::vector<std::string> kSmallRun = {"grains.count=250",
                                            "loading.strain=1.2",
                                            "output.every_strain=0.05",
                                            "output.snapshot_every_strain=0.3",
                                            "output.checkpoint_every_strain=0.4",
                                            "thermal.enabled=true",
                                            "thermal.measure_tensor=true",
                                            "preparation.compression_time=1000"};

Config small_config(const fs::path& output) {
  Config c = parse_config("", kSmallRun);
  c.output.file = output.string();
  return c;
}

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("granheat_restart_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path p = dir / name;
  fs::remove(p);
  fs::remove(checkpoint_path_for(p.string()));
  return p;
}

// Every dataset under `group`, compared bitwise (NaN == NaN).
void expect_same_tree(const io::Hdf5File& a, const io::Hdf5File& b, const std::string& group) {
  const auto names = a.list_children(group);
  ASSERT_EQ(names, b.list_children(group)) << group;
  for (const std::string& n : names) {
    const std::string path = group + "/" + n;
    bool is_group = false;
    try {
      (void)a.list_children(path);
      is_group = true;
    } catch (const IoError&) {
    }
    if (is_group) {
      expect_same_tree(a, b, path);
      continue;
    }
    std::vector<std::uint64_t> sa, sb;
    std::vector<double> x, y;
    try {
      x = a.read_double(path, &sa);
      y = b.read_double(path, &sb);
    } catch (const IoError&) {  // integer dataset
      const auto xi = a.read_int(path, &sa), yi = b.read_int(path, &sb);
      EXPECT_EQ(sa, sb) << path;
      EXPECT_EQ(xi, yi) << path;
      continue;
    }
    ASSERT_EQ(sa, sb) << path;
    for (std::size_t k = 0; k < x.size(); ++k) {
      if (!(std::isnan(x[k]) && std::isnan(y[k]))) {
        ASSERT_EQ(x[k], y[k]) << path << "[" << k << "]";
      }
    }
  }
}

// A log stream that requests a clean stop at its n-th progress line: the
// in-process equivalent of SIGTERM at a reproducible point.
class StopAfterLines : public std::stringbuf {
 public:
  explicit StopAfterLines(int lines) : lines_(lines) {}
  int sync() override {
    const std::string s = str();
    std::size_t count = 0;
    for (std::size_t p = s.find("strain "); p != std::string::npos; p = s.find("strain ", p + 1)) ++count;
    if (static_cast<int>(count) >= lines_) request_stop(SIGTERM);
    return 0;
  }

 private:
  int lines_;
};

TEST(Restart, CleanStopAndResumeIsBitwiseIdentical) {
  const fs::path full = scratch("full.h5"), part = scratch("part.h5");
  std::ostringstream quiet;
  const RunSummary reference = run_simulation(small_config(full), quiet);
  ASSERT_FALSE(reference.interrupted);
  EXPECT_FALSE(fs::exists(checkpoint_path_for(full.string()))) << "a complete run removes its checkpoint";

  clear_stop_request();
  StopAfterLines buffer(4);
  std::ostream log(&buffer);
  const RunSummary first = run_simulation(small_config(part), log);
  clear_stop_request();
  ASSERT_TRUE(first.interrupted);
  EXPECT_EQ(first.stop_signal, SIGTERM);
  ASSERT_TRUE(fs::exists(first.checkpoint));
  EXPECT_LT(first.rows, reference.rows);
  {
    const io::Hdf5File f = io::Hdf5File::open_read(part.string());
    EXPECT_EQ(f.read_attribute_string("/", "status"), "interrupted");
  }
  const RunSummary second = resume_simulation(first.checkpoint, "", quiet);
  EXPECT_FALSE(second.interrupted);
  EXPECT_EQ(second.rows, reference.rows);
  EXPECT_EQ(second.snapshots, reference.snapshots);
  const io::Hdf5File a = io::Hdf5File::open_read(full.string()), b = io::Hdf5File::open_read(part.string());
  EXPECT_EQ(b.read_attribute_string("/", "status"), "complete");
  expect_same_tree(a, b, "/timeseries");
  expect_same_tree(a, b, "/snapshots");
}

pid_t spawn(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, args[0].c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  return rc == 0 ? pid : -1;
}

std::vector<std::string> run_args(const fs::path& output) {
  std::vector<std::string> a = {GRANHEAT_BINARY, "run", std::string(GRANHEAT_SOURCE_DIR) + "/configs/default.toml",
                                "-o", output.string()};
  for (const auto& s : kSmallRun) a.insert(a.end(), {"--set", s});
  return a;
}

// A stop signal during the preparation (compression and relaxation, which
// write no checkpoint) ends the run at once instead of at the first shear
// step: the output says "interrupted", no checkpoint is left behind, and
// the log says that a rerun starts again.
class StopOnText : public std::stringbuf {
 public:
  explicit StopOnText(std::string text) : text_(std::move(text)) {}
  int sync() override {
    if (str().find(text_) != std::string::npos) request_stop(SIGINT);
    return 0;
  }

 private:
  std::string text_;
};

TEST(Restart, StopDuringThePreparationEndsTheRunThere) {
  const fs::path out = scratch("stopped_in_preparation.h5");
  clear_stop_request();
  StopOnText buffer("compression ");  // the first progress line of the preparation
  std::ostream log(&buffer);
  const RunSummary s = run_simulation(small_config(out), log);
  clear_stop_request();
  EXPECT_TRUE(s.interrupted);
  EXPECT_EQ(s.stop_signal, SIGINT);
  EXPECT_EQ(s.shear_steps, 0);
  EXPECT_EQ(s.rows, 0);
  EXPECT_TRUE(s.checkpoint.empty());
  EXPECT_FALSE(fs::exists(checkpoint_path_for(out.string())));
  EXPECT_EQ(buffer.str().find("prepared"), std::string::npos) << "the preparation ran to its end";
  EXPECT_NE(buffer.str().find("during the preparation"), std::string::npos) << buffer.str();
  const io::Hdf5File f = io::Hdf5File::open_read(out.string());
  EXPECT_EQ(f.read_attribute_string("/", "status"), "interrupted");
}

TEST(Restart, KilledRunIsReadableAndResumesFromItsCheckpoint) {
  const fs::path full = scratch("cli_full.h5"), killed = scratch("cli_killed.h5");
  const std::string checkpoint = checkpoint_path_for(killed.string());
  int status = 0;
  const pid_t ref = spawn(run_args(full));
  ASSERT_GT(ref, 0);
  ASSERT_EQ(waitpid(ref, &status, 0), ref);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);

  const auto started = std::chrono::steady_clock::now();
  const pid_t pid = spawn(run_args(killed));
  ASSERT_GT(pid, 0);
  // Wait for the first periodic checkpoint, then SIGKILL (no chance to clean up).
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!fs::exists(checkpoint) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ::kill(pid, SIGKILL);
  const double killed_after = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(fs::exists(checkpoint)) << "no checkpoint appeared";
  if (WIFEXITED(status)) GTEST_SKIP() << "the run finished before it could be killed";
  // The checkpoint keeps the wall clock of the run so far (the preparation included).
  const double checkpoint_wall = read_checkpoint_header(checkpoint).progress.wall_seconds;
  EXPECT_GT(checkpoint_wall, 0.0);
  EXPECT_LT(checkpoint_wall, killed_after);
  {
    // Readable up to its last flush, marked as not finished.
    const io::Hdf5File f = io::Hdf5File::open_read(killed.string());
    EXPECT_EQ(f.read_attribute_string("/", "status"), "running");
    const auto strain = f.read_double("/timeseries/strain");
    EXPECT_GT(strain.size(), 0u);
    for (std::size_t k = 1; k < strain.size(); ++k) EXPECT_GT(strain[k], strain[k - 1]);
  }
  const auto resumed_at = std::chrono::steady_clock::now();
  const pid_t resumed = spawn({GRANHEAT_BINARY, "run", "--restart", checkpoint});
  ASSERT_GT(resumed, 0);
  ASSERT_EQ(waitpid(resumed, &status, 0), resumed);
  const double resume_took = std::chrono::duration<double>(std::chrono::steady_clock::now() - resumed_at).count();
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  const io::Hdf5File a = io::Hdf5File::open_read(full.string()), b = io::Hdf5File::open_read(killed.string());
  // wall_seconds is the whole run's: the first segment up to its checkpoint plus the resumed one.
  const double wall = b.read_attribute_double("/", "wall_seconds");
  EXPECT_GE(wall, checkpoint_wall);
  EXPECT_LE(wall, checkpoint_wall + resume_took);
  expect_same_tree(a, b, "/timeseries");
  expect_same_tree(a, b, "/snapshots");
}

TEST(Restart, BadCheckpointsAreCleanErrors) {
  const fs::path junk = scratch("junk.ckpt.h5");
  { std::ofstream(junk) << "not an HDF5 file"; }
  EXPECT_THROW(read_checkpoint_header(junk.string()), IoError);
  EXPECT_THROW(read_checkpoint_header(scratch("missing.ckpt.h5").string()), IoError);
  // An output file is not a checkpoint.
  const fs::path out = scratch("not_a_checkpoint.h5");
  {
    io::Hdf5File f = io::Hdf5File::create(out.string());
    f.set_attribute("/", "config", std::string("[grains]\ncount = 100\n"));
  }
  EXPECT_THROW(read_checkpoint_header(out.string()), IoError);
}

}  // namespace
}  // namespace granheat
