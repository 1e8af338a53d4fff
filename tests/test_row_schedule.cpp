// Rows at the asked times (issue 27): an output.every_time / every_strain
// that is not a whole number of steps puts row k at the step nearest to
// k x interval, without drift, so a run has the asked number of rows; the
// mean interval is reported (root attribute row_interval_time / _strain),
// and an interval of less than one step is refused naming its key.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "cli_support.hpp"
#include "granheat/core/error.hpp"
#include "granheat/io/hdf5_file.hpp"
#include "granheat/scenario/config.hpp"

namespace granheat {
namespace {

namespace fs = std::filesystem;
using namespace cli_test;

const std::string kAmbientCooling = std::string(GRANHEAT_SOURCE_DIR) + "/configs/scenarios/ambient_cooling.toml";

fs::path scratch_dir(const std::string& name) { return fresh_scratch_dir("rows", name); }

// Runs `config` small (120 grains, a short relaxation) with `extra` --set's.
io::Hdf5File run_small(const fs::path& dir, const std::string& config, const std::vector<std::string>& extra) {
  std::vector<std::string> args = {GRANHEAT_BINARY,
                                   "run",
                                   config,
                                   "-o",
                                   (dir / "run.h5").string(),
                                   "--set",
                                   "grains.count=120",
                                   "--set",
                                   "preparation.relax_time=50",
                                   "--set",
                                   "output.snapshot_every_strain=0"};
  for (const std::string& e : extra) args.insert(args.end(), {"--set", e});
  const Result r = run(args, dir / "run.log");
  EXPECT_EQ(r.code, 0) << r.output;
  return io::Hdf5File::open_read((dir / "run.h5").string());
}

// Row k (from 1) of `values` lies within half a step of k x interval, and
// there are `rows` of them.
void expect_rows_at(const std::vector<double>& values, double interval, double per_step, std::size_t rows) {
  ASSERT_EQ(values.size(), rows);
  for (std::size_t k = 0; k < values.size(); ++k) {
    const double asked = static_cast<double>(k + 1) * interval;
    EXPECT_LE(std::abs(values[k] - asked), 0.5 * per_step * (1 + 1e-9)) << "row " << k + 1;
  }
}

TEST(RowSchedule, AmbientCoolingHasARowAtEveryAskedTime) {
  // every_time = 1 is not a whole number of steps of this time step: 100
  // rows over a duration of 100, not one every whole number of steps.
  const fs::path dir = scratch_dir("ambient");
  const io::Hdf5File f = run_small(dir, kAmbientCooling, {"output.snapshot_every_time=0"});
  const double dt = f.read_attribute_double("/", "time_step");
  ASSERT_GT(std::abs(1.0 / dt - std::round(1.0 / dt)), 0.01) << "the interval is a whole number of steps";
  expect_rows_at(f.read_double("/timeseries/time"), 1.0, dt, 100);
  EXPECT_NEAR(f.read_attribute_double("/", "row_interval_time"), 1.0, 0.5 * dt / 100);
  EXPECT_EQ(f.read_attribute_int("/", "rows"), 100);
  // The mean is the run's length (a whole number of steps) over the rows.
  const std::string log = read_text(dir / "run.log");
  EXPECT_NE(log.find("rows every 1.0"), std::string::npos) << log;
  EXPECT_NE(log.find(" time on average (100 rows in "), std::string::npos) << log;
}

TEST(RowSchedule, ShearRowsAtTheAskedStrains) {
  const fs::path dir = scratch_dir("shear");
  const io::Hdf5File f = run_small(dir, kDefaultConfig, {"loading.strain=0.2", "output.every_strain=0.02"});
  const double per_step = f.read_attribute_double("/", "time_step") * f.read_attribute_double("/", "shear_rate");
  expect_rows_at(f.read_double("/timeseries/strain"), 0.02, per_step, 10);
  EXPECT_NEAR(f.read_attribute_double("/", "row_interval_strain"), 0.02, 0.5 * per_step / 10);
}

TEST(RowSchedule, AnIntervalOfLessThanOneStepIsRefused) {
  const std::string ambient = read_text(kAmbientCooling);
  const double dt = derive_parameters(parse_config(ambient)).time_step;
  struct Case {
    std::string toml, set, key;
  };
  const std::vector<Case> cases = {
      {"", "output.every_strain=1e-6", "output.every_strain"},
      {"", "output.snapshot_every_strain=1e-6", "output.snapshot_every_strain"},
      {"", "output.checkpoint_every_strain=1e-6", "output.checkpoint_every_strain"},
      {ambient, "output.every_time=" + std::to_string(0.5 * dt), "output.every_time"},
      {ambient, "output.snapshot_every_time=" + std::to_string(0.5 * dt), "output.snapshot_every_time"},
  };
  for (const Case& c : cases) {
    try {
      (void)parse_config(c.toml, {c.set});
      ADD_FAILURE() << c.set << " was accepted";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.key, c.key) << e.what();
      EXPECT_NE(std::string(e.what()).find("less than one step"), std::string::npos) << e.what();
    }
  }
  // One step exactly is a row every step.
  char one_step[64];
  std::snprintf(one_step, sizeof one_step, "output.every_time=%.17g", dt);
  EXPECT_NO_THROW((void)parse_config(ambient, {one_step}));
}

}  // namespace
}  // namespace granheat
