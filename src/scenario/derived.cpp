// Quantities derived from a valid config (PHYSICS.md 1-2).
#include <cmath>
#include <numbers>

#include "granheat/contact/restitution.hpp"
#include "granheat/scenario/config.hpp"

namespace granheat {

DerivedParameters derive_parameters(const Config& c) {
  DerivedParameters d;
  const double E = c.material.youngs_modulus;
  const double dm = c.grains.diameter;
  d.grain_mass = c.material.density * std::numbers::pi * dm * dm * dm / 6.0;
  d.normal_stress = c.loading.normal_stress ? *c.loading.normal_stress : *c.loading.kappa * E;
  d.kappa = d.normal_stress / E;  // stiffness number kappa = sigma_yy / E
  // inertial number I = gamma_dot sqrt(m / (d sigma_yy))
  const double rate_scale = std::sqrt(dm * d.normal_stress / d.grain_mass);
  d.shear_rate = c.loading.shear_rate ? *c.loading.shear_rate : *c.loading.inertial_number * rate_scale;
  d.inertial_number = d.shear_rate / rate_scale;
  d.damping_ratio = contact::hertz_damping_ratio(c.material.restitution);
  // Hertz contact time at the target stress: a typical contact force
  // F* = sigma_yy d^2 gives the overlap dn* = (F* / (E d^1/2))^(2/3) (eq. 2)
  // and the stiffness kn* = 1.5 E sqrt(d dn*); t_c = pi sqrt(m_ij / kn*) with
  // m_ij = m / 2 (undamped half period of the linearised contact).
  const double force = d.normal_stress * dm * dm;
  const double overlap = std::pow(force / (E * std::sqrt(dm)), 2.0 / 3.0);
  const double kn = 1.5 * E * std::sqrt(dm * overlap);
  d.contact_time = std::numbers::pi * std::sqrt(0.5 * d.grain_mass / kn);
  d.time_step = c.numerics.time_step_fraction * d.contact_time;
  return d;
}

}  // namespace granheat
