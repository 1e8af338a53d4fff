#pragma once
// Incremental tangential spring with Coulomb sliding (paper eq. 3, alpha_t = 1;
// PHYSICS.md 1).
//   kt = E a;   Ft = -kt dt  (- eta_t vt, optional damping)
// The stored displacement dt is first rotated into the current tangent plane
// (normal part removed, length kept), then incremented by vt * step.
// Coulomb: if |Ft| > mu Fn, dt is rescaled so that |kt dt| = mu Fn: the spring
// stays consistent and the rescale only removes energy (returned as the
// dissipated work of sliding).
#include <cmath>

#include "granheat/core/types.hpp"

namespace granheat::contact {

// Keep a history vector in the tangent plane of n, preserving its length.
inline void rotate_into_plane(Vec3& v, const Vec3& n) {
  const Real before = v.squaredNorm();
  if (before == 0.0) return;
  v -= v.dot(n) * n;
  const Real after = v.squaredNorm();
  if (after > 0.0) v *= std::sqrt(before / after);
}

struct TangentialSpring {
  Real youngs_modulus = 1.0;
  Real friction = 0.4;
  Real damping_ratio = 0.0;  // tangential damping (default off)

  struct Result {
    Vec3 force;            // on j
    Real dissipated = 0;   // energy removed by the Coulomb rescale this step
    bool sliding = false;
  };

  // disp: stored displacement (updated); vt: tangential relative velocity of
  // j's contact point w.r.t. i's; fn: normal force magnitude.
  [[nodiscard]] Result update(Vec3& disp, const Vec3& n, const Vec3& vt, Real a, Real fn, Real m_ij,
                              Real step) const {
    rotate_into_plane(disp, n);
    disp += vt * step;
    const Real kt = youngs_modulus * a;
    Result r;
    r.force = -kt * disp;
    if (damping_ratio > 0.0) r.force -= 2.0 * damping_ratio * std::sqrt(m_ij * kt) * vt;
    const Real limit = friction * fn;
    const Real f2 = r.force.squaredNorm();
    if (f2 > limit * limit) {
      const Real spring_before = disp.squaredNorm();
      const Real fmag = std::sqrt(f2);
      r.force *= limit / fmag;
      // Spring consistent with the capped force (no energy created).
      disp = -r.force / kt;
      r.dissipated = 0.5 * kt * (spring_before - disp.squaredNorm());
      if (r.dissipated < 0.0) r.dissipated = 0.0;  // damping part only: spring did not grow
      r.sliding = true;
    }
    return r;
  }
  [[nodiscard]] Real elastic_energy(const Vec3& disp, Real a) const {
    return 0.5 * youngs_modulus * a * disp.squaredNorm();
  }
};

}  // namespace granheat::contact
