#pragma once
// ContactModel: the composite of the contact laws used by a run, built once
// from physical inputs. The slots are fixed (normal + damping, tangential,
// rolling, twist, conduction); rolling and twist can be switched off, which
// the contact pass resolves at compile time (no per-pair branch).
#include "granheat/contact/hertz.hpp"
#include "granheat/contact/rolling_twisting.hpp"
#include "granheat/contact/tangential_spring.hpp"

namespace granheat {

struct MaterialConfig;

struct ContactModel {
  contact::HertzNormal normal;
  contact::TangentialSpring tangential;
  contact::RollingResistance rolling;
  contact::TwistResistance twist;
  bool use_rolling = true;
  bool use_twisting = true;

  // zeta: normal damping ratio (calibrated from the restitution).
  static ContactModel from_material(const MaterialConfig& m, Real zeta);
};

}  // namespace granheat
