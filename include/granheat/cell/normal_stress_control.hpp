#pragma once
// Control of sigma_yy by the cell height (PHYSICS.md 2).
//
// Damped second-order law for Ly, like a massive piston:
//   M Ly'' = (sigma_yy - sigma_target) Lx Lz - C Ly'
// with the measured contact stress sigma_yy (eq. 5). The affine stiffness of
// a Hertz packing at the target stress, K = d sigma / d eps = 1.5 sigma / (dn*/d)
// (sigma ~ dn^3/2), gives the piston spring dF/dLy = K Lx Lz / Ly; the mass
// M is a fraction (cell.mass_factor) of the grains' total mass and
// C = 2 zeta_c sqrt(M K Lx Lz / Ly) with zeta_c = cell.damping_ratio (1:
// critical). Integrated semi-implicitly in the damping (unconditionally
// stable in C). In a steady state <Ly''> = <Ly'> = 0, so the time average
// of sigma_yy equals the target with no steady-state error.
#include <cmath>

#include "granheat/core/types.hpp"

namespace granheat {

struct NormalStressControl {
  Real target = 0.0;     // sigma_yy target
  Real mass = 1.0;       // M
  Real stiffness = 0.0;  // K, affine packing modulus at the target
  Real damping_ratio = 1.0;

  [[nodiscard]] Real damping(const Vec3& L) const {
    return 2.0 * damping_ratio * std::sqrt(mass * stiffness * L.x() * L.z() / L.y());
  }
  // Returns the new dLy/dt after a step dt, given the measured sigma_yy.
  [[nodiscard]] Real advance_rate(Real rate, Real sigma_yy, const Vec3& L, Real dt) const {
    const Real force = (sigma_yy - target) * L.x() * L.z();
    return (rate + dt * force / mass) / (1.0 + dt * damping(L) / mass);
  }
};

}  // namespace granheat
