#pragma once
// Incremental tangential spring with Coulomb sliding (paper eq. 3, alpha_t = 1;
// PHYSICS.md 1).
//   kt = E a;   Ft = -kt dt  (- eta_t vt, optional damping)
// The stored displacement dt is first rotated into the current tangent plane
// (normal part removed, length kept), then incremented by vt * step.
// Coulomb: if |Ft| > mu Fn, dt is rescaled so that |kt dt| = mu Fn: the spring
// stays consistent and the rescale only removes energy. The dissipated work of
// sliding is the energy balance of the spring over the step,
//   D = kt |dt_before|^2 / 2 - Ft . vt step - kt |dt_after|^2 / 2
// (stored before + work of the grains' relative motion against the force
// actually applied - stored after), e.g. mu Fn |vt| step in steady sliding
// and exactly 0 when mu = 0. The incremental spring with kt = E a is not
// conservative as a changes (a_prev: a at the previous step): the energy it
// loses or gains that way, (kt_prev - kt) |dt|^2 / 2, is counted as
// dissipated too (it may be negative while a contact loads), so that the work
// on the grains, the stored energies and the dissipation add up.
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
    Vec3 force;           // on j
    Real dissipated = 0;  // sliding work + stiffness-change loss this step (see above)
    bool sliding = false;
  };

  // disp: stored displacement (updated); vt: tangential relative velocity of
  // j's contact point w.r.t. i's; fn: normal force magnitude.
  [[nodiscard]] [[gnu::always_inline]] Result update(Vec3& disp, const Vec3& n, const Vec3& vt, Real a, Real fn,
                                                     Real m_ij, Real step, Real a_prev) const {
    rotate_into_plane(disp, n);
    const Real kt = youngs_modulus * a;
    // Energy the spring loses (or gains) by the change of stiffness alone.
    const Real stiffness_loss = 0.5 * youngs_modulus * (a_prev - a) * disp.squaredNorm();
    const Real stored_before = 0.5 * kt * disp.squaredNorm();
    disp += vt * step;
    Result r;
    r.force = -kt * disp;
    if (damping_ratio > 0.0) r.force -= 2.0 * damping_ratio * std::sqrt(m_ij * kt) * vt;
    const Real limit = friction * fn;
    const Real f2 = r.force.squaredNorm();
    r.dissipated = stiffness_loss;
    if (f2 > limit * limit) {
      const Real fmag = std::sqrt(f2);
      r.force *= limit / fmag;
      // Spring consistent with the capped force (no energy created).
      disp = kt > 0.0 ? Vec3(-r.force / kt) : Vec3::Zero();
      r.dissipated += stored_before - r.force.dot(vt) * step - 0.5 * kt * disp.squaredNorm();
      r.sliding = true;
    }
    return r;
  }
  // Same stiffness before and after (a contact of constant size).
  [[nodiscard]] Result update(Vec3& disp, const Vec3& n, const Vec3& vt, Real a, Real fn, Real m_ij, Real step) const {
    return update(disp, n, vt, a, fn, m_ij, step, a);
  }
  [[nodiscard]] Real elastic_energy(const Vec3& disp, Real a) const {
    return 0.5 * youngs_modulus * a * disp.squaredNorm();
  }
};

}  // namespace granheat::contact
