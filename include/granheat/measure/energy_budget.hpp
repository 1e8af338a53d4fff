#pragma once
// Energy budget since the start of the shear (or static) run:
//   external_work = integral of the power of the cell on the grains,
//     P = -gamma_dot V (sigma_xy + sigma^kin_xy) - (dLy/dt / Ly) V sigma_yy
//         - gamma_dot (dLy/dt / Ly) sum_i m_i v'_x,i (y_i - Ly/2),
//   heat_generated = energy dissipated at the contacts (damping, sliding,
//   rolling, twisting).
// Then external_work = heat_generated + change of (kinetic + elastic
// energy), up to the time-discretisation error (the trapezoidal rule on P).
#include "granheat/core/types.hpp"

namespace granheat {

struct EnergyBudget {
  Real external_work = 0.0, heat_generated = 0.0;
  Real last_power = 0.0;  // P at the end of the last step
  bool has_last_power = false;

  // P from the contacts' virials V sigma_xy, V sigma_yy and the grains'
  // sums sum_i m_i v'_x v_y (kinetic_xy) and sum_i m_i v'_x (y - Ly/2) (moment).
  [[nodiscard]] static Real cell_power(Real shear_rate, Real strain_rate_y, Real virial_xy, Real virial_yy,
                                       Real kinetic_xy, Real moment) {
    return -shear_rate * (virial_xy + kinetic_xy) - strain_rate_y * virial_yy - shear_rate * strain_rate_y * moment;
  }
  // One step of length dt ending with power P, with `dissipated` lost at the contacts.
  void account(Real power, Real dissipated, Real dt) {
    if (has_last_power) external_work += 0.5 * dt * (power + last_power);
    last_power = power;
    has_last_power = true;
    heat_generated += dissipated;
  }
  void reset() { *this = EnergyBudget{}; }
};

}  // namespace granheat
