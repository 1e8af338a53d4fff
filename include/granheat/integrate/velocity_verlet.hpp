#pragma once
// Velocity Verlet for translation and rotation of spheres (no gravity):
//   kick:  v += dt/2 F/m,  w += dt/2 T/I
//   drift: x += dt v  (then the cell wraps x)
// Forces are evaluated between drift and the second kick with the half-step
// velocities, as usual in DEM.
#include "granheat/cell/lees_edwards_cell.hpp"
#include "granheat/core/parallel.hpp"
#include "granheat/state/particles.hpp"

namespace granheat {

inline void half_kick(Particles& p, Real dt, int threads = 1) {
  const Real h = 0.5 * dt;
  // Plain components, so that the loop vectorizes (two divisions per grain).
  Real* v = p.velocity.data()->data();
  Real* w = p.angular_velocity.data()->data();
  const Real* f = p.force.data()->data();
  const Real* t = p.torque.data()->data();
  const Real* m = p.mass.data();
  const Real* inertia = p.inertia.data();
  parallel_for(p.size(), threads, [=](std::size_t i) {
    const Real kv = h / m[i], kw = h / inertia[i];
    for (std::size_t a = 0; a < 3; ++a) {
      v[3 * i + a] += kv * f[3 * i + a];
      w[3 * i + a] += kw * t[3 * i + a];
    }
  });
}

inline void drift(Particles& p, const LeesEdwardsCell& cell, Real dt, int threads = 1) {
  parallel_for(p.size(), threads, [&](std::size_t i) {
    p.position[i] += dt * p.velocity[i];
    cell.wrap(p.position[i], p.velocity[i]);
  });
}

// Affine change of the cell lengths: every coordinate scaled by new/old
// (about the origin), the velocities untouched (they are peculiar to the
// dilation, see LeesEdwardsCell::relative_velocity_offset).
inline void dilate(Particles& p, LeesEdwardsCell& cell, const Vec3& new_lengths, int threads = 1) {
  if (new_lengths == cell.lengths()) return;  // exactly what the scaling by 1 would do (constant volume)
  const Vec3 f = new_lengths.cwiseQuotient(cell.lengths());
  const Real offset = cell.shear_offset() * f.x();  // the offset is an x position too
  cell.set_lengths(new_lengths);
  cell.set_shear_offset(offset);
  // Scaled, then kept strictly inside [0, L) after round-off.
  parallel_for(p.size(), threads, [&](std::size_t i) {
    p.position[i] = p.position[i].cwiseProduct(f);
    cell.wrap(p.position[i], p.velocity[i]);
  });
}

}  // namespace granheat
