// The thermal-lag estimate and the warning `granheat check` / `run` print
// when k_direct would lag the moving contacts (docs/validation.md).
#include <gtest/gtest.h>

#include <cmath>

#include "granheat/scenario/config.hpp"
#include "granheat/scenario/thermal_lag.hpp"

using namespace granheat;

namespace {

// The reference point with the three gradient fields, as configs/default.toml.
Config sheared_with_gradients(const std::vector<std::string>& extra = {}) {
  std::vector<std::string> set = {"thermal.enabled=true", "thermal.measure_tensor=true"};
  set.insert(set.end(), extra.begin(), extra.end());
  return parse_config("", set);
}

}  // namespace

TEST(ThermalLag, EstimateIsTheClosedFormAtTheReferencePoint) {
  // gamma_dot = I sqrt(sigma d / m) = 0.1 sqrt(1e-3); C = m c_p = 1;
  // sum H = 4 x 2 d kappa^(1/3) ks = 0.8 (natural units).
  const double pe = estimated_thermal_peclet(sheared_with_gradients());
  EXPECT_NEAR(pe, 0.1 * std::sqrt(1e-3) / 0.8, 1e-12);
}

TEST(ThermalLag, EstimateScalesWithTimeScaleShearRateAndConductivity) {
  const double base = estimated_thermal_peclet(sheared_with_gradients());
  EXPECT_NEAR(estimated_thermal_peclet(sheared_with_gradients({"thermal.time_scale=0.1"})) / base, 0.1, 1e-12);
  EXPECT_NEAR(estimated_thermal_peclet(sheared_with_gradients({"loading.inertial_number=0.01"})) / base, 0.1, 1e-12);
  EXPECT_NEAR(estimated_thermal_peclet(sheared_with_gradients({"material.conductivity=4"})) / base, 0.25, 1e-12);
}

TEST(ThermalLag, WarnsAboveTheLimitNamingTheTimeScaleThatMeetsIt) {
  const std::string w = thermal_lag_warning(sheared_with_gradients());
  ASSERT_FALSE(w.empty());
  EXPECT_NE(w.find("thermal.time_scale"), std::string::npos) << w;
  EXPECT_NE(w.find("<= 0.25"), std::string::npos) << w;  // 1 x 1e-3 / 0.00395
  // The time scale it names meets the limit: no warning there.
  EXPECT_TRUE(thermal_lag_warning(sheared_with_gradients({"thermal.time_scale=0.25"})).empty());
  EXPECT_FALSE(thermal_lag_warning(sheared_with_gradients({"thermal.time_scale=0.26"})).empty());
}

TEST(ThermalLag, SilentWhereNothingLags) {
  // No gradient, no thermal model, or the steady integrator (no capacity).
  EXPECT_TRUE(thermal_lag_warning(parse_config("", {"thermal.enabled=true"})).empty());
  EXPECT_TRUE(thermal_lag_warning(parse_config("")).empty());
  EXPECT_TRUE(thermal_lag_warning(sheared_with_gradients({"thermal.integrator=\"steady\""})).empty());
  EXPECT_FALSE(thermal_lag_warning(sheared_with_gradients({"thermal.integrator=\"cvode\""})).empty());
}
