#pragma once
// Velocity Verlet for translation and rotation of spheres (no gravity):
//   kick:  v += dt/2 F/m,  w += dt/2 T/I
//   drift: x += dt v  (then the cell wraps x)
// Forces are evaluated between drift and the second kick with the half-step
// velocities, as usual in DEM.
#include <algorithm>
#include <cstddef>

#include "granheat/cell/lees_edwards_cell.hpp"
#include "granheat/core/parallel.hpp"
#include "granheat/state/particles.hpp"

namespace granheat {

namespace detail {

// Grains per block of the fused grain passes: the block's arrays stay in L1
// between the short loops that make up a pass.
inline constexpr std::size_t kGrainBlock = 256;

// v += dt/2 F/m, w += dt/2 T/I for grains [begin, end). Plain components, so
// that the loop vectorizes (two divisions per grain).
// ZeroForces: then set F and T to zero (kick_dilate_drift).
template <bool ZeroForces = false>
void kick_range(Particles& p, Real dt, std::size_t begin, std::size_t end) {
  const Real h = 0.5 * dt;
  Real* v = p.velocity.data()->data();
  Real* w = p.angular_velocity.data()->data();
  Real* f = p.force.data()->data();
  Real* t = p.torque.data()->data();
  const Real* m = p.mass.data();
  const Real* inertia = p.inertia.data();
  for (std::size_t i = begin; i < end; ++i) {
    const Real kv = h / m[i], kw = h / inertia[i];
    for (std::size_t a = 0; a < 3; ++a) {
      v[3 * i + a] += kv * f[3 * i + a];
      w[3 * i + a] += kw * t[3 * i + a];
      if constexpr (ZeroForces) f[3 * i + a] = t[3 * i + a] = 0.0;
    }
  }
}

// cell.wrap for grains [begin, end), called only for those outside [0, L)
// (for the others it changes nothing): the test vectorizes, the wrap is rare.
inline void wrap_range(Particles& p, const LeesEdwardsCell& cell, std::size_t begin, std::size_t end) {
  const Real lx = cell.lengths().x(), ly = cell.lengths().y(), lz = cell.lengths().z();
  const Real* x = p.position.data()->data();
  for (std::size_t i = begin; i < end; ++i) {
    const bool inside = (x[3 * i] >= 0.0) & (x[3 * i] < lx) & (x[3 * i + 1] >= 0.0) & (x[3 * i + 1] < ly) &
                        (x[3 * i + 2] >= 0.0) & (x[3 * i + 2] < lz);
    if (!inside) cell.wrap(p.position[i], p.velocity[i]);
  }
}

}  // namespace detail

inline void half_kick(Particles& p, Real dt, int threads = 1) {
  parallel_for((p.size() + detail::kGrainBlock - 1) / detail::kGrainBlock, threads, [&](std::size_t b) {
    detail::kick_range(p, dt, b * detail::kGrainBlock, std::min(p.size(), (b + 1) * detail::kGrainBlock));
  });
}

inline void drift(Particles& p, const LeesEdwardsCell& cell, Real dt, int threads = 1) {
  parallel_for(p.size(), threads, [&](std::size_t i) {
    p.position[i] += dt * p.velocity[i];
    cell.wrap(p.position[i], p.velocity[i]);
  });
}

// An affine change of the cell lengths in this step (dilate_cell): every
// coordinate scaled by new/old (about the origin), the velocities untouched
// (they are peculiar to the dilation, see
// LeesEdwardsCell::relative_velocity_offset).
struct Dilation {
  bool active = false;        // false: the lengths did not change
  Vec3 scale = Vec3::Ones();  // new / old lengths
  LeesEdwardsCell cell;       // the cell the scaled positions are wrapped in
};

// Sets the cell's new lengths (and scales its offset, an x position too);
// returns the dilation the grains must follow (dilate, kick_dilate_drift).
inline Dilation dilate_cell(LeesEdwardsCell& cell, const Vec3& new_lengths) {
  Dilation d;
  if (new_lengths == cell.lengths()) return d;  // exactly what the scaling by 1 would do (constant volume)
  d.active = true;
  d.scale = new_lengths.cwiseQuotient(cell.lengths());
  const Real offset = cell.shear_offset() * d.scale.x();
  cell.set_lengths(new_lengths);
  cell.set_shear_offset(offset);
  d.cell = cell;
  return d;
}

// The grains' part of a dilation: scaled, then kept strictly inside [0, L)
// after round-off.
inline void dilate(Particles& p, const Dilation& d, int threads = 1) {
  if (!d.active) return;
  parallel_for(p.size(), threads, [&](std::size_t i) {
    p.position[i] = p.position[i].cwiseProduct(d.scale);
    d.cell.wrap(p.position[i], p.velocity[i]);
  });
}

inline void dilate(Particles& p, LeesEdwardsCell& cell, const Vec3& new_lengths, int threads = 1) {
  dilate(p, dilate_cell(cell, new_lengths), threads);
}

// For kick_dilate_drift without the displacement check.
struct NoDisplacement {
  [[nodiscard]] static Real largest_squared(const Real* /*x*/, std::size_t /*begin*/, std::size_t /*end*/, Real m) {
    return m;
  }
};

// The first half of a step in one pass over the grains: half_kick, then
// `dilation` (dilate), then drift in `cell`, with the same arithmetic as
// those three calls in turn, block by block so that each part is a plain
// loop over a block in L1. The forces and torques, used, are left zero for
// the contact pass to accumulate (ThreadedPassRequest::forces_zeroed).
// Returns displacement.largest_squared over the grains after the drift
// (NeighborList::displacement_since_build: the list check, without a pass
// of its own).
template <class Displacement>
Real kick_dilate_drift(Particles& p, const Dilation& dilation, const LeesEdwardsCell& cell, Real dt, int threads,
                       const Displacement& displacement_in) {
  return parallel_reduce_blocks(
      p.size(), threads, detail::kGrainBlock, Real(0.0),
      [&](std::size_t begin, std::size_t end, Real& max2) {
        // Local copies: the stores into the arrays cannot alias them.
        const Displacement displacement = displacement_in;  // NOLINT(performance-unnecessary-copy-initialization)
        Real* x = p.position.data()->data();
        const Real* v = p.velocity.data()->data();
        detail::kick_range<true>(p, dt, begin, end);
        if (dilation.active) {
          const Real fx = dilation.scale.x(), fy = dilation.scale.y(), fz = dilation.scale.z();
          for (std::size_t i = begin; i < end; ++i) {
            x[3 * i] *= fx;
            x[3 * i + 1] *= fy;
            x[3 * i + 2] *= fz;
          }
          detail::wrap_range(p, dilation.cell, begin, end);
        }
        for (std::size_t c = 3 * begin; c < 3 * end; ++c) x[c] += dt * v[c];
        detail::wrap_range(p, cell, begin, end);
        max2 = displacement.largest_squared(x, begin, end, max2);
      },
      [](Real& total, Real partial) { total = std::max(total, partial); });
}

}  // namespace granheat
