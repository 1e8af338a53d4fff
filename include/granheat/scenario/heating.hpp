#pragma once
// The heating scenarios of a run (PHYSICS.md 6, HeatingConfig): an initial
// hot slab, shear heating (each contact's dissipated energy heats its two
// grains), the two-slab power source and sink, and the ambient cycle. They
// start with the run proper: the preparation suspends them (Suspended).
#include <vector>

#include "granheat/core/permute.hpp"
#include "granheat/forces/thermal_network.hpp"
#include "granheat/scenario/config.hpp"
#include "granheat/state/particles.hpp"
#include "granheat/thermal/thermal_state.hpp"

namespace granheat {

class Heating {
 public:
  Heating() = default;
  Heating(const HeatingConfig& config, Real ambient_temperature, std::size_t grains);

  // Some grain gains a power source every thermal step (set_sources).
  [[nodiscard]] bool has_sources() const { return active() && (config_.shear_heating || config_.slab_power > 0); }
  // The sources need the conducting grains (the slabs share their power among them).
  [[nodiscard]] bool needs_network() const { return active() && config_.slab_power > 0; }
  // The sources need each contact's dissipated energy (heat_deposit).
  [[nodiscard]] bool needs_deposit() const { return active() && config_.shear_heating; }

  // The sources of a thermal step of length dt ending at `time` into
  // thermal.source, and the ambient temperature of the cycle. `network`: the
  // conducting contacts of this step (needed when needs_network()).
  void set_sources(ThermalState& thermal, const ThermalNetwork* network, const Particles& p, Real ly, Real dt,
                   Real time);
  // The initial hot slab, at the start of the run.
  void apply_initial(ThermalState& thermal, const Particles& p, Real ly) const;

  // Shear heating: each grain's share of the dissipated energy since the
  // last thermal step (the contact pass adds to it).
  [[nodiscard]] std::vector<Real>& heat_deposit() { return deposit_; }
  [[nodiscard]] const std::vector<Real>& heat_deposit() const { return deposit_; }
  void reset_deposit() { std::fill(deposit_.begin(), deposit_.end(), 0.0); }
  void permute(const std::vector<std::size_t>& order, std::vector<char>& moved) {
    granheat::permute(deposit_, order, moved);
  }

  // Heating off while it lives (the preparation).
  class Suspended {
   public:
    explicit Suspended(Heating& h) : heating_(h) { heating_.suspended_ = true; }
    ~Suspended() { heating_.suspended_ = false; }
    Suspended(const Suspended&) = delete;
    Suspended& operator=(const Suspended&) = delete;

   private:
    Heating& heating_;
  };

 private:
  [[nodiscard]] bool active() const { return !suspended_; }
  HeatingConfig config_;
  Real ambient_temperature_ = 0.0;  // thermal.ambient_temperature, the cycle's mean
  std::vector<Real> deposit_;
  bool suspended_ = false;
};

}  // namespace granheat
