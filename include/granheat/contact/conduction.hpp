#pragma once
// Contact conductance (paper eq. 4; PHYSICS.md 3-4).
//   equal conductivities:     H = 2 a ks
//   different conductivities: H = 4 a ks_i ks_j / (ks_i + ks_j)
// (the second reduces to the first for ks_i = ks_j).
#include "granheat/core/types.hpp"

namespace granheat::contact {

[[gnu::always_inline]] inline Real conductance(Real a, Real ks_i, Real ks_j) {
  if (ks_i == ks_j) return 2.0 * a * ks_i;  // the common case, without a division
  return 4.0 * a * ks_i * ks_j / (ks_i + ks_j);
}

}  // namespace granheat::contact
