#pragma once
// ContactModel: the composite of the contact laws used by a run, built once
// from physical inputs (from a config: contact_model_from in
// scenario/model_from_config.hpp). The slots are fixed (normal + damping,
// tangential, rolling, twist, conduction); rolling and twist can be switched
// off, which the contact pass resolves at compile time (no per-pair branch).
#include "granheat/contact/hertz.hpp"
#include "granheat/contact/rolling_twisting.hpp"
#include "granheat/contact/tangential_spring.hpp"

namespace granheat {

struct ContactModel {
  contact::HertzNormal normal;
  contact::TangentialSpring tangential;
  contact::RollingResistance rolling;
  contact::TwistResistance twist;
  bool use_rolling = true;
  bool use_twisting = true;
};

}  // namespace granheat
