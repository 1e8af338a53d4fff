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

[[gnu::always_inline]] inline Real rotational_stiffness(Real youngs_modulus, Real a) {
  return youngs_modulus * a * a * a / 8.0;
}

struct RollingResistance {
  Real youngs_modulus = 1.0;
  Real limit_coefficient = 1.0;  // times a Fn

  template <class V>
  struct Result {
    V moment;  // on j
    Real dissipated;
  };
  // w_roll: tangent-plane part of omega_j - omega_i. V: Vec3 or LaneVec3;
  // no data-dependent branch.
  template <class V>
  [[nodiscard]] [[gnu::always_inline]] Result<V> update(V& psi, const V& n, const V& w_roll, Real a, Real fn, Real step,
                                                        Real a_prev) const {
    rotate_into_plane(psi, n);
    const Real k = rotational_stiffness(youngs_modulus, a);
    const Real stored2 = dot(psi, psi);
    const Real stiffness_loss = 0.5 * (rotational_stiffness(youngs_modulus, a_prev) - k) * stored2;
    const Real stored_before = 0.5 * k * stored2;
    psi += w_roll * step;
    V moment = -k * psi;
    bool capped = false;
    const Real dissipated = stiffness_loss + cap_at_limit<true>(moment, psi, k, limit_coefficient * a * fn,
                                                                stored_before, w_roll, step, capped);
    return {moment, dissipated};
  }
};

struct TwistResistance {
  Real youngs_modulus = 1.0;
  Real limit_coefficient = 8.0 / 15.0;  // times mu a Fn
  Real friction = 0.4;

  struct Result {
    Real moment;  // on j, about n
    Real dissipated;
  };
  [[nodiscard]] [[gnu::always_inline]] Result update(Real& psi, Real w_twist, Real a, Real fn, Real step,
                                                     Real a_prev) const {
    const Real k = rotational_stiffness(youngs_modulus, a);
    const Real stiffness_loss = 0.5 * (rotational_stiffness(youngs_modulus, a_prev) - k) * psi * psi;
    const Real stored_before = 0.5 * k * psi * psi;
    psi += w_twist * step;
    Real moment = -k * psi;
    const Real limit = limit_coefficient * friction * a * fn;
    const bool capped = std::abs(moment) > limit;
    moment = capped ? std::copysign(limit, moment) : moment;
    const bool stiff = k > 0.0;
    const Real k_or_1 = stiff ? k : 1.0;
    psi = capped ? (stiff ? -moment / k_or_1 : 0.0) : psi;
    const Real dissipated =
        stiffness_loss + (capped ? stored_before - moment * w_twist * step - 0.5 * k * psi * psi : 0.0);
    return {moment, dissipated};
  }
};

}  // namespace granheat::contact
