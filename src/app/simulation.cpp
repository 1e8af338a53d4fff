#include "granheat/app/simulation.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <string>

#include "granheat/core/error.hpp"
#include "granheat/core/permute.hpp"
#include "granheat/scenario/model_from_config.hpp"
#include "granheat/scenario/sample.hpp"

namespace granheat {

namespace {

// 1 for the grains with at least one conducting contact in the network.
std::vector<char> conducting_grains(const ThermalNetwork& network, std::size_t n) {
  std::vector<char> c(n, 0);
  for (std::size_t k = 0; k < network.size(); ++k) {
    c[network.first[k]] = 1;
    c[network.second[k]] = 1;
  }
  return c;
}

}  // namespace

Simulation::Simulation(const Config& config) : config_(config), derived_(derive_parameters(config)) {
  particles_ = make_loose_packing(config_, cell_);
  init();
}

Simulation::Simulation(const Config& config, Particles particles, LeesEdwardsCell cell)
    : config_(config), derived_(derive_parameters(config)), particles_(std::move(particles)), cell_(std::move(cell)) {
  init();
}

void Simulation::init() {
  model_ = contact_model_from(config_.material, derived_.damping_ratio);
  dt_ = derived_.time_step;
  neighbors_ = NeighborList(particles_.max_diameter(), config_.numerics.skin * config_.grains.diameter);
  // Affine modulus of the packing at the target stress (normal_stress_control.hpp).
  const Real E = config_.material.youngs_modulus, d = config_.grains.diameter;
  const Real overlap_ratio = std::pow(derived_.normal_stress / E, 2.0 / 3.0);  // dn*/d from F* = sigma d^2
  control_.target = derived_.normal_stress;
  control_.stiffness = 1.5 * derived_.normal_stress / overlap_ratio;
  control_.mass = config_.cell.mass_factor * particles_.total_mass();
  control_.damping_ratio = config_.cell.damping_ratio;
  // Compression at an inertial number of 0.01 far from the target.
  compression_rate_ = 0.01 * std::sqrt(d * derived_.normal_stress / derived_.grain_mass);
  overlap_alarm_ = std::max(0.2, 10.0 * overlap_ratio);
  threads_ = config_.numerics.threads > 0 ? config_.numerics.threads : omp_get_max_threads();
  rebuild_neighbors();
  init_thermal();
  if (thermal_integrator_) {
    NetworkRecorder record_network{&network_};
    compute_contact_forces(particles_, cell_, table_, model_, 0.0, record_network);
    network_current_ = true;
  } else {
    compute_contact_forces(particles_, cell_, table_, model_, 0.0);
  }
}

const ThermalNetwork& Simulation::thermal_network() const {
  if (!network_current_) {
    record_conduction_network(particles_, cell_, table_, network_);
    network_current_ = true;
  }
  return network_;
}

std::vector<Vec3> Simulation::imposed_gradients(const ThermalConfig& config) {
  const ThermalConfig& t = config;
  const Vec3 g(t.gradient[0], t.gradient[1], t.gradient[2]);
  if (!t.measure_tensor) return {g};
  const Real magnitude = g.isZero() ? 1.0 : g.norm();
  return {magnitude * Vec3::UnitX(), magnitude * Vec3::UnitY(), magnitude * Vec3::UnitZ()};
}

void Simulation::init_thermal() {
  const ThermalConfig& t = config_.thermal;
  if (!t.enabled) return;
  const std::size_t n = particles_.size();
  thermal_ = ThermalState(n, imposed_gradients(t));
  for (std::size_t i = 0; i < n; ++i) {
    // C_i = m_i c_p, times the thermal time-scale factor (PHYSICS.md 4).
    thermal_.capacity[i] = particles_.mass[i] * config_.material.heat_capacity * t.time_scale;
    thermal_.ambient_conductance[i] = t.ambient_coefficient * std::numbers::pi * particles_.diameter[i] *
                                      particles_.diameter[i];  // h times the grain surface
  }
  // T_i = G . x_i + theta_i starts uniform at the initial temperature.
  for (std::size_t f = 0; f < thermal_.fields(); ++f)
    for (std::size_t i = 0; i < n; ++i)
      thermal_.field(f)[i] = t.initial_temperature - thermal_.gradient[f].dot(particles_.position[i]);
  thermal_.ambient_temperature = t.ambient_temperature;
  thermal_integrator_ = make_thermal_integrator(t);
  explicit_integrator_ = dynamic_cast<ExplicitThermalIntegrator*>(thermal_integrator_.get());
  peculiar_velocity_.resize(n);
  heat_deposit_.assign(n, 0.0);
  uniform_conductivity_ = uniform_conductivity(particles_.conductivity);  // ks never changes (a sort permutes it)
  if (config_.material.thermal_expansion != 0.0) reference_diameter_ = particles_.diameter;
  local_terms_known_ = false;
}

bool Simulation::local_terms() {
  if (config_.heating.shear_heating || config_.heating.slab_power > 0) return true;  // prepare_thermal_step's sources
  if (!local_terms_known_) {
    local_terms_ = thermal_.has_local_terms();
    local_terms_known_ = true;
  }
#ifndef NDEBUG
  // Builds with assertions (the sanitizer gate) check that nothing changed
  // the terms without notice.
  if (!local_terms_ && thermal_.has_local_terms())
    throw Error(
        "Simulation: the thermal state gained sources, ambient exchange or fixed grains through a reference "
        "kept across steps; take thermal() anew for each change");
#endif
  return local_terms_;
}

void Simulation::apply_initial_heating() {
  const HeatingConfig& h = config_.heating;
  if (!thermal_integrator_ || !(h.hot_slab_to > h.hot_slab_from)) return;
  const Real ly = cell_.lengths().y();
  for (std::size_t i = 0; i < particles_.size(); ++i) {
    const Real y = particles_.position[i].y() / ly;
    if (y < h.hot_slab_from || y >= h.hot_slab_to) continue;
    for (std::size_t f = 0; f < thermal_.fields(); ++f)
      thermal_.field(f)[i] = h.hot_slab_temperature - thermal_.gradient[f].dot(particles_.position[i]);
  }
}

void Simulation::kick_block(std::size_t begin, std::size_t end, const FusedThermalStep* thermal, KickSums& partial) {
  // Power of the cell on the grains (see simulation.hpp), evaluated at the
  // end of the step (account_energy integrates it); its grain sums in the
  // same pass as the second half kick, and the fused thermal step too when
  // given (it reads the kicked velocities).
  const Real half_height = 0.5 * cell_.lengths().y();
  const Real gamma_dot = phase_ == SimulationPhase::Shear ? cell_.shear_rate() : 0.0;
  detail::kick_range(particles_, dt_, begin, end);
  for (std::size_t i = begin; i < end; ++i) {
    const Real y = particles_.position[i].y() - half_height;
    const Real vx = particles_.velocity[i].x() - gamma_dot * y;
    partial.power += Eigen::Vector2d(particles_.mass[i] * vx * particles_.velocity[i].y(), particles_.mass[i] * vx * y);
  }
  if (thermal) partial.stable = std::min(partial.stable, thermal->range(begin, end));
}

void Simulation::KickSums::combine(KickSums& total, const KickSums& partial) {
  total.power += partial.power;
  total.stable = std::min(total.stable, partial.stable);
}

Real Simulation::account_energy(const ContactPassTotals& totals, const KickSums& sums) {
  const Real gamma_dot = phase_ == SimulationPhase::Shear ? cell_.shear_rate() : 0.0;
  const Real strain_rate_y = cell_.height_rate() / cell_.lengths().y();
  const Real kinetic_xy = sums.power[0], moment = sums.power[1];
  const Real power = -gamma_dot * (totals.virial_xy + kinetic_xy) - strain_rate_y * totals.virial_yy -
                     gamma_dot * strain_rate_y * moment;
  if (has_last_power_) external_work_ += 0.5 * dt_ * (power + last_power_);
  last_power_ = power;
  has_last_power_ = true;
  heat_generated_ += totals.dissipated;
  return sums.stable;
}

Real Simulation::kick_and_account_energy(const ContactPassTotals& totals, const FusedThermalStep* thermal) {
  const KickSums sums = parallel_reduce_blocks(
      particles_.size(), threads_, detail::kGrainBlock, KickSums{},
      [&](std::size_t begin, std::size_t end, KickSums& partial) { kick_block(begin, end, thermal, partial); },
      KickSums::combine);
  return account_energy(totals, sums);
}

void Simulation::set_thermal_integrator(std::unique_ptr<ThermalIntegrator> integrator) {
  if (!thermal_integrator_) throw ConfigError("thermal.enabled", "the thermal model is off");
  thermal_integrator_ = std::move(integrator);
  explicit_integrator_ = dynamic_cast<ExplicitThermalIntegrator*>(thermal_integrator_.get());
}

void Simulation::prepare_thermal_step(Real dt) {
  const HeatingConfig& h = config_.heating;
  const std::size_t n = particles_.size();
  if (h.shear_heating || h.slab_power > 0) {
    std::fill(thermal_.source.begin(), thermal_.source.end(), 0.0);
    if (h.slab_power > 0) {
      // Power shared by grain volume in the source slab, removed likewise in
      // the sink slab, among the grains that conduct (at least one contact in
      // this pass): a grain without contacts would gain or lose its share for
      // ever, and the packing would carry less than slab_power.
      const Real ly = cell_.lengths().y();
      const std::vector<char> conducting = conducting_grains(thermal_network(), n);
      Real source_volume = 0.0, sink_volume = 0.0;
      auto in = [&](std::size_t i, Real from, Real to) {
        const Real y = particles_.position[i].y() / ly;
        return conducting[i] != 0 && y >= from && y < to;
      };
      for (std::size_t i = 0; i < n; ++i) {
        const Real v = std::pow(particles_.diameter[i], 3);
        if (in(i, h.source_slab_from, h.source_slab_to)) source_volume += v;
        if (in(i, h.sink_slab_from, h.sink_slab_to)) sink_volume += v;
      }
      for (std::size_t i = 0; i < n; ++i) {
        const Real v = std::pow(particles_.diameter[i], 3);
        if (source_volume > 0 && in(i, h.source_slab_from, h.source_slab_to))
          thermal_.source[i] += h.slab_power * v / source_volume;
        if (sink_volume > 0 && in(i, h.sink_slab_from, h.sink_slab_to))
          thermal_.source[i] -= h.slab_power * v / sink_volume;
      }
    }
    if (h.shear_heating) {
      // The energy dissipated since the last thermal step, as a constant power over it.
      for (std::size_t i = 0; i < n; ++i) {
        thermal_.source[i] += heat_deposit_[i] / dt;
        heat_deposit_[i] = 0.0;
      }
    }
  }
  if (h.ambient_cycle_amplitude > 0)
    thermal_.ambient_temperature =
        config_.thermal.ambient_temperature +
        h.ambient_cycle_amplitude * std::sin(2.0 * std::numbers::pi * time_ / h.ambient_cycle_period);
}

void Simulation::finish_thermal_step(Real dt, bool stepped) {
  const std::size_t n = particles_.size();
  // Unless the fused step was taken: the integrator over the network, with
  // the peculiar velocities v'_i (the fused step forms them on the fly).
  if (!stepped) {
    parallel_for(particles_.size(), threads_, [&](std::size_t i) {
      peculiar_velocity_[i] = cell_.peculiar_velocity(particles_.velocity[i], particles_.position[i]);
    });
    thermal_integrator_->advance(thermal_, thermal_network(), particles_.position, peculiar_velocity_, dt);
  }
  fused_flows_ = false;
  if (!reference_diameter_.empty()) {
    // Thermal expansion of field 0's temperature, mass kept (the density follows).
    const Real alpha = config_.material.thermal_expansion, t0 = config_.thermal.initial_temperature;
    for (std::size_t i = 0; i < n; ++i) {
      const Real d = reference_diameter_[i] * (1.0 + alpha * (thermal_.temperature(0, i, particles_.position[i]) - t0));
      particles_.diameter[i] = d;
      particles_.inertia[i] = 0.1 * particles_.mass[i] * d * d;
    }
    diameters_changed_ = true;
  }
}

ThermalMeasurement Simulation::measure_thermal() const {
  if (!thermal_integrator_) return {};
  ThermalMeasurement m = measure_heat_flux(thermal_, thermal_network(), particles_, cell_, threads_);
  const auto bins = static_cast<std::size_t>(config_.output.profile_bins);
  if (bins > 0) {
    // Over the grains that conduct: a grain without contacts (rattler) is
    // outside the conducting medium and keeps its own temperature, which
    // would bias every bin towards its initial value.
    std::vector<Real> sum(bins, 0.0), count(bins, 0.0);
    const Real ly = cell_.lengths().y();
    const std::vector<char> conducting = conducting_grains(thermal_network(), particles_.size());
    for (std::size_t i = 0; i < particles_.size(); ++i) {
      if (conducting[i] == 0) continue;
      const auto b =
          std::min(bins - 1, static_cast<std::size_t>(particles_.position[i].y() / ly * static_cast<Real>(bins)));
      sum[b] += thermal_.temperature(0, i, particles_.position[i]);
      count[b] += 1.0;
    }
    m.profile.resize(bins);
    for (std::size_t b = 0; b < bins; ++b)
      m.profile[b] = count[b] > 0 ? sum[b] / count[b] : std::numeric_limits<Real>::quiet_NaN();
  }
  return m;
}

void Simulation::sort_grains() {
  // In place, with scratch kept from the sorts before: no allocation in the step loop.
  PermutationScratch& s = sort_scratch_;
  particles_.spatial_order(cell_.lengths(), particles_.max_diameter(), s);
  const std::vector<std::size_t>& order = s.order;
  s.new_index.resize(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) s.new_index[order[k]] = k;
  particles_.permute(order, s.moved);
  if (thermal_integrator_) thermal_.permute(order, s.moved);
  permute(heat_deposit_, order, s.moved);
  permute(reference_diameter_, order, s.moved);
  table_.renumber(s.new_index, s);
  network_current_ = false;
  last_sort_step_ = steps_;
}

void Simulation::rebuild_neighbors() {
  // Grains that grew (thermal expansion) need a longer list cutoff.
  if (particles_.max_diameter() > neighbors_.cutoff())
    neighbors_ = NeighborList(particles_.max_diameter() * 1.02, neighbors_.skin());
  diameters_changed_ = false;
  neighbors_.build(particles_, cell_, threads_);
  neighbors_.set_reference_shear(total_shear_displacement_);
  table_.assign_pairs(neighbors_.first(), neighbors_.second());
}

Dilation Simulation::move_cell(Real dt) {
  const Vec3 L = cell_.lengths();
  switch (phase_) {
    case SimulationPhase::Static: return {};
    case SimulationPhase::Compression: {
      // Isotropic strain rate, slowing down as the pressure nears the target.
      const Real miss = std::clamp(1.0 - last_pressure_ / control_.target, -1.0, 1.0);
      const Real rate = -compression_rate_ * miss;
      cell_.set_length_rate(rate * L);
      return dilate_cell(cell_, L * (1.0 + rate * dt));
    }
    case SimulationPhase::Relaxation:
    case SimulationPhase::Shear: {
      const Real rate = control_.advance_rate(cell_.height_rate(), last_sigma_yy_, L, dt);
      cell_.set_height_rate(rate);
      Vec3 next = L;
      next.y() += rate * dt;
      Dilation dilation = dilate_cell(cell_, next);
      if (phase_ == SimulationPhase::Shear) {
        total_shear_displacement_ += cell_.shear_rate() * cell_.lengths().y() * dt;
        cell_.advance_shear(dt);
      }
      return dilation;
    }
  }
  return {};
}

ContactPassTotals Simulation::advance(std::vector<PassMeasurement>* measured) {
  // The list check's displacements come with the drift (infinite: no list yet).
  Real max_displacement2 = std::numeric_limits<Real>::infinity();
  {
    auto t = timers_.time(Phase::Integrate);
    // The cell first (the kick does not depend on it), then the grains in one pass.
    const Dilation dilation = move_cell(dt_);
    if (neighbors_.built_for(particles_))
      max_displacement2 = kick_dilate_drift(particles_, dilation, cell_, dt_, threads_,
                                            neighbors_.displacement_since_build(cell_, total_shear_displacement_));
    else
      kick_dilate_drift(particles_, dilation, cell_, dt_, threads_, NoDisplacement{});
  }
  {
    auto t = timers_.time(Phase::Neighbor);
    const Real growth = diameters_changed_ ? std::max<Real>(0.0, neighbors_.max_growth(particles_)) : 0.0;
    // A sort is due by the step count alone (not by when the list happens to
    // be rebuilt), so that a run restored from a checkpoint sorts at the same
    // steps and continues bitwise.
    if (config_.numerics.sort_every > 0 && steps_ - last_sort_step_ >= config_.numerics.sort_every) {
      sort_grains();
      rebuild_neighbors();
    } else if (neighbors_.exceeds_skin(max_displacement2, cell_, total_shear_displacement_, growth)) {
      rebuild_neighbors();
    }
  }
  ContactPassTotals totals;
  const bool thermal_step = thermal_integrator_ && (steps_ + 1) % config_.thermal.solve_every == 0;
  const Real thermal_dt = dt_ * static_cast<Real>(config_.thermal.solve_every);
  // The explicit integrator's inflows come with the forces; the others
  // (and the slab sources, which need the conducting grains) use the network.
  fused_flows_ = thermal_step && explicit_integrator_ != nullptr && !(config_.heating.slab_power > 0) &&
                 thermal_.fields() <= detail::kMaxFusedFields;
  // The second kick runs with the fused thermal step on its pass over the
  // grains when the contact pass fused the conduction (fold); otherwise the
  // thermal step comes after it, over the network. The kick runs on the
  // contact pass's threads, each chunk of grains as soon as its sums are
  // complete (one parallel region less per step), unless the step is
  // measured (the observers' pass) or the fused thermal step needs this
  // pass's heat deposit first (shear heating, prepare_thermal_step).
  const bool fold = fused_flows_;
  const bool kick_in_pass = measured == nullptr && !(fold && config_.heating.shear_heating);
  FusedThermalStep fused{};
  auto begin_thermal_step = [&] {
    auto t = timers_.time(Phase::Thermal);
    prepare_thermal_step(thermal_dt);
    if (fold) {
      // Sized before the pass, which then fills it in place: the step holds its pointer.
      heat_sums_.resize(heat_sums_stride(thermal_.fields()) * particles_.size());
      fused = explicit_integrator_->begin_fused_step(thermal_, heat_sums_, particles_.position, mean_flow_motion(),
                                                     thermal_dt, local_terms());
    }
  };
  // (prepare_thermal_step needs only the time then: no sources with fold and
  // kick_in_pass.)
  const bool thermal_before_pass = thermal_step && fold && kick_in_pass;
  if (thermal_before_pass) begin_thermal_step();
  {
    auto t = timers_.time(Phase::Contacts);
    ThreadedPassRequest request;
    request.threads = threads_;
    request.forces_zeroed = true;  // by kick_dilate_drift above
    request.prefetch_rows = particles_.size() >= kPrefetchRowsFromGrains;
    if (fused_flows_) {
      request.conduction = {thermal_.theta.data(), thermal_.gradient.data(), thermal_.fields(), thermal_.grains,
                            uniform_conductivity_};
      request.heat_sums = &heat_sums_;
    }
    // A measured step's heat fluxes are those of this pass's network.
    const bool record = (thermal_step && !fused_flows_) || (measured && thermal_integrator_);
    if (record) request.network = &network_;
    if (thermal_integrator_ && config_.heating.shear_heating) request.heat_deposit = &heat_deposit_;
    if (measured) {
      totals = pass_.run_observed(particles_, cell_, table_, model_, dt_, request, *measured);
    } else if (kick_in_pass) {
      kick_partials_.resize(static_cast<std::size_t>(std::max(1, threads_)));
      const FusedThermalStep* fused_step = fold ? &fused : nullptr;
      totals = pass_.run(
          particles_, cell_, table_, model_, dt_, request, [&](std::size_t k, std::size_t begin, std::size_t end) {
            kick_partials_[k] = reduce_chunk_blocks(
                begin, end, detail::kGrainBlock, KickSums{},
                [&](std::size_t b, std::size_t e, KickSums& partial) { kick_block(b, e, fused_step, partial); });
          });
    } else {
      totals = pass_.run(particles_, cell_, table_, model_, dt_, request);
    }
    network_current_ = record;
  }
  if (thermal_step && !thermal_before_pass) begin_thermal_step();
  Real stable = 0.0;
  {
    auto t = timers_.time(Phase::Integrate);
    stable = kick_in_pass ? account_energy(totals, combine_chunk_partials(kick_partials_.data(), kick_partials_.size(),
                                                                          KickSums{}, KickSums::combine))
                          : kick_and_account_energy(totals, fold ? &fused : nullptr);
  }
  if (thermal_step) {
    auto t = timers_.time(Phase::Thermal);
    finish_thermal_step(thermal_dt, fold && explicit_integrator_->finish_fused_step(thermal_, stable, thermal_dt));
  }
  last_sigma_yy_ = totals.virial_yy / cell_.volume();
  last_pressure_ = totals.virial_trace / (3.0 * cell_.volume());
  time_ += dt_;
  if (phase_ == SimulationPhase::Shear) strain_ += cell_.shear_rate() * dt_;
  ++steps_;
  return totals;
}

bool Simulation::prepare(const std::function<void(const char*, Real)>& report, const std::function<bool()>& stop) {
  // The heating scenarios and the ambient exchange start with the run (time
  // 0 of start_shear / start_static): the sample is prepared at the uniform
  // initial temperature, only an imposed gradient relaxes meanwhile. So a
  // cooling run starts at thermal.initial_temperature, an ambient cycle at
  // phase 0 with the grains at their reference diameters, and the energy
  // budget's heat_generated is all the heat the grains received.
  struct HeatingOff {
    Config& config;
    ThermalState& thermal;
    bool& terms_known;
    HeatingConfig heating = config.heating;
    std::vector<Real> ambient_conductance = thermal.ambient_conductance;
    HeatingOff(Config& c, ThermalState& t, bool& known) : config(c), thermal(t), terms_known(known) {
      config.heating = HeatingConfig{};
      std::fill(thermal.ambient_conductance.begin(), thermal.ambient_conductance.end(), 0.0);
      terms_known = false;
    }
    ~HeatingOff() {
      config.heating = heating;
      thermal.ambient_conductance = ambient_conductance;
      terms_known = false;
    }
    HeatingOff(const HeatingOff&) = delete;
    HeatingOff& operator=(const HeatingOff&) = delete;
  } heating_off(config_, thermal_, local_terms_known_);
  const Real tc = derived_.contact_time;
  phase_ = SimulationPhase::Compression;
  const long max_compression = static_cast<long>(config_.preparation.compression_time * tc / dt_);
  const long report_every = std::max(1L, static_cast<long>(50 * tc / dt_));
  for (long s = 0; s < max_compression; ++s) {
    if (stop && stop()) return false;
    step();
    if (report && s % report_every == 0) report("compression", last_pressure_ / control_.target);
    if (std::abs(last_pressure_ / control_.target - 1.0) < 0.02) break;
    if (!std::isfinite(last_pressure_)) throw NumericalError("non-finite pressure during compression");
  }
  cell_.set_length_rate(Vec3::Zero());
  phase_ = SimulationPhase::Relaxation;
  const long relax = static_cast<long>(config_.preparation.relax_time * tc / dt_);
  for (long s = 0; s < relax; ++s) {
    if (stop && stop()) return false;
    step();
    if (report && s % report_every == 0) report("relaxation", last_sigma_yy_ / control_.target);
  }
  if (report) report("prepared", last_sigma_yy_ / control_.target);
  return true;
}

void Simulation::start_shear() {
  cell_.set_shear_rate(derived_.shear_rate);
  for (std::size_t i = 0; i < particles_.size(); ++i)
    particles_.velocity[i].x() += cell_.streaming_velocity(particles_.position[i].y());
  time_ = 0.0;
  strain_ = 0.0;
  phase_ = SimulationPhase::Shear;
  reset_energy_budget();
  apply_initial_heating();
}

void Simulation::start_static() {
  cell_.set_shear_rate(0.0);
  time_ = 0.0;
  strain_ = 0.0;
  phase_ = SimulationPhase::Relaxation;
  reset_energy_budget();
  apply_initial_heating();
}

void Simulation::reset_energy_budget() {
  external_work_ = 0.0;
  heat_generated_ = 0.0;
  has_last_power_ = false;
  has_energy_baseline_ = false;
  std::fill(heat_deposit_.begin(), heat_deposit_.end(), 0.0);
}

namespace {

std::string num(double x) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.6g", x);
  return buffer;
}

std::string vec(const Vec3& v) {
  char buffer[96];
  std::snprintf(buffer, sizeof buffer, "(%.6g, %.6g, %.6g)", v.x(), v.y(), v.z());
  return buffer;
}

}  // namespace

Measurement Simulation::step_and_measure(ContactRecorder* recorder) {
  measured_.resize(static_cast<std::size_t>(std::max(1, threads_)));
  for (PassMeasurement& m : measured_) m.clear(recorder != nullptr);
  advance(&measured_);
  // The threads' chunks in pair order: the sums of a serial pass (up to
  // round-off), its pairs and contacts in its order.
  PassMeasurement& pass = measured_[0];
  for (std::size_t t = 1; t < measured_.size(); ++t) pass.append(measured_[t]);
  if (recorder) std::swap(*recorder, pass.contacts);
  const ContactSums& sums = pass.sums;
  const OverlapWatch& overlap = pass.overlap;
  auto t = timers_.time(Phase::Measure);
  Measurement m = measure_state(particles_, cell_, sums, time_, strain_, threads_);
  m.thermal = measure_thermal();
  m.external_work = external_work_;
  m.heat_generated = heat_generated_;
  check_health(m, overlap.max_ratio, overlap.i, overlap.j);
  return m;
}

void Simulation::check_health(const Measurement& m, Real max_overlap_ratio, Index overlap_i, Index overlap_j) {
  const std::string at = "at step " + std::to_string(steps_) + " (time " + num(time_) + ")";
  const std::string dt_hint = "the time step (numerics.time_step_fraction) is likely too large";
  if (!std::isfinite(m.kinetic_energy) || !std::isfinite(m.sigma.sum())) {
    // The grain where it started: a non-finite position first (its contacts
    // then spread non-finite forces, and velocities, to its neighbours).
    for (const std::vector<Vec3>* field : {&particles_.position, &particles_.velocity, &particles_.force}) {
      for (std::size_t i = 0; i < particles_.size(); ++i) {
        if ((*field)[i].allFinite()) continue;
        std::string message = "non-finite state " + at;
        message += ": grain " + std::to_string(i) + " has position " + vec(particles_.position[i]);
        message += ", velocity " + vec(particles_.velocity[i]);
        message += ", force " + vec(particles_.force[i]);
        message += "; " + dt_hint;
        throw NumericalError(message);
      }
    }
    throw NumericalError("non-finite state " + at + " (cell lengths " + vec(cell_.lengths()) +
                         "): the cell control (cell.mass_factor, cell.damping_ratio) is likely unstable, or " +
                         dt_hint);
  }
  // Thermal expansion changes the sizes, hence overlaps and stored energy,
  // outside the dynamics: only the finiteness is checked then.
  if (config_.material.thermal_expansion != 0.0) return;
  if (max_overlap_ratio > overlap_alarm_) {
    throw NumericalError("overlap of " + num(max_overlap_ratio) + " pair diameters between grains " +
                         std::to_string(overlap_i) + " and " + std::to_string(overlap_j) + " " + at +
                         ", beyond the blow-up limit " + num(overlap_alarm_) + ": " + dt_hint +
                         ", or the cell control (cell.mass_factor) is unstable");
  }
  if (phase_ == SimulationPhase::Compression) return;
  const Real mechanical = m.kinetic_energy + m.elastic_energy;
  const Real balance = mechanical - m.external_work + m.heat_generated;  // constant up to discretisation error
  if (!has_energy_baseline_) {
    energy_baseline_ = balance;
    has_energy_baseline_ = true;
    return;
  }
  const Real turnover = std::abs(m.external_work) + std::abs(m.heat_generated) + mechanical;
  const Real excess = balance - energy_baseline_;
  if (excess > 0.5 * turnover && excess > 0.0) {
    throw NumericalError("the mechanical energy grew by " + num(excess) + " without work " + at + " (turnover " +
                         num(turnover) + ", kinetic " + num(m.kinetic_energy) + ", elastic " + num(m.elastic_energy) +
                         "): " + dt_hint + ", or the cell control (cell.mass_factor, cell.damping_ratio) is unstable");
  }
}

}  // namespace granheat
