// granheat command line: run, check.
#include <CLI/CLI.hpp>
#include <iostream>

#include "granheat/app/run.hpp"
#include "granheat/core/error.hpp"
#include "granheat/scenario/config.hpp"

int main(int argc, char** argv) {
  CLI::App app{"granheat: thermal DEM of sheared granular materials"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(GRANHEAT_VERSION));

  std::string config_path, output;
  std::vector<std::string> overrides;
  auto* run = app.add_subcommand("run", "run a simulation from a TOML config");
  run->add_option("config", config_path, "config file (TOML)")->required();
  run->add_option("-o,--output", output, "output HDF5 file (overrides output.file)");
  run->add_option("--set", overrides, "override a config key: section.key=value (TOML value)");

  auto* check = app.add_subcommand("check", "validate a config without running; print derived parameters");
  check->add_option("config", config_path, "config file (TOML)")->required();
  check->add_option("--set", overrides, "override a config key: section.key=value");

  CLI11_PARSE(app, argc, argv);
  try {
    granheat::Config config = granheat::load_config(config_path, overrides);
    if (!output.empty()) config.output.file = output;
    if (*check) {
      std::cout << granheat::config_to_toml(config) << "\n# derived\n";
      std::cout << granheat::describe(config);
      std::cout << "config OK\n";
      return 0;
    }
    granheat::run_simulation(config, std::cerr);
    return 0;
  } catch (const granheat::Error& e) {
    std::cerr << "granheat: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "granheat: unexpected error: " << e.what() << "\n";
    return 3;
  }
}
