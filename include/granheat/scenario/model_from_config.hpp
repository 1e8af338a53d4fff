#pragma once
// What the config layer builds for the modules below it, which take plain
// parameters and never see a Config: the contact model.
#include "granheat/contact/contact_model.hpp"
#include "granheat/scenario/config.hpp"

namespace granheat {

// The contact laws of material m; damping_ratio: zeta of the normal damping
// (DerivedParameters::damping_ratio, calibrated from the restitution).
ContactModel contact_model_from(const MaterialConfig& m, Real damping_ratio);

}  // namespace granheat
