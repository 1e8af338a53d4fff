// Command-line errors (issue 30, defects 10 and 11), through the binary as
// a user meets them: each is one line naming the option, key or path, exit
// code 2 (README "Command line"), and nothing is written.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "cli_support.hpp"

namespace granheat {
namespace {

namespace fs = std::filesystem;
using namespace cli_test;

fs::path scratch_dir(const std::string& name) { return fresh_scratch_dir("cli", name); }

// The files under `dir`, recursively (names relative to it).
std::vector<std::string> files_under(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::recursive_directory_iterator(dir)) names.push_back(fs::relative(e.path(), dir).string());
  std::sort(names.begin(), names.end());
  return names;
}

// A sweep of one preparation-only run (strain 0) of 100 grains.
fs::path tiny_sweep(const fs::path& dir, const std::string& output_dir = "out") {
  const fs::path p = dir / "sweep.toml";
  std::ofstream(p) << "base = \"" << kDefaultConfig << "\"\noutput_dir = \"" << output_dir << R"("
[sweep]
"loading.strain" = [0.0]
"grains.count" = [100]
)";
  return p;
}

TEST(CliErrors, ShardOverflowIsAnErrorNotShardZero) {
  const fs::path dir = scratch_dir("shard");
  const fs::path sweep = tiny_sweep(dir);
  const auto before = files_under(dir);
  const Result r =
      run({GRANHEAT_BINARY, "batch", sweep.string(), "--shard", "4294967296/4294967297"}, dir / "../shard.log");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--shard"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("4294967296"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("out of range"), std::string::npos) << r.output;
  EXPECT_EQ(files_under(dir), before) << "nothing may run";
}

// Issue 30, defect 11: usage errors exited 105-114 with CLI11's text,
// `--jobs 0` said "not in range 0.000000 to 1.797e308", `-o ''` was
// ignored, `--resume --overwrite` accepted.
TEST(CliErrors, UsageErrorsAreOneLineAndExitTwo) {
  const fs::path dir = scratch_dir("usage");
  const std::string sweep = tiny_sweep(dir).string();
  const std::string g = GRANHEAT_BINARY;
  struct Case {
    std::vector<std::string> args;
    std::vector<std::string> fragments;  // each in the message
  };
  const std::vector<Case> cases = {
      {{g}, {"usage error"}},
      {{g, "frobnicate"}, {"usage error", "subcommand"}},
      {{g, "run", kDefaultConfig, "--bogus"}, {"usage error", "--bogus"}},
      {{g, "run", "--restart", "x.ckpt.h5", "--set", "grains.count=10"}, {"usage error", "--restart", "--set"}},
      {{g, "run", "--restart", "x.ckpt.h5", "--overwrite"}, {"usage error", "--overwrite"}},
      {{g, "run", kDefaultConfig, "-o"}, {"usage error", "-o"}},
      {{g, "run", kDefaultConfig, "-o", ""}, {"-o", "is empty"}},
      {{g, "check"}, {"usage error", "config"}},
      {{g, "batch"}, {"usage error", "sweep"}},
      {{g, "batch", sweep, "--jobs", "0"}, {"--jobs", "must be between 1 and 1024", "'0'"}},
      {{g, "batch", sweep, "--jobs", "-3"}, {"--jobs", "must be between 1 and 1024"}},
      {{g, "batch", sweep, "--jobs", "4294967297"}, {"--jobs", "out of range"}},
      {{g, "batch", sweep, "--jobs", "two"}, {"--jobs", "expected an integer", "'two'"}},
      {{g, "batch", sweep, "--resume", "--overwrite"}, {"usage error", "--resume", "--overwrite"}},
      {{g, "check", kDefaultConfig, "--set", "numerics.threads=1025"}, {"numerics.threads", "[0, 1024]"}},
      {{g, "run", kDefaultConfig, "-o", (dir / "t.h5").string(), "--set", "numerics.threads=100000"},
       {"numerics.threads", "[0, 1024]"}},
  };
  const auto before = files_under(dir);
  for (const Case& c : cases) {
    std::string line;
    for (const auto& a : c.args) line += " '" + a + "'";
    SCOPED_TRACE(line);
    const Result r = run(c.args, dir / "../usage.log", dir);  // (in dir: a default output would show)
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << "one line: " << r.output;
    EXPECT_EQ(r.output.rfind("granheat: ", 0), 0u) << r.output;
    for (const std::string& f : c.fragments) EXPECT_NE(r.output.find(f), std::string::npos) << f << ": " << r.output;
  }
  EXPECT_EQ(files_under(dir), before) << "a usage error writes nothing";
  // --help and --version still succeed.
  EXPECT_EQ(run({g, "--help"}, dir / "../help.log").code, 0);
  EXPECT_EQ(run({g, "run", "--help"}, dir / "../help.log").code, 0);
  const Result version = run({g, "--version"}, dir / "../help.log");
  EXPECT_EQ(version.code, 0);
  EXPECT_NE(version.output.find(GRANHEAT_VERSION), std::string::npos) << version.output;
}

// An output_dir that is a file gave rc 3 "unexpected error: filesystem error".
TEST(CliErrors, OutputDirThatIsAFileIsANamedError) {
  const fs::path dir = scratch_dir("output_dir_file");
  std::ofstream(dir / "afile") << "keep me\n";
  std::ofstream(dir / "parent") << "keep me too\n";
  for (const std::string output_dir : {"afile", "parent/out"}) {
    SCOPED_TRACE(output_dir);
    const fs::path sweep = tiny_sweep(dir, output_dir);
    for (const std::vector<std::string>& extra : {std::vector<std::string>{}, {"--summary-only"}, {"--resume"}}) {
      std::vector<std::string> args = {GRANHEAT_BINARY, "batch", sweep.string()};
      args.insert(args.end(), extra.begin(), extra.end());
      const Result r = run(args, dir / "../output_dir.log");
      EXPECT_EQ(r.code, 2) << r.output;
      EXPECT_NE(r.output.find("output_dir"), std::string::npos) << r.output;
      EXPECT_NE(r.output.find((dir / output_dir).string()), std::string::npos) << r.output;
      EXPECT_EQ(r.output.find("unexpected"), std::string::npos) << r.output;
    }
  }
  EXPECT_EQ(read_text(dir / "afile"), "keep me\n");
  EXPECT_EQ(read_text(dir / "parent"), "keep me too\n");
}

// numerics.threads above the machine's cores: accepted, with a warning.
TEST(CliErrors, ThreadsAboveTheCoreCountWarn) {
  const unsigned cores = std::thread::hardware_concurrency();
  if (cores == 0 || cores >= 1024) GTEST_SKIP() << "core count unknown or at the maximum";
  const fs::path dir = scratch_dir("threads");
  const Result r =
      run({GRANHEAT_BINARY, "check", kDefaultConfig, "--set", "numerics.threads=" + std::to_string(cores + 1)},
          dir / "check.log");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("warning: numerics.threads = " + std::to_string(cores + 1)), std::string::npos) << r.output;
  const Result fine = run({GRANHEAT_BINARY, "check", kDefaultConfig, "--set", "numerics.threads=1"}, dir / "check.log");
  EXPECT_EQ(fine.code, 0);
  EXPECT_EQ(fine.output.find("warning: numerics.threads"), std::string::npos) << fine.output;
}

}  // namespace
}  // namespace granheat
