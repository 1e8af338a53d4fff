#pragma once
// The progress line of a single run: the phase (compression, relaxation,
// shear or static), the percentage of it done, the wall time elapsed and the
// estimated time left, then the physics columns of the last measurement.
//
//   shear  45.0%  elapsed 1m02s  ETA 1m16s  strain 2.7  sigma_yy/target 1.0012  Z 4.31  nu 0.5843  k_yy 1.23  ...
//
// The compression stops as soon as the stress reaches its target, so its
// percentage is of the longest compression (preparation.compression_time)
// and its ETA an upper bound ("ETA <2m10s"). The heating scenarios show the
// quantity they watch instead of the conductivities: the mean temperature
// (shear heating, hot slab, ambient exchange) or the flux between the slabs.
#include <string>

#include "granheat/measure/measurement.hpp"
#include "granheat/scenario/config.hpp"

namespace granheat {

// What the line shows after the mechanics columns.
enum class WatchedHeat {
  None,             // thermal model off: k_yy (the conductance sum) only
  Conductivity,     // imposed gradient(s): k_yy and k_direct
  MeanTemperature,  // shear heating, hot slab, ambient exchange or cycle
  SlabFlux,         // heating.slab_power: the flux q_y between source and sink
};
WatchedHeat watched_heat(const Config& config);

struct ProgressPoint {
  const char* phase = "shear";
  double fraction = 0;        // of the phase done, in [0, 1]
  double start_fraction = 0;  // done before this process took over (a resumed run)
  double elapsed = 0;         // wall seconds of the whole run so far
  double phase_elapsed = 0;   // wall seconds in this phase (in this process)
  bool eta_is_bound = false;  // the phase may end early (the compression)
};

// Wall seconds left at the rate of this phase so far; negative when not
// known yet (nothing done).
double eta_seconds(const ProgressPoint& point);
// "12.3s", "4m05s", "2h03m".
std::string format_duration(double seconds);
// "shear  45.0%  elapsed 1m02s  ETA 1m16s".
std::string progress_prefix(const ProgressPoint& point);
// The physics columns of a measured step (rate: steps per second; target: the sigma_yy target).
std::string measurement_columns(const Measurement& m, bool sheared, double target, WatchedHeat heat, double rate);
// A whole line: on a terminal overwritten in place ("\r" first, no newline), else newline-terminated.
std::string progress_line(const ProgressPoint& point, const std::string& columns, bool tty);

}  // namespace granheat
