#pragma once
// The nearest Lees-Edwards image of a pair (lees_edwards_cell.hpp), in plain
// doubles: the one place of the image arithmetic, used by the cell, the
// neighbour list's displacement check and the contact pass's SIMD kernels
// (one pair per lane). Everything is always inlined, so that the kernels
// compiled per instruction set share no out-of-line code with the rest
// (SimdKernels.ShareNoInlineCode).
#include "granheat/core/types.hpp"

namespace granheat {

// The integer nearest to v, halves to even (std::nearbyint in the default
// rounding mode), for |v| < 2^51, without the libm call std::round /
// std::nearbyint are in a portable build: adding and subtracting 1.5 2^52
// rounds in the FPU. NaN and infinities pass through; beyond 2^51 the result
// is within 1 of v (image counts of wrapped positions are below 2). Which
// image is taken at an exact tie does not matter: both are equally near, and
// every caller uses this same function.
[[gnu::always_inline]] inline Real nearest_integer(Real v) {
  constexpr Real kShift = 0x1.8p52;
  return (v + kShift) - kShift;
}

// What the nearest image depends on: the cell's lengths, their inverses (as
// the cell keeps them) and the shear offset s.
struct LeesEdwardsImages {
  Real lx = 1.0, ly = 1.0, lz = 1.0;
  Real inv_lx = 1.0, inv_ly = 1.0, inv_lz = 1.0;
  Real shear_offset = 0.0;

  // (dx, dy, dz) = x_j - x_i becomes r_c = x_j(nearest image) - x_i; returns
  // k, the image of j used lies k cells above (NaN only for a blown-up
  // grain). Valid when the pair distance is below half of every cell length.
  [[gnu::always_inline]] Real to_nearest(Real& dx, Real& dy, Real& dz) const {
    const Real k = -nearest_integer(dy * inv_ly);
    dy += k * ly;
    dx += k * shear_offset;
    dx -= lx * nearest_integer(dx * inv_lx);
    dz -= lz * nearest_integer(dz * inv_lz);
    return k;
  }
};

}  // namespace granheat
