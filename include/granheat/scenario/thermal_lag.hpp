#pragma once
// How far a run's k_direct lags the moving contact network
// (docs/validation.md, "Thermal lag"): the grains' thermal relaxation time
// C / sum H in units of the shear time 1 / gamma_dot, estimated from the
// config before the run.

#include <string>

#include "granheat/scenario/config.hpp"

namespace granheat {

// Pe_th ~ gamma_dot m c_p time_scale / (Z 2 a* ks) with the Hertz contact
// radius at the force sigma_yy d^2, a* = d kappa^(1/3), and Z = 4.
double estimated_thermal_peclet(const Config& config);

// The largest Pe_th that keeps both eigenvalues of k_direct within 1 % of
// the network's steady conductivity (validation/studies/thermal_lag_pe.toml).
inline constexpr double kThermalPecletLimit = 1e-3;

// One line when a sheared run measures k_direct with an integrator that
// carries heat capacity (explicit, cvode) at Pe_th above the limit, naming
// the thermal.time_scale that meets it; "" otherwise.
std::string thermal_lag_warning(const Config& config);

}  // namespace granheat
