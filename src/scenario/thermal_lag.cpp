#include "granheat/scenario/thermal_lag.hpp"

#include <cmath>

#include "granheat/core/format.hpp"

namespace granheat {
namespace {

std::string number(double x) { return format("%.2g", x); }

}  // namespace

double estimated_thermal_peclet(const Config& config) {
  const DerivedParameters d = derive_parameters(config);
  const double diameter = config.grains.diameter;
  const double capacity = d.grain_mass * config.material.heat_capacity * config.thermal.time_scale;
  const double contact_radius = diameter * std::cbrt(d.kappa);
  const double conductance = 4.0 * 2.0 * contact_radius * config.material.conductivity;  // Z = 4 contacts of H = 2 a ks
  return d.shear_rate * capacity / conductance;
}

std::string thermal_lag_warning(const Config& config) {
  const ThermalConfig& t = config.thermal;
  const bool gradient = t.measure_tensor || t.gradient[0] != 0 || t.gradient[1] != 0 || t.gradient[2] != 0;
  if (!t.enabled || !gradient || t.integrator == "steady") return "";
  const double pe = estimated_thermal_peclet(config);
  if (!(pe > kThermalPecletLimit)) return "";
  // The excess of k_direct over the steady conductivity grows about as
  // 5 Pe_th (major eigenvalue) to 7.5 Pe_th (minor) in the study.
  return "thermal.time_scale = " + number(t.time_scale) + " gives a thermal Peclet number Pe_th ~ " + number(pe) +
         " (> " + number(kThermalPecletLimit) +
         "): the temperature field lags the moving contacts and k_direct reads about " + number(500.0 * pe) + "-" +
         number(750.0 * pe) + " % above the network's conductivity; thermal.time_scale <= " +
         number(t.time_scale * kThermalPecletLimit / pe) + " keeps it within 1 % (docs/validation.md, \"Thermal lag\")";
}

}  // namespace granheat
