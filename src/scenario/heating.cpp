#include "granheat/scenario/heating.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace granheat {

Heating::Heating(const HeatingConfig& config, Real ambient_temperature, std::size_t grains)
    : config_(config), ambient_temperature_(ambient_temperature), deposit_(grains, 0.0) {}

void Heating::set_sources(ThermalState& thermal, const ThermalNetwork* network, const Particles& p, Real ly, Real dt,
                          Real time) {
  if (!active()) return;
  const HeatingConfig& h = config_;
  const std::size_t n = p.size();
  if (h.shear_heating || h.slab_power > 0) {
    std::fill(thermal.source.begin(), thermal.source.end(), 0.0);
    if (h.slab_power > 0) {
      // Power shared by grain volume in the source slab, removed likewise in
      // the sink slab, among the grains that conduct (at least one contact in
      // this pass): a grain without contacts would gain or lose its share for
      // ever, and the packing would carry less than slab_power.
      const std::vector<char> conducting = network->conducting_grains(n);
      Real source_volume = 0.0, sink_volume = 0.0;
      auto in = [&](std::size_t i, Real from, Real to) {
        const Real y = p.position[i].y() / ly;
        return conducting[i] != 0 && y >= from && y < to;
      };
      for (std::size_t i = 0; i < n; ++i) {
        const Real v = std::pow(p.diameter[i], 3);
        if (in(i, h.source_slab_from, h.source_slab_to)) source_volume += v;
        if (in(i, h.sink_slab_from, h.sink_slab_to)) sink_volume += v;
      }
      for (std::size_t i = 0; i < n; ++i) {
        const Real v = std::pow(p.diameter[i], 3);
        if (source_volume > 0 && in(i, h.source_slab_from, h.source_slab_to))
          thermal.source[i] += h.slab_power * v / source_volume;
        if (sink_volume > 0 && in(i, h.sink_slab_from, h.sink_slab_to))
          thermal.source[i] -= h.slab_power * v / sink_volume;
      }
    }
    if (h.shear_heating) {
      // The energy dissipated since the last thermal step, as a constant power over it.
      for (std::size_t i = 0; i < n; ++i) {
        thermal.source[i] += deposit_[i] / dt;
        deposit_[i] = 0.0;
      }
    }
  }
  if (h.ambient_cycle_amplitude > 0)
    thermal.ambient_temperature =
        ambient_temperature_ +
        h.ambient_cycle_amplitude * std::sin(2.0 * std::numbers::pi * time / h.ambient_cycle_period);
}

void Heating::apply_initial(ThermalState& thermal, const Particles& p, Real ly) const {
  const HeatingConfig& h = config_;
  if (!(h.hot_slab_to > h.hot_slab_from)) return;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Real y = p.position[i].y() / ly;
    if (y < h.hot_slab_from || y >= h.hot_slab_to) continue;
    for (std::size_t f = 0; f < thermal.fields(); ++f)
      thermal.field(f)[i] = h.hot_slab_temperature - thermal.gradient[f].dot(p.position[i]);
  }
}

}  // namespace granheat
