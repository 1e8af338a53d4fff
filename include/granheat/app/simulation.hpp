#pragma once
// Simulation: the DEM engine. Owns the state and advances it one step at a
// time; the run driver (app/run.hpp) decides what to measure and write.
//
// A step (velocity Verlet):
//   half kick -> cell motion (compression, Ly control, shear offset) ->
//   drift + wrap -> neighbour list check/rebuild -> contact pass -> half kick
//   -> thermal advance (every thermal.solve_every steps, over that many dt)
// The cell moves with the stress of the previous contact pass. With the
// thermal model on, the temperatures are advanced with the configured
// integrator (thermal_integrator.hpp) from the first step on, preparation
// included. The explicit integrator takes the conductive inflows the same
// contact pass accumulated (ConductionInPass: no second pass over the
// contacts); cvode and steady take the conductance network the pass records
// (thermal_state.hpp). The contact pass runs on numerics.threads OpenMP
// threads (forces/threaded_contact_pass.hpp), measured steps too: each
// thread observes its own chunk of the contacts, merged in thread order.
#include <functional>
#include <limits>
#include <memory>
#include <type_traits>

#include "granheat/app/simulation_phase.hpp"
#include "granheat/cell/lees_edwards_cell.hpp"
#include "granheat/cell/normal_stress_control.hpp"
#include "granheat/contact/contact_model.hpp"
#include "granheat/contact/contact_table.hpp"
#include "granheat/core/permute.hpp"
#include "granheat/core/timers.hpp"
#include "granheat/forces/contact_pass.hpp"
#include "granheat/forces/threaded_contact_pass.hpp"
#include "granheat/integrate/velocity_verlet.hpp"
#include "granheat/io/hdf5_file.hpp"
#include "granheat/measure/heat_flux.hpp"
#include "granheat/measure/measurement.hpp"
#include "granheat/neighbor/neighbor_list.hpp"
#include "granheat/scenario/config.hpp"
#include "granheat/state/particles.hpp"
#include "granheat/thermal/thermal_integrator.hpp"

namespace granheat {

class Simulation {
 public:
  // Builds the loose random sample of the config (seeded).
  explicit Simulation(const Config& config);
  // Uses the given grains and cell (tests, lattices, restarts).
  Simulation(const Config& config, Particles particles, LeesEdwardsCell cell);

  // Compression of the loose sample to the target stress, then relaxation at
  // constant sigma_yy. `report` is called now and then with the phase state.
  // `stop`, when given, is asked every step; once it says true the
  // preparation ends there and prepare returns false (true: prepared).
  bool prepare(const std::function<void(const char* phase, Real pressure_ratio)>& report = {},
               const std::function<bool()>& stop = {});
  // Superimposes the mean shear flow and switches the shear and the Ly
  // control on.
  void start_shear();
  // Static run at constant sigma_yy (no shear): resets the clocks and the
  // energy budget and applies the initial heating of the config.
  void start_static();
  void set_phase(SimulationPhase phase) { phase_ = phase; }

  ContactPassTotals step() { return advance(nullptr); }
  // One step whose contact pass is measured; optionally records the contacts.
  // Every measured step also checks the state for a numerical blow-up and
  // throws NumericalError naming the step, the grain(s) and the likely
  // cause: a non-finite position, velocity or force; an overlap beyond
  // max(0.2, 10 dn*/d) of the pair diameter (dn*: the Hertz overlap at the
  // target stress); mechanical energy growing by more than half of the
  // energy turnover without work (the budget of simulation.hpp). With
  // thermal expansion (sizes change outside the dynamics) only the first.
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
  // Energy budget since the start of the shear (or static) run:
  // external_work = integral of the power of the cell on the grains,
  //   P = -gamma_dot V (sigma_xy + sigma^kin_xy) - (dLy/dt / Ly) V sigma_yy
  //       - gamma_dot (dLy/dt / Ly) sum_i m_i v'_x,i (y_i - Ly/2),
  // heat_generated = energy dissipated at the contacts (damping, sliding,
  // rolling, twisting). Then external_work = heat_generated + change of
  // (kinetic + elastic energy), up to the time-discretisation error.
  [[nodiscard]] Real external_work() const { return external_work_; }
  [[nodiscard]] Real heat_generated() const { return heat_generated_; }
  // Forces the neighbour list and contact table to be rebuilt now.
  void rebuild_neighbors();
  // Re-sorts the grains in space (Particles::spatial_order) and carries
  // every per-grain and per-pair state along; ids are kept. The neighbour
  // list must be rebuilt after it.
  void sort_grains();
  [[nodiscard]] long last_sort_step() const { return last_sort_step_; }

  // Thermal model (null / empty when thermal.enabled = false).
  [[nodiscard]] bool thermal_enabled() const { return thermal_integrator_ != nullptr; }
  // The state to change (sources, fixed grains, capacities, ...) before a
  // step: take it anew for every change, rather than keeping the reference
  // across steps (the step reads which terms it holds only after a call).
  [[nodiscard]] ThermalState& thermal() {
    local_terms_known_ = false;
    return thermal_;
  }
  [[nodiscard]] const ThermalState& thermal() const { return thermal_; }
  // The conducting contacts of the last contact pass (recomputed from the
  // current positions when that pass did not record them).
  [[nodiscard]] const ThermalNetwork& thermal_network() const;
  // OpenMP threads of the contact pass (numerics.threads; 0: OpenMP default).
  [[nodiscard]] int threads() const { return threads_; }
  [[nodiscard]] ThermalIntegrator* thermal_integrator() { return thermal_integrator_.get(); }
  void set_thermal_integrator(std::unique_ptr<ThermalIntegrator> integrator);
  // Heat fluxes and direct conductivity over the last contact pass.
  [[nodiscard]] ThermalMeasurement measure_thermal() const;
  // The gradients the config imposes: thermal.gradient, or with
  // thermal.measure_tensor g e_x, g e_y, g e_z (g = |thermal.gradient|, or 1).
  static std::vector<Vec3> imposed_gradients(const ThermalConfig& config);

  // Checkpoints (app/checkpoint.cpp): the complete dynamic state, stored so
  // that a restored simulation continues bitwise as the original would.
  void save_state(io::Hdf5File& file, const std::string& group) const;
  // Restores a state saved by save_state into a Simulation built from the
  // same config and the saved grains.
  void restore_state(const io::Hdf5File& file, const std::string& group);

 private:
  void init();
  void init_thermal();
  // One step; measured: each thread's contacts are shown to its own
  // PassMeasurement (at least threads_ of them), which the caller merges.
  ContactPassTotals advance(std::vector<PassMeasurement>* measured);
  Dilation move_cell(Real dt);
  // The thermal step around the second kick (step()): prepare (sources,
  // ambient), then the fused step on the kick's pass or, when that was not
  // taken, the network integrator in finish (with the thermal expansion).
  void prepare_thermal_step(Real dt);
  void finish_thermal_step(Real dt, bool stepped);
  [[nodiscard]] MeanFlowMotion mean_flow_motion() const {
    return {particles_.velocity.data(), cell_.shear_rate(), 0.5 * cell_.lengths().y()};
  }
  void apply_initial_heating();
  void reset_energy_budget();
  void check_health(const Measurement& m, Real max_overlap_ratio, Index overlap_i, Index overlap_j);
  // ThermalState::has_local_terms for the fused thermal step, scanned again
  // only after something may have changed them (thermal(), init, restore,
  // prepare); the heating scenarios' sources count as terms.
  [[nodiscard]] bool local_terms();
  // The second half kick's grain sums: the cell's power (sum_i m_i v'_x v_y,
  // sum_i m_i v'_x (y - Ly/2)) and the fused thermal step's smallest bound.
  struct KickSums {
    Eigen::Vector2d power{0.0, 0.0};
    Real stable = std::numeric_limits<Real>::infinity();
    static void combine(KickSums& total, const KickSums& partial);
  };
  // The second half kick of grains [begin, end), their power sums, and the
  // fused thermal step on them when given, into partial.
  void kick_block(std::size_t begin, std::size_t end, const FusedThermalStep* thermal, KickSums& partial);
  // The energy budget of the step from the pass's totals and the kick's
  // sums; returns the thermal step's smallest bound (infinite without one).
  Real account_energy(const ContactPassTotals& totals, const KickSums& sums);
  // kick_block over all grains on the threads, then account_energy.
  Real kick_and_account_energy(const ContactPassTotals& totals, const FusedThermalStep* thermal);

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
  long last_sort_step_ = 0;  // steps_ at the last spatial sort (numerics.sort_every)
  ThermalState thermal_;
  bool local_terms_known_ = false, local_terms_ = true;  // local_terms()
  mutable ThermalNetwork network_;
  mutable bool network_current_ = false;  // network_ is that of the last contact pass
  std::unique_ptr<ThermalIntegrator> thermal_integrator_;
  ExplicitThermalIntegrator* explicit_integrator_ = nullptr;  // thermal_integrator_ when explicit
  ThreadedContactPass pass_;
  int threads_ = 1;
  bool fused_flows_ = false;               // the last pass accumulated heat_sums_ for the thermal step
  std::vector<Real> heat_sums_;            // fused conduction: inflows and sum_c H_c (HeatSums layout)
  std::vector<KickSums> kick_partials_;    // per chunk of grains, when the kick runs in the contact pass
  Real uniform_conductivity_ = -1.0;       // uniform_conductivity(particles_.conductivity), fixed for the run
  std::vector<Vec3> peculiar_velocity_;    // advection of theta, reused
  std::vector<Real> heat_deposit_;         // shear heating: energy per grain since the last thermal step
  std::vector<Real> reference_diameter_;   // thermal expansion: diameters at the initial temperature
  PermutationScratch sort_scratch_;        // sort_grains, reused
  std::vector<PassMeasurement> measured_;  // step_and_measure: one per thread, reused
  Real external_work_ = 0.0, heat_generated_ = 0.0;
  Real last_power_ = 0.0;
  bool has_last_power_ = false;
  bool has_energy_baseline_ = false;  // blow-up check: KE + EE - W + Q at the first measured step
  Real energy_baseline_ = 0.0;
  Real overlap_alarm_ = 0.2;        // blow-up check: largest overlap / d_ij of a sane run
  bool diameters_changed_ = false;  // thermal expansion: check the list against the new sizes
};

}  // namespace granheat
