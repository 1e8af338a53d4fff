#pragma once
// Contact conductance (paper eq. 4; PHYSICS.md 3-4).
//   equal conductivities:     H = 2 a ks
//   different conductivities: H = 4 a ks_i ks_j / (ks_i + ks_j)
// (the second reduces to the first for ks_i = ks_j).
// Heat flow across a contact (eq. 5 with the imposed gradient, PHYSICS.md 4-5).
#include "granheat/core/lane_vec3.hpp"
#include "granheat/core/types.hpp"

namespace granheat::contact {

[[gnu::always_inline]] inline Real conductance(Real a, Real ks_i, Real ks_j) {
  if (ks_i == ks_j) return 2.0 * a * ks_i;  // the common case, without a division
  return 4.0 * a * ks_i * ks_j / (ks_i + ks_j);
}

// The heat into grain i from j across a contact of conductance h, in one
// field with imposed gradient G (T_j - T_i with j at its nearest image,
// branch r_c): h (G . r_c + theta_j - theta_i). V is Vec3 or LaneVec3 (the
// SIMD kernels, one pair per lane); dot() sums the components in the same
// order for both.
template <class V>
[[gnu::always_inline]] inline Real heat_flow(Real h, const V& gradient, const V& branch, Real theta_j, Real theta_i) {
  return h * (dot(gradient, branch) + theta_j - theta_i);
}

}  // namespace granheat::contact
