#pragma once
// granheat info OUT.h5 [--json] [--from STRAIN]: what a run's output holds,
// in one screen: its status, the key parameters, the timing, and the
// steady-state means with their autocorrelation-corrected standard errors
// (the statistics of the batch summary, steady_run_statistics). Works on a
// file that is still being written (HDF5 opened read-only without a lock;
// the writer flushes every row) or whose writer was killed.
#include <array>
#include <iosfwd>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "granheat/measure/steady_state.hpp"

namespace granheat {

struct RunInfo {
  std::string file;
  // complete | running | interrupted | failed; status_detail says why
  // (the failure's message, the writer's pid, or that it was killed).
  std::string status, status_detail;
  std::string version;
  // Key parameters (NaN / empty when the file does not say).
  double friction = 0, kappa = 0, inertial_number = 0, normal_stress = 0;
  long grains = 0;
  bool thermal = false;
  std::string integrator;                        // thermal integrator ("" without the thermal model)
  std::vector<std::array<double, 3>> gradients;  // the imposed gradients of the fields
  double strain = 0, target_strain = 0;          // last row's strain, loading.strain
  long rows = 0, snapshots = 0;
  std::optional<double> wall_seconds, microseconds_per_grain_step;  // written when the run ends
  double from_strain = 0;                                           // steady window start
  std::size_t steady_samples = 0;
  std::vector<std::pair<std::string, SteadyStatistics>> steady;  // in display order
  std::optional<double> energy_closure;                          // (dW - dQ - d(E_kin + E_el)) / dW, first to last row
};

// Reads `path`; from_strain < 0: half of loading.strain (as the batch
// summary). IoError naming the file if it is missing, not HDF5, truncated
// or not a granheat output.
RunInfo read_run_info(const std::string& path, double from_strain = -1.0);

void print_run_info(const RunInfo& info, std::ostream& out);
void print_run_info_json(const RunInfo& info, std::ostream& out);

}  // namespace granheat
