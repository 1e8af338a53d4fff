// Integrity of outputs and checkpoints (issue 30): a restart or a batch
// --resume checks what it continues instead of trusting it. A checkpoint
// carries checksums and its config's hash, and every restored number is
// finite; an output carries its config's hash and the counts of its rows
// and snapshots. A damaged checkpoint, another run's output, a damaged or
// edited output are named errors (restart) or run again (resume).
#include <gtest/gtest.h>
#include <sys/mount.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <streambuf>
#include <string>
#include <vector>

#include "cli_support.hpp"
#include "granheat/app/batch.hpp"
#include "granheat/app/checkpoint.hpp"
#include "granheat/app/run.hpp"
#include "granheat/core/error.hpp"
#include "granheat/io/hdf5_file.hpp"
#include "granheat/io/output_writer.hpp"
#include "granheat/scenario/config_hash.hpp"
#include "granheat/scenario/sweep.hpp"

namespace granheat {
namespace {

namespace fs = std::filesystem;
using namespace cli_test;

fs::path scratch_dir(const std::string& name) { return fresh_scratch_dir("integrity", name); }

// A short run that checkpoints and writes snapshots.
const std::vector<std::string> kShortRun = {"grains.count=120",
                                            "loading.strain=0.3",
                                            "output.every_strain=0.02",
                                            "output.snapshot_every_strain=0.05",
                                            "output.checkpoint_every_strain=0.1",
                                            "preparation.relax_time=50"};

Config short_config(const fs::path& output, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> overrides = kShortRun;
  overrides.insert(overrides.end(), extra.begin(), extra.end());
  Config c = parse_config("", overrides);
  c.output.file = output.string();
  return c;
}

// A log stream that requests a clean stop at its n-th progress line.
class StopAfterProgressLines : public std::stringbuf {
 public:
  explicit StopAfterProgressLines(int lines) : lines_(lines) {}
  int sync() override {
    const std::string s = str();
    int count = 0;
    for (std::size_t p = s.find("steps/s"); p != std::string::npos; p = s.find("steps/s", p + 1)) ++count;
    if (count >= lines_) request_stop(SIGTERM);
    return 0;
  }

 private:
  int lines_;
};

// Runs `config` and stops it cleanly part way: its output and checkpoint stay.
RunSummary interrupted_run(const Config& config) {
  clear_stop_request();
  StopAfterProgressLines buffer(3);
  std::ostream log(&buffer);
  RunSummary s = run_simulation(config, log);
  clear_stop_request();
  return s;
}

// An interrupted run's output and checkpoint, copied to `name`.h5 and its
// checkpoint in `dir` (made once per test process, copied per test).
struct Interrupted {
  fs::path output, checkpoint;
};
Interrupted interrupted_copy(const fs::path& dir, const std::string& name) {
  static const Interrupted original = [] {
    const fs::path d = scratch_dir("original");
    const fs::path out = d / "run.h5";
    const RunSummary s = interrupted_run(short_config(out));
    EXPECT_TRUE(s.interrupted);
    return Interrupted{out, checkpoint_path_for(out.string())};
  }();
  const Interrupted copy{dir / (name + ".h5"), checkpoint_path_for((dir / (name + ".h5")).string())};
  fs::copy_file(original.output, copy.output, fs::copy_options::overwrite_existing);
  fs::copy_file(original.checkpoint, copy.checkpoint, fs::copy_options::overwrite_existing);
  return copy;
}

std::string status_of(const fs::path& out) {
  try {
    return io::Hdf5File::open_read(out.string()).read_attribute_string("/", "status");
  } catch (const Error&) {
    return "unreadable";
  }
}

// The message of the IoError `body` throws ("" if it throws none).
template <class F>
std::string io_error_of(F&& body) {
  try {
    body();
  } catch (const IoError& e) {
    return e.what();
  }
  return "";
}

// ------------------------------------------------------------ config hash

TEST(ConfigHash, IgnoresTheOutputPathAndNamesTheDifferingKeys) {
  const Config a = short_config("a.h5"), b = short_config("elsewhere/b.h5");
  EXPECT_EQ(config_hash(a), config_hash(b));
  const Config c = short_config("a.h5", {"material.friction=0.3", "grains.count=100"});
  EXPECT_NE(config_hash(a), config_hash(c));
  const std::vector<std::string> d = config_differences(config_to_toml(a), config_to_toml(c));
  ASSERT_EQ(d.size(), 2u) << join_differences(d);
  EXPECT_NE(join_differences(d).find("grains.count: 120 -> 100"), std::string::npos) << join_differences(d);
  EXPECT_NE(join_differences(d).find("material.friction"), std::string::npos) << join_differences(d);
  EXPECT_TRUE(config_differences(config_to_toml(a), config_to_toml(b)).empty());
  EXPECT_EQ(config_differences(config_to_toml(a), config_to_toml(c), 1).back(), "... and 1 more");
}

// ------------------------------------------------------------- checkpoints

// Bytes changed at seeded random places inside a dataset's raw data: the
// restart is an IoError naming the dataset, before the output is touched.
TEST(CheckpointIntegrity, FlippedBytesAreANamedErrorNeverARun) {
  const fs::path dir = scratch_dir("flipped");
  std::mt19937_64 rng(20261220);
  for (const char* dataset : {"/state/particles/position", "/state/contacts/tangential_displacement"}) {
    for (int trial = 0; trial < 3; ++trial) {
      SCOPED_TRACE(std::string(dataset) + " trial " + std::to_string(trial));
      const Interrupted run = interrupted_copy(dir, "flip");
      const std::vector<io::RawExtent> extents = io::Hdf5File::open_read(run.checkpoint.string()).raw_extents(dataset);
      ASSERT_FALSE(extents.empty());
      std::uint64_t bytes = 0;
      for (const io::RawExtent& e : extents) bytes += e.size;
      std::uint64_t at = std::uniform_int_distribution<std::uint64_t>(0, bytes - 8)(rng);
      std::uint64_t offset = 0;
      for (const io::RawExtent& e : extents) {
        if (at < e.size) {
          offset = e.offset + at;
          break;
        }
        at -= e.size;
      }
      {
        std::fstream f(run.checkpoint, std::ios::in | std::ios::out | std::ios::binary);
        f.seekp(static_cast<std::streamoff>(offset));
        const char eight[8] = {'\xff', '\xf8', 0, 0, 0, 0, 0, '\x7f'};  // a NaN's pattern
        f.write(eight, sizeof eight);
      }
      const auto before = fs::last_write_time(run.output);
      std::ostringstream log;
      const std::string error =
          io_error_of([&] { (void)resume_simulation(run.checkpoint.string(), run.output.string(), log); });
      EXPECT_NE(error.find(dataset), std::string::npos) << error;
      EXPECT_NE(error.find("corrupt"), std::string::npos) << error;
      EXPECT_EQ(status_of(run.output), "interrupted");
      EXPECT_EQ(fs::last_write_time(run.output), before);
    }
  }
  // From the command line: exit code 2 and the dataset's name.
  const Interrupted cli = interrupted_copy(dir, "flip_cli");
  const std::vector<io::RawExtent> extents =
      io::Hdf5File::open_read(cli.checkpoint.string()).raw_extents("/state/particles/velocity");
  ASSERT_FALSE(extents.empty());
  {
    std::fstream f(cli.checkpoint, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(extents[0].offset + 16));
    f.put('\x5a');
  }
  const Result r = run({GRANHEAT_BINARY, "run", "--restart", cli.checkpoint.string(), "-o", cli.output.string()},
                       dir / "flip_cli.log");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("/state/particles/velocity"), std::string::npos) << r.output;
}

// A checkpoint rewritten with a NaN (valid checksums) in a restored array:
// an IoError naming the dataset, not a run that blows up later.
TEST(CheckpointIntegrity, ANonFiniteRestoredValueNamesItsDataset) {
  const fs::path dir = scratch_dir("nan");
  for (const char* dataset : {"/state/particles/position", "/state/contacts/tangential_displacement"}) {
    SCOPED_TRACE(dataset);
    const Interrupted run = interrupted_copy(dir, "nan");
    {
      io::Hdf5File f = io::Hdf5File::open_readwrite(run.checkpoint.string());
      std::vector<std::uint64_t> shape;
      std::vector<double> v = f.read_double(dataset, &shape);
      ASSERT_GT(v.size(), 4u);
      v[4] = std::numeric_limits<double>::quiet_NaN();
      f.write_dataset(dataset, v, shape, io::Checksum::fletcher32);
    }
    std::ostringstream log;
    const std::string error =
        io_error_of([&] { (void)resume_simulation(run.checkpoint.string(), run.output.string(), log); });
    EXPECT_NE(error.find(dataset), std::string::npos) << error;
    EXPECT_NE(error.find("non-finite"), std::string::npos) << error;
    EXPECT_EQ(status_of(run.output), "interrupted");
  }
}

TEST(CheckpointIntegrity, AnOlderFormatOrAnEditedConfigIsAClearError) {
  const fs::path dir = scratch_dir("format");
  const Interrupted run = interrupted_copy(dir, "format");
  {
    io::Hdf5File f = io::Hdf5File::open_readwrite(run.checkpoint.string());
    f.set_attribute("/", "format_version", std::int64_t{1});
  }
  EXPECT_NE(io_error_of([&] { (void)read_checkpoint_header(run.checkpoint.string()); }).find("format version 1"),
            std::string::npos);
  const Interrupted edited = interrupted_copy(dir, "edited");
  {
    io::Hdf5File f = io::Hdf5File::open_readwrite(edited.checkpoint.string());
    std::string config = f.read_attribute_string("/", "config");
    const std::size_t at = config.find("count = 120");
    ASSERT_NE(at, std::string::npos) << config;
    f.set_attribute("/", "config", config.replace(at, 11, "count = 121"));
  }
  EXPECT_NE(io_error_of([&] { (void)read_checkpoint_header(edited.checkpoint.string()); }).find("config_hash"),
            std::string::npos);
}

// The checkpoint keeps the output's absolute path: a restart from another
// working directory continues the same file.
TEST(CheckpointIntegrity, RestartFromAnotherWorkingDirectory) {
  const fs::path dir = scratch_dir("cwd");
  const fs::path a = dir / "a", b = dir / "b";
  fs::create_directories(a);
  fs::create_directories(b);
  const fs::path start = fs::current_path();
  fs::current_path(a);
  const RunSummary first = interrupted_run(short_config("relative.h5"));
  fs::current_path(b);
  std::ostringstream log;
  std::string error;
  RunSummary second;
  try {
    second = resume_simulation((a / "relative.h5.ckpt.h5").string(), "", log);
  } catch (const Error& e) {
    error = e.what();
  }
  fs::current_path(start);
  ASSERT_TRUE(first.interrupted);
  EXPECT_EQ(error, "");
  EXPECT_FALSE(second.interrupted);
  EXPECT_EQ(status_of(a / "relative.h5"), "complete");
  EXPECT_FALSE(fs::exists(b / "relative.h5"));
}

// --------------------------------------------------------------- restarts

// A checkpoint continued into another run's output (another config) is
// refused, naming the differing keys; that output is not touched.
TEST(RestartVerification, AnotherRunsOutputIsRefusedNamingTheKeys) {
  const fs::path dir = scratch_dir("splice");
  const Interrupted a = interrupted_copy(dir, "a");
  const fs::path b = dir / "b.h5";
  std::ostringstream log;
  ASSERT_FALSE(run_simulation(short_config(b, {"material.friction=0.3"}), log).interrupted);
  const auto rows = io::Hdf5File::open_read(b.string()).read_double("/timeseries/strain").size();
  const std::string error = io_error_of([&] { (void)resume_simulation(a.checkpoint.string(), b.string(), log); });
  EXPECT_NE(error.find("another run"), std::string::npos) << error;
  EXPECT_NE(error.find("material.friction: 0.4 -> 0.3"), std::string::npos) << error;
  EXPECT_EQ(status_of(b), "complete");
  EXPECT_EQ(io::Hdf5File::open_read(b.string()).read_double("/timeseries/strain").size(), rows);
}

// An output that lost rows or snapshots written before the checkpoint
// cannot be continued from it.
TEST(RestartVerification, AnOutputMissingCheckpointedRowsIsRefused) {
  const fs::path dir = scratch_dir("short_output");
  const Interrupted cut = interrupted_copy(dir, "cut");
  {
    io::Hdf5File f = io::Hdf5File::open_readwrite(cut.output.string());
    f.truncate_rows("/timeseries/sigma", 1);
  }
  std::ostringstream log;
  std::string error = io_error_of([&] { (void)resume_simulation(cut.checkpoint.string(), cut.output.string(), log); });
  EXPECT_NE(error.find("/timeseries/sigma has 1 rows"), std::string::npos) << error;
  const Interrupted lost = interrupted_copy(dir, "lost");
  {
    io::Hdf5File f = io::Hdf5File::open_readwrite(lost.output.string());
    f.remove("/snapshots/000000");
  }
  error = io_error_of([&] { (void)resume_simulation(lost.checkpoint.string(), lost.output.string(), log); });
  EXPECT_NE(error.find("/snapshots/000000 is missing"), std::string::npos) << error;
}

// ------------------------------------------------------------ batch resume

std::string sweep_text(const std::string& set_extra = "") {
  std::string text = "base = \"" + kDefaultConfig + "\"\noutput_dir = \"out\"\n[set]\n";
  for (const std::string& o : kShortRun) {
    const std::size_t eq = o.find('=');
    text += "\"" + o.substr(0, eq) + "\" = " + o.substr(eq + 1) + "\n";
  }
  return text + set_extra + "[sweep]\n\"material.friction\" = [0.4]\n";
}

BatchReport batch(const fs::path& sweep_file, bool resume, bool overwrite, std::string& log_text) {
  const Sweep sweep = load_sweep(sweep_file.string());
  BatchOptions options;
  options.resume = resume;
  options.overwrite = overwrite;
  options.executable = GRANHEAT_BINARY;
  std::ostringstream log;
  const BatchReport report = run_batch(sweep, options, log);
  log_text = log.str();
  return report;
}

// A complete output whose rows or snapshots are damaged is run again.
TEST(BatchResume, ADamagedCompleteOutputRunsAgain) {
  const fs::path dir = scratch_dir("damaged");
  const fs::path sweep_file = dir / "sweep.toml";
  std::ofstream(sweep_file) << sweep_text();
  std::string log;
  ASSERT_EQ(batch(sweep_file, false, false, log).complete, 1) << log;
  const std::string out = load_sweep(sweep_file.string()).runs.at(0).config.output.file;
  EXPECT_EQ(batch(sweep_file, true, false, log).skipped, 1) << log;  // intact: skipped
  {
    io::Hdf5File f = io::Hdf5File::open_readwrite(out);
    f.remove("/snapshots/000001");
  }
  const BatchReport again = batch(sweep_file, true, false, log);
  EXPECT_EQ(again.skipped, 0) << log;
  EXPECT_EQ(again.complete, 1) << log;
  EXPECT_NE(log.find("says complete, but snapshot /snapshots/000001 is missing"), std::string::npos) << log;
  const io::Hdf5File f = io::Hdf5File::open_read(out);
  EXPECT_EQ(f.read_attribute_string("/", "status"), "complete");
  EXPECT_TRUE(f.exists("/snapshots/000001"));
}

// A snapshot that lost one of its datasets is damage too, not a complete run.
TEST(BatchResume, ASnapshotMissingADatasetRunsAgain) {
  const fs::path dir = scratch_dir("lost_dataset");
  const fs::path sweep_file = dir / "sweep.toml";
  std::ofstream(sweep_file) << sweep_text();
  std::string log;
  ASSERT_EQ(batch(sweep_file, false, false, log).complete, 1) << log;
  const std::string out = load_sweep(sweep_file.string()).runs.at(0).config.output.file;
  {
    io::Hdf5File f = io::Hdf5File::open_readwrite(out);
    f.remove("/snapshots/000001/positions");
  }
  const BatchReport again = batch(sweep_file, true, false, log);
  EXPECT_EQ(again.skipped, 0) << log;
  EXPECT_EQ(again.complete, 1) << log;
  EXPECT_NE(log.find("has no dataset 'positions'"), std::string::npos) << log;
  EXPECT_TRUE(io::Hdf5File::open_read(out).exists("/snapshots/000001/positions"));
}

// After the sweep's [set] is edited, its old outputs are not the planned
// runs: --resume runs them again and says which keys differ.
TEST(BatchResume, AnEditedSweepRunsAgainNamingTheKeys) {
  const fs::path dir = scratch_dir("edited");
  const fs::path sweep_file = dir / "sweep.toml";
  std::ofstream(sweep_file) << sweep_text();
  std::string log;
  ASSERT_EQ(batch(sweep_file, false, false, log).complete, 1) << log;
  std::ofstream(sweep_file) << sweep_text("\"material.restitution\" = 0.6\n");
  const BatchReport again = batch(sweep_file, true, false, log);
  EXPECT_EQ(again.skipped, 0) << log;
  EXPECT_EQ(again.complete, 1) << log;
  EXPECT_NE(log.find("material.restitution"), std::string::npos) << log;
  const std::string out = load_sweep(sweep_file.string()).runs.at(0).config.output.file;
  EXPECT_EQ(io::Hdf5File::open_read(out).read_attribute_string("/", "config_hash"),
            config_hash(load_sweep(sweep_file.string()).runs.at(0).config));
}

// A checkpoint of another config (the sweep edited since) is not restored
// into the planned run; --overwrite leaves no stale checkpoint behind.
TEST(BatchResume, ACheckpointOfAnotherConfigIsNotRestored) {
  const fs::path dir = scratch_dir("stale_checkpoint");
  const fs::path sweep_file = dir / "sweep.toml";
  std::ofstream(sweep_file) << sweep_text();
  const Sweep sweep = load_sweep(sweep_file.string());
  const std::string out = sweep.runs.at(0).config.output.file;
  fs::create_directories(fs::path(out).parent_path());
  Config other = sweep.runs.at(0).config;
  other.grains.count = 150;
  ASSERT_TRUE(interrupted_run(other).interrupted);
  ASSERT_TRUE(fs::exists(checkpoint_path_for(out)));
  std::string log;
  const BatchReport resumed = batch(sweep_file, true, false, log);
  EXPECT_EQ(resumed.complete, 1) << log;
  EXPECT_NE(log.find("grains.count: 150 -> 120"), std::string::npos) << log;
  EXPECT_EQ(io::Hdf5File::open_read(out).read_double("/snapshots/000000/diameters").size(), 120u);
  EXPECT_FALSE(fs::exists(checkpoint_path_for(out)));

  fs::remove(out);
  ASSERT_TRUE(interrupted_run(other).interrupted);
  ASSERT_EQ(batch(sweep_file, false, true, log).complete, 1) << log;
  EXPECT_FALSE(fs::exists(checkpoint_path_for(out))) << log;
  EXPECT_EQ(io::Hdf5File::open_read(out).read_double("/snapshots/000000/diameters").size(), 120u);
}

// ---------------------------------------------------------------- full disk

// A run that writes fast: rows and snapshots every few steps.
std::vector<std::string> filling_run(const fs::path& out) {
  return {GRANHEAT_BINARY,
          "run",
          kDefaultConfig,
          "-o",
          out.string(),
          "--set",
          "grains.count=120",
          "--set",
          "loading.strain=3",
          "--set",
          "output.every_strain=0.002",
          "--set",
          "output.snapshot_every_strain=0.004",
          "--set",
          "output.checkpoint_every_strain=0.1",
          "--set",
          "preparation.relax_time=50"};
}

// On a full disk (a 2 MB tmpfs) the run stops with exit code 2 and the
// system's reason; the output opens, whole up to its last flush, with status
// "failed: ..."; the last checkpoint (if one was written) still opens and
// restores, and no partial one is left.
TEST(DiskFull, TheRunFailsCleanlyAndItsFilesStayReadable) {
  const fs::path dir = scratch_dir("disk_full");
  const fs::path mnt = dir / "mnt";
  fs::create_directories(mnt);
  if (::mount("tmpfs", mnt.c_str(), "tmpfs", 0, "size=2m") != 0)
    GTEST_SKIP() << "cannot mount a 2 MB tmpfs on " << mnt << " (" << std::strerror(errno)
                 << "): this test needs root (CAP_SYS_ADMIN)";
  struct Unmount {
    fs::path at;
    ~Unmount() { ::umount2(at.c_str(), MNT_DETACH); }
  } unmount{mnt};
  const fs::path out = mnt / "out.h5";
  const Result r = run(filling_run(out), dir / "run.log");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("No space left on device"), std::string::npos) << r.output;
  const io::Hdf5File f = io::Hdf5File::open_read(out.string());
  EXPECT_EQ(f.read_attribute_string("/", "status").rfind("failed: ", 0), 0u) << f.read_attribute_string("/", "status");
  const auto strain = f.read_double("/timeseries/strain");
  ASSERT_GE(strain.size(), 1u);
  for (std::size_t k = 1; k < strain.size(); ++k) EXPECT_GT(strain[k], strain[k - 1]);
  const long snapshots = static_cast<long>(f.list_children("/snapshots").size());
  EXPECT_EQ(output_damage(f, static_cast<long>(strain.size()), snapshots, false), "");
  const std::string checkpoint = checkpoint_path_for(out.string());
  EXPECT_FALSE(fs::exists(checkpoint + ".tmp"));
  if (fs::exists(checkpoint)) {
    const CheckpointHeader h = read_checkpoint_header(checkpoint);
    EXPECT_NO_THROW((void)load_checkpoint_simulation(checkpoint, h.config));
  }
}

// The same write failure without a mount: a file-size limit (EFBIG) on the
// run's process. Whatever the file's last state, the run ends with exit
// code 2 and a message naming the file, never a crash in HDF5's close.
TEST(DiskFull, AWriteFailureIsExitCode2NotACrash) {
  const fs::path dir = scratch_dir("file_size_limit");
  const fs::path out = dir / "out.h5";
  const Result r = run(filling_run(out), dir / "run.log", {}, [] {
    std::signal(SIGXFSZ, SIG_IGN);  // the write fails with EFBIG instead
    const rlimit limit{1u << 20, 1u << 20};
    ::setrlimit(RLIMIT_FSIZE, &limit);
  });
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find(out.string()), std::string::npos) << r.output;
}

}  // namespace
}  // namespace granheat
