// Command-line errors (issue 30, defects 10 and 11), through the binary as
// a user meets them: each is one line naming the option, key or path, exit
// code 2 (README "Command line"), and nothing is written.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cli_support.hpp"

namespace granheat {
namespace {

namespace fs = std::filesystem;
using namespace cli_test;

fs::path scratch_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("granheat_cli_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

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
  const Result r = run({GRANHEAT_BINARY, "batch", sweep.string(), "--shard", "4294967296/4294967297"}, dir / "../shard.log");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--shard"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("4294967296"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("out of range"), std::string::npos) << r.output;
  EXPECT_EQ(files_under(dir), before) << "nothing may run";
}

}  // namespace
}  // namespace granheat
