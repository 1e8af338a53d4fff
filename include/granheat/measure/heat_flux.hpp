#pragma once
// Direct conductivity measurement (PHYSICS.md 5): the heat flux density of
// each imposed-gradient field, split into
//   q_cond = (1/V) sum_c phi_c r_c,   phi_c = H_c (T_i - T_j)  (flow i -> j)
//          = -(1/V) sum_c H_c (G . r_c + theta_j - theta_i) r_c
//   q_adv  = (1/V) sum_i C_i theta_i v'_i      (v' relative to the mean flow)
// and, with three independent gradients G_f (thermal.measure_tensor), the
// full tensor from q_f = -k G_f:
//   k_direct      from the total flux q_cond + q_adv
//   k_direct_cond from the conductive flux alone
// (k = -Q G^-1 with the fields' gradients and fluxes as columns). With one
// gradient only the projection k_G = -q . G / |G|^2 is defined.
// C_i is the heat capacity used in the integration (time scale included).
#include <vector>

#include "granheat/cell/lees_edwards_cell.hpp"
#include "granheat/measure/principal.hpp"
#include "granheat/state/particles.hpp"
#include "granheat/thermal/thermal_state.hpp"

namespace granheat {

struct ThermalMeasurement {
  std::size_t fields = 0;                   // 0: thermal model off
  std::vector<Vec3> q_cond, q_adv;          // one per field
  std::vector<Real> k_along_gradient;       // -(q_cond + q_adv) . G / |G|^2 per field (NaN if G = 0)
  std::vector<Real> k_cond_along_gradient;  // -q_cond . G / |G|^2 per field
  std::vector<Real> mean_temperature;       // (1/N) sum_i T_i per field
  bool tensor = false;                      // three independent gradients: k_direct is defined
  Mat3 k_direct = Mat3::Zero(), k_direct_cond = Mat3::Zero();
  ShearPlanePrincipal principal_k_direct;  // of the symmetric part of k_direct
  std::vector<Real> profile;  // mean temperature (field 0) in output.profile_bins bins along y (NaN: empty bin)
};

// Fluxes of every field over the network of the last contact pass; the sums
// over contacts and grains on `threads` OpenMP threads (parallel_sum: the
// same result on every run with a thread count, the serial one up to round-off).
ThermalMeasurement measure_heat_flux(const ThermalState& state, const ThermalNetwork& network, const Particles& p,
                                     const LeesEdwardsCell& cell, int threads = 1);

}  // namespace granheat
