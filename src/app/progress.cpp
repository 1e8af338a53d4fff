// The progress line of a run (progress.hpp).
#include "granheat/app/progress.hpp"
#include "granheat/core/format.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace granheat {

namespace {}  // namespace

WatchedHeat watched_heat(const Config& config) {
  const ThermalConfig& t = config.thermal;
  const HeatingConfig& h = config.heating;
  if (!t.enabled) return WatchedHeat::None;
  if (h.slab_power > 0) return WatchedHeat::SlabFlux;
  const bool imposed_gradient = t.measure_tensor || t.gradient[0] != 0 || t.gradient[1] != 0 || t.gradient[2] != 0;
  if (h.shear_heating || h.hot_slab_to > h.hot_slab_from || h.ambient_cycle_amplitude > 0 ||
      (t.ambient_coefficient > 0 && !imposed_gradient))
    return WatchedHeat::MeanTemperature;
  return WatchedHeat::Conductivity;
}

double eta_seconds(const ProgressPoint& p) {
  const double done = p.fraction - p.start_fraction;
  if (!(done > 0) || !(p.phase_elapsed >= 0)) return -1.0;
  return std::max(0.0, p.phase_elapsed * (1.0 - p.fraction) / done);
}

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  if (seconds < 60) return format("%.1fs", seconds);
  const auto total = static_cast<long long>(std::lround(seconds));
  if (total < 3600) return format("%lldm%02llds", total / 60, total % 60);
  return format("%lldh%02lldm", total / 3600, (total % 3600) / 60);
}

std::string progress_prefix(const ProgressPoint& p) {
  const double eta = eta_seconds(p);
  const std::string left = eta < 0 ? "?" : (p.eta_is_bound ? "<" : "") + format_duration(eta);
  return format("%s %5.1f%%  elapsed %s  ETA %s", p.phase, 100.0 * std::clamp(p.fraction, 0.0, 1.0),
                format_duration(p.elapsed).c_str(), left.c_str());
}

std::string measurement_columns(const Measurement& m, bool sheared, double target, WatchedHeat heat, double rate) {
  std::string heat_columns;
  const ThermalMeasurement& t = m.thermal;
  switch (heat) {
    case WatchedHeat::None: heat_columns = format("  k_yy %.5g", m.k_sum(1, 1)); break;
    case WatchedHeat::Conductivity:
      heat_columns = format("  k_yy %.5g", m.k_sum(1, 1));
      if (t.tensor)
        heat_columns += format("  k_direct_yy %.5g", t.k_direct(1, 1));
      else if (t.fields > 0 && std::isfinite(t.k_along_gradient[0]))
        heat_columns += format("  k_direct_G %.5g", t.k_along_gradient[0]);
      break;
    case WatchedHeat::MeanTemperature:
      if (!t.mean_temperature.empty()) heat_columns = format("  T_mean %.6g", t.mean_temperature[0]);
      break;
    case WatchedHeat::SlabFlux:
      if (!t.q_cond.empty()) heat_columns = format("  q_y %.5g", (t.q_cond[0] + t.q_adv[0]).y());
      break;
  }
  return format("%s %.4g  sigma_yy/target %.4f  Z %.3f  nu %.4f%s  %.0f steps/s", sheared ? "strain" : "time",
                sheared ? m.strain : m.time, m.sigma(1, 1) / target, m.coordination, m.solid_fraction,
                heat_columns.c_str(), rate);
}

std::string progress_line(const ProgressPoint& point, const std::string& columns, bool tty) {
  return (tty ? "\r" : "") + progress_prefix(point) + "  " + columns + (tty ? "   " : "\n");
}

}  // namespace granheat
