#pragma once
// Parameter sweeps (granheat batch). A sweep file:
//
//   base = "../configs/default.toml"   # config every run starts from (relative to this file)
//   output_dir = "out/mu_series"       # one output per run, plus summary.csv / summary.h5
//                                      # (relative to this file)
//   mode = "product"                   # "product": every combination; "zip": i-th values together
//   steady_from_strain = 4.0           # optional: steady window start (default half of loading.strain)
//   [set]                              # optional: overrides applied to every run
//   "thermal.measure_tensor" = true
//   [sweep]                            # dotted config keys to lists of values
//   "material.friction" = [0.0, 0.2, 0.4]
//   "loading.kappa" = [3e-4, 1e-3]
//
// Every run's config is validated when the sweep is loaded, so a bad value
// fails before anything runs, with the run and key named.
#include <string>
#include <vector>

#include "granheat/scenario/config.hpp"

namespace granheat {

struct SweepRun {
  std::string name;                                             // file stem, from the index and parameters
  std::vector<std::string> overrides;                           // "key=value" (TOML values), [set] first
  std::vector<std::pair<std::string, std::string>> parameters;  // swept key -> value text
  Config config;                                                // resolved (output.file set)
};

struct Sweep {
  std::string path;                  // the sweep file
  std::string base;                  // resolved path of the base config
  std::string output_dir;            // resolved
  std::string mode;                  // product | zip
  double steady_from_strain = -1.0;  // < 0: half of each run's loading.strain
  std::vector<std::string> swept_keys;
  std::vector<SweepRun> runs;
};

Sweep parse_sweep(const std::string& toml_text, const std::string& path);
Sweep load_sweep(const std::string& path);

}  // namespace granheat
