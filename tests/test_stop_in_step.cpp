// A stop (SIGTERM) takes effect within a step too: the explicit thermal
// sub-cycling polls the stop flag (issue 30: a step of 1e12 sub-steps
// ignored SIGTERM for minutes). The run ends interrupted (exit 128 + 15),
// its output readable.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "cli_support.hpp"

namespace granheat {
namespace {

namespace fs = std::filesystem;
using namespace cli_test;

// A static run whose every step sub-cycles the temperatures about 6e5 times
// (a strong ambient exchange, below the config's limit of 1e6): with 20000
// grains one step takes far longer than the test waits.
const std::vector<std::string> kHeavySubCycling = {"--set", "grains.count=20000",
                                                   "--set", "thermal.measure_tensor=false",
                                                   "--set", "thermal.ambient_coefficient=5e5",
                                                   "--set", "thermal.initial_temperature=1",
                                                   "--set", "loading.shear_rate=0",
                                                   "--set", "loading.strain=0",
                                                   "--set", "loading.duration=100",
                                                   "--set", "preparation.compression_time=0",
                                                   "--set", "preparation.relax_time=0"};

TEST(StopInStep, SigtermStopsTheThermalSubCycling) {
  const fs::path dir = fs::temp_directory_path() / ("granheat_stop_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path out = dir / "heavy.h5", log = dir / "heavy.log";
  std::vector<std::string> args = {GRANHEAT_BINARY, "check", kDefaultConfig};
  args.insert(args.end(), kHeavySubCycling.begin(), kHeavySubCycling.end());
  const Result checked = run(args, dir / "check.log");
  ASSERT_EQ(checked.code, 0) << checked.output;  // below the sub-step limit

  args[1] = "run";
  args.insert(args.end(), {"-o", out.string()});
  const pid_t pid = start(args, log);
  // Past the placement of the grains (slow under the sanitizers), into the first step.
  ASSERT_TRUE(wait_until([&] { return read_text(log).find("prepared after") != std::string::npos; }, 120))
      << read_text(log);
  std::this_thread::sleep_for(std::chrono::seconds(1));
  ASSERT_TRUE(still_running(pid)) << read_text(log);
  ::kill(pid, SIGTERM);
  // Generous: the stop is polled at every sub-step.
  const bool ended = wait_until([&] { return !still_running(pid); }, 10);
  if (!ended) ::kill(pid, SIGKILL);
  EXPECT_TRUE(ended) << "SIGTERM ignored for 10 s\n" << read_text(log);
  EXPECT_EQ(wait_exit_code(pid), 128 + SIGTERM) << read_text(log);
  EXPECT_EQ(status_of(out), "interrupted") << read_text(log);
  EXPECT_NE(read_text(log).find("stopped by signal 15 during the explicit thermal sub-steps"), std::string::npos)
      << read_text(log);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace granheat
