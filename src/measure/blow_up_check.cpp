#include "granheat/measure/blow_up_check.hpp"

#include <cmath>
#include <cstdio>
#include <string>

#include "granheat/core/error.hpp"

namespace granheat {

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

void BlowUpCheck::check_thermal(const Measurement& m, const ThermalState& s, const Particles& p,
                                const std::string& at) {
  const std::string hint =
      ": the thermal step is likely unstable, or the heat capacities are too small for the conductances "
      "(thermal.time_scale, material.heat_capacity, material.conductivity, thermal.ambient_coefficient)";
  for (std::size_t i = 0; i < s.grains; ++i) {
    bool finite = std::isfinite(s.capacity[i]) && std::isfinite(s.source[i]) && std::isfinite(s.ambient_conductance[i]);
    for (std::size_t f = 0; f < s.fields(); ++f) finite = finite && std::isfinite(s.theta[f * s.grains + i]);
    if (finite) continue;
    std::string message = "non-finite temperature " + at + ": grain " + std::to_string(i) + " has theta";
    for (std::size_t f = 0; f < s.fields(); ++f) message += " " + num(s.theta[f * s.grains + i]);
    message += " (field" + std::string(s.fields() > 1 ? "s" : "") + " T = G . x + theta, position " +
               vec(p.position[i]) + "), heat capacity " + num(s.capacity[i]) + ", source " + num(s.source[i]) +
               ", ambient conductance " + num(s.ambient_conductance[i]);
    throw NumericalError(message + hint);
  }
  const ThermalMeasurement& t = m.thermal;
  for (std::size_t f = 0; f < t.fields; ++f) {
    if (std::isfinite(t.mean_temperature[f]) && t.q_cond[f].allFinite() && t.q_adv[f].allFinite()) continue;
    std::string why = "non-finite heat flux or mean temperature of field " + std::to_string(f) + " ";
    why += at;
    why += " (mean temperature " + num(t.mean_temperature[f]);
    why += ", conductive flux " + vec(t.q_cond[f]);
    why += ", advective flux " + vec(t.q_adv[f]) + ")";
    why += hint;
    throw NumericalError(why);
  }
}

void BlowUpCheck::check(const Measurement& m, const Particles& p, const LeesEdwardsCell& cell, const Step& step,
                        const ThermalState* thermal) {
  const std::string at = "at step " + std::to_string(step.steps) + " (time " + num(step.time) + ")";
  const std::string dt_hint = "the time step (numerics.time_step_fraction) is likely too large";
  if (!std::isfinite(m.kinetic_energy) || !std::isfinite(m.sigma.sum())) {
    // The grain where it started: a non-finite position first (its contacts
    // then spread non-finite forces, and velocities, to its neighbours).
    for (const std::vector<Vec3>* field : {&p.position, &p.velocity, &p.force}) {
      for (std::size_t i = 0; i < p.size(); ++i) {
        if ((*field)[i].allFinite()) continue;
        std::string message = "non-finite state " + at;
        message += ": grain " + std::to_string(i) + " has position " + vec(p.position[i]);
        message += ", velocity " + vec(p.velocity[i]);
        message += ", force " + vec(p.force[i]);
        message += "; " + dt_hint;
        throw NumericalError(message);
      }
    }
    throw NumericalError("non-finite state " + at + " (cell lengths " + vec(cell.lengths()) +
                         "): the cell control (cell.mass_factor, cell.damping_ratio) is likely unstable, or " +
                         dt_hint);
  }
  if (thermal) check_thermal(m, *thermal, p, at);
  // Thermal expansion changes the sizes, hence overlaps and stored energy,
  // outside the dynamics: only the finiteness is checked then.
  if (step.sizes_change) return;
  if (step.max_overlap_ratio > overlap_alarm_) {
    throw NumericalError("overlap of " + num(step.max_overlap_ratio) + " pair diameters between grains " +
                         std::to_string(step.overlap_i) + " and " + std::to_string(step.overlap_j) + " " + at +
                         ", beyond the blow-up limit " + num(overlap_alarm_) + ": " + dt_hint +
                         ", or the cell control (cell.mass_factor) is unstable");
  }
  if (step.compression) return;
  const Real mechanical = m.kinetic_energy + m.elastic_energy;
  const Real balance = mechanical - m.external_work + m.heat_generated;  // constant up to discretisation error
  if (!has_baseline_) {
    baseline_ = balance;
    has_baseline_ = true;
    return;
  }
  const Real turnover = std::abs(m.external_work) + std::abs(m.heat_generated) + mechanical;
  const Real excess = balance - baseline_;
  if (excess > 0.5 * turnover && excess > 0.0) {
    throw NumericalError("the mechanical energy grew by " + num(excess) + " without work " + at + " (turnover " +
                         num(turnover) + ", kinetic " + num(m.kinetic_energy) + ", elastic " + num(m.elastic_energy) +
                         "): " + dt_hint + ", or the cell control (cell.mass_factor, cell.damping_ratio) is unstable");
  }
}

}  // namespace granheat
