#pragma once
// What the config layer builds for the modules below it, which take plain
// parameters and never see a Config: the contact model, the thermal
// integrator and the output's root attributes.
#include <memory>

#include "granheat/contact/contact_model.hpp"
#include "granheat/io/output_writer.hpp"
#include "granheat/scenario/config.hpp"
#include "granheat/thermal/thermal_integrator.hpp"

namespace granheat {

// The contact laws of material m; damping_ratio: zeta of the normal damping
// (DerivedParameters::damping_ratio, calibrated from the restitution).
ContactModel contact_model_from(const MaterialConfig& m, Real damping_ratio);

// thermal.* as the integrators' parameters (a ConfigError naming the key for
// an unknown integrator or linear solver), and the integrator they describe.
ThermalIntegratorParams thermal_integrator_params(const ThermalConfig& config);
std::unique_ptr<ThermalIntegrator> make_thermal_integrator(const ThermalConfig& config);

// The root attributes of the output of a run of `config`.
OutputHeader output_header(const Config& config, const DerivedParameters& derived);

}  // namespace granheat
