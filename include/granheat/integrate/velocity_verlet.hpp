#pragma once
// Velocity Verlet for translation and rotation of spheres (no gravity):
//   kick:  v += dt/2 F/m,  w += dt/2 T/I
//   drift: x += dt v  (then the cell wraps x)
// Forces are evaluated between drift and the second kick with the half-step
// velocities, as usual in DEM.
#include "granheat/cell/lees_edwards_cell.hpp"
#include "granheat/state/particles.hpp"

namespace granheat {

inline void half_kick(Particles& p, Real dt) {
  const Real h = 0.5 * dt;
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.velocity[i] += (h / p.mass[i]) * p.force[i];
    p.angular_velocity[i] += (h / p.inertia[i]) * p.torque[i];
  }
}

inline void drift(Particles& p, const LeesEdwardsCell& cell, Real dt) {
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.position[i] += dt * p.velocity[i];
    cell.wrap(p.position[i], p.velocity[i]);
  }
}

// Affine change of the cell lengths: every coordinate scaled by new/old
// (about the origin), the velocities untouched (they are peculiar to the
// dilation, see LeesEdwardsCell::relative_velocity_offset).
inline void dilate(Particles& p, LeesEdwardsCell& cell, const Vec3& new_lengths) {
  const Vec3 f = new_lengths.cwiseQuotient(cell.lengths());
  for (auto& x : p.position) x = x.cwiseProduct(f);
  const Real offset = cell.shear_offset() * f.x();  // the offset is an x position too
  cell.set_lengths(new_lengths);
  cell.set_shear_offset(offset);
  // Keep positions strictly inside [0, L) after round-off.
  for (std::size_t i = 0; i < p.size(); ++i) cell.wrap(p.position[i], p.velocity[i]);
}

}  // namespace granheat
