#pragma once
// Thermal state of the grains and the contact network it flows through
// (PHYSICS.md 4-5).
//
// Each field f carries an imposed macroscopic gradient G_f and per-grain
// periodic fluctuations theta: T_i = G_f . x_i + theta_i. Across a contact
// with j at its nearest (Lees-Edwards) image, T_j - T_i = G_f . r_c +
// theta_j - theta_i, so the gradient lives in the periodic, shearing,
// dilating cell without walls. The grains' heat balance
//   C_i dT_i/dt = sum_c H_c (T_j - T_i) + source_i + h_i (T_amb - T_i)
// becomes, for theta (the grain moves with v'_i relative to the mean flow;
// the mean macroscopic gradient is held fixed, i.e. not advected by the mean
// shear flow),
//   d theta_i / dt = (sum_c H_c (G . r_c + theta_j - theta_i) + source_i
//                     + h_i (T_amb - T_i)) / C_i  -  G . v'_i.
// Fixed-temperature grains keep their theta. Heat capacities C_i include the
// thermal time-scale factor (thermal.time_scale).
#include <vector>

#include "granheat/core/types.hpp"
#include "granheat/forces/network_recorder.hpp"
#include "granheat/forces/thermal_network.hpp"

namespace granheat {

struct ThermalState {
  std::size_t grains = 0;
  std::vector<Vec3> gradient;             // G_f, one per field
  std::vector<Real> theta;                // fields * grains, field-major: theta[f * grains + i]
  std::vector<Real> capacity;             // C_i (time scale included)
  std::vector<Real> source;               // power injected into each grain (all fields)
  std::vector<char> fixed;                // 1: temperature held (thermostatted grain)
  std::vector<Real> ambient_conductance;  // h_i = coefficient * pi d_i^2
  Real ambient_temperature = 0.0;

  ThermalState() = default;
  ThermalState(std::size_t n, std::vector<Vec3> gradients)
      : grains(n), gradient(std::move(gradients)), theta(gradient.size() * n, 0.0), capacity(n, 1.0), source(n, 0.0),
        fixed(n, 0), ambient_conductance(n, 0.0) {}

  [[nodiscard]] std::size_t fields() const { return gradient.size(); }

  // Every array and value by name, for a checkpoint's writer or reader
  // (app/checkpoint.cpp). The fields and grains are the state's own.
  template <class Self, class Fields>
  static void state_fields(Self& s, Fields& f) {
    f.array("gradient", s.gradient, s.fields());
    f.array("theta", s.theta, s.fields() * s.grains);
    f.array("capacity", s.capacity, s.grains);
    f.array("source", s.source, s.grains);
    f.array("fixed", s.fixed, s.grains, 1);
    f.array("ambient_conductance", s.ambient_conductance, s.grains);
    f.scalar("ambient_temperature", s.ambient_temperature);
  }
  [[nodiscard]] Real* field(std::size_t f) { return theta.data() + f * grains; }
  [[nodiscard]] const Real* field(std::size_t f) const { return theta.data() + f * grains; }
  // Temperature of grain i in field f at position x.
  [[nodiscard]] Real temperature(std::size_t f, std::size_t i, const Vec3& x) const {
    return gradient[f].dot(x) + theta[f * grains + i];
  }
  // Every grain's values move from index order[k] to k (Particles::permute).
  // In place, with `moved` as scratch (granheat::permute): no allocation.
  void permute(const std::vector<std::size_t>& order, std::vector<char>& moved);
  // Whether any grain has a source, an ambient exchange or a fixed
  // temperature (a scan of the three arrays; a -0.0 counts). Without them
  // the explicit step's update is lighter (FusedThermalStep::local_terms).
  [[nodiscard]] bool has_local_terms() const;
  // Total heat sum_i C_i theta_i of a field (conserved by conduction alone).
  [[nodiscard]] Real heat(std::size_t f) const {
    Real h = 0;
    for (std::size_t i = 0; i < grains; ++i) h += capacity[i] * theta[f * grains + i];
    return h;
  }
};

// Heat rates of the network for the current theta (no advection):
// rate[f * N + i] = sum_c H_c (G . r_c + theta_j - theta_i) + source_i + h_i (T_amb - T_i),
// divided by C_i; zero for fixed grains. positions are needed for T_i in the
// ambient exchange. theta: field-major values to evaluate at (s.theta by
// default; CVODE passes its own vectors).
void conduction_rates(const ThermalState& s, const ThermalNetwork& net, const std::vector<Vec3>& positions,
                      std::vector<Real>& rate, const Real* theta = nullptr);

// Largest stable forward-Euler step of the network by Gershgorin:
// min_i C_i / (sum_c H_c + h_i) (PHYSICS.md 4). Infinite without contacts.
Real explicit_stable_step(const ThermalState& s, const ThermalNetwork& net);
// The same with the per-grain sums sum_c H_c + h_i left in `sum_h` (no
// allocation once sized).
Real explicit_stable_step(const ThermalState& s, const ThermalNetwork& net, std::vector<Real>& sum_h);

}  // namespace granheat
