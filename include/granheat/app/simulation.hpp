#pragma once
// Simulation: the DEM engine. Owns the state and advances it one step at a
// time; the run driver (app/run.hpp) decides what to measure and write.
//
// A step (velocity Verlet):
//   half kick -> cell motion (compression, Ly control, shear offset) ->
//   drift + wrap -> neighbour list check/rebuild -> contact pass -> half kick
// The cell moves with the stress of the previous contact pass.
#include <functional>

#include "granheat/app/simulation_phase.hpp"
#include "granheat/cell/lees_edwards_cell.hpp"
#include "granheat/cell/normal_stress_control.hpp"
#include "granheat/contact/contact_model.hpp"
#include "granheat/contact/contact_table.hpp"
#include "granheat/core/timers.hpp"
#include "granheat/forces/contact_pass.hpp"
#include "granheat/integrate/velocity_verlet.hpp"
#include "granheat/measure/measurement.hpp"
#include "granheat/neighbor/neighbor_list.hpp"
#include "granheat/scenario/config.hpp"
#include "granheat/state/particles.hpp"

namespace granheat {

class Simulation {
 public:
  // Builds the loose random sample of the config (seeded).
  explicit Simulation(const Config& config);
  // Uses the given grains and cell (tests, lattices, restarts).
  Simulation(const Config& config, Particles particles, const LeesEdwardsCell& cell);

  // Compression of the loose sample to the target stress, then relaxation at
  // constant sigma_yy. `report` is called now and then with the phase state.
  void prepare(const std::function<void(const char* phase, Real pressure_ratio)>& report = {});
  // Superimposes the mean shear flow and switches the shear and the Ly
  // control on.
  void start_shear();
  void set_phase(SimulationPhase phase) { phase_ = phase; }

  template <class Observer = NoObserver>
  ContactPassTotals step(Observer&& observe = {});
  // One step whose contact pass is measured; optionally records the contacts.
  Measurement step_and_measure(ContactRecorder* recorder = nullptr);

  [[nodiscard]] const Config& config() const { return config_; }
  [[nodiscard]] const DerivedParameters& derived() const { return derived_; }
  [[nodiscard]] Particles& particles() { return particles_; }
  [[nodiscard]] const Particles& particles() const { return particles_; }
  [[nodiscard]] LeesEdwardsCell& cell() { return cell_; }
  [[nodiscard]] const LeesEdwardsCell& cell() const { return cell_; }
  [[nodiscard]] ContactTable& contacts() { return table_; }
  [[nodiscard]] const NeighborList& neighbors() const { return neighbors_; }
  [[nodiscard]] const ContactModel& model() const { return model_; }
  [[nodiscard]] const NormalStressControl& stress_control() const { return control_; }
  [[nodiscard]] Timers& timers() { return timers_; }
  [[nodiscard]] Real time() const { return time_; }
  [[nodiscard]] Real strain() const { return strain_; }
  [[nodiscard]] long steps() const { return steps_; }
  [[nodiscard]] Real time_step() const { return dt_; }
  void set_time_step(Real dt) { dt_ = dt; }
  [[nodiscard]] Real last_sigma_yy() const { return last_sigma_yy_; }
  [[nodiscard]] Real last_pressure() const { return last_pressure_; }
  // Forces the neighbour list and contact table to be rebuilt now.
  void rebuild_neighbors();

 private:
  void init();
  void move_cell(Real dt);

  Config config_;
  DerivedParameters derived_;
  Particles particles_;
  LeesEdwardsCell cell_;
  NeighborList neighbors_;
  ContactTable table_;
  ContactModel model_;
  NormalStressControl control_;
  Timers timers_;
  SimulationPhase phase_ = SimulationPhase::Static;
  Real dt_ = 0.0;
  Real time_ = 0.0, strain_ = 0.0;
  Real total_shear_displacement_ = 0.0;  // unwrapped integral of gamma_dot Ly dt
  Real compression_rate_ = 0.0;          // max isotropic strain rate of the compression
  Real last_sigma_yy_ = 0.0, last_pressure_ = 0.0;
  long steps_ = 0;
};

template <class Observer>
ContactPassTotals Simulation::step(Observer&& observe) {
  {
    auto t = timers_.time(Phase::Integrate);
    half_kick(particles_, dt_);
    move_cell(dt_);
    drift(particles_, cell_, dt_);
  }
  {
    auto t = timers_.time(Phase::Neighbor);
    if (neighbors_.needs_rebuild(particles_, cell_, total_shear_displacement_)) rebuild_neighbors();
  }
  ContactPassTotals totals;
  {
    auto t = timers_.time(Phase::Contacts);
    totals = compute_contact_forces(particles_, cell_, table_, model_, dt_, observe);
  }
  {
    auto t = timers_.time(Phase::Integrate);
    half_kick(particles_, dt_);
  }
  last_sigma_yy_ = totals.virial_yy / cell_.volume();
  last_pressure_ = totals.virial_trace / (3.0 * cell_.volume());
  time_ += dt_;
  if (phase_ == SimulationPhase::Shear) strain_ += cell_.shear_rate() * dt_;
  ++steps_;
  return totals;
}

}  // namespace granheat
