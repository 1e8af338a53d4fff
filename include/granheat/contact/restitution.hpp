#pragma once
// Normal damping ratio zeta from the coefficient of restitution e.
//
// PHYSICS.md 1 quotes the linear-spring relation
//   zeta_lin = -ln e / sqrt(pi^2 + ln^2 e),
// which is exact for a linear spring-dashpot but not for Hertz with
// eta = 2 zeta sqrt(m_ij kn(dn)): that law gives a velocity-independent
// restitution (the problem is scale-free), but a different one. We therefore
// calibrate zeta so that a head-on Hertz collision with this damping and the
// no-attraction clamp returns exactly the configured e; the linear value is
// the starting guess and is reported beside it.
namespace granheat::contact {

double linear_damping_ratio(double restitution);
// Restitution of a head-on Hertz collision for damping ratio zeta (dimensionless
// ODE integrated with RK4 to high accuracy).
double hertz_restitution(double zeta);
// Inverse of hertz_restitution by bisection; e in (0, 1].
double hertz_damping_ratio(double restitution);

}  // namespace granheat::contact
