#pragma once
// Hertz normal contact (paper eqs. 1-2 with alpha_n = 1; PHYSICS.md 1).
//   contact radius   a  = sqrt(d_ij dn)             (eq. 1)
//   elastic force    Fn = E a dn = E d_ij^1/2 dn^3/2 (eq. 2)
//   stiffness        kn = dFn/d(dn) = 1.5 E a
// Damping: viscous, eta = 2 zeta sqrt(m_ij kn), with zeta calibrated from the
// coefficient of restitution (see restitution.hpp).
#include <cmath>

#include "granheat/core/types.hpp"

namespace granheat::contact {

// Pair diameter d_ij = 2 d_i d_j / (d_i + d_j) (PHYSICS.md notation).
[[gnu::always_inline]] inline Real pair_diameter(Real di, Real dj) { return 2.0 * di * dj / (di + dj); }

// Reduced mass m_ij = m_i m_j / (m_i + m_j).
[[gnu::always_inline]] inline Real reduced_mass(Real mi, Real mj) { return mi * mj / (mi + mj); }

[[gnu::always_inline]] inline Real contact_radius(Real pair_diameter, Real overlap) {
  return std::sqrt(pair_diameter * overlap);
}

struct HertzNormal {
  Real youngs_modulus = 1.0;
  Real damping_ratio = 0.0;  // zeta

  [[nodiscard]] [[gnu::always_inline]] Real elastic_force(Real a, Real overlap) const {
    return youngs_modulus * a * overlap;
  }  // eq. 2
  [[nodiscard]] [[gnu::always_inline]] Real stiffness(Real a) const { return 1.5 * youngs_modulus * a; }
  [[nodiscard]] [[gnu::always_inline]] Real damping_coefficient(Real m_ij, Real a) const {
    return 2.0 * damping_ratio * std::sqrt(m_ij * stiffness(a));
  }
  // Total normal force on j along n for normal relative velocity vn (> 0
  // separating), clamped at zero: no attraction (PHYSICS.md 1).
  [[nodiscard]] [[gnu::always_inline]] Real force(Real a, Real overlap, Real m_ij, Real vn) const {
    const Real f = elastic_force(a, overlap) - damping_coefficient(m_ij, a) * vn;
    return f > 0.0 ? f : 0.0;
  }
  // Elastic energy stored: integral of E sqrt(d_ij) dn^3/2 = (2/5) Fn dn.
  [[nodiscard]] [[gnu::always_inline]] Real elastic_energy(Real a, Real overlap) const {
    return 0.4 * elastic_force(a, overlap) * overlap;
  }
};

}  // namespace granheat::contact
