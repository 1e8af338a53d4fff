#pragma once
// Rolling and twist resistance (paper, after its ref. 28; PHYSICS.md 1).
//   Gamma_r = -(E a^3 / 8) psi_r,  |Gamma_r| <= rolling_limit * a * Fn
//   Gamma_t = -(E a^3 / 8) psi_t,  |Gamma_t| <= twisting_limit * mu * a * Fn
// psi_r (tangent-plane vector) and psi_t (about n) accumulate the relative
// rotation of j w.r.t. i. The limit coefficients default to 1 and 8/15 (the
// seed's "8/15" is garbled) and are configurable. Past a limit the angle is
// rescaled so the spring sits at the limit; the dissipated energy is the
// spring's balance over the step (stored before - moment . relative rotation
// - stored after) plus the energy lost by the change of stiffness, as for the
// tangential spring.
#include <cmath>

#include "granheat/contact/tangential_spring.hpp"
#include "granheat/core/types.hpp"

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
  [[nodiscard]] [[gnu::always_inline]] Result update(Vec3& psi, const Vec3& n, const Vec3& w_roll, Real a, Real fn,
                                                     Real step, Real a_prev) const {
    rotate_into_plane(psi, n);
    const Real k = rotational_stiffness(youngs_modulus, a);
    const Real stiffness_loss = 0.5 * (rotational_stiffness(youngs_modulus, a_prev) - k) * psi.squaredNorm();
    const Real stored_before = 0.5 * k * psi.squaredNorm();
    psi += w_roll * step;
    Result r;
    r.moment = -k * psi;
    const Real limit = limit_coefficient * a * fn;
    const Real m2 = r.moment.squaredNorm();
    r.dissipated = stiffness_loss;
    if (m2 > limit * limit) {
      r.moment *= limit / std::sqrt(m2);
      psi = k > 0.0 ? Vec3(-r.moment / k) : Vec3::Zero();
      r.dissipated += stored_before - r.moment.dot(w_roll) * step - 0.5 * k * psi.squaredNorm();
    }
    return r;
  }
  [[nodiscard]] Result update(Vec3& psi, const Vec3& n, const Vec3& w_roll, Real a, Real fn, Real step) const {
    return update(psi, n, w_roll, a, fn, step, a);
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
  [[nodiscard]] [[gnu::always_inline]] Result update(Real& psi, Real w_twist, Real a, Real fn, Real step,
                                                     Real a_prev) const {
    const Real k = rotational_stiffness(youngs_modulus, a);
    const Real stiffness_loss = 0.5 * (rotational_stiffness(youngs_modulus, a_prev) - k) * psi * psi;
    const Real stored_before = 0.5 * k * psi * psi;
    psi += w_twist * step;
    Result r;
    r.moment = -k * psi;
    const Real limit = limit_coefficient * friction * a * fn;
    r.dissipated = stiffness_loss;
    if (std::abs(r.moment) > limit) {
      r.moment = std::copysign(limit, r.moment);
      psi = k > 0.0 ? -r.moment / k : 0.0;
      r.dissipated += stored_before - r.moment * w_twist * step - 0.5 * k * psi * psi;
    }
    return r;
  }
  [[nodiscard]] Result update(Real& psi, Real w_twist, Real a, Real fn, Real step) const {
    return update(psi, w_twist, a, fn, step, a);
  }
};

}  // namespace granheat::contact
