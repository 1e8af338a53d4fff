#pragma once
// Rolling and twist resistance (paper, after its ref. 28; PHYSICS.md 1).
//   Gamma_r = -(E a^3 / 8) psi_r,  |Gamma_r| <= rolling_limit * a * Fn
//   Gamma_t = -(E a^3 / 8) psi_t,  |Gamma_t| <= twisting_limit * mu * a * Fn
// psi_r (tangent-plane vector) and psi_t (about n) accumulate the relative
// rotation of j w.r.t. i. The limit coefficients default to 1 and 8/15 (the
// seed's "8/15" is garbled) and are configurable. Past a limit the angle is
// rescaled so the spring sits at the limit (the excess is dissipated).
#include <cmath>

#include "granheat/core/types.hpp"
#include "granheat/contact/tangential_spring.hpp"

namespace granheat::contact {

inline Real rotational_stiffness(Real youngs_modulus, Real a) { return youngs_modulus * a * a * a / 8.0; }

struct RollingResistance {
  Real youngs_modulus = 1.0;
  Real limit_coefficient = 1.0;  // times a Fn

  struct Result {
    Vec3 moment;  // on j
    Real dissipated = 0;
  };
  // w_roll: tangent-plane part of omega_j - omega_i.
  [[nodiscard]] Result update(Vec3& psi, const Vec3& n, const Vec3& w_roll, Real a, Real fn, Real step) const {
    rotate_into_plane(psi, n);
    psi += w_roll * step;
    const Real k = rotational_stiffness(youngs_modulus, a);
    Result r;
    r.moment = -k * psi;
    const Real limit = limit_coefficient * a * fn;
    const Real m2 = r.moment.squaredNorm();
    if (m2 > limit * limit) {
      const Real before = psi.squaredNorm();
      r.moment *= limit / std::sqrt(m2);
      psi = -r.moment / k;
      r.dissipated = 0.5 * k * (before - psi.squaredNorm());
    }
    return r;
  }
};

struct TwistResistance {
  Real youngs_modulus = 1.0;
  Real limit_coefficient = 8.0 / 15.0;  // times mu a Fn
  Real friction = 0.4;

  struct Result {
    Real moment = 0;  // on j, about n
    Real dissipated = 0;
  };
  [[nodiscard]] Result update(Real& psi, Real w_twist, Real a, Real fn, Real step) const {
    psi += w_twist * step;
    const Real k = rotational_stiffness(youngs_modulus, a);
    Result r;
    r.moment = -k * psi;
    const Real limit = limit_coefficient * friction * a * fn;
    if (std::abs(r.moment) > limit) {
      const Real before = psi * psi;
      r.moment = std::copysign(limit, r.moment);
      psi = -r.moment / k;
      r.dissipated = 0.5 * k * (before - psi * psi);
    }
    return r;
  }
};

}  // namespace granheat::contact
