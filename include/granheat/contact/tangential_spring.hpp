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

#include "granheat/core/lane_vec3.hpp"
#include "granheat/core/types.hpp"

namespace granheat::contact {

// Keep a history vector in the tangent plane of n, preserving its length
// (a zero vector stays zero). Branch-free, for the SIMD contact loop.
template <class V>
[[gnu::always_inline]] inline void rotate_into_plane(V& v, const V& n) {
  const Real before = dot(v, v);
  v -= dot(v, n) * n;
  const Real after = dot(v, v);
  const bool rescale = after > 0.0;
  const Real after_or_1 = rescale ? after : 1.0;  // every SIMD lane divides by a non-zero
  v *= rescale ? std::sqrt(before / after_or_1) : 1.0;
}

// The cap of a spring (displacement s, stiffness k) whose force F on j may
// not exceed `limit` in magnitude (Coulomb for the tangential spring, the
// rolling limit): past it, F is scaled to the limit, s is set consistent
// with it (s = -F / k, no energy created) and the spring's energy balance
// over the step, stored before - F . rate step - stored after, is
// dissipated. Returns that dissipation (0 below the limit); branch-free.
// SpringOnly: F = -k s on entry, so that s = -F / k is s scaled like F (no
// division: three fewer per contact in the SIMD laws, whose divider is their
// busiest unit); otherwise F has a damping part too.
template <bool SpringOnly, class V>
[[gnu::always_inline]] inline Real cap_at_limit(V& force, V& s, Real k, Real limit, Real stored_before, const V& rate,
                                                Real step, bool& capped) {
  const Real f2 = dot(force, force);
  capped = f2 > limit * limit;
  const Real f2_or_1 = capped ? f2 : 1.0;  // every SIMD lane divides by a non-zero
  const Real scale = capped ? limit / std::sqrt(f2_or_1) : 1.0;
  force *= scale;
  if constexpr (SpringOnly) {
    s *= scale;
  } else {
    const bool stiff = k > 0.0;
    const Real k_or_1 = stiff ? k : 1.0;
    s = select(capped, select(stiff, V(-force / k_or_1), V(0.0 * force)), s);
  }
  return capped ? stored_before - dot(force, rate) * step - 0.5 * k * dot(s, s) : 0.0;
}

struct TangentialSpring {
  Real youngs_modulus = 1.0;
  Real friction = 0.4;
  Real damping_ratio = 0.0;  // tangential damping (default off)

  template <class V>
  struct Result {
    V force;          // on j
    Real dissipated;  // sliding work + stiffness-change loss this step (see above)
    bool sliding;
  };

  // disp: stored displacement (updated); vt: tangential relative velocity of
  // j's contact point w.r.t. i's; fn: normal force magnitude. V: Vec3 or
  // LaneVec3. No data-dependent branch (sliding is a select). The damping is
  // known at compile time (Damped: damping_ratio > 0): the SIMD laws run one
  // loop or the other per block.
  template <bool Damped, class V>
  [[nodiscard]] [[gnu::always_inline]] Result<V> update_damped(V& disp, const V& n, const V& vt, Real a, Real fn,
                                                               Real m_ij, Real step, Real a_prev) const {
    rotate_into_plane(disp, n);
    const Real kt = youngs_modulus * a;
    const Real stored2 = dot(disp, disp);
    // Energy the spring loses (or gains) by the change of stiffness alone.
    const Real stiffness_loss = 0.5 * youngs_modulus * (a_prev - a) * stored2;
    const Real stored_before = 0.5 * kt * stored2;
    disp += vt * step;
    V force = -kt * disp;
    if constexpr (Damped) force -= 2.0 * damping_ratio * std::sqrt(m_ij * kt) * vt;
    bool sliding = false;
    const Real dissipated =
        stiffness_loss + cap_at_limit<!Damped>(force, disp, kt, friction * fn, stored_before, vt, step, sliding);
    return {force, dissipated, sliding};
  }
  template <class V>
  [[nodiscard]] [[gnu::always_inline]] Real elastic_energy(const V& disp, Real a) const {
    return 0.5 * youngs_modulus * a * dot(disp, disp);
  }
};

}  // namespace granheat::contact
