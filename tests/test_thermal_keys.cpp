// The thermal section's keys together (issue 27, papercuts): thermal.enabled
// = false takes the thermal outputs the user did not set with it, and
// contradicts those set as explicitly; the tensor mode's gradients have the
// magnitude of thermal.gradient. Through parse_config and through the
// binary (`granheat check`, `granheat run`).
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "cli_support.hpp"
#include "granheat/app/simulation.hpp"
#include "granheat/core/error.hpp"
#include "granheat/scenario/config.hpp"

namespace granheat {
namespace {

namespace fs = std::filesystem;
using namespace cli_test;

const std::array<double, 3> kZero = {0, 0, 0};

fs::path scratch_dir(const std::string& name) { return fresh_scratch_dir("thermal_keys", name); }

// The ConfigError of parse_config(text, overrides); fails the test if accepted.
ConfigError rejection(const std::string& text, const std::vector<std::string>& overrides) {
  try {
    parse_config(text, overrides);
  } catch (const ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "accepted";
  return ConfigError("", "");
}

void expect_contains(const std::string& text, const std::string& part) {
  EXPECT_NE(text.find(part), std::string::npos) << "'" << part << "' not in: " << text;
}

const std::string kMeasuring = "[thermal]\nenabled = true\nmeasure_tensor = true\n";  // as configs/default.toml

// `--set thermal.enabled=false` on a file that measures: the file's thermal
// outputs go with the model.
TEST(ThermalKeys, DisablingOnTheCommandLineSwitchesTheFilesOutputsOff) {
  const Config c = parse_config(kMeasuring, {"thermal.enabled=false"});
  EXPECT_FALSE(c.thermal.enabled);
  EXPECT_FALSE(c.thermal.measure_tensor);
  const Config g = parse_config("[thermal]\nenabled = true\ngradient = [0, 1, 0]\n", {"thermal.enabled=false"});
  EXPECT_EQ(g.thermal.gradient, kZero);
  // The resolved config reads back as it is.
  const Config again = parse_config(config_to_toml(c), {});
  EXPECT_FALSE(again.thermal.measure_tensor);
}

// Set as explicitly as thermal.enabled = false (both in the file, both on
// the command line) or more (the output on the command line, the model off
// by default or in the file): refused, naming both keys and the change.
TEST(ThermalKeys, OutputsSetAsExplicitlyAsTheDisabledModelAreRefused) {
  struct Case {
    const char* what;
    std::string text;
    std::vector<std::string> overrides;
    std::string key, value;
  };
  const std::vector<Case> cases = {
      {"both in the file",
       "[thermal]\nenabled = false\nmeasure_tensor = true\n",
       {},
       "thermal.measure_tensor",
       "false"},
      {"both overridden",
       kMeasuring,
       {"thermal.enabled=false", "thermal.measure_tensor=true"},
       "thermal.measure_tensor",
       "false"},
      {"output overridden, model off in the file",
       "thermal.enabled = false\n",
       {"thermal.gradient=[0, 1, 0]"},
       "thermal.gradient",
       "[0, 0, 0]"},
      {"model off by default", "thermal.measure_tensor = true\n", {}, "thermal.measure_tensor", "false"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    const ConfigError e = rejection(c.text, c.overrides);
    EXPECT_EQ(e.key, c.key);
    expect_contains(e.what(), c.key + ": needs the thermal model, but thermal.enabled = false");
    expect_contains(e.what(), "set thermal.enabled = true, or for a run without the thermal model set " + c.key +
                                  " = " + c.value + " too");
  }
  expect_contains(rejection("thermal.gradient = [0, 1, 0]\n", {}).what(), "thermal.enabled = false (the default)");
  expect_contains(rejection(kMeasuring, {"thermal.enabled=false", "thermal.measure_tensor=true"}).what(),
                  "(override 'thermal.measure_tensor=true')");
}

// The tensor mode with a non-zero gradient: the three fields have its
// magnitude (README: g = abs(gradient), or 1).
TEST(ThermalKeys, TensorModeTakesTheMagnitudeOfTheGradient) {
  const Config c = parse_config("[thermal]\nenabled = true\nmeasure_tensor = true\ngradient = [0, 3, 4]\n", {});
  EXPECT_TRUE(c.thermal.measure_tensor);
  const std::vector<Vec3> g = Simulation::imposed_gradients(c.thermal);
  ASSERT_EQ(g.size(), 3u);
  EXPECT_EQ(g[0], Vec3(5, 0, 0));
  EXPECT_EQ(g[1], Vec3(0, 5, 0));
  EXPECT_EQ(g[2], Vec3(0, 0, 5));
  const Config unit = parse_config("[thermal]\nenabled = true\nmeasure_tensor = true\n", {});
  EXPECT_EQ(Simulation::imposed_gradients(unit.thermal)[1], Vec3(0, 1, 0));
  // What stays refused with the tensor mode: one-field physics.
  const ConfigError heating = rejection(
      "[thermal]\nenabled = true\nmeasure_tensor = true\ngradient = [0, 2, 0]\n[heating]\nshear_heating = true\n", {});
  EXPECT_EQ(heating.key, "thermal.measure_tensor");
  expect_contains(heating.what(), "cannot be combined with the [heating] scenarios");
  const ConfigError expansion = rejection(
      "[thermal]\nenabled = true\nmeasure_tensor = true\ngradient = [0, 2, 0]\n[material]\n"
      "thermal_expansion = 1e-3\n",
      {});
  EXPECT_EQ(expansion.key, "material.thermal_expansion");
}

// The binary: `granheat check` and `granheat run` of the default config
// with the thermal model switched off on the command line.
TEST(ThermalKeys, CheckAndRunTheDefaultConfigWithoutTheThermalModel) {
  const fs::path dir = scratch_dir("cli");
  const Result check = run({GRANHEAT_BINARY, "check", kDefaultConfig, "--set", "thermal.enabled=false"}, dir / "c.log");
  EXPECT_EQ(check.code, 0) << check.output;
  const Result refused = run({GRANHEAT_BINARY, "check", kDefaultConfig, "--set", "thermal.enabled=false", "--set",
                              "thermal.measure_tensor=true"},
                             dir / "r.log");
  EXPECT_EQ(refused.code, 2) << refused.output;
  expect_contains(refused.output, "thermal.measure_tensor");
  expect_contains(refused.output, "thermal.enabled = false");

  const fs::path out = dir / "off.h5";
  const Result r =
      run({GRANHEAT_BINARY, "run", kDefaultConfig, "-o", out.string(), "--quiet", "--set", "thermal.enabled=false",
           "--set", "grains.count=60", "--set", "loading.strain=0.02", "--set", "preparation.compression_time=100",
           "--set", "preparation.relax_time=10", "--set", "output.snapshot_every_strain=0"},
          dir / "run.log");
  ASSERT_EQ(r.code, 0) << r.output;
  const io::Hdf5File f = io::Hdf5File::open_read(out.string());
  const Config stored = parse_config(f.read_attribute_string("/", "config"), {});
  EXPECT_FALSE(stored.thermal.enabled);
  EXPECT_FALSE(stored.thermal.measure_tensor);
  EXPECT_FALSE(f.exists("/timeseries/k_direct"));
}

}  // namespace
}  // namespace granheat
